"""The README's Cycles pictures: usdies' reference render beside Blender Cycles' render of the
same processed stage, brought into Blender with ``usdies_blender``, and their difference.

Run it with the project's venv (it drives the bpy venv as a subprocess)::

    .venv/bin/python tests/blender/cycles_pictures.py            # docs/images/cycles-*.png

For each of stages/gallery.usda and stages/street.usda: ``usdies process --target cycles``,
the manifest, then ``tests/blender/render_stage.py --albedo display`` (Blender's USD
importer, the IES Texture nodes, every mesh a flat-shaded Lambertian of its displayColor, no
shadows, no bounces, 1 sample at each pixel centre, each light alone, summed) and
``usdies.render.stage.render_stage(..., reference=True)`` at the same size. Both are tone
mapped with usdies.render.stage.tone_map at the same white point (the reference's 99th
percentile luminance); the third panel is |Cycles / usdies - 1| in false colour (0-4 per mille).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def label(img: np.ndarray, text: str) -> np.ndarray:
    import OpenImageIO as oiio

    h, w = img.shape[:2]
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, 3, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, 3), np.ascontiguousarray(img, np.float32))
    size = max(12, h // 16)
    oiio.ImageBufAlgo.render_text(buf, size // 2 + 1, size + size // 3 + 1, text, size, "",
                                  (0.0, 0.0, 0.0))
    oiio.ImageBufAlgo.render_text(buf, size // 2, size + size // 3, text, size, "",
                                  (1.0, 1.0, 1.0))
    return np.asarray(buf.get_pixels(oiio.FLOAT), dtype=np.float64)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", default="480x270")
    p.add_argument("--bpy", default=os.environ.get("USDIES_BPY_PYTHON")
                   or str(ROOT / ".venv-bpy" / "bin" / "python"))
    p.add_argument("--out", default=str(ROOT / "docs" / "images"))
    a = p.parse_args(sys.argv[1:] if argv is None else argv)
    w, h = (int(x) for x in a.size.split("x"))

    from usdies.adapters.blender import write_manifest
    from usdies.render.stage import false_colour, render_stage, tone_map, write_rgb
    from usdies.usd.process import process

    with tempfile.TemporaryDirectory(prefix="cycles_pictures_") as tmp:
        t = Path(tmp)
        names = ("gallery", "street")
        reports = process([str(ROOT / "stages" / f"{n}.usda") for n in names], str(t / "out"),
                          progress=False, target="cycles")
        if not all(r.ok for r in reports):
            raise SystemExit("processing failed")
        for n in names:
            stage = t / "out" / f"{n}.usda"
            manifest = t / f"{n}.usdies.json"
            write_manifest(stage, manifest)
            npz = t / f"{n}.npz"
            r = subprocess.run([a.bpy, str(ROOT / "tests" / "blender" / "render_stage.py"),
                                str(stage), "--manifest", str(manifest), "--size", a.size,
                                "--albedo", "display", "--out", str(npz)],
                               capture_output=True, text=True)
            if r.returncode != 0:
                raise SystemExit(r.stderr[-3000:])
            cyc = np.load(npz)
            ref = render_stage(str(stage), width=w, height=h, reference=True)
            rgb = cyc["rgb"]          # Blender's W/sr is candela (usdies_blender's IES node)
            lum = rgb @ np.array([0.2126, 0.7152, 0.0722])
            white = float(np.percentile(ref.luminance[ref.hit], 99))
            e = ref.luminance
            lit = ref.hit & (e > 0.01 * float(np.percentile(e[ref.hit], 99)))
            rel = np.where(lit, np.abs(lum / np.where(lit, e, 1.0) - 1.0), 0.0)
            ratio = lum[lit] / e[lit]
            stats = {"stage": n, "size": [w, h], "lit_pixels": int(lit.sum()),
                     "median_abs": float(np.median(np.abs(ratio - 1))),
                     "median_ratio": float(np.median(ratio))}
            panels = [label(tone_map(ref.rgb, white), "usdies reference"),
                      label(tone_map(rgb, white), "Blender Cycles (usdies blender)"),
                      label(false_colour(rel * 1000.0, lit, label="x 0.1%", vmax=4.0),
                            f"|Cycles/usdies - 1| in 0.1 % (median {stats['median_abs']:.3%})")]
            gap = np.full((h, 4, 3), 1.0)
            sheet = np.concatenate([panels[0], gap, panels[1], gap, panels[2]], axis=1)
            out = os.path.join(a.out, f"cycles-{n}.png")
            write_rgb(out, sheet)
            print(json.dumps({**stats, "image": out}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
