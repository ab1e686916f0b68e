"""Simulation of a hybrid automaton in a world: one ``solve_ivp`` per mode, guards as terminal events.

Responsibility: ``HybridAutomaton, World → Run`` (a :class:`~mitlnav.trajectory.Trajectory` plus the
mode timeline and run statistics). At each switch the mode's controller is built from the state
and the time left (eqs. 7–9, as the paper's phase-B parameters arise); the flow is u_γ + Σu_β in
reach modes and u_ψ + Σu_β in task modes (eq. 31, CDC Fig. 3). Guards are checked on mode entry
too (a guard already true fires at once, with zero dwell); a reach mode that runs out of time
switches to ``violated`` (deadline expiry); a collision, leaving the workspace or leaving the
funnel (ξ ≥ 1) does too. Watchdogs on right-hand-side evaluations, on progress of simulated
time and on wall time turn a stall (the Zeno-like trap of docs/paper.md §2, docs/numerics.md §3) into a ``violated``
outcome that names the time, the mode and the nearest sets, never a hang. No NaN reaches the
trajectory: every state is checked.

Only this module imports ``scipy.integrate``.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from mitlnav.control.disturbance import disturbance_signal
from mitlnav.control.fields import Attract
from mitlnav.control.flows import (
    Collision,
    EnterRegion,
    LeaveFunnel,
    LeaveWorkspace,
    ModeEvent,
    ModeField,
    ModeRun,
    Outcome,
    guard_radius,
    initial_heading,
    mode_field,
)
from mitlnav.control.robots import SPEED_HEADROOM, Kinematics, SingleIntegrator, kinematics
from mitlnav.errors import SimulationError
from mitlnav.plan.automaton import TERMINAL_KINDS, HybridAutomaton, Mode, ModeKind
from mitlnav.plan.bounds import At, number_text
from mitlnav.trajectory import Trajectory
from mitlnav.world.model import World

__all__ = ["ModeRun", "Run", "simulate", "initial_heading"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Run:
    """The result of a simulation: the trajectory, the mode timeline and what the run measured.

    ``outcome`` is ``"done"`` (the plan completed), ``"violated"`` (a deadline expired, a collision,
    the funnel was left) or ``"stalled"`` (a watchdog fired); ``reason`` says which and where.
    ``margin`` and ``max_speed`` are what the world asked (the robustness to guarantee, the speed
    limit). ``notes`` are what the run found on the way (e.g. a phase override that breaks eq. 9); the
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


class _Stall(Exception):
    def __init__(self, t: float, x: Array, why: str, t_ok: float) -> None:
        self.t, self.x, self.why, self.t_ok = t, x, why, t_ok


class _Watch:
    """Counts right-hand-side evaluations and watches progress and wall time (docs/numerics.md §3)."""

    def __init__(self, max_evals: int, max_wall: float, started: float) -> None:
        self.evals = 0
        self.max_evals = max_evals
        self.max_wall = max_wall
        self.started = started
        self.t_max = -math.inf
        self.checkpoint_t = -math.inf
        self.checkpoint_evals = 0
        self.last_x: Array | None = None

    def tick(self, t: float, x: Array) -> None:
        self.evals += 1
        self.t_max = max(self.t_max, t)
        self.last_x = x
        if self.evals % 256 == 0 and _time.perf_counter() - self.started > self.max_wall:
            raise _Stall(
                self.t_max, x, f"wall-time budget of {self.max_wall:g} s exhausted", self.checkpoint_t
            )
        if self.evals - self.checkpoint_evals >= 4_000:
            # Zeno-like stall: 4 000 evaluations (about 650 RK45 steps) that advanced simulated time
            # by less than 1 ms; a healthy run needs one to a few dozen steps per millisecond.
            if self.t_max - self.checkpoint_t < 1e-3:
                raise _Stall(
                    self.t_max, x, "simulated time stopped advancing (step size collapsed)", self.checkpoint_t
                )
            self.checkpoint_t, self.checkpoint_evals = self.t_max, self.evals
        if self.evals > self.max_evals:
            raise _Stall(
                self.t_max,
                x,
                f"budget of {self.max_evals} right-hand-side evaluations exhausted",
                self.checkpoint_t,
            )


