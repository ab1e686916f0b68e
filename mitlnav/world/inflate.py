"""The world as the controllers see it: every set grown by the body and the margin, goals shrunk by the margin.

Responsibility: ``World → World`` for the controllers and the preflight (the checker keeps the true
sets). A robot whose controlled point stays outside a ball grown by ``s = radius + margin (+ ℓ)``
keeps its body ``margin`` away from the true ball, so ``G ¬O`` holds with robustness ≥ ``radius +
margin`` ≥ ``margin`` on the body centre; a controlled point that enters the ball of radius
``r − margin (− ℓ)`` puts the body centre ``margin`` deep inside the true region. For the unicycle
the controlled point is ℓ ahead of the axle (the near-identity diffeomorphism), so ℓ is added to
both. r̄ and δ (Prop. 5, eq. 29) are then computed on the inflated sets by
:mod:`mitlnav.world.geometry` as before.
"""

from __future__ import annotations

from dataclasses import replace

from mitlnav.world.model import Ball, Obstacle, Region, Robot, World

__all__ = ["inflation", "aim_radius", "inflated", "loop_allowance", "switch_delay", "GUARD_DEPTH"]

#: The guard fires ``GUARD_DEPTH·margin`` deep, not exactly ``margin``: the extra 0.1 % keeps
#: robustness ≥ margin against the rounding of the event location (a tie would otherwise fail it).
GUARD_DEPTH = 1.001


def _lookahead(world: World) -> float:
    return world.robot.lookahead if world.robot.is_unicycle else 0.0


def loop_allowance(world: World) -> float:
    """What a sampled control loop may put between the state the executor predicts and the true one
    (docs/robot.md): the pose's error bound, plus the disturbance over the latency and one period
    (the executor re-measures every tick, so the error does not build up); 0 in continuous time."""
    r = world.robot
    if not r.sampled:
        return 0.0
    d = world.simulation.disturbance
    return r.localization_noise + (d.bound if d is not None else 0.0) * (r.latency + r.period)


def switch_delay(robot: Robot, period: float | None = None) -> float:
    """What a sampled control loop loses at each switch of the plan (docs/robot.md): up to a period
    before the guard is seen, the latency before the next command acts, and the base's response to
    the new command — its lag, and with an acceleration limit a the time v_max/(2a) of a speed change;
    0 in continuous time. ``period`` overrides the robot's."""
    if not robot.sampled:
        return 0.0
    h = robot.period if period is None else period
    accel = (
        0.5 * robot.max_speed / robot.max_accel if robot.max_accel is not None and robot.max_speed else 0.0
    )
    return h + robot.latency + robot.response_time + accel


def inflation(world: World) -> float:
    """s = body radius + margin (+ ℓ for the unicycle, + a sampled loop's allowance): how much every
    avoided set grows."""
    return world.robot.radius + world.margin + _lookahead(world) + loop_allowance(world)


def aim_radius(world: World, region: str) -> float:
    """The radius the controlled point aims at and the reach guard fires at: r − margin (− ℓ, − a
    sampled loop's allowance).

    ≤ 0 means the region is too small for the margin (the preflight refuses such a world).
    """
    return world.ball(region).radius - GUARD_DEPTH * world.margin - _lookahead(world) - loop_allowance(world)


def inflated(world: World) -> World:
    """``world`` with obstacles and regions grown by :func:`inflation` and the workspace shrunk by it.

    Regions are grown because they are avoided sets in some modes; a mode's *goal* is aimed at
    :func:`aim_radius` of the true world instead. With ``s = 0`` the world itself is returned.
    """
    s = inflation(world)
    if s == 0.0:
        return world

    def grow(b: Ball) -> Ball:
        return Ball(b.center, b.radius + s)

    return replace(
        world,
        workspace_radius=world.workspace_radius - s,
        regions={n: Region(n, grow(r.ball), r.task) for n, r in world.regions.items()},
        obstacles={n: Obstacle(n, grow(o.ball)) for n, o in world.obstacles.items()},
    )
