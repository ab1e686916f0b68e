"""Simulation of a hybrid automaton in a world: one ``solve_ivp`` per mode, guards as terminal events.

Responsibility: ``HybridAutomaton, World → Run`` (a :class:`~mitlnav.trajectory.Trajectory` plus the
mode timeline and run statistics). At each switch the mode's controller is built from the state
and the time left (eqs. 7–9, as the paper's phase-B parameters arise); the flow is u_γ + Σu_β in
reach modes and u_ψ + Σu_β in task modes (eq. 31, CDC Fig. 3). Guards are checked on mode entry
too (a guard already true fires at once, with zero dwell); a reach mode that runs out of time
switches to ``violated`` (deadline expiry); a collision, leaving the workspace or leaving the
funnel (ξ ≥ 1) does too. Watchdogs on right-hand-side evaluations, on progress of simulated
time and on wall time turn a stall (the Zeno-like trap of algorithms §1.5 e) into a ``violated``
outcome that names the time, the mode and the nearest sets, never a hang. No NaN reaches the
trajectory: every state is checked.

Only this module imports ``scipy.integrate``.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from mitlnav.control.fields import Attract, Repel, Sum, phase_parameters, task_field
from mitlnav.errors import SimulationError
from mitlnav.plan.automaton import HybridAutomaton, Mode
from mitlnav.plan.bounds import At, number_text
from mitlnav.trajectory import Trajectory
from mitlnav.world.geometry import mode_delta, task_delta
from mitlnav.world.model import World

__all__ = ["ModeRun", "Run", "simulate"]

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class ModeRun:
    """One stay in a mode: ``[start, end]``, the event it emitted on leaving (τᵢ) and why it left."""

    name: str
    start: float
    end: float
    event: str | None = None
    exit: str = ""


@dataclass(frozen=True)
class Run:
    """The result of a simulation: the trajectory, the mode timeline and what the run measured.

    ``outcome`` is ``"done"`` (the plan completed), ``"violated"`` (a deadline expired, a collision,
    the funnel was left) or ``"stalled"`` (a watchdog fired); ``reason`` says which and where.
    ``notes`` are what the run found on the way (e.g. a phase override that breaks eq. 9); the
    warnings before the run are :func:`mitlnav.plan.preflight.preflight`'s (``api.plan`` collects them).
    """

    trajectory: Trajectory
    modes: tuple[ModeRun, ...]
    events: dict[str, float]
    outcome: str
    reason: str
    min_clearance: float
    nearest_obstacle: str | None
    peak_speed: float
    rhs_evaluations: int
    wall_time: float
    notes: tuple[str, ...] = field(default=())


class _Stall(Exception):
    def __init__(self, t: float, x: Array, why: str, t_ok: float) -> None:
        self.t, self.x, self.why, self.t_ok = t, x, why, t_ok


class _Watch:
    """Counts right-hand-side evaluations and watches progress and wall time (algorithms §3.4)."""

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
        if self.evals - self.checkpoint_evals >= 4_000:
            # Zeno-like stall: 4 000 evaluations (about 650 RK45 steps) that advanced simulated time
            # by less than 1 ms; a healthy run needs one to a few dozen steps per millisecond.
            if self.t_max - self.checkpoint_t < 1e-3:
                raise _Stall(
                    self.t_max, x, "simulated time stopped advancing (step size collapsed)", self.checkpoint_t
                )
            self.checkpoint_t, self.checkpoint_evals = self.t_max, self.evals
            if _time.perf_counter() - self.started > self.max_wall:
                raise _Stall(
                    self.t_max, x, f"wall-time budget of {self.max_wall:g} s exhausted", self.checkpoint_t
                )
        if self.evals > self.max_evals:
            raise _Stall(
                self.t_max,
                x,
                f"budget of {self.max_evals} right-hand-side evaluations exhausted",
                self.checkpoint_t,
            )


def _avoided_balls(world: World, names: tuple[str, ...]) -> list[Any]:
    return [world.ball(n) for n in names]


def _flow_of(mode: Mode, world: World, t0: float, x0: Array, events: dict[str, float]) -> tuple[Any, Any]:
    """The vector field of ``mode`` entered at (t0, x0), and its u_γ part (or None)."""
    fl = mode.flow
    goal = fl.goal
    attract = None
    parts: list[Any] = []
    if mode.kind == "reach":
        assert fl.attract is not None and fl.deadline is not None
        ball = world.ball(fl.attract)
        time_left = fl.deadline.resolve(events) - t0
        c = world.controller
        params = phase_parameters(
            x0, ball, time_left, k=c.k, margin=c.margin, override=c.phases.get(fl.attract)
        )
        attract = Attract(np.asarray(ball.center, dtype=float), params, t0)
        parts.append(attract)
    elif mode.kind == "task":
        assert fl.task is not None
        region = world.regions[fl.task]
        parts.append(task_field(region.task, np.asarray(region.ball.center, dtype=float), x0))
    if fl.avoid and goal is not None:
        centre = np.asarray(world.ball(goal).center, dtype=float)
        delta = (
            mode_delta(world, fl.avoid, goal) if mode.kind != "task" else task_delta(world, fl.avoid, goal)[0]
        )
        parts.append(
            Repel.around(
                centre, _avoided_balls(world, fl.avoid), delta, band=world.controller.band, names=fl.avoid
            )
        )
    return Sum(*parts), attract


def _clearances(world: World, names: tuple[str, ...], x: Array) -> Array:
    """‖x − pᵢ‖ − rᵢ for each named set, shape (..., m)."""
    if not names:
        return np.full((*x.shape[:-1], 0), np.inf)
    centres = np.array([world.ball(n).center for n in names], dtype=float)
    radii = np.array([world.ball(n).radius for n in names], dtype=float)
    return np.linalg.norm(x[..., None, :] - centres, axis=-1) - radii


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
    xs_steps = sol.sol(t_steps).T if sol is not None else None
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


def simulate(h: HybridAutomaton, world: World, *, t_final: float) -> Run:
    """Run the automaton from ``world.start`` until ``t_final`` (the formula's horizon or the plan's end).

    Parameters
    ----------
    h : HybridAutomaton
    world : World
        Geometry, tasks, controller and integrator options.
    t_final : float
        End of the simulated trace; the final ``done`` (or ``violated``) mode holds position until then.

    Raises
    ------
    SimulationError
        When the integrator fails or produces a non-finite state (never silently).
    """
    opts = world.simulation
    started = _time.perf_counter()
    watch = _Watch(opts.max_rhs_evaluations, opts.max_wall_time, started)
    all_sets = tuple(world.obstacles)
    radii = [b.ball.radius for b in world.regions.values()] + [
        o.ball.radius for o in world.obstacles.values()
    ]
    ds = max(1e-3, min(radii) / 25.0) if radii else 0.05
    dt_max = min(opts.max_step, 0.05)
    margin = world.controller.margin

    events: dict[str, float] = {}
    ts: list[Array] = []
    xs: list[Array] = []
    labels: list[str] = []
    timeline: list[ModeRun] = []
    notes: list[str] = []
    t = 0.0
    x = np.asarray(world.start, dtype=float)
    q = h.initial
    outcome, reason = "done", "every task completed"

    def record(name: str, tt: Array, xx: Array) -> None:
        if not np.all(np.isfinite(xx)):
            bad = int(np.argmax(~np.all(np.isfinite(xx), axis=1)))
            raise SimulationError(
                f"non-finite state in mode {name} at t = {tt[bad]:.6g}: the integrator diverged"
            )
        if ts and len(tt) and ts[-1][-1] >= tt[0]:
            # drop the previous mode's last sample at the switch: the new mode starts there
            ts[-1], xs[-1] = ts[-1][:-1], xs[-1][:-1]
            del labels[-1]
        ts.append(tt)
        xs.append(xx)
        labels.extend([name] * len(tt))

    while True:
        mode = h.mode(q)
        if mode.kind in ("done", "violated"):
            t_end = max(t_final, t)
            tt = (
                np.linspace(t, t_end, max(2, int(math.ceil((t_end - t) / 0.5)) + 1))
                if t_end > t
                else np.array([t])
            )
            record(q, tt, np.repeat(x[None, :], len(tt), axis=0))
            timeline.append(ModeRun(q, t, t_end, None, "end of the trace"))
            break
        succ = {g.kind: (tgt, g, r) for tgt, g, r in h.successors(q)}
        t_mode_start = t
        # -- the mode's time limit and guard ---------------------------------------------------
        if mode.kind == "reach":
            tgt, guard, reset = succ["enter"]
            deadline = mode.flow.deadline.resolve(events) if mode.flow.deadline else math.inf
            release = max([b.resolve(events) for b in guard.not_before] + [-math.inf])
            ball = world.ball(guard.region or "")
            centre = np.asarray(ball.center, dtype=float)
            r_guard = ball.radius * (1.0 - margin)

            def inside(
                tt: float, xx: Array, c: Array = centre, rg: float = r_guard, rel: float = release
            ) -> float:
                return min(rg - float(np.linalg.norm(xx - c)), tt - rel)

            # Guard already true on entry: fire at once (zero dwell). The tolerance admits a robot left
            # exactly on the guard sphere by the previous mode (a circle task runs at that radius).
            if inside(t, x) >= -1e-9 * max(1.0, ball.radius):
                events[reset.event or ""] = t
                timeline.append(ModeRun(q, t, t, reset.event, f"already in {guard.region} on entry"))
                q = tgt
                continue
            if deadline <= t:
                timeline.append(ModeRun(q, t, t, None, "deadline expired on entry"))
                outcome, reason = (
                    "violated",
                    f"{mode.name}: deadline t = {number_text(deadline)} s passed on entry",
                )
                q = "violated"
                continue
            t_limit = min(deadline, t_final + 1e3)
        else:
            tgt, guard, reset = succ["elapsed"]
            end_at: At = guard.time  # type: ignore[assignment]
            if end_at.is_infinite:
                t_limit = max(t_final, t)
            else:
                # The clock guard t ≥ τ + d fires a hair after τ + d (1e-9 relative): the task is then
                # active on the whole closed window [τ, τ + d] whatever the rounding of τ + d in the
                # monitor, so □_[0,d] q holds with the region's margin, not by a floating-point tie.
                end = end_at.resolve(events)
                t_limit = end + 1e-9 * max(1.0, abs(end))
            inside = None  # type: ignore[assignment]
        avoided = mode.flow.avoid
        try:
            field_, attract = _flow_of(mode, world, t, x, events)
        except ValueError as e:
            raise SimulationError(f"mode {mode.name} at t = {t:.6g}: {e}") from None
        for w in getattr(attract.params, "warnings", ()) if attract is not None else ():
            notes.append(f"mode {mode.name}: {w}")

        def rhs(tt: float, xx: Array, f: Any = field_) -> Array:
            watch.tick(tt, xx)
            return f(tt, xx)

        ev: list[Any] = []
        if inside is not None:
            e_in = lambda tt, xx, g=inside: g(tt, xx)  # noqa: E731
            e_in.terminal, e_in.direction = True, 1.0
            ev.append(e_in)
        if avoided:
            av_c = np.array([world.ball(n).center for n in avoided], dtype=float)
            av_r = np.array([world.ball(n).radius for n in avoided], dtype=float)

            def e_hit(tt: float, xx: Array, c: Array = av_c, r: Array = av_r) -> float:
                return float(np.min(np.linalg.norm(xx - c, axis=1) - r))

            e_hit.terminal, e_hit.direction = True, -1.0  # type: ignore[attr-defined]
            ev.append(e_hit)

        def e_out(tt: float, xx: Array) -> float:
            return world.workspace_radius - float(np.linalg.norm(xx))

        e_out.terminal, e_out.direction = True, -1.0  # type: ignore[attr-defined]
        ev.append(e_out)
        if attract is not None:

            def e_funnel(tt: float, xx: Array, a: Attract = attract) -> float:
                return (1.0 - 1e-9) - float(a.xi(tt, xx))

            e_funnel.terminal, e_funnel.direction = True, -1.0  # type: ignore[attr-defined]
            ev.append(e_funnel)
        stalled: _Stall | None = None
        sol = None

        def solve(t_end: float, f: Any, t: float = t, x: Array = x, ev: list[Any] = ev) -> Any:
            return solve_ivp(
                f,
                (t, t_end),
                x,
                method="RK45",
                rtol=opts.rtol,
                atol=opts.atol,
                max_step=opts.max_step,
                dense_output=True,
                events=ev,
            )

        if t_limit > t:
            try:
                sol = solve(t_limit, rhs)
            except _Stall as s:
                stalled = s
            if sol is not None and sol.status < 0:
                raise SimulationError(
                    f"the integrator failed in mode {mode.name} at t = {sol.t[-1]:.6g}: {sol.message}"
                )
        if stalled is not None:
            # Replay, without the watchdog, up to the last time progress was normal, so that the
            # trace keeps the path that led into the stall; then end at the stall point.
            t_ok = min(stalled.t_ok, stalled.t)
            if t_ok > t:
                replay = solve(t_ok, field_)
                tt, xx = _resample(replay, replay.t, ds, dt_max)
            else:
                tt, xx = np.array([t]), x[None, :]
            if stalled.t > tt[-1] and stalled.x is not None and np.all(np.isfinite(stalled.x)):
                tt, xx = np.append(tt, stalled.t), np.vstack([xx, stalled.x])
            record(q, tt, xx)
            t, x = float(tt[-1]), np.asarray(xx[-1], dtype=float)
            outcome = "stalled"
            reason = (
                f"stalled in mode {mode.name} at t = {t:.4g} s, x = {np.round(x, 4).tolist()}: {stalled.why}; "
                f"nearest sets: {_nearest(world, x)}"
            )
            timeline.append(ModeRun(q, t_mode_start, t, None, reason))
            q = "violated"
            continue
        if sol is None:
            tt_rec, xx_rec = np.array([t]), x[None, :]
            t_exit = t
        else:
            tt_rec, xx_rec = _resample(sol, sol.t, ds, dt_max)
            t_exit = float(sol.t[-1])
        record(q, tt_rec, xx_rec)
        x = np.asarray(xx_rec[-1], dtype=float)
        fired = None
        if sol is not None and sol.status == 1:
            for i, te in enumerate(sol.t_events):
                if len(te):
                    fired = i
                    break
        t = t_exit
        names = ["enter"] if inside is not None else []
        names += ["collision"] if avoided else []
        names += ["workspace", "funnel"] if attract is not None else ["workspace"]
        what = names[fired] if fired is not None else None
        if what == "enter":
            events[reset.event or ""] = t
            timeline.append(ModeRun(q, t_mode_start, t, reset.event, f"entered {guard.region}"))
            q = tgt
        elif what is None:
            if mode.kind == "reach":
                timeline.append(ModeRun(q, t_mode_start, t, None, "deadline expired"))
                outcome = "violated"
                reason = f"{mode.name}: {mode.region} not entered by its deadline t = {number_text(t)} s"
                q = "violated"
            else:
                timeline.append(ModeRun(q, t_mode_start, t, None, "task completed"))
                q = tgt
        else:
            detail = {
                "collision": f"entered an avoided set: {_nearest(world, x, 1)}",
                "workspace": "left the workspace",
                "funnel": "left the prescribed-performance funnel (ξ ≥ 1)",
            }[what]
            timeline.append(ModeRun(q, t_mode_start, t, None, detail))
            outcome, reason = "violated", f"{mode.name} at t = {t:.4g} s: {detail}"
            q = "violated"

    t_all = np.concatenate(ts)
    x_all = np.vstack(xs)
    keep = np.concatenate([[True], np.diff(t_all) > 0])
    t_all, x_all = t_all[keep], x_all[keep]
    lab = tuple(np.asarray(labels, dtype=object)[keep].tolist())
    traj = Trajectory(t_all, x_all, lab, dict(events))
    cl = _clearances(world, all_sets, x_all)
    if cl.shape[-1]:
        i_t, i_o = np.unravel_index(np.argmin(cl), cl.shape)
        min_cl, nearest = float(cl[i_t, i_o]), all_sets[int(i_o)]
    else:
        min_cl, nearest = math.inf, None
    dt = np.diff(t_all)
    speed = np.linalg.norm(np.diff(x_all, axis=0), axis=1) / np.where(dt > 0, dt, np.inf)
    return Run(
        traj,
        tuple(timeline),
        dict(events),
        outcome,
        reason,
        min_cl,
        nearest,
        float(np.max(speed)) if len(speed) else 0.0,
        watch.evals,
        _time.perf_counter() - started,
        tuple(notes),
    )
