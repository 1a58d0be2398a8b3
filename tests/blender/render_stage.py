"""Render a stage processed for Cycles the way usdies' reference renders it, with Blender.

Run it with the bpy venv, not the project's (bpy 5.0.1 needs Python 3.11 and numpy<2)::

    .venv-bpy/bin/python tests/blender/render_stage.py OUT/gallery.usda \
        --manifest OUT/gallery.usdies.json --size 160x90 --out /tmp/gallery.npz

It imports only bpy, numpy, the standard library and
usdies/adapters/blender/usdies_blender.py (loaded by its path: Blender's Python has no usdies).
The stage comes in through usdies' own path,
``usdies_blender.import_stage`` (Blender's USD importer, then the IES Texture node tree on
every light), so what is measured is what a user gets. Then the scene is made like for like
with ``usdies.render.stage.render_stage(..., reference=True)``, which lights Lambertian
surfaces with every light, without shadows or interreflection:

* every light casts no shadow (``light.use_shadow = False``: Cycles traces no shadow ray
  for it, so every light reaches every point that faces it, as in usdies' reference);
* no bounces at all (``max_bounces = 0`` and every per-type bounce 0: direct light only);
* every mesh is shaded flat: the example meshes author no normals and Blender's importer
  shades them smooth (vertex normals averaged across a box's corners), while usdies lights
  each triangle with its face normal;
* every surface is a white Lambertian diffuse (a view-layer material override: Diffuse BSDF
  of colour exactly 1 and roughness 0), so a pixel's radiance is L = E / pi; with
  ``--albedo display`` each mesh gets its displayColor instead (for pictures);
* no world (black), the stage camera (the importer's, made the scene camera by
  import_stage: horizontal sensor fit, as usdies fits its horizontal aperture to the width),
  1 sample, pixel filter Blackman-Harris 0.01 px (the value at the pixel centre, where
  usdies shoots its rays), the settings of render_ies.py otherwise (no light tree, no
  light-sampling threshold, no clamping, no denoising, fixed seed, 32-bit float EXR read
  back as float).

Cycles samples one light per path vertex, so with 1 sample a scene of several lights is
noisy; each light is therefore rendered alone (the others hidden from the render) and the
renders are summed: with one radius-0 point light and 1 sample a Cycles render is exact.

Output (``--out OUT.npz``): ``lux`` (H, W) = pi x the radiance's luminance (Rec.709 weights;
R = G = B for white lights on the white override), row 0 the top of the image (Blender's
W/sr is candela, as the importer maps UsdLux's units and usdies_blender's IES node Strength
177.83 keeps it, so pi x radiance is lux);
``per_light`` (L, H, W) and ``names`` (the prim paths, in manifest order); ``rgb`` (H, W, 3)
the summed radiance. A sidecar OUT.json records the import summary, the settings and the
timings.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from cycles_settings import exact_render, white_lambert

Y709 = np.array([0.2126, 0.7152, 0.0722])
"""Luminance weights of Blender's scene-linear space (Rec.709 primaries)."""
BLENDER_PY = (Path(__file__).resolve().parents[2] / "usdies" / "adapters" / "blender"
              / "usdies_blender.py")


def load_usdies_blender():  # the module object
    spec = importlib.util.spec_from_file_location("usdies_blender", BLENDER_PY)
    module = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(module)
    return module


def parse_args(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("stage")
    p.add_argument("--manifest", required=True)
    p.add_argument("--size", default="160x90", help="WxH")
    p.add_argument("--albedo", choices=("white", "display"), default="white")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--samples", type=int, default=1,
                   help="Cycles samples (1 is exact for radius-0 point lights; area lights "
                        "are sampled over their surface and want more)")
    p.add_argument("--plain", action="store_true",
                   help="Blender's USD importer alone, without usdies_blender (the lights "
                        "as it makes them: isotropic; shadows still off)")
    p.add_argument("--together", action="store_true",
                   help="also render all lights at once (1 sample) for comparison")
    p.add_argument("--save", help="also save the like-for-like scene as this .blend")
    p.add_argument("--out", required=True)
    return p.parse_args(argv)


def white_material(bpy):
    return white_lambert(bpy)


def display_colour(mesh) -> tuple[float, float, float]:
    """The mesh's displayColor as the importer stored it (a colour attribute), else the
    0.5 grey usdies uses for a mesh without one."""
    attr = mesh.attributes.get("displayColor")
    if attr is None or len(attr.data) == 0:
        return (0.5, 0.5, 0.5)
    c = attr.data[0].color if hasattr(attr.data[0], "color") else attr.data[0].vector
    return (float(c[0]), float(c[1]), float(c[2]))


def settings(bpy, scene, w: int, h: int, threads: int, samples: int = 1) -> None:
    exact_render(scene, width=w, height=h, threads=threads, samples=samples)


