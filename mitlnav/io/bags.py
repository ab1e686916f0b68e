"""Robot logs as robots record them: ROS 1 bags, ROS 2 bags (``.db3``, ``.mcap``) and MCAP files (docs/logs.md).

Responsibility: a bag in, a :class:`~mitlnav.trajectory.Trajectory` out. Input: the bag (a ROS 2 bag
folder with its ``metadata.yaml``, or one ``.db3``, ``.mcap`` or ROS 1 ``.bag`` file), a
:class:`BagOptions` (which topic, or which transform of ``/tf``; which clock) and the world (its
dimension, its ``frame:``, a unicycle's heading). The containers are opened with the pure-Python
``rosbags`` library (the ``ros`` extra; no ROS installation); the poses are decoded here, vectorised:
the raw messages of a topic are gathered into one byte array per chunk of the bag and the fixed-offset
fields (stamp, frame, position, orientation) are read with numpy, so that 10⁶ messages cost about what
a CSV of 10⁶ rows costs (``benchmarks/bench_io.py``). MCAP chunks are located through their message
indexes, SQLite bags are read a batch of messages per row, and ROS 1 bags are read here directly
(their index section, then each chunk located through the index records that follow it; rosbags
reads any bag this reader finds unexpected, and says what is wrong with it), without deserialising
messages one by one.

Message types with a pose (ROS 2 names; the ROS 1 ones are the same without ``/msg/``):
``nav_msgs/msg/Odometry`` (``pose.pose``), ``geometry_msgs/msg/PoseStamped``,
``geometry_msgs/msg/PoseWithCovarianceStamped``, ``geometry_msgs/msg/PointStamped`` (no heading),
``geometry_msgs/msg/TransformStamped`` and ``tf2_msgs/msg/TFMessage`` (``/tf``, with
``--tf PARENT:CHILD``; a chain of transforms is composed, docs/logs.md).

Times are the messages' ``header.stamp`` (or, with ``stamp="receive"``, the time the bag recorded
them), in integer nanoseconds, and are returned relative to the first one (exactly: the integers are
differenced before they become seconds); the first stamp is the trajectory's ``origin``. Every problem
is a :class:`~mitlnav.errors.TrajectoryError` naming the bag and, where it applies, the topic and the
message: a file that is not a bag or is cut off, a topic that is not there or carries no pose, several
pose topics and no ``--topic`` (listed with their types and counts), an empty topic, stamps that go
backwards or repeat, a frame that is not the world's, a bag larger than :data:`BAG_LIMIT`.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from mitlnav.errors import TrajectoryError, listing
from mitlnav.files import Limit
from mitlnav.trajectory import Trajectory
from mitlnav.world.model import MAX_LENGTH, World

if TYPE_CHECKING:
    from rosbags.interfaces import Connection

__all__ = [
    "BAG_LIMIT",
    "BAG_SUFFIXES",
    "POSE_TYPES",
    "BagOptions",
    "is_bag",
    "read_bag",
    "missing_extra",
]

#: A bag: 10⁶ odometry messages take about 770 MB (a bag is read chunk by chunk, never whole).
BAG_LIMIT = Limit("bag", 4 << 30)
BAG_SUFFIXES = (".bag", ".db3", ".mcap")

Stamp = Literal["header", "receive"]

#: The message types a pose is read from, by their ROS 2 names, and what each carries.
POSE_TYPES: dict[str, str] = {
    "nav_msgs/msg/Odometry": "pose.pose",
    "geometry_msgs/msg/PoseStamped": "pose",
    "geometry_msgs/msg/PoseWithCovarianceStamped": "pose.pose",
    "geometry_msgs/msg/PointStamped": "point (no orientation)",
    "geometry_msgs/msg/TransformStamped": "transform",
    "tf2_msgs/msg/TFMessage": "transforms (with --tf PARENT:CHILD)",
}
_TF = "tf2_msgs/msg/TFMessage"
_BATCH = 1 << 16


def missing_extra(what: str) -> TrajectoryError:
    """The error for a missing optional library: which extra brings it."""
    return TrajectoryError(f"{what} needs the ros extra: pip install 'mitlnav[ros]'")


def is_bag(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` names a bag: a ``.bag``, ``.db3`` or ``.mcap`` file, or a folder (a ROS 2 bag's)."""
    p = Path(path)
    return p.suffix.lower() in BAG_SUFFIXES or p.is_dir()  # a folder can only be a ROS 2 bag


@dataclass(frozen=True, slots=True)
class BagOptions:
    """How to read poses out of a bag (the CLI's ``--topic``, ``--tf`` and ``--stamp``).

    Attributes
    ----------
    topic : str, optional
        The topic of the poses; by default the bag's only pose topic (``/tf`` when ``tf`` is given).
    tf : (str, str), optional
        ``(PARENT, CHILD)``: the pose of frame CHILD in frame PARENT, from ``/tf`` and ``/tf_static``.
    stamp : {"header", "receive"}
        The messages' ``header.stamp`` (default), or the time the bag recorded them.
    """

    topic: str | None = None
    tf: tuple[str, str] | None = None
    stamp: Stamp = "header"

    def __post_init__(self) -> None:
        if self.stamp not in ("header", "receive"):
            raise TrajectoryError(f"--stamp {self.stamp!r}: expected header or receive")
        if self.tf is not None and (len(self.tf) != 2 or not all(self.tf) or self.tf[0] == self.tf[1]):
            raise TrajectoryError(f"--tf {':'.join(self.tf)!r}: expected PARENT:CHILD, two different frames")


def _short(msgtype: str) -> str:
    """``nav_msgs/msg/Odometry`` -> ``nav_msgs/Odometry`` (the name as ROS 1 and most people write it)."""
    return msgtype.replace("/msg/", "/")


def _canonical(msgtype: str) -> str:
    """The ROS 2 name of a type given either way."""
    if "/msg/" in msgtype or msgtype.count("/") != 1:
        return msgtype
    pkg, name = msgtype.split("/")
    return f"{pkg}/msg/{name}"


# ------------------------------------------------------------------------------------------ raw messages


@dataclass
class _Raw:
    """Raw messages of one batch: their bytes end to end, where each starts, its length and receive time."""

    buf: NDArray[np.uint8]
    starts: NDArray[np.int64]
    lens: NDArray[np.int64]
    recv: NDArray[np.int64]
    whole: NDArray[np.int64] | None = None  # the messages' lengths when ``lens`` are those of prefixes


