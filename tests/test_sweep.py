"""Sweeps: starts, rows, summary, the fast verdict, and identical tables serially, on a LocalCluster
and on a scheduler and a worker started as separate processes."""

from __future__ import annotations

import json
import math
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from mitlnav import api
from mitlnav import sweep as sw
from mitlnav.check.assess import Assessor
from mitlnav.cli import main
from mitlnav.control.batch import simulate_batch

SPECS = Path(__file__).resolve().parent.parent / "specs"


def _plan(name):
    w = api.load_world(SPECS / f"{name}.yaml")
    return w, api.plan(api.spec_of_world(w), w)


def test_wilson_interval():
    lo, hi = sw.wilson(81, 100)
    assert (lo, hi) == pytest.approx((0.7222, 0.8749), abs=1e-4)
    assert sw.wilson(0, 10)[0] == pytest.approx(0.0, abs=1e-12) and sw.wilson(10, 10)[1] == pytest.approx(1.0)
    assert sw.wilson(0, 0) == (0.0, 1.0)


def test_uniform_and_grid_starts_lie_in_free_space_and_are_seeded():
    w, _ = _plan("paper")
    a, b, c = sw.uniform_starts(w, 500, 3), sw.uniform_starts(w, 500, 3), sw.uniform_starts(w, 500, 4)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    g = sw.grid_starts(w, 2.0)
    for x in (a, g):
        assert np.all(np.linalg.norm(x, axis=1) < w.workspace_radius)
        for ob in w.obstacles.values():
            assert np.all(np.linalg.norm(x - np.array(ob.ball.center), axis=1) > ob.ball.radius)
    with pytest.raises(sw.StartsError):
        sw.uniform_starts(w, 0)
    with pytest.raises(sw.StartsError):
        sw.grid_starts(w, -1.0)


def test_the_fast_verdict_equals_the_monitor():
    w, p = _plan("paper")
    starts = np.vstack([[w.start, (12.0, 8.0), (0.0, -12.0)], sw.uniform_starts(w, 5, 11)])
    runs = simulate_batch(p.automaton, w, starts, t_final=api.simulation_horizon(p))
    assess = Assessor(p.spec.formula, w)
    for r in runs:
        a, v = assess(r.trajectory), api.check(p.spec, r.trajectory, w)
        # the engine's per-obstacle minima give the same verdict, bit for bit, as the samples
        assert assess(r.trajectory, r.obstacle_minima) == a
        assert min(r.obstacle_minima.values()) - w.robot.radius == r.min_clearance
        assert a.satisfied == v.satisfied
        assert a.robustness == pytest.approx(v.robustness, abs=1e-12) or a.robustness == v.robustness
        worst = min(v.conjuncts, key=lambda c: c.robustness)
        assert worst.robustness == pytest.approx(a.robustness, abs=1e-12) or worst.robustness == a.robustness


@pytest.fixture(scope="module")
def fig2_serial():
    w, p = _plan("fig2")
    starts = sw.uniform_starts(w, 12, 5)
    return w, p, starts, api.sweep(p, w, starts)


def test_a_serial_sweep_has_one_row_per_start_and_a_summary(fig2_serial, tmp_path):
    w, p, starts, table = fig2_serial
    assert [r.run for r in table.rows] == list(range(len(starts)))
    assert np.array_equal(np.array([r.start for r in table.rows]), starts)
    s = table.summary()
    assert s.runs == len(starts) and s.satisfied == sum(r.satisfied is True for r in table.rows)
    assert s.interval[0] <= s.fraction <= s.interval[1]
    assert s.worst_robustness == min(r.robustness for r in table.rows)
    header = table.to_csv().splitlines()[0].split(",")
    assert header == table.columns() and "tau1" in header
    # the retry file reads back as starts
    (tmp_path / "retry.csv").write_text(table.retry_csv() + "\n".join([]), encoding="utf-8")
    if s.retry:
        assert np.array_equal(sw.read_starts(tmp_path / "retry.csv", w), np.array(s.retry))
    # so does the table itself (other columns are ignored)
    (tmp_path / "all.csv").write_text(table.to_csv(), encoding="utf-8")
    assert np.array_equal(sw.read_starts(tmp_path / "all.csv", w), starts)


