"""Figures of a run: the workspace with the trajectory (paper Fig. 5) and the distances to the goals (Fig. 6).

Responsibility: ``World, HybridAutomaton, Run → two PNG files``. The trajectory is drawn one
segment per mode stay, in the colour :func:`mitlnav.io.palette.mode_colour` gives that mode, so that
the figures agree with the DOT drawing of the automaton (paper Fig. 4). Matplotlib is imported
lazily and used through its object-oriented API on an Agg canvas: no pyplot, no global state, no
figure left open.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from mitlnav.files import Staging, check_outputs
from mitlnav.io.palette import mode_colour, mode_colours
from mitlnav.plan.automaton import REGION_KINDS, HybridAutomaton
from mitlnav.world.inflate import inflation
from mitlnav.world.model import World

__all__ = ["plot_run", "write_figures", "figure_format", "distance_path"]

_REGION_BLUE = "#1f4fbf"
_OBSTACLE_FILL = "#d9d9d9"
_DPI = 150


def distance_path(path: Path) -> Path:
    """The second figure's file: ``fig.png`` → ``fig-distance.png``."""
    return path.with_name(path.stem + "-distance" + path.suffix)


def figure_format(path: Path) -> str:
    """The image format a file name asks for (its suffix when Matplotlib knows it, else PNG)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fmt = path.suffix[1:].lower()
    return fmt if fmt in FigureCanvasAgg(Figure()).get_supported_filetypes() else "png"


def plot_run(
    world: World, automaton: HybridAutomaton, run: Any, path: Path, *, force: bool = False
) -> list[Path]:
    """Write the workspace figure to ``path`` and the distance figure to its ``-distance`` twin.

    Parameters
    ----------
    world : World
        Geometry: workspace radius, start, regions and obstacles.
    automaton : HybridAutomaton
        The plan's automaton (mode colours and reach deadlines).
    run : mitlnav.control.simulate.Run
        The simulated run (trajectory, mode timeline, event times).
    path : Path
        The first figure's file; the second is :func:`distance_path` of it.
    force : bool
        Overwrite existing files.

    Returns
    -------
    list of Path
        The files written, in that order.

    Raises
    ------
    FileError
        When a file exists and ``force`` is false, would replace the world or its spec, or cannot be
        written (then neither file is left behind: both are written to temporary files first).
    """
    path = Path(path)
    paths = [path, distance_path(path)]
    check_outputs(paths, world.source_files, force=force)
    with Staging() as st:
        write_figures(world, automaton, run, st.temp(paths[0]), st.temp(paths[1]), figure_format(path))
    return paths


def write_figures(
    world: World, automaton: HybridAutomaton, run: Any, workspace_file: Path, distance_file: Path, fmt: str
) -> None:
    """Draw the two figures into the given files (no checks: :func:`plot_run` and the CLI do them)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    colours = _mode_colours(automaton)
    painters = (_workspace_figure, _distance_figure)
    for p, paint in zip((workspace_file, distance_file), painters, strict=True):
        fig = Figure(figsize=(10.0, 7.4) if paint is _workspace_figure else (8.6, 6.0), layout="constrained")
        canvas = FigureCanvasAgg(fig)
        try:
            paint(fig, world, automaton, run, colours)
            # equal-aspect panels: a tight box keeps the titles and labels constrained layout misplaces
            tight: dict[str, Any] = (
                {"bbox_inches": "tight", "pad_inches": 0.08} if paint is _workspace_figure else {}
            )
            fig.savefig(p, dpi=_DPI, format=fmt, **tight)
        finally:
            fig.clear()
            del canvas, fig


# -- shared pieces ---------------------------------------------------------------------------------


def _mode_colours(h: HybridAutomaton) -> dict[str, str]:
    """Mode name → colour, the DOT export's (:func:`mitlnav.io.palette.mode_colours`)."""
    return mode_colours(m.name for m in h.modes())


def _colour(colours: dict[str, str], name: str) -> str:
    return colours.get(name) or mode_colour(name, 0)


