"""The renderer-facing IES files: what a target's renderers are given to read, and what they
read of it.

Renderers do not read usdies' baked textures: they read ``inputs:shaping:ies:file``. usdies
writes that file itself (:func:`renderer_profile`): type C, TILT applied, every multiplier
folded in, a point luminous opening, the full 0-360 set of C planes laid out so that the
target renderer puts usdies' C0 (the light's +X) where usdies' frame says (the targets' rules:
:mod:`.interop`), and zero written explicitly outside the measured vertical range, to both
poles. :func:`cycles_reading` is Cycles' reading of such a file and :func:`reader_flux` the
flux a target's renderers see in it (what a mask-mode light is scaled by).
"""

from __future__ import annotations

import math

import numpy as np

from ..photometry import as_type_c, intensity_at
from ..profile import PhotometricProfile, PhotometricType, Symmetry, make_profile
from .interop import Target

__all__ = ["COARSEST_HORIZONTAL", "COARSEST_VERTICAL", "SEAM", "cycles_reading",
           "reader_flux", "renderer_profile"]


# -- the profile renderers read ---------------------------------------------------------------
SEAM = 1e-3
"""Degrees between a measured angle and the node just outside it where the written file drops
to zero (or turns at a seam): the smallest step that survives a reader printing angles with 6
significant digits, as Radiance's ies2rad does (``%g``: 90.00001 became 90, a repeated angle,
and rtrace refused the file), however large the angle (179.999, 359.999)."""


def _unfolded_c(profile: PhotometricProfile) -> np.ndarray:
    """usdies C angles (degrees, 0..360 inclusive) between which the profile's intensity is
    linear in C: the stored planes and their images under the profile's symmetry (a node just
    inside each edge of a partial range keeps its drop to zero sharp)."""
    h = np.asarray(profile.horizontal_angles, dtype=np.float64)
    sym = profile.symmetry
    if sym is Symmetry.ROTATIONAL:
        nodes = np.array([0.0, 90.0, 180.0, 270.0])
    elif sym is Symmetry.QUADRANT:
        nodes = np.concatenate([h, 180.0 - h, 180.0 + h, 360.0 - h])
    elif sym is Symmetry.BILATERAL_0_180:
        nodes = np.concatenate([h, 360.0 - h])
    elif sym is Symmetry.BILATERAL_90_270:
        nodes = np.concatenate([h, 180.0 - h])
    elif sym is Symmetry.NONE:
        nodes = h
        if h[-1] == 360.0 and not np.array_equal(profile.candela[0], profile.candela[-1]):
            # the file's C0 and C360 planes disagree: usdies reads C0 at 0 and the C360 plane
            # just below 360, so the seam needs a node on each side once it is turned
            nodes = np.concatenate([h, [360.0 - SEAM]])
    else:  # a partial range: zero outside it, with sharp edges
        nodes = np.concatenate([h, [h[0] - SEAM, h[-1] + SEAM]])
    nodes = np.mod(nodes, 360.0)
    return np.unique(np.round(np.concatenate([nodes, [0.0, 360.0]]), 9))


def _vertical_nodes(v: np.ndarray) -> np.ndarray:
    """Vertical angles 0..180 for the written file: the measured ones, and where they stop
    short of a pole, zero just outside them and at the pole (outside the measured range the
    intensity is zero, never extended; written out so no reader pads it its own way)."""
    extra = []
    if v[0] > 0.0:
        extra += [0.0, max(v[0] - SEAM, 0.0)]
    if v[-1] < 180.0:
        extra += [min(v[-1] + SEAM, 180.0), 180.0]
    return np.unique(np.concatenate([v, extra]))


def _printable(nodes: np.ndarray, hi: float) -> np.ndarray:
    """Sorted distinct angles (degrees, from 0 to `hi`) moved onto the :data:`SEAM` grid,
    each at least one SEAM past the one before (a node just past another, such as the
    resampler's 5e-7 degrees past the horizon, moves on rather than merging, so the drop it
    makes stays sharp), so that no two print alike with 6 significant digits."""
    out = np.round(np.asarray(nodes, dtype=np.float64), 3)
    for i in range(1, out.size):
        if out[i] < out[i - 1] + SEAM / 2:
            out[i] = round(out[i - 1] + SEAM, 3)
    if out.size and out[-1] > hi:   # (pushed past the end: pulled back from it)
        out[-1] = hi
        for i in range(out.size - 2, -1, -1):
            if out[i] > out[i + 1] - SEAM / 2:
                out[i] = round(out[i + 1] - SEAM, 3)
    return out


_MAX_VALUES = 400_000
"""The largest table an evenly resampled renderer file gets (about 4 MB of text)."""


