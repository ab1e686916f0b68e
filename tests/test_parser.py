"""Tests of mitlnav.mitl.parser: spellings, precedence, intervals, constants, spans and diagnostics."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from lark import Lark
from strategies import formulas

from mitlnav.errors import SpecSyntaxError
from mitlnav.mitl import parser as parser_module
from mitlnav.mitl.parser import KEYWORDS, parse
from mitlnav.mitl.printer import to_text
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

PAPER = """\
# Section V of the paper, formula (37)
let ta = 3
let tb = 3
let tu = 10
let te = 22

F[0, te + tb] G[0, tb] B
  & (!B U[0, tu] G[0, ta] A)
  & G !O1 & G !O2
"""

a, b, c, d, e = (Prop(n) for n in "abcde")


def I(lo: float, hi: float, lo_closed: bool = True, hi_closed: bool = True) -> Interval:  # noqa: E743
    return Interval(lo, hi, lo_closed, hi_closed)


# ------------------------------------------------------------------------------------ the grammar


def test_grammar_is_unambiguous():
    """strict=True makes lark fail on any LALR conflict or terminal collision (needs interegular)."""
    pytest.importorskip("interegular")
    strict = parser_module._build(strict=True)
    assert isinstance(strict, Lark)
    assert strict.parse("F[0, 5] a & b").data == "start"


def test_runtime_parser_is_not_strict():
    """The runtime parser must work without interegular (docs/design.md §2)."""
    assert parser_module._tree_parser().options.strict is False
    assert parser_module._inline_parser().options.strict is False


def test_prebuilt_tables_are_fresh():
    """parser_tables.py was generated from this grammar by this lark (else it is silently bypassed).

    Regenerate with ``python -m mitlnav.mitl.parser > mitlnav/mitl/parser_tables.py``.
    """
    from lark import __version__ as lark_version

    from mitlnav.mitl import parser_tables

    assert parser_tables.GRAMMAR == parser_module.grammar_text(), "grammar changed: regenerate"
    assert parser_tables.LARK_VERSION == lark_version, "lark changed: regenerate parser_tables.py"
    for which in ("TREE", "INLINE"):  # and they load (the reducer and post-lexer classes they name exist)
        assert parser_module._saved(which) is not None, f"{which}: regenerate parser_tables.py"


def test_prebuilt_parser_equals_the_built_one():
    """The parser loaded from the tables gives the same trees and the same errors as the grammar's."""
    from lark.exceptions import UnexpectedInput

    loaded, built = parser_module._tree_parser(), parser_module._build()
    texts = [p.read_text(encoding="utf-8") for p in sorted(Path("specs").glob("*.mitl"))]
    texts += [
        "F[0, 5] a & (b U(1, 2] c)",
        "G[0, inf) !a -> F b",
        "let t = 2\nF(0, t*3] p",
        "F[0, 5 a",
        "a & & b",
    ]
    for text in texts:
        outcomes = []
        for p in (loaded, built):
            try:
                outcomes.append(p.parse(text))
            except UnexpectedInput as e:
                outcomes.append((type(e).__name__, e.line, e.column))
        assert outcomes[0] == outcomes[1], text


def test_prebuilt_inline_parser_equals_the_built_one():
    """The inline parser loaded from the tables builds the same ASTs as one built from the grammar."""
    texts = [p.read_text(encoding="utf-8") for p in sorted(Path("specs").glob("*.mitl"))]
    built = parser_module._build(inline=True)
    for text in texts:
        reducer = built.options.transformer
        reducer.text, reducer.constants = text, {}
        assert built.parse(text) == parser_module._parse_inline(text), text


