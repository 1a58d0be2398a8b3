"""Expected values of real files, read off the files by hand.

Every number below was read from the file itself (``cat -A``, ``sed -n``, counting lines and
tokens by hand) and multiplied by the scale factors read from the same file; none was produced by
running the reader. They are an independent reference for the readers: a change in how a file
is tokenised, which multiplier is applied, how the EULUMDAT planes are mirrored or how the opening
is converted shows up here as a wrong number.

Candela positions are written ``(h, v)``: the row of ``horizontal_angles`` and the column of
``vertical_angles``, as in :attr:`usdies.PhotometricProfile.candela`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import pytest
from corpus import corpus_file

import usdies
from usdies import LampSet, LengthUnit, PhotometricProfile, PhotometricType, Symmetry

FEET = 0.3048


def approx(value: object) -> object:
    return pytest.approx(value, rel=1e-12)


def read(rel: str) -> PhotometricProfile:
    return usdies.read_profile(corpus_file(rel))


def codes(p: PhotometricProfile) -> set[str]:
    return {d.code for d in p.diagnostics}


def check_angles(angles: Sequence[float], count: int, first: float, last: float,
                 at: Mapping[int, float] | None = None) -> None:
    assert len(angles) == count
    assert angles[0] == approx(first)
    assert angles[-1] == approx(last)
    for i, value in (at or {}).items():
        assert angles[i] == approx(value), f"angle {i}"


def check_candela(p: PhotometricProfile, shape: tuple[int, int],
                  values: Mapping[tuple[int, int], float]) -> None:
    assert p.candela.shape == shape
    for (h, v), value in values.items():
        assert p.candela[h, v] == approx(value), f"candela[{h}, {v}]"


def check_table(p: PhotometricProfile, rows: Sequence[Sequence[float]]) -> None:
    """The whole candela table, one row per horizontal angle."""
    assert p.candela.shape == (len(rows), len(rows[0]))
    for h, row in enumerate(rows):
        assert list(p.candela[h]) == approx(list(row)), f"candela row {h}"


def check_multipliers(p: PhotometricProfile, *, candela: float, ballast: float,
                      ballast_lamp: float | None, future: float | None,
                      generation: float | None, flux_scale: float, scale: float) -> None:
    m = p.multipliers
    assert m.candela_multiplier == approx(candela)
    assert m.ballast_factor == approx(ballast)
    assert m.ballast_lamp_factor == (None if ballast_lamp is None else approx(ballast_lamp))
    assert m.future_use == (None if future is None else approx(future))
    assert m.file_generation_type == (None if generation is None else approx(generation))
    assert m.flux_scale == approx(flux_scale)
    assert m.scale == approx(scale)


def check_opening(p: PhotometricProfile, shape: str, width: float, length: float,
                  height: float) -> None:
    o = p.opening
    assert o.shape == shape
    assert (o.width, o.length, o.height) == approx((width, length, height))


# --------------------------------------------------------------------------------------------
# IES LM-63
# --------------------------------------------------------------------------------------------

# LM-63-1986: no version line, nine free-form labels whose first line is a vendor line (ERCO),
# one value per line, a trailing "END" token after the candela values and a ctrl-Z end marker.
# Scale = multiplier 2.2 x ballast 1 x ballast-lamp factor 1 (applied: 1986).
def test_1986_erco_labels_ctrl_z_and_end() -> None:
    p = read("tobspr__RenderPipeline/data__ies_profiles__defined_diffuse.ies")
    assert p.format == "ies"
    assert p.version == "LM-63-1986"
    assert p.sha256 == "7bbeeb8c6a07ced572accd054adfdcf13bbe669e7adb9dbb30ad5972139c79e0"
    assert p.photometric_type is PhotometricType.C
    assert p.labels == (
        "ERCO Leuchten GmbH", "3399_0 - IES format", "ERCO 89064",
        "ERCO Double Focus Downlight", "DL40-QT12-2HA-SI-DOUBLE", "1*QT-ax12 100W/12V",
        "light output ratio: 0.5912", "ident no. for symmetry: 1", "D694",
    )
    assert p.keywords == ()
    assert p.tilt is None
    assert p.lamp_count == 1
    assert p.lumens_per_lamp == approx(2200.0)
    assert p.input_watts == approx(100.0)
    check_multipliers(p, candela=2.2, ballast=1.0, ballast_lamp=1.0, future=None,
                      generation=None, flux_scale=1.0, scale=2.2)
    assert p.units is LengthUnit.METERS
    check_opening(p, "point", 0.0, 0.0, 0.0)
    check_angles(p.vertical_angles, 19, 0.0, 90.0, {1: 5.0, 9: 45.0})
    check_angles(p.horizontal_angles, 1, 0.0, 0.0)
    assert p.symmetry is Symmetry.ROTATIONAL
    check_candela(p, (1, 19), {
        (0, 0): 681.879276637 * 2.2,
        (0, 1): 557.110079287 * 2.2,
        (0, 4): 682.069349408 * 2.2,
        (0, 8): 76.9183773216 * 2.2,
        (0, 11): 0.488758553275 * 2.2,
        (0, 12): 0.00678831323993 * 2.2,
        (0, 13): 0.0,
        (0, 18): 0.0,
    })
    assert {"no-version", "ctrl-z", "trailing-data"} <= codes(p)


# LM-63-1986 with a Latin-1 (cp1252) degree sign in a label, all the values of the luminaire
# records on two lines, and a negative width with zero length (the old "round" opening, a sign
# combination LM-63-2019 table 1 does not define; before 2019 it meant round: "circular").
def test_1986_latin1_label() -> None:
    p = read("tobspr__RenderPipeline/data__ies_profiles__vee.ies")
    assert p.version == "LM-63-1986"
    assert p.labels == (
        "ERCO Leuchten GmbH  BY: ERCO/LUM650/8701", "73608023+Q100T3/12V/CL 70\u00b0.IES",
        "-", "-", "-", "-", "-", "-",
    )
    assert p.keywords == ()
    assert p.lamp_count == 1
    assert p.lumens_per_lamp == approx(2350.0)
    assert p.input_watts == approx(100.0)
    check_multipliers(p, candela=2.35, ballast=1.0, ballast_lamp=1.0, future=None,
                      generation=None, flux_scale=1.0, scale=2.35)
    check_opening(p, "circular", 0.09, 0.0, 0.0)
    check_angles(p.vertical_angles, 19, 0.0, 90.0, {6: 30.0})
    check_angles(p.horizontal_angles, 1, 0.0, 0.0)
    check_candela(p, (1, 19), {
        (0, 0): 270.9 * 2.35,
        (0, 1): 258.0 * 2.35,
        (0, 6): 402.9 * 2.35,
        (0, 7): 109.6 * 2.35,
        (0, 12): 1.063 * 2.35,
        (0, 15): 0.03262 * 2.35,
        (0, 16): 0.0,
    })


# IESNA91 with commas as separators, [MORE] continuation lines, feet (opening x 0.3048) and a
# quadrant (0-90) of horizontal angles; the ballast-lamp factor (1 here) is recorded and applied.
def test_1991_commas_feet_quadrant() -> None:
    p = read("Autodesk__arnold-usd/testsuite__test_0075__data__12.IES")
    assert p.version == "LM-63-1991"
    assert p.sha256 == "10d81348e4784a12b637206243108fbc85717b567fec8a11d7e7bdceb49bf97c"
    assert p.keywords == (
        ("TEST", "NO. 12296"),
        ("MANUFAC", "LITHONIA - ESG MODEL HQM LAMPHEAD"),
        ("LUMCAT", "ELA CDS N0606"),
        ("LUMINAIRE", "SPECULAR REFLECTOR WITH TRANSLUCENT PLASTIC LENS"),
        ("LAMP", "ONE GE#939 INCANDESCENT WEDGE MINIATURE LAMP.. LUMEN RATING = 68 LMS.\n"
                 "6 VOLTS DC OPERATING AT .9 AMPS AND 5.4 WATTS"),
        ("OTHER", "LITHONIA- ESG LIGHTING\nDECATUR, GA"),
        ("OTHER", "Version: 4/1/97 - 12:00:00"),
    )
    assert p.keyword("other") == "LITHONIA- ESG LIGHTING\nDECATUR, GA"
    assert p.labels == ()
    assert p.lamp_count == 1
    assert p.lumens_per_lamp == approx(68.0)
    assert p.input_watts == approx(5.4)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=1.0, future=None,
                      generation=None, flux_scale=1.0, scale=1.0)
    assert p.units is LengthUnit.FEET
    check_opening(p, "rectangular", 0.100584, 0.100584, 0.0)  # 0.33 ft
    check_angles(p.vertical_angles, 37, 0.0, 90.0, {1: 2.5, 15: 37.5, 16: 40.0, 31: 77.5})
    assert list(p.horizontal_angles) == approx([0.0, 22.5, 45.0, 67.5, 90.0])
    assert p.symmetry is Symmetry.QUADRANT
    check_candela(p, (5, 37), {
        (0, 0): 166.0, (0, 1): 160.0, (0, 4): 53.0, (0, 9): 11.0, (0, 20): 4.0,
        (0, 27): 2.0, (0, 29): 1.0, (0, 33): 1.0, (0, 34): 0.0,
        (1, 1): 158.0, (1, 3): 89.0, (1, 4): 59.0,
        (2, 1): 153.0, (3, 1): 148.0,
        (4, 0): 166.0, (4, 1): 142.0, (4, 2): 108.0, (4, 5): 32.0, (4, 10): 7.0,
        (4, 32): 1.0, (4, 33): 0.0, (4, 36): 0.0,
    })


# IESNA91, CRLF, type B with lateral angles -90..90 (no symmetry), feet, a point opening and
# 0 rated lumens (not -1: relative photometry with 0 lm, kept as 0).
def test_1991_type_b_crlf() -> None:
    p = read("NVIDIA__MDL-SDK/src__io__scene__mdl_elements__resources__test.ies")
    assert p.version == "LM-63-1991"
    assert p.photometric_type is PhotometricType.B
    assert p.keywords == ()
    assert p.labels == ()
    assert p.lamp_count == 1
    assert p.lumens_per_lamp == approx(0.0)
    assert p.input_watts == approx(0.0)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=1.0, future=None,
                      generation=None, flux_scale=1.0, scale=1.0)
    assert p.units is LengthUnit.FEET
    check_opening(p, "point", 0.0, 0.0, 0.0)
    assert list(p.vertical_angles) == approx([-90.0, 90.0])
    assert list(p.horizontal_angles) == approx([-90.0, -45.0, 0.0, 45.0, 90.0])
    assert p.symmetry is Symmetry.NONE
    check_table(p, [[0.1, 0.2], [0.3, 0.4], [0.5, 0.6], [0.7, 0.8], [0.9, 1.0]])


# IESNA91-era header written as "IESNA95" (LM-63-1995), a label line among the keywords,
# two lamps, feet with luminous sides, vertical angles 0..180 and a quadrant of planes.
def test_1995_iesna95_label_line_full_sphere() -> None:
    p = read("LBNL-ETA__Radiance/HIST_bcffc2b5__src__cv__mgflib__examp1.ies")
    assert p.version == "LM-63-1995"
    assert p.labels == ('SCCSid "@(#)examp1.ies 1.2 4/27/95 LBL"',)
    assert "label-line" in codes(p)
    assert [k for k, _ in p.keywords] == [
        "TEST", "MANUFAC", "LUMCAT", "DATE", "FIXT", "OPTC", "LUMINOUSGEOMETRY", "LAMP", "BALL",
        "PROJECT", "ALGN", "WATT",
    ]
    assert p.lamp_count == 2
    assert p.lumens_per_lamp == approx(2900.0)
    assert p.rated_lumens == approx(5800.0)
    assert p.input_watts == approx(63.7)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=1.0,
                      generation=None, flux_scale=1.0, scale=1.0)
    assert p.units is LengthUnit.FEET
    check_opening(p, "rectangular-with-sides", 0.25908, 1.231392, 0.0890016)
    check_angles(p.vertical_angles, 73, 0.0, 180.0, {1: 2.5, 36: 90.0, 37: 92.5})
    assert list(p.horizontal_angles) == approx([0.0, 22.5, 45.0, 67.5, 90.0])
    assert p.symmetry is Symmetry.QUADRANT
    check_candela(p, (5, 73), {
        (0, 0): 778.4, (0, 13): 600.0, (0, 22): 4.1, (0, 23): 0.0, (0, 37): 3.6,
        (0, 70): 798.7, (0, 72): 801.4,
        (1, 1): 778.7,
        (4, 10): 1065.2, (4, 25): 11.4, (4, 37): 66.5, (4, 72): 801.4,
    })


# Keyword values keep the blanks that align them after the bracket ("[TEST]     2100101;",
# "[LAMP]    9600 lm,68 W"); by hand the value is the text after the bracket, stripped.
def test_keyword_values_are_stripped() -> None:
    p = read("LBNL-ETA__Radiance/HIST_bcffc2b5__src__cv__mgflib__examp1.ies")
    assert p.keyword("TEST") == "2100101;"
    assert p.keyword("MANUFAC") == "Ledalite Architectural Products  604-888-6811"
    assert p.keyword("WATT") == "63.7"
    q = read("gkjohnson__3d-demo-data/ies__02a7562c650498ebb301153dbbf59207.ies")
    assert q.keyword("LAMP") == "9600 lm,68 W"


# IESNA:LM-63-1995, CRLF, absolute photometry (lumens -1) with a candela multiplier of 1.5;
# the 12th number is "future use" (recorded, not applied). Negative width alone: a round opening.
def test_1995_crlf_absolute_with_multiplier() -> None:
    p = read("dlippok__photometric-viewer/"
             "tests__data__photometrics__ies95__absolute_photometry_with_multiplier.ies")
    assert p.version == "LM-63-1995"
    assert p.keyword("LUMINAIRE") == (
        "Dummy IES file.\n"
        "Can be used for example for testing the software, create screenshots, etc.\n"
        "Licensed under MIT License")
    assert [k for k, _ in p.keywords] == [
        "TEST", "TESTLAB", "MANUFAC", "LUMCAT", "LUMINAIRE", "DATE", "LAMPCAT", "LAMP", "BALLAST",
    ]
    assert p.keyword("TESTLAB") == "ACME Photometrics"
    assert p.keyword("DATE") == "2023-05-01"
    assert p.lamp_count == 1
    assert p.lumens_per_lamp is None
    assert p.absolute_photometry
    assert p.input_watts == approx(15.0)
    check_multipliers(p, candela=1.5, ballast=1.0, ballast_lamp=None, future=1.0,
                      generation=None, flux_scale=1.0, scale=1.5)
    assert p.units is LengthUnit.METERS
    check_opening(p, "circular", 0.12, 0.0, 0.0)
    check_angles(p.vertical_angles, 37, 0.0, 90.0, {18: 45.0, 19: 47.5})
    check_angles(p.horizontal_angles, 1, 0.0, 0.0)
    assert p.symmetry is Symmetry.ROTATIONAL
    check_candela(p, (1, 37), {
        (0, 0): 2200.0 * 1.5, (0, 4): 1328.4 * 1.5, (0, 18): 40.1 * 1.5, (0, 19): 20.0 * 1.5,
        (0, 29): 1.2 * 1.5, (0, 30): 0.0, (0, 35): 1.0 * 1.5, (0, 36): 0.0,
    })


# LM-63-1995 in feet: the luminous opening 0.12 x 0.34 x 0.56 ft is converted to metres.
def test_1995_imperial_units() -> None:
    p = read("dlippok__photometric-viewer/tests__data__photometrics__ies95__imperial_units.ies")
    assert p.version == "LM-63-1995"
    assert p.units is LengthUnit.FEET
    check_opening(p, "rectangular-with-sides", 0.036576, 0.103632, 0.170688)
    assert p.lumens_per_lamp is None
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=1.0,
                      generation=None, flux_scale=1.0, scale=1.0)
    check_candela(p, (1, 37), {(0, 0): 2200.0, (0, 1): 2000.2, (0, 35): 1.0})


# LM-63-1995 "sphere" opening written -0.12 0 -0.12: by LM-63-2019 table 1 (-w, 0, -h) with
# w = h is a vertical circle facing the photometric horizontal.
def test_1995_non_rectangular_opening() -> None:
    p = read("dlippok__photometric-viewer/tests__data__photometrics__ies95__sphere_opening.ies")
    assert p.units is LengthUnit.METERS
    check_opening(p, "vertical-circle-facing-length", 0.12, 0.0, 0.12)
    check_candela(p, (1, 37), {(0, 0): 2200.0, (0, 9): 501.2})


# IESNA: with no year (LM-63-unknown): the 12th number is read as "future use", not applied;
# exponent notation with four-digit exponents (1.02450925881286E+0002).
def test_bare_iesna_version() -> None:
    p = read("BitReign__IES-Light-Profiles/IES__1.ies")
    assert p.version == "LM-63-unknown"
    assert p.sha256 == "5af71adf47120f216373a4713bccecc3419267992030d556c8952dc6d96046c4"
    assert "bare-version" in codes(p)
    assert p.keywords == ()
    assert p.labels == ()
    assert p.lamp_count == 1
    assert p.lumens_per_lamp == approx(853.0)
    assert p.input_watts == approx(75.0)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=1.0,
                      generation=None, flux_scale=1.0, scale=1.0)
    check_opening(p, "circular", 0.09, 0.0, 0.0)
    check_angles(p.vertical_angles, 91, 0.0, 90.0, {1: 1.0, 45: 45.0})
    check_angles(p.horizontal_angles, 1, 0.0, 0.0)
    check_candela(p, (1, 91), {
        (0, 0): 1.02235765023072,
        (0, 14): 26.7442323188518,
        (0, 39): 102.450925881286,
        (0, 90): 1.00035821509968,
    })


# IESNA:LM-63-2002, CRLF, feet, 73 horizontal angles 0..180 (bilateral), 21 keywords with one
# [MORE] and vendor "_" keywords.
def test_2002_crlf_bilateral_0_180() -> None:
    p = read("LuxCoreRender__LuxCore/pyunittests__resources__ies__ASA_15M_R2.ies")
    assert p.version == "LM-63-2002"
    assert len(p.keywords) == 21
    assert p.keywords[0] == ("TEST", "LTL16760")
    assert p.keywords[-1] == (
        "_FIXTURE_TYPE",
        'ASA WITH 150W MH PHILIPS CDM150/U/PS 4K ALTO LAMP. R2, SOCKET POS 2 WITH 2" SOCKET '
        "SPACER.")
    assert p.keyword("LAMP") == (
        "ONE 150-WATT CLEAR ED23.5 CERAMIC METAL HALIDE PULSE START, HORIZONTAL\nPOS.")
    assert p.keyword("_LAMPPOSITION") == "0 , 0"
    assert p.keyword("ISSUEDATE") == "5/12/2009"
    assert p.lamp_count == 1
    assert p.lumens_per_lamp == approx(13000.0)
    assert p.input_watts == approx(185.0)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=1.0,
                      generation=None, flux_scale=1.0, scale=1.0)
    assert p.units is LengthUnit.FEET
    check_opening(p, "rectangular", 0.377952, 0.377952, 0.0)  # 1.24 ft
    check_angles(p.vertical_angles, 37, 0.0, 90.0, {13: 32.5})
    check_angles(p.horizontal_angles, 73, 0.0, 180.0, {1: 2.5, 36: 90.0, 37: 92.5, 72: 180.0})
    assert p.symmetry is Symmetry.BILATERAL_0_180
    check_candela(p, (73, 37), {
        (0, 0): 1666.0, (0, 21): 2735.0, (0, 30): 47.0, (0, 31): 35.0, (0, 36): 0.0,
        (1, 1): 1861.0,
        (71, 1): 1559.0,
        (72, 0): 1666.0, (72, 1): 1548.0, (72, 22): 1464.0, (72, 25): 873.0, (72, 35): 3.0,
    })


# IESNA: LM-63-2002 (blank after the colon), TILT=INCLUDE with 13 angles 0..180, keyword
# values with trailing blanks, feet.
def test_2002_tilt_include_feet() -> None:
    p = read("sammorrell__lidrs/src__io__ies__iesna2002_example_typec.ies")
    assert p.version == "LM-63-2002"
    assert len(p.keywords) == 16
    assert p.keyword("TEST") == "ABC1234"
    assert p.keyword("OTHER") == (
        "This luminaire is useful as an indirect flood\n"
        "and to reduce light pollution in down light applications.")
    assert p.keyword("_PRICE") == "Make us an offer"
    assert p.tilt is not None
    assert p.tilt.source == "include"
    assert p.tilt.geometry == 1
    assert list(p.tilt.angles) == approx(
        [0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0, 105.0, 120.0, 135.0, 150.0, 165.0, 180.0])
    assert list(p.tilt.factors) == approx(
        [1.0, 0.95, 0.94, 0.90, 0.88, 0.87, 0.98, 0.87, 0.88, 0.90, 0.94, 0.95, 1.0])
    assert p.lamp_count == 1
    assert p.lumens_per_lamp == approx(50000.0)
    assert p.input_watts == approx(495.0)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=1.0,
                      generation=None, flux_scale=1.0, scale=1.0)
    assert p.units is LengthUnit.FEET
    check_opening(p, "rectangular", 0.1524, 0.18288, 0.0)
    assert list(p.vertical_angles) == approx([0.0, 22.5, 45.0, 67.5, 90.0])
    assert list(p.horizontal_angles) == approx([0.0, 45.0, 90.0])
    assert p.symmetry is Symmetry.QUADRANT
    check_table(p, [
        [100000.0, 50000.0, 25000.0, 10000.0, 5000.0],
        [100000.0, 35000.0, 16000.0, 8000.0, 3000.0],
        [100000.0, 20000.0, 10000.0, 5000.0, 1000.0],
    ])


# IES:LM-63-2019 with TILT=INCLUDE (geometry 1, 7 angles), a keyword that itself contains
# "TILT=INCLUDE", and a file generation type of 1.10000 that is recorded and never multiplied.
def test_2019_tilt_include() -> None:
    p = read("jvbelenky__photompy/IDX_e40bbaae__tests__data__tilt_include_v19.ies")
    assert p.version == "LM-63-2019"
    assert p.sha256 == "3a4406b4533c83374715ccc732d43f6a804bf3ab560bd3e5d0f79db0f2af2799"
    assert len(p.keywords) == 9
    assert p.keyword("FILEGENINFO") == "Synthetic test file for TILT=INCLUDE parsing"
    assert p.keyword("LAMPPOSITION") == "0,0"
    assert p.keyword("ISSUEDATE") == "2025-01-25"
    assert p.tilt is not None
    assert p.tilt.source == "include"
    assert p.tilt.geometry == 1
    assert list(p.tilt.angles) == approx([0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0])
    assert list(p.tilt.factors) == approx([1.0, 0.98, 0.95, 0.90, 0.85, 0.80, 0.75])
    assert p.lamp_count == 1
    assert p.lumens_per_lamp is None
    assert p.input_watts == approx(400.0)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=None,
                      generation=1.1, flux_scale=1.0, scale=1.0)
    assert p.units is LengthUnit.METERS
    check_opening(p, "rectangular", 0.5, 0.6, 0.0)
    assert list(p.vertical_angles) == approx([0.0, 22.5, 45.0, 67.5, 90.0])
    assert list(p.horizontal_angles) == approx([0.0, 45.0, 90.0])
    assert p.symmetry is Symmetry.QUADRANT
    check_table(p, [
        [10000.0, 8000.0, 5000.0, 2000.0, 500.0],
        [10000.0, 7500.0, 4500.0, 1800.0, 400.0],
        [10000.0, 7000.0, 4000.0, 1500.0, 300.0],
    ])


# IES:LM-63-2019, TILT=INCLUDE with geometry 3 (angles up to 120), file generation type 1.10100
# (not multiplied), an opening with luminous sides.
def test_2019_tilt_geometry_3_generation_type() -> None:
    p = read("jvbelenky__photompy/IDX_e40bbaae__tests__data__tilt_include_geometry3.ies")
    assert p.version == "LM-63-2019"
    assert p.tilt is not None
    assert p.tilt.geometry == 3
    assert list(p.tilt.angles) == approx([0.0, 30.0, 60.0, 90.0, 120.0])
    assert list(p.tilt.factors) == approx([1.0, 0.92, 0.78, 0.65, 0.55])
    assert p.input_watts == approx(1000.0)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=None,
                      generation=1.101, flux_scale=1.0, scale=1.0)
    check_opening(p, "rectangular-with-sides", 0.8, 1.0, 0.2)
    check_table(p, [
        [50000.0, 45000.0, 35000.0, 20000.0, 5000.0],
        [50000.0, 44000.0, 34000.0, 19000.0, 4500.0],
        [50000.0, 43000.0, 33000.0, 18000.0, 4000.0],
    ])


# IES:LM-63-2019 type A, lateral angles 0..90 (LATERAL symmetry), feet.
def test_2019_type_a_lateral() -> None:
    p = read("jvbelenky__photompy/IDX_e40bbaae__tests__data__type_a_symmetric.ies")
    assert p.version == "LM-63-2019"
    assert p.photometric_type is PhotometricType.A
    assert p.keyword("LUMINAIRE") == "Automotive headlight - symmetric"
    assert p.lumens_per_lamp is None
    assert p.input_watts == approx(50.0)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=None,
                      generation=1.00001, flux_scale=1.0, scale=1.0)
    assert p.units is LengthUnit.FEET
    check_opening(p, "rectangular", 0.03048, 0.01524, 0.0)
    assert list(p.vertical_angles) == approx([0.0, 22.5, 45.0, 67.5, 90.0])
    assert list(p.horizontal_angles) == approx([0.0, 22.5, 45.0, 67.5, 90.0])
    assert p.symmetry is Symmetry.LATERAL
    check_table(p, [
        [15000.0, 12000.0, 8000.0, 4000.0, 1000.0],
        [14000.0, 11000.0, 7500.0, 3500.0, 900.0],
        [10000.0, 8000.0, 5000.0, 2500.0, 600.0],
        [6000.0, 5000.0, 3000.0, 1500.0, 400.0],
        [2000.0, 1500.0, 1000.0, 500.0, 150.0],
    ])


# IES:LM-63-2019 type B: vertical angles -90..90 (the first list), lateral angles 0..90.
def test_2019_type_b() -> None:
    p = read("jvbelenky__photompy/IDX_e40bbaae__tests__data__type_b_full.ies")
    assert p.version == "LM-63-2019"
    assert p.photometric_type is PhotometricType.B
    assert p.input_watts == approx(200.0)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=None,
                      generation=1.00001, flux_scale=1.0, scale=1.0)
    assert p.units is LengthUnit.FEET
    check_opening(p, "rectangular", 0.1524, 0.18288, 0.0)
    assert list(p.vertical_angles) == approx([-90.0, -45.0, 0.0, 45.0, 90.0])
    assert list(p.horizontal_angles) == approx([0.0, 22.5, 45.0, 67.5, 90.0])
    assert p.symmetry is Symmetry.LATERAL
    check_table(p, [
        [5000.0, 8000.0, 25000.0, 8000.0, 5000.0],
        [4500.0, 7500.0, 24000.0, 7500.0, 4500.0],
        [3500.0, 6000.0, 20000.0, 6000.0, 3500.0],
        [2500.0, 4500.0, 15000.0, 4500.0, 2500.0],
        [1000.0, 2000.0, 8000.0, 2000.0, 1000.0],
    ])


# LM-63-1995, horizontal angles 90..270 (bilateral about C90-C270), absolute photometry, empty
# keyword values ("[TEST] ").
def test_1995_horizontal_90_270() -> None:
    p = read("gkjohnson__3d-demo-data/ies__02a7562c650498ebb301153dbbf59207.ies")
    assert p.version == "LM-63-1995"
    assert [k for k, _ in p.keywords] == [
        "TEST", "MANUFAC", "LUMCAT", "LUMINAIRE", "LAMPCAT", "LAMP",
    ]
    assert p.keyword("TEST") == ""
    assert p.keyword("LUMCAT") == ""
    assert p.keyword("MANUFAC") == "BEGA\nCopyright LUMCat V"
    assert p.keyword("LUMINAIRE") == "84659K4 (Preliminary)"
    assert p.keyword("LAMPCAT") == "LED  62W"
    assert p.lumens_per_lamp is None
    assert p.input_watts == approx(68.0)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=1.0,
                      generation=None, flux_scale=1.0, scale=1.0)
    check_opening(p, "rectangular", 0.24, 0.27, 0.0)
    check_angles(p.vertical_angles, 37, 0.0, 90.0)
    check_angles(p.horizontal_angles, 37, 90.0, 270.0, {1: 95.0, 18: 180.0, 35: 265.0})
    assert p.symmetry is Symmetry.BILATERAL_90_270
    check_candela(p, (37, 37), {
        (0, 0): 1739.8, (0, 7): 2057.8, (0, 15): 3010.7, (0, 32): 5.1, (0, 34): 0.3,
        (0, 36): 0.0,
        (1, 1): 1748.6, (1, 14): 3028.5,
        (35, 1): 1725.3,
        (36, 1): 1725.1, (36, 8): 1324.7, (36, 20): 90.2, (36, 35): 0.1, (36, 36): 0.2,
    })


# LM-63-1995, CRLF, horizontal angles 0..345 in 15-degree steps with no closing 360 plane.
def test_1995_horizontal_0_345_open() -> None:
    p = read("gkjohnson__3d-demo-data/ies__06b4cfdc8805709e767b5e2e904be8ad.ies")
    assert p.version == "LM-63-1995"
    assert p.keyword("LUMINAIRE") == "50899.2K3"
    assert p.keyword("LAMPCAT") == "LED  11,5W"
    assert p.lumens_per_lamp is None
    assert p.input_watts == approx(14.0)
    check_opening(p, "circular", 0.12, 0.0, 0.0)
    check_angles(p.vertical_angles, 19, 0.0, 90.0, {18: 90.0})
    check_angles(p.horizontal_angles, 24, 0.0, 345.0, {1: 15.0, 12: 180.0, 22: 330.0})
    assert p.symmetry is Symmetry.NONE
    assert "open-360" in codes(p)
    check_candela(p, (24, 19), {
        (0, 0): 2160.3, (0, 8): 284.6, (12, 7): 529.2, (23, 9): 41.6, (23, 17): 1.7,
        (23, 18): 0.0,
    })


# --------------------------------------------------------------------------------------------
# EULUMDAT: cd = cd/klm x (first lamp set's |flux| / 1000) x conversion factor
# --------------------------------------------------------------------------------------------

DLIPPOK_RATIOS = (0.68625, 0.75084, 0.79474, 0.85812, 0.88165, 0.91427, 0.93412, 0.95445,
                  0.95865, 0.96974)


def check_dlippok_header(p: PhotometricProfile, isym: int, mc: int, dc: float) -> None:
    """The header shared by dlippok's synthetic symmetry files (lines 1-42)."""
    assert p.format == "eulumdat"
    assert p.version == "EULUMDAT"
    assert p.photometric_type is PhotometricType.C
    assert p.units is LengthUnit.MILLIMETERS
    assert p.keywords == ()
    assert p.labels == ()
    assert p.tilt is None
    h = p.eulumdat
    assert h is not None
    assert h.company == "ACME Inc."
    assert h.type_indicator == 1
    assert h.symmetry_indicator == isym
    assert h.c_plane_count == mc
    assert h.c_plane_step == approx(dc)
    assert h.gamma_count == 37
    assert h.gamma_step == approx(2.5)
    assert h.report_number == "TESTREP1"
    assert h.luminaire_name == "Dummy LDT file"
    assert h.luminaire_number == "BD0150"
    assert h.file_name == "BD0150.ldt"
    assert h.date_user == "2023-05-01 Photometry"
    assert (h.luminaire_length, h.luminaire_width, h.luminaire_height) == approx(
        (120.0, 0.0, 120.0))
    assert (h.luminous_length, h.luminous_width) == approx((0.0, 0.0))
    assert h.luminous_heights == approx((0.0, 0.0, 0.0, 0.0))
    assert h.downward_flux_fraction == approx(100.0)
    assert h.light_output_ratio == approx(100.0)
    assert h.conversion_factor == approx(1.0)
    assert h.measurement_tilt == approx(0.0)
    assert h.direct_ratios == approx(DLIPPOK_RATIOS)
    check_opening(p, "point", 0.0, 0.0, 0.0)


