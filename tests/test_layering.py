"""One third-party owner per library (STYLE.md §3.1): imports stay in their modules."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "mitlnav"
OWNERS = {
    "lark": {"parser"},
    "click": {"cli"},
    "scipy": {"simulate"},
    "yaml": {"world"},
    "matplotlib": {"plot"},
    "networkx": {"schedule", "automaton", "export"},
}


def imported_roots(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    roots: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            roots.add(node.module.split(".")[0])
    return roots


@pytest.mark.parametrize("path", sorted(PKG.glob("*.py")), ids=lambda p: p.stem)
def test_third_party_imports_stay_in_their_module(path):
    roots = imported_roots(path)
    for lib, owners in OWNERS.items():
        if lib in roots:
            assert path.stem in owners, f"{path.name} imports {lib}"


def test_cli_start_up_does_not_import_the_heavy_libraries():
    import subprocess
    import sys

    code = (
        "import sys, mitlnav.cli; "
        "heavy = [m for m in ('scipy', 'matplotlib', 'networkx', 'lark') if m in sys.modules]; "
        "print(','.join(heavy))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == ""
