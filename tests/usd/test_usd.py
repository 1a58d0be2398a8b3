"""The USD side: schema, processor, interop, validators, batch and packaging, checked on the
stages they author."""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from pxr import Gf, Sdf, Usd, UsdLux

import usdies
from usdies.cli import main
from usdies.photometry import luminous_flux, mean_over_c
from usdies.usd import schema as S
from usdies.usd.interop import luminance
from usdies.usd.process import process, process_stage
from usdies.usd.validators import validate_stage

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "stages" / "profiles"


def tree_digest(folder: Path) -> dict[str, tuple[str, int]]:
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_file():
            out[str(p.relative_to(folder))] = (hashlib.sha256(p.read_bytes()).hexdigest(),
                                               p.stat().st_mtime_ns)
    return out


def sdf_stage(path: Path, lights: list[dict[str, object]]) -> None:
    """A stage authored with plain Sdf: the attribute names, no usdies API."""
    layer = Sdf.Layer.CreateNew(str(path))
    layer.defaultPrim = "World"
    layer.pseudoRoot.SetInfo("upAxis", "Y")
    layer.pseudoRoot.SetInfo("metersPerUnit", 1.0)
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    for spec in lights:
        prim = Sdf.PrimSpec(world, str(spec["name"]), Sdf.SpecifierDef,
                            str(spec.get("type", "SphereLight")))
        if spec.get("api", True):
            prim.SetInfo("apiSchemas", Sdf.TokenListOp.Create(
                prependedItems=["PhotometricLightAPI"]))
        for name, (tname, value) in dict(spec.get("attrs", {})).items():  # type: ignore[call-overload]
            a = Sdf.AttributeSpec(prim, name, getattr(Sdf.ValueTypeNames, tname),
                                  variability=Sdf.VariabilityUniform if name.endswith(
                                      ("mode", "layout")) else Sdf.VariabilityVarying)
            a.default = Sdf.AssetPath(value) if tname == "Asset" else value
    layer.Save()


@pytest.fixture
def scene(tmp_path: Path) -> Path:
    prof = tmp_path / "profiles"
    shutil.copytree(PROFILES, prof)
    stage = tmp_path / "scene.usda"
    sdf_stage(stage, [
        {"name": "Spot",
         "attrs": {"photometric:file": ("Asset", "./profiles/gallery_spot_15.ies")}},
        {"name": "Masked", "attrs": {
            "photometric:file": ("Asset", "./profiles/gallery_spot_15.ies"),
            "photometric:mode": ("Token", "mask"), "photometric:desiredFlux": ("Float", 600.0)}},
        {"name": "Street", "attrs": {
            "photometric:file": ("Asset", "./profiles/street_type2.ies"),
            "photometric:multiplier": ("Float", 2.0), "inputs:exposure": ("Float", 1.0),
            "inputs:color": ("Color3f", Gf.Vec3f(1.0, 0.8, 0.6))}},
    ])
    return stage


# -- schema ---------------------------------------------------------------------------------------
def test_schema_is_registered_and_documented() -> None:
    S.ensure_registered()
    d = Usd.SchemaRegistry().FindAppliedAPIPrimDefinition("PhotometricLightAPI")
    assert d is not None
    names = set(d.GetPropertyNames())
    assert {S.FILE, S.MODE, S.DESIRED_FLUX, S.MULTIPLIER, S.TILT, S.BAKE_LAYOUT,
            S.BAKE_TOLERANCE, *S.BAKED.values()} <= names
    assert d.GetAttributeFallbackValue(S.MODE) == "profile"
    assert d.GetAttributeFallbackValue(S.MULTIPLIER) == 1
    assert d.GetAttributeFallbackValue(S.BAKE_TOLERANCE) == pytest.approx(0.005)
    source = (ROOT / "schemas" / "schema.usda").read_text()
    # every attribute documented with its unit or range
    assert source.count("doc = ") >= len(names) + 1