def _clearances(world: World, names: tuple[str, ...], x: Array) -> Array:
    """‖x − pᵢ‖ − rᵢ for each named set, shape (..., m)."""
    if not names:
        return np.full((*x.shape[:-1], 0), np.inf)
    centres = np.array([world.ball(n).center for n in names], dtype=float)
    radii = np.array([world.ball(n).radius for n in names], dtype=float)
    return np.asarray(np.linalg.norm(x[..., None, :] - centres, axis=-1) - radii, dtype=float)


def _nearest(world: World, x: Array, k: int = 3) -> str:
    names = tuple(world.regions) + tuple(world.obstacles)
    cl = _clearances(world, names, x)
    order = np.argsort(cl)[:k]
    return ", ".join(
        f"{names[i]} ({'inside, ' if cl[i] <= 0 else ''}{cl[i]:.3g} from its surface)" for i in order
    )


def _resample(sol: Any, t_steps: Array, ds: float, dt_max: float) -> tuple[Array, Array]:
    """Samples from the dense output with consecutive samples at most ``ds`` apart in space
    and ``dt_max`` apart in time (chords of each solver step are subdivided)."""
    xs_steps: Array = np.asarray(sol.sol(t_steps).T, dtype=float)
    if len(t_steps) < 2:
        return t_steps, xs_steps
    chord = np.linalg.norm(np.diff(xs_steps, axis=0), axis=1)
    dt = np.diff(t_steps)
    # the chord underestimates the arc within a step; a factor 2 and the time cap cover curvature
    n_sub = np.maximum(np.ceil(2.0 * chord / ds), np.ceil(dt / dt_max)).astype(int)
    n_sub = np.maximum(n_sub, 1)
    pieces = [t_steps[:1]]
    for i in range(len(dt)):
        pieces.append(t_steps[i] + dt[i] * np.arange(1, n_sub[i] + 1) / n_sub[i])
    t = np.concatenate(pieces)
    t[-1] = t_steps[-1]
    return t, sol.sol(t).T


# ---------------------------------------------------------------------------------------------------
# One mode: integrate until a terminal event, the time limit or a stall


@dataclass(frozen=True, slots=True)
class _Segment:
    """What one integration of a mode produced: samples, the event that ended it (or None), a stall."""

    t: Array
    x: Array
    fired: str | None = None
    stall: str | None = None


@dataclass(frozen=True, slots=True)
class _Step:
    """One stay in a mode: its samples (possibly none), where it left, and what happened next."""

    run: ModeRun
    next: str
    t_end: float
    x_end: Array
    t: Array | None = None
    x: Array | None = None
    event: tuple[str, float] | None = None
    outcome: tuple[Outcome, str] | None = None
    notes: tuple[str, ...] = ()


@dataclass
class _Context:
    """What every mode step of one run shares: the plan, the world, the watchdog and the sampling."""

    h: HybridAutomaton
    world: World
    watch: _Watch
    t_final: float
    ds: float
    dt_max: float
    events: dict[str, float]
    robot: Kinematics
    disturbance: Callable[[float], Array] | None = None


@dataclass(frozen=True, slots=True, eq=False)
class _OnState:
    """A mode event evaluated at the robot's body centre or controlled point of the full state."""

    event: ModeEvent
    robot: Kinematics

    @property
    def terminal(self) -> bool:
        return self.event.terminal

    @property
    def direction(self) -> float:
        return self.event.direction

    @property
    def name(self) -> str:
        return self.event.name

    def __call__(self, t: float, s: Array) -> float:
        return self.event(t, self.robot.point(s) if self.event.on == "point" else self.robot.centre(s))


def _events_of(
    ctx: _Context, mode: Mode, attract: Attract | None, guard: EnterRegion | None
) -> list[ModeEvent | _OnState]:
    """The terminal events of a mode, in the order their exits are reported.

    Collisions and the workspace are the body's (true sets grown by the body radius, the workspace
    shrunk by it); the guard and the funnel act on the controlled point.
    """
    world = ctx.world
    body = world.robot.radius
    out: list[ModeEvent] = [guard] if guard is not None else []
    if mode.flow.avoid:
        balls = [world.ball(n) for n in mode.flow.avoid]
        out.append(
            Collision(
                np.array([b.center for b in balls], dtype=float),
                np.array([b.radius + body for b in balls], dtype=float),
            )
        )
    out.append(LeaveWorkspace(world.workspace_radius - body))
    if attract is not None:
        out.append(LeaveFunnel(attract))
    if isinstance(ctx.robot, SingleIntegrator):
        return list(out)
    return [_OnState(e, ctx.robot) for e in out]


