"""Adopting DCC lights as DCCs write them: animated intensity and exposure, a light sized by its
transform, colour temperature, and a variant set on the light itself. Judged by the consumer:
an evaluator written here from UsdLux's definition (what a usdlux renderer emits straight down
from a light: intensity x 2^exposure x Y(colour x blackbody) x (1, 1/4 for a sphere, with
inputs:normalize on; the emitter's world-space area with it off) x the file's candela at
nadir) reads the DCC's light before and the processed light after, at each authored time and
in each variant."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest
from pxr import Gf, Sdf, Usd, UsdGeom, UsdLux

from usdies.cli import main

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "stages" / "profiles"


def nadir_candela(path: str) -> float:
    """The candela a renderer reads straight down from an LM-63 file: the first value of the
    first plane (vertical angle 0) times the file's multiplier."""
    text = Path(path).read_text(encoding="latin-1")
    nums = [float(t) for t in text.split("TILT=NONE", 1)[1].replace(",", " ").split()]
    nv, nh = int(nums[3]), int(nums[4])
    assert nums[13] == 0.0, "the first vertical angle is nadir"
    return nums[13 + nv + nh] * nums[2]


def emitted_down(prim: Usd.Prim, time: Usd.TimeCode) -> float:
    """What a usdlux renderer emits straight down (-Z) from `prim` at `time`, candela."""
    def get(name: str, fallback: object) -> object:
        attr = prim.GetAttribute(name)
        value = attr.Get(time) if attr else None
        return fallback if value is None else value

    color = Gf.Vec3d(get("inputs:color", Gf.Vec3f(1, 1, 1)))   # type: ignore[arg-type]
    if get("inputs:enableColorTemperature", False):
        b = UsdLux.BlackbodyTemperatureAsRgb(float(get("inputs:colorTemperature", 6500.0)))  # type: ignore[arg-type]
        color = Gf.Vec3d(color[0] * b[0], color[1] * b[1], color[2] * b[2])
    y = Gf.Vec3d(Gf.ColorSpace("lin_rec709_scene").GetRGBToXYZ().GetRow(1)) * color
    kind = str(prim.GetTypeName())
    if get("inputs:normalize", False):
        factor = 0.25 if kind == "SphereLight" else 1.0
    else:
        m = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(time)
        r = float(get("inputs:radius", 0.5))   # type: ignore[arg-type]
        u = m.TransformDir(Gf.Vec3d(1, 0, 0))
        v = m.TransformDir(Gf.Vec3d(0, 1, 0))
        local = float(get("inputs:width", 1.0)) * float(get("inputs:height", 1.0)) \
            if kind == "RectLight" else math.pi * r * r   # type: ignore[arg-type]
        factor = local * Gf.Cross(u, v).GetLength()
    ies = prim.GetAttribute("inputs:shaping:ies:file").Get().resolvedPath
    assert not get("inputs:shaping:ies:normalize", False)
    return float(get("inputs:intensity", 1.0)) * 2.0 ** float(get("inputs:exposure", 0.0)) \
        * y * factor * nadir_candela(ies)   # type: ignore[arg-type]


def dcc_stage(folder: Path) -> Path:
    """Four lights as Houdini and Maya write them, with plain IES files beside the stage."""
    for name in ("gallery_spot_15.ies", "gallery_flood_36.ies"):
        shutil.copyfile(PROFILES / name, folder / name)
    stage = Usd.Stage.CreateNew(str(folder / "dcc_v003.usda"))
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    UsdGeom.Xform.Define(stage, "/World")

    def light(kind: str, path: str, ies: str) -> Usd.Prim:
        prim = getattr(UsdLux, kind).Define(stage, path).GetPrim()
        UsdLux.ShapingAPI.Apply(prim)
        prim.GetAttribute("inputs:shaping:ies:file").Set(Sdf.AssetPath(ies))
        return prim

    anim = light("DiskLight", "/World/Anim", "./gallery_spot_15.ies")
    anim.GetAttribute("inputs:normalize").Set(True)
    for t, (i, e) in {1.0: (10.0, 0.0), 10.0: (20.0, 2.0)}.items():
        anim.GetAttribute("inputs:intensity").Set(i, t)
        anim.GetAttribute("inputs:exposure").Set(e, t)
    scaled = light("RectLight", "/World/Scaled", "./gallery_spot_15.ies")
    scaled.GetAttribute("inputs:normalize").Set(False)
    scaled.GetAttribute("inputs:width").Set(40.0)
    scaled.GetAttribute("inputs:height").Set(30.0)
    scaled.GetAttribute("inputs:intensity").Set(10.0)
    UsdGeom.Xformable(scaled).AddScaleOp().Set(Gf.Vec3f(2, 3, 1))
    warm = light("SphereLight", "/World/Warm", "./gallery_spot_15.ies")
    warm.GetAttribute("inputs:normalize").Set(True)
    warm.GetAttribute("inputs:color").Set(Gf.Vec3f(1.0, 0.3, 0.1))
    warm.GetAttribute("inputs:enableColorTemperature").Set(True)
    warm.GetAttribute("inputs:colorTemperature").Set(2700.0)
    warm.GetAttribute("inputs:intensity").Set(10.0)
    var = light("DiskLight", "/World/Var", "./gallery_spot_15.ies")
    var.GetAttribute("inputs:normalize").Set(True)
    looks = var.GetVariantSets().AddVariantSet("look")
    for name, ies, intensity in (("spot", "./gallery_spot_15.ies", 10.0),
                                 ("flood", "./gallery_flood_36.ies", 40.0)):
        looks.AddVariant(name)
        looks.SetVariantSelection(name)
        with looks.GetVariantEditContext():
            var.GetAttribute("inputs:shaping:ies:file").Set(Sdf.AssetPath(ies))
            var.GetAttribute("inputs:intensity").Set(intensity)
    looks.SetVariantSelection("spot")
    stage.GetRootLayer().Save()
    return folder / "dcc_v003.usda"


