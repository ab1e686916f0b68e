"""Runs out as a Rerun recording (``.rrd``), which the Rerun viewer opens as it is (docs/logs.md).

Responsibility: a run (or a sweep's map) in, one ``.rrd`` file out, written with ``rerun-sdk`` (the
``ros`` extra). What the file holds, entity by entity (:data:`RUN_ENTITIES`; ``tests/test_viewer.py``
reads it back with Rerun's own reader and counts it):

* the scene, static: ``world/workspace`` (a circle), ``world/regions/<R>`` (a disc with its name),
  ``world/obstacles/<O>`` and, when the body and the margin grow them (docs/robot.md), the grown sets
  ``world/grown/<O>`` the controllers keep clear of; ``world/start``; ``world/path`` (the trajectory,
  one strip per mode run, coloured by mode);
* on the timeline ``time`` (seconds of the run): ``world/robot`` (the position at every sample; a
  unicycle's heading as an arrow, ``world/heading``), ``mode`` (a text line at every mode change),
  ``events`` (a text line at every event τᵢ), ``distance/<R>`` (‖x − c_R‖ to each region, paper Fig. 6)
  and ``clearance/<O>`` (‖x − c_O‖ − r_O to each obstacle) as numeric series, and
  ``robustness/<k>`` the robustness signal ρ(φ_k, t) of each conjunct (docs/semantics.md §4) at its
  breakpoints, ``<k>`` the obstacle of a ``G ¬O`` (``O1``, the spec's or the world's) or the
  conjunct's line in the spec (``line7``); ``verdict`` (static) the verdict's first line.

This is the only module that imports rerun.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mitlnav.errors import MitlError
from mitlnav.world.inflate import inflation
from mitlnav.world.model import World

__all__ = ["RUN_ENTITIES", "SWEEP_ENTITIES", "write_run", "write_sweep", "require_rerun"]

#: The entities of a run's recording (``<R>``: each region, ``<O>``: each obstacle, ``<k>``: each conjunct).
RUN_ENTITIES = (
    "world/workspace",
    "world/regions/<R>",
    "world/obstacles/<O>",
    "world/grown/<O>",
    "world/start",
    "world/path",
    "world/robot",
    "world/heading",
    "mode",
    "events",
    "distance/<R>",
    "clearance/<O>",
    "robustness/<k>",
    "verdict",
)
#: The entities of a sweep's recording: the scene, and one point per start coloured by its robustness.
SWEEP_ENTITIES = ("world/…", "sweep/starts", "sweep/failed", "sweep/robustness")

_REGION = (41, 98, 255)
_OBSTACLE = (120, 120, 120)
_GROWN = (170, 170, 170)
_MODE_COLOURS = {
    "reach": (31, 119, 180),
    "task": (44, 160, 44),
    "wait": (255, 127, 14),
    "leave": (148, 103, 189),
    "done": (80, 80, 80),
    "violated": (214, 39, 40),
}


def require_rerun() -> None:
    """Refuse early (before any work) when rerun-sdk is not installed: which extra brings it."""
    try:
        import rerun  # noqa: F401
    except ImportError:
        raise MitlError(
            "writing a viewer file (.rrd) needs the ros extra: pip install 'mitlnav[ros]'"
        ) from None


def _stream(name: str) -> Any:
    import rerun as rr

    return rr.RecordingStream("mitlnav", recording_id=name)


def _scene(rec: Any, world: World) -> None:
    import rerun as rr

    if world.dimension != 2:
        raise MitlError(f"a viewer file shows planar worlds; this one has dimension {world.dimension}")
    r = world.workspace_radius
    rec.log(
        "world/workspace",
        rr.Ellipses2D(centers=[0.0, 0.0], half_sizes=[r, r], colors=[(0, 0, 0)]),
        static=True,
    )
    for name, reg in world.regions.items():
        c, rad = reg.ball.center[:2], reg.ball.radius
        rec.log(
            f"world/regions/{name}",
            rr.Ellipses2D(centers=[c], half_sizes=[[rad, rad]], labels=[name], colors=[_REGION]),
            static=True,
        )
    grow = inflation(world)
    for name, ob in world.obstacles.items():
        c, rad = ob.ball.center[:2], ob.ball.radius
        rec.log(
            f"world/obstacles/{name}",
            rr.Ellipses2D(centers=[c], half_sizes=[[rad, rad]], labels=[name], colors=[_OBSTACLE]),
            static=True,
        )
        if grow > 0.0:
            rec.log(
                f"world/grown/{name}",
                rr.Ellipses2D(centers=[c], half_sizes=[[rad + grow, rad + grow]], colors=[_GROWN]),
                static=True,
            )
    rec.log("world/start", rr.Points2D([world.start[:2]], labels=["start"], radii=[0.25]), static=True)


def _run_layout() -> Any:
    """The viewer's layout of a run: the workspace beside the series (distances, clearances, robustness)
    and the text of the modes and events."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(origin="/world", name="workspace"),
            rrb.Vertical(
                rrb.TimeSeriesView(origin="/distance", name="distance to the regions"),
                rrb.TimeSeriesView(origin="/clearance", name="clearance to the obstacles"),
                rrb.TimeSeriesView(origin="/robustness", name="robustness of each conjunct"),
                rrb.TextLogView(
                    origin="/", contents=["/mode", "/events", "/verdict"], name="modes and events"
                ),
            ),
            column_shares=[3, 2],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )


def _colour(mode: str) -> tuple[int, int, int]:
    kind = mode.split(":", 1)[0].split("#", 1)[0]
    return _MODE_COLOURS.get(kind, (127, 127, 127))


