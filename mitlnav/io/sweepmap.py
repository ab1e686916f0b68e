"""The picture of a sweep: every start on the workspace, coloured by its run's robustness, and a histogram.

Responsibility: ``World, starts, robustness, failed → PNG/SVG/PDF``. The left panel is the workspace
(obstacles grey, regions blue) with one dot per start on a diverging colour map centred at 0 (blue
satisfied with margin, red violated), failed runs marked with a black ×, and runs without a finite
robustness (−∞: a task never run) in dark red at the map's end; in 3-D it is the projection on
(x₁, x₂). The right panel is the histogram of the finite robustness values.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mitlnav.world.model import World

__all__ = ["write_sweep_map"]

_DPI = 130
_OBSTACLE_FILL = "#c8c8c8"
_REGION_BLUE = "#1f5fbf"


def write_sweep_map(
    world: World,
    starts: NDArray[np.float64],
    robustness: NDArray[np.float64],
    failed: NDArray[np.bool_],
    path: Path,
    fmt: str = "png",
    *,
    title: str = "",
) -> None:
    """Draw the sweep's map and histogram into ``path`` (no checks of the path: the CLI does them)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    xy = np.asarray(starts, dtype=float)[:, :2]
    rob = np.asarray(robustness, dtype=float)
    bad = np.asarray(failed, dtype=bool)
    fig = Figure(figsize=(13.0, 6.2), layout="constrained")
    canvas = FigureCanvasAgg(fig)
    try:
        ax, hx = fig.subplots(1, 2, width_ratios=[1.25, 1.0])
        _draw_world(ax, world)
        _draw_starts(fig, ax, world, xy, rob, bad, title)
        _draw_histogram(hx, rob)
        fig.savefig(path, dpi=_DPI, format=fmt)
    finally:
        fig.clear()
        del canvas, fig


def _draw_world(ax: Any, world: World) -> None:
    """The workspace boundary, the obstacles (grey, named) and the regions (blue circles, named)."""
    from matplotlib.patches import Circle

    ax.add_patch(Circle((0.0, 0.0), world.workspace_radius, fill=False, ec="black", lw=1.2, zorder=1))
    for name, ob in world.obstacles.items():
        c, r = (ob.ball.center[0], ob.ball.center[1]), ob.ball.radius
        ax.add_patch(Circle(c, r, fc=_OBSTACLE_FILL, ec="black", lw=0.8, alpha=0.7, zorder=2))
        ax.text(c[0], c[1], name, ha="center", va="center", fontsize=8, color="#303030", zorder=6)
    for name, reg in world.regions.items():
        c, r = (reg.ball.center[0], reg.ball.center[1]), reg.ball.radius
        ax.add_patch(Circle(c, r, fill=False, ec=_REGION_BLUE, lw=1.6, zorder=5))
        ax.text(
            c[0],
            c[1],
            name,
            ha="center",
            va="center",
            fontsize=11,
            fontweight="bold",
            color=_REGION_BLUE,
            zorder=7,
        )


