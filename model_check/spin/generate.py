"""The Promela twin of one scenario: the template ``model.pml.tmpl`` with the scenario's
constants (spec/spin.md section 1).

The template holds the rules; this module holds none. It writes, as ``#define`` lines, what
the template reads of the scenario: the sizes, each robot's and box's parameters as lookups
by index, the faults, the mutant, and the bit layout of a packed message copy. It also reads
back the state lines the twin prints (``S ...``) as :class:`reference.model.State` values, and
the choice lines (``C ...``) as :class:`reference.model.Choice` values.
"""

from __future__ import annotations

import importlib.resources
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from model_check.properties import able, heavy_boxes
from reference.errors import InputError
from reference.model import (
    MUTANTS,
    NONE,
    Choice,
    Copy,
    Message,
    RobotState,
    State,
    clock_cap,
    initial,
    search_window,
)
from reference.scenario import Scenario

TEMPLATE = "model.pml.tmpl"

UNSUPPORTED_MUTANTS = {
    "no-saturation": "its motivation grows without bound, past any integer the twin stores",
}
"""Mutants the twin does not render, and why. Every other mutant of reference.model.MUTANTS
is rendered (spec/spin.md section 1)."""

# The twin's checks by number: 1 to 9 are the assertions of the template (viol != n), 10 to
# 13 the liveness properties of the never claim (LIVE(n)), 14 to 20 the triggers (TRIGGERS),
# 21 the claim's loop of runs that satisfy the assumption (ABLE_RUNS). HA_CHECK switches them
# on by bit.
CHECKS = {
    "one-active-behaviour": 1,
    "motivation-bounded": 2,
    "at-most-two-per-task": 3,
    "delivery-within-bound": 4,
    "heavy-box-never-moves-alone": 5,
    "help-answered-only-after-reset": 6,
    "handshake-in-order": 7,
    "joint-push-held": 8,
    "priority-preemption-possible": 9,
    "mission-completes": 10,
    "every-heavy-box-eventually-shared": 11,
    "every-request-eventually-answered": 12,
    "no-stuck-behaviour": 13,
}
TRIGGERS = {
    "delivery-within-bound": 14,
    "heavy-box-never-moves-alone": 15,
    "help-answered-only-after-reset": 16,
    "handshake-in-order": 17,
    "joint-push-held": 18,
    "every-request-eventually-answered": 19,
    "no-stuck-behaviour": 20,
}
"""The twin's assertions of what a property's holds is about (its Trigger), asserted absent
so that pan's "violation" shows that it happens (spec/checking.md section 2.3)."""
ABLE_RUNS = 21
"""The claim's loop that accepts any run ending where ``able`` holds: no acceptance means
that no run satisfies the liveness properties' assumption (they are then n/a)."""
MUTANT_FLAGS = {name: "MUT_" + name.upper().replace("-", "_") for name in MUTANTS}
PARAMETERS = (  # the template's name of each Params field (spec/motivation.md section 2)
    ("THETA", "theta"),
    ("DELTA_FAST", "delta_fast"),
    ("DELTA_SLOW", "delta_slow"),
    ("TAU", "tau"),
    ("PHI", "phi"),
    ("PSI", "psi"),
    ("LAM", "lam"),
    ("BROADCAST_PERIOD", "broadcast_period"),
    ("REQUEST_PERIOD", "request_period"),
    ("RESETP", "reset_period"),
    ("HELP_INTERVAL", "help_interval"),
    ("HELP_VALUE", "help_value"),
)

_INT_BITS = 31  # a packed copy, with its two marks, is a non-negative Promela int
_BYTE, _SHORT = 255, 32767


class TwinError(InputError):
    """The scenario (or mutant) is outside what the twin renders: the message says why."""


@dataclass(frozen=True)
class Twin:
    """A rendered model, and the sizes it was rendered with."""

    text: str
    capacity: int  # CAP: copies the channel array holds
    max_sent: int  # MAXSENT: messages one robot sends in one tick, at most
    steps: int  # pan's steps in one tick, at most (its depth counts steps, not ticks)
    accepting: dict[int, tuple[str, int]]  # line of each accepting loop: (property, instance)


