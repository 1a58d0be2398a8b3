"""Photometry on the sphere: sample a profile in any direction and integrate its luminous flux.

Convention (the light's frame, as UsdLux lights emit along -Z): vertical angle gamma = 0 is
-Z (nadir), gamma = 180 is +Z; the C0 half-plane points to +X and C90 to +Y, so

    d(C, gamma) = (sin gamma cos C, sin gamma sin C, -cos gamma).

The intensity between the stored angles is bilinear in (C, gamma) on the file's own (uneven)
grid, after expanding the stored half or quadrant by the profile's symmetry. It is zero outside
the measured vertical range and, for a PARTIAL horizontal range, outside the measured planes:
never clamp-extended, never extrapolated.

Cost: every function here takes time and memory proportional to the candela table (plus its
own fixed number of sample directions): large tables are processed in blocks of rows
(:data:`BLOCK_VALUES` values at a time), so no temporary is ever a multiple of the table.

Needs numpy only (scipy for the Sobol method, imported when used).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .profile import FloatArray, PhotometricProfile, PhotometricType, Symmetry

__all__ = [
    "BeamAngles",
    "FluxResult",
    "ResamplingCost",
    "as_type_c",
    "beam_angles",
    "closed_planes",
    "intensity",
    "intensity_grid",
    "interp_axis",
    "lamp_flux",
    "luminaire_flux",
    "luminous_flux",
    "max_intensity",
    "mean_over_c",
    "native_angles",
    "projected_flux",
    "resampling_error",
    "tilt_factor",
]

FLUX_METHODS = ("exact", "monte-carlo", "stratified", "sobol")
BLOCK_VALUES = 1 << 20
"""Candela values (rows of the table) processed at once by the integrals and the bake on large
tables: bounds their temporaries to a few times 8 MiB whatever the table's size. Smaller tables
are processed whole, by the same arithmetic."""


def _row_blocks(rows: int, row_len: int) -> list[tuple[int, int]]:
    """[start, stop) ranges covering `rows` rows of `row_len` values, BLOCK_VALUES at a time."""
    step = max(1, BLOCK_VALUES // max(1, row_len))
    return [(i, min(rows, i + step)) for i in range(0, rows, step)]


def tilt_factor(profile: PhotometricProfile, tilt: float = 0.0) -> float:
    """The TILT multiplying factor at a luminaire tilt of `tilt` degrees (1 without TILT data).

    Linear between the tabulated tilt angles, held at the end values outside them (the table
    usually covers 0-90 degrees, the whole physical range).
    """
    t = profile.tilt
    if t is None or t.angles.size == 0:
        return 1.0
    return float(np.interp(tilt, t.angles, t.factors))


def max_intensity(profile: PhotometricProfile, tilt: float = 0.0) -> float:
    """Largest intensity of the profile, candela (the table's maximum: bilinear interpolation
    never exceeds it), times the TILT factor at `tilt` degrees."""
    return profile.max_candela * tilt_factor(profile, tilt)


# -- sampling -----------------------------------------------------------------------------------
def _fold(c: FloatArray, profile: PhotometricProfile) -> FloatArray:
    """Map C angles in [0, 360) onto the stored horizontal range by the profile's symmetry."""
    sym = profile.symmetry
    if sym is Symmetry.QUADRANT:
        c = np.mod(c, 180.0)
        return np.where(c > 90.0, 180.0 - c, c)
    if sym is Symmetry.BILATERAL_0_180:
        return np.where(c > 180.0, 360.0 - c, c)
    if sym is Symmetry.BILATERAL_90_270:
        return np.where(c < 90.0, 180.0 - c, np.where(c > 270.0, 540.0 - c, c))
    return c


def _closes(profile: PhotometricProfile) -> bool:
    """True for a full 0-360 type C set stored without its closing 360 plane."""
    h = profile.horizontal_angles
    return bool(profile.symmetry is Symmetry.NONE and h[0] == 0.0 and h[-1] < 360.0)


