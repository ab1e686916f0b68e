"""Checks before a run: where the paper's guarantees do not hold for a plan in a world.

Responsibility: ``HybridAutomaton, World → warnings`` (docs/design.md §4), and the δ of the
task modes that those warnings and the simulator share. Pure geometry: no integrator, so
``mitlnav compile --world`` does not load scipy.
"""

from __future__ import annotations

import math

import numpy as np

from mitlnav.plan.automaton import HybridAutomaton
from mitlnav.plan.feasibility import body_warnings, leg_speeds, refuse_infeasible
from mitlnav.world.geometry import check_mode_sets, task_delta
from mitlnav.world.inflate import aim_radius, inflated
from mitlnav.world.model import World

__all__ = ["preflight"]


def preflight(h: HybridAutomaton, world: World) -> tuple[str, ...]:
    """Warnings before a run (docs/design.md §4): per mode, the sets avoided at once and δ against r̄ (Prop. 5),
    goals in δ-shells, and a start on a ray Mᵢ of eq. (29) — all on the sets grown by the body and the
    margin, as the controllers see them — and the legs whose funnel (eq. 15) cannot respect the speed
    limit. The loader's deprecations come first.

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
    out += _funnel_speed_warnings(h, world)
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


def _funnel_speed_warnings(h: HybridAutomaton, world: World) -> list[str]:
    """Legs whose u_γ (eq. 15), even with k → 0 and ξ(0) = 0.9, starts faster than ``max_speed``.

    The peak is ½·l·√γ₀ with l from eq. (9) (slack 1 %) for the longest distance from the previous aim
    ball and the longest window (every earlier event at its earliest); above the limit the simulator
    saturates the field, and the leg's deadline is no longer guaranteed.
    """
    limit = world.robot.max_speed
    out: list[str] = []
    if limit is None:
        return out
    for name, dist, start, deadline, _ in leg_speeds(h, world):
        goal = h.mode(name).flow.attract
        if goal is None or not math.isfinite(deadline) or deadline <= start:
            continue
        r_aim = aim_radius(world, goal)
        e0 = dist + r_aim  # ‖x₀ − x_d‖ at the least, from the nearest point of the previous aim ball
        if e0 <= r_aim:
            continue
        r2 = r_aim * r_aim
        rho0 = max(e0 * e0 / 0.9, 2.0 * r2)
        lam = 1.01 * math.log((rho0 - 1e-2 * r2) / (r2 - 1e-2 * r2)) / (deadline - start)
        peak = 0.5 * lam * (rho0 - 1e-2 * r2) / rho0 * e0
        if peak > limit:
            out.append(
                f"mode {name}: u_γ (eq. 15) needs a speed of about {peak:.3g} at the start of its leg "
                f"(≥ {dist:.3g} to go in ≤ {deadline - start:.3g} s), above max_speed = {limit:g}: the field "
                "will be saturated and the deadline is not guaranteed"
            )
    return out