def test_can_only_apply_to_lights() -> None:
    stage = Usd.Stage.CreateInMemory()
    light = UsdLux.SphereLight.Define(stage, "/L").GetPrim()
    xform = stage.DefinePrim("/X", "Xform")
    assert light.CanApplyAPI(S.API_NAME) and not xform.CanApplyAPI(S.API_NAME)
    with pytest.raises(usdies.UsdiesError, match="applies only to lights"):
        S.apply_photometric(xform, file="a.ies")
    with pytest.raises(usdies.UsdiesError, match="mask mode needs"):
        S.apply_photometric(light, file="a.ies", mode="mask")
    S.apply_photometric(light, file="a.ies", mode="mask", desired_flux=500, tilt=10)
    assert light.HasAPI(S.API_NAME)
    assert light.GetAttribute(S.DESIRED_FLUX).Get() == 500
    assert S.baked(light).intensity is None


def test_regenerating_the_schema_gives_no_difference(tmp_path: Path) -> None:
    subprocess.run([sys.executable, str(ROOT / "schemas" / "generate.py"), str(tmp_path)],
                   check=True)
    for name in ("generatedSchema.usda", "plugInfo.json"):
        assert (tmp_path / name).read_bytes() == (ROOT / "schemas" / name).read_bytes(), name


def test_schema_folder_works_alone_through_pxr_pluginpath(tmp_path: Path) -> None:
    code = (
        "import sys\n"
        "from pxr import Usd, UsdLux, UsdValidation\n"
        "assert 'usdies' not in sys.modules\n"
        "d = Usd.SchemaRegistry().FindAppliedAPIPrimDefinition('PhotometricLightAPI')\n"
        "s = Usd.Stage.CreateInMemory(); p = UsdLux.SphereLight.Define(s, '/L').GetPrim()\n"
        "print(d is not None, p.CanApplyAPI('PhotometricLightAPI'))\n"
        "r = UsdValidation.ValidationRegistry()\n"
        "names = [str(m.name) for m in r.GetAllValidatorMetadata()]\n"
        "print(sorted(n for n in names if n.startswith('usdies')))\n"
        "v = r.GetOrLoadValidatorByName('usdies.usd.validators:ProfileResolves')\n"
        "p.ApplyAPI('PhotometricLightAPI')\n"
        "print([e.GetIdentifier() for e in v.Validate(p)])\n")
    env = {k: v for k, v in os.environ.items() if not k.startswith("PXR_")}
    env["PXR_PLUGINPATH_NAME"] = str(ROOT / "schemas")
    env["PYTHONPATH"] = str(ROOT)
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       check=True, cwd=tmp_path)
    lines = r.stdout.splitlines()
    assert lines[0] == "True True"
    assert eval(lines[1]) == sorted(f"usdies.usd.validators:{n}" for n in (
        "AppliedToLight", "BakedResultsCurrent", "BakedTextureExists", "MaskHasDesiredFlux",
        "ProfileReadable", "ProfileResolves", "ShapingNotDoubled"))
    assert "MissingProfile" in lines[2]


# -- processor ------------------------------------------------------------------------------------
def test_plain_sdf_stage_processes_and_validates_clean(scene: Path, tmp_path: Path) -> None:
    before = tree_digest(scene.parent / "profiles"), scene.read_bytes()
    out = tmp_path / "out"
    report = process_stage(str(scene), str(out))
    assert report.ok, report.to_json()
    assert [lr.path for lr in report.lights] == ["/World/Spot", "/World/Masked", "/World/Street"]
    assert report.profiles_distinct == 2 and report.profiles_baked == 2
    stage = Usd.Stage.Open(str(out / "scene.usda"))
    assert stage.GetRootLayer().subLayerPaths == ["./scene.photometric.usda", "../scene.usda"]
    assert UsdGeom_up(stage) == "Y" and stage.GetDefaultPrim().GetName() == "World"
    errors = validate_stage(stage)
    assert errors == [], [(e.GetIdentifier(), e.GetMessage()) for e in errors]
    assert main(["validate", str(out / "scene.usda")]) == 0
    assert (tree_digest(scene.parent / "profiles"), scene.read_bytes()) == before


def UsdGeom_up(stage: Usd.Stage) -> str:
    from pxr import UsdGeom

    return str(UsdGeom.GetStageUpAxis(stage))


