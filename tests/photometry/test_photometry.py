"""Sampling and flux on analytic profiles with independently computed references."""

from __future__ import annotations

import math

import numpy as np
import pytest
from corpus import corpus_files, require_corpus
from scipy import integrate

import usdies
from usdies import Symmetry, make_profile
from usdies.photometry import beam_angles, intensity, intensity_at, luminous_flux, max_intensity


def interpolant_flux_rotational(v: np.ndarray, row: np.ndarray) -> float:
    """2 pi x the integral of the piecewise-linear interpolant x sin(gamma), by adaptive
    quadrature on each cell: an independent reference for the closed form."""
    total = 0.0
    for a, b, fa, fb in zip(v[:-1], v[1:], row[:-1], row[1:], strict=True):
        ra, rb = math.radians(a), math.radians(b)

        def f(g: float, ra: float = ra, rb: float = rb, fa: float = fa, fb: float = fb) -> float:
            t = (g - ra) / (rb - ra)
            return (fa * (1 - t) + fb * t) * math.sin(g)

        total += integrate.quad(f, ra, rb, epsabs=0, epsrel=1e-13)[0]
    return 2 * math.pi * total


UNEVEN = np.array([0, 1, 2.5, 5, 10, 15, 22.5, 30, 45, 60, 67.5, 75, 85, 90, 120, 150, 180.0])


def test_isotropic_flux_is_four_pi_i() -> None:
    p = make_profile(UNEVEN, [0], np.full((1, UNEVEN.size), 100.0))
    assert luminous_flux(p).value == pytest.approx(4 * math.pi * 100, rel=1e-12)


@pytest.mark.parametrize("n", [1, 2, 5, 20, 100, 1000])
def test_cos_n_exact_equals_integral_of_its_interpolant(n: int) -> None:
    v = np.concatenate([np.linspace(0, 10, 41), np.linspace(11, 90, 80)])
    row = np.cos(np.radians(v)) ** n * 1000
    p = make_profile(v, [0], row[None, :])
    ref = interpolant_flux_rotational(v, row)
    assert luminous_flux(p).value == pytest.approx(ref, rel=1e-9)
    # and to the analytic flux of cos^n (2 pi I0 / (n + 1)) as the grid allows
    assert luminous_flux(p).value == pytest.approx(2 * math.pi * 1000 / (n + 1), rel=2e-2)


def test_hard_edged_cone() -> None:
    v = np.array([0, 20, 20.001, 180.0])
    p = make_profile(v, [0], [[500, 500, 0, 0]])
    ref = interpolant_flux_rotational(v, np.array([500, 500, 0, 0.0]))
    assert luminous_flux(p).value == pytest.approx(ref, rel=1e-9)
    assert ref == pytest.approx(2 * math.pi * 500 * (1 - math.cos(math.radians(20))), rel=1e-4)


def asymmetric() -> usdies.PhotometricProfile:
    v = np.arange(0, 181, 15.0)
    h = np.arange(0, 360, 30.0)            # 0..330: the closing 360 is missing
    cand = 100 + 80 * np.cos(np.radians(h))[:, None] * np.sin(np.radians(v))[None, :] \
        + 30 * np.sin(np.radians(h))[:, None]
    return make_profile(v, h, np.clip(cand, 0, None))


def test_axis_convention_on_an_asymmetric_profile() -> None:
    p = asymmetric()
    d = np.array([[0, 0, -1], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0], [0, 0, 1]], float)
    i = intensity(p, d)
    c = p.candela
    gamma90 = list(p.vertical_angles).index(90)
    assert i[0] == pytest.approx(c[0, 0])                    # -Z is gamma 0
    assert i[1] == pytest.approx(c[0, gamma90])              # +X is C0
    assert i[2] == pytest.approx(c[3, gamma90])              # +Y is C90
    assert i[3] == pytest.approx(c[6, gamma90])              # -X is C180
    assert i[4] == pytest.approx(c[9, gamma90])              # -Y is C270
    assert i[5] == pytest.approx(c[0, -1])                   # +Z is gamma 180
    assert i[1] > i[3] and i[2] > i[4]


