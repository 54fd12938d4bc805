"""``check --graph``: the explored state graph as GraphML or DOT (spec/checking.md section 7)."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import networkx as nx
import pytest

from model_check.bfs import export
from model_check.bfs.check import check
from model_check.engine import Bounds
from model_check.properties import CATALOGUE
from reference.formats.itf import state_from_itf
from reference.model import initial
from reference.scenario_yaml import load_scenario

from .conftest import SCENARIO_DIR, cli

TWO = str(SCENARIO_DIR / "two-robots-one-heavy.yaml")
THREE = str(SCENARIO_DIR / "three-robots-one-heavy.yaml")


def _graphml(tmp_path: Path, *args: str) -> nx.MultiDiGraph:
    target = tmp_path / "g.graphml"
    done = cli("check", *args, "--graph", str(target), "--out", str(tmp_path / "traces"))
    assert done.returncode in (0, 1), done.stderr
    assert f"transitions in {target}" in done.stdout
    return nx.read_graphml(target, force_multigraph=True)


def test_graphml_is_the_graph_check_explored(tmp_path: Path) -> None:
    """Section 7: as many states and transitions as check reports, BFS depths, each state's
    key the state itself (read back through the ITF reader), each edge an ITF choice."""
    g = _graphml(tmp_path, TWO)
    scenario = load_scenario(TWO)
    graph, _ = check(scenario, CATALOGUE, Bounds())
    assert graph.states == 45
    assert (g.number_of_nodes(), g.number_of_edges()) == (graph.states, graph.transitions)
    shortest = nx.shortest_path_length(g, source="0")
    assert {n: d["depth"] for n, d in g.nodes(data=True)} == shortest
    keys = [d["key"] for _, d in g.nodes(data=True)]
    assert len(set(keys)) == len(keys)
    start = json.loads(g.nodes["0"]["key"])
    assert state_from_itf(scenario, {**start, "tick": 0}) == initial(scenario)
    for _, _, data in g.edges(data=True):
        assert set(json.loads(data["choice"])) == {"faults", "found", "deliver", "lose"}
    assert not any(d["breaks"] for _, d in g.nodes(data=True))
    assert not any(d["breaks"] for _, _, d in g.edges(data=True))


def test_a_mutant_s_violation_is_on_its_node(tmp_path: Path) -> None:
    """Section 7: the invariant a mutant breaks is named on the states that break it, the
    shallowest of them at the depth of check's shortest counterexample."""
    g = _graphml(tmp_path, THREE, "--mutant", "no-arbitration")
    scenario = dataclasses.replace(load_scenario(THREE), mutant="no-arbitration")
    graph, verdicts = check(scenario, CATALOGUE, Bounds())
    assert (g.number_of_nodes(), g.number_of_edges()) == (graph.states, graph.transitions)
    bad = [d["depth"] for _, d in g.nodes(data=True) if "at-most-two-per-task" in d["breaks"]]
    assert bad
    (verdict,) = [v for v in verdicts if v.prop.name == "at-most-two-per-task"]
    assert verdict.counterexample is not None
    assert min(bad) == len(verdict.counterexample.stem)


def test_dot_has_a_line_per_node_and_edge(tmp_path: Path) -> None:
    """Section 7: DOT written by the project's own writer, one line per state and per
    transition, every value double-quoted."""
    target = tmp_path / "g.dot"
    done = cli("check", TWO, "--graph", str(target), "--out", str(tmp_path / "traces"))
    assert done.returncode == 0, done.stderr
    lines = target.read_text().splitlines()
    assert lines[0] == "digraph states {"
    assert lines[-1] == "}"
    value = r'"(?:[^"\\]|\\.)*"'
    attrs = rf"\[(?:\w+={value}(?:, )?)*\];"
    nodes = [line for line in lines if re.fullmatch(rf"  {value} {attrs}", line)]
    edges = [line for line in lines if re.fullmatch(rf"  {value} -> {value} {attrs}", line)]
    assert (len(nodes), len(edges)) == (45, len(lines) - 48)
    assert len(edges) > 45


