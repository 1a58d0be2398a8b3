"""The IES LM-63 reader on generated files: every variation, every structural error."""

from __future__ import annotations

import io
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from ies_text import ies_text, ldt_text
from scaling import python_lines, time_ratio

import usdies
from usdies import FormatError, LimitError, ParseError, PhotometricType, Severity, Symmetry


def read(text: str | bytes, **kw: object) -> usdies.PhotometricProfile:
    data = text.encode("latin-1") if isinstance(text, str) else text
    return usdies.read_profile(data, format="ies", **kw)  # type: ignore[arg-type]


@pytest.mark.parametrize("line,version", [
    ("IESNA:LM-63-1995", "LM-63-1995"),
    ("IESNA:LM-63-2002", "LM-63-2002"),
    ("IES:LM-63-2019", "LM-63-2019"),
    ("IESNA:LM-63-2019", "LM-63-2019"),
    ("IESNA91", "LM-63-1991"),
    ("IESNA95", "LM-63-1995"),
    (" IESNA: LM-63-2002 ", "LM-63-2002"),
    ("IESNA:", "LM-63-unknown"),
])
def test_version_lines(line: str, version: str) -> None:
    assert read(ies_text(version=line)).version == version


def test_1986_file_with_free_labels_and_vendor_first_line() -> None:
    text = ies_text(version=None, keywords=("ERCO Leuchten GmbH  BY: ERCO/LUM650/8701",
                                            "Spot 12 deg", "[TEST] 123"))
    p = read(text)
    assert p.version == "LM-63-1986"
    assert p.labels == ("ERCO Leuchten GmbH  BY: ERCO/LUM650/8701", "Spot 12 deg")
    assert p.keyword("TEST") == "123"
    assert any(d.code == "no-version" and d.severity is Severity.INFO for d in p.diagnostics)


def test_keywords_kept_in_order_with_more_joined_and_repeats() -> None:
    p = read(ies_text(keywords=("[TEST] A", "[_VENDOR] v1", "[OTHER] first", "[MORE] second",
                                "[OTHER] again", "[DATE] 2001")))
    assert p.keywords == (("TEST", "A"), ("_VENDOR", "v1"), ("OTHER", "first\nsecond"),
                          ("OTHER", "again"), ("DATE", "2001"))
    assert p.keyword("[other]") == "first\nsecond"


@pytest.mark.parametrize("version,third,scale,blp,future,gen", [
    ("IESNA91", 0.9, 2 * 0.95 * 0.9, 0.9, None, None),
    (None, 0.9, 2 * 0.95 * 0.9, 0.9, None, None),                 # 1986
    ("IESNA:LM-63-1995", 0.9, 2 * 0.95, None, 0.9, None),
    ("IESNA:LM-63-2002", 0.9, 2 * 0.95, None, 0.9, None),
    ("IES:LM-63-2019", 1.1, 2 * 0.95, None, None, 1.1),           # generation type: recorded
])
def test_candela_scale_by_version(version: str | None, third: float, scale: float,
                                  blp: float | None, future: float | None,
                                  gen: float | None) -> None:
    p = read(ies_text(version=version, multiplier=2, ballast=0.95, third=third,
                      candela=[[10, 20, 30]]))
    assert p.multipliers.scale == pytest.approx(scale, rel=1e-15)
    assert p.multipliers.ballast_lamp_factor == blp
    assert p.multipliers.future_use == future
    assert p.multipliers.file_generation_type == gen
    np.testing.assert_allclose(p.candela, np.array([[10, 20, 30]]) * scale, rtol=1e-15)


@pytest.mark.parametrize("sep", [" ", "\t", ",", ", ", " ,\t"])
@pytest.mark.parametrize("eol", ["\n", "\r\n", "\r"])
@pytest.mark.parametrize("per_line", [1, 3, 7, 1000])
def test_wrapping_separators_and_line_endings(sep: str, eol: str, per_line: int) -> None:
    cand = [[1.5, 2.25, 3], [4, 5, 6e3]]
    p = read(ies_text(sep=sep, eol=eol, per_line=per_line, horizontal=(0, 90), candela=cand))
    np.testing.assert_array_equal(p.candela, cand)
    np.testing.assert_array_equal(p.vertical_angles, [0, 45, 90])
    assert p.symmetry is Symmetry.QUADRANT


