"""Trajectory CSV files: ``t,x1,…,xn,mode`` (docs/design.md §7).

Responsibility: read and write :class:`~mitlnav.trajectory.Trajectory` values as CSV. Input: a path
(and optionally the world, to check the dimension and the mode names); output: a Trajectory, or a file.
Every problem in a file is a :class:`~mitlnav.errors.TrajectoryError` that names the file and the line:
an empty file, a bad header, missing or extra columns, a non-numeric, NaN or infinite cell, time that does
not increase, fewer than two samples, a dimension that differs from the world's, a mode name that does not
follow the convention of :mod:`mitlnav.trajectory` or names a region the world does not have.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from mitlnav.errors import FileError, TrajectoryError
from mitlnav.files import TRAJECTORY_LIMIT, read_text, strict_float
from mitlnav.trajectory import Trajectory, parse_mode_label
from mitlnav.world.model import World

__all__ = ["read_csv", "write_csv"]


def _header(n: int) -> list[str]:
    return ["t", *(f"x{i}" for i in range(1, n + 1)), "mode"]


def read_csv(path: str | Path, world: World | None = None) -> Trajectory:
    """Read a trajectory CSV with header ``t,x1,…,xn,mode`` (``mode`` empty when unknown).

    Parameters
    ----------
    path : str or Path
    world : World, optional
        When given, the dimension n must be the world's and every mode's region must be one of its regions.

    Raises
    ------
    TrajectoryError
        With the file and the 1-based line of the problem (module docstring lists the checks).
    """
    name = str(path)
    try:  # capped; a spreadsheet's BOM is dropped
        text = read_text(path, TRAJECTORY_LIMIT, what="trajectory file")
    except FileError as e:
        raise TrajectoryError(e.reason, path=name) from None
    try:
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as e:
        raise TrajectoryError(f"not a CSV text file ({e})", path=name) from None
    numbered = [(i + 1, r) for i, r in enumerate(rows) if r and any(c.strip() for c in r)]
    if not numbered:
        raise TrajectoryError("empty file: expected a header 't,x1,...,xn,mode' and samples", path=name)
    line0, head = numbered[0]
    head = [c.strip() for c in head]
    n = len(head) - 2
    if n < 1 or head != _header(n):
        raise TrajectoryError(
            f"bad header {','.join(head)!r}: expected 't,x1,...,xn,mode' (e.g. 't,x1,x2,mode')",
            path=name,
            line=line0,
        )
    if world is not None and n != world.dimension:
        raise TrajectoryError(
            f"the trajectory has {n} coordinates (x1..x{n}), the world has dimension {world.dimension}",
            path=name,
            line=line0,
        )
    regions = set(world.regions) if world is not None else None
    t: list[float] = []
    xs: list[list[float]] = []
    modes: list[str] = []
    width = n + 2
    for line, row in numbered[1:]:
        if len(row) != width:
            what = "missing" if len(row) < width else "extra"
            raise TrajectoryError(
                f"{what} columns: {len(row)} cells, the header has {width} ({','.join(head)})",
                path=name,
                line=line,
            )
        nums: list[float] = []
        for col, cell in zip(head[:-1], row[:-1], strict=True):
            try:
                v = strict_float(cell)
            except ValueError:
                raise TrajectoryError(
                    f"column {col}: {cell.strip()!r} is not a number", path=name, line=line
                ) from None
            if not math.isfinite(v):
                raise TrajectoryError(f"column {col}: {cell.strip()!r} is not finite", path=name, line=line)
            nums.append(v)
        mode = row[-1].strip()
        if mode:
            label = parse_mode_label(mode)
            if label is None:
                raise TrajectoryError(
                    f"mode {mode!r} is not a mode name (expected reach:R, task:R, done or violated, "
                    "optionally with #k for the k-th visit, or empty)",
                    path=name,
                    line=line,
                )
            if regions is not None and label.region is not None and label.region not in regions:
                known = ", ".join(sorted(regions)) or "none"
                raise TrajectoryError(
                    f"mode {mode!r} names region {label.region!r}, which the world does not have (regions: {known})",
                    path=name,
                    line=line,
                )
        if t and nums[0] <= t[-1]:
            raise TrajectoryError(
                f"time does not increase: t = {nums[0]!r} after t = {t[-1]!r}", path=name, line=line
            )
        t.append(nums[0])
        xs.append(nums[1:])
        modes.append(mode)
    if len(t) < 2:
        raise TrajectoryError(
            f"{len(t)} sample{'s' if len(t) != 1 else ''}: a trajectory needs at least 2",
            path=name,
            line=line0,
        )
    return Trajectory(np.asarray(t), np.asarray(xs).reshape(len(t), n), tuple(modes))


def write_csv(traj: Trajectory, path: str | Path) -> None:
    """Write ``traj`` as ``t,x1,…,xn,mode``; numbers in ``repr`` form, so reading back is exact."""
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(_header(traj.dimension))
        for ti, xi, mi in zip(traj.t.tolist(), traj.x.tolist(), traj.mode, strict=True):
            w.writerow([repr(ti), *(repr(v) for v in xi), mi])