def test_rows_agree_with_the_reference_simulator(fig2_serial):
    from mitlnav.control.simulate import simulate

    w, p, starts, table = fig2_serial
    for r in table.rows[:4]:
        ref = simulate(p.automaton, w, x0=r.start, t_final=api.simulation_horizon(p))
        v = api.check(p.spec, ref.trajectory, w)
        assert r.outcome == ref.outcome and r.satisfied == v.satisfied
        assert r.min_clearance == pytest.approx(ref.min_clearance, abs=1e-6)
        assert r.robustness == pytest.approx(v.robustness, abs=1e-6)


@pytest.fixture(scope="module")
def local_cluster():
    """One LocalCluster of two single-threaded worker processes for the module's tests."""
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=50
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield client


def test_a_local_cluster_gives_the_serial_table(fig2_serial, local_cluster):
    w, p, starts, table = fig2_serial
    got = sw.run_sweep(p, w, starts, t_final=api.simulation_horizon(p), client=local_cluster, chunk=5)
    assert got == table


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_a_scheduler_and_a_worker_in_their_own_processes_give_the_serial_table(fig2_serial):
    pytest.importorskip("distributed")
    w, p, starts, table = fig2_serial
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = [
        subprocess.Popen(
            [*dask, "--host", "127.0.0.1", "--port", str(port), "--dashboard-address", ":0"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    ]
    try:
        procs.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "distributed.cli.dask_worker",
                    address,
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--no-dashboard",
                    "--host",
                    "127.0.0.1",
                ],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(1, timeout=120)
            got = sw.run_sweep(p, w, starts, t_final=api.simulation_horizon(p), client=client, chunk=4)
        assert got == table
    finally:
        for pr in reversed(procs):
            pr.terminate()
        for pr in procs:
            try:
                pr.wait(timeout=20)
            except subprocess.TimeoutExpired:
                pr.kill()
                pr.wait()


def test_cli_sweep_json_exit_codes_and_outputs(tmp_path):
    res = CliRunner().invoke(
        main,
        [
            "sweep",
            str(SPECS / "fig2.yaml"),
            "--starts",
            "6",
            "--seed",
            "2",
            "--workers",
            "1",
            "--json",
            "--out",
            str(tmp_path / "t.csv"),
            "--retry",
            str(tmp_path / "r.csv"),
            "--plot",
            str(tmp_path / "m.png"),
        ],
    )
    assert res.exit_code in (0, 1), res.output
    doc = json.loads(res.stdout)
    s = doc["summary"]
    assert s["runs"] == 6 and len(doc["rows"]) == 6 and doc["columns"][0] == "run"
    assert res.exit_code == (0 if s["satisfied"] == 6 else 1)
    assert (tmp_path / "t.csv").read_text().startswith("run,start,repeat,disturbance_seed,x1,x2,outcome")
    assert (tmp_path / "m.png").stat().st_size > 10_000
    assert sw.read_starts(tmp_path / "t.csv", api.load_world(SPECS / "fig2.yaml")).shape == (6, 2)


@pytest.mark.parametrize(
    "args, message",
    [
        ([], "exactly one of --starts"),
        (["--starts", "3", "--grid", "1"], "exactly one of --starts"),
        (["--starts", "0"], "at least 1"),
        (["--grid", "0"], "positive"),
        (["--starts", "3", "--workers", "0"], "at least one worker"),
        (["--starts", "3", "--out", "x.txt"], ".csv or .parquet"),
    ],
)
def test_cli_sweep_bad_options_exit_2(args, message, tmp_path):
    res = CliRunner().invoke(main, ["sweep", str(SPECS / "fig2.yaml"), *args])
    assert res.exit_code == 2 and message in res.output and "Traceback" not in res.output


@pytest.mark.parametrize("args", [["--starts", "-3"], ["--grid", "-1"], ["--starts", "4", "--seed", "-1"]])
def test_cli_sweep_refuses_bad_starts_before_planning(args):
    # the paper world's plan has preflight warnings: a bad option must be refused before they print
    res = CliRunner().invoke(main, ["sweep", str(SPECS / "paper.yaml"), *args])
    assert res.exit_code == 2 and res.output.startswith("error: ") and "warning" not in res.output


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "empty starts file"),
        ("a,b\n1,2\n", "lacks x1, x2"),
        ("x1,x2\n1,zz\n", ":2: x2 = 'zz' is not a finite number"),
        ("x1,x2\n1,2\n0,nan\n", ":3: x2"),
        ("x1,x2\n0,0\n", "not in the free space"),
        ("x1,x2\n", "no starts"),
    ],
)
def test_cli_sweep_bad_starts_files_exit_2(text, message, tmp_path):
    f = tmp_path / "s.csv"
    f.write_text(text, encoding="utf-8")
    w = api.load_world(SPECS / "fig2.yaml")
    if "free space" in message:  # put the start inside an obstacle of fig2
        c = next(iter(w.obstacles.values())).ball.center
        f.write_text(f"x1,x2\n{c[0]},{c[1]}\n", encoding="utf-8")
    res = CliRunner().invoke(main, ["sweep", str(SPECS / "fig2.yaml"), "--starts-file", str(f)])
    assert res.exit_code == 2 and message in res.output and "Traceback" not in res.output


