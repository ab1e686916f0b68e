"""What planning gives: the parsed :class:`Spec` and the :class:`Plan` derived from it.

Responsibility: the values :func:`mitlnav.api.plan` returns (and :mod:`mitlnav.sweep` runs), kept
below both so that neither imports the other. Each is frozen; nothing here computes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from mitlnav.errors import Source
from mitlnav.mitl.syntax import Formula
from mitlnav.plan.automaton import HybridAutomaton
from mitlnav.plan.decompose import Decomposition
from mitlnav.plan.schedule import Schedule

if TYPE_CHECKING:
    from mitlnav.plan.guidance import Approach

__all__ = ["Spec", "Branch", "Plan"]


@dataclass(frozen=True)
class Spec:
    """A parsed spec: the formula as written (with spans) and its source text."""

    formula: Formula
    source: Source


@dataclass(frozen=True)
class Branch:
    """One alternative of a disjunction: its text, its estimated cost (``None``: not plannable), why."""

    text: str
    cost: float | None
    chosen: bool
    reason: str


@dataclass(frozen=True)
class Plan:
    """Everything ``compile`` derives from a spec: normal form, tasks, schedule and automaton.

    ``automaton`` is what the engines fly: its reach modes are routed from the robot's actual state
    when they are entered (docs/guidance.md). ``guidance`` lists the reach modes that, flown from the
    world's start, would be split into legs through via-points, and ``example`` is that automaton
    with those legs (what ``compile --world`` shows and the preflight walks; None when no reach is
    guided from the world's start); ``guidance_notes`` says, per guided mode, why and along which
    route. For a formula with
    disjunctions, ``branches`` are its bounded-DNF alternatives, the chosen one first-class in
    ``normalized``/``decomposition``/…, each with why it was (not) chosen; the verdict is still
    computed on the original formula.
    """

    spec: Spec
    normalized: Formula
    decomposition: Decomposition
    schedule: Schedule
    automaton: HybridAutomaton
    warnings: tuple[str, ...] = ()
    guidance: tuple[Approach, ...] = ()
    branches: tuple[Branch, ...] = ()
    example: HybridAutomaton | None = None

    @property
    def guidance_notes(self) -> tuple[str, ...]:
        return tuple(a.describe() for a in self.guidance)


def __dir__() -> list[str]:
    """Only what the module exports (its ``__all__``), not the names it uses."""
    return list(__all__)
