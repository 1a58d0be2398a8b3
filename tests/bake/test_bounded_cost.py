"""Cost bounded by the input: integrating and baking a profile costs time and memory
in proportion to its candela table, at the corners of the limits too, and a tolerance no
texture can meet is clamped and reported, not searched for at every size.

No wall-clock limits (see scaling.py): time is measured against one numpy pass over the same
table, side by side (:func:`scaling.time_ratio`), memory as tracemalloc's peak per candela
value, and the Python lines run against a smaller table of the same shape. The profiles are
analytic, I = A (1 + k cos C sin gamma) on full-circle grids: the bilinear interpolant of the
constant integrates exactly and the cos C term to zero, so the flux is 4 pi A whatever the grid.
"""

from __future__ import annotations

import json
import math
import tracemalloc
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest
from scaling import python_lines, time_ratio

import usdies
from usdies import bake, make_profile
from usdies.photometry import luminous_flux

A = 100.0
"""Candela of the analytic profiles' constant part."""
MAX_VALUES = 10_000_000
"""The readers' limit on candela values (README: running unattended)."""
MAX_ANGLES = 100_000
"""The readers' limit on the angles of either axis."""


def grid(nv: int, nh: int, k: float = 0.5) -> usdies.PhotometricProfile:
    """nv vertical angles over 0..180 by nh horizontal ones over the full circle (the closing
    360 plane left out, as files do), I = A (1 + k cos C sin gamma)."""
    v = np.linspace(0.0, 180.0, nv) if nv > 1 else np.array([0.0])
    h = np.linspace(0.0, 360.0, nh, endpoint=False) if nh > 1 else np.array([0.0])
    cd = A * (1.0 + k * np.cos(np.radians(h))[:, None] * np.sin(np.radians(v))[None, :])
    return make_profile(v, h, cd)


def integrate_and_bake(p: usdies.PhotometricProfile, folder: Path) -> usdies.BakeResult:
    luminous_flux(p)
    return usdies.bake_profile(p, folder / "t")


def traced_peak(call: object) -> int:
    """tracemalloc's peak of the Python heap (numpy arrays included) while `call` runs, bytes."""
    tracemalloc.start()
    try:
        call()  # type: ignore[operator]
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


PASSES = 500
"""A bake of one of the largest tables may cost this many numpy passes over the table (one
pass: its maximum; measured: 20 to 140; before, 2,000 for 100 x 100,000: 10.8 s and 2.4 GB)."""
FIXED_BYTES = 64 * 2**20
"""Heap a bake may take whatever the table (its textures and test directions), bytes."""
BYTES_PER_VALUE = 4
"""Heap a bake and its integral may take per candela value beyond that, bytes (measured: 3.5;
blocks of rows keep every temporary a fixed size, so it falls as tables grow)."""


@pytest.mark.parametrize("nv,nh", [(100, MAX_ANGLES), (MAX_ANGLES, 100), (3200, 3125)],
                         ids=["largest-horizontal-axis", "largest-vertical-axis",
                              "largest-total-square"])
def test_the_largest_tables_integrate_and_bake_in_proportion_to_their_values(
        tmp_path: Path, nv: int, nh: int) -> None:
    p = grid(nv, nh)
    assert p.candela.size == MAX_VALUES
    p.sha256  # noqa: B018  (hashed once, as a read profile's bytes are: not the bake's cost)
    r = integrate_and_bake(p, tmp_path)
    assert luminous_flux(p).value == pytest.approx(4 * math.pi * A, rel=1e-12)
    assert r.layout == "2d" and r.met_tolerance and r.unreachable is None
    assert r.max_intensity == pytest.approx(A * 1.5, rel=1e-3)
    peak = traced_peak(lambda: integrate_and_bake(p, tmp_path))
    assert peak <= FIXED_BYTES + BYTES_PER_VALUE * p.candela.size, peak / p.candela.size
    ratio = time_ratio(lambda: p.candela.max(), lambda: integrate_and_bake(p, tmp_path),
                       repeats=2)
    assert ratio <= PASSES, f"{ratio:.0f} passes over the table"


