"""The photometric profile model shared by every format.

A :class:`PhotometricProfile` is what a reader returns: the measured intensity table in candela
(every multiplier already applied), the goniometer geometry, and the file's metadata, with a
diagnostic for each deviation from the format that the reader recovered from. What it says of
its luminaire, whatever the format, is a :class:`~usdies.luminaire.Luminaire`
(:attr:`PhotometricProfile.luminaire`). It needs numpy only; sampling, integration and baking
live in later stages of the pipeline.

Conventions:
    * Angles are in degrees, as in the file. The candela table has one row per horizontal angle
      and one column per vertical angle: ``candela[h, v]`` is the intensity at
      ``horizontal_angles[h]``, ``vertical_angles[v]``.
    * Both angle arrays are strictly increasing.
    * Only the measured half or quadrant of a symmetric distribution is stored; :attr:`symmetry`
      says how to expand it.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt

from ._frozen import quick_init
from .luminaire import (
    NO_LUMINAIRE,
    LampSet,
    Luminaire,
    LuminousOpening,
    keyword_luminaire,
    luminous_opening,
)

__all__ = [
    "Diagnostic",
    "EulumdatHeader",
    "LampSet",
    "LengthUnit",
    "Luminaire",
    "LuminousOpening",
    "Multipliers",
    "PhotometricProfile",
    "PhotometricType",
    "Severity",
    "Symmetry",
    "Tilt",
    "horizontal_symmetry",
    "luminous_opening",
    "make_profile",
]

FloatArray = npt.NDArray[np.float64]


class PhotometricType(enum.Enum):
    """Goniometer type: where the polar axis of the photometric web lies."""

    C = 1
    """Polar axis vertical (nadir = vertical angle 0): the usual type for building luminaires."""
    B = 2
    """Polar axis horizontal, along the luminaire's length (floodlights)."""
    A = 3
    """Polar axis horizontal, across the luminaire (automotive and some floodlights)."""


class Symmetry(enum.Enum):
    """Horizontal symmetry implied by the horizontal angles that are stored."""

    ROTATIONAL = "rotational"
    """One horizontal angle: the same vertical distribution in every plane."""
    QUADRANT = "quadrant"
    """Type C 0-90: symmetric about the C0-C180 and the C90-C270 planes."""
    BILATERAL_0_180 = "bilateral-0-180"
    """Type C 0-180: symmetric about the C0-C180 plane (C values mirror as 360 - C)."""
    BILATERAL_90_270 = "bilateral-90-270"
    """Type C 90-270: symmetric about the C90-C270 plane (C values mirror as 180 - C)."""
    NONE = "none"
    """Type C 0-360 (the closing 360 may be missing), or any type A/B range of -90..90."""
    LATERAL = "lateral"
    """Type A or B 0-90: symmetric about the vertical plane through the polar axis."""
    PARTIAL = "partial"
    """A horizontal range that none of the above describes; not expanded, zero elsewhere."""


class LengthUnit(enum.Enum):
    """Unit of the luminous opening's dimensions in the file."""

    FEET = "feet"
    METERS = "meters"
    MILLIMETERS = "millimeters"


class Severity(enum.Enum):
    """How serious a diagnostic is. Strict mode raises on the first WARNING or ERROR."""

    INFO = "info"
    """A legal variation worth knowing (e.g. a byte-order mark, a 1986 header)."""
    WARNING = "warning"
    """A deviation from the format that the reader recovered from in a documented way."""
    ERROR = "error"
    """Data the reader had to change or drop (e.g. negative candela set to zero)."""


@quick_init
@dataclass(frozen=True)
class Diagnostic:
    """One deviation from the format found while reading a file."""

    code: str
    """Stable short identifier, e.g. ``"trailing-data"``; the same as ParseError.code."""
    severity: Severity
    """INFO, WARNING or ERROR (see :class:`Severity`)."""
    line: int | None
    """1-based line number in the file, or None when it applies to the whole file."""
    column: int | None
    """1-based column (in decoded characters), or None."""
    message: str
    """What was found, and what the reader did about it."""

    def __str__(self) -> str:
        where = "" if self.line is None else f"line {self.line}" + (
            "" if self.column is None else f", column {self.column}"
        )
        return f"{self.severity.value}[{self.code}]{' ' + where if where else ''}: {self.message}"


