"""render_profile: the photometric web, the polar candela diagram and the headline figures."""

from __future__ import annotations

import builtins
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import OpenImageIO as oiio
import pytest
from corpus import ROOT

import usdies
from usdies import PhotometricType, make_profile
from usdies.photometry import beam_angles, luminous_flux, max_intensity
from usdies.render.profile import (
    ProfileFigures,
    _file_name,
    _luminaire_name,
    render_profile,
    web_points,
)
from usdies.render.profile import _web_mesh as web_mesh

SMALL = (800, 400)
RED = np.array([0xC6, 0x28, 0x28])    # the C0-C180 curve
BLUE = np.array([0x15, 0x65, 0xC0])   # the C90-C270 curve


def gaussian_spot(sigma: float = 8.0, peak: float = 1000.0) -> usdies.PhotometricProfile:
    """A rotational spot centred on nadir, intensity peak x exp(-gamma^2 / 2 sigma^2), a pure
    downlight (zero from gamma 90 on)."""
    g = np.arange(0.0, 180.5, 1.0)
    cd = np.where(g < 90.0, peak * np.exp(-0.5 * (g / sigma) ** 2), 0.0)
    return make_profile(g, [0.0], cd[None, :], lumens_per_lamp=1000.0,
                        keywords=(("LUMINAIRE", "Gaussian spot"),))


def lobe(c0: float, g0: float, width: float = 15.0, peak: float = 2000.0
         ) -> usdies.PhotometricProfile:
    """A full 0..360 type C profile: one Gaussian lobe around (C0, gamma0), degrees."""
    g = np.arange(0.0, 180.5, 5.0)
    c = np.arange(0.0, 360.0, 5.0)
    cr, gr = np.radians(c)[:, None], np.radians(g)[None, :]
    d = np.stack(np.broadcast_arrays(np.sin(gr) * np.cos(cr), np.sin(gr) * np.sin(cr),
                                     -np.cos(gr)), axis=-1)
    c0r, g0r = np.radians(c0), np.radians(g0)
    d0 = np.array([np.sin(g0r) * np.cos(c0r), np.sin(g0r) * np.sin(c0r), -np.cos(g0r)])
    angle = np.degrees(np.arccos(np.clip(d @ d0, -1.0, 1.0)))
    return make_profile(g, c, peak * np.exp(-0.5 * (angle / width) ** 2))


def type_b_flood() -> usdies.PhotometricProfile:
    """A type B floodlight, horizontal and vertical angles -90..90, aimed 20 degrees up V."""
    v = np.arange(-90.0, 90.5, 5.0)
    h = np.arange(-90.0, 90.5, 5.0)
    vv, hh = np.meshgrid(v, h)
    cd = 3000.0 * np.exp(-0.5 * ((vv - 20.0) / 15.0) ** 2 - 0.5 * (hh / 30.0) ** 2)
    return make_profile(v, h, cd, photometric_type=PhotometricType.B,
                        keywords=(("LUMINAIRE", "Type B flood"),))


def read_rgb(path: Path) -> np.ndarray[Any, Any]:
    """The image as written, read back through OpenImageIO: (height, width, channels) uint8."""
    inp = oiio.ImageInput.open(str(path))
    assert inp is not None, oiio.geterror()
    try:
        pixels = inp.read_image(format="uint8")
    finally:
        inp.close()
    assert pixels is not None
    return np.asarray(pixels)


def assert_figures(fig: ProfileFigures, profile: usdies.PhotometricProfile, path: Path) -> None:
    beam, field = beam_angles(profile), beam_angles(profile, 0.1)
    assert fig.path == str(path)
    assert fig.max_intensity == max_intensity(profile)
    assert fig.flux == luminous_flux(profile).value
    assert (fig.beam_c0_c180, fig.beam_c90_c270) == (beam.c0_c180, beam.c90_c270)
    assert (fig.field_c0_c180, fig.field_c90_c270) == (field.c0_c180, field.c90_c270)


def assert_image(path: Path, size: tuple[int, int]) -> np.ndarray[Any, Any]:
    rgb = read_rgb(path)
    assert rgb.shape[1::-1] == size
    assert rgb.shape[2] in (3, 4)
    grey = rgb[:, :, :3].astype(np.float64).mean(axis=2)
    assert grey.var() > 100.0                      # not blank: drawn on a white page
    assert (grey > 250).mean() > 0.5               # mostly white paper...
    assert (grey < 100).mean() > 0.005             # ...with dark text and lines on it
    assert not [p for p in os.listdir(path.parent) if p.endswith(".tmp") or
                p.startswith(".usdies-")], "a temporary file was left behind"
    return rgb


