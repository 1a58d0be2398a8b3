"""``usdies adopt STAGE... -o OUTDIR``: make UsdLux lights that carry an IES file photometric.

Each UsdLux light with an IES file (``inputs:shaping:ies:file``) gets PhotometricLightAPI in an
override layer (the input is never written), with a ``photometric:multiplier`` chosen so that,
once processed, it emits what it did, and its profile rewritten into usdies' frame; the output
folder gets the stage again (NAME.usda), the adopting layer (NAME.adopted.usda) and those
profiles (profiles/). Run ``usdies process`` on the result to bake them. One line is printed per
adopted light, and one per light skipped or failed; the status is 1 when any stage or light
failed.
"""

from __future__ import annotations

import argparse
from typing import TextIO

from ._common import Subparsers

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Subparsers) -> None:
    """Add ``adopt`` and its arguments to the command line's `subparsers`."""
    p = subparsers.add_parser("adopt", help="apply PhotometricLightAPI to UsdLux lights that "
                              "carry an IES file, so that they emit what they did (then run "
                              "usdies process)")
    p.add_argument("stages", nargs="+", metavar="STAGE")
    p.add_argument("-o", "--output", required=True, metavar="OUTDIR",
                   help="output folder: NAME.usda, NAME.adopted.usda and profiles/")
    p.add_argument("--overwrite", action="store_true",
                   help="replace files in the way of the outputs that usdies did not write")
    p.set_defaults(run=run)


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Adopt the lights of ``args.stages``; return the exit status."""
    from ..usd.adopt import adopt_stage

    status = 0
    for path in args.stages:
        r = adopt_stage(path, args.output, overwrite=args.overwrite)
        if r.error:
            print(f"error: {r.error}", file=err)
            status = 1
            continue
        adopted = [lt for lt in r.lights if lt.status == "adopted"]
        print(f"{path} -> {r.output}: {len(adopted)} IES light(s) adopted", file=out)
        for lt in r.lights:
            if lt.status == "adopted":
                note = f" ({lt.message})" if lt.message else ""
                print(f"  {lt.path}: {lt.file}, photometric:multiplier {lt.multiplier:.6g}"
                      f"{note}", file=out)
            else:
                print(f"  {'error' if lt.status == 'error' else 'skipped'}: {lt.path} "
                      f"({lt.file}): {lt.message}", file=err)
        if not r.ok:
            status = 1
    return status
