"""Disjunctions: a bounded disjunctive normal form over the plannable fragment.

Responsibility: ``Formula → branches``, each a conjunction the decomposition can plan, whose
disjunction implies the formula (so a run that satisfies any branch satisfies the formula; the
verdict is still computed on the formula itself). The rewrites:

* ``φ ∧ (ψ₁ ∨ ψ₂)`` → ``(φ ∧ ψ₁) ∨ (φ ∧ ψ₂)`` (distribution, an equivalence);
* ``◇_I (ψ₁ ∨ ψ₂)`` → ``◇_I ψ₁ ∨ ◇_I ψ₂`` and ``φ U_I (ψ₁ ∨ ψ₂)`` → ``(φ U_I ψ₁) ∨ (φ U_I ψ₂)``
  (equivalences of the semantics);
* ``□_I (ψ₁ ∨ ψ₂)`` → ``□_I ψ₁ ∨ □_I ψ₂`` (sufficient, not equivalent), only where every ψ is an
  atom or a negated atom: a disjunction under G with a temporal side is a reactive pattern (or
  worse) and is left for the decomposition to refuse by name.

Past :data:`MAX_BRANCHES` branches the expansion stops with a clear error. Each plannable branch
is scheduled; :func:`estimated_cost` ranks them (the least travel time along the visiting order).
"""

from __future__ import annotations

import itertools
from dataclasses import replace

from mitlnav.errors import UnsupportedFormula
from mitlnav.mitl.syntax import Always, And, Eventually, Formula, Not, Or, Prop, Until
from mitlnav.plan.schedule import Schedule
from mitlnav.plan.travel import leg
from mitlnav.world.model import World

__all__ = ["MAX_BRANCHES", "branches", "estimated_cost"]

MAX_BRANCHES = 32


def _cap(n: int, phi: Formula) -> None:
    if n > MAX_BRANCHES:
        raise UnsupportedFormula(
            f"the disjunctive normal form of this formula has more than {MAX_BRANCHES} branches "
            f"(at least {n}): too many alternatives to schedule one by one",
            span=phi.span,
            hint="factor the alternatives, or plan fewer of them at once",
        )


def _literal(phi: Formula) -> bool:
    return isinstance(phi, Prop) or (isinstance(phi, Not) and isinstance(phi.arg, Prop))


def branches(phi: Formula) -> tuple[Formula, ...]:
    """The branches of ``phi``'s bounded DNF (one branch, ``phi`` itself, when it has no ∨ to expand).

    ``phi`` is a normalised formula (negations on atoms, no implications).

    Raises
    ------
    UnsupportedFormula
        Past :data:`MAX_BRANCHES` branches.

    Examples
    --------
    >>> from mitlnav.mitl.parser import parse
    >>> from mitlnav.mitl.printer import to_text
    >>> [to_text(b) for b in branches(parse("F[0, 10] (A | B) & G !C"))]
    ['F[0, 10] A & G !C', 'F[0, 10] B & G !C']
    """
    match phi:
        case Or(args):
            out: list[Formula] = []
            for a in args:
                out.extend(branches(a))
                _cap(len(out), phi)
            return tuple(out)
        case And(args):
            parts = [branches(a) for a in args]
            n = 1
            for p in parts:
                n *= len(p)
                _cap(n, phi)
            if n == 1:
                return (phi,)
            return tuple(replace(phi, args=_flat(combo)) for combo in itertools.product(*parts))
        case Eventually(_, arg):
            return tuple(phi if b is arg else replace(phi, arg=b) for b in branches(arg))
        case Until(_, _, rhs):
            return tuple(phi if b is rhs else replace(phi, rhs=b) for b in branches(rhs))
        case Always(_, Or(args)) if all(_literal(a) for a in args):
            return tuple(replace(phi, arg=a) for a in args)
        case _:
            return (phi,)


def _flat(parts: tuple[Formula, ...]) -> tuple[Formula, ...]:
    out: list[Formula] = []
    for p in parts:
        out.extend(p.args if isinstance(p, And) else (p,))
    return tuple(out)


def estimated_cost(s: Schedule, world: World | None) -> float:
    """The least travel time (s) along a schedule's visiting order from the start (travel-time bounds
    of :mod:`mitlnav.plan.travel`); without a world, the number of visits."""
    if world is None:
        return float(len(s.visits))
    total, here = 0.0, "start"
    for v in s.visits:
        if v.region != here:
            total += leg(world, here, v.region).time
        here = v.region
    return total
