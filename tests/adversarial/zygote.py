"""Run ``mitlnav`` command lines in forked children, bounded in time and memory (tests only).

A *zygote* process imports mitlnav and its heavy libraries once, then forks one child per request.
The child changes to the case's folder, sets its limits (address space, file size, CPU time), points
stdout and stderr to files, and calls the CLI's ``main`` as the ``mitlnav`` script would. An exception
that escapes ``main`` prints its traceback on stderr, as the interpreter would, and exits 70. The
parent waits with a wall-clock timeout, kills the child when it runs over and reports the exit code,
both streams, the wall time and the child's peak resident memory (``ru_maxrss``).

Protocol: one JSON object per line on stdin (``argv``, ``cwd``, ``timeout`` in wall seconds, ``cpu`` in
CPU seconds, optional ``env``, ``fsize`` and ``stdin``, a file to read as standard input, else /dev/null), one JSON object per line on stdout in the same order (with
``cpu``, the child's user + system time). Run as ``python zygote.py``.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import sys
import time
import traceback
from typing import Any

#: The address-space cap of a child on top of what the zygote already maps (numpy, scipy, matplotlib).
EXTRA_ADDRESS_SPACE = 2 << 30


def _preload() -> None:
    import matplotlib.backends.backend_agg  # noqa: F401
    import matplotlib.figure  # noqa: F401
    import scipy.integrate  # noqa: F401

    import mitlnav.api  # noqa: F401
    import mitlnav.check.verdict  # noqa: F401
    import mitlnav.cli  # noqa: F401
    import mitlnav.control.simulate  # noqa: F401
    import mitlnav.io.export  # noqa: F401
    import mitlnav.io.plot  # noqa: F401
    import mitlnav.io.trajio  # noqa: F401


def _vm_bytes() -> int:
    try:
        with open("/proc/self/statm", encoding="ascii") as fh:
            return int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        return 0


def _child(req: dict[str, Any], out_path: str, err_path: str) -> None:
    os.chdir(req["cwd"])
    for k, v in req.get("env", {}).items():
        os.environ[k] = v
    in_fd = os.open(req.get("stdin") or os.devnull, os.O_RDONLY)  # never the zygote's request pipe
    os.dup2(in_fd, 0)
    sys.stdin = open(0, encoding="utf-8", errors="strict", closefd=False)  # noqa: SIM115
    out_fd = os.open(out_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    err_fd = os.open(err_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    os.dup2(out_fd, 1)
    os.dup2(err_fd, 2)
    base = _vm_bytes()
    if base:
        cap = base + EXTRA_ADDRESS_SPACE
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    cpu = int(req["cpu"]) + 5
    resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 5))
    if req.get("fsize") is not None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (int(req["fsize"]), int(req["fsize"])))
    code = 0
    try:
        from mitlnav.cli import main

        main(args=list(req["argv"]), prog_name="mitlnav", standalone_mode=True)
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    except BaseException:  # noqa: BLE001 - what the interpreter would print
        traceback.print_exc()
        code = 70
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    finally:
        os._exit(code)


def _serve_one(req: dict[str, Any], scratch: str, k: int) -> dict[str, Any]:
    out_path = os.path.join(scratch, f"{k}.out")
    err_path = os.path.join(scratch, f"{k}.err")
    started = time.monotonic()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        try:
            _child(req, out_path, err_path)
        finally:
            os._exit(71)
    deadline = started + float(req["timeout"])
    timed_out = False
    while True:
        wpid, status, usage = os.wait4(pid, os.WNOHANG)
        if wpid:
            break
        if time.monotonic() > deadline:
            timed_out = True
            os.kill(pid, signal.SIGKILL)
            _, status, usage = os.wait4(pid, 0)
            break
        time.sleep(0.005)
    seconds = time.monotonic() - started
    code = os.waitstatus_to_exitcode(status)

    def slurp(p: str) -> str:
        try:
            with open(p, "rb") as fh:
                data = fh.read(200_000)
            os.unlink(p)
        except OSError:
            return ""
        return data.decode("utf-8", "replace")

    return {
        "code": code,
        "timed_out": timed_out,
        "seconds": seconds,
        "cpu": usage.ru_utime + usage.ru_stime,
        "maxrss": usage.ru_maxrss * 1024,
        "stdout": slurp(out_path),
        "stderr": slurp(err_path),
    }


def serve() -> None:
    """Answer requests from stdin until it closes."""
    import tempfile

    os.environ.setdefault("MPLBACKEND", "Agg")
    _preload()
    scratch = tempfile.mkdtemp(prefix="mitlnav-zygote-")
    sys.stdout.write(json.dumps({"ready": True}) + "\n")
    sys.stdout.flush()
    for k, line in enumerate(sys.stdin):
        req = json.loads(line)
        resp = _serve_one(req, scratch, k)
        sys.stdout.write(json.dumps(resp) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    serve()
