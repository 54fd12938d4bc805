"""The command line (README.md): timeline, ITF output, exit codes, clear errors."""

from __future__ import annotations

import dataclasses
import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from model_check import commands, counterexample
from model_check.cli import main
from model_check.commands import UsageError
from model_check.conformance.oracle import BoundHit, Divergence
from model_check.counterexample import TraceError, trace_path
from reference.errors import HelpAllianceError, InputError
from reference.formats import event_log
from reference.io import Output
from reference.scenario_yaml import load_scenario

from .conftest import STANDARD, cli
from .test_check import EXPECTED

ITF_VARS = ["tick", "robots", "boxes", "channel", "losses_left", "fired", "clock"]


def test_simulate_runs_the_default_scenario() -> None:
    """README's first command: no argument runs the bundled default scenario."""
    done = cli("simulate")
    assert done.returncode == 0, done.stderr
    assert "scenario three-robots-one-heavy" in done.stdout
    assert "t=1\n" in done.stdout
    assert "mission complete at tick" in done.stdout


def test_version_names_the_installed_package() -> None:
    """README, "Command line": --version prints the installed version (pyproject.toml), exit 0."""
    import importlib.metadata

    done = cli("--version")
    assert (done.returncode, done.stderr) == (0, "")
    assert done.stdout == f"help-alliance {importlib.metadata.version('help-alliance')}\n"


@pytest.mark.parametrize("path", STANDARD, ids=[p.stem for p in STANDARD])
def test_simulate_writes_a_valid_itf_trace(path: Path, tmp_path: Path) -> None:
    """spec/trace-format.md: vars, states with every var, #meta with index, step and choice;
    the heavy box's handshake messages appear in the timeline."""
    out = tmp_path / "t.itf.json"
    done = cli("simulate", str(path), "--seed", "1", "--out", str(out))
    may_crash = "crash" in path.read_text()
    complete = "mission complete at tick" in done.stdout
    assert done.returncode == (0 if complete else 1), done.stderr
    assert complete or may_crash, "only a crash may leave a standard mission unfinished"
    trace = json.loads(out.read_text())
    assert trace["vars"] == ITF_VARS
    assert trace["#meta"]["format"] == "ITF"
    for t, state in enumerate(trace["states"]):
        assert set(ITF_VARS) <= set(state)
        assert state["#meta"]["index"] == t == state["tick"]
        assert ("choice" in state["#meta"]) == (t > 0)
    for kind in ("request(", "accept(", "prepared(", "start(", "done("):
        assert kind in done.stdout or may_crash


def test_bad_scenario_exits_2_with_the_field_and_no_traceback(tmp_path: Path) -> None:
    """spec/scenario-format.md section 4: the error names file, line and field."""
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "name: bad\nparams:\n  theta: 0\nrobots: [{id: r0, strength: 1}]\n"
        "boxes: [{id: b0, weight: 1, distance: 1}]\n"
    )
    done = cli("simulate", str(bad))
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert f"{bad}:3: params.theta" in done.stderr


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("simulate", "--ticks", "0"), "expected a number >= 1"),
        (("simulate", "--seed", "x"), "expected a whole number"),
        (("simulate", "/no/such/scenario.yaml"), "/no/such/scenario.yaml"),
        (("simulate", "--out", "/no/such/dir/t.itf.json"), "--out"),
    ],
)
def test_bad_arguments_exit_2(args: tuple[str, ...], needle: str) -> None:
    done = cli(*args)
    assert done.returncode == 2
    assert needle in done.stderr
    assert "Traceback" not in done.stderr


def test_an_incomplete_mission_exits_1() -> None:
    """README, exit codes: 1 when the tick budget ends before the mission."""
    done = cli("simulate", "--ticks", "5", "--quiet")
    assert done.returncode == 1
    assert "mission not complete after 5 ticks" in done.stdout


TWO = str(STANDARD[0].parent / "two-robots-one-heavy.yaml")
TRACES = Path(__file__).resolve().parent.parent / "traces"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("check", TWO, "--max-seconds", "inf"), "at most 1e+09, found inf"),
        (("check", TWO, "--max-seconds", "nan"), "found nan"),
        (("conform", TWO, "x.jsonl", "--max-seconds", "1e400"), "found 1e400"),
        (("bench", "--rung-seconds", "1e20"), "at most 1e+09, found 1e20"),
        (("check", TWO, TWO), "scenario two-robots-one-heavy again"),
        (("simulate", TWO, "--out", TWO), "--out"),
    ],
)
def test_bad_bounds_and_clashing_files_exit_2(args: tuple[str, ...], needle: str) -> None:
    """README, "Command line": a bound must be finite (spec/checking.md section 1), and no
    output may overwrite an input or another output (spec/simulation.md section 1)."""
    done = cli(*args)
    assert done.returncode == 2, done.stdout
    assert needle in done.stderr
    assert "Traceback" not in done.stderr


