"""Atom robustness signals from a world and a trajectory, and the task (Q) occurrences of a formula.

Responsibility: decide which occurrence of a name means what (region P atom, task Q atom, obstacle)
and build its robustness :class:`~mitlnav.check.signals.Signal`. Input: formula, :class:`Trajectory`,
:class:`World`; output: the formula with task occurrences renamed ``"A^q"`` and a dict name -> Signal.

* Region and obstacle atoms (paper Def. 5, eq. 2): ``ρ = r − ‖x − c‖`` (positive inside), computed at
  the samples and interpolated linearly in time (docs/semantics.md §1; the Breach convention).
* Task atoms (Def. 6): an occurrence of a region that has a task, in positive polarity (after
  ``normalize``: not under ``¬``, not in the left side of ``→``, not inside a negated Until) and under at
  least one ``G`` (``□``, or ``◇`` under an odd number of negations). It holds where the region does
  *and* the task's mode ``task:A`` (any visit) is active. A label at sample i holds on ``[t_i, t_{i+1})``
  and a run from ``t_s`` followed by another at ``t_e`` is active on the closed ``[t_s, t_e]``; its
  robustness is the region's there and ``-inf`` elsewhere. On a trajectory without mode labels (all
  empty) tasks cannot be observed and a task atom reduces to its region atom.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import assert_never

import numpy as np

from mitlnav.check.signals import Signal, from_samples
from mitlnav.errors import SpecError, TrajectoryError
from mitlnav.spec.passes import atoms as atom_names
from mitlnav.spec.syntax import Always, And, Const, Eventually, Formula, Implies, Not, Or, Prop, Until
from mitlnav.trajectory import Trajectory, parse_mode_label
from mitlnav.world.model import World

__all__ = [
    "TASK_SUFFIX",
    "tag_task_atoms",
    "task_occurrences",
    "base_name",
    "ball_robustness",
    "atom_signals",
    "atom_signals_of",
]

TASK_SUFFIX = "^q"
"""Suffix of a renamed task occurrence; ``^`` cannot appear in a spec's names."""


def base_name(name: str) -> str:
    """``"A^q"`` -> ``"A"``; other names unchanged."""
    return name[: -len(TASK_SUFFIX)] if name.endswith(TASK_SUFFIX) else name


def tag_task_atoms(phi: Formula, world: World) -> Formula:
    """Rename every task (Q) occurrence ``A`` of ``phi`` to ``A^q`` (spans kept); see the module docstring.

    Polarity is tracked on the original formula, so the result is the same as tagging ``normalize(phi)``:
    ``¬`` and the left side of ``→`` flip it, a ``◇`` in negative position becomes a ``□``, and a negated
    Until (which has no dual in the fragment and keeps its ``¬``) puts everything inside it under ``¬``.
    """

    def rec(f: Formula, positive: bool, under_g: bool, blocked: bool) -> Formula:
        match f:
            case Prop(name):
                region = world.regions.get(name)
                if region is not None and region.task is not None and positive and under_g and not blocked:
                    return replace(f, name=name + TASK_SUFFIX)
                return f
            case Const():
                return f
            case Not(arg):
                return replace(f, arg=rec(arg, not positive, under_g, blocked))
            case And(args) | Or(args):
                return replace(f, args=tuple(rec(a, positive, under_g, blocked) for a in args))
            case Implies(lhs, rhs):
                return replace(
                    f, lhs=rec(lhs, not positive, under_g, blocked), rhs=rec(rhs, positive, under_g, blocked)
                )
            case Always(_, arg):
                return replace(f, arg=rec(arg, positive, under_g or positive, blocked))
            case Eventually(_, arg):
                return replace(f, arg=rec(arg, positive, under_g or not positive, blocked))
            case Until(lhs, _, rhs):
                b = blocked or not positive
                return replace(f, lhs=rec(lhs, positive, under_g, b), rhs=rec(rhs, positive, under_g, b))
        assert_never(f)

    return rec(phi, True, False, False)


def task_occurrences(phi: Formula, world: World) -> frozenset[str]:
    """The region names that occur as task (Q) atoms somewhere in ``phi``."""
    return frozenset(base_name(n) for n in atom_names(tag_task_atoms(phi, world)) if n.endswith(TASK_SUFFIX))