def _mode_legend(run: Any, colours: dict[str, str]) -> list[tuple[Any, str]]:
    """Legend entries (line handle, text) for the modes of the run's timeline, in visiting order."""
    from matplotlib.lines import Line2D

    drawn = set(run.trajectory.mode)
    entries: list[tuple[Any, str]] = []
    legs: list[Any] = []  # consecutive legs of one guided reach share one entry
    for m in run.modes:
        stem, at, _ = m.name.partition("@")
        if at:
            legs.append(m)
            continue
        if legs:
            first, last = legs[0], legs[-1]
            handle = Line2D([], [], color=_colour(colours, first.name), lw=2.2)
            text = f"{stem}@1–{last.name.rpartition('@')[2]}  [{first.start:.2f}, {last.end:.2f}] s"
            entries.append((handle, text))
            legs = []
        span = f"[{m.start:.2f}, {m.end:.2f}] s"
        if m.name not in drawn:
            span += ", zero dwell"
        handle = Line2D([], [], color=_colour(colours, m.name), lw=2.2)
        entries.append((handle, f"{m.name}  {span}"))
    return entries


def _title_lines(world: World, run: Any) -> tuple[str, str]:
    name = world.path.name if world.path is not None else world.spec_name
    clearance = (
        f"min. clearance of the body {run.min_clearance:.3g} m"
        + (f" (to {run.nearest_obstacle})" if run.nearest_obstacle else "")
        if math.isfinite(run.min_clearance)
        else "no obstacles"
    )
    loop = getattr(run, "loop", None)  # a sampled-data run says which loop flew it (docs/robot.md)
    rate = f" · {loop.control_rate:g} Hz loop" if loop is not None else ""
    return name, f"outcome: {run.outcome} · {clearance}{rate}"


def _math(text: str) -> str:
    """A bound as mathtext: ``tu−ta`` → ``$t_{u} - t_{a}$``, ``τ1+tb`` → ``$\\tau_{1} + t_{b}$``."""
    if not _SAFE.fullmatch(text):
        return text
    out = text.replace("−", " - ").replace("+", " + ")
    out = re.sub(r"\b([A-Za-z])([A-Za-z0-9]+)\b", lambda m: f"{m[1]}_{{{m[2]}}}", out)
    out = re.sub(r"τ(\d+)", r"\\tau_{\1}", out)
    return f"${out}$"


_SAFE = re.compile(r"[A-Za-z0-9.+−τ() ]+")


def _event_text(event: str) -> str:
    m = re.fullmatch(r"tau(\d+)", event)
    return f"$\\tau_{{{m[1]}}}$" if m else event


# -- Fig. 5: workspace and trajectory ------------------------------------------------------------------


