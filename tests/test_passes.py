"""Tests of mitlnav.mitl.passes: the rewrite laws, meaning preserved, spans kept, horizon and queries."""

from __future__ import annotations

import math
from functools import reduce

import pytest
from hypothesis import given
from hypothesis import strategies as st
from strategies import formulas, intervals

from mitlnav.mitl.parser import parse
from mitlnav.mitl.passes import (
    PIPELINE,
    atoms,
    children,
    conjuncts,
    desugar,
    flatten,
    horizon,
    normalize,
    push_negations,
    subformulas,
)
from mitlnav.mitl.printer import to_text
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

PAPER = """\
let ta = 3
let tb = 3
let tu = 10
let te = 22

F[0, te + tb] G[0, tb] B
  & (!B U[0, tu] G[0, ta] A)
  & G !O1 & G !O2
"""

a, b, c = Prop("a"), Prop("b"), Prop("c")
NAMES = ("p", "q", "r")


# ------------------------------------------------------------------ a brute-force discrete-time oracle
#
# Truth at integer times 0..N-1 of a trace that holds its last value for ever after: every
# subformula is then constant from N on, so t' >= N can be folded onto N. Under this semantics the
# dualities the passes use hold pointwise, so a pass that changes the meaning shows up here.


def _times(t: int, itv: Interval, n: int) -> list[int]:
    """Integer times t' with t' - t in itv; times past n are folded onto n (the constant tail)."""
    out = []
    k = max(0, math.ceil(t + itv.lo))
    while k - t <= itv.hi:
        if itv.contains(k - t):
            out.append(min(k, n))
            if k >= n:  # every later time has the same truth values
                break
        k += 1
    return out


def holds(phi: Formula, trace: dict[str, list[bool]], t: int) -> bool:
    n = len(next(iter(trace.values())))
    t = min(t, n)
    match phi:
        case Prop(name):
            return trace[name][min(t, n - 1)]
        case Const(value):
            return value
        case Not(arg):
            return not holds(arg, trace, t)
        case And(args):
            return all(holds(x, trace, t) for x in args)
        case Or(args):
            return any(holds(x, trace, t) for x in args)
        case Implies(lhs, rhs):
            return not holds(lhs, trace, t) or holds(rhs, trace, t)
        case Eventually(itv, arg):
            return any(holds(arg, trace, s) for s in _times(t, itv, n))
        case Always(itv, arg):
            return all(holds(arg, trace, s) for s in _times(t, itv, n))
        case Until(lhs, itv, rhs):
            return any(
                holds(rhs, trace, s) and all(holds(lhs, trace, u) for u in range(t, s + 1))
                for s in _times(t, itv, n)
            )
    raise AssertionError(phi)


traces = st.integers(1, 6).flatmap(
    lambda n: st.fixed_dictionaries({k: st.lists(st.booleans(), min_size=n, max_size=n) for k in NAMES})
)
small_formulas = formulas(
    NAMES, max_depth=4, max_leaves=6, interval_strategy=intervals(max_bound=4, min_width=0.5)
)


def test_oracle_sanity():
    trace = {"p": [False, False, True], "q": [True, True, False], "r": [False] * 3}
    assert holds(parse("F[2, 3] p"), trace, 0)
    assert not holds(parse("F[0, 1] p"), trace, 0)
    assert holds(parse("F(1, 2] p"), trace, 0) and not holds(parse("F(0, 1] p"), trace, 0)
    assert holds(parse("F(2, 3] p"), trace, 0)  # time 3 is past the end: p keeps its last value
    assert not holds(parse("F(0, 2) p"), trace, 0)  # 2 is excluded
    # Definition 3, closed: q must hold on all of [0, t'], t' = 2 included, where it does not.
    assert not holds(parse("q U[0, 5] p"), trace, 0)
    assert holds(parse("true U[0, 5] p"), trace, 0) and holds(parse("q U[1, 2] q"), trace, 0)
    assert not holds(parse("q U[0, 5] r"), trace, 0)
    assert holds(parse("G[2, inf) p"), trace, 0) and not holds(parse("G p"), trace, 0)


# ------------------------------------------------------------------------------------ laws


@given(small_formulas, traces, st.integers(0, 6))
def test_passes_preserve_meaning(phi, trace, t):
    expected = holds(phi, trace, t)
    for rewrite in (*PIPELINE, normalize):
        assert holds(rewrite(phi), trace, t) == expected, rewrite.__name__


@given(formulas(max_depth=4))
def test_desugar_removes_implies(phi):
    out = desugar(phi)
    assert not any(isinstance(s, Implies) for s in subformulas(out))
    assert "->" not in to_text(out)


@given(formulas(max_depth=4, ops=("not", "and", "or", "F", "G", "U", "const")))
def test_desugar_is_the_identity_without_implies(phi):
    assert desugar(phi) == phi