def test_baked_values_match_an_independent_computation(scene: Path, tmp_path: Path) -> None:
    process_stage(str(scene), str(tmp_path / "out"))
    stage = Usd.Stage.Open(str(tmp_path / "out" / "scene.usda"))
    spot = usdies.read_profile(PROFILES / "gallery_spot_15.ies")
    street = usdies.read_profile(PROFILES / "street_type2.ies")
    # independent references: Sobol flux, the file's own numbers, the C-mean by quadrature
    spot_flux = luminous_flux(spot, "sobol", samples=1 << 20, seed=9).value
    street_flux = luminous_flux(street, "sobol", samples=1 << 20, seed=9).value
    b = S.baked(stage.GetPrimAtPath("/World/Spot"))
    assert b.layout == "1d"
    assert b.integrated_flux == pytest.approx(spot_flux, rel=1e-4)
    assert b.declared_flux == pytest.approx(1412.0)            # [LAMP] lumens written in file
    assert b.max_intensity == pytest.approx(float(spot.candela.max()), rel=1e-6)  # rotational
    assert b.multiplier == 1 and b.intensity == pytest.approx(b.max_intensity)
    assert b.texture_error is not None and b.texture_error <= 0.005
    assert b.texture is not None and os.path.isfile(b.texture)
    m = S.baked(stage.GetPrimAtPath("/World/Masked"))
    assert m.multiplier == pytest.approx(600.0 / spot_flux, rel=1e-4)
    assert m.intensity == pytest.approx(m.max_intensity * m.multiplier, rel=1e-6)
    assert m.texture == b.texture                               # one bake per distinct profile
    st = S.baked(stage.GetPrimAtPath("/World/Street"))
    assert st.layout == "2d" and st.multiplier == 2
    assert st.max_intensity == pytest.approx(float(street.candela.max()), rel=1e-6)
    assert st.integrated_flux == pytest.approx(street_flux, rel=1e-4)
    assert st.intensity == pytest.approx(2 * float(street.candela.max()), rel=1e-6)
    assert mean_over_c(street).max() < st.max_intensity


def sphere_light_peak_intensity(prim: Usd.Prim, space: str) -> float:
    """Integrate a sphere light's emission the UsdLux way: luminance L = intensity x
    2^exposure x Y(color) / area (normalize on) over the sphere's surface, projected towards
    one direction (Lambertian): the radiant intensity in candela."""
    intensity = prim.GetAttribute("inputs:intensity").Get()
    exposure = prim.GetAttribute("inputs:exposure").Get() or 0.0
    color = prim.GetAttribute("inputs:color").Get()
    radius = prim.GetAttribute("inputs:radius").Get()
    assert prim.GetAttribute("inputs:normalize").Get() is True
    area = 4 * math.pi * radius ** 2
    y = Gf.Vec3d(Gf.ColorSpace(space).GetRGBToXYZ().GetRow(1)) * Gf.Vec3d(*color)
    lum = intensity * 2 ** exposure * y / area
    n = 400_000
    k = np.arange(n) + 0.5                       # Fibonacci points: equal areas
    z = 1 - 2 * k / n
    phi = k * math.pi * (3 - math.sqrt(5))
    normals = np.stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z], 1)
    d = np.array([0.3, -0.2, -0.93])
    d /= np.linalg.norm(d)
    return float(np.sum(lum * np.clip(normals @ d, 0, None)) * area / n)


