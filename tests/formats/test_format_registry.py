"""The format registry: one list of formats; misnamed files read as what they are; writers.

Test files are the example profiles in stages/profiles/ copied under other names, and profiles
written with usdies' own writers.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import usdies
from usdies import FormatError, ParseError, Severity, UsdiesError, WriteError

PROFILES = Path(__file__).resolve().parents[2] / "stages" / "profiles"
LDT = PROFILES / "office_panel.ldt"
IES = PROFILES / "office_downlight.ies"


def copy_as(src: Path, dest: Path) -> Path:
    dest.write_bytes(src.read_bytes())
    return dest


def mismatch(p: usdies.PhotometricProfile) -> usdies.Diagnostic:
    (d,) = [d for d in p.diagnostics if d.code == "format-mismatch"]
    return d


# -- the registry -----------------------------------------------------------------------------
def test_every_format_registers_name_suffixes_sniffer_reader_and_writer_once() -> None:
    assert usdies.format_names() == tuple(usdies.FORMATS) == ("ies", "eulumdat", "tm33")
    claimed = [s for f in usdies.FORMATS.values() for s in f.suffixes]
    assert len(claimed) == len(set(claimed)) and all(s == s.lower() for s in claimed)
    for name, fmt in usdies.FORMATS.items():
        assert fmt.name == name and fmt.title and fmt.description
        assert callable(fmt.sniff) and callable(fmt.read) and callable(fmt.write)
    assert usdies.FORMATS["ies"].write is usdies.write_ies
    assert usdies.FORMATS["eulumdat"].write is usdies.write_ldt


def test_the_suffix_constants_are_gone_from_the_reader_modules() -> None:
    from usdies.formats import eulumdat, ies

    assert not hasattr(ies, "SUFFIXES") and not hasattr(eulumdat, "SUFFIXES")


@pytest.mark.parametrize("path, expected", [
    ("a.ies", "ies"), ("A.IES", "ies"), ("dir.ldt/b.Ies", "ies"), ("b.ldt", "eulumdat"),
    ("B.LDT", "eulumdat"), ("c.eul", "eulumdat"), ("c.EUL", "eulumdat"), ("d.txt", None),
    ("no-suffix", None), (".ies", None), ("e.ies.bak", None), ("", None),
])
def test_format_for_path_is_the_format_a_suffix_claims(path: str, expected: str | None) -> None:
    assert usdies.format_for_path(path) == expected
    assert usdies.format_for_path(Path(path or ".")) == expected


def test_format_for_path_matches_the_registry_for_every_suffix() -> None:
    for fmt in usdies.FORMATS.values():
        for suffix in fmt.suffixes:
            assert usdies.format_for_path("x" + suffix) == fmt.name
            assert usdies.format_for_path("x" + suffix.upper()) == fmt.name


# -- misnamed files -----------------------------------------------------------------------------
def test_a_eulumdat_file_named_ies_reads_as_eulumdat_with_a_warning(tmp_path: Path) -> None:
    proper = usdies.read_profile(LDT)
    p = usdies.read_profile(copy_as(LDT, tmp_path / "x.ies"))
    assert p.format == "eulumdat" and p == proper
    np.testing.assert_array_equal(p.candela, proper.candela)
    d = mismatch(p)
    assert (d.severity, d.line, d.column) == (Severity.WARNING, 1, None)
    assert d.message == "named .ies but the content is EULUMDAT; read as EULUMDAT"
    assert p.diagnostics == (d, *proper.diagnostics)  # first, and nothing else changes
    assert p.source_path == str(tmp_path / "x.ies")


def test_an_ies_file_named_ldt_reads_as_ies_with_a_warning(tmp_path: Path) -> None:
    proper = usdies.read_profile(IES)
    for name in ("x.ldt", "y.EUL"):
        p = usdies.read_profile(copy_as(IES, tmp_path / name))
        assert p.format == "ies" and p == proper
        np.testing.assert_array_equal(p.candela, proper.candela)
        suffix = os.path.splitext(name)[1]
        assert mismatch(p).message == \
            f"named {suffix} but the content is IES LM-63; read as IES LM-63"
        assert mismatch(p).severity is Severity.WARNING and mismatch(p).line == 1


def test_a_misnamed_file_object_is_sniffed_too(tmp_path: Path) -> None:
    with copy_as(LDT, tmp_path / "x.ies").open("rb") as fh:
        p = usdies.read_profile(fh)
    assert p.format == "eulumdat" and mismatch(p).line == 1


def test_explicit_format_is_obeyed_and_fails_as_before(tmp_path: Path) -> None:
    path = copy_as(LDT, tmp_path / "x.ies")
    with pytest.raises(ParseError, match="no TILT= line") as e:
        usdies.read_profile(path, format="ies")
    assert e.value.code == "missing-tilt" and e.value.path == str(path)
    # and a right explicit format reads without a mismatch diagnostic
    p = usdies.read_profile(path, format="eulumdat")
    assert not [d for d in p.diagnostics if d.code == "format-mismatch"]


def test_strict_mode_raises_on_a_misnamed_file(tmp_path: Path) -> None:
    path = copy_as(LDT, tmp_path / "x.ies")
    with pytest.raises(ParseError) as e:
        usdies.read_profile(path, strict=True)
    err = e.value
    assert (err.path, err.line, err.code) == (str(path), 1, "format-mismatch")
    assert "named .ies but the content is EULUMDAT" in str(err)
    assert str(err).startswith(f"{path}:1: ")
    # the properly named file is strictly fine
    usdies.read_profile(LDT, strict=True)


def test_a_broken_ies_file_that_sniffs_as_nothing_gives_the_ies_error(tmp_path: Path) -> None:
    # a vendor export cut off before its TILT line and data: labels only
    text = b"ACME photometric export\r\nLuminaire: downlight DL-1\r\nLamp: LED 1000 lm\r\n"
    path = tmp_path / "broken.ies"
    path.write_bytes(text)
    assert not any(f.sniff(text[:4096]) for f in usdies.FORMATS.values())
    with pytest.raises(ParseError, match="no TILT= line") as e:
        usdies.read_profile(path)
    with pytest.raises(ParseError) as explicit:
        usdies.read_profile(path, format="ies")
    assert str(e.value) == str(explicit.value) and e.value.code == "missing-tilt"


def test_a_broken_misnamed_file_gives_the_suffixs_error_and_names_both(
        tmp_path: Path) -> None:
    lines = LDT.read_bytes().split(b"\r\n")
    lines[-3] = b"x"  # an intensity that is not a number
    path = tmp_path / "x.ies"
    path.write_bytes(b"\r\n".join(lines))
    with pytest.raises(ParseError, match="no TILT= line") as e:
        usdies.read_profile(path)
    assert e.value.code == "missing-tilt"   # the IES reader's error, as the name claims IES
    assert f"does not read as EULUMDAT either: line {len(lines) - 2}: expected a number, " \
           "found 'x'" in str(e.value)


def test_a_sniffer_fooled_by_a_broken_file_leaves_the_choice_to_the_suffix(
        tmp_path: Path) -> None:
    # "[TEST]" in a text line looks like IES; a broken Isym stops it looking like EULUMDAT
    lines = LDT.read_bytes().split(b"\r\n")
    isym = lines[2]
    lines[0] = b"ACME [TEST] lab"
    lines[2] = b"1e30"
    path = tmp_path / "broken.ldt"
    path.write_bytes(b"\r\n".join(lines))
    with pytest.raises(ParseError, match="symmetry indicator Isym must be 0 to 4") as e:
        usdies.read_profile(path)
    assert e.value.line == 3 and e.value.code == "bad-symmetry"
    assert "does not read as IES LM-63 either" in str(e.value)
    # and a legal file the EULUMDAT sniffer rejects (Ityp 7: a warning) still reads
    lines[1], lines[2] = b"7", isym
    path.write_bytes(b"\r\n".join(lines))
    assert not usdies.FORMATS["eulumdat"].sniff(path.read_bytes()[:4096])
    p = usdies.read_profile(path)
    assert p.format == "eulumdat" and p == usdies.read_profile(LDT)
    assert [d.code for d in p.diagnostics] == ["bad-type-indicator"]


def test_content_that_could_be_either_format_goes_by_the_suffix(tmp_path: Path) -> None:
    # "[TEST]" on the company line makes the IES sniffer say yes too: the suffix decides
    lines = LDT.read_bytes().split(b"\r\n")
    lines[0] = b"ACME [TEST] lab"
    data = b"\r\n".join(lines)
    assert all(usdies.FORMATS[f].sniff(data[:4096]) for f in ("ies", "eulumdat"))
    path = tmp_path / "either.ldt"
    path.write_bytes(data)
    p = usdies.read_profile(path, strict=True)
    assert p.format == "eulumdat" and p.eulumdat is not None
    assert p.eulumdat.company == "ACME [TEST] lab"


def test_unnamed_data_is_read_by_content_without_a_mismatch() -> None:
    for path in (LDT, IES):
        p = usdies.read_profile(path.read_bytes())
        assert p == usdies.read_profile(path)
        assert not [d for d in p.diagnostics if d.code == "format-mismatch"]


def test_unknown_suffix_is_read_by_content(tmp_path: Path) -> None:
    p = usdies.read_profile(copy_as(LDT, tmp_path / "x.txt"))
    assert p.format == "eulumdat" and not [d for d in p.diagnostics
                                           if d.code == "format-mismatch"]


def test_misnamed_corpus_files_read_like_the_properly_named_ones(corpus: Path,
                                                                 tmp_path: Path) -> None:
    swapped = {"ies": ".ldt", "eulumdat": ".ies"}
    checked = {"ies": 0, "eulumdat": 0}
    for path in sorted(corpus.glob("*/*")):
        name = usdies.format_for_path(path)
        if name is None or checked[name] >= 15:
            continue
        head = path.read_bytes()[:4096]
        sniffs = [f.name for f in usdies.FORMATS.values() if f.sniff(head)]
        if sniffs != [name]:
            continue  # content that is also (or only) the other format: the suffix decides
        try:
            proper = usdies.read_profile(path)
        except UsdiesError:
            continue
        p = usdies.read_profile(copy_as(path, tmp_path / ("x" + swapped[name])))
        assert p.format == name and p == proper, path.name
        assert p.diagnostics[1:] == proper.diagnostics and mismatch(p).line == 1
        checked[name] += 1
    assert checked == {"ies": 15, "eulumdat": 15}


# -- the shared last steps of the readers -------------------------------------------------------
def _ldt_lines() -> list[bytes]:
    return LDT.read_bytes().split(b"\r\n")


def test_negative_values_are_set_to_zero_alike_with_each_readers_words() -> None:
    ies = usdies.read_profile(b"TILT=NONE\n1 1000 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n-5 10\n",
                              format="ies")
    lines = _ldt_lines()
    lines[-3] = b"-5"
    ldt = usdies.read_profile(b"\r\n".join(lines), format="eulumdat")
    for p, noun, line in ((ies, "candela", 5), (ldt, "intensity", len(lines) - 2)):
        (d,) = [d for d in p.diagnostics if d.code == "negative-candela"]
        assert d.severity is Severity.ERROR and d.line == line
        assert d.message == f"1 negative {noun} value(s) set to 0"
        assert p.candela.min() == 0 and np.isfinite(p.candela).all()
        assert p.candela.flags.c_contiguous and not p.candela.flags.writeable


def test_the_candela_limit_is_checked_alike_before_scaling() -> None:
    with pytest.raises(usdies.LimitError, match=r"candela value '2e15' x candela scale 1 is "
                       r"2e\+15 cd, more than the limit of 1e\+15 cd") as e:
        usdies.read_profile(b"TILT=NONE\n1 1000 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n1 2e15\n",
                            format="ies")
    assert (e.value.line, e.value.column, e.value.code) == (5, 3, "too-large")
    lines = _ldt_lines()
    lines[-3] = b"2e15"
    with pytest.raises(usdies.LimitError, match=r"intensity '2e15' cd/klm x the first lamp "
                       r"set's flux .* lm \(line 29\) / 1000 x the conversion factor 1 "
                       r"\(line 24\) is .* cd, more than the limit of 1e\+15 cd") as e:
        usdies.read_profile(b"\r\n".join(lines), format="eulumdat")
    assert e.value.line == len(lines) - 2 and e.value.code == "too-large"


def test_a_scale_that_overflows_is_reported_as_such_in_both_readers() -> None:
    with pytest.raises(usdies.LimitError, match=r"candela scale \(multiplier x ballast "
                       r"factor x ballast-lamp factor\) is inf: more than the limit") as e:
        usdies.read_profile(b"TILT=NONE\n1 1000 1e300 2 1 1 2 0 0 0 1e300 1 0\n0 90\n0\n"
                            b"1 2\n", format="ies")
    assert e.value.line == 2 and e.value.code == "too-large"
    lines = _ldt_lines()
    lines[23] = b"1e308"  # conversion factor (line 24)
    lines[28] = b"1e308"  # the first lamp set's flux (line 29)
    with pytest.raises(usdies.LimitError, match="x the conversion factor 1e\\+308 overflows") \
            as e:
        usdies.read_profile(b"\r\n".join(lines), format="eulumdat")
    assert e.value.line == 24 and e.value.code == "too-large"


def test_non_finite_numbers_are_rejected_alike() -> None:
    with pytest.raises(ParseError, match="expected a finite number, found 'nan'") as e:
        usdies.read_profile(b"TILT=NONE\n1 1000 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n1 nan\n",
                            format="ies")
    assert e.value.code == "not-finite" and (e.value.line, e.value.column) == (5, 3)
    lines = _ldt_lines()
    lines[-3] = b"inf"
    with pytest.raises(ParseError, match="expected a finite number, found 'inf'") as e:
        usdies.read_profile(b"\r\n".join(lines), format="eulumdat")
    assert e.value.code == "not-finite" and e.value.line == len(lines) - 2


# -- writers ------------------------------------------------------------------------------------
def test_write_profile_chooses_the_writer_by_suffix(tmp_path: Path) -> None:
    for src in (IES, LDT):
        p = usdies.read_profile(src)
        for name, fmt in (("out.ies", "ies"), ("out.LDT", "eulumdat"), ("out.eul", "eulumdat")):
            usdies.write_profile(p, tmp_path / name)
            q = usdies.read_profile(tmp_path / name, strict=True)
            assert q.format == fmt
            np.testing.assert_allclose(q.candela, p.candela, rtol=1e-12)


def test_write_profile_with_a_format_overrides_the_suffix(tmp_path: Path) -> None:
    p = usdies.read_profile(IES)
    usdies.write_profile(p, tmp_path / "out.dat", format="eulumdat")
    q = usdies.read_profile(tmp_path / "out.dat")  # unclaimed suffix: read by content
    assert q.format == "eulumdat"
    usdies.write_profile(p, tmp_path / "out.ldt", "IES")  # explicit wins, case-insensitive
    assert usdies.read_profile(tmp_path / "out.ldt", format="ies") == p


def test_write_profile_refuses_what_it_cannot_choose(tmp_path: Path) -> None:
    p = usdies.read_profile(IES)
    with pytest.raises(FormatError, match=r"no format claims the suffix '\.txt'"):
        usdies.write_profile(p, tmp_path / "out.txt")
    with pytest.raises(FormatError, match="unknown format 'csv'"):
        usdies.write_profile(p, tmp_path / "out.ies", format="csv")
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("kind", ["type-b", "partial", "no-flux"])
def test_write_ldt_raises_write_error_naming_the_file(tmp_path: Path, kind: str) -> None:
    v = [0.0, 45.0, 90.0]
    if kind == "type-b":
        p = usdies.make_profile(v, [-90.0, 0.0, 90.0], np.ones((3, 3)), lumens_per_lamp=1000,
                                photometric_type=usdies.PhotometricType.B)
        words = "type C photometry only"
    elif kind == "partial":
        p = usdies.make_profile(v, [0.0, 30.0], np.ones((2, 3)), lumens_per_lamp=1000)
        words = "symmetry partial, which cannot be written as EULUMDAT"
    else:
        p = usdies.make_profile(v, [0.0], np.ones((1, 3)), lumens_per_lamp=0.0)
        words = "lamp flux must be > 0 lm"
    out = tmp_path / "out.ldt"
    with pytest.raises(WriteError, match=words) as e:
        usdies.write_ldt(p, out)
    assert isinstance(e.value, UsdiesError) and not isinstance(e.value, ValueError)
    assert e.value.path == str(out) and str(e.value).startswith(f"{out}: ")
    with pytest.raises(WriteError):
        usdies.write_profile(p, out)
    assert not out.exists()


def test_the_eulumdat_header_holds_each_line_in_its_own_field() -> None:
    # every header line a value of its own, so that no two fields can be swapped unseen
    lines = LDT.read_bytes().split(b"\r\n")
    new = {13: b"581", 14: b"582", 15: b"583", 16: b"584", 17: b"585", 18: b"11", 19: b"12",
           20: b"13", 21: b"14", 22: b"95", 23: b"90", 24: b"1.5", 25: b"7", 30: b"4000K",
           31: b"80", 32: b"30", **{33 + i: b"0.%d" % (31 + i) for i in range(10)}}
    for number, value in new.items():
        lines[number - 1] = value
    p = usdies.read_profile(b"\r\n".join(lines), format="eulumdat")
    e = p.eulumdat
    assert e is not None
    text = [x.decode() for x in lines]
    assert (e.company, e.report_number, e.luminaire_name, e.luminaire_number, e.file_name,
            e.date_user) == (text[0], text[7], text[8], text[9], text[10], text[11])
    assert (e.type_indicator, e.symmetry_indicator, e.c_plane_count, e.gamma_count) == \
        (3, 4, 24, 37)
    assert (e.c_plane_step, e.gamma_step) == (15.0, 5.0)
    assert (e.luminaire_length, e.luminaire_width, e.luminaire_height) == (581, 582, 583)
    assert (e.luminous_length, e.luminous_width, e.luminous_heights) == (584, 585,
                                                                        (11, 12, 13, 14))
    assert (e.downward_flux_fraction, e.light_output_ratio) == (95, 90)
    assert (e.conversion_factor, e.measurement_tilt) == (1.5, 7)
    assert e.lamp_sets == (usdies.LampSet(1, "LED module 4000K", 4390.0, "4000K", "80", 30.0),)
    np.testing.assert_allclose(e.direct_ratios, [0.31 + 0.01 * i for i in range(10)])
    assert e.c_angles.size == 24 and e.c_angles[1] == 15 and not e.c_angles.flags.writeable
    assert p.multipliers.candela_multiplier == 1.5 and p.multipliers.flux_scale == 4.39
    assert p.multipliers.scale == 4.39 * 1.5
    assert (p.opening.width, p.opening.length) == (0.585, 0.584)
    assert p.opening.height == pytest.approx(0.0125)


# -- declared fluxes ----------------------------------------------------------------------------
def test_lamp_flux_and_luminaire_flux_say_what_the_files_declare() -> None:
    ldt, ies = usdies.read_profile(LDT), usdies.read_profile(IES)
    assert ldt.eulumdat is not None
    first = ldt.eulumdat.lamp_sets[0]
    assert usdies.lamp_flux(ldt) == abs(first.flux)
    assert usdies.luminaire_flux(ldt) == ldt.eulumdat.light_output_ratio / 100 * abs(first.flux)
    assert ies.lumens_per_lamp is not None
    assert usdies.lamp_flux(ies) == ies.lamp_count * ies.lumens_per_lamp
    assert usdies.luminaire_flux(ies) is None
    absolute = usdies.make_profile([0, 90], [0], [[10, 5]], lumens_per_lamp=None)
    assert usdies.lamp_flux(absolute) is None and usdies.luminaire_flux(absolute) is None
    table = usdies.make_profile([0, 90], [0], [[10, 5]], lamp_count=2, lumens_per_lamp=700)
    assert usdies.lamp_flux(table) == 1400


def test_declared_flux_is_gone_lamp_and_luminaire_flux_remain() -> None:
    from usdies import photometry

    assert "declared_flux" not in usdies.__all__ and not hasattr(usdies, "declared_flux")
    assert not hasattr(photometry, "declared_flux")
    assert {"lamp_flux", "luminaire_flux"} <= set(photometry.__all__)




# -- the models' quick constructors ----------------------------------------------------
def test_the_models_quick_init_takes_what_the_dataclass_init_takes() -> None:
    # the readers build a profile, its opening, multipliers, EULUMDAT header and lamp sets
    # for every file: each class's __init__ stores the fields straight away instead of
    # through object.__setattr__ one by one, with the generated one's signature
    import dataclasses
    import inspect

    from usdies.formats.source import Source
    from usdies.profile import EulumdatHeader, LuminousOpening, Multipliers, Tilt

    classes = [usdies.PhotometricProfile, usdies.Diagnostic, usdies.LampSet, LuminousOpening,
               Multipliers, Tilt, EulumdatHeader, Source]
    for cls in classes:
        params = list(inspect.signature(cls).parameters.values())
        fields = dataclasses.fields(cls)
        assert [p.name for p in params] == [f.name for f in fields], cls
        assert [p.default for p in params] == [
            inspect.Parameter.empty if f.default is dataclasses.MISSING else f.default
            for f in fields], cls
        assert cls.__init__.__qualname__ == f"{cls.__qualname__}.__init__"
    ldt, ies = usdies.read_profile(LDT), usdies.read_profile(IES)
    for p in (ldt, ies):
        for obj in (p, p.opening, p.multipliers, *p.diagnostics,
                    *((p.eulumdat, *p.eulumdat.lamp_sets) if p.eulumdat else ())):
            copy = dataclasses.replace(obj)  # type: ignore[type-var]
            assert copy == obj and list(vars(copy)) == list(vars(obj))
            with pytest.raises(dataclasses.FrozenInstanceError):
                obj.__setattr__(dataclasses.fields(obj)[0].name, None)
    with pytest.raises(TypeError, match="missing 1 required positional argument: 'wattage'"):
        usdies.LampSet(1, "LED", 1000.0, "3000K", "80")  # type: ignore[call-arg]
    assert usdies.Diagnostic("c", Severity.INFO, None, None, "m").line is None
