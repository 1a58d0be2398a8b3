"""Instanced stages, built with plain Sdf as a DCC writes them: lights inside instanceable prims
stay instanced where their results are the same for every instance (through a wrapper of the
referenced asset that carries the results); only instances whose results differ are
de-instanced, and the report counts both."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pytest
from pxr import Sdf, Usd

import usdies
from usdies.usd import schema as S
from usdies.usd.process import process_stage
from usdies.usd.validators import validate_stage

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "stages" / "profiles"
vt = Sdf.ValueTypeNames


def lamp(parent: Any, name: str, file: str, multiplier: float | None = None) -> Any:
    spec = Sdf.PrimSpec(parent, name, Sdf.SpecifierDef, "SphereLight")
    spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["PhotometricLightAPI"]))
    Sdf.AttributeSpec(spec, "photometric:file", vt.Asset).default = Sdf.AssetPath(file)
    if multiplier is not None:
        Sdf.AttributeSpec(spec, "photometric:multiplier", vt.Float).default = multiplier
    return spec


def rig(folder: Path, *, animated: bool = False) -> None:
    """A rig with two photometric lights and a variant set "power" {low, high} that sets the
    key light's multiplier; animated: the fill light flickers over asset frames 0..10."""
    layer = Sdf.Layer.CreateNew(str(folder / "rig.usda"))
    top = Sdf.PrimSpec(layer, "Rig", Sdf.SpecifierDef, "Xform")
    layer.defaultPrim = "Rig"
    lamp(top, "Key", "./profiles/gallery_spot_15.ies")
    fill = lamp(top, "Fill", "./profiles/gallery_flood_36.ies", 0.5)
    if animated:
        m = fill.attributes["photometric:multiplier"]
        layer.SetTimeSample(m.path, 0.0, 0.5)
        layer.SetTimeSample(m.path, 10.0, 1.5)
    vs = Sdf.VariantSetSpec(top, "power")
    top.variantSetNameList.prependedItems.append("power")
    for name, m in (("low", 1.0), ("high", 4.0)):
        over = Sdf.PrimSpec(Sdf.VariantSpec(vs, name).primSpec, "Key", Sdf.SpecifierOver)
        Sdf.AttributeSpec(over, "photometric:multiplier", vt.Float).default = m
    top.variantSelections["power"] = "low"
    layer.Save()


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    shutil.copytree(PROFILES, tmp_path / "profiles")
    return tmp_path


def shot(folder: Path, instances: list[tuple[str, float, str | None]]) -> None:
    """Instances (name, time offset, power selection or None) of the rig, instanceable."""
    layer = Sdf.Layer.CreateNew(str(folder / "shot.usda"))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    layer.defaultPrim = "World"
    for name, offset, power in instances:
        p = Sdf.PrimSpec(world, name, Sdf.SpecifierDef, "Xform")
        p.referenceList.Prepend(Sdf.Reference("./rig.usda", layerOffset=Sdf.LayerOffset(offset)))
        p.instanceable = True
        if power is not None:
            p.variantSelections["power"] = power
    layer.Save()


def test_a_hundred_instances_stay_instanced_and_the_one_that_differs_does_not(
        folder: Path) -> None:
    rig(folder)
    shot(folder, [(f"Rig{k:03d}", 0.0, "high" if k == 7 else None) for k in range(100)])
    r = process_stage(str(folder / "shot.usda"), str(folder / "out"))
    assert r.ok, r.to_json()["errors"]
    assert len(r.lights) == 200 and r.profiles_baked == 2
    assert r.instances_kept == 99 and r.instances_deinstanced == 1
    stage = Usd.Stage.Open(str(folder / "out" / "shot.usda"))
    spot = usdies.read_profile(PROFILES / "gallery_spot_15.ies").max_candela
    for k in range(100):
        inst = stage.GetPrimAtPath(f"/World/Rig{k:03d}")
        assert inst.IsInstance() == (k != 7)
        key = S.baked(stage.GetPrimAtPath(f"/World/Rig{k:03d}/Key"))
        assert key.intensity == pytest.approx(spot * (4.0 if k == 7 else 1.0), rel=1e-5)
        fill = S.baked(stage.GetPrimAtPath(f"/World/Rig{k:03d}/Fill"))
        assert fill.multiplier == pytest.approx(0.5)
    assert len(stage.GetPrototypes()) == 1          # the 99 share one prototype
    assert validate_stage(stage, builtin=False) == []
    # the input layers are untouched and the wrapper lives in the output folder
    assert list((folder / "out").glob("rig.*.photometric.usda"))


