"""The adversarial corpus (``corpus.py``) run against the CLI, each case bounded in time and memory.

Universal rules for every case: exit code 0, 1 or 2; no ``Traceback`` on stderr; exit 2 comes with an
``error:`` line; under 20 s wall time and 1 GB peak resident memory; every input file byte for byte
unchanged; no temporary ``.part`` file left behind. The cases run in forked children of two zygote
processes (``zygote.py``) that have imported mitlnav once, two at a time; the time bound is on CPU
seconds (a loaded machine stretches wall time), with a wall-clock timeout to catch hangs.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import pytest

from adversarial.corpus import Case, selected

#: ``MITLNAV_ADVERSARIAL=full`` runs every case (CI does); the default run takes the numbered reports and a sample.
FULL = os.environ.get("MITLNAV_ADVERSARIAL", "") == "full"
CASES = selected(FULL)

ZYGOTE = Path(__file__).with_name("zygote.py")
MEMORY_LIMIT = 1 << 30
WORKERS = 2


class _Zygote:
    def __init__(self) -> None:
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
        self.proc = subprocess.Popen(
            [sys.executable, str(ZYGOTE)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        )
        assert self.proc.stdout is not None
        ready = json.loads(self.proc.stdout.readline())
        assert ready == {"ready": True}
        self.lock = threading.Lock()

    def run(self, req: dict[str, Any]) -> dict[str, Any]:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        with self.lock:
            self.proc.stdin.write(json.dumps(req) + "\n")
            self.proc.stdin.flush()
            return json.loads(self.proc.stdout.readline())  # type: ignore[no-any-return]

    def close(self) -> None:
        if self.proc.stdin:
            self.proc.stdin.close()
        self.proc.wait(timeout=30)


def _snapshot(folder: Path) -> dict[str, str]:
    """Every entry under ``folder``: a content hash for files, the target for links, ``dir`` for folders."""
    out: dict[str, str] = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            p = Path(root, name)
            rel = str(p.relative_to(folder))
            if p.is_symlink():
                out[rel] = "link:" + os.readlink(p)
            elif p.is_dir():
                out[rel] = "dir"
            elif not p.is_file():  # a FIFO or a socket: opening it to hash it would wait for a writer
                out[rel] = "special"
            else:
                h = hashlib.sha256()
                with open(p, "rb") as fh:
                    for block in iter(lambda fh=fh: fh.read(1 << 20), b""):
                        h.update(block)
                out[rel] = h.hexdigest()
    return out


def _prepare(case: Case, folder: Path) -> dict[str, str]:
    for name, content in case.files.items():
        target = folder / name
        if callable(content):
            content(target)
        else:
            target.write_bytes(content)
    if case.setup is not None:
        case.setup(folder)
    return _snapshot(folder)


@pytest.fixture(scope="module")
def results(
    tmp_path_factory: pytest.TempPathFactory,
) -> dict[str, tuple[dict[str, Any], Path, dict[str, str]]]:
    zygotes = [_Zygote() for _ in range(WORKERS)]
    base = tmp_path_factory.mktemp("adversarial")
    out: dict[str, tuple[dict[str, Any], Path, dict[str, str]]] = {}

    def one(k_case: tuple[int, Case]) -> None:
        k, case = k_case
        folder = base / case.name
        folder.mkdir()
        before = _prepare(case, folder)
        req = {
            "argv": list(case.argv),
            "cwd": str(folder),
            "timeout": case.timeout,
            "cpu": case.cpu,
            "env": case.env,
        }
        if case.fsize is not None:
            req["fsize"] = case.fsize
        if case.stdin is not None:
            req["stdin"] = case.stdin if case.stdin.startswith("/") else str(folder / case.stdin)
        out[case.name] = (zygotes[k % WORKERS].run(req), folder, before)
        for name in ("ro",):  # let pytest clean up read-only folders
            if (folder / name).is_dir():
                (folder / name).chmod(0o700)

    try:
        with ThreadPoolExecutor(WORKERS) as pool:
            list(pool.map(one, enumerate(CASES)))
    finally:
        for z in zygotes:
            z.close()
    return out


def test_the_corpus_is_big_enough() -> None:
    assert len(selected(full=True)) >= 250 and len(CASES) >= 100


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_case(case: Case, results: dict[str, tuple[dict[str, Any], Path, dict[str, str]]]) -> None:
    r, folder, before = results[case.name]
    shown = (
        f"exit {r['code']} after {r['seconds']:.1f} s ({r['cpu']:.1f} s CPU), {r['maxrss'] / 2**20:.0f} MiB\n"
        f"stderr: {r['stderr'][-3000:]}"
    )
    assert not r["timed_out"], f"no answer within {case.timeout:g} s\n{shown}"
    assert r["cpu"] < case.cpu, shown
    assert r["code"] in (0, 1, 2), shown
    assert "Traceback" not in r["stderr"], shown
    assert "Warning" not in r["stderr"], shown  # numpy / Python warnings must not leak
    if r["code"] == 2:
        assert any(line.startswith("error: ") for line in r["stderr"].splitlines()), shown
    assert r["maxrss"] < MEMORY_LIMIT, shown
    if case.code is not None:
        assert r["code"] == case.code, shown
    if case.err is not None:
        assert case.err in r["stderr"], shown
    after = _snapshot(folder)
    for name, digest in before.items():
        if name not in case.outputs:
            assert after.get(name) == digest, f"input {name} changed or vanished\n{shown}"
    assert not [n for n in after if n.endswith(".part")], (
        f"temporary files left behind: {sorted(after)}\n{shown}"
    )
    for name in case.absent:
        assert name not in after or name in before, f"{name} was written\n{shown}"