def render_rgb(bpy, scene, path: str) -> np.ndarray:
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    img = bpy.data.images.load(path, check_existing=False)
    w, h = img.size
    px = np.empty(w * h * img.channels, dtype=np.float32)
    img.pixels.foreach_get(px)
    bpy.data.images.remove(img)
    # Blender's buffer runs from the bottom row up: flip so that row 0 is the top
    return px.reshape(h, w, -1)[::-1, :, :3].astype(np.float64)


def main(argv: list[str] | None = None) -> int:
    a = parse_args(sys.argv[1:] if argv is None else argv)
    w, h = (int(x) for x in a.size.lower().split("x"))
    t0 = time.perf_counter()
    import bpy

    ub = load_usdies_blender()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    t_start = time.perf_counter()
    manifest = ub.load_manifest(a.manifest)
    if a.plain:
        bpy.ops.wm.usd_import(filepath=os.path.abspath(a.stage))
        found = ub.match_objects(manifest, bpy.data.objects)
        summary = {"lights": [{"path": p, "objects": [{"object": o.name} for o, _ in m]}
                              for p, m in found["matches"].items()],
                   "unmatched": found["unmatched"], "plain": True}
        for o in bpy.data.objects:
            if o.type == "LIGHT":
                o.data.use_shadow = False
        cams = [o for o in bpy.data.objects if o.type == "CAMERA"]
        bpy.context.scene.camera = cams[0] if cams else None
    else:
        summary = ub.import_stage(a.stage, a.manifest, shadows=False)
    t_import = time.perf_counter() - t_start
    scene = bpy.context.scene
    if scene.camera is None:
        raise SystemExit(f"{a.stage}: no camera came in")
    settings(bpy, scene, w, h, a.threads, a.samples)
    for o in scene.objects:
        if o.type == "MESH":       # face normals, as usdies uses (the importer smooths)
            o.data.polygons.foreach_set("use_smooth", [False] * len(o.data.polygons))
            o.data.update()
    if a.albedo == "white":
        mat, _ = white_material(bpy)
        bpy.context.view_layer.material_override = mat
    else:
        for o in scene.objects:
            if o.type != "MESH":
                continue
            mat, bsdf = white_material(bpy)
            bsdf.inputs["Color"].default_value = (*display_colour(o.data), 1.0)
            o.data.materials.clear()
            o.data.materials.append(mat)
    by_path = {}
    for entry in summary["lights"]:
        by_path[entry["path"]] = [bpy.data.objects[r["object"]] for r in entry["objects"]]
    lights = [o for o in scene.objects if o.type == "LIGHT"]
    names = [e["path"] for e in manifest["lights"] if by_path.get(e["path"])]
    t_render = time.perf_counter()
    per_light = []
    with tempfile.TemporaryDirectory(prefix="render_stage_") as tmp:
        for k, name in enumerate(names):
            mine = {o.as_pointer() for o in by_path[name]}
            for o in lights:
                o.hide_render = o.as_pointer() not in mine
            per_light.append(render_rgb(bpy, scene, os.path.join(tmp, f"light{k}.exr")))
        together = None
        if a.together:
            for o in lights:
                o.hide_render = False
            together = render_rgb(bpy, scene, os.path.join(tmp, "together.exr"))
    for o in lights:
        o.hide_render = False
    t_render = time.perf_counter() - t_render
    if a.save:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(a.save), check_existing=False)
    rgb = np.sum(per_light, axis=0) if per_light else np.zeros((h, w, 3))
    to_lux = math.pi * Y709      # radiance -> irradiance (W/m2, which is lux: 1 W/sr = 1 cd)
    lux = rgb @ to_lux
    arrays = {"lux": lux, "rgb": rgb, "names": np.array(names),
              "per_light": np.stack([p @ to_lux for p in per_light])
              if per_light else np.zeros((0, h, w))}
    if together is not None:
        arrays["together_lux"] = together @ to_lux
    np.savez(a.out, **arrays)
    meta = {"blender": bpy.app.version_string, "stage": a.stage, "size": [w, h],
            "albedo": a.albedo, "samples": a.samples, "summary": summary,
            "seconds": {"bpy_import": t_start - t0, "usd_import_and_apply": t_import,
                        "renders": t_render, "total": time.perf_counter() - t0},
            "renders": len(per_light) + (1 if together is not None else 0)}
    with open(os.path.splitext(a.out)[0] + ".json", "w") as f:
        json.dump(meta, f, indent=1)
    print(f"render_stage: {a.out}: {len(per_light)} light(s), {w}x{h}, "
          f"{meta['seconds']['total']:.2f} s")
    return 0 if not summary["unmatched"] else 3


if __name__ == "__main__":
    sys.exit(main())
