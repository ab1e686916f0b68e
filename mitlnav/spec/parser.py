"""Spec text -> :data:`~mitlnav.spec.syntax.Formula`: grammar loading, parsing, and syntax diagnostics.

Responsibility: turn the text of a ``*.mitl`` spec (docs/design.md §3) into the surface AST
of :mod:`mitlnav.spec.syntax`, with a source :class:`~mitlnav.spec.syntax.Span` on every node and nothing
desugared. ``let`` constants are evaluated here, so intervals hold plain floats (and the bound's
source text when it was not a plain number). Every problem with the text -- lark's lexer and parser
errors as well as bad bounds -- becomes one :class:`~mitlnav.errors.SpecSyntaxError` that names the
line and column, shows a caret under the offending token and says, in words, what was expected.

This is the only module that imports lark.
"""

from __future__ import annotations

import difflib
import hashlib
import math
import re
from collections import deque
from collections.abc import Iterator
from functools import cache
from importlib import resources
from pathlib import Path
from typing import NoReturn

import lark
from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from mitlnav.errors import Source, SpecSyntaxError
from mitlnav.spec.printer import number_text
from mitlnav.spec.syntax import (
    KEYWORDS,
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
    Span,
    Until,
)

__all__ = ["parse", "grammar_text", "grammar_digest", "tables_text", "KEYWORDS"]


def grammar_text() -> str:
    """Return the MITL grammar; packaged copy in wheels, checkout copy in editable/dev runs.

    >>> "?formula" in grammar_text()
    True
    """
    packaged = resources.files("mitlnav") / "grammar" / "mitl.lark"
    if packaged.is_file():
        return packaged.read_text(encoding="utf-8")
    checkout = Path(__file__).resolve().parents[2] / "grammar" / "mitl.lark"
    return checkout.read_text(encoding="utf-8")


# Token types of the temporal operators: a "(" right after one of them may open an interval.
_TEMPORAL_TOKENS = frozenset(
    {
        "_EVENTUALLY_ASCII",
        "_EVENTUALLY_SYM",
        "_EVENTUALLY_DIAMOND",
        "_EVENTUALLY_WORD",
        "_ALWAYS_ASCII",
        "_ALWAYS_SYM",
        "_ALWAYS_BOX",
        "_ALWAYS_WORD",
        "_UNTIL_ASCII",
        "_UNTIL_WORD",
    }
)
# `F[] p` looks like an empty interval; `<>[] p` is the LTL idiom for "eventually always".
_LETTER_TEMPORAL_TOKENS = frozenset(t for t in _TEMPORAL_TOKENS if t.endswith(("_ASCII", "_WORD")))
_OPENERS = frozenset({"LPAR", "LSQB"})
_CLOSERS = frozenset({"RPAR", "RSQB"})


class _IntervalParens:
    """Post-lexer: retype a ``(`` after F/G/U to ``ITV_LPAR`` when it opens an interval.

    It also retypes a ``[]`` right after F, G, U (or their words) to ``BOX_AFTER_OP``, which no rule
    accepts: ``F[] p`` looks like an empty interval but would read as ``F (always p)``; the parser
    reports it. After a symbol (``<>[] p``, ``[][] p``, ``◇[] p``) ``[]`` is the box, as in LTL.

    The ``(`` opens an interval iff a ``,`` occurs at its own nesting depth before its matching
    closing bracket (formulas contain no commas outside intervals). Tokens are looked ahead lazily,
    so a lexer error further on is still reported only when the parser gets there.
    """

    always_accept: tuple[str, ...] = ()

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        it = iter(stream)
        ahead: deque[Token] = deque()
        prev = ""
        while True:
            tok = ahead.popleft() if ahead else next(it, None)
            if tok is None:
                return
            if tok.type == "LPAR" and prev in _TEMPORAL_TOKENS and self._opens_interval(it, ahead):
                tok = Token.new_borrow_pos("ITV_LPAR", tok.value, tok)
            elif tok.type == "_ALWAYS_BOX" and prev in _LETTER_TEMPORAL_TOKENS:
                # `F[] p` would silently read as F (always p): no rule accepts BOX_AFTER_OP.
                tok = Token.new_borrow_pos("BOX_AFTER_OP", tok.value, tok)
            prev = tok.type
            yield tok

    @staticmethod
    def _opens_interval(it: Iterator[Token], ahead: deque[Token]) -> bool:
        depth, i = 1, 0
        while True:
            if i == len(ahead):
                nxt = next(it, None)
                if nxt is None:
                    return False
                ahead.append(nxt)
            t = ahead[i]
            i += 1
            if t.type in _OPENERS:
                depth += 1
            elif t.type in _CLOSERS:
                depth -= 1
                if depth == 0:
                    return False
            elif t.type == "COMMA" and depth == 1:
                return True


