"""A real renderer: Blender's Cycles (bpy 5.0.1) renders what `usdies process --target cycles`
authored, and its irradiance matches usdies' prediction from the original profile.

For each profile a stage holds one sphere light (profile mode, a multiplier, an exposure);
the processor writes the renderer-facing file (mirrored for Cycles, evenly resampled, TILT and
multipliers folded in) and inputs:intensity for Blender's importer. Cycles then renders a
diffuse plane under a point light of energy pi x inputs:intensity x 2^exposure (what Blender's
USD importer makes of a sphere light) with that file in an IES Texture node
(tests/blender/render_ies.py, run in the bpy venv as a subprocess). With Cycles' own constant
(177.83 lm/W) the render's irradiance times 177.83 is lux; usdies predicts
E = multiplier x usdies.intensity(direction) x cos / d^2 from the original file. Shape within
1% RMS of the peak and absolute scale within 1%.

The bpy venv is `.venv-bpy` (``make bpy``; `make test` builds it); ``USDIES_BPY_PYTHON`` names
another interpreter. Under CI a missing bpy fails the test instead of skipping it.
"""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
from bpy_support import bpy_python
from corpus import CORPUS, ROOT, require_corpus
from pxr import Sdf, Usd

import usdies
from usdies.photometry import tilt_factor
from usdies.usd.process import process_stage

HARNESS = ROOT / "tests" / "blender" / "render_ies.py"
PROFILES = {
    "asymmetric 0-360": "jvbelenky__photompy/HIST_0fd83538__tests__write_test_full.ies",
    "stored C90-C270": "123VincentB__eulumdat-luminance/data__input__sample_03.ldt",
    "EULUMDAT": "123VincentB__eulumdat-analysis/data__input__sample_04.ldt",
    "TILT=INCLUDE": "sammorrell__lidrs/src__io__ies__iesna2002_example_typec.ies",
    "type B": "jvbelenky__photompy/IDX_e40bbaae__tests__data__type_b_full.ies",
}
LUMENS_PER_WATT = 177.83  # Cycles' constant: W/sr x 177.83 = cd
HEIGHT, HALF, RES = 2.0, 8.0, 96


@pytest.fixture(scope="module")
def processed(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    require_corpus()
    tmp = tmp_path_factory.mktemp("cycles")
    layer = Sdf.Layer.CreateNew(str(tmp / "cycles.usda"))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    vt = Sdf.ValueTypeNames
    lights = {}
    for k, (what, rel) in enumerate(PROFILES.items()):
        spec = Sdf.PrimSpec(world, f"L{k}", Sdf.SpecifierDef, "SphereLight")
        spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["PhotometricLightAPI"]))
        Sdf.AttributeSpec(spec, "photometric:file", vt.Asset).default = \
            Sdf.AssetPath(str(CORPUS / rel))
        Sdf.AttributeSpec(spec, "photometric:multiplier", vt.Float).default = 1.5
        Sdf.AttributeSpec(spec, "photometric:tilt", vt.Float).default = 30.0
        Sdf.AttributeSpec(spec, "inputs:exposure", vt.Float).default = 0.5
        lights[what] = (f"/World/L{k}", CORPUS / rel)
    layer.Save()
    report = process_stage(str(tmp / "cycles.usda"), str(tmp / "out"),
                           allow_roots=(str(CORPUS),), target="cycles")
    assert report.ok, report.to_json()["errors"]
    return tmp, lights, Usd.Stage.Open(str(tmp / "out" / "cycles.usda"))


