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
    out = tmp / f"{path.rsplit('/', 1)[1]}.npy"
    r = subprocess.run([exe, str(HARNESS), "--ies", ies, "--strength", repr(energy),
                        "--height", str(HEIGHT), "--half-size", str(HALF), "--res", str(RES),
                        "--samples", "1", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    rendered = np.load(out) * LUMENS_PER_WATT                       # lux
    # usdies' prediction from the original profile (row 0 at -Y, column 0 at -X)
    source = usdies.read_profile(source_file)
    centres = -HALF + (np.arange(RES) + 0.5) * (2 * HALF / RES)
    x, y = np.meshgrid(centres, centres)
    v = np.stack([x, y, -np.full_like(x, HEIGHT)], axis=-1).reshape(-1, 3)
    d = np.linalg.norm(v, axis=1)
    local = v / d[:, None]                         # the light sits at (0, 0, H), unrotated
    m = 1.5 * tilt_factor(source, 30.0)
    predicted = (usdies.intensity(source, local) * m * (HEIGHT / d) / d ** 2).reshape(RES, RES)
    peak = float(predicted.max())
    rms = float(np.sqrt(np.mean((rendered - predicted) ** 2))) / peak
    scale = float(rendered.sum() / predicted.sum())
    meta = json.dumps({"profile": what, "rms_of_peak": rms, "scale": scale})
    print(meta)
    assert rms < 0.01, meta
    assert abs(scale - 1.0) < 0.01, meta