def _build(strict: bool = False) -> Lark:
    return Lark(
        grammar_text(),
        parser="lalr",
        lexer="basic",
        postlex=_IntervalParens(),
        propagate_positions=True,
        maybe_placeholders=False,
        strict=strict,  # strict needs lark[interegular]: only the test suite asks for it
    )


def grammar_digest() -> str:
    """SHA-256 of the grammar text: what the pre-built parser tables were generated from."""
    return hashlib.sha256(grammar_text().encode("utf-8")).hexdigest()


def tables_text() -> str:
    """The source of :mod:`mitlnav.spec.parser_tables`: the LALR tables of the grammar, pre-built.

    Building the LALR(1) automaton of the grammar takes a third of a second; loading these tables
    takes a few milliseconds. The module records the grammar's digest and lark's version, and
    :func:`_lark` uses it only when both match (otherwise it builds the parser from the grammar).
    Regenerate it with ``python -m mitlnav.spec.parser > mitlnav/spec/parser_tables.py`` after
    changing ``grammar/mitl.lark``; a test fails while it is stale.
    """
    from lark.grammar import Rule
    from lark.lexer import TerminalDef

    data, memo = _build().memo_serialize([TerminalDef, Rule])
    data["options"] = {k: v for k, v in data["options"].items() if k != "postlex"}  # an object, not data
    return (
        '"""LALR tables of grammar/mitl.lark, generated by ``python -m mitlnav.spec.parser``: do not edit."""\n\n'
        "from typing import Any\n\n"
        f"GRAMMAR_SHA256 = {grammar_digest()!r}\n"
        f"LARK_VERSION = {lark.__version__!r}\n"
        f"DATA: dict[str, Any] = {data!r}\n"
        f"MEMO: dict[int, Any] = {memo!r}\n"
    )


@cache
def _lark() -> Lark:
    """The parser: from the pre-built tables when they are fresh, else built from the grammar."""
    try:
        from mitlnav.spec import parser_tables as t
    except ImportError:  # pragma: no cover - a checkout without the generated module
        return _build()
    if t.LARK_VERSION != lark.__version__ or t.GRAMMAR_SHA256 != grammar_digest():
        return _build()
    loaded: Lark = Lark._load_from_dict(t.DATA, t.MEMO, postlex=_IntervalParens())  # type: ignore[no-untyped-call]
    return loaded


# ------------------------------------------------------------------------------------ diagnostics

_FORMULA_ONLY = frozenset(
    {
        "_NOT_ASCII",
        "_NOT_SYM",
        "_NOT_WORD",
        "_TRUE_WORD",
        "_TRUE_SYM",
        "_FALSE_WORD",
        "_FALSE_SYM",
        "_EVENTUALLY_ASCII",
        "_ALWAYS_ASCII",
    }
)
_BINARY = {  # token type -> the spelling used in messages
    "_AND_ASCII": "&",
    "_OR_ASCII": "|",
    "_IMPLIES_ASCII": "->",
    "_UNTIL_ASCII": "U",
}
_ARITH = frozenset({"PLUS", "MINUS", "STAR", "SLASH"})
_PUNCT = {"COMMA": "','", "EQUAL": "'='", "RPAR": "')'", "RSQB": "']'"}
_UNTIL_TOKENS = frozenset({"_UNTIL_ASCII", "_UNTIL_WORD"})