def test_integers_written_as_decimals() -> None:
    text = ies_text(version=None).replace("\n1 1000 1 3 1 1 2 0 0 0",
                                          "\n1.0 1000.0 1.0 3.0 1.0 1.0 2.0 0 0 0")
    assert "3.0 1.0 1.0" in text
    p = read(text)
    assert p.vertical_angles.size == 3 and p.lamp_count == 1
    assert any(d.code == "integer-as-decimal" for d in p.diagnostics)


def test_fractional_count_is_an_error_with_position() -> None:
    text = ies_text(per_line=100).replace(" 3 1 1 2 ", " 3.5 1 1 2 ")
    with pytest.raises(ParseError) as e:
        read(text)
    assert e.value.line == 5 and e.value.code == "not-an-integer"


def test_encodings_bom_latin1_cp1252_utf8() -> None:
    base = ies_text(keywords=("[LUMINAIRE] Leuchte für Straße", "[MANUFAC] ACME"))
    utf8 = read(b"\xef\xbb\xbf" + base.encode("utf-8"))
    assert utf8.keyword("LUMINAIRE") == "Leuchte für Straße"
    assert any(d.code == "bom" for d in utf8.diagnostics)
    latin = read(base.encode("latin-1"))
    assert latin.keyword("LUMINAIRE") == "Leuchte für Straße"
    cp = read(ies_text(keywords=("[LUMINAIRE] 50\x80 \x93spot\x94",)).encode("latin-1"))
    assert cp.keyword("LUMINAIRE") == "50€ “spot”"


def test_utf16_file_is_read() -> None:
    p = read(ies_text().encode("utf-16"))
    assert p.vertical_angles.size == 3
    assert any(d.code == "utf16" for d in p.diagnostics)


def test_ctrl_z_and_trailing_tokens() -> None:
    p = read(ies_text(trailer="END\n\x1a"))
    codes = {d.code: d for d in p.diagnostics}
    tr = codes["trailing-data"]
    assert tr.line == 7 and tr.column == 1 and tr.severity is Severity.WARNING
    assert "ctrl-z" in codes
    with pytest.raises(ParseError, match="strict"):
        read(ies_text(trailer="END\n"), strict=True)


def test_tilt_include_records_wrap_like_the_rest() -> None:
    recs = [1, 7, 0, 15, 30, 45, 60, 75, 90, 1, 0.98, 0.95, 0.9, 0.85, 0.8, 0.75]
    p = read(ies_text(tilt="TILT=INCLUDE", tilt_records=recs, per_line=4))
    assert p.tilt is not None and p.tilt.source == "include" and p.tilt.geometry == 1
    np.testing.assert_array_equal(p.tilt.angles, [0, 15, 30, 45, 60, 75, 90])
    np.testing.assert_array_equal(p.tilt.factors, [1, 0.98, 0.95, 0.9, 0.85, 0.8, 0.75])
    assert p.lamp_count == 1 and p.vertical_angles.size == 3


def test_tilt_file_resolved_beside_the_file_and_never_outside(tmp_path: Path) -> None:
    (tmp_path / "lamp.tlt").write_text("2\n3\n0 45 90\n1 0.9 0.8\n")
    f = tmp_path / "a.ies"
    f.write_text(ies_text(tilt="TILT=LAMP.TLT"))  # case-insensitive match
    p = usdies.read_profile(f)
    assert p.tilt is not None and p.tilt.geometry == 2
    np.testing.assert_array_equal(p.tilt.factors, [1, 0.9, 0.8])
    (tmp_path / "sub").mkdir()
    g = tmp_path / "sub" / "b.ies"
    g.write_text(ies_text(tilt="TILT=../lamp.tlt"))
    q = usdies.read_profile(g)
    assert q.tilt is None
    assert any(d.code == "tilt-file-unresolved" for d in q.diagnostics)
    h = tmp_path / "sub" / "c.ies"
    h.write_text(ies_text(tilt=f"TILT={tmp_path / 'lamp.tlt'}"))
    assert usdies.read_profile(h).tilt is None
    # a symlink beside the file that points outside its folder is not followed
    (tmp_path / "sub" / "link.tlt").symlink_to(tmp_path / "lamp.tlt")
    k = tmp_path / "sub" / "d.ies"
    k.write_text(ies_text(tilt="TILT=link.tlt"))
    assert usdies.read_profile(k).tilt is None


