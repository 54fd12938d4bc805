"""Event logs (spec/event-log.md): the observation function, the writer, the schema, and the
reader of untrusted logs (section 5)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import jsonschema
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from model_check.cli import main
from model_check.conformance.oracle import Oracle
from model_check.strategies import event_logs
from reference.errors import Invalid, LogError
from reference.formats import event_log
from reference.formats.event_log import COMPLETABLE, dumps, open_log, parse_log, read_log
from reference.formats.strict_json import MAX_PATH, cut_path, field_path, strict_json
from reference.scenario import Scenario
from reference.scenario_yaml import load_scenario

from .conftest import LOG_FIELDS, SCENARIO_DIR

ROOT = Path(__file__).resolve().parent.parent
SCHEMA = json.loads((ROOT / "spec" / "event-log.schema.json").read_text())
TWO = load_scenario(SCENARIO_DIR / "two-robots-one-heavy.yaml")
CRASH = load_scenario(SCENARIO_DIR / "two-robots-one-heavy-crash.yaml")
HEADER = {
    "kind": "header",
    "format": "help-alliance-events",
    "version": 1,
    "scenario": "two-robots-one-heavy",
    "complete": ["send"],
}

REQUEST = {
    "tick": 1,
    "kind": "send",
    "robot": "r0",
    "message": "request",
    "box": "b0",
    "type": "heavy",
    "partner": None,
}


def text(*lines: object) -> bytes:
    return "".join(json.dumps(x) + "\n" for x in lines).encode()


def error(data: bytes, scenario: Scenario = TWO) -> str:
    with pytest.raises(LogError) as e:
        parse_log(data, scenario, "run.jsonl")
    return str(e.value)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_every_written_line_fits_the_schema_and_reads_back(data: st.DataObject) -> None:
    """Section 1: what the writer writes, the schema accepts and the reader reads back."""
    scenario = data.draw(st.sampled_from([TWO, CRASH]))
    lines = data.draw(event_logs(scenario, max_ticks=25))
    for line in lines:
        jsonschema.validate(line, SCHEMA)
    log = parse_log("".join(dumps(x) for x in lines).encode(), scenario)
    assert len(log.lines) == len(lines) - 2
    assert log.end == lines[-1]["tick"]
    assert log.complete == frozenset(COMPLETABLE)


def test_the_worked_example_of_the_spec_is_what_simulate_writes(tmp_path: Path) -> None:
    """spec/event-log.md section 4 quotes lines of `simulate --seed 1 --log`: they are real."""
    spec = (ROOT / "spec" / "event-log.md").read_text()
    quoted = [ln for ln in spec.splitlines() if ln.startswith('{"') and '"tick"' in ln]
    assert len(quoted) >= 10
    from model_check.cli import main

    log = tmp_path / "run.jsonl"
    assert (
        main(
            [
                "simulate",
                str(SCENARIO_DIR / "two-robots-one-heavy.yaml"),
                "--quiet",
                "--log",
                str(log),
            ]
        )
        == 0
    )
    written = [json.loads(x) for x in log.read_text().splitlines()]
    for line in quoted:
        assert json.loads(line) in written, line


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        (b"", "the log is empty"),
        (text(HEADER)[:-1], ":1: the last line has no line end"),
        (text(HEADER), ":1: the log has no end line: it is truncated"),
        (b"\xff\xfe\n", ":1: not UTF-8"),
        (b"{nope\n", ":1: not JSON"),
        (b"[1, 2]\n", ":1: expected a JSON object, found list"),
        (b"\n", ":1: an empty line"),
        (text({"kind": "end", "tick": 0}), ":1: expected the header line first"),
        (text({**HEADER, "format": "x"}, {"tick": 0, "kind": "end"}), ":1: format: expected"),
        (text({**HEADER, "version": 2}, {"tick": 0, "kind": "end"}), ":1: version: expected 1"),
        (
            text({**HEADER, "version": 1.0}, {"tick": 0, "kind": "end"}),
            ":1: version: expected a whole number, found 1.0",
        ),
        (text({**HEADER, "version": True}, {"tick": 0, "kind": "end"}), ":1: version: expected"),
        (text({**HEADER, "scenario": "other"}), "but the scenario given is"),
        (text({**HEADER, "complete": ["motivation"]}), "motivation cannot be complete"),
        (text({**HEADER, "complete": ["bogus"]}), "complete: expected kinds among"),
        (text({**HEADER, "gaps": [[5, 2]]}), "is empty (first > last)"),
        (text({**HEADER, "gaps": [[1, 4], [3, 6]]}), "overlaps another gap"),
        (text({**HEADER, "extra": 1}), "unexpected field 'extra'"),
        (
            text(HEADER, {"tick": 1, "kind": "teleport"}),
            ":2: kind: unknown event kind 'teleport' (expected one of header, send, receive,",
        ),
        (
            text(HEADER, {"tick": 1, "kind": "found", "robot": "r9", "box": "b0"}),
            ":2: robot: expected a robot of the scenario (r0, r1), found 'r9'",
        ),
        (text(HEADER, {"tick": 1, "kind": "found", "robot": "r0"}), "field 'box' is missing"),
        (
            text(HEADER, {"tick": 1, "kind": "found", "robot": "r0", "box": "b0", "x": 1}),
            "unexpected field 'x'",
        ),
        (
            text(HEADER, {"tick": 10**12, "kind": "found", "robot": "r0", "box": "b0"}),
            "tick: expected a whole number in 1..1000000000",
        ),
        (
            text(HEADER, {"tick": 2.0, "kind": "found", "robot": "r0", "box": "b0"}),
            "tick: expected a whole number, found 2.0",
        ),
        (
            text(HEADER, {"tick": True, "kind": "found", "robot": "r0", "box": "b0"}),
            "tick: expected a whole number, found true",
        ),
        (
            text(
                HEADER,
                {"tick": 3, "kind": "found", "robot": "r0", "box": "b0"},
                {"tick": 2, "kind": "found", "robot": "r1", "box": "b0"},
            ),
            ":3: tick: 2 goes back from tick 3",
        ),
        (
            text(
                HEADER,
                {"tick": 3, "kind": "found", "robot": "r0", "box": "b0"},
                {"tick": 2, "kind": "end"},
            ),
            "the end tick 2 is before the last event's 3",
        ),
        (
            text(HEADER, {"tick": 0, "kind": "end"}, {"tick": 0, "kind": "end"}),
            ":3: a line after the end line",
        ),
        (text(HEADER, HEADER), ":2: a second header line"),
        (
            text(
                HEADER,
                {"tick": 1, "kind": "receive", "robot": "r0", "from": "r0", "message": "ready"},
            ),
            "never receives its own broadcast",
        ),
        (
            text(HEADER, {"tick": 1, "kind": "send", "robot": "r0", "message": "shout"}),
            "message: expected one of ready, declare",
        ),
        (
            text(
                HEADER,
                {
                    "tick": 1,
                    "kind": "send",
                    "robot": "r0",
                    "message": "accept",
                    "box": "b0",
                    "requester": "r0",
                },
            ),
            "a robot never names itself",
        ),
        (text(HEADER, {**REQUEST, "type": "light"}), "type: expected"),
        (
            text(HEADER, {**REQUEST, "type": ["heavy"]}),
            """:2: type: expected 'heavy' or 'fault', found ["heavy"]""",
        ),
        (
            text(
                HEADER,
                {
                    "tick": 1,
                    "kind": "activate",
                    "robot": "r0",
                    "task": "help",
                    "box": "b0",
                    "requester": "r0",
                },
            ),
            "a robot never helps itself",
        ),
        (
            text(
                HEADER,
                {
                    "tick": 1,
                    "kind": "activate",
                    "robot": "r0",
                    "task": "push",
                    "box": "b0",
                    "requester": "r1",
                },
            ),
            "a push behaviour has no requester",
        ),
        (
            text(HEADER, {"tick": 1, "kind": "fault", "robot": "r0", "fault": "partial"}),
            "'strength' is missing",
        ),
        (b'{"kind": "header", "kind": "end"}\n', "field 'kind' appears twice"),
        (
            text(HEADER, {"tick": 1, "kind": "fault", "robot": "r0", "fault": "partial"}).replace(
                b'"tick": 1', b'"tick": 1, "extra": [{"x": 1, "x": 2}]'
            ),
            ":2: extra[0]: field 'x' appears twice",
        ),
        (b'{"kind": "header", "version": NaN}\n', "NaN is not a number this format allows"),
        (b"[" * 100000 + b"\n", "the line is 100000 bytes long"),
        (b"[" * 60000 + b"\n", "not JSON"),
        (b"\x00\x01\x02garbage\n", "not JSON"),
    ],
)
def test_bad_logs_name_the_line_and_what_was_expected(data: bytes, needle: str) -> None:
    """Section 5: every malformed log is a LogError naming the file and the line."""
    message = error(data)
    assert message.startswith("run.jsonl:"), message
    assert needle in message, message


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=400))
@example(text(HEADER, {"kind": "end", "tick": 0}))  # so the branch of a valid log runs too
def test_the_reader_never_crashes_on_bytes(data: bytes) -> None:
    """Section 5: any bytes at all are a log or a LogError, never another exception. A
    LogError names the file and the line (only an empty log has no line to name); bytes that
    parse are a whole log: the header first, for this scenario, and the end line last."""
    log, message = None, ""
    try:
        log = parse_log(data, TWO, "fuzz.jsonl")
    except LogError as e:
        message = str(e)
    if log is None:  # refused: the message says where
        where = re.match(r"fuzz\.jsonl(?::(\d+))?: \S", message)
        assert where is not None, message
        if where[1] is None:
            assert data == b"", message
        else:
            assert 1 <= int(where[1]) <= data.count(b"\n") + 1, message
        return
    assert (log.source, log.scenario) == ("fuzz.jsonl", TWO.name)
    assert data.endswith(b"\n")
    assert log.end_line == data.count(b"\n")
    assert [line.tick for line in log.lines] == sorted(line.tick for line in log.lines)
    assert all(line.tick <= log.end for line in log.lines)


JSON = st.recursive(
    st.none() | st.booleans() | st.integers(-5, 30) | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=8,
)
FIELDS = st.sampled_from(LOG_FIELDS)
VALUES = st.one_of(
    st.sampled_from(
        [
            "r0",
            "r1",
            "b0",
            "send",
            "receive",
            "activate",
            "found",
            "moved",
            "push",
            "help",
            "request",
            "declare",
            "heavy",
            "crash",
        ]
    ),
    st.integers(0, 5),
    st.none(),
    st.booleans(),
    JSON,
)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.dictionaries(FIELDS, VALUES, max_size=7), max_size=5))
def test_the_reader_and_the_schema_agree_on_event_lines(objs: list[dict[str, object]]) -> None:
    """A line the reader takes is one the schema accepts (the reader checks more: ids)."""
    for obj in objs:
        data = text(HEADER, obj, {"tick": 10, "kind": "end"})
        try:
            parse_log(data, TWO)
        except LogError:
            continue
        jsonschema.validate(obj, SCHEMA)


def test_read_log_names_unreadable_files(tmp_path: Path) -> None:
    with pytest.raises(LogError, match="no such file"):
        read_log(tmp_path / "absent.jsonl", TWO)
    with pytest.raises(LogError, match="it is a directory"):
        read_log(tmp_path, TWO)


def test_a_log_is_read_a_line_at_a_time(tmp_path: Path) -> None:
    """Section 5: conform reads a log line by line: the events before a malformed line come
    out first, and the malformed line is refused when it is reached, naming it."""
    found = {"tick": 1, "kind": "found", "robot": "r0", "box": "b0"}
    path = tmp_path / "run.jsonl"
    path.write_bytes(text(HEADER, found, found) + b"{nope\n" + text({"tick": 1, "kind": "end"}))
    with open_log(path, TWO) as log:
        lines = iter(log)
        assert [next(lines).number, next(lines).number] == [2, 3]
        with pytest.raises(LogError, match=r"run\.jsonl:4: not JSON"):
            next(lines)


@pytest.mark.parametrize(
    "data",
    [
        b"[" * 100000 + b"\n",
        text(HEADER) + b"[" * 100000,
        text(HEADER)[:-1],
        text(HEADER),
        b"\n\n",
    ],
    ids=["a-long-line", "a-long-last-line", "no-line-end", "no-end-line", "empty-lines"],
)
def test_a_file_and_its_bytes_get_the_same_refusal(tmp_path: Path, data: bytes) -> None:
    """Section 5: reading a file line by line refuses it as parsing its bytes does."""
    path = tmp_path / "run.jsonl"
    path.write_bytes(data)
    with pytest.raises(LogError) as read:
        read_log(path, TWO)
    with pytest.raises(LogError) as parsed:
        parse_log(data, TWO, str(path))
    assert str(read.value) == str(parsed.value)


def test_a_log_too_large_is_refused_before_a_line_is_read(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Section 5: a file larger than the cap is refused before its first line is read (its
    first line is not JSON, and that is not what is said); a device of unknown size, once the
    cap is read."""
    monkeypatch.setattr(event_log, "MAX_LOG_BYTES", 100)
    path = tmp_path / "big.jsonl"
    path.write_bytes(b"{nope\n" * 20)
    with pytest.raises(LogError, match=r"big\.jsonl: cannot read the log: expected at most 100"):
        read_log(path, TWO)
    with pytest.raises(
        LogError, match=r"^/dev/zero: cannot read the log: expected at most 100 bytes, found more$"
    ):
        read_log("/dev/zero", TWO)


