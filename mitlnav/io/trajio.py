"""Trajectory files: CSV and Parquet logs, as robots write them (docs/design.md §7).

Responsibility: read and write :class:`~mitlnav.trajectory.Trajectory` values. Input: a path, a
:class:`Columns` mapping (which column is the time, which are the position, which, if any, the mode;
a time scale for integer stamps) and optionally the world (to check the dimension and the mode names);
output: a Trajectory, or a file. The default mapping is mitlnav's own ``t,x1,…,xn[,mode]``; any other
header is mapped with ``Columns`` (the CLI's ``--time``, ``--position``, ``--mode``, ``--time-scale``),
and columns not named are ignored — but a planar log's ``theta`` column (a unicycle's heading, in
radians, as :func:`write_csv` writes it) is read back into ``Trajectory.theta`` when present.

Reading runs on Arrow's C parser (pyarrow). A file it rejects — or one that fails a check afterwards —
is read again by :func:`_read_csv_lines`, a line-by-line reader whose only job is to say exactly
*what* is wrong and *where*; it is also the authority: a file it accepts is read as it reads it.
Every problem is a :class:`~mitlnav.errors.TrajectoryError` that names the file and the line (the row,
for Parquet): an empty file, a header without the named columns, missing or extra cells, a cell that
is not a decimal number (``5_0`` and ``0x10`` are not), NaN or infinite values, time that does not
increase, fewer than two samples, a dimension that differs from the world's, a mode name that does not
follow the convention of :mod:`mitlnav.trajectory` or names a region the world does not have.

This is the only module that imports pyarrow.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from mitlnav import extras
from mitlnav.errors import FileError, TrajectoryError, listing
from mitlnav.files import TRAJECTORY_LIMIT, read_bytes, strict_float
from mitlnav.trajectory import LABEL_FORMS, Trajectory, parse_mode_label
from mitlnav.world.model import MAX_LENGTH, World

if TYPE_CHECKING:
    import pyarrow as pa

__all__ = [
    "Columns",
    "read_trajectory",
    "read_csv",
    "read_parquet",
    "write_trajectory",
    "write_csv",
    "write_parquet",
    "is_parquet",
    "LogStream",
]

PARQUET_SUFFIXES = (".parquet", ".pq")
_INTEGER = re.compile(r"\s*[-+]?[0-9]+\s*\Z")


def is_parquet(path: str | Path) -> bool:
    """Whether ``path`` names a Parquet file (by its suffix: ``.parquet`` or ``.pq``)."""
    return Path(path).suffix.lower() in PARQUET_SUFFIXES


@dataclass(frozen=True, slots=True)
class Columns:
    """Which columns of a log hold what.

    Attributes
    ----------
    time : str
        The time column (default ``t``).
    position : tuple of str, optional
        The position columns, in order (default ``x1, …, xn``: all such columns, or the world's n).
    mode : str, optional
        The mode column; by default ``mode`` when the header has it. ``""`` ignores any mode column.
    time_scale : float
        Seconds per time unit (``1e-9`` for nanosecond stamps). Integer stamps are differenced
        exactly (as integers) before scaling, so 19-digit nanosecond stamps lose nothing.
    """

    time: str | None = None
    position: tuple[str, ...] | None = None
    mode: str | None = None
    time_scale: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.time_scale) and self.time_scale > 0):
            raise TrajectoryError(f"the time scale must be a positive number, not {self.time_scale!r}")
        if self.position is not None and len(set(self.position)) != len(self.position):
            raise TrajectoryError(f"a position column is named twice: {','.join(self.position)}")


@dataclass(frozen=True, slots=True)
class _Layout:
    """The columns resolved against a header: indices and names."""

    time: int
    position: tuple[int, ...]
    mode: int | None
    names: tuple[str, ...]
    theta: int | None = None  # a unicycle's heading (radians), read back when the header has it


#: The time column when ``--time`` is not given: the first of these the header has.
TIME_NAMES = ("t", "time", "timestamp")


def _resolve(head: Sequence[str], cols: Columns, world: World | None, where: str, line: int) -> _Layout:
    """Find the named columns in a header (or say, at once, every one that is missing and how to name it).

    Defaults: the time is ``t``, else ``time``, else ``timestamp``; the position ``x1…xn``, else ``x, y``
    (and ``z`` in three dimensions); the mode ``mode`` when there is one.
    """
    names = tuple(head)
    shown = ",".join(names)
    index: dict[str, int] = {}
    for i, name in enumerate(names):
        index.setdefault(name, i)
    missing: list[str] = []

    if cols.time is not None:
        t = index.get(cols.time, -1)
        if t < 0:
            missing.append(f"no time column {cols.time!r} (--time COL)")
    else:
        t = next((index[n] for n in TIME_NAMES if n in index), -1)
        if t < 0:
            missing.append("no time column 't' (nor time, timestamp; name it with --time COL)")
    pos: tuple[int, ...] = ()
    if cols.position is not None:
        absent = [p for p in cols.position if p not in index]
        if absent:
            which = ", ".join(repr(p) for p in absent)
            missing.append(
                f"no position column{'s' if len(absent) > 1 else ''} {which} (--position COL,COL[,COL])"
            )
        else:
            pos = tuple(index[p] for p in cols.position)
    else:
        n = 0
        while f"x{n + 1}" in index:
            n += 1
        dim = world.dimension if world is not None else None
        if n:
            pos = tuple(index[f"x{i}"] for i in range(1, n + 1))
        elif "x" in index and "y" in index and (dim is None or dim <= 3):
            xyz = ("x", "y", "z") if (dim == 3 or (dim is None and "z" in index)) else ("x", "y")
            if all(c in index for c in xyz):
                pos = tuple(index[c] for c in xyz)
        if not pos:
            missing.append(
                "no position columns x1..xn (nor x,y[,z]; name them with --position COL,COL[,COL])"
            )
    mode: int | None
    if cols.mode == "":
        mode = None
    elif cols.mode is not None:
        mode = index.get(cols.mode)
        if mode is None:
            missing.append(f"no mode column {cols.mode!r} (--mode COL, or --mode '' for none)")
    else:
        mode = index.get("mode")
    if missing:
        raise TrajectoryError(
            f"bad header {shown!r}: {'; '.join(missing)} (expected 't,x1,...,xn[,mode]')",
            path=where,
            line=line,
        )
    if world is not None and len(pos) != world.dimension:
        cols_text = ",".join(names[i] for i in pos)
        raise TrajectoryError(
            f"the trajectory has {len(pos)} coordinates ({cols_text}), the world has dimension {world.dimension}",
            path=where,
            line=line,
        )
    used = [t, *pos, *(() if mode is None else (mode,))]
    if len(set(used)) != len(used):
        raise TrajectoryError(
            f"bad header {shown!r}: one column is named for two roles", path=where, line=line
        )
    theta = index.get("theta")  # the heading of a planar robot (written for a unicycle)
    if theta in used or len(pos) != 2:
        theta = None
    return _Layout(t, pos, mode, names, theta)


# ------------------------------------------------------------------------------------------ checks shared


def _check_mode(mode: str, regions: set[str] | None, where: str, line: int | None) -> None:
    label = parse_mode_label(mode)
    if label is None:
        raise TrajectoryError(
            f"mode {mode!r} is not a mode name (expected {LABEL_FORMS}, or empty)",
            path=where,
            line=line,
        )
    if regions is not None and label.region is not None and label.region not in regions:
        known = listing(sorted(regions)) or "none"
        raise TrajectoryError(
            f"mode {mode!r} names region {label.region!r}, which the world does not have (regions: {known})",
            path=where,
            line=line,
        )


def _times(
    stamps: NDArray[Any], scale: float, where: str | None = None, origin: int | float | None = None
) -> tuple[NDArray[np.float64], float]:
    """Seconds, and the stamp they count from (seconds): integer stamps are differenced exactly from the
    first one (or ``origin``) before scaling, so 1.7e18 ns keep their nanoseconds (docs/logs.md);
    decimal stamps are kept as they are (they count from 0)."""
    if not stamps.shape[0]:
        return np.empty(0), 0.0
    first = stamps[0].item() if origin is None else origin
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported below, not warned
        if stamps.dtype.kind in "iu" and isinstance(first, int):
            rel = (stamps - first).astype(np.float64)
            out: NDArray[np.float64] = rel * scale if scale != 1.0 else rel
            zero = float(first * scale) if scale != 1.0 else float(first)
        else:  # decimal stamps as they are (read back exactly); reports show them relative to t0
            t = stamps.astype(np.float64, copy=False)
            out = t * scale if scale != 1.0 else t
            zero = 0.0
    if not math.isfinite(zero):
        raise TrajectoryError(
            f"a time stamp × the time scale {scale:g} is not a finite number of seconds", path=where
        )
    return _finite_seconds(out, scale, where), zero


def _finite_seconds(t: NDArray[np.float64], scale: float, where: str | None) -> NDArray[np.float64]:
    if scale != 1.0 and not bool(np.isfinite(t).all()):
        raise TrajectoryError(
            f"a time stamp × the time scale {scale:g} is not a finite number of seconds", path=where
        )
    return t


def _too_few(n: int, where: str, line: int | None) -> TrajectoryError:
    return TrajectoryError(
        f"{n} sample{'s' if n != 1 else ''}: a trajectory needs at least 2", path=where, line=line
    )


# ------------------------------------------------------------------------------------------ CSV, careful


@dataclass
class _Rows:
    """Samples decoded from rows: raw stamps (int or float), positions, modes, and the rows' line numbers."""

    stamps: list[int | float]
    xs: list[list[float]]
    modes: list[str]
    lines: list[int]
    integer: bool
    last: tuple[int | float, str] | None
    thetas: list[float] = field(default_factory=list)


def _decode_rows(
    numbered: Sequence[tuple[int, list[str]]],
    head: Sequence[str],
    lay: _Layout,
    cols: Columns,
    world: World | None,
    where: str,
    integer: bool,
    last: tuple[int | float, str] | None,
) -> _Rows:
    """Every check, cell by cell, with the line of the first problem (``last``: the stamp before these rows)."""
    regions = set(world.regions) if world is not None else None
    width = len(head)
    out = _Rows([], [], [], [], integer, last, [])
    for line, row in numbered:
        if len(row) != width:
            what = "missing" if len(row) < width else "extra"
            raise TrajectoryError(
                f"{what} columns: {len(row)} cells, the header has {width} ({','.join(head)})",
                path=where,
                line=line,
            )
        nums: list[float] = []
        for i in (lay.time, *lay.position, *(() if lay.theta is None else (lay.theta,))):
            cell = row[i]
            try:
                v = strict_float(cell)
            except ValueError:
                raise TrajectoryError(
                    f"column {head[i]}: {cell.strip()!r} is not a number", path=where, line=line
                ) from None
            if not math.isfinite(v):
                raise TrajectoryError(
                    f"column {head[i]}: {cell.strip()!r} is not finite", path=where, line=line
                )
            if i != lay.time and i != lay.theta and abs(v) > MAX_LENGTH:
                raise TrajectoryError(
                    f"column {head[i]}: {v:g} m is beyond the largest supported length, {MAX_LENGTH:g} m",
                    path=where,
                    line=line,
                )
            nums.append(v)
        cell = row[lay.time].strip()
        stamp: int | float = nums[0]
        if out.integer and _INTEGER.match(cell):
            stamp = int(cell)  # exact: compared and differenced as integers
        else:
            out.integer = False
        if out.last is not None and stamp <= out.last[0]:
            name = head[lay.time]
            raise TrajectoryError(
                f"time does not increase: {name} = {cell} after {name} = {out.last[1]}", path=where, line=line
            )
        out.last = (stamp, cell)
        mode = row[lay.mode].strip() if lay.mode is not None else ""
        if mode:
            _check_mode(mode, regions, where, line)
        out.stamps.append(stamp)
        if lay.theta is not None:
            out.thetas.append(nums.pop())
        out.xs.append(nums[1:])
        out.modes.append(mode)
        out.lines.append(line)
    return out


def _numbered_rows(text: str, where: str, first_line: int = 1) -> list[tuple[int, list[str]]]:
    try:
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as e:
        raise TrajectoryError(f"not a CSV text file ({e})", path=where) from None
    return [(i + first_line, r) for i, r in enumerate(rows) if r and any(c.strip() for c in r)]


def _strictly_increasing(t: NDArray[np.float64], lines: Sequence[int], scale: float, where: str) -> None:
    if not bool(np.all(t[1:] > t[:-1])):
        k = int(np.flatnonzero(~(t[1:] > t[:-1]))[0]) + 1
        raise TrajectoryError(
            f"time does not increase after scaling by {scale:g}: two samples fall on t = {float(t[k])!r} "
            "(a float holds about 16 digits: the stamps are too close for their size)",
            path=where,
            line=lines[k],
        )


def _read_csv_lines(text: str, cols: Columns, world: World | None, where: str) -> Trajectory:
    """The line-by-line CSV reader: every check, cell by cell, with the line of the first problem.

    The authority for what a valid file is; :func:`read_csv` uses it whenever the C parser or a
    vectorised check rejects a file, so every error names the right line.
    """
    numbered = _numbered_rows(text, where)
    if not numbered:
        raise TrajectoryError("empty file: expected a header 't,x1,...,xn[,mode]' and samples", path=where)
    line0, head = numbered[0]
    head = [c.strip() for c in head]
    lay = _resolve(head, cols, world, where, line0)
    # integer stamps (nanoseconds) are kept exact when scaled
    rows = _decode_rows(numbered[1:], head, lay, cols, world, where, cols.time_scale != 1.0, None)
    n = len(rows.stamps)
    if n < 2:
        raise _too_few(n, where, line0)
    t, origin = _times(
        np.asarray(rows.stamps, dtype=np.int64 if rows.integer else np.float64), cols.time_scale, where
    )
    _strictly_increasing(t, rows.lines, cols.time_scale, where)
    theta = np.asarray(rows.thetas, dtype=float) if lay.theta is not None else None
    return Trajectory(
        t,
        np.asarray(rows.xs, dtype=float).reshape(n, len(lay.position)),
        tuple(rows.modes),
        theta=theta,
        origin=origin,
    )


# ------------------------------------------------------------------------------------------ CSV, fast


class _Rejected(Exception):
    """The fast path cannot take this file as it is: let the careful reader say why."""


def _header_split(data: bytes, start: int = 0) -> tuple[int, bytes, memoryview]:
    """Line number of the first non-blank line at or after byte ``start``, that line, and the bytes after
    it (not copied)."""
    pos, line = start, 1
    while pos < len(data):
        end = data.find(b"\n", pos)
        stop = len(data) if end < 0 else end + 1
        if data[pos:stop].strip(b" \t\r\n,"):
            return line, data[pos:stop], memoryview(data)[stop:]
        pos, line = stop, line + 1
    return line, b"", memoryview(b"")


def _arrow_names(lay: _Layout) -> list[str]:
    return [f"c{i}" for i in range(len(lay.names))]


def _arrow_csv(body: memoryview | bytes, lay: _Layout, integer_time: bool) -> pa.Table:
    """The columns ``lay`` names, parsed by Arrow's C reader (no header; raises ``_Rejected``)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    names = _arrow_names(lay)
    types: dict[str, pa.DataType] = {names[i]: pa.float64() for i in lay.position}
    if lay.theta is not None:
        types[names[lay.theta]] = pa.float64()
    if lay.mode is not None:  # a few distinct labels: dictionary-encoded as they are read
        types[names[lay.mode]] = pa.dictionary(pa.int32(), pa.string())
    wanted = [lay.time, *lay.position, *(() if lay.mode is None else (lay.mode,))]
    wanted += [] if lay.theta is None else [lay.theta]
    for tt in [pa.int64(), pa.float64()] if integer_time else [pa.float64()]:
        try:
            return pacsv.read_csv(
                pa.py_buffer(body),
                memory_pool=pa.system_memory_pool(),  # malloc: freed buffers go back to the system
                read_options=pacsv.ReadOptions(column_names=names, use_threads=False),
                parse_options=pacsv.ParseOptions(newlines_in_values=False),
                convert_options=pacsv.ConvertOptions(
                    column_types={**types, names[lay.time]: tt},
                    include_columns=[names[i] for i in wanted],
                    null_values=[],
                    strings_can_be_null=False,
                    quoted_strings_can_be_null=False,
                ),
            )
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError, UnicodeDecodeError):
            continue
    raise _Rejected


def _fast_csv(
    held: list[bytes], cols: Columns, world: World | None, where: str, start: int = 0
) -> Trajectory:
    """The C-parser path of :func:`read_csv`. ``held`` holds the file's bytes (and nothing else does):
    they are let go once Arrow has parsed them, before the columns become arrays; a file rejected after
    that point is read again by the caller."""
    line0, head_bytes, body = _header_split(held[0], start)
    if not head_bytes or b'"' in head_bytes:
        raise _Rejected  # empty, or a quoted header: the careful reader decides
    head = [c.strip() for c in head_bytes.decode("utf-8").rstrip("\r\n").split(",")]
    lay = _resolve(head, cols, world, where, line0)
    table = _arrow_csv(body, lay, cols.time_scale != 1.0)
    body.release()
    held.clear()
    return _from_table(table, lay, _arrow_names(lay), cols, world, where, None)


def _table_samples(
    table: pa.Table,
    lay: _Layout,
    names: Sequence[str],
    world: World | None,
    where: str,
    row_numbers: bool,
) -> tuple[NDArray[Any], NDArray[np.float64], tuple[str, ...]]:
    """Raw stamps (strictly increasing), positions and modes of a table, every check vectorised.

    A problem raises ``_Rejected`` (CSV: the careful reader will name the line) or, with
    ``row_numbers``, a :class:`TrajectoryError` that names the row (Parquet).
    """
    import pyarrow as pa

    n = table.num_rows

    fail = _failer(where, row_numbers)
    st = _numeric_column(table, names[lay.time], lay.names[lay.time], fail)
    if st.dtype.kind == "f" and not bool(np.all(np.isfinite(st))):
        raise fail(f"column {lay.names[lay.time]}: a value is not finite", int(np.argmin(np.isfinite(st))))
    inc = st[1:] > st[:-1]
    if not bool(inc.all()):
        k = int(np.argmin(inc)) + 1
        raise fail(f"time does not increase: t = {st[k].item()!r} after t = {st[k - 1].item()!r}", k)
    x = np.empty((n, len(lay.position)), dtype=np.float64)
    for j, i in enumerate(lay.position):
        c = table.column(names[i])
        if c.null_count:
            raise fail(f"column {lay.names[i]}: an empty cell", _first_null(c))
        row = 0
        for chunk in c.chunks:  # straight into the column of x, no whole-column copy in between
            v = chunk.to_numpy(zero_copy_only=False)
            if v.dtype.kind not in "iuf":
                raise fail(f"column {lay.names[i]} is not numeric", None)
            x[row : row + v.shape[0], j] = v
            row += v.shape[0]
    bad = ~np.isfinite(x).all(axis=1)
    if bool(bad.any()):
        k = int(np.argmax(bad))
        raise fail(f"a position is not finite: {x[k].tolist()}", k)
    far = (np.abs(x) > MAX_LENGTH).any(axis=1)
    if bool(far.any()):
        k = int(np.argmax(far))
        raise fail(f"a position {x[k].tolist()} is beyond the largest supported length, {MAX_LENGTH:g} m", k)
    modes: tuple[str, ...]
    if lay.mode is None:
        modes = ("",) * n
    else:
        regions = set(world.regions) if world is not None else None
        labelled = np.empty(n, dtype=object)
        offset = 0
        for chunk in table.column(names[lay.mode]).chunks:
            if not pa.types.is_dictionary(chunk.type):
                if not (pa.types.is_string(chunk.type) or pa.types.is_large_string(chunk.type)):
                    raise fail(f"column {lay.names[lay.mode]} is not text", None)
                chunk = chunk.dictionary_encode()
            uniques = [("" if u is None else str(u)).strip() for u in chunk.dictionary.to_pylist()]
            codes = chunk.indices.fill_null(0).to_numpy() if chunk.null_count else chunk.indices.to_numpy()
            labels = np.asarray(uniques + [""], dtype=object)
            if chunk.null_count:  # an empty cell of a Parquet column: unknown mode
                codes = np.where(chunk.is_null().to_numpy(zero_copy_only=False), len(uniques), codes)
            for u, label in enumerate(uniques):
                if label:
                    try:
                        _check_mode(label, regions, where, None)
                    except TrajectoryError as e:
                        hit = np.flatnonzero(codes == u)
                        if hit.size:
                            raise fail(e.reason, offset + int(hit[0])) from None
            labelled[offset : offset + len(chunk)] = labels[codes]
            offset += len(chunk)
        modes = tuple(labelled[:offset].tolist())
        del labelled
    return st, x, modes


def _failer(where: str, row_numbers: bool) -> Callable[[str, int | None], TrajectoryError]:
    """The error for a bad cell of a table read from ``where``: with its row when ``row_numbers``
    (Parquet), else :class:`_Rejected` so that the CSV reader words it with the file's line."""

    def fail(reason: str, row: int | None) -> TrajectoryError:
        if not row_numbers:
            raise _Rejected
        return TrajectoryError(reason + (f" (row {row + 1})" if row is not None else ""), path=where)

    return fail


def _numeric_column(
    table: pa.Table, column: str, name: str, fail: Callable[[str, int | None], TrajectoryError]
) -> NDArray[Any]:
    """Column ``column`` (shown as ``name``) as a numpy array: no empty cell, a numeric type."""
    c = table.column(column)
    if c.null_count:
        raise fail(f"column {name}: an empty cell", _first_null(c))
    v: NDArray[Any] = c.to_numpy()
    if v.dtype.kind not in "iuf":
        raise fail(f"column {name} is not numeric", None)
    return v


def _table_theta(
    table: pa.Table, lay: _Layout, names: Sequence[str], where: str, row_numbers: bool
) -> NDArray[np.float64] | None:
    """The heading column (radians) when the layout has one: numeric, no empty cell, finite."""
    if lay.theta is None:
        return None
    name = lay.names[lay.theta]

    fail = _failer(where, row_numbers)
    v = _numeric_column(table, names[lay.theta], name, fail).astype(np.float64)
    if not bool(np.all(np.isfinite(v))):
        raise fail(f"column {name}: a value is not finite", int(np.argmin(np.isfinite(v))))
    return np.asarray(v, dtype=np.float64)


def _from_table(
    table: pa.Table,
    lay: _Layout,
    names: Sequence[str],
    cols: Columns,
    world: World | None,
    where: str,
    rows_are_lines: int | None,
) -> Trajectory:
    """Vectorised checks and conversion; raises ``_Rejected`` (CSV) or a row-numbered error (Parquet)."""
    n = table.num_rows
    row_numbers = rows_are_lines is not None
    if n < 2:
        if not row_numbers:
            raise _Rejected
        raise _too_few(n, where, None)
    st, x, modes = _table_samples(table, lay, names, world, where, row_numbers)
    theta = _table_theta(table, lay, names, where, row_numbers)
    t, origin = _times(st, cols.time_scale, where)
    inc = t[1:] > t[:-1]
    if not bool(inc.all()):
        if not row_numbers:
            raise _Rejected
        k = int(np.argmin(inc)) + 1
        raise TrajectoryError(
            f"time does not increase after scaling by {cols.time_scale:g}: two samples fall on "
            f"t = {float(t[k])!r} (row {k + 1})",
            path=where,
        )
    return Trajectory(t, x, modes, theta=theta, origin=origin)


def _first_null(c: Any) -> int:
    import pyarrow.compute as pc

    return int(pc.index(pc.is_null(c), True).as_py())


def read_csv(path: str | Path, world: World | None = None, columns: Columns | None = None) -> Trajectory:
    """Read a trajectory CSV (header ``t,x1,…,xn[,mode]``, or any header mapped by ``columns``).

    Parameters
    ----------
    path : str or Path
    world : World, optional
        When given, the dimension n must be the world's and every mode's region must be one of its regions.
    columns : Columns, optional
        Which columns hold the time, the position and the mode (default ``t``, ``x1…xn``, ``mode``).

    Raises
    ------
    TrajectoryError
        With the file and the 1-based line of the problem (module docstring lists the checks).
    """
    where = str(path)
    cols = columns or Columns()
    held = [_log_bytes(path, where)]
    bom = 3 if held[0].startswith(b"\xef\xbb\xbf") else 0  # a spreadsheet's byte-order mark
    if extras.installed("logs"):  # without pyarrow the line reader reads every file (docs/install.md)
        try:
            return _fast_csv(held, cols, world, where, bom)
        except (_Rejected, UnicodeDecodeError):
            pass
    data = (held[0] if held else _log_bytes(path, where))[bom:]
    held.clear()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise TrajectoryError(
            f"not UTF-8 text: byte 0x{data[e.start]:02x} cannot be decoded", path=where, line=line
        ) from None
    return _read_csv_lines(text, cols, world, where)


def _log_bytes(path: str | Path, where: str) -> bytes:
    try:  # capped, so /dev/zero or a runaway log fails at once
        return read_bytes(path, TRAJECTORY_LIMIT, what="trajectory file")
    except FileError as e:
        raise TrajectoryError(e.reason, path=where) from None


# ------------------------------------------------------------------------------------------ streams


class LogStream:
    """A CSV log that arrives in pieces (the online monitor's input): a header, then blocks of whole lines.

    Each block is decoded as :func:`read_csv` decodes a file — Arrow's C reader, the line-by-line
    reader to name the line of a problem — with the checks that span blocks (time increases from one
    block to the next) and the same time conversion, so the samples are the ones ``check`` would read.
    """

    def __init__(
        self,
        header: str,
        columns: Columns | None = None,
        world: World | None = None,
        where: str = "<stdin>",
        header_line: int = 1,
    ) -> None:
        self.cols = columns or Columns()
        self.world = world
        self.where = where
        rows = _numbered_rows(header, where, header_line)
        if not rows:
            raise TrajectoryError("expected a header 't,x1,...,xn[,mode]'", path=where, line=header_line)
        line0, head = rows[0]
        self.head = [c.strip() for c in head]
        self.lay = _resolve(self.head, self.cols, world, where, line0)
        self.line = line0 + 1  # the line number of the next block's first line
        self.integer = self.cols.time_scale != 1.0
        self.origin: int | float | None = None
        self.first_stamp = 0.0  # the first stamp in seconds: times are relative to it
        self.last: tuple[int | float, str] | None = None
        self.count = 0

    @property
    def dimension(self) -> int:
        return len(self.lay.position)

    def decode(self, block: bytes) -> tuple[NDArray[np.float64], NDArray[np.float64], tuple[str, ...]]:
        """Times (seconds), positions and modes of the samples in ``block`` (whole lines)."""
        first = self.line
        self.line += block.count(b"\n") + (0 if block.endswith(b"\n") or not block else 1)
        stamps: NDArray[Any]
        try:
            if not block.strip():
                return np.empty(0), np.empty((0, self.dimension)), ()
            if not extras.installed("logs"):  # without pyarrow: the line reader (docs/install.md)
                raise _Rejected
            table = _arrow_csv(block, self.lay, self.integer)
            stamps, x, modes = _table_samples(
                table, self.lay, _arrow_names(self.lay), self.world, self.where, False
            )
            if stamps.dtype.kind == "f" and self.integer:
                raise _Rejected
            if self.last is not None and not stamps[0].item() > self.last[0]:
                raise _Rejected
            self.last = (stamps[-1].item(), repr(stamps[-1].item()))
        except (_Rejected, UnicodeDecodeError):
            try:
                text = block.decode("utf-8")
            except UnicodeDecodeError as e:
                line = first + block.count(b"\n", 0, e.start)
                raise TrajectoryError(
                    f"not UTF-8 text: byte 0x{block[e.start]:02x} cannot be decoded",
                    path=self.where,
                    line=line,
                ) from None
            numbered = _numbered_rows(text, self.where, first)
            rows = _decode_rows(
                numbered, self.head, self.lay, self.cols, self.world, self.where, self.integer, self.last
            )
            self.integer, self.last = rows.integer, rows.last
            stamps = np.asarray(rows.stamps, dtype=np.int64 if rows.integer else np.float64)
            x = np.asarray(rows.xs, dtype=float).reshape(len(rows.stamps), self.dimension)
            modes = tuple(rows.modes)
        if stamps.shape[0] == 0:
            return np.empty(0), x, modes
        if self.origin is None:
            self.origin = stamps[0].item()
        t = self.times(stamps)
        self.count += stamps.shape[0]
        return t, x, modes

    def times(self, stamps: NDArray[Any]) -> NDArray[np.float64]:
        """Seconds since the first stamp, as :func:`read_csv` computes them (integer stamps differenced
        from the first one); :attr:`first_stamp` is that stamp in seconds."""
        origin = (
            self.origin
            if not (stamps.dtype.kind == "f" and isinstance(self.origin, int))
            else float(self.origin)
        )
        t, self.first_stamp = _times(stamps, self.cols.time_scale, self.where, origin)
        return t


# ------------------------------------------------------------------------------------------ Parquet


def read_parquet(path: str | Path, world: World | None = None, columns: Columns | None = None) -> Trajectory:
    """Read a Parquet log (same columns and checks as :func:`read_csv`; errors name the row)."""
    extras.require("logs", f"{path}: a Parquet log")
    import pyarrow as pa
    import pyarrow.parquet as pq

    where = str(path)
    cols = columns or Columns()
    try:
        data = read_bytes(path, TRAJECTORY_LIMIT, what="trajectory file")
    except FileError as e:
        raise TrajectoryError(e.reason, path=where) from None
    try:
        pf = pq.ParquetFile(pa.BufferReader(data))
        head = list(pf.schema_arrow.names)
    except (pa.ArrowException, OSError, ValueError) as e:
        raise TrajectoryError(f"not a Parquet file ({e})", path=where) from None
    lay = _resolve(head, cols, world, where, 1)
    wanted = sorted({lay.time, *lay.position, *(() if lay.mode is None else (lay.mode,))})
    wanted += [] if lay.theta is None else [lay.theta]
    try:
        table = pf.read(columns=[head[i] for i in wanted])
    except (pa.ArrowException, OSError, ValueError) as e:
        raise TrajectoryError(f"cannot read the Parquet file ({e})", path=where) from None
    return _from_table(table, lay, head, cols, world, where, 0)


def read_trajectory(
    path: str | Path, world: World | None = None, columns: Columns | None = None
) -> Trajectory:
    """Read a log: Parquet for ``.parquet`` / ``.pq``, CSV otherwise."""
    return (read_parquet if is_parquet(path) else read_csv)(path, world, columns)


# ------------------------------------------------------------------------------------------ writing


def _header(n: int) -> list[str]:
    return ["t", *(f"x{i}" for i in range(1, n + 1)), "mode"]


def write_csv(traj: Trajectory, path: str | Path) -> None:
    """Write ``traj`` as ``t,x1,…,xn,mode`` (``t,x1,x2,theta,mode`` for a unicycle, whose heading is
    ``theta`` in radians; a last column ``tick`` for a run of a sampled control loop, 1 where a
    tick's command takes effect — readers ignore it); numbers in shortest round-trip form, so reading
    back is exact."""
    n = traj.dimension
    head = _header(n)
    cells = [traj.t.tolist(), *(traj.x[:, j].tolist() for j in range(n))]
    if traj.theta is not None:  # a unicycle's heading, before the mode (x1..xn stay the body centre)
        head = [*head[:-1], "theta", head[-1]]
        cells.append(traj.theta.tolist())
    ticks = None if traj.ticks is None else traj.ticks.tolist()
    if ticks is not None:  # a sampled run: 1 where a control tick's command takes effect (docs/robot.md)
        head = [*head, "tick"]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        fh.write(",".join(head) + "\n")
        w = csv.writer(fh, lineterminator="\n")
        for k, (row, mode) in enumerate(zip(zip(*cells, strict=True), traj.mode, strict=True)):
            w.writerow([*map(repr, row), mode] if ticks is None else [*map(repr, row), mode, int(ticks[k])])


def write_parquet(traj: Trajectory, path: str | Path) -> None:
    """Write ``traj`` as a Parquet table with columns ``t, x1…xn, mode`` (float64, float64…, string), and
    ``theta`` (float64, before ``mode``) for a unicycle, as :func:`write_csv`."""
    extras.require("logs", f"{path}: writing Parquet")
    import pyarrow as pa
    import pyarrow.parquet as pq

    arrays = {"t": pa.array(traj.t), **{f"x{j + 1}": pa.array(traj.x[:, j]) for j in range(traj.dimension)}}
    if traj.theta is not None:
        arrays["theta"] = pa.array(traj.theta)
    arrays["mode"] = pa.array(list(traj.mode), type=pa.string())
    pq.write_table(pa.table(arrays), str(path))


def write_trajectory(traj: Trajectory, path: str | Path, *, parquet: bool | None = None) -> None:
    """Write a log: Parquet for ``.parquet`` / ``.pq`` (or when ``parquet``), CSV otherwise."""
    if parquet if parquet is not None else is_parquet(path):
        write_parquet(traj, path)
    else:
        write_csv(traj, path)