def _negation_is_pushed(phi: Formula) -> bool:
    return all(not isinstance(s, Not) or isinstance(s.arg, Prop | Until) for s in subformulas(phi))


@given(formulas(max_depth=4))
def test_push_negations_leaves_not_only_above_props_and_until(phi):
    out = push_negations(phi)
    assert _negation_is_pushed(out)
    assert not any(isinstance(s, Not) and isinstance(s.arg, And | Or | Always | Eventually | Not | Const)
                   for s in subformulas(out))  # fmt: skip


def _is_flat(phi: Formula) -> bool:
    for s in subformulas(phi):
        if isinstance(s, And | Or):
            if len(s.args) < 2 or any(isinstance(x, type(s)) for x in s.args):
                return False
    return True


@given(formulas(max_depth=4))
def test_flatten_leaves_no_nested_same_operator(phi):
    assert _is_flat(flatten(phi))


@given(formulas(max_depth=4))
def test_normalize_is_idempotent_and_in_normal_form(phi):
    once = normalize(phi)
    assert normalize(once) == once
    assert _is_flat(once) and _negation_is_pushed(once)
    assert not any(isinstance(s, Implies) for s in subformulas(once))


@given(formulas(max_depth=5))
def test_normalize_is_the_pipeline_in_one_walk_spans_included(phi):
    parsed = parse(to_text(phi))  # real spans, so that a wrong one shows
    fused, piped = normalize(parsed), parsed
    for rewrite in PIPELINE:
        piped = rewrite(piped)
    assert fused == piped
    assert [s.span for s in subformulas(fused)] == [s.span for s in subformulas(piped)]


@given(formulas(max_depth=4))
def test_each_pass_is_idempotent(phi):
    for rewrite in PIPELINE:
        assert rewrite(rewrite(phi)) == rewrite(phi), rewrite.__name__


@given(formulas(max_depth=4))
def test_normalize_keeps_the_atoms_and_horizon(phi):
    out = normalize(phi)
    assert atoms(out) <= atoms(phi)
    assert horizon(out) == horizon(phi)
    assert horizon(out, unbounded_safety=True) == horizon(phi, unbounded_safety=True)


@given(formulas(max_depth=4))
def test_g_is_the_dual_of_f(phi):
    itv = Interval(1, 4, False, True)
    assert push_negations(Not(Always(itv, phi))) == push_negations(Eventually(itv, Not(phi)))
    assert push_negations(Not(Eventually(itv, phi))) == push_negations(Always(itv, Not(phi)))


# ------------------------------------------------------------------------------------ examples


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a -> b", "!a | b"),
        ("a -> b -> c", "!a | (!b | c)"),
        ("(a -> b) & c", "(!a | b) & c"),
        ("!(a -> b)", "!(!a | b)"),
        ("G (a -> F[0, 1] b)", "G (!a | F[0, 1] b)"),
    ],
)
def test_desugar_examples(text, expected):
    assert to_text(desugar(parse(text))) == expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("!(a & b)", "!a | !b"),
        ("!(a | b)", "!a & !b"),
        ("!!a", "a"),
        ("!!!a", "!a"),
        ("!F[0, 5] a", "G[0, 5] !a"),
        ("!G(1, 2] a", "F(1, 2] !a"),
        ("!true", "false"),
        ("!false", "true"),
        ("!(a -> b)", "a & !b"),
        ("!(a U[0, 1] b)", "!(a U[0, 1] b)"),
        ("!(!a U !!b)", "!(!a U b)"),
        ("!G (a & F !b)", "F (!a | G b)"),
    ],
)
def test_push_negations_examples(text, expected):
    assert to_text(push_negations(parse(text))) == expected


def test_flatten_examples():
    assert flatten(And((And((a, b)), c))) == And((a, b, c))
    assert flatten(Or((a, Or((b, Or((c, a))))))) == Or((a, b, c, a))
    assert flatten(And((a,))) == a
    assert flatten(Not(And((Or((a,)), b)))) == Not(And((a, b)))
    assert flatten(And(())) == Const(True) and flatten(Or(())) == Const(False)
    assert flatten(And((Or((a, b)), c))) == And((Or((a, b)), c))  # different operators stay nested


def test_normalize_of_the_paper_formula_keeps_its_four_conjuncts():
    phi = parse(PAPER)
    assert normalize(phi) == phi
    assert conjuncts(normalize(phi)) == phi.args


# ------------------------------------------------------------------------------------ spans


