"""UsdLux interop: what renderers that read IES files themselves are given, per target.

Renderers do not read usdies' baked textures: they read ``inputs:shaping:ies:file`` and the
light's ``inputs:intensity``. What they make of them differs, so each **target** (a family of
renderers that agree) is one row of :data:`TARGETS`: where the file's C0 and C90 land, how the
emitted intensity follows from ``inputs:intensity`` for each light type, and the evidence.

UsdLux defines a light of intensity 1 and white colour to have a luminance of 1 nit, with

    L = intensity x 2^exposure x color (x the blackbody colour, normalised to luminance 1)
        / surface area (when inputs:normalize is on),

and the ``usdlux`` renderers (Karma, RenderMan RIS, OpenUSD's hdEmbree) multiply it by the
**raw candela** sampled from the IES file when ``inputs:shaping:ies:normalize`` is off. A
sphere light is a Lambertian emitter radiating L x pi r^2 in every direction, so with normalize
on it emits I(d) = intensity x 2^exposure x Y x cd(d) / 4 candela; a disk or rect light emits
from its front face, I(d) = intensity x 2^exposure x Y x cos(theta) x cd(d), nothing behind.
Hence (m the multiplier in profile mode):

* sphere, profile mode: intensity = 4 m / (E Y), which reproduces m x the file everywhere;
* sphere, mask mode: intensity = 4 desired / (E Y flux), flux the file's luminous flux;
* disk and rect, profile mode: intensity = m / (E Y), exact on the axis (cos 0 = 1) only;
* disk and rect, mask mode: intensity = desired / (E Y projected), with ``projected`` the
  cos-weighted flux of the front hemisphere (:func:`usdies.photometry.projected_flux`);

with E = 2^exposure and Y(color) the luminance of ``inputs:color`` in the prim's colour space
(colour-science, Bradford-adapted to the D65 white of USD's scene-linear spaces, which matches
Gf.ColorSpace). Cylinder, mesh and other lights have no single factor: they get no
inputs:intensity, and the processor says so per light.

The profile renderers read (:func:`renderer_profile`) is written by usdies itself: type C,
TILT applied, every multiplier folded in, the full 0-360 set of C planes laid out so that the
target renderer puts usdies' C0 (the light's +X) where usdies' frame says, and zero written
explicitly outside the measured vertical range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..photometry import as_type_c, intensity_at
from ..profile import PhotometricProfile, PhotometricType, Symmetry, make_profile

__all__ = ["COLOUR_SPACES", "DEFAULT_TARGET", "TARGETS", "Emission", "Target", "luminance",
           "renderer_intensity", "renderer_profile"]

COLOUR_SPACES = {
    "lin_rec709_scene": "ITU-R BT.709",
    "srgb_rec709_scene": "ITU-R BT.709",
    "g22_rec709_scene": "ITU-R BT.709",
    "g18_rec709_scene": "ITU-R BT.709",
    "g24_rec709_scene": "ITU-R BT.709",
    "lin_ap1_scene": "ACEScg",
    "srgb_ap1_scene": "ACEScg",
    "g22_ap1_scene": "ACEScg",
    "lin_ap0_scene": "ACES2065-1",
    "lin_rec2020_scene": "ITU-R BT.2020",
    "lin_p3d65_scene": "P3-D65",
    "srgb_p3d65_scene": "P3-D65",
    "lin_displayp3_scene": "Display P3",
    "lin_adobergb_scene": "Adobe RGB (1998)",
    "g22_adobergb_scene": "Adobe RGB (1998)",
}
"""USD colour space names (Gf.ColorSpaceNames) -> colour-science RGB colourspaces. Colours are
linear scene values in every case (UsdLux colours are linear)."""


@lru_cache(maxsize=32)
def _y_weights(space: str) -> tuple[float, float, float]:
    import colour

    # USD's scene-linear spaces share the D65 reference white: a space with another white
    # (ACES' D60) is Bradford-adapted to it, as Gf.ColorSpace does
    source = colour.RGB_COLOURSPACES[COLOUR_SPACES.get(space, "ITU-R BT.709")]
    bt709 = colour.RGB_COLOURSPACES["ITU-R BT.709"]
    to_709 = colour.matrix_RGB_to_RGB(source, bt709, chromatic_adaptation_transform="Bradford")
    y = np.asarray(bt709.matrix_RGB_to_XYZ, dtype=np.float64)[1] @ np.asarray(to_709)
    return float(y[0]), float(y[1]), float(y[2])


def luminance(color: tuple[float, float, float], space: str = "lin_rec709_scene") -> float:
    """Relative luminance Y of a linear RGB colour in a USD colour space (white = 1)."""
    if tuple(color) == (1.0, 1.0, 1.0):
        return 1.0  # every space's white, without loading colour-science
    w = _y_weights(space)
    return w[0] * color[0] + w[1] * color[1] + w[2] * color[2]


@dataclass(frozen=True)
class Emission:
    """How a renderer turns a light type's inputs:intensity into emitted intensity (with
    ``inputs:normalize`` on and ``inputs:shaping:ies:normalize`` off)."""

    factor: float
    """Candela emitted on the light's axis per unit of intensity x 2^exposure x Y x the file's
    candela there (1/4 for a sphere light)."""
    cosine: bool
    """True for a one-sided emitter: the intensity also falls as cos(theta) from the axis and
    nothing is emitted behind it (disk and rect lights)."""


@dataclass(frozen=True)
class Target:
    """A family of renderers that read a UsdLux light with an IES profile the same way."""

    name: str
    """Name given to ``usdies process --target``."""
    renderers: str
    """Which renderers follow it."""
    c_offset: float
    """usdies' C angle (degrees; C0 = the light's +X, C90 = +Y) of the direction where the
    renderer puts the file's C0."""
    c_sign: int
    """+1 when the file's C angles turn the same way as usdies' (counterclockwise seen from
    above, from +X towards +Y), -1 when the renderer mirrors them."""
    emission: dict[str, Emission]
    """Light type -> its emission rule; a type not listed has no single intensity factor."""
    evidence: str
    """Where each convention comes from (measured, or read in source or documentation)."""
    uniform_grid: bool = False
    """True when the renderer's reader assumes evenly spaced angles (Cycles' Catmull-Rom in
    the table index): the file is then resampled onto an even grid."""
    interpolation: str = "bilinear"
    """How the renderer interpolates between the file's angles: ``"bilinear"``, or
    ``"catmull-rom"`` (Cycles' reader, :func:`cycles_reading`). The flux a mask-mode light is
    scaled by is the flux of the file as this reading sees it (:func:`reader_flux`)."""

    def usdies_c(self, file_c: np.ndarray) -> np.ndarray:
        """usdies' C angle (degrees) of the direction where the renderer puts file angle C."""
        out: np.ndarray = np.mod(self.c_offset + self.c_sign * np.asarray(file_c), 360.0)
        return out


