"""The cubic reading of a profile (``interpolation="cubic"``) against independent references:
scipy's PchipInterpolator built plane by plane, analytic beams with known flux, brute-force
quadrature; and the bilinear default left as it was."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from corpus import corpus_files, readable_profiles, require_corpus
from scaling import python_lines
from scipy import integrate
from scipy.interpolate import PchipInterpolator

import usdies
from usdies import PhotometricType, Symmetry, make_profile
from usdies.bake import choose_bake, sample_texture
from usdies.photometry import (
    as_type_c,
    intensity,
    intensity_at,
    intensity_grid,
    luminous_flux,
    mean_over_c,
)
from usdies.photometry.cubic import pchip_slopes

CUBIC = "cubic"


def gaussian(sigma: float, step: float) -> usdies.PhotometricProfile:
    """A rotational beam exp(-gamma^2 / 2 sigma^2) on an even grid 0..180 of `step` degrees."""
    v = np.arange(0.0, 180.0 + step / 2, step)
    return make_profile(v, [0], np.exp(-0.5 * (v / sigma) ** 2)[None, :] * 1000)


def gaussian_flux(sigma: float) -> float:
    """2 pi x the integral of exp(-gamma^2 / 2 sigma^2) sin(gamma), by adaptive quadrature."""
    s = math.radians(sigma)
    return 2 * math.pi * 1000 * integrate.quad(
        lambda g: math.exp(-0.5 * (g / s) ** 2) * math.sin(g), 0, math.pi,
        points=[k * s for k in range(1, 12) if k * s < math.pi], limit=400)[0]


def full_set(step_c: float = 15.0, step_v: float = 15.0) -> usdies.PhotometricProfile:
    """A smooth asymmetric 0-360 profile (no closing plane), 100 (1 + 0.8 sin g cos C) plus a
    tilted lobe: flux 400 pi plus the lobe's."""
    v = np.arange(0, 180.1, step_v)
    h = np.arange(0, 360, step_c)
    g, c = np.radians(v)[None, :], np.radians(h)[:, None]
    lobe = 300 * np.exp(-((g - 0.5) ** 2 + 0.3 * (1 - np.cos(c - 1.0))) / 0.08)
    return make_profile(v, h, 100 * (1 + 0.8 * np.sin(g) * np.cos(c)) + lobe)


def reference_full(p: usdies.PhotometricProfile, c: float, g: float) -> float:
    """The cubic reading of a full 0-360 type C set (planes every 180 / k degrees, vertical
    angles 0..180) built from scipy: each plane's PCHIP through nadir and zenith into its
    opposite plane, then a PCHIP across the planes continued periodically."""
    h, v, t = p.horizontal_angles, p.vertical_angles, p.candela
    opp = [int(np.flatnonzero(np.isclose(h, (hk + 180) % 360))[0]) for hk in h]
    x = np.concatenate([[-v[1]], v, [360 - v[-2]]])
    at = np.array([PchipInterpolator(x, np.concatenate([[t[o, 1]], t[k], [t[o, -2]]]))(g)
                   for k, o in enumerate(opp)])
    xc = np.concatenate([[h[-1] - 360], h, [360, 360 + h[1]]])
    yc = np.concatenate([[at[-1]], at, [at[0], at[1]]])
    return float(PchipInterpolator(xc, yc)(c % 360))


def test_pchip_slopes_are_scipys() -> None:
    rng = np.random.default_rng(4)
    for n in (2, 3, 4, 9, 40):
        x = np.sort(rng.choice(np.arange(200.0), n, replace=False))
        y = rng.random((5, n)) * (rng.random((5, n)) > 0.3)    # flats and sign changes
        y[0] = 7.0
        want = PchipInterpolator(x, y, axis=1).derivative()(x)
        np.testing.assert_allclose(pchip_slopes(x, y), want, rtol=1e-13, atol=1e-15)


