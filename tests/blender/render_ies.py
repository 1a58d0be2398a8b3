"""Render the irradiance that an IES file casts on a floor, with Blender's Cycles (bpy module).

Run it with the bpy venv, not the project's (bpy 5.0.1 needs Python 3.11 and numpy<2)::

    .venv-bpy/bin/python tests/blender/render_ies.py --ies FILE --strength 1 --height 2 \
        --half-size 4 --res 128 --samples 1 --out OUT.npy

It imports only bpy, numpy and the standard library (never usdies), so it can be driven as a
subprocess from the project's venv; see tests/blender/README.md.

Scene (built from factory settings with no data at all, so no user preferences or startup file
can change it):

* Light: one light at (0, 0, H), default rotation, so it emits towards -Z (``--light point``,
  the default, a point light of radius ``shadow_soft_size = 0``: an exact point, no penumbra and
  no light-sampling noise; ``use_soft_falloff`` off, ``normalize`` on, ``exposure`` 0, colour
  exactly (1, 1, 1), no temperature). ``--light spot`` is a spot light of the largest cone
  (180 degrees, blend 0, radius 0); ``--light area`` a square area light of side
  ``--area-size`` (it emits into the lower hemisphere with a cosine factor of its own). The
  light's energy is ``--strength`` (Blender "watts"). With ``--ies`` the
  light's node tree is ``IES Texture -> Emission.Strength -> Light Output`` as the Blender manual
  shows it; the IES node's own Strength is 1 and its Vector input is left unlinked (Cycles then
  looks the file up with the light-space direction of the outgoing ray). The file is loaded in
  the node's INTERNAL mode from a text datablock (``--ies-mode external`` points the node at the
  file on disk instead). Without an IES file the light is a plain light (the emission node's
  Strength stays 1): that run anchors the units.
* Floor: a square plane at z = 0, half-size S, normal +Z, with a Diffuse BSDF of colour exactly
  (1, 1, 1) (albedo 1; Cycles does not clamp it) and roughness 0 (Lambert, not Oren-Nayar).
  Its outgoing radiance is then L = E / pi in every direction, so E = pi * L / albedo.
* Camera: orthographic, at (0, 0, H + 1) looking straight down (-Z) with the default up vector
  (+Y), ``ortho_scale = 2 S``, square resolution N x N at 100 %, so the image covers the floor
  exactly and each pixel is a (2S/N)^2 square of it. The light is not visible to the camera.
* World: none (black, no ambient light).
* Cycles: CPU, ``--threads`` threads (default 2), ``--samples`` samples per pixel (default 1),
  fixed seed, no adaptive sampling, denoising off, ``max_bounces = 0`` and every per-type bounce
  0 (direct light only: the camera ray hits the floor, the floor samples the light, nothing
  bounces, so the floor's albedo enters once), light tree off and
  ``light_sampling_threshold = 0`` (no probabilistic termination of dim light samples; with a
  single light neither changes the result), no clamping, path guiding off, film exposure 1.
  Pixel filter Blackman-Harris of width 0.01 px (the minimum allowed), so a pixel is the
  irradiance at its centre, not an area average (``--filter box``: box filter of width 1 px,
  the average over the pixel; Cycles gives the same result for any box width). Nothing else in
  the scene is random for a radius-0 light, so with 1 sample the image is exact and identical
  for every seed (measured: plain point light within 3e-7 of P/(4 pi) cos/d^2 on every pixel).
  More samples add only sub-pixel jitter (about 0.5 % on a few pixels with steep gradients at
  4 samples) and, on pixels whose centre lies on the floor quad's diagonal (the seam between
  its two triangles), an occasional sample that returns 0 (-1/samples on that pixel).
  Samples matter only for ``--light area`` (1 cm: 2e-5 relative noise at 1 sample).
* Colour: view transform "Standard", look None, exposure 0, gamma 1, film exposure 1; the image
  is written as a 32-bit float OpenEXR (scene-linear, never view-transformed) and read back as
  float through bpy's image loader, so no display transform or quantisation touches the data.

Units, as measured with this script (tests/blender/measure_conventions.py): a plain point or
spot light of Strength P emits P / (4 pi) W/sr; the IES node returns cd x 4 pi / 177.83, so the
same light with an IES file emits P x cd / 177.83 W/sr (an area light: 4 P cd cos / 177.83).
Cycles puts the file's C0 on the light's -Y axis and C90 on its -X axis (looking down from +Z,
C increases clockwise), interpolates the table bicubically (Catmull-Rom: the fractions of
the actual angles, the slopes of an even grid, wrapped round a full 0..360 set of planes and
mirrored at a pole the file reaches; usdies.usd.renderer_files.cycles_reading, which
tests/renderers/test_cycles.py holds to within 0.02 % RMS of a render of a coarse narrow
beam) and reads a C90-C270 file rotated by -90 degrees. A file Cycles cannot
read renders black (e.g. type A) or as its fallback, a constant 100 from the IES node; the
latter is recognised and gives exit status 3 (``--allow-unread`` to accept it).

Output (``--out OUT.npy``): float64 array E of shape (N, N), the irradiance on the floor in
Blender units (W/m^2 if the light's "watts" are watts: E = pi * L / albedo with L the pixel
radiance, the mean of R, G and B, which are equal for a white light and a white floor). Indexing
is E[i, j] with row i along world Y and column j along world X, both increasing:
row 0 is the -Y edge of the floor, column 0 the -X edge; the centre of pixel (i, j) is at
x = -S + (j + 0.5) * 2S/N, y = -S + (i + 0.5) * 2S/N, z = 0 (so ``E[i, j]`` lines up with
``numpy.meshgrid(x, y)``). A sidecar OUT.json records every setting, the pixel-centre
coordinates and the timings.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time

import numpy as np
from cycles_settings import exact_render, white_lambert


def parse_args(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--ies", help="IES file for the light's IES Texture node (none: plain light)")
    p.add_argument("--ies-mode", choices=("internal", "external"), default="internal",
                   help="IES node mode: INTERNAL (text datablock) or EXTERNAL (file path)")
    p.add_argument("--strength", type=float, default=1.0,
                   help="light energy, Blender W (1: E x 177.83 is the IES file's lux)")
    p.add_argument("--height", type=float, default=2.0, help="light height above the floor, m")
    p.add_argument("--half-size", type=float, default=4.0, help="floor half-size S, m")
    p.add_argument("--res", type=int, default=64, help="image resolution N (N x N)")
    p.add_argument("--samples", type=int, default=1,
                   help="Cycles samples per pixel (1: exact for point/spot lights, see above)")
    p.add_argument("--seed", type=int, default=0, help="Cycles seed")
    p.add_argument("--threads", type=int, default=2, help="CPU threads")
    p.add_argument("--light", choices=("point", "spot", "area"), default="point")
    p.add_argument("--area-size", type=float, default=0.01, help="side of the area light, m")
    p.add_argument("--filter", choices=("point", "box"), default="point",
                   help="point: Blackman-Harris 0.01 px (value at pixel centre); "
                        "box: box filter 1 px (average over the pixel)")
    p.add_argument("--rotation", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                   metavar=("RX", "RY", "RZ"), help="light Euler XYZ rotation, degrees")
    p.add_argument("--out", required=True, help="output .npy (irradiance, N x N)")
    p.add_argument("--allow-unread", action="store_true",
                   help="exit 0 even when Cycles fell back to its constant for an unreadable "
                        "IES file (default: exit status 3; the arrays are written either way)")
    p.add_argument("--keep-exr", help="also keep the rendered EXR at this path")
    return p.parse_args(argv)


def build_scene(a: argparse.Namespace):  # returns (bpy Scene, IES path or None)
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.world = None

    # -- render settings: exact direct irradiance, raw float output (cycles_settings.py)
    exact_render(scene, width=a.res, height=a.res, threads=a.threads, samples=a.samples,
                 seed=a.seed, pixel=a.filter)

    # -- floor
    s = a.half_size
    mesh = bpy.data.meshes.new("floor")
    mesh.from_pydata([(-s, -s, 0.0), (s, -s, 0.0), (s, s, 0.0), (-s, s, 0.0)], [], [(0, 1, 2, 3)])
    mesh.update()
    floor = bpy.data.objects.new("floor", mesh)
    scene.collection.objects.link(floor)
    mat, _bsdf = white_lambert(bpy, "white_lambert")
    mesh.materials.append(mat)

    # -- light
    kind = {"point": "POINT", "spot": "SPOT", "area": "AREA"}[a.light]
    ld = bpy.data.lights.new("lamp", kind)
    ld.energy = a.strength
    ld.color = (1.0, 1.0, 1.0)
    ld.use_temperature = False
    ld.exposure = 0.0
    ld.normalize = True
    ld.cycles.use_multiple_importance_sampling = True
    if kind in ("POINT", "SPOT"):
        ld.shadow_soft_size = 0.0
        ld.use_soft_falloff = False
    if kind == "SPOT":
        ld.spot_size = math.pi
        ld.spot_blend = 0.0
        ld.show_cone = False
    if kind == "AREA":
        ld.shape = "SQUARE"
        ld.size = a.area_size
        ld.spread = math.pi
    ies_source = None
    if a.ies:
        ld.use_nodes = True
        lnt = ld.node_tree
        emission = next(n for n in lnt.nodes if n.bl_idname == "ShaderNodeEmission")
        ies = lnt.nodes.new("ShaderNodeTexIES")
        ies.inputs["Strength"].default_value = 1.0
        path = os.path.abspath(a.ies)
        if a.ies_mode == "internal":
            ies.mode = "INTERNAL"
            ies.ies = bpy.data.texts.load(path, internal=True)
        else:
            ies.mode = "EXTERNAL"
            ies.filepath = path
        ies_source = path
        emission.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
        lnt.links.new(ies.outputs[0], emission.inputs["Strength"])
    lamp = bpy.data.objects.new("lamp", ld)
    lamp.location = (0.0, 0.0, a.height)
    lamp.rotation_mode = "XYZ"
    lamp.rotation_euler = tuple(math.radians(v) for v in a.rotation)
    lamp.visible_camera = False
    scene.collection.objects.link(lamp)

    # -- camera
    cd = bpy.data.cameras.new("cam")
    cd.type = "ORTHO"
    cd.ortho_scale = 2.0 * s
    cd.sensor_fit = "AUTO"
    cd.shift_x = cd.shift_y = 0.0
    cd.clip_start = 0.01
    cd.clip_end = a.height + 10.0
    cam = bpy.data.objects.new("cam", cd)
    cam.location = (0.0, 0.0, a.height + 1.0)
    cam.rotation_euler = (0.0, 0.0, 0.0)  # looks along -Z, image up = +Y, image right = +X
    scene.collection.objects.link(cam)
    scene.camera = cam
    return scene, ies_source


def render(a: argparse.Namespace) -> dict:
    t0 = time.perf_counter()
    import bpy

    t_import = time.perf_counter() - t0
    scene, ies_source = build_scene(a)
    with tempfile.TemporaryDirectory(prefix="render_ies_") as tmp:
        exr = a.keep_exr or os.path.join(tmp, "render.exr")
        scene.render.filepath = exr
        t1 = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        t_render = time.perf_counter() - t1
        img = bpy.data.images.load(exr, check_existing=False)
        w, h = img.size
        if (w, h) != (a.res, a.res) or not img.is_float:
            raise SystemExit(f"unexpected render: {w}x{h}, float={img.is_float}")
        px = np.empty(w * h * img.channels, dtype=np.float32)
        img.pixels.foreach_get(px)
        colorspace = img.colorspace_settings.name
        bpy.data.images.remove(img)
    # Blender's pixel buffer is row-major from the bottom row up: row 0 is the image's bottom
    # edge, which for this camera is the -Y edge of the floor; columns run along +X.
    rgba = px.reshape(h, w, -1).astype(np.float64)
    radiance = rgba[..., :3].mean(axis=2)
    albedo = 1.0
    irradiance = math.pi * radiance / albedo
    np.save(a.out, irradiance)
    s = a.half_size
    c = -s + (np.arange(a.res) + 0.5) * 2.0 * s / a.res
    centres = c.tolist()
    # Cycles never reports an IES file it cannot read: a file it rejects (types other than B
    # and C, a truncated table, angle ranges it does not know) gives either a black light or
    # its fallback of a constant 100 from the IES node, i.e. an isotropic light 100 times the
    # plain one. Recognise both (point and spot lights: E = 100 P / (4 pi) cos / d^2).
    x, y = np.meshgrid(c, c)
    d2 = x * x + y * y + a.height ** 2
    fallback = 100.0 * a.strength / (4.0 * math.pi) * a.height / d2 ** 1.5
    unread = bool(a.ies and a.light in ("point", "spot")
                  and np.allclose(irradiance, fallback, rtol=1e-4, atol=0.0))
    black = bool(a.ies and not irradiance.any())
    meta = {
        "blender": bpy.app.version_string,
        "ies": ies_source,
        "args": vars(a),
        "albedo": albedo,
        "exr_colorspace": colorspace,
        "view_transform": scene.view_settings.view_transform,
        "channel_spread": float(np.max(np.ptp(rgba[..., :3], axis=2))),
        "layout": "E[i, j]: row i along +Y (row 0 = -Y edge), column j along +X (col 0 = -X edge)",
        "pixel_centres": centres,
        "seconds": {"import": t_import, "render": t_render,
                    "total": time.perf_counter() - t0},
        "ies_fallback_100": unread,
        "all_black": black,
        "max": float(irradiance.max()),
        "mean": float(irradiance.mean()),
    }
    with open(os.path.splitext(a.out)[0] + ".json", "w") as f:
        json.dump(meta, f, indent=1)
    return meta


def main(argv: list[str] | None = None) -> int:
    a = parse_args(sys.argv[1:] if argv is None else argv)
    if a.res < 1 or a.samples < 1 or a.half_size <= 0 or a.height <= 0:
        raise SystemExit("res, samples, half-size and height must be positive")
    meta = render(a)
    if meta["ies_fallback_100"]:
        print(f"render_ies: Cycles could not read {a.ies} (its IES node gave its fallback "
              "constant 100)", file=sys.stderr)
        if not a.allow_unread:
            return 3
    if meta["all_black"]:
        print(f"render_ies: warning: {a.ies} renders black (a file Cycles rejects, e.g. type A,"
              " or one that emits nothing downwards)", file=sys.stderr)
    t = meta["seconds"]
    print(f"render_ies: {a.out} max {meta['max']:.6g} mean {meta['mean']:.6g} "
          f"(import {t['import']:.2f} s, render {t['render']:.2f} s, total {t['total']:.2f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
