"""Tests of mitlnav.mitl.printer: canonical text, minimal parentheses, exact numbers, and the round trip."""

from __future__ import annotations

import math
import re

import pytest
from hypothesis import given
from hypothesis import strategies as st
from strategies import formulas, intervals, names

from mitlnav.mitl.parser import parse
from mitlnav.mitl.printer import interval_text, number_text, to_text
from mitlnav.mitl.syntax import (
    UNBOUNDED,
    Always,
    And,
    Const,
    Eventually,
    Implies,
    Interval,
    Not,
    Or,
    Prop,
    Until,
)

a, b, c, d = (Prop(n) for n in "abcd")


@given(formulas(max_depth=5))
def test_round_trip_ascii(phi):
    assert parse(to_text(phi)) == phi


@given(formulas(max_depth=5))
def test_round_trip_unicode(phi):
    assert parse(to_text(phi, unicode=True)) == phi


@given(formulas(names=names(), max_depth=3, max_leaves=6))
def test_round_trip_with_tricky_names(phi):
    assert parse(to_text(phi)) == phi


@given(formulas(max_depth=4))
def test_text_is_canonical(phi):
    text = to_text(phi)
    assert to_text(parse(text)) == text
    assert to_text(parse(to_text(phi, unicode=True)), unicode=True) == to_text(phi, unicode=True)


@given(formulas(max_depth=4))
def test_unicode_text_uses_no_ascii_operators(phi):
    text = to_text(phi, unicode=True)
    assert not re.search(r"[!&|]|->|\binf\b|\btrue\b|\bfalse\b|\bF\b|\bG\b", text), text


@given(intervals(max_bound=1e6))
def test_interval_bounds_print_exactly(itv):
    assert parse(f"F{interval_text(itv)} p").interval == itv


@given(st.floats(0, 1e300, allow_nan=False, allow_infinity=False))
def test_numbers_read_back_exactly(v):
    assert float(number_text(v)) == v


@pytest.mark.parametrize(
    ("value", "text"),
    [(3.0, "3"), (0.0, "0"), (0.1, "0.1"), (2.5, "2.5"), (1e-07, "1e-07"), (1e16, "1e+16"), (5, "5")],
)
def test_number_text(value, text):
    assert number_text(value) == text


@pytest.mark.parametrize(
    ("phi", "ascii_", "unicode"),
    [
        (Implies(a, Implies(b, c)), "a -> b -> c", "a → b → c"),
        (Implies(Implies(a, b), c), "(a -> b) -> c", "(a → b) → c"),
        (Or((a, And((b, c)))), "a | b & c", "a ∨ b ∧ c"),
        (And((Or((a, b)), c)), "(a | b) & c", "(a ∨ b) ∧ c"),
        (And((And((a, b)), c)), "(a & b) & c", "(a ∧ b) ∧ c"),
        (Or((a, Or((b, c)))), "a | (b | c)", "a ∨ (b ∨ c)"),
        (And((a, Until(b, UNBOUNDED, c))), "a & b U c", "a ∧ b U c"),
        (Until(Until(a, UNBOUNDED, b), UNBOUNDED, c), "(a U b) U c", "(a U b) U c"),
        (Until(a, UNBOUNDED, Until(b, UNBOUNDED, c)), "a U (b U c)", "a U (b U c)"),
        (
            Until(Not(a), Interval(0, 10), Always(Interval(0, 3), b)),
            "!a U[0, 10] G[0, 3] b",
            "¬a U[0, 10] □[0, 3] b",
        ),
        (Not(Until(a, UNBOUNDED, b)), "!(a U b)", "¬(a U b)"),
        (Not(And((a, b))), "!(a & b)", "¬(a ∧ b)"),
        (Not(Not(a)), "!!a", "¬¬a"),
        (Always(UNBOUNDED, And((a, b))), "G (a & b)", "□(a ∧ b)"),
        (Always(UNBOUNDED, Eventually(UNBOUNDED, a)), "G F a", "□◇a"),
        (Eventually(Interval(1, math.inf, False, False), a), "F(1, inf) a", "◇(1, ∞) a"),
        (Eventually(Interval(0, 2, True, False), Not(a)), "F[0, 2) !a", "◇[0, 2) ¬a"),
        (
            Always(Interval(0.5, 2.25, False, True), Implies(a, b)),
            "G(0.5, 2.25] (a -> b)",
            "□(0.5, 2.25] (a → b)",
        ),
        (And((Const(True), Not(Const(False)))), "true & !false", "⊤ ∧ ¬⊥"),
        (Until(Always(UNBOUNDED, a), Interval(1, 2), b), "G a U[1, 2] b", "□a U[1, 2] b"),
        (
            Eventually(UNBOUNDED, Until(a, Interval(0, 1, False, True), b)),
            "F (a U(0, 1] b)",
            "◇(a U(0, 1] b)",
        ),
    ],
)
def test_canonical_text(phi, ascii_, unicode):
    assert to_text(phi) == ascii_
    assert to_text(phi, unicode=True) == unicode
    assert parse(ascii_) == parse(unicode) == phi


def test_paper_formula_prints_canonically():
    phi = parse("let te = 22\nlet tb = 3\nF[0, te + tb] G[0, tb] B & (!B U[0, 10] G[0, 3] A) & G !O1 & G !O2")
    assert to_text(phi) == "F[0, 25] G[0, 3] B & !B U[0, 10] G[0, 3] A & G !O1 & G !O2"
    assert to_text(phi, unicode=True) == "◇[0, 25] □[0, 3] B ∧ ¬B U[0, 10] □[0, 3] A ∧ □¬O1 ∧ □¬O2"


def test_degenerate_nary_nodes_print_as_their_meaning():
    """And/Or with fewer than two operands are not what the parser builds, but print sensibly."""
    assert to_text(And((a,))) == "a"
    assert to_text(Not(Or((a,)))) == "!a"
    assert to_text(And(())) == "true"
    assert to_text(Or(()), unicode=True) == "⊥"


def test_int_bounds_built_by_hand_print():
    assert to_text(Eventually(Interval(0, 5), a)) == "F[0, 5] a"
