"""Packaging checks that need no build: the grammar the parser loads is the checked-in one."""

from __future__ import annotations

from pathlib import Path

from mitlnav.mitl.parser import grammar_text

ROOT = Path(__file__).resolve().parent.parent


def test_loaded_grammar_is_the_checked_in_grammar():
    """docs/design.md §2: the wheel's copy or the checkout's copy, never a stale one."""
    assert grammar_text() == (ROOT / "grammar" / "mitl.lark").read_text(encoding="utf-8")