def test_missing_360_is_closed_with_the_0_plane() -> None:
    p = asymmetric()
    mid = intensity_at(p, 345.0, 45.0)
    assert mid == pytest.approx(0.5 * (p.candela[-1, 3] + p.candela[0, 3]))
    assert intensity_at(p, 359.999999, 45.0) == pytest.approx(p.candela[0, 3], rel=1e-6)


def test_symmetries_expand_with_shared_planes_once() -> None:
    v = np.array([0, 45, 90.0])
    quad = make_profile(v, [0, 30, 90], [[10, 20, 30], [40, 50, 60], [70, 80, 90]])
    assert quad.symmetry is Symmetry.QUADRANT
    for c in (30, 150, 210, 330):
        assert intensity_at(quad, c, 45) == pytest.approx(50)
    assert intensity_at(quad, 180, 45) == pytest.approx(20)
    bil = make_profile(v, [0, 90, 180], [[1, 2, 3], [4, 5, 6], [7, 8, 9]])
    assert intensity_at(bil, 270, 90) == pytest.approx(6)
    assert intensity_at(bil, 315, 0) == pytest.approx(intensity_at(bil, 45, 0))
    b9 = make_profile(v, [90, 180, 270], [[1, 2, 3], [4, 5, 6], [7, 8, 9]])
    assert b9.symmetry is Symmetry.BILATERAL_90_270
    # mirrored about the 90-270 plane: C0 is C180, C30 is C150, C330 is C210
    assert intensity_at(b9, 0, 45) == pytest.approx(5)
    assert intensity_at(b9, 30, 45) == pytest.approx(intensity_at(b9, 150, 45))
    assert intensity_at(b9, 330, 45) == pytest.approx(intensity_at(b9, 210, 45))
    # exact flux equals that of the fully expanded 0-360 table
    full_h = np.arange(0, 361, 90.0)
    full = make_profile(v, full_h, [[4, 5, 6], [1, 2, 3], [4, 5, 6], [7, 8, 9], [4, 5, 6]])
    b9b = make_profile(v, [90, 180, 270], [[1, 2, 3], [4, 5, 6], [7, 8, 9]])
    assert luminous_flux(b9b).value == pytest.approx(luminous_flux(full).value, rel=1e-12)


def test_zero_outside_the_measured_vertical_range() -> None:
    down = make_profile([0, 45, 90], [0], [[100, 80, 60]])
    assert intensity_at(down, 0, 90) == pytest.approx(60)
    assert intensity_at(down, 0, 90.5) == 0 and intensity_at(down, 0, 170) == 0
    up = make_profile([90, 135, 180], [0], [[60, 80, 100]])
    assert intensity_at(up, 0, 89.9) == 0 and intensity_at(up, 0, 180) == pytest.approx(100)


def test_partial_horizontal_range_is_zero_elsewhere() -> None:
    p = make_profile([0, 90], [0, 30, 60], [[1, 1], [2, 2], [3, 3]])
    assert p.symmetry is Symmetry.PARTIAL
    assert intensity_at(p, 45, 10) > 0 and intensity_at(p, 90, 10) == 0


def test_tilt_applied_at_a_given_angle() -> None:
    tilt = usdies.Tilt("include", 1, np.array([0, 45, 90.0]), np.array([1, 0.8, 0.5]))
    p = make_profile([0, 90], [0], [[100, 50]], tilt=tilt)
    assert intensity_at(p, 0, 0, tilt=45) == pytest.approx(80)
    assert intensity_at(p, 0, 0, tilt=67.5) == pytest.approx(65)
    assert luminous_flux(p, tilt=90).value == pytest.approx(0.5 * luminous_flux(p).value)
    assert max_intensity(p, tilt=45) == pytest.approx(80)


@pytest.mark.parametrize("method", ["monte-carlo", "stratified", "sobol"])
def test_sampling_methods_agree_with_exact_within_their_error(method: str) -> None:
    p = asymmetric()
    exact = luminous_flux(p).value
    r = luminous_flux(p, method, samples=200_000, seed=3)
    assert abs(r.value - exact) < 5 * r.error + 1e-9
    assert r.error < 0.01 * exact and r.converged
    again = luminous_flux(p, method, samples=200_000, seed=3)
    assert again.value == r.value                         # seeded: reproducible