# Common mistakes worth a word of their own: (text at the error, reason, hint).
_MISTAKES = (
    ("<->", "unknown operator '<->'", "there is no equivalence operator; write (a -> b) & (b -> a)"),
    ("<=>", "unknown operator '<=>'", "there is no equivalence operator; write (a -> b) & (b -> a)"),
    ("=>", "unknown operator '=>'", "implication is written '->', '→' or 'implies'"),
    ("~", "unknown operator '~'", "negation is written '!', '¬' or 'not'"),
    ("^", "unknown operator '^'", "conjunction is written '&', '&&', '∧' or 'and'"),
    ("==", "unknown operator '=='", "'=' is only used in 'let NAME = expr'"),
)


def _join(words: list[str]) -> str:
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " or " + words[-1]


def _expected_words(expected: set[str]) -> str:
    """Translate a set of lark terminal names into words: 'an interval, a formula or ')''."""
    words: list[str] = []
    if expected & {"LSQB", "ITV_LPAR"}:
        words.append("an interval")
    if expected & _FORMULA_ONLY:
        words.append("a formula")
        if "_LET" in expected:
            words.append("a 'let' definition")
    elif "NUMBER" in expected:
        words.append("a number, a constant or 'inf'" if "_INF_WORD" in expected else "a number or a constant")
    elif "NAME" in expected:
        words.append("a name")
    ops = [spelling for tok, spelling in _BINARY.items() if tok in expected]
    if ops:
        words.append("an operator (" + " ".join(ops) + ")")
    if expected & _ARITH - {"MINUS"} or "MINUS" in expected and "NUMBER" not in expected:
        words.append("an arithmetic operator (+ - * /)")
    if "COMMA" in expected:
        words.append(_PUNCT["COMMA"])
    if "EQUAL" in expected:
        words.append(_PUNCT["EQUAL"])
    words.extend(_PUNCT[t] for t in ("RSQB", "RPAR") if t in expected)
    if "$END" in expected:
        words.append("the end of the spec")
    return _join(words) if words else "something else"


def _accepted(e: UnexpectedToken) -> set[str]:
    """The terminals really acceptable where ``e`` happened.

    ``e.expected`` is the LALR state's lookahead set, which merges every context the state occurs in
    (after ``[0`` it would offer a formula, because ``let a = 0`` may be followed by one);
    ``accepts()`` replays the reductions on a copy of the parser stack and keeps only real options.
    """
    ip = e.interactive_parser
    if ip is None:  # pragma: no cover - lark always sets it for LALR errors
        return set(e.expected)
    try:
        return set(ip.accepts())  # type: ignore[no-untyped-call]
    except UnexpectedInput:  # pragma: no cover - defensive: fall back to the state's set
        return set(e.expected)


def _describe(tok: Token) -> str:
    if tok.type == "$END":
        return "end of spec"
    if tok.type == "NAME":
        return f"name '{tok}'"
    if tok.type == "NUMBER":
        return f"number {tok}"
    if str(tok) in KEYWORDS:
        return f"keyword '{tok}'"
    return f"'{tok}'"


def _tok_span(tok: Token) -> Span:
    return Span(tok.start_pos or 0, tok.end_pos or 0, tok.line or 1, tok.column or 1)


def _span(tree: Tree[Token]) -> Span:
    m = tree.meta
    return Span(m.start_pos, m.end_pos, m.line, m.column)


def _last_token_end(text: str) -> tuple[int, int, int]:
    """Offset, line and column just past the last token (comments and blank lines skipped)."""
    last: Token | None = None
    try:
        for tok in _lark().lex(text):
            last = tok
    except UnexpectedInput:  # pragma: no cover - only called on text that lexed
        pass
    if last is None:
        return 0, 1, 1
    return last.end_pos or 0, last.end_line or 1, last.end_column or 1


