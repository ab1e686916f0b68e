"""Benchmark: reading and checking robot logs, start-up, and the online monitor.

Run: ``python benchmarks/bench_io.py [--sizes 10000 100000 1000000] [--repeat 5] [--rtamt-max 5000]``.
Prints five markdown tables, every time the median of ``--repeat`` runs side by side with its baseline:

1. **CSV reading** in-process: :func:`mitlnav.io.trajio.read_csv` (Arrow's C parser) against the
   line-by-line reader mitlnav had before (kept here, :func:`baseline_read_csv`, as the baseline).
2. **Whole commands**, each a fresh process (so start-up counts): ``mitlnav compile specs/paper.mitl``,
   ``mitlnav check specs/paper.yaml LOG`` on CSV and Parquet logs of each size, with the peak resident
   memory of the process (GNU time's ``%M``), and the same check with the baseline reader. The package
   is run from two fresh copies of ``mitlnav/``: one with its bytecode compiled (``compileall``, as
   after ``pip install``) and one without (``PYTHONDONTWRITEBYTECODE=1``, as in a source checkout that
   never wrote ``__pycache__``); the third-party libraries are as installed.
3. **Bags**: ``mitlnav check`` of the same log as a ROS 2 bag of ``nav_msgs/Odometry`` (MCAP and
   SQLite) and a ROS 1 bag, written with rosbags' writer (the messages' CDR built with numpy), side by
   side with the same log as a CSV (``t,x1,x2``: the bag's stamps, relative, and its positions), each a
   fresh process; the ratio is the bag's median CPU time over the CSV's. Skipped without the ``ros``
   extra (``--bags 0`` skips it too).
4. **Online monitor** in-process: samples per second of :class:`mitlnav.check.online.OnlineMonitor`
   fed in blocks, against rtamt's discrete-time online monitor (``update`` per sample, the formula
   pastified) on the same atom signals, and ``mitlnav monitor`` as a process reading the CSV on stdin.

The log is the analytic run of formula (37) of :mod:`bench_monitor` (satisfied; T = 30 s).
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_monitor import RT_TEXT, atom_samples, paper_world, trajectory  # noqa: E402

from mitlnav.errors import TrajectoryError  # noqa: E402
from mitlnav.files import strict_float  # noqa: E402
from mitlnav.io.trajio import read_csv, write_csv, write_parquet  # noqa: E402
from mitlnav.trajectory import Trajectory, parse_mode_label  # noqa: E402

MITLNAV = [sys.executable, "-m", "mitlnav.cli"]


def baseline_read_csv(path: Path) -> Trajectory:
    """The reader mitlnav had before: Python's csv module and one ``strict_float`` per cell."""
    text = path.read_text(encoding="utf-8-sig")
    rows = list(csv.reader(io.StringIO(text, newline="")))
    numbered = [(i + 1, r) for i, r in enumerate(rows) if r and any(c.strip() for c in r)]
    head = [c.strip() for c in numbered[0][1]]
    n = len(head) - 2
    t: list[float] = []
    xs: list[list[float]] = []
    modes: list[str] = []
    for line, row in numbered[1:]:
        if len(row) != n + 2:
            raise TrajectoryError("bad row", path=str(path), line=line)
        nums = []
        for cell in row[:-1]:
            v = strict_float(cell)
            if not math.isfinite(v):
                raise TrajectoryError("not finite", path=str(path), line=line)
            nums.append(v)
        mode = row[-1].strip()
        if mode and parse_mode_label(mode) is None:
            raise TrajectoryError("bad mode", path=str(path), line=line)
        if t and nums[0] <= t[-1]:
            raise TrajectoryError("time does not increase", path=str(path), line=line)
        t.append(nums[0])
        xs.append(nums[1:])
        modes.append(mode)
    return Trajectory(np.asarray(t), np.asarray(xs).reshape(len(t), n), tuple(modes))


