"""``usdies validate STAGE...``: run the usdies validators, and USD's own, on stages.

Every finding is printed as one line (the stage, its kind, where, the validator and its
message), then a count per stage; the status is 1 when any finding is an error or a stage
cannot be opened. ``--usdies-only`` skips USD's validators. USD's file-extension finding on a
photometric profile inside a usdz that ``usdies package`` wrote is shown as a documented
exception, not an error.
"""

from __future__ import annotations

import argparse
from typing import Any, TextIO

from ..errors import UsdiesError
from ._common import Subparsers, fail

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Subparsers) -> None:
    """Add ``validate`` and its arguments to the command line's `subparsers`."""
    p = subparsers.add_parser("validate", help="run the usdies and USD validators on stages")
    p.add_argument("stages", nargs="+", metavar="STAGE")
    p.add_argument("--usdies-only", action="store_true", help="skip USD's own validators")
    p.set_defaults(run=run)


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Validate ``args.stages``; return the exit status."""
    from pxr import UsdValidation

    from ..usd.layers import open_stage
    from ..usd.schema import ensure_registered
    from ..usd.validators import validate_stage

    ensure_registered()
    status = 0
    for path in args.stages:
        try:
            stage = open_stage(path)
        except UsdiesError as exc:   # (the error line every command prints)
            status = fail(err, str(exc))
            continue
        errors = validate_stage(stage, builtin=not args.usdies_only)
        n_err = 0
        for e in errors:
            sites = ", ".join(
                str(x.GetProperty().GetPath()) if x.IsProperty() else
                str(x.GetPrim().GetPath()) if x.IsPrim() else (x.GetLayer().identifier
                                                               if x.GetLayer() else "-")
                for x in e.GetSites()) or "-"
            kind = str(e.GetType()).rsplit(".", 1)[-1]
            if _profile_in_package(e):
                kind = "Documented exception"    # the IES files a usdies package carries
            elif e.GetType() == UsdValidation.ValidationErrorType.Error:
                n_err += 1
            print(f"{path}: {kind}: {sites}: {e.GetIdentifier()}: {e.GetMessage()}", file=out)
        if n_err:
            status = 1
        print(f"{path}: {n_err} error(s), {len(errors) - n_err} other finding(s)", file=out)
    return status


def _profile_in_package(error: Any) -> bool:
    """USD's file-extension finding on a photometric profile inside a usdz: the one documented
    exception (``usdies package`` carries the renderer-facing IES files on purpose, and with
    --with-profiles the source profiles; USD knows no .ies or .ldt)."""
    from ..usd.package import PROFILE_SUFFIXES

    text = str(error.GetMessage()).lower()
    return ("fileextensionvalidator" in str(error.GetIdentifier()).lower()
            and any(f"'{s.lstrip('.')}'" in text for s in PROFILE_SUFFIXES))
