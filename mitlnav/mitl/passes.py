"""Pure rewrites and queries over :data:`~mitlnav.mitl.syntax.Formula`.

Responsibility: the named passes between parsing and decomposition (docs/design.md §1,
``normalize``) and the small queries later stages need (``conjuncts``, ``horizon``, ``atoms``,
``subformulas``). Every function takes a formula and returns a new value; nothing is mutated.
Rewrites rebuild a node with its own span, and a synthesized node takes the span of the node it
replaces: later errors still point at the spec. :func:`normalize` fuses the three passes into one walk.

All walks use an explicit stack instead of Python recursion, so a formula nested thousands of
levels deep (say a conjunction built two operands at a time) is no problem.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Iterator
from typing import TypeVar, assert_never

from mitlnav.mitl.syntax import Always, And, Const, Eventually, Formula, Implies, Not, Or, Prop, Span, Until

__all__ = [
    "desugar",
    "push_negations",
    "flatten",
    "normalize",
    "PIPELINE",
    "conjuncts",
    "horizon",
    "atoms",
    "subformulas",
    "children",
]

C = TypeVar("C")
R = TypeVar("R")
# One step of a walk: a node's children (each with the context to visit it in) and how to build the
# node's result from the children's results.
_Step = tuple[tuple[tuple[Formula, C], ...], Callable[[tuple[R, ...]], R]]


def _walk(root: Formula, ctx: C, step: Callable[[Formula, C], _Step[C, R]]) -> R:
    """Post-order evaluation with an explicit stack: ``step`` says what to visit and how to combine."""
    kids, build = step(root, ctx)
    if not kids:
        return build(())
    stack: list[tuple[tuple[tuple[Formula, C], ...], Callable[[tuple[R, ...]], R], list[R]]] = [
        (kids, build, [])
    ]
    while True:
        kids, build, done = stack[-1]
        i = len(done)
        if i < len(kids):
            child, child_ctx = kids[i]
            child_kids, child_build = step(child, child_ctx)
            if child_kids:
                stack.append((child_kids, child_build, []))
            else:  # a leaf: no frame of its own
                done.append(child_build(()))
            continue
        result = build(tuple(done))
        stack.pop()
        if not stack:
            return result
        stack[-1][2].append(result)


def children(phi: Formula) -> tuple[Formula, ...]:
    """The direct subformulas of ``phi``, left to right.

    >>> from mitlnav.mitl.parser import parse
    >>> [type(c).__name__ for c in children(parse("a U[0, 1] !b"))]
    ['Prop', 'Not']
    """
    match phi:
        case Prop() | Const():
            return ()
        case Not(arg) | Always(_, arg) | Eventually(_, arg):
            return (arg,)
        case And(args) | Or(args):
            return args
        case Implies(lhs, rhs) | Until(lhs, _, rhs):
            return (lhs, rhs)
    assert_never(phi)


def _rebuilt(phi: Formula, kids: tuple[Formula, ...]) -> Formula:
    """``phi`` with its children replaced by ``kids`` (span kept); ``phi`` itself when nothing changed."""
    old = children(phi)
    if len(kids) == len(old) and all(map(operator.is_, kids, old)):
        return phi
    match phi:
        case Prop() | Const():
            return phi
        case Not():
            return Not(kids[0], span=phi.span)
        case Always(itv):
            return Always(itv, kids[0], span=phi.span)
        case Eventually(itv):
            return Eventually(itv, kids[0], span=phi.span)
        case And() | Or():
            return type(phi)(kids, span=phi.span)
        case Implies():
            return Implies(kids[0], kids[1], span=phi.span)
        case Until(_, itv):
            return Until(kids[0], itv, kids[1], span=phi.span)
    assert_never(phi)


def _bottom_up(phi: Formula, rule: Callable[[Formula], Formula]) -> Formula:
    """Rebuild ``phi`` from the leaves up, applying ``rule`` to every rebuilt node."""

    def step(node: Formula, _: None) -> _Step[None, Formula]:
        return tuple((c, None) for c in children(node)), lambda kids: rule(_rebuilt(node, kids))

    return _walk(phi, None, step)


# ------------------------------------------------------------------------------------------ passes


def _desugar_node(phi: Formula) -> Formula:
    if isinstance(phi, Implies):
        return Or((Not(phi.lhs, span=phi.lhs.span), phi.rhs), span=phi.span)
    return phi


def desugar(phi: Formula) -> Formula:
    """Remove ``->``: ``a -> b == !a | b``; nothing else changes (the result has no Implies).

    >>> from mitlnav.mitl.parser import parse
    >>> from mitlnav.mitl.printer import to_text
    >>> to_text(desugar(parse("a -> b -> c")))
    '!a | (!b | c)'
    """
    return _bottom_up(phi, _desugar_node)


def _nnf_step(phi: Formula, neg: Span | None) -> _Step[Span | None, Formula]:
    """One NNF step: ``neg`` is None in positive position, else the span of the ``!`` being pushed."""

    def keep(kids: tuple[Formula, ...]) -> Formula:
        return _rebuilt(phi, kids)

    def negated(kids: tuple[Formula, ...]) -> Formula:
        return Not(_rebuilt(phi, kids), span=neg or phi.span)

    match phi:
        case Not(arg):
            # !!a == a: the inner formula is visited with the polarity flipped once more.
            return ((arg, None if neg is not None else phi.span),), lambda kids: kids[0]
        case Prop():
            return (), (lambda _: phi) if neg is None else negated
        case Const(value):
            return (), lambda _: phi if neg is None else Const(not value, span=neg)
        case And(args) | Or(args) if neg is not None:
            # De Morgan: !(a & b) == !a | !b and !(a | b) == !a & !b.
            dual: type[And] | type[Or] = Or if isinstance(phi, And) else And
            return tuple((a, a.span) for a in args), lambda kids: dual(kids, span=neg)
        case And(args) | Or(args):
            return tuple((a, None) for a in args), keep
        case Implies(lhs, rhs) if neg is not None:
            # !(a -> b) == a & !b
            return ((lhs, None), (rhs, rhs.span)), lambda kids: And(kids, span=neg)
        case Implies(lhs, rhs):
            return ((lhs, None), (rhs, None)), keep
        case Always(itv, arg) if neg is not None:
            # !G_I a == F_I !a
            return ((arg, arg.span),), lambda kids: Eventually(itv, kids[0], span=neg)
        case Eventually(itv, arg) if neg is not None:
            # !F_I a == G_I !a
            return ((arg, arg.span),), lambda kids: Always(itv, kids[0], span=neg)
        case Always(_, arg) | Eventually(_, arg):
            return ((arg, None),), keep
        case Until(lhs, _, rhs):
            # The fragment has no dual of U (no release), so a negated Until stays Not(Until(...)).
            return ((lhs, None), (rhs, None)), keep if neg is None else negated
    assert_never(phi)


def push_negations(phi: Formula) -> Formula:
    """Negation normal form where a dual exists; the meaning is unchanged.

    ``!(a & b) == !a | !b``, ``!(a | b) == !a & !b``, ``!!a == a``, ``!(a -> b) == a & !b``,
    ``!F_I a == G_I !a``, ``!G_I a == F_I !a``, ``!true == false``. Afterwards ``!`` stands only
    on propositions and on Until (``!(a U_I b)`` has no dual in the fragment).

    >>> from mitlnav.mitl.parser import parse
    >>> from mitlnav.mitl.printer import to_text
    >>> to_text(push_negations(parse("!(F[0, 5] a & !G b | !(c U d))")))
    '(G[0, 5] !a | G b) & c U d'
    """
    return _walk(phi, None, _nnf_step)


def _flatten_node(phi: Formula) -> Formula:
    if isinstance(phi, And | Or):
        op = type(phi)
        if any(isinstance(a, op) for a in phi.args):  # children are already flat: one level to splice
            args = tuple(b for a in phi.args for b in (a.args if isinstance(a, op) else (a,)))
            phi = op(args, span=phi.span)
        if len(phi.args) == 1:
            return phi.args[0]
        if not phi.args:  # the empty conjunction is true, the empty disjunction false
            return Const(isinstance(phi, And), span=phi.span)
    return phi


def flatten(phi: Formula) -> Formula:
    """Splice nested ``&`` into one n-ary ``&`` (and ``|`` likewise); a one-operand ``&``/``|`` is its operand.

    Afterwards no And has an And operand and no Or an Or operand.

    >>> from mitlnav.mitl.syntax import Prop
    >>> from mitlnav.mitl.printer import to_text
    >>> a, b, c = Prop("a"), Prop("b"), Prop("c")
    >>> to_text(flatten(And((And((a, b)), Or((c,))))))
    'a & b & c'
    """
    return _bottom_up(phi, _flatten_node)


PIPELINE: tuple[Callable[[Formula], Formula], ...] = (desugar, push_negations, flatten)


def _normal_step(phi: Formula, neg: Span | None) -> _Step[Span | None, Formula]:
    """One step of :func:`normalize`: :func:`_nnf_step` with ``->`` desugared and ``&``/``|`` flattened on the way.

    Every node is built exactly as the three passes of :data:`PIPELINE` would build it, spans included.
    """

    def flat(op: type[And] | type[Or], span: Span) -> Callable[[tuple[Formula, ...]], Formula]:
        return lambda kids: _flatten_node(op(kids, span=span))

    match phi:
        case Not(Prop()) if neg is None:
            return (), lambda _: phi  # already normal (push_negations would rebuild an equal node)
        case And(args) | Or(args) if neg is not None:
            dual: type[And] | type[Or] = Or if isinstance(phi, And) else And
            return tuple((a, a.span) for a in args), flat(dual, neg)
        case And(args) | Or(args):
            return tuple((a, None) for a in args), lambda kids: _flatten_node(_rebuilt(phi, kids))
        case Implies(lhs, rhs) if neg is not None:
            return ((lhs, None), (rhs, rhs.span)), flat(And, neg)  # !(a -> b) == a & !b
        case Implies(lhs, rhs):
            return ((lhs, lhs.span), (rhs, None)), flat(Or, phi.span)  # a -> b == !a | b
    return _nnf_step(phi, neg)


def normalize(phi: Formula) -> Formula:
    """``flatten(push_negations(desugar(phi)))`` in one walk; idempotent: ``normalize(normalize(phi)) == normalize(phi)``.

    >>> from mitlnav.mitl.parser import parse
    >>> from mitlnav.mitl.printer import to_text
    >>> to_text(normalize(parse("!(a -> G[0, 2] b) & (c & d)")))
    'a & F[0, 2] !b & c & d'
    """
    return _walk(phi, None, _normal_step)


# ----------------------------------------------------------------------------------------- queries


def conjuncts(phi: Formula) -> tuple[Formula, ...]:
    """The top-level conjuncts, nested ``&`` spliced: ``And(conjuncts(phi))`` means ``phi``.

    >>> from mitlnav.mitl.parser import parse
    >>> [type(c).__name__ for c in conjuncts(parse("(a & b) & G c"))]
    ['Prop', 'Prop', 'Always']
    """
    out: list[Formula] = []
    todo = [phi]
    while todo:
        node = todo.pop()
        if isinstance(node, And):
            todo.extend(reversed(node.args))
        else:
            out.append(node)
    return tuple(out)


def horizon(phi: Formula, *, unbounded_safety: bool = False) -> float:
    """How long a run must be for ``phi`` to be decided at time 0 (docs/semantics.md §5).

    ``hrz(p) = 0``, ``hrz(!a) = hrz(a)``, ``hrz`` of ``& | ->`` is the max over the operands,
    ``hrz(F_<a,b> x) = hrz(G_<a,b> x) = b + hrz(x)``, ``hrz(x U_<a,b> y) = b + max(hrz x, hrz y)``;
    ``inf`` as soon as a needed bound is unbounded.

    Parameters
    ----------
    phi : Formula
    unbounded_safety : bool
        If True, an unbounded ``G_[a, inf)`` in positive position (or ``F_[a, inf)`` under an odd
        number of negations) counts as ``a + hrz(x)`` instead of ``inf``: such a safety obligation
        can only ever be checked on ``[0, T]`` (docs/semantics.md §7: unbounded G is reported as holding on
        [0, T]), so it does not lengthen the run. Unbounded ``F`` and ``U`` stay ``inf``.

    Examples
    --------
    >>> from mitlnav.mitl.parser import parse
    >>> horizon(parse("F[0, 25] G[0, 3] B & (!B U[0, 10] G[0, 3] A)"))
    28.0
    >>> horizon(parse("F[0, 25] B & G !O1")), horizon(parse("F[0, 25] B & G !O1"), unbounded_safety=True)
    (inf, 25.0)
    """

    def step(node: Formula, positive: bool) -> _Step[bool, float]:
        match node:
            case Prop() | Const():
                return (), lambda _: 0.0
            case Not(arg):
                return ((arg, not positive),), lambda h: h[0]
            case And(args) | Or(args):
                return tuple((a, positive) for a in args), lambda h: max(h, default=0.0)
            case Implies(lhs, rhs):
                return ((lhs, not positive), (rhs, positive)), max
            case Always(itv, arg) | Eventually(itv, arg):
                safety = isinstance(node, Always) == positive
                end = itv.lo if unbounded_safety and safety and not itv.bounded else itv.hi
                return ((arg, positive),), lambda h: end + h[0]
            case Until(lhs, itv, rhs):
                # U is monotone in both operands, so they keep the polarity of the Until itself.
                return ((lhs, positive), (rhs, positive)), lambda h: itv.hi + max(h)
        assert_never(node)

    return float(_walk(phi, True, step))


def subformulas(phi: Formula) -> Iterator[Formula]:
    """Every subformula of ``phi``, ``phi`` first, in pre-order (left to right), repeats included.

    >>> from mitlnav.mitl.parser import parse
    >>> from mitlnav.mitl.printer import to_text
    >>> [to_text(s) for s in subformulas(parse("a & F b"))]
    ['a & F b', 'a', 'F b', 'b']
    """
    todo = [phi]
    while todo:
        node = todo.pop()
        yield node
        todo.extend(reversed(children(node)))


def atoms(phi: Formula) -> frozenset[str]:
    """The names of the propositions in ``phi``.

    >>> from mitlnav.mitl.parser import parse
    >>> sorted(atoms(parse("F[0, 5] A & (B U !A) & true")))
    ['A', 'B']
    """
    return frozenset(s.name for s in subformulas(phi) if isinstance(s, Prop))
