"""The online monitor (mitlnav.check.online, ``mitlnav monitor``): its final verdict is ``check``'s.

Oracle: :func:`mitlnav.check.verdict.check` on the whole log, for random logs (hypothesis), random
formulas and random block sizes; plus the decisions it reports on the way and its bounded memory.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import formulas, intervals

from mitlnav import api
from mitlnav.check.online import OnlineMonitor
from mitlnav.check.verdict import check
from mitlnav.cli import main
from mitlnav.mitl.parser import parse
from mitlnav.mitl.syntax import And, Formula
from mitlnav.trajectory import Trajectory
from mitlnav.world.model import Ball, Circle, Converge, Obstacle, Region, World

DATA = Path(__file__).parent / "data"
WORLD = World(
    15.0,
    (0.0, 0.0),
    {
        "A": Region("A", Ball((2.0, 0.0), 1.0), Circle()),
        "B": Region("B", Ball((-2.0, 1.0), 1.5), Converge()),
        "C": Region("C", Ball((0.0, -3.0), 1.0), None),
    },
    {"O1": Obstacle("O1", Ball((0.0, 1.5), 0.7)), "O2": Obstacle("O2", Ball((3.0, 3.0), 1.0))},
)
MODES = ["", "reach:A", "task:A", "reach:B", "task:B", "done"]


def _same(a: Any, b: Any, path: str = "") -> None:
    """JSON values equal, numbers to 1e-9 (relative) — the monitor sums the same pieces in another order."""
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, float):
        assert a == pytest.approx(b, rel=1e-9, abs=1e-9), path
    else:
        assert a == b, path


@st.composite
def logs(draw: st.DrawFn) -> Trajectory:
    n = draw(st.integers(2, 60))
    dt = np.array(draw(st.lists(st.floats(0.01, 1.5), min_size=n - 1, max_size=n - 1)))
    t0 = draw(st.sampled_from([0.0, 0.0, 2.5]))
    t = t0 + np.concatenate(([0.0], np.cumsum(dt)))
    steps = np.array(
        draw(st.lists(st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5)), min_size=n, max_size=n))
    )
    x = np.cumsum(steps, axis=0) * 0.8
    run = draw(st.lists(st.sampled_from(MODES), min_size=1, max_size=5))
    modes = tuple(run[min(len(run) - 1, i * len(run) // n)] for i in range(n))
    return Trajectory(t, x, modes)


_itvs = intervals(8.0, min_width=0.5)
_formula = formulas(("A", "B", "C", "O1", "O2"), max_depth=3, max_leaves=5, interval_strategy=_itvs)
_shapes = st.sampled_from(
    [
        "G !O1",
        "G[1, inf) !O2",
        "F[0, 6] G[0, 2] A",
        "!B U[0, 5] G[0, 1] A",
        "G (A -> F[0, 2] B)",
        "F[1, inf) C",
        "F B",
        "G[0.5, 4] !C",
        "G (!A U[0, 3] B)",
    ]
)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    log=logs(),
    parts=st.lists(st.one_of(_shapes.map(parse), _formula), min_size=1, max_size=3),
    block=st.integers(1, 25),
    interpolation=st.sampled_from(["geometric", "robustness"]),
)
def test_the_final_verdict_is_checks(
    log: Trajectory, parts: list[Formula], block: int, interpolation: str
) -> None:
    phi = parts[0] if len(parts) == 1 else And(tuple(parts))
    expected = check(phi, log, WORLD, interpolation=interpolation)  # type: ignore[arg-type]
    mon = OnlineMonitor(phi, WORLD, interpolation, block)  # type: ignore[arg-type]
    decisions = []
    i = 0
    while i < len(log.t):
        k = min(len(log.t), i + (i % 7) + 1)
        decisions += mon.feed(log.t[i:k], log.x[i:k], log.mode[i:k])
        i = k
    decisions += mon.flush()
    got = mon.finish()
    _same(expected.to_json(), got.to_json())
    # every decision reported on the way is the final verdict of its conjunct, and its robustness
    # bounds contain the final ones (each continuation of the log is a continuation of the prefix)
    for d in decisions:
        final = got.conjuncts[d.index]
        assert final.satisfied is d.satisfied, d.render()
        lo, hi = d.bounds
        f_lo, f_hi = final.robustness_bounds
        assert lo - 1e-9 <= f_lo and f_hi <= hi + 1e-9, (d.render(), final.robustness_bounds)


def test_memory_is_bounded_by_the_horizon() -> None:
    """G ¬O and a bounded F keep a few blocks, not the log."""
    n = 20000
    t = np.linspace(0.0, 200.0, n)
    x = np.c_[5 * np.cos(t / 7), 5 * np.sin(t / 7)]
    phi = parse("F[0, 10] C & G !O1 & G (A -> F[0, 2] B)")
    mon = OnlineMonitor(phi, WORLD, block=500, labelled=False)  # B is a task atom: say there are no labels
    for i in range(0, n, 500):
        mon.feed(t[i : i + 500], x[i : i + 500])
    v = mon.finish()
    assert mon.peak_buffer < 2000  # 10 s of 100 Hz samples and a block or two
    _same(check(phi, Trajectory(t, x, ("",) * n), WORLD).to_json(), v.to_json())
    assert not mon.unbounded_memory
    assert OnlineMonitor(parse("A U B"), WORLD).unbounded_memory == ("A U B",)


def test_decisions_come_when_the_samples_decide() -> None:
    t = np.arange(0.0, 10.0, 0.1)
    x = np.c_[
        np.linspace(-4, 4, t.size), np.full(t.size, 1.5)
    ]  # through B from t = 0.72, through O1 around t = 4
    mon = OnlineMonitor(parse("G !O1 & F[0, 20] B"), WORLD, block=10)
    seen = []
    for i in range(0, t.size, 10):
        for d in mon.feed(t[i : i + 10], x[i : i + 10]):
            seen.append((d.index, d.satisfied, d.at, d.when))
    # violated as soon as the block that enters O1 is in, with the entry time; B entered in the first block
    (o1,) = [s for s in seen if s[0] == 0]
    assert o1[1] is False and o1[3] == pytest.approx(3.3 * 9.9 / 8, abs=1e-9) and o1[2] < 5.0
    (a,) = [s for s in seen if s[0] == 1]
    assert a[1] is True and a[3] is not None and a[3] < a[2] <= 9.0


def test_the_monitor_command_agrees_with_check(tmp_path: Path) -> None:
    r = CliRunner().invoke(
        main, ["monitor", str(DATA / "pass_through.yaml")], input=(DATA / "pass_through.csv").read_text()
    )
    assert r.exit_code == 1, r.output
    first = r.stdout.splitlines()[0]
    assert "FAIL line 1: G !O1: violated at t = 0.33 s, robustness ≤ -1.5" in first
    c = CliRunner().invoke(main, ["check", str(DATA / "pass_through.yaml"), str(DATA / "pass_through.csv")])
    assert r.stdout.split("\n", 1)[1] == c.stdout
    ros = [
        "--time",
        "%time",
        "--time-scale",
        "1e-9",
        "--position",
        "field.pose.position.x,field.pose.position.y",
    ]
    m = CliRunner().invoke(
        main, ["monitor", "specs/fig2.yaml", "--block", "16", *ros], input=(DATA / "ros_pose.csv").read_text()
    )
    c = CliRunner().invoke(main, ["check", "specs/fig2.yaml", str(DATA / "ros_pose.csv"), *ros])
    assert m.exit_code == c.exit_code == 0
    assert m.stdout.endswith(c.stdout) and "ok   line 5: F[0, 10] G[0, 3] A: satisfied" in m.stdout


def test_follow_reads_a_growing_file_and_bad_lines_are_exit_2(tmp_path: Path) -> None:
    log = tmp_path / "live.csv"
    log.write_text("t,x1,x2\n0,-4,0\n1,3.5,0\n2,3.5,0\n")
    r = CliRunner().invoke(
        main, ["monitor", str(DATA / "pass_through.yaml"), "--follow", str(log), "--idle", "0.1", "--json"]
    )
    assert r.exit_code == 1, r.output
    lines = r.stdout.splitlines()
    assert '"event": "decision"' in lines[0] and '"event": "verdict"' in lines[-1]
    bad = CliRunner().invoke(
        main, ["monitor", str(DATA / "pass_through.yaml")], input="t,x1,x2\n0,0,5\n1,5_0,5\n"
    )
    assert bad.exit_code == 2 and "<stdin>:3: column x1: '5_0' is not a number" in bad.stderr
    bad = CliRunner().invoke(
        main, ["monitor", str(DATA / "pass_through.yaml")], input="t,x1,x2\n0,0,5\n\n1,0,5\n1,0,5\n"
    )
    assert bad.exit_code == 2 and "<stdin>:5: time does not increase" in bad.stderr
    empty = CliRunner().invoke(main, ["monitor", str(DATA / "pass_through.yaml")], input="")
    assert empty.exit_code == 2 and "empty input" in empty.stderr


def test_api_arrays_form() -> None:
    spec = api.parse_spec("G !O1")
    t = [0.0, 1.0, 2.0]
    x = [[-4.0, 1.5], [3.5, 1.5], [3.5, 1.5]]
    v = api.check(spec, t, x, WORLD)
    assert v.satisfied is False
    assert api.check(spec, Trajectory(np.array(t), np.array(x), ("",) * 3), WORLD).to_json() == v.to_json()
    with pytest.raises(api.MitlError, match="times must increase"):
        api.check(spec, [0.0, 0.0], [[0, 0], [1, 1]], WORLD)
    with pytest.raises(api.MitlError, match="shape"):
        api.check(spec, [0.0, 1.0], [[0, 0]], WORLD)
    with pytest.raises(api.MitlError, match="not a mode name"):
        api.check(spec, [0.0, 1.0], [[0, 0], [1, 1]], WORLD, mode=["fly", ""])


# ------------------------------------------------------------------------------------------ determinism


@st.composite
def splits(draw: st.DrawFn, n: int) -> list[tuple[int, bool]]:
    """Random blocks of a log of ``n`` samples: (block length, flush after it: the input fell idle)."""
    out, left = [], n
    while left > 0:
        k = draw(st.integers(1, max(1, min(left, 9))))
        out.append((k, draw(st.booleans())))
        left -= k
    return out


def _online(
    phi: Formula, log: Trajectory, labelled: bool | None, plan: list[tuple[int, bool]], block: int
) -> list[Any]:
    mon = OnlineMonitor(phi, WORLD, "geometric", block, labelled=labelled)
    out, i = [], 0
    for k, idle in plan:
        out += mon.feed(log.t[i : i + k], log.x[i : i + k], log.mode[i : i + k])
        if idle:
            out += mon.flush()
        i += k
    out += mon.flush()
    mon.finish()
    return out


def _first_deciding_samples(phi: Formula, log: Trajectory) -> dict[int, tuple[int, bool]]:
    """The oracle: for each conjunct, the first prefix of the log that ``check`` decides, and how."""
    first: dict[int, tuple[int, bool]] = {}
    for k in range(2, len(log.t) + 1):
        v = check(phi, Trajectory(log.t[:k], log.x[:k], log.mode[:k]), WORLD)
        for i, c in enumerate(v.conjuncts):
            if i not in first and c.status in ("satisfied", "violated"):
                first[i] = (k - 1, bool(c.satisfied))
    return first


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    log=logs(),
    parts=st.lists(st.one_of(_shapes.map(parse), _formula), min_size=1, max_size=3),
    data=st.data(),
    labelled=st.booleans(),
)
def test_each_decision_comes_at_the_first_sample_that_decides_it_whatever_the_blocks(
    log: Trajectory, parts: list[Formula], data: st.DataObject, labelled: bool
) -> None:
    """Issue 20, item 5: random block splits (and idle flushes) give the decisions ``check`` gives on
    the prefixes of the log — each at the first prefix that decides it — in the same order."""
    n = min(len(log.t), 24)
    modes = tuple(m or "reach:A" for m in log.mode[:n]) if labelled else ("",) * n
    log = Trajectory(log.t[:n], log.x[:n], modes)
    phi = parts[0] if len(parts) == 1 else And(tuple(parts))
    expected = _first_deciding_samples(phi, log)
    outputs = []
    for _ in range(2):
        plan = data.draw(splits(n))
        block = data.draw(st.integers(1, 30))
        got = _online(phi, log, None if labelled else False, plan, block)
        assert {d.index: (d.at, d.satisfied) for d in got} == {
            i: (float(log.t[k]), s) for i, (k, s) in expected.items()
        }
        assert [d.at for d in got] == sorted(d.at for d in got)
        outputs.append([d.render() for d in got])
    assert outputs[0] == outputs[1]


def test_the_report_of_the_issue_is_the_same_for_every_block_size(tmp_path: Path) -> None:
    """``monitor --block 1`` and ``--block 4096`` print the same lines (the Until at the sample that decides it)."""
    csv = tmp_path / "paper.csv"
    r = CliRunner().invoke(main, ["simulate", "specs/paper.yaml", "--trajectory", str(csv)])
    assert r.exit_code == 0, r.output
    text = csv.read_text()
    runs = [
        CliRunner().invoke(main, ["monitor", "specs/paper.yaml", "--block", str(b), "--mode", ""], input=text)
        for b in (1, 7, 4096)
    ]
    assert all(m.exit_code == 0 for m in runs), runs[0].output
    assert runs[0].stdout == runs[1].stdout == runs[2].stdout
    first = runs[0].stdout.splitlines()[0]
    assert first.startswith("t = 6.98 s  ok   line 8: !B U[0, 10] G[0, 3] A: satisfied at t = 3.98 s"), first