def test_rotational_cubic_is_the_pchip_through_nadir_and_zenith() -> None:
    """One plane: the curve is scipy's PCHIP of the values mirrored through nadir and zenith
    (the curve continues into the opposite half-plane, here the same plane)."""
    v = np.array([0, 5, 10, 20, 30, 45, 60, 90, 120, 150, 175, 180.0])
    row = np.array([100, 97, 80, 40, 20, 9, 4, 2, 3, 8, 12, 13.0])
    p = make_profile(v, [0], row[None, :])
    ref = PchipInterpolator(np.concatenate([-v[:0:-1], v, 360 - v[-2::-1]]),
                            np.concatenate([row[:0:-1], row, row[-2::-1]]))
    g = np.linspace(0, 180, 721)
    np.testing.assert_allclose(intensity_at(p, 37.0, g, interpolation=CUBIC), ref(g),
                               rtol=1e-13, atol=1e-12)
    # through nadir: a flat top (slope 0), where the bilinear reading has a corner
    assert intensity_at(p, 0, 1e-3, interpolation=CUBIC) == pytest.approx(100, abs=1e-4)


def test_full_set_matches_a_scipy_reference_plane_by_plane() -> None:
    p = full_set()
    rng = np.random.default_rng(9)
    c, g = rng.random(150) * 360, rng.random(150) * 180
    got = intensity_at(p, c, g, interpolation=CUBIC)
    want = [reference_full(p, ci, gi) for ci, gi in zip(c, g, strict=True)]
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-10)


def test_cubic_passes_through_the_table_and_never_overshoots() -> None:
    """At the stored angles it is the table; between two stored values of a plane it stays
    between them; nowhere negative or above the table's maximum (every symmetry)."""
    rng = np.random.default_rng(3)
    v = np.array([0, 5, 10, 20, 35, 50, 70, 90, 130, 180.0])
    for h in ([0], [0, 30, 90], [0, 45, 90, 135, 180], [90, 150, 210, 270],
              list(np.arange(0, 360, 30.0)), list(np.arange(0, 360.1, 30.0)), [10, 50, 200]):
        table = rng.random((len(h), v.size)) * 100 * (rng.random((len(h), v.size)) > 0.2)
        if h[-1] == 360:
            table[-1] = table[0]
        p = make_profile(v, h, table)
        got = intensity_at(p, np.asarray(h)[:, None], v[None, :], interpolation=CUBIC)
        np.testing.assert_allclose(got, table, rtol=1e-13, atol=1e-12, err_msg=str(h))
        dense = np.linspace(0, 180, 1441)
        along = intensity_at(p, np.asarray(h)[:, None], dense[None, :], interpolation=CUBIC)
        j = np.clip(np.searchsorted(v, dense, side="right") - 1, 0, v.size - 2)
        lo = np.minimum(table[:, j], table[:, j + 1])
        hi = np.maximum(table[:, j], table[:, j + 1])
        assert np.all(along >= lo - 1e-9) and np.all(along <= hi + 1e-9), p.symmetry
        cc, gg = rng.random(4000) * 360, rng.random(4000) * 180
        anywhere = intensity_at(p, cc, gg, interpolation=CUBIC)
        assert anywhere.min() >= 0 and anywhere.max() <= table.max() * (1 + 1e-12)


@pytest.mark.parametrize("h,sym", [([0, 15, 30, 45, 60, 75, 90], Symmetry.QUADRANT),
                                   (list(np.arange(0, 181, 15.0)), Symmetry.BILATERAL_0_180),
                                   (list(np.arange(90, 271, 15.0)), Symmetry.BILATERAL_90_270)])
def test_symmetric_sets_read_as_their_full_expansion(h: list[float], sym: Symmetry) -> None:
    """A stored half or quadrant is continued by its mirror: the same cubic (and flux) as the
    0-360 table it stands for."""
    rng = np.random.default_rng(1)
    v = np.arange(0, 181, 10.0)
    p = make_profile(v, h, rng.random((len(h), v.size)) * 50 + 5)
    assert p.symmetry is sym
    full_h = np.arange(0, 360, 15.0)
    full = make_profile(v, full_h, intensity_at(p, full_h[:, None], v[None, :]))
    c, g = rng.random(3000) * 360, rng.random(3000) * 180
    np.testing.assert_allclose(intensity_at(p, c, g, interpolation=CUBIC),
                               intensity_at(full, c, g, interpolation=CUBIC), rtol=1e-11,
                               atol=1e-11)
    assert luminous_flux(p, interpolation=CUBIC).value == pytest.approx(
        luminous_flux(full, interpolation=CUBIC).value, rel=1e-12)


