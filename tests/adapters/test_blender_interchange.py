"""Blender interchange: a stage processed for Cycles, brought into Blender through
``usdies_blender`` (Blender's own USD importer, then an IES Texture node tree on every light),
renders in Cycles what usdies' reference renders.

``tests/blender/render_stage.py`` (run in the bpy venv as a subprocess) imports the stage with
``usdies_blender.import_stage`` and renders it like for like with
``usdies.render.stage.render_stage(..., reference=True)``: white Lambertian surfaces shaded
flat, no shadows (``light.use_shadow`` off), no bounces, 1 sample at each pixel centre, each
light alone and the renders summed. Irradiance = pi x radiance, in lux: Blender's importer maps
UsdLux's units 1:1 and usdies_blender's IES node (Strength 177.83, undoing Cycles' own lm/W)
keeps one candela one W/sr. Over the lit pixels (the reference's hits above 1 % of its 99th
percentile) the median of |cycles / usdies - 1| must be within 2 %.

The bpy venv is `.venv-bpy` (``make bpy``); ``USDIES_BPY_PYTHON`` names another interpreter.
Under CI a missing bpy fails the tests that need it instead of skipping them.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from bpy_support import bpy_python
from pxr import Sdf

import usdies
from usdies.adapters.blender import blender_manifest, write_manifest
from usdies.errors import UsdiesError
from usdies.usd.interop import TARGETS
from usdies.usd.process import process
from usdies.usd.renderer_files import reader_flux

ROOT = Path(__file__).resolve().parents[2]
DRIVER = ROOT / "tests" / "blender" / "render_stage.py"
STAGES = ("gallery", "street")
W, H = 160, 90


def _variant(tmp: Path) -> Path:
    """The gallery as a Z-up stage in centimetres: the same World referenced under a root
    turned +90 degrees about X and scaled 100, metersPerUnit 0.01 (the camera's clipping
    range rescaled with it). Blender should import exactly the gallery's scene in metres."""
    path = tmp / "gallery_cm_z.usda"
    layer = Sdf.Layer.CreateNew(str(path))
    layer.defaultPrim = "Root"
    layer.pseudoRoot.SetInfo("metersPerUnit", 0.01)
    layer.pseudoRoot.SetInfo("upAxis", "Z")
    vt = Sdf.ValueTypeNames
    root = Sdf.PrimSpec(layer, "Root", Sdf.SpecifierDef, "Xform")
    Sdf.AttributeSpec(root, "xformOp:rotateX", vt.Float).default = 90.0
    Sdf.AttributeSpec(root, "xformOp:scale", vt.Float3).default = (100.0, 100.0, 100.0)
    Sdf.AttributeSpec(root, "xformOpOrder", vt.TokenArray,
                      variability=Sdf.VariabilityUniform).default = ["xformOp:rotateX",
                                                                     "xformOp:scale"]
    world = Sdf.PrimSpec(root, "World", Sdf.SpecifierDef, "Xform")
    world.referenceList.Prepend(Sdf.Reference(str(ROOT / "stages" / "gallery.usda"), "/World"))
    cam = Sdf.CreatePrimInLayer(layer, "/Root/World/Camera")
    cam.specifier = Sdf.SpecifierOver
    Sdf.AttributeSpec(cam, "clippingRange", vt.Float2).default = (5.0, 50000.0)
    layer.Save()
    return path


def _coloured(tmp: Path) -> Path:
    """The gallery with a warm, colour-temperature, +0.5-stop Spot0 and a blue, -1-stop Flood1
    (an override layer over it): what Blender's importer carries (colour, exposure) and what
    it drops (colour temperature, folded into the manifest's colour)."""
    path = tmp / "gallery_colour.usda"
    layer = Sdf.Layer.CreateNew(str(path))
    layer.defaultPrim = "World"
    layer.pseudoRoot.SetInfo("metersPerUnit", 1.0)
    layer.pseudoRoot.SetInfo("upAxis", "Y")
    layer.subLayerPaths.append(str(ROOT / "stages" / "gallery.usda"))
    vt = Sdf.ValueTypeNames
    for prim, values in (("Spot0", {"inputs:enableColorTemperature": (vt.Bool, True),
                                    "inputs:colorTemperature": (vt.Float, 3000.0),
                                    "inputs:color": (vt.Color3f, (1.0, 0.8, 0.6)),
                                    "inputs:exposure": (vt.Float, 0.5)}),
                         ("Flood1", {"inputs:color": (vt.Color3f, (0.3, 0.6, 1.0)),
                                     "inputs:exposure": (vt.Float, -1.0)})):
        spec = Sdf.CreatePrimInLayer(layer, f"/World/{prim}")
        spec.specifier = Sdf.SpecifierOver
        for name, (type_name, value) in values.items():
            Sdf.AttributeSpec(spec, name, type_name).default = value
    layer.Save()
    return path