def renders(mutant: str, variant: str = "help") -> None:
    """:class:`TwinError` for a mutant or a variant the twin does not render: it renders the
    model (the variant help) and its mutants (spec/spin.md section 1)."""
    if variant != "help":
        raise TwinError(
            f"--variant {variant}: the Promela twin renders only the model (variant help) and"
            " its mutants (--engine python checks every variant)"
        )
    if mutant in UNSUPPORTED_MUTANTS:
        raise TwinError(
            f"--mutant {mutant}: the Promela twin does not render it:"
            f" {UNSUPPORTED_MUTANTS[mutant]} (--engine python checks it)"
        )


def render(scenario: Scenario) -> Twin:
    """The Promela model of ``scenario`` (with its mutant), or :class:`TwinError`."""
    renders(scenario.mutant, scenario.variant)
    defines, capacity, max_sent = _defines(scenario)
    template = importlib.resources.files(__package__).joinpath(TEMPLATE).read_text("utf-8")
    header = (
        f"/* scenario {scenario.name}{' [' + scenario.mutant + ']' if scenario.mutant else ''} */"
    )
    # OPEN_REQUEST among the defines: the claim and the trigger assertion (19) both read it
    text = template.replace("@GENERATED@", "\n".join([header, *defines, _open_request(scenario)]))
    claim, accepting = _claim(scenario)
    first = text.count("\n") + 1  # the claim's first line
    lines = {first + at: what for at, what in accepting.items()}
    # the first and the last d_step and the jump to the last, one per fault, search and copy
    # item, and per robot the end of its copies and a decision and a sensing of five steps
    steps = 3 + len(scenario.faults) + scenario.n + capacity + 11 * scenario.n
    return Twin(text + claim, capacity, max_sent, steps, lines)


def bounds(scenario: Scenario) -> tuple[int, int]:
    """(CAP, MAXSENT): the copies in flight and the messages of one robot in one tick, at
    most, in any reachable state (spec/spin.md section 1).

    A robot sends at most two messages in a tick (a release or activation, a completion, or a
    periodic message and a request in sensing), except a requester, which also answers every
    ``prepared`` of its partner with a ``start``: one request and up to one start per copy of
    that partner's ``prepared`` delivered (a helper sends at most one ``prepared`` per tick,
    and a copy is in flight for at most ``hold + 1`` ticks), and under ``no-arbitration`` of
    every helper's. A copy lives ``hold + 1`` tick boundaries; one message makes ``n - 1``.
    """
    n = scenario.n
    hold = _hold_until(scenario)
    senders = n - 1 if scenario.mutant == "no-arbitration" else 1
    max_sent = max(2, 1 + senders * (hold + 1))
    return (hold + 1) * n * max_sent * (n - 1), max_sent


def _hold_until(scenario: Scenario) -> int:
    """The greatest age a copy reaches (the mutant late-delivery holds one tick longer)."""
    return scenario.channel.delay_max + (scenario.mutant == "late-delivery")


def _bits(top: int) -> int:
    """Bits that hold every value 0 .. top."""
    return max(1, top.bit_length())


def _lookup(name: str, args: str, index: str, values: Sequence[int]) -> str:
    """``#define NAME(args) ...``: the value at ``index`` (an expression over ``args``), folded
    to a constant when all values agree."""
    if len(set(values)) == 1:
        return f"#define {name}({args}) ({values[0]})"
    expr = str(values[-1])
    for at in range(len(values) - 2, -1, -1):
        expr = f"({index} == {at} -> {values[at]} : {expr})"
    return f"#define {name}({args}) {expr}"


def _per_robot(scenario: Scenario, name: str, value: Callable[[int], int]) -> str:
    return _lookup(name, "r", "(r)", [value(i) for i in range(scenario.n)])