@pytest.mark.parametrize("sigma,step,linear,cubic", [(5, 5, 0.0781, 0.0187),
                                                      (10, 5, 0.0201, 0.0020),
                                                      (5, 2.5, 0.0205, 0.0021),
                                                      (10, 10, 0.0767, 0.0184)])
def test_gaussian_beam_flux_linear_and_cubic_against_the_truth(
        sigma: float, step: float, linear: float, cubic: float) -> None:
    """The figures: a Gaussian beam of sigma 5 degrees on a 5-degree grid integrates
    7.8% high read bilinearly, 1.9% high read with the monotone cubic (sigma 10: 2.0%, 0.2%);
    the error follows step / sigma. The cubic flux is exactly the integral of scipy's PCHIP
    (mirrored through nadir) by adaptive quadrature."""
    p = gaussian(sigma, step)
    truth = gaussian_flux(sigma)
    lin = luminous_flux(p)
    cub = luminous_flux(p, interpolation=CUBIC)
    assert lin.interpolation == "linear" and cub.interpolation == "cubic"
    assert lin.value / truth - 1 == pytest.approx(linear, abs=5e-5)
    assert cub.value / truth - 1 == pytest.approx(cubic, abs=5e-5)
    v = p.vertical_angles
    ref = PchipInterpolator(np.radians(np.concatenate([-v[:0:-1], v])),
                            np.concatenate([p.candela[0, :0:-1], p.candela[0]]))
    quad = 2 * math.pi * integrate.quad(lambda g: float(ref(g)) * math.sin(g), 0, math.pi,
                                        points=list(np.radians(v[1:-1])), limit=800,
                                        epsabs=0, epsrel=1e-13)[0]
    assert cub.value == pytest.approx(quad, rel=1e-12)
    assert cub.error < 1e-12 * cub.value and cub.converged


