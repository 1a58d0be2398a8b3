"""Measure every light of a ``.blend`` written by ``usdies blender``, each alone, in Cycles.

Run it with the bpy venv (bpy 5.0.1 needs Python 3.11)::

    .venv-bpy/bin/python tests/blender/measure_balance.py OUT.blend --out OUT.json

The scene is opened as the user gets it (Blender's USD importer made every light; usdies'
photometric lights got their IES Texture node from usdies_blender). A white Lambertian ground
(a view-layer material override, the lights' shadows off, direct light only, see
cycles_settings.py) is put at z = 0 and seen from straight above by an orthographic camera
whose pixel centres fall on a 0.1 m grid. Each light is rendered alone; the output lists, per
light object, its position, type, energy, the IES node's Strength (None for a plain light)
and the irradiance in W/m2 (pi x the white ground's radiance) at the pixel straight below it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cycles_settings import exact_render, white_lambert

STEP = 0.1
"""Metres between pixel centres on the ground."""


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("blend")
    p.add_argument("--half-width", type=int, default=80, help="pixels each side of x = 0")
    p.add_argument("--half-depth", type=int, default=10, help="pixels each side of y = 0")
    p.add_argument("--samples", type=int, default=16)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    import bpy

    bpy.ops.wm.open_mainfile(filepath=os.path.abspath(a.blend))
    scene = bpy.context.scene
    w, h = 2 * a.half_width + 1, 2 * a.half_depth + 1
    exact_render(scene, width=w, height=h, threads=2, samples=a.samples)
    bpy.ops.mesh.primitive_plane_add(size=1.0, location=(0.0, 0.0, 0.0))
    ground = bpy.context.active_object
    ground.scale = (w * STEP * 2, h * STEP * 2, 1.0)
    mat, _ = white_lambert(bpy)
    bpy.context.view_layer.material_override = mat
    cam_data = bpy.data.cameras.new("usdies_balance_camera")
    cam_data.type = "ORTHO"
    cam_data.ortho_scale = w * STEP          # horizontal fit: w pixels of STEP metres
    cam_data.sensor_fit = "HORIZONTAL"
    cam = bpy.data.objects.new("usdies_balance_camera", cam_data)
    scene.collection.objects.link(cam)
    cam.location = (0.0, 0.0, 50.0)
    cam.rotation_euler = (0.0, 0.0, 0.0)     # looking down -Z, image +x = world +x
    cam_data.clip_end = 100.0
    scene.camera = cam
    lights = [o for o in scene.objects if o.type == "LIGHT"]
    for o in lights:
        o.data.use_shadow = False
    out = []
    with tempfile.TemporaryDirectory(prefix="usdies_balance_") as tmp:
        for k, light in enumerate(lights):
            for o in lights:
                o.hide_render = o is not light
            path = os.path.join(tmp, f"l{k}.exr")
            scene.render.filepath = path
            bpy.ops.render.render(write_still=True)
            img = bpy.data.images.load(path, check_existing=False)
            px = np.empty(w * h * img.channels, dtype=np.float32)
            img.pixels.foreach_get(px)
            bpy.data.images.remove(img)
            rgb = px.reshape(h, w, -1)[:, :, :3].astype(np.float64)   # row 0 at -y
            x, y, z = (float(c) for c in light.matrix_world.translation)
            col, row = round(x / STEP) + a.half_width, round(y / STEP) + a.half_depth
            ies = [n for n in (light.data.node_tree.nodes if light.data.use_nodes else [])
                   if n.bl_idname == "ShaderNodeTexIES"]
            radiance = rgb[row, col] @ np.array([0.2126, 0.7152, 0.0722])
            out.append({"object": light.name, "prim": light.data.get("usdies:primPath"),
                        "type": light.data.type, "energy": float(light.data.energy),
                        "position": [x, y, z],
                        "ies_strength": float(ies[0].inputs["Strength"].default_value)
                        if ies else None,
                        "pixel_offset_m": [col * STEP - a.half_width * STEP - x,
                                           row * STEP - a.half_depth * STEP - y],
                        "irradiance": math.pi * float(radiance)})
    Path(a.out).write_text(json.dumps({"lights": out}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv
                          else sys.argv[1:]))