def check_dlippok_absolute_lamp(p: PhotometricProfile) -> None:
    """One lamp set of -2 lamps (absolute photometry), 1000 lm: flux scale 1."""
    assert p.eulumdat is not None
    assert p.eulumdat.lamp_sets == (LampSet(-2, "LED Module", 1000.0, "3000", "90", 15.0),)
    assert p.lamp_count == 2
    assert p.lumens_per_lamp is None
    assert p.input_watts == approx(15.0)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=None,
                      generation=None, flux_scale=1.0, scale=1.0)


# EULUMDAT Isym 0 (no symmetry, 24 planes 0..345), a linear luminaire (Ityp 2), gamma 0..180,
# one lamp set of 12334 lm: scale 12.334.
def test_eulumdat_isym0() -> None:
    p = read("123VincentB__eulumdat-quickstart/samples__sample_isym0.ldt")
    assert p.version == "EULUMDAT"
    h = p.eulumdat
    assert h is not None
    assert (h.company, h.type_indicator, h.symmetry_indicator) == ("company", 2, 0)
    assert (h.c_plane_count, h.gamma_count) == (24, 37)
    assert (h.c_plane_step, h.gamma_step) == approx((15.0, 5.0))
    assert (h.report_number, h.luminaire_name, h.luminaire_number) == (
        "40555", "sample", "sample")
    assert (h.file_name, h.date_user) == ("sample.ldt", "21.03.2025/TC")
    assert (h.luminaire_length, h.luminaire_width, h.luminaire_height) == approx(
        (1480.0, 65.0, 10.0))
    assert (h.luminous_length, h.luminous_width) == approx((1480.0, 63.0))
    assert h.lamp_sets == (LampSet(1, "LED-Modul", 12334.0, "0", "0", 66.8),)
    assert h.direct_ratios == approx((0.0,) * 10)
    check_angles(h.c_angles, 24, 0.0, 345.0, {1: 15.0})
    assert p.lamp_count == 1
    assert p.lumens_per_lamp == approx(12334.0)
    assert p.input_watts == approx(66.8)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=None,
                      generation=None, flux_scale=12.334, scale=12.334)
    check_opening(p, "rectangular", 0.063, 1.48, 0.0)   # width 63 mm, length 1480 mm
    check_angles(p.vertical_angles, 37, 0.0, 180.0, {1: 5.0, 18: 90.0})
    check_angles(p.horizontal_angles, 24, 0.0, 345.0, {12: 180.0})
    assert p.symmetry is Symmetry.NONE
    check_candela(p, (24, 37), {
        (0, 0): 1461.5 * 12.334, (0, 1): 1458.8 * 12.334, (0, 18): 0.02 * 12.334,
        (0, 36): 0.0,
        (1, 18): 0.03 * 12.334,
        (12, 1): 1262.4 * 12.334, (12, 2): 909.95 * 12.334,
        (23, 1): 1457.1 * 12.334, (23, 15): 7.96 * 12.334, (23, 36): 0.0,
    })


