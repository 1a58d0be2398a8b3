"""The file's grid, shared by every reading of a profile: the C angles folded by the symmetry,
the planes closed at 360, the cell and fraction of an angle in a grid, the native angles of
types A and B, the blocks of rows large tables are processed in, the TILT factor and the names
of the readings (``linear``, ``cubic``).

Angles are degrees throughout, in the light's frame of :mod:`usdies.photometry`. Numpy only.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..profile import FloatArray, PhotometricProfile, PhotometricType, Symmetry

__all__ = [
    "BLOCK_VALUES",
    "INTERPOLATIONS",
    "closed_planes",
    "fold_c",
    "interp_axis",
    "is_cubic",
    "mirrored_v",
    "native_angles",
    "native_folded",
    "plane_grid",
    "row_blocks",
    "tilt_factor",
]


BLOCK_VALUES = 1 << 20
"""Candela values (rows of the table) processed at once by the integrals and the bake on large
tables: bounds their temporaries to a few times 8 MiB whatever the table's size. Smaller tables
are processed whole, by the same arithmetic."""


def row_blocks(rows: int, row_len: int) -> list[tuple[int, int]]:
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


INTERPOLATIONS = ("linear", "cubic")
"""How the intensity is read between the stored angles. ``linear`` (the default): bilinear on
the file's grid, what an engine sampling a texture sees and what every figure of usdies assumes
unless asked otherwise. ``cubic``: a separable shape-preserving (PCHIP) cubic, see
:func:`intensity_at`."""


def is_cubic(interpolation: str) -> bool:
    """True for ``cubic``, False for ``linear``; a ValueError for anything else."""
    if interpolation == "linear":
        return False
    if interpolation == "cubic":
        return True
    raise ValueError(f"interpolation must be one of {', '.join(INTERPOLATIONS)}, "
                     f"not {interpolation!r}")


def fold_c(c: FloatArray, profile: PhotometricProfile) -> FloatArray:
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


def plane_grid(profile: PhotometricProfile) -> tuple[FloatArray, bool]:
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


def mirrored_v(profile: PhotometricProfile) -> bool:
    """Types A/B whose vertical angles start at 0: symmetric about the V = 0 plane."""
    v = profile.vertical_angles
    return profile.photometric_type is not PhotometricType.C and v[0] == 0.0 and v[-1] > 0.0


def native_folded(profile: PhotometricProfile, c_deg: npt.ArrayLike,
                   gamma_deg: npt.ArrayLike) -> tuple[FloatArray, FloatArray, tuple[int, ...]]:
    """The folded native (horizontal, vertical) angles of type C directions, flattened, and
    the shape they broadcast to."""
    if profile.photometric_type is PhotometricType.C:
        c = np.mod(np.asarray(c_deg, dtype=np.float64), 360.0)
        g = np.asarray(gamma_deg, dtype=np.float64)
        c, g = np.broadcast_arrays(c, g)
        return fold_c(c, profile).reshape(-1), g.reshape(-1), c.shape
    hh, vv = native_angles(profile, c_deg, gamma_deg)
    if profile.symmetry is Symmetry.LATERAL:
        hh = np.abs(hh)
    if mirrored_v(profile):
        vv = np.abs(vv)
    return hh.reshape(-1), vv.reshape(-1), hh.shape
