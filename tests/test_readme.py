"""The README's, the tutorial's and the home page's commands run as shown (docs/tutorial.md says so).

Each ``sh`` block of README.md, docs/tutorial.md and docs/index.md is split into commands (a ``<<'X'`` here-document
stays with its command) and each is run with bash in a copy of ``specs/`` and ``tests/data/``, with
this environment's ``mitlnav`` first on the PATH; a command must exit 0, or the code its comment
names (``# exits 1: …``). The set-up and test commands
(``python3 -m venv …``, ``pip install``, ``pytest``) are not run here: ``.ci/run`` runs them, and the
test checks that it runs exactly those. Each ``text`` block that starts with ``$ COMMAND`` is run too,
and every line it shows (``…`` marks what is left out) must be in the command's output, in order.
The README's Python block is executed.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", ROOT / "docs" / "tutorial.md", ROOT / "docs" / "index.md"]
BIN = Path(sys.executable).parent
#: Commands that set up the environment or run this suite: .ci/run runs them, not this test.
SET_UP = ("python3 -m venv", ".venv/bin/pip", "pip install", ".venv/bin/python -m pytest", "source ")


def _blocks(page: Path, lang: str) -> list[str]:
    return re.findall(rf"^```{lang}\n(.*?)^```", page.read_text(encoding="utf-8"), flags=re.M | re.S)


def _commands(block: str) -> list[str]:
    """The commands of a shell block: comments dropped, continuation lines and here-documents joined."""
    out: list[str] = []
    lines = iter(block.splitlines())
    for line in lines:
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cmd = line
        while cmd.endswith("\\"):
            cmd = cmd[:-1] + next(lines)
        here = re.search(r"<<'(\w+)'", cmd)
        if here:
            body = []
            for more in lines:
                body.append(more)
                if more == here[1]:
                    break
            cmd = "\n".join([cmd, *body])
        out.append(cmd)
    return out


def _parts(cmd: str) -> list[str]:
    return [p.strip() for p in cmd.split(" && ")]


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("readme")
    shutil.copytree(ROOT / "specs", d / "specs")
    shutil.copytree(ROOT / "tests" / "data", d / "tests" / "data")
    shutil.copytree(ROOT / "docs", d / "docs", ignore=shutil.ignore_patterns("*.md"))
    (d / ".venv").mkdir()
    (d / ".venv" / "bin").symlink_to(BIN)  # .venv/bin/mitlnav is this environment's
    return d


def _run(cmd: str, cwd: Path, *, merged: bool = False) -> subprocess.CompletedProcess[str]:
    """Run ``cmd`` with bash in ``cwd``; ``merged``: stderr into stdout, unbuffered, in the order printed."""
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}", "PYTHONUNBUFFERED": "1"}
    return subprocess.run(
        ["bash", "-c", cmd],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT if merged else subprocess.PIPE,
        text=True,
        timeout=600,
    )


SHELL = [(p.name, i, c) for p in PAGES for b in _blocks(p, "sh") for i, c in enumerate(_commands(b))]


@pytest.mark.parametrize("page,i,cmd", SHELL, ids=[f"{p}-{i}" for p, i, _ in SHELL])
def test_shell_commands_run(page, i, cmd, workdir):
    parts = [p for p in _parts(cmd) if not p.startswith(SET_UP)]
    if not parts:
        return
    expected = re.search(r"#\s*exits? (\d)", cmd)  # a command shown failing on purpose says so
    result = _run(" && ".join(parts), workdir)
    assert result.returncode == (int(expected[1]) if expected else 0), (
        f"{cmd}\n{result.stdout[-2000:]}\n{result.stderr[-2000:]}"
    )


def test_the_set_up_commands_are_what_ci_runs():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    for page in PAGES:
        for block in _blocks(page, "sh"):
            for cmd in _commands(block):
                for part in _parts(cmd):
                    if part.startswith(("python3 -m venv", ".venv/bin/pip")):
                        assert part.replace(" -q", "") in ci.replace(" -q", ""), part
                    if part.startswith(".venv/bin/python -m pytest"):
                        assert part in ci, part


TRANSCRIPTS = [(p.name, b.splitlines()) for p in PAGES for b in _blocks(p, "text") if b.startswith("$ ")]


@pytest.mark.parametrize("page,lines", TRANSCRIPTS, ids=[f"{p}-{ls[0][2:30]}" for p, ls in TRANSCRIPTS])
def test_transcripts_show_what_the_command_prints(page, lines, workdir):
    cmd = lines[0][2:].split("  #")[0]
    result = _run(cmd, workdir, merged=True)
    assert result.returncode in (0, 1), result.stdout
    shown = result.stdout
    at = 0
    for line in lines[1:]:
        for piece in (s.strip() for s in line.split("…")):
            if not piece:
                continue
            found = shown.find(piece, at)
            assert found >= 0, f"{cmd}: {piece!r} not in the output (after position {at}):\n{shown}"
            at = found + len(piece)


def test_readme_python_runs(workdir, monkeypatch):
    monkeypatch.chdir(workdir)
    for block in _blocks(ROOT / "README.md", "python"):
        exec(compile(block, "README.md", "exec"), {})  # noqa: S102 - the README's own example


def test_readme_is_a_landing_page():
    assert len((ROOT / "README.md").read_text(encoding="utf-8").splitlines()) <= 200
