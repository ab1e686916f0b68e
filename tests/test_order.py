"""Order search (branch and bound over precedence-respecting orders, EDD as the first incumbent)."""

from __future__ import annotations

import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mitlnav import api
from mitlnav.errors import ScheduleError
from mitlnav.plan.order import OrderProblem, OrderResult, branch_and_bound, earliest_deadline_first


def _problem(jobs, preds=None):
    """Single-machine jobs (release, duration, deadline): the classic 1|r_j, prec|L_max."""
    ids = tuple(str(i) for i in range(len(jobs)))
    preds = preds or {i: frozenset() for i in ids}

    def step(state, vid):
        end, worst, count = state if state else (0.0, -math.inf, 0)
        r, p, d = jobs[int(vid)]
        start = max(end, r)
        return (start + p, max(worst, start + p - d), count + 1)

    def score(state):
        return (state[1], 0.0) if state else (-math.inf, 0.0)

    def bound(state, remaining):
        return max(state[0] + jobs[int(v)][1] - jobs[int(v)][2] for v in remaining)

    edd = tuple(sorted(ids, key=lambda v: jobs[int(v)][2]))
    return OrderProblem(ids, preds, edd, step, score, bound), step, score


def _brute(jobs, step, score):
    best = math.inf
    for perm in itertools.permutations(str(i) for i in range(len(jobs))):
        s = None
        for v in perm:
            s = step(s, v)
        best = min(best, score(s)[0])
    return best


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(0, 10), st.integers(1, 5), st.integers(1, 25)).map(
            lambda t: (float(t[0]), float(t[1]), float(t[2]))
        ),
        min_size=1,
        max_size=6,
    )
)
def test_branch_and_bound_finds_the_least_worst_lateness(jobs):
    p, step, score = _problem(jobs)
    found = branch_and_bound(p)
    assert found.exact
    s = None
    for v in found.order:
        s = step(s, v)
    assert score(s)[0] == _brute(jobs, step, score)
    assert sorted(found.order) == sorted(p.ids)


def test_edd_is_beaten_when_a_release_time_makes_it_late():
    # job 0: long, loose deadline; job 1 released at 1 with a tight deadline: EDD's order is late
    jobs = [(0.0, 5.0, 20.0), (1.0, 1.0, 2.5), (0.0, 1.0, 3.0)]
    p, step, score = _problem(jobs)
    assert earliest_deadline_first(p).order == ("1", "2", "0")
    found = branch_and_bound(p)
    s = None
    for v in found.order:
        s = step(s, v)
    assert score(s)[0] < 0  # on time


def test_precedences_are_respected_and_a_tiny_budget_says_the_order_is_heuristic():
    jobs = [(0.0, 1.0, 50.0)] * 7
    preds = {str(i): frozenset({str(i - 1)}) if i in (3, 5) else frozenset() for i in range(7)}
    p, *_ = _problem(jobs, preds)
    found = branch_and_bound(p)
    assert found.order.index("2") < found.order.index("3") and found.order.index("4") < found.order.index("5")
    small = branch_and_bound(p, budget=3)
    assert not small.exact and "not proven best" in small.note


def test_the_planner_takes_the_order_search_as_a_parameter():
    spec = api.parse_spec("F[0, 20] G[0, 12] A & F[0, 10] B")
    assert [v.region for v in api.plan(spec).schedule.visits] == ["B", "A"]

    def first_come(p: OrderProblem) -> OrderResult:
        return OrderResult(p.ids, False, "in order of appearance")

    with pytest.raises(ScheduleError, match="cannot be entered by its deadline"):
        api.plan(spec, order=first_come)  # A first: its 12 s hold ends after B's deadline
