"""Animated stages, built with plain Sdf as Houdini, Maya or Omniverse write them: every control
that enters a result is read at every time it is authored at, and the results are authored as
time samples at the union of those times (defaults where nothing varies), checked against
values computed directly from the profiles."""

from __future__ import annotations

import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pxr import Gf, Sdf, Usd

import usdies
from usdies.cli import main
from usdies.photometry import luminous_flux
from usdies.render.stage import compare, render_stage
from usdies.usd import schema as S
from usdies.usd.interop import luminance
from usdies.usd.process import process_stage
from usdies.usd.validators import validate_stage

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "stages" / "profiles"
vt = Sdf.ValueTypeNames


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    shutil.copytree(PROFILES, tmp_path / "profiles")
    return tmp_path


def light(parent: Any, name: str, *, file: str | None = "./profiles/gallery_spot_15.ies",
          light_type: str = "SphereLight", samples: dict[str, dict[float, Any]] | None = None,
          **defaults: tuple[str, Any]) -> Any:
    """A photometric light spec: `defaults` name -> (Sdf type, value); `samples` name ->
    {time: value} (the type taken from `defaults` or the table below)."""
    spec = Sdf.PrimSpec(parent, name, Sdf.SpecifierDef, light_type)
    spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["PhotometricLightAPI"]))
    types = {"photometric:file": vt.Asset, "photometric:mode": vt.Token,
             "photometric:desiredFlux": vt.Float, "photometric:multiplier": vt.Float,
             "photometric:tilt": vt.Float, "inputs:exposure": vt.Float,
             "inputs:color": vt.Color3f, "inputs:intensity": vt.Float,
             "inputs:enableColorTemperature": vt.Bool, "inputs:colorTemperature": vt.Float}
    if file is not None:
        Sdf.AttributeSpec(spec, "photometric:file", vt.Asset).default = Sdf.AssetPath(file)
    for attr, (type_name, value) in defaults.items():
        name_ = attr.replace("__", ":")
        a = Sdf.AttributeSpec(spec, name_, getattr(vt, type_name))
        a.default = value
    for name_, by_time in (samples or {}).items():
        a = spec.attributes.get(name_) or Sdf.AttributeSpec(
            spec, name_, types[name_], variability=Sdf.VariabilityUniform
            if name_ == "photometric:mode" else Sdf.VariabilityVarying)
        for t, v in by_time.items():
            layer = spec.layer
            layer.SetTimeSample(a.path, t, Sdf.AssetPath(v) if name_ == "photometric:file" else v)
    return spec


def new_stage(path: Path) -> tuple[Any, Any]:
    layer = Sdf.Layer.CreateNew(str(path))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    layer.defaultPrim = "World"
    layer.startTimeCode, layer.endTimeCode = 1, 100
    return layer, world


def processed(folder: Path, name: str = "shot.usda") -> tuple[Any, Any]:
    r = process_stage(str(folder / name), str(folder / "out"))
    return r, Usd.Stage.Open(str(folder / "out" / name))


def at(prim: Any, name: str, t: float | None) -> Any:
    return prim.GetAttribute(name).Get(Usd.TimeCode.Default() if t is None else Usd.TimeCode(t))


def spot() -> Any:
    return usdies.read_profile(PROFILES / "gallery_spot_15.ies")


def test_a_flickering_multiplier_is_authored_at_every_frame_one_bake(folder: Path) -> None:
    layer, world = new_stage(folder / "shot.usda")
    flicker = {float(f): 0.6 + 0.4 * math.sin(f) for f in range(1, 25)}
    for k in range(5):   # five lights, one flicker: one bake, one timeline
        light(world, f"Flicker{k}", samples={"photometric:multiplier": flicker})
    layer.Save()
    r, stage = processed(folder)
    assert r.ok and r.profiles_baked == 1 and r.profiles_distinct == 1
    assert all(lr.animated == ["photometric:multiplier"] and lr.samples == 24 for lr in r.lights)
    p = spot()
    prim = stage.GetPrimAtPath("/World/Flicker3")
    b = S.baked(prim)
    tex = prim.GetAttribute("photometric:baked:texture")
    assert tex.GetNumTimeSamples() == 0                      # the profile never changes
    for t, m in flicker.items():
        bt = S.baked(prim, t)
        assert bt.multiplier == pytest.approx(m, rel=1e-6)
        assert bt.intensity == pytest.approx(b.max_intensity * m, rel=1e-6)
        assert at(prim, "inputs:intensity", t) == pytest.approx(4 * m, rel=1e-6)
    # between samples USD interpolates linearly, exactly as the control does
    mid = 0.5 * (flicker[3.0] + flicker[4.0])
    assert S.baked(prim, 3.5).intensity == pytest.approx(b.max_intensity * mid, rel=1e-6)
    assert b.max_intensity == pytest.approx(p.max_candela, rel=1e-6) or b.layout == "1d"


