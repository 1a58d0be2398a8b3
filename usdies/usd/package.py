"""Package a processed stage into a .usdz: what its consumers need, in a form USD accepts.

A usdz is read by real-time engines, AR viewers and DCC previews, which evaluate the baked
results (``photometric:baked:texture`` x ``photometric:baked:intensity``); renderers that read
IES files cannot open one inside a package anyway (OpenUSD's hdEmbree opens the file path
directly). And USD's own file-extension validator refuses ``.ies`` and ``.ldt`` files inside a
package. So by default (``profiles=False``) the package carries the layers and the baked
textures, and the profile asset paths (``photometric:file``, ``inputs:shaping:ies:file``) are
left empty in it; its root layer records ``usdies:package = "baked"`` in its customLayerData,
and usdies' validators then check the baked results without asking for the profiles.

With ``profiles=True`` the package is what UsdUtils.CreateNewUsdzPackage makes of the stage:
it also carries the profiles and the renderer-facing files, usdies can re-process it, and
``usdies validate`` reports USD's file-extension findings on them as the one documented
exception. An IES profile that names a tilt file (``TILT=<file>``, which no asset path names,
so UsdUtils leaves it behind) goes in with the tilt data inlined
(:func:`usdies.formats.ies.inline_tilt`).

A localised folder is zipped as it is (Sdf.ZipFileWriter, root layer first): packaging it
again with CreateNewUsdzPackage would localise it a second time, and a localised layer in a
subfolder names its dependencies by package-root paths that resolve only inside a package.
"""

from __future__ import annotations

import hashlib
import os
import struct
import tempfile
from typing import Any

from .._atomic import publish, temporary_beside
from ..errors import UsdiesError
from ..formats import FORMATS, format_for_path
from ..formats.ies import inline_tilt
from .assets import split_package
from .schema import ensure_registered

__all__ = ["PACKAGE_KEY", "PROFILE_SUFFIXES", "is_baked_package", "mark_utf8_names", "package"]

PACKAGE_KEY = "usdies:package"
"""customLayerData key of a baked package's root layer (value ``"baked"``)."""
PROFILE_SUFFIXES = tuple(sorted({s for f in FORMATS.values() for s in f.suffixes}))
"""File endings of photometric profiles (those USD's file-extension validator refuses)."""


