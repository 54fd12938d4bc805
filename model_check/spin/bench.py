"""``help-alliance bench --engine spin``: one rung searched by SPIN (README, "Benchmark").

A rung is the twin of its scenario, compiled (``spin -a``, the C compiler at -O2) and searched
once by pan, judging nothing (no check, no end states): the graph alone, as the Python rung
explores it. The seconds run from the twin to pan's last word, compiling included, since that
is what a verdict costs; bytes per state are pan's own figure for its state store.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from model_check.spin.engine import DEPTHS, SAFETY
from model_check.spin.run import Build, run_pan, tools
from reference.scenario import Scenario

HASH_BITS = 26  # 512 MiB of slots: the larger rungs have tens of millions of states


def measure(scenario: Scenario, seconds: float) -> tuple[str, int, int, float, float, float]:
    """(status, states, transitions, seconds, peak MiB, bytes per state) of one search."""
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="help-alliance-bench-") as folder:
        build = Build(scenario, Path(folder), tools(), "-O2")
        verifier = build.verifier(SAFETY)
        left = max(1.0, seconds - (time.monotonic() - started))
        args = [f"-m{DEPTHS[-1]}", "-n", "-E", f"-w{HASH_BITS}"]
        result = run_pan(verifier, args, 0, left)
    if result.interrupted:
        raise KeyboardInterrupt
    states = max(0, result.stored - 1)
    per_state = result.states_mib * 2**20 / states if states else 0.0
    return (
        result.stopped or "exhaustive",
        states,
        max(0, result.stored + result.matched - 2),
        time.monotonic() - started,
        result.memory_mib,
        per_state,
    )
