"""Frozen means frozen: the values passed between stages cannot be changed after construction."""

from __future__ import annotations

import dataclasses
import math
import pickle
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from mitlnav import api
from mitlnav.check import signals as sg
from mitlnav.frozen import FrozenDict
from mitlnav.plan.schedule import Schedule
from mitlnav.trajectory import Trajectory

SPECS = Path(__file__).resolve().parent.parent / "specs"


def test_frozen_dict_reads_like_a_dict_and_pickles() -> None:
    m: FrozenDict[str, int] = FrozenDict({"b": 2, "a": 1})
    assert m == {"b": 2, "a": 1} and {"a": 1, "b": 2} == m and list(m) == ["b", "a"]
    assert dict(m) == {"b": 2, "a": 1} and {**m} == {"b": 2, "a": 1} and "a" in m and len(m) == 2
    assert pickle.loads(pickle.dumps(m)) == m
    with pytest.raises(TypeError):
        m["c"] = 3  # type: ignore[index]
    with pytest.raises(AttributeError):
        m._items = {}  # type: ignore[misc]


def test_frozen_dict_owns_its_items() -> None:
    src = {"a": 1}
    m = FrozenDict(src)
    src["a"] = 2
    assert m["a"] == 1


def test_world_mappings_are_read_only_and_the_world_pickles(paper_world) -> None:
    w = paper_world
    for table in (w.regions, w.obstacles, w.controller.phases):
        with pytest.raises(TypeError):
            table["X"] = None  # type: ignore[index]
    assert pickle.loads(pickle.dumps(w)) == w
    # equality still compares the items: a changed obstacle makes a different world
    moved = dict(w.obstacles)
    moved["O1"] = dataclasses.replace(moved["O1"], ball=dataclasses.replace(moved["O1"].ball, radius=2.5))
    assert dataclasses.replace(w, obstacles=moved) != w


def _old_separation(s: Schedule, first: str | None, second: str) -> float:
    """The longest path of the difference constraints over every visit (the definition, unoptimised)."""
    row: dict[str, float] = {}
    for i, v in enumerate(s.visits):
        best = -math.inf
        prev = (s.end_of(s.visits[i - 1]),) if i > 0 else ()
        for lb in tuple(v.releases) + tuple(v.go) + prev:  # go: the ends of the avoid windows it waits out
            if lb.event == first:
                best = max(best, lb.offset)
            elif lb.event is not None and lb.event in row:
                best = max(best, row[lb.event] + lb.offset)
        row[v.id] = best
    return row.get(second, -math.inf)


@pytest.mark.parametrize("spec", sorted(p.name for p in SPECS.glob("*.mitl")))
def test_schedule_tables_are_built_on_construction_and_match_the_definition(spec: str) -> None:
    s = api.plan(api.read_spec(SPECS / spec)).schedule
    assert not hasattr(s, "_sep") and not hasattr(s, "_avoid_split")
    events = [None, *(v.id for v in s.visits)]
    for first in events:
        for second in events[1:]:
            assert s.separation(first, second) == _old_separation(s, first, second)
    with pytest.raises(TypeError):
        s.timing["tau1"] = None  # type: ignore[index]
    assert nx.is_frozen(s.dag)


def test_automaton_graph_and_tables_are_frozen() -> None:
    h = api.plan(api.read_spec(SPECS / "paper.mitl")).automaton
    assert nx.is_frozen(h.graph)
    with pytest.raises(nx.NetworkXError):
        h.graph.add_node("extra")
    with pytest.raises(TypeError):
        h.by_name["extra"] = h.mode(h.initial)  # type: ignore[index]
    with pytest.raises(TypeError):
        h.event_windows["tau9"] = ""  # type: ignore[index]


def test_signal_and_trajectory_arrays_are_read_only() -> None:
    s = sg.from_samples(np.array([0.0, 1.0, 2.0]), np.array([1.0, -1.0, 0.5]))
    for arr in (s.t, s.v, s.a, s.b):
        assert not arr.flags.writeable
        with pytest.raises(ValueError):
            arr[0] = 0.0
    tr = Trajectory(np.array([0.0, 1.0]), np.array([[0.0, 0.0], [1.0, 0.0]]), ("", ""), {"tau1": 0.5})
    assert not tr.t.flags.writeable and not tr.x.flags.writeable
    with pytest.raises(TypeError):
        tr.events["tau2"] = 1.0  # type: ignore[index]
