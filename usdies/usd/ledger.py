"""What usdies wrote in an output folder: a file already at an output's path is replaced only
when usdies wrote it.

An output folder may be a folder of the user's (``usdies process in/shot.usdc -o in`` writes
``in/shot.usda``, where the user may keep an unrelated ``shot.usda`` of their own). So every
file usdies writes there (root, override and wrapper layers, textures, renderer-facing
profiles) is entered in the folder's ledger, ``OUT/.usdies/written/``: one small file per
output, named by the hash of its path relative to the folder (real paths: an output reached
through a symlinked folder is the same output), so that workers and farm shards writing into
one folder at once never write one ledger file between them. Before an output is written, a
file already there that the ledger does not hold is refused (:func:`check_ours`), naming it,
unless the caller was told to overwrite; a folder written before the ledger existed has its
outputs in the stages' run records (:mod:`.state`), which count too.
"""

from __future__ import annotations

import hashlib
import json
import os

from .._atomic import atomic_write_bytes
from ..errors import UsdiesError

__all__ = ["FOLDER", "NotOurs", "check_ours", "claim", "note_written", "wrote"]

FOLDER = os.path.join(".usdies", "written")
"""The ledger's folder inside an output folder."""


class NotOurs(UsdiesError):
    """A file usdies did not write is where an output would go."""


def _relative(outdir: str, path: str) -> str:
    real_out = os.path.realpath(outdir)
    real = os.path.join(os.path.realpath(os.path.dirname(os.path.abspath(path))),
                        os.path.basename(path))
    return os.path.relpath(real, real_out).replace(os.sep, "/")


def _entry(outdir: str, rel: str) -> str:
    return os.path.join(outdir, FOLDER, hashlib.sha256(rel.encode()).hexdigest()[:32])


def wrote(outdir: str, path: str) -> bool:
    """True when the ledger of `outdir` (or a run record there) says usdies wrote `path`."""
    rel = _relative(outdir, path)
    if os.path.isfile(_entry(outdir, rel)):
        return True
    return rel in _recorded(outdir)


def _recorded(outdir: str) -> set[str]:
    """The outputs the stages' run records of `outdir` list (folders written before the
    ledger was kept)."""
    from .state import FOLDER as RECORDS

    folder = os.path.join(outdir, RECORDS)
    out: set[str] = set()
    try:
        names = [n for n in os.listdir(folder) if n.endswith(".json")]
    except OSError:
        return out
    for name in names:
        try:
            with open(os.path.join(folder, name), encoding="utf-8") as f:
                out.update(str(rel) for rel, _size, _sha in json.load(f)["outputs"])
        except (OSError, ValueError, KeyError, TypeError):
            continue
    return out


def check_ours(outdir: str, path: str, *, overwrite: bool = False) -> None:
    """Raise :class:`NotOurs` when a file (or anything: a folder, a symlink) is at `path` that
    usdies did not write into `outdir`, unless `overwrite`."""
    if overwrite or not os.path.lexists(path) or wrote(outdir, path):
        return
    raise NotOurs(f"{path}: a file usdies did not write is where an output would go; it is "
                  "never replaced: process into another output folder (-o), or give "
                  "--overwrite to replace it")


def claim(outdir: str, *paths: str, overwrite: bool = False) -> None:
    """Check that every one of `paths` may be written (:func:`check_ours`), then enter them
    all in the ledger, *before* anything is written: workers writing into one folder at once
    never see an output of another's that its ledger does not hold yet (the entry would follow
    the file's rename, and a worker checking in between refused the other's file as not
    usdies')."""
    for path in paths:
        check_ours(outdir, path, overwrite=overwrite)
    for path in paths:
        note_written(outdir, path)


def note_written(outdir: str, path: str) -> None:
    """Enter `path` (just written into `outdir`) in the ledger; a ledger that cannot be
    written costs the next run only a refusal it can be told past (--overwrite)."""
    rel = _relative(outdir, path)
    entry = _entry(outdir, rel)
    if os.path.isfile(entry):
        return
    try:
        os.makedirs(os.path.dirname(entry), exist_ok=True)
        atomic_write_bytes(entry, (rel + "\n").encode())
    except (OSError, UsdiesError):
        pass
