"""Mode labels: the one naming convention for the modes of a run.

Responsibility: the label convention shared by the planner (mode names), the simulators, the CSV
format and the monitor's task (Q) atoms — ``"reach:A"``, ``"task:A"``, ``"wait:A"``, ``"leave:A"``,
``"done"``, ``"violated"``, optionally with a ``#k`` suffix for the k-th visit of a region and an
``@k`` suffix for the k-th leg of a guided reach (docs/guidance.md). Kept apart from
:mod:`mitlnav.trajectory` so that the planner names modes without importing numpy (start-up of
``mitlnav compile``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = ["LabelKind", "LABEL_FORMS", "ModeLabel", "parse_mode_label"]

LabelKind = Literal["reach", "task", "wait", "leave", "done", "violated"]
"""The kind of a mode label: the part before ``:`` (or the whole label of a terminal mode)."""

#: The label convention in words, for error messages.
LABEL_FORMS = (
    "reach:R, task:R, wait:R, leave:R, done or violated, optionally with #k for the k-th visit "
    "(reach:R@k for the k-th leg of a guided reach)"
)

_REGION_KINDS: tuple[LabelKind, ...] = ("reach", "task", "wait", "leave")
_TERMINAL_KINDS: tuple[LabelKind, ...] = ("done", "violated")


@dataclass(frozen=True, slots=True)
class ModeLabel:
    """A parsed mode name: its kind, the region it concerns (if any), the visit number and the leg
    of a guided reach (0: not a leg)."""

    kind: LabelKind
    region: str | None = None
    visit: int = 1
    leg: int = 0


def parse_mode_label(name: str) -> ModeLabel | None:
    """Parse a mode name per the convention above; ``None`` when it does not follow it.

    >>> parse_mode_label("task:A#2")
    ModeLabel(kind='task', region='A', visit=2, leg=0)
    >>> parse_mode_label("done")
    ModeLabel(kind='done', region=None, visit=1, leg=0)
    >>> parse_mode_label("reach:B@2")
    ModeLabel(kind='reach', region='B', visit=1, leg=2)
    >>> parse_mode_label("wait:A")
    ModeLabel(kind='wait', region='A', visit=1, leg=0)
    """
    for terminal in _TERMINAL_KINDS:
        if name == terminal:
            return ModeLabel(terminal)
    head, sep, rest = name.partition(":")
    kind = next((k for k in _REGION_KINDS if k == head), None)
    if not sep or kind is None or not rest:
        return None
    rest, at, leg = rest.partition("@")
    if at:
        if kind != "reach" or not leg.isdigit() or int(leg) < 1:
            return None
        label = parse_mode_label(f"{kind}:{rest}")
        return None if label is None else ModeLabel(label.kind, label.region, label.visit, int(leg))
    region, hash_, visit = rest.partition("#")
    if not region.isidentifier():
        return None
    if hash_:
        if not visit.isdigit() or int(visit) < 2:
            return None
        return ModeLabel(kind, region, int(visit))
    return ModeLabel(kind, region)