VARIANTS = ("gallery_cm_z", "gallery_colour")


@pytest.fixture(scope="module")
def processed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("blender")
    stages = [str(ROOT / "stages" / f"{s}.usda") for s in STAGES] + [str(_variant(tmp)),
                                                                     str(_coloured(tmp))]
    reports = process(stages, str(tmp / "out"), progress=False, target="cycles",
                      allow_roots=(str(ROOT / "stages"),))
    assert all(r.ok for r in reports), [r.to_json() for r in reports]
    for name in (*STAGES, *VARIANTS):
        write_manifest(tmp / "out" / f"{name}.usda", tmp / f"{name}.usdies.json")
    return tmp


def _render(tmp: Path, name: str, *extra: str) -> tuple[Any, dict[str, Any], float]:
    exe = bpy_python("the Blender test")
    tag = "-".join([name, *(e.strip("-") for e in extra)])
    out = tmp / f"{tag}.npz"
    t0 = time.perf_counter()
    r = subprocess.run([exe, str(DRIVER), str(tmp / "out" / f"{name}.usda"),
                        "--manifest", str(tmp / f"{name}.usdies.json"), "--size", f"{W}x{H}",
                        "--out", str(out), *extra],
                       capture_output=True, text=True, timeout=600)
    seconds = time.perf_counter() - t0
    assert r.returncode == 0, r.stderr[-3000:]
    meta = json.loads(out.with_suffix(".json").read_text())
    return np.load(out), meta, seconds


@pytest.fixture(scope="module")
def cycles(processed: Path) -> dict[str, tuple[Any, dict[str, Any], float]]:
    return {name: _render(processed, name) for name in (*STAGES, *VARIANTS)}


@pytest.fixture(scope="module")
def reference(processed: Path) -> dict[str, Any]:
    from usdies.render.stage import render_stage

    return {name: render_stage(str(processed / "out" / f"{name}.usda"), width=W, height=H,
                               reference=True) for name in (*STAGES, "gallery_colour")}


def _agreement(lux: Any, ref: Any) -> dict[str, float]:
    e = ref.illuminance
    lit = ref.hit & (e > 0.01 * float(np.percentile(e[ref.hit], 99)))
    ratio = lux[lit] / e[lit]
    return {"lit_pixels": int(lit.sum()),
            "median_abs": float(np.median(np.abs(ratio - 1.0))),
            "median_ratio": float(np.median(ratio)),
            "p95_abs": float(np.percentile(np.abs(ratio - 1.0), 95)),
            "sum_ratio": float(lux[lit].sum() / e[lit].sum())}


# -- the manifest (no Blender needed) -----------------------------------------------------------
def test_manifest_lists_every_processed_light(processed: Path) -> None:
    from pxr import Usd

    m = json.loads((processed / "gallery.usdies.json").read_text())
    assert m["format"] == "usdies-blender-manifest" and m["target"] == "cycles"
    assert (m["up_axis"], m["meters_per_unit"], m["camera"]) == ("Y", 1.0, "/World/Camera")
    assert [e["path"] for e in m["lights"]] == [f"/World/{n}" for n in (
        "Spot0", "Spot1", "Spot2", "Flood0", "Flood1")] and not m["skipped"]
    stage = Usd.Stage.Open(str(processed / "out" / "gallery.usda"))
    for e in m["lights"]:
        prim = stage.GetPrimAtPath(e["path"])
        assert e["name"] == prim.GetName() and e["usd_type"] == "SphereLight"
        assert e["blender_type"] == "POINT" and e["treat_as_point"]
        assert os.path.isabs(e["ies_file"]) and os.path.isfile(e["ies_file"])
        assert e["intensity"] == pytest.approx(prim.GetAttribute("inputs:intensity").Get())
        assert e["energy"] == pytest.approx(math.pi * e["intensity"], rel=1e-12)
        # a point light of energy P with the IES node emits P x the file's candela: the
        # baked multiplier in profile mode; in mask mode desired / the flux of the file as
        # Cycles reads it (Catmull-Rom), within 0.1 % of the baked texture's desired / flux
        multiplier = prim.GetAttribute("photometric:baked:multiplier").Get()
        if prim.GetAttribute("photometric:mode").Get() == "mask":
            read = reader_flux(usdies.read_profile(e["ies_file"]), TARGETS["cycles"])[0]
            desired = prim.GetAttribute("photometric:desiredFlux").Get()
            assert e["candela_per_file_candela"] == pytest.approx(desired / read, rel=1e-6)
            assert e["candela_per_file_candela"] == pytest.approx(multiplier, rel=1e-3)
        else:
            assert e["candela_per_file_candela"] == pytest.approx(multiplier, rel=1e-6)
        # Blender's frame: a Y-up stage turned +90 degrees about X, (x, y, z) -> (x, -z, y)
        usd = prim.GetAttribute("xformOp:translate").Get()
        assert [row[3] for row in e["matrix_world"][:3]] == pytest.approx(
            [usd[0], -usd[2], usd[1]])
    cm = blender_manifest(processed / "out" / "gallery_cm_z.usda")
    assert (cm["up_axis"], cm["meters_per_unit"]) == ("Z", 0.01) and cm["notes"]