# EULUMDAT Isym 1 (one plane stored, 24 C angles listed), round luminous area (width 0) with
# luminous heights of 59 mm: a vertical cylinder 0.53 m across, 0.059 m high.
def test_eulumdat_isym1_round_area() -> None:
    p = read("123VincentB__eulumdat-plot/data__input__sample_05_isym1.ldt")
    h = p.eulumdat
    assert h is not None
    assert (h.type_indicator, h.symmetry_indicator, h.c_plane_count, h.gamma_count) == (
        2, 1, 24, 37)
    assert (h.report_number, h.luminaire_name, h.file_name, h.date_user) == (
        "39566", "sample_05", "sample_05.ldt", "01.11.2025/WI")
    assert (h.luminaire_length, h.luminaire_width, h.luminaire_height) == approx(
        (530.0, 0.0, 90.0))
    assert h.luminous_heights == approx((59.0, 59.0, 59.0, 59.0))
    assert h.downward_flux_fraction == approx(89.3)
    assert h.light_output_ratio == approx(100.0)
    assert h.lamp_sets == (LampSet(1, "LED-Modul", 4828.0, "0", "0", 30.7),)
    check_angles(h.c_angles, 24, 0.0, 345.0)
    assert p.lumens_per_lamp == approx(4828.0)
    assert p.input_watts == approx(30.7)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=None,
                      generation=None, flux_scale=4.828, scale=4.828)
    check_opening(p, "vertical-cylinder", 0.53, 0.53, 0.059)
    check_angles(p.vertical_angles, 37, 0.0, 180.0)
    assert list(p.horizontal_angles) == approx([0.0])
    assert p.symmetry is Symmetry.ROTATIONAL
    check_candela(p, (1, 37), {
        (0, 0): 382.73 * 4.828, (0, 3): 397.419167 * 4.828, (0, 18): 18.708333 * 4.828,
        (0, 35): 7.601667 * 4.828, (0, 36): 8.23 * 4.828,
    })