class _ReplayOverrun(Exception):
    """The replay of a stalled segment needed more work than the first pass did to get there."""


def _replay(solve: Any, f: Any, t: float, t_ok: float, evals_first: int) -> Any:
    """Re-integrate a stalled segment from ``t`` to ``t_ok``, the last time progress was normal.

    RK45 is deterministic, so the replay takes the first pass's steps, and ``t_ok`` — one
    ``max_step`` before the checkpoint — is a time an accepted step of that pass reached: it gets
    there with at most the ``evals_first`` evaluations the pass made in this segment. Should it
    not (docs/numerics.md §3: a crawl into the region where the step size collapsed would take
    millions of evaluations), past ``evals_first`` plus one progress window the path into the
    stall is dropped (``None``) and the segment keeps only its two ends.
    """
    limit = max(evals_first, 0) + 4_000
    count = 0

    def counted(tt: float, xx: Array) -> Array:
        nonlocal count
        count += 1
        if count > limit:
            raise _ReplayOverrun
        return f(tt, xx)  # type: ignore[no-any-return]

    try:
        return solve(t_ok, counted)
    except _ReplayOverrun:
        return None


def _integrate(
    ctx: _Context,
    mode: Mode,
    t: float,
    x: Array,
    t_limit: float,
    flow: ModeField,
    events: list[ModeEvent | _OnState],
) -> _Segment:
    """Integrate the robot driven by ``flow`` from state (t, x) to ``t_limit`` or the first terminal event
    (RK45 with dense output)."""
    opts = ctx.world.simulation
    watch = ctx.watch
    f = ctx.robot.closed_loop(flow.field, ctx.disturbance)

    def rhs(tt: float, xx: Array) -> Array:
        watch.tick(tt, xx)
        return f(tt, xx)

    def solve(t_end: float, fun: Any) -> Any:
        return solve_ivp(
            fun,
            (t, t_end),
            x,
            method="RK45",
            rtol=opts.rtol,
            atol=opts.atol,
            max_step=opts.max_step,
            dense_output=True,
            events=events,
        )

    if not t_limit > t:
        return _Segment(np.array([t]), x[None, :])
    evals_before = watch.evals
    try:
        sol = solve(t_limit, rhs)
    except _Stall as stalled:
        # Replay, without the watchdog, up to the last time progress was normal, so that the
        # trace keeps the path that led into the stall; then end at the stall point.
        # the checkpoint is the latest time the right-hand side was evaluated, perhaps a trial
        # point of a step later rejected; an accepted step got within one step (≤ max_step) of it
        t_ok = min(stalled.t_ok, stalled.t) - opts.max_step
        replay = _replay(solve, f, t, t_ok, watch.evals - evals_before) if t_ok > t else None
        if replay is not None:
            tt, xx = _resample(replay, replay.t, ctx.ds, ctx.dt_max)
        else:
            tt, xx = np.array([t]), x[None, :]
        if stalled.t > tt[-1] and stalled.x is not None and np.all(np.isfinite(stalled.x)):
            tt, xx = np.append(tt, stalled.t), np.vstack([xx, stalled.x])
        return _Segment(tt, xx, stall=stalled.why)
    if sol.status < 0:
        raise SimulationError(
            f"the integrator failed in mode {mode.name} at t = {sol.t[-1]:.6g}: {sol.message}"
        )
    tt, xx = _resample(sol, sol.t, ctx.ds, ctx.dt_max)
    fired = None
    if sol.status == 1:
        fired = next((ev.name for ev, te in zip(events, sol.t_events, strict=True) if len(te)), None)
    return _Segment(tt, xx, fired)


def _field_at(mode: Mode, ctx: _Context, t: float, x: Array, via_radius: float = 0.0) -> ModeField:
    try:
        return mode_field(mode, ctx.world, t, ctx.robot.point(x), ctx.events, via_radius=via_radius)
    except ValueError as e:
        raise SimulationError(f"mode {mode.name} at t = {t:.6g}: {e}") from None


