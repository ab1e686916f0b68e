"""Safe file I/O (mitlnav.files): capped reading, strict numbers, output checks, all-or-nothing writes."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mitlnav.errors import FileError
from mitlnav.files import SPEC_LIMIT, Limit, Staging, check_outputs, read_text, strict_float, write_text


def test_reading_dev_zero_stops_at_the_cap() -> None:
    with pytest.raises(FileError, match="MITLNAV_MAX_SPEC_BYTES"):
        read_text("/dev/zero", SPEC_LIMIT)


def test_the_cap_is_raised_by_its_environment_variable(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    p = tmp_path / "s.mitl"
    p.write_bytes(b"x" * 100)
    small = Limit("spec", 99)
    with pytest.raises(FileError, match="limit of 99 bytes"):
        read_text(p, small)
    monkeypatch.setenv("MITLNAV_MAX_SPEC_BYTES", "100")
    assert read_text(p, small) == "x" * 100


def test_a_bom_is_dropped_and_bad_utf8_named_with_its_line(tmp_path: Path) -> None:
    p = tmp_path / "s.mitl"
    p.write_bytes(b"\xef\xbb\xbfF[0, 5] A\n")
    assert read_text(p, SPEC_LIMIT) == "F[0, 5] A\n"
    p.write_bytes(b"ok\nbad \xff\n")
    with pytest.raises(FileError, match="line 2"):
        read_text(p, SPEC_LIMIT)


def test_a_fifo_without_a_writer_reads_as_empty(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    assert read_text(fifo, SPEC_LIMIT) == ""


@pytest.mark.parametrize("text", ["5_0", "0x10", "１", "٥", "1e", "--1", "", " ", "1 2"])
def test_strict_float_refuses_what_float_would_stretch(text: str) -> None:
    with pytest.raises(ValueError):
        strict_float(text)


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_strict_float_reads_what_repr_writes(v: float) -> None:
    assert strict_float(repr(v)) == v


def test_outputs_are_checked_against_inputs_links_and_each_other(tmp_path: Path) -> None:
    spec = tmp_path / "s.mitl"
    spec.write_text("F[0, 5] A\n")
    os.link(spec, tmp_path / "h.mitl")
    os.symlink("s.mitl", tmp_path / "l.mitl")
    os.symlink("nowhere/x", tmp_path / "d.txt")
    for out, why in (
        ("h.mitl", "input"),
        ("l.mitl", "input"),
        ("./s.mitl", "input"),
        ("d.txt", "dangling"),
        ("nope/x.txt", "does not exist"),
    ):
        with pytest.raises(FileError, match=why):
            check_outputs([tmp_path / out], [spec], force=True)
    with pytest.raises(FileError, match="two outputs"):
        check_outputs([tmp_path / "a.csv", tmp_path / "." / "a.csv"], [spec], force=True)
    check_outputs([tmp_path / "new.csv"], [spec], force=False)


def test_staging_leaves_nothing_behind_on_failure(tmp_path: Path) -> None:
    a, b = tmp_path / "a.csv", tmp_path / "b.png"
    b.write_text("old")
    with pytest.raises(RuntimeError), Staging() as st:
        st.temp(a).write_text("new a")
        st.temp(b).write_text("new b")
        raise RuntimeError("drawing failed")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.png"]
    assert b.read_text() == "old"
    with Staging() as st:
        st.temp(a).write_text("new a")
        st.temp(b).write_text("new b")
    assert a.read_text() == "new a" and b.read_text() == "new b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.png"]


def test_a_write_error_names_the_target(tmp_path: Path) -> None:
    with pytest.raises(FileError, match="out.txt"):
        with Staging() as st:
            st.temp(tmp_path / "out.txt")
            raise OSError(28, "No space left on device")
    assert list(tmp_path.iterdir()) == []
    write_text(tmp_path / "ok.txt", "fine")
    assert (tmp_path / "ok.txt").read_text() == "fine"