def test_rewrites_keep_spans():
    text = "!(a & G[0, 2] b) -> c"
    phi = parse(text)
    out = normalize(phi)  # (a & G b) | c  -- the implication's !lhs cancels the inner !
    assert to_text(out) == "a & G[0, 2] b | c"
    assert out.span == phi.span
    inner = out.args[0]
    assert text[inner.span.start : inner.span.end] == "a & G[0, 2] b"
    g = inner.args[1]
    assert text[g.span.start : g.span.end] == "G[0, 2] b"
    pushed = push_negations(parse("!(x | y)"))
    assert pushed.span == parse("!(x | y)").span  # the synthesized & takes the span of the ! it replaces
    assert [s.span.column for s in pushed.args] == [3, 7]


def test_every_node_keeps_a_span_through_normalize():
    from mitlnav.mitl.syntax import NO_SPAN

    for s in subformulas(normalize(parse("!(a -> F (b & !c)) | !G !(d U e)"))):
        assert s.span != NO_SPAN


# ------------------------------------------------------------------------------------ queries


def test_horizon_of_the_paper_formula():
    phi = parse(PAPER)
    bounded = And(phi.args[:2])
    assert horizon(bounded) == 28.0  # t_e + 2 t_b (docs/semantics.md §5)
    assert horizon(phi.args[0]) == 28.0 and horizon(phi.args[1]) == 13.0
    assert horizon(phi) == math.inf  # G !O1 is unbounded ...
    assert horizon(phi, unbounded_safety=True) == 28.0  # ... and only checkable on [0, T]


@pytest.mark.parametrize(
    ("text", "value", "safety_value"),
    [
        ("p", 0.0, 0.0),
        ("true", 0.0, 0.0),
        ("!F[0, 4] p", 4.0, 4.0),
        ("F[1, 4] G(0, 2] p", 6.0, 6.0),
        ("p U[0, 5] F[0, 2] q", 7.0, 7.0),
        ("F[0, 5] p U[0, 1] q", 6.0, 6.0),
        ("F[0, 1] p | G[0, 9] q", 9.0, 9.0),
        ("G[0, 3] (p -> F[0, 2] q)", 5.0, 5.0),
        ("F p", math.inf, math.inf),
        ("G[2, inf) F[0, 1] p", math.inf, 3.0),
        ("!G p", math.inf, math.inf),
        ("!F[1, inf) p", math.inf, 1.0),
        ("p U q", math.inf, math.inf),
        ("G p -> F[0, 3] q", math.inf, math.inf),
        ("F[0, 3] q -> !G p", math.inf, math.inf),
        ("!G p -> F[0, 3] q", math.inf, 3.0),
    ],
)
def test_horizon(text, value, safety_value):
    phi = parse(text)
    assert horizon(phi) == value
    assert horizon(phi, unbounded_safety=True) == safety_value


def test_conjuncts():
    assert conjuncts(parse("a & b & c")) == (a, b, c)
    assert conjuncts(And((And((a, b)), c))) == (a, b, c)
    assert conjuncts(parse("a | b")) == (parse("a | b"),)
    assert conjuncts(a) == (a,)


def test_atoms_and_subformulas():
    phi = parse("F[0, 5] A & (B U !A) & true")
    assert atoms(phi) == frozenset({"A", "B"})
    subs = list(subformulas(phi))
    assert subs[0] is phi and len(subs) == 8
    assert [type(s).__name__ for s in subs] == [
        "And",
        "Eventually",
        "Prop",
        "Until",
        "Prop",
        "Not",
        "Prop",
        "Const",
    ]
    assert children(phi) == phi.args


# ------------------------------------------------------------------------------------ scale


def test_deep_binary_conjunction_needs_no_recursion():
    """A conjunction built two operands at a time, 5000 deep, is normalized without RecursionError."""
    leaves = [Always(Interval(0, i + 1), Not(Prop(f"p{i}"))) for i in range(5000)]
    deep = reduce(lambda acc, x: And((acc, x)), leaves[1:], leaves[0])
    deep = Implies(Const(True), Not(Not(deep)))
    out = normalize(deep)  # timed in benchmarks/bench_compile.py
    assert isinstance(out, Or) and isinstance(out.args[1], And) and len(out.args[1].args) == 5000
    assert horizon(deep) == 5000.0
    assert len(atoms(deep)) == 5000
    assert len(conjuncts(out.args[1])) == 5000
    assert sum(1 for _ in subformulas(deep)) > 15000


def test_flat_thousand_conjuncts_normalize():
    phi = And(tuple(Not(Or((Prop(f"a{i}"), Eventually(Interval(0, 1), Prop(f"b{i}"))))) for i in range(1000)))
    out = normalize(phi)  # timed in benchmarks/bench_compile.py
    assert len(out.args) == 2000 and _is_flat(out) and _negation_is_pushed(out)
    assert out.args[:2] == (Not(Prop("a0")), Always(Interval(0, 1), Not(Prop("b0"))))


def test_unbounded_interval_identity():
    assert normalize(Not(Eventually(UNBOUNDED, a))) == Always(UNBOUNDED, Not(a))
