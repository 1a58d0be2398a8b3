"""The cubic reading of a profile (``interpolation="cubic"``): a separable shape-preserving
cubic (PCHIP) in the file's own coordinates, its values, grids and integrals.

Numpy only. The PCHIP is written here rather than taken from scipy's PchipInterpolator, whose
numbers it reproduces to rounding (``pchip_slopes`` is held to scipy's within 1e-13 in
tests/photometry/test_interpolation.py), because scipy cannot give the same results the same way:

* Across the planes the reading is one PCHIP per point read, through the planes' values at
  that point's own vertical angle: :meth:`Cubic.at` builds each from the four nodes around
  its point, the end condition chosen point by point from which neighbours exist (O(4) per
  point, vectorised over the points). scipy builds one interpolant per set of curves and
  evaluates each of them at every point: O(points x planes) to build and O(points^2) to read.
* scipy's numbers are the same to rounding only, not the same bits (its interior slope is
  1 / ((w1/d0 + w2/d1) / (w1 + w2)) where this one is (w1 + w2) / (w1/d0 + w2/d1), and its node
  slopes are public only through the derivative polynomial). Measured on the 5 stage profiles
  and the 282 readable corpus profiles: along the planes its slopes differ by at most 1.5e-16
  of (peak / smallest step) and its values by 5.1e-16 of the peak, bit-identical on 2 of the
  286 profiles with three or more vertical angles; swapped in for the slopes here it moves the
  cubic intensities of 278 of the 287 profiles in their last bits (at most 4.0e-16 of the
  peak) and one cubic flux (1.1e-16), so cubic bakes would change their bytes, and it is 1.7
  times slower (2.62 s against 1.58 s for the cubic flux, beam angle and 2,000 intensities of
  every profile: a PPoly built per call).
* scipy needs two nodes (one vertical angle has zero slopes here) and does not silence the
  overflow of its end condition, a RuntimeWarning the tests raise as an error.

The axes are continued where the data continue (see :class:`Cubic`). The integrals are exact
for the linear part and by Gauss-Legendre quadrature for the rest.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from ..profile import FloatArray, PhotometricProfile, PhotometricType, Symmetry, readonly
from .grid import (
    fold_c,
    interp_axis,
    mirrored_v,
    native_folded,
    plane_grid,
    row_blocks,
    tilt_factor,
)

__all__ = ["Cubic", "cubic_at", "cubic_grid", "pchip_slopes"]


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


def pchip_slopes(x: FloatArray, y: FloatArray) -> FloatArray:
    """Slopes at the nodes `x` (increasing, degrees) of the PCHIP interpolant of `y` along its
    last axis, units of `y` per degree: those of scipy.interpolate.PchipInterpolator to
    rounding (see the module notes; linear for two nodes, zero for one)."""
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


class Cubic:
    """The cubic reconstruction of a profile in its own coordinates (type C: C and gamma; A/B:
    H and V): a PCHIP along the vertical angles of every stored plane (row of the table), then
    a PCHIP across the planes through their values there.

    Each axis is continued past the ends the profile's symmetry continues: mirrored at a
    symmetry plane (QUADRANT, BILATERAL, LATERAL, a type A/B V range starting at 0), periodic
    for a full 0-360 set, and through the poles of type C (nadir and zenith, where the plane
    meets its opposite one, C + 180): so the slope at a symmetry plane is 0 and at nadir that
    of the curve through both half-planes. Elsewhere an end takes PCHIP's one-sided slope and
    the reconstruction is zero outside the measured range, as the linear one.

    A class rather than a frozen dataclass: it is built once per profile (the slopes along
    every plane), read many times (values, grids, integrals, the bake's error figures), and
    keeps the table by vertical angle once :meth:`rows_at` first needs it. Its readings do not
    include the TILT factor (:func:`cubic_at` and :func:`cubic_grid` say which do).

    Attributes read outside this module (the bake's):
        profile: the profile reconstructed.
        v: its vertical angles (the inner axis: gamma, or V for types A/B), degrees.
        m: the slopes along the inner axis at every stored value, candela per degree.
        grid: the outer axis's nodes (C, or H), degrees, closed at 360 for a full set.
        ext_x: ``grid`` continued by one node past each end the symmetry continues, degrees.
        off: the index in ``ext_x`` of ``grid[0]`` (0 or 1).
    """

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
                grid, wrap = plane_grid(profile)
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
        elif not kind_c and mirrored_v(profile):      # mirrored about V = 0
            x = np.concatenate([[-v[1]], x])
            y = np.concatenate([table[:, 1:2], y], axis=1)
            lo = 1
        if kind_c and abs(v[-1] - 180.0) < 1e-9:       # through zenith likewise
            x = np.concatenate([x, [360.0 - v[-2]]])
            y = np.concatenate([y, self._opposite(nv - 2)[:, None]], axis=1)
        self.m = pchip_slopes(x, y)[:, lo:lo + nv]

    def _opposite(self, col: int) -> FloatArray:
        """For each row (type C plane at C), the reconstruction at the stored vertical angle
        `col` in the opposite half-plane, C + 180 (folded by the symmetry)."""
        h = self.profile.horizontal_angles
        if self.single:
            same: FloatArray = self.table[:, col].copy()
            return same
        c = fold_c(np.mod(h + 180.0, 360.0), self.profile)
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
            for a, b in row_blocks(vq.size, hq.size):
                col = self.rows_at(vq[a:b])[:, 0]
                out[a:b] = col[:, None]
            if not self.rotational:
                out[:, hq != self.grid[0]] = 0.0
            return out
        i, t, inside = interp_axis(hq, self.grid)
        e = i + self.off
        width = np.diff(self.grid)[i]
        n = self.grid.size
        for a, b in row_blocks(vq.size, max(hq.size, self.ext_x.size)):
            p = self.rows_at(vq[a:b])
            d = pchip_slopes(self.ext_x, p)[:, self.off:self.off + n]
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
        for a, b in row_blocks(cells, points * self.ext_x.size):
            lo, hi = v[a:b, None], v[a + 1:b + 1, None]
            xq = (lo + (hi - lo) * tau[None, :]).reshape(-1)
            w = (np.radians(hi - lo) * omega[None, :]).reshape(-1)
            f = _weight(weight, np.radians(xq))
            p = self.rows_at(xq)
            d = pchip_slopes(self.ext_x, p)[:, self.off:self.off + n]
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
                (2.0 if mirrored_v(p) else 1.0)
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
        for a, b in row_blocks(g.size, self.ext_x.size):
            p = self.rows_at(g[a:b])
            vals = p[:, self.off:self.off + n] @ wy
            if needed:
                vals = vals + pchip_slopes(self.ext_x, p)[:, self.off:self.off + n] @ wm
            res[a:b] = vals
        res *= factor / (2.0 * math.pi)
        return res


def cubic_at(field: Cubic, c_deg: npt.ArrayLike, gamma_deg: npt.ArrayLike) -> FloatArray:
    """The cubic reconstruction `field` (cd, before TILT) towards type C angles (C, gamma) in
    degrees (any shapes, broadcast): ``intensity_at(..., interpolation="cubic")`` without the
    TILT factor, `field` built once for many calls."""
    hq, vq, shape = native_folded(field.profile, c_deg, gamma_deg)
    out = np.empty(hq.size)
    for a, b in row_blocks(hq.size, 64):
        out[a:b] = field.at(hq[a:b], vq[a:b])
    return out.reshape(shape)


def cubic_grid(field: Cubic, c: FloatArray, g: FloatArray, tilt: float = 0.0) -> FloatArray:
    """``intensity_grid(..., interpolation="cubic")`` of the cubic reconstruction `field`:
    candela (times the TILT factor at `tilt` degrees) on the grid of the vertical angles `g`
    (rows) by the horizontal angles `c` (columns), 1-D, degrees."""
    profile = field.profile
    if profile.photometric_type is PhotometricType.C and c.size and g.size:
        out = field.grid_at(fold_c(np.mod(c, 360.0), profile), g)
    else:
        out = np.empty((g.size, c.size))
        for i, j in row_blocks(g.size, c.size):
            out[i:j] = cubic_at(field, c[None, :], g[i:j, None])
    f = tilt_factor(profile, tilt)
    if f != 1.0:
        out *= f
    return out
