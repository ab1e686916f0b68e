"""Safe file input and output: capped reading, outputs checked against inputs, atomic writing.

Responsibility: the one place that touches the file system for the user's files. Three services:

* **capped reading** — :func:`read_text` / :func:`read_bytes` read at most ``limit + 1`` bytes, so
  ``/dev/zero`` or a 100 MB comment fails at once with the limit's name and how to raise it
  (environment variable ``MITLNAV_MAX_<KIND>_BYTES``); a UTF-8 byte-order mark is dropped; a FIFO
  without a writer reads as empty instead of blocking;
* **output checks** — :func:`check_outputs` refuses, before anything is computed or written, an
  output that *is* one of the inputs (the same file: ``os.path.samefile``, so hard links and
  symlinks count), that is another output, that exists without ``force``, that is a directory, a
  dangling symlink, or lies in a folder that does not exist;
* **atomic writing** — a :class:`Staging` writes every output to a temporary file in the target's
  folder and renames them all into place only when every write succeeded, so a failure (a full
  disk, the file-size limit, an exception while drawing) leaves nothing behind.

Every problem is a :class:`~mitlnav.errors.FileError` that names the path (exit code 2).
"""

from __future__ import annotations

import os
import re
import stat
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import IO

from mitlnav.errors import FileError

__all__ = [
    "strict_float",
    "Limit",
    "SPEC_LIMIT",
    "WORLD_LIMIT",
    "TRAJECTORY_LIMIT",
    "read_bytes",
    "read_text",
    "same_file",
    "check_outputs",
    "Staging",
    "write_text",
]

_MIB = 1 << 20
_DECIMAL = re.compile(
    r"\s*[-+]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?|inf|infinity|nan)\s*\Z", re.IGNORECASE
)


def strict_float(text: str) -> float:
    """A decimal number as written in a data file: ``-1.5``, ``2e-3``, ``.5`` (surrounding blanks allowed).

    Stricter than :class:`float`: no ``5_0`` digit groups, no hexadecimal, no other Unicode digits. The
    words ``inf`` and ``nan`` are read (so that the caller can say "not finite"), and a number too large
    for a float (``1e999``) is infinite: callers check :func:`math.isfinite`.

    Raises
    ------
    ValueError
        When ``text`` is not such a number.
    """
    if len(text) > 400 or not _DECIMAL.match(text):
        raise ValueError(f"not a decimal number: {text!r}")
    return float(text)


_CHUNK = 1 << 16


@dataclass(frozen=True, slots=True)
class Limit:
    """A cap on the size of one kind of input file, raisable through ``MITLNAV_MAX_<KIND>_BYTES``."""

    kind: str
    default_bytes: int

    @property
    def variable(self) -> str:
        """The environment variable that overrides the default."""
        return f"MITLNAV_MAX_{self.kind.upper()}_BYTES"

    @property
    def bytes(self) -> int:
        """The cap in effect: the environment variable's value when it is a positive integer, else the default."""
        raw = os.environ.get(self.variable, "").strip()
        if raw.isdigit() and int(raw) > 0:
            return int(raw)
        return self.default_bytes


#: A spec: 50 000 conjuncts take under 1 MiB.
SPEC_LIMIT = Limit("spec", 8 * _MIB)
#: A world file: 10⁴ obstacles take about 1 MiB.
WORLD_LIMIT = Limit("world", 16 * _MIB)
#: A trajectory CSV: a million samples of a 3-D run take about 80 MiB.
TRAJECTORY_LIMIT = Limit("trajectory", 256 * _MIB)


def _size_text(n: int) -> str:
    if n >= _MIB and n % _MIB == 0:
        return f"{n // _MIB} MiB"
    return f"{n} bytes"


def read_bytes(path: str | os.PathLike[str], limit: Limit, *, what: str | None = None) -> bytes:
    """Read the whole file at ``path``, at most ``limit`` bytes (reads ``limit + 1`` to tell).

    Raises
    ------
    FileError
        When the file is missing, a directory, unreadable, or larger than the limit (the message names
        the limit and the environment variable that raises it).
    """
    shown = str(path)
    what = what or f"{limit.kind} file"
    cap = limit.bytes
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise FileError(f"no such {what}", path=shown) from None
    except IsADirectoryError:
        raise FileError(f"is a directory, not a {what}", path=shown) from None
    except OSError as e:
        raise FileError(f"cannot read the {what}: {e.strerror or e}", path=shown) from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise FileError(f"is a directory, not a {what}", path=shown)
        if hasattr(os, "set_blocking"):  # O_NONBLOCK only served to open a FIFO without a writer
            os.set_blocking(fd, True)
        chunks: list[bytes] = []
        total = 0
        # a regular file is read in one piece of its size (+1 byte, to see it grow), so the bytes are
        # not held twice (chunks and their join); a pipe or a device in chunks
        step = st.st_size + 1 if stat.S_ISREG(st.st_mode) else _CHUNK
        while total <= cap:
            chunk = os.read(fd, min(step, cap + 1 - total))
            step = _CHUNK
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
    except IsADirectoryError:
        raise FileError(f"is a directory, not a {what}", path=shown) from None
    except OSError as e:
        raise FileError(f"cannot read the {what}: {e.strerror or e}", path=shown) from None
    finally:
        os.close(fd)
    if total > cap:
        raise FileError(
            f"the {what} is larger than the limit of {_size_text(cap)} "
            f"(set the environment variable {limit.variable} to a larger number of bytes to raise it)",
            path=shown,
        )
    return chunks[0] if len(chunks) == 1 else b"".join(chunks)