def test_desired_flux_keyed_in_mask_mode(folder: Path) -> None:
    layer, world = new_stage(folder / "shot.usda")
    keys = {1.0: 500.0, 10.0: 2000.0, 20.0: 800.0}
    light(world, "Key", photometric__mode=("Token", "mask"),
          samples={"photometric:desiredFlux": keys})
    layer.Save()
    r, stage = processed(folder)
    assert r.ok, r.to_json()["errors"]
    prim = stage.GetPrimAtPath("/World/Key")
    flux = luminous_flux(spot()).value
    for t in (1.0, 5.5, 10.0, 15.0, 20.0):
        desired = float(np.interp(t, list(keys), list(keys.values())))
        assert S.baked(prim, t).multiplier * flux == pytest.approx(desired, rel=1e-5)
        assert at(prim, "inputs:intensity", t) == pytest.approx(4 * desired / flux, rel=1e-5)


def test_a_profile_switching_at_a_frame_gets_one_texture_per_profile(folder: Path) -> None:
    layer, world = new_stage(folder / "shot.usda")
    switch = {1.0: "./profiles/gallery_spot_15.ies", 12.0: "./profiles/gallery_flood_36.ies",
              30.0: "./profiles/gallery_spot_15.ies"}
    for k in range(20):
        light(world, f"Switch{k}", file=None, samples={"photometric:file": switch})
    layer.Save()
    r, stage = processed(folder)
    assert r.ok, r.to_json()["errors"]
    assert r.profiles_baked == 2 and r.profiles_distinct == 2   # not one per frame or light
    prim = stage.GetPrimAtPath("/World/Switch7")
    flood = usdies.read_profile(PROFILES / "gallery_flood_36.ies")
    for t, f in ((1.0, spot()), (11.9, spot()), (12.0, flood), (29.0, flood), (30.0, spot())):
        b = S.baked(prim, t)
        assert b.integrated_flux == pytest.approx(luminous_flux(f).value, rel=1e-5)
    t1, t2 = (at(prim, "photometric:baked:texture", t).path for t in (1.0, 12.0))
    i1, i2 = (at(prim, "inputs:shaping:ies:file", t).path for t in (1.0, 12.0))
    assert t1 != t2 and i1 != i2                       # held asset samples switch with it
    # only time samples, no default: processed all the same (not "not authored")
    assert all(lr.status == "baked" for lr in r.lights)
    assert validate_stage(stage, builtin=False) == []


def test_animated_exposure_colour_and_colour_temperature_enter_the_usdlux_intensity(
        folder: Path) -> None:
    layer, world = new_stage(folder / "shot.usda")
    light(world, "Grade", samples={
        "inputs:exposure": {1.0: 0.0, 10.0: 2.0},
        "inputs:color": {1.0: Gf.Vec3f(1, 1, 1), 10.0: Gf.Vec3f(1.0, 0.5, 0.25)},
        "inputs:enableColorTemperature": {1.0: False, 10.0: True},
        "inputs:colorTemperature": {10.0: 3000.0}})
    layer.Save()
    r, stage = processed(folder)
    assert r.ok
    prim = stage.GetPrimAtPath("/World/Grade")
    from pxr import UsdLux

    bb = UsdLux.BlackbodyTemperatureAsRgb(3000.0)
    y10 = luminance((1.0 * bb[0], 0.5 * bb[1], 0.25 * bb[2]))
    assert at(prim, "inputs:intensity", 1.0) == pytest.approx(4.0, rel=1e-6)
    assert at(prim, "inputs:intensity", 10.0) == pytest.approx(4.0 / (4.0 * y10), rel=1e-5)
    assert S.baked(prim, 1.0).intensity == pytest.approx(S.baked(prim, 10.0).intensity)


