"""Beam and field angles of a profile's main downward lobe in its two main planes.

Found on the smooth (cubic) reading of the stored values by default, to 1e-12 degrees by
bisection; see :class:`BeamAngles` for what is measured. Numpy only.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..profile import FloatArray, PhotometricProfile, PhotometricType, Symmetry
from .cubic import Cubic, cubic_at
from .grid import is_cubic, mirrored_v
from .interpolation import intensity_at

__all__ = ["BEAM_LIT", "BeamAngles", "beam_angles"]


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
        mirrored = mirrored_v(profile)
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
    cubic = is_cubic(interpolation)
    field = Cubic(profile) if cubic else None

    def read(cs: FloatArray, theta: FloatArray) -> FloatArray:
        c = np.where(theta >= 0.0, cs, cs + 180.0)
        g = np.abs(theta)
        if field is not None:
            return cubic_at(field, c, g)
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
