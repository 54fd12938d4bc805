"""Traces as ITF JSON, the Informal Trace Format of Apalache and Quint (spec/trace-format.md).

A trace is the sequence of states of one run with, in each state's ``#meta``, the choice of
the environment that led to it. Every field of :class:`reference.model.State` is written, so
:func:`state_from_itf` rebuilds the exact state and a trace can be replayed through ``step``.
Labels that only help a reader (``doing``, ``phase``, box names) are derived and ignored when
reading back.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from reference.model import (
    MESSAGE_KINDS,
    PHASES,
    Choice,
    Copy,
    Message,
    RobotState,
    State,
    slot_name,
)
from reference.scenario import Scenario

FORMAT = "ITF"
FORMAT_DESCRIPTION = "https://apalache-mc.org/docs/adr/015adr-trace.html"
VARS = ["tick", "robots", "boxes", "channel", "losses_left", "fired", "clock"]

_ROBOT_FIELDS = RobotState._fields


def state_to_itf(scenario: Scenario, state: State, tick: int) -> dict[str, Any]:
    robots: dict[str, Any] = {}
    for i, r in enumerate(state.robots):
        rec: dict[str, Any] = {
            "alive": bool(state.alive[i]),
            "strength": state.strength[i],
            "doing": slot_name(scenario, r.behaviour),
            "phase_name": PHASES[r.phase],
        }
        for name in _ROBOT_FIELDS:
            value = getattr(r, name)
            rec[name] = list(value) if isinstance(value, tuple) else value
        robots[scenario.robots[i].name] = rec
    boxes = {b.name: {"remaining": state.remaining[j]} for j, b in enumerate(scenario.boxes)}
    channel = [
        {
            "receiver": c.receiver,
            "kind": MESSAGE_KINDS[c.msg.kind],
            "sender": c.msg.sender,
            "box": c.msg.box,
            "a": c.msg.a,
            "b": c.msg.b,
            "age": c.age,
        }
        for c in state.channel
    ]
    return {
        "tick": tick,
        "robots": robots,
        "boxes": boxes,
        "channel": channel,
        "losses_left": state.losses_left,
        "fired": list(state.fired),
        "clock": state.clock,
    }


def state_from_itf(scenario: Scenario, value: dict[str, Any]) -> State:
    """The inverse of :func:`state_to_itf` (raises KeyError/TypeError/ValueError if malformed)."""
    robots, alive, strength = [], [], []
    for r in scenario.robots:
        rec = value["robots"][r.name]
        alive.append(int(bool(rec["alive"])))
        strength.append(int(rec["strength"]))
        fields: dict[str, Any] = {}
        for name in _ROBOT_FIELDS:
            v = rec[name]
            fields[name] = tuple(int(x) for x in v) if isinstance(v, list) else int(v)
        robots.append(RobotState(**fields))
    channel = tuple(
        Copy(
            int(c["receiver"]),
            Message(
                MESSAGE_KINDS.index(c["kind"]),
                int(c["sender"]),
                int(c["box"]),
                int(c["a"]),
                int(c["b"]),
            ),
            int(c["age"]),
        )
        for c in value["channel"]
    )
    return State(
        robots=tuple(robots),
        remaining=tuple(int(value["boxes"][b.name]["remaining"]) for b in scenario.boxes),
        strength=tuple(strength),
        alive=tuple(alive),
        fired=tuple(int(x) for x in value["fired"]),
        channel=channel,
        losses_left=int(value["losses_left"]),
        clock=int(value["clock"]),
    )


def choice_to_itf(choice: Choice) -> dict[str, list[int]]:
    return {name: list(getattr(choice, name)) for name in Choice._fields}


def choice_from_itf(value: dict[str, list[int]]) -> Choice:
    return Choice(*(tuple(int(x) for x in value[name]) for name in Choice._fields))


def trace_to_itf(
    scenario: Scenario,
    states: list[State],
    steps: list[Choice],
    source: str,
    loop: int | None = None,
) -> dict[str, Any]:
    """An ITF trace: ``states[0]`` is the initial state, ``steps[t-1]`` led to ``states[t]``."""
    if len(steps) != len(states) - 1:
        raise ValueError("a trace needs one choice per step")
    itf_states = []
    for t, state in enumerate(states):
        value = state_to_itf(scenario, state, t)
        meta: dict[str, Any] = {"index": t}
        if t == 0:
            meta["step"] = "init"
        else:
            meta["step"] = "tick"
            meta["choice"] = choice_to_itf(steps[t - 1])
        itf_states.append({"#meta": meta, **value})
    trace: dict[str, Any] = {
        "#meta": {
            "format": FORMAT,
            "format-description": FORMAT_DESCRIPTION,
            "source": source,
            "scenario": scenario.name,
        },
        "vars": VARS,
        "states": itf_states,
    }
    if loop is not None:
        trace["loop"] = loop
    return trace


def write_json(path: str | os.PathLike[str], value: Any) -> None:
    """Write ``value`` as JSON all at once: a reader never sees half a file."""
    write_text(path, json.dumps(value, indent=1, sort_keys=False) + "\n")


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` all at once (a temporary file renamed into place).

    A target that exists and is not a regular file (``/dev/null``, a pipe) is written into,
    never replaced. An error names the target, not the temporary file."""
    target = Path(path)
    if target.exists() and not target.is_file():
        with open(target, "w", encoding="utf-8") as f:
            f.write(text)
        return
    try:
        fd, tmp = tempfile.mkstemp(dir=target.parent or Path("."), prefix=f".{target.name}.")
    except OSError as e:
        raise OSError(e.errno, e.strerror, str(target)) from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # as open() would have made it, not mkstemp's 0600
        os.replace(tmp, target)
    except BaseException as e:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(e, OSError):
            raise OSError(e.errno, e.strerror, str(target)) from None
        raise
