"""Luminous flux: the integral of a profile's intensity over the sphere, four ways, and the
cos-weighted flux of its front hemisphere.

``exact`` integrates the interpolant in closed form on the file's own grid (the cubic reading by
:meth:`usdies.photometry.cubic.Cubic.flux`); ``monte-carlo``, ``stratified`` and ``sobol``
sample it. Numpy only; the Sobol method needs scipy (imported when used, a clear error without).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import MissingDependencyError
from ..profile import FloatArray, PhotometricProfile, PhotometricType, Symmetry
from .cubic import Cubic
from .grid import is_cubic, mirrored_v, plane_grid, row_blocks, tilt_factor
from .interpolation import intensity_at, max_intensity

__all__ = ["FLUX_METHODS", "FluxResult", "c_integral", "exact_flux", "luminous_flux",
           "mean_over_c", "projected_flux", "sphere_from_unit_square"]


FLUX_METHODS = ("exact", "monte-carlo", "stratified", "sobol")
"""The methods of :func:`luminous_flux`."""


@dataclass(frozen=True)
class FluxResult:
    """A luminous flux and how it was obtained."""

    value: float
    """Luminous flux, lumens."""
    error: float
    """Estimated absolute error (one standard error for the sampling methods), lumens. For
    ``exact`` the rounding error of the closed form: the integral of the interpolant is exact."""
    samples: int
    """Intensity evaluations used (table values for ``exact``)."""
    method: str
    """``exact``, ``monte-carlo``, ``stratified`` or ``sobol``."""
    converged: bool
    """True when three standard errors are within `rtol` of the value and at least 100
    samples saw more than half the peak intensity, so the estimate can be trusted (a narrow
    beam that the samples missed is never converged, however small its estimated error)."""
    interpolation: str = "linear"
    """The interpolant integrated: ``linear`` (bilinear) or ``cubic`` (see
    :func:`intensity_at`)."""


def _gamma_weights(v_deg: FloatArray) -> FloatArray:
    """Weights w_j with sum_j w_j f_j = the integral of sin(gamma) x (f linear between nodes).

    On a cell [a, b]: the integral of (b - g)/(b - a) sin g is ((b-a) cos a - sin b + sin a)/(b-a),
    and of (g - a)/(b - a) sin g is (sin b - sin a - (b-a) cos b)/(b-a).
    """
    g = np.radians(v_deg)
    w = np.zeros_like(g)
    if g.size < 2:
        return w
    a, b = g[:-1], g[1:]
    d = b - a
    ds = np.sin(b) - np.sin(a)
    w[:-1] += (d * np.cos(a) - ds) / d
    w[1:] += (ds - d * np.cos(b)) / d
    return w


def mean_over_c(profile: PhotometricProfile, *, interpolation: str = "linear") -> FloatArray:
    """Mean over C (the integral over C divided by 2 pi) of the interpolated intensity at each
    stored vertical angle, candela; type C only. Between the vertical angles the mean of the
    bilinear interpolant is linear, so these values define it everywhere; that of the cubic
    reconstruction (``interpolation="cubic"``) is not, and these are its values there only."""
    if is_cubic(interpolation):
        return Cubic(profile).c_mean(profile.vertical_angles)
    out: FloatArray = c_integral(profile) / (2.0 * math.pi)
    return out


def c_integral(profile: PhotometricProfile) -> FloatArray:
    """Integral over C (radians) of the bilinear intensity at each stored vertical angle of a
    type C profile, candela x radians (over the full circle: the symmetry's copies included).

    The trapezoid rule on the planes (exact for the interpolant, linear in C), summed plane
    pair after plane pair in blocks of rows with the running sum carried into the next block:
    the same additions in the same order as over the whole table at once."""
    sym = profile.symmetry
    h, table = profile.horizontal_angles, profile.candela
    if sym is Symmetry.ROTATIONAL:
        out: FloatArray = 2.0 * math.pi * table[0]
        return out
    wrap = False
    if sym is Symmetry.NONE:
        h, wrap = plane_grid(profile)
    hr = np.radians(h)
    half = 0.5 * np.diff(hr)                 # one per pair of planes (k, k + 1)
    pairs = half.size
    trap: FloatArray | None = None
    for i, j in row_blocks(pairs, table.shape[1]):
        upper = table[i + 1:j + 1]
        if wrap and j == pairs:              # the last pair closes on the first plane
            upper = np.vstack([upper, table[:1]])
        part = (table[i:j] + upper) * half[i:j, None]
        if trap is not None:
            part = np.vstack([trap[None, :], part])
        trap = part.sum(axis=0)
    if trap is None:                         # a single plane that is not rotational
        trap = np.zeros(table.shape[1])
    factor = {Symmetry.QUADRANT: 4.0, Symmetry.BILATERAL_0_180: 2.0,
              Symmetry.BILATERAL_90_270: 2.0}.get(sym, 1.0)
    trap *= factor
    return trap


def _lateral_weights(h_deg: FloatArray) -> FloatArray:
    """Weights w_j with sum_j w_j f_j = the integral of cos(H) x (f linear between nodes):
    cos H = sin(H + 90 degrees), so they are the sin(gamma) weights at the shifted nodes."""
    return _gamma_weights(np.asarray(h_deg, dtype=np.float64) + 90.0)


def _exact_ab(profile: PhotometricProfile) -> float:
    """Flux of a type A/B profile in its own coordinates: the bilinear interpolant integrated
    with dOmega = cos H dH dV (trapezoid in V is exact for the linear pieces)."""
    v = np.radians(profile.vertical_angles)
    table = profile.candela
    half = (0.5 * np.diff(v))[None, :]
    per_h = np.empty(table.shape[0])
    for i, j in row_blocks(table.shape[0], table.shape[1]):   # row sums: blocks change nothing
        per_h[i:j] = ((table[i:j, :-1] + table[i:j, 1:]) * half).sum(axis=1)
    value = float(_lateral_weights(profile.horizontal_angles) @ per_h)
    if mirrored_v(profile):
        value *= 2.0
    return 2.0 * value if profile.symmetry is Symmetry.LATERAL else value


def exact_flux(profile: PhotometricProfile, tilt: float,
               c_int: FloatArray | None = None) -> FluxResult:
    """The exact flux of the bilinear interpolant, lumens, at a luminaire tilt of `tilt`
    degrees (``luminous_flux(profile, tilt=tilt)``); `c_int` is :func:`c_integral` of a type C
    profile when the caller has it already (the bake), so that it is not computed twice."""
    if profile.photometric_type is PhotometricType.C:
        c_int = c_integral(profile) if c_int is None else c_int
        value = float(_gamma_weights(profile.vertical_angles) @ c_int)
    else:
        value = _exact_ab(profile)
    value *= tilt_factor(profile, tilt)
    return FluxResult(value, abs(value) * 1e-13, int(profile.candela.size), "exact", True)


def sphere_from_unit_square(u: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Uniform directions on the sphere from the unit square, as (C deg, gamma deg)."""
    cos_g = 1.0 - 2.0 * u
    return v * 360.0, np.degrees(np.arccos(np.clip(cos_g, -1.0, 1.0)))


def _sampled(profile: PhotometricProfile, method: str, samples: int, seed: int | None,
             tilt: float, rtol: float, replicates: int,
             interpolation: str = "linear") -> FluxResult:
    rng = np.random.default_rng(seed)
    four_pi = 4.0 * math.pi
    peak = max_intensity(profile, tilt)
    if method == "monte-carlo":
        u, v = rng.random(samples), rng.random(samples)
        vals = intensity_at(profile, *sphere_from_unit_square(u, v), tilt,
                            interpolation=interpolation)
        value = four_pi * float(vals.mean())
        err = four_pi * float(vals.std(ddof=1)) / math.sqrt(samples) if samples > 1 else math.inf
        hits = int((vals > 0.5 * peak).sum()) if peak > 0 else 0
        return _result(value, err, samples, method, hits, rtol, interpolation)
    # stratified and sobol: independent randomised replicates give an honest error estimate
    k = max(2, replicates)
    per = max(1, samples // k)
    means = np.empty(k)
    hits = 0
    for r in range(k):
        if method == "stratified":
            n = max(1, math.isqrt(per))
            i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
            u = (i.reshape(-1) + rng.random(n * n)) / n
            v = (j.reshape(-1) + rng.random(n * n)) / n
        else:
            try:
                from scipy.stats import qmc
            except ImportError as exc:
                raise MissingDependencyError("scipy", "the sobol flux method") from exc

            m = max(1, math.ceil(math.log2(per)))
            pts = qmc.Sobol(d=2, scramble=True, seed=rng).random_base2(m)
            u, v = pts[:, 0], pts[:, 1]
        vals = intensity_at(profile, *sphere_from_unit_square(u, v), tilt,
                            interpolation=interpolation)
        means[r] = vals.mean()
        hits += int((vals > 0.5 * peak).sum()) if peak > 0 else 0
        used = vals.size
    value = four_pi * float(means.mean())
    err = four_pi * float(means.std(ddof=1)) / math.sqrt(k)
    return _result(value, err, used * k, method, hits, rtol, interpolation)


def _result(value: float, err: float, samples: int, method: str, hits: int,
            rtol: float, interpolation: str = "linear") -> FluxResult:
    # three standard errors within rtol, and enough samples in the light to trust the estimate
    converged = hits >= 100 and 3.0 * err <= rtol * abs(value)
    return FluxResult(value, err, samples, method, converged, interpolation)


def _exact_cubic(profile: PhotometricProfile, tilt: float, rtol: float) -> FluxResult:
    """The integral of the cubic reconstruction: exact (to rounding) where the planes are
    evenly spaced round a full or mirrored set (or there is one), else with the slopes'
    share by Gauss-Legendre quadrature, its error bounded by that of half the order."""
    value, err = Cubic(profile).flux()
    f = tilt_factor(profile, tilt)
    value, err = value * f, err * f
    return FluxResult(value, err, int(profile.candela.size), "exact",
                      err <= rtol * abs(value), "cubic")


def luminous_flux(profile: PhotometricProfile, method: str = "exact", *, samples: int = 65536,
                  seed: int | None = 0, tilt: float = 0.0, rtol: float = 1e-2,
                  replicates: int = 8, interpolation: str = "linear") -> FluxResult:
    """Luminous flux (lm) of a profile: the integral of its intensity over the sphere.

    Methods:
        exact: the closed-form integral of the bilinear interpolant with its sin(gamma) weight
            on the file's own uneven grid (deterministic; honours every symmetry). With
            ``interpolation="cubic"`` the integral of the cubic reconstruction: along each
            plane the cubic times sin(gamma) by Gauss-Legendre quadrature, exact to rounding;
            across the planes the cubic's integral is the trapezoid rule plus a term in its
            slopes, which cancels on evenly spaced planes round a full or mirrored set (and
            rotational profiles have none), so those are exact; elsewhere (uneven planes,
            partial sets, types A and B) that term is integrated by Gauss-Legendre quadrature
            and `error` bounds it by the difference from half the order.
        monte-carlo: Filament's estimator, `samples` uniform directions on the sphere.
        stratified: jittered samples on a (cos gamma, C) grid, in `replicates` independent runs.
        sobol: scrambled Sobol points (scipy), in `replicates` independent runs.

    Args:
        samples: total intensity evaluations for the sampling methods.
        seed: random seed (the same seed gives the same result).
        tilt: luminaire tilt, degrees, for profiles with TILT data.
        rtol: relative error under which a sampled result counts as converged.
        interpolation: the interpolant integrated, ``linear`` (bilinear: the default, what a
            texture lookup and every other figure of usdies assume) or ``cubic``
            (see :func:`intensity_at`); the sampling methods sample it.
    """
    cubic = is_cubic(interpolation)
    if method == "exact":
        return _exact_cubic(profile, tilt, rtol) if cubic else exact_flux(profile, tilt)
    if method not in FLUX_METHODS:
        raise ValueError(f"unknown flux method {method!r}; choose one of {', '.join(FLUX_METHODS)}")
    if samples < 2:
        raise ValueError("samples must be at least 2")
    return _sampled(profile, method, samples, seed, tilt, rtol, replicates, interpolation)


def _projected_weights(v_deg: FloatArray) -> FloatArray:
    """Weights w_j with sum_j w_j f_j = the integral over gamma in [0, 90 degrees] of
    sin(gamma) cos(gamma) x (f linear between the nodes `v_deg`, zero outside them); the
    nodes must include 90 when they pass it."""
    g = np.radians(v_deg)
    w = np.zeros_like(g)
    if g.size < 2:
        return w

    def big_h(x: FloatArray) -> FloatArray:      # an antiderivative of sin x cos x
        out: FloatArray = -np.cos(2.0 * x) / 4.0
        return out

    def big_g(x: FloatArray) -> FloatArray:      # an antiderivative of x sin x cos x
        out: FloatArray = -x * np.cos(2.0 * x) / 4.0 + np.sin(2.0 * x) / 8.0
        return out

    a, b = g[:-1], g[1:]
    front = b <= math.pi / 2 + 1e-12
    d = b - a
    wa = (b * (big_h(b) - big_h(a)) - (big_g(b) - big_g(a))) / d
    wb = ((big_g(b) - big_g(a)) - a * (big_h(b) - big_h(a))) / d
    w[:-1] += np.where(front, wa, 0.0)
    w[1:] += np.where(front, wb, 0.0)
    return w


def projected_flux(profile: PhotometricProfile, tilt: float = 0.0) -> float:
    """The cos-weighted flux of the front hemisphere, lumens: the integral over gamma < 90
    degrees (around the light's -Z axis) of I x cos(gamma) dOmega, exact for the bilinear
    interpolant (types A and B are resampled to type C first). A one-sided Lambertian emitter
    (a UsdLux disk or rect light) shaped by the profile emits this times its on-axis scale."""
    from .resample import as_type_c  # here: resample imports this module at its top

    p = as_type_c(profile) if profile.photometric_type is not PhotometricType.C else profile
    v = np.asarray(p.vertical_angles, dtype=np.float64)
    c_int = c_integral(p)
    if v[0] < 90.0 < v[-1] and not np.any(np.isclose(v, 90.0, rtol=0.0, atol=1e-12)):
        # the interpolant is linear across 90: add its value there as a node
        c_int = np.interp(np.union1d(v, [90.0]), v, c_int)
        v = np.union1d(v, [90.0])
    return float(_projected_weights(v) @ c_int) * tilt_factor(profile, tilt)
