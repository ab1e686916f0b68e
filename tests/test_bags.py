"""ROS bags and MCAP files in (mitlnav.io.bags, ``check`` / ``monitor`` with ``--topic``, ``--tf``, ``--stamp``).

Oracle: the CSV the simulator writes for specs/paper.yaml, checked as it is; the same run written by the
tests as bags with rosbags' own writer and serialiser (ROS 2 ``.mcap`` and ``.db3``, ROS 1 ``.bag``)
must check to the same verdict and robustness, whatever the clock (header stamps, or the recording
time behind them by a latency) and the pose message type.
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

pytest.importorskip("rosbags")

from rosbags.rosbag1 import Writer as Writer1  # noqa: E402
from rosbags.rosbag2 import StoragePlugin, Writer  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from mitlnav import api  # noqa: E402
from mitlnav.cli import main  # noqa: E402
from mitlnav.errors import TrajectoryError  # noqa: E402
from mitlnav.io.bags import BagOptions, read_bag  # noqa: E402
from mitlnav.io.trajio import write_csv  # noqa: E402
from mitlnav.trajectory import Trajectory  # noqa: E402

PAPER = "specs/paper.yaml"
EPOCH = 1_734_567_890 * 1_000_000_000  # stamps of a real robot: nanoseconds since 1970
LATENCY = 25_000_000  # the recording time is 25 ms behind the header stamp
ROS2 = get_typestore(Stores.ROS2_HUMBLE)
ROS1 = get_typestore(Stores.ROS1_NOETIC)


@pytest.fixture(scope="module")
def paper(tmp_path_factory: pytest.TempPathFactory) -> tuple[Trajectory, Path, dict[str, Any]]:
    """The paper run as `simulate` writes it, and `check`'s JSON verdict of that CSV."""
    folder = tmp_path_factory.mktemp("paper")
    csv = folder / "paper.csv"
    r = CliRunner().invoke(main, ["simulate", PAPER, "--trajectory", str(csv)])
    assert r.exit_code == 0, r.output
    c = CliRunner().invoke(main, ["check", PAPER, str(csv), "--json"])
    u = CliRunner().invoke(main, ["check", PAPER, str(csv), "--json", "--mode", ""])
    assert c.exit_code == u.exit_code == 0, c.output
    from mitlnav.io.trajio import read_csv

    expected = json.loads(c.stdout)
    expected["unlabelled"] = json.loads(u.stdout)  # a bag has no mode labels: the CSV read without them
    return read_csv(csv), csv, expected


def _stamp(store: Any, ns: int) -> Any:
    sec, nsec = divmod(ns, 1_000_000_000)
    return store.types["builtin_interfaces/msg/Time"](sec, nsec)


def _header(store: Any, ns: int, frame: str) -> Any:
    h = store.types["std_msgs/msg/Header"]
    return h(0, _stamp(store, ns), frame) if store is ROS1 else h(_stamp(store, ns), frame)


