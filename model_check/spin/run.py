"""Running SPIN on the twin: ``spin -a``, the C compiler, pan, and what pan says
(spec/spin.md section 3).

A :class:`Build` is one scenario's twin in a folder: the model, pan's C source, and the
verifiers compiled from it, one per set of compile flags. :func:`run_pan` runs a verifier and
reads its report into a :class:`PanRun`; :func:`replay` runs it on its trail (``pan -r``) and
returns the lines the twin printed.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import signal
import subprocess
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from model_check.spin.generate import Twin, render
from reference.errors import HelpAllianceError, InputError
from reference.scenario import Scenario

MODEL = "model.pml"
VECTOR_BYTES = 4096  # pan's -DVECTORSZ: room for the largest state vector the twin renders


class SpinUnavailable(InputError):
    """SPIN or a C compiler is missing: the message says what to install (exit 2)."""


class SpinFailed(HelpAllianceError):
    """spin, the C compiler or pan failed in a way no input explains: a bug of the twin."""


@dataclass(frozen=True)
class Tools:
    spin: str
    cc: str


def tools() -> Tools:
    """The spin command and a C compiler, or :class:`SpinUnavailable` naming what is missing."""
    spin = shutil.which("spin")
    if spin is None:
        raise SpinUnavailable(
            "--engine spin: the spin command is not installed"
            " (Debian, Ubuntu: apt-get install spin; elsewhere: https://spinroot.com)"
        )
    wanted = os.environ.get("CC") or "gcc"
    cc = shutil.which(wanted) or shutil.which("cc")
    if cc is None:
        raise SpinUnavailable(
            f"--engine spin: no C compiler ({wanted}, cc) to compile SPIN's verifier"
            " (Debian, Ubuntu: apt-get install gcc)"
        )
    return Tools(spin, cc)


class Build:
    """One scenario's twin, generated with ``spin -a`` in ``folder``."""

    def __init__(
        self, scenario: Scenario, folder: Path, tools: Tools, optimise: str, text: str | None = None
    ) -> None:
        self.scenario = scenario
        self.optimise = optimise
        self.folder = folder
        self.tools = tools
        self.twin: Twin = render(scenario)
        # ``text`` replaces the rendered model: how a test shows that a rule changed in the
        # twin alone is caught (tests/test_spin.py)
        (folder / MODEL).write_text(self.twin.text if text is None else text, encoding="utf-8")
        _call([tools.spin, "-a", MODEL], folder, "spin -a")
        _exact_counts(folder / "pan.c")
        self.compile_seconds = 0.0
        self._built: dict[tuple[str, ...], Path] = {}

    def verifier(self, flags: Sequence[str]) -> Path:
        """pan compiled with ``flags`` (once per set of flags)."""
        key = tuple(flags)
        if key not in self._built:
            name = "pan-" + hashlib.sha256(" ".join(key).encode()).hexdigest()[:12]
            started = time.monotonic()
            command = [self.tools.cc, self.optimise, f"-DVECTORSZ={VECTOR_BYTES}", *key, "-o", name]
            _call([*command, "pan.c"], self.folder, "the C compiler")
            self.compile_seconds += time.monotonic() - started
            self._built[key] = self.folder / name
        return self._built[key]


_COUNTS = ("states, stored", "states, matched", "transitions (= stored+matched)")


def _exact_counts(source: Path) -> None:
    """Make pan print its counts in full: its ``%9.8g`` keeps eight digits, so from 10**8 on
    a count reads ``1.2345679e+08``, not exact (spec/spin.md section 1, "Counts")."""
    text = source.read_text(encoding="utf-8")
    for words in _COUNTS:
        if f'"%9.8g {words}' not in text:
            raise SpinFailed(f"pan's source in {source.parent} has no count '{words}' to print")
        text = text.replace(f'"%9.8g {words}', f'"%9.0f {words}')
    source.write_text(text, encoding="utf-8")