def test_manifest_refuses_unprocessed_and_other_targets(tmp_path: Path) -> None:
    source = ROOT / "stages" / "street.usda"
    with pytest.raises(UsdiesError, match="not processed") as info:
        blender_manifest(source)
    assert str(source) in str(info.value) and "--target cycles" in str(info.value)
    report = process([str(source)], str(tmp_path), progress=False, target="usdlux")
    assert report[0].ok
    with pytest.raises(UsdiesError, match="processed for target usdlux") as info:
        blender_manifest(tmp_path / "street.usda")
    assert f"usdies process {source} -o {tmp_path} --target cycles" in str(info.value)


def test_manifest_of_an_animated_stage_is_read_at_a_time(tmp_path: Path) -> None:
    """A light whose multiplier is animated gets inputs:intensity time samples: the manifest
    is made at one time (``usdies blender --time T``) and says the light is animated."""
    path = tmp_path / "gallery_animated.usda"
    layer = Sdf.Layer.CreateNew(str(path))
    layer.defaultPrim = "World"
    layer.pseudoRoot.SetInfo("metersPerUnit", 1.0)
    layer.pseudoRoot.SetInfo("upAxis", "Y")
    layer.subLayerPaths.append(str(ROOT / "stages" / "gallery.usda"))
    spec = Sdf.CreatePrimInLayer(layer, "/World/Spot0")
    spec.specifier = Sdf.SpecifierOver
    attr = Sdf.AttributeSpec(spec, "photometric:multiplier", Sdf.ValueTypeNames.Float)
    layer.SetTimeSample(attr.path, 1.0, 1.0)
    layer.SetTimeSample(attr.path, 10.0, 2.0)
    layer.Save()
    (report,) = process([str(path)], str(tmp_path / "out"), progress=False, target="cycles",
                        allow_roots=(str(ROOT / "stages"),))
    assert report.ok, report.to_json()
    at = {t: blender_manifest(tmp_path / "out" / path.name, t) for t in (1.0, 10.0)}
    spot = {t: m["lights"][0] for t, m in at.items()}
    assert spot[10.0]["energy"] == pytest.approx(2.0 * spot[1.0]["energy"], rel=1e-6)
    assert spot[10.0]["candela_per_file_candela"] == pytest.approx(2.0, rel=1e-6)
    assert "inputs:intensity" in spot[1.0]["animated"] and at[10.0]["time"] == 10.0
    assert any("animated" in n for n in at[10.0]["notes"])
    assert not at[10.0]["lights"][1]["animated"]


