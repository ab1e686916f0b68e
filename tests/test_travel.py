"""Travel-time lower bounds of legs and the standoff points of leave modes."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mitlnav.plan.route import RouteError, route
from mitlnav.plan.travel import DEFAULT_MAX_SPEED, leg, leg_time, speed_limit, standoff
from mitlnav.world.loader import world_from_mapping
from mitlnav.world.model import Ball

BASE = {
    "formula": "F[0, 10] A",
    "workspace": {"radius": 10},
    "start": [6, -6],
    "regions": {"A": {"center": [4, 2], "radius": 1}, "B": {"center": [-4, 3], "radius": 1}},
    "obstacles": {"O1": {"center": [0, 0], "radius": 1.5}, "O2": {"center": [1, 5], "radius": 1}},
}


def test_speed_limit_is_the_worlds_or_the_documented_default():
    w = world_from_mapping(BASE)  # no robot: the world's default limit, which is the world's own
    assert speed_limit(w).value == DEFAULT_MAX_SPEED and speed_limit(w).explicit
    free = world_from_mapping({**BASE, "robot": {"max_speed": None}})  # unbounded: the default for estimates
    assert speed_limit(free).value == DEFAULT_MAX_SPEED and not speed_limit(free).explicit
    w3 = world_from_mapping({**BASE, "robot": {"max_speed": 3.0}})
    assert speed_limit(w3).value == 3.0 and speed_limit(w3).explicit


def test_leg_is_the_shortest_route_between_the_balls_at_the_speed_limit():
    w = world_from_mapping({**BASE, "robot": {"max_speed": 4.0}})
    lg = leg(w, "start", "B")
    # O1 (radius 1.5 at the origin, kept the margin 0.001 away) lies across the straight line:
    # two tangents and the arc between them (the one-disc shortest path), less B's radius
    s, g, r = (6.0, -6.0), (-4.0, 3.0), 1.5 + 1e-3
    ds, dg = math.hypot(*s), math.hypot(*g)
    theta = math.acos((s[0] * g[0] + s[1] * g[1]) / (ds * dg))
    around = (
        math.sqrt(ds**2 - r**2)
        + math.sqrt(dg**2 - r**2)
        + r * (theta - math.acos(r / ds) - math.acos(r / dg))
    )
    assert lg.distance == pytest.approx(around - 1.0, rel=1e-12)
    assert lg.distance > math.dist(s, g) - 1.0
    assert lg.time == lg.distance / 4.0
    assert leg(w, "A", "B").distance == math.dist((4, 2), (-4, 3)) - 2.0
    assert "needs speed" in lg.describe(2.0)


@settings(max_examples=50, deadline=None)
@given(
    st.tuples(st.floats(-5, 5), st.floats(-5, 5)),
    st.tuples(st.floats(-5, 5), st.floats(-5, 5)),
    st.floats(0, 2),
    st.floats(0, 2),
)
def test_leg_time_is_a_lower_bound_for_any_pair_of_points(a, b, ra, rb):
    w = world_from_mapping(BASE)
    t = leg_time(w, Ball(a, ra), Ball(b, rb))
    # never below the straight gap between the balls
    assert t >= max(0.0, math.dist(a, b) - ra - rb) / DEFAULT_MAX_SPEED - 1e-12
    # and never above the length of a collision-free path between the centres (a route that keeps
    # 0.005 from the obstacles, more than the margin), when the centres are in free space
    obstacles = [w.ball(n) for n in w.obstacles]
    if all(math.dist(p, o.center) > o.radius + 0.02 for p in (a, b) for o in obstacles):
        try:
            path = route(a, b, obstacles, clearance=0.01, workspace_radius=10.0)
        except RouteError:
            return
        assert t <= path.polyline_length / DEFAULT_MAX_SPEED + 1e-9


def test_standoff_is_outside_the_region_clear_of_the_others_and_in_the_workspace():
    w = world_from_mapping(BASE)
    for region in ("A", "B"):
        ball = standoff(w, region, ("O1", "O2", "A", "B"), toward=(0.0, -8.0))
        own = w.ball(region)
        assert math.dist(ball.center, own.center) - own.radius - ball.radius > 0
        for o in ("O1", "O2", "A", "B"):
            if o != region:
                assert math.dist(ball.center, w.ball(o).center) - w.ball(o).radius > ball.radius
        assert math.hypot(*ball.center) + ball.radius < w.workspace_radius
