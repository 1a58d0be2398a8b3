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

This module is where every such convention is stated, once: the targets' azimuth rules (both
directions: :meth:`Target.usdies_c` and :meth:`Target.file_c`) and emission rules
(:func:`emitted_candela` and its inverse :func:`renderer_intensity`), UsdLux's own rule for a
plain light (:func:`usdlux_factor`), its fallbacks (:func:`usdlux_fallback`, read from
UsdLux's schema), the blackbody colour (:func:`emitted_color`) and the luminance of a colour
(:func:`luminance`). The file renderers read is written by :mod:`.renderer_files`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

__all__ = ["COLOUR_SPACES", "DEFAULT_TARGET", "TARGETS", "Emission", "Target",
           "emitted_candela", "emitted_color", "luminance", "renderer_intensity",
           "usdlux_factor", "usdlux_fallback"]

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
    ``"catmull-rom"`` (Cycles' reader, :func:`.renderer_files.cycles_reading`). A mask-mode
    light is scaled by the flux of the file as this reading sees it
    (:func:`.renderer_files.reader_flux`)."""

    def usdies_c(self, file_c: np.ndarray) -> np.ndarray:
        """usdies' C angle (degrees) of the direction where the renderer puts file angle C."""
        out: np.ndarray = np.mod(self.c_offset + self.c_sign * np.asarray(file_c), 360.0)
        return out

    def file_c(self, usdies_c: np.ndarray) -> np.ndarray:
        """The file's C angle (degrees) the renderer reads in the direction of usdies' C angle
        `usdies_c`: the inverse of :meth:`usdies_c`."""
        out: np.ndarray = np.mod((np.asarray(usdies_c) - self.c_offset) * self.c_sign, 360.0)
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


def emitted_candela(factor: float, intensity: float, exposure: float, y: float) -> float:
    """Candela a renderer emits per candela of its file (on the axis of a one-sided light)
    for a light of `intensity`, `exposure` (stops) and colour luminance `y`, `factor` the
    light type's (:attr:`Emission.factor`, or :func:`usdlux_factor`):
    ``factor x intensity x 2^exposure x Y``. :func:`renderer_intensity` is its inverse."""
    return float(factor * intensity * 2.0 ** exposure * y)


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
    scale = emitted_candela(rule.factor, 1.0, exposure, y)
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


# -- UsdLux's own rules ------------------------------------------------------------------------
@lru_cache(maxsize=64)
def usdlux_fallback(light_type: str, name: str) -> object:
    """UsdLux's fallback value of input `name` (``"inputs:radius"``, ``"inputs:width"``,
    ``"inputs:colorTemperature"``, ...) on a light of type `light_type`, read from UsdLux's
    own schema (0.5 for a sphere's radius, 1 for a rect's width and height, 6500 K): None
    where the type has no such input."""
    from pxr import Usd

    definition = Usd.SchemaRegistry().FindConcretePrimDefinition(light_type)
    if definition is None:
        definition = Usd.SchemaRegistry().FindAppliedAPIPrimDefinition("LightAPI")
    value = definition.GetAttributeFallbackValue(name) if definition is not None else None
    if value is None and light_type != "LightAPI":
        return usdlux_fallback("LightAPI", name)
    return value


def usdlux_factor(light_type: str, normalize: bool, area: float = 1.0) -> float | None:
    """UsdLux's own emission rule for a light whose IES file is read as raw candela: candela
    on the axis per unit of intensity x 2^exposure x Y x file candela. With
    ``inputs:normalize`` on, 1/4 for a sphere light (a Lambertian sphere of radiance L emits
    L pi r^2 in every direction, normalised by its area 4 pi r^2) and 1 for a disk or rect
    light; off, the emitter's projected `area` (world space, m^2 in stage units: pi r^2 for
    a sphere or disk, width x height for a rect). None for a type without a single factor."""
    rule = _AREA.get(light_type)
    if rule is None:
        return None
    return rule.factor if normalize else area


def emitted_color(color: tuple[float, float, float],
                  temperature: float | None) -> tuple[float, float, float]:
    """``inputs:color`` times UsdLux's blackbody colour of `temperature` (kelvin; None when
    inputs:enableColorTemperature is off), normalised to luminance 1 by UsdLux: the colour a
    light's luminance is made of, linear RGB."""
    if temperature is None:
        return (float(color[0]), float(color[1]), float(color[2]))
    from pxr import UsdLux

    b = UsdLux.BlackbodyTemperatureAsRgb(float(temperature))
    return (color[0] * b[0], color[1] * b[1], color[2] * b[2])