# EULUMDAT Isym 2 (C0..C180 stored, 19 planes), absolute photometry (lamp count -2).
def test_eulumdat_isym2_absolute() -> None:
    p = read("dlippok__photometric-viewer/tests__data__photometrics__ldt__symmetry_to_c0c180.ldt")
    check_dlippok_header(p, isym=2, mc=36, dc=10.0)
    check_dlippok_absolute_lamp(p)
    check_angles(p.vertical_angles, 37, 0.0, 90.0, {1: 2.5})
    check_angles(p.horizontal_angles, 19, 0.0, 180.0, {1: 10.0, 9: 90.0})
    assert p.symmetry is Symmetry.BILATERAL_0_180
    check_candela(p, (19, 37), {
        (0, 0): 2200.0, (0, 1): 2001.2, (0, 36): 36.0,
        (1, 0): 2237.0, (1, 1): 2038.2,
        (9, 0): 2533.0, (9, 1): 2334.2,
        (18, 0): 2866.0, (18, 36): 702.0,
    })


# EULUMDAT Isym 3: stored C270 -> C0 -> C90 (19 planes), mirrored onto C90..C270; the row of
# C = 180 - c_file is the file's plane c_file (row r is the (18 - r)-th stored plane).
def test_eulumdat_isym3_mirrored() -> None:
    p = read("dlippok__photometric-viewer/tests__data__photometrics__ldt__symmetry_to_c90c270.ldt")
    assert p.sha256 == "04e07fbe8b5f9f42946103750af996b1e97287863a6b2258f9f0a6c45a04b787"
    check_dlippok_header(p, isym=3, mc=36, dc=10.0)
    check_dlippok_absolute_lamp(p)
    check_angles(p.eulumdat.c_angles, 36, 0.0, 350.0, {27: 270.0})
    check_angles(p.vertical_angles, 37, 0.0, 90.0)
    check_angles(p.horizontal_angles, 19, 90.0, 270.0, {1: 100.0, 9: 180.0, 10: 190.0})
    assert p.symmetry is Symmetry.BILATERAL_90_270
    check_candela(p, (19, 37), {
        # row 0 (C90) = the file's C90 plane, the last stored (lines 782..818)
        (0, 0): 2866.0, (0, 1): 2667.2, (0, 36): 702.0,
        # row 1 (C100) = the file's C80 plane
        (1, 2): 2581.0,
        # row 9 (C180) = the file's C0 plane (lines 449..485)
        (9, 0): 2533.0, (9, 4): 1665.4, (9, 36): 369.0,
        # row 18 (C270) = the file's C270 plane, the first stored (lines 116..152)
        (18, 0): 2200.0, (18, 4): 1332.4, (18, 36): 36.0,
    })