def _notes(ctx: _Context, mode: Mode, seg: _Segment, flow: ModeField) -> tuple[str, ...]:
    """The phase warnings of the mode, and where the speed limit saturated the field (then, but for
    u_γ's speed-limited funnel, docs/design.md §4, the funnel's rate and so the deadline is not
    guaranteed)."""
    out = [f"mode {mode.name}: {w}" for w in flow.notes]
    limit = ctx.world.robot.max_speed
    if limit is not None and len(seg.t) > 1:
        u = np.linalg.norm(ctx.robot.commanded(flow.field, seg.t, seg.x), axis=-1)
        over = u > SPEED_HEADROOM * limit * (1.0 + 1e-9)
        if np.any(over):
            dt = np.diff(seg.t)
            busy = float(np.sum(dt[over[:-1]]))
            speed_limited = flow.attract is not None and flow.attract.params.v > 0.0
            out.append(
                f"mode {mode.name}: the field asked for up to {float(u.max()):.4g} > {SPEED_HEADROOM:g}·max_speed on "
                f"{busy:.3g} s of [{seg.t[0]:.4g}, {seg.t[-1]:.4g}] and was saturated"
                + (
                    " (u_γ's speed-limited funnel: the robot runs ahead of it at the limit)"
                    if speed_limited
                    else ": its deadline is not guaranteed"
                )
            )
    return tuple(out)


def _ended(ctx: _Context, mode: Mode, t0: float, seg: _Segment, flow: ModeField) -> _Step | None:
    """The step for a segment that ended by a stall, a collision, the workspace or the funnel; else None."""
    q = mode.name
    t, x = float(seg.t[-1]), np.asarray(seg.x[-1], dtype=float)
    notes = _notes(ctx, mode, seg, flow)
    c = ctx.robot.centre(x)
    if seg.stall is not None:
        reason = (
            f"stalled in mode {q} at t = {t:.4g} s, x = {np.round(c, 4).tolist()}: {seg.stall}; "
            f"nearest sets: {_nearest(ctx.world, c)}"
        )
        run = ModeRun(q, t0, t, None, reason)
        return _Step(run, "violated", t, x, seg.t, seg.x, outcome=("stalled", reason), notes=notes)
    if seg.fired in ("collision", "workspace", "funnel"):
        detail = {
            "collision": f"entered an avoided set: {_nearest(ctx.world, c, 1)}",
            "workspace": "left the workspace",
            "funnel": "left the prescribed-performance funnel (ξ ≥ 1)",
        }[seg.fired]
        run = ModeRun(q, t0, t, None, detail)
        reason = f"{q} at t = {t:.4g} s: {detail}"
        return _Step(run, "violated", t, x, seg.t, seg.x, outcome=("violated", reason), notes=notes)
    return None


def _reach_step(ctx: _Context, mode: Mode, t: float, x: Array) -> _Step:
    """A reach (or leave) mode: u_γ toward the region (or the point goal) until the guard fires
    (τᵢ := t) or the deadline expires."""
    q = mode.name
    ((tgt, guard, reset),) = [(s, g, r) for s, g, r in ctx.h.successors(q) if g.kind == "enter"]
    events = ctx.events
    deadline = mode.flow.deadline.resolve(events) if mode.flow.deadline else math.inf
    release = max([b.resolve(events) for b in guard.not_before] + [-math.inf])
    if guard.goal is not None:
        try:
            ball = guard.goal.ball()
        except ValueError as e:
            raise SimulationError(f"mode {q}: {e}") from None
        goal_text = guard.goal.label
    else:
        ball = ctx.world.ball(guard.region or "")
        goal_text = guard.region or ""
    r_guard = guard_radius(ctx.world, guard.region if guard.goal is None else None, ball)
    enter = EnterRegion(np.asarray(ball.center, dtype=float), r_guard, release)
    # Guard already true on entry: fire at once (zero dwell). The tolerance admits a robot left
    # exactly on the guard sphere by the previous mode (a circle task runs at that radius).
    if enter(t, ctx.robot.point(x)) >= -1e-9 * max(1.0, ball.radius):
        run = ModeRun(q, t, t, reset.event, f"already in {goal_text} on entry")
        return _Step(run, tgt, t, x, event=(reset.event or "", t))
    if deadline <= t:
        run = ModeRun(q, t, t, None, "deadline expired on entry")
        reason = f"{mode.name}: deadline t = {number_text(deadline)} s passed on entry"
        return _Step(run, "violated", t, x, outcome=("violated", reason))
    flow = _field_at(mode, ctx, t, x)
    seg = _integrate(
        ctx,
        mode,
        t,
        x,
        min(deadline, ctx.t_final + 1e3),
        flow,
        _events_of(ctx, mode, flow.attract, enter),
    )
    ended = _ended(ctx, mode, t, seg, flow)
    if ended is not None:
        return ended
    t_exit, x_exit = float(seg.t[-1]), np.asarray(seg.x[-1], dtype=float)
    notes = _notes(ctx, mode, seg, flow)
    if seg.fired == "enter":
        run = ModeRun(q, t, t_exit, reset.event, f"entered {goal_text}" if guard.goal is None else "left")
        return _Step(run, tgt, t_exit, x_exit, seg.t, seg.x, event=(reset.event or "", t_exit), notes=notes)
    run = ModeRun(q, t, t_exit, None, "deadline expired")
    what = mode.region if guard.goal is None else goal_text
    reason = f"{mode.name}: {what} not entered by its deadline t = {number_text(t_exit)} s"
    return _Step(run, "violated", t_exit, x_exit, seg.t, seg.x, outcome=("violated", reason), notes=notes)


