"""``help-alliance findings``: docs/findings.md and its figures, made from the checks, the
sweep and the experiment that back each claim (issue 15 section 7).

Every number in the page is computed here through the commands' own functions (the engine,
``model_check.sweep``, ``model_check.experiment``); none is written by hand, and the page holds
no timings, so the same code gives the same page.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path

from model_check import sweep
from model_check.bfs.check import PythonEngine
from model_check.commands import bounds
from model_check.engine import Findings, Status
from model_check.experiment import plots, runs, summary
from model_check.experiment.metrics import measure
from model_check.experiment.missions import TICKS
from model_check.properties import BY_NAME, CATALOGUE
from model_check.standard import ROOT, SCENARIOS, checked
from reference.model import VARIANTS
from reference.scenario import Scenario
from reference.scenario_yaml import load_scenario

RUNS = 200
SEED = 1
"""The experiment the page reports: ``help-alliance experiment --runs 200 --seed 1``."""
LAMBDA = sweep.Axis("lambda", tuple(range(4, 13)))
PSI = sweep.Axis("psi", tuple(range(7)))
MISSION = "mission-completes"
LITERAL = "parker-suppression"
"""The mutant that suppresses as D6 reads literally, without D29."""
WEAK_PAIR = "tests/scenarios/weak-pair.yaml"
"""The scenario of spec/properties.md 6.1."""
FIGURES = "findings"
"""The figures' folder, beside findings.md."""


def _scenario(name: str, variant: str = "help") -> tuple[str, Scenario]:
    file = f"spec/scenarios/{name}.yaml"
    return file, dataclasses.replace(load_scenario(ROOT / file), variant=variant)


def _check(scenario: Scenario, names: Sequence[str] | None = None) -> Findings:
    props = [BY_NAME[n] for n in names] if names else list(CATALOGUE)
    return PythonEngine().run(scenario, props, bounds(None, None, None, None))


def _verdicts(found: Findings) -> str:
    """``13 holds, 1 violated (mission-completes), 2 n/a``: a check's verdicts in one phrase."""
    counts: dict[str, list[str]] = {}
    for v in found.verdicts:
        counts.setdefault(str(v.status), []).append(v.prop.name)
    parts = []
    for status, props in counts.items():
        named = f" ({', '.join(props)})" if status == str(Status.VIOLATED) else ""
        parts.append(f"{len(props)} {status}{named}")
    return ", ".join(parts)


def lambda_boundary() -> tuple[sweep.Value, sweep.Value, list[sweep.Value]]:
    """The sweep of spec/sweep.md 7: the largest lambda with a violated cell, the smallest
    from which every valid cell holds, and the psi values the rules allowed there."""
    file, scenario = _scenario("two-robots-one-heavy")
    text = (ROOT / file).read_text(encoding="utf-8")
    result = sweep.sweep(
        file, text, scenario, (LAMBDA, PSI), (MISSION,), bounds(None, None, None, None), 1
    )
    statuses = {c.point: c.outcome(0).status for c in result.cells}
    violated = [lam for (lam, _), s in statuses.items() if s == str(Status.VIOLATED)]
    worst = max(violated)
    holds = min(
        lam
        for lam in LAMBDA.values
        if all(
            s in (str(Status.HOLDS), sweep.INVALID) for (x, _), s in statuses.items() if x >= lam
        )
    )
    psis = sorted({p for (_, p), s in statuses.items() if s != sweep.INVALID})
    return worst, holds, psis


def _cell(cells: Sequence[summary.Cell], condition: str, sl: str, metric: str, stat: str) -> str:
    for c in cells:
        if (c.condition, c.slice, c.metric, c.statistic) == (condition, sl, metric, stat):
            if math.isnan(c.estimate):
                return "-"
            if stat == "rate":
                return f"{c.estimate:.0%} [{c.low:.0%}, {c.high:.0%}] of {c.n}"
            return f"{c.estimate:.3g} [{c.low:.3g}, {c.high:.3g}]"
    return "-"