def _join(datas: Sequence[bytes | memoryview], recv: Sequence[int]) -> _Raw:
    lens = np.fromiter((len(d) for d in datas), dtype=np.int64, count=len(datas))
    starts = np.zeros(len(datas), dtype=np.int64)
    if len(datas) > 1:
        np.cumsum(lens[:-1], out=starts[1:])
    buf = np.frombuffer(b"".join(datas), dtype=np.uint8)
    return _Raw(buf, starts, lens, np.asarray(recv, dtype=np.int64))


class _Corrupt(Exception):
    """The container is damaged where the fast reader looks: let rosbags read it (and say what is wrong)."""


def _mcap_batches(path: Path, chunks: Sequence[Any], channels: set[int]) -> Iterator[_Raw]:
    """Raw messages of ``channels`` from an indexed MCAP file, chunk by chunk, through its message indexes."""
    import struct

    from rosbags.rosbag2.storage_mcap import decompress

    with open(path, "rb") as fh:
        size = os.fstat(fh.fileno()).st_size
        for chunk in sorted(chunks, key=lambda c: (c.message_start_time, c.chunk_start_offset)):
            wanted = [(cid, off) for cid, off in chunk.message_index_offsets.items() if cid in channels]
            if not wanted:
                continue
            pairs = []
            for _, off in wanted:
                if not 0 <= off <= size - 15:
                    raise _Corrupt
                fh.seek(off)
                head = fh.read(15)
                op, length, _cid, nbytes = struct.unpack("<BQHI", head)
                if op != 0x07 or nbytes % 16 or nbytes + 6 != length or off + 15 + nbytes > size:
                    raise _Corrupt
                pairs.append(np.frombuffer(fh.read(nbytes), dtype="<u8").reshape(-1, 2))
            index = np.concatenate(pairs) if len(pairs) > 1 else pairs[0]
            if not index.shape[0]:
                continue
            start = chunk.chunk_start_offset + 9 + 40 + len(chunk.compression)
            if not 0 <= start <= size - chunk.compressed_size:
                raise _Corrupt
            fh.seek(chunk.chunk_start_offset + 9 + 24)
            (crc,) = struct.unpack("<I", fh.read(4))
            fh.seek(start)
            data = fh.read(chunk.compressed_size)
            if chunk.compression:
                data = decompress(data, chunk.compression, chunk.uncompressed_size, crc)
            elif len(data) != chunk.compressed_size:
                raise _Corrupt
            records = np.frombuffer(data, dtype=np.uint8)
            order = np.argsort(index[:, 0], kind="stable")
            offs = index[order, 1].astype(np.int64)
            if bool((offs < 0).any()) or bool((offs + 31 > records.shape[0]).any()):
                raise _Corrupt
            if bool((records[offs] != 0x05).any()):
                raise _Corrupt
            length = _gather(records, offs + 1, "<u8").astype(np.int64)
            if bool((length < 22).any()) or bool((offs + 9 + length > records.shape[0]).any()):
                raise _Corrupt
            log_time = _gather(records, offs + 15, "<u8").astype(np.int64)
            yield _Raw(records, offs + 31, length - 22, log_time)


def _sqlite_batches(storage: Any, topic_ids: Sequence[int], prefix: int, span: Any = None) -> Iterator[_Raw]:
    """Raw messages of ``topic_ids`` from a ROS 2 SQLite bag, in the order of their recording times:
    the first ``prefix`` bytes of each (the pose is near the start; a longer message is read whole, see
    :func:`_read_poses`). ``span``, given the first message whole, says how many bytes its pose needs:
    the prefix read is that and a margin for longer frame names.

    SQLite itself packs each batch of messages into one text of fixed-width hexadecimal records (stamp,
    row id, length, the prefix padded): one row per batch instead of one per message, which is what
    costs in Python (keyset pagination on the timestamp index, so every batch is one index range)."""
    marks = ",".join("?" for _ in topic_ids)
    ids = tuple(topic_ids)
    if span is not None and prefix < 1 << 40:
        row = storage.dbconn.execute(
            f"SELECT timestamp, data FROM messages WHERE topic_id IN ({marks}) ORDER BY timestamp, id LIMIT 1",
            ids,
        ).fetchall()
        if row:
            prefix = min(prefix, span(_join([row[0][1]], [row[0][0]])) + 64)
    if prefix >= 1 << 40:  # whole messages: one row each
        yield from _sqlite_rows(storage, ids, marks)
        return
    k = len(ids)
    query = (
        f"SELECT string_agg(printf('%016X%016X%08X', timestamp, id, length(data)) || "
        f"substr(hex(substr(data, 1, ?1)) || printf('%.*c', 2 * ?1, '0'), 1, 2 * ?1), '') FROM "
        f"(SELECT timestamp, id, data FROM messages WHERE topic_id IN ({','.join(f'?{i + 4}' for i in range(k))}) "
        f"AND (timestamp > ?2 OR (timestamp = ?2 AND id > ?3)) ORDER BY timestamp, id LIMIT {_BATCH})"
    )
    last_t, last_id = -(1 << 63), -(1 << 63)
    width = 20 + prefix
    while True:
        try:
            ((text,),) = storage.dbconn.execute(query, (prefix, last_t, last_id, *ids)).fetchall()
        except Exception:  # noqa: BLE001 - an SQLite without string_agg (before 3.44): one row per message
            if last_t == -(1 << 63):
                yield from _sqlite_rows(storage, ids, marks, prefix)
                return
            raise
        if not text:
            return
        rec = np.frombuffer(bytes.fromhex(text), dtype=np.uint8).reshape(-1, width)
        stamps = np.ascontiguousarray(rec[:, :8]).view(">i8").ravel().astype(np.int64)
        rows = np.ascontiguousarray(rec[:, 8:16]).view(">i8").ravel()
        whole = np.ascontiguousarray(rec[:, 16:20]).view(">u4").ravel().astype(np.int64)
        n = rec.shape[0]
        starts = np.arange(n, dtype=np.int64) * width + 20
        raw = _Raw(rec.reshape(-1), starts, np.minimum(whole, prefix), stamps, whole)
        yield raw
        last_t, last_id = int(stamps[-1]), int(rows[-1])


def _sqlite_rows(storage: Any, ids: tuple[int, ...], marks: str, prefix: int | None = None) -> Iterator[_Raw]:
    """Raw messages from a SQLite bag, one row per message (whole, or their first ``prefix`` bytes)."""
    import itertools

    what = "data" if prefix is None else f"substr(data, 1, {int(prefix)})"
    cursor = storage.dbconn.execute(
        f"SELECT timestamp, {what}, length(data) FROM messages WHERE topic_id IN ({marks}) ORDER BY timestamp, id",
        ids,
    )
    while True:
        rows = list(itertools.islice(cursor, _BATCH))
        if not rows:
            return
        stamps, datas, lengths = zip(*rows, strict=True)
        raw = _join(datas, stamps)
        raw.whole = np.asarray(lengths, dtype=np.int64)
        yield raw


