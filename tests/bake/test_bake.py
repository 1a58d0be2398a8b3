"""Baking profile textures: the 1D definition, auto choices, stability at the edges, bytes."""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest
from corpus import corpus_files, require_corpus
from scipy import integrate

import usdies
from usdies import UsdiesError, make_profile
from usdies.bake import choose_bake
from usdies.photometry import intensity_at, luminous_flux, mean_over_c


def read_texture(path: str) -> tuple[np.ndarray, dict[str, str]]:
    buf = oiio.ImageBuf(path)
    spec = buf.spec()
    pixels = buf.get_pixels(oiio.FLOAT)[:, :, 0].astype(np.float64)
    meta = json.loads(spec.getattribute("ImageDescription"))
    return pixels, meta


def spot(sigma_deg: float = 8.0, base: float = 0.0,
         peak: float = 1000.0) -> usdies.PhotometricProfile:
    v = np.concatenate([np.arange(0, 40, 0.5), np.arange(40, 180.1, 5)])
    row = peak * np.exp(-((v / sigma_deg) ** 2)) + base * np.cos(np.radians(v)).clip(0)
    return make_profile(v, [0], row[None, :])


def asymmetric() -> usdies.PhotometricProfile:
    v = np.arange(0, 181, 10.0)
    h = np.arange(0, 360, 20.0)
    cand = 100 + 90 * np.cos(np.radians(h))[:, None] * np.sin(np.radians(v))[None, :]
    return make_profile(v, h, cand)


def test_1d_texel_is_the_mean_over_c_of_the_intensity(tmp_path: Path) -> None:
    p = asymmetric()
    r = usdies.bake_profile(p, tmp_path / "a.exr", layout="1d", size=32, dtype="float")
    tex, meta = read_texture(r.path)
    assert tex.shape == (1, 32) and r.layout == "1d" and meta["usdies:layout"] == "1d"
    for i in (0, 7, 16, 31):
        g = (i + 0.5) * 180 / 32
        mean = integrate.quad(lambda c, g=g: float(intensity_at(p, c, g)), 0, 360,
                              limit=200)[0] / 360
        assert tex[0, i] * r.max_intensity == pytest.approx(mean, rel=1e-6)
    # the maximum a texel of 1 stands for: the peak of the C-mean curve, recorded in the file
    assert float(meta["usdies:maxIntensity"]) == r.max_intensity
    assert r.max_intensity < p.max_candela
    assert tex.max() == pytest.approx(1.0, abs=1e-6)


def test_1d_curve_integrates_to_the_profile_flux() -> None:
    p = asymmetric()
    _, texels = choose_bake(p, layout="1d", size=4096, dtype="float")
    g = np.radians((np.arange(4096) + 0.5) * 180 / 4096)
    curve_max = mean_over_c(p).max()
    flux = 2 * math.pi * float(np.sum(texels * curve_max * np.sin(g)) * (math.pi / 4096))
    assert flux == pytest.approx(luminous_flux(p).value, rel=1e-5)


def test_auto_picks_1d_for_symmetric_and_2d_for_asymmetric(tmp_path: Path) -> None:
    r1 = usdies.bake_profile(spot(), tmp_path / "s")
    assert r1.layout == "1d" and r1.height == 1 and r1.met_tolerance
    r2 = usdies.bake_profile(asymmetric(), tmp_path / "a")
    assert r2.layout == "2d" and r2.width == 2 * r2.height and r2.met_tolerance
    forced = usdies.bake_profile(asymmetric(), tmp_path / "f", layout="1d")
    assert forced.layout == "1d" and forced.error > 0.005      # the asymmetry a 1D cannot hold


def test_high_contrast_needs_more_than_8_bits() -> None:
    p = spot(sigma_deg=2.0, base=0.5, peak=1e5)
    choice, _ = choose_bake(p, tolerance=1e-4)
    assert choice.dtype != "uint8" and choice.error <= 1e-4
    eight, _ = choose_bake(p, tolerance=1e-4, dtype="uint8")
    assert eight.error > 1e-4                                # reported, not hidden


