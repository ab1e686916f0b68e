"""Scheduling: order, event names, consistency checks (docs/design.md §5)."""

from __future__ import annotations

import pytest

from mitlnav.api import parse_spec
from mitlnav.errors import ScheduleError
from mitlnav.mitl.passes import normalize
from mitlnav.plan.decompose import decompose
from mitlnav.plan.schedule import schedule


def sched(text: str, hold_window: str = "exact"):
    return schedule(decompose(normalize(parse_spec(text).formula), hold_window=hold_window))


def test_paper_order_is_a_then_b_and_events_follow_it():
    s = sched("F[0, 25] G[0, 3] B & (!B U[0, 10] G[0, 3] A)")
    assert [v.region for v in s.visits] == ["A", "B"]
    assert [v.id for v in s.visits] == ["tau1", "tau2"]
    b = s.visits[1]
    assert any(r.event == "tau1" and r.offset == 3.0 for r in b.releases)  # ◇[τ1+ta, te] B
    assert list(s.dag.edges) == [("tau1", "tau2")]


def test_earliest_deadline_first_for_unordered_visits():
    s = sched("F[0, 18] C & F[0, 6] A & F[0, 12] B")
    assert [v.region for v in s.visits] == ["A", "B", "C"]


def test_precedence_beats_deadline_order():
    # B has the earlier deadline, but ¬B U A puts A first (eq. 35)
    s = sched("F[0, 5] B & !B U[0, 9] A & F[0, 20] C")
    assert [v.region for v in s.visits] == ["A", "B", "C"]


def test_cycle_is_reported():
    with pytest.raises(ScheduleError, match="cycle"):
        sched("!B U[0, 5] A & !A U[0, 5] B")


def test_contradictory_deadlines():
    with pytest.raises(ScheduleError, match="cannot be entered by its deadline"):
        sched("F[0, 2] G[0, 3] A & F[0, 2] G[0, 3] B")
    with pytest.raises(ScheduleError, match="cannot be entered by its deadline"):
        sched("F[0, 5] G[0, 3] A & F[0, 6] G[0, 3] B", hold_window="paper")


def test_release_after_deadline_of_successor():
    with pytest.raises(ScheduleError, match="cannot be entered"):
        sched("!B U[0, 9] G[0, 4] A & F[0, 3] B")


def test_region_avoided_forever_cannot_be_visited():
    with pytest.raises(ScheduleError, match="avoided at all times"):
        sched("G !A & F[0, 5] A")


def test_windowed_avoid_overlapping_the_visit_is_a_conflict():
    with pytest.raises(ScheduleError, match="may fall in that window"):
        sched("G[0, 12] !A & F[0, 10] A")


def test_windowed_avoid_after_the_visit_is_fine():
    s = sched("G[20, 30] !A & F[0, 10] G[0, 2] A")
    assert s.visits[0].region == "A"


def test_stay_ending_before_it_can_begin():
    with pytest.raises(ScheduleError):
        sched("F[0, 9] G[0, 5] A & G[3, 4] B", hold_window="paper")


def test_timing_earliest_latest():
    s = sched("F[0, 10] G[0, 3] A & F[0, 20] B", hold_window="paper")
    assert s.timing["tau1"].latest == 7.0
    s = sched("F[0, 10] G[0, 3] A & F[0, 20] B")
    assert s.timing["tau1"].latest == 10.0
    assert s.timing["tau2"].earliest == 3.0 and s.timing["tau2"].latest == 20.0