def _generic_batches(reader: Any, connections: Sequence[Connection]) -> Iterator[_Raw]:
    """Raw messages through rosbags' own reader (ROS 1 bags, compressed or unindexed ROS 2 bags)."""
    datas: list[bytes] = []
    stamps: list[int] = []
    for _, stamp, data in reader.messages(connections):
        datas.append(data)
        stamps.append(stamp)
        if len(datas) >= _BATCH:
            yield _join(datas, stamps)
            datas, stamps = [], []
    if datas:
        yield _join(datas, stamps)


def _gather(buf: NDArray[np.uint8], offs: NDArray[np.int64], dtype: str, count: int = 1) -> NDArray[Any]:
    """``count`` values of ``dtype`` at each byte offset (one row per offset; offsets already checked)."""
    width = np.dtype(dtype).itemsize * count
    idx = offs[:, None] + np.arange(width, dtype=np.int64)
    out = np.ascontiguousarray(buf[idx]).view(dtype)
    return out.reshape(offs.shape[0], count) if count > 1 else out.reshape(offs.shape[0])


# ------------------------------------------------------------------------------------------ decoding


@dataclass
class _Poses:
    """Decoded poses of one batch."""

    stamp: NDArray[np.int64]  # header stamps, ns
    recv: NDArray[np.int64]
    pos: NDArray[np.float64]  # (k, 3)
    quat: NDArray[np.float64] | None  # (k, 4): x, y, z, w
    frame: bytes
    frames: NDArray[np.bool_] | None  # per message: frame equals ``frame`` (None: all do)


class _Layout:
    """Where the fields of a pose message lie: CDR (ROS 2, aligned) or ROS 1 (packed)."""

    def __init__(self, ros1: bool) -> None:
        self.ros1 = ros1
        self.whole: NDArray[np.int64] | None = None
        self.span = 0

    def decode(self, raw: _Raw, msgtype: str, where: str, first: int) -> _Poses:
        buf = raw.buf
        self.whole = raw.whole
        lens = raw.lens
        if self.ros1:
            base = raw.starts
            self._need(lens, 16, msgtype, where, first)
            sec = _gather(buf, base + 4, "<u4").astype(np.int64)
            nsec = _gather(buf, base + 8, "<u4").astype(np.int64)
            flen = _gather(buf, base + 12, "<u4").astype(np.int64)
            fstart, end = 16, 16 + flen
            fname_len = flen
        else:
            self._need(lens, 16, msgtype, where, first)
            enc = _gather(buf, raw.starts, "<u2")
            if bool((enc != 0x0100).any()):
                k = int(np.argmax(enc != 0x0100))
                kind = "big-endian CDR" if int(enc[k]) == 0 else f"encapsulation 0x{int(enc[k]):04x}"
                raise TrajectoryError(
                    f"message {first + k + 1} of {_short(msgtype)} is {kind}: mitlnav reads little-endian CDR "
                    "(what every ROS 2 middleware records)",
                    path=where,
                )
            base = raw.starts + 4
            lens = lens - 4
            sec = _gather(buf, base, "<i4").astype(np.int64)
            nsec = _gather(buf, base + 4, "<u4").astype(np.int64)
            flen = _gather(buf, base + 8, "<u4").astype(np.int64)
            fstart, end = 12, 12 + flen
            fname_len = flen - 1  # CDR strings end with a NUL
            if bool((flen < 1).any()):
                self._bad(int(np.argmax(flen < 1)), msgtype, where, first, "a string without its NUL")
        self._need(lens, end, msgtype, where, first)
        if bool((nsec >= 1_000_000_000).any()):
            k = int(np.argmax(nsec >= 1_000_000_000))
            self._bad(k, msgtype, where, first, f"header.stamp.nanosec = {int(nsec[k])} (at most 999999999)")
        frame, same = self._frames(buf, base + fstart, fname_len)
        if msgtype in ("nav_msgs/msg/Odometry", "geometry_msgs/msg/TransformStamped"):
            a = end if self.ros1 else (end + 3) // 4 * 4
            self._need(lens, a + 4, msgtype, where, first)
            clen = _gather(buf, base + a, "<u4").astype(np.int64)
            end = a + 4 + clen
        doubles = 3 if msgtype == "geometry_msgs/msg/PointStamped" else 7
        a = end if self.ros1 else (end + 7) // 8 * 8
        self._need(lens, a + 8 * doubles, msgtype, where, first)
        values = _gather(buf, base + a, "<f8", doubles)
        pos = values[:, :3]
        quat = values[:, 3:7] if doubles == 7 else None
        stamp = sec * 1_000_000_000 + nsec
        self.span = int(np.max(a + 8 * doubles)) + (0 if self.ros1 else 4)  # bytes up to the pose's end
        return _Poses(stamp, raw.recv, np.ascontiguousarray(pos), quat, frame, same)

    @staticmethod
    def _frames(
        buf: NDArray[np.uint8], offs: NDArray[np.int64], lengths: NDArray[np.int64]
    ) -> tuple[bytes, NDArray[np.bool_] | None]:
        """The first message's frame, and which messages have the same one (None: all of them)."""
        n0 = int(lengths[0])
        first = bytes(buf[int(offs[0]) : int(offs[0]) + n0])
        same = lengths == n0
        if n0 and bool(same.any()):
            rows = buf[offs[same][:, None] + np.arange(n0, dtype=np.int64)]
            eq = np.zeros(offs.shape[0], dtype=bool)
            eq[same] = (rows == np.frombuffer(first, dtype=np.uint8)).all(axis=1)
            same = eq
        return first, None if bool(same.all()) else same

    def _need(
        self, lens: NDArray[np.int64], need: NDArray[np.int64] | int, msgtype: str, where: str, first: int
    ) -> None:
        short = lens < need
        if bool(np.any(short)):
            if self.whole is not None and bool((self.whole[short] > lens[short]).any()):
                raise _Corrupt  # only a prefix was read: read the messages whole
            k = int(np.argmax(short))
            _Layout._bad(k, msgtype, where, first, f"{int(lens[k])} bytes, cut off before the pose")

    @staticmethod
    def _bad(k: int, msgtype: str, where: str, first: int, what: str) -> None:
        raise TrajectoryError(f"message {first + k + 1} is not a valid {_short(msgtype)}: {what}", path=where)


# ------------------------------------------------------------------------------------------ transforms


