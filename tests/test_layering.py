"""The package's import graph: stages as subpackages, imports only downwards, one owner per library."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "mitlnav"

#: Stage order, lowest first. A module may import only from its own stage or from stages below it.
#: ``source``, ``errors`` and ``trajectory`` are the shared base values; ``api`` and ``cli`` sit on top.
RANK = {
    "__init__": 8,  # the package's face: it re-exports (lazily) the executor, as the API does
    "source": 0,
    "errors": 0,
    "files": 0,
    "frozen": 0,
    "trajectory": 0,
    "labels": 0,
    "extras": 0,
    "mitl": 1,
    "world": 2,
    "plan": 3,
    "control": 4,
    "check": 5,
    "io": 6,
    "sweep": 7,
    "api": 8,
    "cli": 9,
}

#: Third-party libraries and the modules (dotted, under mitlnav) allowed to import them.
OWNERS = {
    "lark": {"mitl.parser"},
    "click": {"cli"},
    "scipy": {"control.simulate"},
    "yaml": {"world.loader"},
    "matplotlib": {"io.plot", "io.sweepmap"},
    "distributed": {"sweep"},
    "tqdm": {"cli"},
    "numba": {"control.kernels"},
    "networkx": {"plan.schedule", "plan.automaton"},
    "pyarrow": {"io.trajio", "sweep"},
}

MODULES = sorted(p for p in PKG.rglob("*.py"))


def _dotted(path: Path) -> str:
    return ".".join(path.relative_to(PKG).with_suffix("").parts)


def _stage(dotted: str) -> str:
    return dotted.split(".")[0]


def imported(path: Path) -> set[str]:
    """Every module name an ``import`` or ``from … import`` statement of ``path`` names (absolute)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            if node.module == "mitlnav":
                names.update(f"mitlnav.{a.name}" for a in node.names if not a.name.startswith("__"))
    return names


@pytest.mark.parametrize("path", MODULES, ids=_dotted)
def test_third_party_imports_stay_in_their_module(path):
    roots = {n.split(".")[0] for n in imported(path)}
    for lib, owners in OWNERS.items():
        if lib in roots:
            assert _dotted(path) in owners, f"{_dotted(path)} imports {lib}"


def test_every_owner_imports_its_library():
    """No stale owner: a module listed for a library imports it (else the entry goes)."""
    for lib, owners in OWNERS.items():
        for owner in owners:
            path = PKG.joinpath(*owner.split(".")).with_suffix(".py")
            assert lib in {n.split(".")[0] for n in imported(path)}, (
                f"{owner} is listed for {lib} but does not import it"
            )


def test_every_module_belongs_to_a_stage():
    for path in MODULES:
        assert _stage(_dotted(path)) in RANK, f"{_dotted(path)} is in no stage of {sorted(RANK)}"


@pytest.mark.parametrize("path", MODULES, ids=_dotted)
def test_imports_run_only_downwards(path):
    me = _stage(_dotted(path))
    for name in imported(path):
        if not name.startswith("mitlnav.") or name == "mitlnav":
            continue
        other = name.split(".")[1]
        assert other in RANK, f"{_dotted(path)} imports unknown mitlnav.{other}"
        assert RANK[other] <= RANK[me], (
            f"{_dotted(path)} (stage {me}) imports mitlnav.{other}, a later stage: imports must run downwards"
        )


def _module_of(name: str) -> str | None:
    """The module of the package a dotted import name refers to (``mitlnav.a.b`` or its package ``a``)."""
    if not name.startswith("mitlnav.") or name == "mitlnav":
        return None
    parts = name.split(".")[1:]
    while parts:
        dotted = ".".join(parts)
        if PKG.joinpath(*parts).with_suffix(".py").is_file():
            return dotted
        if PKG.joinpath(*parts, "__init__.py").is_file():
            return f"{dotted}.__init__"
        parts = parts[:-1]
    return None


def test_no_circle_of_imports():
    """No module reaches itself through imports, lazy and ``TYPE_CHECKING`` imports included: each of
    them is an edge, so a circle would mean two modules that cannot be read (or tested) apart."""
    graph: dict[str, set[str]] = {}
    for path in MODULES:
        me = _dotted(path)
        graph[me] = {m for m in map(_module_of, imported(path)) if m is not None and m != me}
    state: dict[str, int] = {}  # 1: on the current path, 2: finished
    path_now: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        path_now.append(node)
        for nxt in sorted(graph.get(node, set())):
            if state.get(nxt) == 1:
                circle = path_now[path_now.index(nxt) :] + [nxt]
                raise AssertionError("a circle of imports: " + " -> ".join(circle))
            if nxt not in state:
                visit(nxt)
        path_now.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node)


def test_public_modules_expose_only_their_all():
    """``dir()`` of a public module lists what it exports, not the names it uses (``math``, ``Any``)."""
    import importlib

    for name in PUBLIC:
        module = importlib.import_module(name)
        assert sorted(dir(module)) == sorted(module.__all__), name
        for exported in module.__all__:
            assert hasattr(module, exported), f"{name}.__all__ names {exported}, which it does not define"


#: The modules the documentation's API reference presents (docs/api.md).
PUBLIC = [
    "mitlnav",
    "mitlnav.api",
    "mitlnav.sweep",
    "mitlnav.extras",
    "mitlnav.errors",
    "mitlnav.trajectory",
    "mitlnav.plan.result",
]


def test_no_module_shadows_the_standard_library():
    import sys

    for path in MODULES:
        assert path.stem not in sys.stdlib_module_names or path.stem in {"__init__", "io"}, path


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


def test_compile_runs_without_numpy(tmp_path: Path):
    """``mitlnav compile`` parses, plans and prints without numpy (its start-up is the command's cost)."""
    import subprocess
    import sys

    spec = Path(__file__).resolve().parent.parent / "specs" / "paper.mitl"
    code = (
        "import sys\n"
        "from mitlnav.cli import main\n"
        f"sys.argv = ['mitlnav', 'compile', {str(spec)!r}]\n"
        "try:\n    main()\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
        "heavy = [m for m in ('numpy', 'scipy', 'matplotlib', 'networkx') if m in sys.modules]\n"
        "print(','.join(heavy), file=sys.stderr)\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert "modes" in run.stdout, run.stdout[:200]
    assert run.stderr.strip() == ""