def test_an_offset_and_scaled_reference_to_an_animated_rig(folder: Path) -> None:
    rig = Sdf.Layer.CreateNew(str(folder / "rig.usda"))
    root = Sdf.PrimSpec(rig, "Rig", Sdf.SpecifierDef, "Xform")
    rig.defaultPrim = "Rig"
    light(root, "Lamp", samples={"photometric:multiplier": {0.0: 1.0, 10.0: 2.0}})
    rig.Save()
    layer, world = new_stage(folder / "shot.usda")
    inst = Sdf.PrimSpec(world, "Lamp1", Sdf.SpecifierDef, "Xform")
    inst.referenceList.Prepend(Sdf.Reference("./rig.usda", layerOffset=Sdf.LayerOffset(100, 2)))
    layer.Save()
    r, stage = processed(folder)
    assert r.ok, r.to_json()["errors"]
    prim = stage.GetPrimAtPath("/World/Lamp1/Lamp")
    assert prim.GetAttribute("photometric:baked:inputsHash").GetTimeSamples() == [100.0, 120.0]
    m0 = S.baked(prim, 100.0)
    assert S.baked(prim, 120.0).intensity == pytest.approx(2 * m0.intensity, rel=1e-6)
    assert S.baked(prim, 110.0).intensity == pytest.approx(1.5 * m0.intensity, rel=1e-6)


def test_a_value_clip_drives_the_multiplier(folder: Path) -> None:
    clip = Sdf.Layer.CreateNew(str(folder / "clip.usda"))
    c = Sdf.PrimSpec(clip, "Lamp", Sdf.SpecifierOver)
    a = Sdf.AttributeSpec(c, "photometric:multiplier", vt.Float)
    clip.SetTimeSample(a.path, 0.0, 1.0)
    clip.SetTimeSample(a.path, 1.0, 3.0)
    clip.Save()
    layer, world = new_stage(folder / "shot.usda")
    lamp = light(world, "Lamp")
    layer.Save()
    stage = Usd.Stage.Open(str(folder / "shot.usda"))
    clips = Usd.ClipsAPI(stage.GetPrimAtPath("/World/Lamp"))
    clips.SetClipAssetPaths([Sdf.AssetPath("./clip.usda")])
    clips.SetClipPrimPath("/Lamp")
    clips.SetClipActive([(0.0, 0.0)])
    clips.SetClipTimes([(0.0, 0.0), (10.0, 1.0)])
    stage.GetRootLayer().Save()
    del lamp
    r, out = processed(folder)
    assert r.ok and r.lights[0].animated == ["photometric:multiplier"]
    prim = out.GetPrimAtPath("/World/Lamp")
    assert S.baked(prim, 10.0).multiplier == pytest.approx(3.0, rel=1e-6)
    assert S.baked(prim, 0.0).multiplier == pytest.approx(1.0, rel=1e-6)


def test_a_dccs_animated_intensity_is_replaced_and_reported(folder: Path) -> None:
    layer, world = new_stage(folder / "shot.usda")
    light(world, "Dcc", samples={"inputs:intensity": {1.0: 5.0, 2.0: 50.0}})
    layer.Save()
    r, stage = processed(folder)
    assert r.ok
    (warning,) = r.lights[0].warnings
    assert "inputs:intensity is animated" in warning and "photometric:multiplier" in warning
    prim = stage.GetPrimAtPath("/World/Dcc")
    for t in (1.0, 2.0, None):          # the photometric result wins at every time
        assert at(prim, "inputs:intensity", t) == pytest.approx(4.0, rel=1e-6)


