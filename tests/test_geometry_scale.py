"""Sort-and-sweep separation and overlap checks: the same answers as the pairwise definitions, at scale."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mitlnav.world.geometry import _positive_separation, overlapping_pairs, separation
from mitlnav.world.loader import world_from_mapping
from mitlnav.world.model import Ball


def _brute(balls: dict[str, Ball], r_w: float, positive: bool) -> tuple[float, tuple[str, ...]]:
    """Prop. 5's r̄ by the definition: every pair, then every ball against the boundary, first minimum wins."""
    items = list(balls.items())
    best, binding = math.inf, ()
    for i, (na, a) in enumerate(items):
        for nb, b in items[i + 1 :]:
            v = (math.dist(a.center, b.center) - a.radius - b.radius) / 2.0
            if (v > 0 or not positive) and v < best:
                best, binding = v, (na, nb)
    for na, a in items:
        v = (r_w - math.hypot(*a.center) - a.radius) / 2.0
        if (v > 0 or not positive) and v < best:
            best, binding = v, (na,)
    return best, binding


# integer grids make exact ties and touching balls common, the hard cases for a sweep
coords = st.integers(-6, 6).map(float) | st.floats(-6, 6, allow_nan=False)
balls_st = st.lists(
    st.tuples(st.tuples(coords, coords), st.sampled_from([0.5, 1.0, 1.5]) | st.floats(0.01, 3)),
    min_size=0,
    max_size=25,
)


@settings(max_examples=300, deadline=None)
@given(balls_st)
def test_sweep_agrees_with_the_pairwise_definitions(raw) -> None:
    balls = {f"O{k}": Ball(c, r) for k, (c, r) in enumerate(raw)}
    for positive, fn in ((False, separation), (True, _positive_separation)):
        s = fn(balls, 20.0)
        assert (s.r_bar, s.binding) == _brute(balls, 20.0, positive)
    seq = list(balls.values())
    brute = [
        (i, j)
        for i in range(len(seq))
        for j in range(i + 1, len(seq))
        if math.dist(seq[i].center, seq[j].center) <= seq[i].radius + seq[j].radius
    ]
    assert overlapping_pairs(seq) == brute


def test_paper_table_one_binding_pair_is_kept() -> None:
    from mitlnav.world.loader import load_world

    w = load_world("specs/paper.yaml")
    s = separation({n: o.ball for n, o in w.obstacles.items()}, w.workspace_radius)
    assert s.binding == ("O2", "O9")


def _grid_world(n: int, *, touching: bool = False) -> dict:
    side = int(n**0.5) + 1
    pitch = 1.0 if touching else 3.0
    obstacles = {
        f"O{i + 1}": {"center": [10 + pitch * (i // side), 10 + pitch * (i % side)], "radius": 0.5}
        for i in range(n)
    }
    return {
        "formula": "F[0, 5] A",
        "workspace": {"radius": 5 * side + 40},
        "start": [-3, 0],
        "regions": {"A": {"center": [3, 0], "radius": 0.5}},
        "obstacles": obstacles,
    }


def test_ten_thousand_disjoint_obstacles_validate() -> None:
    w = world_from_mapping(_grid_world(10_000))
    assert len(w.obstacles) == 10_000
    s = separation({n: o.ball for n, o in w.obstacles.items()}, w.workspace_radius)
    assert s.r_bar == 1.0 and s.binding == ("O1", "O2")


def test_touching_obstacles_in_a_big_grid_are_refused_with_the_first_pair() -> None:
    import pytest

    from mitlnav.errors import WorldError

    with pytest.raises(WorldError, match="obstacles O1 and O2 intersect"):
        world_from_mapping(_grid_world(4_000, touching=True))


def test_obstacles_on_one_line_sweep_along_it() -> None:
    balls = [Ball((0.0, 3.0 * k), 1.0) for k in range(3_000)] + [Ball((0.0, 1.5), 0.6)]
    assert overlapping_pairs(balls) == [(0, 3000), (1, 3000)]
    named = {f"O{k}": b for k, b in enumerate(balls)}
    assert separation(named, 1e5).binding == ("O0", "O3000")
    assert np.isclose(_positive_separation(named, 1e5).r_bar, 0.5)