def closed_planes(profile: PhotometricProfile) -> tuple[FloatArray, FloatArray]:
    """Horizontal angles and rows to interpolate in, closed at 360 for a full 0-360 set (a copy
    of the table then: the functions here interpolate without it)."""
    h, table = profile.horizontal_angles, profile.candela
    if _closes(profile):
        h = np.append(h, 360.0)
        table = np.vstack([table, table[:1]])
    return h, table


def _plane_grid(profile: PhotometricProfile) -> tuple[FloatArray, bool]:
    """The horizontal angles to interpolate in (closed at 360 when the set is) and whether the
    last of them is the first plane again (no copy of the table)."""
    h = profile.horizontal_angles
    if _closes(profile):
        return np.append(h, 360.0), True
    return h, False


def interp_axis(x: FloatArray, grid: FloatArray) -> tuple[npt.NDArray[np.intp], FloatArray,
                                                          npt.NDArray[np.bool_]]:
    """Cell index, fraction within the cell and inside-mask of `x` on an increasing grid."""
    inside = (x >= grid[0]) & (x <= grid[-1])
    if grid.size == 1:
        return np.zeros(x.shape, np.intp), np.zeros(x.shape), inside & (x == grid[0])
    # np.minimum/np.maximum: what np.clip computes, without its overhead on small arrays
    i = np.minimum(np.maximum(np.searchsorted(grid, x, side="right") - 1, 0), grid.size - 2)
    t = (x - grid[i]) / (grid[i + 1] - grid[i])
    return i, np.minimum(np.maximum(t, 0.0), 1.0), inside


def _bilinear(table: FloatArray, rows: FloatArray, cols: FloatArray, r: FloatArray,
              c: FloatArray, *, rotational: bool = False, wrap: bool = False) -> FloatArray:
    """Bilinear interpolation of table[row, col] at (r, c); zero outside the grid.

    With `rotational` the single row holds for every r (a rotationally symmetric profile); with
    `wrap` the last of `rows` stands for table row 0 (a 0-360 set closed without a copy).
    """
    ci, ct, c_in = interp_axis(c, cols)
    if rows.size == 1:
        line = table[0]
        out = line[ci] if cols.size == 1 else line[ci] * (1.0 - ct) + line[ci + 1] * ct
        return np.where(c_in if rotational else c_in & (r == rows[0]), out, 0.0)
    ri, rt, r_in = interp_axis(r, rows)
    r1 = np.minimum(ri + 1, rows.size - 1)
    if wrap:
        r1 = np.where(r1 == rows.size - 1, 0, r1)
    if cols.size == 1:
        out = table[ri, 0] * (1.0 - rt) + table[r1, 0] * rt
    else:
        a = table[ri, ci] * (1.0 - ct) + table[ri, ci + 1] * ct
        b = table[r1, ci] * (1.0 - ct) + table[r1, ci + 1] * ct
        out = a * (1.0 - rt) + b * rt
    return np.where(r_in & c_in, out, 0.0)


