"""docs/adding-a-format.md, run: the page's Gamma CSV module registers a format that
read_profile reads to the analytic intensity and flux, imported here and through an entry
point of a distribution installed for the test (in a fresh interpreter, where the plugins
load on the first lookup of a format); a broken plugin is a warning naming it, not a failure
of every read; the registry refuses what would make two formats one.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import re
import subprocess
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path

import pytest

import usdies
from usdies import FormatError, FormatPluginError, FormatPluginWarning, ParseError, Severity
from usdies.formats import Format, register_format, unregister_format

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "adding-a-format.md"
MODULE_LINE = "# studio_formats/gamma_csv.py"
IES = ROOT / "stages" / "profiles" / "office_downlight.ies"


def blocks() -> list[tuple[str, str]]:
    """(language, text) of each fenced code block of the page, in order."""
    return re.findall(r"^```(\w*)\n(.*?)^```$", DOC.read_text(encoding="utf-8"),
                      flags=re.MULTILINE | re.DOTALL)


def block(language: str, first_line: str | None = None) -> str:
    """The page's one block in `language` (whose first line is `first_line`, if given)."""
    found = [text for lang, text in blocks() if lang == language
             and (first_line is None or text.splitlines()[0] == first_line)]
    assert len(found) == 1, (language, first_line, len(found))
    return found[0]


def usage_blocks() -> list[str]:
    """The page's Python blocks but the module: what a user types."""
    return [text for lang, text in blocks()
            if lang == "python" and text.splitlines()[0] != MODULE_LINE]


def analytic(gamma: float) -> float:
    """The sample's intensity, candela: 1800 x (1 - gamma / 180)."""
    return 1800.0 * (1.0 - gamma / 180.0)


FLUX = 3600.0 * math.pi
"""The sample's flux, lumens: 2 pi x 1800 x the integral of (1 - g / pi) sin g over 0..pi."""


def install_studio(folder: Path) -> Path:
    """The page's module as the package studio_formats in `folder`, and its sample file as
    `folder`/spot.gcsv; returns the sample's path."""
    package = folder / "studio_formats"
    package.mkdir()
    (package / "__init__.py").write_text("", encoding="utf-8")
    (package / "gamma_csv.py").write_text(block("python", MODULE_LINE), encoding="utf-8")
    sample = folder / "spot.gcsv"
    sample.write_text(block("text"), encoding="utf-8")
    return sample


