"""What the command modules share: the argument types, the error line, the grouping of
identical problems, and the running of a command (its exceptions turned into an exit status,
a broken pipe into 141).

A private module of the cli package: nothing outside ``usdies/cli/`` imports it.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Iterable
from typing import TextIO, TypeAlias

from ..errors import UsdiesError

__all__ = [
    "GROUP_NAMES",
    "SIGPIPE_STATUS",
    "Run",
    "Subparsers",
    "fail",
    "grouped",
    "positive",
    "run_command",
    "size",
]

Subparsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"
"""What each command module's ``add_parser`` adds its command to."""

Run = Callable[[argparse.Namespace, TextIO, TextIO], int]
"""A command's ``run(args, out, err)``: it prints to `out` and `err` and returns the status."""


def fail(err: TextIO, message: str, status: int = 1) -> int:
    """Print ``error: message`` to `err`; return `status`."""
    print(f"error: {message}", file=err)
    return status


def positive(text: str) -> int:
    """An argument type: a whole number of at least 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, not {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected at least 1, not {n}")
    return n


def size(text: str) -> tuple[int, int]:
    """An argument type: an image's WIDTHxHEIGHT in pixels, each 16 to 8192."""
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT, e.g. 480x270, not {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError("width and height must be 16 to 8192 pixels")
    return w, h


GROUP_NAMES = 3
"""Lights named on the line of a problem they share (the rest are counted)."""


def grouped(items: Iterable[tuple[str, str]]) -> list[tuple[str, str]]:
    """(light path, problem text) pairs as (who, text), one per distinct text in the order
    first met: who is the light's path, or for a text several lights share how many they are
    and the first :data:`GROUP_NAMES` paths."""
    groups: dict[str, list[str]] = {}
    for path, text in items:
        groups.setdefault(text, []).append(path)
    out = []
    for text, paths in groups.items():
        if len(paths) == 1:
            out.append((paths[0], text))
            continue
        more = f" and {len(paths) - GROUP_NAMES:,} more" if len(paths) > GROUP_NAMES else ""
        out.append((f"{len(paths):,} lights ({', '.join(paths[:GROUP_NAMES])}{more})", text))
    return out


SIGPIPE_STATUS = 141
"""The exit status when the output's reader has gone (a broken pipe): 128 + SIGPIPE, what a
shell reports for a command that signal ended."""


def _silence(stream: TextIO) -> None:
    """Point the process's standard output at /dev/null when `stream` is it, so that the
    interpreter's last flush finds no broken pipe to complain of ("Exception ignored ...")."""
    if stream is not sys.stdout:
        return
    try:
        fd = stream.fileno()
    except (OSError, ValueError):
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
    finally:
        os.close(devnull)


def run_command(run: Run, args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Run a parsed command; return its status, or the status of what it raised: 1 after an
    ``error:`` line for a :class:`~usdies.errors.UsdiesError` or an OSError, and
    :data:`SIGPIPE_STATUS`, saying nothing, when the output's reader went away."""
    try:
        status = run(args, out, err)
        out.flush()   # a broken pipe shows here, not in the interpreter's last flush
    except UsdiesError as exc:   # a usage error found past the parser, a file it names
        return fail(err, str(exc))
    except BrokenPipeError:
        # whoever read the output went away (`usdies inspect ... | head`): stop quietly, with
        # the status a shell gives a command that SIGPIPE ended, as other tools do
        _silence(out)
        return SIGPIPE_STATUS
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        return fail(err, f"{where}{exc.strerror or exc}")
    return status
