"""``help-alliance report`` (spec/report.md): the page's parts and its self-containment, read
from the HTML; the culprits (section 2); bad input (section 4); and the page as a browser
draws it, in headless Chromium (section 5), which skips without Chromium but fails under CI.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from model_check.cli.report import page_path
from model_check.strategies import runs, scenarios
from model_check.trace_report import page_of, read_page, render
from reference.formats.itf import trace_text, trace_to_itf
from reference.model import initial

from .conftest import SCENARIO_DIR, cli

TRACES = sorted((Path(__file__).resolve().parent.parent / "traces").glob("*.itf.json"))
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)


class Elements(HTMLParser):
    """Every start tag with its attributes, and the page's text."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str]]] = []
        self.text: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, {k: v or "" for k, v in attrs}))

    def handle_data(self, data: str) -> None:
        self.text.append(data)

    def having(self, tag: str, **attrs: str) -> list[dict[str, str]]:
        return [
            a
            for t, a in self.tags
            if t == tag and all(k in a and v in a[k].split() for k, v in attrs.items())
        ]


def parse(text: str) -> Elements:
    page = Elements()
    page.feed(text)
    return page


def counts(trace: Path) -> tuple[int, int, int, int | None]:
    """From the ITF file itself, not from the report: robots, deliveries, steps, loop."""
    data: dict[str, Any] = json.loads(trace.read_text())
    choices = [s["#meta"]["choice"] for s in data["states"][1:]]
    if "loop" in data:
        choices.append(data["#meta"]["loop-choice"])
    robots = len(data["states"][0]["robots"])
    return robots, sum(len(c["deliver"]) for c in choices), len(choices), data.get("loop")


@pytest.mark.parametrize("trace", TRACES, ids=[t.name.removesuffix(".itf.json") for t in TRACES])
def test_every_counterexample_has_every_part(trace: Path) -> None:
    """Section 1: the header with the culprits, a lifeline per robot, an arrow per delivery,
    a motivation plot per robot, a table row per tick, "back to tick N" at a lasso's loop."""
    text = render(read_page(str(trace)))
    page = parse(text)
    robots, delivered, steps, loop = counts(trace)
    meta = json.loads(trace.read_text())["#meta"]
    assert page.having("header")
    culprits = page.having("p", id="culprits")
    assert culprits
    words = "".join(page.text)
    assert "VIOLATED" in words
    assert meta["property"] in words
    assert meta["mutant"] in words
    assert len(page.having("g", **{"class": "lifeline"})) == robots
    assert len(page.having("g", **{"class": "delivery"})) == delivered
    assert len(page.having("svg", **{"class": "motivation"})) == robots
    assert len(page.having("tr")) == 1 + 1 + steps  # the heading, tick 0, each step
    if loop is not None:
        assert f"back to tick {loop}" in words
        assert page.having("rect", **{"class": "loop"})
    else:
        assert page.having("line", **{"class": "breach"})


@pytest.mark.parametrize("trace", TRACES[:3], ids=[t.name for t in TRACES[:3]])
def test_the_page_is_self_contained(trace: Path) -> None:
    """Section 3: nothing is fetched: no external script, style, font, image or link."""
    text = render(read_page(str(trace)))
    page = parse(text)
    for tag, attrs in page.tags:
        assert "src" not in attrs, tag
        assert "href" not in attrs or attrs["href"].startswith("#"), tag
        assert tag not in ("link", "img", "iframe", "object", "embed"), tag
    assert "@import" not in text
    assert "@font-face" not in text
    assert re.findall(r"url\((?!#)", text) == []
    # The one URL is SVG's namespace name, which is never fetched.
    assert set(re.findall(r"https?://[^\s\"'<>]+", text)) == {"http://www.w3.org/2000/svg"}