def _tf_records(
    raw: _Raw, ros1: bool, where: str, first: int
) -> Iterator[tuple[int, int, str, str, tuple[float, ...]]]:
    """``(receive, stamp, parent, child, (tx, ty, tz, qx, qy, qz, qw))`` of each transform of TFMessages."""
    import struct

    buf = raw.buf.tobytes()
    for k in range(raw.starts.shape[0]):
        s, n = int(raw.starts[k]), int(raw.lens[k])
        msg = memoryview(buf)[s : s + n]
        try:
            if ros1:
                pos = 0
                (count,) = struct.unpack_from("<I", msg, pos)
                pos += 4
                for _ in range(count):
                    _seq, sec, nsec, flen = struct.unpack_from("<IIII", msg, pos)
                    pos += 16
                    parent = bytes(msg[pos : pos + flen]).decode()
                    pos += flen
                    (clen,) = struct.unpack_from("<I", msg, pos)
                    pos += 4
                    child = bytes(msg[pos : pos + clen]).decode()
                    pos += clen
                    vals = struct.unpack_from("<7d", msg, pos)
                    pos += 56
                    yield int(raw.recv[k]), sec * 1_000_000_000 + nsec, parent, child, vals
            else:
                if bytes(msg[:2]) != b"\x00\x01":
                    raise ValueError("not little-endian CDR")
                body = msg[4:]
                pos = 0
                (count,) = struct.unpack_from("<I", body, pos)
                pos = 4
                for _ in range(count):
                    sec, nsec, flen = struct.unpack_from("<iII", body, pos)
                    pos += 12
                    if flen < 1:
                        raise ValueError("a string without its NUL")
                    parent = bytes(body[pos : pos + flen - 1]).decode()
                    pos = (pos + flen + 3) // 4 * 4
                    (clen,) = struct.unpack_from("<I", body, pos)
                    pos += 4
                    if clen < 1:
                        raise ValueError("a string without its NUL")
                    child = bytes(body[pos : pos + clen - 1]).decode()
                    pos = (pos + clen + 7) // 8 * 8
                    vals = struct.unpack_from("<7d", body, pos)
                    pos += 56
                    yield int(raw.recv[k]), sec * 1_000_000_000 + nsec, parent, child, vals
        except (struct.error, ValueError, UnicodeDecodeError) as e:
            raise TrajectoryError(
                f"message {first + k + 1} is not a valid tf2_msgs/TFMessage ({e})", path=where
            ) from None