def _leg_step(ctx: _Context, mode: Mode, t: float, x: Array) -> _Step:
    """A leg of a guided reach: u_γ to the via-point until it arrives or the leg's deadline expires."""
    q = mode.name
    ((tgt, guard, _),) = [(s, g, r) for s, g, r in ctx.h.successors(q) if g.kind == "arrive"]
    assert guard.point is not None
    deadline = mode.flow.leg_deadline(ctx.events)
    arrive = EnterRegion(np.asarray(guard.point, dtype=float), guard.radius)
    if arrive(t, ctx.robot.point(x)) >= 0.0:
        return _Step(ModeRun(q, t, t, None, "already at the via-point on entry"), tgt, t, x)
    if deadline <= t:
        run = ModeRun(q, t, t, None, "leg deadline expired on entry")
        reason = f"{q}: the leg's deadline t = {deadline:.4g} s passed on entry"
        return _Step(run, "violated", t, x, outcome=("violated", reason))
    flow = _field_at(mode, ctx, t, x, guard.radius)
    seg = _integrate(
        ctx,
        mode,
        t,
        x,
        min(deadline, ctx.t_final + 1e3),
        flow,
        _events_of(ctx, mode, flow.attract, arrive),
    )
    ended = _ended(ctx, mode, t, seg, flow)
    if ended is not None:
        return ended
    t_exit, x_exit = float(seg.t[-1]), np.asarray(seg.x[-1], dtype=float)
    notes = tuple(f"mode {q}: {w}" for w in flow.notes)
    if seg.fired == "enter":
        return _Step(
            ModeRun(q, t, t_exit, None, "at the via-point"), tgt, t_exit, x_exit, seg.t, seg.x, notes=notes
        )
    run = ModeRun(q, t, t_exit, None, "leg deadline expired")
    reason = f"{q}: via-point {list(guard.point)} not reached by the leg's deadline t = {t_exit:.4g} s"
    return _Step(run, "violated", t_exit, x_exit, seg.t, seg.x, outcome=("violated", reason), notes=notes)


def _within_budget(ctx: _Context, mode: Mode, t: float, t_limit: float) -> None:
    """Refuse, before integrating, a task mode longer than the work budget can integrate.

    RK45 makes at most ``max_step`` of progress per step and spends six right-hand-side evaluations
    on it, so a task of duration d needs at least ``6·d / max_step`` of the budget: a hold of 10⁷ s
    (``G[0, 1e7] A``) is a clear error at once, not hours of integration.
    """
    opts = ctx.world.simulation
    left = opts.max_rhs_evaluations - ctx.watch.evals
    needed = 6.0 * (t_limit - t) / opts.max_step
    if needed > left:
        raise SimulationError(
            f"mode {mode.name} lasts {t_limit - t:.6g} s from t = {t:.6g} s: with simulation.max_step = "
            f"{opts.max_step:g} s that is at least {needed:.3g} right-hand-side evaluations, more than the "
            f"{left} left of simulation.max_rhs_evaluations = {opts.max_rhs_evaluations}; raise "
            "simulation.max_rhs_evaluations (or max_step) in the world file, or shorten the task"
        )