@pytest.mark.parametrize(
    "rob",
    [[0.001] * 3, [0.0, 0.0, 0.0], [-math.inf] * 3, [0.5, -2.0, -math.inf], [1e-9, -1e-12, 3.0]],
)
def test_the_sweep_map_draws_any_robustness(rob, tmp_path):
    from mitlnav.io.sweepmap import write_sweep_map

    w = api.load_world(SPECS / "paper.yaml")
    r = np.array(rob)
    starts = np.array([[-4.0, 11.0], [12.0, 8.0], [0.0, -12.0]])
    write_sweep_map(w, starts, r, ~(r > 0), tmp_path / "m.png", "png")
    assert (tmp_path / "m.png").stat().st_size > 5_000


def test_the_table_writes_csv_and_parquet_alike(fig2_serial, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    _, _, _, table = fig2_serial
    sw.write_table(table, tmp_path / "t.parquet", tmp_path / "t.parquet")
    sw.write_table(table, tmp_path / "t.csv", tmp_path / "t.csv")
    got = pq.read_table(tmp_path / "t.parquet").to_pydict()
    assert list(got) == table.columns()
    assert got["robustness"] == [r.robustness for r in table.rows]
    assert got["satisfied"] == [r.satisfied for r in table.rows]
    assert (tmp_path / "t.csv").read_text(encoding="utf-8") == table.to_csv()


# ---------------------------------------------------------------------------------------------------
# Disturbances and repeats


@pytest.fixture(scope="module")
def disturbed_serial():
    """paper_robot under a random disturbance of 0.3: 4 starts × 3 repeats, serially."""
    w, p = _plan("paper_robot")
    w = sw.with_disturbance(w, 0.3)
    starts = np.array([w.start, (-13.0, -2.0), (9.0, -9.0), (12.0, 8.0)])
    return w, p, starts, api.sweep(p, w, starts, repeats=3, seed=4)


def test_repeats_have_their_own_seeds_and_group_per_start(disturbed_serial):
    w, p, starts, table = disturbed_serial
    assert [(r.run, r.start_index, r.repeat) for r in table.rows] == [
        (3 * i + k, i, k) for i in range(4) for k in range(3)
    ]
    assert [r.disturbance_seed for r in table.rows] == [
        sw.disturbance_seed(4, i, k) for i in range(4) for k in range(3)
    ]
    assert len({r.disturbance_seed for r in table.rows}) == 12
    for r in table.rows:
        assert r.start == tuple(starts[r.start_index])
    # each repeat flies another w(t): the same start, other numbers
    assert len({r.min_clearance for r in table.rows[:3]}) == 3
    s = table.summary()
    assert (s.runs, s.starts, s.repeats) == (12, 4, 3)
    assert s.disturbance is not None and s.disturbance.bound == 0.3
    ok = [all(r.satisfied is True for r in table.rows if r.start_index == i) for i in range(4)]
    assert s.starts_satisfied == sum(ok) and s.satisfied == sum(r.satisfied is True for r in table.rows)
    assert [list(x) for x in s.retry] == [list(starts[i]) for i in range(4) if not ok[i]]
    assert ok[3]  # the B/O2 trap start, routed from where it starts, is satisfied under the disturbance
    rec = table.records()[0]
    assert (rec["start"], rec["repeat"], rec["disturbance_seed"]) == (0, 0, sw.disturbance_seed(4, 0, 0))
    assert table.columns()[:5] == ["run", "start", "repeat", "disturbance_seed", "x1"]
    doc = s.to_json()
    assert doc["repeats"] == 3 and doc["disturbance"] == {"bound": 0.3, "kind": "random"}
    assert doc["starts_satisfied"] == sum(ok)
    text = sw.summary_text("w", table, "given", "here", 1.0)
    assert "satisfied starts" in text and "‖w‖ ≤ 0.3" in text


def test_a_start_counts_only_when_all_its_repeats_are_satisfied():
    def row(i, k, ok):
        return sw.SweepRow(
            2 * i + k, (float(i), 0.0), "done", "" if ok else "verdict", ok, 0.1 if ok else -0.1, "",
            1.0, "O1", 1.0, {}, 10, 2, "", i, k, 7,
        )  # fmt: skip

    table = sw.SweepTable(
        (row(0, 0, True), row(0, 1, True), row(1, 0, True), row(1, 1, False)), 2, (), 2, None
    )
    s = table.summary()
    assert (s.starts, s.starts_satisfied, s.runs, s.satisfied) == (2, 1, 4, 3)
    assert s.retry == ((1.0, 0.0),)
    at, rob, failed = table.per_start()
    assert at.tolist() == [[0.0, 0.0], [1.0, 0.0]] and rob.tolist() == [0.1, -0.1]
    assert failed.tolist() == [False, True]


def test_disturbed_rows_agree_with_the_reference_for_their_seed(disturbed_serial):
    import dataclasses

    from mitlnav.control.simulate import simulate

    w, p, starts, table = disturbed_serial
    for r in (table.rows[1], table.rows[5]):
        d = dataclasses.replace(w.simulation.disturbance, seed=r.disturbance_seed)
        wr = dataclasses.replace(w, simulation=dataclasses.replace(w.simulation, disturbance=d))
        ref = simulate(p.automaton, wr, x0=r.start, t_final=api.simulation_horizon(p))
        v = api.check(p.spec, ref.trajectory, wr)
        assert r.outcome == ref.outcome and r.satisfied == v.satisfied
        assert r.min_clearance == pytest.approx(ref.min_clearance, abs=1e-4)
        assert r.robustness == pytest.approx(v.robustness, abs=1e-4)
        for k, t in ref.events.items():
            if k:
                assert abs(r.events[k] - t) < 1e-3


def test_a_disturbed_sweep_is_the_same_on_the_local_cluster(disturbed_serial, local_cluster):
    w, p, starts, table = disturbed_serial
    got = api.sweep(p, w, starts, repeats=3, seed=4, client=local_cluster)
    assert got == table


def test_the_disturbance_overrides_and_defines_the_worlds():
    w, _ = _plan("fig2")
    assert w.simulation.disturbance is None
    assert sw.with_disturbance(w, None) is w
    d = sw.with_disturbance(w, 0.2).simulation.disturbance
    assert (d.bound, d.kind) == (0.2, "random")
    c = sw.with_disturbance(sw.with_disturbance(w, 0.2, "constant"), 0.5).simulation.disturbance
    assert (c.bound, c.kind) == (0.5, "constant")
    for bad in (-0.1, math.nan, math.inf):
        with pytest.raises(sw.SweepOptionError, match="finite number ≥ 0"):
            sw.with_disturbance(w, bad)
    with pytest.raises(sw.SweepOptionError, match="the kinds are random, constant"):
        sw.with_disturbance(w, 0.2, "gust")
    with pytest.raises(sw.SweepOptionError, match="needs --disturbance"):
        sw.with_disturbance(w, None, "random")
    _, p = _plan("fig2")
    for repeats, msg in ((0, "at least 1"), (1.5, "an integer"), (2, "without a disturbance")):
        with pytest.raises(sw.SweepOptionError, match=msg):
            api.sweep(p, w, [w.start], repeats=repeats)
    with pytest.raises(sw.SweepOptionError, match="non-negative"):
        api.sweep(p, w, [w.start], disturbance=0.1, seed=-1)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--disturbance", "-0.2"], "finite number ≥ 0"),
        (["--disturbance", "nan"], "finite number ≥ 0"),
        (["--disturbance", "inf"], "finite number ≥ 0"),
        (["--disturbance", "0.2", "--repeats", "0"], "at least 1"),
        (["--disturbance", "0.2", "--repeats", "2.5"], "not a valid integer"),
        (["--repeats", "3"], "without a disturbance"),
        (["--disturbance", "0.2", "--disturbance-kind", "gust"], "the kinds are"),
        (["--disturbance", "0.2", "--seed", "-1"], "non-negative"),
    ],
)
def test_cli_sweep_bad_disturbance_options_exit_2_before_planning(args, message):
    # paper_robot's plan warns (overlapping sets): no warning may come before the error
    res = CliRunner().invoke(main, ["sweep", str(SPECS / "paper_robot.yaml"), "--starts", "3", *args])
    assert res.exit_code == 2 and message in res.output, res.output
    assert "Traceback" not in res.output and "warning" not in res.output