def curve_pixels(rgb: np.ndarray[Any, Any], colour: np.ndarray[Any, Any]
                 ) -> tuple[np.ndarray[Any, Any], np.ndarray[Any, Any]]:
    """Columns and rows of the pixels drawn in a curve's colour (in the polar panel)."""
    w = rgb.shape[1]
    band = rgb[:, int(0.36 * w):int(0.76 * w), :3].astype(int)
    rows, cols = np.nonzero(np.abs(band - colour).max(axis=2) < 40)
    return cols + int(0.36 * w), rows


# -- web_points -----------------------------------------------------------------------------------
def test_web_points_downlight_hangs_below_the_origin() -> None:
    spot = gaussian_spot()
    x, y, z = web_points(spot, n_c=37, n_gamma=91)
    assert x.shape == y.shape == z.shape == (37, 91)
    assert np.all(z <= 0.0)
    r = np.sqrt(x * x + y * y + z * z)
    assert r.max() == pytest.approx(1.0)
    i, j = np.unravel_index(np.argmax(r), r.shape)
    assert (x[i, j], y[i, j], z[i, j]) == pytest.approx((0.0, 0.0, -1.0), abs=1e-12)
    assert np.all(r[:, -1] == 0.0)                 # nothing upwards
    # the drawn mesh (what the renderer hands to matplotlib) lies below z = 0 as well
    quads, normals, radius = web_mesh(x, y, z)
    assert len(quads) > 100
    assert np.all(quads[..., 2] <= 1e-12)
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0)
    assert np.all((radius >= 0.0) & (radius <= 1.0))


def test_web_points_office_downlight_below_z0_where_it_emits_down() -> None:
    prof = usdies.read_profile(ROOT / "stages" / "profiles" / "office_downlight.ies")
    x, y, z = web_points(prof, n_c=19, n_gamma=37)   # 10 and 5 degree steps
    r = np.sqrt(x * x + y * y + z * z)
    i, j = np.unravel_index(np.argmax(r), r.shape)
    assert j == 0 and z[i, j] == pytest.approx(-1.0)   # brightest at nadir (773 cd)
    assert np.all(z[:, :19] <= 0.0)                    # gamma 0..90: the downward web
    assert np.all(z[:, 19:] >= 0.0)                    # its small uplight lobe is above


@pytest.mark.parametrize(("c0", "axis"), [(90.0, (0.0, 1.0, 0.0)), (0.0, (1.0, 0.0, 0.0)),
                                          (180.0, (-1.0, 0.0, 0.0)), (270.0, (0.0, -1.0, 0.0))])
def test_web_points_frame_c_planes(c0: float, axis: tuple[float, float, float]) -> None:
    """Brightest at (C, gamma 90): the web's largest radius lies along that horizontal axis
    (C0 = +X, C90 = +Y)."""
    x, y, z = web_points(lobe(c0, 90.0), n_c=73, n_gamma=91)
    r = np.sqrt(x * x + y * y + z * z)
    i, j = np.unravel_index(np.argmax(r), r.shape)
    assert (x[i, j], y[i, j], z[i, j]) == pytest.approx(axis, abs=1e-9)
    assert r.max() == pytest.approx(1.0)


def test_web_points_type_b_uses_the_light_frame() -> None:
    """Type B V turns about +Y from nadir towards +X: a flood aimed 20 degrees up V points
    its web 20 degrees from -Z towards +X."""
    x, y, z = web_points(type_b_flood(), n_c=73, n_gamma=91)
    r = np.sqrt(x * x + y * y + z * z)
    i, j = np.unravel_index(np.argmax(r), r.shape)
    d = np.array([x[i, j], y[i, j], z[i, j]]) / r[i, j]
    expected = np.array([np.sin(np.radians(20.0)), 0.0, -np.cos(np.radians(20.0))])
    assert d == pytest.approx(expected, abs=1e-9)


def test_web_points_dark_profile_and_bad_counts() -> None:
    dark = make_profile([0.0, 90.0], [0.0], [[0.0, 0.0]])
    x, y, z = web_points(dark, n_c=5, n_gamma=5)
    assert not np.any(x) and not np.any(y) and not np.any(z)
    with pytest.raises(ValueError):
        web_points(dark, n_c=1)


# -- render_profile -------------------------------------------------------------------------------
def test_render_rotational_spot(tmp_path: Path) -> None:
    spot = gaussian_spot()
    out = tmp_path / "spot.png"
    fig = render_profile(spot, out)
    assert_figures(fig, spot, out)
    assert fig.beam_c0_c180 == pytest.approx(2 * 8.0 * np.sqrt(2 * np.log(2)), abs=0.1)
    rgb = assert_image(out, (1600, 800))
    # polar diagram, nadir down: the spot's curves run from the centre to the bottom ring
    cols, rows = curve_pixels(rgb, RED)
    low = rows > 0.5 * rgb.shape[0]
    assert low.sum() > 100        # the blue dashes cover part of it; above is the legend
    cols = cols[low]
    assert abs(np.median(cols) - (cols.min() + cols.max()) / 2) < 5   # symmetric about nadir
    assert cols.max() - cols.min() < 0.1 * rgb.shape[1]              # a narrow beam
    # the same input gives the same bytes
    again = tmp_path / "again.png"
    render_profile(spot, again)
    assert out.read_bytes() == again.read_bytes()