JSON = st.recursive(
    st.none() | st.integers() | st.text(max_size=3),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=3), inner, max_size=3)
    ),
    max_leaves=12,
)


@settings(max_examples=200, deadline=None)
@given(JSON, st.data())
def test_a_repeated_key_is_named_by_its_path(value: object, data: st.DataObject) -> None:
    """spec/trace-format.md section 4, spec/event-log.md section 5: a key twice in one object
    is named with the path of that object, found in any JSON value."""
    paths: list[tuple[str, dict[str, object]]] = []

    def walk(v: object, where: str) -> None:
        if isinstance(v, dict):
            paths.append((where, v))
            for k, item in v.items():
                walk(item, field_path(where, k))
        elif isinstance(v, list):
            for i, item in enumerate(v):
                walk(item, f"{where}[{i}]")

    walk(value, "")
    objects = [(where, obj) for where, obj in paths if obj]
    if not objects:
        return
    where, obj = data.draw(st.sampled_from(objects))
    key = next(iter(obj))
    marker = "@@twice@@"
    obj[marker] = None  # the repeat goes where the marker is
    text = json.dumps(value).replace(json.dumps(marker), json.dumps(key), 1)
    twice = f"field {key!r} appears twice"
    expected = f"{cut_path(where)}: {twice}" if where else twice
    with pytest.raises(Invalid) as raised:
        strict_json(text)
    # Only the edited object repeats a key (drawn keys are too short to be the marker).
    assert str(raised.value) == expected


