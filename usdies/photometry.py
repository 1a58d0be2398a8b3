"""Photometry on the sphere: sample a profile in any direction and integrate its luminous flux.

Convention (the light's frame, as UsdLux lights emit along -Z): vertical angle gamma = 0 is
-Z (nadir), gamma = 180 is +Z; the C0 half-plane points to +X and C90 to +Y, so

    d(C, gamma) = (sin gamma cos C, sin gamma sin C, -cos gamma).

The intensity between the stored angles is bilinear in (C, gamma) on the file's own (uneven)
grid, after expanding the stored half or quadrant by the profile's symmetry. It is zero outside
the measured vertical range and, for a PARTIAL horizontal range, outside the measured planes:
never clamp-extended, never extrapolated. Bilinear is what an engine sampling a texture sees,
so it is the default everywhere; ``interpolation="cubic"`` (:func:`intensity_at`,
:func:`intensity`, :func:`luminous_flux`, the bake) reads the same table with a separable
monotone cubic instead, nearer a smooth beam on a coarse grid (and what Cycles' cubic reading
of an IES file is closer to). Beam and field angles are found on that smooth reading.

Cost: every function here takes time and memory proportional to the candela table (plus its
own fixed number of sample directions): large tables are processed in blocks of rows
(:data:`BLOCK_VALUES` values at a time), so no temporary is ever a multiple of the table.

Needs numpy only (scipy for the Sobol method, imported when used).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .profile import FloatArray, PhotometricProfile, PhotometricType, Symmetry, readonly

__all__ = [
    "INTERPOLATIONS",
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


# -- the cubic reconstruction ---------------------------------------------------------------------
INTERPOLATIONS = ("linear", "cubic")
"""How the intensity is read between the stored angles. ``linear`` (the default): bilinear on
the file's grid, what an engine sampling a texture sees and what every figure of usdies assumes
unless asked otherwise. ``cubic``: a separable shape-preserving (PCHIP) cubic, see
:func:`intensity_at`."""


def _is_cubic(interpolation: str) -> bool:
    """True for ``cubic``, False for ``linear``; a ValueError for anything else."""
    if interpolation == "linear":
        return False
    if interpolation == "cubic":
        return True
    raise ValueError(f"interpolation must be one of {', '.join(INTERPOLATIONS)}, "
                     f"not {interpolation!r}")


def _pchip_interior(hl: FloatArray, hr: FloatArray, dl: FloatArray,
                    dr: FloatArray) -> FloatArray:
    """PCHIP's slope at a node between cells of widths hl, hr with slopes dl, dr (Fritsch and
    Butland's weighted harmonic mean, 0 at a local extremum or beside a flat cell), as scipy's
    PchipInterpolator computes it."""
    w1 = 2.0 * hr + hl
    w2 = hr + 2.0 * hl
    same = np.sign(dl) * np.sign(dr) > 0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        out = (w1 + w2) / (w1 / dl + w2 / dr)
    return np.where(same, out, 0.0)


def _pchip_edge(h0: FloatArray, h1: FloatArray, m0: FloatArray, m1: FloatArray) -> FloatArray:
    """PCHIP's slope at an end node (cell widths h0 next to it, h1 beyond; cell slopes m0, m1):
    the one-sided three-point estimate, kept shape-preserving (scipy's end condition)."""
    with np.errstate(invalid="ignore", over="ignore"):
        d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    d = np.where(np.sign(d) != np.sign(m0), 0.0, d)
    out: FloatArray = np.where((np.sign(m0) != np.sign(m1)) & (np.abs(d) > 3.0 * np.abs(m0)),
                               3.0 * m0, d)
    return out


def _pchip_slopes(x: FloatArray, y: FloatArray) -> FloatArray:
    """Slopes at the nodes `x` (increasing) of the PCHIP interpolant of `y` along its last
    axis: those of scipy.interpolate.PchipInterpolator (linear for two nodes)."""
    n = x.size
    out = np.zeros(y.shape)
    if n < 2:
        return out
    h = np.diff(x)
    d = np.diff(y, axis=-1) / h
    if n == 2:
        out[...] = d
        return out
    out[..., 1:-1] = _pchip_interior(h[:-1], h[1:], d[..., :-1], d[..., 1:])
    out[..., 0] = _pchip_edge(h[0], h[1], d[..., 0], d[..., 1])
    out[..., -1] = _pchip_edge(h[-1], h[-2], d[..., -1], d[..., -2])
    return out


def _hermite(y0: FloatArray, y1: FloatArray, m0: FloatArray, m1: FloatArray, t: FloatArray,
             h: FloatArray) -> FloatArray:
    """The cubic through (0, y0) and (1, y1) with slopes m0, m1 per unit of h, at t."""
    t2 = t * t
    t3 = t2 * t
    out: FloatArray = (y0 * (2.0 * t3 - 3.0 * t2 + 1.0) + y1 * (3.0 * t2 - 2.0 * t3)
                       + h * (m0 * (t3 - 2.0 * t2 + t) + m1 * (t3 - t2)))
    return out


_GAUSS_POINTS = 12
"""Gauss-Legendre points per cell for the integrals of the cubic reconstruction: exact to
rounding for a cubic times sin or cos on cells of up to 180 degrees."""


@functools.lru_cache(maxsize=8)
def _gauss_unit(points: int) -> tuple[FloatArray, FloatArray]:
    """Gauss-Legendre nodes and weights on [0, 1] (computed once per order, read-only)."""
    tau, omega = np.polynomial.legendre.leggauss(points)
    return readonly(0.5 * (tau + 1.0)), readonly(0.5 * omega)


def _weight(name: str, x: FloatArray) -> FloatArray:
    """The integrals' weight function ``one``, ``sin`` or ``cos`` at `x` (radians)."""
    if name == "sin":
        return np.sin(x)
    if name == "cos":
        return np.cos(x)
    return np.ones_like(x)


def _hermite_weights(x_deg: FloatArray, weight: str,
                     points: int = _GAUSS_POINTS) -> tuple[FloatArray, FloatArray]:
    """Weights (for the node values, for the node slopes per degree) with
    sum_j wy_j y_j + wm_j m_j = the integral over x in radians of weight(x) times the cubic
    Hermite interpolant of (x_deg, y, m); weight is ``one``, ``sin`` or ``cos``."""
    wy, wm = np.zeros(x_deg.size), np.zeros(x_deg.size)
    if x_deg.size < 2:
        return wy, wm
    tau, omega = _gauss_unit(points)
    a, b = x_deg[:-1, None], x_deg[1:, None]
    h = b - a
    xq = np.radians(a + h * tau[None, :])
    f = _weight(weight, xq)
    w = f * omega[None, :] * np.radians(h)                  # (cells, points)
    t2, t3 = tau * tau, tau * tau * tau
    wy[:-1] += w @ (2.0 * t3 - 3.0 * t2 + 1.0)
    wy[1:] += w @ (3.0 * t2 - 2.0 * t3)
    wm[:-1] += (w @ (t3 - 2.0 * t2 + tau)) * h[:, 0]
    wm[1:] += (w @ (t3 - t2)) * h[:, 0]
    return wy, wm


class _Cubic:
    """The cubic reconstruction of a profile in its own coordinates (type C: C and gamma; A/B:
    H and V): a PCHIP along the vertical angles of every stored plane (row of the table), then
    a PCHIP across the planes through their values there.

    Each axis is continued past the ends the profile's symmetry continues: mirrored at a
    symmetry plane (QUADRANT, BILATERAL, LATERAL, a type A/B V range starting at 0), periodic
    for a full 0-360 set, and through the poles of type C (nadir and zenith, where the plane
    meets its opposite one, C + 180): so the slope at a symmetry plane is 0 and at nadir that
    of the curve through both half-planes. Elsewhere an end takes PCHIP's one-sided slope and
    the reconstruction is zero outside the measured range, as the linear one."""

    def __init__(self, profile: PhotometricProfile) -> None:
        self.profile = profile
        self.table = profile.candela
        self._ext_t: tuple[FloatArray, FloatArray] | None = None
        self.v = profile.vertical_angles
        kind_c = profile.photometric_type is PhotometricType.C
        sym = profile.symmetry
        h = profile.horizontal_angles
        self.rotational = kind_c and sym is Symmetry.ROTATIONAL
        self.single = h.size == 1
        rows = np.arange(h.size)
        grid = h
        mirror = {Symmetry.QUADRANT, Symmetry.BILATERAL_0_180, Symmetry.BILATERAL_90_270}
        left: tuple[float, int] | None = None
        right: tuple[float, int] | None = None
        self.mirror_ends = (False, False)
        if not self.single:
            if kind_c and sym is Symmetry.NONE:
                grid, wrap = _plane_grid(profile)
                rows = np.arange(grid.size)
                if wrap or np.array_equal(self.table[-1], self.table[0]):
                    rows[-1] = 0        # the closing plane is the first (or holds its values)
                left = (grid[0] - (grid[-1] - grid[-2]), int(rows[-2]))
                right = (grid[-1] + (grid[1] - grid[0]), int(rows[1]))
            elif kind_c and sym in mirror:
                left = (2.0 * grid[0] - grid[1], 1)
                right = (2.0 * grid[-1] - grid[-2], int(rows[-2]))
                self.mirror_ends = (True, True)
            elif not kind_c and sym is Symmetry.LATERAL:
                left = (-grid[1], 1)
                self.mirror_ends = (True, False)
        self.grid = grid
        self.grid_rows = rows
        self.off = 0 if left is None else 1
        xs, rs = [grid], [rows]
        if left is not None:
            xs.insert(0, np.array([left[0]]))
            rs.insert(0, np.array([left[1]]))
        if right is not None:
            xs.append(np.array([right[0]]))
            rs.append(np.array([right[1]]))
        self.ext_x = np.concatenate(xs)
        self.ext_row = np.concatenate(rs).astype(np.intp)
        self.periodic = kind_c and sym is Symmetry.NONE and not self.single
        # the slopes along the vertical angles of every row, with the continued ends
        v, table = self.v, self.table
        nv = v.size
        self.m = np.zeros(table.shape)
        if nv < 2:
            return
        x, y = v, table
        lo = 0
        if kind_c and abs(v[0]) < 1e-9:                # through nadir into the opposite plane
            x = np.concatenate([[-v[1]], x])
            y = np.concatenate([self._opposite(1)[:, None], y], axis=1)
            lo = 1
        elif not kind_c and _mirrored_v(profile):      # mirrored about V = 0
            x = np.concatenate([[-v[1]], x])
            y = np.concatenate([table[:, 1:2], y], axis=1)
            lo = 1
        if kind_c and abs(v[-1] - 180.0) < 1e-9:       # through zenith likewise
            x = np.concatenate([x, [360.0 - v[-2]]])
            y = np.concatenate([y, self._opposite(nv - 2)[:, None]], axis=1)
        self.m = _pchip_slopes(x, y)[:, lo:lo + nv]

    def _opposite(self, col: int) -> FloatArray:
        """For each row (type C plane at C), the reconstruction at the stored vertical angle
        `col` in the opposite half-plane, C + 180 (folded by the symmetry)."""
        h = self.profile.horizontal_angles
        if self.single:
            same: FloatArray = self.table[:, col].copy()
            return same
        c = _fold(np.mod(h + 180.0, 360.0), self.profile)
        out: FloatArray = self._across(c, lambda rows: self.table[rows, col])
        return out

    def _across(self, hq: FloatArray, values: Callable[[npt.NDArray[np.intp]], FloatArray]
                ) -> FloatArray:
        """The PCHIP across the planes at outer coordinates `hq` (1-D, folded), from the planes'
        values there: values(rows) gives them for an (N, 4) array of table rows (the two planes
        around each point and one more on each side). Zero outside the grid."""
        i, t, inside = interp_axis(hq, self.grid)
        n = self.ext_x.size
        idx = (i + self.off)[:, None] + np.arange(-1, 3)[None, :]
        valid = (idx >= 0) & (idx < n)
        idx = np.minimum(np.maximum(idx, 0), n - 1)
        x = self.ext_x[idx]
        y = values(self.ext_row[idx])
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            h0, h1, h2 = x[:, 1] - x[:, 0], x[:, 2] - x[:, 1], x[:, 3] - x[:, 2]
            d0 = (y[:, 1] - y[:, 0]) / h0
            d1 = (y[:, 2] - y[:, 1]) / h1
            d2 = (y[:, 3] - y[:, 2]) / h2
            lv, rv = valid[:, 0], valid[:, 3]
            s1 = np.where(lv, _pchip_interior(h0, h1, d0, d1),
                          np.where(rv, _pchip_edge(h1, h2, d1, d2), d1))
            s2 = np.where(rv, _pchip_interior(h1, h2, d1, d2),
                          np.where(lv, _pchip_edge(h1, h0, d1, d0), d1))
        out = _hermite(y[:, 1], y[:, 2], s1, s2, t, h1)
        return np.where(inside, out, 0.0)

    def _inner_at(self, vq: FloatArray) -> tuple[Callable[[npt.NDArray[np.intp]], FloatArray],
                                                 npt.NDArray[np.bool_]]:
        """The rows' PCHIPs along the vertical angles at `vq` (1-D): a function of an array of
        rows (N, k) giving (N, k) values, and the inside-mask of `vq`."""
        v, table, m = self.v, self.table, self.m
        if v.size == 1:
            return (lambda rows: table[rows, 0]), vq == v[0]
        j, t, inside = interp_axis(vq, v)
        hv = np.diff(v)[j]
        jj, tt, hh = j[:, None], t[:, None], hv[:, None]

        def values(rows: npt.NDArray[np.intp]) -> FloatArray:
            return _hermite(table[rows, jj], table[rows, jj + 1], m[rows, jj], m[rows, jj + 1],
                            tt, hh)

        return values, inside

    def at(self, hq: FloatArray, vq: FloatArray) -> FloatArray:
        """The reconstruction at folded native angles (outer `hq`, inner `vq`, 1-D, degrees)."""
        values, v_in = self._inner_at(vq)
        if self.single:
            out = values(np.zeros((vq.size, 1), np.intp))[:, 0]
            inside = v_in if self.rotational else v_in & (hq == self.grid[0])
            return np.where(inside, out, 0.0)
        return np.where(v_in, self._across(hq, values), 0.0)

    def rows_at(self, vq: FloatArray) -> FloatArray:
        """The continued planes (every node of ext_x: the stored rows are those from `off`) at
        inner angles `vq`, zero outside the vertical range: (len(vq), nodes)."""
        if self._ext_t is None:      # the table and slopes by vertical angle, as ext_x's rows
            self._ext_t = (np.ascontiguousarray(self.table[self.ext_row].T),
                           np.ascontiguousarray(self.m[self.ext_row].T))
        tt, mt = self._ext_t
        v = self.v
        if v.size == 1:
            out: FloatArray = np.where((vq == v[0])[:, None], tt[0][None, :], 0.0)
            return out
        j, t, inside = interp_axis(vq, v)
        hv = np.diff(v)[j]
        out = np.where(inside[:, None], _hermite(tt[j], tt[j + 1], mt[j], mt[j + 1],
                                                 t[:, None], hv[:, None]), 0.0)
        return out

    def grid_at(self, hq: FloatArray, vq: FloatArray) -> FloatArray:
        """The reconstruction on the grid of inner angles `vq` (rows) by folded outer angles
        `hq` (columns): each plane read at every row once, its slopes across the planes once
        per row, in blocks of rows."""
        out = np.empty((vq.size, hq.size))
        if self.single:
            for a, b in _row_blocks(vq.size, hq.size):
                col = self.rows_at(vq[a:b])[:, 0]
                out[a:b] = col[:, None]
            if not self.rotational:
                out[:, hq != self.grid[0]] = 0.0
            return out
        i, t, inside = interp_axis(hq, self.grid)
        e = i + self.off
        width = np.diff(self.grid)[i]
        n = self.grid.size
        for a, b in _row_blocks(vq.size, max(hq.size, self.ext_x.size)):
            p = self.rows_at(vq[a:b])
            d = _pchip_slopes(self.ext_x, p)[:, self.off:self.off + n]
            out[a:b] = _hermite(p[:, e], p[:, e + 1], d[:, i], d[:, i + 1], t, width)
        if not inside.all():
            out[:, ~inside] = 0.0
        return out

    # -- integrals: exact for the linear part, Gauss-Legendre for the rest ------------------
    def _outer_weights(self) -> tuple[FloatArray, FloatArray, bool]:
        """Weights of the grid nodes' values and slopes in the integral across the planes
        (radians; type A/B weighted by cos H), and whether the slopes' share can be nonzero.
        It vanishes where the slopes' weights cancel row by row (an even spacing: they
        telescope) or the slopes themselves are 0 (a mirrored end)."""
        kind_c = self.profile.photometric_type is PhotometricType.C
        wy, wm = _hermite_weights(self.grid, "one" if kind_c else "cos")
        wm = wm.copy()
        if self.mirror_ends[0]:
            wm[0] = 0.0
        if self.mirror_ends[1]:
            wm[-1] = 0.0
        per_row = np.bincount(self.grid_rows, weights=wm, minlength=self.table.shape[0])
        scale = float(np.abs(_hermite_weights(self.grid, "one")[1]).max())
        needed = bool(np.abs(per_row).max() > 1e-9 * scale) if scale > 0 else False
        return wy, wm, needed

    def _slope_term(self, wm: FloatArray, weight: str, points: int) -> float:
        """The integral over the inner angles (radians, times `weight`) of
        sum_g wm_g x (slope across the planes at grid node g), by `points`-point
        Gauss-Legendre on each cell of the vertical angles."""
        v = self.v
        tau, omega = _gauss_unit(points)
        total = 0.0
        cells = v.size - 1
        n = self.grid.size
        for a, b in _row_blocks(cells, points * self.ext_x.size):
            lo, hi = v[a:b, None], v[a + 1:b + 1, None]
            xq = (lo + (hi - lo) * tau[None, :]).reshape(-1)
            w = (np.radians(hi - lo) * omega[None, :]).reshape(-1)
            f = _weight(weight, np.radians(xq))
            p = self.rows_at(xq)
            d = _pchip_slopes(self.ext_x, p)[:, self.off:self.off + n]
            total += float((w * f) @ (d @ wm))
        return total

    def flux(self) -> tuple[float, float]:
        """The integral of the reconstruction over the sphere, lumens (before TILT), and a
        bound on its error: rounding where it is exact, else the difference of two
        Gauss-Legendre orders on the slopes' share."""
        p = self.profile
        kind_c = p.photometric_type is PhotometricType.C
        if self.v.size < 2:
            return 0.0, 0.0
        iy, im = _hermite_weights(self.v, "sin" if kind_c else "one")
        per_row = self.table @ iy + self.m @ im          # each row along its vertical angles
        if self.single:
            value = 2.0 * math.pi * float(per_row[0]) if self.rotational else 0.0
            return value, abs(value) * 1e-13
        wy, wm, needed = self._outer_weights()
        value = float(wy @ per_row[self.grid_rows])
        err = 0.0
        if needed:
            fine = self._slope_term(wm, "sin" if kind_c else "one", _GAUSS_POINTS)
            coarse = self._slope_term(wm, "sin" if kind_c else "one", _GAUSS_POINTS // 2)
            value += fine
            err = abs(fine - coarse)
        if kind_c:
            factor = {Symmetry.QUADRANT: 4.0, Symmetry.BILATERAL_0_180: 2.0,
                      Symmetry.BILATERAL_90_270: 2.0}.get(p.symmetry, 1.0)
        else:
            factor = (2.0 if p.symmetry is Symmetry.LATERAL else 1.0) * \
                (2.0 if _mirrored_v(p) else 1.0)
        value *= factor
        return value, factor * err + abs(value) * 1e-13

    def c_mean(self, g: FloatArray) -> FloatArray:
        """Type C: the mean over C (the integral over C divided by 2 pi) of the reconstruction
        at vertical angles `g` (1-D, degrees), candela; zero outside the vertical range."""
        if self.single:
            out: FloatArray = self.rows_at(g)[:, 0] if self.rotational else np.zeros(g.size)
            return out
        wy, wm, needed = self._outer_weights()
        factor = {Symmetry.QUADRANT: 4.0, Symmetry.BILATERAL_0_180: 2.0,
                  Symmetry.BILATERAL_90_270: 2.0}.get(self.profile.symmetry, 1.0)
        res = np.empty(g.size)
        n = self.grid.size
        for a, b in _row_blocks(g.size, self.ext_x.size):
            p = self.rows_at(g[a:b])
            vals = p[:, self.off:self.off + n] @ wy
            if needed:
                vals = vals + _pchip_slopes(self.ext_x, p)[:, self.off:self.off + n] @ wm
            res[a:b] = vals
        res *= factor / (2.0 * math.pi)
        return res


def _native_folded(profile: PhotometricProfile, c_deg: npt.ArrayLike,
                   gamma_deg: npt.ArrayLike) -> tuple[FloatArray, FloatArray, tuple[int, ...]]:
    """The folded native (horizontal, vertical) angles of type C directions, flattened, and
    the shape they broadcast to."""
    if profile.photometric_type is PhotometricType.C:
        c = np.mod(np.asarray(c_deg, dtype=np.float64), 360.0)
        g = np.asarray(gamma_deg, dtype=np.float64)
        c, g = np.broadcast_arrays(c, g)
        return _fold(c, profile).reshape(-1), g.reshape(-1), c.shape
    hh, vv = native_angles(profile, c_deg, gamma_deg)
    if profile.symmetry is Symmetry.LATERAL:
        hh = np.abs(hh)
    if _mirrored_v(profile):
        vv = np.abs(vv)
    return hh.reshape(-1), vv.reshape(-1), hh.shape


def _cubic_at(field: _Cubic, c_deg: npt.ArrayLike, gamma_deg: npt.ArrayLike) -> FloatArray:
    """The cubic reconstruction (cd, before TILT) towards type C angles (C, gamma)."""
    hq, vq, shape = _native_folded(field.profile, c_deg, gamma_deg)
    out = np.empty(hq.size)
    for a, b in _row_blocks(hq.size, 64):
        out[a:b] = field.at(hq[a:b], vq[a:b])
    return out.reshape(shape)


def intensity_at(profile: PhotometricProfile, c_deg: npt.ArrayLike, gamma_deg: npt.ArrayLike,
                 tilt: float = 0.0, *, interpolation: str = "linear") -> FloatArray:
    """Intensity (cd) towards type C angles (C, gamma) in degrees (any shapes, broadcast).

    Every photometric type is sampled in its own coordinates (see :func:`native_angles`):
    symmetric halves folded back, zero outside what was measured. Between the stored angles:

    * ``interpolation="linear"`` (the default): bilinear on the file's grid, what an engine
      sampling a texture sees.
    * ``"cubic"``: a separable shape-preserving cubic: along the vertical angles of each
      stored plane a PCHIP (Fritsch-Carlson monotone cubic, scipy's PchipInterpolator), then
      across the planes a PCHIP through their values there. It passes through every stored
      value, never overshoots (no ringing, never negative, never above the table's maximum:
      between two stored values it stays between them) and its extrema lie on stored angles.
      The axes are continued where the data continue: mirrored at symmetry planes, periodic
      round a full 0-360 set, and through nadir and zenith into the opposite half-plane (so a
      beam centred on nadir has a flat top there); other ends take PCHIP's one-sided slope.
    """
    if _is_cubic(interpolation):
        cubic = _cubic_at(_Cubic(profile), c_deg, gamma_deg)
        f = tilt_factor(profile, tilt)
        return cubic * f if f != 1.0 else cubic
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
                   tilt: float = 0.0, *, interpolation: str = "linear") -> FloatArray:
    """Intensity (cd) on the grid of every vertical angle `gamma_deg` by every horizontal angle
    `c_deg` (degrees, 1-D): an array (gamma rows, C columns), the same numbers as
    ``intensity_at(profile, c[None, :], gamma[:, None])``.

    For type C each axis is located in the file's grid once (not once per grid point), the
    planes are interpolated in gamma at every row once, and the grid is filled row block by row
    block: time and memory grow with the grid and the planes it reads, not with the table.
    With ``interpolation="cubic"`` the numbers of ``intensity_at(..., interpolation="cubic")``,
    each plane likewise read at every row once.
    """
    c = np.asarray(c_deg, dtype=np.float64).reshape(-1)
    g = np.asarray(gamma_deg, dtype=np.float64).reshape(-1)
    if _is_cubic(interpolation):
        return _cubic_grid(_Cubic(profile), c, g, tilt)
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


def _cubic_grid(field: _Cubic, c: FloatArray, g: FloatArray, tilt: float = 0.0) -> FloatArray:
    """:func:`intensity_grid` of the cubic reconstruction `field` (1-D angles, degrees)."""
    profile = field.profile
    if profile.photometric_type is PhotometricType.C and c.size and g.size:
        out = field.grid_at(_fold(np.mod(c, 360.0), profile), g)
    else:
        out = np.empty((g.size, c.size))
        for i, j in _row_blocks(g.size, c.size):
            out[i:j] = _cubic_at(field, c[None, :], g[i:j, None])
    f = tilt_factor(profile, tilt)
    if f != 1.0:
        out *= f
    return out


def intensity(profile: PhotometricProfile, directions: npt.ArrayLike,
              tilt: float = 0.0, *, interpolation: str = "linear") -> FloatArray:
    """Luminous intensity (cd) of `profile` towards unit vectors (N x 3) in the light's frame.

    Emission along -Z is vertical angle 0; C0 points to +X, C90 to +Y. Vectors need not be
    normalised (zero vectors give 0). `tilt` is the luminaire tilt in degrees for TILT data.
    `interpolation`: ``linear`` (bilinear, the default) or ``cubic`` (see :func:`intensity_at`).
    """
    d = np.asarray(directions, dtype=np.float64)
    if d.ndim != 2 or d.shape[1] != 3:
        raise ValueError(f"directions must have shape (N, 3), not {d.shape}")
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    r = np.sqrt(x * x + y * y + z * z)
    with np.errstate(invalid="ignore", divide="ignore"):
        gamma = np.degrees(np.arccos(np.clip(-z / r, -1.0, 1.0)))
    c = np.degrees(np.arctan2(y, x))
    out = intensity_at(profile, c, gamma, tilt, interpolation=interpolation)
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
    if _is_cubic(interpolation):
        return _Cubic(profile).c_mean(profile.vertical_angles)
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
             tilt: float, rtol: float, replicates: int,
             interpolation: str = "linear") -> FluxResult:
    rng = np.random.default_rng(seed)
    four_pi = 4.0 * math.pi
    peak = max_intensity(profile, tilt)
    if method == "monte-carlo":
        u, v = rng.random(samples), rng.random(samples)
        vals = intensity_at(profile, *_sphere_from_unit_square(u, v), tilt,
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
            from scipy.stats import qmc

            m = max(1, math.ceil(math.log2(per)))
            pts = qmc.Sobol(d=2, scramble=True, seed=rng).random_base2(m)
            u, v = pts[:, 0], pts[:, 1]
        vals = intensity_at(profile, *_sphere_from_unit_square(u, v), tilt,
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
    value, err = _Cubic(profile).flux()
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
    cubic = _is_cubic(interpolation)
    if method == "exact":
        return _exact_cubic(profile, tilt, rtol) if cubic else _exact(profile, tilt)
    if method not in FLUX_METHODS:
        raise ValueError(f"unknown flux method {method!r}; choose one of {', '.join(FLUX_METHODS)}")
    if samples < 2:
        raise ValueError("samples must be at least 2")
    return _sampled(profile, method, samples, seed, tilt, rtol, replicates, interpolation)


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
    """Beam (or field) angles of the main downward lobe in the two main planes, degrees.

    What is measured, in each plane (C0-C180, C90-C270) on its own: the intensity along the
    plane is one curve of the signed angle theta from nadir (theta = gamma towards C0, or C90;
    -gamma towards C180, or C270), read on a smooth curve through the stored values (the
    monotone cubic of :func:`intensity_at`, ``interpolation="cubic"``, unless asked otherwise).

    1. The main downward lobe is the curve's largest local maximum strictly below the
       horizontal (|theta| < 90; among equals the one nearest nadir, then the one towards C0
       or C90); its intensity, the lobe's own maximum, is the reference (not the profile's
       peak, which for a direct-indirect luminaire is the upward lobe's).
    2. From the lobe's maximum the curve is followed outwards both ways to where it first
       falls below ``fraction x`` that maximum (or the measured range ends; or zenith, where
       the plane closes on itself): the full angle between those two directions. For a beam
       containing nadir that is the half-angles of the two half-planes added (IES and CIE
       for a downlight).
    3. A lobe peaking off nadir (a tilted beam, an asymmetric street light, a batwing) is
       measured about its own maximum, the direction of the beam axis (the IES/CIE rule for
       asymmetric beams, NEMA's for floodlights): the same figure as above when the curve
       stays above the threshold through nadir; when it dips below it there, the angle is that
       of the wing around the largest maximum alone (the two wings of a symmetric batwing are
       the same), and ``*_axis`` says where the beam points.
    4. None where the plane has no downward lobe: nothing below the horizontal reaching 1% of
       the profile's peak candela (:data:`BEAM_LIT`: spill, noise, a dark plane), or the light
       there only rising towards the horizon (the flank of an upward lobe).
    """

    fraction: float
    """Threshold as a fraction of the lobe's maximum (0.5 beam, 0.1 field)."""
    c0_c180: float | None
    """Full angle in the C0-C180 plane, degrees."""
    c90_c270: float | None
    """Full angle in the C90-C270 plane, degrees."""
    c0_c180_axis: float | None = None
    """Signed angle from nadir of the lobe's maximum in the C0-C180 plane, degrees (positive
    towards C0): 0 for a beam centred on nadir."""
    c90_c270_axis: float | None = None
    """Likewise in the C90-C270 plane (positive towards C90)."""
    c0_c180_edges: tuple[float, float] | None = None
    """The signed angles where the C0-C180 beam ends (towards C180, towards C0), degrees:
    ``c0_c180`` is their difference."""
    c90_c270_edges: tuple[float, float] | None = None
    """Likewise in the C90-C270 plane (towards C270, towards C90)."""
    c0_c180_peak: float | None = None
    """The lobe's maximum in the C0-C180 plane, candela (before any TILT factor)."""
    c90_c270_peak: float | None = None
    """Likewise in the C90-C270 plane."""


def as_type_c(profile: PhotometricProfile, *, step: float = 0.5,
              interpolation: str = "linear") -> PhotometricProfile:
    """A type C profile resampled from a type A or B one (the same profile if already C).

    The exact coordinate change (:func:`native_angles`) maps each point of a type C grid with
    `step`-degree spacing in gamma and C (0-360, no symmetry assumed) to the file's own angles,
    where the intensity is interpolated (`interpolation`, see :func:`intensity_at`).
    :func:`resampling_error` measures what this costs (a :class:`ResamplingCost`).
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
    table = intensity_at(profile, c[:, None], g[None, :], interpolation=interpolation)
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
                     samples: int = 200_000, seed: int = 0,
                     interpolation: str = "linear") -> ResamplingCost:
    """Compare a converted profile with its original at `samples` uniform random directions
    (the same `seed` gives the same result): how far the intensities and the flux moved, both
    read with `interpolation` (see :func:`intensity_at`)."""
    rng = np.random.default_rng(seed)
    c, g = _sphere_from_unit_square(rng.random(samples), rng.random(samples))
    a = intensity_at(profile, c, g, interpolation=interpolation)
    b = intensity_at(converted, c, g, interpolation=interpolation)
    peak = profile.max_candela or 1.0
    lit = (a > 0.01 * peak) | (b > 0.01 * peak)
    d = (b - a)[lit]
    rms = float(np.sqrt(np.mean(d * d))) / peak if d.size else 0.0
    f0 = luminous_flux(profile, interpolation=interpolation).value
    f1 = luminous_flux(converted, interpolation=interpolation).value
    return ResamplingCost(rms, float(np.abs(b - a).max()) / peak,
                           (f1 - f0) / f0 if f0 else 0.0)


def _plane_nodes(profile: PhotometricProfile, c: float) -> tuple[FloatArray,
                                                                  npt.NDArray[np.bool_]]:
    """The signed angles from nadir (degrees, increasing) at which the plane through C and
    C + 180 meets the file's own grid, and for each interval between two of them whether it
    lies inside the measured range (the curve is zero across the others)."""
    v = profile.vertical_angles
    ptype = profile.photometric_type
    if ptype is PhotometricType.C:
        if abs(v[0]) < 1e-9:
            nodes = np.concatenate([-v[:0:-1], [0.0], v[1:]])
            return nodes, np.ones(nodes.size - 1, bool)
        nodes = np.concatenate([-v[::-1], v])
        inside = np.ones(nodes.size - 1, bool)
        inside[v.size - 1] = False                   # across nadir, outside the range
        return nodes, inside
    along_v = (ptype is PhotometricType.B) == (c % 180.0 == 0.0)
    if along_v:          # type B C0-C180 (H = 0, V = theta), type A C90-C270 (H = 0, V = theta)
        axis = v
        mirrored = _mirrored_v(profile)
        limit = 180.0
    else:                # type B C90-C270 (theta = -H), type A C0-C180 (theta = H), V = 0
        h = profile.horizontal_angles
        axis = np.sort(-h) if ptype is PhotometricType.B else h
        mirrored = profile.symmetry is Symmetry.LATERAL
        limit = 90.0
    if mirrored:
        a = np.abs(axis)
        axis = np.unique(np.concatenate([-a, a]))
    axis = axis[np.abs(axis) <= limit + 1e-9]
    return axis, np.ones(max(axis.size - 1, 0), bool)


BEAM_LIT = 0.01
"""Fraction of the profile's peak candela that a downward lobe's maximum must reach to count
as one for :func:`beam_angles` (the bake's test of a lit direction, too): below it a plane's
light below the horizontal is spill or noise, and the plane has no beam."""


_Lobe = tuple[int, list[list[float]], float]
"""A plane's downward lobe: the node of its maximum, for each fraction the two ends of the beam
(NaN while still to be found), and its maximum, candela."""


def _lobe_in_plane(nodes: FloatArray, inside: npt.NDArray[np.bool_], y: FloatArray,
                   fractions: list[float], floor: float,
                   pending: list[tuple[float, float, float, list[float], int]]
                   ) -> _Lobe | None:
    """The plane's main downward lobe (see :class:`BeamAngles`), or None; the node values `y`
    are the curve at `nodes`. Each end of a beam that lies between two nodes is left NaN and
    its bracket (above, below, threshold, ends, index, for the plane through C) appended to
    `pending` (above, below, threshold, the ends, which end); the others are the ends of the
    measured range (or zenith)."""
    n = nodes.size
    if n == 0:
        return None
    left = np.zeros(n)
    right = np.zeros(n)
    left[1:] = np.where(inside, y[:-1], 0.0)
    right[:-1] = np.where(inside, y[1:], 0.0)
    peaks = np.flatnonzero((y > 0) & (y >= floor) & (y >= left) & (y >= right)
                           & (np.abs(nodes) < 90.0))
    if peaks.size == 0:
        return None
    # the largest; then nearest nadir; then towards C0 (C90)
    p = int(min(peaks, key=lambda k: (-y[k], abs(nodes[k]), nodes[k] < 0)))
    top = float(y[p])
    ends_all: list[list[float]] = []
    for fraction in fractions:
        t = fraction * top
        ends: list[float] = []
        for side, step in enumerate((-1, 1)):
            k = p
            while True:
                cell = k if step > 0 else k - 1
                if cell < 0 or cell >= n - 1 or not inside[cell]:
                    ends.append(float(nodes[k]))       # the measured range (or zenith) ends
                    break
                if y[k + step] < t:
                    ends.append(math.nan)
                    pending.append((float(nodes[k]), float(nodes[k + step]), t, ends, side))
                    break
                k += step
        ends_all.append(ends)
    return p, ends_all, top


_SECTIONS = 32
"""Points per bracket and round when the beam's ends are refined: each round narrows every
bracket 32 times, so 10 rounds find a crossing within a cell of up to 180 degrees to 2e-13."""


def _refine(read: Callable[[FloatArray, FloatArray], FloatArray],
            pending: list[tuple[float, float, float, list[float], int]],
            planes: list[float]) -> None:
    """Find where the curve first falls below the threshold in every bracket (all at once),
    writing each crossing into its list of ends."""
    if not pending:
        return
    a = np.array([q[0] for q in pending])
    b = np.array([q[1] for q in pending])
    t = np.array([q[2] for q in pending])
    cs = np.array(planes)[:, None]
    frac = np.linspace(0.0, 1.0, _SECTIONS + 1)[None, :]
    rows = np.arange(a.size)
    for _ in range(10):
        pts = a[:, None] + (b - a)[:, None] * frac
        pts[:, 0], pts[:, -1] = a, b
        below = read(np.broadcast_to(cs, pts.shape).reshape(-1),
                     pts.reshape(-1)).reshape(pts.shape) < t[:, None]
        below[:, -1] = True
        below[:, 0] = False
        k = np.argmax(below, axis=1)                  # the first point below from a's side
        a, b = pts[rows, k - 1], pts[rows, k]
    for (_, _, _, ends, side), x in zip(pending, 0.5 * (a + b), strict=True):
        ends[side] = float(x)


def beam_angles(profile: PhotometricProfile, fraction: float = 0.5, *,
                interpolation: str = "cubic") -> BeamAngles:
    """Beam (fraction 0.5) or field (0.1) angles of the main downward lobe in the two main
    planes, degrees: see :class:`BeamAngles` for what is measured.

    The crossings are found on the smooth reading of the stored values (`interpolation`
    ``cubic``, the default: the monotone cubic of :func:`intensity_at`, to 1e-12 degrees by
    bisection), not on the bilinear interpolant, whose chords run outside a beam's convex
    flanks (a field angle 2% too wide on a 5-degree grid); ``linear`` reads the bilinear
    interpolant instead. TILT factors scale every direction alike and change nothing here.
    """
    return _beam_angles(profile, [fraction], interpolation)[0]


def _beam_angles(profile: PhotometricProfile, fractions: list[float],
                 interpolation: str) -> list[BeamAngles]:
    """:func:`beam_angles` for several fractions, the lobes found once."""
    for f in fractions:
        if not 0.0 < f < 1.0:
            raise ValueError(f"fraction must be between 0 and 1 (exclusive), not {f!r}")
    cubic = _is_cubic(interpolation)
    field = _Cubic(profile) if cubic else None

    def read(cs: FloatArray, theta: FloatArray) -> FloatArray:
        c = np.where(theta >= 0.0, cs, cs + 180.0)
        g = np.abs(theta)
        if field is not None:
            return _cubic_at(field, c, g)
        return intensity_at(profile, c, g)

    floor = BEAM_LIT * profile.max_candela
    cuts = [(c, *_plane_nodes(profile, c)) for c in (0.0, 90.0)]
    theta = np.concatenate([nodes for _, nodes, _ in cuts])
    ys = read(np.concatenate([np.full(nodes.size, c) for c, nodes, _ in cuts]), theta)
    pending: list[tuple[float, float, float, list[float], int]] = []
    which: list[float] = []
    lobes: list[_Lobe | None] = []
    start = 0
    for c, nodes, inside in cuts:
        before = len(pending)
        lobes.append(_lobe_in_plane(nodes, inside, ys[start:start + nodes.size], fractions,
                                    floor, pending))
        which += [c] * (len(pending) - before)
        start += nodes.size
    _refine(read, pending, which)
    out = []
    for i, f in enumerate(fractions):
        full: list[float | None] = []
        axis: list[float | None] = []
        edges: list[tuple[float, float] | None] = []
        peak: list[float | None] = []
        for lobe, (_, nodes, _) in zip(lobes, cuts, strict=True):
            if lobe is None:
                full.append(None)
                axis.append(None)
                edges.append(None)
                peak.append(None)
                continue
            p, ends, top = lobe
            lo, hi = ends[i]
            full.append(hi - lo)
            axis.append(float(nodes[p]))
            edges.append((lo, hi))
            peak.append(top)
        out.append(BeamAngles(f, full[0], full[1], axis[0], axis[1], edges[0], edges[1],
                              peak[0], peak[1]))
    return out