def _task_step(ctx: _Context, mode: Mode, t: float, x: Array) -> _Step:
    """A task mode: the region's task law until the clock guard t ≥ τ + d fires."""
    q = mode.name
    ((tgt, guard, _),) = [(s, g, r) for s, g, r in ctx.h.successors(q) if g.kind == "elapsed"]
    end_at: At = guard.time  # type: ignore[assignment]
    if end_at.is_infinite:
        t_limit = max(ctx.t_final, t)
    else:
        # The clock guard t ≥ τ + d fires a hair after τ + d (1e-9 relative): the task is then
        # active on the whole closed window [τ, τ + d] whatever the rounding of τ + d in the
        # monitor, so □_[0,d] q holds with the region's margin, not by a floating-point tie.
        end = end_at.resolve(ctx.events)
        t_limit = end + 1e-9 * max(1.0, abs(end))
    _within_budget(ctx, mode, t, t_limit)
    flow = _field_at(mode, ctx, t, x)
    seg = _integrate(ctx, mode, t, x, t_limit, flow, _events_of(ctx, mode, None, None))
    ended = _ended(ctx, mode, t, seg, flow)
    if ended is not None:
        return ended
    t_exit, x_exit = float(seg.t[-1]), np.asarray(seg.x[-1], dtype=float)
    run = ModeRun(q, t, t_exit, None, "task completed")
    return _Step(run, tgt, t_exit, x_exit, seg.t, seg.x, notes=_notes(ctx, mode, seg, flow))


def _wait_step(ctx: _Context, mode: Mode, t: float, x: Array) -> _Step:
    """A wait mode: hold still (ẋ = 0) outside every set avoided meanwhile until the clock guard fires.

    The robot is outside those sets by construction (:meth:`HybridAutomaton.validate`); it is checked
    here too, so that a plan that breaks the construction ends in ``violated``, never silently.
    """
    q = mode.name
    ((tgt, guard, _),) = [(s, g, r) for s, g, r in ctx.h.successors(q) if g.kind == "elapsed"]
    end_at: At = guard.time  # type: ignore[assignment]
    end = max(t, end_at.resolve(ctx.events)) if not end_at.is_infinite else max(ctx.t_final, t)
    inside = [n for n in mode.invariant.free_of if _clearances(ctx.world, (n,), x)[0] <= 0.0]
    tt, xx = _idle_samples(t, end, x)
    if inside:
        detail = f"waits inside an avoided set: {_nearest(ctx.world, x, 1)}"
        run = ModeRun(q, t, t, None, detail)
        return _Step(run, "violated", t, x, outcome=("violated", f"{q} at t = {t:.4g} s: {detail}"))
    return _Step(ModeRun(q, t, end, None, "wait over"), tgt, end, x, tt, xx)


#: The step of each mode kind that moves (or waits); ``done`` and ``violated`` hold position to the end.
_STEPS: dict[ModeKind, Callable[[_Context, Mode, float, Array], _Step]] = {
    "reach": _reach_step,
    "leg": _leg_step,
    "leave": _reach_step,
    "task": _task_step,
    "wait": _wait_step,
}


# ---------------------------------------------------------------------------------------------------
# Stitching the modes' samples into one trajectory, and the run's statistics


class _Stitch:
    """Collects the modes' samples; a mode's first sample replaces the previous mode's last one."""

    def __init__(self) -> None:
        self.ts: list[Array] = []
        self.xs: list[Array] = []
        self.labels: list[str] = []

    def add(self, name: str, tt: Array, xx: Array) -> None:
        if not np.all(np.isfinite(xx)):
            bad = int(np.argmax(~np.all(np.isfinite(xx), axis=1)))
            raise SimulationError(
                f"non-finite state in mode {name} at t = {tt[bad]:.6g}: the integrator diverged"
            )
        if self.ts and len(tt) and self.ts[-1][-1] >= tt[0]:
            # drop the previous mode's last sample at the switch: the new mode starts there
            self.ts[-1], self.xs[-1] = self.ts[-1][:-1], self.xs[-1][:-1]
            del self.labels[-1]
        self.ts.append(tt)
        self.xs.append(xx)
        self.labels.extend([name] * len(tt))

    def trajectory(self, events: dict[str, float], robot: Kinematics) -> Trajectory:
        """The stitched trajectory: the body centre, and the heading for a unicycle."""
        t_all = np.concatenate(self.ts)
        s_all = np.vstack(self.xs)
        keep = np.concatenate([[True], np.diff(t_all) > 0])
        lab = tuple(np.asarray(self.labels, dtype=object)[keep].tolist())
        s_all = s_all[keep]
        return Trajectory(t_all[keep], robot.centre(s_all), lab, dict(events), robot.heading(s_all))


