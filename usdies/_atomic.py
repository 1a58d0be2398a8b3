"""Atomic file output: a file is either absent, its old self, or completely written."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator

__all__ = ["TEMP_PREFIX", "atomic_write_bytes", "publish", "remove_stale_temporaries",
           "temporary_beside", "temporary_prefix", "writer_id"]

TEMP_PREFIX = ".usdies-tmp."
"""Temporary files are named TEMP_PREFIX + '<writer>-<pid>.' + the target's name + a random
part (the writer: :func:`writer_id`), so that a later run can tell the leftovers of a killed
process of its own machine from the files of a running one, and leaves other machines' alone
(an output folder shared between hosts or containers, whose process ids mean nothing here)."""

FOREIGN_AGE_S = 24 * 3600.0
"""A temporary file of another machine (or of a usdies before writer ids) is removed once it
is this old, seconds: no write takes that long."""


def writer_id() -> str:
    """Eight hex digits naming this machine, boot and PID namespace (hostname, the kernel's
    boot id, the PID namespace's inode): process ids are only comparable between processes
    that share all three."""
    import hashlib
    import socket

    parts = [socket.gethostname()]
    for path in ("/proc/sys/kernel/random/boot_id",):
        try:
            with open(path) as f:
                parts.append(f.read().strip())
        except OSError:
            pass
    with contextlib.suppress(OSError):
        parts.append(os.readlink("/proc/self/ns/pid"))
    return hashlib.sha256("|".join(parts).encode()).hexdigest()[:8]


_WRITER: list[str] = []


def _writer() -> str:
    if not _WRITER:
        _WRITER.append(writer_id())
    return _WRITER[0]


def temporary_prefix(path: str) -> str:
    """The start of every temporary file name for `path` (TEMP_PREFIX, this writer's id and
    process id, the target's name): writers that name their own temporaries use it, so that
    :func:`remove_stale_temporaries` judges them all alike."""
    return f"{TEMP_PREFIX}{_writer()}-{os.getpid()}.{os.path.basename(path)}."


@contextlib.contextmanager
def temporary_beside(path: str, suffix: str | None = None) -> Iterator[str]:
    """A fresh temporary file name in `path`'s folder (same file system, so a rename onto
    `path` is atomic), removed at the end of the block unless it was published."""
    folder = os.path.dirname(os.path.abspath(path))
    end = suffix if suffix is not None else (os.path.splitext(path)[1] or ".tmp")
    try:
        fd, tmp = tempfile.mkstemp(
            prefix=temporary_prefix(path), suffix=end,
            dir=folder)
    except OSError as exc:
        from .errors import UsdiesError

        raise UsdiesError(f"{path}: cannot write there ({exc.strerror or exc})") from None
    os.close(fd)
    try:
        yield tmp
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


def publish(tmp: str, path: str, *, sync: bool = True) -> None:
    """Move a completely written temporary file onto `path` (flushed to disk first)."""
    if sync:
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
    os.chmod(tmp, 0o666 & ~_umask())
    os.replace(tmp, path)


def atomic_write_bytes(path: str, data: bytes) -> None:
    """Write `data` to `path` through a temporary file in the same folder and a rename.

    Readers never see a partial file, and a crash leaves at most a hidden temporary file.
    """
    with temporary_beside(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
        publish(tmp, path)


def remove_stale_temporaries(folder: str) -> int:
    """Delete the temporary files that processes no longer running left in `folder` (after a
    crash or a SIGKILL): this machine's of processes that are gone, and any other's older
    than :data:`FOREIGN_AGE_S`; those of live processes, and recent ones of other machines
    (which may be writing them now), are kept. Returns how many were removed."""
    import time

    removed = 0
    try:
        names = os.listdir(folder)
    except OSError:
        return 0
    me = _writer()
    now = time.time()
    for name in names:
        if not name.startswith(TEMP_PREFIX):
            continue
        writer, _sep, pid_text = name[len(TEMP_PREFIX):].split(".", 1)[0].partition("-")
        path = os.path.join(folder, name)
        if writer == me and pid_text.isdigit():
            if _alive(int(pid_text)):
                continue
        else:
            try:
                if now - os.lstat(path).st_mtime < FOREIGN_AGE_S:
                    continue
            except OSError:
                continue
        with contextlib.suppress(OSError):
            os.unlink(path)
            removed += 1
    return removed


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
