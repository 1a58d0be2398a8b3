"""The OpenGL consumer of the baked results (usdies/render/gl.py, usdies/shaders/photometric.glsl)
renders the example stages as the numpy renderer does.

Without a headless GL context these tests skip, except with CI set, where they fail.
"""

from __future__ import annotations

import os
import shutil
import sys
import types
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from pxr import Usd

import usdies
from usdies.render import gl
from usdies.render.scene import stage_meshes
from usdies.render.stage import Render, camera_rays, compare, intersect, render_stage
from usdies.usd.process import process_stage

ROOT = Path(__file__).resolve().parents[2]
W, H = 240, 135
NO_GL = "no headless OpenGL (install libegl1 libegl-mesa0 libgl1-mesa-dri and moderngl)"


@cache
def _gl_problem() -> str | None:
    try:
        gl.create_context().release()
    except usdies.UsdiesError as e:
        return str(e)
    return None


def require_gl() -> None:
    problem = _gl_problem()
    if problem is None:
        return
    if os.environ.get("CI"):
        pytest.fail(f"CI: {problem}")
    pytest.skip(f"{NO_GL}: {problem}")


def numpy_triangle_ids(stage_path: str) -> np.ndarray:
    """The triangle the numpy renderer's ray sees in each pixel (-1 for none)."""
    stage = Usd.Stage.Open(stage_path)
    tris, _ = stage_meshes(stage)
    origin, dirs = camera_rays(stage, W, H, tris)
    _, which = intersect(origin, dirs.reshape(-1, 3), tris)
    return which.reshape(H, W)


@pytest.mark.parametrize("name", ["gallery", "street", "office"])
def test_gl_render_matches_the_numpy_baked_render(name: str, tmp_path: Path) -> None:
    require_gl()
    shutil.copytree(ROOT / "stages", tmp_path / "stages")
    report = process_stage(str(tmp_path / "stages" / f"{name}.usda"), str(tmp_path / "out"))
    assert report.ok, report.to_json()
    out = str(tmp_path / "out" / f"{name}.usda")

    ref = render_stage(out, width=W, height=H, reference=False)
    g = gl.render_stage_gl_buffers(out, width=W, height=H)
    lum = gl.render_stage_gl(out, width=W, height=H)
    assert lum.shape == (H, W) and np.array_equal(lum, g.luminance)
    assert np.isfinite(lum).all() and lum.max() > 0

    # the two rasterisations may disagree on which triangle a pixel centre on a shared edge or
    # a silhouette belongs to (GL's fill rule against Moller-Trumbore's inclusive edges):
    # compare only pixels both hit on the same triangle, and check those are nearly all
    ids = numpy_triangle_ids(out)
    assert np.array_equal(ids >= 0, ref.hit)
    same = ref.hit & g.hit & (ids == g.triangle)
    assert (ref.hit != g.hit).sum() <= 0.005 * ref.hit.sum()
    assert same.sum() >= 0.99 * ref.hit.sum()
    assert (g.luminance[~g.hit] == 0).all()

    zeros = np.zeros((H, W, 3))
    c = compare(Render(g.luminance, zeros, g.illuminance, g.hit),
                Render(ref.luminance, ref.rgb, ref.illuminance, same))
    print(f"{name}: RMS relative luminance error GL vs numpy {c.rms_relative:.3g} "
          f"(max {c.max_relative:.3g}) over {c.lit_pixels} lit pixels")
    assert c.lit_pixels > 0.3 * ref.hit.sum()
    assert c.rms_relative < 0.005, c
    # illuminance agrees as well (what the shader sums before albedo)
    lit = same & (ref.illuminance > 0.01 * np.percentile(ref.illuminance[ref.hit], 99))
    rel = (g.illuminance[lit] - ref.illuminance[lit]) / ref.illuminance[lit]
    assert float(np.sqrt(np.mean(rel * rel))) < 0.005


def test_the_snippet_is_version_agnostic_glsl() -> None:
    src = gl.photometric_glsl()
    assert not any(line.lstrip().startswith("#version") for line in src.splitlines())
    for name in ("getPhotometricAttenuation1D", "getPhotometricAttenuation2D",
                 "evaluatePhotometricLight"):
        assert f" {name}(" in src
    require_gl()
    ctx = gl.create_context()
    try:
        # the snippet alone, with #version 330 core prepended, in a trivial program
        ctx.program(vertex_shader="#version 330 core\nin vec2 p;\n"
                                  "void main() { gl_Position = vec4(p, 0.0, 1.0); }\n",
                    fragment_shader="#version 330 core\n" + src +
                    "\nuniform sampler2D t;\nout vec4 o;\nvoid main() {\n"
                    "  o = vec4(getPhotometricAttenuation1D(t, vec3(0, 0, -1), mat3(1.0)),"
                    " getPhotometricAttenuation2D(t, vec3(1, 0, 0), mat3(1.0)),"
                    " evaluatePhotometricLight(t, true, 1.0, vec3(0), mat3(1.0), vec3(0, 0, -1),"
                    " vec3(0, 0, 1)), 1.0);\n}\n")
    finally:
        ctx.release()


def test_no_context_is_a_clear_usdies_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "moderngl", None)              # not installed
    with pytest.raises(usdies.UsdiesError, match="pip install moderngl"):
        gl.create_context()

    def broken(**kwargs: object) -> None:
        raise Exception("eglGetDisplay failed")                     # what glcontext raises

    monkeypatch.setitem(sys.modules, "moderngl",
                        types.SimpleNamespace(create_standalone_context=broken))
    with pytest.raises(usdies.UsdiesError,
                       match=r"libegl1 libegl-mesa0 libgl1-mesa-dri.*eglGetDisplay failed"):
        gl.create_context()