def test_an_unwritable_out_is_refused_before_exploring(tmp_path: Path) -> None:
    """spec/checking.md section 5: --out is tried first, so no verdict is lost to it."""
    blocker = tmp_path / "file"
    blocker.write_text("")
    done = cli("check", TWO, "--mutant", "no-help", "--out", str(blocker / "sub"), "--json")
    assert done.returncode == 2
    assert f"--out {blocker / 'sub'}: cannot write there" in done.stderr
    assert done.stdout == ""


def test_a_folder_where_a_counterexample_goes_is_refused_before_exploring(tmp_path: Path) -> None:
    """spec/checking.md section 5: a counterexample file name taken by a folder is found
    before the run, named with the flag and the property, not after the exploration."""
    taken = tmp_path / "two-robots-one-heavy.mission-completes.no-help.itf.json"
    taken.mkdir()
    done = cli("check", TWO, "--mutant", "no-help", "--out", str(tmp_path), "--json")
    assert done.returncode == 2
    assert f"--out {tmp_path}: expected a regular file or nothing at {taken}" in done.stderr
    assert "counterexample of mission-completes would go, found a folder" in done.stderr
    assert done.stdout == ""


def test_a_trace_names_an_outside_scenario_relative_to_itself(tmp_path: Path) -> None:
    """spec/trace-format.md section 4: a scenario outside the repository is named relative
    to the trace's folder, so the trace replays from any folder, and moves with it."""
    (tmp_path / "in").mkdir()
    scenario = tmp_path / "in" / "mine.yaml"
    scenario.write_text(Path(TWO).read_text())
    out = tmp_path / "out" / "t.itf.json"
    out.parent.mkdir()
    done = cli("simulate", str(scenario), "--quiet", "--out", str(out))
    assert done.returncode in (0, 1), done.stderr
    assert json.loads(out.read_text())["#meta"]["scenario-file"] == "../in/mine.yaml"
    moved = tmp_path / "moved"
    moved.mkdir()
    for folder in ("in", "out"):
        (tmp_path / folder).rename(moved / folder)
    # The tests run in the repository's folder: neither that nor the trace's is the other.
    replayed = cli("replay", str(moved / "out" / "t.itf.json"), "--quiet")
    assert replayed.returncode == 0, replayed.stdout + replayed.stderr
    (moved / "in" / "mine.yaml").unlink()
    missing = cli("replay", str(moved / "out" / "t.itf.json"), "--quiet")
    assert missing.returncode == 2
    assert (
        "#meta.scenario-file: expected a scenario file, relative to the trace's folder or to the"
        " repository (or give --scenario), found '../in/mine.yaml', in neither" in missing.stderr
    )


