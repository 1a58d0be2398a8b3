"""What a profile says of its luminaire, whatever the file format: its names, its lamps, the
fluxes it declares, its colour and its emitters (:class:`Luminaire`), and the luminous
opening (:class:`LuminousOpening`).

Every reader fills a :class:`Luminaire` from what its format holds (IES LM-63: the
``[LUMINAIRE]``, ``[MANUFAC]``, ``[LUMCAT]`` and ``[LAMP]`` keywords, the lamp count and the
lumens per lamp, :func:`keyword_luminaire`; EULUMDAT: the luminaire name and number, the
company, every lamp set, the light output ratio and the downward flux fraction), so that
nothing outside :mod:`usdies.formats` needs to know which format a profile came from. Colour
figures and emitters with their own openings are for the formats that state them (GLDF,
IES TM-33); IES and EULUMDAT leave them empty. Needs nothing but the standard library.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ._frozen import quick_init

__all__ = [
    "NO_LUMINAIRE",
    "Colour",
    "Emitter",
    "LampSet",
    "Luminaire",
    "LuminousOpening",
    "keyword_luminaire",
    "luminous_opening",
]


@quick_init
@dataclass(frozen=True)
class LampSet:
    """One set of identical lamps of a luminaire (a EULUMDAT lamp set, lines 26a-26f; the
    lamps of an IES file)."""

    count: int
    """Number of lamps; negative in a EULUMDAT file means absolute photometry (stored as
    read)."""
    lamp_type: str
    """Type of lamps, free text ("" when the file names none)."""
    flux: float | None
    """Total luminous flux of the set's lamps, lumens, as declared (EULUMDAT: as read; IES:
    lamps x lumens per lamp); None where the file declares none (IES absolute
    photometry)."""
    colour: str
    """Colour appearance or colour temperature as written (e.g. ``"3000K"``, ``"ww"``; ""
    when the file gives none)."""
    colour_rendering: str
    """Colour rendering group or index as written (e.g. ``"1B"``, ``"80"``; "" when the file
    gives none)."""
    wattage: float
    """Wattage including ballast, watts (IES: the luminaire's input watts)."""
    lumens_per_lamp: float | None = None
    """Rated lumens of each lamp, lumens, where the file declares them so (IES, whose `flux`
    is this times `count`); None where it declares the set's total (EULUMDAT) or none."""


@quick_init
@dataclass(frozen=True)
class Colour:
    """What a file states of a light's colour as figures (GLDF, IES TM-33; IES and EULUMDAT
    state it as words, in :attr:`LampSet.colour` and :attr:`LampSet.colour_rendering`).
    Each figure None where the file gives none."""

    correlated_colour_temperature: float | None = None
    """Correlated colour temperature, kelvin."""
    colour_rendering_index: float | None = None
    """CIE general colour rendering index Ra, dimensionless (0..100)."""
    tm30_rf: float | None = None
    """IES TM-30 fidelity index Rf, dimensionless (0..100)."""
    tm30_rg: float | None = None
    """IES TM-30 gamut index Rg, dimensionless (about 100)."""
    chromaticity: tuple[float, float] | None = None
    """CIE 1931 chromaticity (x, y), dimensionless."""
    spectrum: tuple[tuple[float, float], ...] = ()
    """Spectral power distribution as (wavelength, nanometres; relative power,
    dimensionless) pairs in increasing wavelength; empty where the file gives none."""


@quick_init
@dataclass(frozen=True)
class LuminousOpening:
    """Size and shape of the luminous opening (LM-63-2019 table 1; EULUMDAT luminous area)."""

    shape: str
    """From the signs of the file's width, length and height (LM-63-2019 table 1): point,
    rectangular, rectangular-with-sides, circular, ellipse, vertical-cylinder,
    vertical-ellipsoidal-cylinder, sphere, ellipsoidal-spheroid,
    horizontal-cylinder-along-length (-w, +l, -h: axis along the length),
    horizontal-ellipsoidal-cylinder-along-length, horizontal-cylinder-along-width (+w, -l, -h),
    horizontal-ellipsoidal-cylinder-along-width, vertical-circle-facing-length (-w, 0, -h),
    vertical-ellipse-facing-length, vertical-circle-facing-width (0, -l, -h),
    vertical-ellipse-facing-width, or unknown (a sign combination the standard does not
    define). A negative width alone (-d, 0, 0), the round opening of older files, is
    circular. EULUMDAT: rectangular, or circular when the luminous width is 0."""
    width: float
    """The file's luminous width (a diameter for round shapes), metres, >= 0."""
    length: float
    """The file's luminous length, metres, >= 0."""
    height: float
    """Vertical size, metres, >= 0."""
    signed: tuple[float, float, float]
    """Width, length and height with the signs that encode the shape (LM-63), metres."""


def luminous_opening(width: float, length: float, height: float) -> LuminousOpening:
    """Shape of the luminous opening from the signs of its dimensions (LM-63-2019 table 1).

    Arguments are in metres, signed as in the file; the result holds their magnitudes.
    """
    w, ln, h = abs(width), abs(length), abs(height)
    key = ((width > 0) - (width < 0), (length > 0) - (length < 0), (height > 0) - (height < 0))
    shape = _SHAPES.get(key, "unknown")
    if isinstance(shape, tuple):
        a, b = {"wl": (w, ln), "wh": (w, h), "lh": (ln, h)}[shape[0]]
        equal = abs(a - b) <= 1e-9 * max(1.0, a)
        if shape[0] == "wl" and key == (-1, -1, -1):
            equal = equal and abs(w - h) <= 1e-9 * max(1.0, w)
        shape = shape[1] if equal else shape[2]
    return LuminousOpening(shape, w, ln, h, (width, length, height))


# sign pattern -> shape, or (dimensions that must be equal, shape if equal, shape if not)
_SHAPES: dict[tuple[int, int, int], str | tuple[str, str, str]] = {
    (0, 0, 0): "point",
    (-1, 0, 0): "circular",  # not in LM-63-2019's table; the older files' round opening
    (1, 1, 0): "rectangular",
    (1, 1, 1): "rectangular-with-sides",
    (-1, -1, 0): ("wl", "circular", "ellipse"),
    (-1, -1, 1): ("wl", "vertical-cylinder", "vertical-ellipsoidal-cylinder"),
    (-1, -1, -1): ("wl", "sphere", "ellipsoidal-spheroid"),
    (-1, 1, -1): ("wh", "horizontal-cylinder-along-length",
                  "horizontal-ellipsoidal-cylinder-along-length"),
    (1, -1, -1): ("lh", "horizontal-cylinder-along-width",
                  "horizontal-ellipsoidal-cylinder-along-width"),
    (-1, 0, -1): ("wh", "vertical-circle-facing-length", "vertical-ellipse-facing-length"),
    (0, -1, -1): ("lh", "vertical-circle-facing-width", "vertical-ellipse-facing-width"),
}


@quick_init
@dataclass(frozen=True)
class Emitter:
    """One light-emitting part of a luminaire with its own opening (a GLDF light-emitting
    object, an IES TM-33 emitter). IES and EULUMDAT describe one opening, the profile's own
    (:attr:`~usdies.PhotometricProfile.opening`), and no emitters."""

    name: str
    """The emitter's name or identifier as the file gives it ("" when it gives none)."""
    opening: LuminousOpening | None
    """Its luminous opening, metres, or None where the file gives none."""
    position: tuple[float, float, float] | None = None
    """Where its opening's centre lies in the luminaire's frame (x along C0, y along C90, z
    up), metres; None where the file does not say."""
    lamps: LampSet | None = None
    """Its lamps, where the file gives them per emitter."""
    colour: Colour | None = None
    """Its colour figures, where the file gives them per emitter."""


@quick_init
@dataclass(frozen=True)
class Luminaire:
    """What a file says of its luminaire, the same fields whatever the format (see the
    module notes for who fills what). Text fields are None where the file gives none (for
    IES, a keyword missing or empty), else as the file writes them (EULUMDAT's lines as
    read, "" when blank)."""

    name: str | None = None
    """The luminaire's name or description (IES ``[LUMINAIRE]``, EULUMDAT line 9)."""
    manufacturer: str | None = None
    """The manufacturer (IES ``[MANUFAC]``, EULUMDAT line 1: company, data bank and
    version)."""
    catalogue_number: str | None = None
    """The luminaire's catalogue number (IES ``[LUMCAT]``, EULUMDAT line 10)."""
    lamp_sets: tuple[LampSet, ...] = ()
    """Its lamp sets, in file order (EULUMDAT: every set, the first being the one measured,
    further ones alternative equipment; IES: one, of the lamp count, ``[LAMP]`` and the
    lumens per lamp)."""
    lamp_flux: float | None = None
    """The bare lamps' flux as the file declares it, lumens: what relative photometry is
    normalised to (EULUMDAT: the first lamp set's, its magnitude; IES: lamps x lumens per
    lamp). None for absolute photometry."""
    luminaire_flux: float | None = None
    """The luminaire's output as the file declares it, lumens (EULUMDAT: the light output
    ratio x the first lamp set's flux), or None (LM-63 has no such field)."""
    light_output_ratio: float | None = None
    """The light output ratio of the luminaire (LOR, EULUMDAT's LORL), percent, or None."""
    downward_flux_fraction: float | None = None
    """The share of the luminaire's flux emitted below the horizontal as the file declares
    it (EULUMDAT's DFF), percent, or None."""
    colour: Colour | None = None
    """The light's colour figures, where the file gives them for the whole luminaire."""
    emitters: tuple[Emitter, ...] = ()
    """Its light-emitting parts with their own openings, where the file describes them."""


NO_LUMINAIRE = Luminaire()
"""A luminaire of which nothing is known (the default of a profile made without one)."""


def keyword_luminaire(keywords: Sequence[tuple[str, str]], lamp_count: int,
                      lumens_per_lamp: float | None, input_watts: float) -> Luminaire:
    """The luminaire that LM-63 keywords (upper-case keys, as
    :attr:`~usdies.PhotometricProfile.keywords` holds them; the first of a repeated key
    counts) and the IES lamp records describe: names from ``[LUMINAIRE]``, ``[MANUFAC]``
    and ``[LUMCAT]``, one lamp set of `lamp_count` lamps of ``[LAMP]``, each of
    `lumens_per_lamp` lumens (None: absolute photometry), the set's flux their product, the
    wattage `input_watts` (watts)."""
    first = dict(keywords)
    if len(first) < len(keywords):  # a key repeated: the first counts
        first = dict(reversed(keywords))
    flux = None if lumens_per_lamp is None else lamp_count * lumens_per_lamp
    lamps = LampSet(lamp_count, first.get("LAMP") or "", flux, "", "", input_watts,
                    lumens_per_lamp)
    return Luminaire(first.get("LUMINAIRE") or None, first.get("MANUFAC") or None,
                     first.get("LUMCAT") or None, (lamps,), flux)
