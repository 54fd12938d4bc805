"""The compiled model is the model (spec/model.md section 7).

The install compiles the package ``reference/model/`` with mypyc; the explorer, the oracle and
the simulator then run the extension. Compiling must change no result, so these tests run the
source beside the extension and ask both the same questions: every choice of a state and
every successor, for drawn scenarios (mutants and variants included), drawn runs and the oracle's
filtered choices. And the extension is used only while it was built from the sources beside
it, every one of them (``reference/compiled.py``).
"""

from __future__ import annotations

import dataclasses
import functools
import os
import shutil
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model_check.strategies import runs, scenarios
from reference import compiled, model
from reference.scenario import Scenario

SOURCE = compiled.MODEL
MODULES = sorted(p.stem for p in SOURCE.glob("*.py") if p.stem != "__init__")
COMPILED = not model.__file__.endswith(".py")  # type: ignore[union-attr]


@functools.cache
def _source() -> ModuleType:
    return compiled.model_source("model_source_for_test")


needs_compiled = pytest.mark.skipif(not COMPILED, reason="this install runs the model's source")


@needs_compiled
@settings(max_examples=40, deadline=None)
@given(st.data())
def test_compiled_and_source_step_alike(data: st.DataObject) -> None:
    """Same choices in the same order and same successors, along drawn runs."""
    source = _source()
    sc: Scenario = data.draw(scenarios())
    rules = [("", v) for v in model.VARIANTS] + [(m, "help") for m in model.MUTANTS]
    mutant, variant = data.draw(st.sampled_from(rules))
    sc = dataclasses.replace(sc, mutant=mutant, variant=variant)
    states = [model.initial(sc)] + [s for _, s in data.draw(runs(sc, max_ticks=20))]
    assert source.initial(sc) == states[0]
    for s in states:
        assert source.successors(sc, s) == model.successors(sc, s)
        assert source.is_terminal(s) == model.is_terminal(s)
        late = list(source.iter_choices(sc, s, lose_late=True))
        assert late == list(model.iter_choices(sc, s, lose_late=True))


def _loaded(cwd: Path, **env: str) -> subprocess.CompletedProcess[str]:
    """Where the package and each of its modules are imported from, in a fresh process."""
    probe = (
        "import importlib, reference.model as m; print(m.__file__); "
        f"[print(importlib.import_module('reference.model.' + n).__file__) for n in {MODULES!r}]"
    )
    return subprocess.run(
        [sys.executable, "-W", "always", "-c", probe],
        cwd=cwd,
        env={**os.environ, **env},
        capture_output=True,
        text=True,
        check=True,
    )


def _files(run: subprocess.CompletedProcess[str]) -> list[str]:
    files = run.stdout.split()
    assert len(files) == 1 + len(MODULES)
    return files


@needs_compiled
@pytest.mark.parametrize("changed", ["__init__", *MODULES])
def test_a_changed_source_runs_instead_of_its_old_build(tmp_path: Path, changed: str) -> None:
    """An extension built from other text than the sources beside it is not used: a change to
    any one file of the package runs every file of it as source."""
    package = tmp_path / "reference"
    shutil.copytree(SOURCE.parent, package, ignore=shutil.ignore_patterns("__pycache__"))
    assert not any(f.endswith(".py") for f in _files(_loaded(tmp_path)))  # as built: compiled
    edited = package / "model" / f"{changed}.py"
    edited.write_text(edited.read_text() + "\n# changed\n")
    run = _loaded(tmp_path)
    assert all(f.endswith(".py") for f in _files(run))
    assert "has changed since it was compiled" in run.stderr


@needs_compiled
def test_pure_runs_every_module_as_source(tmp_path: Path) -> None:
    """HELP_ALLIANCE_PURE=1 runs the sources, silently, though the build is current."""
    run = _loaded(tmp_path, HELP_ALLIANCE_PURE="1")
    assert all(f.endswith(".py") for f in _files(run))
    assert "changed" not in run.stderr