def median_time(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def package_copy(folder: Path, compiled: bool) -> Path:
    """A fresh copy of the package (and its grammar) in ``folder``, its bytecode compiled or not; a
    process run with ``cwd`` there imports this copy (the current directory comes first on the path)."""
    shutil.copytree(ROOT / "mitlnav", folder / "mitlnav", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "grammar", folder / "grammar")
    if compiled:
        subprocess.check_call([sys.executable, "-m", "compileall", "-q", str(folder / "mitlnav")])
    return folder


def run_process(
    args: list[str], stdin: Path | None = None, cwd: Path = ROOT
) -> tuple[float, float, float, int]:
    """Wall time (s), CPU time (user + system, s), peak resident memory (MB, GNU time's %M) and exit code
    of one process (the CPU time does not count the waits of a loaded machine; the wall time does).
    Bytecode is never written (``PYTHONDONTWRITEBYTECODE=1``), so a run leaves its copy as it found it."""
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    with tempfile.NamedTemporaryFile("r", suffix=".time") as rec:
        fin = open(stdin, "rb") if stdin is not None else subprocess.DEVNULL  # noqa: SIM115
        t0 = time.perf_counter()
        code = subprocess.call(
            ["/usr/bin/time", "-o", rec.name, "-f", "%M %U %S", *args],
            stdin=fin,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            cwd=cwd,
            env=env,
        )
        wall = time.perf_counter() - t0
        if stdin is not None:
            fin.close()  # type: ignore[union-attr]
        kb, user, system = rec.read().split()[-3:]
    return wall, float(user) + float(system), float(kb) / 1024.0, code


def median_process(
    args: list[str], repeat: int, stdin: Path | None = None, cwd: Path = ROOT
) -> tuple[float, float, float, int]:
    """Median wall and CPU times, the largest peak memory, and the last exit code of ``repeat`` runs."""
    runs = [run_process(args, stdin, cwd) for _ in range(repeat)]
    return (
        statistics.median(r[0] for r in runs),
        statistics.median(r[1] for r in runs),
        max(r[2] for r in runs),
        runs[-1][3],
    )


BASELINE_CHECK = (
    "import sys; from mitlnav import api; sys.path.insert(1, sys.argv[3]); from bench_io import baseline_read_csv; "
    "from pathlib import Path; w = api.load_world(sys.argv[2]); "
    "v = api.check(api.spec_of_world(w), baseline_read_csv(Path(sys.argv[1])), w); sys.exit(0 if v.satisfied else 1)"
)


def odometry_cdr(t_ns: np.ndarray, x: np.ndarray, ros1: bool = False) -> list[bytes]:
    """``nav_msgs/Odometry`` messages (frame ``map``, child ``base_link``, heading 0) at stamps ``t_ns`` and
    positions ``x`` (n, 2), serialised as CDR (ROS 2) or ROS 1, built with numpy from one template
    serialised by rosbags, with the stamp and position written at their offsets."""
    import numpy as np
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    ty = store.types
    head = (
        ty["std_msgs/msg/Header"](0, ty["builtin_interfaces/msg/Time"](0, 0), "map")
        if ros1
        else ty["std_msgs/msg/Header"](ty["builtin_interfaces/msg/Time"](0, 0), "map")
    )
    zero3 = ty["geometry_msgs/msg/Vector3"](0.0, 0.0, 0.0)
    msg = ty["nav_msgs/msg/Odometry"](
        head,
        "base_link",
        ty["geometry_msgs/msg/PoseWithCovariance"](
            ty["geometry_msgs/msg/Pose"](
                ty["geometry_msgs/msg/Point"](0.0, 0.0, 0.0),
                ty["geometry_msgs/msg/Quaternion"](0.0, 0.0, 0.0, 1.0),
            ),
            np.zeros(36),
        ),
        ty["geometry_msgs/msg/TwistWithCovariance"](
            ty["geometry_msgs/msg/Twist"](zero3, zero3), np.zeros(36)
        ),
    )
    name = "nav_msgs/msg/Odometry"
    template = bytes(store.serialize_ros1(msg, name) if ros1 else store.serialize_cdr(msg, name))
    # ROS 1: seq, secs, nsecs, "map", "base_link", then the pose; CDR: 4 bytes of encapsulation, sec,
    # nanosec, "map\0" (padded to 4), "base_link\0" (padded to 8), then the pose
    stamp_at, pose_at = (8 - 4, 4 + 8 + 4 + 3 + 4 + 9) if ros1 else (4, 4 + 8 + 4 + 4 + 4 + 10 + 2)
    n = t_ns.shape[0]
    rows = np.tile(np.frombuffer(template, dtype=np.uint8), (n, 1))
    sec, nsec = np.divmod(t_ns, 1_000_000_000)
    rows[:, stamp_at : stamp_at + 4] = sec.astype("<u4" if ros1 else "<i4").view(np.uint8).reshape(n, 4)
    rows[:, stamp_at + 4 : stamp_at + 8] = nsec.astype("<u4").view(np.uint8).reshape(n, 4)
    rows[:, pose_at : pose_at + 16] = (
        np.ascontiguousarray(x[:, :2], dtype="<f8").view(np.uint8).reshape(n, 16)
    )
    return [r.tobytes() for r in rows]


def write_odometry_bags(traj: Trajectory, folder: Path) -> dict[str, Path]:
    """The log as bags of ``/odom`` (MCAP and SQLite ROS 2 bags, a ROS 1 bag) and as the CSV they equal."""
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    epoch = 1_734_567_890 * 1_000_000_000
    t_ns = epoch + np.round(traj.t * 1e9).astype(np.int64)
    out: dict[str, Path] = {}
    csv_path = folder / "odom.csv"
    rel = (t_ns - t_ns[0]) / 1e9
    write_csv(Trajectory(rel, traj.x, ("",) * len(rel)), csv_path)
    text = csv_path.read_text().replace(",mode\n", "\n").replace(",\n", "\n")  # t,x1,x2: no mode column
    csv_path.write_text(text)
    out["CSV"] = csv_path
    ros2 = get_typestore(Stores.ROS2_HUMBLE)
    cdr = odometry_cdr(t_ns, traj.x)
    for storage, label in (
        (StoragePlugin.MCAP, "ROS 2 bag, MCAP"),
        (StoragePlugin.SQLITE3, "ROS 2 bag, SQLite"),
    ):
        path = folder / f"odom_{storage.name.lower()}"
        with Writer(path, version=9, storage_plugin=storage) as w:
            conn = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ros2)
            for stamp, data in zip(t_ns.tolist(), cdr, strict=True):
                w.write(conn, stamp, data)
        out[label] = path
    del cdr
    ros1 = get_typestore(Stores.ROS1_NOETIC)
    path = folder / "odom.bag"
    with Writer1(path) as w1:
        conn1 = w1.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ros1)
        for stamp, data in zip(t_ns.tolist(), odometry_cdr(t_ns, traj.x, ros1=True), strict=True):
            w1.write(conn1, stamp, data)
    out["ROS 1 bag"] = path
    return out


