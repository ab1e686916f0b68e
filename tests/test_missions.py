"""Timed reach / hold / avoid missions end to end: every row of the planner's acceptance table.

All in one world (fig2 without C): plan, simulate, and check the *original* formula.
"""

from __future__ import annotations

import pytest

from mitlnav import api
from mitlnav.errors import ScheduleError, UnsupportedFormula
from mitlnav.world.loader import world_from_mapping

WORLD = {
    "formula": "F[0, 10] A",
    "workspace": {"radius": 10},
    "start": [6, -6],
    "regions": {
        "A": {
            "center": [4, 2],
            "radius": 1,
            "task": {"circle": {"speed": 1.5, "direction": "counterclockwise"}},
        },
        "B": {"center": [-4, 3], "radius": 1, "task": {"converge": {"gain": 0.9428090415820634}}},
    },
    "obstacles": {"O1": {"center": [0, 0], "radius": 1.5}, "O2": {"center": [1, 5], "radius": 1}},
    "robot": {"max_speed": None},  # the paper's unbounded robot: the table is about what can be planned
}
MARGIN = 1e-3  # the controller's: each reach aims at r(1 − margin), r = 1 here


def world(**extra):
    return world_from_mapping({**WORLD, **extra}, path=None)


def fly(text: str, w=None):
    w = w if w is not None else world()
    p = api.plan(api.parse_spec(text), w)
    r = api.run(p, w)
    v = api.check(p.spec, r.trajectory, w)
    return p, r, v


def kinds(p) -> list[str]:
    return [m.kind for m in p.automaton.modes()]


@pytest.mark.parametrize(
    "text, mode_kind",
    [
        ("G[0,20] !A & F[25,30] A", "wait"),  # A avoided until 20: wait, then reach it
        ("G[0,5] !A & F[6,12] A", "wait"),
        ("G[0,5] !A & F[0,10] A", "wait"),
        ("G[0,10] !B & F[0,20] B", "wait"),
        ("F[0,10] A & G[2,4] !A", "wait"),
        ("G[5,8] A & G[10,15] !A", "leave"),  # stay in A, then leave it before its window opens
        ("F[0,10] G[0,3] A & G[12,16] !A", "leave"),
        ("G[5,8] A & F[10,16] B & G[10,20] !A", "leave"),
        ("F[0,5] G[0,10] A", "task"),  # the exact (33) window: entry by 5
        ("F[0,20] G[0,12] A & F[0,10] B", "task"),
        ("G[0,30] F[0,10] A", "task"),  # a patrol; A has a task, so each visit runs it briefly
        ("G[0,20] F[0,8] G[0,3] B", "task"),
    ],
)
def test_table_rows_are_satisfied_with_a_real_margin(text, mode_kind):
    p, r, v = fly(text)
    assert mode_kind in kinds(p)
    assert r.outcome == "done", r.reason
    assert v.satisfied, v
    assert v.robustness >= 0.99 * MARGIN


def test_a_visit_after_its_avoid_window_waits_outside_until_the_window_closes():
    p, r, _ = fly("G[0,20] !A & F[25,30] A")
    wait = p.automaton.mode("wait:A")
    assert "A" in wait.invariant.free_of and wait.invariant.until.offset == 20
    assert "A" not in p.automaton.mode("reach:A").flow.avoid  # no longer avoided once the window is over
    assert [m.name for m in r.modes][:2] == ["wait:A", "reach:A"] and r.modes[0].end == pytest.approx(20)


def test_leave_comes_before_the_window_and_done_rests_outside():
    p, r, _ = fly("G[5,8] A & G[10,15] !A")
    names = [m.name for m in r.modes]
    assert names == ["reach:A", "task:A", "leave:A", "done"]
    leave = next(m for m in r.modes if m.name == "leave:A")
    assert leave.end < 10.0
    assert "A" in p.automaton.mode("done").invariant.free_of


def test_reach_and_hold_first_is_planned_second_when_edd_would_fail():
    p, *_ = fly("F[0,20] G[0,12] A & F[0,10] B")
    assert [v.region for v in p.schedule.visits] == ["B", "A"]


def test_the_papers_reading_of_33_is_a_world_option():
    w = world(planner={"hold_window": "paper"})
    with pytest.raises(ScheduleError, match="needs entry by"):
        api.plan(api.parse_spec("F[0,5] G[0,10] A"), w)


def test_implausible_speeds_are_refused_at_the_default_limit_and_warned_about_without_one():
    # the world's default speed limit (2 m/s) is a limit: a plan must respect it
    with pytest.raises(ScheduleError, match=r"start → B: 12.6 away, 0.2 s available, needs speed 63.2"):
        api.plan(api.parse_spec("F[0,0.2] B"), world(robot={}))
    with pytest.raises(ScheduleError, match=r"start → B: 12.6 away, 0.2 s available, needs speed 63.2"):
        api.plan(api.parse_spec("F[0,0.2] B"), world(robot={"max_speed": 2.0}))
    # with max_speed: null (the paper's robot) it is a warning, measured against the default
    p = api.plan(api.parse_spec("F[0,0.2] B"), world())
    (warning,) = [w for w in p.warnings if "leg" in w]
    assert "start → B" in warning and "0.2 s available" in warning and "needs speed 63.2" in warning
    # (33) as the paper writes it leaves 0.3 s for 7.25 m; the exact window leaves 7.1 s
    paper = api.plan(api.parse_spec("F[0,7.1] G[0,6.8] A"), world(planner={"hold_window": "paper"}))
    assert any("start → A" in w and "0.3 s available" in w for w in paper.warnings)
    _, r, v = fly("F[0,7.1] G[0,6.8] A", world(robot={"max_speed": 2.0}))
    assert v.satisfied and r.outcome == "done"


def test_a_reactive_pattern_is_named_for_what_it_is():
    w = world_from_mapping(
        {**WORLD, "regions": {**WORLD["regions"], "C": {"center": [-2, -5], "radius": 1.2}}}, path=None
    )
    with pytest.raises(UnsupportedFormula, match="reactive \\(response\\) pattern"):
        api.plan(api.parse_spec("G (C -> F[0,5] B)"), w)


def test_a_window_avoid_that_covers_the_whole_visit_window_is_refused_with_the_reason():
    with pytest.raises(ScheduleError, match="avoided on \\[0, 12\\]"):
        api.plan(api.parse_spec("G[0,12] !A & F[0,10] A"), world())