# EULUMDAT Isym 4 (C0..C90 stored, 10 planes of 36).
def test_eulumdat_isym4_quadrant() -> None:
    p = read("dlippok__photometric-viewer/"
             "tests__data__photometrics__ldt__symmetry_to_c0c90c180c270.ldt")
    check_dlippok_header(p, isym=4, mc=36, dc=10.0)
    check_dlippok_absolute_lamp(p)
    check_angles(p.horizontal_angles, 10, 0.0, 90.0, {1: 10.0})
    assert p.symmetry is Symmetry.QUADRANT
    check_candela(p, (10, 37), {
        (0, 0): 2200.0, (0, 1): 2001.2, (0, 4): 1332.4, (0, 36): 36.0,
        (1, 0): 2237.0, (1, 2): 1989.0,
        (9, 0): 2533.0, (9, 3): 2036.1, (9, 36): 369.0,
    })


# EULUMDAT with three lamp sets: only the first (1 lamp, 500 lm) scales the intensities; the
# others are alternative equipment, recorded and never summed.
def test_eulumdat_several_lamp_sets() -> None:
    p = read("dlippok__photometric-viewer/tests__data__photometrics__ldt__multiple_lamp_sets.ldt")
    h = p.eulumdat
    assert h is not None
    assert (h.symmetry_indicator, h.c_plane_count, h.gamma_count) == (1, 1, 37)
    assert h.c_plane_step == approx(0.0)
    assert h.lamp_sets == (
        LampSet(1, "Single Lamp", 500.0, "3000", "100", 15.0),
        LampSet(2, "Double Lamp", 1200.0, "3000", "100", 30.0),
        LampSet(1, "Single Alternative Lamp", 500.0, "5000", "90", 15.0),
    )
    assert h.direct_ratios == approx(DLIPPOK_RATIOS)
    assert list(h.c_angles) == approx([0.0])
    assert p.lamp_count == 1
    assert p.lumens_per_lamp == approx(500.0)
    assert p.input_watts == approx(15.0)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=None,
                      generation=None, flux_scale=0.5, scale=0.5)
    check_angles(p.vertical_angles, 37, 0.0, 90.0)
    assert list(p.horizontal_angles) == approx([0.0])
    assert p.symmetry is Symmetry.ROTATIONAL
    check_candela(p, (1, 37), {
        (0, 0): 2200.0 * 0.5, (0, 4): 1328.4 * 0.5, (0, 35): 1.0 * 0.5, (0, 36): 0.0,
    })