def write_run(world: World, run: Any, verdict: Any, spec: Any, path: Path, name: str) -> None:
    """Write a run (its scene, trajectory, modes, events, distances and robustness) as ``path`` (.rrd)."""
    import rerun as rr

    traj = run.trajectory
    t = np.asarray(traj.t, dtype=float)
    x = np.asarray(traj.x, dtype=float)[:, :2]
    rec = _stream(name)
    rec.save(str(path), default_blueprint=_run_layout())
    try:
        _scene(rec, world)
        runs = traj.mode_runs()
        rec.log(
            "world/path",
            rr.LineStrips2D(
                [x[i : j + 1] for _, i, j in runs],
                colors=[_colour(m) for m, _, _ in runs],
                labels=[m or "unknown" for m, _, _ in runs],
            ),
            static=True,
        )
        time = [rr.TimeColumn("time", duration=t)]
        rec.send_columns("world/robot", indexes=time, columns=rr.Points2D.columns(positions=x))
        if traj.theta is not None:
            th = np.asarray(traj.theta, dtype=float)
            rec.send_columns(
                "world/heading",
                indexes=time,
                columns=rr.Arrows2D.columns(origins=x, vectors=np.c_[np.cos(th), np.sin(th)]),
            )
        for m in run.modes:
            rec.set_time("time", duration=float(m.start))
            rec.log("mode", rr.TextLog(f"{m.name} from t = {m.start:.4f} s"))
        for ev, at in sorted(run.events.items(), key=lambda kv: kv[1]):
            rec.set_time("time", duration=float(at))
            rec.log("events", rr.TextLog(f"{ev} = {at:.4f} s"))
        for rname, reg in world.regions.items():
            d = np.linalg.norm(x - np.asarray(reg.ball.center[:2]), axis=1)
            rec.send_columns(f"distance/{rname}", indexes=time, columns=rr.Scalars.columns(scalars=d))
        for oname, ob in world.obstacles.items():
            d = np.linalg.norm(x - np.asarray(ob.ball.center[:2]), axis=1) - ob.ball.radius
            rec.send_columns(f"clearance/{oname}", indexes=time, columns=rr.Scalars.columns(scalars=d))
        for key, (tt, vv) in _robustness_series(spec, traj, world):
            rec.send_columns(
                f"robustness/{key}",
                indexes=[rr.TimeColumn("time", duration=tt)],
                columns=rr.Scalars.columns(scalars=vv),
            )
        rec.log("verdict", rr.TextLog(verdict.render().splitlines()[0]), static=True)
        rec.flush()
    finally:
        rec.disconnect()


def _robustness_series(
    spec: Any, traj: Any, world: World
) -> list[tuple[str, tuple[NDArray[np.float64], NDArray[np.float64]]]]:
    """ρ(φ_k, t) of each conjunct at the breakpoints of its signal (finite values only), named by the
    conjunct's line in the spec (``line7``) or, for a world obstacle's ``G ¬O``, by the obstacle."""
    from mitlnav.check.atoms import atom_signals_of
    from mitlnav.check.monitor import robustness
    from mitlnav.check.verdict import conjunct_parts
    from mitlnav.mitl.syntax import Always, Not, Prop

    out: list[tuple[str, tuple[NDArray[np.float64], NDArray[np.float64]]]] = []
    labelled = any(traj.mode)
    dom = (float(traj.t[0]), float(traj.t[-1]))
    for k, (original, tagged, origin) in enumerate(conjunct_parts(spec.formula, world), start=1):
        match original:
            case Always(_, Not(Prop(name))) if name in world.obstacles:
                key = name  # G ¬O, of the spec or the world's
            case _:
                key = f"line{original.span.line}" if original.span.line else f"c{k}"
        if any(name == key for name, _ in out):
            key = f"{key}_{k}"
        del origin
        atoms = atom_signals_of([tagged], traj, world, "geometric", None, labelled)
        sig = robustness(tagged, atoms, "finite", dom)
        tt = np.asarray(sig.t, dtype=float)
        vv = np.asarray(sig.v, dtype=float)
        ok = np.isfinite(vv) & (tt >= dom[0]) & (tt <= dom[1])
        out.append((key, (tt[ok], vv[ok])))
    return out


def write_sweep(
    world: World,
    starts: NDArray[np.float64],
    rob: NDArray[np.float64] | Sequence[float],
    failed: NDArray[np.bool_] | Sequence[bool],
    path: Path,
    name: str,
) -> None:
    """Write a sweep's map: the scene, each start coloured by its least robustness, the failed ones marked."""
    import rerun as rr

    rec = _stream(name)
    rec.save(str(path))
    try:
        _scene(rec, world)
        xy = np.asarray(starts, dtype=float)[:, :2]
        r = np.asarray(rob, dtype=float)
        fin = np.where(np.isfinite(r), r, np.nan)
        scale = float(np.nanmax(np.abs(fin))) if bool(np.isfinite(fin).any()) else 1.0
        scale = scale if scale > 0 and math.isfinite(scale) else 1.0
        colours = [
            (127, 127, 127) if not math.isfinite(v) else ((44, 160, 44) if v > 0 else (214, 39, 40))
            for v in r
        ]
        labels = [f"{v:.4g}" for v in r]
        rec.log("sweep/starts", rr.Points2D(xy, colors=colours, labels=labels, radii=0.15), static=True)
        bad = np.asarray(failed, dtype=bool)
        rec.log("sweep/failed", rr.Points2D(xy[bad], colors=[(214, 39, 40)], radii=0.3), static=True)
        order = np.arange(len(r), dtype=float)
        rec.send_columns(
            "sweep/robustness",
            indexes=[rr.TimeColumn("start", sequence=order.astype(np.int64))],
            columns=rr.Scalars.columns(scalars=np.where(np.isfinite(r), r, np.nan)),
        )
        rec.flush()
    finally:
        rec.disconnect()
