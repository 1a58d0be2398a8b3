"""What reading a file costs: bounded by the input, no fixed costs a small file pays
for nothing.

Never a wall-clock limit (see scaling.py): how the time grows between two sizes taken side by
side, the peak memory (tracemalloc) per candela value, the Python lines a read runs. The files
are built here, by repeating bytes (tests/ies_text.py: ies_grid, ldt_grid), and every number
read is compared with what float() makes of its text.
"""

from __future__ import annotations

import tracemalloc
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from ies_text import ies_grid, ies_text, ldt_grid
from scaling import python_lines, time_ratio

import usdies
from usdies.formats.limits import MAX_ANGLES, MAX_FILE_BYTES, MAX_VALUES

MEMORY_PER_VALUE = 16
"""Bytes of memory a read may take per candela value at a corner of the limits, on top of
the file's bytes (the README states it): the float64 table is 8 of them; splitting the text
into tokens first took some 70."""


def read(data: bytes, fmt: str) -> usdies.PhotometricProfile:
    return usdies.read_profile(data, format=fmt)


def peak_bytes(call: Callable[[], object]) -> int:
    """The peak of the memory `call` allocates (tracemalloc), bytes."""
    tracemalloc.start()
    try:
        call()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def assert_grid(p: usdies.PhotometricProfile, rows_axis: np.ndarray, values_axis: np.ndarray,
                rows: np.ndarray) -> None:
    """The profile holds the angles and the two alternating candela rows it was built of."""
    np.testing.assert_array_equal(p.horizontal_angles, rows_axis)
    np.testing.assert_array_equal(p.vertical_angles, values_axis)
    assert p.candela.shape == (rows_axis.size, values_axis.size)
    np.testing.assert_array_equal(p.candela[0::2], np.broadcast_to(rows[0], p.candela[0::2].shape))
    np.testing.assert_array_equal(p.candela[1::2], np.broadcast_to(rows[1], p.candela[1::2].shape))


# -- the corners of the limits ---------------------------------------------------
def test_the_largest_table_in_the_largest_file_reads_in_memory_proportional_to_it() -> None:
    # the largest corner, once: 100,000 horizontal angles (the most on an axis) x 100, 10
    # million values (the most in a table) in a file just under 64 MiB (the largest read).
    # Splitting its text into tokens first took 690 MB; the table itself is 80 MB
    data, vert, horiz, rows = ies_grid(100, MAX_ANGLES, wide=True)
    assert MAX_FILE_BYTES - 4 * 2**20 < len(data) <= MAX_FILE_BYTES
    assert 100 * MAX_ANGLES == MAX_VALUES
    out: list[usdies.PhotometricProfile] = []
    peak = peak_bytes(lambda: out.append(read(data, "ies")))
    assert peak < MEMORY_PER_VALUE * MAX_VALUES
    assert_grid(out[0], horiz, vert, rows)


@pytest.mark.parametrize("fmt, build", [
    ("ies", lambda: ies_grid(MAX_ANGLES, 10)),     # the most vertical angles
    ("ies", lambda: ies_grid(10, MAX_ANGLES)),     # the most horizontal angles
    ("eulumdat", lambda: ldt_grid(MAX_ANGLES, 10)),  # the most C planes
    ("eulumdat", lambda: ldt_grid(10, MAX_ANGLES)),  # the most gamma angles
], ids=["ies-vertical", "ies-horizontal", "ldt-c-planes", "ldt-gamma"])
def test_either_axis_at_its_limit_reads_in_memory_proportional_to_the_values(
        fmt: str, build: Callable[[], tuple[bytes, np.ndarray, np.ndarray, np.ndarray]]) -> None:
    data, first, second, rows = build()
    out: list[usdies.PhotometricProfile] = []
    peak = peak_bytes(lambda: out.append(read(data, fmt)))
    p = out[0]
    assert p.candela.size == 10 * MAX_ANGLES
    # a million values: 8 MB of table, and the blocks being read (a few MB whatever the file)
    assert peak < MEMORY_PER_VALUE * p.candela.size
    if fmt == "ies":  # ies_grid: (vertical, horizontal); ldt_grid: (C planes, gamma)
        assert_grid(p, second, first, rows)
    else:
        assert_grid(p, first, second, rows)


@pytest.mark.parametrize("fmt, build", [
    ("ies", lambda n: ies_grid(100, n)),
    ("ies", lambda n: ies_grid(n, 100)),
    ("eulumdat", lambda n: ldt_grid(n, 100)),
    ("eulumdat", lambda n: ldt_grid(100, n)),
], ids=["ies-rows", "ies-columns", "ldt-planes", "ldt-gammas"])
def test_reading_time_grows_as_the_values_do(
        fmt: str, build: Callable[[int], tuple[bytes, np.ndarray, np.ndarray, np.ndarray]]) \
        -> None:
    # 10 times the values (100,000 to a million, one axis growing) take about 10 times as
    # long: a quadratic path would take 100 times, a per-value Python loop shows in the lines
    small, big = build(1_000)[0], build(10_000)[0]
    assert time_ratio(lambda: read(small, fmt), lambda: read(big, fmt)) < 30
    grown = python_lines(lambda: read(big, fmt)) - python_lines(lambda: read(small, fmt))
    assert grown < 900_000 / 100  # under 1 line per 100 values added


