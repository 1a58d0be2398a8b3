"""``usdies farm template``: print an Open Job Description job template for a render farm.

The template (:func:`usdies.farm.job_template`) has one task per shard: each task runs
``usdies process --shard I/N`` on its share of a stage list into one output folder, so that a
farm (AWS Deadline Cloud runs OpenJD natively) processes many stages in parallel. ``--shards``
sets the default shard count, ``--target`` the renderers the UsdLux inputs are written for and
``--command`` the usdies executable on the workers.
"""

from __future__ import annotations

import argparse
from typing import TextIO

from ._common import Subparsers, positive

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Subparsers) -> None:
    """Add ``farm`` (and ``farm template``) to the command line's `subparsers`."""
    from ..usd.interop import DEFAULT_TARGET, TARGETS

    p = subparsers.add_parser("farm", help="run on a render farm: an Open Job Description "
                                           "template")
    fsub = p.add_subparsers(dest="what", required=True)
    fp = fsub.add_parser("template", help="print an OpenJD job template: one task per shard")
    fp.add_argument("--shards", type=positive, default=8, help="the default shard count")
    fp.add_argument("--target", choices=tuple(TARGETS), default=DEFAULT_TARGET,
                    help=f"the renderers the tasks author the UsdLux inputs for (default "
                         f"{DEFAULT_TARGET})")
    fp.add_argument("--command", default="usdies",
                    help="the usdies executable on the workers (default: usdies on PATH)")
    fp.set_defaults(run=run)


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Print the job template ``args`` asks for (``farm template``, the one subcommand)."""
    from ..farm import job_template

    out.write(job_template(shards=args.shards, target=args.target, command=args.command))
    return 0
