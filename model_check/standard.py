"""The standard set: where the repository keeps scenarios and traces, which scenarios ``check``
explores by default, and what is pinned about them (``spec/scenarios/standard.json``).

The pins are tripwires, as Stateright's tests pin state counts: the distinct states,
transitions and depth of every standard scenario the explorer finishes (and of every mutant on
a few small ones), and the SHA-256 of what ``simulate`` writes and prints for seeds 1 to 3. A
change of rule that moves one of them is a change of behaviour: ``python -m
model_check.standard --pin`` rewrites them, and the diff of the data file says what moved.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import io
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

from reference.errors import InputError

ROOT = Path(__file__).resolve().parent.parent
"""The repository: scenario files under it are named relative to it in traces."""
SCENARIOS = ROOT / "spec" / "scenarios"
TRACES = ROOT / "traces"
DEFAULT_SCENARIO = SCENARIOS / "three-robots-one-heavy.yaml"
DATA = SCENARIOS / "standard.json"
SEEDS = (1, 2, 3)


@functools.cache
def _data() -> dict[str, Any]:
    # Read when asked for, not at import: an install outside the repository has no spec/,
    # and only ``check`` without scenarios and the tests need the set.
    try:
        data: dict[str, Any] = json.loads(DATA.read_text(encoding="utf-8"))
    except OSError as e:
        raise InputError(
            f"{DATA}: cannot read the standard set ({e.strerror}): expected the repository's"
            " spec/ beside the installed package; name the scenarios to check"
        ) from None
    return data


def checked() -> tuple[str, ...]:
    """The standard scenarios ``check`` explores by default: every one whose state space this
    explorer covers exhaustively in seconds. The three- and four-robot ``-lossy`` scenarios
    have millions of states (per-receiver delays multiply); name them to check them under
    bounds."""
    return tuple(_data()["checked"])


def pinned() -> dict[str, Any]:
    return dict(_data()["pinned"])


def state_space(scenario_name: str, mutant: str = "") -> dict[str, int] | None:
    """States, transitions and depth of the whole graph (None past ``MUTANT_STATES``)."""
    from model_check.bfs.explore import explore
    from model_check.engine import Bounds
    from reference.scenario_yaml import load_scenario

    scenario = load_scenario(str(SCENARIOS / f"{scenario_name}.yaml"))
    bounds = Bounds(max_states=MUTANT_STATES) if mutant else Bounds()
    graph = explore(dataclasses.replace(scenario, mutant=mutant), bounds)
    if not graph.complete:
        return None
    return {"states": graph.states, "transitions": graph.transitions, "depth": graph.max_depth}


MUTANT_STATES = 50_000
"""A mutant's graph is pinned only when it has fewer states (no-saturation and late-delivery
grow some past any bound a test can afford)."""
MUTANT_SCENARIOS = (
    "two-robots-one-heavy",
    "three-robots-one-heavy",
    "two-robots-one-heavy-crash",
    "three-robots-priority-crash",
)


def simulate_digests(scenario_name: str, seed: int) -> dict[str, str]:
    """SHA-256 of the trace, the event log and the timeline of ``simulate`` for one seed."""
    from model_check.cli import main

    with tempfile.TemporaryDirectory() as folder:
        trace, log = Path(folder) / "t.itf.json", Path(folder) / "t.jsonl"
        shown = io.StringIO()
        file = (SCENARIOS / f"{scenario_name}.yaml").relative_to(ROOT).as_posix()
        with contextlib.redirect_stdout(shown):
            main(
                [
                    "simulate",
                    str(ROOT / file),
                    "--seed",
                    str(seed),
                    "--out",
                    str(trace),
                    "--log",
                    str(log),
                ]
            )
        # The timeline names the scenario by its path: the checkout's folder is left out of
        # the digest, as the temporary files are, so the pins hold in every checkout.
        timeline = shown.getvalue().replace(str(trace), "TRACE").replace(str(log), "LOG")
        timeline = timeline.replace(str(ROOT), "ROOT")
        return {
            "trace": hashlib.sha256(trace.read_bytes()).hexdigest(),
            "log": hashlib.sha256(log.read_bytes()).hexdigest(),
            "timeline": hashlib.sha256(timeline.encode()).hexdigest(),
        }


def pins() -> dict[str, Any]:
    """Every pin, computed afresh."""
    from reference.model import MUTANTS

    mutants: dict[str, dict[str, Any]] = {}
    for name in MUTANT_SCENARIOS:
        spaces = {m: state_space(name, m) for m in MUTANTS}
        mutants[name] = {m: space for m, space in spaces.items() if space is not None}
    return {
        "state_spaces": {name: state_space(name) for name in checked()},
        "mutant_state_spaces": mutants,
        "simulate_sha256": {
            p.stem: {str(seed): simulate_digests(p.stem, seed) for seed in SEEDS}
            for p in sorted(SCENARIOS.glob("*.yaml"))
        },
    }


def main(argv: list[str]) -> int:
    if argv != ["--pin"]:
        print("usage: python -m model_check.standard --pin", file=sys.stderr)
        return 2
    data = {"checked": list(checked()), "pinned": pins()}
    DATA.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    print(f"{DATA}: pinned")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