# EULUMDAT with decimal commas (Dg "2,5", every angle and intensity "55,50"), Isym 0 with 72
# planes, an empty file-name line, luminous heights (20, 20, 0, 20) mm.
def test_eulumdat_decimal_commas() -> None:
    p = read("lopz82__pyldt/tests__data__ldt__0__42932567.ldt")
    h = p.eulumdat
    assert h is not None
    assert h.company == "Safe-Wand-EB-2xR-Optik-190lm"
    assert (h.type_indicator, h.symmetry_indicator, h.c_plane_count, h.gamma_count) == (
        3, 0, 72, 37)
    assert (h.c_plane_step, h.gamma_step) == approx((5.0, 2.5))
    assert h.report_number == "2015-11-26"
    assert h.luminaire_name == "RESCLITE PROtect MSW ESCW E8T-H WH IP65"
    assert h.luminaire_number == "42932567 (STD - Standard)"
    assert h.file_name == ""
    assert h.date_user == "2015-11-26/IL"
    assert (h.luminaire_length, h.luminaire_width, h.luminaire_height) == approx(
        (190.0, 190.0, 115.0))
    assert (h.luminous_length, h.luminous_width) == approx((20.0, 1.0))
    assert h.luminous_heights == approx((20.0, 20.0, 0.0, 20.0))
    assert h.lamp_sets == (LampSet(1, "LED-ZRESC183ExT-H  8W", 183.0, "6500", "2A", 8.0),)
    check_angles(h.c_angles, 72, 0.0, 355.0, {1: 5.0})
    assert p.lumens_per_lamp == approx(183.0)
    assert p.input_watts == approx(8.0)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=None,
                      generation=None, flux_scale=0.183, scale=0.183)
    check_opening(p, "rectangular-with-sides", 0.001, 0.02, 0.015)  # width 1, length 20 mm
    check_angles(p.vertical_angles, 37, 0.0, 90.0, {1: 2.5, 36: 90.0})
    check_angles(p.horizontal_angles, 72, 0.0, 355.0, {36: 180.0})
    assert p.symmetry is Symmetry.NONE
    check_candela(p, (72, 37), {
        (0, 0): 55.50 * 0.183, (0, 1): 54.58 * 0.183, (0, 4): 53.65 * 0.183,
        (0, 35): 7.40 * 0.183, (0, 36): 4.62 * 0.183,
        (1, 0): 55.50 * 0.183,
        (36, 1): 54.58 * 0.183,
        (70, 36): 2.78 * 0.183,
        (71, 11): 53.65 * 0.183, (71, 36): 3.70 * 0.183,
    })


