"""``usdies blender STAGE -o OUT.blend``: bring a stage processed for Cycles into Blender.

Blender's own USD importer brings the stage in (run in Blender's Python: ``--bpy``, the
checkout's .venv-bpy or $USDIES_BPY_PYTHON), then every photometric light gets its photometry
as an IES Texture node from a manifest written beside the .blend (OUT.usdies.json); the scene
is saved, and with ``--render`` the stage camera's view is rendered with Cycles. A light the
importer did not bring in is an error (the status is then 1); a light skipped, or one the
importer put elsewhere than the stage does, is a warning.
"""

from __future__ import annotations

import argparse
from typing import TextIO

from ..errors import UsdiesError
from ._common import Subparsers, fail, positive, size

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Subparsers) -> None:
    """Add ``blender`` and its arguments to the command line's `subparsers`."""
    p = subparsers.add_parser("blender", help="import a stage processed for Cycles into Blender "
                              "with its photometry (IES Texture nodes) and save a .blend")
    p.add_argument("stage", metavar="STAGE", help="a stage written by usdies process --target "
                   "cycles")
    p.add_argument("-o", "--output", required=True, metavar="OUT.blend",
                   help="the .blend to write; the manifest goes beside it (OUT.usdies.json)")
    p.add_argument("--bpy", metavar="PYTHON",
                   help="a Python with Blender's bpy module (default: the checkout's "
                        ".venv-bpy/bin/python if it exists, else $USDIES_BPY_PYTHON)")
    p.add_argument("--render", metavar="IMAGE",
                   help="also render the stage camera's view with Cycles (.exr: float, "
                        "scene-linear; else PNG)")
    p.add_argument("--size", type=size, default=None, metavar="WxH",
                   help="render resolution (default: Blender's, 1920x1080)")
    p.add_argument("--samples", type=positive, default=None, help="Cycles samples per pixel")
    p.add_argument("--exposure", type=float, default=None, metavar="STOPS",
                   help="view exposure of the render and the saved scene (lights are in "
                        "physical units: a street at 20 lux wants about +4)")
    p.add_argument("--ies-mode", choices=("internal", "external"), default="internal",
                   help="IES files packed into the .blend (internal, default) or read from "
                        "disk at render time (external)")
    p.add_argument("--time", type=float, default=None, metavar="T",
                   help="an animated stage's time to bring in (default: the default time); "
                        "the lights' values there are applied as constants")
    p.set_defaults(run=run)


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Build the .blend ``args`` asks for; return the exit status."""
    from ..adapters.blender import build_blend

    try:
        summary = build_blend(args.stage, args.output, python=args.bpy, render=args.render,
                              size=args.size, samples=args.samples, exposure=args.exposure,
                              ies_mode=args.ies_mode, time=args.time)
    except UsdiesError as exc:
        return fail(err, str(exc))
    for miss in summary["unmatched"]:
        print(f"error: {args.stage}: {miss['path']}: not found among the imported objects: "
              f"{miss['reason']}", file=err)
    for skip in summary["skipped"]:
        print(f"  warning: {args.stage}: {skip['path']}: {skip['reason']}", file=err)
    for path in summary["transform_mismatches"]:
        print(f"  warning: {args.stage}: {path}: the imported object is not where the stage "
              "puts the light", file=err)
    print(f"{args.stage} -> {summary['blend']}: IES photometry on {summary['applied']} "
          f"light(s) (manifest {summary['manifest']})"
          + (f", rendered {summary['rendered']}" if summary.get("rendered") else ""), file=out)
    return 1 if summary["unmatched"] else 0