def build(out: Path) -> str:
    """Run every check, the sweep and the experiment; write the figures under ``out``; return
    the text of findings.md."""
    worst, holds, psis = lambda_boundary()
    two_heavy = _verdicts(_check(_scenario("two-robots-two-heavy")[1]))
    literal = dataclasses.replace(_scenario("two-robots-two-heavy")[1], mutant=LITERAL)
    [literal_found] = _check(literal, [MISSION]).verdicts
    weak = load_scenario(ROOT / WEAK_PAIR)
    weak_run = measure(weak, 1)
    (weak_verdict,) = _check(weak, [MISSION]).verdicts
    four_one = _verdicts(_check(_scenario("four-robots-one-heavy")[1]))
    replace = _verdicts(_check(_scenario("three-robots-partial-fault", "replace")[1]))
    [static] = _check(_scenario("two-robots-urgent-help", "static")[1], [MISSION]).verdicts
    conditions = list(VARIANTS)
    done = runs.experiment(SEED, RUNS, conditions)
    cells = summary.summarise(done, conditions, SEED)
    figures = out / FIGURES
    figures.mkdir(parents=True, exist_ok=True)
    plots.completion(figures / "completion.png", cells, conditions, TICKS)
    plots.makespans(figures / "makespan.png", done, conditions, TICKS)
    quick = [n for n in checked() if not n.endswith("-lossy")]
    times = {n: _check(_scenario(n)[1], [MISSION]).times for n in quick}

    def rate(c: str, sl: str) -> str:
        return _cell(cells, c, sl, "completed", "rate")

    lines = [
        "# Findings",
        "",
        "What exhaustive checking and the experiment say about the paper (Ghaderi & Ahmadabadi,",
        '"Helping Instead of Replacing"). Made by `help-alliance findings` (every number and',
        "figure here); each claim names the one command that reproduces it.",
        "",
        "## 1. Gaps in the paper's rules",
        "",
        "- **Two requesters of equal priority suppress each other** (D29, `spec/decisions.md`).",
        "  Read literally (activity suppression, D6), two robots that each wait for help with a",
        "  heavy box of equal priority suppress each other's request; nobody answers, both give",
        "  up at lambda in the same tick and start again the same way: a livelock the checker",
        "  found in `two-robots-two-heavy`. D29 fixes it: a waiting robot may help a lower id",
        "  (at once for its own box, after psi otherwise). With D29 the check gives",
        f"  {two_heavy}: `help-alliance check spec/scenarios/two-robots-two-heavy.yaml`. The",
        f"  mutant `{LITERAL}` (an active behaviour suppresses every other) comes closest to",
        f"  the literal reading; under it `{MISSION}` is {literal_found.status}:",
        f"  `help-alliance check spec/scenarios/two-robots-two-heavy.yaml --mutant {LITERAL}`.",
        "- **Two requesters of one box** (D26). Without weight information two robots pick one",
        "  box, both fail to move it and both request; the paper does not say who is helped. D26",
        "  helps only the lowest id (the explorer had found two pairs forming on one box with",
        f"  four robots and psi = 6). With D26 the check gives {four_one}:",
        "  `help-alliance check spec/scenarios/four-robots-one-heavy.yaml`.",
        "- **A pair too weak for its box never lets go** (`spec/properties.md` 6.1). No rule",
        "  reacts to a joint push that does not move (D14 covers only `try` and `push`): the",
        "  weak requester keeps being chosen, with the same partner, after every give-up at",
        "  lambda. In its scenario the box "
        + ("reaches the wall" if weak_run.completed else "is not at the wall")
        + f" after a run of {weak_run.ticks} ticks, with {weak_run.give_ups} give-ups at lambda:",
        f"  `help-alliance simulate {WEAK_PAIR} --seed 1`. The liveness properties exclude such",
        f"  runs through the assumption `able` (`{MISSION}` is {weak_verdict.status}:",
        f"  {weak_verdict.detail}): `help-alliance check {WEAK_PAIR}`. Closing the gap needs a",
        "  new rule.",
        "- **lambda shorter than a help set-up** (`spec/properties.md` 6.3). On",
        f"  `two-robots-one-heavy`, `mission-completes` is violated for every lambda <= {worst}",
        f"  and holds for every lambda >= {holds}, at every psi from {psis[0]} to {psis[-1]}"
        " the rules",
        "  allow (psi <= lambda): a requester that gives up before its helper is in `help-joint`",
        '  starts again in step with it. The paper leaves lambda to be "optimized for each',
        '  task"; this is its lower bound here:',
        f"  `help-alliance sweep spec/scenarios/two-robots-one-heavy.yaml --param"
        f" lambda={LAMBDA.values[0]}:{LAMBDA.values[-1]}"
        f" --param psi={PSI.values[0]}:{PSI.values[-1]} --property {MISSION}`.",
        "",
        "## 2. Effects of modelling choices",
        "",
        "Synchronous ticks (D1) make equal robots act in lockstep, so ties the paper never meets",
        "must be broken by the model; each tie-break is a choice, not the paper's.",
        "",
        "- **Lockstep ties.** D3 breaks a tie between behaviours crossing theta in one tick by",
        "  a key rotated by the robot's index (so equal robots start on different boxes); D10",
        "  lets psi yield only to a lower id (so two robots on one task do not both yield); D29",
        "  lets exactly one of two waiting requesters give way (by id).",
        "- **Cancellation** (D2). A box moves only under a valid push: two uncoordinated",
        "  pushers move nothing, so every tie the model does not break costs ticks. Ticks lost",
        "  to disturbance per mission in the experiment (section 3), median and 90th percentile",
        "  [95% bootstrap intervals]: "
        + "; ".join(
            f"{c} {_cell(cells, c, 'all', 'disturbed', 'median')},"
            f" {_cell(cells, c, 'all', 'disturbed', 'p90')}"
            for c in conditions
        )
        + ".",
        "- **Under `replace`** (Parker's ALLIANCE, `spec/variants.md` 2), which keeps Parker's",
        "  symmetric yield (D37), two idle teammates take over the faulty robot's box in the same",
        "  tick, disturb each other, yield together, forever. The check gives",
        f"  {replace}:",
        "  `help-alliance check --variant replace spec/scenarios/three-robots-partial-fault.yaml`.",
        "- **Under `static`** (`spec/variants.md` 3), two robots that select one box in the same",
        "  tick disturb each other, both take it for heavy, and both stop. Every standard",
        "  scenario has a heavy box or a fault, which stop `static` anyway, so none isolates this",
        "  artefact. In `two-robots-urgent-help` both robots select `b0` in one tick and wait",
        f"  forever (`{MISSION}` is {static.status}), but `b0` is heavy for each of them alone:",
        "  `help-alliance check --variant static spec/scenarios/two-robots-urgent-help.yaml`.",
        "",
        "## 3. The experiment",
        "",
        f"`help-alliance experiment --runs {RUNS} --seed {SEED}`: {RUNS} randomised missions"
        f" (`spec/experiment.md`), each run under {', '.join(conditions)} with the same",
        f"environment seed; completion within {TICKS} ticks with 95% Wilson intervals, medians",
        "with 95% bootstrap intervals.",
        "",
        "| condition | completed, all | some heavy | all heavy | partial fault |"
        " makespan median, partial fault | messages median, partial fault |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in conditions:
        lines.append(
            f"| {c} | {rate(c, 'all')} | {rate(c, 'heavy_share=some')}"
            f" | {rate(c, 'heavy_share=all')} | {rate(c, 'faults=partial')}"
            f" | {_cell(cells, c, 'faults=partial', 'makespan', 'median')}"
            f" | {_cell(cells, c, 'faults=partial', 'messages', 'median')} |"
        )
    lines += [
        "",
        "The whole table, as the command prints it:",
        "",
        "```",
        *summary.table(cells, conditions, TICKS)[1:],  # its first line is blank
        "```",
        "",
        f"![Completion by condition and slice]({FIGURES}/completion.png)",
        "",
        f"![Makespan distributions]({FIGURES}/makespan.png)",
        "",
        "### Worst-case guarantees against the experiment",
        "",
        "`help-alliance check` gives, when `mission-completes` holds, the exact best and worst",
        "mission time over every run (`spec/checking.md` 9), which no number of simulations",
        "gives: `help-alliance check` (the standard set) prints them for each scenario. The",
        "experiment's missions are random and differ from these scenarios, so each is set beside",
        "the experiment's missions of its team size under `help`.",
        "",
        "| scenario | robots | mission time, best to worst (ticks) |"
        " experiment, same team: median, 90th percentile |",
        "|---|---|---|---|",
    ]
    for name in quick:
        t = times[name]
        team = load_scenario(SCENARIOS / f"{name}.yaml").n
        sl = f"team={team}"
        median = _cell(cells, "help", sl, "makespan", "median")
        p90 = _cell(cells, "help", sl, "makespan", "p90")
        if t.mission is None:
            span = f"no guarantee ({t.reason})"
        else:
            longest = "unbounded" if t.mission.worst is None else str(t.mission.worst)
            best = str(t.mission.best)
            span = best if longest == best else f"{best} to {longest}"
        lines.append(f"| `{name}` | {team} | {span} | {median}, {p90} |")
    return "\n".join(lines) + "\n"


def write(out: Path) -> Path:
    """Make findings.md and its figures in ``out``."""
    text = build(out)
    path = out / "findings.md"
    path.write_text(text, encoding="utf-8")
    return path
