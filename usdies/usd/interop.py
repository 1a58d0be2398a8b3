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
    """How the renderer interpolates between the file's angles."""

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
        uniform_grid=True, interpolation="Catmull-Rom in the table index",
        evidence="Measured with bpy 5.0.1 renders of a diffuse plane (tests/blender): C0 on "
        "the light's -Y and C90 on -X, a mirror of usdies' frame (Cycles' svm/ies.h: "
        "h = atan2(x, y) + pi); a point light of Strength P with an IES Texture node emits "
        "P x cd / 177.83 W/sr (1/177.828 measured; 177.83 lm/W is Cycles' own constant, so "
        "W/sr x 177.83 is candela), an area light 4 P x cd x cos(theta) / 177.83; Blender's "
        "USD importer makes a sphere light a point light and a disk or rect light an area "
        "light of energy pi x inputs:intensity x 2^exposure x color (usd_reader_light.cc). "
        "Its reader treats uneven angle steps as even (Catmull-Rom in the index), so the "
        "file is resampled onto an even grid. The importer ignores the IES file itself: "
        "see usdies.blender. It makes a spot light of a sphere light with a cone (authored "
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


_COARSEST = 1.0
"""The largest step of an evenly resampled file, degrees: fine enough that a cubic reader
through the samples follows usdies' bilinear interpolant of a coarse file."""


def _even(nodes: np.ndarray, lo: float, hi: float, finest: float) -> np.ndarray:
    """Evenly spaced angles from `lo` to `hi` at the largest step that divides the span and is
    at most the finest step of `nodes` and :data:`_COARSEST` (but at least `finest`)."""
    steps = np.diff(nodes)
    step = max(min(float(steps.min()) if steps.size else hi - lo, _COARSEST), finest)
    n = max(math.ceil((hi - lo) / step - 1e-9), 1)
    out: np.ndarray = np.linspace(lo, hi, n + 1)
    return out


def _even_grids(v: np.ndarray, c_nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Even vertical (over the measured range) and horizontal (0..360) grids fine enough for
    the profile's own steps, within :data:`_MAX_VALUES` values."""
    finest_v, finest_c = 0.05, 0.25
    while True:
        gv = _even(v, float(v[0]), float(v[-1]), finest_v) if v.size > 1 else v
        gc = _even(c_nodes, 0.0, 360.0, finest_c)
        if gv.size * gc.size <= _MAX_VALUES:
            return gv, gc
        finest_v, finest_c = finest_v * 1.5, finest_c * 1.5


def renderer_profile(profile: PhotometricProfile, target: Target,
                     tilt: float = 0.0) -> PhotometricProfile:
    """The profile written for `target`'s renderers to read: type C (types A and B resampled
    by :func:`usdies.photometry.as_type_c`), the TILT factor at `tilt` degrees and every
    multiplier folded into the candela, no TILT data, and the full 0-360 set of C planes,
    turned or mirrored by the target's azimuth rule so that the renderer puts each of usdies'
    directions where usdies' frame says.

    For bilinear readers the vertical angles run 0..180 with zeros written outside the
    measured range, and between its angles the file's bilinear interpolant equals usdies'
    (every node is a node or a point on a linear piece of the original's), so its flux is the
    profile's. For readers that assume even steps (``uniform_grid``) the file holds usdies'
    interpolant sampled on an even grid over the measured range, at the profile's finest
    step or 1 degree, whichever is finer (within 400,000 values).
    """
    p = as_type_c(profile) if profile.photometric_type is not PhotometricType.C else profile
    c_nodes = _unfolded_c(p)
    file_c = np.unique(np.mod((c_nodes - target.c_offset) * target.c_sign, 360.0))
    file_c = np.unique(np.concatenate([file_c[file_c < 360.0 - 1e-9], [360.0]]))
    if file_c[0] > 1e-9:
        file_c = np.concatenate([[0.0], file_c])
    v = np.asarray(p.vertical_angles, dtype=np.float64)
    if target.uniform_grid:
        # an even grid over the measured range only: outside it such readers emit nothing
        gamma, file_c = _even_grids(v, file_c)
    else:   # (every angle kept apart as a reader printing 6 digits sees it)
        gamma, file_c = _printable(_vertical_nodes(v), 180.0), _printable(file_c, 360.0)
    # (the TILT factor at `tilt` applied once, by intensity_at: multiplying it in again
    # squared it, and a file whose factor at 0 degrees is not 1 emitted off)
    table = intensity_at(p, target.usdies_c(file_c)[:, None], gamma[None, :], tilt)
    measured = (gamma >= p.vertical_angles[0]) & (gamma <= p.vertical_angles[-1])
    table[:, ~measured] = 0.0
    # (no "TILT" outside the TILT= line, the source's keywords included: three.js' IESLoader
    # takes the first line holding the word for it, and crashed on "[TEST] TILT-TEST-002")
    keywords = tuple((k, v.replace("TILT", "Tilt")) for k, v in profile.keywords
                     if k in ("MANUFAC", "LUMCAT", "LUMINAIRE", "LAMPCAT", "LAMP", "TEST"))
    keywords += (("_USDIES", f"renderer profile for target {target.name}: type C, tilt factor "
                  "and multipliers applied, C planes laid out for the target's azimuth rule"),)
    return make_profile(gamma, file_c, table, lamp_count=profile.lamp_count,
                        lumens_per_lamp=profile.lumens_per_lamp,
                        input_watts=profile.input_watts, opening=profile.opening.signed,
                        keywords=keywords)
