"""Atom robustness signals from a world and a trajectory, and the task (Q) occurrences of a formula.

Responsibility: decide which occurrence of a name means what (region P atom, task Q atom, obstacle)
and build its robustness :class:`~mitlnav.check.signals.Signal`. Input: formula, :class:`Trajectory`,
:class:`World`; output: the formula with task occurrences renamed ``"A^q"`` and a dict name -> Signal.

* Region and obstacle atoms (paper Def. 5, eq. 2): ``ρ = r − ‖x − c‖`` (positive inside), computed at
  the samples and interpolated linearly in time (docs/semantics.md §1; the Breach / rtamt convention).
  With ``interpolation="geometric"`` (the default of :func:`atom_signals_of`) the robot is taken to move
  in a straight line between samples: :func:`refine` first inserts, on every segment, its exact
  crossings of every sphere and its closest approach to every centre. Between two consecutive points of
  the refined trace ``ρ`` is concave and has no zero, so its sign is that of the linear interpolation
  (the Boolean verdict is exact for piecewise-linear motion), and every extremum of ``ρ`` on a segment
  is a point of the trace (the robustness is exact at every extremum). ``"robustness"`` keeps the
  samples as they are.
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
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Literal, assert_never

import numpy as np
from numpy.typing import NDArray

from mitlnav.check.signals import Signal, from_samples
from mitlnav.errors import SpecError, TrajectoryError, listing
from mitlnav.mitl.passes import atoms as atom_names
from mitlnav.mitl.syntax import Always, And, Const, Eventually, Formula, Implies, Not, Or, Prop, Until
from mitlnav.trajectory import Trajectory, parse_mode_label
from mitlnav.world.model import Ball, World

__all__ = [
    "TASK_SUFFIX",
    "tag_task_atoms",
    "task_occurrences",
    "base_name",
    "ball_robustness",
    "atom_signals",
    "atom_signals_of",
    "Interpolation",
    "Refined",
    "refine",
    "coarse_sampling",
    "coarse_text",
    "smallest_ball",
    "atom_balls",
]

Interpolation = Literal["geometric", "robustness"]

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
    return _ball_rho(traj.x, center, radius)


def _ball_rho(x: NDArray[np.float64], center: tuple[float, ...], radius: float) -> NDArray[np.float64]:
    """``r − ‖x_i − c‖`` for every row of ``x`` (row by row: a row's value does not depend on the others)."""
    c = np.asarray(center, dtype=float)
    if x.shape[1] == 2 and c.shape == (2,):
        # the planar case column by column: dx² + dy², the same floats as the row-wise einsum below
        # (two products and one sum; tested equal) without the (T, 2) temporary
        dx = x[:, 0] - c[0]
        dy = x[:, 1] - c[1]
        dx *= dx
        dy *= dy
        dx += dy
        np.sqrt(dx, out=dx)
        result: NDArray[np.float64] = np.subtract(radius, dx, out=dx)
        return result
    d = x - c
    rows: NDArray[np.float64] = radius - np.sqrt(np.einsum("ij,ij->i", d, d))
    return rows


_NO_SLOTS: NDArray[np.intp] = np.empty(0, dtype=np.intp)
_NO_SLOTS.setflags(write=False)


@dataclass(frozen=True, eq=False)
class Refined:
    """A trajectory with the geometric events of its segments inserted (see :func:`refine`).

    ``samples`` is the trajectory as sampled; ``slots`` and ``points`` say where the inserted points go
    (``np.insert(samples.x, slots, points, axis=0)``) and ``times`` is the refined time grid. The refined
    positions and labels are not stored: an atom's robustness on the refined trace is that of the samples
    with the inserted points' values put in (:meth:`robustness`, row by row the same floats), and its
    mode runs are those of the samples, shifted (:meth:`runs`); :attr:`traj` builds the whole refined
    trajectory when it is asked for. Built with only the first four fields, ``samples`` is taken to be
    refined already.

    ``crossings[k]`` are the inserted times at which the segment crosses ``balls[k]``'s sphere
    (``ρ = 0`` there exactly); ``inserted`` counts the points added.
    """

    samples: Trajectory
    balls: tuple[Ball, ...]
    crossings: tuple[NDArray[np.float64], ...]
    inserted: int
    slots: NDArray[np.intp] = field(default_factory=lambda: _NO_SLOTS)
    points: NDArray[np.float64] | None = None
    times: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        if self.times is None:
            object.__setattr__(self, "times", self.samples.t)

    @property
    def t(self) -> NDArray[np.float64]:
        """The refined time grid (the samples' times and the inserted ones)."""
        assert self.times is not None
        return self.times

    @cached_property
    def traj(self) -> Trajectory:
        """The refined trajectory itself (an inserted point has the label of its segment's first sample)."""
        src = self.samples
        if self.points is None or not self.slots.size:
            return src
        x = np.insert(src.x, self.slots, self.points, axis=0)
        if any(src.mode):
            labels = np.asarray(src.mode, dtype=object)
            modes: tuple[str, ...] = tuple(np.insert(labels, self.slots, labels[self.slots - 1]).tolist())
        else:
            modes = ("",) * x.shape[0]
        return Trajectory(self.t, x, modes, src.events)

    def robustness(self, ball: Ball) -> NDArray[np.float64]:
        """``r − ‖x − c‖`` at every point of the refined trace (see :func:`ball_robustness`)."""
        rho = _ball_rho(self.samples.x, ball.center, ball.radius)
        if self.points is None or not self.slots.size:
            return rho
        return np.insert(rho, self.slots, _ball_rho(self.points, ball.center, ball.radius))

    def runs(self) -> _Runs:
        """The runs of equal labels of the refined trace: the samples' runs, each start moved past the
        points inserted before it (they carry the label of the sample before them)."""
        runs = _Runs(self.samples)
        if self.slots.size:
            starts = runs.starts + np.searchsorted(self.slots, runs.starts, side="right")
            runs.starts = starts
            runs.lengths = np.diff(np.append(starts, self.t.shape[0]))
        return runs


def _segment_events(
    x0: NDArray[np.float64], d: NDArray[np.float64], dd: NDArray[np.float64], ball: Ball
) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.bool_]]:
    """Segments k and fractions s ∈ (0, 1) of the crossings of the sphere and the closest approach to c.

    On segment k the position is ``x0[k] + s d[k]``; ``‖x − c‖² = pp + 2 s pd + s² dd`` is a quadratic
    in s: its roots at ``r²`` are the crossings, its vertex ``s* = −pd / dd`` the closest approach.
    Returns (segment, fraction, is_crossing).
    """
    c = np.asarray(ball.center, dtype=float)
    if x0.shape[1] == 2:  # the planar case column by column (no (T, 2) temporaries)
        px = x0[:, 0] - c[0]
        py = x0[:, 1] - c[1]
        pd = px * d[:, 0] + py * d[:, 1]
        pp = px * px + py * py
    else:
        p = x0 - c
        pd = np.einsum("ij,ij->i", p, d)
        pp = np.einsum("ij,ij->i", p, p)
    # closest approach strictly inside the segment: (x_k − c)·d < 0 < (x_{k+1} − c)·d, i.e. 0 < s* < 1
    closest = np.flatnonzero((pd < 0) & (pd + dd > 0))
    s_star = -pd[closest] / dd[closest]
    # crossings: dd s² + 2 pd s + (pp − r²) = 0 (disc > 0 implies dd > 0), the stable form of the roots
    q0 = pp - ball.radius * ball.radius
    disc = pd * pd
    disc -= dd * q0
    cand = np.flatnonzero(disc > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        sq = np.sqrt(disc[cand])
        pdc = pd[cand]
        q = -(pdc + np.copysign(sq, pdc))
        r1 = q / dd[cand]
        r2 = np.where(q != 0, q0[cand] / np.where(q != 0, q, 1.0), -1.0)
    segs = [closest, cand, cand]
    fracs = [s_star, r1, r2]
    kinds = [np.zeros(closest.shape, bool), np.ones(cand.shape, bool), np.ones(cand.shape, bool)]
    k = np.concatenate(segs)
    s = np.concatenate(fracs)
    is_cross = np.concatenate(kinds)
    inside = (s > 0) & (s < 1)
    return k[inside], s[inside], is_cross[inside]


def refine(traj: Trajectory, balls: Sequence[Ball]) -> Refined:
    """Insert each segment's crossings of every sphere and its closest approach to every centre.

    The robot moves in a straight line between samples (piecewise-linear motion); the mode label of an
    inserted point is that of the segment's first sample. Points that fall on a sample (or on another
    inserted point) in floating point are not added twice.
    """
    t, x = traj.t, traj.x
    if len(t) < 2 or not balls:
        return Refined(traj, tuple(balls), tuple(np.empty(0) for _ in balls), 0)
    x0 = x[:-1]
    d = x[1:] - x0
    dd = np.einsum("ij,ij->i", d, d)
    ks: list[NDArray[np.intp]] = []
    ss: list[NDArray[np.float64]] = []
    cross_of: list[NDArray[np.bool_]] = []
    owner: list[NDArray[np.intp]] = []
    for j, ball in enumerate(balls):
        k, s, c = _segment_events(x0, d, dd, ball)
        ks.append(k)
        ss.append(s)
        cross_of.append(c)
        owner.append(np.full(k.shape, j, dtype=np.intp))
    k = np.concatenate(ks)
    s = np.concatenate(ss)
    if k.size == 0:
        return Refined(traj, tuple(balls), tuple(np.empty(0) for _ in balls), 0)
    dt = t[1:] - t[:-1]
    tn = t[k] + s * dt[k]
    ok = (tn > t[k]) & (tn < t[k + 1])
    order = np.lexsort((tn, k))
    order = order[ok[order]]
    k, tn, s = k[order], tn[order], s[order]
    own = np.concatenate(owner)[order]
    is_cross = np.concatenate(cross_of)[order]
    first = np.ones(tn.shape, bool)
    first[1:] = tn[1:] > tn[:-1]  # same segment and same float time: one point
    kf = k[first]
    points = x0[kf] + s[first][:, None] * d[kf]
    at = kf + 1
    t_new = np.insert(t, at, tn[first])
    crossings = tuple(tn[is_cross & (own == j)] for j in range(len(balls)))
    return Refined(traj, tuple(balls), crossings, int(first.sum()), at, points, t_new)


def coarse_sampling(
    traj: Trajectory, balls: Sequence[tuple[str, Ball]], interpolation: Interpolation = "geometric"
) -> str | None:
    """A warning when a step between samples is longer than the radius of the smallest set, else None.

    A robot can then cross or skip a set between two samples; the check takes the motion between samples
    to be a straight line (``geometric``) or the robustness to be linear (``robustness``).
    """
    if len(traj.t) < 2 or not balls:
        return None
    dx = np.diff(traj.x, axis=0)
    step = np.sqrt(np.einsum("ij,ij->i", dx, dx))
    name, small = smallest_ball(balls)
    k = int(np.argmax(step))
    n = int(np.count_nonzero(step > small.radius))
    return coarse_text(
        n, float(step[k]), float(traj.t[k]), float(traj.t[k + 1]), name, small.radius, interpolation
    )


def smallest_ball(balls: Sequence[tuple[str, Ball]]) -> tuple[str, Ball]:
    """The (first) set of smallest radius."""
    return min(balls, key=lambda nb: nb[1].radius)


def coarse_text(
    n: int, longest: float, t_from: float, t_to: float, name: str, radius: float, interpolation: Interpolation
) -> str | None:
    """The coarse-sampling warning: ``n`` steps longer than ``radius``, the longest from ``t_from`` to ``t_to``."""
    if n == 0:
        return None
    return (
        f"the sampling is coarse for the geometry: {n} step{'s' if n != 1 else ''} between samples "
        f"{'are' if n != 1 else 'is'} longer than the radius {radius:g} of {name} (the longest, "
        f"{longest:.3g}, from t = {t_from:.6g} to {t_to:.6g} s); the check "
        + (
            "takes the motion between samples to be a straight line"
            if interpolation == "geometric"
            else "takes each robustness to be linear between samples and can miss a pass through a set"
        )
    )


class _Runs:
    """The runs of equal mode labels of a trajectory, found once and shared by its task atoms."""

    def __init__(self, traj: Trajectory) -> None:
        labels = np.asarray(traj.mode, dtype=object)
        self.starts = np.concatenate(([0], np.flatnonzero(labels[1:] != labels[:-1]) + 1))
        self.lengths = np.diff(np.append(self.starts, labels.shape[0]))
        self.parsed = [parse_mode_label(m) if m else None for m in labels[self.starts].tolist()]


def _task_active(region: str, runs: _Runs) -> tuple[np.ndarray, np.ndarray]:
    """Activity of ``task:region`` at the samples (closed runs) and on the open segments between them."""
    flags = [lab is not None and lab.kind == "task" and lab.region == region for lab in runs.parsed]
    is_task = np.repeat(np.array(flags, dtype=bool), runs.lengths)
    seg = is_task[:-1]
    pts = is_task.copy()
    pts[1:] |= is_task[:-1]  # a run is active up to and including the next run's first sample
    return pts, seg


def atom_signals(
    phi: Formula, traj: Trajectory, world: World, interpolation: Interpolation = "geometric"
) -> dict[str, Signal]:
    """Robustness signals for every atom name of ``phi`` (task occurrences already renamed ``A^q``).

    ``interpolation``: ``"geometric"`` (straight-line motion between samples, see the module
    docstring) or ``"robustness"`` (ρ at the samples, linear in time between them).

    Raises
    ------
    SpecError
        A name that is neither a region nor an obstacle of the world (with the atom's span).
    TrajectoryError
        A trajectory whose dimension differs from the world's.
    """
    return atom_signals_of((phi,), traj, world, interpolation)


def atom_balls(formulas: Sequence[Formula], world: World) -> dict[str, Ball]:
    """The ball of every atom name of ``formulas``, in order of first occurrence (task names included).

    Raises :class:`SpecError` (with the atom's span) for a name the world does not define.
    """
    out: dict[str, Ball] = {}
    for node in (p for f in formulas for p in _props(f)):
        name = node.name
        if name in out:
            continue
        base = base_name(name)
        if base in world.regions:
            out[name] = world.regions[base].ball
        elif base in world.obstacles:
            out[name] = world.obstacles[base].ball
        else:
            known = sorted([*world.regions, *world.obstacles])
            raise SpecError(
                f"unknown atom {base!r}: the world has no region or obstacle of that name",
                span=node.span,
                hint=f"known names: {listing(known)}" if known else None,
            )
    return out


def atom_signals_of(
    formulas: Sequence[Formula],
    traj: Trajectory,
    world: World,
    interpolation: Interpolation = "geometric",
    refine_with: Sequence[Ball] | None = None,
    labelled: bool | None = None,
    refined: Refined | None = None,
) -> dict[str, Signal]:
    """:func:`atom_signals` of several formulas at once (the union; each atom built once, the mode runs
    found once), on the trace refined by :func:`refine` when ``interpolation`` is ``"geometric"``
    (with the atoms' own spheres, or ``refine_with``: a superset, so that the trace is refined as for
    a larger formula). ``refined``: the refinement of ``traj``, already made (``traj`` is then not
    used). ``labelled`` says whether the log has mode labels (default: whether any sample of ``traj``
    has one; a part of a labelled log may have none). Raises as :func:`atom_signals` on the formulas in
    turn."""
    if traj.dimension != world.dimension:
        raise TrajectoryError(f"the trajectory has dimension {traj.dimension}, the world {world.dimension}")
    balls = atom_balls(formulas, world)
    if interpolation == "geometric":
        if refined is None:
            distinct = list(dict.fromkeys(balls.values())) if refine_with is None else list(refine_with)
            refined = refine(traj, distinct)
        ref = refined
    elif interpolation == "robustness":
        ref = Refined(traj, (), (), 0)
    else:
        raise ValueError(f"unknown interpolation {interpolation!r}")
    zeros = {b: c for b, c in zip(ref.balls, ref.crossings, strict=True) if c.size}
    t = ref.t
    labelled = any(ref.samples.mode) if labelled is None else labelled
    runs: _Runs | None = None
    out: dict[str, Signal] = {}
    plain: dict[Ball, Signal] = {}  # a region and its task atom share the ball's signal
    for name, ball in balls.items():
        base = base_name(name)
        if ball in plain:
            sig = plain[ball]
        else:
            rho = ref.robustness(ball)
            if ball in zeros:  # the inserted crossings are on the sphere: ρ = 0 there, not a rounding of it
                z = zeros[ball]
                idx = np.minimum(np.searchsorted(t, z), t.shape[0] - 1)
                rho[idx[t[idx] == z]] = 0.0
            sig = from_samples(t, rho, own=True)
            plain[ball] = sig
        if name.endswith(TASK_SUFFIX) and labelled:
            runs = ref.runs() if runs is None else runs
            sig = _task_signal(sig, base, runs)
        out[name] = sig
    return out


def _task_signal(sig: Signal, region: str, runs: _Runs) -> Signal:
    """The region's signal where its task's mode is active, ``-inf`` elsewhere (Def. 6)."""
    pts, seg = _task_active(region, runs)
    ninf = -np.inf
    return Signal(
        sig.t, np.where(pts, sig.v, ninf), np.where(seg, sig.a, ninf), np.where(seg, sig.b, ninf), None
    )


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
