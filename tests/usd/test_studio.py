"""A studio's first day: output names, never writing over an input,
colour spaces, light types a profile means nothing on, and badly typed or non-finite controls.
Every case is built with plain pxr as a DCC would write it."""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path
from typing import Any

import pytest
from pxr import Gf, Sdf, Usd

from usdies.cli import main
from usdies.usd import schema as S
from usdies.usd.interop import luminance
from usdies.usd.process import process, process_stage
from usdies.usd.validators import validate_stage

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "stages" / "profiles"
vt = Sdf.ValueTypeNames


def stage_file(path: Path, lights: dict[str, dict[str, tuple[Any, Any]]],
               light_type: str = "SphereLight", colour_space: str | None = None) -> Path:
    """A stage with /World (ColorSpaceAPI `colour_space` on it) and lights name -> {attr:
    (Sdf type, value)}; photometric:file defaults to the spot profile beside the stage."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not (path.parent / "profiles").exists():
        shutil.copytree(PROFILES, path.parent / "profiles")
    layer = Sdf.Layer.CreateNew(str(path))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    layer.defaultPrim = "World"
    if colour_space:
        world.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["ColorSpaceAPI"]))
        Sdf.AttributeSpec(world, "colorSpace:name", vt.Token,
                          variability=Sdf.VariabilityUniform).default = colour_space
    for name, attrs in lights.items():
        spec = Sdf.PrimSpec(world, name, Sdf.SpecifierDef, attrs.pop("type", (None,
                                                                              light_type))[1])
        spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["PhotometricLightAPI"]))
        attrs.setdefault("photometric:file", (vt.Asset, Sdf.AssetPath(
            "./profiles/gallery_spot_15.ies")))
        for attr, (type_name, value) in attrs.items():
            Sdf.AttributeSpec(spec, attr, type_name).default = value
    layer.Save()
    return path


# -- 1. output names ---------------------------------------------------------------------------
def test_versioned_names_keep_their_whole_stem(tmp_path: Path) -> None:
    a = stage_file(tmp_path / "shot010.v001.usda", {"L": {}})
    b = stage_file(tmp_path / "shot010.v002.usda", {"L": {}})
    reports = process([str(a), str(b)], str(tmp_path / "out"), progress=False)
    assert [r.ok for r in reports] == [True, True]
    assert sorted(p.name for p in (tmp_path / "out").glob("*.usda")) == [
        "shot010.v001.photometric.usda", "shot010.v001.usda",
        "shot010.v002.photometric.usda", "shot010.v002.usda"]


def test_two_inputs_that_would_write_one_output_are_both_refused(tmp_path: Path) -> None:
    a = stage_file(tmp_path / "seq01" / "lighting.usda", {"L": {}})
    b = stage_file(tmp_path / "seq02" / "lighting.usda", {"L": {}})
    c = stage_file(tmp_path / "seq03" / "other.usda", {"L": {}})
    out = tmp_path / "out"
    status = main(["process", str(a), str(b), str(c), "-o", str(out), "-q", "--report",
                   str(tmp_path / "report.json")])
    assert status == 1
    doc = json.loads((tmp_path / "report.json").read_text())
    errors = {Path(s["stage"]).parent.name: s["error"] for s in doc["stages"]}
    assert "would also be written for" in errors["seq01"] and "seq02" in errors["seq01"]
    assert "would also be written for" in errors["seq02"]
    assert errors["seq03"] is None and not (out / "lighting.usda").exists()


@pytest.mark.parametrize("name", [".usda", "bad\nname.usda", "a@b.usda", "x[1].usda"])
def test_a_name_no_layer_can_have_is_a_clear_error(tmp_path: Path, name: str) -> None:
    good = stage_file(tmp_path / "good.usda", {"L": {}})
    bad = tmp_path / name
    shutil.copyfile(good, bad)
    r_bad, r_good = process([str(bad), str(good)], str(tmp_path / "out"), progress=False)
    assert r_good.ok and r_bad.error and "rename the stage" in r_bad.error
    assert "internal error" not in r_bad.error


# -- 2. never write over an input ---------------------------------------------------------------
def test_an_output_folder_that_is_the_input_folder_through_a_symlink(tmp_path: Path) -> None:
    src = stage_file(tmp_path / "shots" / "a.usda", {"L": {}})
    # the processor's output of a.usda is a.usda: the input folder given as the output, via a
    # symlink, must be refused by real path
    os.symlink(tmp_path / "shots", tmp_path / "link")
    before = src.read_bytes()
    r = process_stage(str(src), str(tmp_path / "link"))
    assert r.error and "write over" in r.error and src.read_bytes() == before
    # and the input given through a symlink into the output folder
    os.symlink(src, tmp_path / "alias.usda")
    (r2,) = process([str(tmp_path / "shots" / "a.usda")], str(tmp_path / "shots"),
                    progress=False)
    assert r2.error and src.read_bytes() == before


def test_a_report_pointed_at_an_input_stage_is_refused(tmp_path: Path) -> None:
    src = stage_file(tmp_path / "a.usda", {"L": {}})
    before = src.read_bytes()
    assert main(["process", str(src), "-o", str(tmp_path / "out"), "-q", "--report",
                 str(src)]) == 1
    assert src.read_bytes() == before


# -- 3. colour spaces ----------------------------------------------------------------------------
def test_a_coloured_light_in_acescg_gets_the_acescg_luminance(tmp_path: Path) -> None:
    colour = Gf.Vec3f(1.0, 0.4, 0.1)
    src = stage_file(tmp_path / "a.usda", {"L": {"inputs:color": (vt.Color3f, colour)}},
                     colour_space="lin_ap1_scene")
    r = process_stage(str(src), str(tmp_path / "out"))
    assert r.ok
    out = Usd.Stage.Open(str(tmp_path / "out" / "a.usda"))
    prim = out.GetPrimAtPath("/World/L")
    y_ap1 = Gf.Vec3d(Gf.ColorSpace("lin_ap1_scene").GetRGBToXYZ().GetRow(1)) * Gf.Vec3d(colour)
    assert prim.GetAttribute("inputs:intensity").Get() == pytest.approx(4.0 / y_ap1, rel=1e-5)
    y_709 = luminance(tuple(colour))
    assert abs(y_ap1 / y_709 - 1) > 0.03            # the difference that was lost before
    # a change of the colour space makes the results stale
    layer = Sdf.Layer.FindOrOpen(str(src))
    layer.GetAttributeAtPath("/World.colorSpace:name").default = "lin_rec709_scene"
    layer.Save()
    found = validate_stage(Usd.Stage.Open(str(tmp_path / "out" / "a.usda")), builtin=False)
    assert [e.GetIdentifier().rsplit(".", 1)[-1] for e in found] == ["BakedResultsStale"]


# -- 5. light types ------------------------------------------------------------------------------
@pytest.mark.parametrize("light_type", ["DistantLight", "DomeLight"])
def test_a_profile_on_a_distant_or_dome_light_is_refused(tmp_path: Path, light_type: str) -> None:
    src = stage_file(tmp_path / "a.usda", {"Sun": {"type": (None, light_type)}, "Spot": {}})
    r = process_stage(str(src), str(tmp_path / "out"))
    status = {lr.path: lr for lr in r.lights}
    assert status["/World/Spot"].status == "baked"
    assert status["/World/Sun"].status == "error" and light_type in status["/World/Sun"].message
    found = validate_stage(Usd.Stage.Open(str(src)), builtin=False)
    assert "NoPositionForAProfile" in {e.GetIdentifier().rsplit(".", 1)[-1] for e in found}


def test_cylinder_lights_are_processed_with_a_warning_for_the_intensity(tmp_path: Path) -> None:
    src = stage_file(tmp_path / "a.usda", {"Tube": {"type": (None, "CylinderLight")}})
    r = process_stage(str(src), str(tmp_path / "out"))
    (lr,) = r.lights
    assert lr.status == "baked" and any("inputs:intensity is not authored" in w
                                        for w in lr.warnings)


# -- 6. bad values on the light --------------------------------------------------------------------
@pytest.mark.parametrize(("attr", "type_name", "value", "expected"), [
    ("photometric:file", vt.Int, 3, "expected an asset path"),
    ("photometric:file", vt.String, "./profiles/gallery_spot_15.ies", "expected an asset path"),
    ("photometric:multiplier", vt.String, "2", "expected a number"),
    ("photometric:multiplier", vt.FloatArray, [1.0, 2.0], "expected a number"),
    ("photometric:multiplier", vt.Float, -8000.0, "expected a number >= 0"),
    ("photometric:multiplier", vt.Float, float("nan"), "expected a finite number"),
    ("photometric:multiplier", vt.Double, float("inf"), "expected a finite number"),
    ("photometric:desiredFlux", vt.String, "800", "expected a number"),
    ("photometric:bake:tolerance", vt.String, "fine", "expected a number"),
])
def test_a_badly_typed_or_non_finite_control_is_an_error_for_that_light_only(
        tmp_path: Path, attr: str, type_name: Any, value: Any, expected: str) -> None:
    bad: dict[str, tuple[Any, Any]] = {attr: (type_name, value)}
    if attr == "photometric:desiredFlux":
        bad["photometric:mode"] = (vt.Token, "mask")
    src = stage_file(tmp_path / "a.usda", {"Bad": bad, "Good": {}})
    status = main(["process", str(src), "-o", str(tmp_path / "out"), "-q", "--report",
                   str(tmp_path / "report.json")])
    assert status == 1
    text = (tmp_path / "report.json").read_text()
    doc = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-strict JSON: {c}"))
    (stage,) = doc["stages"]
    lights = {lr["path"]: lr for lr in stage["lights"]}
    assert lights["/World/Good"]["status"] == "baked"
    message = lights["/World/Bad"]["message"]
    assert lights["/World/Bad"]["status"] == "error" and "/World/Bad" in message
    assert attr in message and expected in message and "internal error" not in message
    layer = Sdf.Layer.FindOrOpen(str(tmp_path / "out" / "a.photometric.usda"))
    assert layer.GetPrimAtPath("/World/Bad") is None        # nothing authored for it
    for spec in (layer.GetPrimAtPath("/World/Good"),):
        for a in spec.attributes:
            v = a.default
            assert not (isinstance(v, float) and not math.isfinite(v))
    assert S.baked(Usd.Stage.Open(str(tmp_path / "out" / "a.usda"))
                   .GetPrimAtPath("/World/Good")).intensity > 0


# -- 7. studio library paths ---------------------------------------------------------------------
@pytest.fixture
def library(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    lib = tmp_path / "studio" / "lib"
    lib.mkdir(parents=True)
    shutil.copyfile(PROFILES / "gallery_spot_15.ies", lib / "spot.ies")
    monkeypatch.delenv("USDIES_ALLOWED_ROOTS", raising=False)
    monkeypatch.setenv("USDIES_CONFIG", str(tmp_path / "no-config.toml"))
    return lib


def library_stage(tmp_path: Path, file: str) -> Path:
    path = tmp_path / "seq" / "shot" / "shot.usda"
    return stage_file(path, {"L": {"photometric:file": (vt.Asset, Sdf.AssetPath(file))}})


def test_a_library_profile_is_refused_until_the_studio_allows_its_folder(
        tmp_path: Path, library: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    src = library_stage(tmp_path, str(library / "spot.ies"))
    (lr,) = process_stage(str(src), str(tmp_path / "out")).lights
    assert lr.status == "error" and "USDIES_ALLOWED_ROOTS" in lr.message
    assert "--allow-root" in lr.message and "config.toml" in lr.message
    monkeypatch.setenv("USDIES_ALLOWED_ROOTS", str(library))
    assert process_stage(str(src), str(tmp_path / "out")).ok


def test_the_config_file_allows_roots_relative_to_itself(tmp_path: Path, library: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    config = tmp_path / "studio" / "usdies.toml"
    config.write_text('[roots]\nallow = ["lib"]\n')
    monkeypatch.setenv("USDIES_CONFIG", str(config))
    # a ./profiles folder that is a symlink into the library, resolved and allowed
    src = library_stage(tmp_path, "./links/spot.ies")
    os.symlink(library, src.parent / "links")
    assert process_stage(str(src), str(tmp_path / "out")).ok
    config.write_bytes(b'\xef\xbb\xbf[roots]\r\nallow = ["lib"]\r\n')   # saved on Windows
    assert process_stage(str(src), str(tmp_path / "out")).ok
    config.write_text('[roots]\nallow = "lib"\n')       # not a list: a clear error
    r = process_stage(str(src), str(tmp_path / "out2"))
    assert r.error and "roots.allow must be a list" in r.error and str(config) in r.error


def test_ar_search_paths_are_allowed_by_default(tmp_path: Path, library: Path) -> None:
    import subprocess
    import sys

    src = library_stage(tmp_path, "spot.ies")           # a search-path asset path
    env = {**os.environ, "PXR_AR_DEFAULT_SEARCH_PATH": str(library)}
    r = subprocess.run([sys.executable, "-m", "usdies", "process", str(src), "-o",
                        str(tmp_path / "out"), "-q", "--report", str(tmp_path / "r.json")],
                       env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["ok"] and doc["stages"][0]["lights"][0]["status"] == "baked"


def test_an_output_folder_published_elsewhere_still_finds_a_search_path_input(
        tmp_path: Path, library: Path) -> None:
    """A shot under the studio's Ar search path is named by its search-path form in the
    processed stage (not a ../ path pinned to this disk), so the output folder copied to
    another place still composes the input and its profile; outside the search path the
    input stays relative."""
    import subprocess
    import sys

    studio = library.parent
    shot = stage_file(studio / "shots" / "sh010" / "sh010.lighting.v003.usda",
                      {"L": {"photometric:file": (vt.Asset, Sdf.AssetPath("lib/spot.ies"))}})
    env = {**os.environ, "PXR_AR_DEFAULT_SEARCH_PATH": str(studio)}
    out = tmp_path / "farm" / "out"
    r = subprocess.run([sys.executable, "-m", "usdies", "process", str(shot), "-o", str(out),
                        "-q"], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    root = Sdf.Layer.FindOrOpen(str(out / "sh010.lighting.v003.usda"))
    assert list(root.subLayerPaths) == ["./sh010.lighting.v003.photometric.usda",
                                        "shots/sh010/sh010.lighting.v003.usda"]
    published = tmp_path / "elsewhere" / "deep" / "published"
    shutil.copytree(out, published)
    shutil.rmtree(out)
    probe = ("import sys, usdies; from pxr import Usd; "
             "s = Usd.Stage.Open(sys.argv[1]); p = s.GetPrimAtPath('/World/L'); "
             "print(p.GetAttribute('photometric:baked:intensity').Get(), "
             "p.GetAttribute('photometric:file').Get().resolvedPath)")
    r = subprocess.run([sys.executable, "-c", probe,
                        str(published / "sh010.lighting.v003.usda")],
                       env=env, capture_output=True, text=True, timeout=300)
    intensity, resolved = r.stdout.split()
    assert float(intensity) > 0 and os.path.realpath(resolved) == str(
        (library / "spot.ies").resolve())
    # not under the search path: relative to the output folder, as before
    local = stage_file(tmp_path / "local" / "shot.usda", {"L": {}})
    assert process_stage(str(local), str(tmp_path / "local_out")).ok
    root = Sdf.Layer.FindOrOpen(str(tmp_path / "local_out" / "shot.usda"))
    assert list(root.subLayerPaths)[1] == "../local/shot.usda"


# -- 8. adopting existing IES lights -------------------------------------------------------------
@pytest.mark.parametrize(("light_type", "normalize", "ies_normalize"), [
    ("SphereLight", True, False), ("SphereLight", False, True), ("DiskLight", True, False),
    ("RectLight", False, False)])
def test_adopted_ies_lights_emit_what_they_emitted_before(
        tmp_path: Path, light_type: str, normalize: bool, ies_normalize: bool) -> None:
    """A DCC's UsdLux light with an (asymmetric) IES file, adopted then processed, emits what
    a usdlux renderer showed before, direction by direction: judged by the independent
    evaluator of tests/renderers/test_consumer_usdlux.py on both sides."""
    import numpy as np
    from test_consumer_usdlux import consumer

    import usdies
    from usdies.photometry import intensity_at

    shutil.copytree(PROFILES, tmp_path / "profiles")
    ies = str(tmp_path / "profiles" / "street_type2.ies")
    stage = Usd.Stage.CreateNew(str(tmp_path / "dcc.usda"))
    from pxr import UsdGeom, UsdLux

    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    light = getattr(UsdLux, light_type).Define(stage, "/World/Lamp")
    prim = light.GetPrim()
    UsdLux.ShapingAPI.Apply(prim)
    prim.GetAttribute("inputs:shaping:ies:file").Set(Sdf.AssetPath("./profiles/street_type2.ies"))
    prim.GetAttribute("inputs:shaping:ies:normalize").Set(ies_normalize)
    prim.GetAttribute("inputs:intensity").Set(3.0)
    prim.GetAttribute("inputs:exposure").Set(1.5)
    prim.GetAttribute("inputs:color").Set(Gf.Vec3f(1.0, 0.8, 0.6))
    prim.GetAttribute("inputs:normalize").Set(normalize)
    if light_type != "RectLight":
        prim.GetAttribute("inputs:radius").Set(0.2)
    else:
        prim.GetAttribute("inputs:width").Set(0.4)
        prim.GetAttribute("inputs:height").Set(0.3)
    stage.GetRootLayer().Save()
    # before: what a usdlux renderer emits from the DCC's attributes (C0 on -X, raw candela)
    src = usdies.read_profile(ies)
    y = Gf.Vec3d(Gf.ColorSpace("lin_rec709_scene").GetRGBToXYZ().GetRow(1)) * Gf.Vec3d(
        1.0, 0.8, 0.6)
    area = {"SphereLight": math.pi * 0.04, "DiskLight": math.pi * 0.04, "RectLight": 0.12}
    factor = (0.25 if light_type == "SphereLight" else 1.0) if normalize else area[light_type]
    scale = 3.0 * 2 ** 1.5 * y * factor
    if ies_normalize:
        v = src.vertical_angles
        solid = 2 * math.pi if v[-1] - v[0] <= 90 + math.degrees(0.1) else 4 * math.pi
        scale /= usdies.luminous_flux(src).value / solid
    assert main(["adopt", str(tmp_path / "dcc.usda"), "-o", str(tmp_path / "adopted")]) == 0
    r = process_stage(str(tmp_path / "adopted" / "dcc.usda"), str(tmp_path / "out"))
    assert r.ok, r.to_json()["errors"]
    processed = Usd.Stage.Open(str(tmp_path / "out" / "dcc.usda"))
    after = consumer(processed.GetPrimAtPath("/World/Lamp"))
    d = np.random.default_rng(3).normal(size=(3000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    gamma = np.degrees(np.arccos(np.clip(-d[:, 2], -1, 1)))
    phi = np.mod(np.degrees(np.arctan2(-d[:, 1], -d[:, 0])), 360.0)
    raw = intensity_at(src, phi, gamma)        # the file read at the renderer's azimuth
    before = scale * raw * (np.clip(-d[:, 2], 0, None) if light_type != "SphereLight" else 1.0)
    got = after.emitted(d)
    peak = float(before.max())
    assert float(np.sqrt(np.mean((got - before) ** 2))) < 0.005 * peak
    assert float(got.max()) == pytest.approx(peak, rel=0.005)


# -- 9. big stages: the override layer in the input's format -------------------------------------
def test_a_binary_stage_gets_a_binary_override_layer(tmp_path: Path) -> None:
    text = stage_file(tmp_path / "shot.usda", {f"L{k}": {} for k in range(20)})
    binary = tmp_path / "shot_b.usdc"
    Sdf.Layer.FindOrOpen(str(text)).Export(str(binary))
    r = process_stage(str(binary), str(tmp_path / "out"))
    assert r.ok
    photo = tmp_path / "out" / "shot_b.photometric.usdc"
    assert photo.read_bytes()[:8] == b"PXR-USDC"
    assert "./shot_b.photometric.usdc" in (tmp_path / "out" / "shot_b.usda").read_text()
    first = photo.read_bytes()
    assert process_stage(str(binary), str(tmp_path / "out")).ok
    assert photo.read_bytes() == first                 # a rerun changes no byte
    # forced text, same results
    (r2,) = process([str(binary)], str(tmp_path / "out_text"), progress=False,
                    layer_format="usda")
    assert r2.ok and (tmp_path / "out_text" / "shot_b.photometric.usda").is_file()
    a = Usd.Stage.Open(str(tmp_path / "out" / "shot_b.usda"))
    b = Usd.Stage.Open(str(tmp_path / "out_text" / "shot_b.usda"))
    for k in range(20):
        assert S.baked(a.GetPrimAtPath(f"/World/L{k}")) == S.baked(b.GetPrimAtPath(
            f"/World/L{k}")) or S.baked(a.GetPrimAtPath(f"/World/L{k}")).intensity == \
            pytest.approx(S.baked(b.GetPrimAtPath(f"/World/L{k}")).intensity)
    assert validate_stage(a, builtin=False) == []


# -- 9. big stages: validating costs no more than processing; progress per light -------------------
def many_lights(path: Path, count: int) -> Path:
    """`count` lights over three profiles, a third of them in mask mode."""
    files = ["gallery_spot_15.ies", "gallery_flood_36.ies", "street_type2.ies"]
    return stage_file(path, {f"L{k:05d}": {
        "photometric:file": (vt.Asset, Sdf.AssetPath(f"./profiles/{files[k % 3]}")),
        **({"photometric:mode": (vt.Token, "mask"), "photometric:desiredFlux": (vt.Float, 800.0)}
           if k % 3 == 0 else {})} for k in range(count)})


def test_validating_a_light_runs_less_python_than_processing_it(tmp_path: Path) -> None:
    """Per light (the difference between 300 and 100 lights), validating a processed stage
    runs fewer Python lines than processing it: each light's controls are read
    once for all seven validators (they were read four times, and each profile's file once
    per light), so validating no longer costs several processings."""
    from scaling import python_lines

    counts = {}
    for n in (100, 300):
        stage = many_lights(tmp_path / str(n) / "city.usda", n)
        out = tmp_path / str(n) / "out"
        assert process_stage(str(stage), str(out)).ok
        fresh = tmp_path / str(n) / "fresh"   # processing anew (the rerun in `out` is skipped)
        processing = python_lines(lambda s=stage, o=fresh: process_stage(str(s), str(o)))
        opened = Usd.Stage.Open(str(out / "city.usda"))
        found: list[Any] = []
        validating = python_lines(
            lambda o=opened, f=found: f.extend(validate_stage(o, builtin=False)))
        assert found == []
        counts[n] = (processing, validating)
    process_per_light = (counts[300][0] - counts[100][0]) / 200
    validate_per_light = (counts[300][1] - counts[100][1]) / 200
    assert validate_per_light < process_per_light, (validate_per_light, process_per_light)


def test_validation_finds_a_stale_light_among_many_and_leaves_threads_as_they_were(
        tmp_path: Path) -> None:
    from pxr import Work

    stage = many_lights(tmp_path / "city.usda", 60)
    assert process_stage(str(stage), str(tmp_path / "out")).ok
    opened = Usd.Stage.Open(str(tmp_path / "out" / "city.usda"))
    opened.SetEditTarget(opened.GetSessionLayer())     # edited in memory only
    opened.GetPrimAtPath("/World/L00031").CreateAttribute(
        "photometric:multiplier", vt.Float).Set(2.0)
    limit = Work.GetConcurrencyLimit()
    errors = validate_stage(opened)
    assert Work.GetConcurrencyLimit() == limit
    stale = [e for e in errors if e.GetName().endswith("BakedResultsStale")]
    assert [str(site.GetProperty().GetPath()) for e in stale for site in e.GetSites()] == \
        ["/World/L00031.photometric:baked:inputsHash"]


def test_long_stages_report_progress_per_light(tmp_path: Path) -> None:
    from usdies.usd.process import PROGRESS_EVERY

    count = 2 * PROGRESS_EVERY + 500
    stage = many_lights(tmp_path / "city.usda", count)
    events: list[tuple[str, str, int, int]] = []
    assert process_stage(str(stage), str(tmp_path / "out"),
                         progress=lambda *e: events.append(e)).ok
    phases = list(dict.fromkeys(p for _s, p, _d, _t in events))
    assert phases == ["reading", "computing", "authoring", "writing"]
    for phase in phases:
        done = [d for _s, p, d, _t in events if p == phase]
        assert done == sorted(done) and done[-1] == count      # ends at every light
        assert len(done) <= count // PROGRESS_EVERY + 2          # throttled, not per light
    reading = [d for _s, p, d, _t in events if p == "reading"]
    assert reading[:2] == [PROGRESS_EVERY, 2 * PROGRESS_EVERY]  # while still finding them
    assert {s for s, *_ in events} == {str(stage)}


def test_the_progress_bar_counts_lights_from_worker_processes(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from usdies.usd.process import PROGRESS_EVERY

    a = many_lights(tmp_path / "a" / "a.usda", PROGRESS_EVERY + 200)
    b = many_lights(tmp_path / "b" / "b.usda", 10)
    reports = process([str(a), str(b)], str(tmp_path / "out"), jobs=2, progress=True)
    assert all(r.ok for r in reports)
    err = capsys.readouterr().err
    assert "a.usda: authoring" in err and "light" in err     # the long stage, per light
    assert "b.usda" not in err                                # a short one shows no light bar
    assert "2/2" in err                                        # and the stages bar


def test_names_with_spaces_and_accents_go_through_the_whole_pipeline(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Folders and files named as people name them (spaces, accents, a degree sign, CJK), for
    the shot, a studio library profile, the output folder and the package: processed,
    every authored asset path resolves to its file, usdies' validators find nothing, and in
    each package (baked, and --with-profiles) USD resolves the textures (and the renderer
    profiles) inside it."""
    import zipfile

    lib = tmp_path / "Bibliothèque lumières" / "Projecteurs 日本"
    lib.mkdir(parents=True)
    shutil.copyfile(PROFILES / "gallery_spot_15.ies", lib / "Lumière spot 15°.ies")
    monkeypatch.delenv("USDIES_ALLOWED_ROOTS", raising=False)
    monkeypatch.setenv("USDIES_CONFIG", str(tmp_path / "no-config.toml"))
    shot = stage_file(tmp_path / "Éclairage Studio" / "séq 01" / "plan 010 éclairage.usda", {
        "Spot": {"photometric:file": (vt.Asset, Sdf.AssetPath(str(lib / "Lumière spot 15°.ies")))},
        "Panneau": {"photometric:file": (vt.Asset, Sdf.AssetPath("./profiles/office_panel.ldt"))}})
    out = tmp_path / "sortie é"
    assert main(["process", str(shot), "-o", str(out), "-q", "--allow-root",
                 str(lib.parent)]) == 0
    stage = Usd.Stage.Open(str(out / "plan 010 éclairage.usda"))
    for name in ("Spot", "Panneau"):
        prim = stage.GetPrimAtPath(f"/World/{name}")
        assert prim.GetAttribute(S.BAKED["layout"]).Get() in ("1d", "2d")
        for attr in (S.BAKED["texture"], "inputs:shaping:ies:file"):
            asset = prim.GetAttribute(attr).Get()
            assert asset.resolvedPath and Path(asset.resolvedPath).is_file(), (name, attr)
    assert validate_stage(stage, builtin=False) == []
    for extra in ([], ["--with-profiles"]):
        package = tmp_path / f"paquet é{len(extra)}.usdz"
        assert main(["package", str(out / "plan 010 éclairage.usda"), "-o", str(package),
                     *extra]) == 0
        # USD writes the names as UTF-8 without the zip flag that says so (OpenUSD issue
        # 3774): usdies sets it, so that zip tools read (and extract) the names the layers use
        with zipfile.ZipFile(package) as z:
            assert z.testzip() is None
            names = z.namelist()
            assert all(i.flag_bits & 0x800 for i in z.infolist() if not i.filename.isascii())
            z.extractall(tmp_path / f"extracted{len(extra)}")
        assert "plan 010 éclairage.photometric.usda" in names, names
        extracted = Usd.Stage.Open(str(tmp_path / f"extracted{len(extra)}" / names[0]))
        assert {p.GetName() for p in extracted.Traverse()} >= {"Spot", "Panneau"}
        assert sum(n.endswith(".png") for n in names) == 2, names
        packed = Usd.Stage.Open(str(package))
        for name in ("Spot", "Panneau"):
            prim = packed.GetPrimAtPath(f"/World/{name}")
            texture = prim.GetAttribute(S.BAKED["texture"]).Get().resolvedPath
            assert texture.startswith(f"{package}[") and texture.endswith(".png]"), texture
            ies = prim.GetAttribute("inputs:shaping:ies:file").Get()
            # the renderer-facing profile, inside the package (either way)
            assert ies.resolvedPath.startswith(f"{package}[") and \
                ies.resolvedPath.endswith(".ies]"), ies