def read_text(path: str | os.PathLike[str], limit: Limit, *, what: str | None = None) -> str:
    """Read a UTF-8 text file (a leading byte-order mark is dropped), capped like :func:`read_bytes`."""
    data = read_bytes(path, limit, what=what)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise FileError(
            f"not UTF-8 text: byte 0x{data[e.start]:02x} at line {line} cannot be decoded",
            path=str(path),
        ) from None


def same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    """Whether ``a`` and ``b`` are the same file: one inode when both exist, else the same resolved path."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        pass
    try:
        return os.path.realpath(a) == os.path.realpath(b)
    except (OSError, ValueError):
        return False


def check_outputs(
    outputs: Sequence[Path],
    inputs: Iterable[Path],
    *,
    force: bool,
) -> None:
    """Refuse any output that would overwrite an input, another output, or an existing file without ``force``.

    ``inputs`` are every file the command reads (the world, the spec it names, a trajectory);
    ``outputs`` every file it will write (including derived ones such as a plot's ``-distance`` twin).

    Raises
    ------
    FileError
        Naming the output and the reason; nothing has been written.
    """
    ins = [Path(p) for p in inputs]
    for i, out in enumerate(outputs):
        shown = str(out)
        for other in outputs[:i]:
            if same_file(out, other):
                raise FileError(
                    f"is given for two outputs (also as {other}); give each its own file", path=shown
                )
        for src in ins:
            if same_file(out, src):
                raise FileError(
                    f"refusing to overwrite an input file ({src}); choose another output file", path=shown
                )
        if os.path.islink(out) and not os.path.exists(out):
            raise FileError("is a dangling symbolic link; refusing to write through it", path=shown)
        if out.is_dir():
            raise FileError("is a directory", path=shown)
        if os.path.lexists(out):
            if not force:
                raise FileError("file exists; pass --force to overwrite it", path=shown)
            if not out.is_file():
                raise FileError("exists and is not a regular file; refusing to replace it", path=shown)
        parent = out.parent
        if not parent.exists():
            raise FileError(f"folder {parent} does not exist", path=shown)
        if not parent.is_dir():
            raise FileError(f"{parent} is not a folder", path=shown)


def _default_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


class Staging:
    """Outputs written to temporary files in their folders and renamed into place together.

    Use as a context manager: :meth:`temp` gives the file to write for a target; when the block ends
    without an exception every temporary file is renamed onto its target, else every one is removed.
    An :class:`OSError` while writing becomes a :class:`FileError` naming the *target*.

    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with Staging() as st:
    ...     _ = st.temp(d / "a.txt").write_text("hello")
    >>> (d / "a.txt").read_text()
    'hello'
    """

    def __init__(self) -> None:
        self._staged: list[tuple[Path, Path]] = []

    def temp(self, target: Path) -> Path:
        """A fresh temporary file in ``target``'s folder, renamed to ``target`` on success."""
        target = Path(target)
        folder = target.parent
        import tempfile  # only when an output is written

        try:
            fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=folder)
        except OSError as e:
            raise FileError(f"cannot write: {e.strerror or e}", path=str(target)) from None
        os.close(fd)
        tmp = Path(name)
        self._staged.append((tmp, target))
        return tmp

    def target_of(self, p: str | os.PathLike[str] | None) -> str | None:
        """The target a temporary file stands for (to name it in errors)."""
        if p is None:
            return None
        for tmp, target in self._staged:
            if os.fspath(p) == os.fspath(tmp):
                return str(target)
        return None

    def discard(self) -> None:
        """Remove every temporary file (nothing is renamed)."""
        for tmp, _ in self._staged:
            try:
                tmp.unlink()
            except OSError:
                pass
        self._staged.clear()

    def commit(self) -> None:
        """Rename every temporary file onto its target (with the permissions a new file would get)."""
        mode = _default_mode()
        try:
            for tmp, target in self._staged:
                try:
                    os.chmod(tmp, mode)
                    os.replace(tmp, target)
                except OSError as e:
                    raise FileError(f"cannot write: {e.strerror or e}", path=str(target)) from None
        finally:
            self.discard()

    def __enter__(self) -> Staging:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc is None:
            self.commit()
            return
        staged = list(self._staged)
        self.discard()
        if isinstance(exc, OSError) and not isinstance(exc, FileError):
            target = self.target_from(exc, staged)
            raise FileError(f"cannot write: {exc.strerror or exc}", path=target) from None

    @staticmethod
    def target_from(exc: OSError, staged: list[tuple[Path, Path]]) -> str:
        """The target named by an OSError about one of the temporary files (else the first target)."""
        for tmp, target in staged:
            if exc.filename is not None and os.fspath(exc.filename) == os.fspath(tmp):
                return str(target)
        return str(staged[-1][1]) if staged else str(exc.filename or "<output>")


@contextmanager
def staged(target: Path) -> Iterator[IO[str]]:
    """Open a text file that becomes ``target`` when the block ends without an exception (else nothing)."""
    with Staging() as st:
        tmp = st.temp(target)
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            yield fh


def write_text(target: Path, text: str) -> None:
    """Write ``text`` to ``target`` atomically (a temporary file renamed into place)."""
    with staged(target) as fh:
        fh.write(text)
