"""Hypothesis strategies for MITL formulas and intervals, shared by the test modules.

Every value drawn respects the AST invariants of :mod:`mitlnav.mitl.syntax`: intervals are
``hi = lo + k`` with ``k >= min_width`` (never punctual), ``hi`` may be ``inf`` (then its end is
open), both ends may be open or closed; ``And``/``Or`` have at least two operands; names are valid
identifiers and never keywords. Spans are left at ``NO_SPAN`` (they take no part in equality).

Used by the parser/printer/passes tests and meant for the monitor team too::

    from strategies import formulas, intervals

    @given(formulas(names=("p", "q"), max_depth=3))
    def test_something(phi): ...
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from hypothesis import strategies as st

from mitlnav.mitl.syntax import (
    Always,
    And,
    Const,
    Eventually,
    Formula,
    Implies,
    Interval,
    Not,
    Or,
    Prop,
    Until,
)

__all__ = ["bounds", "intervals", "formulas", "names", "OPERATORS"]

OPERATORS = ("not", "and", "or", "implies", "F", "G", "U", "const")
"""Every operator :func:`formulas` can draw; pass a subset as ``ops=`` to restrict it."""

_KEYWORDS = frozenset("true false not and or implies F eventually G always U until let inf".split())


def names() -> st.SearchStrategy[str]:
    """Identifiers that are not keywords, including look-alikes such as ``Goal``, ``Fast``, ``U2``."""
    ident = st.from_regex(r"\A[A-Za-z_][A-Za-z0-9_]{0,6}\Z")
    tricky = st.sampled_from(["Goal", "Fast", "U2", "GF", "FG", "Until", "notp", "G_", "inf2", "F1"])
    return st.one_of(tricky, ident).filter(lambda s: s not in _KEYWORDS)


def bounds(max_bound: float = 100.0) -> st.SearchStrategy[float]:
    """Finite, non-negative bounds: small integers, quarter steps, and arbitrary floats."""
    return st.one_of(
        st.integers(0, int(max_bound)).map(float),
        st.integers(0, int(4 * max_bound)).map(lambda k: k / 4),
        st.floats(0.0, max_bound, allow_nan=False, allow_infinity=False),
    )


@st.composite
def intervals(
    draw: st.DrawFn,
    max_bound: float = 100.0,
    *,
    min_width: float = 0.25,
    unbounded: bool = True,
    open_ends: bool = True,
) -> Interval:
    """Valid intervals ``<lo, lo + k>`` with ``k >= min_width``, or ``<lo, inf)`` when ``unbounded``.

    ``open_ends=False`` gives closed intervals only (``[lo, inf)`` stays open at infinity).
    """
    lo = draw(bounds(max_bound))
    if unbounded and draw(st.integers(0, 4)) == 0:
        hi = math.inf
    else:
        hi = lo + draw(st.floats(min_width, max_bound, allow_nan=False, allow_infinity=False))
    lo_closed = draw(st.booleans()) if open_ends else True
    hi_closed = draw(st.booleans()) if open_ends and math.isfinite(hi) else math.isfinite(hi)
    return Interval(lo, hi, lo_closed, hi_closed)


@st.composite
def _formula(
    draw: st.DrawFn,
    depth: int,
    leaves: int,
    names: st.SearchStrategy[str],
    itvs: st.SearchStrategy[Interval],
    ops: tuple[str, ...],
) -> Formula:
    leaf_only = depth <= 0 or leaves <= 1
    unary = [o for o in ("not", "F", "G") if o in ops]
    binary = [o for o in ("and", "or", "implies", "U") if o in ops]
    choices = ["leaf"] + ([] if depth <= 0 else unary) + ([] if leaf_only else binary)
    kind = draw(st.sampled_from(choices))
    if kind == "leaf":
        if "const" in ops and draw(st.integers(0, 5)) == 0:
            return Const(draw(st.booleans()))
        return Prop(draw(names))

    def sub(budget: int) -> Formula:
        return draw(_formula(depth - 1, budget, names, itvs, ops))

    if kind == "not":
        return Not(sub(leaves))
    if kind in ("F", "G"):
        itv = draw(itvs)
        return Eventually(itv, sub(leaves)) if kind == "F" else Always(itv, sub(leaves))
    if kind in ("and", "or"):
        n = draw(st.integers(2, min(4, leaves)))
        share = leaves // n
        args = tuple(sub(share) for _ in range(n))
        return And(args) if kind == "and" else Or(args)
    left = draw(st.integers(1, leaves - 1))
    lhs, rhs = sub(left), sub(leaves - left)
    if kind == "implies":
        return Implies(lhs, rhs)
    return Until(lhs, draw(itvs), rhs)


def formulas(
    names: Sequence[str] | st.SearchStrategy[str] = ("p", "q", "r"),
    max_depth: int = 4,
    *,
    max_leaves: int = 12,
    ops: Sequence[str] = OPERATORS,
    interval_strategy: st.SearchStrategy[Interval] | None = None,
) -> st.SearchStrategy[Formula]:
    """Random well-formed formulas.

    Parameters
    ----------
    names : sequence of str, or a strategy of str
        Proposition names to draw from (keywords are not allowed).
    max_depth : int
        Maximum nesting of operators (0 gives a proposition or a constant).
    max_leaves : int
        Maximum number of propositions and constants in one formula.
    ops : sequence of str
        Operators allowed, a subset of :data:`OPERATORS` (``"const"`` allows ``true``/``false``).
    interval_strategy : strategy, optional
        Where temporal intervals come from; default ``intervals()``.
    """
    unknown = set(ops) - set(OPERATORS)
    if unknown:
        raise ValueError(f"unknown operators {sorted(unknown)}; choose from {OPERATORS}")
    if isinstance(names, st.SearchStrategy):
        name_st = names
    else:
        bad = [n for n in names if n in _KEYWORDS or not n.isidentifier()]
        if bad or not names:
            raise ValueError(f"names must be non-keyword identifiers, got {list(names)!r}")
        name_st = st.sampled_from(tuple(names))
    itv_st = interval_strategy if interval_strategy is not None else intervals()
    return _formula(max_depth, max(1, max_leaves), name_st, itv_st, tuple(ops))
