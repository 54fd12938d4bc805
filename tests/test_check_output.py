"""What ``check`` prints (issue 16 section 4; spec/checking.md section 2.5): ``--json`` as a
versioned object that spec/check-output.schema.json describes, the verdict matrix under the
properties' names, verdict lines only for what does not plainly hold unless ``--verbose``, and
notes filled without breaking a name."""

from __future__ import annotations

import json
import re
from pathlib import Path

import jsonschema
import pytest

from model_check import render
from model_check.properties import CATALOGUE
from model_check.standard import ROOT, SCENARIOS

from .conftest import cli

SCHEMA = json.loads((ROOT / "spec" / "check-output.schema.json").read_text(encoding="utf-8"))
TWO = str(SCENARIOS / "two-robots-one-heavy.yaml")
THREE = str(SCENARIOS / "three-robots-one-heavy.yaml")
CRASH = str(SCENARIOS / "two-robots-one-heavy-crash.yaml")


@pytest.mark.parametrize(
    "args",
    [
        (TWO, CRASH, "--mutant", "solo-heavy"),  # violations, n/a, vacuous holds
        (THREE, "--max-states", "50", "--max-seconds", "600"),  # unknown, with its depths
        (THREE, "--mutant", "no-arbitration", "--simulate", "4", "--seed", "3"),
        (TWO, "--property", "mission-completes", "no-deadlock"),
    ],
    ids=["violations", "bounded", "simulation", "some-properties"],
)
def test_json_is_what_its_schema_says(tmp_path: Path, args: tuple[str, ...]) -> None:
    """spec/checking.md 2.5: real --json output validates against
    spec/check-output.schema.json, the schema the spec documents."""
    done = cli("check", *args, "--json", "--out", str(tmp_path))
    assert done.returncode in (0, 1, 2), done.stderr
    data = json.loads(done.stdout)
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    jsonschema.validate(data, SCHEMA, cls=jsonschema.Draft202012Validator)
    assert (data["format"], data["version"]) == (render.CHECK_FORMAT, render.CHECK_VERSION)
    names = [s["scenario"] for s in data["scenarios"]]
    assert {v["scenario"] for v in data["verdicts"]} == set(names)


def test_json_says_the_run_once_with_its_bound_and_depth(tmp_path: Path) -> None:
    """Issue 16 section 4: a format version, the run's fields once, then the verdicts; the
    bound as a field, mutant null for the model, and the depth reached."""
    done = cli("check", THREE, "--max-states", "50", "--json", "--out", str(tmp_path))
    data = json.loads(done.stdout)
    assert data["engine"] == "python"
    assert data["bounds"]["max_states"] == 50
    assert data["bounds"]["max_depth"] is None
    (search,) = data["scenarios"]
    assert (search["mutant"], search["depth"], search["stopped"]) == (None, 9, "max-states")
    assert all("states" not in v and "mutant" not in v for v in data["verdicts"])
    assert len(data["verdicts"]) == len(CATALOGUE)


def test_only_what_does_not_plainly_hold_gets_a_line_unless_verbose(tmp_path: Path) -> None:
    """Issue 16 section 4: the per-property rows only with --verbose or for non-holds."""
    args = ("check", TWO, "--mutant", "solo-heavy", "--quiet", "--out", str(tmp_path))
    short, verbose = cli(*args), cli(*args, "--verbose")
    above = short.stdout.split("\nverdicts (")[0].splitlines()
    rows = [x.split()[0] for x in above if x.startswith("  ") and not x.startswith("    ")]
    assert rows == ["heavy-box-never-moves-alone", "priority-preemption-possible", "and"]
    assert above[-1] == f"  and {len(CATALOGUE) - 2} more hold (--verbose lists them)"
    every = verbose.stdout.split("\nverdicts (")[0].splitlines()
    named = [x.split()[0] for x in every if x.startswith("  ") and not x.startswith("    ")]
    assert named == [p.name for p in CATALOGUE]


def test_the_matrix_names_its_columns(tmp_path: Path) -> None:
    """Issue 16 section 4: the summary matrix with property names, not numbered columns and
    a legend: each column's mark stands under the name of its property."""
    done = cli("check", TWO, CRASH, "--mutant", "solo-heavy", "--quiet", "--out", str(tmp_path))
    table = done.stdout.split("\nverdicts (")[1].splitlines()
    stair = [x for x in table if re.fullmatch(r" +(\| )*[a-z-]+", x)]
    assert [x.split()[-1] for x in stair] == [p.name for p in CATALOGUE]
    row = next(x for x in table if x.startswith("  two-robots-one-heavy-crash "))
    for n, line in enumerate(stair):
        column = line.index(CATALOGUE[n].name)
        mark = row[column]
        assert mark in "+~X?-o."
        assert all(line[column - 2 * k] == "|" for k in range(1, n + 1))
    marks = {p.name: row[stair[n].index(p.name)] for n, p in enumerate(CATALOGUE)}
    assert marks["heavy-box-never-moves-alone"] == "X"
    assert marks["joint-push-held"] == "-"  # a robot may crash
    assert not any(x.split()[0].isdigit() for x in table if x.strip())


def test_the_standard_set_note_breaks_between_names(monkeypatch: pytest.MonkeyPatch) -> None:
    """Issue 16 section 4: the "left out" note is filled to the terminal's width (at most 100
    columns), never inside a phrase or a name: every scenario name is whole on one line."""
    names = ["three-robots-one-heavy-lossy", "four-robots-two-heavy-lossy", "x-lossy"]
    for columns in (40, 72, 200):
        monkeypatch.setenv("COLUMNS", str(columns))
        lines = render.standard_set(11, names)
        assert all(len(x) <= min(columns, 100) for x in lines)
        assert sum(" ".join(lines).count(n) for n in names) == 3
        assert all(not x.endswith("-") for x in lines)
        if columns >= 72:  # wide enough for the phrase: it is never broken
            phrase = "left out (millions of states, name them to check them under bounds):"
            assert any(phrase in x for x in lines)
    assert " ".join(render.standard_set(11, names)).startswith(
        "the standard set: 11 scenarios; left out (millions of states, name them to check them"
    )