def _qmul(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Hamilton products of quaternions (x, y, z, w), row by row."""
    ax, ay, az, aw = a.T
    bx, by, bz, bw = b.T
    return np.stack(
        (
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ),
        axis=1,
    )


def _rotate(q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Vectors ``v`` rotated by unit quaternions ``q`` (x, y, z, w), row by row."""
    u, w = q[:, :3], q[:, 3:4]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def _interpolate(
    at: NDArray[np.int64], stamps: NDArray[np.int64], vals: NDArray[np.float64]
) -> NDArray[np.float64]:
    """A transform's samples at times ``at`` inside its stamps: translation linear, rotation normalised lerp
    (along the shorter arc)."""
    j = np.clip(np.searchsorted(stamps, at, side="right") - 1, 0, max(0, stamps.shape[0] - 2))
    if stamps.shape[0] == 1:
        return np.repeat(vals[:1], at.shape[0], axis=0)
    t0, t1 = stamps[j], stamps[j + 1]
    s = ((at - t0) / (t1 - t0).astype(np.float64))[:, None]
    a, b = vals[j], vals[j + 1]
    qb = np.where((np.sum(a[:, 3:] * b[:, 3:], axis=1) < 0)[:, None], -b[:, 3:], b[:, 3:])
    q = a[:, 3:] * (1 - s) + qb * s
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return np.concatenate((a[:, :3] * (1 - s) + b[:, :3] * s, q), axis=1)


# ------------------------------------------------------------------------------------------ ROS 1, directly


@dataclass
class _Conn:
    """A connection of a ROS 1 bag read directly (what :func:`_topics` asks of rosbags' connections)."""

    id: int
    topic: str
    msgtype: str
    msgcount: int


def _ros1_fields(header: bytes) -> dict[str, bytes]:
    out: dict[str, bytes] = {}
    pos = 0
    while pos < len(header):
        if pos + 4 > len(header):
            raise _Corrupt
        (n,) = struct.unpack_from("<I", header, pos)
        pos += 4
        field = header[pos : pos + n]
        if len(field) != n or b"=" not in field:
            raise _Corrupt
        k, _, v = field.partition(b"=")
        out[k.decode("latin-1")] = v
        pos += n
    return out


def _ros1_record(fh: Any, size: int) -> tuple[dict[str, bytes], int, int]:
    """The fields of the record at the file's position, and where its data lies (offset, length)."""
    head = fh.read(4)
    if len(head) != 4:
        raise _Corrupt
    (hl,) = struct.unpack("<I", head)
    if hl > 1 << 24:
        raise _Corrupt
    fields = _ros1_fields(fh.read(hl))
    tail = fh.read(4)
    if len(tail) != 4:
        raise _Corrupt
    (dl,) = struct.unpack("<I", tail)
    at = fh.tell()
    if at + dl > size:
        raise _Corrupt
    return fields, at, dl


def _ros1_u32(v: bytes) -> int:
    if len(v) != 4:
        raise _Corrupt
    return int(struct.unpack("<I", v)[0])


def _ros1_u64(v: bytes) -> int:
    if len(v) != 8:
        raise _Corrupt
    return int(struct.unpack("<Q", v)[0])


class _Ros1:
    """A ROS 1 bag (format 2.0) read directly, vectorised: its index section (connections, chunk infos,
    message counts), then each chunk with the index records that follow it, whose (time, offset) arrays
    locate the messages in the decompressed chunk. Anything unexpected is :class:`_Corrupt`: rosbags
    then reads the bag (and says what is wrong)."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.fh = open(path, "rb")  # noqa: SIM115 - closed by close()
        try:
            self._index()
        except BaseException:
            self.fh.close()
            raise

    def _index(self) -> None:
        """Read the bag header and the index section: connections, chunk infos, message counts."""
        size = os.fstat(self.fh.fileno()).st_size
        self.size = size
        if self.fh.read(13) != b"#ROSBAG V2.0\n":
            raise _Corrupt
        fields, _, _ = _ros1_record(self.fh, size)
        if fields.get("op") != b"\x03":
            raise _Corrupt
        index_pos = _ros1_u64(fields["index_pos"])
        nconn, nchunk = _ros1_u32(fields["conn_count"]), _ros1_u32(fields["chunk_count"])
        if not 0 < index_pos <= size:
            raise _Corrupt
        self.fh.seek(index_pos)
        self.by_id: dict[int, tuple[str, str]] = {}
        self.chunks: list[tuple[int, int]] = []  # (start time, position)
        self.counts: dict[int, int] = {}
        for _ in range(nconn + nchunk):
            fields, at, dl = _ros1_record(self.fh, size)
            op = fields.get("op")
            if op == b"\x07":
                conn = _ros1_u32(fields["conn"])
                meta = _ros1_fields(self.fh.read(dl))
                self.by_id[conn] = (fields["topic"].decode(), meta["type"].decode())
            elif op == b"\x06":
                pos = _ros1_u64(fields["chunk_pos"])
                if len(fields["start_time"]) != 8:
                    raise _Corrupt
                secs, nsecs = struct.unpack("<II", fields["start_time"])  # a ROS 1 time: sec, nsec
                start = secs * 1_000_000_000 + nsecs
                data = self.fh.read(dl)
                pairs = np.frombuffer(data, dtype="<u4").reshape(-1, 2)
                for c, k in pairs.tolist():
                    self.counts[c] = self.counts.get(c, 0) + k
                self.chunks.append((start, pos))
            else:
                raise _Corrupt
        if len(self.by_id) != nconn or len(self.chunks) != nchunk:
            raise _Corrupt
        self.connections = [
            _Conn(cid, topic, _canonical(msgtype), self.counts.get(cid, 0))
            for cid, (topic, msgtype) in self.by_id.items()
        ]

    def close(self) -> None:
        self.fh.close()

    def batches(self, conns: set[int]) -> Iterator[_Raw]:
        """The raw messages of ``conns``, chunk by chunk, in the order of their recording times."""
        fh, size = self.fh, self.size
        for _, pos in sorted(self.chunks):
            fh.seek(pos)
            fields, at, dl = _ros1_record(fh, size)
            if fields.get("op") != b"\x05":
                raise _Corrupt
            comp = fields.get("compression", b"none")
            usize = _ros1_u32(fields["size"])
            data = fh.read(dl)
            if comp == b"none":
                raw = data
            elif comp == b"bz2":
                import bz2

                raw = bz2.decompress(data)
            elif comp == b"lz4":
                import lz4.frame  # type: ignore[import-untyped]

                raw = lz4.frame.decompress(data)
            else:
                raise _Corrupt
            if len(raw) != usize:
                raise _Corrupt
            # the index records that follow the chunk: one per connection in it
            offs, stamps = [], []
            fh.seek(at + dl)
            while fh.tell() < size:
                mark = fh.tell()
                fields, iat, idl = _ros1_record(fh, size)
                if fields.get("op") != b"\x04":
                    fh.seek(mark)
                    break
                conn = _ros1_u32(fields["conn"])
                if conn in conns:
                    entries = np.frombuffer(fh.read(idl), dtype="<u4").reshape(-1, 3)
                    stamps.append(entries[:, 0].astype(np.int64) * 1_000_000_000 + entries[:, 1])
                    offs.append(entries[:, 2].astype(np.int64))
                else:
                    fh.seek(iat + idl)
            if not offs:
                continue
            off = np.concatenate(offs)
            recv = np.concatenate(stamps)
            order = np.argsort(recv, kind="stable")
            off, recv = off[order], recv[order]
            buf = np.frombuffer(raw, dtype=np.uint8)
            n = buf.shape[0]
            if bool((off + 4 > n).any()):
                raise _Corrupt
            idx = off[:, None] + np.arange(4)
            hl = np.ascontiguousarray(buf[idx]).view("<u4").ravel().astype(np.int64)
            dpos = off + 4 + hl
            if bool((dpos + 4 > n).any()):
                raise _Corrupt
            dl2 = np.ascontiguousarray(buf[dpos[:, None] + np.arange(4)]).view("<u4").ravel().astype(np.int64)
            starts = dpos + 4
            if bool((starts + dl2 > n).any()):
                raise _Corrupt
            yield _Raw(buf, starts, dl2, recv)


# ------------------------------------------------------------------------------------------ the reader


@dataclass
class _Topic:
    name: str
    msgtype: str
    count: int  # -1: not counted yet (``counter`` counts, when a listing needs it)
    connections: list[Connection]
    counter: Any = None

    @property
    def messages(self) -> int:
        if self.count < 0 and self.counter is not None:
            self.count = int(self.counter(self))
        return self.count


class _Sqlite:
    """ROS 2 SQLite storage files read directly (immutable, read-only): the topics table gives the
    topics, a bag folder's metadata.yaml their counts (a bare ``.db3`` is counted only when a listing
    needs it: rosbags counts every topic when it opens a file, a scan of the whole file). Anything
    unexpected is :class:`_Corrupt`: rosbags then reads the bag."""

    def __init__(self, files: Sequence[Path], counts: dict[str, int] | None) -> None:
        try:
            import apsw
        except ImportError:
            raise _Corrupt from None
        self.storages: list[Any] = []
        self.connections: list[Any] = []
        try:
            for f in files:
                conn = apsw.Connection(
                    f"file:{f.resolve().as_uri()[7:]}?immutable=1",
                    flags=apsw.SQLITE_OPEN_READONLY | apsw.SQLITE_OPEN_URI,
                )
                store = _Store(conn, [])
                cols = {r[1] for r in conn.execute("PRAGMA table_info(messages)")}
                if not {"id", "topic_id", "timestamp", "data"} <= cols:
                    raise _Corrupt
                for cid, name, msgtype, fmt in conn.execute(
                    "SELECT id, name, type, serialization_format FROM topics"
                ):
                    if fmt != "cdr":
                        raise _Corrupt
                    c = _Conn(
                        int(cid), str(name), str(msgtype), -1 if counts is None else counts.get(name, 0)
                    )
                    store.connections.append(c)
                    self.connections.append(c)
                self.storages.append(store)
        except _Corrupt:
            self.close()
            raise
        except Exception:  # noqa: BLE001 - not a SQLite bag as expected: rosbags says what it is
            self.close()
            raise _Corrupt from None
        self.counted = counts is not None

    def count(self, topic: _Topic) -> int:
        total = 0
        for st in self.storages:
            ids = [c.id for c in st.connections if c.topic == topic.name]
            if ids:
                marks = ",".join("?" for _ in ids)
                ((k,),) = st.dbconn.execute(
                    f"SELECT count(*) FROM messages WHERE topic_id IN ({marks})", ids
                ).fetchall()
                total += int(k)
        return total

    def close(self) -> None:
        for st in self.storages:
            st.dbconn.close()
        self.storages = []


@dataclass
class _Store:
    """One storage file of a :class:`_Sqlite` (what :func:`_sqlite_batches` asks of rosbags' storages)."""

    dbconn: Any
    connections: list[Any]


def _sqlite_files(path: Path) -> tuple[list[Path], dict[str, int] | None] | None:
    """The storage files of a SQLite bag (a ``.db3``, or a folder whose metadata.yaml names them, not
    compressed), and the folder's counts per topic; None when it is not one."""
    if path.suffix.lower() == ".db3" and path.is_file():
        return [path], None
    if not path.is_dir():
        return None
    from mitlnav.files import read_text

    try:
        from ruamel.yaml import YAML  # rosbags' YAML library, as it reads the same file

        meta = YAML(typ="safe").load(read_text(path / "metadata.yaml", BAG_LIMIT, what="bag metadata"))
        info = meta["rosbag2_bagfile_information"]
        if (
            info.get("storage_identifier") != "sqlite3"
            or (info.get("compression_mode") or "none").lower() != "none"
        ):
            return None
        files = [path / Path(str(f)).name for f in info["relative_file_paths"]]
        counts = {
            str(t["topic_metadata"]["name"]): int(t["message_count"])
            for t in info["topics_with_message_count"]
        }
    except Exception:  # noqa: BLE001 - rosbags reads the metadata again, and says what is wrong
        return None
    if not files or not all(f.is_file() for f in files):
        return None
    return files, counts


def _open(path: Path, where: str, direct: bool = True) -> tuple[Any, bool]:
    """The reader of ``path`` (opened) and whether it is a ROS 1 bag: a ROS 1 bag read directly when
    ``direct`` and it can be, else rosbags' reader. Bags need the ros extra, whichever reads them (so
    that a bag is refused the same way, whatever its kind, in an installation without it)."""
    from importlib.util import find_spec

    if find_spec("rosbags") is None:
        raise missing_extra("reading ROS bags")
    if direct and path.suffix.lower() == ".bag":
        try:
            return _Ros1(str(path)), True
        except (_Corrupt, OSError, KeyError, ValueError, UnicodeDecodeError, struct.error):
            pass
    sqlite = _sqlite_files(path) if direct else None
    if sqlite is not None:
        try:
            return _Sqlite(*sqlite), False
        except _Corrupt:
            pass
    try:
        from rosbags.rosbag1 import Reader as Reader1
        from rosbags.rosbag2 import Reader as Reader2
    except ImportError:
        raise missing_extra("reading ROS bags") from None
    ros1 = path.suffix.lower() == ".bag"
    try:
        reader = Reader1(path) if ros1 else Reader2(path)
        reader.open()
    except Exception as e:  # noqa: BLE001 - a hostile file can make a third-party parser raise anything
        raise TrajectoryError(
            f"not a readable {'ROS 1 bag' if ros1 else 'ROS 2 bag or MCAP file'} ({_why(e)})", path=where
        ) from None
    return reader, ros1


def _why(e: BaseException) -> str:
    text = str(e).strip() or type(e).__name__
    return text if len(text) < 200 else text[:200] + "…"


def _size_check(path: Path, where: str) -> None:
    """Refuse a bag larger than the limit before reading any of it (``/dev/zero`` is not a bag)."""
    import stat

    files = [path] if not path.is_dir() else [p for p in path.iterdir() if p.is_file()]
    total = 0
    for f in files:
        try:
            st = os.stat(f)
        except OSError as e:
            raise TrajectoryError(f"cannot read the bag: {e.strerror or e}", path=where) from None
        if not stat.S_ISREG(st.st_mode):
            raise TrajectoryError(
                "is not a regular file: a bag is a file (or a ROS 2 bag folder)", path=where
            )
        total += st.st_size
    cap = BAG_LIMIT.bytes
    if total > cap:
        raise TrajectoryError(
            f"the bag has {total} bytes, more than the limit of {cap} bytes "
            f"(set the environment variable {BAG_LIMIT.variable} to a larger number of bytes to raise it)",
            path=where,
        )


def _topics(reader: Any) -> list[_Topic]:
    by: dict[str, _Topic] = {}
    counter = reader.count if isinstance(reader, _Sqlite) and not reader.counted else None
    for c in reader.connections:
        t = by.setdefault(
            c.topic, _Topic(c.topic, _canonical(c.msgtype), 0 if counter is None else -1, [], counter)
        )
        if counter is None:
            t.count += int(c.msgcount)
        t.connections.append(c)
        if _canonical(c.msgtype) != t.msgtype:
            t.msgtype = "(mixed types)"
    return sorted(by.values(), key=lambda t: t.name)


def _topic_list(topics: Sequence[_Topic]) -> str:
    if not topics:
        return "the bag has no topics"
    shown = [
        f"{t.name} ({_short(t.msgtype)}, {t.messages} message{'s' if t.messages != 1 else ''})"
        for t in topics
    ]
    return "topics: " + listing(shown, limit=20)


def _choose(topics: list[_Topic], opts: BagOptions, where: str) -> list[_Topic]:
    """The topic(s) to read: ``--topic``, the only pose topic, or ``/tf`` (+ ``/tf_static``) for ``--tf``."""
    named = {t.name: t for t in topics}
    if opts.topic is not None:
        t = named.get(opts.topic)
        if t is None:
            raise TrajectoryError(f"no topic {opts.topic!r} in the bag; {_topic_list(topics)}", path=where)
        if t.msgtype not in POSE_TYPES:
            supported = ", ".join(_short(k) for k in POSE_TYPES)
            raise TrajectoryError(
                f"topic {t.name} has type {_short(t.msgtype)}, which carries no pose (supported: {supported})",
                path=where,
            )
        if (t.msgtype == _TF) != (opts.tf is not None):
            raise TrajectoryError(
                f"topic {t.name} holds transforms (tf2_msgs/TFMessage): name the pose with --tf PARENT:CHILD"
                if opts.tf is None
                else f"--tf reads transforms, but topic {t.name} has type {_short(t.msgtype)}; drop --tf",
                path=where,
            )
        chosen = [t]
        if opts.tf is not None and t.name == "/tf" and "/tf_static" in named:
            chosen.append(named["/tf_static"])
        return chosen
    if opts.tf is not None:
        chosen = [named[n] for n in ("/tf", "/tf_static") if n in named and named[n].msgtype == _TF]
        if not chosen:
            raise TrajectoryError(
                f"--tf {':'.join(opts.tf)}: the bag has no /tf or /tf_static topic; {_topic_list(topics)}",
                path=where,
            )
        return chosen
    poses = [t for t in topics if t.msgtype in POSE_TYPES and t.msgtype != _TF]
    if len(poses) == 1:
        return poses
    if not poses:
        tf = " (its transforms: --tf PARENT:CHILD)" if any(t.msgtype == _TF for t in topics) else ""
        raise TrajectoryError(f"the bag has no pose topic{tf}; {_topic_list(topics)}", path=where)
    raise TrajectoryError(
        f"the bag has {len(poses)} pose topics; choose one with --topic NAME: {_topic_list(poses)[8:]}",
        path=where,
    )


def _batches(
    reader: Any, ros1: bool, chosen: list[_Topic], prefix: int = 1 << 62, span: Any = None
) -> Iterator[_Raw]:
    """Raw messages of the chosen topics in the order the bag recorded them, by the fastest way available."""
    connections = [c for t in chosen for c in t.connections]
    if isinstance(reader, _Ros1):
        yield from reader.batches({c.id for c in connections})
        return
    if isinstance(reader, _Sqlite):
        names = {t.name for t in chosen}
        for st in reader.storages:
            own = [c.id for c in st.connections if c.topic in names]
            if own:
                yield from _sqlite_batches(st, own, prefix, span)
        return
    storage = getattr(reader, "storage", None)
    if ros1 or storage is None:
        yield from _generic_batches(reader, connections)
        return
    storages = getattr(storage, "storages", None)
    if storages is None:  # a single file
        storages, files = [storage], True
    else:  # a bag folder: each storage file in turn (they follow each other in time)
        files = not reader.compression_mode
    if not files:
        yield from _generic_batches(reader, connections)
        return
    names = {t.name for t in chosen}
    for s in storages:
        own = [c for c in s.connections if c.topic in names]
        if not own:
            continue
        kind = type(s).__name__
        if kind == "McapReader" and getattr(s, "chunks", None) and hasattr(s, "path"):
            try:
                yield from _mcap_batches(Path(s.path), s.chunks, {c.id for c in own})
                continue
            except _Corrupt:
                pass  # rosbags reads it again, and says what is wrong
        elif kind == "Sqlite3Reader" and getattr(s, "dbconn", None) is not None:
            yield from _sqlite_batches(s, [c.id for c in own], prefix, span)
            continue
        yield from _generic_batches(s, own)


def read_bag(
    path: str | os.PathLike[str], world: World | None = None, options: BagOptions | None = None
) -> Trajectory:
    """Read the poses of a bag as a trajectory (module docstring: what is read, and every check).

    ``world`` gives the dimension (2: x, y; 3: x, y, z), the frame the poses must be in (its
    ``frame:``; by default any one frame, the same in every message) and, for a planar world, the heading
    (the yaw of the orientation, into ``Trajectory.theta``). Times are relative to the first stamp,
    which is the trajectory's ``origin``.
    """
    opts = options or BagOptions()
    p = Path(path)
    where = str(path)
    if not os.path.lexists(p):
        raise TrajectoryError("no such bag", path=where)
    if p.is_dir() and not (p / "metadata.yaml").is_file():
        raise TrajectoryError("is a folder without metadata.yaml: not a ROS 2 bag", path=where)
    _size_check(p, where)
    dim = world.dimension if world is not None else 2
    if dim > 3:
        raise TrajectoryError(f"a bag's poses are 3-D, the world has dimension {dim}", path=where)
    try:
        return _read_bag(p, where, world, opts, dim, direct=True)
    except _Corrupt:  # the direct ROS 1 reader found something unexpected: rosbags reads it, and says what
        return _read_bag(p, where, world, opts, dim, direct=False)


def _read_bag(
    p: Path, where: str, world: World | None, opts: BagOptions, dim: int, direct: bool
) -> Trajectory:
    reader, ros1 = _open(p, where, direct)
    try:
        topics = _topics(reader)
        chosen = _choose(topics, opts, where)
        shown = ", ".join(t.name for t in chosen)
        quat: NDArray[np.float64] | None
        try:
            if opts.tf is not None:
                stamps, pos, quat, frame = _read_tf(reader, ros1, chosen, opts, where)
            else:
                stamps, pos, quat, frame = _read_poses(reader, ros1, chosen[0], opts, where)
        except (TrajectoryError, _Corrupt):
            raise
        except Exception as e:  # noqa: BLE001 - a damaged container can make rosbags raise anything
            raise TrajectoryError(f"cannot read {shown} from the bag ({_why(e)})", path=where) from None
    finally:
        try:
            reader.close()
        except Exception:  # noqa: BLE001, S110 - closing a damaged file: nothing left to report
            pass
    want = world.frame if world is not None else None
    if want is not None and frame != want:
        how = f" (or read a transform into {want} with --tf {want}:CHILD)" if opts.tf is None else ""
        raise TrajectoryError(
            f"the poses on {shown} are in frame {frame!r}, the world's frame is {want!r} (world key frame){how}",
            path=where,
        )
    n = stamps.shape[0]
    if n == 0:
        raise TrajectoryError(f"topic {shown} has no messages", path=where)
    if n < 2:
        raise TrajectoryError(f"topic {shown} has 1 message: a trajectory needs at least 2", path=where)
    step = np.diff(stamps)
    if not bool((step > 0).all()):
        k = int(np.argmax(step <= 0)) + 1
        clock = "header.stamp" if opts.stamp == "header" else "recording time"
        how = "repeats" if step[k - 1] == 0 else "goes backwards"
        other = (
            " (--stamp receive orders them by the time the bag recorded them)"
            if opts.stamp == "header"
            else ""
        )
        raise TrajectoryError(
            f"{shown}: the {clock} {how} at message {k + 1}: {_ns_text(int(stamps[k]))} s after "
            f"{_ns_text(int(stamps[k - 1]))} s; stamps must increase{other}",
            path=where,
        )
    t = (stamps - stamps[0]) / 1e9  # exact integer differences, then seconds (correctly rounded)
    x = pos[:, :dim]
    bad = ~np.isfinite(x).all(axis=1) | (np.abs(x) > MAX_LENGTH).any(axis=1)
    if bool(bad.any()):
        k = int(np.argmax(bad))
        raise TrajectoryError(
            f"{shown}: message {k + 1}: position {x[k].tolist()} is not a finite length", path=where
        )
    theta = None
    if quat is not None and dim == 2:
        norm = np.linalg.norm(quat, axis=1)
        badq = ~np.isfinite(norm) | (norm < 1e-6)
        if bool(badq.any()):
            k = int(np.argmax(badq))
            raise TrajectoryError(
                f"{shown}: message {k + 1}: orientation {quat[k].tolist()} is not a rotation", path=where
            )
        qx, qy, qz, qw = (quat / norm[:, None]).T
        theta = np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return Trajectory(
        np.asarray(t, dtype=np.float64),
        np.ascontiguousarray(x),
        ("",) * n,
        theta=theta,
        origin=int(stamps[0]) / 1e9,
    )


def _ns_text(ns: int) -> str:
    sign = "-" if ns < 0 else ""
    s, r = divmod(abs(ns), 1_000_000_000)
    return f"{sign}{s}.{r:09d}"


def _read_poses(
    reader: Any, ros1: bool, topic: _Topic, opts: BagOptions, where: str
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64] | None, str]:
    """Stamps (ns), positions, orientations and the frame of a pose topic."""
    try:  # the first kilobyte of each message holds its pose, unless its frame names are very long
        return _read_poses_from(reader, ros1, topic, opts, where, 1024)
    except _Corrupt:
        return _read_poses_from(reader, ros1, topic, opts, where, 1 << 62)