def _defines(scenario: Scenario) -> tuple[list[str], int, int]:
    n, m = scenario.n, scenario.m
    ch = scenario.channel
    faults = scenario.faults
    capacity, max_sent = bounds(scenario)
    hold = _hold_until(scenario)
    params = [r.params for r in scenario.robots]
    counters = [
        *(p.theta for p in params),
        *(max(p.tau, p.help_interval) for p in params),
        *(p.phi for p in params),
        *(p.reset_period for p in params),
        *(p.lam + 1 for p in params),
        *(max(p.broadcast_period, p.request_period) for p in params),
        *(search_window(scenario, i, j)[1] for i in range(n) for j in range(m)),
        *(b.distance for b in scenario.boxes),
        *(r.strength for r in scenario.robots),
    ]
    if max(counters) > _SHORT:
        raise TwinError(
            f"{scenario.source}: a parameter, distance or strength of {max(counters)}:"
            f" the Promela twin stores counters up to {_SHORT}"
        )
    too_many = [
        (what, have, most)
        for what, have, most in (
            ("robots", n, 30),  # found_pick is a bit mask in one int
            ("faults", len(faults), 30),
            ("loss_budget", ch.loss_budget, _BYTE),
            ("clock cap", clock_cap(scenario), _BYTE),
        )
        if have > most
    ]
    if too_many:
        what, have, most = too_many[0]
        raise TwinError(f"{scenario.source}: {have} {what}: the Promela twin takes at most {most}")
    w_robot, w_box, w_ab, w_age = _bits(n - 1), _bits(m), _bits(max(n, 2)), _bits(hold)
    mk_a = w_ab
    mk_box = 2 * w_ab
    mk_snd = mk_box + w_box
    mk_kind = mk_snd + w_robot
    w_msg = mk_kind + 3
    s_rcv = w_age + w_msg
    s_mark = s_rcv + w_robot
    if s_mark + 2 > _INT_BITS:
        raise TwinError(
            f"{scenario.source}: a message copy of {n} robots and {m} boxes needs"
            f" {s_mark + 2} bits: the Promela twin packs one into {_INT_BITS}"
        )
    search = [search_window(scenario, i, j) for i in range(n) for j in range(m)]
    out = [
        f"#define VAL {'byte' if max(counters) <= _BYTE else 'short'}",
        f"#define N {n}",
        f"#define M {m}",
        f"#define NS {m + m * n}",
        f"#define NP {m * n}",
        f"#define NF {len(faults)}",
        f"#define NF1 {max(1, len(faults))}",
        f"#define CAP {capacity}",
        f"#define MAXSENT {max_sent}",
        f"#define PMAX {max(b.priority for b in scenario.boxes)}",
        "#define ROBOTS(X) " + " ".join(f"X({i})" for i in range(n)),
        "#define ROBOTS_BUT_LAST(X) " + " ".join(f"X({i})" for i in range(n - 1)),
        f"#define LAST_ROBOT {n - 1}",
        "#define FAULTS(X) " + " ".join(f"X({f})" for f in range(len(faults))),
        f"#define DELAY_MIN {ch.delay_min}",
        f"#define DELAY_MAX {ch.delay_max}",
        f"#define HOLD_UNTIL {hold}",
        f"#define LOSS_BUDGET {ch.loss_budget}",
        f"#define HAS_FAULTS {int(bool(faults))}",
        f"#define CLOCK_CAP {clock_cap(scenario)}",
        # the bit layout of a packed copy (the template's MSG and COPY)
        f"#define MK_A {mk_a}",
        f"#define MK_BOX {mk_box}",
        f"#define MK_SND {mk_snd}",
        f"#define MK_KIND {mk_kind}",
        f"#define S_MSG {w_age}",
        f"#define S_RCV {s_rcv}",
        f"#define S_MARK {s_mark}",
        f"#define MASK_AGE {(1 << w_age) - 1}",
        f"#define MASK_MSG {(1 << w_msg) - 1}",
        f"#define MASK_AB {(1 << w_ab) - 1}",
        f"#define MASK_BOX {(1 << w_box) - 1}",
        f"#define MASK_ROBOT {(1 << w_robot) - 1}",
        # parameters (spec/motivation.md section 2), by robot index r
        *(
            _lookup(name, "r", "(r)", [getattr(p, field) for p in params])
            for name, field in PARAMETERS
        ),
        _per_robot(scenario, "RCAP", lambda i: max(params[i].tau, params[i].help_interval)),
        _per_robot(
            scenario,
            "SEND_CAP",
            lambda i: max(params[i].broadcast_period, params[i].request_period),
        ),
        _per_robot(scenario, "EFFICIENCY", lambda i: scenario.robots[i].efficiency),
        _per_robot(scenario, "STRENGTH0", lambda i: scenario.robots[i].strength),
        _lookup(
            "TYPE_WEIGHT",
            "r, t",
            "((r) * 2 + (t))",
            [params[i].type_weight[t] for i in range(n) for t in range(2)],
        ),
        # boxes (spec/world.md section 1.2), by box index b
        _lookup("WEIGHT", "b", "(b)", [b.weight for b in scenario.boxes]),
        _lookup("DISTANCE", "b", "(b)", [b.distance for b in scenario.boxes]),
        _lookup("PRIO", "b", "(b)", [b.priority for b in scenario.boxes]),
        _lookup("CRITICALITY", "b", "(b)", [b.criticality for b in scenario.boxes]),
        _lookup("SEARCH_LO", "r, b", f"((r) * {m} + (b))", [lo for lo, _ in search]),
        _lookup("SEARCH_HI", "r, b", f"((r) * {m} + (b))", [hi for _, hi in search]),
        # faults (spec/world.md section 5), by fault index f
        *_fault_lookups(scenario),
        "#define ALL_REMAINING_ZERO ("
        + " && ".join(f"remaining[{j}] == 0" for j in range(m))
        + ")",
        "#define ALL_ALIVE_ZERO (" + " && ".join(f"alive[{i}] == 0" for i in range(n)) + ")",
        *(f"#define {flag} {int(scenario.mutant == name)}" for name, flag in MUTANT_FLAGS.items()),
    ]
    return out, capacity, max_sent


