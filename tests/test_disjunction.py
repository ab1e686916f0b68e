"""Disjunctions: bounded DNF over the plannable fragment, the better branch planned, verdict on the original."""

from __future__ import annotations

import pytest
from test_missions import fly, world

from mitlnav import api
from mitlnav.errors import UnsupportedFormula
from mitlnav.mitl.passes import normalize
from mitlnav.mitl.printer import to_text
from mitlnav.plan.disjunction import MAX_BRANCHES, branches


def texts(spec: str) -> list[str]:
    return [to_text(b) for b in branches(normalize(api.parse_spec(spec).formula))]


def test_distribution_under_f_u_and_conjunctions():
    assert texts("F[0, 10] (A | B)") == ["F[0, 10] A", "F[0, 10] B"]
    assert texts("!C U[0, 5] (A | B)") == ["!C U[0, 5] A", "!C U[0, 5] B"]
    assert texts("(F[0, 5] A | F[0, 5] B) & (G !C | F[0, 9] C)") == [
        "F[0, 5] A & G !C",
        "F[0, 5] A & F[0, 9] C",
        "F[0, 5] B & G !C",
        "F[0, 5] B & F[0, 9] C",
    ]
    assert texts("G[0, 5] (A | B)") == ["G[0, 5] A", "G[0, 5] B"]  # sufficient, not equivalent
    assert texts("F[0, 5] A & G !C") == ["F[0, 5] A & G !C"]


def test_reactive_patterns_are_not_expanded_and_keep_their_message():
    assert len(texts("G (C -> F[0, 5] B)")) == 1


def test_past_the_cap_a_clear_error():
    many = " & ".join(f"(F[0, 9] A | F[0, {i + 10}] B)" for i in range(6))  # 2^6 = 64 branches
    with pytest.raises(UnsupportedFormula, match=f"more than {MAX_BRANCHES} branches"):
        api.plan(api.parse_spec(many))


@pytest.mark.parametrize("text", ["F[0,10] (A | B)", "F[0,10] A | F[0,10] B"])
def test_the_better_branch_is_planned_and_the_original_formula_is_satisfied(text):
    p, r, v = fly(text)
    assert [b.chosen for b in p.branches] == [True, False]  # A is nearer to the start [6, -6]
    assert [v_.region for v_ in p.schedule.visits] == ["A"]
    assert r.outcome == "done" and v.satisfied
    # the verdict is on the original formula: its conjunct is the whole disjunction
    assert v.conjuncts[0].text == text.replace("F[0,10]", "F[0, 10]")


def test_an_infeasible_branch_loses_with_its_reason():
    p = api.plan(api.parse_spec("F[0, 10] (A | B) & G[0, 12] !A"), world())
    (chosen,) = [b for b in p.branches if b.chosen]
    (lost,) = [b for b in p.branches if not b.chosen]
    assert chosen.text.startswith("F[0, 10] B") and lost.cost is None and "avoided on [0, 12]" in lost.reason
