"""Intensity in any direction: the bilinear reading of a profile (and the entry to the cubic one).

The intensity between the stored angles is bilinear in (C, gamma) on the file's own (uneven)
grid, after expanding the stored half or quadrant by the profile's symmetry. It is zero outside
the measured vertical range and, for a PARTIAL horizontal range, outside the measured planes:
never clamp-extended, never extrapolated. Bilinear is what an engine sampling a texture sees,
so it is the default everywhere; ``interpolation="cubic"`` reads the same table with the
separable monotone cubic of :mod:`usdies.photometry.cubic` instead. Numpy only.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..profile import FloatArray, PhotometricProfile, PhotometricType, Symmetry
from .cubic import Cubic, cubic_at, cubic_grid
from .grid import (
    fold_c,
    interp_axis,
    is_cubic,
    mirrored_v,
    native_angles,
    plane_grid,
    row_blocks,
    tilt_factor,
)

__all__ = ["intensity", "intensity_at", "intensity_grid", "max_intensity"]


def max_intensity(profile: PhotometricProfile, tilt: float = 0.0) -> float:
    """Largest intensity of the profile, candela (the table's maximum: bilinear interpolation
    never exceeds it), times the TILT factor at `tilt` degrees."""
    return profile.max_candela * tilt_factor(profile, tilt)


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
    if is_cubic(interpolation):
        cubic = cubic_at(Cubic(profile), c_deg, gamma_deg)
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
            h, wrap = plane_grid(profile)
            out = _bilinear(profile.candela, h, profile.vertical_angles, fold_c(c, profile), g,
                            wrap=wrap)
    else:
        hh, vv = native_angles(profile, c_deg, gamma_deg)
        if profile.symmetry is Symmetry.LATERAL:
            hh = np.abs(hh)
        if mirrored_v(profile):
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
    if is_cubic(interpolation):
        return cubic_grid(Cubic(profile), c, g, tilt)
    out = np.empty((g.size, c.size))
    if profile.photometric_type is not PhotometricType.C or c.size == 0 or g.size == 0:
        for i, j in row_blocks(g.size, c.size):
            out[i:j] = intensity_at(profile, c[None, :], g[i:j, None], tilt)
        return out
    v, table = profile.vertical_angles, profile.candela
    gi, gt, g_in = interp_axis(g, v)
    if profile.symmetry is Symmetry.ROTATIONAL:
        line = table[0]
        row = line[gi] if v.size == 1 else line[gi] * (1.0 - gt) + line[gi + 1] * gt
        out[:] = np.where(g_in, row, 0.0)[:, None]
    else:
        h, wrap = plane_grid(profile)
        ri, rt, r_in = interp_axis(fold_c(np.mod(c, 360.0), profile), h)
        r1 = np.minimum(ri + 1, h.size - 1)
        if wrap:
            r1 = np.where(r1 == h.size - 1, 0, r1)
        planes, local = np.unique(np.concatenate([ri, r1]), return_inverse=True)
        l0, l1 = local[:c.size], local[c.size:]
        r0w, r1w = 1.0 - rt, rt
        nv = v.size
        flat = table.reshape(-1)
        base = planes[None, :] * nv
        for i, j in row_blocks(g.size, max(c.size, planes.size)):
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