def brute_flux(p: usdies.PhotometricProfile, points: int = 12) -> float:
    """The flux of the cubic reading by product Gauss-Legendre quadrature in the file's own
    coordinates, `points` per cell of each axis (types A/B: over the measured H, V range)."""
    tau, w = np.polynomial.legendre.leggauss(points)

    def nodes(edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a, b = edges[:-1, None], edges[1:, None]
        return ((a + b) / 2 + (b - a) / 2 * tau).reshape(-1), ((b - a) / 2 * w).reshape(-1)

    if p.photometric_type is PhotometricType.C:      # cells between the planes: C^2 inside
        g, wg = nodes(np.radians(p.vertical_angles))
        h = p.horizontal_angles
        edges = h if p.symmetry is Symmetry.PARTIAL else np.union1d(h, [0.0, 360.0])
        c, wc = nodes(np.radians(edges))
        vals = intensity_at(p, np.degrees(c)[None, :], np.degrees(g)[:, None],
                            interpolation=CUBIC)
        return float(wg * np.sin(g) @ vals @ wc)
    h_edges = p.horizontal_angles
    v_edges = p.vertical_angles
    if p.symmetry is Symmetry.LATERAL:
        h_edges = np.concatenate([-h_edges[:0:-1], h_edges])
    if v_edges[0] == 0:
        v_edges = np.concatenate([-v_edges[:0:-1], v_edges])
    hh, wh = nodes(np.radians(h_edges))
    vv, wv = nodes(np.radians(v_edges))
    H, V = np.meshgrid(hh, vv, indexing="ij")
    if p.photometric_type is PhotometricType.B:
        d = np.stack([np.cos(H) * np.sin(V), -np.sin(H), -np.cos(H) * np.cos(V)], axis=-1)
    else:
        d = np.stack([np.sin(H), np.cos(H) * np.sin(V), -np.cos(H) * np.cos(V)], axis=-1)
    vals = intensity(p, d.reshape(-1, 3), interpolation=CUBIC).reshape(H.shape)
    return float((wh * np.cos(hh)) @ vals @ wv)


def ab_beam(ptype: PhotometricType, h: np.ndarray, v: np.ndarray) -> usdies.PhotometricProfile:
    """A smooth beam in a type A/B file's own coordinates, tilted 15 degrees along V."""
    hh, vv = np.meshgrid(np.radians(h), np.radians(v), indexing="ij")
    return make_profile(v, h, 800 * np.exp(-(hh ** 2 + (vv - 0.26) ** 2) / 0.3) + 20,
                        photometric_type=ptype)


def test_flux_of_every_kind_of_set_against_brute_force_quadrature() -> None:
    """Exact where the planes are even round a full or mirrored set (error ~ rounding); with
    the slopes' share integrated where they are not (uneven planes, partial sets, types A/B),
    its error bound holding."""
    base = full_set()
    uneven_h = np.array([0, 10, 30, 45, 90, 100, 150, 180, 200, 260, 300, 330.0])
    uneven = make_profile(base.vertical_angles, uneven_h,
                          intensity_at(base, uneven_h[:, None], base.vertical_angles[None, :]))
    part_h = np.array([20.0, 60, 90, 140])
    partial = make_profile(base.vertical_angles, part_h,
                           intensity_at(base, part_h[:, None], base.vertical_angles[None, :]))
    assert partial.symmetry is Symmetry.PARTIAL
    cases = [(base, True), (uneven, False), (partial, False),
             (ab_beam(PhotometricType.B, np.arange(-90, 91, 15.0), np.arange(-90, 91, 10.0)),
              False),
             (ab_beam(PhotometricType.A, np.arange(0, 91, 15.0), np.arange(-90, 91, 10.0)),
              False),
             (ab_beam(PhotometricType.B, np.arange(0, 91, 10.0), np.arange(0, 91, 15.0)),
              False)]
    for p, exact in cases:
        r = luminous_flux(p, interpolation=CUBIC)
        want = brute_flux(p)
        assert r.value == pytest.approx(want, rel=1e-9), (p.symmetry, p.photometric_type)
        assert abs(r.value - want) <= r.error + 1e-9 * want
        assert r.error < (1e-12 if exact else 1e-5) * r.value, (p.symmetry, r.error)


def test_cubic_is_nearer_the_truth_on_an_asymmetric_beam() -> None:
    """A beam elongated across C, 1000 exp(-gamma^2 (1 + 0.6 cos 2C) / 2 sigma^2), on a 5 by
    15 degree grid: its flux, by adaptive quadrature of the continuous distribution, is
    met far better by the cubic reading."""
    sigma = math.radians(8.0)

    def f(c: float, g: float) -> float:
        return 1000 * math.exp(-g * g * (1 + 0.6 * math.cos(2 * c)) / (2 * sigma * sigma))

    truth = integrate.dblquad(lambda g, c: f(c, g) * math.sin(g), 0, 2 * math.pi, 0, math.pi,
                              epsabs=0, epsrel=1e-10)[0]
    v = np.arange(0, 180.1, 5.0)
    h = np.arange(0, 360, 15.0)
    p = make_profile(v, h, [[f(math.radians(c), math.radians(g)) for g in v] for c in h])
    lin = luminous_flux(p).value / truth - 1
    cub = luminous_flux(p, interpolation=CUBIC).value / truth - 1
    assert 0.02 < lin < 0.05 and abs(cub) < lin / 4


def test_intensity_grid_is_intensity_at_and_tilt_scales_alike() -> None:
    rng = np.random.default_rng(6)
    c = np.concatenate([rng.random(50) * 720 - 360, [0, 90, 180, 270, 360]])
    g = np.concatenate([rng.random(30) * 200 - 10, [0, 90, 180]])
    v = np.array([0, 5, 10, 40, 90, 180.0])
    for h in ([0], [0, 30, 90], [0, 45, 90, 135, 180], [90, 180, 270],
              list(np.arange(0, 360, 15.0)), [10, 50, 200, 300]):
        p = make_profile(v, h, rng.random((len(h), v.size)) * 100)
        want = intensity_at(p, c[None, :], g[:, None], interpolation=CUBIC)
        got = intensity_grid(p, c, g, interpolation=CUBIC)
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-12)
    tilt = usdies.Tilt("include", 1, np.array([0.0, 90.0]), np.array([1.0, 0.5]))
    tilted = make_profile(v, [0], rng.random((1, v.size)) * 100, tilt=tilt)
    d = rng.normal(size=(20, 3))
    np.testing.assert_allclose(intensity(tilted, d, 45.0, interpolation=CUBIC),
                               0.75 * intensity(tilted, d, interpolation=CUBIC), rtol=1e-14)
    assert luminous_flux(tilted, tilt=45.0, interpolation=CUBIC).value == pytest.approx(
        0.75 * luminous_flux(tilted, interpolation=CUBIC).value, rel=1e-14)