def _read_poses_from(
    reader: Any, ros1: bool, topic: _Topic, opts: BagOptions, where: str, prefix: int
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64] | None, str]:
    layout = _Layout(ros1)
    stamps: list[NDArray[np.int64]] = []
    poss: list[NDArray[np.float64]] = []
    quats: list[NDArray[np.float64]] = []
    frame: bytes | None = None
    count = 0

    def span(raw: _Raw) -> int:  # the bytes the first message's pose needs
        probe = _Layout(ros1)
        probe.decode(raw, topic.msgtype, where, 0)
        return probe.span

    for raw in _batches(reader, ros1, [topic], prefix, span):
        if raw.starts.shape[0] == 0:
            continue
        poses = layout.decode(raw, topic.msgtype, where, count)
        if frame is None:
            frame = poses.frame
        if poses.frames is not None or poses.frame != frame:
            k = 0 if poses.frames is None else int(np.argmin(poses.frames))
            raise TrajectoryError(
                f"{topic.name}: the frame changes at message {count + k + 1}, from {_frame_text(frame)} "
                "(every pose of a log must be in one frame)",
                path=where,
            )
        stamps.append(poses.stamp if opts.stamp == "header" else poses.recv)
        poss.append(poses.pos)
        if poses.quat is not None:
            quats.append(poses.quat)
        count += raw.starts.shape[0]
    if not stamps:
        return np.empty(0, np.int64), np.empty((0, 3)), None, ""
    assert frame is not None
    return (
        np.concatenate(stamps),
        np.concatenate(poss),
        np.concatenate(quats) if quats else None,
        _frame_text(frame, quoted=False),
    )


