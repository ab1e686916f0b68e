"""The verdict of many runs, fast: satisfied and robustness at t0 per trajectory, without explanations.

Responsibility: ``Formula, World → Assessor``, a callable ``Trajectory → Assessment`` that gives the
overall result of :func:`mitlnav.check.verdict.check` (the same conjuncts, the world's obstacles
added, the same three-valued combination) for the sweeps of many starts. Conjuncts of the form
``G ¬p`` over the whole trace with p a ball (every obstacle, and avoided regions) are computed in one
pass over the samples: the atom ``¬p`` has robustness ‖x − c‖ − r at the samples, linear in between
(docs/semantics.md), so its minimum over the trace is at a sample, and ``G`` holds on [t0, T] iff
that minimum is positive (the ball is closed). Every other conjunct goes to the dense-time monitor
(:func:`mitlnav.check.monitor.evaluate`). Tests check it against ``verdict.check``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from mitlnav.check.atoms import atom_signals_of, tag_task_atoms
from mitlnav.check.monitor import evaluate
from mitlnav.mitl.passes import atoms as atom_names
from mitlnav.mitl.passes import conjuncts, horizon
from mitlnav.mitl.printer import to_text
from mitlnav.mitl.syntax import UNBOUNDED, Always, Formula, Not, Prop
from mitlnav.trajectory import Trajectory
from mitlnav.world.model import World

__all__ = ["Assessment", "Assessor"]


@dataclass(frozen=True, slots=True)
class Assessment:
    """A run's verdict at t0: ``satisfied`` (None when undecided), ``robustness`` and the conjunct
    with the least robustness (``worst``, as printed, ``(world obstacle)`` for an obstacle not named
    in the formula)."""

    satisfied: bool | None
    robustness: float
    worst: str


class Assessor:
    """The verdict of trajectories against one formula in one world (prepared once, used many times)."""

    def __init__(self, phi: Formula, world: World) -> None:
        named = atom_names(phi)
        parts: list[tuple[Formula, str]] = [(c, to_text(c)) for c in conjuncts(phi)]
        parts += [
            (Always(UNBOUNDED, Not(Prop(o))), f"{to_text(Always(UNBOUNDED, Not(Prop(o))))} (world obstacle)")
            for o in world.obstacles
            if o not in named
        ]
        balls: list[tuple[str, str, tuple[float, ...], float]] = []
        rest: list[tuple[Formula, str]] = []
        for c, text in parts:
            match c:
                case Always(itv, Not(Prop(name))) if itv == UNBOUNDED and name in world.names:
                    b = world.ball(name)
                    balls.append((name, text, b.center, b.radius))
                case _:
                    rest.append((tag_task_atoms(c, world), text))
        self.world = world
        self._ball_name = [b[0] for b in balls]
        self._ball_text = [b[1] for b in balls]
        self._centres = np.array([b[2] for b in balls], dtype=float).reshape(len(balls), world.dimension)
        self._radii = np.array([b[3] for b in balls], dtype=float)
        self._rest = rest
        self._rest_horizon = [horizon(c, unbounded_safety=True) for c, _ in rest]

    def __call__(self, traj: Trajectory, minima: Mapping[str, float] | None = None) -> Assessment:
        """The verdict of ``traj`` at its first sample.

        ``minima``: the least ‖x − c‖ − r over the samples of ``traj`` for some balls, by name, when the
        caller has them (the batch engine's ``obstacle_minima``); the others are computed here.
        """
        results: list[tuple[bool | None, float, str]] = []
        t0, end = float(traj.t[0]), float(traj.t[-1])
        if self._radii.size:
            known = minima or {}
            if all(name in known for name in self._ball_name):
                cl = [known[name] for name in self._ball_name]
            else:
                x = traj.x[:, : self._centres.shape[1]]
                q = x[:, None, :] - self._centres
                cl = np.min(np.sqrt(np.sum(q * q, axis=-1)) - self._radii, axis=0).tolist()
            for text, least in zip(self._ball_text, cl, strict=True):
                results.append((least > 0.0, least, text))
        if self._rest:
            tagged = [c for c, _ in self._rest]
            atoms = atom_signals_of(tagged, traj, self.world)
            memo: dict = {}  # type: ignore[type-arg]
            for (c, text), hrz in zip(self._rest, self._rest_horizon, strict=True):
                ev = evaluate(c, atoms, (t0, end), memo)
                sat: bool | None
                if ev.decided:
                    sat = ev.pessimistic
                elif ev.finite and hrz <= end - t0:
                    sat = True
                else:
                    sat = None
                results.append((sat, ev.robustness, text))
        if any(r[0] is False for r in results):
            satisfied: bool | None = False
        elif all(r[0] is True for r in results):
            satisfied = True
        else:
            satisfied = None
        if not results:
            return Assessment(satisfied, math.inf, "")
        worst = min(results, key=lambda r: r[1])
        return Assessment(satisfied, worst[1], worst[2])
