"""``usdies process STAGE... -o OUTDIR``: bake the photometric lights of stages.

Each stage's lights with PhotometricLightAPI have their profiles read (only from the folders
of the stage's layers and ``--allow-root``), integrated and baked; the output folder gets the
stage again (NAME.usda), an override layer with every light's results and UsdLux inputs
(NAME.photometric.usda) and the content-addressed textures. Stages come from the command line
and ``--files-from``; ``--shard I/N`` takes a stable share of them so that farm tasks can run
at once into one folder, and ``--report`` writes a JSON report of the run. One line is printed
per stage, and each distinct problem once with the lights that share it; the status is 1 when
any stage or light failed.
"""

from __future__ import annotations

import argparse
import json
import os
from typing import TextIO

from .. import __version__
from ..errors import UsdiesError
from ._common import Subparsers, fail, grouped, positive

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Subparsers) -> None:
    """Add ``process`` and its arguments to the command line's `subparsers`."""
    p = subparsers.add_parser("process",
                              help="bake photometric lights of stages into an output folder")
    p.add_argument("stages", nargs="*", metavar="STAGE")
    p.add_argument("--files-from", metavar="FILE",
                   help="also process the stages listed in FILE, one path a line ('-': "
                        "standard input; blank lines and # comments skipped)")
    p.add_argument("--shard", type=_shard, default=(1, 1), metavar="I/N",
                   help="process only shard I of N of the stages (1 <= I <= N): the same stage "
                        "always lands in the same shard, whatever the machine; shards may run "
                        "at once into one output folder")
    p.add_argument("-o", "--output", required=True, metavar="OUTDIR",
                   help="output folder: NAME.usda, NAME.photometric.usda and textures/")
    p.add_argument("-j", "--jobs", type=positive, default=1,
                   help="parallel processes (default 1)")
    p.add_argument("--report", metavar="FILE", help="write a JSON report of the run")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.add_argument("--strict", action="store_true",
                   help="a profile whose claims its data contradict (a declared flux, a pole, "
                        "a downward fraction) fails its lights instead of a warning")
    p.add_argument("--allow-root", action="append", metavar="DIR",
                   help="a folder profiles may also be read from (besides the folders of the "
                        "stage's layers); repeatable")
    p.add_argument("--overwrite", action="store_true",
                   help="replace files in the way of the outputs (and the report) that usdies "
                        "did not write; without it they are never replaced and the stage is "
                        "refused")
    from ..usd.interop import DEFAULT_TARGET, TARGETS

    p.add_argument("--layer-format", choices=("auto", "usda", "usdc"), default="auto",
                   help="the override layer's format (default auto: the input's, usdc for a "
                        "binary stage)")
    p.add_argument("--target", choices=tuple(TARGETS), default=DEFAULT_TARGET,
                   help="the renderers the UsdLux inputs (inputs:intensity, the IES file) are "
                        f"written for (default {DEFAULT_TARGET}): "
                        + "; ".join(f"{t.name}: {t.renderers}" for t in TARGETS.values()))
    p.set_defaults(run=run)


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Process the stages ``args`` names; return the exit status."""
    from ..usd.process import process

    stages = _stage_list(args, err)
    if stages is None:
        return 2
    # the report's path refused before anything is processed (nothing written for a run
    # whose report cannot be written)
    if args.report and os.path.isdir(args.report):
        return fail(err, f"--report {args.report}: is a directory; expected a file name")
    if args.report and any(os.path.realpath(args.report) == os.path.realpath(s)
                           for s in stages):
        return fail(err, f"{args.report}: is a layer of an input stage; the report is never "
                    "written over an input (choose another path)")
    if args.report and not args.overwrite and not _report_is_ours(args.report):
        return fail(err, f"--report {args.report}: a file usdies did not write is there; it is "
                    "never replaced: name another report file, or give --overwrite")
    reports = process(stages, args.output, jobs=args.jobs,
                      progress=False if args.quiet else None,
                      allow_roots=tuple(args.allow_root or ()), target=args.target,
                      layer_format=args.layer_format, shard=args.shard,
                      strict=args.strict, overwrite=args.overwrite)
    for r in reports:
        for note in r.notes:
            print(f"note: {note}", file=err)
        if r.error:
            print(f"error: {r.error}", file=err)
            continue
        for problem in r.problems:
            print(f"  error: {problem}", file=err)
        bad = [lr for lr in r.lights if lr.status == "error"]
        print(f"{r.stage} -> {r.output}: {len(r.lights) - len(bad)} light(s), "
              f"{r.profiles_distinct} distinct profile(s), {r.profiles_baked} baked"
              + (f", {len(bad)} error(s)" if bad else ""), file=out)
        # each distinct problem once, with the lights that share it (the report keeps every
        # light's own entry): a profile's claim is one line, not one per light that uses it
        for who, text in grouped((lr.path, lr.message[len(lr.path):]
                                  if lr.message.startswith(lr.path) else f": {lr.message}")
                                 for lr in bad):
            print(f"  error: {who}{text}", file=err)
        for who, text in grouped((lr.path, f": {w}") for lr in r.lights for w in lr.warnings):
            print(f"  warning: {who}{text}", file=err)
    if args.report:
        from .._atomic import atomic_write_bytes

        layers = {layer for r in reports for layer in r.layers}
        layers |= {os.path.realpath(s) for s in stages}
        if os.path.realpath(args.report) in layers:
            return fail(err, f"{args.report}: is a layer of an input stage; the report is never "
                        "written over an input (choose another path)")

        doc = {"generator": f"usdies {__version__}", "ok": all(r.ok for r in reports),
               "output": args.output,
               "shard": f"{args.shard[0]}/{args.shard[1]}",
               "stages": [r.to_json() for r in reports],
               "lights": sum(len(r.lights) for r in reports),
               "profiles_baked": sum(r.profiles_baked for r in reports),
               "errors": sum((len(r.to_json()["errors"]) + (1 if r.error else 0))
                             for r in reports)}
        if os.path.isdir(args.report):
            return fail(err, f"--report {args.report}: is a directory; expected a file name")
        report_dir = os.path.dirname(os.path.abspath(args.report))
        if report_dir == os.path.abspath(args.output):   # a shard with no stage of its own
            os.makedirs(report_dir, exist_ok=True)      # still reports into the output
        # strict JSON: no NaN or Infinity (nothing non-finite reaches a report)
        try:
            atomic_write_bytes(args.report,
                               (json.dumps(doc, indent=2, allow_nan=False) + "\n").encode())
        except UsdiesError as exc:
            return fail(err, f"--report {exc}")
    return 0 if all(r.ok for r in reports) else 1


def _shard(text: str) -> tuple[int, int]:
    """The argument type of ``--shard``: I/N with 1 <= I <= N."""
    try:
        i, n = (int(x) for x in text.split("/"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected I/N (e.g. 2/8), not {text!r}") from None
    if not (n >= 1 and 1 <= i <= n):
        raise argparse.ArgumentTypeError(f"expected I/N with 1 <= I <= N, not {text!r}")
    return i, n


def _stage_list(args: argparse.Namespace, err: TextIO) -> list[str] | None:
    """The stages named on the command line, then those of --files-from
    (:func:`usdies.farm.read_stage_list_file`); None (after a message) when the list cannot
    be read or is empty."""
    from ..farm import read_stage_list_file

    stages = list(args.stages)
    if args.files_from:
        try:
            stages += read_stage_list_file(args.files_from)
        except UsdiesError as exc:
            print(f"error: --files-from {exc}", file=err)
            return None
    if not stages:
        print("error: no stages: name them or give --files-from FILE", file=err)
        return None
    return stages


def _report_is_ours(path: str) -> bool:
    """True when nothing is at `path`, or a run report usdies wrote (its generator says so;
    a report of a usdies that wrote none has its keys)."""
    if not os.path.lexists(path):
        return True
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except (OSError, ValueError):
        return False
    return isinstance(doc, dict) and (str(doc.get("generator", "")).startswith("usdies ")
                                      or {"ok", "output", "shard", "stages"} <= set(doc))