# --- section 5: type confusion, every field of every line, every JSON type ---------------------
def _lines_of_every_shape() -> list[dict[str, object]]:
    """A valid line of every shape section 1 allows: the header, each event kind (each message
    kind for send and receive, push and help behaviours, a crash and a partial fault), the end.
    Of two-robots-one-heavy, r0 sending and r1 receiving."""
    messages: list[dict[str, object]] = [
        {"message": "ready"},
        {"message": "declare", "box": "b0", "requester": None, "jointly": False},
        {"message": "declare", "box": "b0", "requester": "r1", "jointly": True},
        {"message": "request", "box": "b0", "type": "heavy", "partner": "r1"},
        {"message": "accept", "box": "b0", "requester": "r1"},
        {"message": "prepared", "box": "b0", "requester": "r1"},
        {"message": "start", "box": "b0", "helper": "r1"},
        {"message": "done", "box": "b0"},
    ]
    push = {"task": "push", "box": "b0"}
    help_r1 = {"task": "help", "box": "b0", "requester": "r1"}
    on_r0 = {"tick": 1, "robot": "r0"}
    return [
        {**HEADER, "gaps": [[5, 6]], "source": "test"},
        *({**on_r0, "kind": "send", **m} for m in messages),
        *({"tick": 1, "robot": "r1", "kind": "receive", "from": "r0", **m} for m in messages),
        *({**on_r0, "kind": k, **b} for k in ("activate", "release") for b in (push, help_r1)),
        {**on_r0, "kind": "motivation", **push, "value": 3},
        {**on_r0, "kind": "motivation", **help_r1, "value": 0},
        {**on_r0, "kind": "found", "box": "b0"},
        {**on_r0, "kind": "fault", "fault": "crash"},
        {**on_r0, "kind": "fault", "fault": "partial", "strength": 1},
        {"tick": 1, "kind": "moved", "box": "b0", "remaining": 2},
        {"tick": 9, "kind": "end"},
    ]