class _Reporter:
    """Builds :class:`SpecSyntaxError` values that point into one source."""

    def __init__(self, text: str, source_name: str) -> None:
        self.text = text
        self.source = Source(text, source_name)

    def fail(self, reason: str, span: Span, hint: str | None = None) -> NoReturn:
        raise SpecSyntaxError(
            reason, source=self.source, span=span, line=span.line, column=span.column, hint=hint
        ) from None  # the lark exception is an implementation detail, never chained

    def from_lark(self, e: UnexpectedInput) -> NoReturn:
        if isinstance(e, UnexpectedCharacters):
            self._unknown(e.pos_in_stream or 0, e.line, e.column)
        if isinstance(e, UnexpectedToken):
            self._unexpected_token(e.token, _accepted(e))
        if isinstance(e, UnexpectedEOF):  # pragma: no cover - LALR reports the end as a $END token
            self._unexpected_token(Token("$END", ""), set(e.expected))
        self.fail("syntax error", Span(0, 0, e.line or 1, e.column or 1))  # pragma: no cover

    def _unknown(self, pos: int, line: int, column: int) -> NoReturn:
        rest = self.text[pos:]
        for spelling, reason, hint in _MISTAKES:
            if rest.startswith(spelling):
                self.fail(reason, Span(pos, pos + len(spelling), line, column), hint)
        char = rest[:1]
        self.fail(
            f"unknown character {char!r}",
            Span(pos, pos + 1, line, column),
            "operators are ! & | -> U F G (or ¬ ∧ ∨ → ◇ □, or not and or implies eventually always until)",
        )

    def _unexpected_token(self, tok: Token, expected: set[str]) -> NoReturn:
        if tok.type == "$END":
            pos, line, column = _last_token_end(self.text)
            if pos == 0:
                self.fail("empty spec: expected a formula", Span(0, 0, 1, 1))
            self.fail(
                f"unexpected end of spec; expected {_expected_words(expected)}", Span(pos, pos, line, column)
            )
        span = _tok_span(tok)
        pos = span.start
        for spelling, reason, hint in _MISTAKES:
            if self.text.startswith(spelling, pos):
                self.fail(reason, Span(pos, pos + len(spelling), span.line, span.column), hint)
        what = _describe(tok)
        wanted = _expected_words(expected)
        if tok.type == "BOX_AFTER_OP":
            self.fail(
                "'[]' right after a temporal operator: an empty interval, or 'always'?",
                span,
                "omit the brackets for the interval [0, inf); write 'F G p' for eventually-always",
            )
        if tok.type == "_LET" and "$END" in expected:
            self.fail("'let' after the formula", span, "'let' definitions must come before the formula")
        if tok.type in {"_INF_WORD", "_INF_SYM"}:
            self.fail(f"unexpected {what}; expected {wanted}", span, "only an upper bound can be infinite")
        if str(tok) in KEYWORDS and "NAME" in expected and tok.type not in expected:
            self.fail(
                f"unexpected {what}; expected {wanted}",
                span,
                f"'{tok}' is a keyword and cannot be used as a name",
            )
        if tok.type in _UNTIL_TOKENS and expected & {"$END", "RPAR"} and tok.type not in expected:
            self.fail(
                f"unexpected {what}; expected {wanted}",
                span,
                "U is not associative: add parentheses, as in (a U b) U c or a U (b U c)",
            )
        if "$END" in expected and (tok.type in {"NAME", "LPAR"} or tok.type in _FORMULA_ONLY):
            before = re.search(r"([A-Za-z_][A-Za-z0-9_]*)\s*$", self.text[:pos])
            if before and len(before[1]) > 1 and set(before[1]) <= {"F", "G"}:
                hint = f"'{before[1]}' is one name; write '{' '.join(before[1])}'"
            else:
                hint = "a spec holds one formula: join formulas with '&'"
            self.fail(f"unexpected {what} after a complete formula; expected {wanted}", span, hint)
        self.fail(f"unexpected {what}; expected {wanted}", span)


# ------------------------------------------------------------------------------------ tree -> AST


_Node = Tree[Token]  # lark's parse tree: rule nodes whose leaves are tokens


def _sub(node: _Node, i: int) -> _Node:
    child = node.children[i]
    assert isinstance(child, Tree)
    return child


def _tok(node: _Node, i: int) -> Token:
    child = node.children[i]
    assert isinstance(child, Token)
    return child


def _subs(node: _Node) -> list[_Node]:
    return [_sub(node, i) for i in range(len(node.children))]


_UNBOUNDED = Interval(0.0, math.inf, True, False)


