"""Randomised box-pushing missions (spec/experiment.md section 1).

Mission ``i`` of seed ``S`` is drawn from its own generator, ``numpy.random.default_rng([S,
i])``, so it is the same mission whatever else is drawn, in whatever order, on whatever
worker. Each draw is one line of the spec's table, in the table's order.
"""

from __future__ import annotations

from typing import Final

import numpy as np

from reference.scenario import Box, Channel, Fault, Robot, Scenario, Simulation, validate

TICKS: Final = 200
"""The tick budget of every mission (spec/experiment.md section 1)."""
FAULT_WINDOW: Final = (1, 20)
"""The window of a mission's fault: it fires at a uniform tick of it (spec/simulation.md 2)."""
LOSS_PROBABILITY: Final = 0.1
FAULT_KINDS: Final = ("none", "partial", "crash")


def mission(seed: int, i: int) -> tuple[Scenario, int]:
    """Mission ``i`` of ``seed``, and the seed its simulation runs with."""
    rng = np.random.default_rng([seed, i])
    n = int(rng.integers(2, 5))
    m = int(rng.integers(1, 4))
    strengths = [int(s) for s in rng.integers(2, 4, size=n)]
    heavy = int(rng.integers(0, m + 1))
    is_heavy = rng.permutation([True] * heavy + [False] * (m - heavy))
    s1, s2 = sorted(strengths, reverse=True)[:2]
    boxes = []
    for j in range(m):
        weight = int(rng.integers(s1 + 1, s1 + s2 + 1) if is_heavy[j] else rng.integers(1, s1 + 1))
        distance = int(rng.integers(2, 6))
        lo = int(rng.integers(1, 4))
        hi = lo + int(rng.integers(0, 3))
        boxes.append(Box(f"b{j}", weight, distance, (lo, hi)))
    kind = FAULT_KINDS[int(rng.integers(0, 3))]
    faults: tuple[Fault, ...] = ()
    if kind != "none":
        r = int(rng.integers(0, n))
        left = int(rng.integers(1, strengths[r])) if kind == "partial" else 0
        faults = (Fault(r, kind, left, FAULT_WINDOW, False),)
    delay_max = int(rng.integers(0, 3))
    loss_budget = int(rng.integers(0, 3))
    sim_seed = int(rng.integers(0, 2**31))
    scenario = Scenario(
        name=f"mission-{i}",
        robots=tuple(Robot(f"r{k}", s) for k, s in enumerate(strengths)),
        boxes=tuple(boxes),
        channel=Channel(0, delay_max, loss_budget),
        faults=faults,
        simulation=Simulation(TICKS, LOSS_PROBABILITY),
        description=f"experiment mission {i} of seed {seed} (spec/experiment.md section 1)",
        source=f"<experiment seed {seed} mission {i}>",
    )
    return validate(scenario), sim_seed
