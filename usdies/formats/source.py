"""Getting a photometric file's bytes, and never from outside where they may come from.

:func:`load_source` reads a path, a bytes-like object or a binary file object into a
:class:`Source` (regular files only, up to :data:`~usdies.formats.limits.MAX_FILE_BYTES`; a
FIFO or a device is refused without being opened). :func:`real_path`, :func:`opened_path`
and :func:`read_beside` are the confinement the readers and usdies.usd share: a file named
beside another (an IES tilt file, an asset under an allowed root) is read only when the file
actually opened lies where it must, so that a symlink swapped in between a check and the read
cannot lead outside.
"""

from __future__ import annotations

import hashlib
import os
import stat
from dataclasses import dataclass
from typing import BinaryIO

from .._frozen import quick_init
from ..errors import LimitError, UsdiesError
from .limits import MAX_FILE_BYTES

__all__ = [
    "RACE_RETRIES",
    "Source",
    "SourceLike",
    "load_source",
    "opened_path",
    "read_beside",
    "real_path",
]


@quick_init
@dataclass(frozen=True)
class Source:
    """The raw content of a photometric file and where it came from."""

    data: bytes
    """The file's bytes, exactly as read."""
    path: str | None
    """The file's path, or None for bytes and file objects without a name."""

    @property
    def sha256(self) -> str:
        """Hex SHA-256 of `data`."""
        return hashlib.sha256(self.data).hexdigest()


SourceLike = str | os.PathLike[str] | bytes | bytearray | memoryview | BinaryIO


def load_source(source: SourceLike) -> Source:
    """Read a path, a bytes-like object or a binary file object into a :class:`Source`."""
    path: str | None = None
    if isinstance(source, (bytes, bytearray, memoryview)):
        data = bytes(source)
    elif isinstance(source, (str, os.PathLike)):
        path = os.fspath(source)
        data = _read_path(path)
    elif hasattr(source, "read"):
        name = getattr(source, "name", None)
        path = os.fspath(name) if isinstance(name, (str, os.PathLike)) else None
        chunk = source.read(MAX_FILE_BYTES + 1)
        if isinstance(chunk, str):
            raise UsdiesError(
                f"{path or '<file object>'}: open photometric files in binary mode ('rb')"
            )
        data = bytes(chunk)
    else:
        raise TypeError(f"expected a path, bytes or a binary file object, not {type(source)!r}")
    if len(data) > MAX_FILE_BYTES:
        raise LimitError(
            f"file is larger than the limit of {MAX_FILE_BYTES // (1024 * 1024)} MiB",
            path=path, code="file-too-large",
        )
    return Source(data, path)


RACE_RETRIES = 16
"""How many times :func:`real_path` resolves a path whose symlinks change as it resolves them
before it gives up (each try takes some microseconds; a swap caught in one is rare)."""


def real_path(path: str) -> str:
    """``os.path.realpath(path)``, steady while a symlink on the way is swapped (a library
    being republished: a symlink put over a file with ``os.replace``, and a file back over
    it). Python before 3.13 looks at each part with lstat, then reads a symlink with
    readlink: a part replaced in between by a file makes readlink raise
    ``OSError(EINVAL)``, one removed ``FileNotFoundError``, where the path itself is fine.
    Resolved again, up to :data:`RACE_RETRIES` times.

    Raises:
        UsdiesError: naming the path, when every try met a change."""
    for _ in range(RACE_RETRIES):
        try:
            return os.path.realpath(path)
        except OSError as exc:
            reason = exc.strerror or str(exc)
    raise UsdiesError(f"{path}: its symlinks changed while they were resolved ({reason}), "
                      f"{RACE_RETRIES} times in a row; it is being replaced: try again once "
                      "it is done")


