"""Asset access: profiles read through Ar, the folders they may come from, asset paths.

Every profile the processor, the validators or the renderer reads comes through
:func:`read_asset` (Ar, so a profile inside a ``.usdz`` package works), checked against the
allowed roots of :func:`allowed_roots` and the reader's size limit first.
"""

from __future__ import annotations

import hashlib
import os
import re
import stat
from typing import Any

from .._zip import member
from ..errors import UsdiesError
from ..formats import format_for_path, read_profile
from ..profile import PhotometricProfile

__all__ = ["CONFIG_FILE", "CONFIG_VARIABLE", "HOW_TO_ALLOW", "ROOTS_VARIABLE", "allowed_roots",
           "configured_roots", "parse_profile", "profile_format", "profile_sha256", "read_asset",
           "relative_asset", "split_package", "tilt_companion", "tilt_file_name",
           "unresolved_hint"]

_PACKAGE_RE = re.compile(r"^(?P<outer>.+?)\[(?P<inner>.+)\]$")


_DRIVE = re.compile(r"^[A-Za-z]:[\\/]")


def unresolved_hint(authored: str) -> str:
    """What to add to "<path> does not resolve" when the authored path looks written on
    Windows (a stage from a Windows workstation read on a Linux farm): "" otherwise. USD takes
    a backslash for part of a file name outside Windows, and a drive letter for nothing."""
    if os.sep == "\\" or not ("\\" in authored or _DRIVE.match(authored)):
        return ""
    if _DRIVE.match(authored):
        return ("; it is a Windows drive path, no folder here: name the file relative to "
                "the layer, or by a path of this system")
    return (f"; it holds backslashes, which USD takes for part of the name outside Windows: "
            f"author {authored.replace(chr(92), '/')!r}")


def split_package(path: str) -> tuple[str, str | None]:
    """``pkg.usdz[inner/file.ies]`` -> (``pkg.usdz``, ``inner/file.ies``); a plain path ->
    (path, None)."""
    m = _PACKAGE_RE.match(path)
    return (m.group("outer"), m.group("inner")) if m else (path, None)


def profile_format(path: str) -> str | None:
    """The registered format a profile's path names by its suffix (the part inside a package
    for a packaged file), or None (the reader then decides by content)."""
    outer, inner = split_package(path)
    return format_for_path(inner or outer)


def parse_profile(data: bytes, resolved: str) -> PhotometricProfile:
    """Parse the bytes :func:`read_asset` returned for `resolved` into a profile.

    A file on disk is read under its own name (its suffix chooses the reader, the content
    decides when they disagree, and ``TILT=<file>`` resolves beside it, never outside); a
    file inside a package by the suffix of its name there, without any lookup on disk. The
    profile's ``source_path`` is `resolved` either way.
    """
    import io
    from dataclasses import replace

    source = io.BytesIO(data)
    if split_package(resolved)[1] is None:
        source.name = resolved
        profile = read_profile(source)
    else:
        profile = read_profile(source, format=profile_format(resolved))
    return profile if profile.source_path is not None else replace(profile,
                                                                   source_path=resolved)


_TILT_LINE = re.compile(rb"^[ \t]*TILT[ \t]*=([^\r\n]*)", re.IGNORECASE | re.MULTILINE)


def tilt_file_name(data: bytes, resolved: str) -> str | None:
    """The name a profile read from `resolved` gives by ``TILT=<file>``, when
    :func:`parse_profile` looks such a file up (a file on disk, not inside a package), else
    None (TILT=NONE or INCLUDE, no TILT line). The TILT line is the first line of the
    normalised bytes that starts with ``TILT=``, as the IES reader finds it (a file whose
    reader stops before it, at numeric data, only costs a key that names a companion it does
    not use)."""
    from ..formats.source import Source
    from ..formats.text import decode_line, normalise

    if split_package(resolved)[1] is not None or _is_uri(resolved):
        return None
    try:
        text = normalise(Source(data, resolved), resolved, False)[0]
    except UsdiesError:   # (not UTF-16 after all: the reader refuses it)
        return None
    m = _TILT_LINE.search(text)
    if m is None:
        return None
    name = decode_line(m.group(1).strip()).strip()
    return None if name.upper() in ("NONE", "INCLUDE") else name


def tilt_companion(data: bytes, resolved: str) -> bytes | None:
    """The bytes of the TILT=<file> companion that :func:`parse_profile` reads for the
    profile `data` read from `resolved`, or None when it reads none (no
    :func:`tilt_file_name`, a companion not found beside it or not a regular file there: the
    reader then ignores the tilt). Looked up as the IES reader looks it up
    (:func:`usdies.formats.ies.tilt_file` beside the file, then read only if the file opened
    lies there).

    Raises:
        UsdiesError: the companion changed as it was looked up (a symlink swapped over it:
            Python 3.11's realpath then raises EINVAL)."""
    from ..formats.ies import tilt_file
    from ..formats.source import read_beside

    name = tilt_file_name(data, resolved)
    if name is None:
        return None
    folder = os.path.dirname(os.path.abspath(resolved))
    try:
        path = tilt_file(folder, name)[0]
    except OSError as exc:
        raise UsdiesError(f"{resolved}: its TILT file {name} changed while it was looked up "
                          f"in {folder} ({exc.strerror or exc}); try again once it is "
                          "done") from None
    return None if path is None else read_beside(path, folder)


