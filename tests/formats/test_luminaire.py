"""The luminaire metadata every reader fills (usdies.luminaire.Luminaire), the same fields
whatever the format, and what reads it: the declared fluxes, the claims, ``usdies inspect``,
the diagrams' name, the writers. Nothing outside usdies/formats reads a format's own record
(``profile.eulumdat``)."""

from __future__ import annotations

import ast
import dataclasses
import inspect
from pathlib import Path

import pytest
from ies_text import ies_text, ldt_text

import usdies
from usdies import Colour, Emitter, LampSet, Luminaire
from usdies.claims import check_claims

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "stages" / "profiles"


def read(text: str, fmt: str) -> usdies.PhotometricProfile:
    return usdies.read_profile(text.encode(), format=fmt)


def test_ies_fills_its_keywords_lamp_count_and_lumens() -> None:
    p = read(ies_text(keywords=["[TEST] T1", "[MANUFAC] ACME", "[LUMCAT] DL-1",
                                "[LUMINAIRE] Downlight", "[MORE] second line", "[LAMP] LED",
                                "[LUMINAIRE] repeated: the first counts"],
                      lamps=2, lumens=1500, watts=31.5), "ies")
    assert p.luminaire == Luminaire(
        name="Downlight\nsecond line", manufacturer="ACME", catalogue_number="DL-1",
        lamp_sets=(LampSet(2, "LED", 3000.0, "", "", 31.5, 1500.0),), lamp_flux=3000.0)
    assert usdies.lamp_flux(p) == 3000.0 and usdies.luminaire_flux(p) is None


def test_ies_without_keywords_or_lumens_leaves_them_unknown() -> None:
    p = read(ies_text(keywords=["[MANUFAC]", "[LAMP]"], lumens=-1), "ies")   # absolute
    assert p.luminaire == Luminaire(lamp_sets=(LampSet(1, "", None, "", "", 10.0),))
    assert p.absolute_photometry and usdies.lamp_flux(p) is None


def test_eulumdat_fills_its_names_every_lamp_set_and_its_ratios() -> None:
    sets = ((1, "Single", 500.0, "3000", "100", 15.0), (2, "Double", 1200.0, "3000", "100", 30.0))
    p = read(ldt_text(lamp_sets=sets, lor=75.5, values=[1000, 500, 0]), "eulumdat")
    lum = p.luminaire
    assert (lum.name, lum.manufacturer, lum.catalogue_number) == ("Test Luminaire",
                                                                  "ACME Lighting", "LUM-001")
    assert lum.lamp_sets == tuple(LampSet(*s) for s in sets) == p.eulumdat.lamp_sets
    assert (lum.lamp_flux, lum.light_output_ratio, lum.downward_flux_fraction) == (500.0, 75.5,
                                                                                   100.0)
    assert lum.luminaire_flux == 75.5 / 100 * 500.0 == usdies.luminaire_flux(p)
    assert (lum.colour, lum.emitters) == (None, ())
    # absolute photometry (a negative lamp count): no lamp flux, the luminaire's declared
    absolute = read(ldt_text(lamp_sets=((-1, "LED", 2000.0, "", "", 20.0),)), "eulumdat")
    assert absolute.luminaire.lamp_flux is None and usdies.lamp_flux(absolute) is None
    assert absolute.luminaire.luminaire_flux == 80.0 / 100 * 2000.0
    # no lamp set at all: nothing declared
    bare = read(ldt_text(lamp_sets=()), "eulumdat")
    assert bare.luminaire.lamp_sets == () and bare.luminaire.luminaire_flux is None


def test_a_table_profile_takes_its_keywords_or_the_luminaire_it_is_given() -> None:
    p = usdies.make_profile([0, 90], [0], [[10, 5]], lumens_per_lamp=800.0,
                            keywords=(("LUMINAIRE", "Wall washer"),))
    assert p.luminaire.name == "Wall washer" and p.luminaire.lamp_flux == 800.0
    given = Luminaire(name="Given", downward_flux_fraction=12.0)
    q = usdies.make_profile([0, 90], [0], [[10, 5]], keywords=(("LUMINAIRE", "x"),),
                            luminaire=given)
    assert q.luminaire is given
    assert q == usdies.make_profile([0, 90], [0], [[10, 5]])   # metadata: not photometry


def test_type_b_resampled_to_type_c_keeps_the_luminaire() -> None:
    from usdies.photometry import as_type_c

    p = usdies.make_profile([-90, 0, 90], [-90, 0, 90], [[1, 2, 1]] * 3,
                            photometric_type=usdies.PhotometricType.B,
                            luminaire=Luminaire(name="Flood", catalogue_number="F-9"))
    assert as_type_c(p, step=15.0).luminaire == p.luminaire