def _claim(scenario: Scenario) -> tuple[str, dict[int, tuple[str, int]]]:
    """The never claim of the liveness properties (spec/spin.md section 2), and the line (from
    0) of each instance's accepting loop, by which a trail names what it breaks.

    The claim judges tick boundaries only: inside a tick (``mid``) a robot's record may
    already be updated and another's not yet, so there every accepting loop accepts, and no
    loop is entered. It first passes over the state before the initial state and the initial
    atomic block; in the initial state it picks one ``eventually`` instance whose goal does
    not hold (the goal must then never hold at a later boundary), or goes to T0, where it
    waits and may enter, at any boundary, a ``leads-to`` instance whose trigger holds and goal
    does not, or the "one behaviour forever" of no-stuck-behaviour for a robot active on a slot.
    An ``eventually`` or ``leads-to`` instance waits while its goal stays false and moves to
    its accepting loop at a boundary where ``able`` holds too, which it then needs as well: a
    run counts only if able holds on its cycle or at its end (spec/properties.md section 2),
    and the stem may pass through states where it does not. no-stuck-behaviour assumes
    nothing. An accepting cycle is a lasso of the graph; a terminal state in an accepting
    loop is a run that ends there (pan's stutter extension). No fairness is needed
    (spec/properties.md section 2): every lasso is an admissible run. ``accept_able``
    (ABLE_RUNS) accepts every run that ends where able holds.
    """
    n, m = scenario.n, scenario.m
    heavy = heavy_boxes(scenario)
    start: list[str] = []
    waits: list[str] = []
    loops: list[tuple[str, str, str, int]] = []  # (name, condition, property, instance)

    def of(k: int, field: str) -> str:
        return f"Robot[{k + 1}]:{field}"

    def pusher(x: int, j: int) -> str:
        return (
            f"(alive[{x}] && {of(x, 'beh1')} != 0 && PUSHING_PHASE({of(x, 'phase')})"
            f" && SBOX({of(x, 'beh1')} - 1) == {j})"
        )

    # Where able holds throughout, an instance has nothing to wait for: it accepts at once.
    enter = "accept" if always_able(scenario) else "wait"
    start.append(f"    :: LIVE(10) && !ALL_REMAINING_ZERO -> goto {enter}_mission")
    loops.append(("mission", "!ALL_REMAINING_ZERO", "mission-completes", 0))
    for x, j in enumerate(heavy):
        pairs = []
        for k in range(n):
            for h in range(n):
                if h == k:
                    continue
                others = " && ".join(f"!{pusher(o, j)}" for o in range(n) if o not in (k, h))
                pairs.append(
                    f"({pusher(k, j)} && {pusher(h, j)}{' && ' + others if others else ''}"
                    f" && {of(k, 'phase')} == P_JOINT && {of(k, 'partner1')} == {h + 1}"
                    f" && {of(h, 'phase')} == P_H_JOINT"
                    f" && {of(h, 'beh1')} == HELP_SLOT({j}, {k}) + 1)"
                )
        goal = f"({' || '.join(pairs) or '0'} || remaining[{j}] == 0)"
        start.append(f"    :: LIVE(11) && !{goal} -> goto {enter}_shared_{x}")
        loops.append((f"shared_{x}", f"!{goal}", "every-heavy-box-eventually-shared", x))
    for r in range(n):
        for j in range(m):
            x = r * m + j
            trigger = (
                f"({of(r, 'beh1')} == {j + 1} && {of(r, 'phase')} == P_WAIT"
                f" && OPEN_REQUEST({r}, {j}))"
            )
            goal = (
                f"(({of(r, 'beh1')} == {j + 1} && {of(r, 'partner1')} != 0) || remaining[{j}] == 0)"
            )
            waits.append(
                f"    :: LIVE(12) && !mid && {trigger} && !{goal} -> goto {enter}_request_{x}"
            )
            loops.append((f"request_{x}", f"!{goal}", "every-request-eventually-answered", x))
    waits.append(f"    :: LIVE({ABLE_RUNS}) && !mid && ABLE -> goto accept_able")
    stuck: list[tuple[str, str, str, int]] = []
    for i in range(n):
        for s in range(m + m * n):
            if s >= m and (s - m) % n == i:
                continue  # nobody helps itself
            stays = f"({of(i, 'beh1')} == {s + 1} && !TERMINAL)"
            waits.append(f"    :: LIVE(13) && !mid && {stays} -> goto accept_stuck_{i}_{s}")
            stuck.append((f"accept_stuck_{i}_{s}", stays, "no-stuck-behaviour", i))
    head = [
        "",
        "/* spec/spin.md section 2: the liveness properties, one accepting loop per instance */",
        "#define LIVE(n) c_expr { (ha_mask >> (n)) & 1 }",
        _able(scenario),
        "never {",
        "    do",
        "    :: mid || _nr_pr <= N -> skip   /* before the initial state, or inside a tick */",
        "    :: else -> break",
        "    od;",
        "    if",
        *start,
        # T0 is only a way into the loops below: a run that asks for none of them (only
        # eventually instances) leaves it out of the product.
        f"    :: LIVE(12) || LIVE(13) || LIVE({ABLE_RUNS}) -> goto T0",
        "    fi;",
        "T0:",
        "    do",
        "    :: true",
        *waits,
        "    od;",
    ]
    accepting: dict[int, tuple[str, int]] = {}
    body = list(head)
    for name, condition, prop, instance in loops:
        if enter == "wait":
            # Waits while the goal fails (the stem may leave able and come back: a crash can
            # remove the weak member of a pair); accepts once able holds too, and then needs
            # both, so that an accepting cycle lies where able holds.
            body += [
                f"wait_{name}:",
                "    do",
                f"    :: mid || {condition}",
                f"    :: !mid && {condition} && ABLE -> goto accept_{name}",
                "    od;",
            ]
        body.append(f"accept_{name}:")
        accepting[len(body)] = (prop, instance)
        body.append(f"    do :: mid || ({condition} && ABLE) od;")
    body += ["accept_able:", "    do :: mid || ABLE od;"]
    for label, condition, prop, instance in stuck:
        body.append(f"{label}:")
        accepting[len(body)] = (prop, instance)
        body.append(f"    do :: mid || {condition} od;")
    body[-1] = body[-1].rstrip(";")
    body.append("}")
    return "\n".join(body) + "\n", accepting


