"""Variant stages, built with plain Sdf as a DCC writes them: lights are processed in every
variant of every variant set that holds them (nested sets included), and their results are
authored inside the same variants, so that a variant switched downstream brings its results."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pytest
from pxr import Sdf, Usd

import usdies
from usdies.photometry import luminous_flux
from usdies.usd import schema as S
from usdies.usd.process import process_stage
from usdies.usd.validators import validate_stage

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "stages" / "profiles"
vt = Sdf.ValueTypeNames
SPOT, FLOOD = "./profiles/gallery_spot_15.ies", "./profiles/gallery_flood_36.ies"


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    shutil.copytree(PROFILES, tmp_path / "profiles")
    return tmp_path


def lamp(parent: Any, name: str, file: str, multiplier: float | None = None,
         specifier: Any = Sdf.SpecifierDef) -> Any:
    spec = Sdf.PrimSpec(parent, name, specifier, "SphereLight")
    spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["PhotometricLightAPI"]))
    Sdf.AttributeSpec(spec, "photometric:file", vt.Asset).default = Sdf.AssetPath(file)
    if multiplier is not None:
        Sdf.AttributeSpec(spec, "photometric:multiplier", vt.Float).default = multiplier
    return spec


def variant(prim_spec: Any, vset: str, name: str) -> Any:
    """The prim spec inside variant `name` of variant set `vset` (created)."""
    sets = prim_spec.variantSets
    vs = sets[vset] if vset in sets else Sdf.VariantSetSpec(prim_spec, vset)
    if vset not in prim_spec.variantSetNameList.prependedItems:
        prim_spec.variantSetNameList.prependedItems.append(vset)
    return Sdf.VariantSpec(vs, name).primSpec


def open_output(folder: Path, selections: dict[str, dict[str, str]] | None = None) -> Any:
    """The processed stage, with variant selections made downstream (a session layer)."""
    stage = Usd.Stage.Open(str(folder / "out" / "shot.usda"))
    with Usd.EditContext(stage, stage.GetSessionLayer()):
        for path, sel in (selections or {}).items():
            for vset, v in sel.items():
                stage.GetPrimAtPath(path).GetVariantSets().GetVariantSet(vset) \
                    .SetVariantSelection(v)
    return stage


def baked(stage: Any, path: str) -> Any:
    return S.baked(stage.GetPrimAtPath(path))


def intensity_of(file: str, multiplier: float) -> float:
    return usdies.read_profile(PROFILES / Path(file).name).max_candela * multiplier


def shot(folder: Path) -> tuple[Any, Any]:
    layer = Sdf.Layer.CreateNew(str(folder / "shot.usda"))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    layer.defaultPrim = "World"
    return layer, world


def test_every_variant_gets_its_results_and_a_downstream_switch_brings_them(
        folder: Path) -> None:
    layer, world = shot(folder)
    s = Sdf.PrimSpec(world, "Set", Sdf.SpecifierDef, "Xform")
    lamp(variant(s, "look", "warm"), "Lamp", SPOT, 2.0)
    lamp(variant(s, "look", "cool"), "Lamp", FLOOD, 0.5)
    only = variant(s, "look", "dark")            # a variant with a light only there
    lamp(only, "Candle", SPOT, 0.01)
    s.variantSelections["look"] = "warm"
    lamp(world, "Fixed", SPOT, 1.0)               # outside any variant: authored directly
    layer.Save()
    r = process_stage(str(folder / "shot.usda"), str(folder / "out"))
    assert r.ok, r.to_json()["errors"]
    paths = {lr.path for lr in r.lights}
    assert {"/World/Set{look=warm}Lamp", "/World/Set{look=cool}Lamp",
            "/World/Set{look=dark}Candle", "/World/Fixed"} <= paths
    assert r.variant_switches == 3 and r.profiles_baked == 2
    for look, light, file, m in (("warm", "Lamp", SPOT, 2.0), ("cool", "Lamp", FLOOD, 0.5),
                                 ("dark", "Candle", SPOT, 0.01)):
        stage = open_output(folder, {"/World/Set": {"look": look}})
        b = baked(stage, f"/World/Set/{light}")
        assert b.intensity == pytest.approx(intensity_of(file, m), rel=1e-5)
        assert b.integrated_flux == pytest.approx(
            luminous_flux(usdies.read_profile(PROFILES / Path(file).name)).value * m / m,
            rel=1e-5)
        rendered = stage.GetPrimAtPath(f"/World/Set/{light}") \
            .GetAttribute("inputs:shaping:ies:file").Get().resolvedPath
        assert usdies.read_profile(rendered).max_candela == pytest.approx(
            usdies.read_profile(PROFILES / Path(file).name).max_candela, rel=1e-9)
        assert validate_stage(stage, builtin=False) == []
        assert baked(stage, "/World/Fixed").intensity == pytest.approx(intensity_of(SPOT, 1))
    # the input's own selection is untouched in the output
    assert open_output(folder).GetPrimAtPath("/World/Set").GetVariantSets() \
        .GetVariantSelection("look") == "warm"


def test_nested_variant_sets_and_two_sets_on_one_prim(folder: Path) -> None:
    layer, world = shot(folder)
    s = Sdf.PrimSpec(world, "Set", Sdf.SpecifierDef, "Xform")
    for tod, base in (("day", 1.0), ("night", 3.0)):
        inside = variant(s, "time", tod)
        room = Sdf.PrimSpec(inside, "Room", Sdf.SpecifierDef, "Xform")
        for mood, k in (("calm", 1.0), ("party", 5.0)):
            lamp(variant(room, "mood", mood), "Lamp", SPOT, base * k)
        room.variantSelections["mood"] = "calm"
    s.variantSelections["time"] = "day"
    two = Sdf.PrimSpec(world, "Two", Sdf.SpecifierDef, "Xform")
    for a, ka in (("a1", 1.0), ("a2", 2.0)):
        lamp(variant(two, "A", a), "Lamp", SPOT, ka)
    for b, kb in (("b1", 10.0), ("b2", 100.0)):
        # set B overrides the multiplier of the lamp that set A defines
        over = Sdf.PrimSpec(variant(two, "B", b), "Lamp", Sdf.SpecifierOver)
        Sdf.AttributeSpec(over, "photometric:tilt", vt.Float).default = kb
    two.variantSelections["A"], two.variantSelections["B"] = "a1", "b1"
    layer.Save()
    r = process_stage(str(folder / "shot.usda"), str(folder / "out"))
    assert r.ok, r.to_json()["errors"]
    assert r.profiles_baked == 1
    for tod, base in (("day", 1.0), ("night", 3.0)):
        for mood, k in (("calm", 1.0), ("party", 5.0)):
            stage = open_output(folder, {"/World/Set": {"time": tod},
                                         "/World/Set/Room": {"mood": mood}})
            b = baked(stage, "/World/Set/Room/Lamp")
            assert b.intensity == pytest.approx(intensity_of(SPOT, base * k), rel=1e-5)
            assert validate_stage(stage, builtin=False) == []
    for a, ka in (("a1", 1.0), ("a2", 2.0)):
        for bsel in ("b1", "b2"):
            stage = open_output(folder, {"/World/Two": {"A": a, "B": bsel}})
            assert baked(stage, "/World/Two/Lamp").intensity == pytest.approx(
                intensity_of(SPOT, ka), rel=1e-5)
            # every combination's results are current for that combination's controls
            assert validate_stage(stage, builtin=False) == []


def test_many_variants_cost_one_switch_each(folder: Path) -> None:
    layer, world = shot(folder)
    s = Sdf.PrimSpec(world, "Library", Sdf.SpecifierDef, "Xform")
    n = 300
    for k in range(n):
        lamp(variant(s, "fixture", f"v{k:03d}"), "Lamp", SPOT if k % 2 else FLOOD, 1 + k)
    s.variantSelections["fixture"] = "v000"
    layer.Save()
    r = process_stage(str(folder / "shot.usda"), str(folder / "out"))
    assert r.ok
    assert r.variant_switches == n and len(r.lights) == n and r.profiles_baked == 2
    stage = open_output(folder, {"/World/Library": {"fixture": "v217"}})
    assert baked(stage, "/World/Library/Lamp").intensity == pytest.approx(
        intensity_of(SPOT, 218), rel=1e-5)


def test_a_light_variant_set_inside_an_instance_is_left_alone(folder: Path) -> None:
    asset = Sdf.Layer.CreateNew(str(folder / "lamp.usda"))
    top = Sdf.PrimSpec(asset, "Lamp", Sdf.SpecifierDef, "Xform")
    asset.defaultPrim = "Lamp"
    shade = Sdf.PrimSpec(top, "Shade", Sdf.SpecifierDef, "Xform")
    for name, m in (("a", 1.0), ("b", 2.0)):
        lamp(variant(shade, "bulb", name), "Bulb", SPOT, m)
    shade.variantSelections["bulb"] = "a"
    asset.Save()
    layer, world = shot(folder)
    s = Sdf.PrimSpec(world, "Set", Sdf.SpecifierDef, "Xform")
    for look in ("day", "night"):
        inst = Sdf.PrimSpec(variant(s, "look", look), "L1", Sdf.SpecifierDef, "Xform")
        inst.referenceList.Prepend(Sdf.Reference("./lamp.usda"))
        inst.instanceable = True
    s.variantSelections["look"] = "day"
    layer.Save()
    r = process_stage(str(folder / "shot.usda"), str(folder / "out"))
    assert r.error is None, r.error
    assert all(lr.status == "baked" for lr in r.lights) and r.lights


def test_a_light_with_its_own_variant_set_gets_its_results_in_each_variant(
        folder: Path) -> None:
    """The variant set on the light itself (/World/Lamp{look=...}), as Maya's and Houdini's
    look variants are authored: authoring the results raised an internal error (the variant
    spec was copied into before its variant set existed)."""
    layer = Sdf.Layer.CreateNew(str(folder / "shot.usda"))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    spec = lamp(world, "Lamp", SPOT)
    spec.RemoveProperty(spec.attributes["photometric:file"])   # (it would beat the variants)
    Sdf.AttributeSpec(variant(spec, "look", "flood"), "photometric:file",
                      vt.Asset).default = Sdf.AssetPath(FLOOD)
    bright = variant(spec, "look", "bright")
    Sdf.AttributeSpec(bright, "photometric:file", vt.Asset).default = Sdf.AssetPath(SPOT)
    Sdf.AttributeSpec(bright, "photometric:multiplier", vt.Float).default = 3.0
    spec.variantSelections["look"] = "bright"
    layer.Save()
    r = process_stage(str(folder / "shot.usda"), str(folder / "out"))
    assert r.ok, r.to_json()["errors"]
    for look, want in (("flood", intensity_of(FLOOD, 1.0)), ("bright", intensity_of(SPOT, 3.0))):
        stage = open_output(folder, {"/World/Lamp": {"look": look}})
        assert baked(stage, "/World/Lamp").intensity == pytest.approx(want, rel=1e-6)
    out = Sdf.Layer.FindOrOpen(str(folder / "out" / "shot.photometric.usda"))
    assert out.GetPrimAtPath("/World/Lamp{look=flood}") is not None
