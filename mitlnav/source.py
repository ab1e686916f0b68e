"""Positions in the text the user wrote: spans in a spec, and the source a diagnostic points into.

Responsibility: the two small values that the syntax tree and the diagnostics share, at the
bottom of the package so that both can use them.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Span", "NO_SPAN", "Source"]


@dataclass(frozen=True, slots=True)
class Span:
    """A region of the source text: offsets ``[start, end)`` and the 1-based line and column of start."""

    start: int
    end: int
    line: int
    column: int


NO_SPAN = Span(0, 0, 0, 0)


@dataclass(frozen=True, slots=True)
class Source:
    """The text a diagnostic points into, and the name to show for it (a path or ``<string>``)."""

    text: str
    name: str = "<string>"
