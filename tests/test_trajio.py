"""Trajectory CSV files (mitlnav.io.trajio): exact round trip and one clear error per kind of bad file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mitlnav.errors import TrajectoryError
from mitlnav.io.trajio import read_csv, write_csv
from mitlnav.trajectory import Trajectory
from mitlnav.world.model import Ball, Circle, Region, World

WORLD = World(15.0, (0.0, 0.0), {"A": Region("A", Ball((0.0, 0.0), 1.0), Circle())}, {})


def test_round_trip_is_exact(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.001, 0.1, 50))
    x = rng.normal(size=(50, 2)) * 1e3
    modes = tuple(["reach:A"] * 20 + ["task:A"] * 20 + ["done"] * 5 + [""] * 5)
    traj = Trajectory(t, x, modes)
    p = tmp_path / "run.csv"
    write_csv(traj, p)
    back = read_csv(p, WORLD)
    assert np.array_equal(back.t, t) and np.array_equal(back.x, x) and back.mode == modes
    assert p.read_text().splitlines()[0] == "t,x1,x2,mode"


def test_three_dimensions_blank_lines_bom_and_crlf(tmp_path: Path) -> None:
    p = tmp_path / "a.csv"
    p.write_bytes("\ufefft, x1, x2, x3, mode\r\n\r\n0,1,2,3,\r\n0.5, 1, 2, 3, done\r\n".encode())
    traj = read_csv(p)
    assert traj.dimension == 3 and traj.mode == ("", "done")


BAD = [
    ("", "empty file", None),
    ("\n\n", "empty file", None),
    ("time_s,x,y,mode\n0,0,0,\n1,0,0,\n", "bad header", 1),
    ("t,y1,y2\n0,0,0\n1,0,0\n", "no position columns x1..xn", 1),
    ("t,x1,x2,mode\n0,5_0,0,\n1,0,0,\n", "column x1: '5_0' is not a number", 2),
    ("t,x1,x2,mode\n0,0x10,0,\n1,0,0,\n", "column x1: '0x10' is not a number", 2),
    ("t,x1,x2,mode\n0,0,0,\n\n1,0,,\n", "column x2: '' is not a number", 4),
    ("t,x1,x2,mode\n0,0,0,\n1,0,\n", "missing columns", 3),
    ("t,x1,x2,mode\n0,0,0,,\n1,0,0,\n", "extra columns", 2),
    ("t,x1,x2,mode\n0,0,0,\n1,zero,0,\n", "column x1: 'zero' is not a number", 3),
    ("t,x1,x2,mode\n0,nan,0,\n1,0,0,\n", "column x1: 'nan' is not finite", 2),
    ("t,x1,x2,mode\n0,0,inf,\n1,0,0,\n", "column x2: 'inf' is not finite", 2),
    ("t,x1,x2,mode\n0,0,0,\n1,0,0,\n1,0,0,\n", "time does not increase", 4),
    ("t,x1,x2,mode\n0,0,0,\n2,0,0,\n1,0,0,\n", "time does not increase", 4),
    ("t,x1,x2,mode\n0,0,0,\n", "1 sample: a trajectory needs at least 2", 1),
    ("t,x1,x2,mode\n", "0 samples", 1),
    ("t,x1,x2,mode\n0,0,0,fly\n1,0,0,\n", "mode 'fly' is not a mode name", 2),
    ("t,x1,x2,mode\n0,0,0,task:Z\n1,0,0,\n", "names region 'Z', which the world does not have", 2),
    ("t,x1,x2,x3,mode\n0,0,0,0,\n1,0,0,0,\n", "3 coordinates (x1,x2,x3), the world has dimension 2", 1),
]


@pytest.mark.parametrize(("text", "reason", "line"), BAD, ids=[b[1] for b in BAD])
def test_bad_files_name_the_file_and_line(tmp_path: Path, text: str, reason: str, line: int | None) -> None:
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(TrajectoryError) as e:
        read_csv(p, WORLD)
    err = e.value
    assert reason in err.reason
    assert err.line == line
    assert str(err).startswith(f"{p}:{line}: " if line is not None else f"{p}: ")


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(TrajectoryError, match="no such trajectory file"):
        read_csv(tmp_path / "nope.csv")


def test_without_a_world_any_region_name_is_accepted(tmp_path: Path) -> None:
    p = tmp_path / "a.csv"
    p.write_text("t,x1,x2,mode\n0,0,0,task:Z#2\n1,0,0,violated\n")
    assert read_csv(p).mode == ("task:Z#2", "violated")


# ------------------------------------------------------------------------------------------ logs as they are

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from mitlnav.io.trajio import Columns, _read_csv_lines, read_parquet, read_trajectory, write_parquet  # noqa: E402

ROS_HEAD = (
    "%time,field.header.seq,field.header.frame_id,field.pose.position.x,field.pose.position.y,"
    "field.pose.position.z,field.pose.orientation.w\n"
)
ROS = Columns("%time", ("field.pose.position.x", "field.pose.position.y"), time_scale=1e-9)


def test_a_ros_log_with_foreign_headers_and_nanosecond_stamps(tmp_path: Path) -> None:
    p = tmp_path / "pose.csv"
    p.write_text(
        ROS_HEAD
        + "1734567890123456789,1,map,0.5,0.25,0,1\n"
        + "1734567890124456789,2,map,0.75,0.5,0,1\n"
        + "1734567891123456789,3,map,1.0,0.5,0,1\n"
    )
    traj = read_csv(p, WORLD, ROS)
    assert traj.mode == ("", "", "")  # no mode column: unknown modes
    assert traj.x.tolist() == [[0.5, 0.25], [0.75, 0.5], [1.0, 0.5]]
    # 1 ms and 1 s after the first stamp: differenced as integers, then scaled; the first stamp is the origin
    assert traj.t.tolist() == [0.0, 1e-3, 1.0]
    assert traj.origin == pytest.approx(1734567890.123456789)
    p.write_text(ROS_HEAD + "1734567890123456789,1,map,0,0,0,1\n1734567890123456790,2,map,0,0,0,1\n")
    assert read_csv(p, WORLD, ROS).t.tolist() == [0.0, 1e-9]  # 1 ns apart at 1.7e9 s: still 1 ns


def test_unmapped_foreign_header_says_how_to_map_it(tmp_path: Path) -> None:
    p = tmp_path / "pose.csv"
    p.write_text(ROS_HEAD + "1,1,map,0,0,0,1\n2,2,map,0,0,0,1\n")
    with pytest.raises(TrajectoryError, match=r"no time column 't'.*--time COL") as e:
        read_csv(p, WORLD)
    assert e.value.line == 1
    with pytest.raises(TrajectoryError, match=r"no position columns 'px', 'py'"):
        read_csv(p, WORLD, Columns("%time", ("px", "py")))


def test_time_x_y_works_and_every_missing_column_is_named_at_once(tmp_path: Path) -> None:
    p = tmp_path / "a.csv"
    p.write_text("time,x,y\n0,0,0\n1,1,0\n")
    assert read_csv(p, WORLD).x.tolist() == [[0.0, 0.0], [1.0, 0.0]]
    p.write_text("timestamp,x,y,z\n0,0,0,5\n1,1,0,5\n")
    assert read_csv(p, WORLD).t.tolist() == [0.0, 1.0]  # a planar world takes x, y
    p.write_text("stamp,px,py,phase\n0,0,0,a\n1,1,0,b\n")
    with pytest.raises(TrajectoryError) as e:
        read_csv(p, WORLD, Columns(mode="mode"))
    msg = str(e.value)
    assert (
        "no time column 't'" in msg and "no position columns x1..xn" in msg and "no mode column 'mode'" in msg
    )
    with pytest.raises(TrajectoryError) as e:
        read_csv(p, WORLD, Columns("time", ("x", "y")))
    assert "no time column 'time'" in str(e.value) and "no position columns 'x', 'y'" in str(e.value)


def test_extra_columns_are_ignored_and_the_mode_column_is_optional(tmp_path: Path) -> None:
    p = tmp_path / "a.csv"
    p.write_text('x2,battery,t,x1,note\n1,97,0,2,"a, b"\n3,96,1,4,zz\n')
    traj = read_csv(p, WORLD)
    assert traj.t.tolist() == [0.0, 1.0] and traj.x.tolist() == [[2.0, 1.0], [4.0, 3.0]]
    q = tmp_path / "b.csv"
    q.write_text("t,x1,x2,mode,phase\n0,0,0,reach:A,x\n1,0,0,,y\n")
    assert read_csv(q, WORLD, Columns(mode="")).mode == ("", "")
    assert read_csv(q, WORLD, Columns(mode="mode")).mode == ("reach:A", "")
    with pytest.raises(TrajectoryError, match="is not a mode name"):
        read_csv(q, WORLD, Columns(mode="phase"))


def test_equal_times_after_scaling_are_refused(tmp_path: Path) -> None:
    p = tmp_path / "a.csv"
    p.write_text("t,x1,x2\n0.0,0,0\n1e-300,0,0\n")
    with pytest.raises(TrajectoryError, match="time does not increase") as e:
        read_csv(p, WORLD, Columns(time_scale=1e-30))
    assert e.value.line == 3


def test_parquet_round_trip_and_row_numbered_errors(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.001, 0.1, 40))
    x = rng.normal(size=(40, 2))
    modes = tuple(["reach:A"] * 10 + ["task:A"] * 20 + [""] * 10)
    p = tmp_path / "run.parquet"
    write_parquet(Trajectory(t, x, modes), p)
    back = read_trajectory(p, WORLD)
    assert np.array_equal(back.t, t) and np.array_equal(back.x, x) and back.mode == modes
    bad = tmp_path / "bad.parquet"
    write_parquet(Trajectory(t[::-1].copy() * -1 + 10, x, modes), bad)  # increasing: fine
    read_parquet(bad, WORLD)
    write_parquet(Trajectory(np.r_[t[:5], t[3:38]], x, modes), bad)
    with pytest.raises(TrajectoryError, match=r"time does not increase.*\(row 6\)"):
        read_parquet(bad, WORLD)
    (tmp_path / "junk.parquet").write_text("t,x1\n")
    with pytest.raises(TrajectoryError, match="not a Parquet file"):
        read_parquet(tmp_path / "junk.parquet")


_cell = st.one_of(
    st.floats(-1e6, 1e6, allow_nan=False).map(repr),
    st.integers(-(10**6), 10**6).map(str),
    st.sampled_from(["", " ", "nan", "inf", "5_0", "0x1", "1e999", " 2.5 ", "+.5", "abc", "1.", "-0"]),
)
_mode = st.sampled_from(["", "reach:A", "task:A", "done", "task:A#2", "fly", "task:Z", " done "])


@settings(max_examples=150, deadline=None)
@given(
    rows=st.lists(st.tuples(_cell, _cell, _cell, _mode), min_size=0, max_size=8),
    increasing=st.booleans(),
    blank=st.booleans(),
)
def test_the_fast_reader_agrees_with_the_line_reader(tmp_path_factory, rows, increasing, blank) -> None:
    """Same trajectory, or the same error at the same line, whatever the file holds."""
    if increasing:
        rows = [(repr(float(i)), a, b, m) for i, (_, a, b, m) in enumerate(rows)]
    lines = ["t,x1,x2,mode"] + [",".join(r) for r in rows]
    if blank and len(lines) > 2:
        lines.insert(2, "")
    text = "\n".join(lines) + "\n"
    p = tmp_path_factory.mktemp("agree") / "a.csv"
    p.write_text(text)
    try:
        expected: Trajectory | str = _read_csv_lines(text, Columns(), WORLD, str(p))
    except TrajectoryError as e:
        expected = str(e)
    try:
        got: Trajectory | str = read_csv(p, WORLD)
    except TrajectoryError as e:
        got = str(e)
    if isinstance(expected, str) or isinstance(got, str):
        assert got == expected
    else:
        assert np.array_equal(got.t, expected.t) and np.array_equal(got.x, expected.x)
        assert got.mode == expected.mode
