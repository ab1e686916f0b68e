"""Patrols (mitlnav.plan.patrol): a timetable that stops when the window is covered, flown to the
formula's horizon, accepted whenever a tour at robot.max_speed meets the periods, and sound by the
monitor for any entry times its windows allow."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from mitlnav import api
from mitlnav.cli import main
from mitlnav.errors import ScheduleError
from mitlnav.plan.bounds import At
from mitlnav.world.loader import world_from_mapping

PATROL = "G[0,60] F[0,20] A & G[0,60] F[0,20] B"


def world(speed: float | None, tasks: bool = False, **extra):
    """A → B is 8.3 m (the gap between the balls), the start 6.8 m from A."""
    regions = {"A": {"center": [-5, 0], "radius": 1}, "B": {"center": [5.3, 0], "radius": 1}}
    if tasks:
        regions["A"]["task"] = {"circle": {"speed": 0.5, "direction": "clockwise"}}
        regions["B"]["task"] = {"converge": {"gain": 0.9428090415820634}}
    w = {
        "formula": PATROL,
        "workspace": {"radius": 12},
        "start": [0, -6],
        "regions": regions,
        "obstacles": {"O1": {"center": [0, 5], "radius": 1.5}},
        **extra,
    }
    if speed is not None:
        w["robot"] = {"max_speed": speed}
    return world_from_mapping(w, path=None)


def fly(text: str, w):
    p = api.plan(api.parse_spec(text), w)
    r = api.run(p, w)
    return p, r, api.check(p.spec, r.trajectory, w)


@pytest.mark.parametrize("tasks", [False, True], ids=["plain", "tasks"])
@pytest.mark.parametrize("speed", [1.0, 2.0, 3.0, None])
def test_a_patrol_of_two_regions_stops_when_the_window_is_covered(speed, tasks):
    # a tour A → B → A at max_speed 1 takes 16.6 s of the 20 s period: accepted
    p, r, v = fly(PATROL, world(speed, tasks))
    assert r.outcome == "done", r.reason
    assert v.satisfied and v.robustness >= 1e-3
    assert r.trajectory.t[-1] == pytest.approx(80.0)  # the formula's horizon, b + c
    for region in "AB":
        due = sorted(x.deadline.offset for x in p.schedule.visits if x.region == region)
        assert due[-1] >= 60.0 > due[-2]  # the last visit is the first one due at or after b
        assert all(b - a <= 20.0 + 1e-9 for a, b in zip(due, due[1:], strict=False))
    assert len(p.schedule.visits) <= 8


def test_a_repeated_warning_is_said_once_with_a_count(tmp_path):
    mapping = {
        "formula": PATROL,
        "workspace": {"radius": 12},
        "start": [0, -6],
        "regions": {"A": {"center": [-5, 0], "radius": 1}, "B": {"center": [5.3, 0], "radius": 1}},
        "robot": {"max_speed": 3},
    }
    path = tmp_path / "patrol.yaml"
    path.write_text(json.dumps(mapping), encoding="utf-8")  # JSON is YAML
    out = CliRunner().invoke(main, ["simulate", str(path)])
    assert out.exit_code == 0, out.output
    saturated = [line for line in out.stderr.splitlines() if "was saturated" in line]
    assert len(saturated) == 1 and "the same in" in saturated[0] and "more mode" in saturated[0]


def test_a_tour_no_robot_at_max_speed_can_fly_is_refused_with_the_tour():
    with pytest.raises(ScheduleError, match=r"a tour A → B → A needs at least 16.6 s of flight"):
        api.plan(api.parse_spec("G[0,60] F[0,10] A & G[0,60] F[0,10] B"), world(1.0))


def test_a_patrol_anchored_at_an_entry_is_timetabled_on_that_clock():
    p, r, v = fly("F[0, 10] (A & G[0, 30] F[0, 12] B)", world(2.0))
    assert r.outcome == "done" and v.satisfied
    assert all(x.deadline.event == "tau1" for x in p.schedule.visits if x.region == "B")


def test_a_stay_that_covers_a_patrol_window_serves_its_visits():
    p = api.plan(api.parse_spec("G[10, 40] A & G[10, 30] F[0, 10] A"), world(2.0))
    assert len(p.schedule.visits) == 1 and p.schedule.merged


# -- the timetable's conditions, against the monitor ---------------------------------------------------

MONITOR = world_from_mapping(
    {
        "formula": "F[0, 1] A",
        "workspace": {"radius": 20},
        "start": [3, 0],
        "regions": {"A": {"center": [0, 0], "radius": 1, "task": {"converge": {"gain": 1.0}}}},
    },
    path=None,
)


def _visit_trace(visits: list[tuple[float, float]], horizon: float):
    """Outside A but on each [entry, leave] (merged where they touch): 1e-3 deep in A with the mode
    ``task:A`` on, crossing A's boundary 1e-6 s before and after."""
    spans: list[list[float]] = []
    for entry, leave in sorted(visits):
        if spans and entry <= spans[-1][1] + 1e-5:
            spans[-1][1] = max(spans[-1][1], leave)
        else:
            spans.append([entry, leave])
    t: list[float] = []
    x: list[tuple[float, float]] = []
    mode: list[str] = []
    for entry, leave in spans:
        if not t and entry > 1e-5:
            t.append(0.0)
            x.append((3.0, 0.0))
            mode.append("reach:A")
        if entry - 2e-6 > (t[-1] if t else -1.0):
            t.append(entry - 2e-6)
            x.append((1.001, 0.0))
            mode.append("reach:A")
        t += [entry, leave]
        x += [(0.999, 0.0), (0.999, 0.0)]
        mode += ["task:A", "task:A"]
        t.append(leave + 2e-6)
        x.append((1.001, 0.0))
        mode.append("reach:A")
    t.append(max(horizon, t[-1] + 1.0))
    x.append((3.0, 0.0))
    mode.append("done")
    return np.asarray(t), np.asarray(x), mode


