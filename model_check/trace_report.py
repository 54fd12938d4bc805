"""``help-alliance report``: one ITF trace as one self-contained HTML page (spec/report.md).

The trace is read by the ITF reader and confirmed step by step by ``confirm``, as ``replay``
does; each step is then run again through the reference's ``step`` with a record of the
factors and of the broadcasts, so every arrow, band, curve and factor on the page is the
model's own. Nothing here decides a rule. The page has no script, font or image from
elsewhere: inline SVG, inline CSS, and a few lines of script that write any error of the
page into the page.
"""

from __future__ import annotations

import html
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from model_check.counterexample import TraceError, confirm, load_trace, read_run
from model_check.culprits import Breach, breach, describe
from model_check.marks import activated, requests, resets
from model_check.properties import BY_NAME, Property
from reference.formats.itf import state_to_itf
from reference.model import (
    IDLE,
    MESSAGE_KINDS,
    NONE,
    PHASES,
    Acquiescence,
    ActivitySuppression,
    Choice,
    Factors,
    HelpRequest,
    Impatience,
    ImpatienceReset,
    Message,
    SensoryFeedback,
    State,
    slot_name,
    step,
)
from reference.scenario import Scenario
from reference.timeline import describe_message


@dataclass(frozen=True)
class Delivery:
    """A copy's fate: delivered (``lost`` False) or lost at ``tick``, broadcast at ``sent``."""

    receiver: int
    msg: Message
    sent: int
    tick: int
    lost: bool


@dataclass(frozen=True)
class Step:
    """Tick ``tick``: from ``before`` under ``choice`` to ``after``, as the reference runs it."""

    tick: int
    before: State
    choice: Choice
    after: State
    factors: list[tuple[int, Factors]]
    sent: list[Message]


@dataclass(frozen=True)
class Page:
    """Everything the page shows, read from the trace and run through the reference."""

    path: str
    scenario: Scenario
    meta: dict[str, Any]
    states: list[State]  # states[t] at tick t; with a lasso, one more: the state looped to
    steps: list[Step]
    loop: int | None
    prop: Property | None
    breach: Breach | None

    @property
    def last(self) -> int:
        return len(self.states) - 1


def read_page(path: str, scenario_file: str | None = None) -> Page:
    """The page of the trace at ``path``, once ``confirm`` has confirmed every step; a trace
    it rejects is a ``TraceError`` (exit 2), saying where it leaves the model."""
    scenario, data = load_trace(path, scenario_file)
    return page_of(scenario, data, path)


def page_of(scenario: Scenario, data: dict[str, Any], path: str) -> Page:
    """The page of the trace ``data`` (as :func:`load_trace` reads it) of ``scenario``."""
    problems = confirm(scenario, data, path)
    if problems:
        raise TraceError(f"{path}: replay rejects it: {problems[0].message}")
    run = read_run(scenario, data, path)
    choices = list(run.steps) + ([run.back] if run.back is not None else [])
    states = list(run.states)
    steps = []
    for t, choice in enumerate(choices, 1):
        factors: list[tuple[int, Factors]] = []
        sent: list[Message] = []
        after = step(scenario, states[t - 1], choice, factors, sent=sent)
        if t == len(states):  # the step that closes the lasso reaches states[loop] again
            states.append(after)
        steps.append(Step(t, states[t - 1], choice, after, factors, sent))
    meta = data.get("#meta", {})
    prop = BY_NAME.get(str(meta.get("property")))
    found = None
    if prop is not None:
        found = breach(scenario, prop, run.states, run.steps, run.loop)
    return Page(path, scenario, meta, states, steps, run.loop, prop, found)


def deliveries(page: Page) -> list[Delivery]:
    """Every copy delivered or lost along the run, with the tick it was broadcast at: a copy
    of age a in the state before tick t was broadcast at tick t - 1 - a (spec/world.md 4)."""
    out = []
    for s in page.steps:
        for fate, indices in ((False, s.choice.deliver), (True, s.choice.lose)):
            for k in indices:
                c = s.before.channel[k]
                out.append(Delivery(c.receiver, c.msg, s.tick - 1 - c.age, s.tick, fate))
    return out