def test_few_samples_on_a_narrow_beam_are_not_converged() -> None:
    v = np.linspace(0, 2, 21)
    row = np.cos(np.radians(v) * 45) * 1e5
    p = make_profile(np.append(v, 180), [0], [np.append(row.clip(0), 0)])
    exact = luminous_flux(p).value
    for seed in range(20):
        r = luminous_flux(p, "monte-carlo", samples=500, seed=seed)
        if abs(r.value - exact) > r.error:
            assert not r.converged
        assert not r.converged            # at most a handful of samples land in the beam


def test_beam_and_field_angles_of_a_gaussian_spot() -> None:
    v = np.linspace(0, 90, 361)
    sigma = 10 / math.sqrt(math.log(2))       # 50% at 10 degrees from nadir
    p = make_profile(v, [0], [np.exp(-((v / sigma) ** 2)) * 1000])
    beam = beam_angles(p)
    assert beam.c0_c180 == pytest.approx(20, abs=0.01) and beam.c90_c270 == beam.c0_c180
    field = beam_angles(p, 0.1)
    assert field.c0_c180 == pytest.approx(2 * sigma * math.sqrt(math.log(10)), abs=0.01)


def test_batwing_is_measured_about_its_peak() -> None:
    """Hand-read: the lobe peaks at 30 degrees (100 cd) with 10 cd at nadir. The beam runs
    from its maximum outwards to 50 cd: at 60 degrees (a stored value) on one side; on the
    nadir side, where the monotone cubic has flat tops at 0 and 30 degrees,
    10 + 90 (3 t^2 - 2 t^3) = 50 at gamma = 30 t; the bilinear reading crosses at 13 1/3."""
    p = make_profile([0, 30, 60, 90], [0], [[10, 100, 50, 0]])
    b = beam_angles(p)
    t = float(np.roots([-2.0, 3.0, 0.0, -4.0 / 9.0])[1].real)
    assert 0 < t < 1 and 3 * t * t - 2 * t ** 3 == pytest.approx(4 / 9, abs=1e-14)
    assert b.c0_c180_axis == 30.0 and b.c0_c180_peak == 100.0
    assert b.c0_c180_edges == pytest.approx((30 * t, 60.0), abs=1e-9)
    assert b.c0_c180 == pytest.approx(60 - 30 * t, abs=1e-9) and b.c90_c270 == b.c0_c180
    lin = beam_angles(p, interpolation="linear")
    assert lin.c0_c180_edges == pytest.approx((40 / 3, 60.0), abs=1e-9)


# -- types A and B ------------------------------------------------------------------------------
def direction_b(h: float, v: float) -> np.ndarray:
    h, v = math.radians(h), math.radians(v)
    return np.array([math.cos(h) * math.sin(v), -math.sin(h), -math.cos(h) * math.cos(v)])


def direction_a(h: float, v: float) -> np.ndarray:
    h, v = math.radians(h), math.radians(v)
    return np.array([math.sin(h), math.cos(h) * math.sin(v), -math.cos(h) * math.cos(v)])


def ab_profile(ptype: usdies.PhotometricType, hs: np.ndarray) -> usdies.PhotometricProfile:
    vs = np.arange(-90, 91, 10.0)
    cand = 100 + 50 * np.cos(np.radians(vs))[None, :] * (1 + np.radians(hs))[:, None]
    return make_profile(vs, hs, np.clip(cand, 0, None), photometric_type=ptype)


@pytest.mark.parametrize("ptype,direction", [(usdies.PhotometricType.B, direction_b),
                                             (usdies.PhotometricType.A, direction_a)])
