"""IES TM-33 XML (usdies/formats/tm33.py): TM-33-18 (1.0, 1.1) and TM-33-23 read, TM-33-23
written. No permissively licensed TM-33 sample exists, so the files are written here from
the published schema's structure."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

import usdies
from usdies.formats import register_format, unregister_format

BUILTIN = "tm33" in usdies.format_names()   # once usdies.formats imports it by default

from usdies.formats import tm33  # noqa: E402  (registers the format on import)
from usdies.formats.tm33 import read_tm33, sniff_tm33, write_tm33  # noqa: E402

if not BUILTIN:   # not left registered for the other test modules of the session
    unregister_format("tm33")


@pytest.fixture(autouse=True)
def registered() -> Iterator[None]:
    """TM-33 registered for each test here (and taken out again unless built in)."""
    register_format(tm33.FORMAT)
    yield
    if not BUILTIN:
        unregister_format("tm33")


def test_registered_by_its_own_suffix_not_xml() -> None:
    fmt = usdies.FORMATS["tm33"]
    assert fmt.suffixes == (".tm33",) and fmt.write is write_tm33
    assert usdies.format_for_path("a/B.TM33") == "tm33"
    assert usdies.format_for_path("product.xml") is None   # no format steals .xml


GAMMA = np.arange(0.0, 181.0, 5.0)


def cos2(gamma: np.ndarray) -> np.ndarray:
    return np.where(gamma < 90, 1000.0 * np.cos(np.radians(gamma)) ** 2, 0.0)


Cell = Callable[[float, float], float]


def intdata(h: list[float], v: list[float], cd: np.ndarray | None = None,
            f: Cell = lambda h, v: 100.0 + h + v) -> str:
    rows = []
    for i, a in enumerate(h):
        for j, b in enumerate(v):
            value = cd[i, j] if cd is not None else f(a, b)
            rows.append(f'<IntData h="{a:g}" v="{b:g}">{value!r}</IntData>')
    return "\n".join(rows)


def emitter(body: str = "", *, h: tuple[float, ...] = (0.0, 90.0, 180.0, 270.0, 360.0),
            v: tuple[float, ...] = (0.0, 45.0, 90.0), extra: str = "",
            f: Cell = lambda h, v: 100.0 + h + v) -> str:
    return (f"<Emitter>{body}<LuminousData><LuminousIntensity>{extra}"
            f"{intdata(list(h), list(v), f=f)}</LuminousIntensity></LuminousData></Emitter>")


def doc(*emitters: str, root: str = "IESTM33", version: str = "1.0", header: str = "") -> str:
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<{root}>\n<Version>{version}</Version>\n'
            f"<Header>{header}</Header>\n" + "\n".join(emitters) + f"\n</{root}>\n")


def read(tmp_path: Path, text: str, name: str = "lum.tm33",
         strict: bool = False) -> usdies.PhotometricProfile:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return usdies.read_profile(path, strict=strict)


FULL = emitter("""
<ID>LED-1</ID><Description>LED module</Description><Quantity>1</Quantity>
<LuminousFlux>1234.5</LuminousFlux><InputWattage>12.5</InputWattage>
<ColorTemperature><Fixed>3000</Fixed></ColorTemperature><Duv>0.0012</Duv>
<CIE_CRI><Ra>92</Ra><R9>55</R9></CIE_CRI>
<SpectralData><PwrData w="390">0.1</PwrData><PwrData w="380">0.05</PwrData>
<PwrData w="400">0.2</PwrData></SpectralData>
<EmissionAreas><Bottom><Length>0.3</Length><Width>0.1</Width></Bottom></EmissionAreas>
<EmitterCenter><X>0.01</X><Y>-0.02</Y><Z>0.005</Z></EmitterCenter>""")
HEADER = ("<Manufacturer>ACME &amp; Co</Manufacturer><CatalogNumber>DL-1</CatalogNumber>"
          "<Description>Downlight</Description>")


def test_one_emitter_tm33_18_reads_intensity_and_metadata(tmp_path: Path) -> None:
    p = read(tmp_path, doc(FULL, header=HEADER))
    assert p.format == "tm33" and p.version == "TM-33-18 1.0"
    assert p.photometric_type is usdies.PhotometricType.C
    assert p.symmetry is usdies.Symmetry.NONE
    assert list(p.horizontal_angles) == [0, 90, 180, 270, 360]
    assert list(p.vertical_angles) == [0, 45, 90]
    assert p.candela[1, 2] == 100 + 90 + 90          # h=90 (C90), v=90 (gamma)
    assert usdies.intensity_at(p, 90.0, 45.0) == pytest.approx(235.0)
    assert p.lumens_per_lamp is None and p.absolute_photometry
    lum = p.luminaire
    assert (lum.name, lum.manufacturer, lum.catalogue_number) == ("Downlight", "ACME & Co",
                                                                  "DL-1")
    assert lum.luminaire_flux == 1234.5
    (em,) = lum.emitters
    assert em.name == "LED-1" and em.position == (0.01, -0.02, 0.005)
    assert em.lamps is not None and em.lamps.flux == 1234.5 and em.lamps.wattage == 12.5
    assert em.colour == lum.colour
    c = em.colour
    assert c is not None and c.correlated_colour_temperature == 3000
    assert c.colour_rendering_index == 92
    assert c.spectrum == ((380.0, 0.05), (390.0, 0.1), (400.0, 0.2))
    assert em.opening is not None and em.opening.shape == "rectangular"
    assert (em.opening.length, em.opening.width, em.opening.height) == (0.3, 0.1, 0.0)
    assert p.opening == em.opening
    kw = p.keyword_dict()
    assert kw["_TM33_DUV"] == "0.0012" and kw["_TM33_R9"] == "55"
    assert p.input_watts == 12.5 and not p.diagnostics


@pytest.mark.parametrize(("root", "version", "expected"), [
    ("IESTM33", "1.0", "TM-33-18 1.0"), ("IESTM33", "1.1", "TM-33-18 1.1"),
    ("IESTM33-22", "1.1", "TM-33-23 1.1")])
def test_roots_and_versions(tmp_path: Path, root: str, version: str, expected: str) -> None:
    text = doc(emitter(), root=root, version=version)
    assert sniff_tm33(text.encode())
    p = read(tmp_path, text)
    assert p.version == expected and p.candela.shape == (5, 3)


def test_namespaced_root_and_xml_suffix_found_by_content(tmp_path: Path) -> None:
    text = doc(emitter()).replace("<IESTM33>", '<IESTM33 xmlns="http://www.ies.org/tm33">')
    p = read(tmp_path, text, name="lum.xml")   # .xml is claimed by no format: sniffed
    assert p.format == "tm33"
    assert not sniff_tm33(b'<?xml version="1.0"?>\n<GldfProduct><Header/></GldfProduct>')
    assert not sniff_tm33(b"IES:LM-63-2019\n[TEST] x\n")
    assert sniff_tm33(b'\xef\xbb\xbf<?xml version="1.0"?>\n<!-- c -->\n<IESTM33-22>')


def test_multiplier_and_symm(tmp_path: Path) -> None:
    text = doc(emitter(h=(0.0,), extra="<Symm>Rotational</Symm><Multiplier>2.5</Multiplier>"),
               root="IESTM33-22", version="1.1")
    p = read(tmp_path, text)
    assert p.symmetry is usdies.Symmetry.ROTATIONAL
    assert list(p.candela[0]) == [250.0, 362.5, 475.0]
    assert p.multipliers.candela_multiplier == 2.5 and p.multipliers.scale == 2.5
    assert not p.diagnostics
    q = read(tmp_path, doc(emitter(h=(0.0, 90.0), extra="<Symm>Rotational</Symm>")))
    (d,) = q.diagnostics
    assert d.code == "symmetry-mismatch" and "Symm" in d.message
    assert q.symmetry is usdies.Symmetry.QUADRANT
    with pytest.raises(usdies.ParseError, match="strict"):
        read(tmp_path, doc(emitter(h=(0.0, 90.0), extra="<Symm>Rotational</Symm>")),
             strict=True)


def test_several_emitters_on_one_grid_sum(tmp_path: Path) -> None:
    one = emitter("""<ID>up</ID><LuminousFlux>100</LuminousFlux>
        <ColorTemperature><Min>2700</Min><Max>6500</Max></ColorTemperature>
        <EmissionAreas><C0><Length>0.2</Length><Height>0.05</Height></C0></EmissionAreas>
        <EmitterCenter><X>0</X><Y>0</Y><Z>0.1</Z></EmitterCenter>""",
                  f=lambda h, v: 10.0 + v)
    two = emitter("""<ID>down</ID><LuminousFlux>300</LuminousFlux>
        <ColorTemperature>4000</ColorTemperature>
        <EmissionAreas><Bottom><Diameter>0.08</Diameter></Bottom></EmissionAreas>
        <EmitterCenter><X>0.25</X><Y>0</Y><Z>0</Z></EmitterCenter>""",
                  f=lambda h, v: 1000.0 - v)
    p = read(tmp_path, doc(one, two))
    assert np.array_equal(p.candela, np.full((5, 3), 1010.0))
    lum = p.luminaire
    assert [e.name for e in lum.emitters] == ["up", "down"]
    assert [e.lamps.flux for e in lum.emitters if e.lamps] == [100.0, 300.0]
    assert lum.luminaire_flux == 400.0 and lum.colour is None
    up, down = lum.emitters
    assert up.position == (0.0, 0.0, 0.1) and down.position == (0.25, 0.0, 0.0)
    assert up.opening is not None and (up.opening.length, up.opening.height) == (0.2, 0.05)
    assert down.opening is not None and down.opening.shape == "circular"
    assert down.opening.width == 0.08
    assert up.colour is not None and up.colour.correlated_colour_temperature is None
    assert down.colour is not None and down.colour.correlated_colour_temperature == 4000
    kw = p.keyword_dict()
    assert kw["_TM33_CCT_MIN_1"] == "2700" and kw["_TM33_CCT_MAX_1"] == "6500"
    assert p.lamp_count == 2 and not p.diagnostics


def test_several_emitters_on_different_grids_resampled(tmp_path: Path) -> None:
    a = emitter(h=(0.0,), v=(0.0, 30.0, 60.0, 90.0), f=lambda h, v: 100.0 - v)
    b = emitter(h=(0.0, 90.0, 180.0, 270.0, 360.0), v=(0.0, 45.0, 90.0),
                f=lambda h, v: 50.0 + h / 10)
    p = read(tmp_path, doc(a, b))
    (d,) = p.diagnostics
    assert d.code == "emitter-grids-resampled" and d.severity is usdies.Severity.INFO
    assert list(p.vertical_angles) == [0, 30, 45, 60, 90]
    assert list(p.horizontal_angles) == [0, 90, 180, 270, 360]
    pa = read(tmp_path, doc(a), name="a.tm33")
    pb = read(tmp_path, doc(b), name="b.tm33")
    c = np.array([0.0, 45.0, 90.0, 135.0, 180.0, 300.0, 12.0])
    g = np.array([0.0, 10.0, 30.0, 45.0, 60.0, 75.0, 90.0])
    cc, gg = np.meshgrid(c, g)
    # exact on the union grid; elsewhere bilinear of the summed table
    for hh in p.horizontal_angles:
        for vv in p.vertical_angles:
            assert usdies.intensity_at(p, hh, vv) == pytest.approx(
                usdies.intensity_at(pa, hh, vv) + usdies.intensity_at(pb, hh, vv), rel=1e-12)
    assert np.all(np.isfinite(usdies.intensity_at(p, cc, gg)))


RADIANT = """<Emitter><ID>IR</ID><RadiometricData><RadiantIntensity>
<IntData h="0" v="0">1.5</IntData></RadiantIntensity></RadiometricData></Emitter>"""
PHOTON = """<Emitter><ID>PPF</ID><PhotonData><PhotonIntensity>
<IntData h="0" v="0">2.0</IntData></PhotonIntensity></PhotonData></Emitter>"""


@pytest.mark.parametrize(("body", "kind", "unit"), [(RADIANT, "radiant", "W/sr"),
                                                    (PHOTON, "photon", "umol/s/sr")])
def test_radiant_and_photon_only_files_are_refused(tmp_path: Path, body: str, kind: str,
                                                   unit: str) -> None:
    with pytest.raises(usdies.ParseError) as err:
        read(tmp_path, doc(body, root="IESTM33-22", version="1.1"))
    e = err.value
    assert f"holds {kind} data only" in e.message and unit in e.message
    assert "usdies needs luminous intensity" in e.message
    assert e.path is not None and e.path.endswith("lum.tm33") and e.line == 5
    assert e.code == "not-luminous" and "IESTM33-22/Emitter" in e.message


def test_malformed_xml_names_file_and_line(tmp_path: Path) -> None:
    text = doc(emitter()).replace("</Header>", "</Heder>")
    with pytest.raises(usdies.ParseError) as err:
        read(tmp_path, text)
    assert err.value.code == "xml-malformed" and err.value.line == 4
    assert "lum.tm33" in str(err.value) and "mismatched tag" in err.value.message


def test_missing_intdata_names_the_element(tmp_path: Path) -> None:
    text = doc("<Emitter><LuminousData><LuminousIntensity><Multiplier>1</Multiplier>"
               "</LuminousIntensity></LuminousData></Emitter>")
    with pytest.raises(usdies.ParseError) as err:
        read(tmp_path, text)
    e = err.value
    assert e.code == "missing-intdata" and e.line == 5 and "lum.tm33" in str(e)
    assert "IESTM33/Emitter/LuminousData/LuminousIntensity: expected IntData" in e.message


@pytest.mark.parametrize(("change", "code", "words"), [
    (('<IntData h="90" v="45">', '<IntData h="90">'), "missing-attribute", "v="),
    (('<IntData h="90" v="45">235.0', '<IntData h="90" v="45">lots'), "not-a-number",
     "IntData[5]"),
    (('<IntData h="90" v="45">235.0</IntData>', ""), "missing-intdata", "no value at h=90"),
    (("<IESTM33>", '<!DOCTYPE IESTM33 [<!ENTITY a "b">]><IESTM33>'), "xml-doctype",
     "refused"),
    (("<Header>", "<Equipment><GonioType>B</GonioType></Equipment><Header>"),
     "photometric-type", "type B"),
])
def test_bad_files_are_clear_errors(tmp_path: Path, change: tuple[str, str], code: str,
                                    words: str) -> None:
    text = doc(emitter())
    assert change[0] in text
    with pytest.raises(usdies.ParseError) as err:
        read(tmp_path, text.replace(change[0], change[1], 1))
    assert err.value.code == code and words in err.value.message
    assert err.value.path is not None and err.value.line is not None


def test_other_root_is_refused(tmp_path: Path) -> None:
    with pytest.raises(usdies.ParseError, match="expected <IESTM33>"):
        read(tmp_path, "<Other><Emitter/></Other>")


def test_writer_round_trips(tmp_path: Path) -> None:
    p = read(tmp_path, doc(FULL, header=HEADER).replace(
        "<LuminousIntensity>", "<LuminousIntensity><Multiplier>2</Multiplier>"))
    out = tmp_path / "out.tm33"
    usdies.write_profile(p, out)
    q = usdies.read_profile(out)
    assert q.version == "TM-33-23 1.1"
    assert q == p and np.array_equal(q.candela, p.candela)
    assert q.multipliers.scale == 1.0            # folded into the candela
    assert q.luminaire == p.luminaire
    assert q.keyword_dict()["_TM33_DUV"] == "0.0012"
    assert q.keyword_dict()["_TM33_R9"] == "55"


def test_writer_keeps_openings_and_refuses_type_b(tmp_path: Path) -> None:
    for opening, shape in (((-0.1, -0.1, 0.0), "circular"),
                           ((0.2, 0.4, 0.05), "rectangular-with-sides"),
                           ((-0.1, -0.1, 0.3), "vertical-cylinder")):
        p = usdies.make_profile(GAMMA, [0.0], [cos2(GAMMA)], opening=opening)
        write_tm33(p, tmp_path / "o.tm33")
        q = usdies.read_profile(tmp_path / "o.tm33")
        assert q.opening.shape == shape and q.opening == p.opening
    b = usdies.make_profile([-90.0, 0.0, 90.0], [0.0, 90.0], np.ones((2, 3)),
                            photometric_type=usdies.PhotometricType.B)
    with pytest.raises(usdies.WriteError, match="type C"):
        write_tm33(b, tmp_path / "b.tm33")


# -- one analytic distribution through LM-63, EULUMDAT and TM-33 ----------------------------


def exact_bilinear_flux(gamma_deg: np.ndarray, cd: np.ndarray) -> float:
    """2 pi * the integral of the piecewise-linear I(gamma) times sin(gamma), in closed
    form (the bilinear rule's own value for a rotationally symmetric table)."""
    g = np.radians(gamma_deg)
    total = 0.0
    for a, b, fa, fb in zip(g[:-1], g[1:], cd[:-1], cd[1:], strict=True):
        slope = (fb - fa) / (b - a)
        total += fa * (math.cos(a) - math.cos(b)) + slope * (
            -(b - a) * math.cos(b) + math.sin(b) - math.sin(a))
    return 2 * math.pi * total


def directions() -> np.ndarray:
    rng = np.random.default_rng(7)
    d = rng.normal(size=(2000, 3))
    return np.vstack([d, [[0, 0, -1], [1, 0, 0], [0, 1, -1], [-1, -1, -1]]])


@pytest.mark.parametrize("asymmetric", [False, True])
def test_cross_format_equal_intensity_and_flux(tmp_path: Path, asymmetric: bool) -> None:
    if asymmetric:
        c = np.arange(0.0, 361.0, 15.0)
        table = cos2(GAMMA)[None, :] * (1 + 0.5 * np.cos(np.radians(c)))[:, None]
    else:
        c = np.array([0.0])
        table = cos2(GAMMA)[None, :]
    p = usdies.make_profile(GAMMA, c, table)
    usdies.write_ies(p, tmp_path / "a.ies")
    usdies.write_ldt(p, tmp_path / "a.ldt")
    write_tm33(p, tmp_path / "a.tm33")
    read_back = {s: usdies.read_profile(tmp_path / f"a.{s}") for s in ("ies", "ldt", "tm33")}
    assert read_back["tm33"].format == "tm33" and read_back["tm33"] == p
    d = directions()
    want = usdies.intensity(p, d)
    flux = usdies.luminous_flux(p).value
    for q in read_back.values():
        np.testing.assert_allclose(usdies.intensity(q, d), want, rtol=1e-9, atol=1e-9)
        assert usdies.luminous_flux(q).value == pytest.approx(flux, rel=1e-9)
    # the bilinear rule's exact value (the cos C term integrates to 0 round evenly spaced
    # planes), and the analytic lobe 2 pi 1000 / 3 within the rule's error on 5 degrees
    assert flux == pytest.approx(exact_bilinear_flux(GAMMA, cos2(GAMMA)), rel=1e-9)
    assert flux == pytest.approx(2 * math.pi * 1000 / 3, rel=2e-3)
    fine = np.arange(0.0, 180.001, 0.25)
    assert exact_bilinear_flux(fine, cos2(fine)) == pytest.approx(2 * math.pi * 1000 / 3,
                                                                  rel=1e-5)


def test_read_tm33_takes_bytes() -> None:
    p = read_tm33(doc(emitter()).encode())
    assert p.source_path is None and p.candela.shape == (5, 3)