def package(stage_path: str, output: str, *, profiles: bool = False) -> None:
    """Write `output` (.usdz) holding `stage_path` and what it depends on, atomically.

    The stage's layers, value clips and the assets that go in are checked first (each a
    regular file: :func:`~.layers.open_layers`, UsdUtils.ComputeAllDependencies). Without
    `profiles`, the layers are localised (UsdUtils.LocalizeAsset: every asset path followed
    and rewritten package-relative) into a temporary folder with the photometric profiles
    (IES, EULUMDAT) left out and their asset paths empty, the root layer is marked with
    :data:`PACKAGE_KEY`, and the folder is zipped as it is (:func:`_zip_folder`); with it the
    stage is packaged whole by UsdUtils.CreateNewUsdzPackage, or, where a profile names a
    tilt file, localised, the tilt data inlined in the profiles' copies, and zipped so.

    Raises:
        UsdiesError: `output` is not a .usdz path, a layer, clip or asset is not a regular
            file (a FIFO, a device), or the stage cannot be localised or zipped.
    """
    from pxr import Sdf, UsdUtils

    from .layers import check_regular, open_layers

    ensure_registered()
    if not output.lower().endswith(".usdz"):
        raise UsdiesError(f"{output}: the package must be a .usdz file")
    source = os.path.abspath(stage_path)
    if not os.path.isfile(source):
        raise UsdiesError(f"{stage_path}: no such stage")
    try:   # every layer and value clip a regular file before UsdUtils reads any
        held = open_layers(source)
    except UsdiesError as exc:
        raise UsdiesError(f"{stage_path}: cannot package the stage: {exc}") from None
    # what UsdUtils copies into the package: a FIFO or a device among the assets (a profile,
    # a texture) would block it for good
    _layers, assets, _unresolved = UsdUtils.ComputeAllDependencies(Sdf.AssetPath(source))
    try:
        for asset in assets:
            path = split_package(str(asset))[0]
            if profiles or not path.lower().endswith(PROFILE_SUFFIXES):  # (else never read)
                check_regular(path, "a file to package")
    except UsdiesError as exc:
        raise UsdiesError(f"{stage_path}: cannot package the stage: {exc}") from None

    def keep(_layer: Any, info: Any) -> Any:
        if not profiles and str(info.assetPath).lower().endswith(PROFILE_SUFFIXES):
            return UsdUtils.DependencyInfo()          # left out: the path is emptied
        return info

    os.makedirs(os.path.dirname(os.path.abspath(output)), exist_ok=True)
    inlined = _inlined_tilts([split_package(str(a))[0] for a in assets]) if profiles else {}
    if profiles and not inlined:   # everything, as UsdUtils packages it
        with temporary_beside(output, ".usdz") as tmp:
            if not UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(source), tmp):
                raise UsdiesError(f"{stage_path}: cannot package the stage into {output}")
            mark_utf8_names(tmp)
            publish(tmp, output)
        del held
        return
    # localised into a folder, changed there, and the folder zipped as it is (re-packaging
    # it with CreateNewUsdzPackage localises it again, and that breaks: a localised layer in
    # a subfolder names its dependencies by package-root paths, which only resolve inside a
    # package; the rest of a layered stage was left out, the package held no prim)
    with tempfile.TemporaryDirectory(prefix="usdies-package-") as folder:
        done = UsdUtils.LocalizeAsset(Sdf.AssetPath(source), folder, False) if profiles \
            else UsdUtils.LocalizeAsset(Sdf.AssetPath(source), folder, False, keep)
        if not done:
            raise UsdiesError(f"{stage_path}: cannot gather the stage's dependencies")
        root_name = os.path.basename(source)
        if profiles:
            _write_inlined(folder, inlined)
        else:
            root = Sdf.Layer.FindOrOpen(os.path.join(folder, root_name))
            if root is None:
                raise UsdiesError(f"{stage_path}: the localised root layer is missing")
            data = dict(root.customLayerData)
            data[PACKAGE_KEY] = "baked"
            root.customLayerData = data
            if not root.Save():
                raise UsdiesError(f"{stage_path}: cannot write the localised root layer")
        with temporary_beside(output, ".usdz") as tmp:
            _zip_folder(folder, root_name, tmp, f"{stage_path}: cannot package the stage into "
                                                f"{output}")
            mark_utf8_names(tmp)
            publish(tmp, output)
    del held


def _zip_folder(folder: str, root_name: str, usdz: str, failure: str) -> None:
    """Write the files of `folder` into the new package `usdz` under their paths there, the
    root layer `root_name` first (a usdz's first file is its root layer), the others in
    sorted order (the same package from the same folder), by Sdf.ZipFileWriter (aligned as
    usdz requires: what CreateNewUsdzPackage writes its localised files with)."""
    from pxr import Sdf

    names = sorted(os.path.relpath(os.path.join(top, f), folder).replace(os.sep, "/")
                   for top, _dirs, files in os.walk(folder) for f in files)
    writer = Sdf.ZipFileWriter.CreateNew(usdz)
    for name in [root_name, *(n for n in names if n != root_name)]:
        if not writer.AddFile(os.path.join(folder, name), name):
            writer.Discard()
            raise UsdiesError(f"{failure}: cannot add {name}")
    if not writer.Save():
        raise UsdiesError(failure)


def _inlined_tilts(paths: list[str]) -> dict[str, bytes]:
    """For each IES profile among `paths` (files on disk) that names a tilt file found beside
    it (``TILT=<file>``): its SHA-256 -> its bytes with the tilt data inlined
    (:func:`usdies.formats.ies.inline_tilt`). UsdUtils packages only what asset paths name, so
    a tilt file would be left behind, and a profile read from inside a package has no folder
    to look one up in: the re-processed package would light without the tilt."""
    out: dict[str, bytes] = {}
    for path in paths:
        if format_for_path(path) != "ies" or not os.path.isfile(path):
            continue
        new = inline_tilt(path)
        if new is not None:
            with open(path, "rb") as fh:
                out[hashlib.sha256(fh.read()).hexdigest()] = new
    return out


