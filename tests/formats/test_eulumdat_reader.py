"""The EULUMDAT reader on generated files: symmetries, lamp sets, units, errors."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from corpus import corpus_files, require_corpus
from ies_text import ldt_text

import usdies
from usdies import LimitError, ParseError, Severity, Symmetry
from usdies.formats.eulumdat import sniff_eulumdat


def read(text: str, **kw: object) -> usdies.PhotometricProfile:
    return usdies.read_profile(text.encode("latin-1"), format="eulumdat", **kw)  # type: ignore[arg-type]


def test_header_fields_and_cd_per_klm_conversion() -> None:
    p = read(ldt_text(lamp_sets=((2, "T5 28W", 5200.0, "840", "1B", 62.0),), conversion=1.0,
                      values=[100, 50, 0]))
    e = p.eulumdat
    assert e is not None
    assert (e.company, e.type_indicator, e.symmetry_indicator) == ("ACME Lighting", 1, 1)
    assert (e.luminaire_name, e.luminaire_number, e.report_number) == (
        "Test Luminaire", "LUM-001", "REP-1")
    assert e.lamp_sets == (usdies.LampSet(2, "T5 28W", 5200.0, "840", "1B", 62.0),)
    assert e.light_output_ratio == 80.0
    assert e.downward_flux_fraction == 100.0 and e.downward_light_output_ratio == 80.0
    assert e.direct_ratios == pytest.approx([0.5 + 0.05 * i for i in range(10)])
    assert p.lamp_count == 2 and p.lumens_per_lamp == 2600.0 and p.input_watts == 62.0
    # cd = cd/klm x 5.2 klm
    np.testing.assert_allclose(p.candela, [[520.0, 260.0, 0.0]], rtol=1e-15)
    assert p.multipliers.flux_scale == 5.2 and p.symmetry is Symmetry.ROTATIONAL
    # luminous area: length 100 mm (line 16), width 50 mm (line 17), in metres
    assert p.opening.shape == "rectangular" and (p.opening.width, p.opening.length) == (0.05, 0.1)


def test_conversion_factor_is_applied() -> None:
    p = read(ldt_text(conversion=2.5, values=[100, 50, 0]))
    np.testing.assert_allclose(p.candela, [[250.0, 125.0, 0.0]])


def test_several_lamp_sets_use_the_first_sets_flux() -> None:
    sets = ((1, "Single", 500.0, "3000", "100", 15.0), (2, "Double", 1200.0, "3000", "100", 30.0),
            (1, "Alt", 500.0, "5000", "90", 15.0))
    p = read(ldt_text(lamp_sets=sets, values=[1000, 500, 0]))
    assert p.eulumdat is not None and len(p.eulumdat.lamp_sets) == 3
    assert p.eulumdat.lamp_sets[1].flux == 1200.0 and p.eulumdat.lamp_sets[2].colour == "5000"
    np.testing.assert_allclose(p.candela, [[500.0, 250.0, 0.0]])
    assert p.vertical_angles.size == 3


def test_absolute_photometry_negative_lamp_count() -> None:
    p = read(ldt_text(lamp_sets=((-1, "LED", 800.0, "4000K", "80", 9.0),), values=[1000, 0, 0]))
    assert p.absolute_photometry and p.lamp_count == 1
    np.testing.assert_allclose(p.candela, [[800.0, 0.0, 0.0]])


def test_decimal_commas_and_crlf() -> None:
    p = read(ldt_text(comma=True, eol="\r\n", gammas=(0, 22.5, 45), values=[12.5, 7.25, 1],
                      dc=0))
    np.testing.assert_array_equal(p.vertical_angles, [0, 22.5, 45])
    np.testing.assert_allclose(p.candela, [[12.5, 7.25, 1.0]])


def stored(isym: int, mc: int, ng: int) -> list[float]:
    count = {0: mc, 1: 1, 2: mc // 2 + 1, 3: mc // 2 + 1, 4: mc // 4 + 1}[isym]
    return [float(100 * p + g) for p in range(count) for g in range(ng)]


@pytest.mark.parametrize("isym,horizontal,symmetry", [
    (0, [0, 90, 180, 270], Symmetry.NONE),
    (1, [0], Symmetry.ROTATIONAL),
    (2, [0, 90, 180], Symmetry.BILATERAL_0_180),
    (3, [90, 180, 270], Symmetry.BILATERAL_90_270),
    (4, [0, 90], Symmetry.QUADRANT),
])
def test_every_symmetry_indicator(isym: int, horizontal: list[float], symmetry: Symmetry) -> None:
    p = read(ldt_text(isym=isym, mc=4, dc=90, values=stored(isym, 4, 3)))
    np.testing.assert_array_equal(p.horizontal_angles, horizontal)
    assert p.symmetry is symmetry
    assert p.candela.shape == (len(horizontal), 3)


def test_isym3_data_start_at_c270_and_are_mirrored_onto_c90_c270() -> None:
    # Mc 8 (45 degree steps): stored planes C270, C315, C0, C45, C90 (5 planes)
    vals = [float(100 * p + g) for p in range(5) for g in range(3)]
    p = read(ldt_text(isym=3, mc=8, dc=45, values=vals))
    np.testing.assert_array_equal(p.horizontal_angles, [90, 135, 180, 225, 270])
    # symmetry about C90-C270: I(C) = I(180 - C); file plane C90 is the last stored (row 4)
    np.testing.assert_array_equal(p.candela[0], [400, 401, 402])   # C90  <- file C90
    np.testing.assert_array_equal(p.candela[1], [300, 301, 302])   # C135 <- file C45
    np.testing.assert_array_equal(p.candela[2], [200, 201, 202])   # C180 <- file C0
    np.testing.assert_array_equal(p.candela[3], [100, 101, 102])   # C225 <- file C315
    np.testing.assert_array_equal(p.candela[4], [0, 1, 2])         # C270 <- file C270


def test_uplight_only_partial_gamma_range() -> None:
    p = read(ldt_text(gammas=(90, 135, 180), values=[0, 50, 100]))
    np.testing.assert_array_equal(p.vertical_angles, [90, 135, 180])


def test_blank_text_fields_are_fields_not_skipped() -> None:
    text = ldt_text(lamp_sets=((1, "LED", 1000.0, "3000K", "Ra80", 12.0),))
    text = text.replace("\nRa80\n", "\n\n")  # the CRI of the lamp set left empty
    p = read(text)
    assert p.eulumdat is not None and p.eulumdat.lamp_sets[0].colour_rendering == ""


def test_trailing_lines_are_reported() -> None:
    p = read(ldt_text(trailer=["1", "2", "3"]))
    (d,) = [d for d in p.diagnostics if d.code == "trailing-data"]
    assert d.severity is Severity.WARNING and d.line == 50
    with pytest.raises(ParseError, match="strict"):
        read(ldt_text(trailer=["1"]), strict=True)


def test_truncated_file_names_the_last_line() -> None:
    text = ldt_text()
    cut = "\n".join(text.splitlines()[:-1]) + "\n"
    with pytest.raises(ParseError) as e:
        read(cut)
    assert e.value.code == "truncated" and e.value.line == 48
    assert "Mc on line 4, Ng on line 6" in e.value.message


def test_non_numeric_header_line() -> None:
    text = ldt_text().split("\n")
    text[5] = "thirty"
    with pytest.raises(ParseError, match="number of intensities per C plane") as e:
        read("\n".join(text))
    assert e.value.line == 6


def test_bad_symmetry_and_counts() -> None:
    with pytest.raises(ParseError, match="Isym must be 0 to 4") as e:
        read(ldt_text(isym=1).replace("\n1\n1\n1\n", "\n1\n7\n1\n", 1))
    assert e.value.line == 3
    with pytest.raises(ParseError, match="multiple of 4"):
        read(ldt_text(isym=4, mc=6, dc=60, values=[0.0] * 6))


def test_gamma_angles_must_increase() -> None:
    with pytest.raises(ParseError, match="gamma angles must increase") as e:
        read(ldt_text(gammas=(0, 90, 45), values=[1, 2, 3]))
    assert e.value.line == 46


def test_huge_counts_fail_as_limit_errors() -> None:
    text = ldt_text().split("\n")
    text[3] = "50000"
    text[5] = "50000"
    with pytest.raises(usdies.LimitError):
        read("\n".join(text).replace("\n1\n1\n50000", "\n1\n0\n50000"))


def test_suffix_selects_eulumdat(tmp_path: Path) -> None:
    f = tmp_path / "a.LDT"
    f.write_text(ldt_text())
    assert usdies.read_profile(f).format == "eulumdat"
    g = tmp_path / "a.txt"
    g.write_text(ldt_text())
    assert usdies.read_profile(g).format == "eulumdat"   # by content


def test_eulumdat_written_as_ies_reads_back_equal(tmp_path: Path) -> None:
    for isym in range(5):
        p = read(ldt_text(isym=isym, mc=8, dc=45, values=stored(isym, 8, 3)))
        usdies.write_ies(p, tmp_path / "x.ies")
        q = usdies.read_profile(tmp_path / "x.ies", strict=True)
        assert q == p and q.symmetry is p.symmetry


def test_write_ldt_round_trips_every_corpus_type_c_profile(tmp_path: Path) -> None:
    from usdies.photometry import intensity_at

    require_corpus()
    rng = np.random.default_rng(0)
    c, g = rng.random(3000) * 360, rng.random(3000) * 180
    checked = 0
    for path in corpus_files():
        try:
            p = usdies.read_profile(path)
        except usdies.ParseError:
            continue
        if p.photometric_type is not usdies.PhotometricType.C or \
                p.symmetry is Symmetry.PARTIAL:
            continue
        h = p.horizontal_angles
        if h[-1] == 360 and h.size > 1 and not np.array_equal(p.candela[0], p.candela[-1]):
            continue  # a 360 plane unlike the 0 plane has no EULUMDAT form
        out = tmp_path / "x.ldt"
        usdies.write_ldt(p, out)
        q = usdies.read_profile(out, strict=True)
        np.testing.assert_array_equal(q.vertical_angles, p.vertical_angles)
        np.testing.assert_allclose(intensity_at(q, c, g), intensity_at(p, c, g), rtol=1e-12,
                                   atol=1e-12 * p.max_candela, err_msg=path.name)
        checked += 1
    assert checked >= 250


def test_write_ldt_keeps_the_symmetry_indicator(tmp_path: Path) -> None:
    for isym in range(5):
        p = read(ldt_text(isym=isym, mc=8, dc=45, values=stored(isym, 8, 3)))
        usdies.write_ldt(p, tmp_path / "y.ldt")
        q = usdies.read_profile(tmp_path / "y.ldt", strict=True)
        assert q.eulumdat is not None and q.eulumdat.symmetry_indicator == isym
        assert q == p


# -- regressions found by fuzzing (tests/formats/test_fuzz.py): one per crash, inline --------
def ldt(*, isym: int = 1, mc: int = 1, c: tuple[float, ...] = (0,),
        g: tuple[float, ...] = (0, 90), values: tuple[float, ...] = (100, 100),
        flux: float = 1000, conv: float = 1) -> bytes:
    """The smallest EULUMDAT file: empty text lines, one lamp set, the given grid."""
    lines = ["", "1", str(isym), str(mc), "0", str(len(g)), "0", "", "", "", "", "",
             "0", "0", "0", "0", "0", "0", "0", "0", "0", "100", "100", repr(conv), "0", "1",
             "1", "", repr(flux), "", "", "0"] + ["0"] * 10
    lines += [repr(float(x)) for x in (*c, *g, *values)]
    return ("\n".join(lines) + "\n").encode()


def test_a_eulumdat_header_declaring_1e9_c_planes_allocates_nothing() -> None:
    lines = ["", "1", "0", "1000000000", "0", "3", "0"] + [""] * 5 + ["0"] * 13 + ["1"]
    lines += ["1", "", "1000", "", "", "0"] + ["0"] * 10 + ["0", "0", "45", "90"]
    tracemalloc.start()
    try:
        with pytest.raises(LimitError, match="at most 100000"):
            usdies.read_profile("\n".join(lines).encode(), format="eulumdat")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 5_000_000


@pytest.mark.parametrize("data", [b"\n9\n9\n9\n9\n1e999\n\n", b"\n9\nInfinity\n\n\n\n\n"],
                         ids=["infinite-ng", "infinite-isym"])
def test_sniffing_an_infinite_eulumdat_count_says_not_eulumdat(data: bytes) -> None:
    # was OverflowError (int(float("inf"))) in sniff_eulumdat, for data of unknown format
    assert sniff_eulumdat(data) is False
    with pytest.raises(usdies.FormatError, match="cannot tell the format"):
        usdies.read_profile(data)


def test_eulumdat_intensities_beyond_the_limit_are_a_limit_error() -> None:
    # 1e308 cd/klm x 1000 lm / 1000: flux inf (seed 2 input 2498)
    with pytest.raises(LimitError, match=r"intensity '1e\+308' cd/klm") as e:
        usdies.read_profile(ldt(values=(1e308, 1e308)), format="eulumdat")
    assert e.value.line == 46


def test_eulumdat_lamp_flux_times_conversion_factor_overflow_is_a_limit_error() -> None:
    # every intensity 0, but 0 x (1e308 x 1e308) is NaN: NaN candela and flux
    with pytest.raises(LimitError, match="overflows") as e:
        usdies.read_profile(ldt(values=(0, 0), flux=1e308, conv=1e308), format="eulumdat")
    assert e.value.line == 24


def test_angle_steps_below_the_angle_tolerance_are_a_parse_error() -> None:
    # 5e-324 degrees is 0 in radians: the flux weights divided 0 by 0 (flux NaN, seed 2
    # input 16528; the IES one is in test_ies_reader.py)
    with pytest.raises(ParseError, match="increase by more than 1e-06 degrees: 5e-324"):
        usdies.read_profile(ldt(g=(0, 5e-324, 90), values=(10, 10, 10)), format="eulumdat")


def test_eulumdat_isym3_c_angles_that_do_not_turn_through_c0_are_a_parse_error() -> None:
    # were mirrored to C170, C180, C150: horizontal angles out of order, negative flux
    with pytest.raises(ParseError, match="Isym 3 stores the planes") as e:
        usdies.read_profile(ldt(isym=3, mc=4, c=(0, 10, 20, 30), values=(10,) * 6),
                            format="eulumdat")
    assert e.value.line == 46
    p = usdies.read_profile(ldt(isym=3, mc=4, c=(0, 90, 180, 270), values=(10,) * 6),
                            format="eulumdat")
    assert list(p.horizontal_angles) == [90, 180, 270]