SHAPES = _lines_of_every_shape()
WRONG_TYPES: list[object] = [
    None,
    True,
    False,
    0,
    1,
    -1,
    2.5,
    1.0,
    10**12,
    "",
    "r0",
    "bogus",
    [],
    ["heavy"],
    [1, 2],
    [[1, 2]],
    {},
    {"heavy": 1},
]
"""A value of every JSON type (null, booleans, integers in and out of range, fractions,
strings, lists and objects, empty and not), including ones that hash and compare equal to
a valid value (1 == 1.0 == True) and ones that cannot be hashed."""


OWN_TYPES: dict[str, tuple[type, ...]] = {
    "jointly": (bool,),
    "requester": (type(None),),  # a declaration's requester may be null
    "partner": (type(None),),
    **{f: (int,) for f in ("tick", "value", "strength", "remaining", "version")},
}
"""The JSON types a field may have besides a string: a value of its own type may be refused
for what it says with another field (a declaration jointly with no requester)."""


@pytest.mark.parametrize("shape", SHAPES, ids=lambda s: f"{s['kind']}-{'-'.join(s)}")
def test_every_field_of_every_line_refuses_a_value_of_the_wrong_type(
    shape: dict[str, object],
) -> None:
    """Section 5: a line's fields of the wrong JSON type (every field of every shape of line,
    every JSON type) are refused in one LogError naming the line and the field; never another
    exception. A value that is not a string never reaches a lookup, a comparison or a sum
    unchecked: its refusal names that very field."""
    header, end = SHAPES[0], SHAPES[-1]
    for field in shape:
        for value in WRONG_TYPES:
            line = {**shape, field: value}
            if shape is header:
                lines, number = [line, end], 1
            elif shape is end:
                lines, number = [header, line], 2
            else:
                lines, number = [header, line, end], 2
            try:
                parse_log(text(*lines), TWO, "fuzz.jsonl")
            except LogError as e:
                message = str(e)
                assert message.startswith(f"fuzz.jsonl:{number}: "), (field, value, message)
                if not isinstance(value, (str, *OWN_TYPES.get(field, ()))):
                    assert message.startswith(f"fuzz.jsonl:{number}: {field}: "), message
            # Anything but a LogError escapes and fails the test: that is the point.


