"""``usdies render profile|stage``: usdies' own pictures of a profile or a processed stage.

``render profile FILE -o OUT.png`` draws a profile's photometric web and its polar candela
diagram. ``render stage STAGE -o OUT.png`` renders the photometric lights of a stage that
``usdies process`` wrote on the stage's meshes (usdies' numpy renderer; from the stage's camera,
else a view framing the scene), lit by the baked textures, by the full profiles
(``--reference``) or by what a target's renderers read from the UsdLux inputs (``--as``);
``--compare`` also writes the reference and a difference image and prints the errors,
``--illuminance`` a false-colour lux map with its figures. The status is 1 when the profile or
stage cannot be rendered.
"""

from __future__ import annotations

import argparse
import os
from typing import TextIO

from ..errors import UsdiesError
from ..formats import read_profile
from ._common import Subparsers, fail, size

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Subparsers) -> None:
    """Add ``render`` (``render profile``, ``render stage``) to the command line's
    `subparsers`."""
    from ..usd.interop import TARGETS

    p = subparsers.add_parser("render", help="render a profile's diagrams or a processed stage")
    rsub = p.add_subparsers(dest="what", required=True)
    rp = rsub.add_parser("profile", help="photometric web and polar candela diagram")
    rp.add_argument("file", metavar="FILE")
    rp.add_argument("-o", "--output", required=True, metavar="OUT.png")
    rs = rsub.add_parser("stage", help="the stage's photometric lights on its meshes")
    rs.add_argument("stage", metavar="STAGE", help="a stage written by usdies process")
    rs.add_argument("-o", "--output", required=True, metavar="OUT.png")
    rs.add_argument("--size", type=size, default=(480, 270), metavar="WxH")
    rs.add_argument("--time", type=float, default=None, metavar="T",
                    help="the stage time code to render at (default: the default time)")
    rs.add_argument("--as", dest="as_target", choices=tuple(TARGETS), default=None,
                    help="render what that target's renderers show from the UsdLux inputs "
                         "(the IES file they read, inputs:intensity) instead of the baked "
                         "texture")
    rs.add_argument("--reference", action="store_true",
                    help="light from the full profiles instead of the baked textures")
    rs.add_argument("--compare", action="store_true",
                    help="also render the reference and a difference image; print the errors")
    rs.add_argument("--illuminance", action="store_true",
                    help="also write a false-colour illuminance (lux) map")
    p.set_defaults(run=run)


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Render what ``args.what`` names (``profile`` or ``stage``); return the exit status."""
    return _stage(args, out, err) if args.what == "stage" else _profile(args, out, err)


def _profile(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from ..render.profile import render_profile

    try:
        fig = render_profile(read_profile(args.file), args.output)
    except UsdiesError as exc:
        return fail(err, str(exc))
    print(f"{args.file} -> {fig.path}", file=out)
    return 0


def _stage(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    import numpy as np

    from ..render.stage import compare, false_colour, render_stage, tone_map, write_rgb

    w, h = args.size
    base, ext = os.path.splitext(args.output)
    ext = ext or ".png"
    try:
        main_render = render_stage(args.stage, width=w, height=h, reference=args.reference,
                                   as_target=args.as_target, time=args.time)
        ref = None
        if args.compare:
            ref = main_render if args.reference else render_stage(args.stage, width=w, height=h,
                                                                  reference=True,
                                                                  time=args.time)
        white_src = ref if ref is not None else main_render
        lit = white_src.luminance[white_src.hit]
        white = float(np.percentile(lit, 99)) if lit.size else 1.0
        write_rgb(base + ext, tone_map(main_render.rgb, white))
        print(f"{args.stage} -> {base + ext}", file=out)
        if ref is not None:
            write_rgb(f"{base}-reference{ext}", tone_map(ref.rgb, white))
            rel = np.where(ref.luminance > 0, np.abs(main_render.luminance - ref.luminance)
                           / np.maximum(ref.luminance, 1e-30), 0.0)
            write_rgb(f"{base}-difference{ext}",
                      false_colour(rel * 100, ref.hit, label="% diff", vmax=5.0))
            c = compare(main_render, ref)
            what = f"as {args.as_target}" if args.as_target else "baked"
            print(f"{args.stage}: {what} vs reference over {c.lit_pixels} lit pixels: "
                  f"RMS relative error {c.rms_relative:.4%}, max {c.max_relative:.4%}",
                  file=out)
        if args.illuminance:
            write_rgb(f"{base}-lux{ext}", false_colour(main_render.illuminance, main_render.hit))
            lux = main_render.illuminance[main_render.hit]
            figures = (f"min {lux.min():.4g} lx, mean {lux.mean():.4g} lx, max {lux.max():.4g} "
                       "lx over lit pixels (distances in metres: metersPerUnit applied)"
                       if lux.size else "no lit pixels")
            print(f"{args.stage} -> {base}-lux{ext}: {figures}", file=out)
    except UsdiesError as exc:   # (named once: most messages name the stage already)
        text = str(exc)
        return fail(err, text if text.startswith(str(args.stage)) else f"{args.stage}: {text}")
    return 0
