"""Every image usdies writes goes through here: OpenImageIO, atomically."""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
from typing import Any

import numpy as np

from ._atomic import temporary_prefix
from .errors import UsdiesError

__all__ = ["check_complete", "write_image"]

_PNG_END = b"\x00\x00\x00\x00IEND\xaeB`\x82"
"""The last 12 bytes of every PNG file: its empty IEND chunk."""


def _temporary_name(path: str) -> str:
    """A temporary name beside `path` that no file has (same folder, so a rename onto `path`
    is atomic), named as :func:`usdies._atomic.temporary_beside` names them so that
    :func:`usdies._atomic.remove_stale_temporaries` tells a killed process's leftovers: the
    prefix (:func:`usdies._atomic.temporary_prefix`: writer and process ids, the target's name), a
    random part, and the target's suffix, which tells OpenImageIO the format."""
    folder = os.path.dirname(os.path.abspath(path))
    head = temporary_prefix(path)
    end = os.path.splitext(path)[1]
    while True:
        tmp = os.path.join(folder, f"{head}{secrets.token_hex(6)}{end}")
        if not os.path.lexists(tmp):
            return tmp


def check_complete(written: str, path: str) -> None:
    """Raise a UsdiesError unless the image OpenImageIO wrote to `written` (to be published as
    `path`) is complete: OpenImageIO reports success when the disk fills up mid-file (its
    writes are buffered and a failed flush on close goes unreported), leaving a truncated or
    empty file. A PNG must end with its IEND chunk (12 bytes read); other formats are read
    back whole."""
    import OpenImageIO as oiio

    if written.lower().endswith(".png"):
        with open(written, "rb") as fh:
            size = fh.seek(0, os.SEEK_END)
            whole = size >= len(_PNG_END) and (fh.seek(size - len(_PNG_END)) >= 0
                                                and fh.read() == _PNG_END)
    else:
        inp = oiio.ImageInput.open(written)
        whole = inp is not None and inp.read_image() is not None and not inp.has_error
        if inp is not None:
            inp.close()
        oiio.geterror()                        # clear what a failed open left behind
    if not whole:
        full = False
        with contextlib.suppress(OSError):
            st = os.statvfs(os.path.dirname(os.path.abspath(written)))
            full = st.f_bavail * st.f_frsize < 1 << 20
        why = os.strerror(errno.ENOSPC) if full else "the file came out incomplete"
        raise UsdiesError(f"{path}: cannot write an image: {why}")


def write_image(path: str, pixels: Any, fmt: str = "uint8",
                attributes: dict[str, Any] | None = None) -> None:
    """Write pixels (H x W x C floats, 0..1 for integer formats) to `path` through
    OpenImageIO, the file type by suffix, atomically: into a temporary file beside `path`,
    renamed onto it once complete (and removed if anything fails).

    OpenImageIO creates the temporary file itself (a file created beforehand and truncated by
    OpenImageIO's open costs the file system a forced allocation on close: more than the
    whole write of a small texture), with the mode new files get (0666 less the umask).

    Args:
        fmt: stored pixel type: ``uint8``, ``uint16``, ``half`` or ``float``.
        attributes: image metadata (OpenImageIO attribute names and values).
    """
    import OpenImageIO as oiio

    px = np.ascontiguousarray(pixels, dtype=np.float32)
    if px.ndim == 2:
        px = px[:, :, None]
    h, w, c = px.shape
    base = {"uint8": oiio.UINT8, "uint16": oiio.UINT16, "half": oiio.HALF,
            "float": oiio.FLOAT}[fmt]
    spec = oiio.ImageSpec(w, h, c, base)
    for k, v in (attributes or {}).items():
        spec.attribute(k, v)
    tmp = _temporary_name(path)
    published = False
    try:
        out = oiio.ImageOutput.create(tmp)
        if out is None or not out.open(tmp, spec):
            raise UsdiesError(f"{path}: cannot write an image: {oiio.geterror()}")
        ok = out.write_image(px)
        ok = out.close() and ok
        if not ok:
            raise UsdiesError(f"{path}: cannot write an image: {out.geterror()}")
        check_complete(tmp, path)
        os.replace(tmp, path)
        published = True
    except OSError as exc:
        raise UsdiesError(f"{path}: cannot write an image: {exc.strerror or exc}") from None
    finally:
        if not published:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
