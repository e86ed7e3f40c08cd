"""The command line as a new user meets it (issue 29 item 13): --version, a help text on every option, an example
in every subcommand's --help, one usage each, no RST markup, the FMU count of the build, aligned scenario names."""
import argparse
import subprocess
import sys

import pytest

from harness.cli import EXAMPLES, build_parser, main
from harness.fmubuild import FMU_KINDS
from harness.scenario import scenario_names


def _subparsers(parser, prefix=()):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, p in action.choices.items():
                yield prefix + (name,), p
                yield from _subparsers(p, prefix + (name,))


SUBCOMMANDS = list(_subparsers(build_parser()))
IDS = [" ".join(n) for n, _ in SUBCOMMANDS]


def test_version_is_the_installed_packages():
    from importlib.metadata import version
    r = subprocess.run([sys.executable, "-m", "harness.cli", "--version"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == f"auvbf {version('auvbf')}"


def test_every_subcommand_is_covered():
    top = {n[0] for n, _ in SUBCOMMANDS}
    assert top == {"build", "simulate", "scenarios", "stability", "export", "sweep", "animate", "compare", "roa",
                   "grid", "survey", "starts"}
    assert set(EXAMPLES) == top


@pytest.mark.parametrize("names, parser", SUBCOMMANDS, ids=IDS)
def test_each_help_has_an_example_help_on_every_option_one_usage_and_no_rst(names, parser):
    text = parser.format_help()
    assert text.count("usage:") == 1
    assert f"\n    auvbf {names[0]} " not in text                       # the docstring's synopsis is not repeated
    assert "``" not in text and ":func:`" not in text and ":class:`" not in text
    assert "\nexample" in text and f"auvbf {' '.join(names)}" in text.split("\nexample", 1)[1]
    for a in parser._actions:
        if a.option_strings and not isinstance(a, argparse._HelpAction):
            assert a.help, f"auvbf {' '.join(names)} {a.option_strings[0]} has no help"


def test_the_examples_parse():
    """Each example is a command line the parser takes (the part before a '#' or '&&')."""
    import shlex
    p = build_parser()
    for cmd, lines in EXAMPLES.items():
        for line in lines:
            for part in line.split("#")[0].split("&&"):
                argv = shlex.split(part)
                assert argv[0] == "auvbf", line
                p.parse_args(argv[1:])


def test_build_help_counts_the_fmus_it_builds():
    text = build_parser().format_help()
    assert f"build the {len(FMU_KINDS)} FMUs" in " ".join(text.split())
    for f in FMU_KINDS.values():
        assert f in text


def test_scenarios_are_listed_in_aligned_columns(capsys):
    assert main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    names = scenario_names()
    assert [ln.split()[0] for ln in lines] == names
    col = max(map(len, names)) + 2
    assert len(max(names, key=len)) > 14                               # the case the old fixed width broke
    for ln, n in zip(lines, names):
        assert ln[:col].rstrip() == n and ln[col] != " "


def test_the_stability_summary_says_units_and_what_a_missing_margin_means():
    """Issue 29 item 11: no unit-less eigenvalues, no "gain margin lower none dB"."""
    from harness.cli import eigenvalue_text, margin_text
    assert eigenvalue_text([[-50.0, 0.0], [-0.5, 1.25], [-0.5, -1.25]]) == "-50, -0.5 +- 1.25j"
    m = {"gain_margin_lower_db": None, "gain_margin_upper_db": 8.654, "phase_margin_deg": None, "disk_alpha": 0.9214}
    text = margin_text("X", m)
    assert text == ("loop broken at X: gain margin lower none (stable down to zero gain), upper +8.654 dB (x2.71); "
                    "phase margin infinite (no gain crossover); disk margin alpha 0.9214")
    assert "none dB" not in text
    m = {"gain_margin_lower_db": -16.7, "gain_margin_upper_db": None, "phase_margin_deg": 72.82, "disk_alpha": None}
    assert margin_text("M", m) == ("loop broken at M: gain margin lower -16.7 dB (x0.146), upper infinite; phase "
                                   "margin 72.82 deg; disk margin alpha infinite")
