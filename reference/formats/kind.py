"""Which of the two run formats a file holds, told by its content, not its name (issue 16
section 4): ``conform`` reads an ITF trace whatever it is called, and ``replay`` given an
event log names the command that takes one."""

from __future__ import annotations

import json
import os

from reference.formats.event_log import FORMAT, MAX_LINE

ITF = "an ITF trace"
LOG = "an event log"


def file_kind(path: str) -> str | None:
    """``LOG`` when the first line is an event log's header (``"format":
    "help-alliance-events"``); ``ITF`` when it is a JSON object with ``states`` or ``vars``, or
    opens one over more lines (a lone ``{``, as ``json.dumps(indent=...)`` writes); None when
    neither, or when the file is not a regular one (what is read from a pipe here would be lost
    to the reader), so the reader that follows says what is wrong."""
    if not os.path.isfile(path):
        return None
    try:
        with open(path, "rb") as stream:
            first = stream.readline(MAX_LINE + 1)
    except OSError:
        return None
    if first.strip() == b"{":
        return ITF
    try:
        head = json.loads(first)
    except (ValueError, RecursionError):  # a longer line cut short, not JSON, too deep
        opens = first.lstrip().startswith(b"{")
        return ITF if opens and (b'"states"' in first or b'"vars"' in first) else None
    if isinstance(head, dict) and head.get("format") == FORMAT:
        return LOG
    if isinstance(head, dict) and ("states" in head or "vars" in head):
        return ITF
    return None
