"""The README as a new user follows it from the top (issue 29 item 14)."""
import argparse
import pathlib
import re
import tomllib

from harness.cli import build_parser

ROOT = pathlib.Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _block(heading):
    """The first fenced block after ``heading``."""
    rest = README[README.index(heading):]
    a = rest.index("```\n") + 4
    return rest[a:rest.index("```", a)]


def test_the_two_command_set_up_is_at_the_top():
    lines = README.splitlines()
    first_section = next(i for i, ln in enumerate(lines) if ln.startswith("## "))
    assert lines[first_section] == "## Set-up: two commands" and first_section < 25
    assert _block("## Set-up: two commands") == "make demo\nmake test\n"


def test_no_pointer_outside_the_repository_and_every_path_named_exists():
    assert "../" not in README
    missing = []
    paths = set(re.findall(r"`((?:docs|harness|tests|examples|benchmarks|auvcore|fmu_\w+|\.ci)/[\w./-]*)`", README))
    assert len(paths) > 40
    for path in set(re.findall(r"`((?:docs|harness|tests|examples|benchmarks|auvcore|fmu_\w+|\.ci)/[\w./-]*)`",
                               README)):
        if not (ROOT / path.rstrip(".")).exists():
            missing.append(path)
    assert missing == []


def test_the_synopsis_names_every_subcommand_and_option():
    block = _block("## The command line")
    missing = []

    def walk(parser, prefix):
        for a in parser._actions:
            if isinstance(a, argparse._SubParsersAction):
                for name, p in a.choices.items():
                    full = f"{prefix} {name}"
                    lines = [ln for ln in block.splitlines()]
                    if not any(re.search(rf"^{re.escape(prefix)} [\w|]*\b{name}\b", ln) for ln in lines):
                        missing.append(full)
                    walk(p, full)
            elif a.option_strings and not isinstance(a, argparse._HelpAction):
                if not any(re.search(rf"{re.escape(o)}\b", block) for o in a.option_strings):
                    missing.append(f"{prefix} {a.option_strings[-1]}")
    walk(build_parser(), "auvbf")
    assert missing == []


def test_the_notebook_front_end_is_an_extra_the_readme_names():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    names = {re.split(r"[<>=\[]", r)[0] for r in extras["notebooks"]}
    assert {"jupyterlab", "nbconvert"} <= names
    install = next(ln for ln in (ROOT / "Makefile").read_text().splitlines() if "pip install" in ln and " -e " in ln)
    assert "notebooks" in install
    assert "jupyter lab examples/" in README and "jupyter nbconvert" in README and "`notebooks`" in README
    assert len(list((ROOT / "examples").glob("*.ipynb"))) == 6 and "six notebooks" in README


def test_the_license_is_an_spdx_string():
    """setuptools deprecates project.license as a table (it warned twice on every make demo)."""
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert meta["project"]["license"] == "MIT"
    assert any(r.replace(" ", "").startswith("setuptools>=77") for r in meta["build-system"]["requires"])