def profile_sha256(data: bytes, resolved: str) -> str:
    """The key of what a profile read from `resolved` reads to: the hex sha256 of its bytes,
    and of its TILT=<file> companion's when it reads one (:func:`tilt_companion`), so that
    two equal files beside different tilt files, or a tilt file edited alone, key different
    textures, renderer files and inputs hashes. A profile without a companion keys by its
    bytes alone, as before."""
    sha = hashlib.sha256(data).hexdigest()
    companion = tilt_companion(data, resolved)
    if companion is None:
        return sha
    return hashlib.sha256(f"{sha}|tilt|{hashlib.sha256(companion).hexdigest()}".encode()) \
        .hexdigest()


def read_asset(resolved: str, roots: tuple[str, ...] | None = None) -> bytes:
    """The bytes of a resolved asset: a file on disk, or a file inside a .usdz package.

    A path on disk is checked against `roots` (when given) before anything opens it, then
    opened once, and what was opened is checked: it must be a regular file (a directory, a
    FIFO, a device or a symlink loop is an error, and nothing blocks) no larger than the
    reader's limit, and with `roots` the file the descriptor holds must itself lie inside one
    of them (a symlink swapped in between the check and the open reads nothing outside).
    The bytes come from that descriptor; a package's inner file is read from the package
    through the same descriptor. Other assets (a URI) are read through Ar.

    Raises:
        UsdiesError: naming the file and what is wrong; a file outside the roots is only
            said to be outside (not what or how large it is).
    """
    from ..formats.limits import MAX_FILE_BYTES
    from ..formats.source import opened_path

    on_disk, inner = split_package(resolved)
    if _is_uri(on_disk):
        return _read_through_ar(resolved, MAX_FILE_BYTES)
    check_roots(resolved, roots)
    try:
        fd = os.open(on_disk, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)
                     | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0))
    except OSError as exc:
        if os.path.isdir(on_disk):
            raise UsdiesError(f"{on_disk}: is a directory, expected a photometric file") \
                from None
        raise UsdiesError(f"{on_disk}: cannot be read ({exc.strerror or exc})") from None
    try:
        st = os.fstat(fd)
        if roots is not None and not _inside(opened_path(fd, on_disk, st), roots):
            raise UsdiesError(f"{on_disk}: is outside the folders profiles may be read from "
                              f"({', '.join(roots)}); {HOW_TO_ALLOW}")
        if stat.S_ISDIR(st.st_mode):
            raise UsdiesError(f"{on_disk}: is a directory, expected a photometric file")
        if not stat.S_ISREG(st.st_mode):
            raise UsdiesError(f"{on_disk}: is not a regular file (a FIFO, socket or device)")
        if inner is None:
            if st.st_size > MAX_FILE_BYTES:
                raise UsdiesError(f"{on_disk}: is {st.st_size} bytes, larger than the limit "
                                  f"of {MAX_FILE_BYTES // (1024 * 1024)} MiB")
            return _read_fd(fd, on_disk, MAX_FILE_BYTES)
        return _read_packaged(fd, on_disk, inner, resolved, MAX_FILE_BYTES)
    finally:
        os.close(fd)


def check_roots(resolved: str, roots: tuple[str, ...] | None) -> None:
    """Raise unless the file on disk of a resolved asset (the package for a file inside one)
    lies inside one of `roots` (symlinks resolved); None allows any, and so does a URI (read
    through Ar, as :func:`read_asset` reads it).

    Raises:
        UsdiesError: the file is outside, said to be only that (not what or how large)."""
    on_disk = split_package(resolved)[0]
    if roots is not None and not _is_uri(on_disk) and not _inside(on_disk, roots):
        raise UsdiesError(f"{on_disk}: is outside the folders profiles may be read from "
                          f"({', '.join(roots)}); {HOW_TO_ALLOW}")


def _read_fd(fd: int, path: str, limit: int) -> bytes:
    chunks: list[bytes] = []
    total = 0
    while True:
        try:
            block = os.read(fd, 1 << 20)
        except OSError as exc:
            raise UsdiesError(f"{path}: cannot be read ({exc.strerror or exc})") from None
        if not block:
            return b"".join(chunks)
        total += len(block)
        if total > limit:
            raise UsdiesError(f"{path}: is larger than the limit of "
                              f"{limit // (1024 * 1024)} MiB")
        chunks.append(block)


def _read_packaged(fd: int, package: str, inner: str, resolved: str, limit: int) -> bytes:
    """A file inside a .usdz (a zip archive of stored files), read through `fd`."""
    import zipfile

    if "[" in inner:   # a package inside a package: Ar knows how
        return _read_through_ar(resolved, limit)
    try:
        with os.fdopen(os.dup(fd), "rb") as f, zipfile.ZipFile(f) as archive:
            info = member(archive, inner)
            if info is None:
                raise UsdiesError(f"{resolved}: {package} holds no file {inner}")
            if info.file_size > limit:
                raise UsdiesError(f"{resolved}: is {info.file_size} bytes, larger than the "
                                  f"limit of {limit // (1024 * 1024)} MiB")
            return archive.read(info)
    except (zipfile.BadZipFile, OSError, ValueError) as exc:
        raise UsdiesError(f"{package}: cannot be read as a package ({exc})") from None


