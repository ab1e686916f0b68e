"""Checks before a run: where the paper's guarantees do not hold for a plan in a world.

Responsibility: ``HybridAutomaton, World → warnings`` (docs/design.md §4), and the δ of the
task modes that those warnings and the simulator share. Pure geometry: no integrator, so
``mitlnav compile --world`` does not load scipy.
"""

from __future__ import annotations

import math

import numpy as np

from mitlnav.plan.automaton import HybridAutomaton
from mitlnav.plan.feasibility import body_warnings, refuse_infeasible
from mitlnav.world.geometry import check_mode_sets, task_delta
from mitlnav.world.inflate import inflated
from mitlnav.world.model import World

__all__ = ["preflight"]


def preflight(h: HybridAutomaton, world: World) -> tuple[str, ...]:
    """Warnings before a run (docs/design.md §4): per mode, the sets avoided at once and δ against r̄ (Prop. 5),
    goals in δ-shells, and a start on a ray Mᵢ of eq. (29) — all on the sets grown by the body and the
    margin, as the controllers see them. The loader's deprecations come first. (Legs whose funnel,
    eq. 15, cannot be flown under the speed limit are refused, not warned about.)

    Raises
    ------
    WorldError
        When the world is refused (:func:`~mitlnav.plan.feasibility.refuse_infeasible`).
    """
    refuse_infeasible(h, world)
    grown = inflated(world)
    by_text: dict[str, list[str]] = {}
    for m in h.modes():
        if m.kind not in ("reach", "task") or m.flow.goal is None:
            continue
        texts = check_mode_sets(grown, m.flow.avoid, m.flow.goal)
        if m.kind == "task":
            note = task_delta(grown, m.flow.avoid, m.flow.goal)[1]
            texts = [t for t in texts if not t.startswith(("δ", "the centre of goal"))] + (
                [note] if note else []
            )
        for w in texts:
            by_text.setdefault(w, []).append(m.name)
    out = list(world.notes) + body_warnings(world)
    out += [f"mode{'s' if len(ms) > 1 else ''} {', '.join(ms)}: {w}" for w, ms in by_text.items()]
    first = h.mode(h.initial)
    if first.kind == "reach" and first.flow.goal is not None:
        x0 = np.asarray(world.start, dtype=float)
        xd = np.asarray(world.ball(first.flow.goal).center, dtype=float)
        for name in first.flow.avoid:
            p = np.asarray(world.ball(name).center, dtype=float)
            u, w = x0 - p, p - xd
            if np.linalg.norm(u) == 0 or np.linalg.norm(w) == 0:
                continue
            cos = float(u @ w / (np.linalg.norm(u) * np.linalg.norm(w)))
            angle = math.degrees(math.acos(max(-1.0, min(1.0, cos))))
            if angle < 1.0:
                out.append(
                    f"the start {list(world.start)} lies {angle:.3g}° from the ray M of {name} behind it as seen "
                    f"from goal {first.flow.goal} (eq. 29): only the ⊥ term repels there, expect a close pass"
                )
    return tuple(out)