def test_more_lines_are_joined_in_linear_time() -> None:
    # each [MORE] line was joined onto the value read so far, a copy of it
    # every time: 20,000 continuation lines took 3.1 s, 80,000 (5.5 MB) 56 s. 8 times the
    # lines take 64 times as long when quadratic, about 8 times when linear
    def data(n: int) -> bytes:
        return (b"IESNA:LM-63-2002\n[TEST] first\n"
                + b"".join(b"[MORE] continuation line %d of the test keyword\n" % k
                           for k in range(n))
                + b"[MANUFAC] m\nTILT=NONE\n1 1000 1 1 1 1 2 0 0 0 1 1 0\n0\n0\n10\n")

    small, big = data(2_000), data(16_000)
    p = read(big, "ies")
    assert p.keyword("TEST") == "\n".join(
        ["first"] + [f"continuation line {k} of the test keyword" for k in range(16_000)])
    assert p.keywords[-1] == ("MANUFAC", "m") and len(p.keywords) == 2
    assert time_ratio(lambda: read(small, "ies"), lambda: read(big, "ies")) < 32


# -- what a small file costs -----------------------------------------------------
def test_reading_a_small_file_by_path_allocates_about_its_size(tmp_path: Path) -> None:
    # every read asked the file for 64 MiB + 1 bytes, and Python allocated (and gave back)
    # that much for a file of 1 KB: a fixed cost of 15 microseconds, and 64 MiB at the peak
    path = tmp_path / "small.ies"
    path.write_bytes(ies_text().encode())
    usdies.read_profile(path)
    peak = peak_bytes(lambda: usdies.read_profile(path))
    assert peak < 256 * 1024
    assert usdies.read_profile(path).candela.tolist() == [[100.0, 101.0, 102.0]]


def test_a_file_that_grows_while_read_is_read_whole_up_to_the_limit(tmp_path: Path,
                                                                   monkeypatch: pytest.MonkeyPatch
                                                                   ) -> None:
    # the reader asks for the size stat gave plus one, then reads on to the end: a file
    # larger than stat said (appended to meanwhile) is read whole
    import os

    from usdies.formats import source

    path = tmp_path / "grows.ies"
    text = ies_text(trailer="")
    path.write_bytes(text.encode())
    real_stat = os.stat

    def stale_stat(p: object, *args: object, **kw: object) -> os.stat_result:
        st = real_stat(p, *args, **kw)
        if str(p) == str(path):  # as if stat ran before the last 20 bytes were written
            return os.stat_result((st.st_mode, *st[1:6], st.st_size - 20, *st[7:]))
        return st

    monkeypatch.setattr(source.os, "stat", stale_stat)
    p = usdies.read_profile(path)
    assert p.candela.tolist() == [[100.0, 101.0, 102.0]] and not p.diagnostics


@pytest.mark.parametrize("fmt", ["ies", "eulumdat"])
def test_a_read_runs_as_many_python_lines_whatever_the_number_of_values(fmt: str) -> None:
    # the cost of a read in Python lines (no machine load changes them) does not grow with
    # the file: a file 180 to 270 times larger runs no more than a tenth more lines, the values
    # converted in a few numpy calls and the checks on them vectorised
    small, big = (ies_grid(5, 3)[0], ies_grid(181, 73)[0]) if fmt == "ies" else \
        (ldt_grid(4, 5)[0], ldt_grid(72, 181)[0])
    assert len(big) > 150 * len(small)
    read(small, fmt), read(big, fmt)   # (warm: first-call imports are not the read's)
    assert python_lines(lambda: read(big, fmt)) <= 1.1 * python_lines(lambda: read(small, fmt))


def test_a_header_of_a_million_odd_lines_costs_lines_not_diagnostics() -> None:
    """Label lines (no brackets) each deserve a warning; a file of nothing else keeps the
    first 100 and says more follow, counts lines in one pass, and grows linearly."""
    import io

    from usdies.formats.limits import MAX_DIAGNOSTICS_PER_CODE

    head, sep, rest = ies_text().encode().partition(b"TILT=NONE")

    def file(lines: int) -> bytes:
        return head + b"a label line without brackets\n" * lines + sep + rest

    small, big = file(20_000), file(160_000)
    p = usdies.read_profile(io.BytesIO(big), format="ies")
    labels = [d for d in p.diagnostics if d.code == "label-line"]
    assert len(labels) == MAX_DIAGNOSTICS_PER_CODE + 1
    assert "more label-line diagnostics follow" in labels[-1].message
    assert labels[0].line is not None and labels[-1].line == labels[0].line + 100
    tracemalloc.start()
    usdies.read_profile(io.BytesIO(big), format="ies")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 4 * len(big) + 2_000_000, peak           # no object per line kept
    ratio = time_ratio(lambda: usdies.read_profile(io.BytesIO(small), format="ies"),
                       lambda: usdies.read_profile(io.BytesIO(big), format="ies"), repeats=3)
    assert ratio < 16, ratio                                # 8x the lines: linear, not 64x