@pytest.mark.parametrize("nv,nh", [(2, MAX_ANGLES), (10, MAX_ANGLES), (1, MAX_ANGLES),
                                   (MAX_ANGLES, 1)],
                         ids=["two-vertical", "ten-vertical", "one-vertical", "rotational"])
def test_the_thin_corners_of_the_limits_bake_in_proportion_too(tmp_path: Path, nv: int,
                                                               nh: int) -> None:
    """Few vertical angles and the most planes: many test directions share each cell of the
    vertical grid, where every plane was evaluated at every direction (100,000 planes x 1,024
    directions); a single vertical angle; a single plane of the most vertical angles."""
    p = grid(nv, nh)
    r = integrate_and_bake(p, tmp_path)
    flux = luminous_flux(p).value
    if nv == 1:
        assert flux == 0.0                       # light on one cone measures no solid angle
    elif nh == 1:
        # one plane, C = 0: I = A (1 + k sin g), whose flux is 2 pi A (2 + k pi / 2); the
        # interpolant's error on a 0.0018-degree grid is of order 1e-10
        assert flux == pytest.approx(2 * math.pi * A * (2 + 0.5 * math.pi / 2), rel=1e-9)
        assert r.layout == "1d"
    else:   # 100,000 planes summed in turn: rounding of order 1e5 x 1e-16
        assert flux == pytest.approx(4 * math.pi * A, rel=1e-10)
    if nv == 2:                                  # sin 0 = sin 180 = 0: every plane is A
        assert r.layout == "1d" and r.error == 0.0
    peak = traced_peak(lambda: integrate_and_bake(p, tmp_path))
    assert peak <= FIXED_BYTES + BYTES_PER_VALUE * p.candela.size, peak / p.candela.size


def test_python_lines_do_not_grow_with_the_planes(tmp_path: Path) -> None:
    """The table is handled in blocks of rows: 30 times the planes runs a few more blocks, not
    a Python loop over planes (both tables are past the size that evaluates every plane at
    every test direction at once)."""
    small, big = grid(100, 3000), grid(100, 90_000)
    few = python_lines(lambda: integrate_and_bake(small, tmp_path))
    many = python_lines(lambda: integrate_and_bake(big, tmp_path))
    assert many <= 3 * few, (few, many)