def always_able(scenario: Scenario) -> bool:
    """``able`` holds in every reachable state (spec/spin.md section 2, "Able throughout"):
    with no fault, alive and strength never change and remaining only shrinks, which can
    only make ``able`` truer, so once true in the initial state it stays true."""
    return not scenario.faults and able(scenario, initial(scenario))


def _able(scenario: Scenario) -> str:
    """``ABLE``: model_check.properties.able over the twin's globals (spec/properties.md 1),
    or 1 where it holds throughout."""
    if always_able(scenario):
        return "#define ABLE 1   /* no fault, and able in the initial state: able throughout */"
    n = scenario.n
    usable = [f"(alive[{i}] && strength[{i}] > 0)" for i in range(n)]
    count = "(" + " + ".join(usable) + ")"
    boxes = []
    for j, box in enumerate(scenario.boxes):
        w = box.weight
        alone = " && ".join(f"(!{usable[i]} || strength[{i}] >= {w})" for i in range(n))
        pairs = " && ".join(
            f"(!{usable[a]} || !{usable[b]} || strength[{a}] + strength[{b}] >= {w})"
            for a in range(n)
            for b in range(a + 1, n)
        )
        boxes.append(
            f"(remaining[{j}] == 0 || ({count} == 1 && {alone}) || ({count} >= 2 && {pairs or 0}))"
        )
    return f"#define ABLE ({count} >= 1 && {' && '.join(boxes)})"