def _quat(store: Any, yaw: float) -> Any:
    return store.types["geometry_msgs/msg/Quaternion"](0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def _pose(store: Any, x: float, y: float, yaw: float) -> Any:
    ty = store.types
    return ty["geometry_msgs/msg/Pose"](ty["geometry_msgs/msg/Point"](x, y, 0.0), _quat(store, yaw))


def odometry(store: Any, ns: int, x: float, y: float, yaw: float = 0.0, frame: str = "map") -> Any:
    ty = store.types
    zero = ty["geometry_msgs/msg/Vector3"](0.0, 0.0, 0.0)
    return ty["nav_msgs/msg/Odometry"](
        _header(store, ns, frame),
        "base_link",
        ty["geometry_msgs/msg/PoseWithCovariance"](_pose(store, x, y, yaw), np.zeros(36)),
        ty["geometry_msgs/msg/TwistWithCovariance"](ty["geometry_msgs/msg/Twist"](zero, zero), np.zeros(36)),
    )


def pose_stamped(store: Any, ns: int, x: float, y: float, yaw: float = 0.0, frame: str = "map") -> Any:
    return store.types["geometry_msgs/msg/PoseStamped"](_header(store, ns, frame), _pose(store, x, y, yaw))


def pose_cov(store: Any, ns: int, x: float, y: float, yaw: float = 0.0, frame: str = "map") -> Any:
    ty = store.types
    return ty["geometry_msgs/msg/PoseWithCovarianceStamped"](
        _header(store, ns, frame),
        ty["geometry_msgs/msg/PoseWithCovariance"](_pose(store, x, y, yaw), np.zeros(36)),
    )


def point(store: Any, ns: int, x: float, y: float, yaw: float = 0.0, frame: str = "map") -> Any:
    ty = store.types
    return ty["geometry_msgs/msg/PointStamped"](
        _header(store, ns, frame), ty["geometry_msgs/msg/Point"](x, y, 0.0)
    )


def transform(
    store: Any, ns: int, x: float, y: float, yaw: float = 0.0, frame: str = "map", child: str = "base_link"
) -> Any:
    ty = store.types
    return ty["geometry_msgs/msg/TransformStamped"](
        _header(store, ns, frame),
        child,
        ty["geometry_msgs/msg/Transform"](ty["geometry_msgs/msg/Vector3"](x, y, 0.0), _quat(store, yaw)),
    )


Message = Callable[..., Any]
TYPES: dict[str, tuple[str, Message]] = {
    "odometry": ("nav_msgs/msg/Odometry", odometry),
    "pose": ("geometry_msgs/msg/PoseStamped", pose_stamped),
    "pose_cov": ("geometry_msgs/msg/PoseWithCovarianceStamped", pose_cov),
    "point": ("geometry_msgs/msg/PointStamped", point),
    "transform": ("geometry_msgs/msg/TransformStamped", transform),
}


def write_bag(
    path: Path,
    topics: dict[str, tuple[str, list[tuple[int, Any]]]],
    kind: str = "mcap",
) -> Path:
    """A bag with ``topics`` (name -> (type, [(recording time ns, message)])), written by rosbags.

    ``kind``: ``mcap`` or ``db3`` (a ROS 2 bag folder), ``ros1`` (a ``.bag`` file)."""
    if kind == "ros1":
        with Writer1(path) as w1:
            for name, (msgtype, msgs) in topics.items():
                c1 = w1.add_connection(name, msgtype, typestore=ROS1)
                for ns, m in msgs:
                    w1.write(c1, ns, ROS1.serialize_ros1(m, msgtype))
        return path
    plugin = StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as w:
        conns = {
            name: w.add_connection(name, msgtype, typestore=ROS2) for name, (msgtype, _) in topics.items()
        }
        rows = sorted((ns, name, m) for name, (_, msgs) in topics.items() for ns, m in msgs)
        for ns, name, m in rows:
            w.write(conns[name], ns, ROS2.serialize_cdr(m, topics[name][0]))
    return path


def run_messages(
    traj: Trajectory, make: Message, store: Any, latency: int = LATENCY, yaw: float = 0.3, **kw: Any
) -> list[tuple[int, Any]]:
    out = []
    for t, (x, y) in zip(traj.t.tolist(), traj.x.tolist(), strict=True):
        ns = EPOCH + round(t * 1e9)
        out.append((ns + latency, make(store, ns, x, y, yaw, **kw)))
    return out


def _check(*args: str) -> tuple[int, dict[str, Any], str]:
    r = CliRunner().invoke(main, ["check", PAPER, *args, "--json"])
    return r.exit_code, (json.loads(r.stdout) if r.stdout.strip() else {}), r.stderr


def _same_verdict(got: dict[str, Any], expected: dict[str, Any]) -> None:
    """The CSV's verdict and robustness (within 1e-9); conjunct by conjunct, the CSV's without its modes."""
    assert got["satisfied"] is expected["satisfied"] is True
    assert got["robustness"] == pytest.approx(expected["robustness"], abs=1e-9)
    for a, b in zip(got["conjuncts"], expected["unlabelled"]["conjuncts"], strict=True):
        assert a["status"] == b["status"] and a["robustness"] == pytest.approx(b["robustness"], abs=1e-9)


@pytest.mark.parametrize("kind", ["mcap", "db3", "ros1"])
def test_the_paper_run_as_a_bag_checks_as_its_csv(tmp_path: Path, paper: Any, kind: str) -> None:
    traj, _, expected = paper
    store = ROS1 if kind == "ros1" else ROS2
    path = tmp_path / ("run.bag" if kind == "ros1" else f"run_{kind}")
    write_bag(path, {"/odom": ("nav_msgs/msg/Odometry", run_messages(traj, odometry, store))}, kind)
    inputs = [path] if kind == "ros1" else [path, next(path.glob(f"*.{kind}"))]  # the folder, or its file
    for log in inputs:
        for stamp in ("header", "receive"):
            code, got, err = _check(str(log), "--stamp", stamp)
            assert code == 0, err
            _same_verdict(got, expected)
            assert got["first_stamp"] == pytest.approx((EPOCH + (LATENCY if stamp == "receive" else 0)) / 1e9)


@pytest.mark.parametrize("name", sorted(TYPES))
def test_every_pose_type_and_the_heading(tmp_path: Path, paper: Any, name: str) -> None:
    traj, _, expected = paper
    msgtype, make = TYPES[name]
    sub = Trajectory(traj.t[::4], traj.x[::4], ("",) * len(traj.t[::4]))
    for kind, store in (("mcap", ROS2), ("ros1", ROS1)):
        path = write_bag(
            tmp_path / f"{name}_{kind}{'.bag' if kind == 'ros1' else ''}",
            {"/pose": (msgtype, run_messages(sub, make, store, yaw=2.5))},
            kind,
        )
        log = read_bag(path, api.load_world(PAPER))
        assert np.array_equal(log.x, sub.x)
        assert np.allclose(log.t, sub.t - sub.t[0], atol=1e-9)
        if name == "point":
            assert log.theta is None
        else:
            assert log.theta is not None and np.allclose(log.theta, 2.5)
    code, got, err = _check(str(path))  # ROS 1, every fourth sample: the same verdict as the CSV
    assert code == 0, err
    assert got["satisfied"] is True


@pytest.mark.parametrize("kind", ["mcap", "db3"])
def test_tf_and_a_chain_of_transforms(tmp_path: Path, paper: Any, kind: str) -> None:
    """map -> odom (static: a turn by 90° and a shift) -> base_link (moving): the chain composes to the run."""
    traj, _, expected = paper
    tf = "tf2_msgs/msg/TFMessage"
    store = ROS1 if kind == "ros1" else ROS2
    ty = store.types
    # odom -> base_link such that map -> odom -> base_link is the run: p_odom = R(-90°)(p_map - (1, 2))
    c, s = 0.0, -1.0
    moving = []
    for t, (x, y) in zip(traj.t.tolist(), traj.x.tolist(), strict=True):
        ns = EPOCH + round(t * 1e9)
        dx, dy = x - 1.0, y - 2.0
        msg = transform(store, ns, c * dx - s * dy, s * dx + c * dy, -math.pi / 2, frame="odom")
        moving.append((ns, ty[tf]([msg])))
    static = [(EPOCH, ty[tf]([transform(store, EPOCH, 1.0, 2.0, math.pi / 2, frame="map", child="odom")]))]
    name = "tf.bag" if kind == "ros1" else "tf"
    path = write_bag(tmp_path / name, {"/tf": (tf, moving), "/tf_static": (tf, static)}, kind)
    log = read_bag(path, api.load_world(PAPER), BagOptions(tf=("map", "base_link")))
    assert np.allclose(log.x, traj.x, atol=1e-9) and np.allclose(log.theta, 0.0, atol=1e-9)
    code, got, err = _check(str(path), "--tf", "map:base_link")
    assert code == 0, err
    _same_verdict(got, expected)
    code, _, err = _check(str(path), "--tf", "map:camera")
    assert code == 2 and "no chain of transforms from map down to camera" in err and "map->odom" in err
    code, _, err = _check(str(path))
    assert code == 2 and "--tf PARENT:CHILD" in err


def test_several_pose_topics_need_a_topic_and_are_listed(tmp_path: Path, paper: Any) -> None:
    traj, _, _ = paper
    sub = Trajectory(traj.t[:10], traj.x[:10], ("",) * 10)
    path = write_bag(
        tmp_path / "two",
        {
            "/odom": ("nav_msgs/msg/Odometry", run_messages(sub, odometry, ROS2)),
            "/amcl_pose": ("geometry_msgs/msg/PoseWithCovarianceStamped", run_messages(sub, pose_cov, ROS2)),
        },
    )
    code, _, err = _check(str(path))
    assert code == 2
    assert "2 pose topics; choose one with --topic NAME" in err
    assert "/amcl_pose (geometry_msgs/PoseWithCovarianceStamped, 10 messages)" in err
    assert "/odom (nav_msgs/Odometry, 10 messages)" in err
    assert "Traceback" not in err
    code, _, err = _check(str(path), "--topic", "/scan")
    assert code == 2 and "no topic '/scan' in the bag" in err and "/odom (nav_msgs/Odometry" in err


def test_the_world_frame(tmp_path: Path, paper: Any) -> None:
    traj, csv, _ = paper
    world = tmp_path / "w.yaml"
    world.write_text(
        Path(PAPER)
        .read_text()
        .replace("spec: paper.mitl", f"spec: {Path(PAPER).parent.resolve()}/paper.mitl")
        + "frame: map\n"
    )
    sub = Trajectory(traj.t[::8], traj.x[::8], ("",) * len(traj.t[::8]))
    good = write_bag(
        tmp_path / "map", {"/odom": ("nav_msgs/msg/Odometry", run_messages(sub, odometry, ROS2))}
    )
    bad = write_bag(
        tmp_path / "odom",
        {"/odom": ("nav_msgs/msg/Odometry", run_messages(sub, odometry, ROS2, frame="odom"))},
    )
    ok = CliRunner().invoke(main, ["check", str(world), str(good)])
    assert ok.exit_code == 0, ok.output
    r = CliRunner().invoke(main, ["check", str(world), str(bad)])
    assert r.exit_code == 2
    assert "the poses on /odom are in frame 'odom', the world's frame is 'map' (world key frame)" in r.stderr
    assert CliRunner().invoke(main, ["check", PAPER, str(bad)]).exit_code == 0  # no frame: key, any one frame


def test_options_of_the_other_kind_of_log_are_refused(tmp_path: Path, paper: Any) -> None:
    _, csv, _ = paper
    code, _, err = _check(str(csv), "--topic", "/odom")
    assert code == 2 and "--topic: for ROS bags and MCAP files" in err
    bag = tmp_path / "x.mcap"
    bag.write_bytes(b"\x89MCAP0\r\n")
    code, _, err = _check(str(bag), "--time", "t")
    assert code == 2 and "--time: for CSV and Parquet logs" in err


def test_monitor_replays_a_bag(tmp_path: Path, paper: Any) -> None:
    traj, csv, _ = paper
    path = write_bag(tmp_path / "m", {"/odom": ("nav_msgs/msg/Odometry", run_messages(traj, odometry, ROS2))})
    m = CliRunner().invoke(main, ["monitor", PAPER, "--follow", str(path), "--block", "64"])
    c = CliRunner().invoke(main, ["check", PAPER, str(path)])
    assert m.exit_code == c.exit_code == 0, m.output
    assert m.stdout.endswith(c.stdout)


def test_a_missing_extra_names_it(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import builtins
    import importlib.util

    real = builtins.__import__
    real_spec = importlib.util.find_spec

    def no_rosbags(name: str, *args: Any, **kw: Any) -> Any:
        if name.startswith("rosbags"):
            raise ImportError(name)
        return real(name, *args, **kw)

    monkeypatch.setattr(builtins, "__import__", no_rosbags)
    bag = tmp_path / "x.bag"
    bag.write_bytes(b"#ROSBAG V2.0\n")
    with pytest.raises(TrajectoryError, match=r"needs the ros extra: pip install 'mitlnav\[ros\]'"):
        read_bag(bag)
    import importlib.util

    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "rosbags" else real_spec(name)
    )
    write_bag(
        tmp_path / "ok.bag",
        {"/odom": ("nav_msgs/msg/Odometry", [(EPOCH, odometry(ROS1, EPOCH, 0.0, 0.0))])},
        "ros1",
    )
    with pytest.raises(TrajectoryError, match=r"pip install 'mitlnav\[ros\]'"):
        read_bag(tmp_path / "ok.bag")  # a valid ROS 1 bag too, though mitlnav could read it alone


def test_the_csv_twin_of_a_bag_has_the_same_times(tmp_path: Path, paper: Any) -> None:
    """Relative times are exact integer differences: 28 s after a 1.7e9 s epoch keeps its nanoseconds."""
    traj, _, _ = paper
    path = write_bag(
        tmp_path / "ns", {"/odom": ("nav_msgs/msg/Odometry", run_messages(traj, odometry, ROS2))}, "db3"
    )
    log = read_bag(path)
    ns = np.round(traj.t * 1e9).astype(np.int64)
    assert np.array_equal(log.t, (ns - ns[0]) / 1e9)
    write_csv(log, tmp_path / "twin.csv")
    shutil.rmtree(path)


def test_a_log_in_milliseconds_gets_a_warning_and_times_are_relative(tmp_path: Path, paper: Any) -> None:
    """Issue 20, item 4: a log stamped in ms read as seconds, and ROS epoch stamps in reports."""
    traj, _, _ = paper
    ms = tmp_path / "ms.csv"
    ms.write_text(
        "time,x,y\n"
        + "".join(
            f"{round(t * 1000)},{x!r},{y!r}\n"
            for t, (x, y) in zip(traj.t.tolist(), traj.x.tolist(), strict=True)
        )
    )
    r = CliRunner().invoke(main, ["check", PAPER, str(ms)])
    assert "× the formula's horizon of 28 s" in r.stderr and "--time-scale 0.001 (milliseconds)" in r.stderr
    ok = CliRunner().invoke(main, ["check", PAPER, str(ms), "--time-scale", "1e-3"])
    assert ok.exit_code == 0 and "horizon of" not in ok.stderr, ok.output
    path = write_bag(
        tmp_path / "rel", {"/odom": ("nav_msgs/msg/Odometry", run_messages(traj, odometry, ROS2))}
    )
    c = CliRunner().invoke(main, ["check", PAPER, str(path)])
    assert c.exit_code == 0, c.output
    assert (
        "first holds at t = 9.75 s (stamp 1734567899.75 s) (deadline 25 s (stamp 1734567915.00 s))"
        in c.stdout
    )
    assert "trace [0.00, 28.00] s, from the first stamp 1734567890.00 s)" in c.stdout
    assert "1734567900.0000" not in c.stdout


def test_a_unicycle_heading_from_the_quaternion(tmp_path: Path) -> None:
    """The unicycle run's heading, written as the odometry's quaternion, is read back as its theta."""
    csv = tmp_path / "u.csv"
    r = CliRunner().invoke(main, ["simulate", "specs/paper_unicycle.yaml", "--trajectory", str(csv)])
    assert r.exit_code == 0, r.output
    from mitlnav.io.trajio import read_csv

    run = read_csv(csv)
    assert run.theta is not None
    msgs = []
    for t, (x, y), th in zip(run.t.tolist(), run.x.tolist(), run.theta.tolist(), strict=True):
        ns = EPOCH + round(t * 1e9)
        msgs.append((ns, odometry(ROS2, ns, x, y, th)))
    path = write_bag(tmp_path / "u", {"/odom": ("nav_msgs/msg/Odometry", msgs)})
    log = read_bag(path, api.load_world("specs/paper_unicycle.yaml"))
    assert log.theta is not None
    assert np.allclose(np.angle(np.exp(1j * (log.theta - run.theta))), 0.0, atol=1e-9)
    c = CliRunner().invoke(main, ["check", "specs/paper_unicycle.yaml", str(path)])
    assert c.exit_code == 0, c.output


@pytest.mark.parametrize("compression", ["BZ2", "LZ4"])
def test_compressed_ros1_bags(tmp_path: Path, paper: Any, compression: str) -> None:
    """ROS 1 chunks compressed with bz2 or lz4 read as the uncompressed bag does."""
    traj, _, expected = paper
    path = tmp_path / "c.bag"
    writer = Writer1(path)
    writer.set_compression(getattr(Writer1.CompressionFormat, compression))
    with writer as w1:
        conn = w1.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ROS1)
        for ns, m in run_messages(traj, odometry, ROS1):
            w1.write(conn, ns, ROS1.serialize_ros1(m, "nav_msgs/msg/Odometry"))
    log = read_bag(path, api.load_world(PAPER))
    assert np.array_equal(log.x, traj.x)
    code, got, err = _check(str(path))
    assert code == 0, err
    _same_verdict(got, expected)
