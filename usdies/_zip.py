"""Zip archives (a usdz package, and later a GLDF container), where their file names meet
USD: USD writes a package's names as UTF-8 without the flag that says so (OpenUSD issue
3774), so other zip readers, Python's zipfile among them, decode such a name as code page 437.
:func:`member` finds an entry by its name's bytes, as USD does; :func:`mark_utf8_names` sets
the flag on a package usdies wrote, so that archive tools show and extract the names the
layers' asset paths hold. Standard library only.
"""

from __future__ import annotations

import os
import struct
from typing import Any

__all__ = ["UTF8_FLAG", "mark_utf8_names", "member"]

_EOCD = struct.Struct("<4s4H2LH")       # end of central directory record (22 bytes)
_CENTRAL = struct.Struct("<4s6H3L5H2L")  # central directory file header (46 bytes)
UTF8_FLAG = 1 << 11
"""General purpose bit 11 (APPNOTE 4.4.4): the entry's name is UTF-8."""


def member(archive: Any, inner: str) -> Any:
    """The entry of a zip `archive` named `inner` as USD finds it: by the name's UTF-8 bytes.
    USD writes names as UTF-8 without the zip flag that says so (OpenUSD issue 3774), and
    zipfile decodes such a name as code page 437: "1/Lumière.ies" is then listed as
    "1/LumiÞre.ies". None when no entry has that name."""
    try:
        return archive.getinfo(inner)
    except KeyError:
        pass
    want = inner.encode("utf-8", "surrogateescape")
    for info in archive.infolist():
        raw = info.orig_filename.encode("utf-8" if info.flag_bits & UTF8_FLAG else "cp437")
        if raw == want:
            return info
    return None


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
            if not name.isascii() and not flags & UTF8_FLAG:
                try:
                    name.decode("utf-8")
                except UnicodeDecodeError:
                    pass   # some other encoding: not ours to name
                else:
                    marks.append((cd_offset + at + 8, local, flags | UTF8_FLAG))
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
