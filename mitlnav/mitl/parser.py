"""Spec text -> :data:`~mitlnav.mitl.syntax.Formula`: grammar loading, parsing, and syntax diagnostics.

Responsibility: turn the text of a ``*.mitl`` spec (docs/design.md §3) into the surface AST
of :mod:`mitlnav.mitl.syntax`, with a source :class:`~mitlnav.mitl.syntax.Span` on every node and nothing
desugared. ``let`` constants are evaluated here, so intervals hold plain floats (and the bound's
source text when it was not a plain number). Every problem with the text -- lark's lexer and parser
errors as well as bad bounds -- becomes one :class:`~mitlnav.errors.SpecSyntaxError` that names the
line and column, shows a caret under the offending token and says, in words, what was expected.

This is the only module that imports lark.
"""

from __future__ import annotations

import difflib
import math
import operator
import re
import threading
from collections import deque
from collections.abc import Callable, Iterator
from functools import cache
from pathlib import Path
from typing import Any, NoReturn

import lark
from lark import Lark, Token, Transformer, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from mitlnav.errors import Source, SpecSyntaxError
from mitlnav.mitl.printer import number_text
from mitlnav.mitl.syntax import (
    KEYWORDS,
    NO_SPAN,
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

__all__ = ["parse", "grammar_text", "KEYWORDS"]


def grammar_text() -> str:
    """Return the MITL grammar; packaged copy in wheels, checkout copy in editable/dev runs.

    >>> "?formula" in grammar_text()
    True
    """
    here = Path(__file__).resolve().parents[1]  # the mitlnav package
    for path in (here / "grammar" / "mitl.lark", here.parent / "grammar" / "mitl.lark"):
        if path.is_file():
            return path.read_text(encoding="utf-8")
    from importlib import resources  # a package that is not a directory (a zip)

    return (resources.files("mitlnav") / "grammar" / "mitl.lark").read_text(encoding="utf-8")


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


def _build(strict: bool = False, *, inline: bool = False) -> Lark:
    """The parser, built from the grammar (a third of a second: the LALR(1) analysis).

    ``inline``: the parser that builds the AST while it reduces (lark's ``transformer=`` for LALR:
    no parse tree; every token kept, for the spans), else the one that builds lark's parse tree
    with positions (the diagnostic path). ``strict`` checks the grammar for conflicts and
    needs lark[interegular]: only the test suite asks for it.
    """
    if inline:
        return Lark(
            grammar_text(),
            parser="lalr",
            lexer="basic",
            postlex=_IntervalParens(),
            transformer=_Reducer(),
            keep_all_tokens=True,
            maybe_placeholders=False,
        )
    return Lark(
        grammar_text(),
        parser="lalr",
        lexer="basic",
        postlex=_IntervalParens(),
        propagate_positions=True,
        maybe_placeholders=False,
        strict=strict,
    )


def tables_text() -> str:
    """The source of :mod:`mitlnav.mitl.parser_tables`: both parsers, pre-built, as ``Lark.save`` writes them.

    Building the LALR(1) automaton of the grammar takes a third of a second; ``Lark.load`` of the
    saved parser a few milliseconds. The module records the grammar's text and lark's version,
    and the parsers are loaded from it only when both match (otherwise they are built from the
    grammar). Regenerate it with ``python -m mitlnav.mitl.parser > mitlnav/mitl/parser_tables.py``
    after changing ``grammar/mitl.lark`` or upgrading lark; a test fails while it is stale.
    """
    import binascii
    import io

    def saved(inline: bool) -> str:
        buf = io.BytesIO()
        _build(inline=inline).save(buf)  # the postlex and the reducer are saved by reference to their class
        blob = binascii.b2a_base64(buf.getvalue(), newline=False).decode("ascii")
        return "".join(f'    "{blob[i : i + 100]}"\n' for i in range(0, len(blob), 100))

    return (
        '"""The parsers of grammar/mitl.lark as ``Lark.save`` writes them, generated by '
        '``python -m mitlnav.mitl.parser``: do not edit."""\n\n'
        "import binascii\n\n"
        f"LARK_VERSION = {lark.__version__!r}\n"
        f"GRAMMAR = {grammar_text()!r}\n"
        "# the parse-tree parser (diagnostics) and the inline one (the AST while it reduces)\n"
        f"TREE = binascii.a2b_base64(\n{saved(False)})\n"
        f"INLINE = binascii.a2b_base64(\n{saved(True)})\n"
    )


def _saved(which: str) -> Lark | None:
    """The parser ``which`` ("TREE" or "INLINE") from the pre-built tables, when they are fresh."""
    try:
        from mitlnav.mitl import parser_tables as t
    except ImportError:  # pragma: no cover - a checkout without the generated module
        return None
    # fresh: made by this lark from this grammar (its text compared, so no digest at start-up)
    if t.LARK_VERSION != lark.__version__ or getattr(t, "GRAMMAR", None) != grammar_text():
        return None
    import io
    import pickle

    try:
        return Lark.load(io.BytesIO(getattr(t, which)))
    except (AttributeError, ImportError, EOFError, TypeError, ValueError, pickle.UnpicklingError):
        return None  # saved with a class this module no longer has: build (a test fails meanwhile)


@cache
def _tree_parser() -> Lark:
    """The parse-tree parser (diagnostics, lexing): from the pre-built tables, else built."""
    return _saved("TREE") or _build()


@cache
def _inline_parser() -> Lark:
    """The parser that builds the AST as it reduces: from the pre-built tables, else built."""
    return _saved("INLINE") or _build(inline=True)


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
        for tok in _tree_parser().lex(text):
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


# ------------------------------------------------------------------------------------ inline AST


class _Bad(Exception):
    """Internal: the fast path met something the diagnostic path must report (never escapes :func:`parse`)."""


# The values on the LALR value stack while reducing (no parse tree is built):
#   a formula  (phi, height, box)            -- box: the node's extent including enclosing parentheses
#   a bound    (value, height, span, box, literal) -- literal: a number as written (maybe parenthesised)
#   an interval (Interval, height); a token; a list of formulas (the operands of an n-ary & or |).
# ``height`` counts the nesting operators (:data:`_NESTING_KINDS`) on the longest path down.
_Formula3 = tuple[Formula, int, Span]
_Bound5 = tuple[float, int, Span, Span, bool]
_INF_UPPER: _Bound5 = (math.inf, 0, NO_SPAN, NO_SPAN, True)


def _tspan(tok: Token) -> Span:
    return Span(tok.start_pos, tok.end_pos, tok.line, tok.column)  # type: ignore[arg-type]


def _from(first: Span, last: Span) -> Span:
    return Span(first.start, last.end, first.line, first.column)


def _from_tok(tok: Token, last: Span) -> Span:
    return Span(tok.start_pos, last.end, tok.line, tok.column)  # type: ignore[arg-type]


class _Reducer(Transformer[Token, Any]):
    """Builds the AST while the LALR parser reduces (paper Definition 2's syntax, docs/design.md §3).

    lark's ``transformer=`` for LALR: one method per grammar rule (by its alias or name) receives
    the rule's children -- tokens included (``keep_all_tokens``), so every node's span is what
    lark's ``propagate_positions`` would give its tree node: from the start of its first child to
    the end of its last, where a parenthesised child counts with its parentheses. ``let``
    constants are evaluated as their definitions are reduced (they all precede the formula, so a
    bound sees exactly the constants defined above it).

    It never reports a problem itself: anything :class:`_Builder` or :func:`_check_nesting` would
    refuse raises :class:`_Bad`, and :func:`parse` then reparses into a tree to say exactly what,
    in the same words and order as always. Valid specs -- the only ones that matter for speed --
    never build a parse tree. One instance lives in the loaded parser; :func:`_parse_inline` sets
    its text and clears its constants for each parse, under a lock.
    """

    def __init__(self) -> None:
        super().__init__()
        self.text = ""
        self.constants: dict[str, float] = {}

    # ---- spec and constants

    def start(self, c: list[Any]) -> Formula:
        phi, h, _ = c[-1]
        if h > MAX_NESTING:
            raise _Bad
        return phi  # type: ignore[no-any-return]

    def definition(self, c: list[Any]) -> None:
        name, (value, h, *_) = str(c[1]), c[3]
        if name in self.constants or h > MAX_NESTING:
            raise _Bad
        self.constants[name] = value

    def ref(self, c: list[Any]) -> _Bound5:
        tok = c[0]
        if tok not in self.constants:
            raise _Bad  # undefined, used before its definition, or in its own
        span = _tspan(tok)
        return self.constants[tok], 0, span, span, False

    # ---- formulas

    def prop(self, c: list[Any]) -> _Formula3:
        tok = c[0]
        if tok in self.constants:
            raise _Bad  # a constant used as a proposition
        span = _tspan(tok)
        return Prop(str(tok), span=span), 0, span

    def true(self, c: list[Any]) -> _Formula3:
        span = _tspan(c[0])
        return Const(True, span=span), 0, span

    def false(self, c: list[Any]) -> _Formula3:
        span = _tspan(c[0])
        return Const(False, span=span), 0, span

    def atom(self, c: list[Any]) -> _Formula3:
        """A parenthesised formula: its node, with the parentheses in its box."""
        lpar, (phi, h, _), rpar = c
        return phi, h, Span(lpar.start_pos, rpar.end_pos, lpar.line, lpar.column)

    def implies(self, c: list[Any]) -> _Formula3:
        (a, ha, ba), _, (b, hb, bb) = c
        span = _from(ba, bb)
        return Implies(a, b, span=span), 1 + max(ha, hb), span

    @staticmethod
    def _nary(node: type[Or] | type[And], c: list[Any]) -> _Formula3:
        """``a & b & c``: the operands are every other child (the operator tokens between them)."""
        args = c[0::2]
        span = _from(args[0][2], args[-1][2])
        return node(tuple(a[0] for a in args), span=span), 1 + max(a[1] for a in args), span

    def or_(self, c: list[Any]) -> _Formula3:
        return self._nary(Or, c)

    def and_(self, c: list[Any]) -> _Formula3:
        return self._nary(And, c)

    def until(self, c: list[Any]) -> _Formula3:
        """``a U b`` or ``a U[lo, hi] b`` (children: a, the keyword, [an interval,] b)."""
        if len(c) == 3:
            (a, ha, ba), _, (b, hb, bb) = c
            itv, hi = _UNBOUNDED, 0
        else:
            (a, ha, ba), _, (itv, hi), (b, hb, bb) = c
        span = _from(ba, bb)
        return Until(a, itv, b, span=span), 1 + max(ha, hi, hb), span

    def not_(self, c: list[Any]) -> _Formula3:
        tok, (a, h, box) = c
        span = _from_tok(tok, box)
        return Not(a, span=span), 1 + h, span

    @staticmethod
    def _temporal(op: type[Eventually] | type[Always], c: list[Any]) -> _Formula3:
        """``F φ`` / ``G φ`` (children: the keyword, [an interval,] the operand)."""
        if len(c) == 2:
            (tok, (a, h, box)), itv, hi = c, _UNBOUNDED, 0
        else:
            tok, (itv, hi), (a, h, box) = c
        span = _from_tok(tok, box)
        return op(itv, a, span=span), 1 + max(hi, h), span

    def eventually(self, c: list[Any]) -> _Formula3:
        return self._temporal(Eventually, c)

    def always(self, c: list[Any]) -> _Formula3:
        return self._temporal(Always, c)

    # ---- intervals

    def lo_end(self, c: list[Any]) -> Token:
        return c[0]  # type: ignore[no-any-return]

    hi_end = lo_end

    def inf(self, c: list[Any]) -> _Bound5:
        return _INF_UPPER

    def interval(self, c: list[Any]) -> tuple[Interval, int]:
        lo_tok, lo_b, _, hi_b, hi_tok = c
        lo_closed, hi_closed = lo_tok.type == "LSQB", hi_tok.type == "RSQB"
        lo, hi = lo_b[0], hi_b[0]
        if hi_b is _INF_UPPER:
            if hi_closed:
                raise _Bad  # a closed infinite end
        elif not (math.isfinite(hi) and hi >= 0):
            raise _Bad
        if not (math.isfinite(lo) and lo >= 0 and lo < hi):
            raise _Bad  # negative, too large, punctual, empty or reversed
        itv = Interval(
            lo, hi, lo_closed, hi_closed, lo_text=self.bound_text(lo_b), hi_text=self.bound_text(hi_b)
        )
        return itv, max(lo_b[1], hi_b[1])

    def bound_text(self, b: _Bound5) -> str | None:
        if b[4]:
            return None
        span = b[2]
        return self.text[span.start : span.end].strip()

    # ---- arithmetic over constants

    def num(self, c: list[Any]) -> _Bound5:
        span = _tspan(c[0])
        return float(c[0]), 0, span, span, True

    def neg(self, c: list[Any]) -> _Bound5:
        tok, (x, h, _, box, _) = c
        span = _from_tok(tok, box)
        return -x, h + 1, span, span, False

    def factor(self, c: list[Any]) -> _Bound5:
        """A parenthesised bound: its value, with the parentheses in its box."""
        lpar, (x, h, span, _, literal), rpar = c
        return x, h, span, Span(lpar.start_pos, rpar.end_pos, lpar.line, lpar.column), literal

    @staticmethod
    def _arith(op: Callable[[float, float], float], c: list[Any]) -> _Bound5:
        (x, hx, _, bx, _), _, (y, hy, _, by, _) = c
        span = _from(bx, by)
        return op(x, y), 1 + max(hx, hy), span, span, False

    def add(self, c: list[Any]) -> _Bound5:
        return self._arith(operator.add, c)

    def sub(self, c: list[Any]) -> _Bound5:
        return self._arith(operator.sub, c)

    def mul(self, c: list[Any]) -> _Bound5:
        return self._arith(operator.mul, c)

    def div(self, c: list[Any]) -> _Bound5:
        return self._arith(_divide, c)


def _divide(x: float, y: float) -> float:
    if y == 0:
        raise _Bad  # division by zero
    return x / y


_INLINE_LOCK = threading.Lock()


def _parse_inline(text: str) -> Formula:
    """Parse ``text`` straight into the AST (raises lark's errors, or :class:`_Bad`)."""
    parser = _inline_parser()
    reducer = parser.options.transformer
    assert isinstance(reducer, _Reducer)
    with _INLINE_LOCK:  # one reducer per parser: one parse at a time
        reducer.text, reducer.constants = text, {}
        try:
            result: Formula = parser.parse(text)  # type: ignore[assignment]  # the reducer's, not a tree
        finally:
            reducer.text, reducer.constants = "", {}
    return result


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
        The AST of :mod:`mitlnav.mitl.syntax`, every node with its source span; nothing desugared,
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
    try:
        return _parse_inline(text)
    except (UnexpectedInput, _Bad):  # the diagnostic path says what and where
        pass
    return _parse_tree(text, _Reporter(text, source_name))


def _parse_tree(text: str, report: _Reporter) -> Formula:
    """The diagnostic path: lark's parse tree, the nesting check, then :class:`_Builder` (raises what is wrong)."""
    try:
        tree = _tree_parser().parse(text)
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
    # through the package, so that the saved parsers refer to mitlnav.mitl.parser's classes, not __main__'s
    from mitlnav.mitl import parser as _package_module

    print(_package_module.tables_text(), end="")