def test_the_claims_read_the_metadata_whatever_the_format() -> None:
    # a downward fraction declared by any format is checked against the data
    down = usdies.make_profile([0, 90, 180], [0], [[100, 100, 100]],
                               luminaire=Luminaire(downward_flux_fraction=90.0))
    (claim,) = [d for d in check_claims(down) if d.code == "downward-fraction-mismatch"]
    assert claim.message == "the file's downward flux fraction is 90%, the data's 50.0%"
    # a declared luminaire flux without a light output ratio names itself so
    lit = usdies.make_profile([0, 90, 180], [0], [[100, 100, 100]],
                              luminaire=Luminaire(luminaire_flux=100.0))
    (claim,) = [d for d in check_claims(lit) if d.code == "declared-flux-mismatch"]
    assert claim.message.endswith("the 100 lm the file declares (the luminaire's declared "
                                  "flux); beyond 2%")
    # 0 lumens declared for a lamp set as a whole, or per lamp
    ldt = read(ldt_text(lamp_sets=((1, "LED", 0.0, "", "", 1.0),)), "eulumdat")
    ies = read(ies_text(lumens=0), "ies")
    messages = {p.format: [d.message for d in check_claims(p) if d.code == "lamp-flux-zero"]
                for p in (ldt, ies)}
    assert messages == {
        "eulumdat": ["relative photometry with 0 lumens in its first lamp set: the candela "
                     "have nothing to be relative to"],
        "ies": ["relative photometry with 0 lumens (1 lamp(s) x 0 lm): the candela have "
                "nothing to be relative to"]}


def test_inspect_json_adds_the_metadata_to_what_it_said() -> None:
    from usdies.cli.inspect import profile_summary

    p = usdies.read_profile(PROFILES / "office_panel.ldt")
    s = profile_summary(p)
    lum = p.luminaire
    assert (s["luminaire"], s["manufacturer"], s["light_output_ratio_percent"]) == (
        lum.name, lum.manufacturer, lum.light_output_ratio)
    assert s["catalogue_number"] == lum.catalogue_number
    assert s["downward_flux_fraction_percent"] == lum.downward_flux_fraction
    assert s["lamp_sets"] == [{"count": x.count, "type": x.lamp_type, "flux_lm": x.flux,
                               "lumens_per_lamp": None, "colour": x.colour,
                               "colour_rendering": x.colour_rendering, "wattage_w": x.wattage}
                              for x in lum.lamp_sets]
    assert s["colour"] is None and s["emitters"] == []
    opening = usdies.LuminousOpening("circular", 0.1, 0.1, 0.0, (-0.1, -0.1, 0.0))
    rich = usdies.make_profile([0, 90], [0], [[1, 1]], luminaire=Luminaire(
        colour=Colour(correlated_colour_temperature=3000.0, colour_rendering_index=92.0),
        emitters=(Emitter("spot", opening, (0.0, 0.0, -0.01)),)))
    s = profile_summary(rich)
    assert s["colour"]["correlated_colour_temperature"] == 3000.0
    assert s["emitters"][0]["opening"]["shape"] == "circular"
    assert s["emitters"][0]["position"] == (0.0, 0.0, -0.01)


def test_the_metadata_records_are_frozen_and_build_as_dataclasses_do() -> None:
    for cls in (Luminaire, LampSet, Colour, Emitter):
        params = list(inspect.signature(cls).parameters.values())
        fields = dataclasses.fields(cls)
        assert [p.name for p in params] == [f.name for f in fields], cls
        assert cls.__init__.__qualname__ == f"{cls.__qualname__}.__init__"
    lum = Luminaire(name="x")
    with pytest.raises(dataclasses.FrozenInstanceError):
        lum.name = "y"  # type: ignore[misc]
    assert hash(lum) == hash(Luminaire(name="x"))
    assert Luminaire() == usdies.luminaire.NO_LUMINAIRE


def test_nothing_outside_the_formats_reads_a_formats_own_record() -> None:
    """`profile.eulumdat` is EULUMDAT's record, for its reader, writer and round trip; the
    rest of usdies reads `profile.luminaire`."""
    readers = []
    for path in sorted((ROOT / "usdies").rglob("*.py")):
        if "formats" in path.relative_to(ROOT / "usdies").parts:
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        readers += [f"{path.relative_to(ROOT)}:{node.lineno}" for node in ast.walk(tree)
                    if isinstance(node, ast.Attribute) and node.attr == "eulumdat"]
    assert readers == []
