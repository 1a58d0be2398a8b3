"""``usdies package STAGE -o OUT.usdz``: package a processed stage as one .usdz file.

The package holds the stage, its baked textures and the IES files its renderers read;
``--with-profiles`` also carries the source profiles, so that usdies can process the package
again, and ``--baked-only`` carries the baked textures alone, for engines that read only the
baked results (with no IES file and inputs:intensity 0, a warning says UsdLux renderers then
show the lights off). A file at OUT.usdz that is not a package usdies wrote is replaced only
with ``--overwrite``. The status is 1 when the stage cannot be packaged.
"""

from __future__ import annotations

import argparse
from typing import TextIO

from ..errors import UsdiesError
from ._common import Subparsers, fail

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Subparsers) -> None:
    """Add ``package`` and its arguments to the command line's `subparsers`."""
    p = subparsers.add_parser("package", help="package a processed stage, its baked textures "
                                              "and the IES files its renderers read (.usdz)")
    p.add_argument("stage", metavar="STAGE")
    p.add_argument("-o", "--output", required=True, metavar="OUT.usdz")
    what = p.add_mutually_exclusive_group()
    what.add_argument("--with-profiles", action="store_true",
                      help="also carry the source profiles, so that usdies can process the "
                           "package again")
    what.add_argument("--baked-only", action="store_true",
                      help="carry the baked textures only, for engines that read the baked "
                           "results alone: no IES file, and inputs:intensity 0 (UsdLux "
                           "renderers show the photometric lights off; a warning says so)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace a file at OUT.usdz that is not a package usdies wrote")
    p.set_defaults(run=run)


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Package ``args.stage``; return the exit status."""
    from ..usd.package import package

    try:
        contents = "profiles" if args.with_profiles else \
            "baked" if args.baked_only else "renderer"
        notes = package(args.stage, args.output, contents=contents, overwrite=args.overwrite)
    except UsdiesError as exc:   # (anything else is a bug: its traceback is shown)
        return fail(err, str(exc))
    for note in notes:
        print(f"warning: {args.stage}: {note}", file=err)
    print(f"{args.stage} -> {args.output}", file=out)
    return 0