def test_objects_are_matched_by_name_path_then_transform() -> None:
    """usdies_blender's matching on stand-in objects: Blender's .001 suffixes, a re-parented
    root, an Xform merged into its light, a renamed light found by its transform, and an
    ambiguous or missing one reported."""
    from usdies.adapters.blender import usdies_blender as ub

    def light(name: str, parent: Any = None, kind: str = "POINT", at: float = 0.0,
              data_name: str | None = None) -> Any:
        m = [[1.0, 0.0, 0.0, at], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0],
             [0.0, 0.0, 0.0, 1.0]]
        data = SimpleNamespace(type=kind, name=data_name or name, get=lambda k: None)
        o = SimpleNamespace(name=name, parent=parent, type="LIGHT" if kind else "EMPTY",
                            data=data if kind else None, matrix_world=m)
        o.as_pointer = lambda o=o: id(o)
        return o

    def entry(path: str, at: float = 0.0, kind: str = "POINT") -> dict[str, Any]:
        m = [[1.0, 0.0, 0.0, at], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0],
             [0.0, 0.0, 0.0, 1.0]]
        return {"path": path, "name": path.rsplit("/", 1)[1], "blender_type": kind,
                "matrix_world": m}

    world = light("World.001", kind="")
    rig = light("Rig", kind="")
    world.parent = rig                                  # the import was re-parented
    a = light("Same", light("A", world, kind=""), at=1.0)
    b = light("Same.001", light("B", world, kind=""), at=2.0)
    merged = light("Lamp", world, at=3.0, data_name="Bulb")   # Xform merged into its light
    renamed = light("my key light", None, at=4.0)
    area = light("Panel", world, kind="AREA", at=5.0)
    twins = [light(f"x{k}", None, at=6.0) for k in range(2)]
    manifest = {"lights": [entry("/World/A/Same", 1.0), entry("/World/B/Same", 2.0),
                           entry("/World/Lamp/Bulb", 3.0), entry("/World/Key", 4.0),
                           entry("/World/Panel", 5.0),                  # wrong kind
                           entry("/World/Twin", 6.0), entry("/World/Gone", 9.0)]}
    found = ub.match_objects(manifest, [a, b, merged, renamed, area, *twins, world])
    got = {p: [(o.name, how) for o, how in m] for p, m in found["matches"].items()}
    assert got["/World/A/Same"] == [("Same", "path")]
    assert got["/World/B/Same"] == [("Same.001", "path")]
    assert got["/World/Lamp/Bulb"] == [("Lamp", "path")]
    assert got["/World/Key"] == [("my key light", "transform")]
    assert not got["/World/Panel"] and not got["/World/Twin"] and not got["/World/Gone"]
    assert {u["path"] for u in found["unmatched"]} == {"/World/Panel", "/World/Twin",
                                                       "/World/Gone"}
    assert "2 unclaimed" in next(u["reason"] for u in found["unmatched"]
                                 if u["path"] == "/World/Twin")
    assert set(found["unclaimed"]) == {"Panel", "x0", "x1"}
    assert ub.transform_error(a.matrix_world, entry("/x", 1.0)["matrix_world"])["position"] == 0


# -- Blender -------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", STAGES)
def test_cycles_matches_usdies_reference(cycles, reference, name: str) -> None:  # type: ignore[no-untyped-def]
    data, meta, seconds = cycles[name]
    a = _agreement(data["lux"], reference[name])
    print(json.dumps({"stage": name, **a, "seconds": round(seconds, 2),
                      "renders": meta["renders"]}))
    assert a["median_abs"] < 0.02, a
    assert abs(a["median_ratio"] - 1.0) < 0.02, a


@pytest.mark.parametrize("name", STAGES)
def test_the_importer_made_what_the_manifest_says(cycles, processed, name: str) -> None:  # type: ignore[no-untyped-def]
    """Blender's importer: lights named after their prims (matched by name path), where the
    stage puts them (Y-up turned to Z-up), energy pi x inputs:intensity; usdies_blender then
    makes each a point light with the IES node. Found in the driver's import summary."""
    manifest = json.loads((processed / f"{name}.usdies.json").read_text())
    summary = cycles[name][1]["summary"]
    assert not summary["unmatched"] and not summary["transform_mismatches"]
    for entry, light in zip(manifest["lights"], summary["lights"], strict=True):
        (obj,) = light["objects"]
        assert obj["match"] == "path" and obj["object"] == entry["name"]
        assert obj["transform_ok"], obj["transform"]
        imported = obj["imported"]
        # a ShapingAPI cone opinion (a block included) makes the importer's light a spot
        assert imported["type"] in ("POINT", "SPOT") and obj["type"] == "POINT"
        assert imported["energy"] == pytest.approx(entry["energy"], rel=1e-6)
        assert imported["exposure"] == pytest.approx(entry["exposure"])
        assert obj["radius"] == 0.0                        # treatAsPoint


@pytest.mark.parametrize("name", STAGES)
def test_the_importer_alone_is_isotropic(processed, reference, name: str) -> None:  # type: ignore[no-untyped-def]
    """Without usdies_blender the lights come in without their IES files: far off."""
    data, _meta, _s = _render(processed, name, "--plain")
    a = _agreement(data["lux"], reference[name])
    print(json.dumps({"stage": name, "plain_importer": a}))
    assert a["median_abs"] > 0.5, a


