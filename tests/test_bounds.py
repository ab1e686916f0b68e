"""Event-anchored bounds ``τᵢ + offset`` (plan/bounds.py): resolution, shifts and their symbolic text."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mitlnav.plan.bounds import ZERO, At, number_text, tau_text


def test_resolve_adds_the_event_time_or_nothing() -> None:
    assert At(3.0, "tau1").resolve({"tau1": 4.25}) == 7.25
    assert At(22.0).resolve({}) == 22.0 and ZERO.resolve({"tau1": 5.0}) == 0.0
    with pytest.raises(KeyError):
        At(3.0, "tau2").resolve({"tau1": 1.0})


def test_text_takes_no_part_in_equality() -> None:
    assert At(7.0, None, "tu−ta") == At(7.0) and At(7.0, "tau1") != At(7.0)
    assert hash(At(7.0, None, "tu−ta")) == hash(At(7.0))


def test_shift_keeps_the_symbolic_text_in_step() -> None:
    """The windows of (37): t_u − t_a, τ1 + t_a, t_e + t_b − t_b = t_e (paper Section IV-C)."""
    assert At(10.0, None, "tu").shifted(3.0, "ta", minus=True).text == "tu−ta"
    b = At(25.0, None, "te + tb").shifted(3.0, "tb", minus=True)
    assert (b.offset, b.text) == (22.0, "te")
    c = At(0.0, "tau1").shifted(3.0, "ta")
    assert (c.offset, c.event, c.text, str(c)) == (3.0, "tau1", "ta", "τ1+ta")
    assert At(7.0, None, "tu − ta").shifted(3.0, "ta").text == "tu"
    assert At(10.0, None, "2*tu").shifted(1.0).text == "2*tu+1"


def test_shift_of_numbers_stays_numeric_and_non_sums_are_parenthesised() -> None:
    s = At(5.0).shifted(2.0)
    assert (s.offset, s.text) == (7.0, None)
    assert At(1.0, None, "(a+b)").shifted(2.0, "c", minus=True).text == "(a+b)−(c)"


def test_number_and_tau_texts() -> None:
    assert [number_text(v) for v in (3.0, 0.5, math.inf)] == ["3", "0.5", "∞"]
    assert (tau_text("tau12"), tau_text("v0")) == ("τ12", "v0")
    assert (str(At(2.5)), str(At(0.0, "tau2")), str(At(3.0, "tau2"))) == ("2.5", "τ2", "τ2+3")
    assert At(math.inf).is_infinite and not At(1e308).is_infinite


_VALUES = {"ta": 3.0, "tb": 2.5, "tu": 10.0, "te": 22.0}


def _evaluate(text: str) -> float:
    """The value of a linear text over ``_VALUES`` (``−`` is the minus sign the reports use)."""
    return float(eval(text.replace("−", "-"), {}, dict(_VALUES)))  # noqa: S307 - test-only, fixed names


@given(
    st.lists(st.tuples(st.sampled_from(sorted(_VALUES)), st.booleans()), min_size=1, max_size=6),
    st.sampled_from(sorted(_VALUES)),
)
def test_shifted_text_always_evaluates_to_the_offset(steps: list[tuple[str, bool]], first: str) -> None:
    """Whatever sums and differences of named constants are taken, the text means the offset."""
    b = At(_VALUES[first], None, first)
    for name, minus in steps:
        b = b.shifted(_VALUES[name], name, minus=minus)
    assert b.text is not None
    assert _evaluate(b.text) == pytest.approx(b.offset, abs=1e-12)