@pytest.mark.parametrize("shape", SHAPES[1:-1], ids=lambda s: f"{s['kind']}-{'-'.join(s)}")
def test_the_oracle_fed_a_wrong_type_refuses_it_as_the_reader_does(
    shape: dict[str, object],
) -> None:
    """Section 5 and spec/conformance.md section 4: ``Oracle.feed`` takes the same JSON
    objects and refuses the same values with the same words, numbering the lines as a file
    does (the header is line 1): every field, every JSON type, a LogError or nothing."""
    for field in shape:
        for value in WRONG_TYPES:
            line = {**shape, field: value}
            try:
                parse_log(text(SHAPES[0], line, SHAPES[-1]), TWO, "fuzz.jsonl")
                read = None
            except LogError as e:
                read = str(e).removeprefix("fuzz.jsonl:")
            try:
                Oracle(TWO).feed(line)
                fed = None
            except LogError as e:
                fed = str(e).removeprefix("line ")
            if field == "kind" and read is not None and fed is not None:
                # A file's line may be a header or an end too; the oracle is fed events.
                read, fed = read.split(" (expected")[0], fed.split(" (expected")[0]
            assert fed == read, (field, value)


def test_the_oracle_refuses_a_header_or_an_end_of_the_wrong_type() -> None:
    """Section 5: the header's ``complete`` and ``gaps`` given to ``Oracle``, and the end tick
    given to ``finish``, are refused as in a log, naming the field."""
    said: list[str] = []
    for value in WRONG_TYPES:
        for field in ("complete", "gaps"):
            if not isinstance(value, (list, dict, str)):
                continue  # not iterable: not a value that the Iterable arguments can be
            try:
                Oracle(TWO, **{field: value})  # type: ignore[arg-type]
            except LogError as e:
                said.append(str(e))
                assert said[-1].startswith(f"header: {field}: "), said[-1]
        try:
            Oracle(TWO).finish(value)  # type: ignore[arg-type]
        except LogError as e:
            said.append(str(e))
            assert said[-1].startswith("end: "), said[-1]
    assert len(said) > len(WRONG_TYPES), "most of them are refused"