def test_default_is_linear_and_unknown_readings_are_refused(tmp_path: Path) -> None:
    p = full_set()
    d = np.random.default_rng(0).normal(size=(50, 3))
    assert np.array_equal(intensity(p, d), intensity(p, d, interpolation="linear"))
    assert luminous_flux(p) == luminous_flux(p, interpolation="linear")
    for call in (lambda: intensity(p, d, interpolation="spline"),
                 lambda: luminous_flux(p, interpolation="bicubic"),
                 lambda: usdies.bake_profile(p, tmp_path / "x", interpolation="nearest")):
        with pytest.raises(ValueError, match="interpolation"):
            call()


def test_sampled_fluxes_sample_the_cubic() -> None:
    p = gaussian(10, 5)
    exact = luminous_flux(p, interpolation=CUBIC).value
    r = luminous_flux(p, "sobol", samples=1 << 18, interpolation=CUBIC)
    assert r.interpolation == "cubic"
    assert abs(r.value - exact) < 4 * r.error + 1e-9
    assert abs(luminous_flux(p).value - exact) > 10 * r.error      # a different integral


# -- the bake ---------------------------------------------------------------------------------
def test_cubic_1d_texels_are_the_mean_over_c_of_the_cubic(tmp_path: Path) -> None:
    p = make_profile(np.arange(0, 181, 10.0), [0, 30, 60, 90],
                     np.outer([1.0, 0.8, 0.6, 0.5], 1000 * np.exp(-0.5 * (np.arange(0, 181, 10.0)
                                                                          / 12) ** 2)) + 1.0)
    r = usdies.bake_profile(p, tmp_path / "c", layout="1d", dtype="float", size=64,
                            interpolation=CUBIC)
    assert r.interpolation == "cubic"
    from test_bake import read_texture
    tex, meta = read_texture(r.path)
    assert meta["usdies:interpolation"] == "cubic"
    centres = (np.arange(64) + 0.5) * 180 / 64
    cs = np.linspace(0, 360, 3601)
    dense = intensity_at(p, cs[None, :], centres[:, None], interpolation=CUBIC)
    mean = integrate.simpson(dense, x=np.radians(cs), axis=1) / (2 * math.pi)
    np.testing.assert_allclose(tex.reshape(-1) * r.max_intensity, mean, rtol=1e-5, atol=1e-4)
    assert r.flux == luminous_flux(p, interpolation=CUBIC).value
    at_nodes = intensity_at(p, cs[None, :], p.vertical_angles[:, None], interpolation=CUBIC)
    np.testing.assert_allclose(mean_over_c(p, interpolation=CUBIC),
                               integrate.simpson(at_nodes, x=np.radians(cs), axis=1)
                               / (2 * math.pi), rtol=1e-6)
    lin = usdies.bake_profile(p, tmp_path / "l", layout="1d", dtype="float", size=64)
    assert lin.interpolation == "linear"
    assert "usdies:interpolation" not in read_texture(lin.path)[1]