@pytest.mark.parametrize("what", list(PROFILES))
def test_cycles_renders_the_profile_usdies_means(processed, what: str) -> None:  # type: ignore[no-untyped-def]
    exe = bpy_python("the Cycles test")
    tmp, lights, stage = processed
    path, source_file = lights[what]
    prim = stage.GetPrimAtPath(path)
    assert prim.GetAttribute("photometric:baked:target").Get() == "cycles"
    ies = prim.GetAttribute("inputs:shaping:ies:file").Get().resolvedPath
    # Blender's USD importer: a sphere light becomes a point light of energy
    # pi x inputs:intensity, its exposure and colour carried over (strength x 2^exposure)
    energy = math.pi * prim.GetAttribute("inputs:intensity").Get() \
        * 2.0 ** prim.GetAttribute("inputs:exposure").Get()
    rendered, local, geometry = _render_file(exe, Path(ies), energy,
                                             tmp / f"{path.rsplit('/', 1)[1]}.npy",
                                             height=HEIGHT, half=HALF, res=RES)
    # usdies' prediction from the original profile (row 0 at -Y, column 0 at -X)
    source = usdies.read_profile(source_file)
    m = 1.5 * tilt_factor(source, 30.0)
    predicted = usdies.intensity(source, local.reshape(-1, 3)).reshape(RES, RES) * m * geometry
    peak = float(predicted.max())
    rms = float(np.sqrt(np.mean((rendered - predicted) ** 2))) / peak
    scale = float(rendered.sum() / predicted.sum())
    meta = json.dumps({"profile": what, "rms_of_peak": rms, "scale": scale})
    print(meta)
    assert rms < 0.01, meta
    assert abs(scale - 1.0) < 0.01, meta


# -- Cycles' reader: Catmull-Rom, where it differs most from bilinear ---------------------------
def _coarse_narrow_beam() -> usdies.PhotometricProfile:
    """A narrow beam stored coarsely (every 10 degrees of gamma, every 30 degrees of C over
    0..360), brighter towards C0: where a Catmull-Rom reading and a bilinear one differ most
    (8 % of the peak next to the kinks)."""
    from usdies.profile import make_profile

    v = np.arange(0.0, 181.0, 10.0)
    c = np.arange(0.0, 361.0, 30.0)
    beam = np.zeros_like(v)
    beam[:4] = [1000.0, 400.0, 30.0, 0.0]
    table = beam[None, :] * (1.0 + 0.5 * np.cos(np.radians(c)))[:, None]
    return make_profile(v, c, table, lumens_per_lamp=-1)


def _render_file(exe: str, ies: Path, energy: float, out: Path, *, height: float,
                 half: float, res: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cycles' irradiance (lux: W/m2 x 177.83, the harness's IES node at Strength 1) under a
    point light of `energy` with file `ies` at `height` over a floor of half-size `half`,
    with the local direction towards every pixel centre and its cos / d^2."""
    r = subprocess.run([exe, str(HARNESS), "--ies", str(ies), "--strength", repr(energy),
                        "--height", str(height), "--half-size", str(half), "--res", str(res),
                        "--samples", "1", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    centres = -half + (np.arange(res) + 0.5) * (2 * half / res)
    x, y = np.meshgrid(centres, centres)
    v = np.stack([x, y, -np.full_like(x, height)], axis=-1)
    d = np.linalg.norm(v, axis=-1)
    return np.load(out) * LUMENS_PER_WATT, v / d[..., None], (height / d) / d ** 2


def _cycles_angles(local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The file angles (degrees) Cycles looks a local direction up at: gamma from -Z, and
    its C = atan2(x, y) + 180 (kernel/svm/ies.h)."""
    gamma = np.degrees(np.arccos(np.clip(-local[..., 2], -1.0, 1.0)))
    c = np.degrees(np.arctan2(local[..., 0], local[..., 1])) + 180.0
    return c, gamma


def test_cycles_reads_a_file_with_catmull_rom(tmp_path: Path) -> None:
    """Real Cycles reads a coarse narrow beam as usdies' model of its reader says
    (usdies.usd.renderer_files.cycles_reading), and not as a bilinear reader would: the model
    within 0.1 % of the peak RMS, where bilinear is several % off."""
    from usdies.photometry import intensity_at
    from usdies.usd.renderer_files import cycles_reading

    exe = bpy_python("the Cycles test")
    profile = _coarse_narrow_beam()
    ies = tmp_path / "coarse.ies"
    usdies.write_ies(profile, ies)
    rendered, local, geometry = _render_file(exe, ies, 1.0, tmp_path / "coarse.npy",
                                             height=1.0, half=0.6, res=96)
    c, gamma = _cycles_angles(local)
    model = cycles_reading(profile, c, gamma) * geometry
    bilinear = intensity_at(profile, c, gamma) * geometry
    peak = float(model.max())
    rms_model = float(np.sqrt(np.mean((rendered - model) ** 2))) / peak
    rms_bilinear = float(np.sqrt(np.mean((rendered - bilinear) ** 2))) / peak
    meta = json.dumps({"rms_model": rms_model, "rms_bilinear": rms_bilinear,
                       "max_model": float(np.abs(rendered - model).max()) / peak})
    print(meta)
    assert rms_model < 1e-3, meta
    assert rms_bilinear > 10 * rms_model and rms_bilinear > 5e-3, meta