# --- words -----------------------------------------------------------------------------------
def _reason_names(cls: type) -> dict[int, str]:
    return {v: k.lower().replace("_", " ") for k, v in vars(cls).items() if k.isupper()}


REASONS = (
    ("impatience", _reason_names(Impatience)),
    ("sensory feedback", _reason_names(SensoryFeedback)),
    ("suppression", _reason_names(ActivitySuppression)),
    ("reset", _reason_names(ImpatienceReset)),
    ("help request", _reason_names(HelpRequest)),
    ("acquiescence", _reason_names(Acquiescence)),
)
"""Each factor's reason codes in words, from the reference's own namespaces."""


def culprit_text(page: Page) -> str:
    """The culprits in one sentence: which robots, which box, which message."""
    return describe(page.scenario, page.prop, page.breach, page.states, page.loop)


# --- the page --------------------------------------------------------------------------------
STYLE = """
body{font:14px/1.4 system-ui,sans-serif;margin:1.5em;color:#222;max-width:1400px}
h1{font-size:1.4em;margin:.2em 0} h2{font-size:1.15em;margin-top:1.6em}
.verdict{font-weight:bold} .violated{color:#b00} .confirmed{color:#070}
.culprits{background:#fee;border-left:4px solid #b00;padding:.4em .8em;margin:.6em 0}
dl{display:grid;grid-template-columns:max-content auto;gap:.1em 1em;margin:.4em 0}
dt{color:#555} dd{margin:0}
table{border-collapse:collapse;font-size:12px} td,th{border:1px solid #ccc;padding:2px 6px;
vertical-align:top;text-align:left} tr.loop td{background:#fff8dc} tr.breach td{background:#fee}
.small{color:#666;font-size:11px} code{font-size:12px}
svg text{font-family:system-ui,sans-serif}
#errors{color:#b00;font-weight:bold}
"""

SCRIPT = """
window.addEventListener('error', function (e) {
  var p = document.getElementById('errors');
  p.textContent += 'page error: ' + e.message + ' ';
});
window.addEventListener('load', function () { document.body.dataset.loaded = 'yes'; });
"""

KIND_COLOURS = {
    "ready": "#9aa",
    "declare": "#89a",
    "request": "#d60",
    "accept": "#07c",
    "prepared": "#609",
    "start": "#090",
    "done": "#333",
}
PHASE_COLOURS = {
    "idle": "#eee",
    "search": "#cde",
    "try": "#fc9",
    "push": "#9c6",
    "wait": "#fd6",
    "paired": "#fb8",
    "joint": "#f86",
    "help-search": "#bdf",
    "help-ready": "#9bf",
    "help-joint": "#c8f",
}
SLOT_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2")


def e(text: object) -> str:
    return html.escape(str(text), quote=True)


def render(page: Page) -> str:
    """The whole HTML page."""
    sc = page.scenario
    title = f"{sc.name}" + (f" · {page.prop.name}" if page.prop else "")
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{e(title)}</title><style>{STYLE}</style><script>{SCRIPT}</script></head>",
        "<body>",
        '<p id="errors"></p>',
        *header(page),
        '<h2 id="chart">Message sequence chart</h2>',
        chart(page),
        '<h2 id="motivation">Motivation over time</h2>',
        *motivation(page),
        '<h2 id="steps">Steps</h2>',
        *table(page),
        "</body></html>",
    ]
    return "\n".join(parts) + "\n"