@quick_init
@dataclass(frozen=True)
class Tilt:
    """Lamp tilt data (IES ``TILT=INCLUDE`` or ``TILT=<file>``): output factor by tilt angle."""

    source: str
    """``"include"`` (data in the file) or the name of the tilt file as written."""
    geometry: int
    """Lamp-to-luminaire geometry: 1 vertical base-up or base-down, 2 horizontal lamp that tilts
    in its own plane (lamp along C90-C270), 3 horizontal lamp that tilts across (along C0-C180)."""
    angles: FloatArray
    """Tilt angles, degrees, increasing, typically 0..90 (read-only array)."""
    factors: FloatArray
    """Candela multiplying factor at each tilt angle, dimensionless (read-only array)."""

    def __eq__(self, other: object) -> bool:
        return _fields_equal(self, other)

    __hash__ = None  # type: ignore[assignment]


@quick_init
@dataclass(frozen=True)
class Multipliers:
    """The scale factors of the file, recorded as read, and the one applied to the candela."""

    candela_multiplier: float
    """IES candela multiplier, or EULUMDAT conversion factor; dimensionless; applied."""
    ballast_factor: float
    """IES ballast factor, dimensionless; applied (1 for EULUMDAT)."""
    ballast_lamp_factor: float | None
    """LM-63-1986/1991 ballast-lamp photometric factor, dimensionless; applied. None for later
    versions, whose field means something else (see `future_use`, `file_generation_type`)."""
    future_use: float | None
    """The LM-63-1995/2002 'future use' field as read; dimensionless; never applied."""
    file_generation_type: float | None
    """The LM-63-2019 file generation type (e.g. 1.00001); recorded, never multiplied."""
    flux_scale: float
    """EULUMDAT only: total lamp flux / 1000 lm that converts cd/klm to cd; 1 for IES."""
    scale: float
    """The product applied to the file's numbers to give `PhotometricProfile.candela`."""


@quick_init
@dataclass(frozen=True)
class EulumdatHeader:
    """The EULUMDAT header fields that have no IES counterpart in :class:`PhotometricProfile`."""

    company: str
    """Line 1: company, data bank and version."""
    type_indicator: int
    """Line 2, Ityp: 0 point source without symmetry, 1 point source with vertical-axis symmetry,
    2 linear luminaire, 3 point source with other symmetry."""
    symmetry_indicator: int
    """Line 3, Isym: 0 none, 1 vertical axis, 2 C0-C180 plane, 3 C90-C270 plane, 4 both planes."""
    c_plane_count: int
    """Line 4, Mc: number of C planes in 0..360 (all of them, not only the stored ones)."""
    c_plane_step: float
    """Line 5, Dc: distance between C planes, degrees (0 for uneven spacing)."""
    gamma_count: int
    """Line 6, Ng: number of intensities per C plane."""
    gamma_step: float
    """Line 7, Dg: distance between gamma angles, degrees (0 for uneven spacing)."""
    report_number: str
    """Line 8: measurement report number."""
    luminaire_name: str
    """Line 9: luminaire name."""
    luminaire_number: str
    """Line 10: luminaire number."""
    file_name: str
    """Line 11: file name as written."""
    date_user: str
    """Line 12: date and user."""
    luminaire_length: float
    """Line 13: length or diameter of the luminaire, millimetres."""
    luminaire_width: float
    """Line 14: width of the luminaire, millimetres (0 for circular)."""
    luminaire_height: float
    """Line 15: height of the luminaire, millimetres."""
    luminous_length: float
    """Line 16: length or diameter of the luminous area, millimetres."""
    luminous_width: float
    """Line 17: width of the luminous area, millimetres (0 for circular)."""
    luminous_heights: tuple[float, float, float, float]
    """Lines 18-21: height of the luminous area in the C0, C90, C180, C270 planes, millimetres."""
    downward_flux_fraction: float
    """Line 22, DFF: downward flux fraction, percent (0..100)."""
    light_output_ratio: float
    """Line 23, LORL: light output ratio of the luminaire, percent (0..100)."""
    conversion_factor: float
    """Line 24: conversion factor for luminous intensities, dimensionless (applied)."""
    measurement_tilt: float
    """Line 25: tilt of the luminaire during measurement, degrees."""
    lamp_sets: tuple[LampSet, ...]
    """Lines 26-26f: the lamp sets, at least one."""
    direct_ratios: tuple[float, ...]
    """Line 27: the 10 direct ratios for room indices 0.6 .. 5, dimensionless (0..1)."""
    c_angles: FloatArray
    """Line 28: every C angle listed in the file, degrees (Mc values, read-only array)."""

    @property
    def downward_light_output_ratio(self) -> float:
        """DLOR: the share of the lamp flux leaving the luminaire downwards, percent
        (DFF x LORL / 100)."""
        return self.downward_flux_fraction * self.light_output_ratio / 100.0

    def __eq__(self, other: object) -> bool:
        return _fields_equal(self, other)

    __hash__ = None  # type: ignore[assignment]