# EULUMDAT with a UTF-8 byte-order mark, absolute photometry (lamp count -1, the flux 611.90 lm
# is the luminaire's), round luminous area 76 mm.
def test_eulumdat_bom_absolute() -> None:
    p = read("123VincentB__eulumdat-py/tests__samples__sample5.ldt")
    assert p.sha256 == "588a968bfde669d1b1d735a856535f15671c5f6d778988eec405f66b5c1e660a"
    assert "bom" in codes(p)
    h = p.eulumdat
    assert h is not None
    assert h.company == "ERCO GmbH"
    assert (h.type_indicator, h.symmetry_indicator, h.c_plane_count, h.gamma_count) == (
        1, 1, 1, 91)
    assert (h.c_plane_step, h.gamma_step) == approx((0.0, 1.0))
    assert h.report_number == "ilumetrix_iku_rd19144_22000039-15_a_ip65a.ldt"
    assert h.luminaire_name == "Iku Surface-mounted downlight"
    assert h.luminaire_number == "B0000178_V01"
    assert h.file_name == '"B000017800_01_L1_M1.ldt"'
    assert h.date_user == "11.04.2025"
    assert (h.luminaire_length, h.luminaire_width, h.luminaire_height) == approx(
        (128.0, 0.0, 200.0))
    assert (h.luminous_length, h.luminous_width) == approx((76.0, 0.0))
    assert h.lamp_sets == (LampSet(-1, "LED 4.8W neutral white", 611.9, "4000", "82", 6.9),)
    assert h.direct_ratios == approx((0.47, 0.57, 0.64, 0.74, 0.78, 0.83, 0.88, 0.90, 0.92,
                                      0.93))
    assert p.lamp_count == 1
    assert p.lumens_per_lamp is None
    assert p.input_watts == approx(6.9)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=None,
                      generation=None, flux_scale=0.6119, scale=0.6119)
    check_opening(p, "circular", 0.076, 0.076, 0.0)
    check_angles(p.vertical_angles, 91, 0.0, 90.0, {60: 60.0})
    assert list(p.horizontal_angles) == approx([0.0])
    check_candela(p, (1, 91), {
        (0, 0): 762.34 * 0.6119, (0, 8): 770.29 * 0.6119, (0, 60): 9.86 * 0.6119,
        (0, 88): 0.0, (0, 90): 0.0,
    })


