"""The numpy stage renderer: exact on an analytic setup, and the baked render agrees with the
full-profile reference on the example stages."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest
from pxr import Gf, Usd, UsdGeom, UsdLux

import usdies
from usdies.cli import main
from usdies.photometry import intensity_at
from usdies.render.stage import compare, render_stage
from usdies.usd.process import process_stage
from usdies.usd.schema import apply_photometric

ROOT = Path(__file__).resolve().parents[2]


def floor_stage(path: Path, profile: Path, height: float = 2.0) -> None:
    """A grey floor 20 x 20 m, a light `height` m above its centre pointing down, a camera
    looking straight down from above the light."""
    s = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(s, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(s, 1.0)
    world = UsdGeom.Xform.Define(s, "/World")
    s.SetDefaultPrim(world.GetPrim())
    m = UsdGeom.Mesh.Define(s, "/World/Floor")
    m.CreatePointsAttr([(-10, 0, -10), (10, 0, -10), (10, 0, 10), (-10, 0, 10)])
    m.CreateFaceVertexCountsAttr([4])
    m.CreateFaceVertexIndicesAttr([0, 3, 2, 1])
    m.CreateDisplayColorAttr([Gf.Vec3f(0.5, 0.5, 0.5)])
    lt = UsdLux.SphereLight.Define(s, "/World/Light")
    x = UsdGeom.Xformable(lt.GetPrim())
    x.AddTranslateOp().Set(Gf.Vec3d(0, height, 0))
    x.AddRotateXYZOp().Set(Gf.Vec3f(-90, 0, 0))
    apply_photometric(lt.GetPrim(), file=str(profile), tolerance=0.0005)
    cam = UsdGeom.Camera.Define(s, "/World/Camera")
    cam.CreateFocalLengthAttr(18.0)
    cam.CreateHorizontalApertureAttr(36.0)
    cx = UsdGeom.Xformable(cam.GetPrim())
    cx.AddTranslateOp().Set(Gf.Vec3d(0, 6, 0))
    cx.AddRotateXYZOp().Set(Gf.Vec3f(-90, 0, 0))
    s.GetRootLayer().Save()


def test_illuminance_below_a_light_is_i_over_d_squared(tmp_path: Path) -> None:
    prof = tmp_path / "office_downlight.ies"
    shutil.copyfile(ROOT / "stages" / "profiles" / "office_downlight.ies", prof)
    floor_stage(tmp_path / "floor.usda", prof)
    process_stage(str(tmp_path / "floor.usda"), str(tmp_path / "out"))
    r = render_stage(str(tmp_path / "out" / "floor.usda"), width=81, height=81, reference=True)
    p = usdies.read_profile(prof)
    # the centre pixel looks straight down at the point under the light: E = I(0) / h^2
    assert r.hit.all()
    assert r.illuminance[40, 40] == pytest.approx(float(p.candela[0, 0]) / 4.0, rel=1e-3)
    # a point off axis: E = I(gamma) cos(gamma) / d^2 (the light's C0 is world +X)
    cam_h, focal = 6.0, 18.0
    half = 36.0 / 2 / focal * cam_h                 # half width of the view on the floor, m
    col = 40 + 20
    x = ((col + 0.5) / 81 - 0.5) * 2 * half
    d2 = x * x + 4.0
    gamma = math.degrees(math.atan2(abs(x), 2.0))
    expect = float(intensity_at(p, 0.0, gamma)) * (2.0 / math.sqrt(d2)) / d2
    assert r.illuminance[40, col] == pytest.approx(expect, rel=1e-6)
    baked = render_stage(str(tmp_path / "out" / "floor.usda"), width=81, height=81)
    assert compare(baked, r).rms_relative < 2e-3


@pytest.mark.parametrize("name", ["gallery", "street", "office"])
def test_example_stage_baked_render_matches_the_reference(name: str, tmp_path: Path) -> None:
    shutil.copytree(ROOT / "stages", tmp_path / "stages")
    report = process_stage(str(tmp_path / "stages" / f"{name}.usda"), str(tmp_path / "out"))
    assert report.ok, report.to_json()
    out = str(tmp_path / "out" / f"{name}.usda")
    baked = render_stage(out, width=240, height=135)
    ref = render_stage(out, width=240, height=135, reference=True)
    c = compare(baked, ref)
    assert c.lit_pixels > 0.3 * 240 * 135
    assert c.rms_relative < 0.01, c
    assert baked.luminance.max() > 0 and np.isfinite(baked.luminance).all()


def test_render_command_writes_images_and_prints_errors(tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    shutil.copytree(ROOT / "stages", tmp_path / "stages")
    process_stage(str(tmp_path / "stages" / "office.usda"), str(tmp_path / "out"))
    target = tmp_path / "r" / "office.png"
    assert main(["render", "stage", str(tmp_path / "out" / "office.usda"), "-o", str(target),
                 "--size", "160x90", "--compare", "--illuminance"]) == 0
    printed = capsys.readouterr().out
    assert "RMS relative error" in printed
    for suffix in ("", "-reference", "-difference", "-lux"):
        img = oiio.ImageBuf(str(tmp_path / "r" / f"office{suffix}.png"))
        assert not img.has_error and img.spec().height == 90
        px = img.get_pixels(oiio.FLOAT)
        assert float(np.std(px)) > 0.01
    assert main(["render", "stage", str(tmp_path / "stages" / "office.usda"), "-o",
                 str(tmp_path / "x.png")]) == 1            # not processed: a clear error
    assert "not processed" in capsys.readouterr().err


@pytest.mark.parametrize("target", ["usdlux", "cycles"])
def test_render_as_a_target_shows_what_its_renderers_show(tmp_path: Path, target: str) -> None:
    """A stage processed for a target and rendered --as that target (the UsdLux inputs alone:
    the IES file it was given, inputs:intensity, the target's azimuth and light-type rules)
    agrees with the reference from the full profile; rendered as the other target, the
    asymmetric street light lands mirrored or turned, far off."""
    for name in ("street_type2.ies",):
        shutil.copyfile(ROOT / "stages" / "profiles" / name, tmp_path / name)
    floor_stage(tmp_path / "floor.usda", tmp_path / "street_type2.ies")
    process_stage(str(tmp_path / "floor.usda"), str(tmp_path / "out"), target=target)
    out = str(tmp_path / "out" / "floor.usda")
    ref = render_stage(out, width=64, height=64, reference=True)
    same = compare(render_stage(out, width=64, height=64, as_target=target), ref)
    assert same.rms_relative < 0.002 if target == "usdlux" else same.rms_relative < 0.01
    other = "cycles" if target == "usdlux" else "usdlux"
    wrong = compare(render_stage(out, width=64, height=64, as_target=other), ref)
    assert wrong.rms_relative > 0.1


def test_a_package_renders_from_the_textures_inside_it(tmp_path: Path) -> None:
    shutil.copyfile(ROOT / "stages" / "profiles" / "street_type2.ies", tmp_path / "s.ies")
    floor_stage(tmp_path / "floor.usda", tmp_path / "s.ies")
    process_stage(str(tmp_path / "floor.usda"), str(tmp_path / "out"))
    assert main(["package", str(tmp_path / "out" / "floor.usda"), "-o",
                 str(tmp_path / "floor.usdz")]) == 0
    inside = render_stage(str(tmp_path / "floor.usdz"), width=48, height=48)
    loose = render_stage(str(tmp_path / "out" / "floor.usda"), width=48, height=48)
    assert inside.hit.any() and np.array_equal(inside.luminance, loose.luminance)


@pytest.mark.parametrize("target", ["usdlux", "cycles"])
def test_the_example_stages_processed_for_each_target_validate_clean(tmp_path: Path,
                                                                      target: str) -> None:
    from pxr import Usd as _Usd

    from usdies.usd.validators import validate_stage

    for name in ("gallery", "street", "office"):
        r = process_stage(str(ROOT / "stages" / f"{name}.usda"), str(tmp_path), target=target)
        assert r.ok and not any(lr.warnings for lr in r.lights)
        out = str(tmp_path / f"{name}.usda")
        assert validate_stage(_Usd.Stage.Open(out), builtin=True) == []
        # what the target's renderers show agrees with the full-profile reference
        ref = render_stage(out, width=96, height=54, reference=True)
        shown = compare(render_stage(out, width=96, height=54, as_target=target), ref)
        assert shown.rms_relative < (1e-9 if target == "usdlux" else 0.005)


def test_a_centimetre_stage_lights_as_its_metre_twin(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    """Maya's default unit: the same floor and light in centimetres (metersPerUnit 0.01) gives
    the same lux, and the CLI prints the lux figures it draws."""
    prof = tmp_path / "office_downlight.ies"
    shutil.copyfile(ROOT / "stages" / "profiles" / "office_downlight.ies", prof)
    floor_stage(tmp_path / "m.usda", prof)
    cm = Usd.Stage.Open(str(tmp_path / "m.usda"))
    UsdGeom.SetStageMetersPerUnit(cm, 0.01)
    floor = UsdGeom.Mesh(cm.GetPrimAtPath("/World/Floor"))
    floor.GetPointsAttr().Set([p * 100 for p in floor.GetPointsAttr().Get()])
    for path in ("/World/Light", "/World/Camera"):
        op = UsdGeom.Xformable(cm.GetPrimAtPath(path)).GetOrderedXformOps()[0]
        op.Set(op.Get() * 100)
    cm.GetRootLayer().Export(str(tmp_path / "cm.usda"))
    renders = {}
    for name in ("m", "cm"):
        process_stage(str(tmp_path / f"{name}.usda"), str(tmp_path / "out"))
        renders[name] = render_stage(str(tmp_path / "out" / f"{name}.usda"), width=41, height=41,
                                     reference=True)
    assert np.allclose(renders["cm"].illuminance, renders["m"].illuminance, rtol=1e-6)
    p = usdies.read_profile(prof)
    assert renders["cm"].illuminance[20, 20] == pytest.approx(float(p.candela[0, 0]) / 4.0,
                                                              rel=1e-3)
    capsys.readouterr()
    assert main(["render", "stage", str(tmp_path / "out" / "cm.usda"), "-o",
                 str(tmp_path / "cm.png"), "--size", "41x41", "--illuminance"]) == 0
    text = capsys.readouterr().out
    baked = render_stage(str(tmp_path / "out" / "m.usda"), width=41, height=41)
    lit = baked.illuminance[baked.hit]
    assert f"max {lit.max():.4g} lx" in text and f"mean {lit.mean():.4g} lx" in text