def test_usdlux_interop_reproduces_the_baked_intensity(scene: Path, tmp_path: Path) -> None:
    process_stage(str(scene), str(tmp_path / "out"))
    stage = Usd.Stage.Open(str(tmp_path / "out" / "scene.usda"))
    for path, colour in (("/World/Spot", (1, 1, 1)), ("/World/Street", (1.0, 0.8, 0.6))):
        prim = stage.GetPrimAtPath(path)
        api = UsdLux.ShapingAPI(prim)
        assert prim.HasAPI(UsdLux.ShapingAPI)
        assert api.GetShapingIesFileAttr().Get().resolvedPath.endswith(".ies")
        assert api.GetShapingIesNormalizeAttr().Get() is False
        b = S.baked(prim)
        per_candela = sphere_light_peak_intensity(prim, "lin_rec709_scene")
        # usdlux renderers multiply the emission by the raw candela of the file they read (the
        # renderer-facing profile): its peak times the sphere's emission is the baked peak
        rendered = usdies.read_profile(api.GetShapingIesFileAttr().Get().resolvedPath)
        source = usdies.read_profile(prim.GetAttribute(S.FILE).Get().resolvedPath)
        assert rendered.max_candela == pytest.approx(source.max_candela, rel=1e-12)
        assert per_candela * rendered.max_candela == pytest.approx(
            source.max_candela * b.multiplier, rel=1e-3)
        assert luminance(colour) == pytest.approx(
            Gf.Vec3d(Gf.ColorSpace("lin_rec709_scene").GetRGBToXYZ().GetRow(1)) * Gf.Vec3d(*colour),
            rel=1e-6)


def test_luminance_in_other_colour_spaces_matches_usd() -> None:
    for space in ("lin_ap1_scene", "lin_rec2020_scene", "lin_ap0_scene"):
        c = (0.2, 0.7, 0.4)
        ref = Gf.Vec3d(Gf.ColorSpace(space).GetRGBToXYZ().GetRow(1)) * Gf.Vec3d(*c)
        assert luminance(c, space) == pytest.approx(ref, rel=1e-6)


def test_second_run_changes_no_byte_and_changes_are_rebaked(scene: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    process_stage(str(scene), str(out))
    first = tree_digest(out)
    r2 = process_stage(str(scene), str(out))
    assert tree_digest(out) == first and r2.profiles_baked == 0
    # a changed profile file: stale results are detected, and the next run re-bakes
    spot = usdies.read_profile(PROFILES / "gallery_spot_15.ies")
    brighter = usdies.make_profile(spot.vertical_angles, spot.horizontal_angles,
                                   spot.candela * 1.5, lumens_per_lamp=1412)
    usdies.write_ies(brighter, scene.parent / "profiles" / "gallery_spot_15.ies")
    stale = [e.GetIdentifier() for e in validate_stage(Usd.Stage.Open(str(out / "scene.usda")),
                                                         builtin=False)]
    assert stale.count("usdies.usd.validators:BakedResultsCurrent.BakedResultsStale") == 2
    r3 = process_stage(str(scene), str(out))
    assert r3.ok and r3.profiles_baked == 1
    stage = Usd.Stage.Open(str(out / "scene.usda"))
    assert S.baked(stage.GetPrimAtPath("/World/Spot")).max_intensity == pytest.approx(
        1.5 * float(spot.candela.max()), rel=1e-6)
    assert validate_stage(stage, builtin=False) == []


def test_bad_lights_are_reported_and_the_rest_processed(tmp_path: Path) -> None:
    shutil.copytree(PROFILES, tmp_path / "profiles")
    (tmp_path / "profiles" / "broken.ies").write_text("IESNA:LM-63-2002\nTILT=NONE\n1 2 x\n")
    stage = tmp_path / "bad.usda"
    good = ("Asset", "./profiles/office_downlight.ies")
    sdf_stage(stage, [
        {"name": "Good", "attrs": {"photometric:file": good}},
        {"name": "Missing", "attrs": {"photometric:file": ("Asset", "./profiles/nope.ies")}},
        {"name": "Broken", "attrs": {"photometric:file": ("Asset", "./profiles/broken.ies")}},
        {"name": "NoFlux", "attrs": {"photometric:file": good,
                                     "photometric:mode": ("Token", "mask")}},
        {"name": "NotALight", "type": "Xform", "attrs": {"photometric:file": good}},
    ])
    r = process_stage(str(stage), str(tmp_path / "out"))
    status = {lr.path: (lr.status, lr.message) for lr in r.lights}
    assert status["/World/Good"][0] == "baked"
    assert "does not resolve" in status["/World/Missing"][1]
    assert "nope.ies" in status["/World/Missing"][1]
    assert "broken.ies" in status["/World/Broken"][1] and ":3:" in status["/World/Broken"][1]
    assert "desiredFlux > 0" in status["/World/NoFlux"][1]
    assert "applies only to lights" in status["/World/NotALight"][1]
    assert not r.ok and r.output is not None
    found = {e.GetIdentifier().rsplit(".", 1)[-1]
             for e in validate_stage(Usd.Stage.Open(r.output), builtin=False)}
    assert {"UnresolvedProfile", "UnreadableProfile", "MaskWithoutDesiredFlux",
            "NotALight"} <= found


def test_lights_in_referenced_and_instanced_assets(tmp_path: Path) -> None:
    shutil.copytree(PROFILES, tmp_path / "profiles")
    asset = Sdf.Layer.CreateNew(str(tmp_path / "lamp.usda"))
    lamp = Sdf.PrimSpec(asset, "Lamp", Sdf.SpecifierDef, "Xform")
    asset.defaultPrim = "Lamp"
    bulb = Sdf.PrimSpec(lamp, "Bulb", Sdf.SpecifierDef, "SphereLight")
    bulb.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["PhotometricLightAPI"]))
    a = Sdf.AttributeSpec(bulb, "photometric:file", Sdf.ValueTypeNames.Asset)
    a.default = Sdf.AssetPath("./profiles/office_downlight.ies")   # relative to lamp.usda
    asset.Save()
    (tmp_path / "rooms").mkdir()
    main_layer = Sdf.Layer.CreateNew(str(tmp_path / "rooms" / "office.usda"))
    world = Sdf.PrimSpec(main_layer, "World", Sdf.SpecifierDef, "Xform")
    for i, inst in enumerate((True, True, False)):
        p = Sdf.PrimSpec(world, f"Lamp{i}", Sdf.SpecifierDef, "Xform")
        p.referenceList.Prepend(Sdf.Reference("../lamp.usda"))
        p.instanceable = inst
    main_layer.Save()
    out = tmp_path / "out"
    r = process_stage(str(tmp_path / "rooms" / "office.usda"), str(out))
    assert r.ok, r.to_json()
    assert sorted(lr.path for lr in r.lights) == [f"/World/Lamp{i}/Bulb" for i in range(3)]
    assert r.profiles_baked == 1
    stage = Usd.Stage.Open(str(out / "office.usda"))
    for i in range(3):
        b = S.baked(stage.GetPrimAtPath(f"/World/Lamp{i}/Bulb"))
        assert b.intensity and b.intensity > 0 and b.texture and os.path.isfile(b.texture)
    assert validate_stage(stage, builtin=False) == []