@pytest.mark.parametrize(
    ("line", "said"),
    [
        ({**REQUEST, "type": {"heavy": 1}}, "run.jsonl:2: type: expected 'heavy' or 'fault'"),
        (
            {**REQUEST, "kind": "bogus"},
            "run.jsonl:2: kind: unknown event kind 'bogus' (expected one of header, send,",
        ),
        ({**REQUEST, "tick": [1]}, "run.jsonl:2: tick: expected a whole number, found [1]"),
    ],
    ids=["type-object", "unknown-kind", "tick-list"],
)
def test_conform_refuses_a_wrong_type_with_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], line: dict[str, object], said: str
) -> None:
    """Section 5: on the command line, a value of the wrong type is one line on stderr and
    exit 2 (bad input), never a traceback and exit 1 (which a script reads as diverges)."""
    log = tmp_path / "run.jsonl"
    log.write_bytes(text(HEADER, line, {"tick": 9, "kind": "end"}))
    code = main(["conform", str(SCENARIO_DIR / "two-robots-one-heavy.yaml"), str(log)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1, err
    assert f"error: {log.parent}/{said}" in err, err


def test_a_repeated_key_deep_down_is_named_in_one_readable_line() -> None:
    """spec/event-log.md section 5: the path of a repeated key is cut in the middle to
    MAX_PATH characters (its start and the object that repeats the key are kept), and so is
    a long key: a 300-deep nesting is not a 1.9 KB line."""
    deep = '{"x": 1, "x": 2}'
    for _ in range(300):
        deep = f'{{"abcde": {deep}}}'
    line = text(HEADER).decode() + deep.replace('{"abcde"', '{"tick": 1, "abcde"', 1) + "\n"
    message = error(line.encode())
    where = message.removeprefix("run.jsonl:2: ").removesuffix(": field 'x' appears twice")
    assert len(where) == MAX_PATH, message
    assert where.startswith("abcde.abcde"), message
    assert where.endswith(".abcde.abcde"), message
    assert "..." in where
    long_key = "k" * 500
    with pytest.raises(Invalid) as raised:
        strict_json(f'{{"{long_key}": 1, "{long_key}": 2}}')
    assert len(str(raised.value)) <= MAX_PATH + len("field  appears twice"), str(raised.value)