def header(page: Page) -> Iterator[str]:
    sc, meta, prop = page.scenario, page.meta, page.prop
    yield '<header id="header">'
    if prop is not None:
        verdict = "VIOLATED" if page.breach is not None else "not broken by this trace"
        cls = "violated" if page.breach is not None else "confirmed"
        yield f'<h1><span class="verdict {cls}">{verdict}</span>: {e(prop.name)}</h1>'
    else:
        yield f'<h1><span class="verdict confirmed">a run of {e(sc.name)}</span></h1>'
    shape = (
        f"{page.last} steps, the last leading back to tick {page.loop}"
        if page.loop is not None
        else f"{page.last} steps"
    )
    rows = [
        ("statement", prop.summary if prop else "none: the trace names no property"),
        ("kind", f"{prop.kind}, spec/{prop.section}" if prop else ""),
        ("assumption", prop.assumption if prop else ""),
        ("mutant", meta.get("mutant") or "none (the model)"),
        ("scenario", f"{sc.name} ({meta.get('scenario-file', '')})"),
        ("trace", f"{page.path}: {shape}, every step confirmed by the reference"),
        ("source", meta.get("source", "")),
    ]
    yield "<dl>" + "".join(f"<dt>{e(k)}</dt><dd>{e(v)}</dd>" for k, v in rows if v) + "</dl>"
    if prop is not None:
        yield f'<p class="culprits" id="culprits"><b>Culprits:</b> {e(culprit_text(page))}</p>'
    yield "</header>"


# --- the message sequence chart ---------------------------------------------------------------
ROW = 30
TOP = 60
LEFT = 110
COLUMN = 250


def _x(i: int) -> float:
    return LEFT + COLUMN / 2 + i * COLUMN


def _y(t: float) -> float:
    return TOP + t * ROW


def chart(page: Page) -> str:
    """The sequence chart: a lifeline per robot, time downwards, a row per tick."""
    sc = page.scenario
    width = LEFT + COLUMN * sc.n + 30
    height = _y(page.last + 1) + 20
    out = [
        f'<svg id="msc" xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height:.0f}"'
        f' viewBox="0 0 {width} {height:.0f}" role="img" aria-label="message sequence chart">',
        "<defs>",
    ]
    for kind, colour in [*KIND_COLOURS.items(), ("culprit", "#b00")]:
        out.append(
            f'<marker id="head-{kind}" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="7"'
            f' markerHeight="7" orient="auto-start-reverse"><path d="M0,0L10,5L0,10z"'
            f' fill="{colour}"/></marker>'
        )
    out.append("</defs>")
    if page.loop is not None:
        y0, y1 = _y(page.loop), _y(page.last)
        out.append(
            f'<rect class="loop" x="4" y="{y0 - ROW / 2:.0f}" width="{width - 8}"'
            f' height="{y1 - y0 + ROW:.0f}" fill="#fff3c4" stroke="#d9a400"'
            ' stroke-dasharray="6 3"/>'
        )
        out.append(
            f'<path d="M{LEFT - 14},{y1:.0f} C{LEFT - 44},{y1:.0f} {LEFT - 44},{y0:.0f}'
            f' {LEFT - 14},{y0:.0f}" fill="none" stroke="#b58900" stroke-width="2"'
            ' marker-end="url(#head-done)"/>'
        )
        out.append(
            f'<text x="{LEFT - 50}" y="{(y0 + y1) / 2:.0f}" font-size="12" fill="#b58900"'
            f' text-anchor="end">loop</text>'
        )
    for t in range(page.last + 1):
        label = f"t={t}" + (f" = {page.loop}" if page.loop is not None and t == page.last else "")
        out.append(f'<text x="8" y="{_y(t) + 4:.0f}" font-size="11" fill="#666">{e(label)}</text>')
    if page.breach is not None and page.breach.tick is not None:
        yb = _y(page.breach.tick)
        out.append(
            f'<line class="breach" x1="{LEFT - 60}" x2="{width - 4}" y1="{yb:.0f}" y2="{yb:.0f}"'
            ' stroke="#b00" stroke-width="2"/>'
            f'<text x="{width - 8}" y="{yb - 4:.0f}" font-size="12" fill="#b00"'
            f' text-anchor="end">breaks here</text>'
        )
    culprits = set(page.breach.robots) if page.breach is not None else set()
    for i, robot in enumerate(sc.robots):
        x = _x(i)
        colour = "#b00" if i in culprits else "#222"
        out.append(
            f'<g class="lifeline" data-robot="{e(robot.name)}">'
            f'<text x="{x:.0f}" y="{TOP - 30}" text-anchor="middle" font-size="15"'
            f' font-weight="bold" fill="{colour}">{e(robot.name)}'
            f"{' (culprit)' if i in culprits else ''}</text>"
            f'<line x1="{x:.0f}" x2="{x:.0f}" y1="{TOP - 20}" y2="{_y(page.last) + 10:.0f}"'
            ' stroke="#888" stroke-width="1"/>' + "".join(_bands(page, i)) + "</g>"
        )
    for s in page.steps:
        for msg in s.sent:
            out.append(
                f'<circle class="send" cx="{_x(msg.sender):.0f}" cy="{_y(s.tick):.0f}" r="3"'
                f' fill="{KIND_COLOURS[MESSAGE_KINDS[msg.kind]]}">'
                f"<title>t={s.tick}: {e(describe_message(sc, msg))} sent</title></circle>"
            )
    for d in deliveries(page):
        out.append(_arrow(page, d))
    if page.loop is None:  # in a lasso, what is in flight at the end is delivered in the loop
        out.extend(_in_flight(page))
    out.append("</svg>")
    legend = " ".join(
        f'<span style="color:{c}">&#9632; {k}</span>' for k, c in KIND_COLOURS.items()
    )
    bands = " ".join(
        f'<span style="background:{c};padding:0 4px">{k}</span>' for k, c in PHASE_COLOURS.items()
    )
    return (
        f'<p class="small">Time runs down, one row a tick. Arrows: a copy from its broadcast to'
        f" its delivery (+delay in ticks); dashed, ending in &#215;: a copy lost; dotted: a"
        " copy still in flight at the end; red: the culprits' message."
        f" Messages: {legend}<br>Phases (bands on each lifeline): {bands}</p>" + "\n".join(out)
    )