def test_profile_inside_a_usdz_is_read_through_ar(scene: Path, tmp_path: Path) -> None:
    from pxr import UsdUtils

    pkg = tmp_path / "scene.usdz"
    assert UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(str(scene)), str(pkg))
    with zipfile.ZipFile(pkg) as z:
        assert any(n.endswith("gallery_spot_15.ies") for n in z.namelist())
    shutil.rmtree(tmp_path / "profiles")     # only the packaged copies remain
    r = process_stage(str(pkg), str(tmp_path / "out"))
    assert r.ok, r.to_json()
    stage = Usd.Stage.Open(str(tmp_path / "out" / "scene.usda"))
    assert S.baked(stage.GetPrimAtPath("/World/Spot")).intensity == pytest.approx(12336.7,
                                                                                 rel=1e-6)


def test_batch_in_parallel_with_a_json_report(scene: Path, tmp_path: Path) -> None:
    other = tmp_path / "other.usda"
    sdf_stage(other, [{"name": "Down", "attrs": {
        "photometric:file": ("Asset", "./profiles/office_downlight.ies")}}])
    missing = tmp_path / "missing.usda"
    out = tmp_path / "out"
    reports = process([str(scene), str(other), str(missing)], str(out), jobs=2, progress=False)
    assert [r.ok for r in reports] == [True, True, False]
    assert "cannot open" in (reports[2].error or "")
    status = main(["process", str(scene), str(other), "-o", str(out), "-j", "2", "-q",
                   "--report", str(tmp_path / "report.json")])
    assert status == 0
    doc = json.loads((tmp_path / "report.json").read_text())
    assert doc["ok"] and doc["lights"] == 4 and doc["profiles_baked"] == 0   # already baked
    assert main(["process", str(missing), "-o", str(out), "-q"]) == 1


