"""The MITL abstract syntax tree: frozen, slotted dataclasses with source spans.

Responsibility: the *shape* of a formula (paper Definition 2, extended with the derived
operators of docs/design.md §3) and the invariants of its intervals (Remark 3). No behaviour beyond
those invariants lives here: parsing is in :mod:`mitlnav.mitl.parser`, printing in
:mod:`mitlnav.mitl.printer`, rewrites in :mod:`mitlnav.mitl.passes`, meaning in :mod:`mitlnav.check.monitor`.

Spans are kept out of equality and hashing, so two parses of the same formula with different
spacing compare equal and ``parse(to_text(phi)) == phi`` is a usable law.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mitlnav.source import NO_SPAN, Span

__all__ = [
    "Span",
    "NO_SPAN",
    "Interval",
    "UNBOUNDED",
    "Prop",
    "Const",
    "Not",
    "And",
    "Or",
    "Implies",
    "Always",
    "Eventually",
    "Until",
    "Formula",
    "KEYWORDS",
]


@dataclass(frozen=True, slots=True)
class Interval:
    """A non-singular time interval ``<lo, hi>`` with open or closed ends (paper Remark 3).

    ``hi`` may be ``math.inf``; then the upper end is open. ``lo_text``/``hi_text`` keep the
    bound as the user wrote it (e.g. ``"te + tb"``) for reports; they take no part in equality.
    """

    lo: float
    hi: float
    lo_closed: bool = True
    hi_closed: bool = True
    lo_text: str | None = field(default=None, compare=False, repr=False)
    hi_text: str | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lo) and self.lo >= 0):
            raise ValueError(f"interval lower bound {self.lo!r} must be a finite number >= 0")
        if math.isnan(self.hi):
            raise ValueError("interval upper bound is not a number")
        if self.hi == self.lo:
            raise ValueError(f"punctual interval [{_num(self.lo)}, {_num(self.hi)}] is not MITL (Remark 3)")
        if self.hi < self.lo:
            raise ValueError(f"interval [{_num(self.lo)}, {_num(self.hi)}] is reversed: lower bound > upper")
        if math.isinf(self.hi) and self.hi_closed:
            object.__setattr__(self, "hi_closed", False)

    @property
    def bounded(self) -> bool:
        """True when ``hi`` is finite."""
        return math.isfinite(self.hi)

    @property
    def length(self) -> float:
        """The duration ``|I| = hi - lo`` (``inf`` when unbounded)."""
        return self.hi - self.lo

    def contains(self, s: float) -> bool:
        """Whether ``s`` lies in the interval, respecting open and closed ends."""
        above = s >= self.lo if self.lo_closed else s > self.lo
        below = s <= self.hi if self.hi_closed else s < self.hi
        return above and below


UNBOUNDED = Interval(0.0, math.inf, True, False)


def _num(v: float) -> str:
    return "inf" if math.isinf(v) else (str(int(v)) if float(v).is_integer() else repr(float(v)))


def _span_field() -> Span:
    return field(default=NO_SPAN, kw_only=True, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Prop:
    """An atomic proposition: a region (P or Q, Defs. 5–6) or an obstacle, bound by name in the world."""

    name: str
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Const:
    """The Boolean constants ⊤ and ⊥."""

    value: bool
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Not:
    """Negation ``¬φ`` (general negation, docs/semantics.md §3)."""

    arg: Formula
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class And:
    """n-ary conjunction ``φ1 ∧ … ∧ φk`` (k >= 2)."""

    args: tuple[Formula, ...]
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Or:
    """n-ary disjunction ``φ1 ∨ … ∨ φk`` (k >= 2)."""

    args: tuple[Formula, ...]
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Implies:
    """Implication ``φ → ψ`` (right-associative in the surface syntax)."""

    lhs: Formula
    rhs: Formula
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Always:
    """``□_I φ ≡ ¬◇_I ¬φ`` (Section II-B)."""

    interval: Interval
    arg: Formula
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Eventually:
    """``◇_I φ ≡ ⊤ U_I φ`` (Section II-B)."""

    interval: Interval
    arg: Formula
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Until:
    """``φ U_I ψ``, the paper's non-strict closed Until (Definition 3)."""

    lhs: Formula
    interval: Interval
    rhs: Formula
    span: Span = _span_field()


Formula = Prop | Const | Not | And | Or | Implies | Always | Eventually | Until


KEYWORDS: frozenset[str] = frozenset(
    "true false not and or implies F eventually G always U until let inf".split()
)
"""Words that are operators or keywords of the spec language, hence never names of regions or obstacles."""