def _bands(page: Page, i: int) -> Iterator[str]:
    """Robot i's phases as bands on its lifeline, one per stretch of one phase and behaviour."""
    sc = page.scenario
    start = 0
    for t in range(1, page.last + 2):
        prev = page.states[start].robots[i]
        if t <= page.last:
            r = page.states[t].robots[i]
            same = (r.phase, r.behaviour) == (prev.phase, prev.behaviour)
            if same and page.states[t].alive[i] == page.states[start].alive[i]:
                continue
        phase = PHASES[prev.phase] if page.states[start].alive[i] else "crashed"
        doing = slot_name(sc, prev.behaviour) if prev.behaviour != IDLE else ""
        y0, y1 = _y(start) - ROW / 2, _y(t - 1) + ROW / 2
        x = _x(i)
        colour = PHASE_COLOURS.get(phase, "#444")
        out = (
            f'<rect class="band" data-phase="{e(phase)}" x="{x - 6:.0f}" y="{y0:.0f}" width="12"'
            f' height="{y1 - y0:.0f}" fill="{colour}" stroke="#666" stroke-width="0.5">'
            f"<title>{e(sc.robots[i].name)}: {e(phase)} {e(doing)}, ticks {start} to {t - 1}"
            "</title></rect>"
        )
        if phase != "idle":
            label = f"{phase} {doing.removeprefix('push ').removeprefix('help ')}".strip()
            out += (
                f'<text x="{x + 9:.0f}" y="{y0 + 12:.0f}" font-size="10" fill="#333"'
                ' paint-order="stroke" stroke="#fff" stroke-width="3">'
                f"{e(label)}</text>"
            )
        yield out
        start = t


def _culprit(page: Page, receiver: int, msg: Message, sent: int, tick: int) -> bool:
    """The copy is one the culprits name: their message (to their receiver, if named), in
    flight or arriving at the breaking tick."""
    b = page.breach
    if b is None or b.tick is None:
        return False
    return any(m == msg and r in (-1, receiver) and sent <= b.tick <= tick for r, m in b.messages)