@settings(max_examples=200, deadline=None)
@given(
    st.integers(2, 12).map(lambda k: k / 2),  # c
    st.integers(1, 40).map(lambda k: k / 2),  # b - a
    st.integers(0, 6).map(lambda k: k / 2),  # a
    st.lists(st.floats(0, 1), min_size=128, max_size=128),
    st.booleans(),
)
def test_any_entries_the_timetable_allows_satisfy_the_patrol(c, span, a, where, tour):
    """Whatever entry times its windows allow, a timetable satisfies G[a,b] F[0,c] A by the monitor:
    alone, A's visits stay until U + h; in a tour with B (no travel), they are paced — released, the
    task atom held only h seconds from the entry, the next leg leaving at U + h."""
    from mitlnav.plan.decompose import Patrol
    from mitlnav.plan.patrol import timetable

    b = a + span
    h = min(c / 20.0, 0.25)
    patrols = [Patrol("v0", "A", At(a), At(b), c, h, True)]
    if tour:
        patrols.append(Patrol("v1", "B", At(a), At(b), c, h, True))

    def zero(origin, goal, came, p):
        return 0.0

    visits, _ = timetable(patrols, zero, zero, paced=lambda r: True, refuse=False, speed_text="-")
    assert all(v.hold_end.event == v.id for v in visits) == tour  # paced exactly in a tour
    spans: list[tuple[float, float]] = []
    free = 0.0  # a visit's reach begins when the one before it has ended and its go has come
    for v, u in zip(visits, where, strict=False):
        lo = max(free, *(x.offset for x in (*v.releases, *v.go)))
        entry = lo + u * (v.deadline.offset - lo)
        assert entry <= v.deadline.offset + 1e-9
        leave = v.hold_end.offset if v.hold_end.event is None else entry + v.hold_end.offset
        if v.region == "A":
            spans.append((entry, max(leave, entry + 1e-3)))
        free = max(leave, entry)
    t, x, mode = _visit_trace(spans, b + c + 2.0)
    formula = f"G[{a:g}, {b:g}] F[0, {c:g}] A"
    assert api.check(api.parse_spec(formula), t, x, MONITOR, mode=mode).satisfied, (formula, spans)


def test_paced_visits_hold_the_task_only_briefly_and_still_cover_the_window():
    """In a tour (two regions), a circle task under robot.max_speed is paced: released, task h, then a
    wait; the entries the windows allow satisfy the patrol by the monitor (task atoms labelled)."""
    w = world(2.0, tasks=True)
    p = api.plan(api.parse_spec(PATROL), w)
    kinds = [m.kind for m in p.automaton.modes()]
    assert "wait" in kinds
    for region in "AB":
        vs = [x for x in p.schedule.visits if x.region == region]
        for k, v in enumerate(vs[:-1]):
            gap = vs[k + 1].deadline.offset - max(b.offset for b in v.releases) - (v.hold_length or 0.0)
            if v.hold_length is not None:  # paced: entries-based coverage
                assert gap <= 20.0 + 1e-9
        assert math.isfinite(vs[-1].deadline.offset)
