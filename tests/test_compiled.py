"""The compiled model is the model (spec/model.md section 7).

The install compiles ``reference/model.py`` with mypyc; the explorer, the oracle and the
simulator then run the extension. Compiling must change no result, so these tests run the
source beside the extension and ask both the same questions: every choice of a state and
every successor, for drawn scenarios (mutants included), drawn runs and the oracle's
filtered choices.
"""

from __future__ import annotations

import dataclasses
import functools
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference
from model_check.strategies import runs, scenarios
from reference import model
from reference.scenario import Scenario

SOURCE = Path(reference.__file__).parent / "model.py"
COMPILED = not model.__file__.endswith(".py")  # type: ignore[union-attr]


@functools.cache
def _source() -> ModuleType:
    return reference.model_source("model_source_for_test")


needs_compiled = pytest.mark.skipif(not COMPILED, reason="this install runs the model's source")


@needs_compiled
@settings(max_examples=40, deadline=None)
@given(st.data())
def test_compiled_and_source_step_alike(data: st.DataObject) -> None:
    """Same choices in the same order and same successors, along drawn runs."""
    source = _source()
    sc: Scenario = data.draw(scenarios())
    sc = dataclasses.replace(sc, mutant=data.draw(st.sampled_from(["", *model.MUTANTS])))
    states = [model.initial(sc)] + [s for _, s in data.draw(runs(sc, max_ticks=20))]
    assert source.initial(sc) == states[0]
    for s in states:
        assert source.successors(sc, s) == model.successors(sc, s)
        assert source.is_terminal(s) == model.is_terminal(s)
        late = list(source.iter_choices(sc, s, lose_late=True))
        assert late == list(model.iter_choices(sc, s, lose_late=True))


@needs_compiled
def test_a_changed_source_runs_instead_of_its_old_build(tmp_path: Path) -> None:
    """An extension built from other text than the source beside it is not used."""
    package = tmp_path / "reference"
    package.mkdir()
    here = SOURCE.parent
    for f in here.iterdir():
        if f.is_file():
            (package / f.name).write_bytes(f.read_bytes())

    def loaded() -> subprocess.CompletedProcess[str]:
        probe = "import reference.model as m; print(m.__file__)"
        return subprocess.run(
            [sys.executable, "-W", "always", "-c", probe],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            check=True,
        )

    assert not loaded().stdout.strip().endswith("model.py")  # the copy as built: compiled
    (package / "model.py").write_text(SOURCE.read_text() + "\n# changed\n")
    run = loaded()
    assert run.stdout.strip().endswith("model.py")
    assert "has changed since it was compiled" in run.stderr