def test_instances_of_an_animated_rig_at_two_time_offsets_share_one_wrapper(
        folder: Path) -> None:
    rig(folder, animated=True)
    shot(folder, [(f"A{k}", 0.0, None) for k in range(5)]
         + [(f"B{k}", 100.0, None) for k in range(5)])
    r = process_stage(str(folder / "shot.usda"), str(folder / "out"))
    assert r.ok and r.instances_kept == 10 and r.instances_deinstanced == 0
    wrappers = list((folder / "out").glob("rig.*.photometric.usda"))
    assert len(wrappers) == 1                        # results in the rig's own time
    stage = Usd.Stage.Open(str(folder / "out" / "shot.usda"))
    flood = usdies.read_profile(PROFILES / "gallery_flood_36.ies").max_candela
    for name, offset in (("A3", 0.0), ("B2", 100.0)):
        fill = stage.GetPrimAtPath(f"/World/{name}/Fill")
        assert stage.GetPrimAtPath(f"/World/{name}").IsInstance()
        for t, m in ((0.0, 0.5), (5.0, 1.0), (10.0, 1.5)):
            assert S.baked(fill, offset + t).intensity == pytest.approx(flood * m, rel=1e-5)
    assert validate_stage(stage, builtin=False) == []


def test_a_point_instancers_prototype_light_is_processed_in_place(folder: Path) -> None:
    layer = Sdf.Layer.CreateNew(str(folder / "shot.usda"))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    layer.defaultPrim = "World"
    pi = Sdf.PrimSpec(world, "Scatter", Sdf.SpecifierDef, "PointInstancer")
    protos = Sdf.PrimSpec(pi, "Prototypes", Sdf.SpecifierDef, "Scope")
    lamp(Sdf.PrimSpec(protos, "LampProto", Sdf.SpecifierDef, "Xform"), "Bulb",
         "./profiles/gallery_spot_15.ies", 2.0)
    rel = Sdf.RelationshipSpec(pi, "prototypes")
    rel.targetPathList.explicitItems = ["/World/Scatter/Prototypes/LampProto"]
    Sdf.AttributeSpec(pi, "protoIndices", vt.IntArray).default = [0, 0, 0]
    Sdf.AttributeSpec(pi, "positions", vt.Point3fArray).default = [(0, 0, 0), (1, 0, 0),
                                                                   (2, 0, 0)]
    layer.Save()
    r = process_stage(str(folder / "shot.usda"), str(folder / "out"))
    assert r.ok and [lr.path for lr in r.lights] == ["/World/Scatter/Prototypes/LampProto/Bulb"]
    stage = Usd.Stage.Open(str(folder / "out" / "shot.usda"))
    b = S.baked(stage.GetPrimAtPath("/World/Scatter/Prototypes/LampProto/Bulb"))
    spot = usdies.read_profile(PROFILES / "gallery_spot_15.ies").max_candela
    assert b.intensity == pytest.approx(2.0 * spot, rel=1e-5)
    assert r.instances_kept == 0 and r.instances_deinstanced == 0


def test_a_rig_found_through_ar_search_paths_stays_a_search_path_in_its_wrapper(
        tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    library = tmp_path / "library"
    library.mkdir()
    shutil.copytree(PROFILES, library / "profiles")
    rig(library)
    shots = tmp_path / "shots"
    shots.mkdir()
    layer = Sdf.Layer.CreateNew(str(shots / "shot.usda"))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    for k in range(3):
        p = Sdf.PrimSpec(world, f"Rig{k}", Sdf.SpecifierDef, "Xform")
        p.referenceList.Prepend(Sdf.Reference("rig.usda"))     # found through the search path
        p.instanceable = True
    layer.Save()
    env = {**os.environ, "PXR_AR_DEFAULT_SEARCH_PATH": str(library)}
    r = subprocess.run([sys.executable, "-m", "usdies", "process", str(shots / "shot.usda"),
                        "-o", str(tmp_path / "out"), "-q"], env=env, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    (wrapper,) = (tmp_path / "out").glob("rig.*.photometric.usda")
    text = wrapper.read_text()
    assert "@rig.usda@" in text and "../" not in text.split("references")[1].split("\n")[0]