def _read_through_ar(resolved: str, limit: int) -> bytes:
    from pxr import Ar

    asset = Ar.GetResolver().OpenAsset(Ar.ResolvedPath(resolved))
    if asset is None:
        raise UsdiesError(f"{resolved}: cannot be opened")
    size = asset.GetSize()
    if size > limit:
        raise UsdiesError(f"{resolved}: is {size} bytes, larger than the limit")
    buffer = asset.GetBuffer()  # None for an empty asset
    return bytes(buffer) if buffer is not None else b""


def _is_uri(path: str) -> bool:
    return re.match(r"^[A-Za-z][A-Za-z0-9+.-]+:", path) is not None and not os.path.exists(path)


def _inside(path: str, roots: tuple[str, ...]) -> bool:
    """Whether the real path of `path` lies in one of `roots` (real paths).

    Raises:
        UsdiesError: `path` kept changing as it was resolved (see
            :func:`usdies.formats.source.real_path`)."""
    from ..formats.source import real_path

    real = real_path(path)
    return any(os.path.commonpath([real, r]) == r for r in roots)


ROOTS_VARIABLE = "USDIES_ALLOWED_ROOTS"
"""Environment variable: folders profiles may be read from, separated by os.pathsep."""
CONFIG_VARIABLE = "USDIES_CONFIG"
"""Environment variable: the configuration file to read (default: CONFIG_FILE)."""
CONFIG_FILE = os.path.join("~", ".config", "usdies", "config.toml")
"""The studio-wide configuration file; ``[roots] allow = ["/studio/lib", ...]``."""
HOW_TO_ALLOW = (f"allow its folder with --allow-root DIR, {ROOTS_VARIABLE} or roots.allow in "
                f"{CONFIG_FILE} (or the file {CONFIG_VARIABLE} names)")
"""What an error about a profile outside the allowed folders tells the user to do."""


def configured_roots() -> tuple[str, ...]:
    """The folders a studio allows once for every run: those of :data:`ROOTS_VARIABLE`, of
    ``roots.allow`` in the configuration file, and Ar's default search path
    (``PXR_AR_DEFAULT_SEARCH_PATH``: a profile found through it is found by USD's own
    resolver, so it is allowed by default).

    Raises:
        UsdiesError: the configuration file exists but cannot be read as TOML with a list of
            folder names in ``roots.allow``.
    """
    roots = [r for r in os.environ.get(ROOTS_VARIABLE, "").split(os.pathsep) if r]
    roots += [r for r in os.environ.get("PXR_AR_DEFAULT_SEARCH_PATH", "").split(os.pathsep)
              if r]
    path = os.path.expanduser(os.environ.get(CONFIG_VARIABLE) or CONFIG_FILE)
    if os.path.isfile(path):
        try:
            import tomllib  # type: ignore[import-not-found, unused-ignore]  # (3.11+)
        except ImportError:  # Python 3.10
            raise UsdiesError(f"{path}: reading the configuration needs Python 3.11 "
                              "(tomllib)") from None
        try:
            with open(path, encoding="utf-8-sig") as f:   # (a byte-order mark: Notepad's)
                doc = tomllib.loads(f.read())
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise UsdiesError(f"{path}: cannot be read as TOML: {exc}") from None
        allow = doc.get("roots", {}).get("allow", [])
        if not (isinstance(allow, list) and all(isinstance(a, str) for a in allow)):
            raise UsdiesError(f"{path}: roots.allow must be a list of folder names, not "
                              f"{allow!r}")
        base = os.path.dirname(path)
        roots += [os.path.join(base, os.path.expanduser(a)) for a in allow]
    return tuple(roots)


def allowed_roots(stage: Any, extra: tuple[str, ...] = ()) -> tuple[str, ...]:
    """Folders profiles may be read from: those of every layer the stage uses (so a profile
    beside the stage or beside a referenced asset is fine), the studio's configured roots
    (:func:`configured_roots`), plus `extra`; all with symlinks resolved."""
    roots = set()
    for layer in stage.GetUsedLayers():
        real = layer.realPath
        if real:
            roots.add(os.path.realpath(os.path.dirname(split_package(real)[0])))
    roots.update(os.path.realpath(r) for r in (*configured_roots(), *extra))
    return tuple(sorted(roots))


def relative_asset(target: str, folder: str) -> str:
    """An asset path to `target` relative to `folder` ('./' or '../' anchored), keeping the
    package-relative part of a path into a .usdz."""
    outer, inner = split_package(target)
    rel = os.path.relpath(outer, folder).replace(os.sep, "/")
    if not rel.startswith("../"):
        rel = "./" + rel
    return f"{rel}[{inner}]" if inner else rel