def bag_table(sizes: list[int], repeat: int) -> None:
    """``mitlnav check`` of bags against the same log as CSV, fresh processes, run in turn."""
    try:
        import rosbags  # noqa: F401
    except ImportError:
        print("\n(bags skipped: install the ros extra, pip install -e '.[ros]')")
        return
    yaml = str(ROOT / "specs" / "paper.yaml")
    print("\n### Bags against CSV: `mitlnav check specs/paper.yaml LOG` (fresh processes)\n")
    print("| messages | log | size (MB) | wall (s) | CPU user+sys (s) | peak RSS (MB) | CPU / CSV's | exit |")
    print("| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for n in sizes:
        with tempfile.TemporaryDirectory() as tmp:
            logs = write_odometry_bags(trajectory(n), Path(tmp))
            runs: dict[str, list[tuple[float, float, float, int]]] = {k: [] for k in logs}
            for _ in range(repeat):  # in turn, so that the load of the machine weighs on each alike
                for label, path in logs.items():
                    runs[label].append(run_process([*MITLNAV, "check", yaml, str(path)]))
            base = statistics.median(r[1] for r in runs["CSV"])
            for label, path in logs.items():
                rs = runs[label]
                size = sum(f.stat().st_size for f in ([path] if path.is_file() else path.iterdir()))
                cpu = statistics.median(r[1] for r in rs)
                print(
                    f"| {n:,} | {label} | {size / 1e6:.0f} | {statistics.median(r[0] for r in rs):.2f} | "
                    f"{cpu:.2f} | {max(r[2] for r in rs):.0f} | {cpu / base:.2f}× | {rs[-1][3]} |"
                )


def rtamt_online(traj: Trajectory, n_max: int) -> float | None:
    """rtamt's discrete-time online monitor of (37), pastified: samples per second (None without rtamt)."""
    try:
        import rtamt
    except ImportError:  # pragma: no cover
        return None
    world = paper_world()
    samples = atom_samples(traj, world)
    spec = rtamt.StlDiscreteTimeSpecification()
    for k in samples:
        spec.declare_var(k, "float")
    spec.spec = RT_TEXT.replace("always (not", "always[0,30] (not")  # online monitors need bounds
    spec.parse()
    spec.pastify()
    names = list(samples)
    n = min(n_max, len(traj.t))
    t0 = time.perf_counter()
    for i in range(n):
        spec.update(i, [(k, float(samples[k][i])) for k in names])
    return n / (time.perf_counter() - t0)


def monitor_rate(traj: Trajectory, block: int) -> float:
    from mitlnav import api
    from mitlnav.check.online import OnlineMonitor

    w = api.load_world(ROOT / "specs" / "paper.yaml")
    spec = api.spec_of_world(w)
    mon = OnlineMonitor(spec.formula, w, block=block)
    t0 = time.perf_counter()
    n = len(traj.t)
    for i in range(0, n, block):
        mon.feed(traj.t[i : i + block], traj.x[i : i + block], traj.mode[i : i + block])
    mon.finish()
    return n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--rtamt-max", type=int, default=5000, help="samples fed to rtamt's online monitor")
    ap.add_argument(
        "--bags",
        type=int,
        nargs="*",
        default=None,
        help="bag sizes (default: the largest of --sizes; 0: none)",
    )
    ap.add_argument("--only-bags", action="store_true", help="print the bag table only")
    args = ap.parse_args()
    rep = args.repeat
    bag_sizes = [max(args.sizes)] if args.bags is None else [b for b in args.bags if b > 0]
    if args.only_bags:
        bag_table(bag_sizes, rep)
        return
    with tempfile.TemporaryDirectory() as tmp:
        logs: dict[int, tuple[Path, Path, Trajectory]] = {}
        for n in args.sizes:
            traj = trajectory(n)
            p = Path(tmp) / f"log{n}.csv"
            q = Path(tmp) / f"log{n}.parquet"
            write_csv(traj, p)
            write_parquet(traj, q)
            logs[n] = (p, q, traj)

        print("\n### Reading a trajectory CSV (in-process)\n")
        print("| samples | file (MB) | mitlnav (s) | baseline reader (s) | speed-up |")
        print("| ---: | ---: | ---: | ---: | ---: |")
        for n, (p, _, _) in logs.items():
            r = max(3, rep if n < 1_000_000 else rep // 2)
            t_new, a = median_time(lambda p=p: read_csv(p), r)
            t_old, b = median_time(lambda p=p: baseline_read_csv(p), max(1, r // 2))
            assert np.array_equal(a.t, b.t) and np.array_equal(a.x, b.x) and a.mode == b.mode
            print(
                f"| {n:,} | {p.stat().st_size / 1e6:.1f} | {t_new:.3f} | {t_old:.3f} | {t_old / t_new:.1f}× |"
            )

        cached = package_copy(Path(tmp) / "cached", compiled=True)
        uncached = package_copy(Path(tmp) / "uncached", compiled=False)
        mitl, yaml = str(ROOT / "specs" / "paper.mitl"), str(ROOT / "specs" / "paper.yaml")
        print("\n### Whole commands (fresh processes: wall time, CPU time and peak memory)\n")
        print("| command | samples | bytecode | wall (s) | CPU user+sys (s) | peak RSS (MB) | exit |")
        print("| --- | ---: | --- | ---: | ---: | ---: | ---: |")

        def row(what: str, n: str, code: str, args: list[str], r: int, stdin: Path | None = None) -> None:
            w, u, m, c = median_process(args, r, stdin, cached if code == "cached" else uncached)
            rate = f" ({int(n.replace(',', '')) / w:,.0f} samples/s)" if stdin is not None else ""
            print(f"| {what} | {n} | {code} | {w:.3f}{rate} | {u:.3f} | {m:.0f} | {c} |")

        for code in ("cached", "uncached"):
            row("`mitlnav compile specs/paper.mitl`", "—", code, [*MITLNAV, "compile", mitl], rep)
        row("`python -c pass` (the floor)", "—", "—", [sys.executable, "-c", "pass"], rep)
        for n, (p, q, _) in logs.items():
            r = rep if n < 1_000_000 else max(3, rep // 2)
            codes = ("cached", "uncached") if n < 1_000_000 else ("cached",)
            for code in codes:
                row("`mitlnav check` CSV", f"{n:,}", code, [*MITLNAV, "check", yaml, str(p)], r)
            row("`mitlnav check` Parquet", f"{n:,}", "cached", [*MITLNAV, "check", yaml, str(q)], r)
            base = [sys.executable, "-c", BASELINE_CHECK, str(p), yaml, str(ROOT / "benchmarks")]
            row("check with the baseline reader", f"{n:,}", "cached", base, max(1, r // 2))
            mon = [*MITLNAV, "monitor", yaml]
            row("`mitlnav monitor < CSV`", f"{n:,}", "cached", mon, max(1, r // 2), stdin=p)

        bag_table(bag_sizes, rep)

        print("\n### Online monitoring of (37) (in-process, samples per second)\n")
        print("| samples | mitlnav OnlineMonitor | rtamt discrete-time online | ratio |")
        print("| ---: | ---: | ---: | ---: |")
        for n, (_, _, traj) in logs.items():
            ours = statistics.median(monitor_rate(traj, 16384) for _ in range(max(1, min(rep, 3))))
            theirs = rtamt_online(traj, args.rtamt_max)
            rt = f"{theirs:,.0f} (first {min(n, args.rtamt_max):,})" if theirs else "—"
            ratio = f"{ours / theirs:.0f}×" if theirs else "—"
            print(f"| {n:,} | {ours:,.0f} | {rt} | {ratio} |")
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(
        f"\nmedians of {rep} runs (fewer at 10^6 and for the baseline); {os.cpu_count()} CPUs; "
        f"load average at the end {load} (1, 5, 15 min)"
    )


if __name__ == "__main__":
    main()
