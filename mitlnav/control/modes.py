"""The rules of each mode kind, once, for every engine: entry, guards, exits and the field's terms.

Responsibility: ``Fleet, Mode → Rule``. A rule holds, for one mode of the automaton (Def. 4), what
happens when starts enter it (a guard already true fires at once; a deadline already passed is a
violation; u_γ's phase of eqs. 7–9 is set from the state and the time left), its terminal guards as
zero-crossing functions ``g(idx, t, x)`` over arrays of N ≥ 1 starts (the reach guard, a
collision with an avoided set, leaving the workspace or u_γ's funnel), where each exit leads (τᵢ :=
t on entering a region, ``violated`` with the reason otherwise), and the terms of its field that it
registers in the fleet's tables (u_γ of eq. 15, a Section V task law, u_β of eqs. 29–32). The
reference simulator (``solve_ivp``, :mod:`mitlnav.control.simulate`), the batch engine (lockstep
RK45, :mod:`mitlnav.control.batch`) and the sampled-data executor
(:mod:`mitlnav.control.executor`) all drive a :class:`~mitlnav.control.fleet.Fleet` through these
rules and nothing else; they own only the integration (or the control loop) and event location.

The kinds: :class:`Reach` (also leave modes, whose goal is a point), :class:`Leg` (a via-point of a
guided reach), :class:`Task`, :class:`Wait`; ``done`` and ``violated`` hold position to the end
(:func:`terminal`). numpy only.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mitlnav.control.fields import attract_xi_batch, circle_plane_batch
from mitlnav.control.fleet import TASK_CIRCLE, TASK_CONVERGE, Fleet, LegRun, Status
from mitlnav.control.flows import VIA_DEPTH, ModeRun, guard_radius
from mitlnav.control.rk45 import dot
from mitlnav.errors import SimulationError
from mitlnav.plan.automaton import Guard, Mode, Reset
from mitlnav.plan.bounds import At, number_text
from mitlnav.plan.guidance import GuidanceError, approach, approach_trapped, guide_of
from mitlnav.world.geometry import mode_delta, task_delta
from mitlnav.world.inflate import aim_radius, loop_allowance
from mitlnav.world.model import CIRCLE_RADIAL_GAIN, HOLD_PULL, Ball, Circle, Converge

__all__ = [
    "Guardfn",
    "Rule",
    "Reach",
    "Leg",
    "Task",
    "Wait",
    "rules",
    "enter_all",
    "terminal",
    "hold",
    "distinct",
    "stalled",
    "failed",
    "EXITS",
    "TIME_LIMIT",
]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: What an exit of a mode's integration is: a terminal guard's number in :attr:`Rule.guards`, or the
#: end of its time bound (the deadline of a reach, the clock of a task).
TIME_LIMIT = -1

#: Why a run was violated, for each terminal guard that is not the mode's own entry guard.
EXITS = {
    "collision": "entered an avoided set",
    "workspace": "left the workspace",
    "funnel": "left the prescribed-performance funnel (ξ ≥ 1)",
}


@dataclass(frozen=True)
class Guardfn:
    """A terminal guard of a mode: g(idx, t, x) crosses zero in ``direction`` (+1 upward, −1 downward,
    as ``solve_ivp``'s events) when the mode must end. ``x`` is the robot's controlled point
    (``on = "point"``: the reach guard and the funnel) or its body centre (``"centre"``: collisions and
    the workspace). ``one``, where given, is the same guard for one start ``i`` at one time and one
    point (a list of floats), in floats: the same value, without numpy's per-call cost (the executor's
    tick; ``g`` uses it for a single state)."""

    name: str
    direction: float
    g: Callable[[IntArray, Array, Array], Array]
    on: str = "centre"
    one: Callable[[int, float, list[float]], float] | None = None


def _arrayed(
    one: Callable[[int, float, list[float]], float], many: Callable[[IntArray, Array, Array], Array]
) -> Callable[[IntArray, Array, Array], Array]:
    """The array guard ``many``, through ``one`` for a single state (the same floats)."""

    def g(idx: IntArray, t: Array, x: Array) -> Array:
        if x.shape[0] == 1:
            return np.array([one(int(idx[0]), float(t[0]), x[0].tolist())])
        return many(idx, t, x)

    return g


def _dist(p: list[float], c: list[float] | None) -> float:
    """‖p − c‖ (‖p‖ for ``c`` None) in plain floats, summed in :func:`~mitlnav.control.rk45.dot`'s
    order: the same float as the array guards give for one state."""
    acc = 0.0
    for k, v in enumerate(p):
        d = v if c is None else v - c[k]
        acc = d * d if k == 0 else acc + d * d
    return math.sqrt(acc)


class Rule:
    """One mode's rules (see the module docstring); subclasses per kind."""

    #: A mode whose field is zero and whose only exit is its clock (a wait): engines may jump to its end.
    static = False

    def __init__(self, fleet: Fleet, mode: Mode) -> None:
        self.fleet = fleet
        self.mode = mode
        self.name = mode.name
        self.qi = fleet.index[mode.name]
        self.guards: list[Guardfn] = []
        self.succ: dict[str, tuple[str, Guard, Reset]] = {
            g.kind: (tgt, g, r) for tgt, g, r in fleet.h.successors(mode.name)
        }
        w = fleet.world
        grown = fleet.grown  # the controllers see the sets grown by the body and the margin
        fl = mode.flow
        avoided = fl.avoid
        # x_d of u_β: the region, the point goal of a leave mode, or a leg's via-point
        goal: str | Ball | None = fl.goal if fl.point is None else fl.point.ball()
        self.repel: tuple[Array, float] | None = None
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
            self.repel = (np.asarray(centre, dtype=float), float(delta))
            for name in avoided:
                fleet.avoid[self.qi, fleet.set_index[name]] = True
        self.has_avoid = bool(avoided)
        if avoided:
            cols = np.array([fleet.set_index[n] for n in avoided])
            av_c, av_r = fleet.all_c[cols], fleet.all_r[cols] + w.robot.radius
            av_cl, av_rl = av_c.tolist(), av_r.tolist()

            if av_c.shape[1] == 2:
                av_flat = [(c0, c1, r) for (c0, c1), r in zip(av_cl, av_rl, strict=True)]

                def hit1(i: int, t: float, p: list[float]) -> float:
                    x0, x1 = p
                    best = math.inf
                    for c0, c1, r in av_flat:  # dot's order: the array guard's float
                        d0, d1 = x0 - c0, x1 - c1
                        v = math.sqrt(d0 * d0 + d1 * d1) - r
                        if v < best:
                            best = v
                    return best

            else:

                def hit1(i: int, t: float, p: list[float]) -> float:
                    return float(min(_dist(p, c) - r for c, r in zip(av_cl, av_rl, strict=True)))

            def hit(idx: IntArray, t: Array, x: Array) -> Array:
                q = x[:, None, :] - av_c
                out: Array = np.min(np.sqrt(dot(q, q)) - av_r, axis=1)
                return out

            self.hit, self.hit1 = _arrayed(hit1, hit), hit1
        r_w = w.workspace_radius - w.robot.radius

        def out1(i: int, t: float, p: list[float]) -> float:
            return r_w - _dist(p, None)

        def out(idx: IntArray, t: Array, x: Array) -> Array:
            return r_w - np.sqrt(dot(x, x))

        self.out, self.out1 = _arrayed(out1, out), out1

    @functools.cached_property
    def directions(self) -> Array:
        """The guards' crossing directions, as an array (the guards are fixed once the rule is built)."""
        return np.array([e.direction for e in self.guards], dtype=float)

    def enter(self, idx: IntArray) -> IntArray:
        """Set up the starts ``idx`` entering the mode; return those that integrate (or fly) in it."""
        raise NotImplementedError

    def leave(self, idx: IntArray, what: int) -> None:
        """The starts ``idx`` ended their stay with guard number ``what`` (:data:`TIME_LIMIT`: the bound)."""
        raise NotImplementedError

    def _start_repel(self, idx: IntArray) -> None:
        if self.repel is not None and idx.size:
            self.fleet.set_repel(idx, *self.repel)

    def _violate(self, idx: IntArray, name: str) -> None:
        f = self.fleet
        for i in idx.tolist():
            d = EXITS[name]
            if name == "collision":
                d = f"{d}: {f.nearest(f.centre(f.y[i]), 1)}"
            f.stay(i, self.name, None, d)
            f.fail(i, "violated", f"{self.name} at t = {f.t[i]:.4g} s: {d}", name)
        f.goto(idx, "violated")

    def _late(self, idx: IntArray, deadline: Array, what: str) -> None:
        f = self.fleet
        for i, dl in zip(idx.tolist(), deadline.tolist(), strict=True):
            f.stay(i, self.name, None, f"{what} expired on entry", zero=True)
            f.fail(i, "violated", f"{self.name}: {what} t = {number_text(dl)} s passed on entry", "deadline")
        f.goto(idx, "violated")


