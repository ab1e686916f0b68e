"""Dense-time semantics of MITL formulas: Boolean satisfaction sets and robustness signals.

Responsibility: map a :class:`~mitlnav.mitl.syntax.Formula` (the whole grammar, any nesting, every interval
form) onto the exact operations of :mod:`mitlnav.check.signals`, given one robustness :class:`Signal` per atom
name. Input: formula, atom signals, the domain; output: an :class:`IntervalSet` (Maler–Nickovic 2004)
and a robustness :class:`Signal` (Donzé–Ferrère–Maler 2013), or the three-valued :class:`Evaluation`
at the start of the trace.

Semantics (docs/semantics.md §1–§4; paper Def. 3): an atom holds where its robustness is ``>= 0`` (closed
balls); ``φ U_I ψ`` holds at t iff some ``t' ∈ t + I`` has ψ and φ holds on all of ``[t, t']``
(non-strict, closed); ``◇_I φ = ⊤ U_I φ``, ``□_I φ = ¬◇_I ¬φ``; general negation. Robustness:
``-ρ`` for ¬, min/max for ∧/∨, sup/inf over the window for ◇/□,
``sup_{t'∈t+I} min(ρψ(t'), inf_{[t,t']} ρφ)`` for U.

The end of the trace is never padded by holding the last value (docs/semantics.md §7). Three completions
of the unknown future ``(T, ∞)`` are computed: ``"finite"`` (windows truncated to ``[t0, T]``, the
finite-trace semantics), ``"low"`` (every atom false / ``-inf`` after T in positive position, so the
formula gets its least possible value) and ``"high"`` (the opposite). Negation swaps low and high.
``"given"`` uses each atom signal's own ``tail`` (a known continuation, e.g. a robot at rest).
A verdict is definite when low and high agree.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Literal, assert_never

from mitlnav.check import signals as sg
from mitlnav.check.signals import IntervalSet, Signal
from mitlnav.errors import SpecError
from mitlnav.mitl.passes import horizon
from mitlnav.mitl.syntax import Always, And, Const, Eventually, Formula, Implies, Not, Or, Prop, Until

__all__ = [
    "Completion",
    "robustness",
    "satisfaction",
    "robustness_at",
    "satisfied_at",
    "Evaluation",
    "evaluate",
]

Completion = Literal["finite", "low", "high", "given"]

_FLIP: dict[Completion, Completion] = {"finite": "finite", "low": "high", "high": "low", "given": "given"}


def _atom(phi: Prop, atoms: Mapping[str, Signal], mode: Completion) -> Signal:
    try:
        s = atoms[phi.name]
    except KeyError:
        raise SpecError(
            f"unknown atom {phi.name!r}: no region or obstacle of that name", span=phi.span
        ) from None
    if mode == "given":
        if s.tail is None:
            raise ValueError(f"mode 'given' needs a tail on atom {phi.name!r}")
        return s
    tail = None if mode == "finite" else (-math.inf if mode == "low" else math.inf)
    return s if s.tail == tail else replace(s, tail=tail)


def _domain(atoms: Mapping[str, Signal], domain: tuple[float, float] | None) -> tuple[float, float]:
    if domain is not None:
        return domain
    for s in atoms.values():
        return s.start, s.end
    raise ValueError("need a domain when there are no atom signals")


def robustness(
    phi: Formula,
    atoms: Mapping[str, Signal],
    mode: Completion = "finite",
    domain: tuple[float, float] | None = None,
) -> Signal:
    """The robustness signal of ``phi`` on ``[t0, T]`` (exact for piecewise-linear atom signals).

    Parameters
    ----------
    phi : Formula
        Any formula; every :class:`Prop` name must be a key of ``atoms``.
    atoms : mapping str -> Signal
        Atom robustness signals, all on the same domain (their ``tail`` is used only in mode ``"given"``).
    mode : {"finite", "low", "high", "given"}
        How the unknown future after T is completed (module docstring).
    domain : (t0, T), optional
        Needed only when ``atoms`` is empty.

    Raises
    ------
    SpecError
        An atom name that is not in ``atoms`` (with the atom's span).
    """
    t0, end = _domain(atoms, domain)

    def rec(f: Formula, m: Completion) -> Signal:
        match f:
            case Prop():
                return _atom(f, atoms, m)
            case Const(value):
                v = math.inf if value else -math.inf
                return sg.constant(t0, end, v, None if m == "finite" else v)
            case Not(arg):
                return sg.negate(rec(arg, _FLIP[m]))
            case And(args):
                out = rec(args[0], m)
                for a in args[1:]:
                    out = sg.minimum(out, rec(a, m))
                return out
            case Or(args):
                out = rec(args[0], m)
                for a in args[1:]:
                    out = sg.maximum(out, rec(a, m))
                return out
            case Implies(lhs, rhs):
                return sg.maximum(sg.negate(rec(lhs, _FLIP[m])), rec(rhs, m))
            case Eventually(itv, arg):
                return sg.eventually(rec(arg, m), itv.lo, itv.hi, itv.lo_closed, itv.hi_closed)
            case Always(itv, arg):
                return sg.always(rec(arg, m), itv.lo, itv.hi, itv.lo_closed, itv.hi_closed)
            case Until(lhs, itv, rhs):
                return sg.until(rec(lhs, m), rec(rhs, m), itv.lo, itv.hi, itv.lo_closed, itv.hi_closed)
        assert_never(f)

    return rec(phi, mode)


def satisfaction(
    phi: Formula,
    atoms: Mapping[str, Signal],
    mode: Completion = "finite",
    domain: tuple[float, float] | None = None,
    memo: dict[tuple[str, Completion], IntervalSet] | None = None,
) -> IntervalSet:
    """The exact set of times at which ``phi`` holds (Maler–Nickovic interval sets).

    Atoms hold where their robustness is ``>= 0``; crossing times are the roots of the linear pieces.
    With ``mode`` ``"low"``/``"high"`` the set lives on ``[t0, ∞)`` (the completed trace); with
    ``"finite"`` on ``[t0, T]``. ``memo`` caches the atoms' sets across calls on the same atoms.
    Raises :class:`SpecError` for an unknown atom.
    """
    t0, end = _domain(atoms, domain)
    top = end if mode == "finite" else math.inf
    cache: dict[tuple[str, Completion], IntervalSet] = {} if memo is None else memo

    def _atom_set(f: Prop, m: Completion) -> IntervalSet:
        if m in ("finite", "given"):
            return sg.positive_set(_atom(f, atoms, m))
        # the completions only add the constant future (T, ∞): false (low) or true (high)
        key: tuple[str, Completion] = (f.name, "finite")
        if key not in cache:
            cache[key] = sg.positive_set(_atom(f, atoms, "finite"))
        base = cache[key]
        extra = [(end, False, math.inf, False)] if m == "high" else []
        return IntervalSet.of(list(base.pieces) + extra, t0, math.inf)

    def rec(f: Formula, m: Completion) -> IntervalSet:
        match f:
            case Prop(name):
                key = (name, m)
                if key not in cache:
                    cache[key] = _atom_set(f, m)
                return cache[key]
            case Const(value):
                return IntervalSet.full(t0, top) if value else IntervalSet.empty(t0, top)
            case Not(arg):
                return rec(arg, _FLIP[m]).complement()
            case And(args):
                out = rec(args[0], m)
                for a in args[1:]:
                    out = out.intersect(rec(a, m))
                return out
            case Or(args):
                out = rec(args[0], m)
                for a in args[1:]:
                    out = out.union(rec(a, m))
                return out
            case Implies(lhs, rhs):
                return rec(lhs, _FLIP[m]).complement().union(rec(rhs, m))
            case Eventually(itv, arg):
                return rec(arg, m).back_shift(itv.lo, itv.hi, itv.lo_closed, itv.hi_closed)
            case Always(itv, arg):
                inner = rec(arg, m).complement()
                return inner.back_shift(itv.lo, itv.hi, itv.lo_closed, itv.hi_closed).complement()
            case Until(lhs, itv, rhs):
                return rec(lhs, m).until(rec(rhs, m), itv.lo, itv.hi, itv.lo_closed, itv.hi_closed)
        assert_never(f)

    return rec(phi, mode)


def robustness_at(
    phi: Formula,
    atoms: Mapping[str, Signal],
    t: float,
    mode: Completion = "finite",
    domain: tuple[float, float] | None = None,
) -> float:
    """``robustness(phi, ...).at(t)``, computed without building the root's signal.

    ∧, ∨, ¬, → at the root combine the operands' values at ``t``; a ``◇``/``□`` at the root needs its
    operand's signal but only one window (:func:`mitlnav.check.signals.window_value`); a ``U_<0,b>`` at ``t0`` only
    the first value of its backward scan (:func:`mitlnav.check.signals.until_start_value`). Same value, less work:
    the verdict only ever needs the value at t0.
    """
    dom = _domain(atoms, domain)
    match phi:
        case Not(arg):
            return -robustness_at(arg, atoms, t, _FLIP[mode], dom)
        case And(args):
            return min(robustness_at(a, atoms, t, mode, dom) for a in args)
        case Or(args):
            return max(robustness_at(a, atoms, t, mode, dom) for a in args)
        case Implies(lhs, rhs):
            return max(
                -robustness_at(lhs, atoms, t, _FLIP[mode], dom), robustness_at(rhs, atoms, t, mode, dom)
            )
        case Eventually(itv, arg):
            s = robustness(arg, atoms, mode, dom)
            return sg.window_value(s, t, itv.lo, itv.hi, itv.lo_closed, itv.hi_closed)
        case Always(itv, Not(arg)):
            # inf of -ρ is -sup of ρ: no negated copies of the signal
            s = robustness(arg, atoms, _FLIP[mode], dom)
            return -sg.window_value(s, t, itv.lo, itv.hi, itv.lo_closed, itv.hi_closed)
        case Always(itv, arg):
            s = sg.negate(robustness(arg, atoms, mode, dom))
            return -sg.window_value(s, t, itv.lo, itv.hi, itv.lo_closed, itv.hi_closed)
        case Until(lhs, itv, rhs) if itv.lo == 0:
            f, g = robustness(lhs, atoms, mode, dom), robustness(rhs, atoms, mode, dom)
            if t == f.start:  # at t0 with a zero lower bound: the clamp scan's first value
                return sg.until_start_value(f, g, itv.hi, itv.lo_closed, itv.hi_closed)
            return sg.until(f, g, itv.lo, itv.hi, itv.lo_closed, itv.hi_closed).at(t)
        case _:
            return robustness(phi, atoms, mode, dom).at(t)


def satisfied_at(
    phi: Formula,
    atoms: Mapping[str, Signal],
    t: float,
    mode: Completion = "finite",
    domain: tuple[float, float] | None = None,
    memo: dict[tuple[str, Completion], IntervalSet] | None = None,
) -> bool:
    """``satisfaction(phi, ...).contains(t)``, without building the root's set (as :func:`robustness_at`).

    ``◇_I φ`` holds at t iff ``sat(φ) ∩ (t + I) ≠ ∅``; ``□_I φ`` iff ``(t + I) ∖ sat(φ) = ∅``.
    """
    dom = _domain(atoms, domain)
    match phi:
        case Not(arg):
            return not satisfied_at(arg, atoms, t, _FLIP[mode], dom, memo)
        case And(args):
            return all(satisfied_at(a, atoms, t, mode, dom, memo) for a in args)
        case Or(args):
            return any(satisfied_at(a, atoms, t, mode, dom, memo) for a in args)
        case Implies(lhs, rhs):
            lhs_holds = satisfied_at(lhs, atoms, t, _FLIP[mode], dom, memo)
            return (not lhs_holds) or satisfied_at(rhs, atoms, t, mode, dom, memo)
        case Eventually(itv, arg) | Always(itv, arg):
            body = satisfaction(arg, atoms, mode, dom, memo)
            window = IntervalSet.of(
                [(t + itv.lo, itv.lo_closed, t + itv.hi, itv.hi_closed)], body.t0, body.end
            )
            if isinstance(phi, Eventually):
                return bool(window.intersect(body).pieces)
            return not window.intersect(body.complement()).pieces
        case _:
            return satisfaction(phi, atoms, mode, dom, memo).contains(t)


@dataclass(frozen=True, slots=True)
class Evaluation:
    """The three-valued verdict of a formula at the start ``t0`` of a trace ``[t0, T]``.

    ``finite`` / ``robustness`` use the finite-trace semantics (windows truncated to the trace);
    ``pessimistic`` / ``optimistic`` (and ``low`` / ``high`` robustness) complete the unknown future
    after T in the worst / best way (docs/semantics.md §7; Deshmukh et al. RV 2015).
    ``decided`` is true when both completions agree; then every one of them equals ``finite``.
    """

    finite: bool
    pessimistic: bool
    optimistic: bool
    robustness: float
    low: float
    high: float
    horizon: float

    @property
    def decided(self) -> bool:
        return self.pessimistic == self.optimistic

    @property
    def satisfied(self) -> bool | None:
        """True / False when decided, else None."""
        return self.pessimistic if self.decided else None


def evaluate(
    phi: Formula,
    atoms: Mapping[str, Signal],
    domain: tuple[float, float] | None = None,
    memo: dict[tuple[str, Completion], IntervalSet] | None = None,
) -> Evaluation:
    """Evaluate ``phi`` at ``t0`` with the finite, pessimistic and optimistic completions.

    When the trace covers the horizon (``T - t0 >= hrz(φ)``, docs/semantics.md §5) the value at ``t0`` does
    not depend on the future, and one evaluation serves all three. ``memo``: see :func:`satisfaction`.
    """
    memo = {} if memo is None else memo
    t0, end = _domain(atoms, domain)
    dom = (t0, end)
    hrz = horizon(phi)
    r0 = robustness_at(phi, atoms, t0, "finite", dom)
    sat = satisfied_at(phi, atoms, t0, "finite", dom, memo)
    if hrz <= end - t0:
        return Evaluation(sat, sat, sat, r0, r0, r0, hrz)
    lo = robustness_at(phi, atoms, t0, "low", dom)
    hi = robustness_at(phi, atoms, t0, "high", dom)
    pess = satisfied_at(phi, atoms, t0, "low", dom, memo)
    opt = satisfied_at(phi, atoms, t0, "high", dom, memo)
    return Evaluation(sat, pess, opt, r0, lo, hi, hrz)
