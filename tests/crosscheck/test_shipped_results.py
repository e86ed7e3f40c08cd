"""The shipped paper scenarios give, to the last digit, the results recorded in docs/results_checksums.json.

The record (``python docs/results_checksums.py --out docs/results_checksums.json``)
holds the SHA-256 of every column of results.csv for the six shipped adaptive
scenarios (and the baseline on slope and sine) through the FMUs at h = 0.0025 s.
The FMU co-simulation equals the plain-Python loop bit for bit (tests/fmus/test_fmus.py),
so the loop is run here (about 3 s a scenario) and written by the same CSV
writer; any change to an equation, a path, the step semantics or the writer that
moves a single digit of a shipped result fails here, naming the column.
"""
import csv
import hashlib
import io
import json
import pathlib

import pytest

from harness.results import write_csv
from harness.sampled import RESULT_COLUMNS, run_sampled
from harness.scenario import load_scenario

RECORD = json.loads((pathlib.Path(__file__).resolve().parents[2] / "docs" / "results_checksums.json").read_text())
SCENARIOS = ("slope", "sine", "slope-paper", "sine-paper", "slope-limited", "sine-limited")


@pytest.mark.parametrize("name", SCENARIOS)
def test_shipped_scenario_results_are_unchanged_to_the_last_digit(name, tmp_path):
    rec = RECORD["runs"][f"{name}/adaptive"]
    r = run_sampled(load_scenario(name), RECORD["step_s"], "gauss-seidel")
    assert r.status == "ok"
    write_csv(tmp_path / "results.csv", r.columns, RESULT_COLUMNS)
    rows = list(csv.reader(io.StringIO((tmp_path / "results.csv").read_text())))
    assert len(rows) - 1 == rec["rows"]
    got = {h: hashlib.sha256("\n".join(row[i] for row in rows[1:]).encode()).hexdigest()
           for i, h in enumerate(rows[0])}
    assert list(got) == list(rec["columns"])
    changed = [c for c, d in rec["columns"].items() if got[c] != d]
    assert not changed, f"{name}: columns differ from the record: {changed}"