def _idle_samples(t: float, t_end: float, x: Array) -> tuple[Array, Array]:
    """A constant position from t to t_end: two samples (start and end) suffice, whatever the horizon."""
    tt = np.array([t, t_end]) if t_end > t else np.array([t])
    return tt, np.repeat(x[None, :], len(tt), axis=0)


def _statistics(world: World, traj: Trajectory) -> tuple[float, str | None, float]:
    """Minimum clearance of the body's surface to the obstacles (and which), and the peak speed of the
    body centre on finite differences."""
    names = tuple(world.obstacles)
    cl = _clearances(world, names, traj.x) - world.robot.radius
    if cl.shape[-1]:
        i_t, i_o = np.unravel_index(np.argmin(cl), cl.shape)
        min_cl, nearest = float(cl[i_t, i_o]), names[int(i_o)]
    else:
        min_cl, nearest = math.inf, None
    dt = np.diff(traj.t)
    speed = np.linalg.norm(np.diff(traj.x, axis=0), axis=1) / np.where(dt > 0, dt, np.inf)
    return min_cl, nearest, float(np.max(speed)) if len(speed) else 0.0


def simulate(h: HybridAutomaton, world: World, *, x0: ArrayLike | None = None, t_final: float) -> Run:
    """Run the automaton from ``x0`` (default ``world.start``) until ``t_final`` (the formula's horizon
    or the plan's end).

    Parameters
    ----------
    h : HybridAutomaton
    world : World
        Geometry, tasks, controller and integrator options.
    x0 : array_like, shape (n,) or (3,), optional
        The start position (the body centre); ``world.start`` when omitted. A unicycle starts facing
        the first goal (:func:`initial_heading`) unless ``x0`` is a full state (x, y, θ).
    t_final : float
        End of the simulated trace; the final ``done`` (or ``violated``) mode holds position until then.

    Raises
    ------
    SimulationError
        When the integrator fails or produces a non-finite state (never silently).
    """
    opts = world.simulation
    started = _time.perf_counter()
    radii = [b.ball.radius for b in world.regions.values()] + [
        o.ball.radius for o in world.obstacles.values()
    ]
    robot = kinematics(world.robot, world.dimension)
    ctx = _Context(
        h,
        world,
        _Watch(opts.max_rhs_evaluations, opts.max_wall_time, started),
        t_final,
        ds=max(1e-3, min(radii) / 25.0) if radii else 0.05,
        dt_max=min(opts.max_step, 0.05),
        events={},
        robot=robot,
        disturbance=disturbance_signal(opts.disturbance, world.dimension),
    )
    start = np.array(world.start if x0 is None else x0, dtype=float)
    if start.shape not in ((world.dimension,), (robot.state_size,)) or not np.all(np.isfinite(start)):
        raise SimulationError(
            f"start state {start.tolist()} is not a finite point of R^{world.dimension} "
            f"(or a state of size {robot.state_size})"
        )
    x = robot.initial(start, initial_heading(h, world, start))
    stitch = _Stitch()
    timeline: list[ModeRun] = []
    notes: list[str] = []
    t = 0.0
    q = h.initial
    outcome: Outcome = "done"
    reason = "every task completed"
    while (mode := h.mode(q)).kind not in TERMINAL_KINDS:
        step = _STEPS[mode.kind](ctx, mode, t, x)
        if step.t is not None and step.x is not None:
            stitch.add(q, step.t, step.x)
        timeline.append(step.run)
        notes.extend(step.notes)
        if step.event is not None:
            ctx.events[step.event[0]] = step.event[1]
        if step.outcome is not None:
            outcome, reason = step.outcome
        t, x, q = step.t_end, step.x_end, step.next
    t_end = max(t_final, t)
    stitch.add(q, *_idle_samples(t, t_end, x))
    timeline.append(ModeRun(q, t, t_end, None, "end of the trace"))
    traj = stitch.trajectory(ctx.events, robot)
    min_cl, nearest, peak = _statistics(world, traj)
    return Run(
        traj,
        tuple(timeline),
        dict(ctx.events),
        outcome,
        reason,
        min_cl,
        nearest,
        peak,
        ctx.watch.evals,
        _time.perf_counter() - started,
        tuple(notes),
        world.margin,
        world.robot.max_speed,
    )
