"""User-facing errors and their diagnostics (file, position, caret).

Responsibility: one exception hierarchy, :class:`MitlError`, for everything a *user* can get
wrong (a spec, a world, a trajectory file) or that a run can legitimately fail at, and one
formatter that renders a diagnostic as ``file:line:col: reason`` followed by the source line
and a caret under the offending text. The CLI turns any ``MitlError`` into exit code 2; any
other exception is a bug and keeps its traceback.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from mitlnav.source import NO_SPAN, Source, Span

__all__ = [
    "MitlError",
    "SpecError",
    "SpecSyntaxError",
    "UnsupportedFormula",
    "ScheduleError",
    "WorldError",
    "TrajectoryError",
    "SimulationError",
    "FileError",
    "Source",
    "caret",
    "listing",
    "fold_repeats",
]


def caret(text: str, line: int, column: int, width: int = 1) -> str:
    """Return the 1-based ``line`` of ``text`` and a caret line under ``column``.

    >>> print(caret("F[0,5] A |", 1, 10))
      F[0,5] A |
               ^
    """
    lines = text.splitlines() or [""]
    line = min(max(line, 1), len(lines))
    src = lines[line - 1].expandtabs(1)
    column = max(column, 1)
    if len(src) > _WINDOW:  # a long line: show a window around the column, not the whole line
        first = max(0, min(column - 1 - _WINDOW // 2, len(src) - _WINDOW))
        left = "…" if first > 0 else ""
        right = "…" if first + _WINDOW < len(src) else ""
        src = left + src[first : first + _WINDOW] + right
        column = column - first + len(left)
    width = max(1, min(width, max(1, len(src) - column + 1)))
    return f"  {src}\n  {' ' * (column - 1)}{'^' * width}"


#: The widest source line a diagnostic shows; longer lines are cut around the caret.
_WINDOW = 100


def listing(names: Iterable[object], limit: int = 12) -> str:
    """``names`` joined by commas, cut after ``limit`` with a count of the rest.

    A hint names a few candidates, never all ten thousand obstacles of a world.

    >>> listing(["A", "B", "C"], limit=2)
    'A, B, … (3 in all)'
    """
    items = [str(n) for n in names]
    if len(items) <= limit:
        return ", ".join(items)
    return ", ".join(items[:limit]) + f", … ({len(items)} in all)"


_MODE = re.compile(r"\bmodes? ([A-Za-z_]+:[^\s:,]+(?:, [A-Za-z_]+:[^\s:,]+)*):")
_NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def fold_repeats(lines: Iterable[str]) -> list[str]:
    """Warnings that differ only in their mode names and numbers, said once with a count.

    A patrol of fourteen visits saturates the speed limit in fourteen reach modes; the user reads
    the first warning in full and how many more modes say the same.

    >>> fold_repeats(["mode reach:A: too fast by 2.5", "mode reach:B: too fast by 3", "done"])
    ['mode reach:A: too fast by 2.5 (the same in 1 more mode: reach:B)', 'done']
    """
    groups: dict[str, list[str]] = {}
    for line in lines:
        key = _NUMBER.sub("#", _MODE.sub("mode …:", line))
        groups.setdefault(key, []).append(line)
    out: list[str] = []
    for same in groups.values():
        if len(same) == 1:
            out.append(same[0])
            continue
        modes = [m.group(1) for m in (_MODE.search(x) for x in same[1:]) if m]
        if len(modes) == len(same) - 1:
            more = len(modes)
            out.append(
                f"{same[0]} (the same in {more} more mode{'s' if more > 1 else ''}: {listing(modes, 6)})"
            )
        else:
            out.append(f"{same[0]} (said {len(same)} times, with other numbers)")
    return out


class MitlError(Exception):
    """Base class of every error a user can cause; the CLI reports it and exits with code 2."""

    def render(self) -> str:
        """The full diagnostic, as printed after ``error:``."""
        return str(self)


class SpecError(MitlError):
    """An error located in a spec's text (syntax, unknown name, unsupported fragment, schedule)."""

    def __init__(
        self,
        reason: str,
        *,
        source: Source | None = None,
        span: Span = NO_SPAN,
        line: int | None = None,
        column: int | None = None,
        hint: str | None = None,
    ) -> None:
        self.reason = reason
        self.source = source
        self.span = span
        self.line = line if line is not None else span.line
        self.column = column if column is not None else span.column
        self.hint = hint
        super().__init__(self.render())

    def with_source(self, source: Source) -> SpecError:
        """A copy of this error that points into ``source`` (used when the text becomes known)."""
        err = type(self)(
            self.reason, source=source, span=self.span, line=self.line, column=self.column, hint=self.hint
        )
        return err

    def render(self) -> str:
        name = self.source.name if self.source else "<spec>"
        if self.line:
            head = f"{name}:{self.line}:{self.column}: {self.reason}"
        else:
            head = f"{name}: {self.reason}"
        parts = [head]
        if self.source and self.line:
            width = 1
            if self.span is not NO_SPAN and self.span.end > self.span.start:
                first_line_rest = self.source.text[self.span.start : self.span.end].split("\n", 1)[0]
                width = max(1, len(first_line_rest))
            parts.append(caret(self.source.text, self.line, self.column, width))
        if self.hint:
            parts.append(f"  hint: {self.hint}")
        return "\n".join(parts)

    def __str__(self) -> str:  # keep str() in sync when attributes change
        return self.render()


class SpecSyntaxError(SpecError):
    """The spec text does not parse, or a bound is ill-formed (punctual, reversed, undefined constant)."""


class UnsupportedFormula(SpecError):
    """A formula outside the fragment that (33) and (35) can decompose (Section IV-D)."""


class ScheduleError(SpecError):
    """The decomposed tasks cannot be scheduled: a hold longer than its window, a cycle, contradictory deadlines."""


class WorldError(MitlError):
    """An invalid world file; names the file and the key path (e.g. ``regions.A.radius``)."""

    def __init__(self, reason: str, *, path: str | None = None, key: str | None = None) -> None:
        self.reason = reason
        self.path = path
        self.key = key
        super().__init__(self.render())

    def render(self) -> str:
        where = self.path or "<world>"
        if self.key:
            return f"{where}: {self.key}: {self.reason}"
        return f"{where}: {self.reason}"

    def __str__(self) -> str:
        return self.render()


class TrajectoryError(MitlError):
    """An invalid trajectory file; names the file, the line and, where it applies, the column."""

    def __init__(self, reason: str, *, path: str | None = None, line: int | None = None) -> None:
        self.reason = reason
        self.path = path
        self.line = line
        super().__init__(self.render())

    def render(self) -> str:
        where = self.path or "<trajectory>"
        if self.line is not None:
            where = f"{where}:{self.line}"
        return f"{where}: {self.reason}"

    def __str__(self) -> str:
        return self.render()


class SimulationError(MitlError):
    """A run that cannot go on: a stall caught by a watchdog, a solver failure. Says when, where and why."""


class FileError(MitlError):
    """A file that cannot be read or written as asked: missing, too large, not text, an input given as output."""

    def __init__(self, reason: str, *, path: str) -> None:
        self.reason = reason
        self.path = path
        super().__init__(self.render())

    def render(self) -> str:
        return f"{self.path}: {self.reason}"

    def __str__(self) -> str:
        return self.render()


def __dir__() -> list[str]:
    """Only what the module exports (its ``__all__``), not the names it uses."""
    return list(__all__)