def _in_flight(page: Page) -> Iterator[str]:
    """The copies still in flight in the last state: dotted, from their broadcast, part way."""
    sc, t = page.scenario, page.last
    for c in page.states[t].channel:
        sent = t - c.age
        x0, y0 = _x(c.msg.sender), _y(sent)
        x1, y1 = x0 + (_x(c.receiver) - x0) * 0.4, _y(t + 0.5)
        kind = MESSAGE_KINDS[c.msg.kind]
        strong = _culprit(page, c.receiver, c.msg, sent, t)
        title = (
            f"t={sent}: {describe_message(sc, c.msg)} to {sc.robots[c.receiver].name}, in flight"
        )
        yield (
            f'<g class="in-flight{" culprit" if strong else ""}" data-kind="{kind}">'
            f"<title>{e(title)}</title>"
            f'<line x1="{x0:.0f}" y1="{y0:.0f}" x2="{x1:.0f}" y2="{y1:.0f}"'
            f' stroke="{"#b00" if strong else KIND_COLOURS[kind]}"'
            f' stroke-width="{3 if strong else 1.2}" stroke-dasharray="2 3"/>'
            "</g>"
        )


def _arrow(page: Page, d: Delivery) -> str:
    sc = page.scenario
    kind = MESSAGE_KINDS[d.msg.kind]
    strong = _culprit(page, d.receiver, d.msg, d.sent, d.tick)
    colour = "#b00" if strong else KIND_COLOURS[kind]
    x0, y0 = _x(d.msg.sender), _y(d.sent)
    x1, y1 = _x(d.receiver), _y(d.tick)
    x1 += 7 if x0 > x1 else -7  # the head at the band's edge, not under it
    delay = d.tick - d.sent
    what = f"{describe_message(sc, d.msg)} to {sc.robots[d.receiver].name}"
    title = f"t={d.sent}: {what}, " + (
        f"lost at t={d.tick}" if d.lost else f"delivered at t={d.tick} (delay {delay})"
    )
    thin = kind in ("ready", "declare")
    weight = "3" if strong else "1" if thin else "1.8"
    marker = "culprit" if strong else kind
    culprit = " culprit" if strong else ""
    if d.lost:
        xm, ym = x0 + (x1 - x0) * 0.6, y0 + (y1 - y0) * 0.6
        return (
            f'<g class="loss{culprit}" data-kind="{kind}"><title>{e(title)}</title>'
            f'<line x1="{x0:.0f}" y1="{y0:.0f}" x2="{xm:.0f}" y2="{ym:.0f}" stroke="{colour}"'
            f' stroke-width="{weight}" stroke-dasharray="4 3"/>'
            f'<text x="{xm:.0f}" y="{ym + 5:.0f}" font-size="16" fill="#b00"'
            ' text-anchor="middle">&#215;</text></g>'
        )
    label = ""
    if not thin or strong:
        # Near the receiver's end: arrows leave one sender together and part on the way.
        lx, ly = x0 + (x1 - x0) * 0.7, y0 + (y1 - y0) * 0.7 - 3
        label = (
            f'<text x="{lx:.0f}" y="{ly:.0f}" font-size="10" fill="{colour}"'
            ' text-anchor="middle" paint-order="stroke" stroke="#fff" stroke-width="3">'
            f"{e(kind)} +{delay}</text>"
        )
    return (
        f'<g class="delivery{culprit}" data-kind="{kind}"'
        f' data-from="{e(sc.robots[d.msg.sender].name)}"'
        f' data-to="{e(sc.robots[d.receiver].name)}" data-sent="{d.sent}" data-tick="{d.tick}">'
        f"<title>{e(title)}</title>"
        f'<line x1="{x0:.0f}" y1="{y0:.0f}" x2="{x1:.0f}" y2="{y1:.0f}" stroke="{colour}"'
        f' stroke-width="{weight}" marker-end="url(#head-{marker})"/>{label}</g>'
    )


# --- motivation over time ---------------------------------------------------------------------
PLOT_W = 900
PLOT_H = 170
PLOT_LEFT = 50
LEGEND_W = 220