def test_a_profile_with_an_accented_name_is_read_from_a_usdz_usd_wrote(tmp_path: Path) -> None:
    """USD's zip writer stores names as UTF-8 without the zip flag that says so (OpenUSD issue
    3774), so Python's zipfile lists "profils/Lumière 15°.ies" as code page 437: usdies finds
    a packaged file by its name's bytes, as USD does, and mark_utf8_names sets the flag
    (on the entries that need it, once) without changing what USD reads."""
    import zipfile

    from usdies._zip import mark_utf8_names
    from usdies.usd.assets import read_asset

    spot = (PROFILES / "gallery_spot_15.ies").read_bytes()
    package = tmp_path / "bibliothèque.usdz"
    writer = Sdf.ZipFileWriter.CreateNew(str(package))
    src = tmp_path / "Lumière 15°.ies"
    src.write_bytes(spot)
    writer.AddFile(str(src), "profils/Lumière 15°.ies")
    writer.AddFile(str(PROFILES / "office_panel.ldt"), "profils/office.ldt")
    writer.Save()
    with zipfile.ZipFile(package) as z:
        assert "profils/Lumière 15°.ies" not in z.namelist()   # read as cp437
    inner = f"{package}[profils/Lumière 15°.ies]"
    assert read_asset(inner) == spot
    assert mark_utf8_names(str(package)) == 1   # the ASCII name needs no flag
    assert mark_utf8_names(str(package)) == 0   # and nothing is marked twice
    with zipfile.ZipFile(package) as z:
        assert z.testzip() is None and "profils/Lumière 15°.ies" in z.namelist()
        assert z.read("profils/Lumière 15°.ies") == spot
    assert read_asset(inner) == spot
    zf = Sdf.ZipFile.Open(str(package))   # USD's own reader: the same files
    assert sorted(zf.GetFileNames()) == ["profils/Lumière 15°.ies", "profils/office.ldt"]
    assert bytes(zf.GetFile("profils/Lumière 15°.ies")) == spot