def ball_robustness(traj: Trajectory, center: tuple[float, ...], radius: float) -> np.ndarray:
    """``r − ‖x_i − c‖`` at every sample, shape (T,) (positive inside the closed ball)."""
    c = np.asarray(center, dtype=float)
    x = traj.x
    if x.shape[1] == 2 and c.shape == (2,):
        # the planar case column by column: dx² + dy², the same floats as the row-wise einsum below
        # (two products and one sum; tested equal) without the (T, 2) temporary
        dx = x[:, 0] - c[0]
        dy = x[:, 1] - c[1]
        dx *= dx
        dy *= dy
        dx += dy
        np.sqrt(dx, out=dx)
        return np.subtract(radius, dx, out=dx)
    d = x - c
    return radius - np.sqrt(np.einsum("ij,ij->i", d, d))


def _ball_robustness_reference(traj: Trajectory, center: tuple[float, ...], radius: float) -> np.ndarray:
    """:func:`ball_robustness` in one row-wise formula (the reference of the planar fast path)."""
    d = traj.x - np.asarray(center, dtype=float)
    return radius - np.sqrt(np.einsum("ij,ij->i", d, d))


class _Runs:
    """The runs of equal mode labels of a trajectory, found once and shared by its task atoms."""

    def __init__(self, traj: Trajectory) -> None:
        labels = np.asarray(traj.mode, dtype=object)
        self.starts = np.concatenate(([0], np.flatnonzero(labels[1:] != labels[:-1]) + 1))
        self.lengths = np.diff(np.append(self.starts, labels.shape[0]))
        self.parsed = [parse_mode_label(m) if m else None for m in labels[self.starts].tolist()]


def _task_active(traj: Trajectory, region: str, runs: _Runs | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Activity of ``task:region`` at the samples (closed runs) and on the open segments between them."""
    runs = _Runs(traj) if runs is None else runs
    flags = [lab is not None and lab.kind == "task" and lab.region == region for lab in runs.parsed]
    is_task = np.repeat(np.array(flags, dtype=bool), runs.lengths)
    seg = is_task[:-1]
    pts = is_task.copy()
    pts[1:] |= is_task[:-1]  # a run is active up to and including the next run's first sample
    return pts, seg


def atom_signals(phi: Formula, traj: Trajectory, world: World) -> dict[str, Signal]:
    """Robustness signals for every atom name of ``phi`` (task occurrences already renamed ``A^q``).

    Raises
    ------
    SpecError
        A name that is neither a region nor an obstacle of the world (with the atom's span).
    TrajectoryError
        A trajectory whose dimension differs from the world's.
    """
    return atom_signals_of((phi,), traj, world)


def atom_signals_of(formulas: Sequence[Formula], traj: Trajectory, world: World) -> dict[str, Signal]:
    """:func:`atom_signals` of several formulas at once (the union; each atom built once, the mode runs
    found once). Raises as :func:`atom_signals` on the formulas in turn."""
    if traj.dimension != world.dimension:
        raise TrajectoryError(f"the trajectory has dimension {traj.dimension}, the world {world.dimension}")
    labelled = any(traj.mode)
    runs: _Runs | None = None
    out: dict[str, Signal] = {}
    for node in (p for f in formulas for p in _props(f)):
        name = node.name
        if name in out:
            continue
        base = base_name(name)
        if base in world.regions:
            ball = world.regions[base].ball
        elif base in world.obstacles:
            ball = world.obstacles[base].ball
        else:
            known = sorted([*world.regions, *world.obstacles])
            raise SpecError(
                f"unknown atom {base!r}: the world has no region or obstacle of that name",
                span=node.span,
                hint=f"known names: {', '.join(known)}" if known else None,
            )
        rho = ball_robustness(traj, ball.center, ball.radius)
        sig = from_samples(traj.t, rho)
        if name.endswith(TASK_SUFFIX) and labelled:
            runs = _Runs(traj) if runs is None else runs
            pts, seg = _task_active(traj, base, runs)
            ninf = -np.inf
            sig = Signal(
                sig.t,
                np.where(pts, sig.v, ninf),
                np.where(seg, sig.a, ninf),
                np.where(seg, sig.b, ninf),
                None,
            )
        out[name] = sig
    return out


def _props(phi: Formula) -> list[Prop]:
    out: list[Prop] = []
    todo = [phi]
    while todo:
        f = todo.pop()
        match f:
            case Prop():
                out.append(f)
            case Const():
                pass
            case Not(arg) | Always(_, arg) | Eventually(_, arg):
                todo.append(arg)
            case And(args) | Or(args):
                todo.extend(reversed(args))
            case Implies(lhs, rhs) | Until(lhs, _, rhs):
                todo.extend((rhs, lhs))
            case _:
                assert_never(f)
    return out