def test_render_asymmetric_polar_orientation(tmp_path: Path) -> None:
    """C0 is drawn to the right of the nadir line and C180 to the left; downward light below
    the centre and upward light above it; C90-C270 likewise in its own colour."""
    centres = {}
    for name, (c0, g0) in {"c0": (0.0, 40.0), "c180": (180.0, 40.0), "up": (0.0, 140.0),
                           "c90": (90.0, 40.0), "c270": (270.0, 40.0)}.items():
        prof = lobe(c0, g0)
        assert prof.symmetry is usdies.Symmetry.NONE
        out = tmp_path / f"{name}.png"
        assert_figures(render_profile(prof, out, size=SMALL), prof, out)
        rgb = assert_image(out, SMALL)
        colour = BLUE if name in ("c90", "c270") else RED
        cols, rows = curve_pixels(rgb, colour)
        assert rows.size > 50, name
        centres[name] = (float(np.mean(cols)), float(np.mean(rows)))
    assert centres["c0"][0] > centres["c180"][0] + 40
    assert centres["c90"][0] > centres["c270"][0] + 40
    assert centres["up"][1] < centres["c0"][1] - 40       # image rows grow downwards


def test_render_type_b(tmp_path: Path) -> None:
    flood = type_b_flood()
    out = tmp_path / "flood.png"
    fig = render_profile(flood, out, size=(1000, 500))
    assert_figures(fig, flood, out)
    # aimed off nadir, the beam is measured about its own axis (the IES/CIE rule): the
    # Gaussian's full width at half maximum, 2 x 15 x sqrt(2 ln 2) degrees
    assert fig.beam_c0_c180 == pytest.approx(2 * 15 * np.sqrt(2 * np.log(2)), rel=3e-3)
    assert fig.field_c90_c270 is not None
    assert_image(out, (1000, 500))


def test_render_example_profiles(tmp_path: Path) -> None:
    folder = ROOT / "stages" / "profiles"
    files = sorted(folder.glob("*.ies")) + sorted(folder.glob("*.ldt"))
    assert len([f for f in files if f.suffix == ".ies"]) >= 4
    for f in files:
        prof = usdies.read_profile(f)
        out = tmp_path / f"{f.name}.png"
        fig = render_profile(prof, out, size=SMALL)
        assert_figures(fig, prof, out)
        assert_image(out, SMALL)
        assert fig.max_intensity == prof.max_candela > 0
        assert fig.flux > 0
        assert _file_name(prof) == f.name
        expected = prof.keyword("LUMINAIRE") or (prof.eulumdat.luminaire_name
                                                 if prof.eulumdat else None)
        assert expected and _luminaire_name(prof) == expected.strip()
    assert _luminaire_name(gaussian_spot()) == "Gaussian spot"
    assert _luminaire_name(lobe(0.0, 0.0)) == _file_name(lobe(0.0, 0.0)) == "-"


def test_render_replaces_an_existing_file(tmp_path: Path) -> None:
    out = tmp_path / "p.png"
    out.write_bytes(b"old")
    render_profile(gaussian_spot(), out, size=SMALL)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(os.listdir(tmp_path)) == ["p.png"]


def test_render_errors(tmp_path: Path) -> None:
    with pytest.raises(usdies.UsdiesError, match="does not exist"):
        render_profile(gaussian_spot(), tmp_path / "missing" / "p.png", size=SMALL)
    with pytest.raises(ValueError, match="at least"):
        render_profile(gaussian_spot(), tmp_path / "p.png", size=(100, 50))
    assert os.listdir(tmp_path) == []


def test_missing_matplotlib_says_what_to_install(tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    real_import = builtins.__import__

    def no_matplotlib(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    with pytest.raises(usdies.UsdiesError, match=r"install 'usdies\[chart\]'"):
        render_profile(gaussian_spot(), tmp_path / "p.png")
    assert os.listdir(tmp_path) == []


def test_package_imports_without_matplotlib() -> None:
    code = ("import sys; sys.modules['matplotlib'] = None; sys.modules['mpl_toolkits'] = None\n"
            "import usdies.render.profile as m\n"
            "x, y, z = m.web_points(__import__('usdies').make_profile([0, 90], [0], [[1, 0]]))\n"
            "assert x.shape == (m.WEB_C_SAMPLES, m.WEB_GAMMA_SAMPLES)\n"
            "assert 'matplotlib' not in [k for k, v in sys.modules.items() if v is not None]\n")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
