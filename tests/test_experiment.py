"""``help-alliance experiment`` (spec/experiment.md): the missions, the metrics of a run, the
statistics, the files, and where the missions run (``model_check.batch``)."""

from __future__ import annotations

import dataclasses
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model_check.batch import mapped
from model_check.experiment import stats
from model_check.experiment.metrics import Metrics, measure
from model_check.experiment.missions import TICKS, mission
from model_check.experiment.runs import Mission, Run, run_mission
from model_check.experiment.summary import SLICES, summarise
from reference.model import MESSAGE_KINDS, VARIANTS
from reference.scenario import Box, Robot, Scenario, validate
from reference.scenario_yaml import load_scenario
from reference.simulate import run as simulate

from .conftest import run_here as cli

TWO = "spec/scenarios/two-robots-one-heavy.yaml"
FILES = ("runs.csv", "summary.csv", "completion.png", "makespan.png")


def files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


# --- section 1: missions ---------------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32), st.integers(0, 10_000))
def test_every_mission_is_a_valid_scenario_drawn_from_the_table(seed: int, i: int) -> None:
    """spec/experiment.md section 1: each draw within its range, the mission valid
    (scenario-format.md section 3), and mission i the same however often it is drawn."""
    scenario, sim_seed = mission(seed, i)
    assert validate(scenario) is scenario
    assert 2 <= scenario.n <= 4
    assert 1 <= scenario.m <= 3
    assert {r.strength for r in scenario.robots} <= {2, 3}
    assert all(2 <= b.distance <= 5 and 1 <= b.search[0] <= 3 for b in scenario.boxes)
    assert all(0 <= b.search[1] - b.search[0] <= 2 for b in scenario.boxes)
    assert len(scenario.faults) <= 1
    assert scenario.channel.delay_max <= 2
    assert scenario.channel.loss_budget <= 2
    assert scenario.simulation.ticks == TICKS
    assert 0 <= sim_seed < 2**31
    assert mission(seed, i) == (scenario, sim_seed)


def test_the_missions_span_every_slice() -> None:
    """spec/experiment.md section 1: 60 missions of seed 1 have every fault kind, every
    heavy share and every team size."""
    from model_check.experiment.runs import describe

    described = [describe(i, *mission(1, i)) for i in range(60)]
    for sl in SLICES:
        assert any(sl.holds(m) for m in described), sl.name


# --- section 3: metrics ----------------------------------------------------------------------
@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32), st.integers(0, 10_000))
def test_the_metrics_of_any_mission_agree_with_each_other(seed: int, i: int) -> None:
    """spec/experiment.md section 3, on random missions under the model: a run completes iff
    every box has its tick, the last of which is the makespan; counts stay within what the
    ticks allow; a latency exists only after the request it measures from."""
    scenario, sim_seed = mission(seed, i)
    x = measure(scenario, sim_seed)
    assert x.completed == (x.makespan is not None) == (None not in x.box_ticks)
    if x.completed:
        assert x.makespan == x.ticks == max(t for t in x.box_ticks if t is not None)
    else:
        assert x.ticks <= TICKS
    assert all(t is None or 1 <= t <= x.ticks for t in x.box_ticks)
    assert x.idle <= scenario.n * x.ticks
    assert x.disturbed <= scenario.m * x.ticks
    assert x.give_ups <= scenario.n * x.ticks
    if x.accept_to_joint is not None:
        assert x.request_to_accept is not None
        assert x.accept_to_joint >= 1
    if x.request_to_accept is not None:
        assert x.request_to_accept >= 1
        assert x.help_requests >= 1
    assert x.messages[MESSAGE_KINDS.index("request")] >= x.help_requests
    if x.fault_tick is not None:
        assert scenario.faults
        assert 1 <= x.fault_tick <= 20


def test_metrics_of_a_help_run_read_the_simulated_run() -> None:
    """spec/experiment.md 3.1 to 3.4 on two-robots-one-heavy, seed 1 (simulate's timeline
    shows it): r0 asks at tick 4, r1 accepts at tick 7; the makespan is simulate's last tick
    and the messages are those the run broadcast."""
    scenario = load_scenario(TWO)
    ticks = list(simulate(scenario, 1, scenario.simulation.ticks))
    got = measure(scenario, 1)
    assert got.completed
    assert got.makespan == got.ticks == ticks[-1].tick
    assert got.box_ticks == (ticks[-1].tick,)
    assert got.request_to_accept == 3
    assert got.accept_to_joint is not None
    assert got.accept_to_joint > 0
    assert got.help_requests == 2  # r0's, then r1's: both found the box heavy
    assert sum(got.messages) == sum(len(t.sent) for t in ticks)
    assert got.give_ups == 0