def _call(command: list[str], folder: Path, what: str) -> None:
    done = subprocess.run(command, cwd=folder, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        said = (done.stderr or done.stdout).strip().splitlines()
        raise SpinFailed(f"{what} failed on the twin in {folder}: {said[0] if said else done}")


@dataclass(frozen=True)
class PanRun:
    """What one run of pan reported."""

    stored: int
    matched: int
    depth: int
    vector: int  # bytes of one state vector
    seconds: float
    memory_mib: float  # pan's "total actual memory usage"
    states_mib: float  # pan's "actual memory usage for states": the state store alone
    hash_factor: float  # bitstate: table bits per state (pan: best if > 100); else 0
    assertion: int | None  # n of the twin's "viol != n" that failed
    invalid_end: bool  # a state that is not terminal has no successor
    acceptance: bool  # an acceptance cycle (with -a)
    truncated: bool  # "max search depth too small": part of the graph was not explored
    out_of_memory: bool  # MEMLIM, or pan could not allocate
    timed_out: bool
    interrupted: bool
    output: str
    incomplete: bool = False  # pan's "Search not completed", whatever the reason
    decided: bool = False  # stopped at an error once nothing was left to judge

    @property
    def stopped(self) -> str | None:
        """The bound that cut the search short (the Python explorer's words), or None."""
        if self.decided:
            return "decided"
        if self.interrupted:
            return "interrupted"
        if self.timed_out:
            return "max-seconds"
        if self.out_of_memory:
            return "max-memory"
        if self.truncated:
            return "max-depth"
        if self.incomplete:  # pan stopped for a reason not named above (a signal from outside)
            return "interrupted"
        return None


_NUMBER = {
    "stored": re.compile(r"^\s*(\d+) states, stored", re.M),
    "matched": re.compile(r"^\s*(\d+) states, matched", re.M),
    "vector": re.compile(r"State-vector (\d+) byte"),
    "depth": re.compile(r"depth reached (\d+)"),
}
_MEMORY = re.compile(r"^\s*([\d.]+)\s+total actual memory usage", re.M)
_FACTOR = re.compile(r"hash factor: ([\d.e+]+)")
_STORE = re.compile(r"^\s*([\d.]+)\s+actual memory usage for states", re.M)
_ASSERTION = re.compile(r"assertion violated \((.*?)\)")
_CHECK = re.compile(r"viol!=(\d+)")


Watch = Callable[[int, int, int, float], None]
"""Told pan's progress, each million states: states, transitions, depth, MiB."""
_PROGRESS = re.compile(
    r"^Depth=\s*(\d+) States=\s*([\d.e+]+) Transitions=\s*([\d.e+]+) Memory=\s*([\d.]+)"
)


def run_pan(
    verifier: Path,
    args: Sequence[str],
    checks: int,
    timeout: float | None,
    printing: bool = False,
    watch: Watch | None = None,
) -> PanRun:
    """Run ``verifier`` with pan's ``args`` and the twin's checks ``checks`` (HA_CHECK).

    A run past ``timeout`` seconds is sent SIGINT, on which pan stops and reports what it
    has. SIGINT or SIGTERM to this process is passed on to pan as SIGINT (pan reports only on
    SIGINT), so a run ended from outside, by Ctrl-C to the process group or by a signal to
    this process alone, is reported with pan's numbers, ``interrupted`` (spec/spin.md
    section 3). With ``printing`` (and a verifier built with -DPRINTF) the twin prints every
    tick it takes into the output (HA_PRINT). ``watch`` is told pan's progress as it
    reports it.
    """
    env = {**os.environ, "HA_CHECK": str(checks)}
    env.pop("HA_PRINT", None)
    if printing:
        env["HA_PRINT"] = "1"
    started = time.monotonic()
    interrupted = False
    lines: list[str] = []
    with subprocess.Popen(
        [str(verifier), *args],
        cwd=verifier.parent,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    ) as pan:
        assert pan.stdout is not None

        def forward(*_: object) -> None:
            # pan may have had Ctrl-C already: a second SIGINT waits while pan's handler
            # reports, and that handler ends pan
            nonlocal interrupted
            interrupted = True
            pan.send_signal(signal.SIGINT)

        # only the main thread receives signals (and may set their handlers)
        main = threading.current_thread() is threading.main_thread()
        before = (
            {s: signal.signal(s, forward) for s in (signal.SIGINT, signal.SIGTERM)} if main else {}
        )
        rang = threading.Event()

        def ring() -> None:
            rang.set()
            pan.send_signal(signal.SIGINT)

        alarm = threading.Timer(timeout, ring) if timeout is not None else None
        if alarm is not None:
            alarm.start()
        try:
            while True:
                line = pan.stdout.readline()
                if not line:
                    break
                lines.append(line)
                shown = _PROGRESS.match(line)
                if watch is not None and shown is not None:
                    depth, states, steps, memory = shown.groups()
                    watch(int(float(states)), int(float(steps)), int(depth), float(memory))
            pan.wait()
        finally:
            for s, handler in before.items():
                signal.signal(s, handler)
            if alarm is not None:
                alarm.cancel()
    timed_out = (
        alarm is not None
        and alarm.finished.is_set()
        and not interrupted
        and (time.monotonic() - started >= (timeout or 0))
    )
    output = "".join(lines)
    seconds = time.monotonic() - started
    numbers = {k: int(m.group(1)) if (m := rx.search(output)) else 0 for k, rx in _NUMBER.items()}
    memory = _MEMORY.search(output)
    store = _STORE.search(output)
    assertion = None
    for text in _ASSERTION.findall(output):
        check = _CHECK.fullmatch(text.replace(" ", ""))
        if check is None:  # the twin's own bounds (CAP, MAXSENT): a bug, never a verdict
            raise SpinFailed(f"the twin broke its own bound: assertion violated ({text})")
        assertion = int(check.group(1))
    cut = timed_out or interrupted or "MEMLIM bound" in output or "out of memory" in output
    if not _NUMBER["stored"].search(output) and not cut:
        last = output.strip().splitlines()[-1:] or [f"exit code {pan.returncode}"]
        raise SpinFailed(f"pan ended without its report: {last[0]}")
    return PanRun(
        stored=numbers["stored"],
        matched=numbers["matched"],
        depth=numbers["depth"],
        vector=numbers["vector"],
        seconds=seconds,
        memory_mib=float(memory.group(1)) if memory else 0.0,
        states_mib=float(store.group(1)) if store else 0.0,
        hash_factor=float(factor.group(1)) if (factor := _FACTOR.search(output)) else 0.0,
        assertion=assertion,
        invalid_end=re.search(r"^pan:\d+: invalid end state", output, re.M) is not None,
        acceptance=re.search(r"^pan:\d+: acceptance cycle", output, re.M) is not None,
        truncated="max search depth too small" in output,
        out_of_memory="MEMLIM bound" in output or "out of memory" in output,
        timed_out=timed_out,
        interrupted=interrupted,
        output=output,
        incomplete="Search not completed" in output,
    )


@dataclass(frozen=True)
class Replay:
    """What the twin printed while pan replayed its trail, and where the never claim was."""

    lines: list[str]  # C and S lines, and <<<<<START OF CYCLE>>>>> for a lasso
    claim_line: int | None  # the line of the model the claim ended on


def replay(verifier: Path, checks: int) -> Replay:
    """Run ``verifier`` on its trail (``pan -r``)."""
    env: Mapping[str, str] = {**os.environ, "HA_CHECK": str(checks)}
    done = subprocess.run(
        [str(verifier), "-r", "-n"],
        cwd=verifier.parent,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    out = done.stdout.splitlines()
    claim = [int(m.group(1)) for line in out if (m := re.search(r"\(never_0\)\s+\S+:(\d+)", line))]
    lines = [line for line in out if re.match(r"[CS] -?\d", line) or "START OF CYCLE" in line]
    return Replay(lines, claim[-1] if claim else None)
