"""Running usdies on a render farm: an Open Job Description job template, and the same task
from Python.

Open Job Description (OpenJD) is the job format AWS Deadline Cloud runs natively; ``openjd``
(the ``openjd-cli`` package) checks and runs a template on one machine. :func:`job_template`
is a template with one step whose tasks are the shards of a stage list: task ``I`` runs
``usdies process --files-from LIST -o OUT --shard I/N``. Every task writes into the one output
folder: the texture store is content-addressed and every file is published atomically, so
tasks on many machines at once write the same bytes one run would.

From Python (a Houdini PDG Python Script TOP, a hython session), :func:`run_shard` does what a
task does, in the calling process, and returns the reports.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from .errors import UsdiesError

if TYPE_CHECKING:
    from .usd.process import StageReport

__all__ = ["job_template", "read_stage_list", "read_stage_list_file", "run_shard"]

TEMPLATE = "templates/openjd_job.yaml"
"""The job template, a data file of the package: OpenJD's own ``{{...}}`` format strings as
they are, and ``$shards``, ``$target``, ``$targets`` and ``$command`` filled in by
:func:`job_template` (:class:`string.Template`)."""


def job_template(*, shards: int = 8, target: str | None = None,
                 command: str = "usdies") -> str:
    """The OpenJD job template (YAML text): its parameters StageList, OutputFolder, Shards
    (default `shards`), Target (default `target`: usdies' default target) and UsdiesCommand
    (default `command`)."""
    from .usd.interop import DEFAULT_TARGET, TARGETS

    target = target or DEFAULT_TARGET
    if target not in TARGETS:
        raise UsdiesError(f"unknown target {target!r}; known targets: {', '.join(TARGETS)}")
    if shards < 1:
        raise UsdiesError(f"shards must be at least 1, not {shards}")
    from importlib.resources import files
    from string import Template

    text = files("usdies").joinpath(TEMPLATE).read_text(encoding="utf-8")
    return Template(text).substitute(shards=shards, target=target, targets=", ".join(TARGETS),
                                     command=command)


def read_stage_list(text: str, folder: str | None = None) -> list[str]:
    """The stages of a stage list: one path a line (any line ends, a UTF-8 byte-order mark
    first or not), blank lines and lines starting with ``#`` skipped, relative paths
    relative to `folder` (the list file's folder; None: as they are, relative to the current
    directory)."""
    stages = []
    # a byte-order mark first (Notepad writes one) is no part of the first path
    for line in text.removeprefix("\ufeff").splitlines():
        path = line.strip()
        if not path or path.startswith("#"):
            continue
        if folder is not None and not os.path.isabs(path):
            path = os.path.join(folder, path)
        stages.append(path)
    return stages


def read_stage_list_file(stage_list: str) -> list[str]:
    """The stages of the stage list file `stage_list` (:func:`read_stage_list`, relative to
    the file's folder); ``-`` reads standard input (relative to the current folder).

    Raises:
        UsdiesError: the list cannot be read (naming it and why).
    """
    import sys

    name = "standard input" if stage_list == "-" else stage_list
    try:
        if stage_list == "-":
            text = sys.stdin.read()
        else:
            with open(stage_list, encoding="utf-8") as f:
                text = f.read()
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise UsdiesError(f"{name}: cannot read the stage list: {reason}") from None
    return read_stage_list(text, None if stage_list == "-" else
                           os.path.dirname(os.path.abspath(stage_list)))


def run_shard(stage_list: str, output: str, shard: tuple[int, int] = (1, 1), *,
              jobs: int = 1, target: str | None = None,
              allow_roots: tuple[str, ...] = ()) -> list[StageReport]:
    """What one task of :func:`job_template` does, in this process: read the stage list file
    `stage_list` and process shard ``(i, n)`` of it into `output`. The reports of the shard's
    stages (``all(r.ok for r in reports)`` is the task's success).

    Raises:
        UsdiesError: the list cannot be read, or a usage error (see
            :func:`usdies.usd.process.process`).
    """
    from .usd.interop import DEFAULT_TARGET
    from .usd.process import process

    stages = read_stage_list_file(stage_list)
    return process(stages, output, jobs=jobs, progress=False, shard=shard,
                   target=target or DEFAULT_TARGET, allow_roots=allow_roots)
