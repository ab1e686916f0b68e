"""Checks before a run: where the paper's guarantees do not hold for a plan in a world.

Responsibility: ``HybridAutomaton, World → warnings`` (DESIGN.md, World files), and the δ of the
task modes that those warnings and the simulator share. Pure geometry: no integrator, so
``mitlnav compile --world`` does not load scipy.
"""

from __future__ import annotations

import math

import numpy as np

from mitlnav.automaton import HybridAutomaton
from mitlnav.world import World, check_mode_sets, mode_delta

__all__ = ["preflight", "task_delta"]


def task_delta(world: World, avoided: tuple[str, ...], goal: str) -> tuple[float, str | None]:
    """δ of eq. (29) in a task mode, and a note when it differs from the world's δ.

    Assumption 4 asks that the task keep the robot in its ball; u_β is added in task modes
    (CDC Fig. 3) only to guard against obstacles, so its δ-shells are kept off the task's ball:
    δ ≤ 0.9·(gap between the ball and the nearest avoided set). Without this the paper's task-A
    circle, which passes 0.132 from O9 and O10, is squashed toward the centre (and with δ = 10
    it is crushed onto the centre, where the circle law is singular).
    """
    delta = mode_delta(world, avoided, goal)
    ball = world.ball(goal)
    gaps = [
        math.dist(ball.center, world.ball(n).center) - world.ball(n).radius - ball.radius
        for n in avoided
        if n != goal
    ]
    gaps = [g for g in gaps if g > 0]
    if not gaps or delta <= 0.9 * min(gaps):
        return delta, None
    reduced = 0.9 * min(gaps)
    note = None
    if world.controller.delta is not None:
        note = (
            f"δ = {delta:g} reduced to {reduced:.4g} in the task mode at {goal}, so that no δ-shell "
            f"reaches {goal}'s ball and u_β cannot bend the task (Assumption 4)"
        )
    return reduced, note


def preflight(h: HybridAutomaton, world: World) -> tuple[str, ...]:
    """Warnings before a run (DESIGN.md): per mode, the sets avoided at once and δ against r̄ (Prop. 5),
    goals in δ-shells, and a start on a ray Mᵢ of eq. (29)."""
    by_text: dict[str, list[str]] = {}
    for m in h.modes():
        if m.kind not in ("reach", "task") or m.flow.goal is None:
            continue
        texts = check_mode_sets(world, m.flow.avoid, m.flow.goal)
        if m.kind == "task":
            note = task_delta(world, m.flow.avoid, m.flow.goal)[1]
            texts = [t for t in texts if not t.startswith(("δ", "the centre of goal"))] + (
                [note] if note else []
            )
        for w in texts:
            by_text.setdefault(w, []).append(m.name)
    out = [f"mode{'s' if len(ms) > 1 else ''} {', '.join(ms)}: {w}" for w, ms in by_text.items()]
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