def test_the_blocked_1d_view_of_a_large_table_is_the_every_plane_one(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Past :data:`usdies.bake._DENSE_1D` the 1D error's sums over the planes come from sums of
    the table and its largest and smallest plane from the envelope search; forced onto small
    tables they agree with evaluating every plane at every test direction: smooth planes,
    planes crossing each other (the envelope's hard case: every plane on it somewhere),
    repeated values, one or two vertical angles (every direction in one cell)."""
    rng = np.random.default_rng(7)
    g = bake._test_rows()[0]
    theta = np.linspace(0.0, math.pi / 2, 40)
    crossing = np.empty((40, 6))
    crossing[:, 0::2] = 100 * np.cos(theta)[:, None]
    crossing[:, 1::2] = 100 * np.sin(theta)[:, None]
    cases = [
        make_profile(np.linspace(0, 180, 37), np.arange(0, 360, 10.0), rng.random((36, 37))),
        make_profile(np.linspace(0, 90, 6), np.linspace(0, 360, 40, endpoint=False), crossing),
        make_profile([0, 30, 90, 180], np.arange(0, 181, 15.0),
                     np.round(rng.random((13, 4)) * 4) * 25),
        make_profile([0, 180], np.arange(0, 360, 5.0), rng.random((72, 2))),
        make_profile([40], np.arange(0, 91, 10.0), rng.random((10, 1))),
    ]
    for p in cases:
        monkeypatch.setattr(bake, "_DENSE_1D", 1 << 20)
        dense = bake._plane_stats(p, g)
        monkeypatch.setattr(bake, "_DENSE_1D", 0)
        blocked = bake._plane_stats(p, g)
        assert blocked[0] == dense[0]
        for a, b in zip(dense[1:], blocked[1:], strict=True):
            np.testing.assert_allclose(b, a, rtol=0, atol=1e-12 * max(1.0, np.abs(a).max()))
    # and the crossing planes' envelope, against its closed form: plane p is 100 (cos q_p,
    # sin q_p) at the ends of each cell (or swapped), so at a fraction t of a cell the
    # largest is 100 sqrt((1 - t)^2 + t^2) (at tan q = t / (1 - t); the planes are 90/39
    # degrees apart: within 1 - cos(1.2 degrees)) and the smallest 100 min(1 - t, t) (q = 0
    # or 90, which are planes)
    monkeypatch.setattr(bake, "_DENSE_1D", 0)
    _, _, _, top, bottom = bake._plane_stats(cases[1], g)
    inside = g <= 90.0
    t = (g[inside] % 18.0) / 18.0
    np.testing.assert_allclose(top[inside], 100 * np.sqrt((1 - t) ** 2 + t ** 2), rtol=2.5e-4)
    assert np.all(top[inside] <= 100 * np.sqrt((1 - t) ** 2 + t ** 2) * (1 + 1e-12))
    np.testing.assert_allclose(bottom[inside], 100 * np.minimum(1 - t, t), rtol=1e-12,
                               atol=1e-10)


def test_an_unreachable_tolerance_is_clamped_reported_and_not_searched_for(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """photometric:bake:tolerance = 1e-12 (8 lights took 45 s): every 2:1 size is
    tried, then the largest tall and wide textures; as none reaches it, the tolerance is clamped
    to the best error they reach, only textures with the best one's rows or columns are tried
    for fewer bytes, and the result says so once. The texture is the most accurate there is:
    no size of either list does better (every one measured here as a reference)."""
    v = np.arange(0, 181, 10.0)
    h = np.arange(0, 360, 20.0)
    p = make_profile(v, h, 100 + 90 * np.cos(np.radians(h))[:, None]
                     * np.sin(np.radians(v))[None, :])
    tried: list[object] = []
    texels = bake._Evaluator2D.texels

    def recording(self: bake._Evaluator2D, shape: int | tuple[int, int]) -> np.ndarray:
        tried.append(shape)
        return texels(self, shape)

    monkeypatch.setattr(bake._Evaluator2D, "texels", recording)
    r = usdies.bake_profile(p, tmp_path / "t", tolerance=1e-12)
    tall = [s for s in tried if isinstance(s, tuple)]
    assert set(bake._LARGEST_2D) <= set(tall) and len(tall) == len(set(tall))   # each once
    ev = bake._Evaluator2D(p)
    errors = {n: ev.error(ev.texels(n)) for n in bake._LARGEST_2D}
    rows, cols = min(errors, key=errors.__getitem__)
    assert all(n in errors or n[0] == rows or n[1] == cols for n in tall), tall
    assert len(tall) < len(bake._TALL_2D)
    assert not r.met_tolerance and r.unreachable is not None
    assert "1e-12" in r.unreachable and f"{r.error:.3g}" in r.unreachable
    assert f"{r.width} x {r.height} {r.dtype}" in r.unreachable and r.dtype == "float"
    monkeypatch.undo()
    every = [ev.error(ev.texels(n)) for n in bake._HEIGHTS_2D + bake._TALL_2D]
    assert r.error <= min(every) * (1 + 1e-9)
    meta = json.loads(oiio.ImageInput.open(r.path).spec().getattribute("ImageDescription"))
    assert meta["usdies:unreachable"] == r.unreachable
    met = usdies.bake_profile(p, tmp_path / "ok")
    assert met.met_tolerance and met.unreachable is None
