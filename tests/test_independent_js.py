"""The proof on code not written with the reference (issue 4, section 7): an independent
JavaScript implementation, written from spec/ alone (tests/independent-js/README.md), runs
every standard scenario with several seeds, and the oracle judges each of its logs."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from model_check.conformance.oracle import conform
from model_check.engine import Bounds
from reference.formats.event_log import parse_log
from reference.scenario_yaml import load_scenario

from .conftest import STANDARD

ROOT = Path(__file__).resolve().parent.parent
RUN = ROOT / "tests" / "independent-js" / "run.js"
SEEDS = (1, 2, 3)
NODE = shutil.which("node")


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("path", STANDARD, ids=[p.stem for p in STANDARD])
def test_the_javascript_implementation_conforms(path: Path, seed: int) -> None:
    assert NODE is not None, "node is needed: the independent implementation is JavaScript"
    done = subprocess.run(
        [NODE, str(RUN), str(path), "--seed", str(seed)],
        capture_output=True,
        check=False,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr.decode(errors="replace")
    scenario = load_scenario(path)
    log = parse_log(done.stdout, scenario, f"{path.stem}.seed{seed}.jsonl")
    verdict = conform(scenario, log, Bounds(max_seconds=120))
    assert verdict.status == "conforms", verdict