class _Builder:
    """Walks lark's parse tree once: evaluates ``let`` constants in order, then builds the AST."""

    def __init__(self, report: _Reporter) -> None:
        self.report = report
        self.constants: dict[str, tuple[float, Token]] = {}
        self.later: dict[str, Token] = {}  # every constant's first definition (for "used before")
        self.defining: str | None = None  # the constant whose definition is being evaluated

    # ---- spec

    def spec(self, tree: _Node) -> Formula:
        *definitions, formula = _subs(tree)
        for d in definitions:
            self.later.setdefault(str(_tok(d, 0)), _tok(d, 0))
        for d in definitions:
            self.define(d)
        return self.formula(formula)

    def define(self, tree: _Node) -> None:
        name = _tok(tree, 0)
        if name in self.constants:
            first = self.constants[name][1]
            self.report.fail(f"constant '{name}' is already defined on line {first.line}", _tok_span(name))
        self.defining = str(name)
        value = self.expr(_sub(tree, 1))
        self.defining = None
        self.constants[str(name)] = (value, name)

    # ---- formulas

    def formula(self, node: _Node) -> Formula:
        kind, span = node.data, _span(node)
        if kind == "prop":
            name = _tok(node, 0)
            if name in self.later:
                self.report.fail(
                    f"'{name}' is a constant (defined on line {self.later[name].line}), not a proposition",
                    _tok_span(name),
                    "constants can only be used in interval bounds",
                )
            return Prop(str(name), span=span)
        if kind == "true":
            return Const(True, span=span)
        if kind == "false":
            return Const(False, span=span)
        ch = _subs(node)
        if kind == "not_":
            return Not(self.formula(ch[0]), span=span)
        if kind == "and_":
            return And(tuple(self.formula(c) for c in ch), span=span)
        if kind == "or_":
            return Or(tuple(self.formula(c) for c in ch), span=span)
        if kind == "implies":
            return Implies(self.formula(ch[0]), self.formula(ch[1]), span=span)
        if kind in ("eventually", "always"):
            itv = self.interval(ch[0]) if len(ch) == 2 else _UNBOUNDED
            arg = self.formula(ch[-1])
            return Eventually(itv, arg, span=span) if kind == "eventually" else Always(itv, arg, span=span)
        if kind == "until":
            itv = self.interval(ch[1]) if len(ch) == 3 else _UNBOUNDED
            return Until(self.formula(ch[0]), itv, self.formula(ch[-1]), span=span)
        raise AssertionError(f"unknown parse-tree node {kind!r}")  # pragma: no cover

    # ---- intervals

    def interval(self, tree: _Node) -> Interval:
        lo_end, lo_expr, hi_expr, hi_end = _subs(tree)
        span = _span(tree)
        lo_closed = _tok(lo_end, 0).type == "LSQB"
        hi_closed = _tok(hi_end, 0).type == "RSQB"
        lo = self.bound(lo_expr, "lower")
        if hi_expr.data == "inf":
            if hi_closed:
                self.report.fail(
                    "an infinite upper bound cannot be closed",
                    _span(hi_end),
                    "write ')' after inf, as in [a, inf)",
                )
            hi = math.inf
        else:
            hi = self.bound(hi_expr, "upper")
        lb, rb = "[" if lo_closed else "(", "]" if hi_closed else ")"
        shown = f"{lb}{number_text(lo)}, {number_text(hi) if math.isfinite(hi) else 'inf'}{rb}"
        if hi == lo:
            if lo_closed and hi_closed:
                self.report.fail(
                    f"punctual interval {shown} is not allowed (MITL, paper Remark 3)",
                    span,
                    "an interval needs a lower bound strictly below its upper bound",
                )
            self.report.fail(f"empty interval {shown}", span, "the lower bound must be below the upper bound")
        if hi < lo:
            self.report.fail(f"reversed interval {shown}: the lower bound exceeds the upper bound", span)
        return Interval(
            lo, hi, lo_closed, hi_closed, lo_text=self.bound_text(lo_expr), hi_text=self.bound_text(hi_expr)
        )

    def bound(self, node: _Node, which: str) -> float:
        value = self.expr(node)
        if value < 0:
            self.report.fail(
                f"negative {which} bound {number_text(value)}; time bounds must be >= 0", _span(node)
            )
        if not math.isfinite(value):
            self.report.fail(
                f"{which} bound is too large to be a number", _span(node), "write 'inf' for no upper bound"
            )
        return value

    def bound_text(self, node: _Node) -> str | None:
        """The bound as written, when it is more than a number literal (e.g. ``te + tb``)."""
        if node.data in ("num", "inf"):
            return None
        span = _span(node)
        return self.report.text[span.start : span.end].strip()

    # ---- arithmetic over constants

    def expr(self, node: _Node) -> float:
        kind = node.data
        if kind == "num":
            return float(_tok(node, 0))
        if kind == "ref":
            return self.ref(_tok(node, 0))
        if kind == "neg":
            return -self.expr(_sub(node, 0))
        x, y = self.expr(_sub(node, 0)), self.expr(_sub(node, 1))
        if kind == "add":
            return x + y
        if kind == "sub":
            return x - y
        if kind == "mul":
            return x * y
        if kind == "div":
            if y == 0:
                self.report.fail("division by zero", _span(_sub(node, 1)))
            return x / y
        raise AssertionError(f"unknown expression node {kind!r}")  # pragma: no cover

    def ref(self, name: Token) -> float:
        if name in self.constants:
            return self.constants[name][0]
        span = _tok_span(name)
        if name == self.defining:
            self.report.fail(f"constant '{name}' is used in its own definition", span)
        if name in self.later:
            self.report.fail(
                f"constant '{name}' is used before its definition on line {self.later[name].line}",
                span,
                "move the 'let' line up: a constant may only use constants defined above it",
            )
        close = difflib.get_close_matches(str(name), list(self.constants), n=3, cutoff=0.5)
        hint = f"did you mean {_join([repr(c) for c in close])}?" if close else None
        if not self.constants:
            hint = "define it first with 'let NAME = value'"
        self.report.fail(f"undefined constant '{name}'", span, hint)