@pytest.mark.parametrize("name", [r"C:\lamps\LAMP.TLT", "/opt/lamps/lamp.tlt", r"tilt\lamp.tlt",
                                  "../lamp.tlt"])
def test_a_tilt_file_named_with_a_folder_is_read_beside_the_profile(tmp_path: Path,
                                                                     name: str) -> None:
    """TILT=<file> as the machine that wrote the profile had it (a Windows path, another
    system's folder): the tilt file travels beside the profile, so its last part is looked
    up there, with a warning; never anywhere else."""
    (tmp_path / "lamp.tlt").write_text("2\n3\n0 45 90\n1 0.9 0.8\n")
    f = tmp_path / "a.ies"
    f.write_text(ies_text(tilt=f"TILT={name}"))
    p = usdies.read_profile(f)
    assert p.tilt is not None and p.tilt.source == name
    np.testing.assert_array_equal(p.tilt.factors, [1, 0.9, 0.8])
    (d,) = [d for d in p.diagnostics if d.code == "tilt-file-folder"]
    assert d.severity is Severity.WARNING and "read lamp.tlt beside" in d.message
    with pytest.raises(ParseError, match="strict"):
        usdies.read_profile(f, strict=True)


@pytest.mark.parametrize("horizontal,symmetry", [
    ((0,), Symmetry.ROTATIONAL),
    ((0, 45, 90), Symmetry.QUADRANT),
    ((0, 90, 180), Symmetry.BILATERAL_0_180),
    ((90, 180, 270), Symmetry.BILATERAL_90_270),
    ((0, 90, 180, 270, 360), Symmetry.NONE),
    ((0, 90, 180, 270), Symmetry.NONE),            # 360 missing: closed with 0
    ((0, 30, 60), Symmetry.PARTIAL),
])
def test_type_c_symmetry(horizontal: tuple[float, ...], symmetry: Symmetry) -> None:
    p = read(ies_text(horizontal=horizontal))
    assert p.symmetry is symmetry


@pytest.mark.parametrize("ptype,t", [(2, PhotometricType.B), (3, PhotometricType.A)])
def test_types_a_and_b(ptype: int, t: PhotometricType) -> None:
    p = read(ies_text(ptype=ptype, vertical=(-90, 0, 90), horizontal=(-90, 0, 90)))
    assert p.photometric_type is t and p.symmetry is Symmetry.NONE
    q = read(ies_text(ptype=ptype, vertical=(-90, 0, 90), horizontal=(0, 45, 90)))
    assert q.symmetry is Symmetry.LATERAL
    with pytest.raises(ParseError, match=r"outside -90\.\.90"):
        read(ies_text(ptype=ptype, vertical=(0, 90, 180)))


@pytest.mark.parametrize("dims,units,shape,size", [
    ((0, 0, 0), 2, "point", (0, 0, 0)),
    ((0.5, 1.2, 0), 2, "rectangular", (0.5, 1.2, 0)),
    ((1, 2, 0.5), 1, "rectangular-with-sides", (0.3048, 0.6096, 0.1524)),
    ((-0.2, -0.2, 0), 2, "circular", (0.2, 0.2, 0)),
    ((-0.2, -0.3, 0), 2, "ellipse", (0.2, 0.3, 0)),
    ((-0.2, -0.2, 0.1), 2, "vertical-cylinder", (0.2, 0.2, 0.1)),
    ((-0.2, -0.2, -0.2), 2, "sphere", (0.2, 0.2, 0.2)),
    ((-0.2, -0.3, -0.4), 2, "ellipsoidal-spheroid", (0.2, 0.3, 0.4)),
    ((-0.2, 1, -0.2), 2, "horizontal-cylinder-along-length", (0.2, 1, 0.2)),
    ((1, -0.2, -0.2), 2, "horizontal-cylinder-along-width", (1, 0.2, 0.2)),
    ((-0.2, 0, -0.2), 2, "vertical-circle-facing-length", (0.2, 0, 0.2)),
    ((-0.2, 0.3, 0.4), 2, "unknown", (0.2, 0.3, 0.4)),
])
def test_luminous_opening(dims: tuple[float, float, float], units: int, shape: str,
                          size: tuple[float, float, float]) -> None:
    p = read(ies_text(dims=dims, units=units))
    assert p.opening.shape == shape
    assert (p.opening.width, p.opening.length, p.opening.height) == pytest.approx(size)