def test_without_help_a_heavy_box_is_never_done_and_robots_give_up() -> None:
    """spec/experiment.md 3.1, 3.3, 3.5: the mutant no-help (replacement only) on one heavy
    box: not completed, no help request, so no latency; each robot gives up after lambda."""
    scenario = dataclasses.replace(load_scenario(TWO), mutant="no-help")
    got = measure(scenario, 1)
    assert (got.completed, got.makespan, got.ticks) == (False, None, scenario.simulation.ticks)
    assert (got.help_requests, got.request_to_accept, got.accept_to_joint) == (0, None, None)
    assert got.messages[MESSAGE_KINDS.index("request")] == 0
    assert got.give_ups >= 2


def test_two_robots_on_one_light_box_disturb_each_other() -> None:
    """spec/experiment.md 3.6 (D2): two robots that find one light box together push it
    together and it does not move: one box-tick lost to disturbance."""
    scenario = validate(
        Scenario("two-on-light", (Robot("r0", 2), Robot("r1", 2)), (Box("b0", 1, 3, (1, 1)),))
    )
    got = measure(scenario, 1)
    assert got.disturbed == 1
    assert got.completed


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**32), st.integers(0, 10_000))
def test_without_help_a_box_heavier_than_every_robot_keeps_its_mission_open(
    seed: int, i: int
) -> None:
    """spec/experiment.md section 2, spec/variants.md sections 2 and 3, spec/world.md D2: under
    replace and static nobody asks for help, so a box heavier than the strongest robot never
    moves and its mission never completes, whatever the faults; the paper's argument, by
    construction."""
    runs = run_mission(seed, ["replace", "static"], i)
    if runs[0].mission.heavy:
        assert not any(r.metrics.completed for r in runs)


def test_help_completes_missions_with_heavy_boxes_that_neither_baseline_completes() -> None:
    """spec/experiment.md section 2 (issue 15, done when): on the first 20 missions of seed 1,
    help completes missions with a box heavier than every robot; replace and static none."""
    runs = [r for i in range(20) for r in run_mission(1, ["help", "replace", "static"], i)]
    heavy = [r for r in runs if r.mission.heavy]
    done = {c: sum(r.metrics.completed for r in heavy if r.condition == c) for c in VARIANTS}
    assert done["help"] >= 3
    assert done["replace"] == done["static"] == 0


# --- section 4: statistics -------------------------------------------------------------------
def test_wilson_interval_of_8_in_10() -> None:
    """spec/experiment.md section 4: the Wilson interval of 8/10, by hand: centre (0.8 +
    0.19207) / 1.38415 = 0.71674, half 1.95996 sqrt(0.016 + 0.00096) / 1.38415 = 0.18441."""
    low, high = stats.wilson(8, 10)
    assert low == pytest.approx(0.49016, abs=1e-5)
    assert high == pytest.approx(0.94332, abs=1e-5)
    assert stats.wilson(0, 10) == (0.0, pytest.approx(0.27753, abs=1e-5))