def test_culprits_are_the_predicates_parts() -> None:
    """Section 2: two helpers in help-joint for one request are the culprits of
    at-most-two-per-task, on the requester's box, at the state that breaks it."""
    trace = "traces/three-robots-one-heavy.at-most-two-per-task.no-arbitration.itf.json"
    page = read_page(trace)
    assert page.breach is not None
    assert page.breach.tick == page.last
    names = [page.scenario.robots[i].name for i in page.breach.robots]
    assert names == ["r0", "r1"]
    assert [page.scenario.boxes[j].name for j in page.breach.boxes] == ["b2"]
    late = read_page("traces/two-robots-one-heavy.delivery-within-bound.late-delivery.itf.json")
    assert late.breach is not None
    assert len(late.breach.messages) == 1
    solo = read_page("traces/two-robots-one-heavy.heavy-box-never-moves-alone.solo-heavy.itf.json")
    assert solo.breach is not None
    assert (solo.breach.robots, solo.breach.boxes) == ((0,), (0,))  # r0 moves b0 alone
    lasso = read_page("traces/two-robots-two-heavy.mission-completes.parker-suppression.itf.json")
    assert lasso.breach is not None
    assert lasso.breach.instances == ("the mission",)


def test_a_simulation_trace_has_a_report(tmp_path: Path) -> None:
    """Section 1: any trace replay confirms, here one of ``simulate --out``."""
    trace = tmp_path / "run.itf.json"
    scenario = SCENARIO_DIR / "three-robots-partial-fault-lossy.yaml"
    assert cli("simulate", str(scenario), "--seed", "2", "--out", str(trace)).returncode in (0, 1)
    done = cli("report", str(trace), "-o", str(tmp_path / "run.html"))
    assert done.returncode == 0, done.stderr
    page = parse((tmp_path / "run.html").read_text())
    robots, delivered, _, _ = counts(trace)
    assert len(page.having("g", **{"class": "lifeline"})) == robots
    assert len(page.having("g", **{"class": "delivery"})) == delivered
    assert len(page.having("g", **{"class": "loss"})) == sum(
        len(s["#meta"]["choice"]["lose"]) for s in json.loads(trace.read_text())["states"][1:]
    )


def test_check_report_writes_one_beside_each_counterexample(tmp_path: Path) -> None:
    """Section 1: ``check --report``."""
    scenario = SCENARIO_DIR / "two-robots-one-heavy.yaml"
    done = cli("check", str(scenario), "--mutant", "no-saturation", "--out", str(tmp_path))
    assert done.returncode == 1
    assert list(tmp_path.glob("*.html")) == []
    done = cli(
        "check", str(scenario), "--mutant", "no-saturation", "--out", str(tmp_path), "--report"
    )
    written = sorted(tmp_path.glob("*.itf.json"))
    assert written
    assert sorted(tmp_path.glob("*.html")) == [page_path(str(t)) for t in written]