def test_absolute_photometry() -> None:
    p = read(ies_text(lumens=-1, multiplier=0.5, candela=[[100, 50, 10]]))
    assert p.absolute_photometry and p.lumens_per_lamp is None and p.rated_lumens is None
    np.testing.assert_array_equal(p.candela, [[50, 25, 5]])


def test_negative_candela_set_to_zero_with_an_error_diagnostic() -> None:
    p = read(ies_text(candela=[[10, -1, 5]]))
    np.testing.assert_array_equal(p.candela, [[10, 0, 5]])
    (d,) = [d for d in p.diagnostics if d.code == "negative-candela"]
    assert d.severity is Severity.ERROR and (d.line, d.column) == (6, 21)
    with pytest.raises(ParseError):
        read(ies_text(candela=[[10, -1, 5]]), strict=True)


# -- structural errors: ParseError with line, column and what was expected --------------------
def test_truncated_data_names_the_last_line_and_the_declared_counts() -> None:
    text = ies_text(per_line=5)
    lines = text.splitlines()
    with pytest.raises(ParseError) as e:
        read("\n".join(lines[:-1]) + "\n")
    assert e.value.code == "truncated" and e.value.line == len(lines) - 1
    assert "expected 7 numbers" in e.value.message and "declared on line 5" in e.value.message


def test_non_numeric_value_names_line_and_column() -> None:
    text = ies_text(per_line=5).replace("100 101 102", "100 1O1 102")
    with pytest.raises(ParseError) as e:
        read(text)
    assert e.value.code == "not-a-number" and "'1O1'" in e.value.message
    assert (e.value.line, e.value.column) == (8, 10)


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf"])
def test_non_finite_values_are_errors(bad: str) -> None:
    with pytest.raises(ParseError, match="finite"):
        read(ies_text(per_line=5).replace("100 101 102", f"100 {bad} 102"))


@pytest.mark.parametrize("angles", [(0, "inf", "inf", 90), (0, "-inf", "-inf", 90),
                                    (0, "inf", "-inf", 90), (0, "nan", "nan", 90)])
def test_infinite_angles_inside_are_errors_without_a_numpy_warning(
        angles: tuple[object, ...]) -> None:
    """Two infinities in a row inside the angles (inf - inf is no step) are a ParseError,
    and nothing else: no RuntimeWarning, which a pipeline run with -W error would raise
    instead (the angle checks used to subtract them)."""
    import warnings

    text = ies_text(vertical=(0, 30, 60, 90), per_line=100)
    text = text.replace("0 30 60 90", " ".join(map(str, angles)), 1)
    ldt = ldt_text(gammas=(0, 30, 60, 90)).splitlines()
    first = next(i for i, line in enumerate(ldt) if i > 41 and line.strip() == "30")
    ldt[first:first + 2] = [str(a) for a in angles[1:3]]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ParseError, match="finite") as e:
            read(text)
        assert e.value.line == 5
        with pytest.raises(ParseError, match="finite"):
            usdies.read_profile(("\n".join(ldt) + "\n").encode(), format="eulumdat")


@pytest.mark.parametrize("vertical,message", [
    ((0, 90, 45), "must increase"),
    ((10, 10, 10), "all 3 vertical angles are equal"),
    ((0, 90, 190), "outside 0..180"),
    ((-5, 0, 90), "outside 0..180"),
])
def test_bad_vertical_angles(vertical: tuple[float, ...], message: str) -> None:
    with pytest.raises(ParseError, match=message) as e:
        read(ies_text(vertical=vertical, per_line=100))
    assert e.value.line == 5


def test_bad_horizontal_angles() -> None:
    with pytest.raises(ParseError, match="horizontal angles must increase"):
        read(ies_text(horizontal=(0, 90, 45)))
    with pytest.raises(ParseError, match=r"outside 0\.\.360"):
        read(ies_text(horizontal=(0, 180, 400)))


def test_missing_tilt_line() -> None:
    text = ies_text().replace("TILT=NONE\n", "")
    p = read(text)
    assert any(d.code == "missing-tilt" for d in p.diagnostics)
    with pytest.raises(ParseError, match="TILT"):
        read("IESNA:LM-63-2002\n[TEST] x\n[MANUFAC] y\n")