def test_a_reader_that_stops_early_loses_no_file_and_no_exit_code(tmp_path: Path) -> None:
    """README, exit codes: ``check ... | head -1`` still writes every counterexample and
    exits 1 for the violation, though its reader went away after one line."""
    command = ["check", TWO, "--mutant", "no-help", "--out", str(tmp_path)]
    run = subprocess.Popen(
        [sys.executable, "-m", "model_check", *command],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert run.stdout is not None
    assert run.stderr is not None
    run.stdout.readline()
    run.stdout.close()  # the reader goes
    assert run.wait() == 1
    assert "Traceback" not in run.stderr.read().decode()
    violated = EXPECTED["two-robots-one-heavy"]["no-help"]  # spec/properties.md 4.1
    assert len(list(tmp_path.glob("*.itf.json"))) == len(violated)


def test_a_simulated_trace_replays_without_naming_its_scenario(tmp_path: Path) -> None:
    """spec/simulation.md section 1: the trace names its scenario file."""
    out = tmp_path / "t.itf.json"
    assert cli("simulate", TWO, "--quiet", "--out", str(out)).returncode == 0
    done = cli("replay", str(out), "--quiet")
    assert done.returncode == 0, done.stderr
    assert "confirmed" in done.stdout


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_a_failed_write_to_a_device_names_the_device() -> None:
    """spec/simulation.md section 1: a target that is not a regular file is written into
    (not replaced), and a write that fails there names that file."""
    done = cli("simulate", TWO, "--quiet", "--out", "/dev/full")
    assert done.returncode == 2
    assert done.stderr == "help-alliance: error: /dev/full: No space left on device\n"
    assert Path("/dev/full").is_char_device()


def test_a_trace_larger_than_replay_reads_is_refused_not_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """spec/simulation.md section 3: simulate writes no trace larger than the reader takes
    (MAX_TRACE_BYTES, spec/trace-format.md section 4). A trace of exactly the limit is
    written and replays; a byte more is refused as it is written, exit 2, with the limit and
    fewer ticks in the message, and leaves no file. The limit is lowered here; 256 MiB is
    the same rule, only slower to reach."""
    first = tmp_path / "first.itf.json"
    assert main(["simulate", TWO, "--quiet", "--out", str(first)]) == 0
    size = first.stat().st_size
    monkeypatch.setattr(counterexample, "MAX_TRACE_BYTES", size)
    out = tmp_path / "t.itf.json"
    assert main(["simulate", TWO, "--quiet", "--out", str(out)]) == 0
    assert out.read_bytes() == first.read_bytes()
    assert main(["replay", str(out), "--quiet"]) == 0
    capsys.readouterr()
    monkeypatch.setattr(counterexample, "MAX_TRACE_BYTES", size - 1)
    refused = tmp_path / "refused.itf.json"
    assert main(["simulate", TWO, "--quiet", "--out", str(refused)]) == 2
    assert capsys.readouterr().err == (
        "help-alliance: error: --ticks 200: stopped at tick 14, the trace for --out would be"
        f" larger than {size - 1} bytes, the most replay reads: expected fewer ticks\n"
    )
    assert sorted(tmp_path.iterdir()) == [first, out]


def test_a_log_larger_than_conform_reads_is_refused_and_takes_the_trace_with_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """spec/simulation.md section 4: the log is written as the run goes, under the limit the
    oracle reads (MAX_LOG_BYTES, spec/event-log.md section 5); past it the run stops, exit
    2, and neither file is put in place: an old trace at --out stays as it was."""
    log = tmp_path / "first.jsonl"
    assert main(["simulate", TWO, "--quiet", "--log", str(log)]) == 0
    size = log.stat().st_size
    out = tmp_path / "t.itf.json"
    out.write_text("old")
    monkeypatch.setattr(event_log, "MAX_LOG_BYTES", size - 1)
    capsys.readouterr()
    refused = tmp_path / "refused.jsonl"
    assert main(["simulate", TWO, "--quiet", "--out", str(out), "--log", str(refused)]) == 2
    assert capsys.readouterr().err.startswith(
        "help-alliance: error: --ticks 200: stopped at tick 14, the event log for --log would"
        f" be larger than {size - 1} bytes, the most conform reads: expected fewer ticks"
    )
    assert sorted(tmp_path.iterdir()) == [log, out]
    assert out.read_text() == "old"
    monkeypatch.setattr(event_log, "MAX_LOG_BYTES", size)
    assert main(["simulate", TWO, "--quiet", "--out", str(out), "--log", str(refused)]) == 0
    assert refused.read_bytes() == log.read_bytes()


def test_a_symbolic_link_replaces_its_file_and_stays(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """spec/simulation.md section 3: --out naming a link replaces the file the link names,
    whole or not at all, keeping its mode; the link stays and the trace replays by either
    name. A run that fails leaves that file as it was."""
    (tmp_path / "far").mkdir()
    real = tmp_path / "far" / "real.itf.json"
    real.write_text("precious")
    real.chmod(0o600)
    link = tmp_path / "t.itf.json"
    link.symlink_to(Path("far") / "real.itf.json")
    monkeypatch.setattr(counterexample, "MAX_TRACE_BYTES", 1000)
    assert main(["simulate", TWO, "--quiet", "--out", str(link)]) == 2
    assert real.read_text() == "precious"
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["far", "real.itf.json", "t.itf.json"]
    monkeypatch.undo()
    assert main(["simulate", TWO, "--quiet", "--out", str(link)]) == 0
    assert link.is_symlink()
    assert real.stat().st_mode & 0o777 == 0o600
    for name in (link, real):
        assert main(["replay", str(name), "--quiet"]) == 0
    capsys.readouterr()


@pytest.mark.parametrize("how", ["stdout", "hard link", "link to a hard link"])
def test_an_output_that_is_an_input_by_another_name_is_refused(how: str, tmp_path: Path) -> None:
    """spec/simulation.md section 3: outputs are told apart from the scenario and the
    standard output as files, not as names."""
    scenario = tmp_path / "s.yaml"
    scenario.write_text(Path(TWO).read_text())
    if how == "stdout":
        target, taken = "/dev/stdout", "the standard output"
    else:
        (tmp_path / "h.yaml").hardlink_to(scenario)
        target, taken = str(tmp_path / "h.yaml"), "the scenario"
        if how == "link to a hard link":
            (tmp_path / "l").symlink_to("h.yaml")
            target = str(tmp_path / "l")
    with (tmp_path / "stdout.txt").open("w") as stdout:
        done = subprocess.run(
            [sys.executable, "-m", "model_check", "simulate", str(scenario), "--log", target],
            stdout=stdout,
            stderr=subprocess.PIPE,
            text=True,
            check=False,
        )
    assert done.returncode == 2
    assert (
        done.stderr == f"help-alliance: error: --log {target}: expected a file other than {taken}\n"
    )
    assert scenario.read_text() == Path(TWO).read_text()


@pytest.mark.parametrize("kind", ["fifo", "link", "long"])
def test_what_keeps_a_counterexample_out_is_refused_before_exploring(
    kind: str, tmp_path: Path
) -> None:
    """spec/checking.md section 5: a pipe, a link or a name too long where a counterexample
    would go is refused before the run (a pipe would block the run at its end, a link to
    /dev/full lose its verdicts), with the flag, the place and what was found."""
    scenario = load_scenario(TWO)
    if kind == "long":
        scenario = dataclasses.replace(scenario, name="x" * 210)
        file = tmp_path / "long.yaml"
        file.write_text(Path(TWO).read_text().replace(load_scenario(TWO).name, scenario.name))
    else:
        file = Path(TWO)
    out = tmp_path / "out"
    out.mkdir()
    target = trace_path(out, dataclasses.replace(scenario, mutant="no-help"), "no-deadlock")
    if kind == "fifo":
        os.mkfifo(target)
    elif kind == "link":
        target.symlink_to("/dev/full")
    done = cli("check", str(file), "--mutant", "no-help", "--out", str(out), "--json")
    assert done.returncode == 2, done.stderr
    found = {
        "fifo": "found a pipe, a device or a socket",
        "link": "found a symbolic link",
        "long": "found a name longer than the 255 bytes a file name may have here",
    }[kind]
    assert f"--out {out}: expected a regular file or nothing at " in done.stderr
    assert found in done.stderr
    assert done.stdout == ""


def test_sigterm_leaves_no_temporary_file(tmp_path: Path) -> None:
    """spec/simulation.md section 1: SIGTERM (what ``timeout`` sends) ends a run as Ctrl-C
    does: no temporary file is left beside the target, and the exit is 128 + 15."""
    crash = str(STANDARD[0].parent / "two-robots-one-heavy-crash.yaml")
    out = tmp_path / "t.itf.json"
    args = ["simulate", crash, "--ticks", "10000000", "--quiet", "--out", str(out)]
    running = subprocess.Popen([sys.executable, "-m", "model_check", *args])
    for _ in range(600):  # until the temporary file is there: the run has begun
        if any(tmp_path.iterdir()):
            break
        time.sleep(0.05)
    running.send_signal(signal.SIGTERM)
    assert running.wait(timeout=60) == 128 + signal.SIGTERM
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("simulate", "--ticks", "0"), "help-alliance simulate: error: argument --ticks:"),
        (("simulate", "--seed", "-1"), "argument --seed: expected a number >= 0, found -1"),
        (("check", "--max-seconds", "nan"), "help-alliance check: error: argument"),
        (("simulate", "--ticks", " 5"), "expected a whole number, found ' 5'"),
        (("simulate", "--ticks", "\u0663"), "expected a whole number, found '\u0663'"),
        (("check", "--out", ""), "--out '': expected a folder name, found an empty one"),
    ],
)
def test_a_bad_flag_is_told_in_one_line(args: tuple[str, ...], message: str) -> None:
    """README, "Command line": a bad flag is bad input like any other: one line, exit 2."""
    done = cli(*args)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1
    assert message in done.stderr