def test_types_a_b_sampled_in_their_own_coordinates(ptype: usdies.PhotometricType,
                                                    direction: object) -> None:
    hs = np.arange(-90, 91, 15.0)
    p = ab_profile(ptype, hs)
    for h, v in [(0, 0), (30, 40), (-45, -20), (75, 80), (-15, 10)]:
        d = direction(h, v)  # type: ignore[operator]
        expected = 100 + 50 * math.cos(math.radians(v)) * (1 + math.radians(h))
        got = intensity(p, d[None, :])[0]
        # bilinear between grid nodes: exact at nodes, close between them
        assert got == pytest.approx(expected, rel=2e-2)
        if h % 15 == 0 and v % 10 == 0:
            assert got == pytest.approx(expected, rel=1e-12)
    # photometric zero is nadir; the back half-space (V beyond +-90) is dark
    assert intensity(p, np.array([[0, 0, -1.0]]))[0] == pytest.approx(p.candela[6, 9])
    assert intensity(p, np.array([[0, 0, 1.0]]))[0] == 0


def test_type_b_planes_rotate_about_y_and_type_a_about_x() -> None:
    vs = np.array([-90, 0, 90.0])
    hs = np.array([-90, 0, 90.0])
    table = np.zeros((3, 3))
    table[1, 2] = 1000                                     # H 0, V +90
    b = make_profile(vs, hs, table, photometric_type=usdies.PhotometricType.B)
    a = make_profile(vs, hs, table, photometric_type=usdies.PhotometricType.A)
    axes = np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], float)
    np.testing.assert_allclose(intensity(b, axes), [1000, 0, 0, 0])   # B: V +90 is +X
    np.testing.assert_allclose(intensity(a, axes), [0, 1000, 0, 0])   # A: V +90 is +Y


def test_isotropic_type_b_hemisphere_flux_and_lateral_symmetry() -> None:
    vs = np.arange(-90, 91, 30.0)
    full = make_profile(vs, np.arange(-90, 91, 30.0), np.full((7, 7), 10.0),
                        photometric_type=usdies.PhotometricType.B)
    half = make_profile(vs, np.arange(0, 91, 30.0), np.full((4, 7), 10.0),
                        photometric_type=usdies.PhotometricType.B)
    assert half.symmetry is Symmetry.LATERAL
    assert luminous_flux(full).value == pytest.approx(2 * math.pi * 10, rel=1e-12)
    assert luminous_flux(half).value == pytest.approx(2 * math.pi * 10, rel=1e-12)


@pytest.mark.parametrize("ptype", [usdies.PhotometricType.A, usdies.PhotometricType.B])
def test_type_a_b_exact_flux_agrees_with_sampling(ptype: usdies.PhotometricType) -> None:
    p = ab_profile(ptype, np.arange(0, 91, 15.0))
    exact = luminous_flux(p).value
    s = luminous_flux(p, "sobol", samples=1 << 20, seed=2)
    assert abs(s.value - exact) < max(5 * s.error, 1e-5 * exact)


def test_conversion_to_type_c_measures_its_error() -> None:
    from usdies.photometry import as_type_c, resampling_error

    p = ab_profile(usdies.PhotometricType.B, np.arange(-90, 91, 15.0))
    c = as_type_c(p, step=1.0)
    assert c.photometric_type is usdies.PhotometricType.C and c.symmetry is Symmetry.NONE
    err = resampling_error(p, c)
    assert err.rms < 2e-3 and abs(err.flux) < 1e-3
    coarse = resampling_error(p, as_type_c(p, step=10.0))
    assert coarse.rms > err.rms


def test_integrated_flux_matches_the_flux_eulumdat_files_declare() -> None:
    """An independent reference: LORL x lamp flux, as the files declare it."""
    from usdies.photometry import luminaire_flux

    require_corpus()
    diffs = []
    for path in corpus_files():
        if path.suffix.lower() != ".ldt":
            continue
        try:
            p = usdies.read_profile(path)
        except usdies.ParseError:
            continue
        declared = luminaire_flux(p)
        if declared:
            diffs.append(abs(luminous_flux(p).value - declared) / declared)
    diffs_a = np.array(diffs)
    assert diffs_a.size >= 140
    assert np.median(diffs_a) < 0.005
    assert np.mean(diffs_a < 0.03) > 0.8


