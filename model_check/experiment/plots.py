"""The experiment's figures (issue 15 section 4; spec/experiment.md section 5.2), drawn through
``model_check.figures.pyplot``: completion by condition and slice with intervals, and the
distribution of makespans as the share of missions complete by each tick."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from model_check.experiment.runs import Run
from model_check.experiment.summary import SLICES, Cell, Slice
from model_check.figures import pyplot

COLOURS = ("#0072B2", "#D55E00", "#7F7F7F", "#009E73", "#CC79A7", "#E69F00")
"""Per condition, in the order given (Okabe-Ito, told apart without colour by the markers)."""
MARKERS = ("o", "s", "^", "D", "v", "P")
DASHES = ("-", "--", ":", "-.")
"""Per condition: curves that coincide stay apart."""
LABELS = {
    "all": "all",
    "faults=none": "no fault",
    "faults=partial": "partial\nfault",
    "faults=crash": "crash",
    "heavy_share=none": "no heavy\nbox",
    "heavy_share=some": "some\nheavy",
    "heavy_share=all": "all boxes\nheavy",
    "team=2": "2 robots",
    "team=3": "3 robots",
    "team=4": "4 robots",
}
"""How each slice is named under its column."""
DPI = 110


def completion(path: Path, cells: Sequence[Cell], conditions: Sequence[str], ticks: int) -> None:
    """Completion rate per slice and condition, with 95% Wilson intervals."""
    plt = pyplot()
    at = {
        (c.condition, c.slice): c
        for c in cells
        if c.metric == "completed" and c.statistic == "rate"
    }
    slices = [s.name for s in SLICES if (conditions[0], s.name) in at]
    fig, ax = plt.subplots(figsize=(11, 4.8))
    width = 0.7 / len(conditions)
    for k, c in enumerate(conditions):
        x = np.arange(len(slices)) + (k - (len(conditions) - 1) / 2) * width
        y = np.array([at[c, s].estimate for s in slices]) * 100
        low = np.array([at[c, s].low for s in slices]) * 100
        high = np.array([at[c, s].high for s in slices]) * 100
        ax.errorbar(
            x,
            y,
            yerr=np.maximum([y - low, high - y], 0),  # Wilson's high is 1e-16 below 100%
            linestyle="none",
            marker=MARKERS[k % len(MARKERS)],
            ms=8,
            capsize=4,
            elinewidth=1.5,
            color=COLOURS[k % len(COLOURS)],
            label=c,
        )
    groups = [s.split("=")[0] for s in slices]  # all | faults | heavy share | team
    for k in range(1, len(slices)):
        if groups[k] != groups[k - 1]:
            ax.axvline(k - 0.5, color="#cccccc", lw=1)
    ax.set_xticks(range(len(slices)))
    ax.set_xticklabels([f"{LABELS[s]}\nn={at[conditions[0], s].n}" for s in slices])
    ax.set_xlim(-0.5, len(slices) - 0.5)
    ax.set_ylim(-3, 103)
    ax.set_ylabel(f"missions completed within {ticks} ticks (%)")
    ax.set_title("Completion by condition and slice (95% Wilson intervals)")
    ax.grid(axis="y", color="#eeeeee")
    ax.set_axisbelow(True)
    ax.legend(title="condition", loc="upper left", bbox_to_anchor=(1.01, 1))
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


PANELS = (
    "all",
    "faults=none",
    "faults=partial",
    "faults=crash",
    "heavy_share=none",
    "heavy_share=all",
)


def makespans(path: Path, runs: Sequence[Run], conditions: Sequence[str], ticks: int) -> None:
    """Per panel (a slice), the share of missions complete by each tick, per condition: the
    distribution of makespans, whose plateau is the completion rate."""
    plt = pyplot()
    by_name: dict[str, Slice] = {s.name: s for s in SLICES}
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), sharex=True, sharey=True)
    t = np.arange(ticks + 1)
    for ax, name in zip(axes.flat, PANELS, strict=True):
        chosen = [r for r in runs if by_name[name].holds(r.mission)]
        if not chosen:  # a flat line at 0% would say every mission failed
            ax.text(
                0.5,
                0.5,
                "no missions",
                ha="center",
                va="center",
                transform=ax.transAxes,
                color="#7f7f7f",
            )
        for k, c in enumerate(conditions if chosen else ()):
            spans = np.array(
                [
                    r.metrics.makespan
                    for r in chosen
                    if r.condition == c and r.metrics.makespan is not None
                ],
                dtype=float,
            )
            total = sum(r.condition == c for r in chosen)
            share = np.searchsorted(np.sort(spans), t, side="right") / max(total, 1) * 100
            colour = COLOURS[k % len(COLOURS)]
            ax.step(t, share, where="post", lw=2, ls=DASHES[k % len(DASHES)], color=colour, label=c)
            ax.plot(
                [t[-1]], [share[-1]], MARKERS[k % len(MARKERS)], ms=8, clip_on=False, color=colour
            )
        missions = sum(r.condition == conditions[0] for r in chosen)
        ax.set_title(f"{LABELS[name].replace(chr(10), ' ')} (n={missions})")
        ax.grid(color="#eeeeee")
        ax.set_ylim(-3, 103)
        ax.set_xlim(0, ticks)
    for ax in axes[1]:
        ax.set_xlabel("tick")
    for ax in axes[:, 0]:
        ax.set_ylabel("missions complete (%)")
    handles, names = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, names, title="condition", loc="upper right", ncol=len(conditions))
    fig.suptitle(
        "Makespan: missions complete by each tick (the plateau is the completion rate)",
        x=0.01,
        ha="left",
    )
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
