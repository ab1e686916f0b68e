"""Benchmark: the size of an install, bare and with every extra (docs/install.md).

Run: ``python benchmarks/bench_footprint.py``

Builds the wheel, installs it into two fresh virtual environments — ``mitlnav`` alone and
``mitlnav[all]`` — and prints what each adds to site-packages (the environment's own pip and
setuptools, there before the install, are not counted), with the largest packages.
"""

from __future__ import annotations

import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _size(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file() and not f.is_symlink())


def _site(venv: Path) -> Path:
    out = subprocess.run(
        [str(venv / "bin" / "python"), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    )
    return Path(out.stdout.strip())


def measure(wheel: Path, extra: str, tmp: Path) -> tuple[int, list[tuple[int, str]]]:
    venv = tmp / f"venv-{extra or 'bare'}"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    site = _site(venv)
    before = {p.name for p in site.iterdir()}
    target = f"{wheel}[{extra}]" if extra else str(wheel)
    subprocess.run([str(venv / "bin" / "pip"), "install", "-q", target], check=True)
    added = [p for p in site.iterdir() if p.name not in before]
    sizes = sorted(((_size(p) if p.is_dir() else p.stat().st_size), p.name) for p in added)
    return sum(s for s, _ in sizes), sizes[::-1][:8]


def main() -> None:
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        subprocess.run(
            [sys.executable, "-m", "build", "--wheel", "--outdir", str(tmp / "dist"), str(ROOT)],
            check=True,
            capture_output=True,
        )
        wheel = next((tmp / "dist").glob("mitlnav-*.whl"))
        print(f"python {sysconfig.get_python_version()}, {wheel.name}")
        print("| install | site-packages added | largest |")
        print("| --- | ---: | --- |")
        for extra in ("", "all"):
            total, top = measure(wheel, extra, tmp)
            largest = ", ".join(f"{name} {size / 1e6:.0f}" for size, name in top)
            print(
                f"| `pip install {'mitlnav[all]' if extra else 'mitlnav'}` | {total / 1e6:.0f} MB | {largest} |"
            )


if __name__ == "__main__":
    main()