def _bad(tmp_path: Path) -> dict[str, Path]:
    good = TRACES[0].read_text()
    files = {
        "not-json": "hello\n",
        "truncated": good[: len(good) // 2],
        "not-a-trace": "[1, 2]\n",
    }
    data = json.loads(good)
    data["states"][2]["boxes"]["b0"]["remaining"] = 0
    data["#meta"]["scenario-file"] = str(SCENARIO_DIR / f"{data['#meta']['scenario']}.yaml")
    files["rejected"] = json.dumps(data)
    out = {}
    for name, text in files.items():
        out[name] = tmp_path / f"{name}.itf.json"
        out[name].write_text(text)
    return out


@pytest.mark.parametrize("kind", ["not-json", "truncated", "not-a-trace", "rejected"])
def test_bad_input_is_one_line_and_exit_2(tmp_path: Path, kind: str) -> None:
    """Section 4: one line naming the file, exit 2, no page written."""
    path = _bad(tmp_path)[kind]
    done = cli("report", str(path), "-o", str(tmp_path / "page.html"))
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert str(path) in done.stderr
    assert "Traceback" not in done.stderr
    if kind == "rejected":
        assert "replay rejects it" in done.stderr
        assert "step 2" in done.stderr
    assert not (tmp_path / "page.html").exists()


# --- in a browser (section 5) ------------------------------------------------------------------
@pytest.fixture(scope="module")
def chromium() -> str:
    """Debian's chromium; its absence skips, but fails under CI (.ci/run installs it)."""
    found = shutil.which("chromium") or shutil.which("chromium-browser")
    if found is None:
        if os.environ.get("CI"):
            pytest.fail("CI is set and chromium is missing, so the report's drawing is untested")
        pytest.skip("the browser test of the report needs chromium")
    return found


def browse(
    chromium: str, page: Path, tmp_path: Path, *what: str
) -> subprocess.CompletedProcess[str]:
    """Run headless Chromium on ``page`` with a fresh profile, logging to stderr."""
    profile = tmp_path / f"profile-{len(list(tmp_path.iterdir()))}"
    return subprocess.run(
        [
            chromium,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            "--enable-logging=stderr",
            "--window-size=1400,1800",
            *what,
            page.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def console_errors(stderr: str) -> list[str]:
    """The page's console errors in Chromium's log (not the browser's own, such as D-Bus)."""
    return [line for line in stderr.splitlines() if "CONSOLE" in line or "Uncaught" in line]


def test_the_browser_draws_the_chart(chromium: str, tmp_path: Path) -> None:
    """Section 5: loaded in Chromium, the DOM has a lifeline per robot and an arrow per
    delivery, the page's script ran without an error, and a screenshot is taken."""
    trace = TRACES[0]
    html = tmp_path / "page.html"
    html.write_text(render(read_page(str(trace))))
    dumped = browse(chromium, html, tmp_path, "--dump-dom")
    assert dumped.returncode == 0, dumped.stderr[-2000:]
    dom = parse(dumped.stdout)
    robots, delivered, _, _ = counts(trace)
    assert len(dom.having("g", **{"class": "lifeline"})) == robots
    assert len(dom.having("g", **{"class": "delivery"})) == delivered
    body = dom.having("body")
    assert body
    assert body[0].get("data-loaded") == "yes"
    errors = re.search(r'<p id="errors">(.*?)</p>', dumped.stdout, re.S)
    assert errors is not None
    assert errors.group(1) == ""
    assert console_errors(dumped.stderr) == []
    shot = tmp_path / "page.png"
    taken = browse(chromium, html, tmp_path, f"--screenshot={shot}")
    assert taken.returncode == 0, taken.stderr[-2000:]
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert shot.stat().st_size > 10_000


def test_the_error_hook_would_show_an_error(chromium: str, tmp_path: Path) -> None:
    """The check above can fail: a page whose script throws shows it in the DOM and log."""
    text = render(read_page(str(TRACES[0])))
    broken = text.replace("</body>", "<script>nothing.here();</script></body>")
    html = tmp_path / "broken.html"
    html.write_text(broken)
    dumped = browse(chromium, html, tmp_path, "--dump-dom")
    errors = re.search(r'<p id="errors">(.*?)</p>', dumped.stdout, re.S)
    assert errors is not None
    assert "nothing" in errors.group(1)
    assert console_errors(dumped.stderr) != []


def test_chromium_is_on_the_path_in_ci() -> None:
    """Under CI, chromium must be there (.ci/run installs it): a skip cannot hide the test."""
    if os.environ.get("CI"):
        assert shutil.which("chromium") or shutil.which("chromium-browser")


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_any_run_has_a_lifeline_per_robot_and_an_arrow_per_copy(data: st.DataObject) -> None:
    """Section 1, over random scenarios and runs: a lifeline per robot, an arrow per copy
    delivered, a lost arrow per copy lost, a table row per tick, and the page's parts."""
    sc = data.draw(scenarios())
    run = data.draw(runs(sc))
    trace = json.loads("".join(trace_text(trace_to_itf(sc, initial(sc), run, "test"))))
    page = parse(render(page_of(sc, trace, "generated.itf.json")))
    assert len(page.having("g", **{"class": "lifeline"})) == sc.n
    assert len(page.having("g", **{"class": "delivery"})) == sum(len(c.deliver) for c, _ in run)
    assert len(page.having("g", **{"class": "loss"})) == sum(len(c.lose) for c, _ in run)
    assert len(page.having("svg", **{"class": "motivation"})) == sc.n
    assert len(page.having("tr")) == 2 + len(run)
