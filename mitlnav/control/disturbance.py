"""Bounded additive disturbances w(t) on the robot's velocity, ‖w(t)‖ ≤ d for all t.

Responsibility: ``Disturbance (world file) → w(t)``, a smooth function of time only, so the
integrator's error control sees a C^∞ right-hand side. The prescribed-performance law (eq. 15) is
a funnel controller: ξ̇/ξ = −2kε(ξ) + 2e·w/ρ, and ε(ξ) → ∞ as ξ → 1, so a bounded w cannot push the
error out of the funnel while k·ε(ξ)·√γ outgrows d — the robustness this module lets one measure.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from mitlnav.world.model import Disturbance

__all__ = ["SmoothRandom", "Drift", "DisturbanceRows", "disturbance_signal", "disturbance_rows"]

Array = NDArray[np.float64]

#: The random disturbance is a sum of this many sinusoids per axis.
TERMS = 6


@dataclass(frozen=True, slots=True, eq=False)
class SmoothRandom:
    """w_j(t) = Σ_k a_jk sin(ω_jk t + φ_jk), with Σ_k |a_jk| = d/√n per axis, so ‖w(t)‖ ≤ d.

    Frequencies ω ∈ [0.2, 3] rad/s, phases and the amplitudes' split drawn from ``seed``.
    """

    amplitude: Array  # (n, K)
    omega: Array  # (n, K)
    phase: Array  # (n, K)

    @classmethod
    def seeded(cls, bound: float, n: int, seed: int) -> SmoothRandom:
        rng = np.random.default_rng(seed)
        split = rng.dirichlet(np.ones(TERMS), size=n)  # rows sum to 1
        amp = split * bound / math.sqrt(n)
        omega = rng.uniform(0.2, 3.0, size=(n, TERMS))
        phase = rng.uniform(0.0, 2.0 * math.pi, size=(n, TERMS))
        return cls(amp, omega, phase)

    def __call__(self, t: float) -> Array:
        return np.asarray(np.sum(self.amplitude * np.sin(self.omega * t + self.phase), axis=-1), dtype=float)


@dataclass(frozen=True, slots=True, eq=False)
class Drift:
    """A constant drift w(t) = d·ŵ."""

    velocity: Array

    def __call__(self, t: float) -> Array:
        return self.velocity


def disturbance_signal(d: Disturbance | None, n: int) -> Callable[[float], Array] | None:
    """The signal w(t) of a world's ``simulation.disturbance`` (``None``: no disturbance, or d = 0)."""
    if d is None or d.bound == 0.0:
        return None
    if d.kind == "constant":
        if d.direction is not None:
            direction = np.asarray(d.direction, dtype=float)
        else:
            v = np.random.default_rng(d.seed).normal(size=n)
            direction = v / np.linalg.norm(v)
        return Drift(d.bound * direction)
    return SmoothRandom.seeded(d.bound, n, d.seed)


@dataclass(frozen=True, slots=True, eq=False)
class DisturbanceRows:
    """The signals w(t) of many runs at once, one per row, each from its own seed (the batch engine's).

    Row i is exactly the signal :func:`disturbance_signal` builds for the disturbance with seed
    ``seeds[i]`` (the same draws, the same sum of sinusoids), so a run's disturbance depends only on
    its seed and the time, never on the other rows, the chunk it ran in or the machine.
    """

    amplitude: Array  # (N, n, K); zero for a drift
    omega: Array  # (N, n, K)
    phase: Array  # (N, n, K)
    velocity: Array  # (N, n); zero for the random kind

    def __call__(self, rows: NDArray[np.int64], t: Array) -> Array:
        """w(t[j]) of run ``rows[j]``, shape (len(rows), n)."""
        wave = self.amplitude[rows] * np.sin(self.omega[rows] * t[:, None, None] + self.phase[rows])
        out: Array = np.sum(wave, axis=-1) + self.velocity[rows]
        return out


def disturbance_rows(d: Disturbance | None, n: int, seeds: Sequence[int]) -> DisturbanceRows | None:
    """:func:`disturbance_signal` of ``d`` with each of ``seeds`` in turn (``None``: no disturbance)."""
    if d is None or d.bound == 0.0:
        return None
    N = len(seeds)
    amp, om, ph = np.zeros((N, n, TERMS)), np.zeros((N, n, TERMS)), np.zeros((N, n, TERMS))
    vel = np.zeros((N, n))
    for i, seed in enumerate(seeds):
        w = disturbance_signal(replace(d, seed=int(seed)), n)
        if isinstance(w, SmoothRandom):
            amp[i], om[i], ph[i] = w.amplitude, w.omega, w.phase
        elif isinstance(w, Drift):
            vel[i] = w.velocity
    return DisturbanceRows(amp, om, ph, vel)