def test_cli_sweep_with_a_disturbance_and_repeats(tmp_path):
    res = CliRunner().invoke(
        main,
        [
            "sweep",
            str(SPECS / "fig2.yaml"),
            *("--starts", "2", "--seed", "3", "--disturbance", "0.1", "--disturbance-kind", "constant"),
            *("--repeats", "2", "--workers", "1", "--json", "--out", str(tmp_path / "t.csv")),
        ],
    )
    assert res.exit_code in (0, 1), res.output
    doc = json.loads(res.stdout)
    s = doc["summary"]
    assert (s["runs"], s["starts"], s["repeats"]) == (4, 2, 2)
    assert s["disturbance"] == {"bound": 0.1, "kind": "constant"}
    cols = doc["columns"]
    seeds = [row[cols.index("disturbance_seed")] for row in doc["rows"]]
    assert seeds == [sw.disturbance_seed(3, i, k) for i in range(2) for k in range(2)]
    assert res.exit_code == (0 if s["starts_satisfied"] == 2 else 1)


def test_a_start_whose_body_overlaps_an_obstacle_is_reported_apart():
    """A start drawn in the point's free space may leave no room for the body: it is ``start_inside``
    (refused, apart from the feasible starts), named by the obstacle, not a failure of the plan."""
    w = api.load_world(SPECS / "paper_unicycle.yaml")
    p = api.plan(api.spec_of_world(w), w)
    # 0.021 from O1's surface (body radius 0.03), and a start 0.3 from it (the body fits)
    table = api.sweep(p, w, [(0.2589462251309378, 8.010742423581057), (0.0, 8.3)])
    first, second = table.rows
    assert first.cause == "start_inside" and "the body at the start overlaps O1" in first.reason
    assert second.cause != "start_inside"
    assert table.summary().feasible == 1