@pytest.fixture
def studio(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """The page's package importable from `tmp_path` (the current folder, with spot.gcsv);
    the registry and sys.modules left as they were found."""
    sample = install_studio(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    before = usdies.format_names()
    try:
        yield sample
    finally:
        for name in ("studio_formats.gamma_csv", "studio_formats"):
            sys.modules.pop(name, None)
        for name in set(usdies.format_names()) - set(before):
            unregister_format(name)
        assert usdies.format_names() == before


def test_the_page_walks_through_the_sample_the_module_and_the_entry_point() -> None:
    assert [lang for lang, _ in blocks()] == ["text", "python", "python", "toml"]
    assert "gamma,candela" in block("text").splitlines()


def line_of(text: str, line: str) -> int:
    """The 1-based number of `line` in `text`."""
    return text.splitlines().index(line) + 1


def test_the_pages_usage_runs_and_prints_the_analytic_figures(
        studio: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for text in usage_blocks():
        exec(compile(text, str(DOC), "exec"), {"__name__": "adding_a_format_usage"})
    intensity, flux = capsys.readouterr().out.split()
    assert float(intensity) == analytic(45.0) == 1350.0
    assert float(flux) == pytest.approx(FLUX, rel=1e-12)


def test_the_pages_format_reads_to_the_analytic_intensity_and_flux(studio: Path) -> None:
    import studio_formats.gamma_csv  # noqa: F401  (registers the format)

    assert usdies.format_names() == ("ies", "eulumdat", "tm33", "gamma-csv")
    assert usdies.format_for_path("a/b/SPOT.GCSV") == "gamma-csv"
    p = usdies.read_profile(studio)
    assert (p.format, p.version, p.symmetry) == ("gamma-csv", "gamma-csv",
                                                 usdies.Symmetry.ROTATIONAL)
    assert p.absolute_photometry and p.diagnostics == () and p.source_path == str(studio)
    assert p.sha256 == hashlib.sha256(studio.read_bytes()).hexdigest()
    for c in (0.0, 45.0, 200.0):
        for gamma in (0.0, 15.0, 45.0, 90.0, 137.5, 180.0):
            assert usdies.intensity_at(p, c, gamma) == pytest.approx(analytic(gamma),
                                                                     rel=1e-14, abs=1e-9)
    assert usdies.luminous_flux(p).value == pytest.approx(FLUX, rel=1e-12)
    # by its content, where nothing names it; the same profile from a file object
    data = studio.read_bytes()
    assert usdies.read_profile(data) == p and usdies.read_profile(data).format == "gamma-csv"
    assert usdies.read_profile(io.BytesIO(data), format="GAMMA-CSV") == p
    with pytest.raises(FormatError) as unknown:
        usdies.read_profile(b"no format at all")
    assert "gamma-csv (Gamma CSV (gamma,candela lines, rotationally symmetric): .gcsv)" in \
        str(unknown.value)


def test_the_pages_reader_names_the_line_and_records_what_it_recovers(studio: Path) -> None:
    import studio_formats.gamma_csv  # noqa: F401

    good = block("text")
    with pytest.raises(ParseError, match=f"<data>:{line_of(good, '60,1200')}: expected "
                                         "gamma,candela, found '60;1200'"):
        usdies.read_profile(good.replace("60,1200", "60;1200").encode(), format="gamma-csv")
    negative = good.replace("150,300", "150,-3").encode()
    p = usdies.read_profile(negative, format="gamma-csv")
    (d,) = p.diagnostics
    assert (d.code, d.severity, d.line) == ("negative-candela", Severity.ERROR,
                                            line_of(good, "150,300"))
    assert p.candela[0].tolist() == [1800, 1500, 1200, 900, 600, 0, 0]
    with pytest.raises(ParseError, match="strict mode"):
        usdies.read_profile(negative, format="gamma-csv", strict=True)


def test_the_pages_reader_fills_the_luminaire_metadata_that_the_rest_of_usdies_reads(
        studio: Path) -> None:
    import studio_formats.gamma_csv  # noqa: F401

    from usdies.cli.inspect import profile_summary

    p = usdies.read_profile(studio)
    assert p.luminaire == usdies.Luminaire(name="Spot 1800", manufacturer="Studio Lights")
    summary = profile_summary(p)
    assert (summary["luminaire"], summary["manufacturer"]) == ("Spot 1800", "Studio Lights")
    assert summary["lamp_flux_lm"] is None and summary["luminaire_flux_lm"] is None


def test_a_format_without_a_writer_says_so_and_the_others_write_its_profiles(
        studio: Path) -> None:
    import studio_formats.gamma_csv  # noqa: F401

    p = usdies.read_profile(studio)
    with pytest.raises(FormatError, match=re.escape("'gamma-csv' (Gamma CSV) is read, not "
                                                    "written; the formats written: ies, "
                                                    "eulumdat")):
        usdies.write_profile(p, studio.with_name("out.gcsv"))
    for suffix in (".ies", ".ldt"):   # to the formats that write, its metadata with it
        out = studio.with_name("out" + suffix)
        usdies.write_profile(p, out)
        back = usdies.read_profile(out)
        assert back == p and back.format == usdies.format_for_path(out)
        assert (back.luminaire.name, back.luminaire.manufacturer) == ("Spot 1800",
                                                                     "Studio Lights")
    assert b"[MANUFAC] Studio Lights\r\n[LUMINAIRE] Spot 1800\r\n" in \
        studio.with_name("out.ies").read_bytes()


def test_the_entry_point_of_an_installed_distribution_loads_on_the_first_lookup(
        tmp_path: Path) -> None:
    """The page's module, installed as the distribution its pyproject describes (a
    dist-info folder with the entry point), beside a broken plugin; a fresh interpreter
    imports usdies, then reads."""
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    site = tmp_path / "site"
    site.mkdir()
    sample = install_studio(site)
    project = tomllib.loads(block("toml"))["project"]
    points = project["entry-points"]["usdies.formats"]
    assert points == {"gamma-csv": "studio_formats.gamma_csv"}
    distribution(site, project["name"], project["version"], points)
    (site / "broken_formats").mkdir()
    (site / "broken_formats" / "__init__.py").write_text("", encoding="utf-8")
    (site / "broken_formats" / "oops.py").write_text(
        'raise ImportError("needs the studio licence server")\n', encoding="utf-8")
    distribution(site, "broken-formats", "0.1", {"broken": "broken_formats.oops"})
    script = f"""
import json, sys, warnings
warnings.simplefilter("always")
with warnings.catch_warnings(record=True) as caught:
    import usdies
    out = {{"at_import": "studio_formats.gamma_csv" in sys.modules}}
    out["names"] = usdies.format_names()
    p = usdies.read_profile({str(sample)!r})
    out["format"] = p.format
    out["i45"] = float(usdies.intensity_at(p, 0.0, 45.0))
    out["flux"] = usdies.luminous_flux(p).value
    out["ies"] = usdies.read_profile({str(IES)!r}).format
    try:
        usdies.read_profile(b"1 2 3", format="broken")
    except usdies.FormatError as exc:
        out["unknown"] = str(exc)
out["warnings"] = [(w.category.__name__, str(w.message)) for w in caught]
print(json.dumps(out))
"""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(site), env.get("PYTHONPATH")]))
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         env=env, cwd=tmp_path, timeout=120)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout.splitlines()[-1])
    assert out["at_import"] is False                      # lazily: not on import usdies
    assert out["names"] == ["ies", "eulumdat", "tm33", "gamma-csv"]
    assert out["format"] == "gamma-csv" and out["ies"] == "ies"
    assert out["i45"] == 1350.0 and out["flux"] == pytest.approx(FLUX, rel=1e-12)
    ((category, message),) = out["warnings"]
    assert category == "FormatPluginWarning"
    assert "format plugin 'broken' (broken_formats.oops, from broken-formats 0.1) could not " \
        "be loaded" in message and "ImportError: needs the studio licence server" in message
    assert out["unknown"].startswith("unknown format 'broken'; supported formats: ies (")
    assert "format plugins that could not be loaded: format plugin 'broken'" in out["unknown"]


