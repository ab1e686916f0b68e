"""Formula -> canonical spec text: the inverse of :func:`mitlnav.mitl.parser.parse`.

Responsibility: print a :data:`~mitlnav.mitl.syntax.Formula` in one canonical form, with the fewest
parentheses the grammar's precedence allows (``->`` loosest and right-associative, then ``|``,
``&``, the non-associative ``U``, and the unary ``! F G``). Numbers are printed so that they read
back exactly (``repr``, with ``3.0`` shown as ``3``) and the interval ``[0, inf)`` is left out, as
the parser reads an omitted interval that way. Law: ``parse(to_text(phi)) == phi``, in both
the ASCII and the Unicode spelling.
"""

from __future__ import annotations

import math
from typing import assert_never

from mitlnav.mitl.syntax import (
    UNBOUNDED,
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

__all__ = ["to_text", "interval_text", "number_text"]

# Binding strength, loosest first (the grammar's ladder).
_IMPLIES, _OR, _AND, _UNTIL, _UNARY, _ATOM = range(6)

_ASCII = {"not": "!", "and": " & ", "or": " | ", "implies": " -> ", "F": "F", "G": "G", "true": "true",
          "false": "false", "inf": "inf"}  # fmt: skip
_UNICODE = {"not": "¬", "and": " ∧ ", "or": " ∨ ", "implies": " → ", "F": "◇", "G": "□", "true": "⊤",
            "false": "⊥", "inf": "∞"}  # fmt: skip


def number_text(v: float) -> str:
    """A bound as text that parses back to exactly ``v``.

    >>> number_text(3.0), number_text(0.1), number_text(2.5e-07), number_text(1e300)
    ('3', '0.1', '2.5e-07', '1e+300')
    """
    v = float(v)  # Interval(0, 5) built by hand holds ints
    if v.is_integer() and abs(v) < 1e16:
        return str(int(v))
    return repr(v)


def interval_text(itv: Interval, *, unicode: bool = False) -> str:
    """An interval as ``[lo, hi]`` with its open or closed ends.

    >>> interval_text(Interval(0, 5)), interval_text(Interval(1.5, math.inf, False, False))
    ('[0, 5]', '(1.5, inf)')
    """
    lo = ("[" if itv.lo_closed else "(") + number_text(itv.lo)
    if math.isinf(itv.hi):
        hi = ("∞" if unicode else "inf") + ")"
    else:
        hi = number_text(itv.hi) + ("]" if itv.hi_closed else ")")
    return f"{lo}, {hi}"


def _strength(phi: Formula) -> int:
    match phi:
        case Prop() | Const():
            return _ATOM
        case Not() | Always() | Eventually():
            return _UNARY
        case Until():
            return _UNTIL
        case And():
            return _AND if len(phi.args) >= 2 else _ATOM
        case Or():
            return _OR if len(phi.args) >= 2 else _ATOM
        case Implies():
            return _IMPLIES
    assert_never(phi)


def to_text(phi: Formula, *, unicode: bool = False) -> str:
    """Print ``phi`` canonically with minimal parentheses; ``parse(to_text(phi)) == phi``.

    Parameters
    ----------
    phi : Formula
    unicode : bool
        Use ``¬ ∧ ∨ → ◇ □ ⊤ ⊥ ∞`` instead of ``! & | -> F G true false inf``.

    Examples
    --------
    >>> from mitlnav.mitl.parser import parse
    >>> to_text(parse("G[0,5] !collide"))
    'G[0, 5] !collide'
    >>> to_text(parse("(a & b) & c -> (d -> e) -> f"))
    '(a & b) & c -> (d -> e) -> f'
    >>> to_text(parse("F[0, 10] (A & !B U(2, 3] C)"), unicode=True)
    '◇[0, 10] (A ∧ ¬B U(2, 3] C)'
    >>> to_text(parse("always eventually(1.5, inf) goal or true"))
    'G F(1.5, inf) goal | true'
    """
    sym = _UNICODE if unicode else _ASCII
    return _text(phi, sym, unicode)


def _wrap(phi: Formula, sym: dict[str, str], unicode: bool, parens: bool) -> str:
    text = _text(phi, sym, unicode)
    return f"({text})" if parens else text


def _prefix(op: str, itv: Interval, arg: Formula, sym: dict[str, str], unicode: bool) -> str:
    operand = _wrap(arg, sym, unicode, _strength(arg) < _UNARY)
    if itv != UNBOUNDED:
        return f"{op}{interval_text(itv, unicode=unicode)} {operand}"
    # A word-like operator needs a space before a name; a symbol does not (□p, ¬□p).
    return f"{op} {operand}" if op.isalpha() else f"{op}{operand}"


def _text(phi: Formula, sym: dict[str, str], unicode: bool) -> str:
    match phi:
        case Prop(name):
            return name
        case Const(value):
            return sym["true"] if value else sym["false"]
        case Not(arg):
            return sym["not"] + _wrap(arg, sym, unicode, _strength(arg) < _UNARY)
        case And(args) | Or(args) if len(args) == 1:
            return _text(args[0], sym, unicode)
        case And(()):
            return sym["true"]
        case Or(()):
            return sym["false"]
        case And(args):
            # A nested & (or anything looser) needs parentheses: a & b & c parses as ONE n-ary node.
            return sym["and"].join(_wrap(a, sym, unicode, _strength(a) <= _AND) for a in args)
        case Or(args):
            return sym["or"].join(_wrap(a, sym, unicode, _strength(a) <= _OR) for a in args)
        case Implies(lhs, rhs):  # right-associative
            left = _wrap(lhs, sym, unicode, _strength(lhs) <= _IMPLIES)
            return left + sym["implies"] + _wrap(rhs, sym, unicode, _strength(rhs) < _IMPLIES)
        case Until(lhs, itv, rhs):  # non-associative: an Until operand is always parenthesized
            left = _wrap(lhs, sym, unicode, _strength(lhs) <= _UNTIL)
            right = _wrap(rhs, sym, unicode, _strength(rhs) <= _UNTIL)
            bound = "" if itv == UNBOUNDED else interval_text(itv, unicode=unicode)
            return f"{left} U{bound} {right}"
        case Always(itv, arg):
            return _prefix(sym["G"], itv, arg, sym, unicode)
        case Eventually(itv, arg):
            return _prefix(sym["F"], itv, arg, sym, unicode)
    assert_never(phi)