def test_cubic_2d_texels_sample_the_cubic_and_its_error_is_measured_against_it() -> None:
    p = full_set(30, 10)
    choice, texels = choose_bake(p, layout="2d", size=64, dtype="float", interpolation=CUBIC)
    w = 2 * 64
    cols, rows = (np.arange(w) + 0.5) * 360 / w, (np.arange(64) + 0.5) * 180 / 64
    np.testing.assert_allclose(texels * p.max_candela,
                               intensity_at(p, cols[None, :], rows[:, None], interpolation=CUBIC),
                               rtol=1e-12, atol=1e-9)
    rng = np.random.default_rng(2)
    g, c = np.degrees(np.arccos(1 - 2 * rng.random(200_000))), rng.random(200_000) * 360
    truth = intensity_at(p, c, g, interpolation=CUBIC)
    r = sample_texture(texels, g, c) * p.max_candela
    lit = (truth > 0.01 * p.max_candela) | (r > 0.01 * p.max_candela)
    rms = math.sqrt(np.mean((r - truth)[lit] ** 2)) / p.max_candela
    assert choice.error == pytest.approx(rms, rel=0.1)


def test_cubic_auto_bake_meets_its_tolerance_on_corpus_profiles() -> None:
    """Every fifth readable corpus profile (the A/B files among them), read cubically."""
    require_corpus()
    done = 0
    for i, path in enumerate(corpus_files()):
        try:
            p = usdies.read_profile(path)
        except usdies.UsdiesError:
            continue
        if p.max_candela <= 0 or (i % 5 and p.photometric_type is PhotometricType.C):
            continue
        try:
            choice, _ = choose_bake(p, interpolation=CUBIC)
        except usdies.UsdiesError:
            continue                      # no light that a type C grid can see (as linear)
        assert choice.error <= 0.005, (path.name, choice)
        done += 1
    assert done >= 50


def test_linear_and_cubic_fluxes_on_the_corpus_stay_close() -> None:
    """What the README says of the corpus: the two readings' fluxes are a fraction of a
    percent apart on most profiles (median under 0.2%, 90% under 0.6%), 3.2% at most (the
    coarsest grids of narrow beams)."""
    require_corpus()
    diffs = []
    for path, p in readable_profiles():
        if "corpus" not in path.parts[-3] or p.max_candela <= 0:
            continue
        lin = luminous_flux(p).value
        cub = luminous_flux(p, interpolation=CUBIC)
        assert cub.error <= 1e-6 * cub.value, path.name
        diffs.append(abs(cub.value / lin - 1))
    assert len(diffs) >= 140
    assert np.median(diffs) < 0.002 and np.percentile(diffs, 90) < 0.006
    assert max(diffs) < 0.035


def test_cubic_flux_runs_the_same_python_whatever_the_planes() -> None:
    """Vectorised over the table: 24 times the planes run no more lines of Python."""
    def profile(n: int) -> usdies.PhotometricProfile:
        h = np.linspace(0, 360, n, endpoint=False)
        v = np.arange(0, 181, 5.0)
        return make_profile(v, h, 100 + np.outer(np.cos(np.radians(h)), np.sin(np.radians(v))))

    small, big = profile(15), profile(360)
    few = python_lines(lambda: luminous_flux(small, interpolation=CUBIC))
    many = python_lines(lambda: luminous_flux(big, interpolation=CUBIC))
    assert many <= few + 5


def test_type_b_cubic_resamples_to_type_c_with_its_cost_measured() -> None:
    p = ab_beam(PhotometricType.B, np.arange(-90, 91, 10.0), np.arange(-90, 91, 10.0))
    c = as_type_c(p, interpolation=CUBIC)
    from usdies.photometry import resampling_error
    cost = resampling_error(p, c, interpolation=CUBIC)
    assert cost.rms < 1e-3 and abs(cost.flux) < 1e-3