def test_units_and_up_axis_come_through(cycles) -> None:  # type: ignore[no-untyped-def]
    """The gallery as a Z-up stage in centimetres renders the same lux as the metre, Y-up one:
    Blender's importer scales the stage into metres and leaves a Z-up stage unturned, and
    every light lands where the manifest's matrix puts it, at world scale 1."""
    metre = cycles["gallery"][0]["lux"]
    cm, meta, _s = cycles["gallery_cm_z"]
    assert not meta["summary"]["unmatched"]
    for light in meta["summary"]["lights"]:
        (obj,) = light["objects"]
        assert obj["transform_ok"] and obj["transform"]["scale"] == pytest.approx(1.0, abs=1e-6)
    lit = metre > 0.01 * metre.max()
    rel = np.abs(cm["lux"][lit] / metre[lit] - 1.0)
    print(json.dumps({"cm_z_vs_m_y": {"max_rel": float(rel.max()),
                                      "median_rel": float(np.median(rel))}}))
    assert float(np.median(rel)) < 1e-5 and float(rel.max()) < 1e-3


def test_colour_temperature_and_exposure_come_through(cycles, reference, processed) -> None:  # type: ignore[no-untyped-def]
    """Colour and exposure as the importer carries them (Blender's light colour and
    exposure), the colour temperature it drops folded into the colour: the render's
    luminance still matches usdies' reference."""
    data, meta, _s = cycles["gallery_colour"]
    manifest = json.loads((processed / "gallery_colour.usdies.json").read_text())
    spot = manifest["lights"][0]
    assert spot["color_temperature"] == 3000.0 and spot["usd_color"] == pytest.approx(
        [1.0, 0.8, 0.6]) and spot["color"][0] > 1.5 * spot["color"][1]   # warm
    (obj,) = meta["summary"]["lights"][0]["objects"]
    assert obj["imported"]["color"] == pytest.approx([1.0, 0.8, 0.6])
    assert obj["imported"]["exposure"] == pytest.approx(0.5) and obj["exposure"] == 0.5
    a = _agreement(data["lux"], reference["gallery_colour"])
    print(json.dumps({"stage": "gallery_colour", **a}))
    assert a["median_abs"] < 0.02, a


def test_cli_writes_a_blend_with_the_photometry(processed: Path) -> None:
    from usdies.cli import main

    exe = bpy_python("the Blender test")
    out = processed / "cli" / "gallery.blend"
    code = main(["blender", str(processed / "out" / "gallery.usda"), "-o", str(out),
                 "--bpy", exe])
    assert code == 0
    assert out.is_file() and (processed / "cli" / "gallery.usdies.json").is_file()
    check = (
        "import bpy, json, sys\n"
        "bpy.ops.wm.open_mainfile(filepath=sys.argv[1])\n"
        "out = {}\n"
        "for o in bpy.data.objects:\n"
        "    if o.type != 'LIGHT': continue\n"
        "    ies = [n for n in o.data.node_tree.nodes if n.bl_idname == 'ShaderNodeTexIES']\n"
        "    out[o.name] = [o.data.type, o.data.energy, o.data.get('usdies:primPath'),\n"
        "                   ies[0].mode, ies[0].ies.name if ies[0].ies else None,\n"
        "                   ies[0].outputs['Fac'].links[0].to_node.bl_idname]\n"
        "out['_engine'] = bpy.context.scene.render.engine\n"
        "out['_camera'] = bpy.context.scene.camera.name\n"
        "print('RESULT' + json.dumps(out))\n")
    r = subprocess.run([exe, "-c", check, str(out)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    got = json.loads(r.stdout.split("RESULT", 1)[1])
    manifest = json.loads((processed / "cli" / "gallery.usdies.json").read_text())
    assert (got.pop("_engine"), got.pop("_camera")) == ("CYCLES", "Camera")
    assert set(got) == {e["name"] for e in manifest["lights"]}
    for e in manifest["lights"]:
        kind, energy, path, mode, text, feeds = got[e["name"]]
        assert (kind, path, mode, text, feeds) == ("POINT", e["path"], "INTERNAL",
                                                   os.path.basename(e["ies_file"]),
                                                   "ShaderNodeEmission")
        assert energy == pytest.approx(e["energy"], rel=1e-6)


def test_cli_names_the_stage_when_it_cannot_run(tmp_path: Path) -> None:
    import io

    from usdies.cli import main

    err = io.StringIO()
    stage = ROOT / "stages" / "gallery.usda"
    code = main(["blender", str(stage), "-o", str(tmp_path / "x.blend"), "--bpy",
                 str(tmp_path / "no-python")], stderr=err, stdout=io.StringIO())
    assert code == 1 and str(stage) in err.getvalue() and "no such file" in err.getvalue()