@quick_init
@dataclass(frozen=True)
class PhotometricProfile:
    """A measured light distribution and its metadata, as read from one file.

    Equality (``==``) compares the photometry and the metadata that describe the luminaire, not
    where the data came from: the source path, the sha256, the diagnostics, the LM-63 version and
    the multipliers (already folded into `candela`) are left out, and so are the format's own
    records (keywords, labels, the EULUMDAT header) and the luminaire metadata made of them, which
    each format holds only in part; so a profile written with :func:`usdies.write_ies` and read
    back compares equal to the original.
    """

    format: str
    """The format the data was read from: ``"ies"``, ``"eulumdat"``, or ``"table"`` for a
    profile made with :func:`make_profile`."""
    version: str
    """LM-63 version (``"LM-63-1986"``, ``-1991``, ``-1995``, ``-2002``, ``-2019``, or
    ``"LM-63-unknown"`` for a bare ``IESNA:``), or ``"EULUMDAT"``."""
    photometric_type: PhotometricType
    """Goniometer type, A, B or C."""
    vertical_angles: FloatArray
    """Vertical angles (type C: gamma from nadir; types A/B: elevation), degrees, increasing.
    Read-only array of shape (V,)."""
    horizontal_angles: FloatArray
    """Horizontal angles (type C: the C planes; types A/B: lateral angle), degrees, increasing.
    Read-only array of shape (H,). EULUMDAT Isym 3 data (stored from C270 through C0 to C90) are
    mirrored onto C90..C270, the same distribution in the IES convention for that symmetry."""
    candela: FloatArray
    """Luminous intensity, candela, every multiplier applied; shape (H, V); finite and >= 0.
    Negative values in a file are set to 0 with an ERROR diagnostic. Read-only array."""
    symmetry: Symmetry
    """The horizontal symmetry implied by `horizontal_angles`."""
    units: LengthUnit
    """Unit the file used for the opening's dimensions (the opening itself is in metres)."""
    opening: LuminousOpening
    """Luminous opening: shape and size in metres."""
    lamp_count: int
    """Number of lamps (absolute value of the EULUMDAT count), >= 0."""
    lumens_per_lamp: float | None
    """Rated lumens of each lamp, lumens; None for absolute photometry (IES lumens -1,
    EULUMDAT negative lamp count)."""
    multipliers: Multipliers
    """Every scale factor of the file and the product applied to the candela."""
    input_watts: float
    """Input power of the luminaire, watts (EULUMDAT: the first lamp set's wattage)."""
    tilt: Tilt | None
    """Lamp tilt data, or None for ``TILT=NONE`` (and for EULUMDAT)."""
    keywords: tuple[tuple[str, str], ...]
    """IES keywords in file order as (KEY, value), keys upper-case without brackets, ``[MORE]``
    lines joined to the previous value with a newline. EULUMDAT files get none."""
    labels: tuple[str, ...]
    """Free-form header lines that are not keywords (LM-63-1986 labels, vendor lines)."""
    eulumdat: EulumdatHeader | None
    """The EULUMDAT header as read, or None for other formats: EULUMDAT's own record, for
    its writer and round trip; code outside :mod:`usdies.formats` reads `luminaire`."""
    source_path: str | None
    """Path the profile was read from, or None for bytes and unnamed file objects."""
    diagnostics: tuple[Diagnostic, ...] = field(default=())
    """Every deviation from the format that the reader recovered from, in file order."""
    content: bytes = field(default=b"", repr=False)
    """The file's bytes as read (empty for a profile made with :func:`make_profile`)."""
    luminaire: Luminaire = field(default=NO_LUMINAIRE)
    """What the file says of its luminaire, the same fields whatever the format: names,
    lamp sets, declared fluxes, colour, emitters (see :class:`~usdies.luminaire.Luminaire`:
    every reader fills what its format holds)."""

    @cached_property
    def sha256(self) -> str:
        """Hex SHA-256 of the file's bytes as read: identifies the content, whatever the name
        (for a :func:`make_profile` profile, of its angle and candela arrays). Computed on
        first use."""
        import hashlib

        if self.content:
            return hashlib.sha256(self.content).hexdigest()
        return hashlib.sha256(self.vertical_angles.tobytes() + self.horizontal_angles.tobytes()
                              + self.candela.tobytes()).hexdigest()

    _IDENTITY_FIELDS = frozenset({"source_path", "content", "diagnostics", "version", "multipliers",
                                  "format", "keywords", "labels", "eulumdat", "units",
                                  "luminaire"})

    @property
    def absolute_photometry(self) -> bool:
        """True when the file gives absolute candela (no rated lamp lumens)."""
        return self.lumens_per_lamp is None

    @property
    def rated_lumens(self) -> float | None:
        """Total rated lamp lumens (lamps x lumens per lamp), lumens; None if absolute."""
        if self.lumens_per_lamp is None:
            return None
        return self.lamp_count * self.lumens_per_lamp

    @property
    def max_candela(self) -> float:
        """Largest intensity in the table, candela (0 for an empty table)."""
        return float(self.candela.max()) if self.candela.size else 0.0

    def keyword(self, key: str) -> str | None:
        """The value of the first keyword `key` (case-insensitive, brackets optional), or None."""
        key = key.strip("[]").upper()
        for k, v in self.keywords:
            if k == key:
                return v
        return None

    def keyword_dict(self) -> Mapping[str, str]:
        """The keywords as a mapping (the first occurrence of a repeated key wins)."""
        out: dict[str, str] = {}
        for k, v in self.keywords:
            out.setdefault(k, v)
        return out

    def __eq__(self, other: object) -> bool:
        return _fields_equal(self, other, skip=self._IDENTITY_FIELDS)

    __hash__ = None  # type: ignore[assignment]


