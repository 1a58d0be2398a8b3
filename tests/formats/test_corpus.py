"""Every real file of ../shared/photometry: read leniently, invariants hold, broken files fail
at the right line, and what usdies writes reads back equal."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from corpus import CORPUS, corpus_file, corpus_files, require_corpus

import usdies
from usdies import ParseError, PhotometricType, Symmetry

# The deliberately broken files of the corpus, and the line each error must name.
BROKEN = {
    # "file format error" where the numeric records should start
    "NVIDIA__MDL-SDK/src__io__scene__mdl_elements__resources__test_file_format_error.ies": 3,
    # UTF-16BE "123": not a photometric file
    "globallightingdata__gldf.net/src__Gldf.Net.Tests__TestData__Container__"
    "GldfWithCodepage850.gldf__zip__ldc__cp850-named-member.ldt": 1,
    # placeholders of NUL bytes
    "globallightingdata__gldf.net/src__Gldf.Net.Tests__TestData__Container__"
    "GldfWithFiles.gldf__zip__ldc__lvk.ies": 1,
    "globallightingdata__gldf.net/src__Gldf.Net.Tests__TestData__Container__"
    "GldfWithFiles.gldf__zip__ldc__lvk.ldt": 1,
}

FILES = corpus_files()
IDS = [str(p.relative_to(p.parent.parent.parent)) for p in FILES]
GOOD = [p for p in FILES if f"{p.parent.name}/{p.name}" not in BROKEN]


def test_corpus_is_there() -> None:
    require_corpus()
    assert len(FILES) >= 280, f"expected the full corpus, found {len(FILES)} files"


def test_every_file_parses_but_the_deliberately_broken_ones() -> None:
    require_corpus()
    ok = 0
    for p in FILES:
        try:
            usdies.read_profile(p)
            ok += 1
        except ParseError:
            pass
    # the only failures allowed are the deliberately broken files
    assert ok == len(FILES) - len(BROKEN)
    assert ok / len(FILES) > 0.985


def check_invariants(p: usdies.PhotometricProfile) -> None:
    v, h, c = p.vertical_angles, p.horizontal_angles, p.candela
    assert v.ndim == 1 and h.ndim == 1 and v.size >= 1 and h.size >= 1
    assert c.shape == (h.size, v.size)
    assert np.all(np.diff(v) > 0) and np.all(np.diff(h) > 0)
    assert np.all(np.isfinite(c)) and np.all(c >= 0)
    assert not c.flags.writeable and not v.flags.writeable and not h.flags.writeable
    if p.photometric_type is PhotometricType.C:
        assert v[0] >= 0 and v[-1] <= 180 and h[0] >= 0 and h[-1] <= 360
    else:
        assert v[0] >= -90 and v[-1] <= 90 and h[0] >= -90 and h[-1] <= 90
    expected_sym = {
        Symmetry.ROTATIONAL: lambda: h.size == 1,
        Symmetry.QUADRANT: lambda: (h[0], h[-1]) == (0, 90),
        Symmetry.BILATERAL_0_180: lambda: (h[0], h[-1]) == (0, 180),
        Symmetry.BILATERAL_90_270: lambda: (h[0], h[-1]) == (90, 270),
        Symmetry.NONE: lambda: (h[0] in (0, -90) and h[-1] > 180) or (h[0], h[-1]) == (-90, 90),
        Symmetry.LATERAL: lambda: (h[0], h[-1]) == (0, 90),
        Symmetry.PARTIAL: lambda: True,
    }
    assert expected_sym[p.symmetry](), (p.symmetry, h[0], h[-1])
    assert p.lamp_count >= 0
    assert p.multipliers.scale > 0
    assert len(p.sha256) == 64
    for d in p.diagnostics:
        assert d.code and d.message
        assert d.line is None or d.line >= 1


@pytest.mark.parametrize("path", GOOD, ids=[i for i, p in zip(IDS, FILES, strict=True)
                                              if p in GOOD])
def test_reads_leniently_with_invariants(path: Path) -> None:
    p = usdies.read_profile(path)
    check_invariants(p)
    assert p.source_path == str(path)
    assert p.format == ("eulumdat" if path.suffix.lower() == ".ldt" else "ies")


@pytest.mark.parametrize("rel,line", sorted(BROKEN.items()))
def test_broken_files_raise_at_the_right_line(rel: str, line: int) -> None:
    path = corpus_file(rel)
    with pytest.raises(ParseError) as info:
        usdies.read_profile(path)
    assert info.value.line == line
    assert info.value.path == str(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize("path", GOOD, ids=[i for i, p in zip(IDS, FILES, strict=True)
                                              if p in GOOD])
def test_write_read_round_trip(path: Path, tmp_path: Path) -> None:
    p = usdies.read_profile(path)
    out = tmp_path / "round.ies"
    usdies.write_ies(p, out)
    q = usdies.read_profile(out, strict=True)
    assert q == p
    np.testing.assert_array_equal(q.candela, p.candela)
    assert q.version == "LM-63-2019"
    assert q.multipliers.scale == 1.0
    if p.format == "ies":
        # every keyword kept in order; the writer only appends missing required ones
        assert q.keywords[: len(p.keywords)] == p.keywords


def test_corpus_folder_constant_points_at_shared() -> None:
    require_corpus()
    assert (CORPUS / "MANIFEST.tsv").is_file()
