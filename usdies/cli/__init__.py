"""The ``usdies`` command line: one module per command, in the order ``usdies --help`` lists
them (:data:`COMMANDS`).

Each command module defines ``add_parser(subparsers)``, which adds the command with its
arguments and help, and ``run(args, out, err)``, which does it and returns the exit status;
what they share is in :mod:`._common`. ``main(argv)`` builds the parser, runs the command and
returns the exit status; it never calls ``sys.exit``: the console script that pip generates
and ``python -m usdies`` pass the status on. Exit status: 0 when every input was handled, 1
when any input failed (every other input is still handled and reported), 2 for a usage error,
141 when the output's reader went away (a broken pipe: 128 + SIGPIPE, as a shell reports).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Sequence
from typing import TextIO

from .. import __version__
from . import adopt, blender, farm, inspect, package, process, render, validate
from ._common import run_command
from .inspect import profile_summary

__all__ = ["COMMANDS", "build_parser", "main", "profile_summary"]

COMMANDS = (inspect, process, farm, adopt, validate, package, render, blender)
"""The command modules, in the order ``usdies --help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``usdies`` command."""
    parser = argparse.ArgumentParser(
        prog="usdies", description="Measured light distributions (IES, EULUMDAT) for USD.")
    parser.add_argument("--version", action="version", version=f"usdies {__version__}")
    subparsers = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(subparsers)
    return parser


def main(argv: Sequence[str] | None = None, *, stdout: TextIO | None = None,
         stderr: TextIO | None = None) -> int:
    """Run the command line with `argv` (default: ``sys.argv[1:]``); return the exit status."""
    out = stdout or sys.stdout
    err = stderr or sys.stderr
    parser = build_parser()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            args = parser.parse_args(argv)   # (--help and usage errors to the given streams)
    except SystemExit as exc:  # argparse exits on --help and usage errors
        return int(exc.code) if isinstance(exc.code, int) else 2
    return run_command(args.run, args, out, err)