def horizontal_symmetry(horiz: FloatArray, ptype: PhotometricType) -> Symmetry:
    """The symmetry that a set of stored horizontal angles implies (LM-63 rules)."""
    if horiz.size == 1:
        return Symmetry.ROTATIONAL if ptype is PhotometricType.C else Symmetry.PARTIAL
    first, last = horiz.item(0), horiz.item(-1)
    # the ends within 1e-6 degrees of the angles each symmetry needs
    at0 = abs(first) <= 1e-6
    if ptype is PhotometricType.C:
        if at0 and abs(last - 90) <= 1e-6:
            return Symmetry.QUADRANT
        if at0 and abs(last - 180) <= 1e-6:
            return Symmetry.BILATERAL_0_180
        if abs(first - 90) <= 1e-6 and abs(last - 270) <= 1e-6:
            return Symmetry.BILATERAL_90_270
        if at0 and abs(last - 360) <= 1e-6:
            return Symmetry.NONE
        if at0 and last > 180:
            step = last - horiz.item(-2)
            if abs(last + step - 360) <= 1e-6 or (360 - last) <= step + 1e-6:
                return Symmetry.NONE
        return Symmetry.PARTIAL
    if abs(first + 90) <= 1e-6 and abs(last - 90) <= 1e-6:
        return Symmetry.NONE
    if at0 and abs(last - 90) <= 1e-6:
        return Symmetry.LATERAL
    return Symmetry.PARTIAL