def _draw_scene(ax: Any, world: World, run: Any, colours: dict[str, str], *, main: bool) -> None:
    """Workspace boundary, obstacles, regions, start, trajectory by mode and final state on ``ax``."""
    from matplotlib.patches import Circle

    traj = run.trajectory
    xy = np.asarray(traj.x, dtype=float)[:, :2]
    small = 8.5 if main else 7.5
    ax.add_patch(Circle((0.0, 0.0), world.workspace_radius, fill=False, ec="black", lw=1.4, zorder=1))
    grow = inflation(world)  # what the controllers keep clear of: grown by the body and the margin
    for name, ob in world.obstacles.items():
        c, r = ob.ball.center[:2], ob.ball.radius
        ax.add_patch(Circle((c[0], c[1]), r, fc=_OBSTACLE_FILL, ec="black", lw=1.0, zorder=2))
        if grow > 0.0 and main:
            ax.add_patch(
                Circle((c[0], c[1]), r + grow, fill=False, ec="#606060", lw=0.7, ls=(0, (3, 2)), zorder=2)
            )
        ax.text(
            c[0],
            c[1],
            name,
            ha="center",
            va="center",
            fontsize=small,
            color="#303030",
            zorder=6,
            clip_on=True,
        )
    for name, reg in world.regions.items():
        c, r = reg.ball.center[:2], reg.ball.radius
        ax.add_patch(Circle((c[0], c[1]), r, fc=_REGION_BLUE, alpha=0.10, ec="none", zorder=3))
        ax.add_patch(Circle((c[0], c[1]), r, fill=False, ec=_REGION_BLUE, lw=1.4, zorder=3))
        ax.plot([c[0]], [c[1]], marker="+", ms=6, color=_REGION_BLUE, zorder=5)
        if main:
            lx, ly = _label_spot(world, xy, name)
            ax.text(
                lx,
                ly,
                name,
                ha="center",
                va="center",
                fontsize=11,
                fontweight="bold",
                color=_REGION_BLUE,
                zorder=7,
            )
    for name, i, j in traj.mode_runs():
        ax.plot(
            xy[i : j + 1, 0],
            xy[i : j + 1, 1],
            color=_colour(colours, name),
            lw=2.0 if main else 1.6,
            zorder=4,
        )
    body = world.robot.radius
    if body > 0.0:  # the body's outline at the start and at the end
        for k in (0, len(xy) - 1):
            ax.add_patch(Circle(xy[k], body, fill=False, ec="black", lw=0.9, zorder=8))
    theta = getattr(traj, "theta", None)
    if theta is not None and len(xy) > 1 and main:  # the unicycle's heading, about 40 arrows
        step = max(1, len(xy) // 40)
        th = np.asarray(theta, dtype=float)[::step]
        ax.quiver(
            xy[::step, 0],
            xy[::step, 1],
            np.cos(th),
            np.sin(th),
            angles="xy",
            width=0.003,
            color="#202020",
            zorder=7,
        )
    ax.plot(
        *world.start[:2], marker="*", ms=15 if main else 11, color="black", mec="white", mew=0.6, zorder=8
    )
    final = traj.mode[-1] if traj.mode else ""
    ax.plot(
        *xy[-1],
        marker="o",
        ms=6 if main else 5,
        color=_colour(colours, final),
        mec="black",
        mew=0.8,
        zorder=8,
    )
    ax.set_aspect("equal")
    ax.grid(True, lw=0.4, alpha=0.4)


def _workspace_figure(fig: Any, world: World, h: HybridAutomaton, run: Any, colours: dict[str, str]) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    n = world.dimension
    traj = run.trajectory
    r_w = float(world.workspace_radius)
    # the via-points the run flew (a reach is routed when it is flown), else the automaton's legs
    vias: list[tuple[str, tuple[float, ...]]] = [(leg.name, leg.via) for leg in getattr(run, "legs", ())] or [
        (m.name, m.flow.via) for m in h.modes() if m.kind == "leg" and m.flow.via is not None
    ]
    final = traj.mode[-1] if traj.mode else ""
    entries = _mode_legend(run, colours)
    entries += [
        (Line2D([], [], ls="none", marker="*", ms=12, color="black"), f"start $x(0)$ = {list(world.start)}"),
        (
            Line2D([], [], ls="none", marker="o", ms=6, color=_colour(colours, final), mec="black"),
            f"final state (t = {traj.duration:g} s)",
        ),
        *(
            [
                (
                    Line2D([], [], ls="none", marker="D", ms=5, color="#808080", mec="black"),
                    "via-points (guided legs)",
                )
            ]
            if vias
            else []
        ),
        (Patch(fc=_REGION_BLUE, alpha=0.3, ec=_REGION_BLUE), "goal regions (balls)"),
        (Patch(fc=_OBSTACLE_FILL, ec="black"), "obstacles"),
        (Line2D([], [], color="black", lw=1.4), rf"workspace boundary $\|x\| = {r_w:g}$"),
    ]
    # the legend and the zooms share the right column: fewer zooms as the legend grows (14 modes fit)
    zooms = _goal_regions(world, h)[: 3 if len(entries) <= 12 else 2 if len(entries) <= 16 else 1]
    gs = fig.add_gridspec(
        len(zooms) + 1,
        2,
        width_ratios=[2.7, 1.0],
        height_ratios=[max(1.25, 0.12 * len(entries))] + [1.0] * len(zooms),
    )
    ax = fig.add_subplot(gs[:, 0])
    _draw_scene(ax, world, run, colours, main=True)
    pad = 0.06 * r_w
    ax.set_xlim(-r_w - pad, r_w + pad)
    ax.set_ylim(-r_w - pad, r_w + pad)
    ax.set_xlabel(r"$x_1$ [m]")
    ax.set_ylabel(r"$x_2$ [m]")
    name, second = _title_lines(world, run)
    lines = [f"{name}: workspace and closed-loop trajectory"]
    if n > 2:
        lines.append(f"projection onto the $(x_1, x_2)$ plane of $\\mathbb{{R}}^{n}$")
    lines.append(second)
    ax.set_title("\n".join(lines), fontsize=11)
    for label, via in vias:
        vx, vy = via[0], via[1]
        ax.plot([vx], [vy], marker="D", ms=4.5, color=_colour(colours, label), mec="black", mew=0.6, zorder=9)
        ax.annotate(
            label.rpartition("@")[2],
            (vx, vy),
            xytext=(4, 4),
            textcoords="offset points",
            fontsize=7.5,
            color="#202020",
            zorder=9,
        )

    for k, q in enumerate(zooms):
        z = fig.add_subplot(gs[k + 1, 1])
        _draw_scene(z, world, run, colours, main=False)
        ball = world.regions[q].ball
        c, half = ball.center[:2], 2.0 * ball.radius
        z.set_xlim(c[0] - half, c[0] + half)
        z.set_ylim(c[1] - half, c[1] + half)
        z.tick_params(labelsize=7.5)
        z.set_title(f"around {q} ($r_{{{q}}}$ = {ball.radius:g} m)", fontsize=9, color=_REGION_BLUE)

    box = fig.add_subplot(gs[0, 1])
    box.axis("off")
    box.legend(
        [e[0] for e in entries],
        [e[1] for e in entries],
        loc="upper left",
        fontsize=8.5 if len(entries) <= 16 else 7.0,
        title="modes (stays)",
        title_fontsize=9,
        frameon=False,
        borderaxespad=0.0,
    )


def _label_spot(world: World, xy: Any, region: str) -> tuple[float, float]:
    """Where to put a region's name: just outside its circle, in the direction (of eight) farthest
    from the trajectory and from the obstacles' discs (all in the plotted plane)."""
    ball = world.regions[region].ball
    c = np.asarray(ball.center[:2], dtype=float)
    gap = 0.45 + 0.02 * world.workspace_radius
    best, best_score = c + (ball.radius + gap) * np.array([1.0, 1.0]) / math.sqrt(2.0), -math.inf
    for k in (1, 3, 5, 7, 2, 0, 4, 6):  # diagonals first
        a = k * math.pi / 4.0
        p = c + (ball.radius + gap) * np.array([math.cos(a), math.sin(a)])
        score = float(np.min(np.linalg.norm(xy - p, axis=1))) if len(xy) else math.inf
        for ob in world.obstacles.values():
            d = float(np.linalg.norm(p - np.asarray(ob.ball.center[:2], dtype=float))) - ob.ball.radius
            score = min(score, d + 0.3)
        if np.linalg.norm(p) > world.workspace_radius - 0.3:
            score = min(score, -1.0)
        if score > best_score + 1e-9:
            best, best_score = p, score
    return float(best[0]), float(best[1])


# -- Fig. 6: distance to each goal's centre over time ---------------------------------------------------


def _goal_regions(world: World, h: HybridAutomaton) -> list[str]:
    """Regions the automaton steers to, in visiting order (all regions when there are none)."""
    goals: list[str] = []
    for m in h.modes():
        g = m.flow.goal if m.kind in REGION_KINDS else None
        if g is not None and g in world.regions and g not in goals:
            goals.append(g)
    return goals or list(world.regions)


def _deadlines(
    h: HybridAutomaton, events: dict[str, float], legs: tuple[Any, ...] = ()
) -> list[tuple[str, str, float]]:
    """``(mode, bound text, time)`` for each reach mode whose deadline resolves with the run's events,
    and each leg the run flew (its share of the time left when it was routed)."""
    out: list[tuple[str, str, float]] = [
        (leg.name, f"{leg.deadline:.4g}", float(leg.deadline)) for leg in legs if math.isfinite(leg.deadline)
    ]
    for m in h.modes():
        if m.kind not in ("reach", "leg") or m.flow.deadline is None:
            continue
        try:
            t = float(m.flow.leg_deadline(events) if m.kind == "leg" else m.flow.deadline.resolve(events))
        except KeyError:
            continue
        if math.isfinite(t):
            out.append((m.name, m.flow.by_text() if m.kind == "leg" else str(m.flow.deadline), t))
    return out


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _distance_figure(fig: Any, world: World, h: HybridAutomaton, run: Any, colours: dict[str, str]) -> None:
    """Paper Fig. 6: per goal region, the distance to its centre against the radius, the deadlines and
    the events (named on a top axis); the speed against the limit when the robot has one; a legend."""
    goals = _goal_regions(world, h)
    if not goals:
        ax = fig.add_subplot(1, 1, 1)
        ax.text(0.5, 0.5, "no goal regions", ha="center", va="center", transform=ax.transAxes)
        return
    t = np.asarray(run.trajectory.t, dtype=float)
    x = np.asarray(run.trajectory.x, dtype=float)
    deadlines = _deadlines(h, dict(run.events), tuple(getattr(run, "legs", ())))
    events = sorted(run.events.items(), key=lambda kv: kv[1])
    t_end = float(t[-1]) if len(t) else 1.0
    limit = world.robot.max_speed
    n_panels = len(goals) + (limit is not None)
    fig.set_size_inches(8.6, max(6.0, 1.1 * n_panels + 2.0))  # many goals: taller, not thinner panels
    panels = fig.subplots(n_panels, 1, sharex=True, squeeze=False)[:, 0]
    axes = panels[: len(goals)]
    if limit is not None and len(t) > 1:
        _speed_panel(panels[-1], t, x, limit)
    short = len(goals) > 3  # short panel labels, the long one once for the figure
    for ax, q in zip(axes, goals, strict=True):
        _distance_panel(ax, world, q, run, colours, deadlines, events)
        ax.set_xlim(0.0, t_end)
        if short:
            ax.set_ylabel(rf"$d_{{{q}}}$ [m]")
    if short:
        fig.supylabel(r"$d_q(t) = \|x(t) - x_q\|$, the distance to goal region q's centre", fontsize=10)
    panels[-1].set_xlabel("time $t$ [s]")
    rows = _top_marks(axes[0], _marked_times(deadlines, events, colours), t_end)
    name, second = _title_lines(world, run)
    axes[0].set_title(
        f"{name}: distance to the goal regions' centres\n{second}", fontsize=11, pad=6.0 + 11.0 * rows
    )
    _distance_legend(fig, run, colours, deadlines, events)


_EVENT_STYLE: dict[str, Any] = {"color": "#404040", "lw": 1.0, "ls": (0, (2, 2))}


def _speed_panel(ax: Any, t: Any, x: Any, limit: float) -> None:
    """The speed over time (finite differences of the samples) against the robot's limit."""
    speed = np.linalg.norm(np.diff(x, axis=0), axis=1) / np.diff(t)
    ax.step(t[:-1], speed, where="post", color="black", lw=1.0)
    ax.axhline(limit, color="#c0392b", lw=1.1, ls="--")
    ax.set_ylabel("speed [m/s]")
    ax.set_ylim(0.0, 1.1 * max(limit, float(speed.max())))
    ax.grid(True, lw=0.4, alpha=0.4)


def _distance_panel(
    ax: Any,
    world: World,
    q: str,
    run: Any,
    colours: dict[str, str],
    deadlines: list[tuple[str, str, float]],
    events: list[tuple[str, float]],
) -> None:
    """One goal region: ‖x(t) − x_q‖ by mode, its radius r and the guard's r − margin, the deadlines
    (a guided leg's thin and dotted) and the events."""
    from matplotlib.transforms import blended_transform_factory

    traj = run.trajectory
    t = np.asarray(traj.t, dtype=float)
    reg = world.regions[q]
    d = np.linalg.norm(np.asarray(traj.x, dtype=float) - np.asarray(reg.ball.center, dtype=float), axis=1)
    for name, i, j in traj.mode_runs():
        ax.plot(t[i : j + 1], d[i : j + 1], color=_colour(colours, name), lw=1.8, zorder=4)
    r = reg.ball.radius
    ax.axhline(r, color=_REGION_BLUE, lw=1.1, ls=":", zorder=2)
    ax.axhline(r - world.margin, color=_REGION_BLUE, lw=0.8, ls=(0, (1, 2)), zorder=2)  # the guard
    ax.text(
        1.0,
        r,
        f" $r_{{{q}}}$ = {r:g}",
        transform=blended_transform_factory(ax.transAxes, ax.transData),
        ha="left",
        va="center",
        fontsize=8.5,
        color=_REGION_BLUE,
    )
    ax.set_ylim(0.0, max(float(np.max(d)) if len(d) else 1.0, r) * 1.06)
    for mode, _, td in deadlines:
        leg = "@" in mode
        ax.axvline(
            td, color=_colour(colours, mode), lw=0.8 if leg else 1.2, ls=":" if leg else "--", zorder=3
        )
    for _, te in events:
        ax.axvline(te, zorder=3, **_EVENT_STYLE)
    ax.set_ylabel(rf"$\|x(t) - x_{{{q}}}\|$ [m]")
    ax.grid(True, lw=0.4, alpha=0.4)


def _marked_times(
    deadlines: list[tuple[str, str, float]], events: list[tuple[str, float]], colours: dict[str, str]
) -> dict[float, tuple[list[str], str]]:
    """Time → (the short names marked there, their colour): deadlines (not a guided leg's) and events."""
    marks: dict[float, tuple[list[str], str]] = {}
    for mode, text, td in deadlines:
        if "@" in mode:  # legs are listed in the legend only
            continue
        label = f"{td:g} s" if _is_number(text) else _math(text)
        marks.setdefault(round(td, 9), ([], _colour(colours, mode)))[0].append(label)
    for ev, te in events:
        marks.setdefault(round(te, 9), ([], "#404040"))[0].append(_event_text(ev))
    return marks


#: Width of one character of a top-axis label at 9 pt, as a share of a distance panel's width (about
#: 5.2 in of the 8.6 in figure): what the rows of labels are laid out with.
_CHAR_WIDTH = 0.0125


def _visible_length(label: str) -> int:
    """How many characters ``label`` shows (mathtext's markup not counted: ``$\tau_{1}$`` shows 2)."""
    return len(re.sub(r"[${}_^]", "", re.sub(r"\\[A-Za-z]+", "x", label)))


def _top_marks(ax: Any, marks: dict[float, tuple[list[str], str]], t_end: float) -> int:
    """Name the marked times above ``ax``: a tick at each, its label on the first row where it overlaps
    no other (rows stack upwards). Returns the number of rows."""
    from matplotlib.transforms import blended_transform_factory, offset_copy

    if not marks:
        return 0
    ticks = sorted(marks)
    top_axis = ax.secondary_xaxis("top")
    top_axis.set_xticks(ticks, [""] * len(ticks))
    top_axis.tick_params(axis="x", length=3)
    base = blended_transform_factory(ax.transData, ax.transAxes)
    row_ends: list[float] = []  # per row, where its last label ends (a share of the axis width)
    span = max(t_end, 1e-12)
    for k in ticks:
        label, colour = ", ".join(marks[k][0]), marks[k][1]
        half = 0.5 * _CHAR_WIDTH * _visible_length(label) + 0.006
        at = k / span
        row = next((i for i, end in enumerate(row_ends) if at - half > end), len(row_ends))
        if row == len(row_ends):
            row_ends.append(at + half)
        else:
            row_ends[row] = at + half
        ax.text(
            k,
            1.0,
            label,
            transform=offset_copy(base, fig=ax.figure, y=4.0 + 11.0 * row, units="points"),
            ha="center",
            va="bottom",
            fontsize=9,
            color=colour,
            clip_on=False,
        )
    return len(row_ends)


def _distance_legend(
    fig: Any,
    run: Any,
    colours: dict[str, str],
    deadlines: list[tuple[str, str, float]],
    events: list[tuple[str, float]],
) -> None:
    """The legend beside the panels: the modes, the radius, the deadlines and the events; smaller and
    in two columns when there are many (14 modes and their deadlines still fit)."""
    from matplotlib.lines import Line2D

    exits = {m.event: m.exit for m in run.modes if m.event}
    entries = _mode_legend(run, colours)
    entries.append((Line2D([], [], color=_REGION_BLUE, lw=1.1, ls=":"), "region radius $r_q$"))
    leg_times: dict[str, list[float]] = {}
    for mode, _, td in deadlines:
        if "@" in mode:
            leg_times.setdefault(mode.partition("@")[0], []).append(td)
    for mode, times in leg_times.items():
        text = ", ".join(f"{v:.3g}" for v in times)
        handle = Line2D([], [], color=_colour(colours, mode), lw=0.8, ls=":")
        entries.append((handle, f"leg deadlines of {mode}@1–{len(times)}: {text} s"))
    for mode, text, td in deadlines:
        if "@" in mode:
            continue
        bound = f"{td:g} s" if _is_number(text) else f"{_math(text)} = {td:.4g} s"
        entries.append(
            (Line2D([], [], color=_colour(colours, mode), lw=1.2, ls="--"), f"deadline of {mode}: {bound}")
        )
    for ev, te in events:
        why = f" ({exits[ev]})" if ev in exits and exits[ev] else ""
        entries.append((Line2D([], [], **_EVENT_STYLE), f"event {_event_text(ev)} = {te:.4g} s{why}"))
    many = len(entries) > 22
    fig.legend(
        [e[0] for e in entries],
        [e[1] for e in entries],
        loc="outside right upper",
        fontsize=7.0 if many else 8.5,
        ncols=2 if len(entries) > 34 else 1,
        title="modes (stays) and marked times",
        title_fontsize=9,
        frameon=False,
    )