def test_a_failing_standard_output_loses_no_counterexample(tmp_path: Path) -> None:
    """spec/checking.md section 5: counterexamples are written before the verdicts are
    printed, so a standard output that fails (a full disk) costs the table, not the files."""
    command = ["check", TWO, "--mutant", "no-help", "--out", str(tmp_path), "--quiet"]
    with open("/dev/full", "w") as full:
        done = subprocess.run(
            [sys.executable, "-m", "model_check", *command],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            check=False,
        )
    assert done.returncode == 2
    assert done.stderr == "help-alliance: error: the standard output: No space left on device\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        p.name for p in (TRACES).glob("two-robots-one-heavy.*.no-help.itf.json")
    )


def test_neither_file_is_placed_unless_both_are_whole(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """spec/simulation.md section 3: both outputs are finished before either is placed, so a
    trace that fails at its last flush (a full disk) leaves the old log too."""
    out, log = tmp_path / "t.itf.json", tmp_path / "l.jsonl"
    out.write_text("old trace")
    log.write_text("old log")
    finish = Output.finish

    def full(self: Output) -> None:
        if self.target == out:
            raise OSError(errno.ENOSPC, "No space left on device", str(out))
        finish(self)

    monkeypatch.setattr(Output, "finish", full)
    assert main(["simulate", TWO, "--quiet", "--out", str(out), "--log", str(log)]) == 2
    assert f"{out}: No space left on device" in capsys.readouterr().err
    assert (out.read_text(), log.read_text()) == ("old trace", "old log")
    assert sorted(tmp_path.iterdir()) == [log, out]


def test_a_counterexample_that_cannot_be_written_loses_no_verdict(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """spec/checking.md section 5: a disk that fills while counterexamples are written costs
    those files, not the verdicts: every verdict is printed, then the error, exit 2."""
    written = commands.write_counterexample

    def full(path: Path, *rest: Any) -> Any:
        if "mission-completes" in path.name:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return written(path, *rest)

    monkeypatch.setattr(commands, "write_counterexample", full)
    assert main(["check", TWO, "--mutant", "no-help", "--out", str(tmp_path), "--quiet"]) == 2
    shown = capsys.readouterr()
    (verdict,) = [ln for ln in shown.out.splitlines() if ln.startswith("  mission-completes")]
    assert "VIOLATED" in verdict
    assert "counterexample not written: " in shown.out
    assert shown.err.endswith(
        ": No space left on device: 1 counterexample(s) not written (the verdicts printed stand)\n"
    )
    violated = EXPECTED["two-robots-one-heavy"]["no-help"]  # spec/properties.md 4.1
    assert len(list(tmp_path.iterdir())) == len(violated) - 1


def test_a_refused_check_makes_no_folder(tmp_path: Path) -> None:
    """spec/checking.md section 5: --out is made only once every check before the run has
    passed, so a refusal leaves no folder behind."""
    file = tmp_path / "long.yaml"
    name = load_scenario(TWO).name
    file.write_text(Path(TWO).read_text().replace(name, "x" * 230))
    out = tmp_path / "new" / "deep"
    done = cli("check", str(file), "--mutant", "no-help", "--out", str(out), "--json")
    assert done.returncode == 2
    assert "a name longer than" in done.stderr
    assert sorted(tmp_path.iterdir()) == [file]


def test_bad_input_is_an_input_error_and_nothing_else_is() -> None:
    """README "Command line": what the user must fix is an InputError (exit 2, one line); a
    divergence and a bound hit are verdicts, raised on purpose but not input errors."""
    assert issubclass(UsageError, InputError)
    assert issubclass(TraceError, InputError)
    for verdict in (Divergence, BoundHit):
        assert issubclass(verdict, HelpAllianceError)
        assert not issubclass(verdict, InputError)


def test_check_and_replay_count_a_lasso_alike(tmp_path: Path) -> None:
    """spec/checking.md section 5: a run's length counts every step, the one that closes a
    lasso included, in check's text and in replay of the file it wrote."""
    args = (TWO, "--mutant", "no-help", "--property", "mission-completes", "--out", str(tmp_path))
    checked = cli("check", *args, "--quiet")
    assert checked.returncode == 1, checked.stderr
    (trace,) = tmp_path.glob("*.itf.json")
    loop = json.loads(trace.read_text())["loop"]
    recorded = len(json.loads(trace.read_text())["states"]) - 1
    length = f"{recorded + 1} steps, the last back to state {loop}"
    assert f"counterexample: {trace} ({length})" in checked.stdout
    replayed = cli("replay", str(trace), "--quiet")
    assert replayed.returncode == 0, replayed.stderr
    assert f"{trace}: confirmed: {length} (scenario two-robots-one-heavy)" in replayed.stdout
