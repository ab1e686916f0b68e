"""Logs that are still being written: standard input, or a file followed as it grows (``tail -f``).

Responsibility: bytes in, decoded samples out, block by block, for the online monitor
(:mod:`mitlnav.check.online`). The first non-blank line is the header; every later block of whole
lines is decoded by :class:`~mitlnav.io.trajio.LogStream` (the same reader, checks and line numbers as
``check``'s). A block comes with a flag that says whether the input is idle (nothing more to read at
once): the monitor then processes what it has, so a live robot's samples are checked as they come.
A line longer than :data:`LINE_LIMIT` bytes is an error (``/dev/zero`` is not a log).
"""

from __future__ import annotations

import os
import select
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from mitlnav.errors import TrajectoryError
from mitlnav.io.trajio import Columns, LogStream
from mitlnav.world.model import World

__all__ = ["follow_lines", "LINE_LIMIT"]

LINE_LIMIT = 1 << 20
_CHUNK = 1 << 20
_POLL = 0.05

Block = tuple[NDArray[np.float64], NDArray[np.float64], tuple[str, ...], bool]


def _reader(fd: int) -> Callable[[int], bytes]:
    def read(n: int) -> bytes:
        try:
            return os.read(fd, n)
        except BlockingIOError:  # a FIFO opened without blocking whose writer has nothing yet
            return b""
        except OSError as e:
            raise TrajectoryError(f"cannot read the log: {e.strerror or e}") from None

    return read


def _ready(fd: int) -> bool:
    """Whether more bytes can be read at once (always true for a regular file)."""
    try:
        r, _, _ = select.select([fd], [], [], 0)
    except (OSError, ValueError):  # pragma: no cover - a descriptor select cannot watch
        return True
    return bool(r)


def follow_lines(
    path: Path | None,
    columns: Columns,
    world: World | None,
    where: str,
    idle: float | None = None,
    on_header: Callable[[LogStream], None] | None = None,
) -> Iterator[Block]:
    """Decoded samples ``(t, x, modes, idle)`` of standard input (``path`` None) or of a growing file.

    Standard input ends at its end of file; a followed file ends after ``idle`` seconds without new
    bytes (never, when ``idle`` is None: interrupt it). ``on_header`` is called with the stream once
    the header is read (before any sample).
    """
    fd = -1
    read: Callable[[int], bytes]
    if path is None:
        try:
            fd = sys.stdin.fileno()
        except (AttributeError, OSError, ValueError):  # a stream without a descriptor (an embedding, a test)
            buffer = sys.stdin.buffer
            read = getattr(buffer, "read1", buffer.read)
        else:
            read = _reader(fd)
    else:
        try:  # without blocking: opening a FIFO that has no writer yet would wait for one forever
            fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        except OSError as e:
            raise TrajectoryError(f"cannot read the log: {e.strerror or e}", path=where) from None
        read = _reader(fd)
    stream: LogStream | None = None
    pending = b""
    line = 1  # the line number of pending's first line
    quiet = 0.0
    try:
        while True:
            data = read(_CHUNK)
            if not data:
                if path is None:
                    break
                if stream is not None:
                    yield np.empty(0), np.empty((0, stream.dimension)), (), True
                if idle is not None and quiet >= idle:
                    break
                time.sleep(_POLL)
                quiet += _POLL
                continue
            quiet = 0.0
            pending += data
            cut = pending.rfind(b"\n")
            if cut < 0:
                if len(pending) > LINE_LIMIT:
                    raise TrajectoryError(
                        f"a line longer than {LINE_LIMIT} bytes: not a log", path=where, line=line
                    )
                continue
            lines, pending = pending[: cut + 1], pending[cut + 1 :]
            if stream is None:
                stream, lines, line = _header(lines, columns, world, where, line)
                if stream is None:
                    continue
                if on_header is not None:
                    on_header(stream)
            line += lines.count(b"\n")
            t, x, modes = stream.decode(lines)
            yield t, x, modes, fd >= 0 and not _ready(fd)
        if pending.strip():
            if stream is None:
                stream, pending, line = _header(pending + b"\n", columns, world, where, line)
                if stream is not None and on_header is not None:
                    on_header(stream)
            if stream is not None and pending.strip():
                t, x, modes = stream.decode(pending)
                yield t, x, modes, True
        if stream is None:
            raise TrajectoryError(
                "empty input: expected a header 't,x1,...,xn[,mode]' and samples", path=where
            )
    finally:
        if path is not None:
            os.close(fd)


def _header(
    lines: bytes, columns: Columns, world: World | None, where: str, line: int
) -> tuple[LogStream | None, bytes, int]:
    """The stream of the first non-blank line of ``lines`` (None while there is none) and the rest."""
    pos = 0
    if lines.startswith(b"\xef\xbb\xbf"):
        pos = 3
    while pos < len(lines):
        end = lines.find(b"\n", pos) + 1
        if end == 0:
            end = len(lines)
        row = lines[pos:end]
        if row.strip(b" \t\r\n,"):
            try:
                text = row.decode("utf-8")
            except UnicodeDecodeError:
                raise TrajectoryError("the header is not UTF-8 text", path=where, line=line) from None
            return LogStream(text, columns, world, where, line), lines[end:], line + 1
        pos, line = end, line + 1
    return None, b"", line
