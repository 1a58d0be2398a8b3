"""Blender keeps the balance between lights: in one ``.blend`` written by ``usdies blender``,
usdies' photometric lights and the plain UsdLux lights Blender's own importer brought in
beside them render equally bright in Cycles when they are equally bright by UsdLux's rules.

Blender's USD importer maps UsdLux's units one to one (a sphere light of inputs:intensity I
becomes a point light of pi x I W, which Cycles emits as I / 4 W/sr: UsdLux's candela with
inputs:normalize on; off, the importer multiplies by the surface area as UsdLux does), while
Cycles' IES Texture node divides a file's candela by its own 177.83 lm/W. usdies_blender sets
the node's Strength to 177.83, so one candela of the file is one Blender W/sr for every light,
and render irradiance in W/m2 is lux.

The stage (Z up, metres) holds, 2 m above a white ground, plain lights of 1,000 cd (a sphere
light with normalize on and one with it off, a disk light) and photometric lights of 1,000 cd
(an isotropic profile usdies writes, in profile mode and in mask mode, on a sphere and on a
disk light) and the 15 degree spot of the example stages with a multiplier (a point-like
sphere: a 5 cm sphere 2 m away averages the beam over 1.4 degrees, 1.3 % below its peak). Each
light renders alone (tests/blender/measure_balance.py, in the bpy venv); the irradiance
straight below each must be usdies' prediction, I / h^2 lux, within 1 %, and the plain and
photometric lights within 1 % of each other. With the IES node at Strength 1 the photometric
lights came out 177.83 times dimmer than the plain ones."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
from bpy_support import bpy_python
from pxr import Sdf, Usd

import usdies
from usdies.profile import make_profile
from usdies.usd import schema as S
from usdies.usd.process import process_stage

ROOT = Path(__file__).resolve().parents[2]
DRIVER = ROOT / "tests" / "blender" / "measure_balance.py"
SPOT = ROOT / "stages" / "profiles" / "gallery_spot_15.ies"
HEIGHT = 2.0
vt = Sdf.ValueTypeNames


def _light(world: Sdf.PrimSpec, name: str, kind: str, x: float, **attrs: object) -> None:
    spec = Sdf.PrimSpec(world, name, Sdf.SpecifierDef, kind)
    photometric = any(k.startswith("photometric:") for k in attrs)
    if photometric:
        spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=[S.API_NAME]))
    Sdf.AttributeSpec(spec, "xformOp:translate", vt.Double3).default = (x, 0.0, HEIGHT)
    Sdf.AttributeSpec(spec, "xformOpOrder", vt.TokenArray).default = ["xformOp:translate"]
    types = {S.FILE: vt.Asset, S.MODE: vt.Token}
    for name_, value in attrs.items():
        attr_type = types.get(name_) or (vt.Bool if isinstance(value, bool) else vt.Float)
        Sdf.AttributeSpec(spec, name_, attr_type).default = \
            Sdf.AssetPath(str(value)) if attr_type == vt.Asset else value


@pytest.fixture(scope="module")
def measured(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, object]]:
    exe = bpy_python("the Blender balance test")
    tmp = tmp_path_factory.mktemp("balance")
    (tmp / "profiles").mkdir()
    v = np.linspace(0.0, 180.0, 19)
    for cd in (1000.0, 37.0):   # isotropic profiles usdies writes itself
        iso = make_profile(v, np.array([0.0]), np.full((1, v.size), cd), lumens_per_lamp=-1)
        usdies.write_ies(iso, tmp / "profiles" / f"iso_{cd:g}.ies")
    layer = Sdf.Layer.CreateNew(str(tmp / "mixed.usda"))
    layer.pseudoRoot.SetInfo("upAxis", "Z")
    layer.pseudoRoot.SetInfo("metersPerUnit", 1.0)
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    layer.defaultPrim = "World"
    r = 0.05
    _light(world, "PlainSphere", "SphereLight", -7.0, **{
        "inputs:intensity": 4000.0, "inputs:radius": r, "inputs:normalize": True})
    _light(world, "PlainSphereRaw", "SphereLight", -5.0, **{
        "inputs:intensity": 1000.0 / (math.pi * r * r), "inputs:radius": r})
    _light(world, "PlainDisk", "DiskLight", -3.0, **{
        "inputs:intensity": 1000.0, "inputs:radius": 0.02, "inputs:normalize": True})
    _light(world, "PhotoSphere", "SphereLight", -1.0, **{
        S.FILE: "./profiles/iso_1000.ies", "inputs:radius": r})
    _light(world, "PhotoSphereMask", "SphereLight", 1.0, **{
        S.FILE: "./profiles/iso_37.ies", S.MODE: "mask",
        S.DESIRED_FLUX: 4.0 * math.pi * 1000.0, "inputs:radius": r})
    _light(world, "PhotoDisk", "DiskLight", 3.0, **{
        S.FILE: "./profiles/iso_1000.ies", "inputs:radius": 0.02})
    (tmp / "profiles" / SPOT.name).write_bytes(SPOT.read_bytes())
    _light(world, "PhotoSpot", "SphereLight", 5.0, **{
        S.FILE: f"./profiles/{SPOT.name}", S.MULTIPLIER: 2.0, "inputs:radius": 0.001})
    layer.Save()
    report = process_stage(str(tmp / "mixed.usda"), str(tmp / "out"), target="cycles")
    assert report.ok, report.to_json()["errors"]
    from usdies.cli import main

    blend = tmp / "mixed.blend"
    assert main(["blender", str(tmp / "out" / "mixed.usda"), "-o", str(blend),
                 "--bpy", exe]) == 0
    out = tmp / "balance.json"
    run = subprocess.run([exe, str(DRIVER), str(blend), "--out", str(out)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    got = json.loads(out.read_text())["lights"]
    stage = Usd.Stage.Open(str(tmp / "out" / "mixed.usda"))
    by_name = {}
    for entry in got:
        name = entry["object"].split(".")[0]
        prim = stage.GetPrimAtPath(f"/World/{name}")
        assert prim, entry
        by_name[name] = entry
    return by_name


PLAIN = ("PlainSphere", "PlainSphereRaw", "PlainDisk")
PHOTOMETRIC = ("PhotoSphere", "PhotoSphereMask", "PhotoDisk")


@pytest.mark.parametrize("name", PLAIN + PHOTOMETRIC)
def test_a_light_of_1000_cd_gives_250_lux_at_2_m(measured, name: str) -> None:  # type: ignore[no-untyped-def]
    entry = measured[name]
    assert (entry["ies_strength"] is None) == (name in PLAIN)
    assert entry["irradiance"] == pytest.approx(1000.0 / HEIGHT ** 2, rel=0.01), entry


def test_plain_and_photometric_lights_keep_their_balance(measured) -> None:  # type: ignore[no-untyped-def]
    plain = [measured[n]["irradiance"] for n in PLAIN]
    photometric = [measured[n]["irradiance"] for n in PHOTOMETRIC]
    ratio = float(np.mean(photometric) / np.mean(plain))
    assert ratio == pytest.approx(1.0, rel=0.01), (plain, photometric)


def test_a_measured_spot_gives_the_lux_usdies_predicts(measured) -> None:  # type: ignore[no-untyped-def]
    profile = usdies.read_profile(SPOT)
    nadir = float(usdies.intensity(profile, np.array([[0.0, 0.0, -1.0]]))[0])
    entry = measured["PhotoSpot"]
    assert entry["ies_strength"] == pytest.approx(177.83)
    assert entry["irradiance"] == pytest.approx(2.0 * nadir / HEIGHT ** 2, rel=0.01), entry