def test_the_parser_uses_only_lark_public_names():
    """No private lark name (``_Parser``, ``_load_from_dict``, …): a lark release cannot break the parser."""
    import ast

    tree = ast.parse(Path(parser_module.__file__).read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "lark":
            assert node.module in ("lark", "lark.exceptions"), node.module
            assert all(not a.name.startswith("_") for a in node.names), [a.name for a in node.names]
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "Lark":
            assert not node.attr.startswith("_"), node.attr


def test_keywords_are_the_grammars_word_terminals():
    words = {
        t.pattern.value
        for t in parser_module._tree_parser().terminals
        if t.pattern.type == "str" and t.pattern.value.isidentifier()
    }
    assert words == KEYWORDS


@pytest.mark.parametrize("word", sorted(KEYWORDS))
def test_keyword_is_not_a_name(word):
    with pytest.raises(SpecSyntaxError):
        parse(f"let {word} = 1\np")


# ------------------------------------------------------------------------------------ spellings

SPELLINGS = [
    ["!a", "¬a", "not a", "! a", "¬ a"],
    ["a & b", "a && b", "a ∧ b", "a and b", "a&b", "a∧b"],
    ["a | b", "a || b", "a ∨ b", "a or b", "a|b"],
    ["a -> b", "a → b", "a implies b", "a->b"],
    ["F a", "◇a", "<> a", "eventually a", "◇ a", "<>a"],
    ["G a", "□a", "[] a", "always a", "□ a", "[]a"],
    ["a U b", "a until b"],
    ["F[0, 5] a", "◇[0, 5] a", "<>[0,5] a", "eventually [0, 5] a", "F [0,5]a"],
    ["G(1, 2] a", "□(1, 2] a", "[](1,2] a", "always (1, 2] a", "G (1,2]a"],
    ["a U[1, inf) b", "a until [1, ∞) b", "a U [1,inf) b"],
    ["true", "⊤"],
    ["false", "⊥"],
]


@pytest.mark.parametrize("group", SPELLINGS, ids=lambda g: g[0])
def test_every_spelling_gives_the_same_tree(group):
    trees = [parse(s) for s in group]
    assert all(t == trees[0] for t in trees), group


def test_ascii_unicode_and_word_spellings_of_a_whole_formula_agree():
    ascii_ = "!a & F[0, 2] b | G(0, 1] c -> d U[1, inf) e & true | false"
    uni = "¬a ∧ ◇[0, 2] b ∨ □(0, 1] c → d U[1, ∞) e ∧ ⊤ ∨ ⊥"
    words = "not a and eventually[0, 2] b or always(0, 1] c implies d until[1, inf) e and true or false"
    assert parse(ascii_) == parse(uni) == parse(words)


def test_keywords_do_not_eat_longer_names():
    phi = parse("Goal & Fast & U2 & Fx & Gx & Until & nota & inf2 & lets & GF & FG & true_ & F_")
    assert phi == And(
        tuple(Prop(n) for n in "Goal Fast U2 Fx Gx Until nota inf2 lets GF FG true_ F_".split())
    )


def test_ltl_box_and_diamond_idioms():
    assert parse("<>[] p") == parse("F G p")
    assert parse("[]<>p") == parse("G F p")
    assert parse("[][] p") == parse("G G p")
    assert parse("◇[] p") == parse("F G p")


def test_single_letter_operators_next_to_names():
    assert parse("F Goal") == Eventually(UNBOUNDED, Prop("Goal"))
    assert parse("G[0, 1] U2 U U3") == Until(Always(I(0, 1), Prop("U2")), UNBOUNDED, Prop("U3"))
    assert parse("X") == Prop("X")  # X (next) is not an MITL operator: just a name


# ------------------------------------------------------------------------------------ precedence


@pytest.mark.parametrize(
    ("text", "tree"),
    [
        ("a -> b -> c", Implies(a, Implies(b, c))),
        ("(a -> b) -> c", Implies(Implies(a, b), c)),
        ("a | b & c", Or((a, And((b, c))))),
        ("(a | b) & c", And((Or((a, b)), c))),
        ("a -> b | c", Implies(a, Or((b, c)))),
        ("a | b -> c", Implies(Or((a, b)), c)),
        ("a & b U c", And((a, Until(b, UNBOUNDED, c)))),
        ("a U b & c", And((Until(a, UNBOUNDED, b), c))),
        ("!a U b", Until(Not(a), UNBOUNDED, b)),
        ("!(a U b)", Not(Until(a, UNBOUNDED, b))),
        ("G a & b", And((Always(UNBOUNDED, a), b))),
        ("G (a & b)", Always(UNBOUNDED, And((a, b)))),
        ("F G a", Eventually(UNBOUNDED, Always(UNBOUNDED, a))),
        ("!G a", Not(Always(UNBOUNDED, a))),
        ("G !a", Always(UNBOUNDED, Not(a))),
        ("!!a", Not(Not(a))),
        ("G[0, 1] a U[2, 3] b", Until(Always(I(0, 1), a), I(2, 3), b)),
        ("a U (b U c)", Until(a, UNBOUNDED, Until(b, UNBOUNDED, c))),
        ("(a U b) U c", Until(Until(a, UNBOUNDED, b), UNBOUNDED, c)),
        ("a & b & c", And((a, b, c))),
        ("(a & b) & c", And((And((a, b)), c))),
        ("a | b | c & d | e", Or((a, b, And((c, d)), e))),
        ("a & b | c & d", Or((And((a, b)), And((c, d))))),
        ("((a))", a),
        ("true & !false", And((Const(True), Not(Const(False))))),
    ],
)
def test_precedence(text, tree):
    assert parse(text) == tree


def test_conjunction_is_one_nary_node():
    phi = parse(" & ".join(f"p{i}" for i in range(50)))
    assert isinstance(phi, And) and len(phi.args) == 50


# ------------------------------------------------------------------------------------ intervals


@pytest.mark.parametrize(
    ("text", "interval"),
    [
        ("[1, 2]", I(1, 2)),
        ("(1, 2]", I(1, 2, False, True)),
        ("[1, 2)", I(1, 2, True, False)),
        ("(1, 2)", I(1, 2, False, False)),
        ("[1, inf)", I(1, math.inf, True, False)),
        ("[1, ∞)", I(1, math.inf, True, False)),
        ("(1, inf)", I(1, math.inf, False, False)),
        ("[0.5, 1e3]", I(0.5, 1000.0)),
        ("[.25, 2.5E-1 + 1]", I(0.25, 1.25)),
        ("[0,3]", I(0, 3)),
        ("( 0 , 3 )", I(0, 3, False, False)),
    ],
)
@pytest.mark.parametrize("where", ["F{} p", "G{} p", "q U{} p", "F {} p", "q U {} p"])
def test_interval_forms(text, interval, where):
    phi = parse(where.format(text))
    assert phi.interval == interval
    assert (phi.interval.lo_closed, phi.interval.hi_closed) == (interval.lo_closed, interval.hi_closed)


def test_omitted_interval_is_zero_to_infinity():
    assert parse("F p").interval == UNBOUNDED == I(0, math.inf, True, False)
    assert parse("p U q").interval == UNBOUNDED
    assert parse("F p") == parse("F[0, inf) p")


def test_parenthesized_operand_is_not_an_interval():
    assert parse("F (p & q)") == Eventually(UNBOUNDED, And((Prop("p"), Prop("q"))))
    assert parse("G (p U(0, 1] q)") == Always(UNBOUNDED, Until(Prop("p"), I(0, 1, False, True), Prop("q")))
    assert parse("p U (q)") == Until(Prop("p"), UNBOUNDED, Prop("q"))
    assert parse("F (G[0, 1] p)") == Eventually(UNBOUNDED, Always(I(0, 1), Prop("p")))


def test_open_interval_whose_lower_bound_starts_with_a_parenthesis():
    assert parse("let t = 1\nF ((t), 2] p").interval == I(1, 2, False, True)
    assert parse("let t = 1\nF((t + 1) * 2, 9) (p)").interval == I(4, 9, False, False)


def test_bound_text_is_kept_only_for_expressions():
    itv = parse("let te = 22\nlet tb = 3\nF[0, te + tb] p").interval
    assert (itv.lo, itv.hi, itv.lo_text, itv.hi_text) == (0.0, 25.0, None, "te + tb")
    itv = parse("let t = 2\nG(t, 5.5) p").interval
    assert (itv.lo_text, itv.hi_text) == ("t", None)
    assert parse("F[0, inf) p").interval.hi_text is None


# ------------------------------------------------------------------------------------ constants


@pytest.mark.parametrize(
    ("expr", "value"),
    [
        ("1 + 2 * 3", 7.0),
        ("(1 + 2) * 3", 9.0),
        ("8 / 4 / 2", 1.0),
        ("10 - 3 - 2", 5.0),
        ("-2 + 5", 3.0),
        ("-(-3)", 3.0),
        ("2 * -1 + 4", 2.0),
        ("1 / 4", 0.25),
        ("1.5e1", 15.0),
    ],
)
def test_let_arithmetic(expr, value):
    assert parse(f"let x = {expr}\nF[0, x] p").interval.hi == value


def test_constants_may_use_earlier_constants():
    phi = parse("let a = 2\nlet b = a * 3 - 1\nlet c = (a + b) / 2\nF[a, -(-c) + b] p")
    assert phi.interval == I(2, 8.5)
    assert (phi.interval.lo_text, phi.interval.hi_text) == ("a", "-(-c) + b")


def test_definitions_need_not_be_one_per_line():
    assert parse("let a = 1 let b = a + 1 F[a, b] p").interval == I(1, 2)


def test_paper_formula_37():
    phi = parse(PAPER, "paper.mitl")
    assert phi == And(
        (
            Eventually(I(0, 25), Always(I(0, 3), Prop("B"))),
            Until(Not(Prop("B")), I(0, 10), Always(I(0, 3), Prop("A"))),
            Always(UNBOUNDED, Not(Prop("O1"))),
            Always(UNBOUNDED, Not(Prop("O2"))),
        )
    )
    assert phi.args[0].interval.hi_text == "te + tb"
    assert phi.args[0].arg.interval.hi_text == "tb"
    assert phi.args[1].interval.hi_text == "tu"


def test_comments_are_ignored():
    text = """# header
    let t = 5   # a deadline
    # between
    F[0, t]     # the interval
      goal      # the operand
    & # after an operator
    G !bad
    # trailing comment"""
    assert parse(text) == parse("F[0, 5] goal & G !bad")


# ------------------------------------------------------------------------------------ spans


def test_spans_point_into_the_source():
    phi = parse(PAPER)
    first, until, g1, g2 = phi.args
    assert (phi.span.line, phi.span.column) == (7, 1)
    assert (until.span.line, until.span.column) == (8, 6)
    assert PAPER[until.span.start : until.span.end] == "!B U[0, tu] G[0, ta] A"
    assert (until.lhs.span.line, until.lhs.span.column) == (8, 6)
    assert (until.lhs.arg.span.line, until.lhs.arg.span.column) == (8, 7)
    assert (until.rhs.arg.span.line, until.rhs.arg.span.column) == (8, 27)
    assert PAPER[first.span.start : first.span.end] == "F[0, te + tb] G[0, tb] B"
    assert (g2.span.line, g2.span.column) == (9, 13)
    assert PAPER[g2.span.start : g2.span.end] == "G !O2"


def test_span_of_a_node_on_line_3():
    text = "a\n&\n  b U[0, 1] c"
    phi = parse(text)
    until = phi.args[1]
    assert (until.span.line, until.span.column) == (3, 3)
    assert text[until.span.start : until.span.end] == "b U[0, 1] c"
    assert (until.rhs.span.line, until.rhs.span.column, until.rhs.span.start) == (3, 13, 16)


def test_every_node_has_a_span():
    from mitlnav.mitl.passes import subformulas
    from mitlnav.mitl.syntax import NO_SPAN

    phi = parse(PAPER)
    for sub in subformulas(phi):
        assert sub.span != NO_SPAN and sub.span.end > sub.span.start and sub.span.line >= 7


# ------------------------------------------------------------------------------------ errors

MALFORMED = [
    # (spec, line, column, words the reason must contain)
    ("", 1, 1, "empty spec"),
    ("# only a comment\n\n", 1, 1, "empty spec"),
    ("let a = 1\n", 1, 10, "expected a formula"),
    ("F G", 1, 4, "unexpected end of spec; expected an interval or a formula"),
    ("a &\n  G[0,5]\n# end\n", 2, 9, "unexpected end of spec; expected a formula"),
    ("p & (q", 1, 7, "expected ')'"),
    ("p & q)", 1, 6, "unexpected ')'"),
    ("((p)", 1, 5, "expected ')'"),
    ("p => q", 1, 3, "unknown operator '=>'"),
    ("~p", 1, 1, "unknown operator '~'"),
    ("p <-> q", 1, 3, "unknown operator '<->'"),
    ("p $ q", 1, 3, "unknown character '$'"),
    ("G[5, 5] p", 1, 2, "punctual interval [5, 5]"),
    ("let t = 2\nG[t, 1 + 1] p", 2, 2, "punctual interval [2, 2]"),
    ("F(1, 1] p", 1, 2, "empty interval (1, 1]"),
    ("G[5, 3] p", 1, 2, "reversed interval [5, 3]"),
    ("G[-1, 3] p", 1, 3, "negative lower bound -1"),
    ("let d = 2\nF[0, 1 - d] p", 2, 6, "negative upper bound -1"),
    ("let a = 0\nG[0, 1 / a] p", 2, 10, "division by zero"),
    ("let z = 1 / (2 - 2)\np", 1, 14, "division by zero"),
    ("G[0, tq] p", 1, 6, "undefined constant 'tq'"),
    ("let ta = 1\nG[0, tb] p", 2, 6, "undefined constant 'tb'"),
    ("let a = b\nlet b = 1\nF[0, a] p", 1, 9, "used before its definition on line 2"),
    ("let a = 1\nlet a = 2\np", 2, 5, "constant 'a' is already defined on line 1"),
    ("let G = 1\np", 1, 5, "unexpected keyword 'G'; expected a name"),
    ("p & and", 1, 5, "unexpected keyword 'and'; expected a formula"),
    ("F[0, 1] until", 1, 9, "unexpected keyword 'until'; expected a formula"),
    ("p\nlet a = 1", 2, 1, "'let' after the formula"),
    ("p\nq", 2, 1, "unexpected name 'q' after a complete formula"),
    ("F[0, 1] p (q)", 1, 11, "after a complete formula"),
    ("a U b U c", 1, 7, "unexpected keyword 'U'"),
    ("(a U b U c)", 1, 8, "unexpected keyword 'U'"),
    ("let a = a + 1\np", 1, 9, "constant 'a' is used in its own definition"),
    ("G[0, inf] p", 1, 9, "an infinite upper bound cannot be closed"),
    ("F[inf, 5] p", 1, 3, "unexpected keyword 'inf'; expected a number or a constant"),
    ("F[0 5] p", 1, 5, "expected an arithmetic operator (+ - * /) or ','"),
    ("F[0, 5 p", 1, 8, "expected an arithmetic operator (+ - * /), ']' or ')'"),
    ("F[0, 5] & p", 1, 9, "unexpected '&'; expected a formula"),
    ("F & p", 1, 3, "unexpected '&'; expected an interval or a formula"),
    ("& p", 1, 1, "unexpected '&'; expected a formula"),
    ("p U[0, 2]", 1, 10, "unexpected end of spec; expected a formula"),
    ("let x 3\np", 1, 7, "expected '='"),
    ("let ta = 1\nF ta", 2, 3, "'ta' is a constant (defined on line 1), not a proposition"),
    ("GF p", 1, 4, "after a complete formula"),
    ("F[0, 1e400] p", 1, 6, "upper bound is too large"),
    ("F[0,, 1] p", 1, 5, "unexpected ','"),
    ("G[] p", 1, 2, "'[]' right after a temporal operator"),
    ("p U [] q", 1, 5, "'[]' right after a temporal operator"),
]


@pytest.mark.parametrize(("text", "line", "column", "reason"), MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_spec_is_a_located_syntax_error(text, line, column, reason):
    with pytest.raises(SpecSyntaxError) as info:
        parse(text, "spec.mitl")
    err = info.value
    assert reason in err.reason
    assert (err.line, err.column) == (line, column)
    rendered = err.render()
    assert rendered.startswith(f"spec.mitl:{line}:{column}: ")
    # The rendered message shows the offending line and a caret under the column.
    assert f"\n  {' ' * (column - 1)}^" in rendered
    src_line = (text.splitlines() or [""])[line - 1]
    assert f"\n  {src_line}\n" in rendered + "\n"
    # No lark exception in the chain: the user must never see lark's traceback.
    assert err.__cause__ is None and err.__suppress_context__


def test_there_are_at_least_twenty_distinct_malformed_specs():
    assert len({m[0] for m in MALFORMED}) >= 20


def test_caret_spans_the_whole_interval():
    with pytest.raises(SpecSyntaxError) as info:
        parse("p & G[3, 3] q")
    rendered = info.value.render()
    assert rendered.startswith("<string>:1:6: punctual interval [3, 3]")
    assert "\n  p & G[3, 3] q\n       ^^^^^^\n" in rendered


def test_undefined_constant_suggests_close_names():
    with pytest.raises(SpecSyntaxError) as info:
        parse("let deadline = 5\nlet speed = 1\nF[0, deadlin] p")
    assert info.value.hint == "did you mean 'deadline'?"
    assert "  hint: did you mean 'deadline'?" in str(info.value)


@pytest.mark.parametrize(
    ("text", "hint"),
    [
        ("a U b U c", "U is not associative"),
        ("G (a until b U c)", "U is not associative"),
        ("F[] p", "write 'F G p'"),
        ("GF p", "'GF' is one name; write 'G F'"),
        ("p\nq", "join formulas with '&'"),
        ("p & and", "'and' is a keyword"),
        ("F[inf, 5] p", "only an upper bound can be infinite"),
        ("p => q", "'->'"),
        ("p\nlet a = 1", "before the formula"),
    ],
)
def test_hints(text, hint):
    with pytest.raises(SpecSyntaxError) as info:
        parse(text)
    assert hint in (info.value.hint or "")


def test_default_source_name():
    with pytest.raises(SpecSyntaxError) as info:
        parse("p &")
    assert str(info.value).startswith("<string>:1:4: unexpected end of spec")


def test_deeply_nested_parentheses_are_an_error_not_a_crash():
    text = "(" * 3000 + "p" + ")" * 3000
    try:
        phi = parse(text)
    except SpecSyntaxError as err:
        assert "nested too deeply" in err.reason
    else:
        assert phi == Prop("p")


# ------------------------------------------------------------------------------------ scale


def test_a_thousand_conjuncts_parse_and_normalize():
    from mitlnav.mitl.passes import conjuncts, normalize

    lines = [f"let t{i} = {i}" for i in range(1, 1001)]
    lines += [
        f"{'&' if i > 1 else ' '} F[0, t{i} + 1] G[0, 2] (A{i} | !B{i} U[0, t{i}] C{i})"
        for i in range(1, 1001)
    ]
    text = "\n".join(lines)
    phi = normalize(parse(text))  # timed in benchmarks/bench_compile.py
    assert len(conjuncts(phi)) == 1000


# ------------------------------------------------------------------------------------ the inline parse


def _same_with_spans(fast: object, slow: object, path: str = "phi") -> None:
    """Equality that also compares what ``==`` ignores: spans and the bounds' source text."""
    from dataclasses import fields, is_dataclass

    assert type(fast) is type(slow), path
    if isinstance(fast, tuple):
        assert isinstance(slow, tuple) and len(fast) == len(slow), path
        for i, (x, y) in enumerate(zip(fast, slow, strict=True)):
            _same_with_spans(x, y, f"{path}[{i}]")
    elif is_dataclass(fast):
        for f in fields(fast):
            _same_with_spans(getattr(fast, f.name), getattr(slow, f.name), f"{path}.{f.name}")
    else:
        assert fast == slow, f"{path}: {fast!r} != {slow!r}"


def _both_paths(text: str) -> None:
    fast = parser_module._parse_inline(text)
    slow = parser_module._parse_tree(text, parser_module._Reporter(text, "<string>"))
    _same_with_spans(fast, slow)


@pytest.mark.parametrize(
    "text",
    [
        PAPER,
        "((a)) U[(1), (2) + -3 * -2] (b & c)",
        "!(a & b) -> (c | (d)) -> e",
        "let a = 1\nlet b = (a * 2) / 4\nF[a, b + a] (x) & (y)  # comment",
        "F[1, ∞) ¬(a ∨ b) ∧ □◇ p ∧ <>[] q ∧ [](r → s)",
        "true & ⊥ | false and not (p until[0, 1) q) or eventually (0, 2) always r",
        "F (p & q) & G[0,inf) (!p) & p U (q) & (((r)))",
        "let t = 2\nF(0, t + 1] p & G[(t), (t) * 2] q & F[-(-1), 3] r",
    ],
)
def test_inline_parse_gives_the_parse_trees_ast_spans_included(text):
    _both_paths(text)


@given(formulas(max_depth=5))
@settings(max_examples=60, deadline=None)
def test_inline_parse_agrees_with_the_parse_tree_on_random_formulas(phi):
    _both_paths(to_text(phi))
    _both_paths(to_text(phi, unicode=True))


@pytest.mark.parametrize(
    "text",
    [
        "let a = 1\nlet a = 2\nF[0, a] p",
        "let a = b\nlet b = 1\nF[0, a] p",
        "let a = 1\nF[0, 1] a",
        "F[0, 1 / (1 - 1)] p",
        "F[2, 1] p",
        "F[1, 1] p",
        "F[0, inf] p",
        "F[0, 1e999] p",
        "F[-1, 1] p",
        "!" * (parser_module.MAX_NESTING + 1) + "p",
        "let a = " + "-" * (parser_module.MAX_NESTING + 1) + "1\nF[0, a] p",
    ],
)
def test_what_the_inline_parse_refuses_the_tree_path_reports(text):
    with pytest.raises(parser_module._Bad):
        parser_module._parse_inline(text)
    with pytest.raises(SpecSyntaxError):
        parse(text)


def test_nesting_at_the_cap_is_accepted_by_both_paths():
    _both_paths("!" * parser_module.MAX_NESTING + "p")
