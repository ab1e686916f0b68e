"""The report of a simulated run: the mode timeline, the outcome and the verdict, as text or as JSON.

Responsibility: ``Run, Verdict → str`` (what ``mitlnav simulate`` prints) and ``→ dict`` (what
``mitlnav simulate --json`` prints). The run is the hybrid automaton's execution (paper Def. 4, Fig. 4):
one line per mode stay, with the event time τ that ended a reach mode; the verdict is the check of the
*original* formula on the trajectory. Non-finite numbers become the strings ``"inf"`` / ``"-inf"`` in JSON.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from mitlnav.errors import fold_repeats

if TYPE_CHECKING:  # the run's type lives with scipy in control.simulate; only its fields are read here
    from mitlnav.check.verdict import Verdict
    from mitlnav.control.run import Run

__all__ = ["json_number", "run_json", "run_text"]


def json_number(v: float) -> float | str:
    """``v`` when finite, else ``"inf"`` / ``"-inf"`` (JSON has no infinities)."""
    return v if math.isfinite(v) else ("inf" if v > 0 else "-inf")


def run_json(run: Run, verdict: Verdict, warnings: tuple[str, ...] = ()) -> dict[str, Any]:
    """The verdict's JSON object extended by the run: outcome, events, modes, clearance, speed, warnings.

    ``warnings`` are the plan's (preflight) warnings; the run's own notes are appended to them.
    """
    out = verdict.to_json()
    out.update(
        {
            "outcome": run.outcome,
            "reason": run.reason,
            "events": run.events,
            "modes": [
                {"name": m.name, "start": m.start, "end": m.end, "event": m.event, "exit": m.exit}
                for m in run.modes
            ],
            "min_clearance": json_number(run.min_clearance),
            "nearest_obstacle": run.nearest_obstacle,
            "peak_speed": run.peak_speed,
            "max_speed": run.max_speed,
            "margin": run.margin,
            "margin_met": verdict.robustness >= run.margin,
            "rhs_evaluations": run.rhs_evaluations,
            "warnings": fold_repeats([*warnings, *run.notes]),
            "loop": None if run.loop is None else _loop_json(run.loop),
            "legs": [
                {
                    "name": leg.name,
                    "via": list(leg.via),
                    "radius": leg.radius,
                    "deadline": json_number(leg.deadline),
                }
                for leg in run.legs
            ],
        }
    )
    return out


def _loop_json(loop: Any) -> dict[str, Any]:
    """How a sampled-data run was flown (docs/robot.md), for ``--json``."""
    return {
        "control_rate": loop.control_rate,
        "latency": loop.latency,
        "localization_noise": loop.localization_noise,
        "noise_seed": loop.noise_seed,
        "response_time": loop.response_time,
        "max_accel": loop.max_accel,
        "ticks": loop.ticks,
    }


def run_text(name: str, run: Run, verdict: Verdict) -> str:
    """The human-readable report: a header line, the mode timeline, the outcome and the verdict."""
    work = (
        f"{run.rhs_evaluations} right-hand-side evaluations" if run.loop is None else f"{run.loop.describe()}"
    )
    lines = [
        f"{name}: simulated to T = {run.trajectory.duration:g} s ({len(run.trajectory.t)} samples, "
        f"{work}, {run.wall_time:.2f} s)",
        "",
    ]
    width = max([10, *(len(m.name) for m in run.modes)])
    lines.append(f"  {'mode':<{width}}  {'start':>9}  {'end':>9}  event")
    for m in run.modes:
        ev = f"{m.event.replace('tau', 'τ')} = {run.events[m.event]:.4f}" if m.event else ""
        lines.append(f"  {m.name:<{width}}  {m.start:9.4f}  {m.end:9.4f}  {ev:<16} {m.exit}")
    if run.events:  # the guard's τ and the verdict's first entries differ by design: say so
        lines.append(
            f"  (τᵢ: when the guard fired, {run.margin:g} m inside the region; the verdict below measures the "
            "true regions, so its first entries come a little earlier)"
        )
    lines.append("")
    lines.append(f"  outcome: {run.outcome} ({run.reason})")
    cl = f"{run.min_clearance:.4g}" + (f" (to {run.nearest_obstacle})" if run.nearest_obstacle else "")
    lines.append(f"  minimum clearance to obstacles, body surface: {cl}")
    limit = f" (limit {run.max_speed:g})" if run.max_speed is not None else ""
    lines.append(f"  peak speed: {run.peak_speed:.4g}{limit}")
    met = "met" if verdict.robustness >= run.margin else "NOT met"
    lines.append(f"  margin asked: {run.margin:g}, robustness achieved: {verdict.robustness:.4g} ({met})")
    lines.append("")
    lines.append(verdict.render())
    return "\n".join(lines)