@pytest.mark.parametrize("mode", ["profile", "mask"])
def test_the_cycles_target_renders_what_usdies_means_on_a_coarse_narrow_beam(
        tmp_path: Path, mode: str) -> None:
    """The coarse narrow beam processed for the cycles target renders in real Cycles as
    usdies means it (its bilinear reading of the original file x the multiplier, or scaled
    to the desired flux), because the file is resampled finely and evenly and the mask
    multiplier is the desired flux over the flux of the file as Cycles reads it. Cycles'
    render: within 0.1 % RMS of usdies' model of its reading of the written file, within
    0.5 % of the peak everywhere of what usdies means, and (mask) the floor receives the
    desired flux within 0.2 % (the floor catches all of the beam)."""
    from usdies.usd import schema as S
    from usdies.usd.renderer_files import cycles_reading

    exe = bpy_python("the Cycles test")
    profile = _coarse_narrow_beam()
    usdies.write_ies(profile, tmp_path / "coarse.ies")
    layer = Sdf.Layer.CreateNew(str(tmp_path / "beam.usda"))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    spec = Sdf.PrimSpec(world, "Beam", Sdf.SpecifierDef, "SphereLight")
    spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=[S.API_NAME]))
    vt = Sdf.ValueTypeNames
    Sdf.AttributeSpec(spec, S.FILE, vt.Asset).default = Sdf.AssetPath("./coarse.ies")
    desired = 500.0
    if mode == "mask":
        Sdf.AttributeSpec(spec, S.MODE, vt.Token).default = "mask"
        Sdf.AttributeSpec(spec, S.DESIRED_FLUX, vt.Float).default = desired
    else:
        Sdf.AttributeSpec(spec, S.MULTIPLIER, vt.Float).default = 1.5
    layer.Save()
    report = process_stage(str(tmp_path / "beam.usda"), str(tmp_path / "out"),
                           target="cycles")
    assert report.ok, report.to_json()["errors"]
    stage = Usd.Stage.Open(str(tmp_path / "out" / "beam.usda"))
    prim = stage.GetPrimAtPath("/World/Beam")
    ies = Path(prim.GetAttribute("inputs:shaping:ies:file").Get().resolvedPath)
    energy = math.pi * prim.GetAttribute("inputs:intensity").Get()
    half, res = 0.8, 128
    rendered, local, geometry = _render_file(exe, ies, energy, tmp_path / "beam.npy",
                                             height=1.0, half=half, res=res)
    written = usdies.read_profile(ies)
    c, gamma = _cycles_angles(local)
    model = energy * cycles_reading(written, c, gamma) * geometry
    flux = usdies.luminous_flux(profile).value
    m = desired / flux if mode == "mask" else 1.5
    meant = m * usdies.intensity(profile, local.reshape(-1, 3)).reshape(res, res) * geometry
    peak = float(meant.max())
    figures = {"rms_model": float(np.sqrt(np.mean((rendered - model) ** 2))) / peak,
               "max_meant": float(np.abs(rendered - meant).max()) / peak,
               "floor_flux": float(rendered.sum() * (2 * half / res) ** 2)}
    print(json.dumps(figures))
    assert figures["rms_model"] < 1e-3, figures
    assert figures["max_meant"] < 5e-3, figures
    if mode == "mask":
        assert figures["floor_flux"] == pytest.approx(desired, rel=2e-3), figures