def test_bad_photometric_type() -> None:
    with pytest.raises(ParseError, match="photometric type") as e:
        read(ies_text(ptype=4, per_line=100))
    assert e.value.line == 5


def test_huge_declared_counts_fail_before_allocating() -> None:
    text = ies_text(per_line=100).replace(" 3 1 1 2 ", " 1000000000 1 1 2 ")
    tracemalloc.start()
    with pytest.raises(LimitError) as e:
        read(text)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert e.value.line == 5 and "limit" in e.value.message
    assert peak < 5_000_000
    text = ies_text(per_line=100).replace(" 3 1 1 2 ", " 30000 1 1 2 ")
    tracemalloc.start()
    with pytest.raises(ParseError, match="expected 60001 numbers"):
        read(text)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 5_000_000


def test_empty_and_blank_files() -> None:
    for data in (b"", b"\n\n  \n", b"\x00\x00\x00"):
        with pytest.raises(ParseError) as e:
            read(data)
        assert e.value.line == 1


# -- sources and format selection ---------------------------------------------------------------
def test_sources_path_bytes_and_file_objects(tmp_path: Path) -> None:
    f = tmp_path / "x.ies"
    f.write_text(ies_text())
    a = usdies.read_profile(f)
    b = usdies.read_profile(str(f))
    c = usdies.read_profile(f.read_bytes())
    with open(f, "rb") as fh:
        d = usdies.read_profile(fh)
    e = usdies.read_profile(io.BytesIO(f.read_bytes()))
    assert a == b == c == d == e
    assert a.sha256 == c.sha256 and a.source_path == str(f) and c.source_path is None
    assert d.source_path == str(f)
    with open(f) as th, pytest.raises(usdies.UsdiesError, match="binary mode"):
        usdies.read_profile(th)  # type: ignore[arg-type]


def test_format_by_suffix_then_content(tmp_path: Path) -> None:
    f = tmp_path / "profile.dat"
    f.write_text(ies_text())
    assert usdies.read_profile(f).format == "ies"
    g = tmp_path / "junk.bin"
    g.write_bytes(b"hello world\n")
    with pytest.raises(FormatError, match="supported formats: ies") as e:
        usdies.read_profile(g)
    assert "eulumdat" in str(e.value) and str(g) in str(e.value)
    with pytest.raises(FormatError, match="unknown format 'xyz'"):
        usdies.read_profile(f, format="xyz")


def test_unreadable_sources(tmp_path: Path) -> None:
    with pytest.raises(usdies.UsdiesError, match="is a directory"):
        usdies.read_profile(tmp_path)
    with pytest.raises(usdies.UsdiesError, match="no such file"):
        usdies.read_profile(tmp_path / "missing.ies")


def test_strict_raises_on_first_warning_but_not_on_info() -> None:
    ok = read(ies_text(version=None), strict=True)   # 1986: INFO only
    assert ok.version == "LM-63-1986"
    with pytest.raises(ParseError, match="strict"):
        read(ies_text(keywords=("no brackets here",)), strict=True)
    lenient = read(ies_text(keywords=("no brackets here",)))
    assert lenient.labels == ("no brackets here",)
    assert [d.code for d in lenient.diagnostics] == ["label-line"]


def test_decreasing_angles_are_reversed_with_a_warning() -> None:
    p = read(ies_text(vertical=(90, 45, 0), horizontal=(90, 45, 0),
                      candela=[[1, 2, 3], [4, 5, 6], [7, 8, 9]]))
    np.testing.assert_array_equal(p.vertical_angles, [0, 45, 90])
    np.testing.assert_array_equal(p.horizontal_angles, [0, 45, 90])
    # I(h=90, v=90) was the first value written
    np.testing.assert_array_equal(p.candela, [[9, 8, 7], [6, 5, 4], [3, 2, 1]])
    assert [d.code for d in p.diagnostics] == ["angles-decreasing", "angles-decreasing"]


def test_negative_lamp_count_is_read_as_its_magnitude() -> None:
    p = read(ies_text(lamps=-2))
    assert p.lamp_count == 2 and any(d.code == "negative-lamps" for d in p.diagnostics)


# -- regressions found by fuzzing (tests/formats/test_fuzz.py): one per crash, inline --------
def failing(data: bytes, match: str) -> Callable[[], None]:
    """A call that reads `data` and must raise a ParseError matching `match`."""
    def call() -> None:
        with pytest.raises(ParseError, match=match):
            read(data)
    return call