def test_smallest_texture_that_meets_the_tolerance() -> None:
    p = spot()
    loose, _ = choose_bake(p, tolerance=0.02)
    tight, _ = choose_bake(p, tolerance=0.001)
    assert loose.bytes < tight.bytes
    # nothing smaller at the chosen depth meets it
    smaller, _ = choose_bake(p, tolerance=0.001, size=tight.width // 2, dtype=tight.dtype)
    assert smaller.error > 0.001


def test_sparse_angles_and_light_in_one_direction_only(tmp_path: Path) -> None:
    sparse = make_profile([0, 90, 180], [0], [[300, 100, 0]])
    r = usdies.bake_profile(sparse, tmp_path / "sparse")
    assert r.met_tolerance
    needle = make_profile([0, 0.5, 1, 180], [0], [[0, 5000, 0, 0]])
    r2 = usdies.bake_profile(needle, tmp_path / "needle")
    assert r2.layout == "1d" and r2.met_tolerance and r2.width >= 512
    assert r2.flux == pytest.approx(luminous_flux(needle).value)


def test_all_zero_profile_is_a_clear_error(tmp_path: Path) -> None:
    p = make_profile([0, 90], [0], [[0, 0]])
    with pytest.raises(UsdiesError, match="every candela value is 0"):
        usdies.bake_profile(p, tmp_path / "z")
    assert not list(tmp_path.iterdir())


def test_baking_type_a_light_on_a_single_vertical_angle_is_a_usdies_error(
        tmp_path: Path) -> None:
    # found by fuzzing (tests/formats/test_fuzz.py): lit only on the plane V = 89.9, nothing
    # left after resampling to type C, and the bake divided by that zero peak (ZeroDivisionError)
    p = usdies.read_profile(b"TILT=NONE\n1 1000 1 1 3 3 2 0 0 0 1 1 0\n89.9\n0 0.2 90\n"
                            b"1 0 1\n", format="ies")
    with pytest.raises(UsdiesError, match="no light to bake"):
        usdies.bake_profile(p, tmp_path / "t", layout="2d", size=8)


@pytest.mark.parametrize("suffix,dtype", [(".png", "uint8"), (".png", "uint16"),
                                          (".exr", "half"), (".exr", "float"), (".tx", "half")])
def test_same_inputs_give_the_same_bytes(tmp_path: Path, suffix: str, dtype: str) -> None:
    p = asymmetric()
    a = usdies.bake_profile(p, tmp_path / f"a{suffix}", dtype=dtype)
    b = usdies.bake_profile(p, tmp_path / f"b{suffix}", dtype=dtype)
    da, db = Path(a.path).read_bytes(), Path(b.path).read_bytes()
    assert hashlib.sha256(da).digest() == hashlib.sha256(db).digest()
    _, meta = read_texture(a.path)
    assert meta["usdies:sourceSha256"] == p.sha256
    assert float(meta["usdies:flux"]) == pytest.approx(luminous_flux(p).value)
    assert [x.name for x in tmp_path.iterdir() if x.name.startswith(".")] == []  # no temporaries


def test_png_cannot_hold_floats(tmp_path: Path) -> None:
    with pytest.raises(UsdiesError, match="cannot hold float"):
        usdies.bake_profile(spot(), tmp_path / "x.png", dtype="float")


def test_reported_error_matches_an_independent_measurement(tmp_path: Path) -> None:
    """Read the written 2D texture back, sample it as a shader would at random directions and
    compare with the profile: the RMS over lit directions is what the bake reported."""
    p = asymmetric()
    r = usdies.bake_profile(p, tmp_path / "a.exr", layout="2d", size=16, dtype="float")
    tex, _ = read_texture(r.path)
    rng = np.random.default_rng(1)
    n = 400_000
    cosg = 1 - 2 * rng.random(n)
    g = np.degrees(np.arccos(cosg))
    c = rng.random(n) * 360
    h, w = tex.shape
    fu = c / 360 * w - 0.5
    fv = np.clip(g / 180 * h - 0.5, 0, h - 1)
    i0 = np.floor(fu).astype(int)
    j0 = np.floor(fv).astype(int)
    tu, tv = fu - i0, fv - j0
    i0 %= w
    i1 = (i0 + 1) % w
    j1 = np.minimum(j0 + 1, h - 1)
    recon = ((tex[j0, i0] * (1 - tu) + tex[j0, i1] * tu) * (1 - tv)
             + (tex[j1, i0] * (1 - tu) + tex[j1, i1] * tu) * tv) * r.max_intensity
    truth = intensity_at(p, c, g)
    lit = (truth > 0.01 * p.max_candela) | (recon > 0.01 * p.max_candela)
    rms = math.sqrt(np.mean((recon - truth)[lit] ** 2)) / p.max_candela
    assert rms == pytest.approx(r.error, rel=0.05)


def test_auto_bake_meets_its_tolerance_on_every_corpus_profile() -> None:
    require_corpus()
    done = 0
    for path in corpus_files():
        if "corpus" not in path.parts:
            continue
        try:
            p = usdies.read_profile(path)
        except usdies.ParseError:
            continue
        if p.max_candela == 0:
            continue
        choice, _ = choose_bake(p)
        assert choice.error <= 0.005, (path.name, choice)
        done += 1
    assert done >= 130


def test_a_missed_tolerance_says_why_once_and_a_met_one_says_nothing(tmp_path: Path) -> None:
    """The asymmetry a 1D texture cannot hold: the most accurate 1D texture is baked, and the
    result (and the image's metadata) carry the one sentence a report shows; its error is the
    RMS of that texture's deviation from the profile, which the sentence quotes."""
    p = asymmetric()
    r = usdies.bake_profile(p, tmp_path / "forced", layout="1d")
    assert not r.met_tolerance and r.unreachable is not None
    assert "0.005" in r.unreachable and "1D" in r.unreachable
    assert f"{r.error:.3g}" in r.unreachable and f"{r.width} x 1 {r.dtype}" in r.unreachable
    _, meta = read_texture(r.path)
    assert meta["usdies:unreachable"] == r.unreachable
    # the most accurate of every 1D size at that depth: none does better
    every = [choose_bake(p, layout="1d", size=n, dtype=r.dtype)[0].error
             for n in usdies.bake._SIZES_1D]
    assert r.error == min(every)
    forced, _ = choose_bake(spot(sigma_deg=2.0), size=8, dtype="uint8", tolerance=1e-4)
    assert forced.unreachable is not None and "forced size or depth" in forced.unreachable
    ok = usdies.bake_profile(spot(), tmp_path / "ok")
    assert ok.met_tolerance and ok.unreachable is None
    _, meta = read_texture(ok.path)
    assert "usdies:unreachable" not in meta
