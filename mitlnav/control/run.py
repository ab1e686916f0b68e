"""What a simulation reports: the run of one start, and how a sampled-data run was flown.

Responsibility: the immutable :class:`Run` every simulator returns (the continuous-time reference,
:mod:`mitlnav.control.simulate`, and the sampled-data loop, :mod:`mitlnav.control.sampled`) and the
:class:`Loop` settings a sampled run carries. No numerics here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from mitlnav.control.fleet import LegRun
from mitlnav.control.flows import ModeRun, Outcome
from mitlnav.trajectory import Trajectory

__all__ = ["Run", "Loop"]


@dataclass(frozen=True, slots=True)
class Loop:
    """How a sampled run was flown (reported with the run): the loop's rate (Hz), latency (s), the
    bound of the pose's error (m) and its seed, the base's response time (s) and acceleration limit
    (m/s²), and the number of ticks."""

    control_rate: float
    latency: float
    localization_noise: float
    noise_seed: int
    response_time: float
    max_accel: float | None
    ticks: int

    def describe(self) -> str:
        parts = [f"{self.control_rate:g} Hz"]
        if self.latency:
            parts.append(f"latency {self.latency:g} s")
        if self.localization_noise:
            parts.append(f"pose error ≤ {self.localization_noise:g} m (seed {self.noise_seed})")
        if self.response_time:
            parts.append(f"base lag {self.response_time:g} s")
        if self.max_accel is not None:
            parts.append(f"‖acceleration‖ ≤ {self.max_accel:g} m/s²")
        return "sampled-data loop: " + ", ".join(parts) + f"; {self.ticks} ticks"


@dataclass(frozen=True)
class Run:
    """The result of a simulation: the trajectory, the mode timeline and what the run measured.

    ``outcome`` is ``"done"`` (the plan completed), ``"violated"`` (a deadline expired, a collision,
    the funnel was left) or ``"stalled"`` (a watchdog fired); ``reason`` says which and where.
    ``margin`` and ``max_speed`` are what the world asked (the robustness to guarantee, the speed
    limit); ``legs`` the legs its routed reaches flew (docs/guidance.md); ``loop`` how a sampled-data
    run was flown (its rate, latency, pose error and base; None for the continuous-time reference). ``notes`` are what the run found on the way (e.g. a phase override that breaks eq. 9); the
    warnings before the run are :func:`mitlnav.plan.preflight.preflight`'s (``api.plan`` collects them).
    """

    trajectory: Trajectory
    modes: tuple[ModeRun, ...]
    events: dict[str, float]
    outcome: Outcome
    reason: str
    min_clearance: float
    nearest_obstacle: str | None
    peak_speed: float
    rhs_evaluations: int
    wall_time: float
    notes: tuple[str, ...] = field(default=())
    margin: float = 0.0
    max_speed: float | None = None
    legs: tuple[LegRun, ...] = ()
    loop: Loop | None = None