def test_adopted_lights_emit_what_they_emitted_at_every_time_and_in_every_variant(
        tmp_path: Path) -> None:
    src = dcc_stage(tmp_path)
    before_bytes = src.read_bytes()
    assert main(["adopt", str(src), "-o", str(tmp_path / "adopted")]) == 0
    assert main(["process", str(tmp_path / "adopted" / src.name), "-o", str(tmp_path / "out"),
                 "-q"]) == 0
    assert src.read_bytes() == before_bytes
    before = Usd.Stage.Open(str(src))
    after = Usd.Stage.Open(str(tmp_path / "out" / src.name))
    checked = 0
    for path in ("/World/Anim", "/World/Scaled", "/World/Warm", "/World/Var"):
        for look in (("spot", "flood") if path == "/World/Var" else (None,)):
            for stage in (before, after):
                if look is not None:
                    stage.GetPrimAtPath(path).GetVariantSet("look").SetVariantSelection(look)
            times = [Usd.TimeCode(1.0), Usd.TimeCode(10.0)] if path == "/World/Anim" else \
                [Usd.TimeCode.Default()]
            for t in times:
                want = emitted_down(before.GetPrimAtPath(path), t)
                got = emitted_down(after.GetPrimAtPath(path), t)
                assert got == pytest.approx(want, rel=1e-4), (path, look, t)
                checked += 1
    assert checked == 6
    # the animation and the variants are carried as such, not flattened
    anim = after.GetPrimAtPath("/World/Anim").GetAttribute("photometric:multiplier")
    assert anim.GetTimeSamples() == [1.0, 10.0]
    layer = Sdf.Layer.FindOrOpen(str(tmp_path / "adopted" / "dcc_v003.adopted.usda"))
    assert layer.GetPrimAtPath("/World/Var{look=flood}") is not None
    assert layer.GetPropertyAtPath("/World/Var.photometric:multiplier") is None


def test_a_light_sized_by_an_animated_or_variant_transform_above_it(tmp_path: Path) -> None:
    """inputs:normalize off: the emitter's world-space area follows the scale of the Xforms
    above the light. A scale keyed 1 -> 3 (the area a product of two interpolated scales:
    the multiplier is sampled every frame, 1.28x off at frame 5 when keyed at 1 and 10 only)
    and a variant set on the parent that only changes its scale (not walked: the big
    variant 16x too dark)."""
    shutil.copyfile(PROFILES / "gallery_spot_15.ies", tmp_path / "spot.ies")
    stage = Usd.Stage.CreateNew(str(tmp_path / "rig.usda"))
    UsdGeom.Xform.Define(stage, "/World")

    def disk(path: str) -> Usd.Prim:
        prim = UsdLux.DiskLight.Define(stage, path).GetPrim()
        UsdLux.ShapingAPI.Apply(prim)
        prim.GetAttribute("inputs:shaping:ies:file").Set(Sdf.AssetPath("./spot.ies"))
        prim.GetAttribute("inputs:normalize").Set(False)
        prim.GetAttribute("inputs:intensity").Set(10.0)
        return prim

    rig = UsdGeom.Xform.Define(stage, "/World/ScaleRig")
    scale = rig.AddScaleOp()
    scale.Set(Gf.Vec3f(1, 1, 1), 1.0)
    scale.Set(Gf.Vec3f(3, 3, 1), 10.0)
    disk("/World/ScaleRig/Disk")
    sized = UsdGeom.Xform.Define(stage, "/World/SizeRig")
    sizes = sized.GetPrim().GetVariantSets().AddVariantSet("size")
    for name, s in (("small", 1.0), ("big", 4.0)):
        sizes.AddVariant(name)
        sizes.SetVariantSelection(name)
        with sizes.GetVariantEditContext():
            UsdGeom.Xformable(sized).AddScaleOp().Set(Gf.Vec3f(s, s, 1))
    sizes.SetVariantSelection("small")
    disk("/World/SizeRig/Disk")
    stage.GetRootLayer().Save()
    src = tmp_path / "rig.usda"
    assert main(["adopt", str(src), "-o", str(tmp_path / "adopted")]) == 0
    assert main(["process", str(tmp_path / "adopted" / "rig.usda"), "-o",
                 str(tmp_path / "out"), "-q"]) == 0
    before = Usd.Stage.Open(str(src))
    after = Usd.Stage.Open(str(tmp_path / "out" / "rig.usda"))
    for frame in (1.0, 5.0, 7.5, 10.0):
        t = Usd.TimeCode(frame)
        want = emitted_down(before.GetPrimAtPath("/World/ScaleRig/Disk"), t)
        got = emitted_down(after.GetPrimAtPath("/World/ScaleRig/Disk"), t)
        # (between frames the multiplier is interpolated: 7.5 within half a frame's change)
        assert got == pytest.approx(want, rel=1e-4 if frame.is_integer() else 0.02), frame
    for look in ("small", "big"):
        for s in (before, after):
            s.GetPrimAtPath("/World/SizeRig").GetVariantSet("size").SetVariantSelection(look)
        t = Usd.TimeCode.Default()
        want = emitted_down(before.GetPrimAtPath("/World/SizeRig/Disk"), t)
        assert emitted_down(after.GetPrimAtPath("/World/SizeRig/Disk"), t) == pytest.approx(
            want, rel=1e-4), look