# EULUMDAT uplight only: gamma 90..180 in 2-degree steps (46 values), 5 lm (scale 0.005),
# round luminous area 14 mm without heights, DFF 0.
def test_eulumdat_uplight_only() -> None:
    p = read("lopz82__pyldt/tests__data__ldt__1__60813212.ldt")
    h = p.eulumdat
    assert h is not None
    assert h.company == "Zumtobel Lighting"
    assert (h.type_indicator, h.symmetry_indicator, h.c_plane_count, h.gamma_count) == (
        3, 1, 72, 46)
    assert (h.c_plane_step, h.gamma_step) == approx((5.0, 2.0))
    assert h.luminaire_name == "LEDOS3 S D30 1/0,6W FO LED860 24V 3M OP"
    assert h.date_user == "22.04.2011"
    assert h.downward_flux_fraction == approx(0.0)
    assert h.light_output_ratio == approx(100.0)
    assert h.lamp_sets == (LampSet(1, "LED_LedosS_5  1W", 5.0, "6000", "75", 0.5),)
    check_angles(h.c_angles, 72, 0.0, 355.0)
    assert p.lumens_per_lamp == approx(5.0)
    assert p.input_watts == approx(0.5)
    check_multipliers(p, candela=1.0, ballast=1.0, ballast_lamp=None, future=None,
                      generation=None, flux_scale=0.005, scale=0.005)
    check_opening(p, "circular", 0.014, 0.014, 0.0)
    check_angles(p.vertical_angles, 46, 90.0, 180.0, {1: 92.0, 10: 110.0})
    assert list(p.horizontal_angles) == approx([0.0])
    assert p.symmetry is Symmetry.ROTATIONAL
    check_candela(p, (1, 46), {
        (0, 0): 2.5461 * 0.005, (0, 10): 78.328 * 0.005, (0, 44): 500.38 * 0.005,
        (0, 45): 501.41 * 0.005,
    })