def _draw_starts(
    fig: Any,
    ax: Any,
    world: World,
    xy: NDArray[np.float64],
    rob: NDArray[np.float64],
    bad: NDArray[np.bool_],
    title: str,
) -> None:
    """One dot per start, coloured by its robustness on a diverging scale centred at 0 (−∞ at the
    scale's end), a black × on every failed start, the colour bar and the map's title."""
    from matplotlib.colors import TwoSlopeNorm

    finite = np.isfinite(rob)
    lo = float(np.min(rob[finite])) if finite.any() else -1.0
    hi = float(np.max(rob[finite])) if finite.any() else 1.0
    span = max(abs(lo), abs(hi), 1e-12)
    norm = TwoSlopeNorm(vcenter=0.0, vmin=min(lo, -1e-3 * span), vmax=max(hi, 1e-3 * span))
    shown = np.where(finite, rob, float(norm.vmin if norm.vmin is not None else lo))
    size = float(np.clip(9000.0 / max(len(xy), 1), 2.0, 40.0))
    sc = ax.scatter(xy[:, 0], xy[:, 1], c=shown, cmap="RdBu", norm=norm, s=size, lw=0, zorder=3)
    if bad.any():
        ax.scatter(
            xy[bad, 0], xy[bad, 1], marker="x", c="black", s=size * 1.6, lw=0.6, zorder=4, label="failed"
        )
        ax.legend(loc="upper right", fontsize=8, framealpha=0.85)
    fig.colorbar(sc, ax=ax, shrink=0.85, label="robustness (−∞ at the end of the map)")
    r_w = world.workspace_radius
    ax.set_xlim(-1.04 * r_w, 1.04 * r_w)
    ax.set_ylim(-1.04 * r_w, 1.04 * r_w)
    ax.set_aspect("equal")
    proj = " (projection on x₁, x₂)" if world.dimension > 2 else ""
    ax.set_title(
        f"{title}{': ' if title else ''}{len(xy)} starts, {int(bad.sum())} failed{proj}", fontsize=10
    )
    ax.set_xlabel("x₁")
    ax.set_ylabel("x₂")


def _draw_histogram(hx: Any, rob: NDArray[np.float64]) -> None:
    """The robustness of the runs on a symmetric-log axis (the guard margin, 1e-3, and violations of
    metres both show), 0 always a bin edge so that no bin mixes satisfied and violated runs, the
    violated bins red; the runs at −∞ counted in the title."""
    finite = np.isfinite(rob)
    vals = rob[finite]
    if vals.size:
        nz = np.abs(vals[vals != 0.0])
        lt = 10.0 ** math.floor(math.log10(float(nz.min()))) if nz.size else 1.0
        edges_u = _symlog_edges(vals, lt)

        def back(u: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.sign(u) * lt * (10.0 ** np.abs(u) - 1.0)

        counts, edges, patches = hx.hist(vals, bins=back(edges_u), color="#4a7fc0", ec="white", lw=0.3)
        hx.set_xscale("symlog", linthresh=lt)
        if counts.max() > 50 * max(1.0, counts[counts > 0].min()):
            hx.set_yscale("log")  # a few violations beside thousands of satisfied runs
        for p, left, right in zip(patches, edges[:-1], edges[1:], strict=True):
            if left + right < 0.0:
                p.set_facecolor("#c0392b")
        hx.axvline(0.0, color="black", lw=0.8)
    n_inf = int((~finite).sum())
    hx.set_title(f"robustness of {vals.size} runs" + (f" ({n_inf} more at −∞)" if n_inf else ""), fontsize=10)
    hx.set_xlabel("robustness at t = 0")
    hx.set_ylabel("runs")


def _symlog_edges(vals: NDArray[np.float64], lt: float) -> NDArray[np.float64]:
    """Bin edges, in the symmetric-log coordinate u = sign(v)·log10(1 + |v|/lt), with 0 among them:
    about √n bins (10 to 60), shared between the negative and the positive side by their extent."""

    def fwd(v: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.sign(v) * np.log10(1.0 + np.abs(v) / lt)

    k = max(10, min(60, int(math.sqrt(vals.size))))
    u_lo, u_hi = float(fwd(np.array([vals.min()]))[0]), float(fwd(np.array([vals.max()]))[0])
    span = max(u_hi, 0.0) - min(u_lo, 0.0)  # > 0: some value is not 0
    parts = [np.array([0.0])]
    if u_lo < 0.0:
        parts.append(np.linspace(u_lo, 0.0, max(2, min(k, round(k * -u_lo / span)) + 1)))
    if u_hi > 0.0:
        parts.append(np.linspace(0.0, u_hi, max(2, min(k, round(k * u_hi / span)) + 1)))
    edges_u = np.unique(np.concatenate(parts))
    return edges_u if edges_u.size >= 2 else np.array([-1.0, 1.0])
