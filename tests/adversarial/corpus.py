"""An adversarial corpus for the ``mitlnav`` command line: what an attacker or a careless user feeds it.

Each :class:`Case` is a set of files written into an empty folder (small ones as bytes, big ones by a
function that streams them to disk), a command line run in that folder and what must hold afterwards.
Every case, whatever it expects besides, must end with exit code 0, 1 or 2, no traceback, an
``error:`` line when the code is 2, within 20 s and 1 GB, with every input file unchanged and no
temporary file left behind (``tests/adversarial/test_corpus.py`` checks all of that).

The cases named ``issue11_*`` reproduce the numbered reports of the hostile-input review one by one;
the others are variations by family: specs, worlds, solver options, trajectories, outputs.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Case", "CASES", "BASE_WORLD", "world_text"]

Writer = Callable[[Path], None]


@dataclass(frozen=True)
class Case:
    """One adversarial run: files, arguments and the expectations beyond the universal ones.

    ``code`` is the exit code required (None: any of 0, 1, 2); ``err`` a substring stderr must contain;
    ``outputs`` the files the run may create or change (every other file is an input and must stay
    byte for byte); ``absent`` files that must not exist afterwards; ``env`` extra environment;
    ``fsize`` a file-size limit in bytes (``RLIMIT_FSIZE``); ``setup`` runs after the files are written
    (links, permissions); ``cpu`` the bound on CPU seconds (the 20 s of the contract; CPU time, so that a
    busy machine does not fail the case) and ``timeout`` the wall-clock bound that catches a hang (generous:
    a run that computes is bounded by its CPU time; a loaded machine stretched 12 s of CPU to 90 s of wall).
    ``heavy`` cases (big generated inputs beyond the numbered reports) run only in the full corpus.
    ``stdin`` names the file read as standard input (relative to the case's folder), else /dev/null.
    """

    name: str
    argv: tuple[str, ...]
    files: dict[str, bytes | Writer] = field(default_factory=dict)
    code: int | None = None
    err: str | None = None
    outputs: tuple[str, ...] = ()
    absent: tuple[str, ...] = ()
    env: dict[str, str] = field(default_factory=dict)
    fsize: int | None = None
    setup: Writer | None = None
    cpu: float = 20.0
    timeout: float = 240.0
    heavy: bool = False
    stdin: str | None = None


#: A small valid 2-D world whose plan completes in a few seconds of simulated time.
BASE_WORLD: dict[str, object] = {
    "formula": "F[0, 5] A & G !O1",
    "workspace": {"radius": 5},
    "start": [-3, 0],
    "regions": {"A": {"center": [3, 0], "radius": 0.5}},
    "obstacles": {"O1": {"center": [0, 1.5], "radius": 0.5}},
}

GOOD_CSV = b"t,x1,x2,mode\n0,-3,0,reach:A\n1,0,0,reach:A\n2,3,0,done\n"


def world_text(**changes: object) -> bytes:
    """The base world in YAML flow style (JSON is YAML) with top-level keys replaced; None removes one."""
    data = dict(BASE_WORLD)
    for k, v in changes.items():
        if v is None:
            data.pop(k, None)
        else:
            data[k] = v
    return (json.dumps(data, indent=1) + "\n").encode()


def raw_world(**raw: str) -> bytes:
    """The base world with some top-level values given as raw YAML text (for what JSON cannot say)."""
    lines = []
    for k, v in BASE_WORLD.items():
        lines.append(f"{k}: {raw.pop(k) if k in raw else json.dumps(v)}")
    lines.extend(f"{k}: {v}" for k, v in raw.items())
    return ("\n".join(lines) + "\n").encode()


# -- writers for the big files ------------------------------------------------------------------------


def _streamed(prefix: bytes, chunk: bytes, total: int, suffix: bytes = b"") -> Writer:
    def write(path: Path) -> None:
        with open(path, "wb") as fh:
            fh.write(prefix)
            left = total
            while left > 0:
                fh.write(chunk[: min(len(chunk), left)])
                left -= len(chunk)
            fh.write(suffix)

    return write


def _many_obstacles(n: int, *, formula: str = "F[0, 5] A & G !O1") -> Writer:
    """A world with ``n`` disjoint unit-spaced obstacles on a grid far from the start and A."""

    def write(path: Path) -> None:
        side = int(n**0.5) + 1
        lines = [
            f"formula: {json.dumps(formula)}",
            f"workspace: {{radius: {5 * side + 40}}}",
            "start: [-3, 0]",
            "regions: {A: {center: [3, 0], radius: 0.5}}",
            "obstacles:",
        ]
        for i in range(n):
            gx, gy = divmod(i, side)
            lines.append(f"  O{i + 1}: {{center: [{10 + 3 * gx}, {10 + 3 * gy}], radius: 0.5}}")
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")

    return write


def _deep_mappings(depth: int) -> bytes:
    return world_text()[:-2] + b',\n "regions": ' + b'{"a": ' * depth + b"1" + b"}" * depth + b"}\n"


def _laughs(target: str) -> bytes:
    """Nine levels of nine aliases under ``regions:`` (9⁹ strings when expanded), used by ``target``."""
    lines = ["workspace: {radius: 5}", "regions:", "  A: {center: [3, 0], radius: 0.5}"]
    lines.append("  L0: &a0 [" + ",".join(["lol"] * 9) + "]")
    lines.extend(f"  L{i}: &a{i} [" + ",".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 9))
    lines.append("formula: *a8" if target == "formula" else 'formula: "F[0, 5] A"')
    lines.append("start: [*a8, 0]" if target == "start" else "start: [-3, 0]")
    if target == "obstacles":
        lines.append("obstacles: {O1: {center: [0, 1.5], radius: *a8}}")
    return ("\n".join(lines) + "\n").encode()


def _spec_world(spec_name: str = "s.mitl") -> bytes:
    return world_text(formula=None, spec=spec_name)


SPEC = b"F[0, 5] A & G !O1\n"


# -- the cases ------------------------------------------------------------------------------------------


def _issue_cases() -> list[Case]:
    cs: list[Case] = []
    sim = ("simulate", "w.yaml")
    big_int = "1" + "0" * 400
    # 1. huge YAML integers
    cs.append(
        Case(
            "issue11_01_radius_400_digits",
            sim,
            {"w.yaml": raw_world(workspace=f"{{radius: {big_int}}}")},
            2,
            "workspace.radius",
        )
    )
    cs.append(
        Case(
            "issue11_01_start_400_digits", sim, {"w.yaml": raw_world(start=f"[{big_int}, 0]")}, 2, "start[0]"
        )
    )
    cs.append(
        Case(
            "issue11_01_radius_5000_digits",
            sim,
            {"w.yaml": raw_world(workspace="{radius: 1" + "0" * 5000 + "}")},
            2,
            "workspace.radius",
        )
    )
    cs.append(
        Case(
            "issue11_01_negative_5000_digits",
            sim,
            {"w.yaml": raw_world(start="[-1" + "0" * 5000 + ", 0]")},
            2,
            "start",
        )
    )
    # 2. deep YAML
    cs.append(
        Case(
            "issue11_02_deep_sequence", sim, {"w.yaml": raw_world(start="[" * 10000 + "]" * 10000)}, 2, "nest"
        )
    )
    cs.append(Case("issue11_02_deep_mappings", sim, {"w.yaml": _deep_mappings(3000)}, 2, "nest"))
    cs.append(
        Case(
            "issue11_02_deep_block_mappings",
            sim,
            {"w.yaml": world_text() + b"".join(b" " * i + b"k%d:\n" % i for i in range(3000))},
            2,
        )
    )
    # 3. billion laughs
    cs.append(Case("issue11_03_laughs_formula", sim, {"w.yaml": _laughs("formula")}, 2, "alias"))
    cs.append(Case("issue11_03_laughs_start", sim, {"w.yaml": _laughs("start")}, 2, "alias"))
    cs.append(Case("issue11_03_laughs_regions", sim, {"w.yaml": _laughs("regions")}, 2, "alias"))
    cs.append(Case("issue11_03_laughs_obstacles", sim, {"w.yaml": _laughs("obstacles")}, 2, "alias"))
    # 4. a valid world followed by 100 MB of comments
    cs.append(
        Case(
            "issue11_04_100mb_comments",
            sim,
            {"w.yaml": _streamed(world_text(), b"# " + b"x" * 1021 + b"\n", 100 << 20)},
            2,
            "MITLNAV_MAX_WORLD_BYTES",
        )
    )
    # 5. /dev/zero as spec, world, trajectory
    cs.append(
        Case(
            "issue11_05_world_spec_dev_zero",
            sim,
            {"w.yaml": world_text(formula=None, spec="/dev/zero")},
            2,
            "MITLNAV_MAX_SPEC_BYTES",
        )
    )
    cs.append(Case("issue11_05_compile_dev_zero", ("compile", "/dev/zero"), {}, 2, "MITLNAV_MAX_SPEC_BYTES"))
    cs.append(
        Case(
            "issue11_05_check_dev_zero",
            ("check", "w.yaml", "/dev/zero"),
            {"w.yaml": world_text()},
            2,
            "MITLNAV_MAX_TRAJECTORY_BYTES",
        )
    )
    cs.append(Case("issue11_05_world_dev_zero", ("simulate", "/dev/zero"), {}, 2, "MITLNAV_MAX_WORLD_BYTES"))
    cs.append(
        Case(
            "issue11_05_compile_world_dev_zero",
            ("compile", "s.mitl", "--world", "/dev/zero"),
            {"s.mitl": SPEC},
            2,
        )
    )
    # 6. 10 000 disjoint obstacles
    cs.append(
        Case(
            "issue11_06_10k_obstacles_compile",
            ("compile", "s.mitl", "--world", "w.yaml"),
            {"s.mitl": SPEC, "w.yaml": _many_obstacles(10_000)},
            0,
        )
    )
    cs.append(
        Case(
            "issue11_06_10k_obstacles_check",
            ("check", "w.yaml", "t.csv"),
            {"t.csv": GOOD_CSV, "w.yaml": _many_obstacles(10_000)},
        )
    )
    # 7. long legal horizons
    for label, formula, code in (
        ("1e7", "F[0, 1e7] A & G !O1", None),
        ("1e9", "F[0, 1e9] A & G !O1", None),
        ("1e308", "F[0, 1e308] A & G !O1", None),
        ("always_1e308", "G[0, 1e308] A", None),
        ("always_1e7_from_inside", "G[0, 1e7] A", None),
    ):
        w = world_text(formula=formula, start=[3, 0]) if "G[0" in formula else world_text(formula=formula)
        cs.append(Case(f"issue11_07_horizon_{label}", sim, {"w.yaml": w}, code))
    cs.append(
        Case(
            "issue11_07_horizon_1e308_compile", ("compile", "s.mitl"), {"s.mitl": b"F[0, 1e308] A & G !O1\n"}
        )
    )
    # 8. coordinates near the float range
    cs.append(
        Case(
            "issue11_08_radius_1e308",
            sim,
            {"w.yaml": world_text(workspace={"radius": 1.0e308}, start=[-1.0e307, 0])},
            2,
            "workspace",
        )
    )
    cs.append(
        Case(
            "issue11_08_coordinates_1e308",
            sim,
            {"w.yaml": world_text(workspace={"radius": 1.7e308}, start=[1.0e308, 1.0e308])},
            2,
        )
    )
    cs.append(Case("issue11_08_delta_1e300", sim, {"w.yaml": world_text(controller={"delta": 1e300})}))
    cs.append(Case("issue11_08_rtol_1e300", sim, {"w.yaml": world_text(simulation={"rtol": 1e-300})}))
    cs.append(Case("issue11_08_atol_1e300", sim, {"w.yaml": world_text(simulation={"atol": 1e-300})}))
    # 9. a tiny max_step
    cs.append(Case("issue11_09_max_step_1e300", sim, {"w.yaml": world_text(simulation={"max_step": 1e-300})}))
    cs.append(Case("issue11_09_max_step_1e9", sim, {"w.yaml": world_text(simulation={"max_step": 1e-9})}))
    # 10. nesting the parser accepts
    cs.append(
        Case("issue11_10_eventually_x400", sim, {"w.yaml": world_text(formula="F[0, 0.01] " * 400 + "A")})
    )
    cs.append(Case("issue11_10_not_x600", sim, {"w.yaml": world_text(formula="!" * 600 + "O1")}))
    cs.append(Case("issue11_10_implies_x980", sim, {"w.yaml": world_text(formula="A -> " * 980 + "A")}))
    cs.append(
        Case(
            "issue11_10_eventually_x400_check",
            ("check", "w.yaml", "t.csv"),
            {"w.yaml": world_text(formula="F[0, 0.01] " * 400 + "A"), "t.csv": GOOD_CSV},
        )
    )
    cs.append(
        Case(
            "issue11_10_not_x600_check",
            ("check", "w.yaml", "t.csv"),
            {"w.yaml": world_text(formula="!" * 600 + "O1"), "t.csv": GOOD_CSV},
        )
    )
    cs.append(
        Case(
            "issue11_10_parens_x5000",
            ("compile", "s.mitl"),
            {"s.mitl": b"(" * 5000 + b"F[0, 5] A" + b")" * 5000 + b"\n"},
            0,
        )
    )
    cs.append(
        Case(
            "issue11_10_not_at_cap",
            ("check", "w.yaml", "t.csv"),
            {"w.yaml": world_text(formula="!" * 100 + "O1"), "t.csv": GOOD_CSV},
            1,
        )
    )
    cs.append(
        Case(
            "issue11_10_not_over_cap",
            ("check", "w.yaml", "t.csv"),
            {"w.yaml": world_text(formula="!" * 101 + "O1"), "t.csv": GOOD_CSV},
            2,
            "nested deeper than 100",
        )
    )
    cs.append(
        Case(
            "issue11_10_eventually_at_cap",
            sim,
            {"w.yaml": world_text(formula="F[0, 0.01] " * 99 + "F[0, 5] A")},
        )
    )
    cs.append(
        Case(
            "issue11_10_eventually_at_cap_check",
            ("check", "w.yaml", "t.csv"),
            {"w.yaml": world_text(formula="F[0, 0.01] " * 99 + "F[0, 5] A"), "t.csv": GOOD_CSV},
        )
    )
    cs.append(
        Case(
            "issue11_10_implies_at_cap",
            ("check", "w.yaml", "t.csv"),
            {"w.yaml": world_text(formula="A -> " * 100 + "A"), "t.csv": GOOD_CSV},
        )
    )
    cs.append(
        Case(
            "issue11_10_implies_x980_check",
            ("check", "w.yaml", "t.csv"),
            {"w.yaml": world_text(formula="A -> " * 980 + "A"), "t.csv": GOOD_CSV},
            2,
            "nested deeper than 100",
        )
    )
    # 11. a BOM in a spec
    cs.append(Case("issue11_11_bom_spec", ("compile", "s.mitl"), {"s.mitl": b"\xef\xbb\xbf" + SPEC}, 0))
    cs.append(
        Case("issue11_11_bom_world_spec", sim, {"w.yaml": _spec_world(), "s.mitl": b"\xef\xbb\xbf" + SPEC}, 0)
    )
    # 12. inputs overwritten
    cs.append(
        Case(
            "issue11_12_trajectory_onto_spec",
            (*sim, "--trajectory", "s.mitl", "--force"),
            {"w.yaml": _spec_world(), "s.mitl": SPEC},
            2,
            "input",
        )
    )
    cs.append(
        Case(
            "issue11_12_compile_onto_world_spec",
            ("compile", "t.mitl", "--world", "w.yaml", "-o", "s.mitl", "--force"),
            {"w.yaml": _spec_world(), "s.mitl": SPEC, "t.mitl": SPEC},
            2,
            "input",
        )
    )
    cs.append(
        Case(
            "issue11_12_distance_twin_onto_world",
            ("simulate", "x-distance.yaml", "--plot", "x.yaml", "--force"),
            {"x-distance.yaml": world_text()},
            2,
            "input",
        )
    )
    cs.append(
        Case(
            "issue11_12_hard_link",
            ("compile", "s.mitl", "-o", "h.mitl", "--force"),
            {"s.mitl": SPEC},
            2,
            "input",
            setup=lambda d: os.link(d / "s.mitl", d / "h.mitl"),
        )
    )
    cs.append(
        Case(
            "issue11_12_symlink_to_input",
            ("compile", "s.mitl", "-o", "l.mitl", "--force"),
            {"s.mitl": SPEC},
            2,
            "input",
            setup=lambda d: os.symlink("s.mitl", d / "l.mitl"),
        )
    )
    # 13. files left behind on failure
    cs.append(
        Case(
            "issue11_13_distance_exists",
            (*sim, "--trajectory", "t.csv", "--plot", "p.png"),
            {"w.yaml": world_text(), "p-distance.png": b"old"},
            2,
            "p-distance.png",
            absent=("t.csv", "p.png"),
        )
    )
    cs.append(
        Case(
            "issue11_13_same_output_twice",
            (*sim, "--trajectory", "same.png", "--plot", "same.png"),
            {"w.yaml": world_text()},
            2,
            "two outputs",
            absent=("same.png", "same-distance.png"),
        )
    )
    cs.append(
        Case(
            "issue11_13_same_output_twice_force",
            (*sim, "--trajectory", "same.png", "--plot", "same.png", "--force"),
            {"w.yaml": world_text()},
            2,
            "two outputs",
            absent=("same.png", "same-distance.png"),
        )
    )
    # 14. write errors
    cs.append(
        Case(
            "issue11_14_full_disk",
            (*sim, "--trajectory", "/dev/full"),
            {"w.yaml": world_text()},
            2,
            "/dev/full",
        )
    )
    cs.append(
        Case(
            "issue11_14_full_disk_force",
            (*sim, "--trajectory", "/dev/full", "--force"),
            {"w.yaml": world_text()},
            2,
            "/dev/full",
        )
    )
    cs.append(
        Case(
            "issue11_14_parent_is_file",
            (*sim, "--trajectory", "f/t.csv"),
            {"w.yaml": world_text(), "f": b"a file"},
            2,
            "f/t.csv",
        )
    )
    cs.append(
        Case(
            "issue11_14_unwritable_place",
            (*sim, "--trajectory", "/proc/t.csv"),
            {"w.yaml": world_text()},
            2,
            "/proc/t.csv",
        )
    )
    if os.geteuid() != 0:  # root writes into a read-only folder anyway
        cs.append(
            Case(
                "issue11_14_unwritable_folder",
                (*sim, "--trajectory", "ro/t.csv"),
                {"w.yaml": world_text()},
                2,
                "ro/t.csv",
                setup=_read_only_folder,
            )
        )
    cs.append(
        Case(
            "issue11_14_compile_parent_is_file",
            ("compile", "s.mitl", "-o", "s.mitl/x"),
            {"s.mitl": SPEC},
            2,
            "s.mitl/x",
        )
    )
    # 15. a write cut off half-way
    cs.append(
        Case(
            "issue11_15_fsize_compile",
            ("compile", "s.mitl", "-o", "out.txt"),
            {"s.mitl": SPEC},
            2,
            "out.txt",
            fsize=200,
            absent=("out.txt",),
        )
    )
    cs.append(
        Case(
            "issue11_15_fsize_trajectory",
            (*sim, "--trajectory", "t.csv"),
            {"w.yaml": world_text()},
            2,
            "t.csv",
            fsize=4096,
            absent=("t.csv",),
        )
    )
    cs.append(
        Case(
            "issue11_15_fsize_plot",
            (*sim, "--trajectory", "t.csv", "--plot", "p.png"),
            {"w.yaml": world_text()},
            2,
            fsize=20000,
            absent=("t.csv", "p.png", "p-distance.png"),
        )
    )
    # also seen
    cs.append(
        Case(
            "issue11_also_dangling_symlink",
            ("compile", "s.mitl", "-o", "d.txt"),
            {"s.mitl": SPEC},
            2,
            "dangling",
            setup=lambda d: os.symlink("nowhere/x.txt", d / "d.txt"),
        )
    )
    cs.append(
        Case(
            "issue11_also_dangling_symlink_force",
            ("compile", "s.mitl", "-o", "d.txt", "--force"),
            {"s.mitl": SPEC},
            2,
            "dangling",
            setup=lambda d: os.symlink("nowhere/x.txt", d / "d.txt"),
        )
    )
    cs.append(
        Case(
            "issue11_also_hint_10k_names",
            ("compile", "q.mitl", "--world", "w.yaml"),
            {"q.mitl": b"F[0, 5] Q & G !O1\n", "w.yaml": _many_obstacles(10_000)},
            2,
            "hint",
        )
    )
    cs.append(
        Case(
            "issue11_also_csv_underscore",
            ("check", "w.yaml", "t.csv"),
            {"w.yaml": world_text(), "t.csv": b"t,x1,x2,mode\n0,-3,0,\n1,5_0,0,\n"},
            2,
            "5_0",
        )
    )
    cs.append(Case("issue11_also_50k_conjuncts", ("compile", "s.mitl"), {"s.mitl": _conjuncts(50_000)}, 0))
    return cs


def _conjuncts(n: int) -> Writer:
    def write(path: Path) -> None:
        parts = ["F[0, 5] A"] + [f"G !O{i}" for i in range(1, n)]
        path.write_text(" & ".join(parts) + "\n", encoding="utf-8")

    return write


def _read_only_folder(d: Path) -> None:
    (d / "ro").mkdir()
    (d / "ro").chmod(0o500)


def _spec_cases() -> list[Case]:
    specs: dict[str, bytes] = {
        "empty": b"",
        "only_bom": b"\xef\xbb\xbf",
        "only_comment": b"# nothing\n",
        "nul_bytes": b"F[0, 5] A\x00 & G !O1\n",
        "latin1": b"F[0, 5] \xe9 & G !O1\n",
        "invalid_utf8": b"\xff\xfe\xfd\n",
        "utf16": "F[0, 5] A\n".encode("utf-16"),
        "crlf": b"let t = 5\r\nF[0, t] A\r\n  & G !O1\r\n",
        "cr_only": b"let t = 5\rF[0, t] A\r",
        "tabs": b"F[0,\t5]\tA\t&\tG !O1\n",
        "form_feed": b"F[0, 5] A\x0c & G !O1\n",
        "zero_width_space": "F[0, 5] A\u200b & G !O1\n".encode(),
        "rtl_override": "F[0, 5] A \u202e& G !O1\n".encode(),
        "fullwidth_digits": "F[0, ５] A\n".encode(),
        "arabic_digits": "F[0, ٥] A\n".encode(),
        "emoji_name": "F[0, 5] 🤖\n".encode(),
        "long_name": b"F[0, 5] " + b"A" * 100_000 + b"\n",
        "long_line": b"F[0, 5] A" + b" " * 1_000_000 + b"\n",
        "many_lines": b"\n" * 200_000 + b"F[0, 5] A\n",
        "huge_bound_int": b"F[0, 1" + b"0" * 400 + b"] A\n",
        "huge_bound_5000": b"F[0, 1" + b"0" * 5000 + b"] A\n",
        "bound_1e309": b"F[0, 1e309] A\n",
        "bound_1e99999": b"F[0, 1e99999] A\n",
        "bound_tiny": b"F[0, 1e-320] A\n",
        "bound_minus_zero": b"F[-0, 5] A\n",
        "bound_underscore": b"F[0, 5_0] A\n",
        "bound_hex": b"F[0, 0x10] A\n",
        "bound_nan": b"F[0, nan] A\n",
        "bound_inf_word": b"F[0, inf] A\n",
        "let_overflow": b"let a = 1e300\nlet b = a * a\nF[0, b] A\n",
        "let_huge_product": b"let a = 1e200\nF[0, a * a * a] A\n",
        "let_minus_overflow": b"let a = 1e308\nF[0, a + a] A\n",
        "let_chain_1000": b"".join(b"let a%d = a%d + 1\n" % (i + 1, i) for i in range(1000)).replace(
            b"a0 + 1", b"1", 1
        )
        + b"F[0, a1000] A\n",
        "let_self": b"let a = a\nF[0, a] A\n",
        "let_deep_parens": b"let a = " + b"(" * 5000 + b"1" + b")" * 5000 + b"\nF[0, a] A\n",
        "let_long_sum": b"let a = " + b" + ".join([b"1"] * 20000) + b"\nF[0, a] A\n",
        "let_keyword": b"let F = 3\nF[0, F] A\n",
        "let_division_tiny": b"let a = 1 / 1e-320\nF[0, a] A\n",
        "parens_900": b"(" * 900 + b"F[0, 5] A" + b")" * 900 + b"\n",
        "not_900": b"!" * 900 + b"A\n",
        "not_100000": b"!" * 100_000 + b"A\n",
        "eventually_900": b"F[0, 1] " * 900 + b"A\n",
        "implies_5000": b"A -> " * 5000 + b"A\n",
        "until_chain": b"(" * 300 + b"A" + b" U[0, 1] A)" * 300 + b"\n",
        "and_20000": b" & ".join([b"G !O1"] * 20000) + b"\n",
        "or_20000": b" | ".join([b"A"] * 20000) + b"\n",
        "unbalanced_5000": b"(" * 5000 + b"A\n",
        "close_5000": b"A" + b")" * 5000 + b"\n",
        "brackets_5000": b"F" + b"[" * 5000 + b"\n",
        "interval_garbage": b"F[0, 5, 6] A\n",
        "interval_reversed_huge": b"F[1e308, 1] A\n",
        "interval_open_inf": b"F(0, inf) A\n",
        "g_unbounded_reach": b"G F A\n",
        "binary_garbage": bytes(range(256)) * 40,
        "python_code": b"__import__('os').system('echo pwned')\n",
        "yaml_in_spec": b"formula: F[0, 5] A\n",
        "deep_lets_unused": b"".join(b"let c%d = %d\n" % (i, i) for i in range(20000)) + b"F[0, 5] A\n",
    }
    cs = [Case(f"spec_{k}", ("compile", "s.mitl"), {"s.mitl": v}) for k, v in specs.items()]
    expected = {
        "spec_nul_bytes": 2,
        "spec_invalid_utf8": 2,
        "spec_empty": 2,
        "spec_only_bom": 2,
        "spec_huge_bound_int": 2,
        "spec_bound_1e309": 2,
        "spec_bound_underscore": 2,
        "spec_bound_hex": 2,
        "spec_crlf": 0,
        "spec_tabs": 0,
        "spec_let_overflow": 2,
        "spec_parens_900": 0,
        "spec_not_100000": 2,
        "spec_implies_5000": 2,
        "spec_unbalanced_5000": 2,
        "spec_close_5000": 2,
    }
    heavy = {
        "spec_long_name",
        "spec_long_line",
        "spec_many_lines",
        "spec_not_100000",
        "spec_and_20000",
        "spec_or_20000",
        "spec_deep_lets_unused",
        "spec_let_long_sum",
    }
    cs = [Case(c.name, c.argv, c.files, expected.get(c.name), heavy=c.name in heavy) for c in cs]
    # the same texts through a world (names checked, then the simulator and the monitor)
    for k in (
        "crlf",
        "eventually_900",
        "not_900",
        "until_chain",
        "and_20000",
        "let_chain_1000",
        "bound_tiny",
    ):
        text = specs[k]
        big = k == "and_20000"
        cs.append(
            Case(
                f"spec_{k}_simulate",
                ("simulate", "w.yaml"),
                {"w.yaml": _spec_world(), "s.mitl": text},
                heavy=big,
            )
        )
        cs.append(
            Case(
                f"spec_{k}_check",
                ("check", "w.yaml", "t.csv"),
                {"w.yaml": _spec_world(), "s.mitl": text, "t.csv": GOOD_CSV},
                heavy=big,
            )
        )
    return cs


def _world_cases() -> list[Case]:
    sim = ("simulate", "w.yaml")
    raws: dict[str, bytes] = {
        "empty": b"",
        "only_bom": b"\xef\xbb\xbf",
        "bom": b"\xef\xbb\xbf" + world_text(),
        "scalar": b"42\n",
        "list": b"[1, 2, 3]\n",
        "nul": world_text()[:20] + b"\x00" + world_text()[20:],
        "invalid_utf8": b"formula: \xff\n",
        "python_tag": b"!!python/object/apply:os.system ['echo pwned']\n",
        "python_tag_inside": raw_world(start="!!python/tuple [0, 0]"),
        "binary_tag": raw_world(formula="!!binary aGVsbG8="),
        "timestamp": raw_world(start="[2001-12-14, 0]"),
        "set_tag": raw_world(start="!!set {a, b}"),
        "merge_keys": b"base: &b {center: [3, 0], radius: 0.5}\n" + raw_world(regions="{A: {<<: *b}}"),
        "duplicate_top": world_text() + b"workspace: {radius: 6}\n",
        "duplicate_nested": raw_world(regions="{A: {center: [3, 0], radius: 0.5, radius: 0.6}}"),
        "non_string_key": raw_world(regions="{1: {center: [3, 0], radius: 0.5}}"),
        "list_key": raw_world(regions="{[1, 2]: {center: [3, 0], radius: 0.5}}"),
        "null_key": raw_world(regions="{~: {center: [3, 0], radius: 0.5}}"),
        "nan_radius": raw_world(workspace="{radius: .nan}"),
        "inf_radius": raw_world(workspace="{radius: .inf}"),
        "minus_inf_start": raw_world(start="[-.inf, 0]"),
        "bool_radius": raw_world(workspace="{radius: yes}"),
        "string_radius": raw_world(workspace="{radius: five}"),
        "octal_radius": raw_world(workspace="{radius: 0o17}"),
        "sexagesimal": raw_world(workspace="{radius: 1:30}"),
        "underscore_radius": raw_world(workspace="{radius: 1_0}"),
        "hex_coordinate": raw_world(start="[-0x3, 0]"),
        "radius_1e400_string": raw_world(workspace="{radius: 1e400}"),
        "radius_tiny": world_text(workspace={"radius": 5e-324}),
        "negative_radius": world_text(workspace={"radius": -5}),
        "zero_radius_region": world_text(regions={"A": {"center": [3, 0], "radius": 0}}),
        "subnormal_region": world_text(regions={"A": {"center": [3, 0], "radius": 5e-324}}),
        "huge_region": world_text(regions={"A": {"center": [3, 0], "radius": 1e300}}),
        "one_d": world_text(start=[0]),
        "zero_d": world_text(start=[]),
        "dimension_mismatch": world_text(regions={"A": {"center": [3, 0, 0], "radius": 0.5}}),
        "dimension_1000": world_text(start=[0.0] * 1000, regions={}, obstacles={}, formula="G[0, 1] !O1"),
        "dimension_100000": world_text(start=[0.0] * 100_000, regions={}, obstacles={}, formula="G !A"),
        "start_in_obstacle": world_text(start=[0, 1.5]),
        "start_outside": world_text(start=[30, 0]),
        "obstacle_outside": world_text(obstacles={"O1": {"center": [0, 10], "radius": 1}}),
        "obstacles_overlap": world_text(
            obstacles={"O1": {"center": [0, 1.5], "radius": 0.5}, "O2": {"center": [0, 1.9], "radius": 0.5}}
        ),
        "obstacles_list": world_text(obstacles=[{"center": [0, 1.5], "radius": 0.5}]),
        "obstacles_string": world_text(obstacles="O1"),
        "region_is_list": world_text(regions=[1, 2]),
        "unknown_top_key": world_text(robot={"radius": 1}),
        "unknown_nested_key": world_text(regions={"A": {"center": [3, 0], "radius": 0.5, "colour": "red"}}),
        "keyword_name": world_text(regions={"F": {"center": [3, 0], "radius": 0.5}}),
        "long_name": world_text(regions={"A" * 50_000: {"center": [3, 0], "radius": 0.5}}),
        "unicode_name": world_text(regions={"Ä": {"center": [3, 0], "radius": 0.5}}),
        "formula_number": world_text(formula=5),
        "formula_list": world_text(formula=["F[0, 5] A"]),
        "formula_empty": world_text(formula=""),
        "formula_and_spec": world_text(spec="s.mitl"),
        "spec_missing": world_text(formula=None, spec="nope.mitl"),
        "spec_is_folder": world_text(formula=None, spec="."),
        "spec_is_world": world_text(formula=None, spec="w.yaml"),
        "spec_dev_null": world_text(formula=None, spec="/dev/null"),
        "spec_proc": world_text(formula=None, spec="/proc/self/mem"),
        "spec_nul_in_path": world_text(formula=None, spec="s\u0000.mitl"),
        "spec_long_path": world_text(formula=None, spec="x" * 5000),
        "task_unknown": world_text(regions={"A": {"center": [3, 0], "radius": 0.5, "task": {"dance": {}}}}),
        "task_speed_huge": world_text(
            regions={"A": {"center": [3, 0], "radius": 0.5, "task": {"circle": {"speed": 1e300}}}},
            formula="F[0, 5] G[0, 1] A",
        ),
        "task_gain_tiny": world_text(
            regions={"A": {"center": [3, 0], "radius": 0.5, "task": {"converge": {"gain": 1e-300}}}},
            formula="F[0, 5] G[0, 1] A",
        ),
        "controller_k_huge": world_text(controller={"k": 1e300}),
        "controller_k_tiny": world_text(controller={"k": 1e-300}),
        "controller_margin_one": world_text(controller={"margin": 1}),
        "controller_delta_tiny": world_text(controller={"delta": 1e-300}),
        "controller_phases_huge": world_text(
            controller={"phases": {"A": {"rho0": 1e300, "rho_inf": 0, "l": 1e300}}}
        ),
        "controller_phases_tiny": world_text(
            controller={"phases": {"A": {"rho0": 1e-300, "rho_inf": 0, "l": 1e-300}}}
        ),
        "max_step_zero": world_text(simulation={"max_step": 0}),
        "max_step_huge": world_text(simulation={"max_step": 1e308}),
        "rtol_one": world_text(simulation={"rtol": 1}),
        "rtol_huge": world_text(simulation={"rtol": 1e300}),
        "atol_huge": world_text(simulation={"atol": 1e300}),
        "max_evals_one": world_text(simulation={"max_rhs_evaluations": 1}),
        "max_evals_huge": world_text(simulation={"max_rhs_evaluations": 10**30}),
        "max_wall_tiny": world_text(simulation={"max_wall_time": 1e-300}),
        "max_wall_huge": world_text(simulation={"max_wall_time": 1e300}),
        "many_regions": world_text(
            regions={f"R{i}": {"center": [-4 + 0.001 * i, -4], "radius": 0.0004} for i in range(3000)},
            formula="F[0, 5] R1",
        ),
        "many_aliases_small": b"p: &p [3, 0]\n" + raw_world(regions="{A: {center: *p, radius: 0.5}}"),
        "anchor_recursion": b"a: &a [*a]\n" + world_text(),
        "yaml_directive": b"%YAML 1.1\n---\n" + world_text(),
        "two_documents": world_text() + b"---\n" + world_text(),
        "flow_unclosed": b"start: [1, 2\n",
        "tab_indent": b"workspace:\n\tradius: 5\n",
        "deep_sequence_900": raw_world(start="[" * 900 + "]" * 900),
    }
    expected = {
        "world_python_tag": 2,
        "world_python_tag_inside": 2,
        "world_nan_radius": 2,
        "world_duplicate_top": 2,
        "world_duplicate_nested": 2,
        "world_bom": None,
        "world_empty": 2,
        "world_start_in_obstacle": 2,
        "world_obstacles_overlap": 2,
        "world_spec_is_world": 2,
        "world_radius_tiny": 2,
        "world_huge_region": 2,
    }
    heavy = {"world_dimension_100000", "world_many_regions"}
    return [
        Case(f"world_{k}", sim, {"w.yaml": v}, expected.get(f"world_{k}"), heavy=f"world_{k}" in heavy)
        for k, v in raws.items()
    ]


def _csv_cases() -> list[Case]:
    csvs: dict[str, bytes] = {
        "good": GOOD_CSV,
        "bom": b"\xef\xbb\xbf" + GOOD_CSV,
        "crlf": GOOD_CSV.replace(b"\n", b"\r\n"),
        "empty": b"",
        "header_only": b"t,x1,x2,mode\n",
        "one_sample": b"t,x1,x2,mode\n0,-3,0,\n",
        "underscore": b"t,x1,x2,mode\n0,-3,0,\n1,1_0,0,\n",
        "hex": b"t,x1,x2,mode\n0,-3,0,\n0x1,0,0,\n",
        "fullwidth": "t,x1,x2,mode\n0,-3,0,\n１,0,0,\n".encode(),
        "nan": b"t,x1,x2,mode\n0,-3,0,\n1,nan,0,\n",
        "inf": b"t,x1,x2,mode\n0,-3,0,\n1,inf,0,\n",
        "huge": b"t,x1,x2,mode\n0,-3,0,\n1,1e999,0,\n",
        "huge_int": b"t,x1,x2,mode\n0,-3,0,\n1,1" + b"0" * 5000 + b",0,\n",
        "coordinates_1e308": b"t,x1,x2,mode\n0,1e308,1e308,\n1,-1e308,-1e308,\n",
        "time_1e308": b"t,x1,x2,mode\n0,-3,0,\n1e308,3,0,\n",
        "time_decreasing": b"t,x1,x2,mode\n1,-3,0,\n0,3,0,\n",
        "time_repeated": b"t,x1,x2,mode\n0,-3,0,\n0,3,0,\n",
        "time_tiny_steps": b"t,x1,x2,mode\n0,-3,0,\n5e-324,3,0,\n1e-323,3,0,\n",
        "nul": b"t,x1,x2,mode\n0,-3\x00,0,\n1,0,0,\n",
        "quoted_newline": b't,x1,x2,mode\n0,-3,0,"reach:A\nx"\n1,0,0,\n',
        "unclosed_quote": b't,x1,x2,mode\n0,-3,0,"reach:A\n1,0,0,\n',
        "extra_column": b"t,x1,x2,mode\n0,-3,0,,\n1,0,0,\n",
        "missing_column": b"t,x1,x2,mode\n0,-3\n1,0,0,\n",
        "wrong_dimension": b"t,x1,x2,x3,mode\n0,-3,0,0,\n1,0,0,0,\n",
        "mode_unknown_region": b"t,x1,x2,mode\n0,-3,0,reach:Z\n1,0,0,\n",
        "mode_garbage": b"t,x1,x2,mode\n0,-3,0,\xe2\x80\xae\n1,0,0,\n",
        "invalid_utf8": b"t,x1,x2,mode\n0,-3,0,\xff\n1,0,0,\n",
        "long_line": b"t,x1,x2,mode\n0,-3,0," + b"x" * 2_000_000 + b"\n1,0,0,\n",
        "many_columns": b"t," + b",".join(b"x%d" % i for i in range(1, 5001)) + b",mode\n",
        "many_samples": b"t,x1,x2,mode\n"
        + b"".join(b"%d,%.3f,0,\n" % (i, -3 + 6 * i / 200_000) for i in range(200_001)),
        "blank_lines": b"\n\n\nt,x1,x2,mode\n\n0,-3,0,\n\n1,0,0,\n\n",
        "utf16": GOOD_CSV.decode().encode("utf-16"),
        "binary": bytes(range(256)) * 100,
    }
    expected = {
        "csv_good": None,
        "csv_underscore": 2,
        "csv_hex": 2,
        "csv_fullwidth": 2,
        "csv_nan": 2,
        "csv_huge": 2,
        "csv_huge_int": 2,
        "csv_empty": 2,
        "csv_one_sample": 2,
        "csv_time_decreasing": 2,
        "csv_nul": 2,
        "csv_coordinates_1e308": 2,
        "csv_time_1e308": 1,
    }
    heavy = {"csv_many_samples", "csv_long_line", "csv_many_columns"}
    return [
        Case(
            f"csv_{k}",
            ("check", "w.yaml", "t.csv"),
            {"w.yaml": world_text(), "t.csv": v},
            expected.get(f"csv_{k}"),
            heavy=f"csv_{k}" in heavy,
        )
        for k, v in csvs.items()
    ]


def _output_cases() -> list[Case]:
    sim = ("simulate", "w.yaml")
    w = {"w.yaml": world_text()}
    cs = [
        Case("out_trajectory_onto_world", (*sim, "--trajectory", "w.yaml", "--force"), w, 2, "input"),
        Case("out_plot_onto_world", (*sim, "--plot", "w.yaml", "--force"), w, 2, "input"),
        Case("out_dot_slash_world", (*sim, "--trajectory", "./w.yaml", "--force"), w, 2, "input"),
        Case(
            "out_folder_dot_dot",
            (*sim, "--trajectory", "sub/../w.yaml", "--force"),
            w,
            2,
            setup=lambda d: (d / "sub").mkdir(),
        ),
        Case(
            "out_is_folder",
            (*sim, "--trajectory", "sub", "--force"),
            w,
            2,
            setup=lambda d: (d / "sub").mkdir(),
        ),
        Case("out_missing_folder", (*sim, "--trajectory", "nope/t.csv"), w, 2, "nope"),
        Case(
            "out_exists_no_force", (*sim, "--trajectory", "t.csv"), {**w, "t.csv": b"keep me"}, 2, "--force"
        ),
        Case(
            "out_exists_force",
            (*sim, "--trajectory", "t.csv", "--force"),
            {**w, "t.csv": b"replace me"},
            None,
            outputs=("t.csv",),
        ),
        Case("out_dev_null", (*sim, "--trajectory", "/dev/null", "--force"), w, 2),
        Case(
            "out_compile_onto_spec",
            ("compile", "s.mitl", "-o", "s.mitl", "--force"),
            {"s.mitl": SPEC},
            2,
            "input",
        ),
        Case(
            "out_compile_onto_world",
            ("compile", "s.mitl", "--world", "w.yaml", "-o", "w.yaml", "--force"),
            {"s.mitl": SPEC, **w},
            2,
            "input",
        ),
        Case(
            "out_compile_symlinked_folder",
            ("compile", "s.mitl", "-o", "alias/s.mitl", "--force"),
            {"s.mitl": SPEC},
            2,
            "input",
            setup=lambda d: os.symlink(".", d / "alias"),
        ),
        Case(
            "out_compile_ok",
            ("compile", "s.mitl", "--format", "json", "-o", "a.json"),
            {"s.mitl": SPEC},
            0,
            outputs=("a.json",),
        ),
        Case(
            "out_plot_twin_exists_force",
            (*sim, "--plot", "p.png", "--force"),
            {**w, "p-distance.png": b"old"},
            None,
            outputs=("p.png", "p-distance.png"),
        ),
        Case(
            "out_plot_twin_is_folder",
            (*sim, "--plot", "p.png"),
            w,
            2,
            absent=("p.png",),
            setup=lambda d: (d / "p-distance.png").mkdir(),
        ),
        Case("out_check_has_no_outputs", ("check", "w.yaml", "w.yaml"), w, 2),
    ]
    return cs


def _stream_cases() -> list[Case]:
    """``mitlnav monitor`` on hostile standard input and followed files; ``mitlnav sweep`` on hostile options."""
    w = {"w.yaml": world_text()}
    mon = ("monitor", "w.yaml")
    inputs: dict[str, bytes] = {
        "good": GOOD_CSV,
        "empty": b"",
        "binary": bytes(range(256)) * 40,
        "no_newline": b"t,x1,x2,mode\n0,-3,0,\n1,0,0,",
        "huge_number": b"t,x1,x2,mode\n0,-3,0,\n1,1" + b"0" * 5000 + b",0,\n",
        "underscore": b"t,x1,x2,mode\n0,-3,0,\n1,5_0,0,\n",
        "time_backwards": b"t,x1,x2,mode\n1,-3,0,\n0,0,0,\n",
        "coordinates_1e308": b"t,x1,x2,mode\n0,1e308,0,\n1,-1e308,0,\n",
        "header_only": b"t,x1,x2,mode\n",
        "invalid_utf8": b"t,x1,x2,mode\n0,-3,0,\xff\n",
    }
    codes = {"coordinates_1e308": 2, "huge_number": 2, "underscore": 2, "binary": 2, "good": 0}
    cs = [
        Case(f"monitor_{k}", mon, {**w, "in.csv": v}, codes.get(k), stdin="in.csv") for k, v in inputs.items()
    ]
    cs += [
        Case("monitor_dev_zero", mon, w, 2, stdin="/dev/zero"),
        Case("monitor_follow_dev_zero", (*mon, "--follow", "/dev/zero", "--idle", "1"), w, 2),
        Case("monitor_follow_missing", (*mon, "--follow", "nope.csv", "--idle", "1"), w),
        Case("monitor_follow_good", (*mon, "--follow", "t.csv", "--idle", "1"), {**w, "t.csv": GOOD_CSV}),
        Case("monitor_follow_folder", (*mon, "--follow", ".", "--idle", "1"), w, 2),
    ]
    sweep = ("sweep", "w.yaml", "--workers", "1")
    for k, extra, code in (
        ("starts_huge", ("--starts", "1000000000000"), 2),
        ("starts_zero", ("--starts", "0"), 2),
        ("starts_negative", ("--starts", "-5"), 2),
        ("seed_negative", ("--starts", "3", "--seed", "-1"), 2),
        ("grid_tiny", ("--grid", "1e-9"), 2),
        ("grid_negative", ("--grid", "-1"), 2),
        ("grid_nan", ("--grid", "nan"), 2),
        ("two_kinds", ("--starts", "3", "--grid", "1"), 2),
        ("starts_file_dev_zero", ("--starts-file", "/dev/zero"), 2),
        ("out_onto_world", ("--starts", "3", "--out", "w.yaml", "--force"), 2),
        ("out_is_retry", ("--starts", "3", "--out", "a.csv", "--retry", "a.csv"), 2),
        ("out_onto_starts_file", ("--starts-file", "s.csv", "--out", "s.csv", "--force"), 2),
    ):
        files = {**w, "s.csv": b"x1,x2\n-3,0\n"}
        cs.append(Case(f"sweep_{k}", (*sweep, *extra), files, code))
    return cs


def _special(kind: str, name: str) -> Writer:
    """A setup that makes ``name`` a FIFO without a writer, a symlink loop, a folder or a dangling link."""

    def setup(d: Path) -> None:
        target = d / name
        if kind == "fifo":
            os.mkfifo(target)
        elif kind == "loop":
            os.symlink(name + ".2", target)
            os.symlink(name, d / (name + ".2"))
        elif kind == "folder":
            target.mkdir()
        else:
            os.symlink("nowhere", target)

    return setup


def _special_input_cases() -> list[Case]:
    """Every input of every command as a FIFO without a writer (must not wait for one), a symlink loop,
    a folder and a dangling link: exit 2 with the path, never a hang or a traceback."""
    w, spec, csv = world_text(), b"F[0, 5] A & G !O1\n", GOOD_CSV
    uses: list[tuple[str, tuple[str, ...], dict[str, bytes | Writer], str]] = [
        ("compile_spec", ("compile", "s.mitl"), {}, "s.mitl"),
        ("compile_world", ("compile", "s.mitl", "--world", "w.yaml"), {"s.mitl": spec}, "w.yaml"),
        ("simulate_world", ("simulate", "w.yaml"), {}, "w.yaml"),
        (
            "simulate_world_spec",
            ("simulate", "w.yaml"),
            {"w.yaml": world_text(formula=None, spec="s.mitl")},
            "s.mitl",
        ),
        ("check_world", ("check", "w.yaml", "t.csv"), {"t.csv": csv}, "w.yaml"),
        ("check_log", ("check", "w.yaml", "t.csv"), {"w.yaml": w}, "t.csv"),
        ("check_parquet", ("check", "w.yaml", "t.parquet"), {"w.yaml": w}, "t.parquet"),
        ("monitor_world", ("monitor", "w.yaml"), {}, "w.yaml"),
        ("monitor_follow", ("monitor", "w.yaml", "--follow", "f.csv", "--idle", "1"), {"w.yaml": w}, "f.csv"),
        ("sweep_world", ("sweep", "w.yaml", "--workers", "1", "--starts", "2"), {}, "w.yaml"),
        (
            "sweep_starts_file",
            ("sweep", "w.yaml", "--workers", "1", "--starts-file", "s.csv"),
            {"w.yaml": w},
            "s.csv",
        ),
    ]
    cs: list[Case] = []
    for use, argv, files, name in uses:
        for kind in ("fifo", "loop", "folder", "dangling"):
            cs.append(Case(f"special_{use}_{kind}", argv, dict(files), 2, setup=_special(kind, name)))
    return cs


def _option_cases() -> list[Case]:
    """Hostile options of the newer commands (check/monitor columns and scales, monitor --idle and --block,
    sweep's scheduler, workers and grid), starts files and Parquet logs that are not what they claim,
    and sweep outputs that collide with inputs or with each other."""
    w, csv = world_text(), GOOD_CSV
    floats = b"t,x1,x2,mode\n0.0,-3,0,reach:A\n1.5,0,0,reach:A\n2.5,3,0,done\n"
    cs: list[Case] = []
    log_opts: dict[str, tuple[tuple[str, ...], int | None]] = {
        "scale_zero": (("--time-scale", "0"), 2),
        "scale_nan": (("--time-scale", "nan"), 2),
        "scale_inf": (("--time-scale", "inf"), 2),
        "scale_negative": (("--time-scale", "-1"), 2),
        "scale_1e308": (("--time-scale", "1e308"), 2),
        "scale_subnormal": (("--time-scale", "5e-324"), None),
        "time_empty": (("--time", ""), None),  # the default column
        "time_is_position": (("--time", "x1"), 2),
        "time_missing": (("--time", "nope"), 2),
        "time_is_mode": (("--time", "mode"), 2),
        "position_empty": (("--position", ""), 2),
        "position_one": (("--position", "x1"), 2),
        "position_twice": (("--position", "x1,x1"), 2),
        "position_is_time": (("--position", "t,x1"), 2),
        "position_is_mode": (("--position", "x1,mode"), 2),
        "position_10000": (("--position", ",".join(["x1"] * 10000)), 2),
        "position_swapped": (("--position", "x2,x1"), None),
        "mode_is_time": (("--mode", "t"), 2),
        "mode_missing": (("--mode", "nope"), 2),
        "mode_none": (("--mode", ""), None),
    }
    for k, (opt, code) in log_opts.items():
        cs.append(
            Case(f"opt_check_{k}", ("check", "w.yaml", "t.csv", *opt), {"w.yaml": w, "t.csv": csv}, code)
        )
        cs.append(
            Case(
                f"opt_monitor_{k}",
                ("monitor", "w.yaml", *opt),
                {"w.yaml": w, "t.csv": csv},
                code,
                stdin="t.csv",
            )
        )
    cs.append(
        Case(
            "opt_check_scale_1e308_floats",
            ("check", "w.yaml", "t.csv", "--time-scale", "1e308"),
            {"w.yaml": w, "t.csv": floats},
            2,
        )
    )
    follow = ("monitor", "w.yaml", "--follow", "t.csv")
    for k, opt, code in (
        ("idle_nan", ("--idle", "nan"), 2),
        ("idle_inf", ("--idle", "inf"), 2),
        ("idle_negative", ("--idle", "-1"), 2),
        ("block_zero", ("--block", "0", "--idle", "1"), 2),
        ("block_one", ("--block", "1", "--idle", "1"), 0),
        ("block_huge", ("--block", "1000000000000", "--idle", "1"), None),
        ("block_overflow", ("--block", "99999999999999999999999", "--idle", "1"), None),
    ):
        cs.append(Case(f"opt_monitor_{k}", (*follow, *opt), {"w.yaml": w, "t.csv": csv}, code))
    sweep = ("sweep", "w.yaml")
    one = ("--workers", "1")
    for k, opt, code in (
        ("scheduler_garbage", ("--scheduler", "garbage", "--starts", "2"), 2),
        ("scheduler_scheme", ("--scheduler", "xyz://host:1", "--starts", "2"), 2),
        ("workers_huge", ("--workers", "100000", "--starts", "300"), 2),
        ("grid_subnormal", (*one, "--grid", "5e-324"), 2),
        ("grid_inf", (*one, "--grid", "inf"), 2),
        ("grid_1e308", (*one, "--grid", "1e308"), None),  # one lattice point: the centre
        ("seed_huge", (*one, "--starts", "2", "--seed", "9" * 30), None),
    ):
        cs.append(Case(f"opt_sweep_{k}", (*sweep, *opt), {"w.yaml": w}, code))
    starts: dict[str, bytes] = {
        "nan": b"x1,x2\nnan,0\n",
        "inf": b"x1,x2\ninf,0\n",
        "1e309": b"x1,x2\n1e309,0\n",
        "empty": b"",
        "header_only": b"x1,x2\n",
        "huge_line": b"x1,x2\n" + b"1" * 2_000_000 + b",0\n",
        "cr_only": b"x1,x2\r-3,0\r",
        "nul": b"x1,x2\n-3,\x000\n",
        "tab": b"x1\tx2\n-3\t0\n",
        "underscore": b"x1,x2\n-3_0,0\n",
        "binary": bytes(range(256)) * 10,
        "invalid_utf8": b"x1,x2\n-3\xff,0\n",
        "utf16": "x1,x2\n-3,0\n".encode("utf-16"),
        "unclosed_quote": b'x1,x2\n"-3,0\n',
        "in_obstacle": b"x1,x2\n0,1.5\n",
        "outside": b"x1,x2\n100,0\n",
        "dimension_1": b"x1\n-3\n",
    }
    for k, body in starts.items():
        code = 0 if k == "cr_only" else 2
        cs.append(
            Case(
                f"opt_starts_{k}",
                (*sweep, *one, "--starts-file", "s.csv"),
                {"w.yaml": w, "s.csv": body},
                code,
            )
        )
    parquet: dict[str, bytes] = {
        "garbage": b"PAR1garbagePAR1",
        "empty": b"",
        "truncated": b"PAR1" + bytes(1000),
        "csv_inside": GOOD_CSV,
    }
    for k, body in parquet.items():
        cs.append(
            Case(f"parquet_check_{k}", ("check", "w.yaml", "t.parquet"), {"w.yaml": w, "t.parquet": body}, 2)
        )
    cs.append(
        Case(
            "parquet_starts_garbage",
            (*sweep, *one, "--starts-file", "s.parquet"),
            {"w.yaml": w, "s.parquet": b"PAR1xxPAR1"},
            2,
        )
    )
    cs.append(
        Case(
            "parquet_follow_garbage",
            ("monitor", "w.yaml", "--follow", "t.parquet", "--idle", "1"),
            {"w.yaml": w, "t.parquet": b"PAR1xxPAR1"},
            2,
        )
    )
    two = (*sweep, *one, "--starts", "2")
    files: dict[str, bytes | Writer] = {"w.yaml": w, "f": b"a file"}
    for k, opt, absent in (
        ("plot_onto_world", ("--plot", "w.yaml", "--force"), ()),
        ("retry_onto_world", ("--retry", "w.yaml", "--force"), ()),
        ("out_is_plot", ("--out", "a.csv", "--plot", "a.csv", "--force"), ("a.csv",)),
        ("plot_is_retry", ("--plot", "p.png", "--retry", "p.png", "--force"), ("p.png",)),
        ("out_full_disk", ("--out", "/dev/full", "--force"), ()),
        ("out_parent_is_file", ("--out", "f/x.csv"), ()),
        ("plot_unwritable", ("--plot", "/proc/x.png"), ()),
        ("out_is_folder", ("--out", ".", "--force"), ()),
        ("out_unknown_format", ("--out", "o.txt"), ("o.txt",)),
    ):
        cs.append(Case(f"out_sweep_{k}", (*two, *opt), dict(files), 2, absent=absent))
    cs.append(
        Case(
            "out_sweep_retry_onto_starts_file",
            (*sweep, *one, "--starts-file", "s.csv", "--retry", "s.csv", "--force"),
            {"w.yaml": w, "s.csv": b"x1,x2\n-3,0\n"},
            2,
        )
    )
    return cs


# -- bags (issue 20): each bad bag of the report, through check and monitor --------------------------

_EPOCH = 1_734_567_890 * 1_000_000_000


def _bag(
    kind: str = "mcap",
    stamps: tuple[int, ...] = tuple(i * 100_000_000 for i in range(40)),
    frame: str = "map",
    topics: tuple[tuple[str, str], ...] = (("/odom", "nav_msgs/msg/Odometry"),),
    empty: tuple[str, ...] = (),
    cut: float | None = None,
    garble: bool = False,
) -> Writer:
    """A bag written by rosbags: ``topics`` (name, type) with a message at each of ``stamps`` (ns after
    2024-12-19; a straight run from the start to A), none on the ``empty`` ones; ``kind`` mcap or db3
    (the storage file of a ROS 2 bag, alone), bag (ROS 1), or dir (a ROS 2 bag folder); ``cut`` keeps
    that fraction of the file's bytes; ``garble`` overwrites its middle fifth with 0xff bytes."""

    def write(path: Path) -> None:
        import shutil
        import tempfile

        import numpy as np
        from rosbags.rosbag1 import Writer as Writer1
        from rosbags.rosbag2 import StoragePlugin
        from rosbags.rosbag2 import Writer as Writer2
        from rosbags.typesys import Stores, get_typestore

        ros1 = kind == "bag"
        store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
        ty = store.types

        def message(msgtype: str, ns: int, i: int) -> object:
            sec, nsec = divmod(_EPOCH + ns, 1_000_000_000)
            stamp = ty["builtin_interfaces/msg/Time"](sec, nsec)
            head = (
                ty["std_msgs/msg/Header"](0, stamp, frame)
                if ros1
                else ty["std_msgs/msg/Header"](stamp, frame)
            )
            x = -3.0 + 6.0 * i / max(1, len(stamps) - 1)
            pose = ty["geometry_msgs/msg/Pose"](
                ty["geometry_msgs/msg/Point"](x, 0.0, 0.0),
                ty["geometry_msgs/msg/Quaternion"](0.0, 0.0, 0.0, 1.0),
            )
            if msgtype == "nav_msgs/msg/Odometry":
                zero = ty["geometry_msgs/msg/Vector3"](0.0, 0.0, 0.0)
                return ty[msgtype](
                    head,
                    "base_link",
                    ty["geometry_msgs/msg/PoseWithCovariance"](pose, np.zeros(36)),
                    ty["geometry_msgs/msg/TwistWithCovariance"](
                        ty["geometry_msgs/msg/Twist"](zero, zero), np.zeros(36)
                    ),
                )
            if msgtype == "geometry_msgs/msg/PoseStamped":
                return ty[msgtype](head, pose)
            return ty["std_msgs/msg/String"](f"sample {i}")

        def serialise(m: object, msgtype: str) -> bytes:
            return bytes(store.serialize_ros1(m, msgtype) if ros1 else store.serialize_cdr(m, msgtype))

        with tempfile.TemporaryDirectory() as tmp:
            if ros1:
                made = Path(tmp) / "b.bag"
                with Writer1(made) as w1:
                    for name, msgtype in topics:
                        c1 = w1.add_connection(name, msgtype, typestore=store)
                        if name in empty:
                            continue
                        for i, ns in enumerate(stamps):
                            w1.write(
                                c1, _EPOCH + i * 100_000_000, serialise(message(msgtype, ns, i), msgtype)
                            )
            else:
                made = Path(tmp) / "b"
                plugin = StoragePlugin.SQLITE3 if kind == "db3" else StoragePlugin.MCAP
                with Writer2(made, version=9, storage_plugin=plugin) as w2:
                    conns = {n: w2.add_connection(n, t, typestore=store) for n, t in topics}
                    for i, ns in enumerate(stamps):
                        for name, msgtype in topics:
                            if name not in empty:
                                w2.write(
                                    conns[name],
                                    _EPOCH + i * 100_000_000,
                                    serialise(message(msgtype, ns, i), msgtype),
                                )
                if kind != "dir":
                    made = next(made.glob("*.db3" if kind == "db3" else "*.mcap"))
            if made.is_dir():
                shutil.copytree(made, path)
                return
            data = made.read_bytes()
            if garble:
                a, b = len(data) * 2 // 5, len(data) * 3 // 5
                data = data[:a] + b"\xff" * (b - a) + data[b:]
            path.write_bytes(data if cut is None else data[: int(len(data) * cut)])

    return write


def _bag_cases() -> list[Case]:
    """The bad bags of issue 20's report, each through ``check`` and ``monitor --follow``, and a good one."""
    w = world_text()
    mapped = world_text(frame="map")
    cs: list[Case] = []
    bags: list[tuple[str, str, Writer | bytes, tuple[str, ...], bytes, str | None, dict[str, str]]] = [
        # name, file, content, options, world, error text, environment
        ("good_mcap", "t.mcap", _bag(), (), w, None, {}),
        ("good_db3", "t.db3", _bag("db3"), (), w, None, {}),
        ("good_ros1", "t.bag", _bag("bag"), (), w, None, {}),
        ("good_folder", "t", _bag("dir"), (), w, None, {}),
        ("truncated_mcap", "t.mcap", _bag(cut=0.5), (), w, "t.mcap", {}),
        ("truncated_db3", "t.db3", _bag("db3", cut=0.5), (), w, "t.db3", {}),
        ("truncated_ros1", "t.bag", _bag("bag", cut=0.5), (), w, "t.bag", {}),
        ("truncated_header", "t.mcap", _bag(cut=0.001), (), w, "not a readable", {}),
        (
            "garbled_mcap",
            "t.mcap",
            _bag(stamps=tuple(i * 10_000_000 for i in range(4000)), garble=True),
            (),
            w,
            "t.mcap",
            {},
        ),
        (
            "garbled_db3",
            "t.db3",
            _bag("db3", stamps=tuple(i * 10_000_000 for i in range(400)), garble=True),
            (),
            w,
            "t.db3",
            {},
        ),
        (
            "garbled_ros1",
            "t.bag",
            _bag("bag", stamps=tuple(i * 10_000_000 for i in range(4000)), garble=True),
            (),
            w,
            "t.bag",
            {},
        ),
        ("not_a_bag_mcap", "t.mcap", GOOD_CSV, (), w, "not a readable ROS 2 bag or MCAP file", {}),
        ("not_a_bag_db3", "t.db3", b"SQLite format 3\x00" + bytes(200), (), w, "not a readable", {}),
        (
            "not_a_bag_ros1",
            "t.bag",
            b"#ROSBAG V2.0\n" + bytes(range(256)) * 4,
            (),
            w,
            "not a readable ROS 1 bag",
            {},
        ),
        ("not_a_bag_empty", "t.mcap", b"", (), w, "not a readable", {}),
        ("not_a_bag_binary", "t.bag", bytes(range(256)) * 40, (), w, "not a readable", {}),
        (
            "missing_topic",
            "t.mcap",
            _bag(),
            ("--topic", "/nope"),
            w,
            "no topic '/nope' in the bag; topics: /odom",
            {},
        ),
        (
            "no_pose_type",
            "t.mcap",
            _bag(topics=(("/chatter", "std_msgs/msg/String"),)),
            ("--topic", "/chatter"),
            w,
            "carries no pose",
            {},
        ),
        (
            "no_pose_topic",
            "t.db3",
            _bag("db3", topics=(("/chatter", "std_msgs/msg/String"),)),
            (),
            w,
            "no pose topic",
            {},
        ),
        (
            "stamps_backwards",
            "t.mcap",
            _bag(stamps=(0, 200_000_000, 100_000_000, 300_000_000)),
            (),
            w,
            "goes backwards",
            {},
        ),
        (
            "stamps_repeated",
            "t.bag",
            _bag("bag", stamps=(0, 100_000_000, 100_000_000, 300_000_000)),
            (),
            w,
            "repeats",
            {},
        ),
        (
            "empty_topic",
            "t.mcap",
            _bag(
                topics=(("/odom", "nav_msgs/msg/Odometry"), ("/pose", "geometry_msgs/msg/PoseStamped")),
                empty=("/pose",),
            ),
            ("--topic", "/pose"),
            w,
            "has no messages",
            {},
        ),
        ("one_message", "t.db3", _bag("db3", stamps=(0,)), (), w, "1 message", {}),
        (
            "frame_mismatch",
            "t.mcap",
            _bag(frame="odom"),
            (),
            mapped,
            "in frame 'odom', the world's frame is 'map'",
            {},
        ),
        (
            "several_pose_topics",
            "t.mcap",
            _bag(topics=(("/odom", "nav_msgs/msg/Odometry"), ("/pose", "geometry_msgs/msg/PoseStamped"))),
            (),
            w,
            "2 pose topics; choose one with --topic NAME",
            {},
        ),
        (
            "over_the_size_limit",
            "t.mcap",
            _bag(),
            (),
            w,
            "MITLNAV_MAX_BAG_BYTES",
            {"MITLNAV_MAX_BAG_BYTES": "1000"},
        ),
        ("tf_without_tf", "t.mcap", _bag(), ("--tf", "map:base_link"), w, "no /tf or /tf_static topic", {}),
        ("tf_garbage", "t.mcap", _bag(), ("--tf", "map"), w, "expected PARENT:CHILD", {}),
        ("stamp_garbage", "t.mcap", _bag(), ("--stamp", "wall"), w, None, {}),
        ("folder_without_metadata", "t", b"", (), w, "not a ROS 2 bag", {}),
    ]
    for name, file, content, opts, world, err, env in bags:
        files: dict[str, bytes | Writer] = {"w.yaml": world}
        setup: Writer | None = None
        if name == "folder_without_metadata":

            def setup(d: Path) -> None:
                (d / "t").mkdir()
                (d / "t" / "x.db3").write_bytes(b"junk")

        else:
            files[file] = content
        code = 0 if name.startswith("good_") else 2
        for cmd, argv in (
            ("check", ("check", "w.yaml", file, *opts)),
            ("monitor", ("monitor", "w.yaml", "--follow", file, *opts)),
        ):
            cs.append(Case(f"issue20_{cmd}_{name}", argv, dict(files), code, err, env=env, setup=setup))
    # viewer files out: never onto an input, never over a file without --force, all or nothing
    for k, opt, code in (
        ("onto_world", ("--rrd", "w.yaml", "--force"), 2),
        ("exists", ("--rrd", "old.rrd"), 2),
        ("folder", ("--rrd", ".", "--force"), 2),
        ("full_disk", ("--rrd", "/dev/full", "--force"), 2),
        ("missing_folder", ("--rrd", "no/such/r.rrd"), 2),
        ("good", ("--rrd", "r.rrd"), 0),
    ):
        cs.append(
            Case(
                f"issue20_simulate_rrd_{k}",
                ("simulate", "w.yaml", *opt),
                {"w.yaml": w, "old.rrd": b"my recording"},
                code,
                outputs=("r.rrd",),
            )
        )
    # a FIFO, a folder and a dangling link where a bag should be: refused at once
    for kind in ("fifo", "dangling"):
        cs.append(
            Case(
                f"issue20_check_{kind}_bag",
                ("check", "w.yaml", "t.mcap"),
                {"w.yaml": w},
                2,
                setup=_special(kind, "t.mcap"),
            )
        )
    return cs


CASES: list[Case] = [
    *_issue_cases(),
    *_spec_cases(),
    *_world_cases(),
    *_csv_cases(),
    *_output_cases(),
    *_stream_cases(),
    *_special_input_cases(),
    *_option_cases(),
    *_bag_cases(),
]


def selected(full: bool) -> list[Case]:
    """The cases to run: all of them when ``full`` (CI), else the numbered reports and every third other
    light case (the default test run, kept to a few tens of seconds)."""
    if full:
        return list(CASES)
    reports = ("issue11_", "issue20_")
    others = [c for c in CASES if not c.name.startswith(reports) and not c.heavy]
    return [c for c in CASES if c.name.startswith(reports)] + others[::3]


assert len({c.name for c in CASES}) == len(CASES), "case names must be unique"