def _fields_equal(a: Any, b: Any, skip: frozenset[str] = frozenset()) -> bool:
    if type(a) is not type(b):
        return NotImplemented  # type: ignore[no-any-return]
    for f in fields(a):
        if f.name in skip:
            continue
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            if not (isinstance(x, np.ndarray) and isinstance(y, np.ndarray)):
                return False
            if x.shape != y.shape or not np.array_equal(x, y):
                return False
        elif x != y:
            return False
    return True


def readonly(a: npt.ArrayLike) -> FloatArray:
    """`a` as a float64 array that cannot be written to (for the frozen dataclasses' arrays).

    A float64 ndarray is frozen in place, without a copy: pass only arrays nobody else writes.
    """
    out = a if type(a) is np.ndarray and a.dtype.char == "d" else np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out


def make_profile(
    vertical_angles: npt.ArrayLike,
    horizontal_angles: npt.ArrayLike,
    candela: npt.ArrayLike,
    *,
    photometric_type: PhotometricType = PhotometricType.C,
    lamp_count: int = 1,
    lumens_per_lamp: float | None = None,
    input_watts: float = 0.0,
    opening: tuple[float, float, float] = (0.0, 0.0, 0.0),
    keywords: tuple[tuple[str, str], ...] = (),
    tilt: Tilt | None = None,
    format: str = "table",
    version: str = "table",
    source_path: str | None = None,
    content: bytes = b"",
    diagnostics: tuple[Diagnostic, ...] = (),
    luminaire: Luminaire | None = None,
) -> PhotometricProfile:
    """A profile from a table of candela, for analytic and designed distributions, and for
    the readers of simple formats (docs/adding-a-format.md).

    Args:
        vertical_angles: degrees, increasing.
        horizontal_angles: degrees, increasing (the symmetry follows from them, as in IES).
        candela: candela, shape (len(horizontal_angles), len(vertical_angles)), >= 0.
        lumens_per_lamp: rated lamp lumens; None for absolute photometry.
        opening: signed width, length, height in metres (LM-63-2019 table 1 encoding).
        format: the profile's :attr:`~PhotometricProfile.format`: ``"table"``, or a reader's
            format name; `version` likewise.
        source_path: the path it was read from, if any; `content` the file's bytes (its
            sha256 is then theirs); `diagnostics` what its reader recovered from.
        luminaire: what is known of the luminaire; by default what the keywords and lamps
            say (:func:`~usdies.luminaire.keyword_luminaire`), as for an IES file.

    Raises:
        ValueError: angles that do not increase, or candela that are not finite and >= 0 (a
            reader checks its data first, to name the line).
    """
    v = np.array(vertical_angles, dtype=np.float64).reshape(-1)
    h = np.array(horizontal_angles, dtype=np.float64).reshape(-1)
    c = np.array(candela, dtype=np.float64).reshape(h.size, v.size)
    if not (np.all(np.diff(v) > 0) and np.all(np.diff(h) > 0)):
        raise ValueError("angles must increase")
    if not (np.all(np.isfinite(c)) and np.all(c >= 0)):
        raise ValueError("candela must be finite and >= 0")
    return PhotometricProfile(
        format=format, version=version, photometric_type=photometric_type,
        vertical_angles=readonly(v), horizontal_angles=readonly(h), candela=readonly(c),
        symmetry=horizontal_symmetry(h, photometric_type), units=LengthUnit.METERS,
        opening=luminous_opening(*opening), lamp_count=lamp_count,
        lumens_per_lamp=lumens_per_lamp,
        multipliers=Multipliers(1.0, 1.0, None, None, None, 1.0, 1.0),
        input_watts=input_watts, tilt=tilt, keywords=keywords, labels=(), eulumdat=None,
        source_path=source_path, diagnostics=tuple(diagnostics), content=bytes(content),
        luminaire=keyword_luminaire(keywords, lamp_count, lumens_per_lamp, input_watts)
        if luminaire is None else luminaire)