def test_sobol_with_a_million_samples_agrees_with_exact_on_corpus_profiles() -> None:
    require_corpus()
    files = [p for p in corpus_files() if "corpus" in p.parts][::10]
    checked = 0
    for path in files:
        try:
            p = usdies.read_profile(path)
        except usdies.ParseError:
            continue
        exact = luminous_flux(p).value
        if exact == 0:
            continue
        s = luminous_flux(p, "sobol", samples=1_000_000, seed=5)
        assert abs(s.value - exact) / exact < 1e-4, path.name
        checked += 1
    assert checked >= 12


def test_type_b_bake_reports_its_resampling_error(tmp_path: object) -> None:
    from pathlib import Path

    p = ab_profile(usdies.PhotometricType.B, np.arange(-90, 91, 15.0))
    r = usdies.bake_profile(p, Path(str(tmp_path)) / "b")
    assert r.resampling_error is not None and r.resampling_error < 1e-3
    assert r.flux == pytest.approx(luminous_flux(p).value)
    assert r.met_tolerance


def _grid_cases() -> list[usdies.PhotometricProfile]:
    rng = np.random.default_rng(11)
    out = []
    for h in ([0], [0, 30, 90], [0, 45, 90, 135, 180], [90, 180, 270],
              list(np.arange(0, 360, 15.0)), list(np.arange(0, 360.1, 15.0)),
              [10, 50, 200, 300]):
        for v in ([0, 90, 180], [0, 5, 10, 40, 90], [30]):
            out.append(make_profile(v, h, rng.random((len(h), len(v))) * 100))
    for ptype in (usdies.PhotometricType.A, usdies.PhotometricType.B):
        out.append(make_profile([-90, 0, 45, 90], [0, 30, 90], rng.random((3, 4)) * 100,
                                photometric_type=ptype))
    return out


def test_intensity_grid_is_intensity_at_on_every_grid_point() -> None:
    """The separable evaluation the bake's 2D textures use gives the very numbers of
    intensity_at on the broadcast grid: every symmetry, a 0-360 set with and without its
    closing plane, one vertical angle, C outside 0..360, gamma outside 0..180, types A/B."""
    rng = np.random.default_rng(2)
    c = np.concatenate([rng.random(60) * 720 - 360, [0, 90, 180, 270, 360, 359.9999995]])
    g = np.concatenate([rng.random(40) * 200 - 10, [0, 30, 90, 180]])
    for p in _grid_cases():
        want = intensity_at(p, c[None, :], g[:, None])
        got = usdies.photometry.intensity_grid(p, c, g)
        assert got.shape == (g.size, c.size)
        assert np.array_equal(got, want), p.symmetry


def test_integrals_in_blocks_of_rows_are_the_whole_table_integrals(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Large tables are integrated in blocks of rows with the running sum carried over: the
    same additions in the same order, so the same numbers, as one block (forced here on small
    tables); and against the closed form, 4 pi A for A (1 + k cos C sin gamma) on a full
    circle (the cos C term integrates to zero on any even grid of planes)."""
    from usdies import photometry
    from usdies.photometry import grid
    from usdies.photometry.flux import c_integral

    whole = [(luminous_flux(p).value, c_integral(p) if p.photometric_type
              is usdies.PhotometricType.C else None) for p in _grid_cases()]
    monkeypatch.setattr(grid, "BLOCK_VALUES", 7)
    for p, (flux, c_int) in zip(_grid_cases(), whole, strict=True):
        assert luminous_flux(p).value == flux
        if c_int is not None:
            assert np.array_equal(c_integral(p), c_int)
    v = np.linspace(0, 180, 61)
    h = np.linspace(0, 360, 97, endpoint=False)
    p = make_profile(v, h, 100 * (1 + 0.5 * np.cos(np.radians(h))[:, None]
                                  * np.sin(np.radians(v))[None, :]))
    assert luminous_flux(p).value == pytest.approx(400 * math.pi, rel=1e-13)
    np.testing.assert_allclose(photometry.mean_over_c(p), 100.0, rtol=1e-13)