_AREA = {"SphereLight": Emission(0.25, False), "DiskLight": Emission(1.0, True),
         "RectLight": Emission(1.0, True)}

TARGETS: dict[str, Target] = {
    "usdlux": Target(
        "usdlux", "Karma, RenderMan RIS, OpenUSD hdEmbree (the UsdLux reference)",
        c_offset=180.0, c_sign=+1, emission=_AREA,
        evidence="Azimuth: Karma, RIS and hdEmbree renders of the same test scenes agree "
        "(field notes, 2026-12): C0 on the light's -X, C90 on -Y, i.e. usdies' frame turned "
        "180 degrees about Z; hdEmbree takes phi from the direction towards the light "
        "(OpenUSD source). Raw candela with ies:normalize off: Karma measured, RIS and "
        "hdEmbree from their code. Sphere 1/4, disk and rect cos(theta): hdEmbree's area "
        "light code and UsdLux's definition of normalize."),
    "cycles": Target(
        "cycles", "Blender Cycles, through Blender's USD importer",
        c_offset=270.0, c_sign=-1,
        emission={"SphereLight": Emission(math.pi, False),
                  "DiskLight": Emission(4.0 * math.pi, True),
                  "RectLight": Emission(4.0 * math.pi, True)},
        uniform_grid=True, interpolation="catmull-rom",
        evidence="Measured with bpy 5.0.1 renders of a diffuse plane (tests/blender): C0 on "
        "the light's -Y and C90 on -X, a mirror of usdies' frame (Cycles' svm/ies.h: "
        "h = atan2(x, y) + pi); a point light of Strength P with an IES Texture node emits "
        "P x cd / 177.83 W/sr (1/177.828 measured; 177.83 lm/W is Cycles' own constant, so "
        "W/sr x 177.83 is candela), an area light 4 P x cd x cos(theta) / 177.83; Blender's "
        "USD importer makes a sphere light a point light and a disk or rect light an area "
        "light of energy pi x inputs:intensity x 2^exposure x color (usd_reader_light.cc). "
        "Its reader (kernel/util/ies.h) interpolates Catmull-Rom in the table index, whose "
        "slopes treat uneven angle steps as even, so the file is resampled onto an even grid "
        "(0.5 degree vertical, 1 degree horizontal at the coarsest), and the mask "
        "multiplier uses the flux of that reading (cycles_reading, checked against real "
        "Cycles on a narrow beam). The importer ignores the IES file itself: "
        "see usdies.adapters.blender. It makes a spot light of a sphere light with a cone "
        "(authored "
        "or blocked: a blocked one becomes a 180 degree cone that cuts the upper "
        "hemisphere), so the cone is authored at 180 degrees, which it imports as a 360 "
        "degree spot, rendered as a point light (measured)."),
}
"""Every target usdies can author for, by name."""