def distribution(site: Path, name: str, version: str, points: dict[str, str]) -> None:
    """An installed distribution's metadata in `site`: its name, version and entry points
    of the group usdies.formats, as pip writes them."""
    info = site / f"{name.replace('-', '_')}-{version}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n",
                                   encoding="utf-8")
    (info / "entry_points.txt").write_text(
        "[usdies.formats]\n" + "".join(f"{k} = {v}\n" for k, v in points.items()),
        encoding="utf-8")


# -- the registry's own rules -------------------------------------------------------------------
def sniff_nothing(head: bytes) -> bool:
    return False


def read_nothing(source: usdies.formats.Source, *, strict: bool = False) -> \
        usdies.PhotometricProfile:
    raise TypeError("a bug in the plugin")


@pytest.fixture
def restore() -> Iterator[None]:
    """Whatever a test registers is taken out again."""
    before = usdies.format_names()
    try:
        yield
    finally:
        for name in set(usdies.format_names()) - set(before):
            unregister_format(name)


@pytest.mark.parametrize("fields, match", [
    ({"name": "ies"}, "'ies' is registered already"),
    ({"suffixes": (".ldt",)}, r"\.ldt is claimed by format 'eulumdat' \(EULUMDAT\) already"),
    ({"name": "Mine"}, "lower case"),
    ({"suffixes": ("mine",)}, "lower-case endings with their dot"),
    ({"suffixes": ".mine"}, "lower-case endings with their dot"),
    ({"read": None}, "read must be callable"),
    ({"write": "no"}, "write must be callable, or None"),
])
def test_the_registry_refuses_what_would_make_two_formats_one(
        restore: None, fields: dict[str, object], match: str) -> None:
    args: dict[str, object] = {"name": "mine", "title": "Mine", "description": "Mine",
                               "suffixes": (".mine",), "sniff": sniff_nothing,
                               "read": read_nothing, **fields}
    with pytest.raises(ValueError, match=match):
        register_format(Format(**args))  # type: ignore[arg-type]
    assert usdies.format_names() == ("ies", "eulumdat", "tm33")


def test_registering_the_same_format_again_does_nothing_and_unregistering_undoes_it(
        restore: None) -> None:
    fmt = Format("mine", "Mine", "Mine", (".mine",), sniff_nothing, read_nothing)
    assert register_format(fmt) is fmt and register_format(fmt) is fmt
    assert usdies.format_names() == ("ies", "eulumdat", "tm33", "mine") and fmt.write is None
    assert unregister_format("mine") is fmt
    assert usdies.format_names() == ("ies", "eulumdat", "tm33")
    with pytest.raises(FormatError, match="unknown format 'mine'"):
        unregister_format("mine")


def test_a_plugin_reader_that_breaks_names_itself_and_the_file(restore: None) -> None:
    register_format(Format("mine", "Mine", "Mine", (".mine",), sniff_nothing, read_nothing))
    with pytest.raises(FormatPluginError) as caught:
        usdies.read_profile(b"data", format="mine")
    assert str(caught.value) == ("<data>: the reader of format 'mine' (registered by "
                                 "test_adding_a_format) failed: TypeError: a bug in the plugin")
    assert isinstance(caught.value.__cause__, TypeError)
    assert usdies.read_profile(IES).format == "ies"   # every other format reads as ever


def test_a_plugin_sniffer_that_raises_is_taken_as_no_and_said_once(restore: None) -> None:
    def sniff_badly(head: bytes) -> bool:
        raise RuntimeError("sniffer bug")

    register_format(Format("mine", "Mine", "Mine", (".mine",), sniff_badly, read_nothing))
    said = re.escape("the sniffer of format 'mine' (registered by test_adding_a_format) "
                     "raised RuntimeError")
    with pytest.warns(FormatPluginWarning, match=said), \
            pytest.raises(FormatError, match="cannot tell the format"):
        usdies.read_profile(b"neither IES nor EULUMDAT")

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(FormatError):
            usdies.read_profile(b"neither IES nor EULUMDAT")
        assert usdies.read_profile(IES.read_bytes()).format == "ies"   # sniffed first