def test_an_error_at_one_time_names_the_time(folder: Path) -> None:
    layer, world = new_stage(folder / "shot.usda")
    light(world, "Bad", photometric__mode=("Token", "mask"),
          samples={"photometric:desiredFlux": {1.0: 500.0, 7.0: -3.0}})
    light(world, "Good", samples={"photometric:multiplier": {1.0: 1.0, 2.0: 2.0}})
    layer.Save()
    r, _stage = processed(folder)
    status = {lr.path: lr for lr in r.lights}
    assert status["/World/Good"].status == "baked"
    bad = status["/World/Bad"]
    assert bad.status == "error" and "at time 7" in bad.message
    assert "photometric:desiredFlux" in bad.message


def test_validate_checks_every_authored_time(folder: Path) -> None:
    layer, world = new_stage(folder / "shot.usda")
    light(world, "Lamp", samples={"photometric:multiplier": {1.0: 1.0, 5.0: 2.0}})
    layer.Save()
    r, stage = processed(folder)
    assert r.ok
    assert validate_stage(stage, builtin=False) == []
    attr = layer.GetAttributeAtPath("/World/Lamp.photometric:multiplier")
    layer.SetTimeSample(attr.path, 5.0, 3.0)          # a sample changed: stale at 5
    layer.Save()
    found = validate_stage(Usd.Stage.Open(str(folder / "out" / "shot.usda")), builtin=False)
    assert [e.GetIdentifier().rsplit(".", 1)[-1] for e in found] == ["BakedResultsStale"]
    assert "at time 5" in found[0].GetMessage()
    layer.SetTimeSample(attr.path, 5.0, 2.0)
    layer.SetTimeSample(attr.path, 9.0, 4.0)          # a new sample after processing
    layer.Save()
    found = validate_stage(Usd.Stage.Open(str(folder / "out" / "shot.usda")), builtin=False)
    assert [e.GetIdentifier().rsplit(".", 1)[-1] for e in found] == ["BakedResultsNotAnimated"]
    assert "9" in found[0].GetMessage()


def floor(layer: Any, world: Any) -> None:
    m = Sdf.PrimSpec(world, "Floor", Sdf.SpecifierDef, "Mesh")
    Sdf.AttributeSpec(m, "points", vt.Point3fArray).default = [
        Gf.Vec3f(-10, -10, 0), Gf.Vec3f(10, -10, 0), Gf.Vec3f(10, 10, 0), Gf.Vec3f(-10, 10, 0)]
    Sdf.AttributeSpec(m, "faceVertexCounts", vt.IntArray).default = [4]
    Sdf.AttributeSpec(m, "faceVertexIndices", vt.IntArray).default = [0, 1, 2, 3]


def test_render_at_a_time_baked_and_reference_agree(folder: Path) -> None:
    layer, world = new_stage(folder / "shot.usda")
    floor(layer, world)
    lamp = light(world, "Lamp", file="./profiles/street_type2.ies",
                 photometric__bake__tolerance=("Float", 0.0002),
                 samples={"photometric:multiplier": {1.0: 1.0, 10.0: 0.25}})
    Sdf.AttributeSpec(lamp, "xformOp:translate", vt.Double3).default = Gf.Vec3d(0, 0, 4)
    Sdf.AttributeSpec(lamp, "xformOpOrder", vt.TokenArray,
                      variability=Sdf.VariabilityUniform).default = ["xformOp:translate"]
    layer.Save()
    r, _stage = processed(folder)
    assert r.ok
    out = str(folder / "out" / "shot.usda")
    e = {}
    for t in (1.0, 5.5, 10.0):
        baked = render_stage(out, width=48, height=48, time=t)
        ref = render_stage(out, width=48, height=48, reference=True, time=t)
        assert compare(baked, ref).rms_relative < 0.01
        e[t] = float(ref.illuminance.sum())
    assert e[10.0] == pytest.approx(0.25 * e[1.0], rel=1e-6)
    assert e[5.5] == pytest.approx(0.625 * e[1.0], rel=1e-6)
    assert main(["render", "stage", out, "-o", str(folder / "t.png"), "--time", "10",
                 "--compare"]) == 0