@pytest.mark.parametrize("data", [
    b"TILT=NONE\n1 1000 1 1000000000 1 1 2 0 0 0 1 1 0\n0 1 2\n",        # 10^9 vertical angles
    b"TILT=NONE\n1 1000 1 100000 100 1 2 0 0 0 1 1 0\n0 1 2\n",          # 10^7 values declared
    b"TILT=INCLUDE\n1\n100000\n0 1\n",                                    # 10^5 tilt angles
], ids=["ies-1e9-angles", "ies-1e7-values", "ies-1e5-tilt-angles"])
def test_a_header_declaring_huge_counts_allocates_nothing(data: bytes) -> None:
    tracemalloc.start()
    try:
        with pytest.raises(ParseError):
            usdies.read_profile(data, format="ies")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 5_000_000


def test_a_numeric_looking_header_line_is_checked_in_linear_time() -> None:
    # was a hang: "\d+\.?\d*" matched "10" two ways, so a line of numbers that finally fails
    # to match backtracked 2^40 times (found as input 7541 of seed 2). Twice the numbers take
    # 2^10 = 1024 times as long when exponential, about as long when linear (checked first,
    # so that a regression fails here instead of hanging on 40 numbers)
    def data(n: int) -> bytes:
        return b" ".join([b"10"] * n) + b" x\n"

    assert time_ratio(failing(data(10), "no TILT= line"),
                      failing(data(20), "no TILT= line"), repeats=7) < 16
    with pytest.raises(ParseError, match="no TILT= line"):
        usdies.read_profile(data(40), format="ies")


@pytest.mark.parametrize("data", [
    lambda blanks: b"[TEST]a" + b" " * blanks + b"b\nTILT=NONE\n",
    lambda blanks: b"TILT=a" + b" " * blanks + b"b\n",
], ids=["keyword-line", "tilt-line"])
def test_keyword_and_tilt_lines_with_long_blank_runs_are_read_in_linear_time(
        data: Callable[[int], bytes]) -> None:
    # was quadratic: "(.*?)\s*$" retried the blank run at every character (minutes on 200,000
    # blanks). 8 times the blanks take 64 times as long when quadratic, at most about 8 times
    # when linear (checked first, so that a regression fails here instead of running for
    # minutes)
    assert time_ratio(failing(data(1_000), "13 numbers"),
                      failing(data(8_000), "13 numbers"), repeats=7) < 32
    with pytest.raises(ParseError, match="13 numbers"):
        usdies.read_profile(data(200_000), format="ies")


def test_keyword_values_and_tilt_names_are_still_stripped() -> None:
    p = usdies.read_profile(b"IESNA:LM-63-2002\n[TEST]   a  b \t\nTILT=  NONE \r\n"
                            b"1 1000 1 1 1 1 2 0 0 0 1 1 0\n0\n0\n10\n", format="ies")
    assert p.keyword("TEST") == "a  b" and p.tilt is None


@pytest.mark.parametrize("data, where", [
    # ballast factor 1e308 x candela 10 was inf cd (flux inf, found as seed 1 input 1787)
    (b"TILT=NONE\n1 1000 1 1 1 1 2 0 0 0 1e308 1 0\n0\n0\n10\n", (5, 1)),
    # 1e308 cd itself: the flux integral overflowed to inf (seed 2 input 19977)
    (b"TILT=NONE\n1 1000 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n1e308 1e308\n", (5, 1)),
], ids=["ballast-overflow", "candela-1e308"])
def test_ies_intensities_beyond_the_limit_are_a_limit_error(
        data: bytes, where: tuple[int, int]) -> None:
    with pytest.raises(LimitError, match=r"more than the limit of 1e\+15 cd") as e:
        usdies.read_profile(data, format="ies")
    assert (e.value.line, e.value.column) == where and e.value.code == "too-large"


def test_negative_candela_overflowing_to_minus_infinity_is_still_set_to_zero() -> None:
    p = usdies.read_profile(b"TILT=NONE\n1 1000 1e300 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n"
                            b"-1e10 1e-290\n", format="ies")
    assert np.isfinite(p.candela).all() and p.candela[0, 0] == 0
    assert "negative-candela" in {d.code for d in p.diagnostics}