def _write_inlined(folder: str, inlined: dict[str, bytes]) -> None:
    """Replace, in the localised `folder`, each profile copy whose SHA-256 is a key of
    `inlined` with its inlined bytes (the copies are UsdUtils' own, never the stage's)."""
    for top, _dirs, files in os.walk(folder):
        for name in files:
            if not name.lower().endswith(PROFILE_SUFFIXES):
                continue
            path = os.path.join(top, name)
            with open(path, "rb") as fh:
                new = inlined.get(hashlib.sha256(fh.read()).hexdigest())
            if new is not None:
                with open(path, "wb") as fh:
                    fh.write(new)


_EOCD = struct.Struct("<4s4H2LH")       # end of central directory record (22 bytes)
_CENTRAL = struct.Struct("<4s6H3L5H2L")  # central directory file header (46 bytes)
_UTF8_FLAG = 1 << 11
"""General purpose bit 11 (APPNOTE 4.4.4): the entry's name is UTF-8."""


def mark_utf8_names(path: str) -> int:
    """Set the UTF-8 flag of the entries of the zip at `path` whose names are UTF-8 but not
    ASCII, in their local and central headers, in place; the number of entries marked.

    USD writes a usdz's file names as UTF-8 without the flag (OpenUSD issue 3774), so any
    other zip reader takes "plan 010 éclairage.usda" for code page 437: an archive tool
    shows, and extracts, names the layers' asset paths no longer match. USD reads the names'
    bytes as they are, flag or not. Only the two flag bytes of an entry change (no offset,
    size or checksum); a zip that is not as USD writes it (no end record where expected, a
    comment, Zip64) is left as it is."""
    with open(path, "r+b") as f:
        f.seek(0, os.SEEK_END)
        size = f.tell()
        if size < _EOCD.size:
            return 0
        f.seek(size - _EOCD.size)
        sig, _disk, _cd_disk, _here, entries, cd_size, cd_offset, comment = \
            _EOCD.unpack(f.read(_EOCD.size))
        if sig != b"PK\x05\x06" or comment or cd_offset + cd_size > size - _EOCD.size:
            return 0
        f.seek(cd_offset)
        central = f.read(cd_size)
        marks: list[tuple[int, int, int]] = []   # (central flag offset, local offset, flags)
        at = 0
        for _ in range(entries):
            if at + _CENTRAL.size > len(central):
                return 0
            fields = _CENTRAL.unpack_from(central, at)
            if fields[0] != b"PK\x01\x02":
                return 0
            flags, name_len, extra_len, note_len, local = \
                fields[3], fields[10], fields[11], fields[12], fields[16]
            name = central[at + _CENTRAL.size:at + _CENTRAL.size + name_len]
            if not name.isascii() and not flags & _UTF8_FLAG:
                try:
                    name.decode("utf-8")
                except UnicodeDecodeError:
                    pass   # some other encoding: not ours to name
                else:
                    marks.append((cd_offset + at + 8, local, flags | _UTF8_FLAG))
            at += _CENTRAL.size + name_len + extra_len + note_len
        for _, local, _ in marks:
            f.seek(local)
            if f.read(4) != b"PK\x03\x04":
                return 0   # (checked before anything is written: nothing changed yet)
        for central_flags, local, flags in marks:
            f.seek(local + 6)   # local file header: signature, version needed, then flags
            f.write(struct.pack("<H", flags))
            f.seek(central_flags)
            f.write(struct.pack("<H", flags))
    return len(marks)


def is_baked_package(stage: Any) -> bool:
    """True for a stage opened from a package that carries the baked results only."""
    return bool(stage.GetRootLayer().customLayerData.get(PACKAGE_KEY) == "baked")