def parse(text: str, source_name: str = "<string>") -> Formula:
    """Parse a spec (``let`` definitions, then one formula) into the surface AST.

    Parameters
    ----------
    text : str
        The spec's source text.
    source_name : str
        What error messages call the source (a path, or ``<string>``).

    Returns
    -------
    Formula
        The AST of :mod:`mitlnav.spec.syntax`, every node with its source span; nothing desugared,
        constants evaluated into the intervals.

    Raises
    ------
    SpecSyntaxError
        With line, column, a caret under the offending token and what was expected.

    Examples
    --------
    >>> parse("F[0, 5] goal & G !obstacle")  # doctest: +NORMALIZE_WHITESPACE
    And(args=(Eventually(interval=Interval(lo=0.0, hi=5.0, lo_closed=True, hi_closed=True),
        arg=Prop(name='goal')), Always(interval=Interval(lo=0.0, hi=inf, lo_closed=True, hi_closed=False),
        arg=Not(arg=Prop(name='obstacle')))))
    >>> parse("let t = 2\\nF(0, t + 1] p").interval
    Interval(lo=0.0, hi=3.0, lo_closed=False, hi_closed=True)
    """
    report = _Reporter(text, source_name)
    try:
        tree = _lark().parse(text)
    except UnexpectedInput as e:
        report.from_lark(e)
    _check_nesting(tree, report)
    return _Builder(report).spec(tree)


#: The deepest nesting of operators a spec may use (formula operators and arithmetic, parentheses free).
#: Every later stage (passes, decomposition, monitor) accepts formulas this deep; ``tests`` check it.
MAX_NESTING = 100

_NESTING_KINDS = frozenset(
    {"not_", "and_", "or_", "implies", "eventually", "always", "until", "neg", "add", "sub", "mul", "div"}
)


def _check_nesting(tree: Tree[Token], report: _Reporter) -> None:
    """Refuse a parse tree nested deeper than :data:`MAX_NESTING` operators (an explicit stack, no recursion)."""
    stack: list[tuple[Tree[Token], int]] = [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        if node.data in _NESTING_KINDS:
            depth += 1
            if depth > MAX_NESTING:
                span = _span(node)
                report.fail(
                    f"nested deeper than {MAX_NESTING} operators",
                    Span(span.start, span.start + 1, span.line, span.column),
                    "split the formula into conjuncts, or name parts of an arithmetic bound with 'let'",
                )
        stack.extend((c, depth) for c in node.children if isinstance(c, Tree))


if __name__ == "__main__":  # pragma: no cover - the generator of parser_tables.py
    print(tables_text(), end="")
