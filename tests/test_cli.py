"""The command line (README.md): timeline, ITF output, exit codes, clear errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from model_check import counterexample
from model_check.cli import main

from .conftest import STANDARD, cli

ITF_VARS = ["tick", "robots", "boxes", "channel", "losses_left", "fired", "clock"]


def test_simulate_runs_the_default_scenario() -> None:
    """README's first command: no argument runs the bundled default scenario."""
    done = cli("simulate")
    assert done.returncode == 0, done.stderr
    assert "scenario three-robots-one-heavy" in done.stdout
    assert "t=1\n" in done.stdout
    assert "mission complete at tick" in done.stdout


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
    assert f"--out {tmp_path}: expected a file or nothing at {taken}" in done.stderr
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
    assert len(list(tmp_path.glob("*.itf.json"))) == 3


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
