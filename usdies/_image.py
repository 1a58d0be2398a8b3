"""Every image usdies writes goes through here: OpenImageIO, imported when an image is written,
and atomically (a temporary file beside the target, checked complete, renamed onto it).

:func:`write_image` writes pixels as the suffix says (PNG, OpenEXR, ...); :func:`write_texture`
writes a bake's texels, as a plain image or, for a ``.tx`` path, a mip-mapped texture through
OpenImageIO's texture maker, with the same bytes for the same inputs (the dates the texture
maker stamps are pinned to :data:`FIXED_DATETIME`). Both take the bit depth as one of
``uint8``, ``uint16``, ``half`` or ``float`` (:func:`pixel_type`). Without OpenImageIO they
raise :class:`~usdies.errors.MissingDependencyError`, which names it.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import secrets
from typing import Any

import numpy as np
import numpy.typing as npt

from ._atomic import publish, temporary_beside, temporary_prefix
from .errors import MissingDependencyError, UsdiesError
from .profile import FloatArray

__all__ = ["FIXED_DATETIME", "check_complete", "data_attributes", "openimageio", "pixel_type",
           "texture_pixels", "write_image", "write_texture"]

FIXED_DATETIME = "1970:01:01 00:00:00"
"""The DateTime of every texture usdies bakes, and of every date the texture maker stamps into
a ``.tx`` file (TIFF DateTime tags, XMP CreateDate): the same inputs give the same bytes."""


def openimageio(purpose: str = "writing an image") -> Any:
    """The OpenImageIO module, imported on first use; a MissingDependencyError naming it and
    `purpose` (what needed it) where this Python lacks it."""
    try:
        import OpenImageIO
    except ImportError as exc:
        raise MissingDependencyError("OpenImageIO", purpose) from exc
    return OpenImageIO


def pixel_type(oiio: Any, fmt: str) -> Any:
    """OpenImageIO's stored pixel type for a bit depth ``uint8``, ``uint16``, ``half`` or
    ``float`` (a KeyError for anything else)."""
    return {"uint8": oiio.UINT8, "uint16": oiio.UINT16, "half": oiio.HALF,
            "float": oiio.FLOAT}[fmt]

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
    oiio = openimageio()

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
    oiio = openimageio()

    px = np.ascontiguousarray(pixels, dtype=np.float32)
    if px.ndim == 2:
        px = px[:, :, None]
    h, w, c = px.shape
    spec = oiio.ImageSpec(w, h, c, pixel_type(oiio, fmt))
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


# -- a bake's texture ---------------------------------------------------------------------------
def texture_pixels(texels: FloatArray) -> npt.NDArray[np.float32]:
    """A bake's texels (0..1; N for 1D, H x W for 2D) as the H x W x 1 float32 pixels handed to
    OpenImageIO (a 1D texture is one row)."""
    out: npt.NDArray[np.float32] = np.ascontiguousarray(
        (texels[None, :] if texels.ndim == 1 else texels)[:, :, None], dtype=np.float32)
    return out


def data_attributes(meta: dict[str, str]) -> dict[str, Any]:
    """The image attributes of a bake: its metadata, also as one JSON ImageDescription, the
    pinned DateTime and a Raw colour space (data, not colour)."""
    return {
        "ImageDescription": json.dumps(meta, sort_keys=True),
        "DateTime": FIXED_DATETIME,       # pinned: the same inputs give the same bytes
        "oiio:ColorSpace": "Raw",         # data, not colour: no transfer function
        **meta,
    }


def write_texture(path: str, texels: FloatArray, fmt: str, meta: dict[str, str]) -> None:
    """Write a bake's texels (0..1, see :func:`texture_pixels`) at bit depth `fmt` with its
    ``usdies:*`` metadata `meta` (:func:`data_attributes`) to `path`, atomically: a plain
    image by :func:`write_image`, or for a ``.tx`` suffix a mip-mapped texture (box filter,
    u wrapping and v clamped for 2D, both clamped for 1D) with its dates pinned."""
    pixels = texture_pixels(texels)
    attributes = data_attributes(meta)
    if os.path.splitext(path)[1].lower() != ".tx":
        write_image(path, pixels, fmt, attributes)
        return
    oiio = openimageio("writing a .tx texture")

    h, w = pixels.shape[:2]
    spec = oiio.ImageSpec(w, h, 1, pixel_type(oiio, fmt))
    for k, v in attributes.items():
        spec.attribute(k, v)
    buf = oiio.ImageBuf(spec)
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, 1), pixels)
    config = oiio.ImageSpec(spec)
    config.attribute("maketx:filtername", "box")
    config.attribute("maketx:wrapmodes", "periodic,clamp" if h > 1 else "clamp,clamp")
    config.attribute("maketx:fixnan", "box3")
    config.attribute("maketx:constant_color_detect", 0)
    config.attribute("maketx:hash", 0)
    with temporary_beside(path) as tmp:
        if not oiio.ImageBufAlgo.make_texture(oiio.MakeTxTexture, buf, tmp, config):
            raise UsdiesError(f"{path}: cannot make a texture: {oiio.geterror()}")
        _fixed_dates(tmp)
        check_complete(tmp, path)
        publish(tmp, path, sync=False)


_TIFF_DATE = re.compile(rb"\d{4}:\d\d:\d\d \d\d:\d\d:\d\d")


def _fixed_dates(path: str) -> None:
    """The same inputs give the same bytes: the texture maker stamps its mip levels' TIFF
    DateTime tags and the XMP CreateDate with the clock (the first level carries the fixed
    date usdies sets); every such date is set to that fixed date, of the same length, which
    keeps every offset in the file and so the file valid."""
    with open(path, "rb") as f:
        data = f.read()
    fixed = _TIFF_DATE.sub(FIXED_DATETIME.encode(), data)
    if fixed != data:
        with open(path, "wb") as f:
            f.write(fixed)
