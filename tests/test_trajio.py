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
    ("time,x,y,mode\n0,0,0,\n1,0,0,\n", "bad header", 1),
    ("t,x1,x2\n0,0,0\n1,0,0\n", "bad header", 1),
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
    ("t,x1,x2,x3,mode\n0,0,0,0,\n1,0,0,0,\n", "3 coordinates (x1..x3), the world has dimension 2", 1),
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