COARSEST_VERTICAL = 0.5
"""The largest vertical step of an evenly resampled file, degrees. A cubic reader through
samples of usdies' bilinear interpolant strays from it only next to the original's kinks, by
about 0.45 % of the peak per 0.5 degree of step for a 15 degree beam stored every 10
degrees (0.9 % at 1 degree, 8 % read from the 10 degree file itself): fine enough that the
shape Cycles draws is the one the other renderers draw."""

COARSEST_HORIZONTAL = 1.0
"""The largest horizontal step of an evenly resampled file, degrees (a rotationally
symmetric profile gets its four quadrant planes only: a cubic through equal values is
exact)."""


def _even(nodes: np.ndarray, lo: float, hi: float, finest: float,
          coarsest: float) -> np.ndarray:
    """Evenly spaced angles from `lo` to `hi` at the largest step that divides the span and is
    at most the finest step of `nodes` and `coarsest` (but at least `finest`)."""
    steps = np.diff(nodes)
    step = max(min(float(steps.min()) if steps.size else hi - lo, coarsest), finest)
    n = max(math.ceil((hi - lo) / step - 1e-9), 1)
    out: np.ndarray = np.linspace(lo, hi, n + 1)
    return out


def _even_grids(v: np.ndarray, c_nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Even vertical (over the measured range) and horizontal (0..360) grids fine enough for
    the profile's own steps, within :data:`_MAX_VALUES` values."""
    finest_v, finest_c = 0.05, 0.25
    while True:
        gv = _even(v, float(v[0]), float(v[-1]), finest_v, COARSEST_VERTICAL) \
            if v.size > 1 else v
        gc = _even(c_nodes, 0.0, 360.0, finest_c, COARSEST_HORIZONTAL)
        if gv.size * gc.size <= _MAX_VALUES:
            return gv, gc
        finest_v, finest_c = finest_v * 1.5, finest_c * 1.5


def renderer_profile(profile: PhotometricProfile, target: Target,
                     tilt: float = 0.0) -> PhotometricProfile:
    """The profile written for `target`'s renderers to read: type C (types A and B resampled
    by :func:`usdies.photometry.as_type_c`), the TILT factor at `tilt` degrees and every
    multiplier folded into the candela, no TILT data, a point luminous opening (the light's
    shape is the prim's), and the full 0-360 set of C planes,
    turned or mirrored by the target's azimuth rule so that the renderer puts each of usdies'
    directions where usdies' frame says.

    For bilinear readers the vertical angles run 0..180 with zeros written outside the
    measured range, and between its angles the file's bilinear interpolant equals usdies'
    (every node is a node or a point on a linear piece of the original's), so its flux is the
    profile's. For readers that assume even steps (``uniform_grid``) the file holds usdies'
    interpolant sampled on an even grid over the measured range, at the profile's finest
    step or :data:`COARSEST_VERTICAL` / :data:`COARSEST_HORIZONTAL`, whichever is finer
    (within 400,000 values), then zero one :data:`SEAM` outside the measured range and at
    the poles (so every file runs 0..180: real-time readers extrapolate a file that stops
    short, and Cycles refuses one that starts elsewhere than 0 or 90; a cubic reader's slopes
    at the edge are those of an even grid continued with zeros, and beyond the seam it reads
    zero, as usdies does).
    """
    p = as_type_c(profile) if profile.photometric_type is not PhotometricType.C else profile
    c_nodes = _unfolded_c(p)
    file_c = np.unique(target.file_c(c_nodes))
    file_c = np.unique(np.concatenate([file_c[file_c < 360.0 - 1e-9], [360.0]]))
    if file_c[0] > 1e-9:
        file_c = np.concatenate([[0.0], file_c])
    v = np.asarray(p.vertical_angles, dtype=np.float64)
    if target.uniform_grid:
        # an even grid over the measured range, zero beyond it to the poles
        gamma, file_c = _even_grids(v, file_c)
        gamma = _printable(_vertical_nodes(gamma), 180.0)
        if p.symmetry is Symmetry.ROTATIONAL:
            file_c = np.array([0.0, 90.0, 180.0, 270.0, 360.0])
        file_c = _printable(file_c, 360.0)
    else:   # (every angle kept apart as a reader printing 6 digits sees it)
        gamma, file_c = _printable(_vertical_nodes(v), 180.0), _printable(file_c, 360.0)
    # (the TILT factor at `tilt` applied once, by intensity_at: multiplying it in again
    # squared it, and a file whose factor at 0 degrees is not 1 emitted off)
    table = intensity_at(p, target.usdies_c(file_c)[:, None], gamma[None, :], tilt)
    measured = (gamma >= p.vertical_angles[0]) & (gamma <= p.vertical_angles[-1])
    table[:, ~measured] = 0.0
    # (a point opening: a UsdLux light's shape is its prim's, and Radiance's ies2rad builds
    # geometry from a file's opening that loses light: flat ones at the horizon, a vertical
    # cylinder's side behind its caps, up to 56 %; 1991/1995 sign patterns it refuses)
    # (no "TILT" outside the TILT= line, the source's keywords included: three.js' IESLoader
    # takes the first line holding the word for it, and crashed on "[TEST] TILT-TEST-002")
    keywords = tuple((k, v.replace("TILT", "Tilt")) for k, v in profile.keywords
                     if k in ("MANUFAC", "LUMCAT", "LUMINAIRE", "LAMPCAT", "LAMP", "TEST"))
    keywords += (("_USDIES", f"renderer profile for target {target.name}: type C, tilt factor "
                  "and multipliers applied, C planes laid out for the target's azimuth rule"),)
    return make_profile(gamma, file_c, table, lamp_count=profile.lamp_count,
                        lumens_per_lamp=profile.lumens_per_lamp,
                        input_watts=profile.input_watts, opening=(0.0, 0.0, 0.0),
                        keywords=keywords)


# -- what the renderers read of the file ------------------------------------------------------
def _catmull_rom(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray,
                 x: np.ndarray) -> np.ndarray:
    """The Catmull-Rom cubic through b (x = 0) and c (x = 1), its slopes (c - a) / 2 and
    (d - b) / 2 per step: Cycles' ``cubic_interp``."""
    out: np.ndarray = 0.5 * (((d + 3.0 * (b - c) - a) * x + (2.0 * a - 5.0 * b + 4.0 * c - d))
                             * x + (c - a)) * x + b
    return out


class _CyclesTable:
    """A type C file as Cycles' kernel holds it (angles in degrees, ``table[plane, gamma]``),
    with its four-neighbour stencils: a neighbour past an end is zero, except at a pole the
    file reaches (the value one step back, mirrored across it, at the same plane) and across
    a full 0..360 set of planes (wrapped round, the 360 plane being the 0 plane)."""

    def __init__(self, profile: PhotometricProfile) -> None:
        self.c = np.asarray(profile.horizontal_angles, dtype=np.float64)
        self.v = np.asarray(profile.vertical_angles, dtype=np.float64)
        self.t = np.asarray(profile.candela, dtype=np.float64)
        if self.c[0] != 0.0 or self.c[-1] != 360.0 or self.c.size < 3 or self.v.size < 2:
            raise ValueError("Cycles' reading is modelled for type C files with planes from 0 "
                             "to 360, as usdies writes them")
        self.wrap_low = bool(self.v[0] < 1e-5)
        self.wrap_high = bool(self.v[-1] > 180.0 - 1e-5)

    def wrapped(self, h: np.ndarray) -> np.ndarray:
        """Plane indices `h` wrapped round the full circle (-1 is the plane before 360, which
        is the 0 plane; one past the end is plane 1)."""
        nh = self.c.size
        out: np.ndarray = np.where(h < 0, nh - 2, np.where(h >= nh, h - nh + 1, h))
        return out

    def vertical(self, rows: np.ndarray, vi: np.ndarray, vf: np.ndarray) -> np.ndarray:
        """Each row of `rows` read at cell `vi` (broadcast), fraction `vf` along it."""
        nv = self.v.size
        take = np.take_along_axis
        b = take(rows, vi, axis=-1)
        c = take(rows, vi + 1, axis=-1)
        low = take(rows, np.full_like(vi, 1), axis=-1) if self.wrap_low else 0.0 * b
        a = np.where(vi > 0, take(rows, np.maximum(vi - 1, 0), axis=-1), low)
        high = take(rows, np.full_like(vi, nv - 2), axis=-1) if self.wrap_high else 0.0 * b
        d = np.where(vi + 2 < nv, take(rows, np.minimum(vi + 2, nv - 1), axis=-1), high)
        return _catmull_rom(a, b, c, d, vf)


def _cell(angles: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cell of each query (the first i with angles[i + 1] >= q) and the fraction along
    it, as Cycles' kernel finds them."""
    i = np.clip(np.searchsorted(angles, q, side="left") - 1, 0, angles.size - 2)
    return i, (q - angles[i]) / (angles[i + 1] - angles[i])


def cycles_reading(profile: PhotometricProfile, file_c: np.ndarray,
                   gamma: np.ndarray) -> np.ndarray:
    """The candela Cycles reads from a type C file `profile` (as usdies writes it: planes
    0..360) at the file's own angles `file_c` and `gamma` (degrees, broadcast together).

    Cycles' kernel (``kernel/util/ies.h``): zero outside the file's angles (at or past its
    last vertical angle included); else Catmull-Rom along gamma in each of the four planes
    round the query, then Catmull-Rom across them, the fractions those of the actual angles
    but the slopes those of an even grid; a neighbour past an end is zero except at a pole
    the file reaches (mirrored) and round the full circle of planes; negative results are
    clamped to zero. (Cycles scales the file's candela by 4 pi / 177.83 and the IES node's
    Strength; that is not part of the reading.)
    """
    tab = _CyclesTable(profile)
    h, v = np.broadcast_arrays(np.asarray(file_c, dtype=np.float64),
                               np.asarray(gamma, dtype=np.float64))
    shape = h.shape
    h, v = h.ravel(), v.ravel()
    inside = (v >= tab.v[0]) & (v < tab.v[-1]) & (h >= tab.c[0]) & (h < tab.c[-1])
    hi, hf = _cell(tab.c, h)
    vi, vf = _cell(tab.v, v)
    planes = [tab.vertical(tab.t[tab.wrapped(hi + k)], vi[:, None], vf[:, None])[:, 0]
              for k in (-1, 0, 1, 2)]
    out = np.maximum(_catmull_rom(planes[0], planes[1], planes[2], planes[3], hf), 0.0)
    result: np.ndarray = np.where(inside, out, 0.0).reshape(shape)
    return result


_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(4)


def _cycles_fluxes(profile: PhotometricProfile) -> tuple[float, float]:
    """Luminous flux and projected (cos-weighted, front hemisphere) flux, lm, of the file as
    Cycles reads it (:func:`cycles_reading`): 4 x 4 Gauss-Legendre points in every cell of
    the file's grid (Cycles' reading is a cubic in each angle there until it is clamped; the
    front hemisphere's cells are cut at 90 degrees)."""
    tab = _CyclesTable(profile)
    x = 0.5 * (_GAUSS_X + 1.0)
    w = 0.5 * _GAUSS_W
    nh, nv = tab.c.size, tab.v.size
    # vertical: every plane read at 4 points of every cell
    vi = np.repeat(np.arange(nv - 1), x.size)
    vf = np.tile(x, nv - 1)
    lo, hi_v = tab.v[:-1], tab.v[1:]
    g = np.radians(np.repeat(lo, x.size) + vf * np.repeat(hi_v - lo, x.size))
    dg = np.radians(np.repeat(hi_v - lo, x.size)) * np.tile(w, nv - 1)
    # the front hemisphere's cells, cut at 90 degrees: their own points
    front_hi = np.minimum(hi_v, 90.0)
    keep = front_hi > lo
    f_span = np.where(keep, front_hi - lo, 0.0)
    f_v = np.repeat(lo, x.size) + np.tile(x, nv - 1) * np.repeat(f_span, x.size)
    f_vf = (f_v - np.repeat(lo, x.size)) / np.repeat(hi_v - lo, x.size)
    f_g = np.radians(f_v)
    f_dg = np.radians(np.repeat(f_span, x.size)) * np.tile(w, nv - 1)
    at = (np.broadcast_to(vi, (nh, vi.size)),)
    along = tab.vertical(tab.t, *at, np.broadcast_to(vf, (nh, vf.size)))
    front = tab.vertical(tab.t, *at, np.broadcast_to(f_vf, (nh, f_vf.size)))
    # across the planes: every cell of C at once, its four planes wrapped round the circle
    cells = np.arange(nh - 1)
    near = [tab.wrapped(cells + k) for k in (-1, 0, 1, 2)]
    dc = np.radians(np.diff(tab.c))
    to_flux, to_projected = np.sin(g) * dg, np.sin(f_g) * np.cos(f_g) * f_dg
    flux = projected = 0.0
    for hf, hw in zip(x, w, strict=True):
        a, b, c, d = (along[n] for n in near)
        val = np.maximum(_catmull_rom(a, b, c, d, hf), 0.0)
        flux += hw * float(dc @ (val @ to_flux))
        a, b, c, d = (front[n] for n in near)
        val = np.maximum(_catmull_rom(a, b, c, d, hf), 0.0)
        projected += hw * float(dc @ (val @ to_projected))
    return flux, projected


def reader_flux(profile: PhotometricProfile, target: Target) -> tuple[float, float]:
    """The luminous flux and the projected flux (cos-weighted, front hemisphere), lm, of a
    renderer profile (:func:`renderer_profile`) as `target`'s renderers read it: exact for
    the bilinear interpolant, else (Cycles) of :func:`cycles_reading`. A mask-mode light is
    scaled by these, so that it emits the flux asked for as its renderer reads the file."""
    if target.interpolation == "catmull-rom":
        return _cycles_fluxes(profile)
    from ..photometry import luminous_flux, projected_flux

    return luminous_flux(profile).value, projected_flux(profile)