def native_angles(profile: PhotometricProfile, c_deg: npt.ArrayLike,
                  gamma_deg: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """The file's own (horizontal, vertical) angles, degrees, of type C directions (C, gamma).

    Type C: (C, gamma) themselves. Types A and B (LM-63: planes through a horizontal polar
    axis, horizontal angle H the lateral angle out of the plane through nadir, vertical angle V
    the plane's rotation about the polar axis, photometric zero H = V = 0 at nadir):

    * type B, polar axis +Y (the luminaire's width): d = (cos H sin V, -sin H, -cos H cos V),
      so H = asin(-y), V = atan2(x, -z);
    * type A, polar axis +X (its length; type B turned 90 degrees about the vertical):
      d = (sin H, cos H sin V, -cos H cos V), so H = asin(x), V = atan2(y, -z).

    The solid angle element is cos H dH dV for both. Files whose vertical angles run 0..90
    are symmetric about the V = 0 plane (mirrored, as photompy and Cycles read them), and
    horizontal angles 0..90 about the H = 0 plane (LATERAL symmetry).
    """
    c = np.radians(np.asarray(c_deg, dtype=np.float64))
    g = np.radians(np.asarray(gamma_deg, dtype=np.float64))
    c, g = np.broadcast_arrays(c, g)
    if profile.photometric_type is PhotometricType.C:
        return np.degrees(c), np.degrees(g)
    sg = np.sin(g)
    x, y, z = sg * np.cos(c), sg * np.sin(c), -np.cos(g)
    if profile.photometric_type is PhotometricType.B:
        lat, across = -y, x
    else:
        lat, across = x, y
    h = np.degrees(np.arcsin(np.clip(lat, -1.0, 1.0)))
    v = np.degrees(np.arctan2(across, -z))
    return h, v


def _mirrored_v(profile: PhotometricProfile) -> bool:
    """Types A/B whose vertical angles start at 0: symmetric about the V = 0 plane."""
    v = profile.vertical_angles
    return profile.photometric_type is not PhotometricType.C and v[0] == 0.0 and v[-1] > 0.0


def intensity_at(profile: PhotometricProfile, c_deg: npt.ArrayLike, gamma_deg: npt.ArrayLike,
                 tilt: float = 0.0) -> FloatArray:
    """Intensity (cd) towards type C angles (C, gamma) in degrees (any shapes, broadcast).

    Every photometric type is sampled in its own coordinates (see :func:`native_angles`):
    bilinear on the file's grid, symmetric halves folded back, zero outside what was measured.
    """
    if profile.photometric_type is PhotometricType.C:
        c = np.mod(np.asarray(c_deg, dtype=np.float64), 360.0)
        g = np.asarray(gamma_deg, dtype=np.float64)
        c, g = np.broadcast_arrays(c, g)
        if profile.symmetry is Symmetry.ROTATIONAL:
            out = _bilinear(profile.candela, np.zeros(1), profile.vertical_angles,
                            np.zeros_like(g), g, rotational=True)
        else:
            h, wrap = _plane_grid(profile)
            out = _bilinear(profile.candela, h, profile.vertical_angles, _fold(c, profile), g,
                            wrap=wrap)
    else:
        hh, vv = native_angles(profile, c_deg, gamma_deg)
        if profile.symmetry is Symmetry.LATERAL:
            hh = np.abs(hh)
        if _mirrored_v(profile):
            vv = np.abs(vv)
        out = _bilinear(profile.candela, profile.horizontal_angles, profile.vertical_angles,
                        hh, vv)
    f = tilt_factor(profile, tilt)
    return out * f if f != 1.0 else out


def intensity_grid(profile: PhotometricProfile, c_deg: npt.ArrayLike, gamma_deg: npt.ArrayLike,
                   tilt: float = 0.0) -> FloatArray:
    """Intensity (cd) on the grid of every vertical angle `gamma_deg` by every horizontal angle
    `c_deg` (degrees, 1-D): an array (gamma rows, C columns), the same numbers as
    ``intensity_at(profile, c[None, :], gamma[:, None])``.

    For type C each axis is located in the file's grid once (not once per grid point), the
    planes are interpolated in gamma at every row once, and the grid is filled row block by row
    block: time and memory grow with the grid and the planes it reads, not with the table.
    """
    c = np.asarray(c_deg, dtype=np.float64).reshape(-1)
    g = np.asarray(gamma_deg, dtype=np.float64).reshape(-1)
    out = np.empty((g.size, c.size))
    if profile.photometric_type is not PhotometricType.C or c.size == 0 or g.size == 0:
        for i, j in _row_blocks(g.size, c.size):
            out[i:j] = intensity_at(profile, c[None, :], g[i:j, None], tilt)
        return out
    v, table = profile.vertical_angles, profile.candela
    gi, gt, g_in = interp_axis(g, v)
    if profile.symmetry is Symmetry.ROTATIONAL:
        line = table[0]
        row = line[gi] if v.size == 1 else line[gi] * (1.0 - gt) + line[gi + 1] * gt
        out[:] = np.where(g_in, row, 0.0)[:, None]
    else:
        h, wrap = _plane_grid(profile)
        ri, rt, r_in = interp_axis(_fold(np.mod(c, 360.0), profile), h)
        r1 = np.minimum(ri + 1, h.size - 1)
        if wrap:
            r1 = np.where(r1 == h.size - 1, 0, r1)
        planes, local = np.unique(np.concatenate([ri, r1]), return_inverse=True)
        l0, l1 = local[:c.size], local[c.size:]
        r0w, r1w = 1.0 - rt, rt
        nv = v.size
        flat = table.reshape(-1)
        base = planes[None, :] * nv
        for i, j in _row_blocks(g.size, max(c.size, planes.size)):
            if nv == 1:
                cols = np.broadcast_to(flat[base], (j - i, planes.size))
            else:   # each plane interpolated in gamma at these rows: (rows, planes)
                k = base + gi[i:j, None]
                cols = flat[k] * (1.0 - gt[i:j, None]) + flat[k + 1] * gt[i:j, None]
            out[i:j] = cols[:, l0] * r0w + cols[:, l1] * r1w
        if not (r_in.all() and g_in.all()):
            out[~(g_in[:, None] & r_in[None, :])] = 0.0
    f = tilt_factor(profile, tilt)
    if f != 1.0:
        out *= f
    return out


def intensity(profile: PhotometricProfile, directions: npt.ArrayLike,
              tilt: float = 0.0) -> FloatArray:
    """Luminous intensity (cd) of `profile` towards unit vectors (N x 3) in the light's frame.

    Emission along -Z is vertical angle 0; C0 points to +X, C90 to +Y. Vectors need not be
    normalised (zero vectors give 0). `tilt` is the luminaire tilt in degrees for TILT data.
    """
    d = np.asarray(directions, dtype=np.float64)
    if d.ndim != 2 or d.shape[1] != 3:
        raise ValueError(f"directions must have shape (N, 3), not {d.shape}")
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    r = np.sqrt(x * x + y * y + z * z)
    with np.errstate(invalid="ignore", divide="ignore"):
        gamma = np.degrees(np.arccos(np.clip(-z / r, -1.0, 1.0)))
    c = np.degrees(np.arctan2(y, x))
    out = intensity_at(profile, c, gamma, tilt)
    return np.where(r > 0, out, 0.0)


# -- flux ----------------------------------------------------------------------------------------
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


def mean_over_c(profile: PhotometricProfile) -> FloatArray:
    """Mean over C (the integral over C divided by 2 pi) of the interpolated intensity at each
    stored vertical angle, candela; type C only. Between the vertical angles the mean of the
    bilinear interpolant is linear, so these values define it everywhere."""
    out: FloatArray = _c_integral(profile) / (2.0 * math.pi)
    return out


def _c_integral(profile: PhotometricProfile) -> FloatArray:
    """Integral over C (radians) of the interpolated intensity at each stored vertical angle.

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
        h, wrap = _plane_grid(profile)
    hr = np.radians(h)
    half = 0.5 * np.diff(hr)                 # one per pair of planes (k, k + 1)
    pairs = half.size
    trap: FloatArray | None = None
    for i, j in _row_blocks(pairs, table.shape[1]):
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
    for i, j in _row_blocks(table.shape[0], table.shape[1]):   # row sums: blocks change nothing
        per_h[i:j] = ((table[i:j, :-1] + table[i:j, 1:]) * half).sum(axis=1)
    value = float(_lateral_weights(profile.horizontal_angles) @ per_h)
    if _mirrored_v(profile):
        value *= 2.0
    return 2.0 * value if profile.symmetry is Symmetry.LATERAL else value


def _exact(profile: PhotometricProfile, tilt: float,
           c_integral: FloatArray | None = None) -> FluxResult:
    """The exact flux; `c_integral` is :func:`_c_integral` of a type C profile when the caller
    has it already (the bake), so that it is not computed twice."""
    if profile.photometric_type is PhotometricType.C:
        c_int = _c_integral(profile) if c_integral is None else c_integral
        value = float(_gamma_weights(profile.vertical_angles) @ c_int)
    else:
        value = _exact_ab(profile)
    value *= tilt_factor(profile, tilt)
    return FluxResult(value, abs(value) * 1e-13, int(profile.candela.size), "exact", True)


def _sphere_from_unit_square(u: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Uniform directions on the sphere from the unit square, as (C deg, gamma deg)."""
    cos_g = 1.0 - 2.0 * u
    return v * 360.0, np.degrees(np.arccos(np.clip(cos_g, -1.0, 1.0)))


def _sampled(profile: PhotometricProfile, method: str, samples: int, seed: int | None,
             tilt: float, rtol: float, replicates: int) -> FluxResult:
    rng = np.random.default_rng(seed)
    four_pi = 4.0 * math.pi
    peak = max_intensity(profile, tilt)
    if method == "monte-carlo":
        u, v = rng.random(samples), rng.random(samples)
        vals = intensity_at(profile, *_sphere_from_unit_square(u, v), tilt)
        value = four_pi * float(vals.mean())
        err = four_pi * float(vals.std(ddof=1)) / math.sqrt(samples) if samples > 1 else math.inf
        hits = int((vals > 0.5 * peak).sum()) if peak > 0 else 0
        return _result(value, err, samples, method, hits, rtol)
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
            from scipy.stats import qmc

            m = max(1, math.ceil(math.log2(per)))
            pts = qmc.Sobol(d=2, scramble=True, seed=rng).random_base2(m)
            u, v = pts[:, 0], pts[:, 1]
        vals = intensity_at(profile, *_sphere_from_unit_square(u, v), tilt)
        means[r] = vals.mean()
        hits += int((vals > 0.5 * peak).sum()) if peak > 0 else 0
        used = vals.size
    value = four_pi * float(means.mean())
    err = four_pi * float(means.std(ddof=1)) / math.sqrt(k)
    return _result(value, err, used * k, method, hits, rtol)


def _result(value: float, err: float, samples: int, method: str, hits: int,
            rtol: float) -> FluxResult:
    # three standard errors within rtol, and enough samples in the light to trust the estimate
    converged = hits >= 100 and 3.0 * err <= rtol * abs(value)
    return FluxResult(value, err, samples, method, converged)


def luminous_flux(profile: PhotometricProfile, method: str = "exact", *, samples: int = 65536,
                  seed: int | None = 0, tilt: float = 0.0, rtol: float = 1e-2,
                  replicates: int = 8) -> FluxResult:
    """Luminous flux (lm) of a profile: the integral of its intensity over the sphere.

    Methods:
        exact: the closed-form integral of the bilinear interpolant with its sin(gamma) weight
            on the file's own uneven grid (deterministic; honours every symmetry).
        monte-carlo: Filament's estimator, `samples` uniform directions on the sphere.
        stratified: jittered samples on a (cos gamma, C) grid, in `replicates` independent runs.
        sobol: scrambled Sobol points (scipy), in `replicates` independent runs.

    Args:
        samples: total intensity evaluations for the sampling methods.
        seed: random seed (the same seed gives the same result).
        tilt: luminaire tilt, degrees, for profiles with TILT data.
        rtol: relative error under which a sampled result counts as converged.
    """
    if method == "exact":
        return _exact(profile, tilt)
    if method not in FLUX_METHODS:
        raise ValueError(f"unknown flux method {method!r}; choose one of {', '.join(FLUX_METHODS)}")
    if samples < 2:
        raise ValueError("samples must be at least 2")
    return _sampled(profile, method, samples, seed, tilt, rtol, replicates)


# -- declared fluxes: what the file says, beside what the table integrates to -----------------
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
    p = as_type_c(profile) if profile.photometric_type is not PhotometricType.C else profile
    v = np.asarray(p.vertical_angles, dtype=np.float64)
    c_int = _c_integral(p)
    if v[0] < 90.0 < v[-1] and not np.any(np.isclose(v, 90.0, rtol=0.0, atol=1e-12)):
        # the interpolant is linear across 90: add its value there as a node
        c_int = np.interp(np.union1d(v, [90.0]), v, c_int)
        v = np.union1d(v, [90.0])
    return float(_projected_weights(v) @ c_int) * tilt_factor(profile, tilt)


def lamp_flux(profile: PhotometricProfile) -> float | None:
    """The flux of the bare lamps as the file declares it, lumens (before the luminaire's
    losses; what relative photometry is normalised to).

    EULUMDAT: the first lamp set's total flux (its magnitude); further lamp sets are
    alternative equipment for the same luminaire, never summed (as the reader converts cd/klm
    with the first set only). IES and others: lamp count x lumens per lamp. None for absolute
    photometry (IES lumens per lamp -1, a negative EULUMDAT lamp count) and whenever the file
    gives no lumens per lamp (a EULUMDAT file without lamp sets or with 0 lamps).
    """
    if profile.lumens_per_lamp is None:
        return None
    e = profile.eulumdat
    if e is not None and e.lamp_sets:
        return abs(e.lamp_sets[0].flux)
    return profile.lamp_count * profile.lumens_per_lamp


def luminaire_flux(profile: PhotometricProfile) -> float | None:
    """The luminaire's output as the file declares it, lumens: for EULUMDAT, the light output
    ratio LORL (percent) / 100 x the first lamp set's flux (its magnitude), the flux that
    :func:`luminous_flux` of the table should come close to. None for EULUMDAT files without
    lamp sets and for IES files: LM-63 has no keyword for a luminaire's lumens (vendor
    keywords such as ``[_TOTALLUMINAIRELUMENS]`` are kept in ``profile.keywords`` but not read
    as one; in the corpus they appear in radiometric files, where the figure is not lumens).
    """
    e = profile.eulumdat
    if e is None or not e.lamp_sets:
        return None
    return e.light_output_ratio / 100.0 * abs(e.lamp_sets[0].flux)


# -- beam and field angles ------------------------------------------------------------------------
@dataclass(frozen=True)
class BeamAngles:
    """Full angles, degrees, across which intensity stays above a fraction of the maximum.

    Measured from nadir outwards in each half-plane (the first vertical angle where the
    intensity falls below ``fraction x max``), the two halves of a plane added: the IES/CIE
    definition for downward beams centred on nadir. None where the intensity at nadir is
    already below the threshold (an off-axis or batwing distribution has no such beam).
    """

    fraction: float
    """Threshold as a fraction of the maximum intensity (0.5 beam, 0.1 field)."""
    c0_c180: float | None
    """Full angle in the C0-C180 plane, degrees."""
    c90_c270: float | None
    """Full angle in the C90-C270 plane, degrees."""


def as_type_c(profile: PhotometricProfile, *, step: float = 0.5) -> PhotometricProfile:
    """A type C profile resampled from a type A or B one (the same profile if already C).

    The exact coordinate change (:func:`native_angles`) maps each point of a type C grid with
    `step`-degree spacing in gamma and C (0-360, no symmetry assumed) to the file's own angles,
    where the intensity is interpolated. :func:`resampling_error` measures what this costs
    (a :class:`ResamplingCost`).
    """
    if profile.photometric_type is PhotometricType.C:
        return profile
    from .profile import make_profile

    g = np.arange(0.0, 180.0 + step / 2, step)
    c = np.arange(0.0, 360.0 + step / 2, step)
    # The measured region of a type A/B file ends on great circles: V = +-90 is the horizon
    # (gamma 90), V = 0 the plane across the polar axis (C90-C270 for type B, C0-C180 for A).
    # A node just past each edge keeps the drop sharp instead of a ramp one step wide.
    eps = 1e-6 * step
    v = profile.vertical_angles
    g = np.union1d(g, [90.0 + eps]) if abs(abs(v[-1]) - 90.0) < 1e-9 or abs(v[0] + 90.0) < 1e-9 \
        else g
    if (abs(v[0]) < 1e-9 and not _mirrored_v(profile)) or abs(v[-1]) < 1e-9:
        edges = (90.0, 270.0) if profile.photometric_type is PhotometricType.B else (0.0, 180.0)
        extra = [(e + s) % 360.0 for e in edges for s in (-eps, eps)]
        c = np.union1d(c, extra)
        g = np.union1d(g, [eps])  # that plane passes through nadir: keep its edge sharp there
    table = intensity_at(profile, c[:, None], g[None, :])
    return make_profile(g, c, table, lamp_count=profile.lamp_count,
                        lumens_per_lamp=profile.lumens_per_lamp,
                        input_watts=profile.input_watts, opening=profile.opening.signed,
                        keywords=profile.keywords, tilt=profile.tilt)


@dataclass(frozen=True)
class ResamplingCost:
    """What converting a type A/B profile to type C costs (a measurement, not an exception:
    what :func:`resampling_error` returns)."""

    rms: float
    """RMS intensity difference over lit directions, fraction of the peak candela."""
    max: float
    """Largest intensity difference on the test directions, fraction of the peak candela."""
    flux: float
    """Relative difference of the exact fluxes, (converted - original) / original."""


def resampling_error(profile: PhotometricProfile, converted: PhotometricProfile, *,
                     samples: int = 200_000, seed: int = 0) -> ResamplingCost:
    """Compare a converted profile with its original at `samples` uniform random directions
    (the same `seed` gives the same result): how far the intensities and the flux moved."""
    rng = np.random.default_rng(seed)
    c, g = _sphere_from_unit_square(rng.random(samples), rng.random(samples))
    a = intensity_at(profile, c, g)
    b = intensity_at(converted, c, g)
    peak = profile.max_candela or 1.0
    lit = (a > 0.01 * peak) | (b > 0.01 * peak)
    d = (b - a)[lit]
    rms = float(np.sqrt(np.mean(d * d))) / peak if d.size else 0.0
    f0 = luminous_flux(profile).value
    f1 = luminous_flux(converted).value
    return ResamplingCost(rms, float(np.abs(b - a).max()) / peak,
                           (f1 - f0) / f0 if f0 else 0.0)


def _half_angle(profile: PhotometricProfile, c: float, threshold: float) -> float | None:
    g = np.concatenate([np.linspace(0.0, 180.0, 3601)])
    vals = intensity_at(profile, np.full_like(g, c), g)
    if vals[0] < threshold:
        return None
    below = np.nonzero(vals < threshold)[0]
    if below.size == 0:
        return 180.0
    k = int(below[0])
    g0, g1, v0, v1 = g[k - 1], g[k], vals[k - 1], vals[k]
    return float(g0 + (v0 - threshold) / (v0 - v1) * (g1 - g0))


def beam_angles(profile: PhotometricProfile, fraction: float = 0.5) -> BeamAngles:
    """Beam (fraction 0.5) or field (0.1) angles in the two main planes, degrees."""
    threshold = fraction * profile.max_candela
    out: list[float | None] = []
    for c in (0.0, 90.0):
        a, b = _half_angle(profile, c, threshold), _half_angle(profile, c + 180.0, threshold)
        out.append(None if a is None or b is None else a + b)
    return BeamAngles(fraction, out[0], out[1])