def test_angle_steps_below_the_angle_tolerance_are_a_parse_error() -> None:
    # 5e-324 degrees is 0 in radians: the flux weights divided 0 by 0 (flux NaN, seed 2
    # input 14638; the EULUMDAT one is in test_eulumdat_reader.py)
    data = b"TILT=NONE\n1 1000 1 3 1 1 2 0 0 0 1 1 0\n0 5e-324 90\n0\n10 10 10\n"
    with pytest.raises(ParseError, match="increase by more than 1e-06 degrees: 5e-324"):
        usdies.read_profile(data, format="ies")


def test_negative_tilt_factors_are_set_to_zero() -> None:
    # a factor of -1 at tilt 0 made the flux negative
    p = usdies.read_profile(b"TILT=INCLUDE\n1\n2\n0 90\n-1 -1\n1 1000 1 2 1 1 2 0 0 0 1 1 0\n"
                            b"0 90\n0\n10 10\n", format="ies")
    assert p.tilt is not None and list(p.tilt.factors) == [0, 0]
    assert usdies.luminous_flux(p).value == 0
    assert "negative-tilt-factor" in {d.code for d in p.diagnostics}


def test_a_tilt_files_diagnostics_are_kept(tmp_path: Path) -> None:
    (tmp_path / "a.ies").write_bytes(b"TILT=tilt.dat\n1 1000 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n"
                                     b"10 10\n")
    (tmp_path / "tilt.dat").write_bytes(b"1\n2\n0 90\n-1 1\n")
    p = usdies.read_profile(tmp_path / "a.ies")
    d = next(d for d in p.diagnostics if d.code == "negative-tilt-factor")
    assert d.line == 1 and "tilt file tilt.dat, line 4" in d.message


def test_tilt_factor_times_peak_beyond_the_limit_is_a_limit_error() -> None:
    # factor 1e300 x 1e10 cd: flux inf
    with pytest.raises(LimitError, match="TILT factor 1e\\+300"):
        usdies.read_profile(b"TILT=INCLUDE\n1\n1\n0\n1e300\n1 1000 1 2 1 1 2 0 0 0 1 1 0\n"
                            b"0 90\n0\n1e10 1e10\n", format="ies")


def test_subnormal_intensities_read_as_zero(tmp_path: Path) -> None:
    # 5e-324 cd underflowed to 0 in the C-mean curve: a 1D bake of error NaN and a maximum
    # intensity of 0
    p = usdies.read_profile(b"TILT=NONE\n1 -1 1 1 3 1 2 0 0 0 1 1 0\n89.9\n180 270 345\n"
                            b"5e-324 0 5e-324\n", format="ies")
    assert p.max_candela == 0
    assert "subnormal-candela" in {d.code for d in p.diagnostics}
    with pytest.raises(usdies.UsdiesError, match="every candela value is 0"):
        usdies.bake_profile(p, tmp_path / "t", layout="1d")


# Reading a large file is linear at C speed: the Python lines run do not grow with the data
# (no Python loop over its bytes or tokens: under 1 line per 20 tokens added, where such a loop
# runs several per token), and 8 times the data take well under the 64 times as long of a
# quadratic path (about 8 times; up to 12 on a loaded machine, once the larger input no longer
# fits in the caches). How long it takes is a figure of benchmarks/fuzz.py's report
# (large_inputs_s), not an assertion: a loaded machine stretches it.
def test_trailing_data_in_a_large_file_is_located_quickly() -> None:
    # the position of the first trailing token was found byte by byte in Python: 0.75 s on a
    # 4 MB input (seed 3 input 20905), 1.6 s on this one (8 MB)
    def data(n: int) -> bytes:
        return b"TILT=NONE\n1 1000 1 1 1 1 2 0 0 0 1 1 0\n0\n0\n10\n" + b"1.5 " * n

    small, big = data(250_000), data(2_000_000)
    p = usdies.read_profile(big, format="ies")
    d = next(d for d in p.diagnostics if d.code == "trailing-data")
    assert (d.line, d.column) == (6, 1)
    grown = python_lines(lambda: read(big)) - python_lines(lambda: read(small))
    assert grown < (2_000_000 - 250_000) / 20
    assert time_ratio(lambda: read(small), lambda: read(big)) < 32