@given(st.integers(1, 500).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_a_wilson_interval_holds_its_rate(case: tuple[int, int]) -> None:
    """spec/experiment.md section 4: the interval lies in [0, 1] and holds k / n."""
    k, n = case
    low, high = stats.wilson(k, n)
    assert 0 <= low <= k / n + 1e-12
    assert k / n - 1e-12 <= high <= 1


@given(
    st.lists(
        st.one_of(st.integers(0, 50).map(float), st.just(float("nan"))), min_size=1, max_size=30
    ),
    st.sampled_from([0.1, 0.5, 0.9]),
)
def test_quantiles_are_numpys_linear_quantiles_without_nan(values: list[float], q: float) -> None:
    """spec/experiment.md section 4: the vectorised quantile is numpy's 'linear' method over
    the values present, NaN where there is none."""
    row = np.array(values)
    got = stats.quantiles(row[np.newaxis, :], q)[0]
    if np.all(np.isnan(row)):
        assert np.isnan(got)
    else:
        assert got == pytest.approx(np.quantile(row[~np.isnan(row)], q))


@given(st.lists(st.integers(0, 100).map(float), min_size=1, max_size=40), st.integers(0, 99))
def test_a_bootstrap_interval_is_ordered_within_the_data_and_seeded(
    values: list[float], seed: int
) -> None:
    """spec/experiment.md section 4: low <= high, both within the data's range, and the same
    seed and slice give the same interval."""
    x = np.array(values)
    idx = stats.resamples(seed, 0, len(x))
    estimate, low, high = stats.quantile_interval(x, 0.5, idx)
    assert min(values) <= low <= high <= max(values)
    assert min(values) <= estimate <= max(values)
    assert (estimate, low, high) == stats.quantile_interval(
        x, 0.5, stats.resamples(seed, 0, len(x))
    )


def test_bootstrap_streams_differ_by_slice_and_seed() -> None:
    """spec/experiment.md section 4: each slice and seed has its own resamples."""
    a = stats.resamples(1, 0, 50)
    assert np.array_equal(a, stats.resamples(1, 0, 50))
    assert not np.array_equal(a, stats.resamples(1, 1, 50))
    assert not np.array_equal(a, stats.resamples(2, 0, 50))


def _run(index: int, condition: str, makespan: int | None) -> Run:
    m = Mission(index, 2, 1, 1, "none", 0, 0, 0)
    x = Metrics(
        makespan is not None,
        makespan,
        (makespan,),
        makespan or TICKS,
        None,
        0,
        None,
        None,
        (0,) * len(MESSAGE_KINDS),
        0,
        0,
        0,
    )
    return Run(m, condition, x)


def test_paired_differences_are_per_mission() -> None:
    """spec/experiment.md section 4: b is slower by 2 ticks on every mission, and fails one
    a completes: a - b has makespan difference -2 exactly (over the missions both completed)
    and completion difference 1/10."""
    runs = []
    for i in range(10):
        runs.append(_run(i, "a", 10 + i))
        runs.append(_run(i, "b", 12 + i if i else None))
    cells = {
        (c.condition, c.slice, c.metric, c.statistic): c for c in summarise(runs, ["a", "b"], 1)
    }
    span = cells["a-b", "all", "makespan", "median difference"]
    assert (span.n, span.estimate, span.low, span.high) == (9, -2, -2, -2)
    done = cells["a-b", "all", "completed", "mean difference"]
    assert (done.n, done.estimate) == (10, pytest.approx(0.1))
    assert 0 <= done.low <= 0.1 <= done.high
    assert cells["b", "all", "completed", "rate"].estimate == pytest.approx(0.9)


# --- sections 5 and 6: the command, its files, where it runs ---------------------------------
SMALL = ("experiment", "--runs", "4", "--seed", "3")


def test_jobs_2_writes_the_files_of_jobs_1(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """spec/experiment.md 5.2 and 6: --jobs 2 gives byte-identical files, figures included,
    and the same table (but its first line's seconds)."""
    shown = []
    for jobs in ("1", "2"):
        code, out, err = cli(capsys, *SMALL, "--jobs", jobs, "--out", str(tmp_path / jobs))
        assert code == 0, err
        shown.append(out.split("\n", 1)[1])
    assert files(tmp_path / "1") == files(tmp_path / "2")
    assert sorted(files(tmp_path / "1")) == sorted(FILES)
    assert shown[0] == shown[1]
    runs_csv = (tmp_path / "1" / "runs.csv").read_text().splitlines()
    assert len(runs_csv) == 1 + 4 * len(VARIANTS)
    assert runs_csv[0].startswith("mission,condition,team,boxes,heavy,faults")
    assert (tmp_path / "1" / "completion.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_local_dask_cluster_writes_the_files_of_a_local_run(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """Issue 15 section 6, spec/experiment.md 6: the same experiment on a local Dask cluster
    (a worker process of its own, so the jobs and their results go through pickling) writes
    the files of the run in this process."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        code, _, err = cli(
            capsys,
            *SMALL,
            "--no-figures",
            "--dask",
            cluster.scheduler_address,
            "--out",
            str(tmp_path / "dask"),
        )
        assert code == 0, err
    code, _, err = cli(capsys, *SMALL, "--no-figures", "--out", str(tmp_path / "local"))
    assert code == 0, err
    assert files(tmp_path / "dask") == files(tmp_path / "local")
    assert sorted(files(tmp_path / "local")) == ["runs.csv", "summary.csv"]


def test_mapped_returns_results_in_the_order_of_the_items() -> None:
    """spec/experiment.md 6: whoever computes them, the results are in the items' order."""
    done: list[int] = []
    assert mapped(abs, [-3, 1, -2, 5], jobs=2, progress=done.append) == [3, 1, 2, 5]
    assert done == [1, 2, 3, 4]
    assert mapped(abs, [-1, -2]) == [1, 2]


def test_the_table_shows_each_slice_and_condition(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """spec/experiment.md 5.1: completion, makespan and messages, per slice and condition."""
    code, out, err = cli(
        capsys, *SMALL, "--conditions", "help", "--no-figures", "--out", str(tmp_path)
    )
    assert code == 0, err
    assert out.startswith("experiment: 4 missions x 1 conditions (help), seed 3, ")
    assert "completion within 200 ticks: % of missions [95% Wilson interval]" in out
    assert re.search(r"^all +4  \d+ \[\d+, \d+\]$", out, re.MULTILINE), out
    assert err == ""  # stderr is no terminal here, and --progress was not asked for


def test_progress_says_runs_done_rate_and_time_left(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """spec/experiment.md 6: with --progress, at least the line at the end, on stderr."""
    code, _, err = cli(
        capsys, *SMALL, "--conditions", "help", "--no-figures", "--progress", "--out", str(tmp_path)
    )
    assert code == 0
    assert re.fullmatch(r"(  \.\.\. \d+/4 runs, [\d.]+ runs/s, \d+ s left\n)+", err), err
    assert err.endswith("  ... 4/4 runs, " + err.rsplit(" 4/4 runs, ", 1)[1])


def test_list_conditions_names_every_variant(capsys: pytest.CaptureFixture[str]) -> None:
    """spec/experiment.md section 2: --list-conditions, with a header, every variant."""
    code, out, _ = cli(capsys, "experiment", "--list-conditions")
    assert code == 0
    lines = out.splitlines()
    assert lines[0].split() == ["condition", "what", "it", "is"]
    assert [line.split()[0] for line in lines[1:]] == list(VARIANTS)


@pytest.mark.parametrize(
    ("args", "line"),
    [
        (("--runs", "0"), "argument --runs: expected a number >= 1, found 0"),
        (("--conditions", "hepl"), "--conditions hepl: did you mean help?"),
        (("--conditions", "help,,help"), "--conditions 'help,,help': expected variant names"),
        (("--conditions", "help,help"), "--conditions help,help: expected each condition once"),
        (("--dask", "nonsense"), "--dask nonsense: cannot reach a Dask scheduler there"),
        (("--dask", "tcp://x:1", "--jobs", "2"), "--jobs 2: expected no --jobs with --dask"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, args: tuple[str, ...], line: str
) -> None:
    """spec/experiment.md 2, 6; README "Command line": one line on stderr, exit 2, nothing
    written."""
    code, out, err = cli(capsys, *SMALL, "--out", str(tmp_path / "out"), *args)
    assert (code, out) == (2, "")
    assert line in err, err
    assert err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_an_out_that_is_a_file_is_refused_before_the_run(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """spec/experiment.md 5.2: --out is tried before the run; a file there is one line."""
    (tmp_path / "f").write_text("")
    code, _, err = cli(capsys, *SMALL, "--out", str(tmp_path / "f"))
    assert code == 2
    assert err == f"help-alliance: error: --out {tmp_path / 'f'}: expected a folder, found a file\n"


@pytest.mark.parametrize(
    ("module", "args", "hint"),
    [
        ("distributed", ("--dask", "tcp://127.0.0.1:1"), "pip install 'help-alliance[dask]'"),
        ("matplotlib", (), "pip install 'help-alliance[plot]'"),
    ],
)
def test_a_missing_extra_says_how_to_install_it(
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    tmp_path: Path,
    module: str,
    args: tuple[str, ...],
    hint: str,
) -> None:
    """spec/experiment.md 5.2 and 6: without the extra, one line with the install command,
    exit 2, before any run."""
    monkeypatch.setitem(sys.modules, module, None)  # import now raises ImportError
    code, _, err = cli(capsys, *SMALL, "--out", str(tmp_path / "out"), *args)
    assert code == 2
    assert hint in err
    assert err.count("\n") == 1