def test_quoting_keeps_quotes_and_backslashes_inside() -> None:
    """Section 7: a value holding quotes, a backslash at its end or a newline stays one
    DOT string."""
    assert export._quote('a"b\\') == '"a\\"b\\\\"'
    assert export._quote("x\ny") == '"x\\ny"'
    assert export._quote(True) == '"true"'


def test_a_graph_too_big_is_refused(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """Section 7: above MAX_GRAPH_STATES states nothing is written, one clear line."""
    monkeypatch.setattr(export, "MAX_GRAPH_STATES", 44)
    scenario = load_scenario(TWO)
    with pytest.raises(export.GraphError, match="more than 44 states"):
        export.explore_graph(scenario, CATALOGUE, Bounds())
    monkeypatch.setattr(export, "MAX_GRAPH_STATES", 45)
    assert len(export.explore_graph(scenario, CATALOGUE, Bounds()).keys) == 45


def test_a_big_scenario_is_refused_on_the_command_line(tmp_path: Path) -> None:
    """Section 7: a standard scenario of 21,639 states is refused at 10,001: exit 2."""
    big = str(SCENARIO_DIR / "two-robots-one-heavy-lossy.yaml")
    target = tmp_path / "g.graphml"
    done = cli("check", big, "--graph", str(target), "--out", str(tmp_path / "traces"))
    assert done.returncode == 2
    assert "more than 10000 states: expected a smaller scenario" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert not target.exists()


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--engine", "spin", TWO], "expected --engine python"),
        ([TWO, THREE], "expected one scenario, found 2"),
    ],
)
def test_refused_before_exploring(tmp_path: Path, args: list[str], says: str) -> None:
    """Section 7: SPIN keeps no graph, and one graph is one scenario's: exit 2, one line."""
    target = tmp_path / "g.graphml"
    done = cli("check", *args, "--graph", str(target), "--out", str(tmp_path / "traces"))
    assert done.returncode == 2
    assert says in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert not target.exists()
    assert not (tmp_path / "traces").exists()


@pytest.mark.parametrize(
    ("name", "says"),
    [
        ("g.png", "expected a name ending in .graphml, .dot, .gv"),
        ("missing/g.dot", "expected a file path in an existing folder"),
        ("file/g.dot", "expected a file path in an existing folder"),
        ("folder.gv", "expected a file path in an existing folder"),
    ],
)
def test_an_unwritable_path_is_one_line(tmp_path: Path, name: str, says: str) -> None:
    """Section 7: a path the graph cannot go to is refused before the run, exit 2."""
    (tmp_path / "file").write_text("")
    (tmp_path / "folder.gv").mkdir()
    done = cli("check", TWO, "--graph", str(tmp_path / name), "--out", str(tmp_path / "t"))
    assert done.returncode == 2
    assert says in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_a_folder_that_refuses_writing_is_named(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """Section 7: a folder the graph cannot be written in says why (root writes anywhere,
    so the refusal is the operating system's, stood in for)."""

    def refuse(**_: object) -> None:
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(export.tempfile, "TemporaryFile", refuse)
    with pytest.raises(export.GraphError, match="cannot write there: Permission denied"):
        export.writable(str(tmp_path / "g.graphml"))


def test_a_broken_step_is_on_its_edge() -> None:
    """Section 7: a step property is named on the transitions that break it, and on no
    state; with solo-heavy one robot moves the heavy box alone."""
    scenario = dataclasses.replace(load_scenario(TWO), mutant="solo-heavy")
    exported = export.explore_graph(scenario, CATALOGUE, Bounds())
    name = "heavy-box-never-moves-alone"
    assert any(name in broken for _, _, _, broken in exported.edges)
    assert not any(name in broken for broken in exported.breaks)


def test_a_bound_leaves_the_graph_explored_so_far() -> None:
    """Section 7: under --max-depth the graph is the one explored, with its bound named."""
    exported = export.explore_graph(load_scenario(TWO), CATALOGUE, Bounds(max_depth=3))
    assert exported.graph is not None
    assert exported.graph.stopped == "max-depth"
    assert len(exported.edges) == exported.graph.transitions
    g = export.to_networkx(load_scenario(TWO), exported)
    assert g.graph["stopped"] == "max-depth"
    assert max(d for _, d in g.nodes(data="depth")) <= 4
