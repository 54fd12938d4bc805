"""``simulate --plot``: each robot's motivations over one run, the figure ALLIANCE papers explain
themselves with (spec/simulation.md section 5).

Every value drawn is read from the run: a slot's motivation is the one the model's state holds
after each tick, and the marks come from what ``step`` reported (the factors of equation (1),
the messages broadcast) and from the states before and after. Nothing here computes a rule.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from model_check.figures import pyplot
from model_check.marks import activated, requests, resets
from reference.model import ACCEPT, IDLE, State, help_slot, slot_name
from reference.scenario import Scenario
from reference.simulate import Tick


@dataclass
class RobotSeries:
    """One robot's panel. ``m[s][t]``: slot ``s``'s motivation in the state at tick ``t``;
    ``active[t]``: the active slot at tick ``t``; each mark is ``(tick, slot, height)``."""

    name: str
    theta: int
    m: dict[int, list[int]]
    active: list[int] = field(default_factory=list)
    activations: list[tuple[int, int, int]] = field(default_factory=list)
    requests: list[tuple[int, int, int]] = field(default_factory=list)
    accepts: list[tuple[int, int, int]] = field(default_factory=list)
    resets: list[tuple[int, int, int]] = field(default_factory=list)
    crashed: int | None = None


class MotivationChart:
    """The series of a run, tick by tick, as ``simulate`` plays it."""

    def __init__(self, scenario: Scenario, start: State) -> None:
        self.scenario = scenario
        self.robots = [
            RobotSeries(robot.name, robot.params.theta, {s: [v] for s, v in enumerate(r.m)})
            for robot, r in zip(scenario.robots, start.robots, strict=True)
        ]
        for series, r in zip(self.robots, start.robots, strict=True):
            series.active.append(r.behaviour)

    def add(self, before: State, tick: Tick) -> None:
        """Record ``tick``, played from ``before``."""
        after = tick.state
        for i, series in enumerate(self.robots):
            r = after.robots[i]
            for s, v in enumerate(r.m):
                series.m[s].append(v)
            series.active.append(r.behaviour)
            if before.alive[i] and not after.alive[i]:
                series.crashed = tick.tick
            now = activated(before, after, i)
            if now is not None:
                series.activations.append((tick.tick, now, r.m[now]))
        for msg in requests(tick.sent):
            series = self.robots[msg.sender]
            s = msg.box  # the requester's own task, push(box)
            series.requests.append((tick.tick, s, series.m[s][-1]))
        for msg in tick.sent:
            if msg.kind == ACCEPT:
                series = self.robots[msg.sender]
                s = help_slot(self.scenario, msg.box, msg.a)
                series.accepts.append((tick.tick, s, series.m[s][-1]))
        for i, f in resets(tick.factors):
            self.robots[i].resets.append((tick.tick, f.slot, f.previous))

    def shown(self) -> list[int]:
        """The slots drawn: those some robot's motivation ever leaves 0 in, or some robot
        activates."""
        slots = {
            s
            for series in self.robots
            for s, values in series.m.items()
            if any(values) or s in series.active
        }
        return sorted(slots - {IDLE})


# What each mark is, as the legend says it: (legend, marker, size, face colour or None for the
# slot's). The symbols are the HTML report's (spec/report.md): ● activation, ▲ help request,
# ▼ reset.
MARKS = {
    "activations": ("activation", "o", 55, None),
    "requests": ("help request sent", "^", 55, "white"),
    "accepts": ("acceptance sent", "*", 150, None),
    "resets": ("impatience reset", "v", 60, "black"),
}


def draw(chart: MotivationChart, path: str | Path, title: str) -> dict[tuple[str, str], list[int]]:
    """Write the figure to ``path`` (PNG): one panel per robot on a shared time axis, each
    slot's motivation as a step line, theta dashed, the active behaviour as a band under the
    axis, and the marks of the run. Return each line as drawn: (robot, slot) -> values."""
    plt = pyplot()
    scenario = chart.scenario
    slots = chart.shown()
    colours = plt.get_cmap("tab10" if len(slots) <= 10 else "tab20")
    colour = {s: colours(k % colours.N) for k, s in enumerate(slots)}
    n = len(chart.robots)
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(9, 1.9 * n + 1.4), squeeze=False)
    ticks = len(chart.robots[0].active)
    drawn: dict[tuple[str, str], list[int]] = {}
    for ax, series in zip(axes[:, 0], chart.robots, strict=True):
        theta = series.theta
        band = -0.12 * theta
        for s in slots:
            values = series.m[s]
            if not any(values) and s not in series.active:
                continue
            [line] = ax.step(range(ticks), values, where="post", color=colour[s], lw=1.8)
            drawn[series.name, slot_name(scenario, s)] = [int(y) for y in line.get_ydata()]
        for t, s in enumerate(series.active):  # what the robot does, under the curves
            if s != IDLE:
                ax.fill_between([t, t + 1], band, 0, color=colour[s], lw=0, step="post")
        ax.axhline(theta, color="black", ls="--", lw=1)
        for key, (_, marker, size, face) in MARKS.items():
            for t, s, height in getattr(series, key):
                ax.scatter(
                    t,
                    height,
                    marker=marker,
                    s=size,
                    color=face or colour[s],
                    edgecolors="black",
                    linewidths=0.8,
                    zorder=3,
                )
        if series.crashed is not None:
            ax.axvspan(series.crashed, ticks, color="0.85", zorder=0)
        ax.set_ylim(band * 1.3, theta * 1.18)
        ax.set_yticks([band / 2, 0, theta], ["doing", "0", f"θ={theta}"])
        ax.set_ylabel(series.name, rotation=0, ha="right", va="center", fontsize=12)
        ax.grid(axis="x", color="0.9")
    axes[-1, 0].set_xlabel("tick")
    axes[-1, 0].set_xlim(0, ticks)
    handles = [plt.Line2D([], [], color=colour[s], lw=2.5) for s in slots]
    labels = [slot_name(scenario, s) for s in slots]
    for name, marker, size, face in MARKS.values():
        handles.append(
            plt.Line2D(
                [],
                [],
                ls="",
                marker=marker,
                markersize=size**0.5,
                markerfacecolor=face or "0.6",
                markeredgecolor="black",
            )
        )
        labels.append(name)
    handles.append(plt.Line2D([], [], color="black", ls="--"))
    labels.append("threshold θ")
    if any(series.crashed is not None for series in chart.robots):
        handles.append(plt.Rectangle((0, 0), 1, 1, fc="0.85"))
        labels.append("crashed")
    fig.legend(handles, labels, loc="upper center", ncol=4, frameon=False, fontsize=9)
    fig.suptitle(title, y=0.005, va="bottom", fontsize=10)
    rows = -(-len(labels) // 4)
    fig.tight_layout(rect=(0, 0.03, 1, 1 - 0.05 * rows * 3 / (1.9 * n + 1.4)))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return drawn
