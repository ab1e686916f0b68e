"""Event-anchored time bounds: ``τᵢ + offset`` (paper Section IV, Remark 4).

Responsibility: the value :class:`At` that the decomposition, the scheduler, the automaton and
the simulator use for every window end that may depend on an event time only known during the
run, with its symbolic text (``"τ1+ta"``) for reports.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field

from mitlnav.mitl.printer import number_text as printer_number_text

__all__ = ["At", "ZERO", "number_text", "tau_text"]


def number_text(v: float) -> str:
    """Shortest exact text of a bound, ``∞`` for infinity: ``3``, ``0.5``, ``∞``."""
    return "∞" if math.isinf(v) else printer_number_text(v)


def tau_text(event: str) -> str:
    """``"tau1"`` → ``"τ1"``."""
    return "τ" + event[3:] if event.startswith("tau") else event


@dataclass(frozen=True, slots=True)
class At:
    """A time bound ``event + offset``; ``event=None`` means absolute time.

    ``text`` is the offset as the user wrote it (``"te"``, ``"tu−ta"``), ``None`` for a number.
    It takes no part in equality.
    """

    offset: float
    event: str | None = None
    text: str | None = field(default=None, compare=False)

    def resolve(self, events: Mapping[str, float]) -> float:
        """The absolute time, given the realised event times (KeyError if the event has not occurred)."""
        return self.offset + (events[self.event] if self.event is not None else 0.0)

    def shifted(self, delta: float, delta_text: str | None = None, *, minus: bool = False) -> At:
        """``self ± delta`` with the symbolic text kept in step (``te + tb`` − ``tb`` → ``te``)."""
        sign = -1.0 if minus else 1.0
        off = self.offset + sign * delta
        if self.text is None and delta_text is None:
            return At(off, self.event, None)
        a = _linear(self.text if self.text is not None else number_text(self.offset))
        b = _linear(delta_text if delta_text is not None else number_text(delta))
        if a is not None and b is not None:
            text = _linear_text(_combine(a, b, sign))
        else:
            left = self.text if self.text is not None else number_text(self.offset)
            right = delta_text if delta_text is not None else number_text(delta)
            text = f"{left}{'−' if minus else '+'}({right})" if minus else f"{left}+{right}"
        return At(off, self.event, text)

    @property
    def is_infinite(self) -> bool:
        return math.isinf(self.offset)

    def __str__(self) -> str:
        off = self.text if self.text is not None else number_text(self.offset)
        if self.event is None:
            return off
        if self.offset == 0 and (self.text is None or self.text == "0"):
            return tau_text(self.event)
        return f"{tau_text(self.event)}+{off}"

    def numeric(self) -> str:
        """Like ``str`` but with the offset as a number (``τ1+3``)."""
        off = number_text(self.offset)
        if self.event is None:
            return off
        return tau_text(self.event) if self.offset == 0 else f"{tau_text(self.event)}+{off}"


ZERO = At(0.0)


_TERM = re.compile(r"\s*([+\-−]?)\s*(?:(\d+(?:\.\d*)?(?:[eE][+-]?\d+)?)|([A-Za-z_][A-Za-z0-9_]*))\s*")


def _linear(text: str) -> list[tuple[str, float]] | None:
    """Parse ``"te + tb − 2"`` into ``[("te", 1), ("tb", 1), ("", -2)]``; ``None`` if not a plain sum."""
    terms: list[tuple[str, float]] = []
    pos = 0
    first = True
    while pos < len(text):
        m = _TERM.match(text, pos)
        if not m or m.end() == pos or (not first and not m.group(1)):
            return None
        sign = -1.0 if m.group(1) in ("-", "−") else 1.0
        if m.group(2) is not None:
            terms.append(("", sign * float(m.group(2))))
        else:
            terms.append((m.group(3), sign))
        pos = m.end()
        first = False
    return terms


def _combine(a: list[tuple[str, float]], b: list[tuple[str, float]], sign: float) -> list[tuple[str, float]]:
    coef: dict[str, float] = {}
    for name, c in a + [(n, sign * c) for n, c in b]:
        coef[name] = coef.get(name, 0.0) + c
    return [(n, c) for n, c in coef.items() if c != 0]


def _linear_text(terms: list[tuple[str, float]]) -> str:
    names = [(n, c) for n, c in terms if n]
    const = sum(c for n, c in terms if not n)
    parts: list[str] = []
    for n, c in names + ([("", const)] if const or not names else []):
        mag = abs(c)
        body = number_text(mag) if not n else (n if mag == 1 else f"{number_text(mag)}*{n}")
        if not parts:
            parts.append(("−" if c < 0 else "") + body)
        else:
            parts.append(("−" if c < 0 else "+") + body)
    return "".join(parts)
