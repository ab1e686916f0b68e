"""Visits of one region that one visit serves (mitlnav.plan.merge): which merges happen, and that they
are sound — a trajectory that flies the merged visit satisfies every original conjunct, by the
project's own monitor (docs/semantics.md: closed balls, non-strict closed Until, windows at events)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from mitlnav import api
from mitlnav.mitl.passes import normalize
from mitlnav.plan.decompose import decompose
from mitlnav.plan.merge import guarantee, merge_visits
from mitlnav.world.loader import world_from_mapping

WORLD = world_from_mapping(
    {
        "formula": "F[0, 1] A",
        "workspace": {"radius": 20},
        "start": [3, 0],
        "regions": {"A": {"center": [0, 0], "radius": 1}, "Q": {"center": [5, 0], "radius": 1}},
    },
    path=None,
)
KINDS = {"A": "region", "Q": "region"}


def visits(text: str):
    """The visits of a formula after the merge (the scheduler's first step)."""
    d = decompose(normalize(api.parse_spec(text).formula), KINDS)
    kept, avoids, merged = merge_visits(d.visits, d.avoids)
    return SimpleNamespace(visits=kept, avoids=avoids, merged=merged)


@pytest.mark.parametrize(
    "text, kept",
    [
        ("F[0, 3.7] A & F[0, 32.5] A", "[0, 3.7]"),  # F[0,a] p implies F[0,b] p for b ≥ a
        ("F[0, 32.5] A & F[0, 3.7] A", "[0, 3.7]"),  # in any order
        ("F[0, 5] G[0, 3] A & F[0, 8] G[0, 2] A", "[0, 5]"),  # a hold implies a shorter one around it
        ("F[2, 6] A & F[0, 5] G[0, 4] A", "[0, 5]"),  # the hold reaches into the later window
        ("G[0, 10] A & F[2, 4] G[0, 1] A", "[0, 0]"),  # a stay implies what lies inside it
        ("!Q U[0, 9] A & F[0, 4] A", "[0, 4]"),  # eq. 35's avoid then ends at the kept entry
        ("F[0, 10] (A & F[0, 3] A)", "[0, 10]"),  # anchored at the entry: served by it
        ("F[0, 5] G[0, 10] A & F[0, 6] G[0, 20] A", "[0, 5]"),  # no order works: one visit, both holds
    ],
)
def test_visits_one_visit_serves_are_merged_and_say_so(text, kept):
    d = visits(text)
    (v,) = d.visits
    assert d.merged and all(m.reason for m in d.merged)
    g = guarantee(v)
    assert f"[{g.lo:g}, {g.hi:g}]" == kept


@pytest.mark.parametrize(
    "text",
    [
        "F[0, 5] A & F[10, 20] A",  # disjoint windows: two visits
        "F[0, 10] G[0, 3] A & F[0, 5] A & F[6, 8] G[0, 1] A",  # the hold may end before 6
        "F[0, 4] A & F[6, 9] A",
        "G[2, 4] A & F[5, 9] A",  # the stay ends before the reach's window opens
    ],
)
def test_visits_one_visit_cannot_serve_are_kept(text):
    assert len(visits(text).visits) >= 2


def test_the_merge_is_named_in_the_compile_output():
    p = api.plan(api.parse_spec("F[0, 3.7] B & F[0, 19.1] A & F[0, 32.5] B"))
    windows = " ".join(p.automaton.event_windows.values())
    assert "also serves ◇[0,32.5] B (line 1, column 30)" in windows
    assert [v.region for v in p.schedule.visits] == ["B", "A"]


# -- soundness against the monitor --------------------------------------------------------------------

_bounds = st.integers(0, 24).map(lambda k: k / 2)


@st.composite
def conjuncts(draw: st.DrawFn) -> str:
    lo = draw(_bounds)
    hi = lo + draw(st.integers(1, 16)) / 2
    h = draw(st.integers(1, 12)) / 2
    kind = draw(st.sampled_from(["reach", "hold", "offset", "stay", "until", "until-hold", "nested"]))
    if kind == "reach":
        return f"F[{lo:g}, {hi:g}] A"
    if kind == "hold":
        return f"F[{lo:g}, {hi:g}] G[0, {h:g}] A"
    if kind == "offset":
        return f"F[{lo:g}, {hi:g}] G[1, {1 + h:g}] A"
    if kind == "stay":
        return f"G[{lo:g}, {hi:g}] A"
    if kind == "until":
        return f"!Q U[{lo:g}, {hi:g}] A"
    if kind == "until-hold":
        return f"!Q U[{lo:g}, {hi:g}] G[0, {h:g}] A"
    return f"F[{lo:g}, {hi:g}] (A & F[0, {h:g}] A)"


def _fly(entry: float, end: float, horizon: float) -> tuple[np.ndarray, np.ndarray]:
    """Outside A (and Q) until ``entry``, 1e-3 deep in A from ``entry`` to ``end`` (crossing its
    boundary 1e-6 s before and after), out again at once, then into Q: the least a visit guarantees
    (entered that deep by its guard), and Q as soon as the robot has left."""
    eps = 1e-6
    t: list[float] = []
    x: list[tuple[float, float]] = []
    if entry > 2 * eps:
        t += [0.0, entry - 2 * eps] if entry - 2 * eps > 0.0 else [0.0]
        x += [(3.0, 0.0), (1.001, 0.0)][: len(t)]
    t.append(entry)
    x.append((0.999, 0.0))
    if end > entry:
        t += [(entry + end) / 2, end]
        x += [(0.0, 0.0), (0.999, 0.0)]
    t += [end + 2 * eps, end + 1e-3, max(horizon, end + 1.0)]
    x += [(1.001, 0.0), (5.0, 0.0), (5.0, 0.0)]
    return np.asarray(t), np.asarray(x)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.lists(conjuncts(), min_size=2, max_size=3), st.floats(0, 1))
def test_a_trajectory_that_flies_the_merged_visit_satisfies_every_original_conjunct(parts, where):
    text = " & ".join(parts)
    d = visits(text)
    assume(d.merged and len(d.visits) == 1)
    (v,) = d.visits
    g = guarantee(v)
    assert g is not None and g.clock is None
    entry = g.lo + where * (g.hi - g.lo)
    end = g.end if g.end is not None else entry + g.hold
    assert math.isfinite(end)
    horizon = 2 * end + 40.0
    t, x = _fly(entry, end, horizon)
    for part in parts:
        verdict = api.check(api.parse_spec(part), t, x, WORLD)
        assert verdict.satisfied, (text, part, entry, end, [c.explanation for c in verdict.conjuncts])


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.lists(conjuncts(), min_size=2, max_size=2), st.floats(0, 1))
def test_two_neighbours_met_in_one_visit_satisfy_both_conjuncts(parts, where):
    """The scheduler's meet of two visits of a region next to each other in the order (one entry
    serving both, ``needed=False``) is sound by the monitor too."""
    from mitlnav.plan.merge import meet

    d = decompose(normalize(api.parse_spec(" & ".join(parts)).formula), KINDS)
    assume(len(d.visits) == 2)
    a, b = d.visits
    m = meet(a, b, needed=False)
    assume(m is not None)
    g = guarantee(m)
    assert g is not None and g.clock is None
    entry = g.lo + where * (g.hi - g.lo)
    end = g.end if g.end is not None else entry + g.hold
    assume(math.isfinite(end))
    t, x = _fly(entry, end, 2 * end + 40.0)
    for part in parts:
        assert api.check(api.parse_spec(part), t, x, WORLD).satisfied, (parts, part, entry, end)
