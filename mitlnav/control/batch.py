"""The batch engine: many starts of one hybrid automaton advanced together, in lockstep.

Responsibility: ``HybridAutomaton, World, starts (N, n) → BatchRun`` (one trajectory, mode timeline
and run statistics per start), with the semantics of :func:`mitlnav.control.simulate.simulate`
(the reference, one ``solve_ivp`` per mode) and nothing else. Each start has its own time, step
size, mode, phase parameters (u_γ's ρ0, ρ∞, l of eqs. 7–9, computed at each switch from the state
and the time left), guards and events; the fields (eqs. 15, 29–32 and the Section V task laws) are
evaluated over all the starts that share a mode at once, with numpy.

The integrator is scipy's ``RK45`` written out over arrays: the same Dormand–Prince tableau, the
same initial step selection, error norm, step-size control (safety 0.9, factors 0.2…10) and the
same 4th-order dense output; events are located on that dense output by a bracketing root finder
(Illinois) to a few ulps, as ``solve_ivp`` does with ``brentq``. Semantics mirrored from the
reference: guards checked on mode entry (zero dwell), the clock guard of a task a hair after
τ + d, deadline expiry, collision with an avoided set, leaving the workspace or the funnel (ξ ≥ 1),
the stall watchdog on right-hand-side evaluations (4 000 evaluations advancing simulated time by
less than 1 ms) and the evaluation budget — counted per start, so an outcome never depends on the
machine or on the other starts. There is no wall-clock watchdog.

A mode kind is one small class (:class:`_Reach` — also leave modes, whose goal is a point —,
:class:`_Leg`, :class:`_Task`, :class:`_Wait`): what happens on entry, its
field, its terminal events and where each event leads.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mitlnav.control import kernels
from mitlnav.control.disturbance import DisturbanceRows, disturbance_rows
from mitlnav.control.fields import (
    PhaseArrays,
    attract_batch,
    attract_xi_batch,
    circle_batch,
    circle_plane_batch,
    converge_batch,
    fixed_normal,
    phase_parameters,
    phase_parameters_batch,
    repel_pairs,
)
from mitlnav.control.flows import _VIA_DEPTH, ModeRun, Outcome, guard_radius, initial_heading
from mitlnav.control.kernels import field_rows, step_rows
from mitlnav.control.robots import SPEED_HEADROOM, Unicycle, kinematics
from mitlnav.errors import SimulationError
from mitlnav.plan.automaton import Guard, HybridAutomaton, Mode, Reset
from mitlnav.plan.bounds import At, number_text
from mitlnav.trajectory import Trajectory
from mitlnav.world.geometry import mode_delta, task_delta
from mitlnav.world.inflate import aim_radius, inflated
from mitlnav.world.model import CIRCLE_RADIAL_GAIN, Ball, Circle, Converge, Phase, World

__all__ = ["BatchRun", "simulate_batch"]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

# Dormand–Prince 5(4): scipy.integrate.RK45's tableau, error weights and dense-output matrix.
_C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1])
_A = [
    np.array([]),
    np.array([1 / 5]),
    np.array([3 / 40, 9 / 40]),
    np.array([44 / 45, -56 / 15, 32 / 9]),
    np.array([19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]),
    np.array([9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]),
]
_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array(
    [
        [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0, 0, 0, 0],
        [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ]
)
_SAFETY, _MIN_FACTOR, _MAX_FACTOR, _EXPONENT = 0.9, 0.2, 10.0, -1.0 / 5.0
_EPS = float(np.finfo(float).eps)

#: The reference's stall watchdog: this many evaluations must advance simulated time by _STALL_DT.
_STALL_EVALS, _STALL_DT = 4_000, 1e-3

# start status
_ENTER, _RUN, _OVER = 0, 1, 2


@dataclass(frozen=True)
class BatchRun:
    """One start's run, as the reference's ``Run`` reports it (without wall time).

    ``cause`` is a short key for grouping failures: ``""`` (done), ``"deadline"``, ``"collision"``,
    ``"workspace"``, ``"funnel"``, ``"stalled"``, ``"budget"`` or ``"integrator"``. ``obstacle_minima``
    maps every obstacle O to the least ‖x − c_O‖ − r_O over the samples (the minimum of the atom
    ¬O's robustness at the samples, for :class:`mitlnav.check.assess.Assessor`); ``min_clearance`` is
    the least of them minus the body radius.
    """

    start: tuple[float, ...]
    trajectory: Trajectory
    modes: tuple[ModeRun, ...]
    events: dict[str, float]
    outcome: Outcome
    reason: str
    cause: str
    min_clearance: float
    nearest_obstacle: str | None
    peak_speed: float
    rhs_evaluations: int
    steps: int
    obstacle_minima: Mapping[str, float] = field(default_factory=dict)


# ---------------------------------------------------------------------------------------------------
# Mode kinds


@dataclass
class _Ev:
    """A terminal event: its name, direction (as solve_ivp's) and g(idx, t, x), where x is the robot's
    controlled point (``on = "point"``: the guard and the funnel) or its body centre (``"centre"``:
    collisions and the workspace), as the reference's mode events."""

    name: str
    direction: float
    g: Callable[[IntArray, Array, Array], Array]
    on: str = "centre"


def _distinct(a: NDArray[np.int64]) -> list[int]:
    """The distinct values of ``a`` in increasing order (``np.unique``), without its sort when they are
    all one value — a single start, or a chunk in lockstep in one mode, every step."""
    if a.size == 0:
        return []
    first = a.flat[0]
    if a.size == 1 or bool((a == first).all()):
        return [int(first)]
    return [int(v) for v in np.unique(a)]


class _Kind:
    """A mode kind of the batch engine: what happens on entry, its terminal events and where they lead.

    The field of a mode is a sum of the paper's terms, registered in the engine's tables by the kind:
    u_γ to a centre (eq. 15), a task law (Section V) and u_β over the avoided sets (eqs. 29–32).
    """

    @functools.cached_property
    def directions(self) -> Array:
        """The events' crossing directions, as an array (the events are fixed once the kind is built)."""
        return np.array([e.direction for e in self.events], dtype=float)

    def __init__(self, eng: _Engine, mode: Mode) -> None:
        self.eng = eng
        self.mode = mode
        self.name = mode.name
        self.qi = eng.index[mode.name]
        self.events: list[_Ev] = []
        self.succ: dict[str, tuple[str, Guard, Reset]] = {
            g.kind: (tgt, g, r) for tgt, g, r in eng.h.successors(mode.name)
        }
        w = eng.world
        grown = eng.grown  # the controllers see the sets grown by the body and the margin
        fl = mode.flow
        avoided = fl.avoid
        # x_d of u_β: the region, the point goal of a leave mode, or a leg's via-point
        goal: str | Ball | None = fl.goal if fl.point is None else fl.point.ball()
        if avoided and (goal is not None or fl.via is not None):
            if fl.delta is not None:  # a guided approach keeps the shells off its route
                delta = fl.delta
            elif mode.kind == "task" and isinstance(goal, str):
                delta = task_delta(grown, avoided, goal)[0]
            else:
                delta = mode_delta(grown, avoided, goal)
            if not delta > 0.0:
                raise SimulationError(
                    f"mode {mode.name}: δ = {delta:g}: the shell width must be positive (eq. 29)"
                )
            if fl.via is not None:
                centre: tuple[float, ...] = fl.via
            else:
                centre = w.ball(goal).center if isinstance(goal, str) else goal.center  # type: ignore[union-attr]
            goal_c = np.asarray(centre, dtype=float)
            eng.goal[self.qi] = goal_c
            for name in avoided:
                j = eng.set_index[name]
                ball = grown.ball(name)
                eng.avoid[self.qi, j] = True
                eng.shell[self.qi, j] = delta * (delta + 2.0 * ball.radius)
                eng.normal[self.qi, j] = fixed_normal(np.asarray(ball.center, dtype=float) - goal_c)
        self.has_avoid = bool(avoided)
        if avoided:
            cols = np.array([eng.set_index[n] for n in avoided])
            av_c, av_r = eng.all_c[cols], eng.all_r[cols] + w.robot.radius

            def hit(idx: IntArray, t: Array, x: Array) -> Array:
                q = x[:, None, :] - av_c
                out: Array = np.min(np.sqrt(_dot(q, q)) - av_r, axis=1)
                return out

            self.hit = hit
        r_w = w.workspace_radius - w.robot.radius

        def out(idx: IntArray, t: Array, x: Array) -> Array:
            return r_w - np.sqrt(_dot(x, x))

        self.out = out

    def enter(self, idx: IntArray) -> IntArray:
        """Set up the starts ``idx`` entering the mode; return those that integrate in it."""
        raise NotImplementedError

    def leave(self, idx: IntArray, what: int) -> None:
        """The starts ``idx`` ended their integration with event number ``what`` (-1: time limit)."""
        raise NotImplementedError

    def _violate(self, idx: IntArray, name: str) -> None:
        eng = self.eng
        detail = {
            "collision": "entered an avoided set",
            "workspace": "left the workspace",
            "funnel": "left the prescribed-performance funnel (ξ ≥ 1)",
        }[name]
        for i in idx.tolist():
            d = detail
            if name == "collision":
                d = f"{detail}: {eng.nearest(eng.centre(eng.y[i]), 1)}"
            eng.stay(i, self.name, None, d)
            eng.fail(i, "violated", f"{self.name} at t = {eng.t[i]:.4g} s: {d}", name)
        eng.goto(idx, "violated")


class _Reach(_Kind):
    """Reach mode: u_γ(region, by deadline) + Σu_β; guard x ∈ region (t ≥ releases), deadline expiry."""

    def __init__(self, eng: _Engine, mode: Mode) -> None:
        super().__init__(eng, mode)
        self.tgt, guard, reset = self.succ["enter"]
        self.guard, self.reset = guard, reset
        w = eng.world
        fl = mode.flow
        # a leave mode reaches a point goal (a standoff ball), exactly as a reach mode a region
        self.ball = w.ball(fl.attract) if fl.attract is not None else fl.point.ball()  # type: ignore[union-attr]
        gball = guard.goal.ball() if guard.goal is not None else w.ball(guard.region or "")
        self.goal_text = guard.goal.label if guard.goal is not None else (guard.region or "")
        self.override = w.controller.phases.get(fl.attract) if fl.attract is not None else None
        self.g_centre = np.asarray(gball.center, dtype=float)
        self.g_radius = gball.radius
        self.r_guard = guard_radius(w, guard.region if guard.goal is None else None, gball)
        self.centre = np.asarray(self.ball.center, dtype=float)
        eng.has_att[self.qi] = True
        eng.att_c[self.qi] = self.centre
        rg, gc = self.r_guard, self.g_centre

        def inside(idx: IntArray, t: Array, x: Array) -> Array:
            d = x - gc
            out: Array = np.minimum(rg - np.sqrt(_dot(d, d)), t - eng.release[idx])
            return out

        def funnel(idx: IntArray, t: Array, x: Array) -> Array:
            return (1.0 - 1e-9) - attract_xi_batch(self.centre, eng.phase(idx), eng.t0[idx], t, x)

        self.events = [_Ev("enter", 1.0, inside, "point")]
        if self.has_avoid:
            self.events.append(_Ev("collision", -1.0, self.hit))
        self.events += [_Ev("workspace", -1.0, self.out), _Ev("funnel", -1.0, funnel, "point")]
        self.inside = inside

    def enter(self, idx: IntArray) -> IntArray:
        eng = self.eng
        t, x = eng.t[idx], eng.point(eng.y[idx])
        deadline = eng.resolve(self.mode.flow.deadline, idx) if self.mode.flow.deadline else np.inf + 0 * t
        rel = np.full(idx.shape, -np.inf)
        for b in self.guard.not_before:
            rel = np.maximum(rel, eng.resolve(b, idx))
        eng.release[idx] = rel
        already = self.inside(idx, t, x) >= -1e-9 * max(1.0, self.g_radius)
        fire = idx[already]
        if fire.size:
            eng.set_event(self.reset.event, fire, eng.t[fire])
            for i in fire.tolist():
                eng.stay(i, self.name, self.reset.event, f"already in {self.goal_text} on entry", zero=True)
            eng.goto(fire, self.tgt)
        late = ~already & (deadline <= t)
        for i, dl in zip(idx[late].tolist(), deadline[late].tolist(), strict=True):
            eng.stay(i, self.name, None, "deadline expired on entry", zero=True)
            eng.fail(
                i,
                "violated",
                f"{self.mode.name}: deadline t = {number_text(dl)} s passed on entry",
                "deadline",
            )
        eng.goto(idx[late], "violated")
        go = ~already & ~late
        run = idx[go]
        eng.t_bound[run] = np.minimum(deadline[go], eng.t_final + 1e3)
        eng.set_phase(
            run,
            x[go],
            self.ball,
            deadline[go] - eng.t[run],
            1.0 - self.r_guard / self.ball.radius,
            self.override,
        )
        return run

    def leave(self, idx: IntArray, what: int) -> None:
        eng = self.eng
        what_text = self.mode.region if self.guard.goal is None else self.goal_text
        if what < 0:
            for i in idx.tolist():
                eng.stay(i, self.name, None, "deadline expired")
                eng.fail(
                    i,
                    "violated",
                    f"{self.mode.name}: {what_text} not entered by its deadline t = {number_text(float(eng.t[i]))} s",
                    "deadline",
                )
            eng.goto(idx, "violated")
            return
        name = self.events[what].name
        if name == "enter":
            eng.set_event(self.reset.event, idx, eng.t[idx])
            for i in idx.tolist():
                eng.stay(
                    i,
                    self.name,
                    self.reset.event,
                    f"entered {self.goal_text}" if self.guard.goal is None else "left",
                )
            eng.goto(idx, self.tgt)
        else:
            self._violate(idx, name)


class _Leg(_Kind):
    """A leg of a guided reach: u_γ to a via-point by the leg's share of the deadline + Σu_β; guard
    ‖x − via‖ ≤ radius (no event), deadline expiry."""

    def __init__(self, eng: _Engine, mode: Mode) -> None:
        super().__init__(eng, mode)
        self.tgt, guard, _ = self.succ["arrive"]
        assert guard.point is not None and mode.flow.via is not None
        self.guard = guard
        self.point = np.asarray(guard.point, dtype=float)
        self.radius = float(guard.radius)
        self.ball = Ball(tuple(float(v) for v in mode.flow.via), self.radius)
        self.centre = np.asarray(mode.flow.via, dtype=float)
        eng.has_att[self.qi] = True
        eng.att_c[self.qi] = self.centre
        pt, rad = self.point, self.radius

        def arrive(idx: IntArray, t: Array, x: Array) -> Array:
            d = x - pt
            return rad - np.sqrt(_dot(d, d))

        def funnel(idx: IntArray, t: Array, x: Array) -> Array:
            return (1.0 - 1e-9) - attract_xi_batch(self.centre, eng.phase(idx), eng.t0[idx], t, x)

        self.events = [_Ev("enter", 1.0, arrive, "point")]
        if self.has_avoid:
            self.events.append(_Ev("collision", -1.0, self.hit))
        self.events += [_Ev("workspace", -1.0, self.out), _Ev("funnel", -1.0, funnel, "point")]
        self.arrive = arrive

    def deadline(self, idx: IntArray) -> Array:
        fl = self.mode.flow
        assert fl.deadline is not None
        end = self.eng.resolve(fl.deadline, idx)
        if fl.origin is None or fl.share >= 1.0:
            return end
        o = self.eng.resolve(fl.origin, idx)
        return o + fl.share * (end - o)

    def enter(self, idx: IntArray) -> IntArray:
        eng = self.eng
        t, x = eng.t[idx], eng.point(eng.y[idx])
        there = self.arrive(idx, t, x) >= 0.0
        for i in idx[there].tolist():
            eng.stay(i, self.name, None, "already at the via-point on entry", zero=True)
        eng.goto(idx[there], self.tgt)
        deadline = self.deadline(idx)
        late = ~there & (deadline <= t)
        for i, dl in zip(idx[late].tolist(), deadline[late].tolist(), strict=True):
            eng.stay(i, self.name, None, "leg deadline expired on entry", zero=True)
            eng.fail(
                i, "violated", f"{self.name}: the leg's deadline t = {dl:.4g} s passed on entry", "deadline"
            )
        eng.goto(idx[late], "violated")
        go = ~there & ~late
        run = idx[go]
        eng.t_bound[run] = np.minimum(deadline[go], eng.t_final + 1e3)
        eng.set_phase(run, x[go], self.ball, deadline[go] - eng.t[run], _VIA_DEPTH, None)
        return run

    def leave(self, idx: IntArray, what: int) -> None:
        eng = self.eng
        if what < 0:
            via = [float(v) for v in self.point]
            for i in idx.tolist():
                eng.stay(i, self.name, None, "leg deadline expired")
                eng.fail(
                    i,
                    "violated",
                    f"{self.name}: via-point {via} not reached by the leg's deadline t = {eng.t[i]:.4g} s",
                    "deadline",
                )
            eng.goto(idx, "violated")
        elif self.events[what].name == "enter":
            for i in idx.tolist():
                eng.stay(i, self.name, None, "at the via-point")
            eng.goto(idx, self.tgt)
        else:
            self._violate(idx, self.events[what].name)


class _Wait(_Kind):
    """Wait mode: hold still (ẋ = 0) until the clock guard; a robot inside a set it must avoid meanwhile
    is a violation (the planner never puts it there)."""

    def __init__(self, eng: _Engine, mode: Mode) -> None:
        super().__init__(eng, mode)
        self.tgt, guard, _ = self.succ["elapsed"]
        self.end_at: At = guard.time  # type: ignore[assignment]
        free = mode.invariant.free_of
        self.free_c = np.array([eng.world.ball(n).center for n in free], dtype=float).reshape(
            len(free), eng.dim
        )
        self.free_r = np.array([eng.world.ball(n).radius for n in free], dtype=float)

    def enter(self, idx: IntArray) -> IntArray:
        eng = self.eng
        t, x = eng.t[idx], eng.centre(eng.y[idx])
        if self.end_at.is_infinite:
            end = np.maximum(eng.t_final, t)
        else:
            end = np.maximum(t, eng.resolve(self.end_at, idx))
        inside = np.zeros(idx.size, dtype=bool)
        if self.free_r.size:
            q = x[:, None, :] - self.free_c
            inside = np.any(np.sqrt(_dot(q, q)) - self.free_r <= 0.0, axis=1)
        for i in idx[inside].tolist():
            d = f"waits inside an avoided set: {eng.nearest(eng.centre(eng.y[i]), 1)}"
            eng.stay(i, self.name, None, d, zero=True)
            eng.fail(i, "violated", f"{self.name} at t = {eng.t[i]:.4g} s: {d}", "collision")
        eng.goto(idx[inside], "violated")
        ok = idx[~inside]
        lab = self.qi
        for i, e in zip(ok.tolist(), end[~inside].tolist(), strict=True):
            t_i = float(eng.t[i])
            tt = np.array([t_i, e]) if e > t_i else np.array([t_i])
            eng.sample(
                np.full(tt.size, i), tt, np.repeat(eng.y[i][None, :], tt.size, axis=0), np.full(tt.size, lab)
            )
            eng.t[i] = e
            eng.stay(i, self.name, None, "wait over")
        eng.goto(ok, self.tgt)
        return idx[:0]

    def leave(self, idx: IntArray, what: int) -> None:  # pragma: no cover - a wait never integrates
        raise AssertionError("a wait mode does not integrate")


class _Task(_Kind):
    """Task mode: u_ψ(region) + Σu_β until the clock guard t ≥ τ + d (a hair after)."""

    def __init__(self, eng: _Engine, mode: Mode) -> None:
        super().__init__(eng, mode)
        self.tgt, guard, _ = self.succ["elapsed"]
        self.end_at: At = guard.time  # type: ignore[assignment]
        fl = mode.flow
        assert fl.task is not None
        region = eng.world.regions[fl.task]
        self.task = region.task
        self.centre = np.asarray(region.ball.center, dtype=float)
        eng.task_c[self.qi] = self.centre
        # as task_field: under a disturbance ‖w‖ ≤ d a circle runs at most at aim − d/k_radial
        d = eng.world.simulation.disturbance
        bound = d.bound if d is not None else 0.0
        self.cap = aim_radius(eng.world, fl.task) - bound / CIRCLE_RADIAL_GAIN if bound > 0.0 else None
        if isinstance(self.task, Circle):
            eng.task_code[self.qi] = 1
            eng.speed[self.qi] = self.task.speed
            eng.sign[self.qi] = 1.0 if self.task.direction == "clockwise" else -1.0
        elif isinstance(self.task, Converge):
            eng.task_code[self.qi] = 2
            eng.conv_gain[self.qi] = self.task.gain
        if self.has_avoid:
            self.events.append(_Ev("collision", -1.0, self.hit))
        self.events.append(_Ev("workspace", -1.0, self.out))

    def enter(self, idx: IntArray) -> IntArray:
        eng = self.eng
        t = eng.t[idx]
        if self.end_at.is_infinite:
            limit = np.maximum(eng.t_final, t)
        else:
            end = eng.resolve(self.end_at, idx)
            limit = end + 1e-9 * np.maximum(1.0, np.abs(end))
        eng.t_bound[idx] = limit
        # as the reference: a task longer than the work budget left can integrate is refused at once
        # (RK45 makes at most max_step of progress per six evaluations)
        opts = eng.world.simulation
        needed = 6.0 * (limit - t) / opts.max_step
        over = needed > opts.max_rhs_evaluations - eng.evals[idx]
        for i, nd in zip(idx[over].tolist(), needed[over].tolist(), strict=True):
            left = int(opts.max_rhs_evaluations - eng.evals[i])
            why = (
                f"mode {self.name} lasts {eng.t_bound[i] - eng.t[i]:.6g} s from t = {eng.t[i]:.6g} s: with "
                f"simulation.max_step = {opts.max_step:g} s that is at least {nd:.3g} right-hand-side "
                f"evaluations, more than the {left} left of simulation.max_rhs_evaluations = "
                f"{opts.max_rhs_evaluations}"
            )
            eng.stay(i, self.name, None, why, zero=True)
            eng.fail(i, "failed", why, "budget")
        eng.goto(idx[over], "violated")
        idx = idx[~over]
        if isinstance(self.task, Circle) and idx.size:
            d_a, u1, u2 = circle_plane_batch(self.centre, eng.point(eng.y[idx]))
            if self.cap is not None:  # CircleTask.at's max_radius under a disturbance
                d_a = np.minimum(d_a, self.cap)
            eng.circ_r[idx], eng.u1[idx], eng.u2[idx] = d_a, u1, u2
        return idx

    def leave(self, idx: IntArray, what: int) -> None:
        eng = self.eng
        if what < 0:
            for i in idx.tolist():
                eng.stay(i, self.name, None, "task completed")
            eng.goto(idx, self.tgt)
        else:
            self._violate(idx, self.events[what].name)


_KINDS: dict[str, type[_Kind]] = {"reach": _Reach, "leave": _Reach, "leg": _Leg, "task": _Task, "wait": _Wait}


# ---------------------------------------------------------------------------------------------------
# The engine


class _Engine:
    def __init__(
        self,
        h: HybridAutomaton,
        world: World,
        starts: Array,
        t_final: float,
        compiled: bool,
        disturbance: DisturbanceRows | None = None,
    ) -> None:
        self.h, self.world, self.t_final = h, world, float(t_final)
        opts = world.simulation
        self.rtol, self.atol, self.max_step = opts.rtol, opts.atol, opts.max_step
        self.max_evals = opts.max_rhs_evaluations
        # the robot (control/robots.py): the state (x, or x, y, θ), its controlled point and body centre
        self.robot = kinematics(world.robot, world.dimension)
        self.unicycle = isinstance(self.robot, Unicycle)
        self.limit = None if world.robot.max_speed is None else SPEED_HEADROOM * world.robot.max_speed
        self.disturbance = disturbance
        # the whole RK45 step is compiled for the paper's model (ẋ = u); a speed limit, a unicycle or a
        # disturbance take the lockstep numpy step around the compiled field and robots.py's law
        self.plain = not self.unicycle and self.limit is None and disturbance is None
        self.compiled = compiled
        N, size = starts.shape
        n = world.dimension
        self.N, self.n, self.dim = N, size, n
        self.names = list(h.Q)
        self.index = {q: i for i, q in enumerate(self.names)}
        all_names = tuple(world.regions) + tuple(world.obstacles)
        self.all_names = all_names
        self.set_index = {s: j for j, s in enumerate(all_names)}
        self.all_c = np.array([world.ball(s).center for s in all_names], dtype=float).reshape(-1, n)
        self.all_r = np.array([world.ball(s).radius for s in all_names], dtype=float)
        self.grown = inflated(world)
        self.field_r = np.array([self.grown.ball(s).radius for s in all_names], dtype=float)
        nq, ns = len(self.names), len(all_names)
        # the terms of each mode's field, filled in by the kinds
        self.has_att = np.zeros(nq, dtype=bool)
        self.att_c = np.zeros((nq, n))
        self.task_code = np.zeros(nq, dtype=np.int64)  # 0 none (hold), 1 circle, 2 converge
        self.task_c = np.zeros((nq, n))
        self.speed, self.sign, self.conv_gain = np.zeros(nq), np.ones(nq), np.zeros(nq)
        self.avoid = np.zeros((nq, ns), dtype=bool)
        self.shell = np.ones((nq, ns))
        self.normal = np.zeros((nq, ns, n))
        self.goal = np.zeros((nq, n))
        self.band = world.controller.band
        self.kinds: dict[int, _Kind] = {}
        for i, q in enumerate(self.names):
            m = h.mode(q)
            if m.kind in _KINDS:
                self.kinds[i] = _KINDS[m.kind](self, m)
            elif m.kind not in ("done", "violated"):
                raise SimulationError(f"the batch engine has no mode kind {m.kind!r} (mode {q})")
        self.n_ev = max([len(k.events) for k in self.kinds.values()] + [1])
        self.t = np.zeros(N)
        self.y = np.array(starts, dtype=float)
        self.f = np.zeros((N, size))
        self.h_abs = np.zeros(N)
        self.rejected = np.zeros(N, dtype=bool)
        self.q = np.full(N, self.index[h.initial], dtype=np.int64)
        self.status = np.full(N, _ENTER, dtype=np.int64)
        self.t_bound = np.zeros(N)
        self.g = np.zeros((N, self.n_ev))
        self.rho0, self.rho_inf, self.lam, self.t0 = np.ones(N), np.zeros(N), np.zeros(N), np.zeros(N)
        # per start: u_γ's k and the speed-limited funnel's v, t1 (PhaseParameters), one table for the kernel
        self.k_v_t1 = np.zeros((N, 3))
        self.k_v_t1[:, 0] = float(world.controller.k)
        self.kgain, self.lin_v, self.lin_t1 = self.k_v_t1[:, 0], self.k_v_t1[:, 1], self.k_v_t1[:, 2]
        self.release = np.full(N, -np.inf)
        self.circ_r, self.u1, self.u2 = np.zeros(N), np.zeros((N, n)), np.zeros((N, n))
        self.ev_times: dict[str, Array] = {
            e: np.full(N, np.nan) for e in h.E if e not in ("elapsed", "violation")
        }
        # the watchdog, per start
        self.evals = np.zeros(N, dtype=np.int64)
        self.t_max = np.full(N, -np.inf)
        self.ck_t = np.full(N, -np.inf)
        self.ck_evals = np.zeros(N, dtype=np.int64)
        self.stall_t = np.full(N, np.nan)
        self.stall_x = np.zeros((N, size))
        self.stall_ok = np.full(N, np.nan)
        self.stall_why: list[str] = [""] * N
        self.steps = np.zeros(N, dtype=np.int64)
        self.cut: dict[int, tuple[float, float]] = {}
        # results
        self.outcome: list[Outcome] = ["done"] * N
        self.reason = ["every task completed"] * N
        self.cause = [""] * N
        self.timeline: list[list[ModeRun]] = [[] for _ in range(N)]
        self.mode_t0 = np.zeros(N)
        # samples: flat chunks (start, t, x, label) appended in time order per start
        self.s_idx: list[IntArray] = []
        self.s_t: list[Array] = []
        self.s_x: list[Array] = []
        self.s_lab: list[IntArray] = []
        radii = [b.ball.radius for b in world.regions.values()] + [
            o.ball.radius for o in world.obstacles.values()
        ]
        self.ds = max(1e-3, min(radii) / 25.0) if radii else 0.05
        self.dt_max = min(self.max_step, 0.05)

    # -- bookkeeping -------------------------------------------------------------------------
    def phase(self, idx: IntArray) -> PhaseArrays:
        return PhaseArrays(
            self.rho0[idx],
            self.rho_inf[idx],
            self.lam[idx],
            self.kgain[idx],
            self.lin_v[idx],
            self.lin_t1[idx],
        )

    def point(self, y: Array) -> Array:
        """The controlled points of states ``y`` (k, m): what the field, the guards and the funnel see."""
        return y if not self.unicycle else self.robot.point(y)

    def centre(self, y: Array) -> Array:
        """The body centres of states ``y`` (k, m): what collisions, the workspace and the checker see."""
        return y if not self.unicycle else self.robot.centre(y)

    def view(self, on: str, y: Array) -> Array:
        return self.point(y) if on == "point" else self.centre(y)

    def set_phase(
        self, idx: IntArray, x: Array, ball: Ball, time_left: Array, margin: float, override: Phase | None
    ) -> None:
        """u_γ's phase (eqs. 7–9) for the starts ``idx`` entering a reach at points ``x``: the batch
        formulas, or under a speed limit :func:`~mitlnav.control.fields.phase_parameters` start by start
        (a leg too fast for eq. 6 gets the speed-limited funnel, ``v`` and ``t1``, as in the reference)."""
        c = self.world.controller
        if self.limit is None or override is not None:
            p = phase_parameters_batch(x, ball, time_left, k=c.k, margin=margin, override=override)
            self.rho0[idx], self.rho_inf[idx], self.lam[idx] = p.rho0, p.rho_inf, p.l
            self.kgain[idx] = c.k
            self.lin_v[idx], self.lin_t1[idx] = 0.0, 0.0
        else:
            for j, i in enumerate(idx.tolist()):
                q = phase_parameters(
                    x[j], ball, float(time_left[j]), k=c.k, margin=margin, max_speed=self.limit
                )
                self.rho0[i], self.rho_inf[i], self.lam[i], self.kgain[i] = q.rho0, q.rho_inf, q.l, q.k
                self.lin_v[i], self.lin_t1[i] = q.v, q.t1
        self.t0[idx] = self.t[idx]

    def resolve(self, at: At, idx: IntArray) -> Array:
        if at.event is None:
            return np.full(idx.shape, at.offset)
        return at.offset + self.ev_times[at.event][idx]

    def set_event(self, event: str | None, idx: IntArray, t: Array) -> None:
        if event:
            self.ev_times[event][idx] = t

    def stay(self, i: int, name: str, event: str | None, exit_: str, zero: bool = False) -> None:
        t = float(self.t[i])
        self.timeline[i].append(ModeRun(name, t if zero else float(self.mode_t0[i]), t, event, exit_))

    def fail(self, i: int, outcome: Outcome, reason: str, cause: str) -> None:
        self.outcome[i], self.reason[i], self.cause[i] = outcome, reason, cause

    def goto(self, idx: IntArray, target: str) -> None:
        self.q[idx] = self.index[target]
        self.status[idx] = _ENTER

    def nearest(self, x: Array, k: int = 3) -> str:
        cl = np.linalg.norm(x[None, :] - self.all_c, axis=-1) - self.all_r
        order = np.argsort(cl)[:k]
        names = self.all_names
        return ", ".join(
            f"{names[i]} ({'inside, ' if cl[i] <= 0 else ''}{cl[i]:.3g} from its surface)" for i in order
        )

    def sample(self, idx: IntArray, t: Array, x: Array, label: IntArray) -> None:
        self.s_idx.append(idx)
        self.s_t.append(t)
        self.s_x.append(x)
        self.s_lab.append(label)

    # -- right-hand side, with the per-start watchdog ---------------------------------------------
    def rhs(self, idx: IntArray, t: Array, x: Array, alive: BoolArray) -> Array:
        """ṡ at (t, s) for starts ``idx``: the field at the controlled points, driven through the
        robot's law (robots.py: saturation, the unicycle's v and ω) plus the run's disturbance w(t);
        ticks the watchdog of the alive ones."""
        if self.plain:
            out = self.field(idx, t, x)
        else:
            out = self.robot.drive_rows(x, self.field(idx, t, self.point(x)))
            if self.disturbance is not None:
                out[:, : self.dim] += self.disturbance(idx, t)
        # tick
        a = np.flatnonzero(alive)
        if a.size:
            ia = idx[a]
            self.evals[ia] += 1
            self.t_max[ia] = np.maximum(self.t_max[ia], t[a])
            check = self.evals[ia] - self.ck_evals[ia] >= _STALL_EVALS
            if check.any():
                ic = ia[check]
                stuck = self.t_max[ic] - self.ck_t[ic] < _STALL_DT
                for j, i in zip(np.flatnonzero(check)[stuck].tolist(), ic[stuck].tolist(), strict=True):
                    self._stall(i, x[a[j]], "simulated time stopped advancing (step size collapsed)")
                    alive[a[j]] = False
                ok = ic[~stuck]
                self.ck_t[ok], self.ck_evals[ok] = self.t_max[ok], self.evals[ok]
            over = self.evals[ia] > self.max_evals
            for j in np.flatnonzero(over & alive[a]).tolist():
                self._stall(
                    int(ia[j]), x[a[j]], f"budget of {self.max_evals} right-hand-side evaluations exhausted"
                )
                alive[a[j]] = False
        if not np.all(np.isfinite(out)):
            bad = ~np.all(np.isfinite(out), axis=1) & alive
            for j in np.flatnonzero(bad).tolist():
                i = int(idx[j])
                self.fail(
                    i,
                    "failed",
                    f"non-finite field in mode {self.names[self.q[i]]} at t = {t[j]:.6g}",
                    "integrator",
                )
                alive[j] = False
                self.stall_t[i] = -1.0  # marks a failure handled with the stalls
            out[~np.isfinite(out)] = 0.0
        return out

    def field(self, idx: IntArray, t: Array, x: Array) -> Array:
        """Σ of the modes' terms at (t, x) for the starts ``idx``: the compiled kernel, or numpy."""
        if self.compiled:
            out = np.empty_like(x)
            field_rows(idx, self.q[idx], t, x, out, self.tables())
            return out
        return self.field_numpy(idx, t, x)

    def tables(self) -> tuple[Any, ...]:
        """The field's tables for the compiled kernel (per-mode terms, per-start phases and planes)."""
        return (
            self.has_att,
            self.att_c,
            self.rho0,
            self.rho_inf,
            self.lam,
            self.t0,
            self.k_v_t1,
            self.task_code,
            self.task_c,
            self.speed,
            self.sign,
            self.conv_gain,
            self.circ_r,
            self.u1,
            self.u2,
            self.avoid,
            self.shell,
            self.normal,
            self.goal,
            self.all_c,
            self.field_r,  # u_β sees the sets grown by the body and the margin
            bool(self.band),
            0.2,
            1e-9,
        )

    def field_numpy(self, idx: IntArray, t: Array, x: Array) -> Array:
        """Σ of the modes' terms at (t, x) for the starts ``idx``, each term over all its starts at once."""
        qs = self.q[idx]
        out = np.zeros_like(x)
        att = np.flatnonzero(self.has_att[qs])
        if att.size:
            ia = idx[att]
            out[att] = attract_batch(self.att_c[qs[att]], self.phase(ia), self.t0[ia], t[att], x[att])
        code = self.task_code[qs]
        circ = np.flatnonzero(code == 1)
        if circ.size:
            ic, qc = idx[circ], qs[circ]
            out[circ] = circle_batch(
                self.task_c[qc],
                self.speed[qc],
                self.sign[qc],
                self.circ_r[ic],
                self.u1[ic],
                self.u2[ic],
                x[circ],
            )
        conv = np.flatnonzero(code == 2)
        if conv.size:
            qv = qs[conv]
            out[conv] += converge_batch(self.task_c[qv], self.conv_gain[qv], x[conv])
        if self.all_r.size:
            q = x[:, None, :] - self.all_c
            d = _dot(q, q) - self.field_r**2
            rows, cols = np.nonzero((d < self.shell[qs]) & self.avoid[qs])
            if rows.size:
                qr = qs[rows]
                terms = repel_pairs(
                    x[rows],
                    self.goal[qr],
                    self.all_c[cols],
                    self.field_r[cols],
                    self.shell[qr, cols],
                    self.normal[qr, cols],
                    band=self.band,
                )
                for j in range(self.dim):
                    out[:, j] += np.bincount(rows, weights=terms[:, j], minlength=x.shape[0])
        return out

    def _stall(self, i: int, x: Array, why: str) -> None:
        self.stall_t[i] = self.t_max[i]
        self.stall_x[i] = x
        self.stall_ok[i] = self.ck_t[i]
        self.stall_why[i] = why

    # -- mode entry --------------------------------------------------------------------------------
    def enter_all(self) -> None:
        while True:
            idx = np.flatnonzero(self.status == _ENTER)
            if idx.size == 0:
                return
            qs = self.q[idx]
            for qi in _distinct(qs):
                sel = idx[qs == qi]
                self.mode_t0[sel] = self.t[sel]
                kind = self.kinds.get(qi)
                if kind is None:
                    self._terminal(sel, self.names[qi])
                    continue
                run = kind.enter(sel)
                if run.size == 0:
                    continue
                self._start(run, kind)

    def _terminal(self, idx: IntArray, name: str) -> None:
        """done / violated: hold the position until the end of the trace (sampled at its start and end)."""
        lab = self.index[name]
        for i in idx.tolist():
            t = float(self.t[i])
            t_end = max(self.t_final, t)
            tt = np.array([t, t_end]) if t_end > t else np.array([t])  # constant: two samples suffice
            self.sample(
                np.full(len(tt), i), tt, np.repeat(self.y[i][None, :], len(tt), axis=0), np.full(len(tt), lab)
            )
            self.timeline[i].append(ModeRun(name, t, t_end, None, "end of the trace"))
            self.t[i] = t_end
        self.status[idx] = _OVER

    def _start(self, idx: IntArray, kind: _Kind) -> None:
        """Begin a solve on [t, t_bound] for ``idx``: f0, the initial step (scipy's rule), the events at t0."""
        lab = np.full(idx.size, self.index[kind.name])
        self.sample(idx, self.t[idx].copy(), self.y[idx].copy(), lab)
        t, y = self.t[idx], self.y[idx]
        span = self.t_bound[idx] - t
        integ = span > 0.0
        done_now = idx[~integ]
        if done_now.size:
            kind.leave(done_now, -1)
        idx, t, y, span = idx[integ], t[integ], y[integ], span[integ]
        if idx.size == 0:
            return
        alive = np.ones(idx.size, dtype=bool)
        f0 = self.rhs(idx, t, y, alive)
        scale = self.atol + np.abs(y) * self.rtol
        d0 = _rms(y / scale)
        d1 = _rms(f0 / scale)
        small = (d0 < 1e-5) | (d1 < 1e-5)
        with np.errstate(divide="ignore", invalid="ignore"):
            h0 = np.where(small, 1e-6, 0.01 * d0 / np.where(small, 1.0, d1))
        h0 = np.minimum(h0, span)
        y1 = y + h0[:, None] * f0
        f1 = self.rhs(idx, t + h0, y1, alive)
        d2 = _rms((f1 - f0) / scale) / h0
        tiny = (d1 <= 1e-15) & (d2 <= 1e-15)
        with np.errstate(divide="ignore"):
            h1 = np.where(tiny, np.maximum(1e-6, h0 * 1e-3), (0.01 / np.maximum(d1, d2)) ** (1.0 / 5.0))
        self.h_abs[idx] = np.minimum.reduce([100 * h0, h1, span, np.full(idx.size, self.max_step)])
        self.f[idx] = f0
        self.rejected[idx] = False
        g = self.events_at(kind, idx, t, y)
        self.g[idx, : g.shape[1]] = g
        self.status[idx] = _RUN
        self._end_stalls(idx[~alive])

    def events_at(self, kind: _Kind, idx: IntArray, t: Array, y: Array) -> Array:
        return np.stack([e.g(idx, t, self.view(e.on, y)) for e in kind.events], axis=1)

    # -- stalls ----------------------------------------------------------------------------------------
    def _end_stalls(self, idx: IntArray) -> None:
        for i in idx.tolist():
            name = self.names[self.q[i]]
            if self.cause[i] == "integrator":
                self.stay(i, name, None, self.reason[i])
                self.goto(np.array([i]), "violated")
                continue
            # The reference replays the mode up to the last normal progress t_ok and ends at the stall
            # point: the samples in between are dropped when the trajectories are assembled.
            t_ok = min(float(self.stall_ok[i]), float(self.stall_t[i]))
            st, sx = float(self.stall_t[i]), self.stall_x[i]
            self.cut[i] = (max(t_ok, float(self.mode_t0[i])), st)
            if np.all(np.isfinite(sx)):
                self.sample(np.array([i]), np.array([st]), sx[None, :].copy(), np.array([self.q[i]]))
                self.t[i], self.y[i] = st, sx
            c = self.centre(self.y[i : i + 1])[0]
            reason = (
                f"stalled in mode {name} at t = {self.t[i]:.4g} s, x = {np.round(c, 4).tolist()}: "
                f"{self.stall_why[i]}; nearest sets: {self.nearest(c)}"
            )
            cause = "budget" if "budget" in self.stall_why[i] else "stalled"
            self.fail(i, "stalled", reason, cause)
            self.stay(i, name, None, reason)
            self.goto(np.array([i]), "violated")

    # -- one lockstep attempt ---------------------------------------------------------------------------
    def attempt_compiled(self) -> None:
        """One accepted RK45 step of every running start, in the compiled kernel (retries included)."""
        idx = np.flatnonzero(self.status == _RUN)
        k = idx.size
        t, y, f = self.t[idx], self.y[idx], self.f[idx]
        h_abs = self.h_abs[idx]
        code = np.empty(k, dtype=np.int64)
        t_new, y_new, f_new = np.empty(k), np.empty((k, self.n)), np.empty((k, self.n))
        K = np.empty((k, 7, self.n))
        bad_x = np.zeros((k, self.n))
        step_rows(
            idx,
            self.q[idx],
            t,
            y,
            f,
            h_abs,
            self.t_bound[idx],
            float(self.max_step),
            float(self.rtol),
            float(self.atol),
            self.evals,
            self.t_max,
            self.ck_t,
            self.ck_evals,
            int(self.max_evals),
            self.tables(),
            code,
            t_new,
            y_new,
            f_new,
            K,
            bad_x,
        )
        self.h_abs[idx] = h_abs
        why = {
            1: "simulated time stopped advancing (step size collapsed)",
            2: f"budget of {self.max_evals} right-hand-side evaluations exhausted",
        }
        for r in np.flatnonzero(code != 0).tolist():
            i = int(idx[r])
            name = self.names[self.q[i]]
            if code[r] in why:
                self._stall(i, bad_x[r], why[int(code[r])])
            else:
                detail = (
                    "Required step size is less than spacing between numbers."
                    if code[r] == 3
                    else "non-finite field value"
                )
                self.fail(
                    i,
                    "failed",
                    f"the integrator failed in mode {name} at t = {self.t[i]:.6g}: {detail}",
                    "integrator",
                )
                if code[r] == 3:
                    self.stay(i, name, None, self.reason[i])
                    self.goto(np.array([i]), "violated")
                    continue
                self.stall_t[i] = -1.0
        ended = idx[(code == 1) | (code == 2) | (code == 4)]
        self._end_stalls(ended)
        acc = code == 0
        if not acc.any():
            return
        Ka = np.ascontiguousarray(K[acc].transpose(1, 0, 2))
        Q = np.stack([_comb(_P[:, j], Ka) for j in range(4)], axis=-1)
        self._accepted(idx[acc], t[acc], y[acc], t_new[acc], y_new[acc], f_new[acc], Q, t_new[acc] - t[acc])

    def attempt(self) -> None:
        idx = np.flatnonzero(self.status == _RUN)
        t, y, f = self.t[idx], self.y[idx], self.f[idx]
        fresh = ~self.rejected[idx]
        min_step = 10.0 * np.abs(np.nextafter(t, np.inf) - t)
        h_abs = self.h_abs[idx]
        h_abs = np.where(
            fresh, np.where(h_abs > self.max_step, self.max_step, np.maximum(h_abs, min_step)), h_abs
        )
        too_small = h_abs < min_step
        if too_small.any():
            for i in idx[too_small].tolist():
                name = self.names[self.q[i]]
                self.fail(
                    i,
                    "failed",
                    f"the integrator failed in mode {name} at t = {self.t[i]:.6g}: Required step size is less than spacing between numbers.",
                    "integrator",
                )
                self.stay(i, name, None, self.reason[i])
            self.goto(idx[too_small], "violated")
            keep = ~too_small
            idx, t, y, f, h_abs = idx[keep], t[keep], y[keep], f[keep], h_abs[keep]
        t_new = t + h_abs
        tb = self.t_bound[idx]
        t_new = np.where(t_new > tb, tb, t_new)
        h = t_new - t
        h_abs = np.abs(h)
        alive = np.ones(idx.size, dtype=bool)
        K = np.empty((7, idx.size, self.n))
        K[0] = f
        for s in range(1, 6):
            dy = _comb(_A[s], K) * h[:, None]
            K[s] = self.rhs(idx, t + _C[s] * h, y + dy, alive)
        y_new = y + h[:, None] * _comb(_B, K)
        f_new = self.rhs(idx, t + h, y_new, alive)
        K[6] = f_new
        scale = self.atol + np.maximum(np.abs(y), np.abs(y_new)) * self.rtol
        err = _comb(_E, K) * h[:, None] / scale
        err_norm = _rms(err)
        accept = err_norm < 1.0
        with np.errstate(divide="ignore"):
            grow = _SAFETY * err_norm**_EXPONENT
        factor = np.where(err_norm == 0.0, _MAX_FACTOR, np.minimum(_MAX_FACTOR, grow))
        factor = np.where(self.rejected[idx], np.minimum(1.0, factor), factor)
        self.h_abs[idx] = np.where(accept, h_abs * factor, h_abs * np.maximum(_MIN_FACTOR, grow))
        self.rejected[idx] = ~accept
        # stalled starts end here, their attempt discarded
        self._end_stalls(idx[~alive])
        acc = accept & alive
        a_idx = idx[acc]
        if a_idx.size == 0:
            return
        t_old, y_old = t[acc], y[acc]
        t1, y1, f1 = t_new[acc], y_new[acc], f_new[acc]
        Ka = K[:, acc, :]
        Q = np.stack([_comb(_P[:, j], Ka) for j in range(4)], axis=-1)  # (k, n, 4): K^T P
        self._accepted(a_idx, t_old, y_old, t1, y1, f1, Q, h[acc])

    def _accepted(
        self,
        a_idx: IntArray,
        t_old: Array,
        y_old: Array,
        t1: Array,
        y1: Array,
        f1: Array,
        Q: Array,
        hh: Array,
    ) -> None:
        """Accepted steps: events located on the dense output, samples recorded, exits taken."""
        self.t[a_idx], self.y[a_idx], self.f[a_idx] = t1, y1, f1
        self.steps[a_idx] += 1
        t_end = t1.copy()
        what = np.full(a_idx.size, -2)  # -2: continue, -1: time limit, ≥ 0: event
        qs = self.q[a_idx]
        for qi in _distinct(qs):
            sel = np.flatnonzero(qs == qi)
            kind = self.kinds[qi]
            ii = a_idx[sel]
            g_old = self.g[ii, : len(kind.events)]
            g_new = self.events_at(kind, ii, t1[sel], y1[sel])
            self.g[ii, : len(kind.events)] = g_new
            dirs = kind.directions
            up = (g_old <= 0) & (g_new >= 0)
            down = (g_old >= 0) & (g_new <= 0)
            active = (up & (dirs > 0)) | (down & (dirs < 0))
            roots = np.full(active.shape, np.inf)
            for e_i, ev in enumerate(kind.events):
                rows = np.flatnonzero(active[:, e_i])
                if rows.size:
                    r = sel[rows]
                    roots[rows, e_i] = _locate(
                        ev,
                        self.view,
                        ii[rows],
                        t_old[r],
                        t1[r],
                        y_old[r],
                        Q[r],
                        hh[r],
                        g_old[rows, e_i],
                        g_new[rows, e_i],
                    )
            any_ev = active.any(axis=1)
            first = np.argmin(roots, axis=1)
            what[sel[any_ev]] = first[any_ev]
            t_end[sel[any_ev]] = roots[any_ev, first[any_ev]]
            finished = ~any_ev & (t1[sel] == self.t_bound[ii])
            what[sel[finished]] = -1
        # samples of the steps (chords subdivided, as the reference resamples its dense output)
        ev_rows = what >= 0
        y_end = y1.copy()
        if ev_rows.any():
            y_end[ev_rows] = _dense(t_old[ev_rows], hh[ev_rows], y_old[ev_rows], Q[ev_rows], t_end[ev_rows])
        chord = np.sqrt(_dot(y_end - y_old, y_end - y_old))
        dt = t_end - t_old
        n_sub = np.maximum(np.maximum(np.ceil(2.0 * chord / self.ds), np.ceil(dt / self.dt_max)), 1).astype(
            np.int64
        )
        rep = np.repeat(np.arange(a_idx.size), n_sub)
        k = np.arange(rep.size) - np.repeat(np.cumsum(n_sub) - n_sub, n_sub) + 1
        ts = t_old[rep] + dt[rep] * k / n_sub[rep]
        last = np.cumsum(n_sub) - 1
        ts[last] = t_end
        xs = _dense(t_old[rep], hh[rep], y_old[rep], Q[rep], ts)
        xs[last] = y_end
        if not np.all(np.isfinite(xs)):
            raise SimulationError("non-finite state in the batch engine: the integrator diverged")
        self.sample(a_idx[rep], ts, xs, qs[rep])
        # exits
        self.t[a_idx[ev_rows]] = t_end[ev_rows]
        self.y[a_idx[ev_rows]] = y_end[ev_rows]
        for qi in _distinct(qs):
            kind = self.kinds[qi]
            for w in _distinct(what[(qs == qi) & (what > -2)]):
                kind.leave(a_idx[(qs == qi) & (what == w)], int(w))

    def run(self) -> list[BatchRun]:
        self.enter_all()
        while np.any(self.status == _RUN):
            if self.compiled and self.plain:
                self.attempt_compiled()
            else:
                self.attempt()
            self.enter_all()
        return self.results()

    # -- results ----------------------------------------------------------------------------------------
    def results(self) -> list[BatchRun]:
        """Every start's trajectory and statistics, assembled from the flat samples of the whole batch.

        The per-sample work (the clearance to every obstacle, the speeds) is done over all the starts'
        samples at once and reduced per start; a row's floats are the same as for the start alone.
        """
        idx = np.concatenate(self.s_idx)
        order = np.argsort(idx, kind="stable")
        idx = idx[order]
        t = np.concatenate(self.s_t)[order]
        x = np.concatenate(self.s_x)[order]
        lab = np.concatenate(self.s_lab)[order]
        # within a run of equal times the last sample wins (the next mode's first sample)
        keep = np.ones(t.size, dtype=bool)
        keep[:-1] = (t[1:] > t[:-1]) | (idx[1:] != idx[:-1])
        if self.cut:  # a stall's replayed samples are dropped (see _end_stalls)
            at = np.searchsorted(idx, np.arange(self.N + 1))
            for i, (lo, hi) in self.cut.items():
                ti = t[at[i] : at[i + 1]]
                keep[at[i] : at[i + 1]] &= ~((ti > lo) & (ti < hi))
        idx, t, states, lab = idx[keep], t[keep], x[keep], lab[keep]
        # the body centre (and the heading of a unicycle), as the reference's
        x, heading = self.centre(states), self.robot.heading(states)
        bounds = np.searchsorted(idx, np.arange(self.N + 1))
        first, count = bounds[:-1], np.diff(bounds)
        minima, min_cl, nearest = self._clearances(x, first, count)
        peak = self._peak_speeds(idx, t, x, first, count)
        labels = np.array(self.names, dtype=object)[lab].tolist()
        ev_items = list(self.ev_times.items())
        obstacles = tuple(self.world.obstacles)
        out: list[BatchRun] = []
        for i in range(self.N):
            a, b = int(bounds[i]), int(bounds[i + 1])
            ti, xi = t[a:b], x[a:b]
            events = {e: float(v[i]) for e, v in ev_items if not math.isnan(v[i])}
            out.append(
                BatchRun(
                    tuple(float(v) for v in xi[0]) if b > a else (),
                    Trajectory(ti, xi, tuple(labels[a:b]), events, None if heading is None else heading[a:b]),
                    tuple(self.timeline[i]),
                    events,
                    self.outcome[i],
                    self.reason[i],
                    self.cause[i],
                    min_cl[i],
                    nearest[i],
                    peak[i],
                    int(self.evals[i]),
                    int(self.steps[i]),
                    dict(zip(obstacles, minima[i], strict=True)),
                )
            )
        return out

    def _clearances(
        self, x: Array, first: IntArray, count: IntArray
    ) -> tuple[list[list[float]], list[float], list[str | None]]:
        """Per start: the least ‖x − c‖ − r over its samples for every obstacle, the minimum clearance of
        the body's surface (the least of them minus the body radius) and the obstacle where it is attained
        (the first sample, then the first obstacle, on a tie: the reference's argmin)."""
        obstacles = tuple(self.world.obstacles)
        if not obstacles:
            return [[] for _ in range(self.N)], [math.inf] * self.N, [None] * self.N
        rr = self.world.robot.radius
        per = np.empty((self.N, len(obstacles)))
        for j, o in enumerate(obstacles):
            ball = self.world.ball(o)
            q = x - np.asarray(ball.center, dtype=float)
            d = np.sqrt(_dot(q, q)) - ball.radius
            per[:, j] = np.minimum.reduceat(d, first)  # every start has a sample (its start)
        # subtracting rr is monotone in floating point: min(d) − rr is the least of the d − rr
        cl = per - rr
        best = np.min(cl, axis=1)
        j_best = np.argmin(cl, axis=1)
        ties = np.flatnonzero(np.sum(cl == best[:, None], axis=1) > 1)
        if ties.size:  # rare: resolved as one argmin over (sample, obstacle), sample-major
            centres = np.array([self.world.ball(o).center for o in obstacles], dtype=float)
            radii = np.array([self.world.ball(o).radius for o in obstacles], dtype=float)
            for i in ties.tolist():
                q = x[int(first[i]) : int(first[i] + count[i]), None, :] - centres
                j_best[i] = int(np.argmin(np.sqrt(_dot(q, q)) - radii - rr)) % len(obstacles)
        return per.tolist(), best.tolist(), [obstacles[j] for j in j_best.tolist()]

    def _peak_speeds(
        self, idx: IntArray, t: Array, x: Array, first: IntArray, count: IntArray
    ) -> list[float]:
        """Per start: the largest speed between consecutive samples (0 for a single sample)."""
        peak = np.zeros(self.N)
        own = count > 1
        if own.any():
            dt = np.diff(t)
            speed = np.linalg.norm(np.diff(x, axis=0), axis=1) / np.where(dt > 0, dt, np.inf)
            speed[idx[1:] != idx[:-1]] = -np.inf  # the pair from one start's last sample to the next's first
            # a start's pairs are first … first + count − 2; its reduceat segment runs on to the next such
            # start's first pair over masked pairs only
            peak[own] = np.maximum.reduceat(speed, first[own])
        return peak.tolist()


def _dense(t_old: Array, h: Array, y_old: Array, Q: Array, t: Array) -> Array:
    """RK45's dense output y_old + h·Q·[s, s², s³, s⁴], s = (t − t_old)/h, per row."""
    s = (t - t_old) / h
    p = np.stack([s, s * s, s**3, s**4], axis=1)
    acc = Q[:, :, 0] * s[:, None]
    for j in range(1, 4):
        acc = acc + Q[:, :, j] * p[:, j : j + 1]
    return y_old + h[:, None] * acc


def _dot(a: Array, b: Array) -> Array:
    """Σⱼ aⱼbⱼ over the last axis, term by term in a fixed order (so a row's value never depends on
    the other rows of the batch, as BLAS or einsum kernels may)."""
    acc = a[..., 0] * b[..., 0]
    for j in range(1, a.shape[-1]):
        acc = acc + a[..., j] * b[..., j]
    return acc


def _rms(v: Array) -> Array:
    """scipy's ``norm(v)/√n`` per row (the RMS norm of the step-size control)."""
    out: Array = np.sqrt(_dot(v, v) / v.shape[-1])
    return out


def _comb(coef: Array, K: Array) -> Array:
    """Σₛ coef[s]·K[s] over the stages with a non-zero coefficient, in stage order."""
    acc: Array | None = None
    for j, c in enumerate(coef.tolist()):
        if c != 0.0:
            acc = c * K[j] if acc is None else acc + c * K[j]
    assert acc is not None
    return acc


def _locate(
    ev: _Ev,
    view: Callable[[str, Array], Array],
    idx: IntArray,
    t_old: Array,
    t_new: Array,
    y_old: Array,
    Q: Array,
    h: Array,
    ga: Array,
    gb: Array,
) -> Array:
    """Roots of g(t, y(t)) on [t_old, t_new] per row, bracketed by a sign change, to a few ulps
    (``solve_ivp`` uses ``brentq`` with xtol = rtol = 4ε): Illinois steps, every fourth a bisection."""
    a, b, ga, gb = t_old.copy(), t_new.copy(), ga.copy(), gb.copy()
    side = np.zeros(a.size, dtype=np.int64)
    root = np.where(ga == 0.0, a, np.where(gb == 0.0, b, np.nan))
    open_ = np.isnan(root)
    for it in range(400):
        o = np.flatnonzero(open_)
        if o.size == 0:
            break
        tol = 4 * _EPS * np.maximum(np.abs(a[o]), np.abs(b[o])) + 4 * _EPS
        conv = (b[o] - a[o]) <= tol
        if conv.any():
            oc = o[conv]
            root[oc] = np.where(np.abs(ga[oc]) < np.abs(gb[oc]), a[oc], b[oc])
            open_[oc] = False
            o = o[~conv]
            if o.size == 0:
                break
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            c = (a[o] * gb[o] - b[o] * ga[o]) / (gb[o] - ga[o])
        bad = ~np.isfinite(c) | (c <= a[o]) | (c >= b[o])
        if it % 4 == 3:
            bad[:] = True
        c = np.where(bad, 0.5 * (a[o] + b[o]), c)
        gc = ev.g(idx[o], c, view(ev.on, _dense(t_old[o], h[o], y_old[o], Q[o], c)))
        zero = gc == 0.0
        root[o[zero]] = c[zero]
        open_[o[zero]] = False
        same_a = (np.sign(gc) == np.sign(ga[o])) & ~zero
        other = ~same_a & ~zero
        ia, ib = o[same_a], o[other]
        gb[ia] = np.where(side[ia] == 1, gb[ia] * 0.5, gb[ia])
        a[ia], ga[ia], side[ia] = c[same_a], gc[same_a], 1
        ga[ib] = np.where(side[ib] == -1, ga[ib] * 0.5, ga[ib])
        b[ib], gb[ib], side[ib] = c[other], gc[other], -1
    root[open_] = 0.5 * (a[open_] + b[open_])
    return root


def simulate_batch(
    h: HybridAutomaton,
    world: World,
    starts: Sequence[Sequence[float]] | Array,
    *,
    t_final: float,
    engine: str = "auto",
    disturbance_seeds: Sequence[int] | None = None,
) -> list[BatchRun]:
    """Run the automaton from every start (rows of ``starts``) until ``t_final``, together.

    The result for each start is what :func:`mitlnav.control.simulate.simulate` reports for it
    (same outcome, event times and clearances to the integrator's tolerance), without wall time —
    for every robot of :mod:`mitlnav.control.robots` (the single integrator with or without a
    speed limit, the unicycle) and under the world's ``simulation.disturbance``.

    ``starts`` has shape (N, n), the body centres; a unicycle's rows may also be full states
    (x, y, θ), else it starts facing the first goal (:func:`~mitlnav.control.flows.initial_heading`).
    ``disturbance_seeds`` (N integers) gives each run its own seed of the world's disturbance (row i
    flies exactly the w(t) that :func:`simulate` flies with ``simulation.disturbance.seed =
    disturbance_seeds[i]``); by default every row uses the world's seed.

    Raises
    ------
    SimulationError
        For a mode kind the engine does not know, bad starts or seeds, or a non-finite state.
    """
    x0 = np.asarray(starts, dtype=float)
    robot = kinematics(world.robot, world.dimension)
    sizes = sorted({world.dimension, robot.state_size})
    if x0.ndim != 2 or x0.shape[1] not in sizes:
        want = " or ".join(f"(N, {m})" for m in sizes)
        raise SimulationError(f"starts must have shape {want}, got {x0.shape}")
    if not np.all(np.isfinite(x0)):
        raise SimulationError("starts must be finite")
    if x0.shape[0] == 0:
        return []
    if engine not in ("auto", "numba", "numpy"):
        raise ValueError(f"engine must be auto, numba or numpy, got {engine!r}")
    if engine == "numba" and not kernels.available():
        raise SimulationError("the numba field kernel is not available (numba is not installed)")
    if x0.shape[1] != robot.state_size:
        x0 = np.array([robot.initial(x, initial_heading(h, world, x)) for x in x0], dtype=float)
    d = world.simulation.disturbance
    if disturbance_seeds is None:
        seeds: list[int] = [d.seed if d is not None else 0] * len(x0)
    else:
        seeds = [int(v) for v in disturbance_seeds]
        if len(seeds) != len(x0) or any(v < 0 for v in seeds):
            raise SimulationError(f"disturbance_seeds must be {len(x0)} non-negative integers")
    compiled = engine != "numpy" and kernels.available()
    return _Engine(h, world, x0, t_final, compiled, disturbance_rows(d, world.dimension, seeds)).run()
