"""Decomposition into tasks (eqs. 33, 35) and the fragment's limits (Section IV-D)."""

from __future__ import annotations

import math

import pytest

from mitlnav.api import parse_spec, plan
from mitlnav.errors import ScheduleError, UnsupportedFormula
from mitlnav.mitl.passes import normalize
from mitlnav.plan.decompose import decompose

PAPER = (
    "let ta = 3\nlet tb = 3\nlet tu = 10\nlet te = 22\n"
    "F[0, te + tb] G[0, tb] B & (!B U[0, tu] G[0, ta] A) & G !O1 & G !O2"
)


def tasks(text: str, kinds=None, hold_window="exact"):
    return decompose(normalize(parse_spec(text).formula), kinds, hold_window=hold_window)


def test_reach_hold_eq33_as_the_paper_writes_it_subtracts_the_hold_from_the_deadline():
    d = tasks("F[0, 10] G[0, 3] A", hold_window="paper")
    (v,) = d.visits
    assert (v.region, v.deadline.offset, v.hold_end.offset, v.hold_end.event) == ("A", 7.0, 3.0, v.id)
    assert v.rule == "(33)"


def test_reach_hold_exact_window_enters_by_b():
    # F[0,5] G[0,10] A holds iff A holds on [t, t+10] for some t in [0, 5]: entry by 5, not 5 - 10
    (v,) = tasks("F[0, 5] G[0, 10] A").visits
    assert (v.deadline.offset, v.hold_end.offset) == (5.0, 10.0)
    (v,) = tasks("F[0, 10] G[2, 5] A").visits  # A on [t+2, t+5]: entry in [2, 12], held 3 s
    assert (v.releases[0].offset, v.deadline.offset, v.hold_end.offset) == (2.0, 12.0, 3.0)


def test_reach_hold_keeps_symbolic_bounds():
    d = tasks("let tj = 10\nlet th = 3\nF[0, tj] G[0, th] A", hold_window="paper")
    assert str(d.visits[0].deadline) == "tj−th"
    assert str(d.visits[0].hold_end.text) == "th"


def test_precedence_eq35_avoids_until_the_entry():
    d = tasks("!B U[0, 8] A & F[0, 16] B")
    a, b = d.visits
    (av,) = d.avoids
    assert (a.region, b.region, av.region) == ("A", "B", "B")
    assert av.end.event == a.id and av.end.offset == 0.0


def test_nested_precedence_of_37_avoids_through_the_task():
    d = tasks(PAPER, hold_window="paper")
    b_visit, a_visit = d.visits
    precedence = [x for x in d.avoids if x.rule == "(35)"]
    assert precedence[0].region == "B"
    assert precedence[0].end.event == a_visit.id and precedence[0].end.offset == 3.0
    assert a_visit.deadline.offset == 7.0 and b_visit.deadline.offset == 22.0


def test_always_distributes_over_conjunction():
    d = tasks("G (!O1 & !O2) & F[0, 5] A")
    assert [a.region for a in d.avoids] == ["O1", "O2"]
    assert all(math.isinf(a.end.offset) for a in d.avoids)


def test_windowed_avoid_keeps_its_window():
    d = tasks("G[2, 9] !C & F[0, 20] B")
    (av,) = d.avoids
    assert (av.start.offset, av.end.offset) == (2.0, 9.0)


def test_stay_reaches_by_lower_bound_and_holds_to_upper():
    d = tasks("G[8, 12] B")
    (v,) = d.visits
    assert (v.deadline.offset, v.hold_end.offset, v.hold_end.event) == (8.0, 12.0, None)


def test_nested_reach_is_anchored_at_the_entry():
    d = tasks("F[0, 6] (A & F[0, 6] (B & F[0, 6] C))")
    a, b, c = d.visits
    assert b.deadline.event == a.id and c.deadline.event == b.id


def test_eventually_eventually_sums_windows():
    (v,) = tasks("F[1, 3] F[2, 4] A").visits
    assert (v.releases[0].offset, v.deadline.offset) == (3.0, 7.0)


def test_negation_pushed_through_eventually_gives_an_avoid():
    (av,) = tasks("!F[0, 5] B & F[0, 9] A").avoids
    assert (av.region, av.end.offset) == ("B", 5.0)


def test_implication_with_false_antecedent_normalises_away():
    d = tasks("(F[0, 5] A) & (true -> G !O1)")
    assert [a.region for a in d.avoids] == ["O1"]


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("F[0, 5] (A | B)", "disjunction under F"),
        ("G[0, 5] (A | B)", "disjunction under G"),
        ("F[0, 5] A | F[0, 5] B", "disjunction cannot be planned"),
        ("F A", "without a deadline"),
        ("A", "bare proposition"),
        ("!A", "only constrains t = 0"),
        ("(A & B) U[0, 5] C", "left side of U"),
        ("F[0, 5] (A & B)", "exactly one region"),
        ("!(A U[0, 5] B)", "negated temporal"),
        ("false", "'false' can never hold"),
        ("G[0, 5] F[1, 2] A", "under G only"),
    ],
)
def test_unsupported_fragments_are_rejected_with_a_reason(text, fragment):
    with pytest.raises(UnsupportedFormula) as e:
        tasks(text)
    assert fragment in e.value.reason
    assert e.value.line >= 1 and e.value.column >= 1


def test_unknown_name_with_a_world_suggests_close_names():
    with pytest.raises(UnsupportedFormula) as e:
        tasks("F[0, 5] Aa", {"A": "region", "O1": "obstacle"})
    assert "unknown name 'Aa'" in e.value.reason and "'A'" in (e.value.hint or "")


def test_obstacle_cannot_be_a_goal():
    with pytest.raises(UnsupportedFormula, match="obstacle and cannot be reached"):
        tasks("F[0, 5] O1", {"A": "region", "O1": "obstacle"})


def test_hold_longer_than_window_is_a_schedule_error():
    with pytest.raises(ScheduleError, match="does not fit its window"):
        tasks("let ta = 10\nlet tu = 10\n!B U[0, tu] G[0, ta] A & F[0, 30] B", hold_window="paper")


def test_error_points_into_the_source():
    with pytest.raises(UnsupportedFormula) as e:
        plan(parse_spec("F[0, 5] A &\n  F[0, 6] (B U C)", "x.mitl"))
    text = e.value.render()
    assert text.startswith("x.mitl:2:12:") and "^" in text