def motivation(page: Page) -> Iterator[str]:
    """Per robot, each behaviour whose motivation ever rises above zero, against theta, with
    the activations, resets and help requests marked."""
    sc = page.scenario
    yield (
        '<p class="small">&#9679; activation (the behaviour becomes active) &#160; &#9660;'
        " impatience reset (the factor is 0 on a motivation above 0) &#160; &#9650; help"
        " request broadcast &#160; dashed: &#952;</p>"
    )
    for i, robot in enumerate(sc.robots):
        slots = [
            s
            for s in range(len(page.states[0].robots[i].m))
            if any(st.robots[i].m[s] for st in page.states)
        ]
        yield _plot(page, i, robot.name, slots)


def _plot(page: Page, i: int, name: str, slots: list[int]) -> str:
    sc = page.scenario
    theta = sc.robots[i].params.theta
    top = max([theta] + [st.robots[i].m[s] for st in page.states for s in slots])
    span = max(page.last, 1)

    def px(t: float) -> float:
        return PLOT_LEFT + t * PLOT_W / span

    def py(v: float) -> float:
        return 14 + (PLOT_H - 44) * (1 - v / top)

    width = PLOT_LEFT + PLOT_W + 20 + LEGEND_W
    out = [
        f'<svg class="motivation" data-robot="{e(name)}" xmlns="http://www.w3.org/2000/svg"'
        f' width="{width}" height="{PLOT_H}" viewBox="0 0 {width} {PLOT_H}">',
        f'<text x="{PLOT_LEFT + PLOT_W + 24}" y="16" font-size="14" font-weight="bold">'
        f"{e(name)}</text>",
    ]
    if page.loop is not None:
        out.append(
            f'<rect x="{px(page.loop):.0f}" y="8" width="{px(page.last) - px(page.loop):.0f}"'
            f' height="{PLOT_H - 22}" fill="#fff3c4"/>'
            f'<text x="{px(page.last) - 4:.0f}" y="{py(0) - 6:.0f}" font-size="11" fill="#b58900"'
            f' text-anchor="end">loop, back to t={page.loop}</text>'
        )
    base = py(0)
    out.append(
        f'<line x1="{PLOT_LEFT}" x2="{px(span):.0f}" y1="{base:.0f}" y2="{base:.0f}"'
        ' stroke="#888"/>'
        f'<line x1="{PLOT_LEFT}" x2="{px(span):.0f}" y1="{py(theta):.0f}" y2="{py(theta):.0f}"'
        ' stroke="#b00" stroke-dasharray="5 3"/>'
        f'<text x="{PLOT_LEFT - 4}" y="{py(theta) + 4:.0f}" font-size="11" text-anchor="end"'
        f' fill="#b00">&#952;={theta}</text>'
        f'<text x="{PLOT_LEFT - 4}" y="{base + 4:.0f}" font-size="11" text-anchor="end">0</text>'
    )
    every = max(1, span // 20)
    for t in range(0, span + 1, every):
        out.append(
            f'<text x="{px(t):.0f}" y="{PLOT_H - 4}" font-size="10" text-anchor="middle"'
            f' fill="#666">{t}</text>'
        )
    if not slots:
        out.append(
            f'<text x="{PLOT_LEFT + 10}" y="{base - 10:.0f}" font-size="12" fill="#666">'
            "no behaviour's motivation rises above 0</text>"
        )
    for n, s in enumerate(slots):
        colour = SLOT_COLOURS[n % len(SLOT_COLOURS)]
        points = " ".join(
            f"{px(t):.1f},{py(st.robots[i].m[s]):.1f}" for t, st in enumerate(page.states)
        )
        label = slot_name(sc, s)
        out.append(
            f'<polyline class="curve" data-slot="{e(label)}" points="{points}" fill="none"'
            f' stroke="{colour}" stroke-width="1.6"/>'
        )
        ly = 36 + n * 16
        out.append(
            f'<line x1="{PLOT_LEFT + PLOT_W + 24}" x2="{PLOT_LEFT + PLOT_W + 44}" y1="{ly - 4}"'
            f' y2="{ly - 4}" stroke="{colour}" stroke-width="3"/>'
            f'<text x="{PLOT_LEFT + PLOT_W + 50}" y="{ly}" font-size="12">{e(label)}</text>'
        )
        for st in page.steps:
            if activated(st.before, st.after, i) == s:
                after = st.after.robots[i]
                out.append(
                    f'<circle class="activation" cx="{px(st.tick):.1f}"'
                    f' cy="{py(after.m[s]):.1f}" r="4" fill="{colour}" stroke="#000">'
                    f"<title>t={st.tick}: {e(label)} becomes active</title></circle>"
                )
            for j, f in resets(st.factors):
                if j == i and f.slot == s:
                    out.append(
                        f'<text class="reset" x="{px(st.tick):.1f}" y="{py(f.previous) - 2:.1f}"'
                        f' font-size="11" text-anchor="middle" fill="{colour}">&#9660;'
                        f"<title>t={st.tick}: {e(label)} reset from {f.previous}"
                        f" ({e(REASONS[3][1][f.reasons.impatience_reset])})</title></text>"
                    )
    for st in page.steps:
        for msg in requests(st.sent):
            if msg.sender == i:
                out.append(
                    f'<text class="help-request" x="{px(st.tick):.1f}" y="{base + 14:.0f}"'
                    ' font-size="11" text-anchor="middle" fill="#d60">&#9650;'
                    f"<title>t={st.tick}: {e(describe_message(sc, msg))}</title></text>"
                )
    out.append("</svg>")
    return "\n".join(out)


# --- the step table -----------------------------------------------------------------------------
def _flat(value: Any, path: str, out: dict[str, Any]) -> dict[str, Any]:
    if isinstance(value, dict):
        for k, v in value.items():
            _flat(v, f"{path}.{k}" if path else k, out)
    elif isinstance(value, list) and path != "channel":
        for k, v in enumerate(value):
            _flat(v, f"{path}[{k}]", out)
    else:
        out[path] = value
    return out


SHOWN = ("doing", "phase_name", "partner", "alive", "strength")
"""The robot fields the table names first; the others follow, folded."""


def changes(page: Page, s: Step) -> tuple[list[str], list[str]]:
    """What tick ``s`` changed: the readable changes first, then every other field that
    differs (TLC's -difftrace)."""
    sc = page.scenario
    a = _flat(state_to_itf(sc, s.before, 0), "", {})
    b = _flat(state_to_itf(sc, s.after, 0), "", {})
    main, other = [], []
    for f in s.choice.faults:
        main.append(
            f"fault {f} fires ({sc.faults[f].kind} of {sc.robots[sc.faults[f].robot].name})"
        )
    for i in s.choice.found:
        main.append(f"{sc.robots[i].name}'s search ends")
    for key in a:
        if key in ("tick", "channel") or a[key] == b[key]:
            continue
        field = key.rsplit(".", 1)[-1]
        before, after = a[key], b[key]
        if field == "partner":
            before, after = (sc.robots[x].name if x != NONE else "none" for x in (before, after))
        if key.startswith("robots.") and field in SHOWN:
            shown = key.removeprefix("robots.").replace("phase_name", "phase")
            main.append(f"{shown}: {before} → {after}")
        elif key.startswith("boxes."):
            main.append(f"{key.removeprefix('boxes.')}: {before} → {after}")
        elif ".m[" not in key:
            other.append(f"{key}: {before} → {after}")
    for msg in s.sent:
        main.append(f"sent {describe_message(sc, msg)}")
    for k in s.choice.deliver:
        c = s.before.channel[k]
        main.append(
            f"delivered {describe_message(sc, c.msg)} to {sc.robots[c.receiver].name}"
            f" (delay {c.age + 1})"
        )
    for k in s.choice.lose:
        c = s.before.channel[k]
        main.append(f"lost {describe_message(sc, c.msg)} to {sc.robots[c.receiver].name}")
    return main, other


def acted(s: Step, i: int) -> bool:
    """Robot i acted in tick ``s``: it broadcast, or changed its behaviour, phase or partner."""
    a, b = s.before.robots[i], s.after.robots[i]
    return any(m.sender == i for m in s.sent) or (a.behaviour, a.phase, a.partner) != (
        b.behaviour,
        b.phase,
        b.partner,
    )


def factor_lines(page: Page, s: Step) -> Iterator[str]:
    """Equation (1) for the robots that acted: each slot that is active or has a motivation,
    with its six factors and why each has its value."""
    sc = page.scenario
    for i, f in s.factors:
        if not acted(s, i):
            continue
        if f.previous == f.motivation and f.slot != s.before.robots[i].behaviour:
            continue
        hr = f" &#183; (1+{f.help_request})" if f.help_request else ""
        named = [
            (name, words[code], value)
            for (name, words), code, value in zip(REASONS, f.reasons, _values(f), strict=True)
        ]
        why = ", ".join(f"{name}: {words}" for name, words, _ in named)
        zero = ", ".join(
            f"{name} 0: {words}" for name, words, value in named if value == 0 and name in _MULTIPLY
        )
        yield (
            f'<span title="{e(why)}"><b>{e(sc.robots[i].name)}</b>'
            f" {e(slot_name(sc, f.slot))}: ({f.previous} + {f.impatience}) &#183; sf"
            f" {f.sensory_feedback} &#183; supp {f.activity_suppression} &#183; reset"
            f" {f.impatience_reset}{hr} &#183; acq {f.acquiescence} = <b>{f.motivation}</b>"
            + (f' <span class="small">({e(zero)})</span>' if zero else "")
            + "</span>"
        )


_MULTIPLY = ("sensory feedback", "suppression", "reset", "acquiescence")
"""The factors that zero the product when 0 (impatience is added, help request is 1 + it)."""


def _values(f: Factors) -> tuple[int, ...]:
    """The six factors' values, in the order of ``Reasons``."""
    return (
        f.impatience,
        f.sensory_feedback,
        f.activity_suppression,
        f.impatience_reset,
        f.help_request,
        f.acquiescence,
    )


def table(page: Page) -> Iterator[str]:
    sc = page.scenario
    yield (
        '<p class="small">Per tick only what changed. Factors of equation (1):'
        " m = min(&#952;, (m(t-1) + impatience) &#183; sensory feedback &#183; suppression"
        " &#183; reset &#183; (1 + help request) &#183; acquiescence), for the robots that"
        " acted.</p>"
    )
    yield '<table id="step-table"><tr><th>tick</th><th>what changed</th><th>equation (1)</th></tr>'
    start = state_to_itf(sc, page.states[0], 0)
    doing = "; ".join(
        f"{name}: {r['doing']}, {r['phase_name']}" for name, r in start["robots"].items()
    )
    boxes = "; ".join(f"{name}: {b['remaining']} to go" for name, b in start["boxes"].items())
    yield f'<tr id="tick-0"><td>0</td><td>initial: {e(doing)}; {e(boxes)}</td><td></td></tr>'
    breaking = page.breach.tick if page.breach is not None else None
    for s in page.steps:
        main, other = changes(page, s)
        classes = []
        if page.loop is not None and s.tick > page.loop:
            classes.append("loop")
        if s.tick == breaking:
            classes.append("breach")
        label = str(s.tick)
        if page.loop is not None and s.tick == page.last:
            label += f"<br><b>back to tick {page.loop}</b>"
        if s.tick == breaking:
            label += "<br><b>breaks</b>"
        folded = (
            f'<details><summary class="small">{len(other)} other fields</summary>'
            f"{'<br>'.join(e(x) for x in other)}</details>"
            if other
            else ""
        )
        cells = "<br>".join(e(x) for x in main) or "nothing"
        yield (
            f'<tr id="tick-{s.tick}" class="{" ".join(classes)}"><td>{label}</td>'
            f"<td>{cells}{folded}</td><td>{'<br>'.join(factor_lines(page, s))}</td></tr>"
        )
    yield "</table>"