def test_a_bad_number_at_the_end_of_a_large_file_is_located_quickly() -> None:
    def data(nv: int) -> bytes:   # nv vertical x 20 horizontal angles, the last value 'x'
        return (b"TILT=NONE\n1 1000 1 %d 20 1 2 0 0 0 1 1 0\n" % nv
                + b"0 " * (nv + 20 + 20 * nv - 1) + b"x\n")

    with pytest.raises(ParseError, match="expected a number, found 'x'") as e:
        usdies.read_profile(data(100_000), format="ies")
    assert (e.value.line, e.value.column) == (3, 2 * (100_020 + 2_000_000 - 1) + 1)
    small, big = failing(data(10_000), "found 'x'"), failing(data(80_000), "found 'x'")
    assert python_lines(big) - python_lines(small) < 21 * (80_000 - 10_000) / 20
    assert time_ratio(small, big) < 32


@pytest.mark.parametrize("multiplier, flushed", [("0.00000001", True), ("0.0000001", False)])
def test_subnormal_products_of_decimals_written_out_are_still_found(multiplier: str,
                                                                     flushed: bool) -> None:
    # 1e-300 written out (299 zeros after the point) x a multiplier of 1e-8 is 1e-308, under
    # the smallest normal float: the reader looks for subnormal values unless no number has an
    # exponent or 300 zeros in a row and the scale is at least 1e-7 (then none can be)
    tiny = "0." + "0" * 299 + "1"
    data = f"TILT=NONE\n1 -1 {multiplier} 1 2 1 2 0 0 0 1 1 0\n0\n0 90\n{tiny} 5\n".encode()
    p = usdies.read_profile(data, format="ies")
    scale = float(multiplier)
    assert p.candela[1, 0] == 5 * scale
    if flushed:
        assert 0 < 1e-300 * scale < 2.2250738585072014e-308
        assert p.candela[0, 0] == 0
        assert "subnormal-candela" in {d.code for d in p.diagnostics}
    else:
        assert p.candela[0, 0] == 1e-300 * scale > 2.2250738585072014e-308
        assert "subnormal-candela" not in {d.code for d in p.diagnostics}


@pytest.mark.parametrize("eol", ["\n", "\r\n"])
def test_inline_tilt_puts_a_tilt_files_records_in_the_profile(tmp_path: Path, eol: str) -> None:
    from usdies.formats.ies import inline_tilt

    prof = tmp_path / "a.ies"
    prof.write_bytes(ies_text(tilt="TILT=Lamp.TLT", eol=eol).encode())
    assert inline_tilt(str(prof)) is None                       # no such file beside it
    (tmp_path / "lamp.tlt").write_bytes(b"2\n4\n0 30 60 90\n1 0.95 0.9 -0.1\n")
    new = inline_tilt(str(prof))
    assert new is not None
    rest = prof.read_bytes().split(b"TILT=Lamp.TLT")
    # every other byte kept, the line ends the file's own
    assert new.startswith(rest[0]) and new.endswith(rest[1])
    e = eol.encode()
    # the negative factor as the tilt file has it: read, it is set to 0 with the same ERROR
    assert e.join([b"[_TILTFILE] Lamp.TLT", b"TILT=INCLUDE", b"2", b"4", b"0 30 60 90",
                   b"1 0.95 0.9 -0.1"]) + e in new
    got, want = usdies.read_profile(new, format="ies"), usdies.read_profile(prof)
    assert got.tilt is not None and want.tilt is not None
    assert (got.tilt.source, want.tilt.source) == ("include", "Lamp.TLT")
    assert got.tilt.geometry == want.tilt.geometry == 2
    assert got.tilt.angles.tolist() == want.tilt.angles.tolist()
    assert got.tilt.factors.tolist() == want.tilt.factors.tolist() == [1, 0.95, 0.9, 0]
    assert got.candela.tobytes() == want.candela.tobytes()
    assert got.keyword("_TILTFILE") == "Lamp.TLT"
    for tilt in ("TILT=NONE", "TILT=INCLUDE"):   # nothing to inline
        prof.write_bytes(ies_text(tilt=tilt, tilt_records=(1, 2, 0, 90, 1, 0.5)
                                  if tilt == "TILT=INCLUDE" else ()).encode())
        assert inline_tilt(str(prof)) is None
    prof.write_bytes(b"not a profile")
    assert inline_tilt(str(prof)) is None
