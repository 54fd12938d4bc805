"""Writing traces (spec/trace-format.md section 1): the text of a trace is ``json.dumps`` of the
whole trace though it is written state by state, and a trace is put in place whole or not at
all (reference.io.Output). Reading traces back is test_check.py's and test_properties.py's."""

from __future__ import annotations

import errno
import json
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model_check.strategies import runs, scenarios
from reference.errors import TooLarge
from reference.formats.itf import trace_text, trace_to_itf
from reference.io import write_text
from reference.model import initial

META_TEXT = st.text(st.characters(blacklist_characters="\0"), max_size=6)
"""Any text a trace's #meta may hold: a scenario file's name has no NUL, but may have
anything else (quotes, newlines, non-ASCII)."""


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_the_trace_text_is_json_dumps_of_the_whole_trace(data: st.DataObject) -> None:
    """spec/trace-format.md section 1: a trace is written state by state, and the text is the
    one ``json.dumps(trace, indent=1)`` makes of the whole trace at once (what simulate and
    check wrote before): any run, of one state or many, with a loop or not, with any more
    fields in #meta."""
    sc = data.draw(scenarios(), "scenario")
    path = data.draw(runs(sc, max_ticks=12), "path")
    loop = data.draw(st.none() | st.integers(0, len(path)), "loop")
    meta = data.draw(st.dictionaries(META_TEXT, META_TEXT | st.integers(), max_size=3), "meta")
    lazy, whole = (trace_to_itf(sc, initial(sc), iter(path), "test", loop) for _ in range(2))
    for trace in (lazy, whole):
        trace["#meta"].update(meta)
    expected = json.dumps({**whole, "states": list(whole["states"])}, indent=1) + "\n"
    assert "".join(trace_text(lazy)) == expected


class Stop(Exception):
    """A run that stops while its trace is written."""


@pytest.mark.parametrize(
    "failure",
    [Stop(), KeyboardInterrupt(), OSError(errno.ENOSPC, "No space left on device")],
    ids=["error", "ctrl-c", "oserror-of-the-run"],
)
def test_a_run_that_fails_while_its_trace_is_written_leaves_no_file(
    tmp_path: Path, failure: BaseException
) -> None:
    """spec/trace-format.md section 1 and spec/simulation.md section 3: the trace is written
    as the run goes, into a temporary file renamed into place at the end, so a run that stops
    on the way (an error, Ctrl-C) leaves neither half a trace nor the temporary file, and a
    trace it would have replaced is as it was. The run's own error passes as it is: one of
    printing the timeline is not named as the trace's."""
    target = tmp_path / "t.itf.json"
    target.write_text("the trace before")

    def pieces() -> Iterator[str]:
        yield "x" * 100_000  # past any buffer: the temporary file has been written into
        raise failure

    with pytest.raises(type(failure)) as raised:
        write_text(target, pieces())
    assert raised.value is failure
    assert target.read_text() == "the trace before"
    assert list(tmp_path.iterdir()) == [target]


def test_text_over_the_limit_is_refused_before_it_is_written(tmp_path: Path) -> None:
    """spec/simulation.md section 3: text larger than the limit it is written under is
    refused as the byte that passes it comes, and leaves no file; text of exactly the limit
    is written."""
    target = tmp_path / "t.itf.json"
    with pytest.raises(TooLarge):
        write_text(target, iter(["ab", "cd", "e"]), limit=4)
    assert list(tmp_path.iterdir()) == []
    write_text(target, iter(["ab", "cd"]), limit=4)
    assert target.read_text() == "abcd"