def test_an_output_that_exists_only_at_some_times_is_authored(folder: Path) -> None:
    layer, world = new_stage(folder / "shot.usda")
    lamp = light(world, "FadeIn", inputs__color=("Color3f", Gf.Vec3f(0, 0, 0)))
    layer.SetTimeSample(lamp.attributes["inputs:color"].path, 10.0, Gf.Vec3f(1, 1, 1))
    layer.Save()
    r, stage = processed(folder)
    assert r.ok
    prim = stage.GetPrimAtPath("/World/FadeIn")
    # black at the default time: no intensity there; white at 10: the photometric one
    assert at(prim, "inputs:intensity", 10.0) == pytest.approx(4.0, rel=1e-6)


def test_results_of_controls_that_are_no_longer_animated_are_checked(folder: Path) -> None:
    layer, world = new_stage(folder / "shot.usda")
    light(world, "Lamp", samples={"photometric:multiplier": {1.0: 1.0, 5.0: 2.0}})
    layer.Save()
    processed(folder)
    attr = layer.GetAttributeAtPath("/World/Lamp.photometric:multiplier")
    attr.ClearInfo("timeSamples")
    attr.default = 7.0                                 # one value now, none of the samples'
    layer.Save()
    found = validate_stage(Usd.Stage.Open(str(folder / "out" / "shot.usda")), builtin=False)
    assert [e.GetIdentifier().rsplit(".", 1)[-1] for e in found] == ["BakedResultsStale"]


def test_a_multiplier_animated_by_value_clips_with_a_manifest_is_baked_per_frame(
        tmp_path: Path) -> None:
    """Clips with a manifest (as usdstitchclips writes them), in a sublayer: USD lists the
    clip layers among the used layers only once a clip value was read, so the stage was
    judged unanimated and the light baked constant."""
    from pxr import Sdf, Usd

    shutil.copyfile(ROOT / "stages" / "profiles" / "gallery_spot_15.ies", tmp_path / "spot.ies")
    (tmp_path / "clips").mkdir()
    clip = Sdf.Layer.CreateNew(str(tmp_path / "clips" / "clip.usda"))
    clip_stage = Usd.Stage.Open(clip)
    a = clip_stage.DefinePrim("/World/L").CreateAttribute(
        "photometric:multiplier", Sdf.ValueTypeNames.Float)
    a.Set(1.0, 0)
    a.Set(4.0, 10)
    clip.Save()
    manifest = Sdf.Layer.CreateNew(str(tmp_path / "clips" / "manifest.usda"))
    manifest_stage = Usd.Stage.Open(manifest)
    manifest_stage.OverridePrim("/World/L").CreateAttribute(
        "photometric:multiplier", Sdf.ValueTypeNames.Float)
    manifest.Save()
    layer = Sdf.Layer.CreateNew(str(tmp_path / "set.usda"))
    stage = Usd.Stage.Open(layer)
    stage.SetDefaultPrim(stage.DefinePrim("/World", "Xform"))
    light = stage.DefinePrim("/World/L", "SphereLight")
    light.SetMetadata("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["PhotometricLightAPI"]))
    light.CreateAttribute("photometric:file", Sdf.ValueTypeNames.Asset).Set(
        Sdf.AssetPath("./spot.ies"))
    clips = Usd.ClipsAPI(light)
    clips.SetClipAssetPaths([Sdf.AssetPath("./clips/clip.usda")])
    clips.SetClipPrimPath("/World/L")
    clips.SetClipManifestAssetPath(Sdf.AssetPath("./clips/manifest.usda"))
    clips.SetClipActive([(0, 0)])
    clips.SetClipTimes([(0, 0), (10, 10)])
    layer.Save()
    (tmp_path / "shot.usda").write_text('#usda 1.0\n(\n    defaultPrim = "World"\n'
                                        '    subLayers = [@./set.usda@]\n)\n')
    # nothing of the clips held open here: as in a farm process, the stage opens them itself
    del a, clip_stage, clip, manifest_stage, manifest, clips, light, stage, layer
    r = process_stage(str(tmp_path / "shot.usda"), str(tmp_path / "out"))
    assert r.ok
    out = Usd.Stage.Open(str(tmp_path / "out" / "shot.usda"))
    baked = out.GetPrimAtPath("/World/L").GetAttribute(S.BAKED["intensity"])
    assert baked.GetTimeSamples() == [0.0, 10.0]
    assert baked.Get(10) == pytest.approx(4 * baked.Get(0), rel=1e-6)
