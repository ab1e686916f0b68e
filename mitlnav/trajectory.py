"""The trajectory value: samples (t, x, mode) and the realised event times τᵢ.

Responsibility: the one immutable value that flows from the simulator (or a robot's log) to the
monitor. Mode labels follow one convention, shared by the simulator, the CSV format and the
monitor's task (Q) atoms: ``"reach:A"``, ``"task:A"``, ``"wait:A"``, ``"leave:A"``, ``"done"``,
``"violated"``, optionally with a ``#k`` suffix (``"reach:A#2"``) when a region is visited more than once, and an ``@k`` suffix for
the k-th leg of a guided reach (``"reach:A@1"``, docs/guidance.md); ``""`` means unknown.
A label at sample i holds on ``[t_i, t_{i+1})``; a mode that starts at ``t_s`` and is followed by
another at ``t_e`` is *active* on the closed interval ``[t_s, t_e]`` (docs/semantics.md §2).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from mitlnav.frozen import FrozenDict
from mitlnav.labels import LABEL_FORMS, LabelKind, ModeLabel, parse_mode_label

__all__ = ["Trajectory", "LabelKind", "LABEL_FORMS", "ModeLabel", "parse_mode_label"]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A sampled trajectory of the closed loop (or a robot's log).

    Attributes
    ----------
    t : ndarray, shape (T,)
        Strictly increasing sample times, seconds.
    x : ndarray, shape (T, n)
        Positions, finite.
    mode : tuple of str, length T
        Mode label at each sample (``""`` when unknown).
    events : mapping str -> float
        Realised event times, e.g. ``{"tau1": 4.07, "tau2": 9.8}`` (paper Remark 4).
    theta : ndarray, shape (T,), or None
        The heading of a unicycle (radians), ``None`` for a point-mass robot; ``x`` is the body centre.
    origin : float
        The log's clock at ``t = 0``, in seconds: a log read from a file has its times relative to its
        first stamp, and that stamp here (reports show both, docs/logs.md); 0 for a simulated run.
    ticks : ndarray of bool, shape (T,), or None
        For a run of a sampled control loop (docs/robot.md): the samples at which a tick's command
        takes effect; ``None`` for a continuous-time run or a log.
    """

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    mode: tuple[str, ...]
    events: Mapping[str, float] = field(default_factory=dict)
    theta: NDArray[np.float64] | None = None
    origin: float = 0.0
    ticks: NDArray[np.bool_] | None = None

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        x = np.asarray(self.x, dtype=float)
        if x.ndim != 2 or t.ndim != 1 or x.shape[0] != t.shape[0]:
            raise ValueError(f"trajectory shapes disagree: t {t.shape}, x {x.shape}")
        if len(self.mode) != t.shape[0]:
            raise ValueError(f"{len(self.mode)} mode labels for {t.shape[0]} samples")
        if self.theta is not None:
            theta = np.asarray(self.theta, dtype=float)
            if theta.shape != t.shape or not np.all(np.isfinite(theta)):
                raise ValueError(f"heading shape {theta.shape} for {t.shape[0]} samples, or not finite")
            theta.setflags(write=False)
            object.__setattr__(self, "theta", theta)
        if self.ticks is not None:
            ticks = np.asarray(self.ticks, dtype=bool)
            if ticks.shape != t.shape:
                raise ValueError(f"tick flags of shape {ticks.shape} for {t.shape[0]} samples")
            ticks.setflags(write=False)
            object.__setattr__(self, "ticks", ticks)
        t.setflags(write=False)
        x.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "mode", tuple(self.mode))
        object.__setattr__(self, "events", FrozenDict(self.events))

    @property
    def dimension(self) -> int:
        """The workspace dimension n."""
        return int(self.x.shape[1])

    @property
    def duration(self) -> float:
        """``T = t[-1]``, the end of the trace (the domain is ``[t[0], T]``)."""
        return float(self.t[-1])

    def mode_runs(self) -> tuple[tuple[str, int, int], ...]:
        """Runs of equal labels as ``(mode, first, last)`` sample indices; ``last`` is the next run's
        first sample (so that consecutive runs join), or the final sample."""
        runs: list[tuple[str, int, int]] = []
        n = len(self.mode)
        start = 0
        for i in range(1, n + 1):
            if i == n or self.mode[i] != self.mode[start]:
                runs.append((self.mode[start], start, min(i, n - 1)))
                start = i
        return tuple(runs)

    def mode_spans(self) -> tuple[tuple[str, float, float], ...]:
        """Runs of equal labels as ``(mode, start, end)``; ``end`` is the next run's start (or T)."""
        return tuple((m, float(self.t[i]), float(self.t[j])) for m, i, j in self.mode_runs())


def __dir__() -> list[str]:
    """Only what the module exports (its ``__all__``), not the names it uses."""
    return list(__all__)
