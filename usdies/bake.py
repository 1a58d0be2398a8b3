"""Bake a profile into the texture a renderer samples: Filament's 1D profile or lat-long 2D.

Layouts (texture coordinates as a shader samples them, linear filtering, clamp in v):

* ``1d``: N x 1 texels; texel i holds the mean over C of I(C, gamma) at
  gamma_i = (i + 0.5) x 180 / N, i.e. the integral over C divided by 2 pi (not a plain average
  of the stored planes, which would weight unevenly spaced or mirrored planes wrongly). A
  shader looks it up at u = gamma / 180 (Filament's listing 22: acos(cos theta) / pi).
* ``2d``: W x H texels, column i at C = (i + 0.5) x 360 / W (u wraps), row j at
  gamma = (j + 0.5) x 180 / H; row 0 is nearest nadir.

Values are normalised so that ``texel x BakeResult.max_intensity`` is the intensity in candela.
For 2D that maximum is the profile's peak candela; for 1D it is the peak of the C-mean curve,
which is what the 1D texture can reproduce: using it keeps the full 0..1 range (every bit of an
8-bit texture) and keeps ``max_intensity x multiplier`` (Filament's listing 23) the true mean
intensity. The 1D curve integrates to exactly the profile's flux.

The reconstruction error is measured against the full profile, as a renderer would see it:
the RMS, over lit directions (where either the profile or the texture exceeds 1% of the
maximum) weighted by solid angle, of the difference between the texture's reconstruction and
the profile's interpolated intensity, as a fraction of the profile's peak candela. The test
directions are evenly spaced in gamma (and C), shifted so they never fall on texel centres. ``auto``
picks the layout, size and bit depth with the fewest bytes that keep it under ``tolerance``.
A tolerance that no texture meets is clamped to what the bake can reach: the most accurate
texture is baked (for 2D: of the 2:1 sizes and the largest tall and wide ones, the others
not searched) and ``BakeResult.unreachable`` says so in one sentence for a report.

Cost: the 1D candidates share one view of the profile at the test directions (computed once
per profile; the directions once per process), so each size and depth costs O(1024); the
profile's integrals and that view are computed in blocks of rows, in time and memory that grow
with the candela table, and the 2D texels row block by row block from each axis located once.

The profile is read between its stored angles bilinearly (the default, ``interpolation=
"linear"``: what every other figure of usdies and mask mode's flux assume) or, asked for, with
the monotone cubic of :func:`usdies.photometry.intensity_at` (``"cubic"``): the texels then
sample the cubic, the errors are measured against it, the flux and the 1D maximum are its own,
and the image says so in ``usdies:interpolation`` (linear bakes carry no such key, so their
bytes are what they always were).

Images are written by :func:`usdies._image.write_texture` (OpenImageIO, atomically): uint8 and
uint16 as PNG, half and float as OpenEXR, and a mip-mapped ``.tx`` through OpenImageIO's
texture maker when the path asks for it; everything before the write needs numpy only.

Longer than 600 lines on purpose: the search (candidate order, the sizes measured once, the
clamped tolerance) and the 1D and 2D error evaluators it drives share their private state and
are one job, the choice of a texture; the sampling contract that renderers use is kept beside
them so that the error the bake measures is the one a renderer sees.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ._image import openimageio, write_texture
from ._version import __version__
from .errors import UsdiesError
from .photometry import (
    as_type_c,
    intensity_at,
    intensity_grid,
    interp_axis,
    luminous_flux,
    mean_over_c,
    resampling_error,
    tilt_factor,
)
from .photometry.cubic import Cubic, cubic_at, cubic_grid
from .photometry.flux import c_integral, exact_flux
from .photometry.grid import is_cubic, plane_grid, row_blocks
from .profile import FloatArray, PhotometricProfile, readonly

__all__ = ["DEFAULT_TOLERANCE", "DTYPES", "LAYOUTS", "BakeChoice", "BakeJob", "BakeResult",
           "bake_profile", "choose_bake", "light_angles", "prepare_bake", "sample_texture",
           "texel_lookup"]

LAYOUTS = ("auto", "1d", "2d")
"""Layouts a bake may ask for (also the schema's photometric:bake:layout tokens)."""
DEFAULT_TOLERANCE = 0.005
"""The bake's default tolerance, fraction of the peak candela (also the schema's fallback of
photometric:bake:tolerance)."""
DTYPES = ("uint8", "uint16", "half", "float")
_BYTES = {"uint8": 1, "uint16": 2, "half": 2, "float": 4}
_SIZES_1D = tuple(2 ** k for k in range(3, 13))          # 8 .. 4096 texels
_HEIGHTS_2D = tuple(2 ** k for k in range(3, 10))        # 8 .. 512 rows, width = 2 x height
# tall and wide textures for hard edges across gamma or C (data that stop at full intensity,
# e.g. type A/B files ending on the horizon): tried only when no 2:1 texture meets the tolerance
_TALL_2D = tuple((h, w) for h in (1024, 2048, 4096) for w in (16, 32, 64, 128, 256, 512)) + \
    tuple((h, w) for w in (2048, 4096) for h in (32, 64, 128, 256, 512)) + ((1024, 2048),
                                                                         (2048, 2048))
_LIT = 0.01
_M = 1024                                                  # dense gamma samples for 1D error
_DENSE_2D = (64, 128)                                      # (gamma, C) strata for 2D error


@dataclass(frozen=True)
class BakeChoice:
    """A texture layout, size and bit depth, and the reconstruction error it reaches."""

    layout: str
    """``"1d"`` or ``"2d"``."""
    width: int
    """Texels along u (gamma for 1D, C for 2D)."""
    height: int
    """Texels along v (1 for 1D, gamma for 2D)."""
    dtype: str
    """``uint8``, ``uint16``, ``half`` or ``float``."""
    error: float
    """RMS reconstruction error over lit directions, fraction of the peak candela."""
    max_error: float
    """Largest absolute reconstruction error on the dense set, fraction of the peak candela."""
    unreachable: str | None = None
    """None when `error` is within the tolerance asked for; otherwise one sentence for a
    report: the tolerance (fraction of the peak candela), that no texture the bake makes meets
    it (or none of the forced size or depth), and the error this one, the most accurate,
    reaches instead."""

    @property
    def bytes(self) -> int:
        """Size of the texel data, bytes (one channel)."""
        return self.width * self.height * _BYTES[self.dtype]


@dataclass(frozen=True)
class BakeResult:
    """What :func:`bake_profile` wrote."""

    path: str
    """The image written (its suffix follows the bit depth unless one was asked for)."""
    layout: str
    """``"1d"`` or ``"2d"``."""
    width: int
    """Texels along u."""
    height: int
    """Texels along v."""
    dtype: str
    """``uint8``, ``uint16``, ``half`` or ``float``."""
    max_intensity: float
    """Candela that a texel value of 1 stands for (see the module notes for which maximum)."""
    error: float
    """RMS reconstruction error reached over lit directions, fraction of the peak candela."""
    max_error: float
    """Largest absolute reconstruction error, fraction of the peak candela."""
    tolerance: float
    """The tolerance asked for (fraction of the peak candela)."""
    flux: float
    """The profile's luminous flux (exact integral), lumens."""
    resampling_error: float | None = None
    """Types A and B: RMS cost of the conversion to type C before baking, fraction of the peak
    candela (see :func:`usdies.photometry.resampling_error`); None for type C."""
    unreachable: str | None = None
    """None when the tolerance was met; otherwise the diagnostic to report, once per bake: the
    tolerance asked for cannot be reached (by any texture the bake makes, or at the forced size
    or depth) and the error of the texture written, the most accurate one, instead (also in
    the image's ``usdies:unreachable`` metadata)."""
    interpolation: str = "linear"
    """The reading of the profile baked, and measured against: ``linear`` (bilinear, the
    default) or ``cubic`` (see :func:`usdies.photometry.intensity_at`); `flux`,
    `max_intensity` and the errors are those of that reading."""

    @property
    def met_tolerance(self) -> bool:
        """True when `error` is within `tolerance`."""
        return self.error <= self.tolerance


def _centres(n: int, span: float) -> FloatArray:
    """Texel centres of n texels over `span` degrees: (i + 0.5) x span / n."""
    out: FloatArray = (np.arange(n, dtype=np.float64) + 0.5) * (span / n)
    return out


@functools.lru_cache(maxsize=64)
def _gamma_centres(n: int) -> FloatArray:
    """:func:`_centres` of a 1D texture (0..180 degrees), computed once per size (read-only)."""
    return readonly(_centres(n, 180.0))


_GOLDEN = 0.3819660112501051   # 2 - golden ratio: test points never on a power-of-2 texel grid


def _offset_rows(n: int) -> FloatArray:
    """n vertical angles (degrees) evenly spaced from nadir to zenith, shifted by an irrational
    fraction of a step so they never coincide with the texel centres of any texture size
    (uniform in gamma, not in solid angle, so narrow beams at nadir are still resolved)."""
    out: FloatArray = (np.arange(n, dtype=np.float64) + _GOLDEN) * (180.0 / n)
    return out


@functools.lru_cache(maxsize=1)
def _test_rows() -> tuple[FloatArray, FloatArray]:
    """The 1D error's test directions (degrees) and their sin(gamma) weights, the same for
    every profile: computed once (read-only)."""
    g = _offset_rows(_M)
    return readonly(g), readonly(np.sin(np.radians(g)))


@functools.lru_cache(maxsize=1)
def _test_directions() -> tuple[FloatArray, FloatArray, FloatArray]:
    """The 2D error's test directions, (gamma, C) in degrees and sin(gamma): one jittered
    point in each cell of a (gamma, C) grid from a fixed seed, the same for every profile."""
    ng, nc = _DENSE_2D
    rng = np.random.default_rng(20261213)
    j, i = np.meshgrid(np.arange(ng), np.arange(nc), indexing="ij")
    g = ((j + rng.random(j.shape)) * (180.0 / ng)).reshape(-1)
    c = ((i + rng.random(i.shape)) * (360.0 / nc)).reshape(-1)
    return readonly(g), readonly(c), readonly(np.sin(np.radians(g)))


def _quantise(x: FloatArray, dtype: str) -> FloatArray:
    """Values as the texture stores them and a shader reads them back (0..1 for integers)."""
    if dtype == "uint8":
        return np.round(np.minimum(np.maximum(x, 0.0), 1.0) * 255.0) / 255.0
    if dtype == "uint16":
        return np.round(np.minimum(np.maximum(x, 0.0), 1.0) * 65535.0) / 65535.0
    if dtype == "half":
        return x.astype(np.float16).astype(np.float64)
    return x.astype(np.float32).astype(np.float64)


# -- the texture-sampling contract ------------------------------------------------------------
# One lookup, used by the bake's error measurement and by usdies' renderers alike (and stated
# for engines in usdies/shaders/photometric.glsl): bilinear, texel centres at (k + 0.5) / size,
# u (C) wrapping and v (gamma) clamped to the outermost texel centres.
def light_angles(local: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(gamma, C) in degrees of unit directions (N x 3) in the light's frame: gamma from the
    light's -Z axis (0..180), C from +X towards +Y (0..360)."""
    gamma = np.degrees(np.arccos(np.clip(-local[:, 2], -1.0, 1.0)))
    c = np.mod(np.degrees(np.arctan2(local[:, 1], local[:, 0])), 360.0)
    return gamma, c


def texel_lookup(gamma: FloatArray, c: FloatArray, h: int, w: int) -> tuple[Any, ...]:
    """Gather indices into the flattened h x w texture and weights of a bilinear lookup at
    (C, gamma) in degrees: (i00, i01, i10, i11, tu, tv), rows j = gamma, columns i = C."""
    fv = np.clip(gamma / 180.0 * h - 0.5, 0.0, h - 1.0)
    j0 = np.minimum(fv.astype(np.intp), h - 1)
    j1 = np.minimum(j0 + 1, h - 1)
    fu = c / 360.0 * w - 0.5
    i0 = np.floor(fu).astype(np.intp)
    tu = fu - i0
    i0 %= w
    i1 = (i0 + 1) % w
    return j0 * w + i0, j0 * w + i1, j1 * w + i0, j1 * w + i1, tu, fv - j0


def _gather(flat: FloatArray, lookup: tuple[Any, ...]) -> FloatArray:
    a, b, c, d, tu, tv = lookup
    top = flat[a] + (flat[b] - flat[a]) * tu
    bot = flat[c] + (flat[d] - flat[c]) * tu
    out: FloatArray = top + (bot - top) * tv
    return out


def sample_texture(texels: FloatArray, gamma: FloatArray,
                   c: FloatArray | None = None) -> FloatArray:
    """Texture values at vertical angles `gamma` (and horizontal angles `c` for 2D), degrees,
    as a shader samples the baked texture: a 1D texture is (N,), a 2D one (H, W)."""
    if texels.ndim == 1:
        out: FloatArray = np.interp(gamma, _gamma_centres(texels.size), texels)
        return out
    if c is None:
        raise ValueError("a 2D texture needs horizontal angles")
    h, w = texels.shape
    return _gather(texels.reshape(-1), texel_lookup(gamma, c, h, w))


# -- the 1D error -----------------------------------------------------------------------------
_DENSE_1D = 1 << 20
"""Planes x test directions up to which the 1D error's view of the profile is computed from
every plane at every test direction at once (every corpus profile: at most 725 planes); larger
tables take the blocked path of :func:`_plane_stats`, whose cost grows with the table only."""
_ENVELOPE_POINTS = 32
"""Test directions in one cell of the vertical grid above which the largest and smallest
plane there are found by :func:`_upper_envelope` rather than by evaluating every plane."""


def _upper_envelope(a: FloatArray, b: FloatArray, t: FloatArray) -> FloatArray:
    """max over k of a[k] (1 - t) + b[k] t at each of the increasing fractions `t`, evaluated
    as that expression (the numbers every-plane evaluation gives), in O((K + len(t)) log len(t))
    instead of O(K len(t)): with the lines sorted by slope (in any order among equal slopes),
    the first line reaching the maximum moves only forward as t grows, so the maximum at the
    middle fraction of a run splits the lines for the two halves (divide and conquer, every run
    of a level at once)."""
    k = a.size
    order = np.argsort(b - a)                          # by slope
    out = np.empty(t.size)
    qlo, qhi = np.array([0]), np.array([t.size - 1])
    llo, lhi = np.array([0]), np.array([k - 1])
    while qlo.size:
        mid = (qlo + qhi) // 2
        n = lhi - llo + 1
        ends = np.cumsum(n)
        starts = ends - n
        seg = np.repeat(np.arange(mid.size), n)
        rank = np.arange(int(ends[-1])) - starts[seg] + llo[seg]
        line = order[rank]
        tt = t[mid][seg]
        val = a[line] * (1.0 - tt) + b[line] * tt
        top = np.maximum.reduceat(val, starts)
        out[mid] = top
        first = np.minimum.reduceat(np.where(val == top[seg], rank, k), starts)
        left, right = mid > qlo, mid < qhi
        qlo, qhi, llo, lhi = (np.concatenate([qlo[left], mid[right] + 1]),
                              np.concatenate([mid[left] - 1, qhi[right]]),
                              np.concatenate([llo[left], first[right]]),
                              np.concatenate([first[left], lhi[right]]))
    return out


def _plane_weights(profile: PhotometricProfile) -> tuple[FloatArray, bool]:
    """Each stored plane's share of the full circle (trapezoid in C, times the symmetry's
    multiplicity), for errors weighted by solid angle, and whether the last share is that of
    the closing 360 plane (the first plane again: its row is not copied)."""
    from .profile import Symmetry

    sym = profile.symmetry
    if sym is Symmetry.ROTATIONAL:
        return np.array([1.0]), False
    h, wrap = plane_grid(profile) if sym is Symmetry.NONE else (profile.horizontal_angles,
                                                                 False)
    d = np.diff(h)
    w = np.zeros(h.size)
    w[:-1] += d / 2
    w[1:] += d / 2
    return w / w.sum(), wrap


def _plane_stats(profile: PhotometricProfile, g: FloatArray) -> tuple[float, FloatArray,
                                                                        FloatArray, FloatArray,
                                                                        FloatArray]:
    """What the 1D error needs of the profile at the test directions `g`: (sum of the plane
    weights W, sum_p w_p T_p(g), sum_p w_p T_p(g)^2, max_p T_p(g), min_p T_p(g)) with T_p the
    plane p interpolated in gamma (zero outside the vertical range).

    Up to :data:`_DENSE_1D` planes x directions every plane is evaluated at every direction.
    Beyond, in time and memory that grow with the table: the two sums from per-angle sums of
    the table (the interpolant is linear in each cell), the largest and smallest plane by
    evaluating every plane in blocks where few directions share a cell and by
    :func:`_upper_envelope` where many do (few vertical angles, many planes)."""
    v = profile.vertical_angles
    wc, wrap = _plane_weights(profile)
    w_total = float(wc.sum())
    gi, gt, inside = interp_axis(g, v)
    table = profile.candela
    planes = table.shape[0] + wrap
    if planes * g.size <= _DENSE_1D:
        if v.size == 1:
            rows = np.repeat(table[:, :1], g.size, axis=1)
        else:
            rows = table[:, gi] * (1.0 - gt) + table[:, gi + 1] * gt
        if wrap:                                     # the closing plane: the first one again
            rows = np.vstack([rows, rows[:1]])
        rows = np.where(inside[None, :], rows, 0.0)
        return w_total, wc @ rows, wc @ (rows * rows), rows.max(axis=0), rows.min(axis=0)
    w = wc[:table.shape[0]].copy()
    if wrap:
        w[0] += wc[-1]                               # the closing plane is the first one
    nv = v.size
    node1, node2 = np.zeros(nv), np.zeros(nv)        # sum_p w_p T[p, k], sum_p w_p T[p, k]^2
    cross = np.zeros(max(nv - 1, 0))                 # sum_p w_p T[p, k] T[p, k + 1]
    for i, j in row_blocks(table.shape[0], nv):
        blk, wb = table[i:j], w[i:j]
        node1 += wb @ blk
        node2 += wb @ (blk * blk)
        if nv > 1:
            cross += wb @ (blk[:, :-1] * blk[:, 1:])
    hi, lo = np.zeros(g.size), np.zeros(g.size)
    pts = np.flatnonzero(inside)
    if nv == 1:
        s1 = np.where(inside, node1[0], 0.0)
        s2 = np.where(inside, node2[0], 0.0)
        if pts.size:
            hi[pts], lo[pts] = table[:, 0].max(), table[:, 0].min()
        return w_total, s1, s2, hi, lo
    k, t = gi, gt
    u = 1.0 - t
    s1 = np.where(inside, node1[k] * u + node1[k + 1] * t, 0.0)
    s2 = np.where(inside, node2[k] * u * u + 2.0 * cross[k] * u * t + node2[k + 1] * t * t,
                  0.0)
    cells, counts = np.unique(gi[pts], return_counts=True)
    crowded = cells[counts > _ENVELOPE_POINTS]
    few = pts[~np.isin(gi[pts], crowded)]
    if few.size:
        kf, tf = gi[few], gt[few]
        uf = 1.0 - tf
        top, bottom = np.full(few.size, -np.inf), np.full(few.size, np.inf)
        for i, j in row_blocks(table.shape[0], few.size):
            vals = table[i:j, kf] * uf + table[i:j, kf + 1] * tf
            np.maximum(top, vals.max(axis=0), out=top)
            np.minimum(bottom, vals.min(axis=0), out=bottom)
        hi[few], lo[few] = top, bottom
    for cell in crowded:
        at = pts[gi[pts] == cell]
        a, b = table[:, cell], table[:, cell + 1]
        low, high = np.minimum(a, b), np.maximum(a, b)
        # a plane below the largest of the planes' minima in the cell is below that plane all
        # across it: never the largest (and likewise for the smallest); only the rest count
        up = high >= low.max()
        down = low <= high.min()
        hi[at] = _upper_envelope(a[up], b[up], gt[at])
        lo[at] = -_upper_envelope(-a[down], -b[down], gt[at])
    return w_total, s1, s2, hi, lo


class _Evaluator1D:
    """Error of 1D textures against the full profile, O(M) per candidate after a setup that is
    shared by every size and depth: the test directions, the profile's planes there and which
    of them are lit are computed once per profile (the directions once per process)."""

    def __init__(self, profile: PhotometricProfile, peak: float | None = None,
                 curve: FloatArray | None = None) -> None:
        self.nodes = profile.vertical_angles
        self.curve = mean_over_c(profile) if curve is None else curve   # at the nodes, cd
        self.peak = profile.max_candela if peak is None else peak
        self.curve_max = float(self.curve.max())
        self.g, self.sin = _test_rows()
        self.w_total, self.s1, self.s2, self.row_max, self.row_min = _plane_stats(profile,
                                                                                 self.g)
        self.threshold = _LIT * self.peak
        self.lit = self.row_max > self.threshold     # lit by the profile, whatever the texture

    def texels(self, n: int) -> FloatArray:
        return self._curve_at(_gamma_centres(n)) / self.curve_max

    def _curve_at(self, g: FloatArray) -> FloatArray:
        """The C-mean curve at increasing angles `g`, zero outside the vertical range."""
        v = self.nodes
        if v.size == 1:
            return np.where(np.isclose(g, v[0]), self.curve[0], 0.0)
        out: FloatArray = np.interp(g, v, self.curve)
        if g[0] >= v[0] and g[-1] <= v[-1]:
            return out                                # every angle inside: nothing to zero
        return np.where((g >= v[0]) & (g <= v[-1]), out, 0.0)

    def _reconstruction(self, stored: FloatArray | None) -> FloatArray:
        if stored is None:
            return self._curve_at(self.g)
        out: FloatArray = np.interp(self.g, _gamma_centres(stored.size), stored) * self.curve_max
        return out

    def error(self, stored: FloatArray | None = None) -> float:
        """RMS error of a texture's reconstruction (None: the ideal C-mean curve), fraction of
        the peak candela: what the search compares with the tolerance."""
        r = self._reconstruction(stored)
        w = self.sin * (self.lit | (r > self.threshold))
        sq = self.w_total * r * r - 2.0 * r * self.s1 + self.s2
        denom = float(w.sum()) * self.w_total
        return math.sqrt(max(float(w @ sq), 0.0) / denom) / self.peak if denom > 0 else 0.0

    def max_error(self, stored: FloatArray | None = None) -> float:
        """Largest absolute error over the lit test directions, fraction of the peak candela
        (measured for the texture chosen only)."""
        r = self._reconstruction(stored)
        lit = self.lit | (r > self.threshold)
        dev = np.maximum(r - self.row_min, self.row_max - r)   # max(|r - max_p|, |r - min_p|)
        return float((dev * lit).max()) / self.peak


def _cubic_curve_max(field: Cubic) -> float:
    """The largest mean over C of a type C profile's cubic reconstruction, candela: at the
    stored vertical angles and the 1D error's test directions (the mean of several planes'
    cubics may peak between the stored angles), the value a 1D texel of 1 stands for."""
    g, _ = _test_rows()
    return float(max(field.c_mean(field.v).max(), field.c_mean(g).max()))


def _plane_stats_cubic(profile: PhotometricProfile, field: Cubic,
                       g: FloatArray) -> tuple[float, FloatArray, FloatArray, FloatArray,
                                               FloatArray]:
    """:func:`_plane_stats` of the cubic reconstruction: each plane's cubic along the vertical
    angles at the test directions `g`, in blocks of directions."""
    wc, wrap = _plane_weights(profile)
    rows = profile.candela.shape[0]
    w = wc[:rows].copy()
    if wrap:
        w[0] += wc[-1]                               # the closing plane is the first one
    s1, s2 = np.empty(g.size), np.empty(g.size)
    hi, lo = np.empty(g.size), np.empty(g.size)
    for i, j in row_blocks(g.size, field.ext_x.size):
        planes = field.rows_at(g[i:j])[:, field.off:field.off + rows]
        s1[i:j] = planes @ w
        s2[i:j] = (planes * planes) @ w
        hi[i:j] = planes.max(axis=1)
        lo[i:j] = planes.min(axis=1)
    return float(wc.sum()), s1, s2, hi, lo


class _Evaluator1DCubic(_Evaluator1D):
    """:class:`_Evaluator1D` of the cubic reconstruction: the texels hold the mean over C of
    the cubic at their centres, and the error is measured against each plane's cubic."""

    def __init__(self, profile: PhotometricProfile, field: Cubic,
                 peak: float | None = None) -> None:
        self.field = field
        self.nodes = profile.vertical_angles
        self.peak = profile.max_candela if peak is None else peak
        self.curve_max = _cubic_curve_max(field)
        self.g, self.sin = _test_rows()
        self.curve_g = field.c_mean(self.g)
        self.w_total, self.s1, self.s2, self.row_max, self.row_min = _plane_stats_cubic(
            profile, field, self.g)
        self.threshold = _LIT * self.peak
        self.lit = self.row_max > self.threshold

    def _curve_at(self, g: FloatArray) -> FloatArray:
        return self.curve_g if g is self.g else self.field.c_mean(g)


class _Evaluator2D:
    """Error of lat-long textures against the full profile at stratified random directions:
    one jittered point in each cell of a (gamma, C) grid, weighted by sin(gamma), from a fixed
    seed (the same profile always gets the same figures)."""

    def __init__(self, profile: PhotometricProfile, peak: float | None = None,
                 field: Cubic | None = None) -> None:
        self.g, self.c, self.sin = _test_directions()
        self.field = field
        if field is None:
            self.truth = intensity_at(profile, self.c, self.g)
        else:
            self.truth = cubic_at(field, self.c, self.g) * tilt_factor(profile, 0.0)
        self.peak = profile.max_candela if peak is None else peak
        self.profile = profile
        self._lookups: dict[tuple[int, int], tuple[Any, ...]] = {}

    def texels(self, shape: int | tuple[int, int]) -> FloatArray:
        h, w = (shape, 2 * shape) if isinstance(shape, int) else shape
        if self.field is None:
            out = intensity_grid(self.profile, _centres(w, 360.0), _centres(h, 180.0))
        else:
            out = cubic_grid(self.field, _centres(w, 360.0), _centres(h, 180.0))
        out /= self.peak
        return out

    def _compared(self, stored: FloatArray) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
        h, w = stored.shape
        if (h, w) not in self._lookups:  # the same test directions for every candidate
            self._lookups[(h, w)] = texel_lookup(self.g, self.c, h, w)
        r = _gather(stored.reshape(-1), self._lookups[(h, w)]) * self.peak
        lit = (self.truth > _LIT * self.peak) | (r > _LIT * self.peak)
        return r - self.truth, lit

    def error(self, stored: FloatArray) -> float:
        """RMS error over the lit test directions, fraction of the peak candela."""
        diff, lit = self._compared(stored)
        wgt = self.sin * lit
        denom = float(wgt.sum())
        return math.sqrt(float(wgt @ (diff * diff)) / denom) / self.peak if denom else 0.0

    def max_error(self, stored: FloatArray) -> float:
        """Largest absolute error over the lit test directions, fraction of the peak."""
        diff, lit = self._compared(stored)
        return float(np.max(np.abs(diff) * lit)) / self.peak


def _check(profile: PhotometricProfile, converted: PhotometricProfile | None = None,
           peak: float | None = None) -> float:
    """The peak candela of `converted` (or `profile`), after checking that there is light."""
    name = profile.source_path or "<profile>"
    if converted is None:
        top = profile.max_candela if peak is None else peak
        if top <= 0:
            raise UsdiesError(f"{name}: every candela value is 0; "
                              "there is no light to bake (check the file and its multipliers)")
        return top
    top = converted.max_candela
    if top <= 0:
        # e.g. a single vertical or horizontal angle: light on a line of the sphere, which
        # measures no solid angle (the flux is 0) and which no texel sample can see
        raise UsdiesError(
            f"{name}: the type {profile.photometric_type.name} data light no solid angle that "
            "the type C grid they are resampled to can see (a single vertical or horizontal "
            "angle, or lit cells narrower than its step); there is no light to bake")
    return top


def choose_bake(profile: PhotometricProfile, *, layout: str = "auto",
                tolerance: float = DEFAULT_TOLERANCE, size: int | None = None,
                dtype: str | None = None, dtypes: tuple[str, ...] = DTYPES,
                interpolation: str = "linear") -> tuple[BakeChoice, FloatArray]:
    """The texture :func:`bake_profile` would write, and its texels (0..1 before quantising).

    Candidates are tried in order of their byte size (ties: fewer texels first); the first whose
    reconstruction error is within `tolerance` wins. When none is, the most accurate one is
    returned, with `unreachable` saying so (its error says by how much the tolerance was
    missed); a 2D tolerance that even the largest textures miss is not searched for among the
    others (see :func:`bake_profile`). `interpolation` is the reading of the profile the
    texels sample and the errors are measured against (see :func:`bake_profile`).
    """
    cubic = is_cubic(interpolation)
    converted, peak = _converted(profile, interpolation)
    return _choose(converted, layout=layout, tolerance=tolerance, size=size, dtype=dtype,
                   dtypes=dtypes, peak=peak, field=Cubic(converted) if cubic else None)


def _converted(profile: PhotometricProfile,
               interpolation: str = "linear") -> tuple[PhotometricProfile, float]:
    """The type C profile to bake (`profile` itself, or its type A/B data resampled, read with
    `interpolation`), checked to hold light, and its peak candela."""
    peak = _check(profile)
    converted = as_type_c(profile, interpolation=interpolation)
    if converted is not profile:
        peak = _check(profile, converted)
    return converted, peak


_LARGEST_2D = ((4096, 512), (512, 4096), (2048, 2048))
"""The 2D textures with the most rows, the most columns and the most texels: when none of them
meets a tolerance unquantised, no 2D texture does (the most accurate tall or wide texture is
one of them, to within rounding, on every corpus profile)."""
_REACH_SLACK = 1e-9
"""Relative margin over the best error the largest textures reach within which a smaller
texture counts as reaching it too (the same error to within rounding)."""


def _choose(profile: PhotometricProfile, *, layout: str, tolerance: float, size: int | None,
            dtype: str | None, dtypes: tuple[str, ...], peak: float | None = None,
            curve: FloatArray | None = None,
            field: Cubic | None = None) -> tuple[BakeChoice, FloatArray]:
    """choose_bake for a type C profile that holds light (`peak`: its peak candela and `curve`
    its :func:`mean_over_c`, when the caller has them); with `field`, its cubic
    reconstruction, of that reading."""
    if layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {', '.join(LAYOUTS)}, not {layout!r}")
    if dtype is not None and dtype not in DTYPES:
        raise ValueError(f"dtype must be one of {', '.join(DTYPES)}, not {dtype!r}")
    allowed = (dtype,) if dtype is not None else dtypes
    forced = size is not None or dtype is not None
    if layout in ("auto", "1d"):
        ev1 = _Evaluator1D(profile, peak, curve) if field is None else \
            _Evaluator1DCubic(profile, field, peak)
        floor = ev1.error(None)
        if layout == "1d" or floor <= tolerance:
            sizes = (size,) if size is not None else _SIZES_1D
            best = _search(_Sizes(ev1, tolerance), sizes, allowed, "1d")
            if layout == "1d" or best[0].error <= tolerance:
                return _noted(best, tolerance, forced, layout)
    ev2 = _Evaluator2D(profile, peak, field)
    heights = (size,) if size is not None else _HEIGHTS_2D
    best = _search(_Sizes(ev2, tolerance), heights, allowed, "2d")
    if best[0].error <= tolerance or size is not None:
        return _noted(best, tolerance, forced, layout)
    # no 2:1 texture meets the tolerance: tall and wide ones. When even the largest of them
    # miss it unquantised, no texture meets it and the others are not searched: the tolerance
    # is clamped to the best error they reach (what the bake can reach), and only the
    # textures with the same rows and fewer columns, or the same columns and fewer rows, are
    # tried for the fewest bytes reaching it (a profile that does not vary across C needs
    # few columns, one without edges across gamma few rows)
    tall_sizes = _Sizes(ev2, tolerance)
    most = tall_sizes.most_accurate(_LARGEST_2D)
    tall_2d: tuple[tuple[int, int], ...] = _TALL_2D
    depths = allowed
    if tall_sizes.error(most) > tolerance:
        tall_sizes.tolerance = tall_sizes.error(most) * (1.0 + _REACH_SLACK)
        rows, cols = most
        tall_2d = tuple(n for n in _TALL_2D if n == most or (n[0] == rows and n[1] < cols)
                        or (n[1] == cols and n[0] < rows))
        depths = (max(allowed, key=_PRECISION.index),)   # quantising cannot reach it either
    tall = _search(tall_sizes, tall_2d, depths, "2d")
    return _noted(tall if tall[0].error < best[0].error else best, tolerance, forced,
                   layout)


def _noted(found: tuple[BakeChoice, FloatArray], tolerance: float, forced: bool,
           layout: str) -> tuple[BakeChoice, FloatArray]:
    """The choice with its `unreachable` diagnostic when it misses the tolerance."""
    c, texels = found
    if c.error <= tolerance:
        return found
    kind = "" if layout == "auto" else f"{layout.upper()} "
    what = "at the forced size or depth" if forced else f"by any {kind}texture the bake makes"
    note = (f"the bake tolerance {tolerance:g} cannot be met {what}: the best it reaches is "
            f"an RMS error of {c.error:.3g} of the peak candela, with the {c.width} x "
            f"{c.height} {c.dtype} {c.layout.upper()} texture baked")
    return dataclasses.replace(c, unreachable=note), texels


_PRECISION = ("uint8", "half", "uint16", "float")   # least to most precise on 0..1


class _Sizes:
    """The unquantised error of each size of one layout, measured once; texels kept only for
    the sizes within the tolerance (the ones a bit depth may still be tried at)."""

    def __init__(self, evaluator: _Evaluator1D | _Evaluator2D, tolerance: float) -> None:
        self.evaluator, self.tolerance = evaluator, tolerance
        self.errors: dict[Any, float] = {}
        self.kept: dict[Any, FloatArray] = {}

    def error(self, n: Any) -> float:
        if n not in self.errors:
            t = self.evaluator.texels(n)
            self.errors[n] = self.evaluator.error(t)
            if self.errors[n] <= self.tolerance:
                self.kept[n] = t
        return self.errors[n]

    def texels(self, n: Any) -> FloatArray:
        t = self.kept.get(n)
        return self.evaluator.texels(n) if t is None else t

    def most_accurate(self, sizes: tuple[Any, ...]) -> Any:
        """The size of `sizes` with the smallest error (the first of equals), its texels kept
        (only those of the best so far are held meanwhile)."""
        best, best_texels = None, None
        for n in sizes:
            t = self.kept.get(n) if n in self.errors else None
            if n not in self.errors or t is None:
                t = self.evaluator.texels(n)
                self.errors[n] = self.evaluator.error(t)
            if best is None or self.errors[n] < self.errors[best]:
                best, best_texels = n, t
        assert best is not None and best_texels is not None
        self.kept[best] = best_texels
        return best


@functools.lru_cache(maxsize=32)
def _candidates(sizes: tuple[Any, ...], dtypes: tuple[str, ...],
                layout: str) -> tuple[tuple[Any, str], ...]:
    """Every (size, depth) in order of bytes (ties: fewer texels first)."""
    texel_count = {n: n if layout == "1d" else (2 * n * n if isinstance(n, int) else n[0] * n[1])
                   for n in sizes}
    return tuple(sorted(((n, d) for n in sizes for d in dtypes),
                        key=lambda nd: (texel_count[nd[0]] * _BYTES[nd[1]],
                                        texel_count[nd[0]])))


def _search(sizes_of: _Sizes, sizes: tuple[Any, ...], dtypes: tuple[str, ...],
            layout: str) -> tuple[BakeChoice, FloatArray]:
    """The candidate with the fewest bytes within the tolerance; sizes are evaluated lazily.
    When none is within it, the most accurate size at the most precise depth."""
    tolerance = sizes_of.tolerance
    ev = sizes_of.evaluator

    def choice(n: Any, d: str, rms: float, t: FloatArray,
               stored: FloatArray) -> tuple[BakeChoice, FloatArray]:
        h, w = (1, t.size) if t.ndim == 1 else t.shape
        return BakeChoice(layout, w, h, d, rms, ev.max_error(stored)), t

    for n, d in _candidates(sizes, dtypes, layout):
        exact = sizes_of.error(n)
        if exact > tolerance:
            continue  # quantising cannot rescue a size that misses the tolerance unquantised
        t = sizes_of.texels(n)
        stored = t if d == "float" else _quantise(t, d)
        rms = exact if d == "float" else ev.error(stored)
        if rms <= tolerance:
            return choice(n, d, rms, t, stored)
    # nothing meets the tolerance: the most accurate size, at the most precise depth
    best = min(sizes, key=sizes_of.error)
    d = max(dtypes, key=_PRECISION.index)
    t = sizes_of.texels(best)
    stored = t if d == "float" else _quantise(t, d)
    return choice(best, d, sizes_of.error(best) if d == "float" else ev.error(stored), t, stored)


_SUFFIX = {"uint8": ".png", "uint16": ".png", "half": ".exr", "float": ".exr"}


def bake_profile(profile: PhotometricProfile, path: str | os.PathLike[str], *,
                 layout: str = "auto", tolerance: float = DEFAULT_TOLERANCE,
                 size: int | None = None, dtype: str | None = None,
                 interpolation: str = "linear") -> BakeResult:
    """Bake `profile` into a texture at `path` (see the module notes for layouts and errors).

    Args:
        path: where to write. A ``.png`` suffix limits the bit depth to uint8/uint16, ``.exr``
            to half/float, ``.tx`` writes a mip-mapped texture of any depth; without one of
            these the suffix follows the chosen depth (``.png`` or ``.exr``) and is appended.
        layout: ``auto``, ``1d`` or ``2d``.
        tolerance: largest RMS reconstruction error, fraction of the peak candela.
        size: force the texel count (1D) or the height (2D; width is twice it).
        dtype: force ``uint8``, ``uint16``, ``half`` or ``float``.
        interpolation: the reading of the profile between its stored angles that the texels
            sample, the errors are measured against and the flux integrates: ``linear``
            (bilinear, the default: what mask mode's flux and every renderer target but
            ``cycles`` assume) or ``cubic`` (the monotone cubic of
            :func:`usdies.photometry.intensity_at`, closer to a smooth beam on a coarse grid;
            the image's metadata then says ``usdies:interpolation = cubic``).

    The same inputs give the same bytes; the file is written atomically.

    Cost: time and memory grow with the candela table (its integrals and the 1D error's view
    of its planes are computed in blocks), plus the textures tried, whose sizes are bounded. A
    tolerance that no texture meets (one that even the largest 2D textures miss unquantised,
    say 1e-12) is not searched for at every size: the most accurate texture tried is baked and
    `BakeResult.unreachable` says so.
    """
    openimageio("baking a texture")      # before the work: without it nothing can be written
    job = prepare_bake(profile, path, layout=layout, tolerance=tolerance, size=size,
                       dtype=dtype, interpolation=interpolation)
    write_texture(job.result.path, job.texels, job.result.dtype, job.meta)
    return job.result


@dataclass(frozen=True)
class BakeJob:
    """A bake ready to be written (:func:`prepare_bake`): what :func:`bake_profile` returns,
    the texels (0..1 before quantising) and the metadata the image carries."""

    result: BakeResult
    """The result, its path the image to write."""
    texels: FloatArray
    """Texel values, fraction of ``result.max_intensity`` (0..1; the writer quantises them to
    the result's bit depth): N for 1D, H x W for 2D."""
    meta: dict[str, str]
    """The ``usdies:*`` metadata, in the order the image carries it."""


def prepare_bake(profile: PhotometricProfile, path: str | os.PathLike[str], *, layout: str,
                 tolerance: float, size: int | None, dtype: str | None,
                 interpolation: str = "linear") -> BakeJob:
    """Everything :func:`bake_profile` does but the write, which
    ``usdies._image.write_texture(job.result.path, job.texels, job.result.dtype, job.meta)``
    does (the benchmarks write the same image with OpenImageIO alone beside it). The
    arguments are :func:`bake_profile`'s; needs numpy only."""
    if is_cubic(interpolation):
        return _prepare_cubic(profile, path, layout=layout, tolerance=tolerance, size=size,
                              dtype=dtype)
    target = os.fspath(path)
    suffix = os.path.splitext(target)[1].lower()
    allowed = {".png": ("uint8", "uint16"), ".exr": ("half", "float")}.get(suffix, DTYPES)
    if dtype is not None and dtype not in allowed:
        raise UsdiesError(f"{target}: a {suffix} file cannot hold {dtype} texels")
    # resampled once (types A/B), its peak and (type C) its C integral computed once, for the
    # choice, the flux and the metadata alike
    converted, peak = _converted(profile)
    c_int = c_integral(profile) if converted is profile else None
    curve = None if c_int is None else c_int / (2.0 * math.pi)      # mean_over_c
    choice, texels = _choose(converted, layout=layout, tolerance=tolerance, size=size,
                             dtype=dtype, dtypes=allowed, peak=peak, curve=curve)
    flux = (luminous_flux(profile) if c_int is None else exact_flux(profile, 0.0, c_int)).value
    resampled = None
    if converted is not profile:
        resampled = resampling_error(profile, converted).rms
    max_int = peak
    if choice.layout == "1d":
        max_int = float((mean_over_c(converted) if curve is None else curve).max())
    return _job(profile, target, suffix, choice, texels, tolerance=tolerance, max_int=max_int,
                flux=flux, resampled=resampled, interpolation="linear")


def _prepare_cubic(profile: PhotometricProfile, path: str | os.PathLike[str], *, layout: str,
                   tolerance: float, size: int | None, dtype: str | None) -> BakeJob:
    """:func:`prepare_bake` of the cubic reconstruction: the texels sample it, the errors are
    measured against it and the flux and the 1D maximum are its own."""
    target = os.fspath(path)
    suffix = os.path.splitext(target)[1].lower()
    allowed = {".png": ("uint8", "uint16"), ".exr": ("half", "float")}.get(suffix, DTYPES)
    if dtype is not None and dtype not in allowed:
        raise UsdiesError(f"{target}: a {suffix} file cannot hold {dtype} texels")
    converted, peak = _converted(profile, "cubic")
    field = Cubic(converted)
    choice, texels = _choose(converted, layout=layout, tolerance=tolerance, size=size,
                             dtype=dtype, dtypes=allowed, peak=peak, field=field)
    flux = luminous_flux(profile, interpolation="cubic").value
    resampled = None
    if converted is not profile:
        resampled = resampling_error(profile, converted, interpolation="cubic").rms
    max_int = _cubic_curve_max(field) if choice.layout == "1d" else peak
    return _job(profile, target, suffix, choice, texels, tolerance=tolerance, max_int=max_int,
                flux=flux, resampled=resampled, interpolation="cubic")


def _job(profile: PhotometricProfile, target: str, suffix: str, choice: BakeChoice,
         texels: FloatArray, *, tolerance: float, max_int: float, flux: float,
         resampled: float | None, interpolation: str) -> BakeJob:
    """The bake's result and metadata, the image's path given its suffix."""
    if suffix not in (".png", ".exr", ".tx"):
        target += _SUFFIX[choice.dtype]
    meta = {
        "usdies:version": __version__,
        "usdies:layout": choice.layout,
        "usdies:maxIntensity": repr(max_int),
        "usdies:flux": repr(flux),
        "usdies:sourceSha256": profile.sha256,
        "usdies:tolerance": repr(tolerance),
        "usdies:error": repr(choice.error),
        "usdies:maxError": repr(choice.max_error),
        "usdies:resamplingError": repr(resampled),
        "usdies:convention": ("1d: texel i at gamma=(i+0.5)*180/N, mean over C" if
                              choice.layout == "1d" else
                              "2d: column i at C=(i+0.5)*360/W, row j at gamma=(j+0.5)*180/H"),
    }
    if choice.unreachable is not None:
        meta["usdies:unreachable"] = choice.unreachable
    if interpolation != "linear":      # linear bakes keep the bytes they always had
        meta["usdies:interpolation"] = interpolation
    return BakeJob(BakeResult(target, choice.layout, choice.width, choice.height, choice.dtype,
                              max_int, choice.error, choice.max_error, tolerance, flux,
                              resampled, choice.unreachable, interpolation), texels, meta)