def _frame_text(frame: bytes, quoted: bool = True) -> str:
    text = frame.decode("utf-8", "replace")
    return repr(text) if quoted else text


def _read_tf(
    reader: Any, ros1: bool, chosen: list[_Topic], opts: BagOptions, where: str
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64], str]:
    """The pose of CHILD in PARENT along a chain of transforms (PARENT -> ... -> CHILD) of /tf and /tf_static."""
    assert opts.tf is not None
    parent, child = (f.lstrip("/") for f in opts.tf)
    edges: dict[tuple[str, str], list[tuple[int, int, tuple[float, ...]]]] = {}
    static: set[tuple[str, str]] = set()
    count = 0
    for t in chosen:
        for raw in _batches(reader, ros1, [t]):
            for recv, stamp, p, c, vals in _tf_records(raw, ros1, where, count):
                key = (p.lstrip("/"), c.lstrip("/"))
                edges.setdefault(key, []).append((stamp if opts.stamp == "header" else recv, recv, vals))
                if t.name.endswith("_static"):
                    static.add(key)
            count += raw.starts.shape[0]
    chain = _chain(edges, parent, child)
    if chain is None:
        seen = listing(sorted(f"{a}->{b}" for a, b in edges), limit=20) or "none"
        raise TrajectoryError(
            f"--tf {parent}:{child}: no chain of transforms from {parent} down to {child} in "
            f"{', '.join(t.name for t in chosen)} (transforms: {seen})",
            path=where,
        )
    series: list[tuple[tuple[str, str], NDArray[np.int64] | None, NDArray[np.float64]]] = []
    for key in chain:
        rows = edges[key]
        values = np.asarray([r[2] for r in rows], dtype=np.float64)
        if key in static:
            series.append((key, None, values[-1:]))
        else:
            series.append((key, np.asarray([r[0] for r in rows], dtype=np.int64), values))
    dynamic = [(k, st, v) for k, st, v in series if st is not None]
    if not dynamic:
        raise TrajectoryError(
            f"--tf {parent}:{child}: every transform of the chain is static: a single pose, not a trajectory",
            path=where,
        )
    # the times of the chain: those of its most frequent moving link; the others are interpolated there
    main = max(dynamic, key=lambda s: 0 if s[1] is None else s[1].shape[0])
    at = main[1]
    assert at is not None
    keep = np.ones(at.shape[0], dtype=bool)
    for key, link_t, _ in dynamic:
        if link_t is main[1] or link_t is None:
            continue
        if not bool((np.diff(link_t) > 0).all()):
            raise TrajectoryError(f"/tf {key[0]}->{key[1]}: the stamps do not increase", path=where)
        keep &= (at >= link_t[0]) & (at <= link_t[-1])
    if not bool(keep.any()):
        raise TrajectoryError(
            f"--tf {parent}:{child}: the links of the chain ({' -> '.join([parent, *(k[1] for k in chain)])}) "
            "have no common time span",
            path=where,
        )
    at = at[keep]
    trans = np.zeros((at.shape[0], 3))
    rot = np.tile(np.array([0.0, 0.0, 0.0, 1.0]), (at.shape[0], 1))
    for _, stamps_of, values_of in series:
        if stamps_of is None:
            v = np.repeat(values_of, at.shape[0], axis=0)
        elif stamps_of is main[1]:
            v = values_of[keep]
        else:
            v = _interpolate(at, stamps_of, values_of)
        q = v[:, 3:] / np.linalg.norm(v[:, 3:], axis=1, keepdims=True)
        trans = trans + _rotate(rot, v[:, :3])
        rot = _qmul(rot, q)
    return at, trans, rot, parent


def _chain(edges: dict[tuple[str, str], Any], parent: str, child: str) -> list[tuple[str, str]] | None:
    """The edges from ``parent`` down to ``child`` (breadth first), or None."""
    down: dict[str, list[str]] = {}
    for a, b in edges:
        down.setdefault(a, []).append(b)
    prev: dict[str, str] = {parent: ""}
    queue = [parent]
    while queue:
        node = queue.pop(0)
        if node == child:
            path = []
            while node != parent:
                path.append((prev[node], node))
                node = prev[node]
            return path[::-1]
        for nxt in down.get(node, []):
            if nxt not in prev:
                prev[nxt] = node
                queue.append(nxt)
    return None


def bag_topic_summary(path: str | os.PathLike[str]) -> list[tuple[str, str, int]]:
    """``(topic, type, count)`` of every topic of a bag (to list them)."""
    p = Path(path)
    reader, _ = _open(p, str(path))
    try:
        return [(t.name, _short(t.msgtype), t.messages) for t in _topics(reader)]
    finally:
        reader.close()