@pytest.mark.parametrize("baked_only", [False, True])
def test_package_carries_the_baked_results_and_passes_usds_validators(
        scene: Path, tmp_path: Path, baked_only: bool) -> None:
    """The default package carries the renderer-facing IES files its lights name and no
    source profile; --baked-only carries no IES file at all. USD's validators find nothing
    but the file-type finding on those .ies files (the documented exception)."""
    process_stage(str(scene), str(tmp_path / "out"))
    pkg = tmp_path / "dist" / "scene.usdz"
    assert main(["package", str(tmp_path / "out" / "scene.usda"), "-o", str(pkg),
                 *(["--baked-only"] if baked_only else [])]) == 0
    with zipfile.ZipFile(pkg) as z:
        names = z.namelist()
    assert any(n.endswith(".png") for n in names)
    stage = Usd.Stage.Open(str(pkg))
    named = set()
    for prim in stage.Traverse():
        ies = prim.GetAttribute("inputs:shaping:ies:file")
        if ies and ies.Get() is not None and ies.Get().path:
            named.add(ies.Get().resolvedPath.split("[", 1)[1].rstrip("]"))
        if prim.HasAPI("PhotometricLightAPI"):
            assert not prim.GetAttribute(S.FILE).Get().path   # the source: left out
    profiles = {n for n in names if n.lower().endswith((".ies", ".ldt"))}
    assert profiles == named and (not named if baked_only else len(named) >= 1)
    b = S.baked(stage.GetPrimAtPath("/World/Street"))
    assert b.texture and ".usdz[" in b.texture and b.intensity == pytest.approx(
        S.baked(Usd.Stage.Open(str(tmp_path / "out" / "scene.usda"))
                .GetPrimAtPath("/World/Street")).intensity)
    found = {(e.GetName(), "'ies'" in str(e.GetMessage()))
             for e in validate_stage(stage, builtin=True)}   # USD's validators included
    assert found <= (set() if baked_only else {("UnsupportedFileExtensionInPackage", True)})
    assert main(["validate", str(pkg)]) == 0


def test_package_with_profiles_is_the_one_documented_exception(scene: Path, tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]
                                                              ) -> None:
    process_stage(str(scene), str(tmp_path / "out"))
    pkg = tmp_path / "dist" / "scene.usdz"
    assert main(["package", str(tmp_path / "out" / "scene.usda"), "-o", str(pkg),
                 "--with-profiles"]) == 0
    with zipfile.ZipFile(pkg) as z:
        names = z.namelist()
    assert any(n.endswith(".ies") for n in names) and any(n.endswith(".png") for n in names)
    assert validate_stage(Usd.Stage.Open(str(pkg)), builtin=False) == []
    capsys.readouterr()
    assert main(["validate", str(pkg)]) == 0
    text = capsys.readouterr().out
    assert "Documented exception" in text and "FileExtensionValidator" in text
    assert "0 error(s)" in text


def test_registration_that_comes_too_late_is_a_clear_error(tmp_path: Path) -> None:
    code = (
        "from pxr import Usd\n"
        "Usd.SchemaRegistry().FindConcretePrimDefinition('SphereLight')  # registry built\n"
        "import usdies\n"
        "from usdies.usd import schema\n"
        "try:\n"
        "    schema.ensure_registered()\n"
        "except usdies.UsdiesError as e:\n"
        "    print('ERROR', e)\n")
    env = {k: v for k, v in os.environ.items() if not k.startswith("PXR_")}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       check=True, cwd=tmp_path)
    assert r.stdout.startswith("ERROR USD's schema registry was built before usdies")
    assert "PXR_PLUGINPATH_NAME=" in r.stdout and "Import usdies before" in r.stdout


def test_the_installed_package_carries_the_schema_folder() -> None:
    folder = Path(S.plugin_folder())
    assert (folder / "plugInfo.json").is_file() and (folder / "generatedSchema.usda").is_file()
    assert json.loads((folder / "plugInfo.json").read_text())["Plugins"][0]["Name"] == "usdies"
