"""Refusals before a run: worlds in which no plan can keep the margin, fit the body, or meet the speed limit.

Responsibility: ``HybridAutomaton, World → None or WorldError`` (exit 2, "refused"). What is
checked, on the sets grown by the body radius and the margin (:mod:`mitlnav.world.inflate`):

* the start (the unicycle's controlled point) is outside every grown obstacle and inside the
  shrunk workspace;
* every goal region is larger than the margin (its aim radius r − margin (− ℓ) is positive), and
  its centre, where u_γ and a converge task drive to, lies outside every grown obstacle;
* a circle task is not faster than ``max_speed``; under a disturbance ‖w‖ ≤ d a circle task still
  fits inside the margin (its radius error is at most d/k_radial) and a converge task is stronger
  than d at the margin (k·√(r − margin) > d);
* each leg can be flown by u_γ's speed-limited funnel within its window
  (:func:`refuse_funnel_speed`; the scheduler's travel-time check, :mod:`mitlnav.plan.travel`,
  already refused legs no robot at ``max_speed`` could fly).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mitlnav.errors import WorldError
from mitlnav.plan.automaton import REGION_KINDS, Guard, HybridAutomaton, Mode
from mitlnav.plan.funnel import approach_time, phase_parameters
from mitlnav.plan.travel import FUNNEL_SLACK, SPEED_HEADROOM, leg_distance
from mitlnav.world.geometry import overlapping_pairs
from mitlnav.world.inflate import GUARD_DEPTH, aim_radius, inflated, inflation, switch_delay
from mitlnav.world.model import CIRCLE_RADIAL_GAIN, Ball, Circle, Converge, World

__all__ = [
    "refuse_infeasible",
    "refuse_funnel_speed",
    "refuse_slow_loop",
    "rates_needed",
    "RateNeed",
    "leg_speeds",
    "LegSpeed",
    "body_warnings",
]


def _fail(world: World, key: str | None, reason: str) -> WorldError:
    return WorldError(reason, path=str(world.path) if world.path else "<world>", key=key)


def _body(world: World) -> str:
    r = world.robot
    parts = [f"margin {world.margin:g}"]
    if r.radius:
        parts.insert(0, f"body radius {r.radius:g}")
    if r.is_unicycle:
        parts.append(f"lookahead ℓ = {r.lookahead:g}")
    return " + ".join(parts) + f" = {inflation(world):g}"


def refuse_infeasible(h: HybridAutomaton, world: World) -> None:
    """Raise :class:`WorldError` when the world cannot be flown with the body, the margin and the limits."""
    grown = inflated(world)
    point = _start_point(h, world)
    if math.hypot(*point) >= grown.workspace_radius:
        raise _fail(world, "start", f"the start is within the {_body(world)} of the workspace boundary")
    for name, ob in grown.obstacles.items():
        if math.dist(point, ob.ball.center) <= ob.ball.radius:
            clearance = math.dist(point, world.ball(name).center) - world.ball(name).radius
            raise _fail(
                world,
                "start",
                f"the start is {clearance:.4g} from obstacle {name}, not more than the {_body(world)}",
            )
    goals = {m.flow.goal for m in h.modes() if m.kind in REGION_KINDS and m.flow.goal is not None}
    for goal in sorted(goals):
        if aim_radius(world, goal) <= 0.0:
            raise _fail(
                world,
                f"regions.{goal}.radius",
                f"region {goal} (radius {world.ball(goal).radius:g}) is not larger than the margin "
                f"{world.margin:g}{' + ℓ' if world.robot.is_unicycle else ''}: it cannot be entered that deep",
            )
        centre = world.ball(goal).center
        for name, ob in grown.obstacles.items():
            if math.dist(centre, ob.ball.center) <= ob.ball.radius:
                raise _fail(
                    world,
                    f"regions.{goal}",
                    f"the centre of region {goal}, where the controllers drive to, is within the "
                    f"{_body(world)} of obstacle {name}",
                )
        task = world.regions[goal].task
        limit = world.robot.max_speed
        w = world.simulation.disturbance
        d = w.bound if w is not None else 0.0
        if d > 0.0 and isinstance(task, Circle) and aim_radius(world, goal) - d / CIRCLE_RADIAL_GAIN <= 0.0:
            raise _fail(
                world,
                "simulation.disturbance.bound",
                f"a disturbance of {d:g} moves the circle task's radius by up to {d / CIRCLE_RADIAL_GAIN:g}, "
                f"more than region {goal} leaves inside its margin ({aim_radius(world, goal):.4g})",
            )
        if d > 0.0 and isinstance(task, Converge) and task.gain * math.sqrt(aim_radius(world, goal)) <= d:
            raise _fail(
                world,
                "simulation.disturbance.bound",
                f"a disturbance of {d:g} is stronger than region {goal}'s converge task at its margin "
                f"(k·√(r − margin) = {task.gain * math.sqrt(aim_radius(world, goal)):.4g}): it cannot hold the ball",
            )
        if isinstance(task, Circle) and limit is not None and task.speed > limit:
            raise _fail(
                world,
                f"regions.{goal}.task.circle.speed",
                f"the circle task's speed {task.speed:g} exceeds robot.max_speed = {limit:g}",
            )
    refuse_funnel_speed(h, world)


def _start_point(h: HybridAutomaton, world: World) -> tuple[float, ...]:
    """The controlled point at the start: the start itself, or ℓ ahead of it toward the first goal."""
    if not world.robot.is_unicycle:
        return world.start
    goal = h.mode(h.initial).flow.goal
    x, y = world.start
    theta = 0.0
    if goal is not None:
        gx, gy = world.ball(goal).center
        if (gx, gy) != (x, y):
            theta = math.atan2(gy - y, gx - x)
    ell = world.robot.lookahead
    return (x + ell * math.cos(theta), y + ell * math.sin(theta))


@dataclass(frozen=True, slots=True)
class LegSpeed:
    """One leg of the plan's earliest walk (:func:`leg_speeds`).

    ``distance`` is the straight gap between the ball the leg starts from and the goal's aim ball
    (a lower bound on the path), ``reach`` the distance between their centres, ``spread`` the
    radius of the ball the leg starts from (it may start anywhere in it: a hold task stays where it
    entered, a circle task ends on its circle), ``detour`` how much longer than the straight gap
    the shortest way around the sets avoided is (2-D, :func:`~mitlnav.plan.travel.leg_distance`),
    ``aim`` the aim radius, ``start`` and ``deadline`` the leg's window, ``arrival`` when the walk
    predicts the aim ball entered (:func:`~mitlnav.plan.funnel.approach_time`; ``math.inf`` when
    the funnel model misses the deadline), ``turn`` the time a unicycle spends turning toward the
    leg before it (included in ``start``).
    """

    mode: str
    origin: str
    goal: str
    distance: float
    reach: float
    spread: float
    detour: float
    aim: float
    start: float
    deadline: float
    arrival: float = math.nan
    turn: float = 0.0

    @property
    def window(self) -> float:
        return self.deadline - self.start

    @property
    def path(self) -> float:
        """The longest way the funnel may have to take the robot: from the far side of the start
        ball to the aim ball, around the sets avoided."""
        return max(self.reach + self.spread - self.aim, 0.0) + self.detour


def _arrival(
    world: World, aim: Ball, distance: float, detour: float, window: float, speed: float, label: str
) -> float:
    """Seconds from a leg's switch until the funnel model enters ``aim`` (its deadline ``window``
    away; an unbounded window gets the time the leg takes at ``speed`` four times over, a bound
    the funnel of eq. 9 never needs)."""
    if not distance > aim.radius:
        return 0.0
    if not math.isfinite(window):
        window = 4.0 * (distance + detour) / speed + 1.0
    if not window > 0.0:
        return math.inf
    override = world.controller.phases.get(label) if label in world.regions else None
    start = (aim.center[0] + distance, *aim.center[1:])
    try:
        params = phase_parameters(
            start, aim, window, k=world.controller.k, margin=0.0, override=override, max_speed=speed
        )
    except ValueError:
        return math.inf
    return approach_time(params, distance + detour, aim.radius, speed, window)


def _leg_aim(
    world: World, mode: Mode, guard: Guard, events: dict[str, float]
) -> tuple[Ball, str, float] | None:
    """Where a leg aims (its aim ball), what it is called in a report, and its deadline: a via-point
    of a guided reach, a region, or a leave mode's standoff point; None for a leg the walk cannot
    follow."""
    if guard.kind == "arrive":
        assert guard.point is not None
        return Ball(guard.point, guard.radius), "a via-point", mode.flow.leg_deadline(events)
    deadline = mode.flow.deadline.resolve(events) if mode.flow.deadline else math.inf
    if guard.region:
        return (
            Ball(world.ball(guard.region).center, max(aim_radius(world, guard.region), 0.0)),
            guard.region,
            deadline,
        )
    if mode.flow.point is not None and mode.flow.point.center is not None:
        ball = mode.flow.point.ball()
        return Ball(ball.center, ball.radius * (1.0 - 1e-3)), mode.flow.point.label, deadline
    return None


def _turn_time(
    turn_rate: float | None, heading: tuple[float, ...] | None, toward: tuple[float, ...] | None
) -> float:
    """How long a unicycle turns toward a new leg first, slowing to do so (robots.Unicycle): by the
    angle between the legs, or π after a task (its heading unknown); 0 for a single integrator."""
    if turn_rate is None:
        return 0.0
    cos = sum(a * b for a, b in zip(heading, toward, strict=True)) if heading and toward else -1.0
    return math.acos(max(-1.0, min(1.0, cos))) / turn_rate


def leg_speeds(h: HybridAutomaton, world: World, *, delay: float = 0.0) -> list[LegSpeed]:
    """The plan's legs (reach modes, leave modes to their standoff, legs of a guided reach to their
    via-points), walked from q0 as the robot will fly them: each leg starts from the far side of
    the ball the previous one entered (or at the start), gets the funnel the simulator computes
    at that switch (:func:`~mitlnav.plan.funnel.phase_parameters`, eqs. 7–9 under the saturated
    speed ū = ``SPEED_HEADROOM``·``max_speed``), and ends when that funnel's radial model
    (:func:`~mitlnav.plan.funnel.approach_time`) enters the aim ball, its way around the sets
    avoided counted as extra distance; a leg released later (a guard's ``not_before``) waits.
    Ending each leg at its length over ū instead — as early as the limit allows — is too
    optimistic: u_γ slows as it closes on its ball (ξ falls like 1/t, Prop. 2), a via-point leg
    ends 2–5 % late, and over a chain of legs that is the margin of a tight deadline. Empty
    without a speed limit. The walk stops at a branch it cannot resolve (a bound on an event of
    another branch) and at a leg the model does not get through by its deadline.

    ``delay`` (s) is what a sampled control loop adds to every switch — up to one period before a
    guard is seen and the latency before the next command acts (docs/robot.md): each leg's funnel
    then aims ``delay`` before its deadline, as the executor's does, and is over ``delay`` after it
    enters its aim ball.
    """
    limit = world.robot.max_speed
    if limit is None:
        return []
    speed = SPEED_HEADROOM * limit
    events: dict[str, float] = {}
    where, origin = Ball(_start_point(h, world), 0.0), "start"
    t = 0.0
    q = h.initial
    turn_rate = world.robot.max_turn_rate if world.robot.is_unicycle else None
    heading: tuple[float, ...] | None = (1.0, 0.0)  # a unicycle starts facing its first goal
    seen: set[str] = set()
    out: list[LegSpeed] = []
    while q not in seen:
        seen.add(q)
        mode = h.mode(q)
        succ = {g.kind: (tgt, g, r) for tgt, g, r in h.successors(q)}
        try:
            if mode.kind in ("reach", "leave", "leg") and ("enter" in succ or "arrive" in succ):
                tgt, guard, reset = succ["enter"] if "enter" in succ else succ["arrive"]
                aimed = _leg_aim(world, mode, guard, events)
                if aimed is None:
                    break
                aim, label, deadline = aimed
                dist = max(0.0, math.dist(where.center, aim.center) - where.radius - aim.radius)
                reach = math.dist(where.center, aim.center)
                detour = max(0.0, leg_distance(world, where, aim, mode.flow.avoid) - dist)
                toward = (
                    tuple((a - b) / reach for a, b in zip(aim.center, where.center, strict=True))
                    if reach > 0
                    else None
                )
                turn = _turn_time(turn_rate, heading, toward) if origin != "start" else 0.0
                t += turn
                heading = toward
                arrival = t + _arrival(
                    world, aim, reach + where.radius, detour, deadline - delay - t, speed, label
                )
                arrival += delay if math.isfinite(arrival) else 0.0
                out.append(
                    LegSpeed(
                        q,
                        origin,
                        label,
                        dist,
                        reach,
                        where.radius,
                        detour,
                        aim.radius,
                        t,
                        deadline,
                        arrival,
                        turn,
                    )
                )
                if not math.isfinite(arrival):
                    break
                release = max([b.resolve(events) for b in guard.not_before] + [-math.inf])
                t = max(arrival, release)
                if reset.event:
                    events[reset.event] = t
                entered = guard.kind == "enter" and guard.region is not None  # a region, not a via-point
                drift = speed * max(release - arrival, 0.0)  # u_γ draws it on while the guard waits
                where = _entered(where, aim, drift=drift) if entered else aim
                origin = label
                q = tgt
            elif mode.kind in ("task", "wait") and "elapsed" in succ:
                tgt, guard, _ = succ["elapsed"]
                if guard.time is None or guard.time.is_infinite:
                    break
                began, t = t, max(t, guard.time.resolve(events)) + delay  # the clock is seen at a tick
                if mode.kind == "task":
                    if mode.flow.task is not None and mode.flow.task in world.regions:
                        where = _after_task(world, mode.flow.task, where, t - began)
                    heading = None  # a task ends facing any way
                q = tgt
            else:
                break
        except KeyError:  # a bound on an event this walk has not met (another branch): stop here
            break
    return out


def _entered(came: Ball, aim: Ball, *, drift: float) -> Ball:
    """Where a robot that flew into ``aim`` from ``came`` is when it enters: at c + r·u, u toward
    where it came from (straight in, as the walk flies every leg), give or take what the size of the
    ball it came from allows; when a guard's ``not_before`` kept it in the reach mode, u_γ drew it on
    toward the centre by at most ``drift`` (ū times the wait): on that segment (in the ball on its
    middle)."""
    d = math.dist(came.center, aim.center)
    if d == 0.0 or aim.radius == 0.0:
        return aim
    spread = min(aim.radius, aim.radius * came.radius / d)
    on = min(max(drift, 0.0), aim.radius)  # how far toward the centre, at most to it
    mid = aim.radius - on / 2.0  # the segment's middle, from the centre toward where it came from
    centre = tuple(c + mid * (p - c) / d for c, p in zip(aim.center, came.center, strict=True))
    return Ball(centre, on / 2.0 + spread)


def _after_task(world: World, region: str, where: Ball, seconds: float) -> Ball:
    """Where ``region``'s task leaves a robot that began it in ``where`` and ran it ``seconds``: in place
    (no task, or a hold task), on its way to the centre by at most k√r·``seconds`` (a converge task,
    u = −k‖e‖^{-1/2}e: the ball on that segment's middle), or moved along its circle by at most the
    circle's speed times ``seconds`` (the whole aim ball once that is half the circle)."""
    task = world.regions[region].task
    centre = world.ball(region).center
    aim = Ball(centre, max(aim_radius(world, region), 0.0))
    if isinstance(task, Converge):  # u = −k‖e‖^{-1/2} e: at most k√r toward the centre
        d = math.dist(where.center, centre)
        step = min(d, task.gain * math.sqrt(max(aim.radius, 0.0)) * max(seconds, 0.0))
        if d == 0.0 or step == 0.0:
            return where
        mid = tuple(a + (b - a) * step / (2.0 * d) for a, b in zip(where.center, centre, strict=True))
        return Ball(mid, step / 2.0 + where.radius)
    if isinstance(task, Circle):
        arc = task.speed * max(seconds, 0.0)
        if arc >= math.pi * aim.radius:
            return aim
        return Ball(where.center, where.radius + arc)
    return where


def _turned(leg: LegSpeed) -> str:
    return (
        f" and the unicycle has turned toward this one ({leg.turn:.3g} s at max_turn_rate)"
        if leg.turn > 0
        else ""
    )


def refuse_funnel_speed(h: HybridAutomaton, world: World) -> None:
    """Refuse a leg that u_γ's speed-limited funnel cannot be trusted to fly within ``max_speed``.

    The funnel's radius reaches the aim radius at t1 = τ/(1 + s) (eq. 9's slack; docs/design.md §4),
    and the saturated robot, flown at ū = ``SPEED_HEADROOM``·``max_speed`` toward x_d (ε(ξ) makes u_γ
    dominate near the funnel's edge), stays inside it until then if it can cover the leg by t1:
    ‖x₀ − x_d‖ − ū·t < √ρ0 − v·t holds at t = 0 (eq. 7) and, both sides linear in t, up to the entry
    as long as the entry comes first. A leg is refused when its longest path (:attr:`LegSpeed.path`:
    from the far side of the ball it starts from, around the sets avoided) takes longer than t1 at
    ū, with its window from the walk of :func:`leg_speeds` — each earlier leg ending when its own
    funnel brings the robot in, not as early as the limit would allow — or when that walk's
    funnel model enters the aim ball only after the deadline.
    """
    limit = world.robot.max_speed
    if limit is None:
        return
    speed = SPEED_HEADROOM * limit
    for leg in leg_speeds(h, world):
        if not math.isfinite(leg.deadline) or leg.path <= 0.0:
            continue
        t1 = leg.window / (1.0 + FUNNEL_SLACK)
        if leg.path >= speed * t1:
            available = f"{leg.window:.3g} s available" if leg.window > 0 else "no time left"
            need = leg.path / t1 if t1 > 0 else math.inf
            raise _fail(
                world,
                "robot.max_speed",
                f"mode {leg.mode}: the leg {leg.origin} → {leg.goal} is {leg.distance:.3g} away, up to "
                f"{leg.path:.3g} to fly into its aim ball, {available} (from t = {leg.start:.4g}, when the "
                f"walk has the earlier legs done{_turned(leg)}, to t = {leg.deadline:.4g}): u_γ's funnel (eq. 15) needs speed {need:.3g}, above "
                f"the {SPEED_HEADROOM:g}·max_speed = {speed:.4g} the robot is flown at",
            )
        if not leg.arrival <= leg.deadline:
            when = f"t = {leg.arrival:.4g}" if math.isfinite(leg.arrival) else "no time before it"
            raise _fail(
                world,
                "robot.max_speed",
                f"mode {leg.mode}: the leg {leg.origin} → {leg.goal} ({leg.path:.3g} to fly, from t = "
                f"{leg.start:.4g}) is due by t = {leg.deadline:.4g}, and u_γ's funnel (eq. 15) flown at "
                f"the {SPEED_HEADROOM:g}·max_speed = {speed:.4g} enters it at {when}",
            )


def body_warnings(world: World) -> list[str]:
    """Pairs of obstacles (and obstacles and the workspace boundary) too close for the body to pass
    between: grown by the body radius and the margin they touch, so Assumption 2 fails for the grown
    family and u_β (eq. 29) can trap the robot where they meet. A warning, not a refusal: the plan
    may never need that gap (a guided reach routes around it, or refuses when it cannot)."""
    grown = inflated(world)
    out: list[str] = []
    names = list(grown.obstacles)
    balls = [grown.ball(n) for n in names]
    for na, a in zip(names, balls, strict=True):
        if math.hypot(*a.center) + a.radius >= grown.workspace_radius:
            out.append(
                f"obstacle {na} grown by the {_body(world)} reaches the shrunk workspace boundary: the body "
                "cannot pass between them (Assumption 2 fails for the grown sets)"
            )
    for i, j in overlapping_pairs(balls):  # sort and sweep: grown balls that meet
        na, nb = names[i], names[j]
        gap = math.dist(balls[i].center, balls[j].center) - world.ball(na).radius - world.ball(nb).radius
        out.append(
            f"obstacles {na} and {nb} are {gap:.4g} apart, not more than twice the {_body(world)}: "
            "the body cannot pass between them (Assumption 2 fails for the grown sets)"
        )
    return out


@dataclass(frozen=True, slots=True)
class RateNeed:
    """The lowest control rate (Hz) at which one leg (or one task) of the plan keeps its guarantee in a
    sampled loop with the robot's latency, pose error and speed (:func:`rates_needed`), and why."""

    mode: str
    rate: float
    why: str


#: The longest control period the walk considers (s): a plan that needs less than 1 Hz is flown at 1 Hz.
_PERIOD_MAX = 1.0


def rates_needed(h: HybridAutomaton, world: World) -> list[RateNeed]:
    """Per leg and task, the lowest control rate at which the plan keeps its guarantee (docs/robot.md):

    * **deadlines** — every switch in a sampled loop is seen up to a period late, acted on a latency
      later, and followed by the base's response (:func:`~mitlnav.world.inflate.switch_delay`): the
      walk of :func:`leg_speeds` with each switch delayed so (and each funnel aiming that much early)
      must still bring every leg in by its deadline; the rate of a leg is the least 1/period at which
      it and the legs before it do (bisection);
    * **pose error and disturbance** — the executor's prediction may be off by the pose's error bound
      plus the disturbance over the latency and a period (:func:`~mitlnav.world.inflate.loop_allowance`):
      under a disturbance d each goal's aim radius must stay positive, period ≤ (r − margin − ℓ −
      noise)/d − latency;
    * **circle tasks** — a held period's chord spans speed·period/d_a of the circle: at most a quarter
      turn, period ≤ (π/2)·d_a/speed (an eighth, π/4, for a unicycle, whose body follows an arc
      between the chord's ends).

    Needs a speed limit (a sampled world has one); empty otherwise.
    """
    r = world.robot
    if r.max_speed is None:
        return []
    latency = r.latency
    out: list[RateNeed] = []
    base = leg_speeds(h, world)
    for k, leg in enumerate(base):
        if not math.isfinite(leg.deadline):
            continue

        def fits(period: float, k: int = k) -> bool:
            walked = leg_speeds(h, world, delay=switch_delay(r, period))
            return len(walked) > k and all(w.arrival <= w.deadline for w in walked[: k + 1])

        if not fits(1e-6):
            out.append(
                RateNeed(
                    leg.mode,
                    math.inf,
                    f"the leg {leg.origin} → {leg.goal} misses its deadline t = {leg.deadline:.4g} at any rate with latency {latency:g} s",
                )
            )
            continue
        lo, hi = 1e-6, _PERIOD_MAX
        if fits(hi):
            out.append(
                RateNeed(
                    leg.mode, 1.0 / hi, f"the leg {leg.origin} → {leg.goal} is due by t = {leg.deadline:.4g}"
                )
            )
            continue
        for _ in range(40):
            mid = math.sqrt(lo * hi)
            lo, hi = (mid, hi) if fits(mid) else (lo, mid)
        out.append(
            RateNeed(
                leg.mode,
                1.0 / lo,
                f"the leg {leg.origin} → {leg.goal} is due by t = {leg.deadline:.4g}: each switch before it is seen up "
                f"to a period late and acted on {latency:g} s later",
            )
        )
    d = world.simulation.disturbance
    bound = d.bound if d is not None else 0.0
    goals = sorted({m.flow.goal for m in h.modes() if m.kind in REGION_KINDS and m.flow.goal is not None})
    for goal in goals:
        room = world.ball(goal).radius - GUARD_DEPTH * world.margin - (r.lookahead if r.is_unicycle else 0.0)
        room -= r.localization_noise
        if bound > 0.0:
            period = room / bound - latency
            out.append(
                RateNeed(
                    f"reach {goal}",
                    math.inf if period <= 0.0 else 1.0 / min(period, _PERIOD_MAX),
                    f"a disturbance of {bound:g} m/s over the latency and a period must stay inside {goal}'s margin",
                )
            )
        task = world.regions[goal].task
        if isinstance(task, Circle) and task.speed > 0.0 and room > 0.0:
            # a held period's chord spans at most a quarter turn (an eighth for a unicycle, whose body
            # follows an arc between the chord's ends)
            turn = 0.25 * math.pi if r.is_unicycle else 0.5 * math.pi
            period = turn * room / task.speed
            out.append(
                RateNeed(
                    f"task:{goal}",
                    1.0 / min(period, _PERIOD_MAX),
                    f"the circle task's chord over a period spans at most {turn:.3g} rad ({task.speed:g} m/s on "
                    f"radius ≤ {room:.3g})",
                )
            )
    return out


def refuse_slow_loop(h: HybridAutomaton, world: World) -> None:
    """Refuse a sampled world whose ``control_rate`` is below the rate some leg needs (:func:`rates_needed`),
    naming the leg and the rate."""
    rate = world.robot.control_rate
    if rate is None:
        return
    for need in rates_needed(h, world):
        if need.rate > rate * (1.0 + 1e-9):
            needed = (
                "no rate"
                if not math.isfinite(need.rate)
                else f"at least {math.ceil(need.rate * 10) / 10:g} Hz"
            )
            raise _fail(
                world,
                "robot.control_rate",
                f"mode {need.mode} needs {needed}, the loop runs at {rate:g} Hz: {need.why}",
            )