@pytest.mark.parametrize("authored,hint", [
    (r".\profiles\gallery_spot_15.ies", "author './profiles/gallery_spot_15.ies'"),
    (r"profiles\gallery_spot_15.ies", "author 'profiles/gallery_spot_15.ies'"),
    (r"C:\studio\lib\spot.ies", "a Windows drive path"),
    ("D:/studio/lib/spot.ies", "a Windows drive path")])
def test_a_path_written_on_windows_is_said_to_be_one(tmp_path: Path, authored: str,
                                                     hint: str) -> None:
    """A stage from a Windows workstation, read on a Linux farm: a profile path with
    backslashes or a drive letter does not resolve (USD takes a backslash for part of the
    name), and the processor, the validator and the adopter say why and what to author."""
    from usdies.usd.adopt import adopt_stage

    src = stage_file(tmp_path / "shot.usda", {"L": {"photometric:file": (
        vt.Asset, Sdf.AssetPath(authored))}})
    (lr,) = process_stage(str(src), str(tmp_path / "out")).lights
    assert lr.status == "error" and "does not resolve" in lr.message and hint in lr.message
    (found,) = [e for e in validate_stage(Usd.Stage.Open(str(src)), builtin=False)
                if e.GetIdentifier().endswith("UnresolvedProfile")]
    assert hint in found.GetMessage()
    layer = Sdf.Layer.FindOrOpen(str(src))   # the same path as a DCC's IES file
    spec = layer.GetPrimAtPath("/World/L")
    spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["ShapingAPI"]))
    del spec.properties["photometric:file"]
    Sdf.AttributeSpec(spec, "inputs:shaping:ies:file", vt.Asset).default = \
        Sdf.AssetPath(authored)
    layer.Save()
    (entry,) = adopt_stage(str(src), str(tmp_path / "adopted")).lights
    assert "does not resolve" in entry.message and hint in entry.message


def test_no_hint_for_a_path_that_is_only_missing() -> None:
    from usdies.usd.assets import unresolved_hint

    assert unresolved_hint("./profiles/missing.ies") == ""
    assert unresolved_hint("/studio/lib/a:b.ies") == ""