class Reach(Rule):
    """Reach mode: u_γ(region, by deadline) + Σu_β; guard x ∈ region (t ≥ releases), deadline expiry.

    On entry the invariant is checked before the guard: a start that enters after the deadline is
    violated even when it is already inside; one already inside (at or before the deadline) fires the
    guard at once, with zero dwell. A reach the automaton marks to be routed (``flow.guide``,
    docs/guidance.md) runs the slide predictor from the robot's actual point on entry and, when the
    straight approach would be trapped, flies the route's legs first — u_γ to each via-point by its
    share of the time left, labelled ``reach:A@1``, ``reach:A@2``, … — then the final approach. Where
    the robot can be pushed off its way (:attr:`Fleet.check_period` finite), the route is checked
    every period: a robot more than a quarter of the route's clearance off its leg, or one whose
    straight approach has become trapped, is routed afresh from where it is."""

    def __init__(self, fleet: Fleet, mode: Mode) -> None:
        super().__init__(fleet, mode)
        self.tgt, guard, reset = self.succ["enter"]
        self.guard, self.reset = guard, reset
        w = fleet.world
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
        self.route_guide = (
            guide_of(w, mode, fl.guide) if fl.guide is not None and mode.kind == "reach" else None
        )
        fleet.has_att[self.qi] = True
        rg, gc = self.r_guard, self.g_centre
        gcl = gc.tolist()

        def inside1(i: int, t: float, p: list[float]) -> float:
            return min(rg - _dist(p, gcl), t - float(fleet.release[i]))

        def inside(idx: IntArray, t: Array, x: Array) -> Array:
            d = x - gc
            out: Array = np.minimum(rg - np.sqrt(dot(d, d)), t - fleet.release[idx])
            return out

        def arrive1(i: int, t: float, p: list[float]) -> float:
            near = float(fleet.guard_r[i]) - _dist(p, fleet.guard_c[i].tolist())
            return min(near, t - float(fleet.release[i]))

        def arrive(idx: IntArray, t: Array, x: Array) -> Array:
            d = x - fleet.guard_c[idx]
            out: Array = np.minimum(fleet.guard_r[idx] - np.sqrt(dot(d, d)), t - fleet.release[idx])
            return out

        def funnel1(i: int, t: float, p: list[float]) -> float:
            return (1.0 - 1e-9) - fleet.xi1(i, t, p)

        def funnel(idx: IntArray, t: Array, x: Array) -> Array:
            return (1.0 - 1e-9) - fleet.xi(idx, t, x)

        routed = self.route_guide is not None
        enter1 = arrive1 if routed else inside1
        self.guards = [Guardfn("enter", 1.0, _arrayed(enter1, arrive if routed else inside), "point", enter1)]
        if self.has_avoid:
            self.guards.append(Guardfn("collision", -1.0, self.hit, "centre", self.hit1))
        self.guards += [
            Guardfn("workspace", -1.0, self.out, "centre", self.out1),
            Guardfn("funnel", -1.0, _arrayed(funnel1, funnel), "point", funnel1),
        ]
        if self.route_guide is not None and math.isfinite(fleet.check_period):

            def check1(i: int, t: float, p: list[float]) -> float:
                return float(fleet.check_at[i]) - t

            def check(idx: IntArray, t: Array, x: Array) -> Array:
                out: Array = fleet.check_at[idx] - t
                return out

            self.guards.append(Guardfn("check", -1.0, _arrayed(check1, check), "point", check1))
        self.inside = _arrayed(inside1, inside)

    def deadline(self, idx: IntArray) -> Array:
        fl = self.mode.flow
        if fl.deadline is None:
            return np.full(idx.shape, np.inf)
        return self.fleet.resolve(fl.deadline, idx)

    def enter(self, idx: IntArray) -> IntArray:
        f = self.fleet
        t, x = f.t[idx], f.point(f.y[idx])
        deadline = self.deadline(idx)
        rel = np.full(idx.shape, -np.inf)
        for b in self.guard.not_before:
            rel = np.maximum(rel, f.resolve(b, idx))
        f.release[idx] = rel
        already = self.inside(idx, t, x) >= -1e-9 * max(1.0, self.g_radius)
        late = (deadline < t) | (~already & (deadline <= t))
        self._late(idx[late], deadline[late], "deadline")
        fire = idx[already & ~late]
        if fire.size:
            f.set_event(self.reset.event, fire, f.t[fire])
            for i in fire.tolist():
                f.stay(i, self.name, self.reset.event, f"already in {self.goal_text} on entry", zero=True)
            f.goto(fire, self.tgt)
        run = idx[~already & ~late]
        self._route(run)
        return run

    # -- the way in: a route's legs, then the final approach ----------------------------------------
    def _route(self, idx: IntArray) -> None:
        """Plan the way in for the starts ``idx`` from where they are now, and start its first stretch."""
        f = self.fleet
        if self.route_guide is not None:
            for i in idx.tolist():
                self._plan(i, f.point(f.y[i : i + 1])[0])
        legs = idx[f.leg[idx] > 0]
        self._start_legs(legs)
        self._start_final(idx[f.leg[idx] == 0])
        if self.route_guide is not None:
            f.check_at[idx] = f.t[idx] + f.check_period

    def _plan(self, i: int, p: Array) -> None:
        """Start i's route from point p: the legs of :func:`~mitlnav.plan.guidance.approach`, or none
        (the straight approach is clear, or no route exists — then the paper's field is flown, noted)."""
        f = self.fleet
        g = self.route_guide
        assert g is not None
        f.routes[i], f.leg[i] = None, 0
        try:
            a = approach(g, self.ball, p)
        except GuidanceError as e:
            f.notes[i].append(
                f"mode {self.name} at t = {f.t[i]:.4g} s: {e}; the paper's field is flown unguided"
            )
            return
        if a is None or not a.route.via:
            return
        t = float(f.t[i])
        end = float(self.deadline(np.array([i]))[0])
        deadlines = [t + share * (end - t) if math.isfinite(end) else math.inf for share in a.shares]
        f.routes[i] = (a, deadlines)
        f.leg[i] = 1

    def _start_legs(self, idx: IntArray) -> None:
        """The starts ``idx`` fly leg ``fleet.leg`` of their route: u_γ to its via-point (a ball of the
        arrival radius ε, 0.1 % deep) by its deadline, u_β with x_d the via-point and the legs' δ."""
        f = self.fleet
        for i in idx.tolist():
            a, deadlines = f.routes[i]
            k = int(f.leg[i])
            via = np.asarray(a.route.via[k - 1], dtype=float)
            p = f.point(f.y[i : i + 1])
            ii = np.array([i])
            f.guard_c[i], f.guard_r[i], f.release[i] = via, a.radius, -np.inf
            f.t_bound[i] = min(deadlines[k - 1], f.t_final + 1e3)
            f.label[i] = f.label_of(f"{self.name}@{k}")
            f.mode_t0[i] = f.t[i]
            f.seg_a[i], f.seg_b[i] = p[0], via
            time_left = max(deadlines[k - 1] - f.deadline_budget, f.t[i] + 1e-9) - f.t[i]
            f.set_phase(ii, p, Ball(tuple(via.tolist()), a.radius), np.array([time_left]), VIA_DEPTH, None)
            f.set_repel(ii, via, a.delta)
            f.legs_flown[i].append(
                LegRun(f.labels[f.label[i]], tuple(via.tolist()), a.radius, deadlines[k - 1], a.reason)
            )

    def _start_final(self, idx: IntArray) -> None:
        """The starts ``idx`` fly the final approach: u_γ to the region (or the point goal) by the deadline."""
        if not idx.size:
            return
        f = self.fleet
        deadline = self.deadline(idx)
        x = f.point(f.y[idx])
        f.guard_c[idx], f.guard_r[idx] = self.g_centre, self.r_guard  # the releases were set on entry
        f.t_bound[idx] = np.minimum(deadline, f.t_final + 1e3)
        f.label[idx] = self.qi
        f.seg_a[idx], f.seg_b[idx] = x, self.centre
        aim_by = deadline - f.deadline_budget
        f.set_phase(
            idx,
            x,
            self.ball,
            np.maximum(aim_by, f.t[idx] + 1e-9) - f.t[idx],
            1.0 - self.r_guard / self.ball.radius,
            self.override,
        )
        guided = [i for i in idx.tolist() if f.routes[i] is not None]
        f.mode_t0[guided] = f.t[guided]  # the stay in the mode proper begins at the last via-point
        plain = np.array([i for i in idx.tolist() if f.routes[i] is None], dtype=np.int64)
        self._start_repel(plain)
        for i in guided:  # the last stretch of a route keeps the legs' δ, off the route's clearance
            a, _ = f.routes[i]
            f.set_repel(np.array([i]), self.repel[0] if self.repel is not None else self.centre, a.delta)

    def _relaunch(self, idx: IntArray) -> None:
        """The starts ``idx`` stay in the mode with a new stretch: the integration starts afresh."""
        self.fleet.status[idx] = Status.RESTART

    def leave(self, idx: IntArray, what: int) -> None:
        f = self.fleet
        in_leg = f.leg[idx] > 0
        if what == TIME_LIMIT:
            for i in idx[in_leg].tolist():
                name = f.labels[f.label[i]]
                via = [float(v) for v in f.guard_c[i]]
                f.stay(i, name, None, "leg deadline expired")
                f.fail(
                    i,
                    "violated",
                    f"{name}: via-point {via} not reached by the leg's deadline t = {f.t[i]:.4g} s",
                    "deadline",
                )
            what_text = self.mode.region if self.guard.goal is None else self.goal_text
            for i in idx[~in_leg].tolist():
                f.stay(i, self.name, None, "deadline expired")
                f.fail(
                    i,
                    "violated",
                    f"{self.name}: {what_text} not entered by its deadline t = {number_text(float(f.t[i]))} s",
                    "deadline",
                )
            f.goto(idx, "violated")
            return
        name = self.guards[what].name
        if name == "check":
            self._check(idx)
        elif name == "funnel":
            self._rearm(idx)
        elif name == "enter" and in_leg.any():
            self._arrived(idx[in_leg])
            self._entered(idx[~in_leg])
        elif name == "enter":
            self._entered(idx)
        else:
            self._violate(idx, name)

    def _rearm(self, idx: IntArray) -> None:
        """The robot left u_γ's funnel (ξ ≥ 1: held back by the speed limit, pushed by a disturbance, or
        late ticks of a sampled loop): Prop. 2's guarantee is gone, so a new funnel (eqs. 7–9) is set from
        where it is toward the same ball by the same deadline (the deadline guard then decides)."""
        f = self.fleet
        for i in idx.tolist():
            ii = np.array([i])
            p = f.point(f.y[ii])
            end = float(f.t_bound[i])
            time_left = max(end - f.deadline_budget, float(f.t[i]) + 1e-9) - float(f.t[i])
            c = tuple(float(v) for v in f.guard_c[i])
            if f.leg[i] > 0:
                f.set_phase(ii, p, Ball(c, float(f.guard_r[i])), np.array([time_left]), VIA_DEPTH, None)
            else:
                f.set_phase(
                    ii,
                    p,
                    self.ball,
                    np.array([time_left]),
                    1.0 - self.r_guard / self.ball.radius,
                    self.override,
                )
            f.notes[i].append(
                f"mode {f.labels[f.label[i]]} at t = {f.t[i]:.4g} s: the robot left u_γ's funnel (ξ ≥ 1); a new "
                f"funnel (eqs. 7–9) was set from there, by the same deadline"
            )
        self._relaunch(idx)

    def _entered(self, idx: IntArray) -> None:
        if not idx.size:
            return
        f = self.fleet
        f.set_event(self.reset.event, idx, f.t[idx])
        for i in idx.tolist():
            f.stay(
                i,
                self.name,
                self.reset.event,
                f"entered {self.goal_text}" if self.guard.goal is None else "left",
            )
        f.goto(idx, self.tgt)

    def _arrived(self, idx: IntArray) -> None:
        """The starts ``idx`` reached their leg's via-point: the next leg, or the final approach."""
        f = self.fleet
        for i in idx.tolist():
            f.stay(i, f.labels[f.label[i]], None, "at the via-point")
            a, _ = f.routes[i]
            f.leg[i] = f.leg[i] + 1 if f.leg[i] < len(a.route.via) else 0
        self._start_legs(idx[f.leg[idx] > 0])
        self._start_final(idx[f.leg[idx] == 0])
        self._relaunch(idx)
        self._inside_now(idx[f.leg[idx] == 0])

    def _inside_now(self, idx: IntArray) -> None:
        """Starts on a fresh final approach that are already inside the goal (a via-point can lie in its
        ball): the guard fires at once, as on entry."""
        if not idx.size:
            return
        f = self.fleet
        inside = self.inside(idx, f.t[idx], f.point(f.y[idx])) >= -1e-9 * max(1.0, self.g_radius)
        self._entered(idx[inside])

    def _check(self, idx: IntArray) -> None:
        """The periodic check of the way in (see the class docstring): re-route the starts pushed off it."""
        f = self.fleet
        g = self.route_guide
        assert g is not None
        p = f.point(f.y[idx])
        a_, b_ = f.seg_a[idx], f.seg_b[idx]
        d = b_ - a_
        dd = dot(d, d)
        s = np.clip(dot(p - a_, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
        off = np.sqrt(dot(p - a_ - s[:, None] * d, p - a_ - s[:, None] * d))
        guided = f.leg[idx] > 0
        guided |= np.array([f.routes[i] is not None for i in idx.tolist()], dtype=bool)
        slack = loop_allowance(f.world)  # a sampled loop's pose error may put it that far off at once
        tol = np.array(
            [
                (f.routes[i][0].clearance if f.routes[i] is not None else g.clearance) / 4.0 + slack
                for i in idx.tolist()
            ]
        )
        again: list[int] = []
        for j, i in enumerate(idx.tolist()):
            if guided[j]:
                if off[j] > tol[j]:
                    again.append(i)
            elif approach_trapped(g, self.ball, p[j]):
                again.append(i)
        for i in again:
            name = f.labels[f.label[i]]
            f.stay(i, name, None, "pushed off its way: routed afresh")
            f.mode_t0[i] = f.t[i]
            self._plan(i, f.point(f.y[i : i + 1])[0])
        moved = np.array(again, dtype=np.int64)
        if moved.size:
            self._start_legs(moved[f.leg[moved] > 0])
            self._start_final(moved[f.leg[moved] == 0])
        f.check_at[idx] = f.t[idx] + f.check_period
        self._relaunch(idx)
        self._inside_now(moved[f.leg[moved] == 0])


class Leg(Rule):
    """A leg of a guided reach: u_γ to a via-point by the leg's share of the deadline + Σu_β; guard
    ‖x − via‖ ≤ radius (no event), deadline expiry."""

    def __init__(self, fleet: Fleet, mode: Mode) -> None:
        super().__init__(fleet, mode)
        self.tgt, guard, _ = self.succ["arrive"]
        assert guard.point is not None and mode.flow.via is not None
        self.guard = guard
        self.point = np.asarray(guard.point, dtype=float)
        self.radius = float(guard.radius)
        self.ball = Ball(tuple(float(v) for v in mode.flow.via), self.radius)
        self.centre = np.asarray(mode.flow.via, dtype=float)
        fleet.has_att[self.qi] = True
        pt, rad = self.point, self.radius
        ptl = pt.tolist()

        def arrive1(i: int, t: float, p: list[float]) -> float:
            return rad - _dist(p, ptl)

        def arrive_many(idx: IntArray, t: Array, x: Array) -> Array:
            d = x - pt
            return rad - np.sqrt(dot(d, d))

        arrive = _arrayed(arrive1, arrive_many)

        def funnel(idx: IntArray, t: Array, x: Array) -> Array:
            return (1.0 - 1e-9) - attract_xi_batch(self.centre, fleet.phase(idx), fleet.t0[idx], t, x)

        self.guards = [Guardfn("enter", 1.0, arrive, "point", arrive1)]
        if self.has_avoid:
            self.guards.append(Guardfn("collision", -1.0, self.hit, "centre", self.hit1))
        self.guards += [
            Guardfn("workspace", -1.0, self.out, "centre", self.out1),
            Guardfn("funnel", -1.0, funnel, "point"),
        ]
        self.arrive = arrive

    def deadline(self, idx: IntArray) -> Array:
        fl = self.mode.flow
        assert fl.deadline is not None
        end = self.fleet.resolve(fl.deadline, idx)
        if fl.origin is None or fl.share >= 1.0:
            return end
        o = self.fleet.resolve(fl.origin, idx)
        return o + fl.share * (end - o)

    def enter(self, idx: IntArray) -> IntArray:
        f = self.fleet
        t, x = f.t[idx], f.point(f.y[idx])
        deadline = self.deadline(idx)
        there = self.arrive(idx, t, x) >= 0.0
        late = (deadline < t) | (~there & (deadline <= t))
        for i, dl in zip(idx[late].tolist(), deadline[late].tolist(), strict=True):
            f.stay(i, self.name, None, "leg deadline expired on entry", zero=True)
            f.fail(
                i, "violated", f"{self.name}: the leg's deadline t = {dl:.4g} s passed on entry", "deadline"
            )
        f.goto(idx[late], "violated")
        ok = idx[there & ~late]
        for i in ok.tolist():
            f.stay(i, self.name, None, "already at the via-point on entry", zero=True)
        f.goto(ok, self.tgt)
        go = ~there & ~late
        run = idx[go]
        f.t_bound[run] = np.minimum(deadline[go], f.t_final + 1e3)
        aim_by = deadline[go] - f.deadline_budget
        f.set_phase(run, x[go], self.ball, np.maximum(aim_by, f.t[run] + 1e-9) - f.t[run], VIA_DEPTH, None)
        self._start_repel(run)
        return run

    def leave(self, idx: IntArray, what: int) -> None:
        f = self.fleet
        if what == TIME_LIMIT:
            via = [float(v) for v in self.point]
            for i in idx.tolist():
                f.stay(i, self.name, None, "leg deadline expired")
                f.fail(
                    i,
                    "violated",
                    f"{self.name}: via-point {via} not reached by the leg's deadline t = {f.t[i]:.4g} s",
                    "deadline",
                )
            f.goto(idx, "violated")
        elif self.guards[what].name == "enter":
            for i in idx.tolist():
                f.stay(i, self.name, None, "at the via-point")
            f.goto(idx, self.tgt)
        elif self.guards[what].name == "funnel":  # as Reach._rearm: a new funnel from here, same deadline
            x = f.point(f.y[idx])
            left = np.maximum(f.t_bound[idx] - f.deadline_budget, f.t[idx] + 1e-9) - f.t[idx]
            f.set_phase(idx, x, self.ball, left, VIA_DEPTH, None)
            f.status[idx] = Status.RESTART
        else:
            self._violate(idx, self.guards[what].name)


class Wait(Rule):
    """Wait mode: hold still (ẋ = 0) until the clock guard; a robot inside a set it must avoid meanwhile
    is a violation (the planner never puts it there). The field is zero, so an engine may jump to the
    end (:attr:`static`); a control loop holds still until a tick at or after it."""

    static = True

    def __init__(self, fleet: Fleet, mode: Mode) -> None:
        super().__init__(fleet, mode)
        self.tgt, guard, _ = self.succ["elapsed"]
        self.end_at: At = guard.time  # type: ignore[assignment]
        free = mode.invariant.free_of
        self.free_c = np.array([fleet.world.ball(n).center for n in free], dtype=float).reshape(
            len(free), fleet.dim
        )
        self.free_r = np.array([fleet.world.ball(n).radius for n in free], dtype=float)

    def enter(self, idx: IntArray) -> IntArray:
        f = self.fleet
        t, x = f.t[idx], f.centre(f.y[idx])
        if self.end_at.is_infinite:
            end = np.maximum(f.t_final, t)
        else:
            end = np.maximum(t, f.resolve(self.end_at, idx))
        inside = np.zeros(idx.size, dtype=bool)
        if self.free_r.size:
            q = x[:, None, :] - self.free_c
            inside = np.any(np.sqrt(dot(q, q)) - self.free_r <= 0.0, axis=1)
        for i in idx[inside].tolist():
            d = f"waits inside an avoided set: {f.nearest(f.centre(f.y[i]), 1)}"
            f.stay(i, self.name, None, d, zero=True)
            f.fail(i, "violated", f"{self.name} at t = {f.t[i]:.4g} s: {d}", "collision")
        f.goto(idx[inside], "violated")
        run = idx[~inside]
        f.t_bound[run] = end[~inside]
        return run

    def leave(self, idx: IntArray, what: int) -> None:
        f = self.fleet
        for i in idx.tolist():
            f.stay(i, self.name, None, "wait over")
        f.goto(idx, self.tgt)


class Task(Rule):
    """Task mode: u_ψ(region) + Σu_β until the clock guard t ≥ τ + d (a hair after).

    A task longer than the work budget left can integrate is a ``failed`` run at once (RK45 makes at
    most ``max_step`` of progress per six evaluations), in every engine."""

    def __init__(self, fleet: Fleet, mode: Mode) -> None:
        super().__init__(fleet, mode)
        self.tgt, guard, _ = self.succ["elapsed"]
        self.end_at: At = guard.time  # type: ignore[assignment]
        fl = mode.flow
        assert fl.task is not None
        region = fleet.world.regions[fl.task]
        self.task = region.task
        self.centre = np.asarray(region.ball.center, dtype=float)
        fleet.task_c[self.qi] = self.centre
        # as task_field: under a disturbance ‖w‖ ≤ d a circle runs at most at aim − d/k_radial
        d = fleet.world.simulation.disturbance
        bound = d.bound if d is not None else 0.0
        self.cap = aim_radius(fleet.world, fl.task) - bound / CIRCLE_RADIAL_GAIN if bound > 0.0 else None
        if isinstance(self.task, Circle):
            fleet.task_code[self.qi] = TASK_CIRCLE
            fleet.speed[self.qi] = self.task.speed
            fleet.sign[self.qi] = 1.0 if self.task.direction == "clockwise" else -1.0
        elif isinstance(self.task, Converge):
            fleet.task_code[self.qi] = TASK_CONVERGE
            fleet.conv_gain[self.qi] = self.task.gain
        elif bound > 0.0:
            # a hold under a disturbance ‖w‖ ≤ d: u = 0 leaves w to push the robot out of the region, so
            # the hold pulls toward the centre by the finite-time law with k = HOLD_PULL·d/√aim; ‖e‖
            # shrinks wherever k√‖e‖ > d, i.e. outside the ball of radius aim/HOLD_PULL², and the
            # robot keeps at least the depth it entered at (docs/numerics.md §7)
            fleet.task_code[self.qi] = TASK_CONVERGE
            fleet.conv_gain[self.qi] = HOLD_PULL * bound / math.sqrt(aim_radius(fleet.world, fl.task))
        if self.has_avoid:
            self.guards.append(Guardfn("collision", -1.0, self.hit, "centre", self.hit1))
        self.guards.append(Guardfn("workspace", -1.0, self.out, "centre", self.out1))

    def enter(self, idx: IntArray) -> IntArray:
        f = self.fleet
        t = f.t[idx]
        if self.end_at.is_infinite:
            limit = np.maximum(f.t_final, t)
        else:
            end = f.resolve(self.end_at, idx)
            # the clock guard t ≥ τ + d fires a hair after τ + d: the task is then active on the whole
            # closed window [τ, τ + d] whatever the rounding of τ + d in the monitor
            limit = end + 1e-9 * np.maximum(1.0, np.abs(end))
        f.t_bound[idx] = limit
        opts = f.world.simulation
        needed = 6.0 * (limit - t) / opts.max_step
        over = needed > opts.max_rhs_evaluations - f.evals[idx]
        for i, nd in zip(idx[over].tolist(), needed[over].tolist(), strict=True):
            left = int(opts.max_rhs_evaluations - f.evals[i])
            why = (
                f"mode {self.name} lasts {f.t_bound[i] - f.t[i]:.6g} s from t = {f.t[i]:.6g} s: with "
                f"simulation.max_step = {opts.max_step:g} s that is at least {nd:.3g} right-hand-side "
                f"evaluations, more than the {left} left of simulation.max_rhs_evaluations = "
                f"{opts.max_rhs_evaluations}; raise simulation.max_rhs_evaluations (or max_step) in the "
                "world file, or shorten the task"
            )
            f.stay(i, self.name, None, why, zero=True)
            f.fail(i, "failed", why, "budget")
        f.goto(idx[over], "violated")
        idx = idx[~over]
        if isinstance(self.task, Circle) and idx.size:
            d_a, u1, u2 = circle_plane_batch(self.centre, f.point(f.y[idx]))
            if self.cap is not None:  # CircleTask.at's max_radius under a disturbance
                d_a = np.minimum(d_a, self.cap)
            f.circ_r[idx], f.u1[idx], f.u2[idx] = d_a, u1, u2
            f.epoch[idx] += 1
        self._start_repel(idx)
        return idx

    def leave(self, idx: IntArray, what: int) -> None:
        f = self.fleet
        if what == TIME_LIMIT:
            for i in idx.tolist():
                f.stay(i, self.name, None, "task completed")
            f.goto(idx, self.tgt)
        else:
            self._violate(idx, self.guards[what].name)


_KINDS: dict[str, type[Rule]] = {"reach": Reach, "leave": Reach, "leg": Leg, "task": Task, "wait": Wait}


def rules(fleet: Fleet) -> dict[int, Rule]:
    """The rule of every mode of the fleet's automaton that moves or waits (``done`` and ``violated`` have
    none: :func:`terminal`), by mode number; their field terms are registered in the fleet's tables."""
    out: dict[int, Rule] = {}
    for i, q in enumerate(fleet.names):
        m = fleet.h.mode(q)
        if m.kind in _KINDS:
            out[i] = _KINDS[m.kind](fleet, m)
        elif m.kind not in ("done", "violated"):
            raise SimulationError(f"no engine flies mode kind {m.kind!r} (mode {q})")
    return out


def terminal(fleet: Fleet, idx: IntArray, name: str) -> None:
    """done / violated: hold the position until the end of the trace (sampled at its start and end)."""
    lab = fleet.index[name]
    for i in idx.tolist():
        t = float(fleet.t[i])
        t_end = max(fleet.t_final, t)
        tt = np.array([t, t_end]) if t_end > t else np.array([t])  # constant: two samples suffice
        fleet.sample(
            np.full(len(tt), i), tt, np.repeat(fleet.y[i][None, :], len(tt), axis=0), np.full(len(tt), lab)
        )
        fleet.timeline[i].append(ModeRun(name, t, t_end, None, "end of the trace"))
        fleet.t[i] = t_end
    fleet.status[idx] = Status.OVER


def enter_all(
    fleet: Fleet, by_mode: dict[int, Rule], *, jump_static: bool = True
) -> list[tuple[Rule, IntArray]]:
    """Apply the entry rules to every start whose entry is due, repeatedly (a guard already true moves a
    start on at once), until each start runs in a mode or has ended; returns the starts to run, by rule.

    A static mode (a wait) is not integrated: with ``jump_static`` its starts hold still, sampled at
    both ends, and leave by its clock at once; without it (a control loop, whose clock is its ticks)
    they run in it like any other mode."""
    started: list[tuple[Rule, IntArray]] = []
    again = np.flatnonzero(fleet.status == Status.RESTART)  # a new stretch in the same mode
    if again.size:
        qs = fleet.q[again]
        for qi in distinct(qs):
            sel = again[qs == qi]
            fleet.status[sel] = Status.RUN
            started.append((by_mode[qi], sel))
    while True:
        idx = np.flatnonzero(fleet.status == Status.ENTER)
        if idx.size == 0:
            return started
        qs = fleet.q[idx]
        for qi in distinct(qs):
            sel = idx[qs == qi]
            fleet.mode_t0[sel] = fleet.t[sel]
            rule = by_mode.get(qi)
            if rule is None:
                terminal(fleet, sel, fleet.names[qi])
                continue
            run = rule.enter(sel)
            if run.size == 0:
                continue
            if rule.static and jump_static:
                hold(fleet, rule, run)
                continue
            fleet.status[run] = Status.RUN
            started.append((rule, run))


def hold(fleet: Fleet, rule: Rule, idx: IntArray) -> None:
    """A static mode's starts stay where they are until its time bound, and leave by its clock."""
    lab = rule.qi
    for i in idx.tolist():
        t_i, e = float(fleet.t[i]), float(fleet.t_bound[i])
        tt = np.array([t_i, e]) if e > t_i else np.array([t_i])
        fleet.sample(
            np.full(tt.size, i), tt, np.repeat(fleet.y[i][None, :], tt.size, axis=0), np.full(tt.size, lab)
        )
        fleet.t[i] = max(e, t_i)
    rule.leave(idx, TIME_LIMIT)


def distinct(a: IntArray) -> list[int]:
    """The distinct values of ``a`` in increasing order (``np.unique``), without its sort when they are
    all one value — a single start, or a chunk in lockstep in one mode, every step."""
    if a.size == 0:
        return []
    first = a.flat[0]
    if a.size == 1 or bool((a == first).all()):
        return [int(first)]
    return [int(v) for v in np.unique(a)]


def stalled(fleet: Fleet, i: int, why: str) -> None:
    """Start i stalled (a watchdog fired, ``why``) where it now is: the run ends ``stalled`` there, with
    the mode, the time, the place and the nearest sets in its reason."""
    name = fleet.labels[fleet.label[i]]
    c = fleet.centre(fleet.y[i : i + 1])[0]
    reason = (
        f"stalled in mode {name} at t = {fleet.t[i]:.4g} s, x = {np.round(c, 4).tolist()}: "
        f"{why}; nearest sets: {fleet.nearest(c)}"
    )
    fleet.fail(i, "stalled", reason, "budget" if "budget" in why else "stalled")
    fleet.stay(i, name, None, reason)
    fleet.goto(np.array([i]), "violated")


def failed(fleet: Fleet, i: int, detail: str) -> None:
    """Start i's integrator failed (``detail``): the run ends ``failed`` where it is."""
    name = fleet.labels[fleet.label[i]]
    fleet.fail(
        i, "failed", f"the integrator failed in mode {name} at t = {fleet.t[i]:.6g}: {detail}", "integrator"
    )
    fleet.stay(i, name, None, fleet.reason[i])
    fleet.goto(np.array([i]), "violated")