def opened_path(fd: int, path: str, st: os.stat_result) -> str:
    """The real path of the file descriptor `fd` holds (opened from `path`): from the
    kernel where it says (Linux /proc, macOS F_GETPATH), else `path`'s real path when it is
    still that same file (device and inode), else a path no root contains.

    Raises:
        UsdiesError: `path` kept changing as it was resolved (see :func:`real_path`)."""
    proc = f"/proc/self/fd/{fd}"
    if os.path.islink(proc):
        return os.readlink(proc)
    try:
        import fcntl

        getpath = getattr(fcntl, "F_GETPATH", None)
        if getpath is not None:
            raw = fcntl.fcntl(fd, getpath, b"\0" * 1024)
            return os.fsdecode(raw.split(b"\0", 1)[0])
    except (ImportError, OSError):
        pass
    real = real_path(path)
    try:
        now = os.stat(real)
    except OSError:
        return "\0"
    return real if (now.st_dev, now.st_ino) == (st.st_dev, st.st_ino) else "\0"


_OPEN_FLAGS = os.O_RDONLY | getattr(os, "O_BINARY", 0) | getattr(os, "O_CLOEXEC", 0)


def _read_path(path: str) -> bytes:
    """The bytes of the regular file `path` (one more than the limit at most: load_source
    refuses that many).

    Looked at with stat before it is opened, so that a FIFO or a device is refused without
    opening it; opened without blocking and looked at again through the descriptor (a symlink
    to a FIFO swapped in between the stat and the open blocked the read for good); read with
    bare file-descriptor calls asking for the size fstat gave (plus one, then until the end:
    a file that grew since is read whole, up to the limit). Asking for the limit instead had
    each read of a small file allocate (and give back) 64 MiB; the buffered file object added
    its own fixed costs: a file of a few KB took 20 microseconds to read instead of 3."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise UsdiesError(f"{path}: no such file") from None
    except OSError as exc:  # symlink loops, permissions on a parent, name too long
        raise UsdiesError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    _check_regular(path, st)
    try:
        fd = os.open(path, _OPEN_FLAGS | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise UsdiesError(f"{path}: no such file (it was removed as it was opened)") from None
    except OSError as exc:
        raise UsdiesError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    try:
        st = os.fstat(fd)
        _check_regular(path, st)   # what was opened, which may not be what stat saw
        parts: list[bytes] = []
        total = 0
        ask = st.st_size + 1
        while total <= MAX_FILE_BYTES:
            chunk = os.read(fd, min(ask, MAX_FILE_BYTES + 1 - total))
            if not chunk:
                break
            parts.append(chunk)
            total += len(chunk)
            ask = 1 << 16
    except OSError as exc:
        raise UsdiesError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    return parts[0] if len(parts) == 1 else b"".join(parts)


def _check_regular(path: str, st: os.stat_result) -> None:
    """Raise unless `st` is that of a regular file no larger than the limit."""
    if stat.S_ISDIR(st.st_mode):
        raise UsdiesError(f"{path}: is a directory, expected a photometric file")
    if not stat.S_ISREG(st.st_mode):
        raise UsdiesError(f"{path}: is not a regular file (a FIFO, socket or device)")
    if st.st_size > MAX_FILE_BYTES:
        raise LimitError(
            f"file is {st.st_size} bytes, larger than the limit of "
            f"{MAX_FILE_BYTES // (1024 * 1024)} MiB",
            path=path, code="file-too-large",
        )


def read_beside(path: str, folder: str) -> bytes | None:
    """The bytes of the regular file `path`, read only if the file the descriptor holds lies
    directly in `folder` (real paths): opened once and checked, so that a symlink swapped in
    between a check and the read cannot lead outside. None when it does not (or cannot be
    read)."""
    try:
        fd = os.open(path, _OPEN_FLAGS | getattr(os, "O_NONBLOCK", 0))
    except OSError:
        return None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_FILE_BYTES or \
                os.path.dirname(opened_path(fd, path, st)) != real_path(folder):
            return None
        parts: list[bytes] = []
        total = 0
        while total <= MAX_FILE_BYTES:
            chunk = os.read(fd, 1 << 20)
            if not chunk:
                break
            parts.append(chunk)
            total += len(chunk)
        return b"".join(parts) if total <= MAX_FILE_BYTES else None
    except (OSError, UsdiesError):
        return None
    finally:
        os.close(fd)