def _open_request(scenario: Scenario) -> str:
    """``OPEN_REQUEST(r, j)``: robot r broadcast a request for box j naming no partner in the
    tick that led here (a copy of age 0): the trigger of every-request-eventually-answered."""
    capacity, _ = bounds(scenario)
    at = " || ".join(
        f"({x} < nch && C_AGE(ch[{x}]) == 0 && C_KIND(ch[{x}]) == REQUEST"
        f" && C_SND(ch[{x}]) == (r) && C_BOX(ch[{x}]) == (j) && C_B(ch[{x}]) == NONE)"
        for x in range(capacity)
    )
    return f"#define OPEN_REQUEST(r, j) ({at})"


def _fault_lookups(scenario: Scenario) -> list[str]:
    faults = scenario.faults or ()
    if not faults:  # never read: the loops over faults run zero times
        return [
            f"#define {name}(f) 0"
            for name in ("F_ROBOT", "F_CRASH", "F_STRENGTH", "F_LO", "F_HI", "F_FORCED")
        ]
    return [
        _lookup("F_ROBOT", "f", "(f)", [f.robot for f in faults]),
        _lookup("F_CRASH", "f", "(f)", [int(f.kind == "crash") for f in faults]),
        _lookup("F_STRENGTH", "f", "(f)", [f.strength for f in faults]),
        _lookup("F_LO", "f", "(f)", [f.window[0] for f in faults]),
        _lookup("F_HI", "f", "(f)", [NONE if f.window[1] is None else f.window[1] for f in faults]),
        _lookup("F_FORCED", "f", "(f)", [int(f.forced) for f in faults]),
    ]


# --- what the twin prints --------------------------------------------------------------------


def parse_choice(scenario: Scenario, line: str) -> Choice:
    """A ``C <faults> <found> <mark per copy>`` line as the Choice it prints."""
    words = [int(w) for w in line.split()[1:]]
    faults_mask, found_mask, marks = words[0], words[1], words[2:]
    return Choice(
        tuple(f for f in range(len(scenario.faults)) if faults_mask >> f & 1),
        tuple(i for i in range(scenario.n) if found_mask >> i & 1),
        tuple(x for x, mark in enumerate(marks) if mark == 1),
        tuple(x for x, mark in enumerate(marks) if mark == 2),
    )


def parse_state(scenario: Scenario, line: str) -> State:
    """An ``S ...`` line as the State it prints (the template's print_state)."""
    words = iter(int(w) for w in line.split()[1:])
    n, m = scenario.n, scenario.m
    slots, pairs = m + m * n, m * n

    def take(k: int) -> tuple[int, ...]:
        return tuple(next(words) for _ in range(k))

    robots = []
    for _ in range(n):  # behaviour .. rtype, then the tuples, in RobotState's order
        head: list[object] = list(take(8))
        tuples = [take(k) for k in (slots, m, slots, slots, slots, pairs, pairs, pairs, pairs)]
        robots.append(RobotState._make([*head, *tuples, ()]))  # heard: empty, as for the model
    remaining, strength, alive = take(m), take(n), take(n)
    fired = take(len(scenario.faults))
    copies = []
    for _ in range(next(words)):
        rcv, kind, snd, box, a, b, age = take(7)
        copies.append(Copy(rcv, Message(kind, snd, box, a, b), age))
    losses_left, clock = take(2)
    return State(
        tuple(robots), remaining, strength, alive, fired, tuple(copies), losses_left, clock
    )