DEFAULT_TARGET = "usdlux"
"""The target ``usdies process`` uses unless told otherwise."""


def renderer_intensity(target: Target, light_type: str, *, mode: str, multiplier: float,
                       desired_flux: float | None, flux: float, projected: float,
                       exposure: float = 0.0,
                       color: tuple[float, float, float] = (1.0, 1.0, 1.0),
                       space: str = "lin_rec709_scene") -> float | None:
    """The inputs:intensity (normalize on) that makes `target`'s renderers emit what usdies
    means: in profile mode `multiplier` x the renderer profile's candela (on the axis only for
    one-sided emitters), in mask mode `desired_flux` lumens.

    Args:
        flux: luminous flux of the renderer profile, lm.
        projected: its cos-weighted flux over the front hemisphere, lm (one-sided emitters).

    Returns None for a light type without a single factor, a black colour, or a profile
    that emits nothing where the light can emit.
    """
    rule = target.emission.get(light_type)
    y = luminance(color, space)
    if rule is None or not y > 0:
        return None
    scale = rule.factor * 2.0 ** exposure * y
    if mode == "mask":
        emitted = projected if rule.cosine else flux
        # a one-sided light whose profile puts (almost) nothing in front of it cannot be
        # scaled to a flux: less than a millionth of the light there is nothing
        if not emitted > 1e-6 * flux or desired_flux is None:
            return None
        value = float(desired_flux) / (scale * emitted)
    else:
        value = multiplier / scale
    return value if math.isfinite(value) else None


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
    file_c = np.unique(np.mod((c_nodes - target.c_offset) * target.c_sign, 360.0))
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

    def _rows(self, h: np.ndarray) -> np.ndarray:
        """Plane `h`'s values (rows of the table), its index wrapped round the full circle."""
        nh = self.c.size
        return self.t[np.where(h < 0, nh - 2, np.where(h >= nh, h - nh + 1, h))]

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
    planes = [tab.vertical(tab._rows(hi + k), vi[:, None], vf[:, None])[:, 0]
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
    rows = tab.t
    along = tab.vertical(rows, np.broadcast_to(vi, (nh, vi.size)),
                         np.broadcast_to(vf, (nh, vf.size)))
    front = tab.vertical(rows, np.broadcast_to(vi, (nh, vi.size)),
                         np.broadcast_to(f_vf, (nh, f_vf.size)))
    flux = projected = 0.0
    idx = np.arange(nh)
    for hf, hw in zip(x, w, strict=True):
        for i in range(nh - 1):   # (a few hundred planes at most: one vector op each)
            k = idx[[i - 1 if i > 0 else nh - 2, i, i + 1, i + 2 if i + 2 < nh else 1]]
            dc = np.radians(tab.c[i + 1] - tab.c[i]) * hw
            val = np.maximum(_catmull_rom(along[k[0]], along[k[1]], along[k[2]],
                                          along[k[3]], hf), 0.0)
            flux += dc * float(val @ (np.sin(g) * dg))
            val = np.maximum(_catmull_rom(front[k[0]], front[k[1]], front[k[2]],
                                          front[k[3]], hf), 0.0)
            projected += dc * float(val @ (np.sin(f_g) * np.cos(f_g) * f_dg))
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
