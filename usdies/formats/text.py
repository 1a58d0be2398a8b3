"""From a file's bytes to the text readers work on.

:func:`normalise` gives bytes whose lines end in LF or CRLF (no BOM, UTF-16 re-encoded as
UTF-8, cut at a ctrl-Z marker, NUL padding dropped), with a diagnostic for each change;
header lines are then decoded one by one (:func:`decode_line`: UTF-8, else cp1252), while
numeric data is tokenised straight from the bytes (:mod:`.tokens`), so that positions stay
byte offsets.
"""

from __future__ import annotations

import numpy as np

from ..profile import Diagnostic, Severity
from .report import Reporter
from .source import Source

__all__ = ["decode_line", "empty_message", "normalise"]

_BLOCK = 1 << 20
"""Bytes looked at per numpy call when looking for a lone CR in a large file."""


def normalise(src: Source, rep_path: str | None, strict: bool) -> tuple[bytes, list[Diagnostic]]:
    """Bytes with LF (or CRLF) line endings, no BOM, no NUL padding, cut at a ctrl-Z marker.

    UTF-16 files (with a byte-order mark) are re-encoded as UTF-8 first. Returns the bytes and
    the INFO/WARNING diagnostics about what was changed (strict mode raises on the warnings).
    """
    data = src.data
    if b"\x1a" not in data and b"\x00" not in data and data[:3] != b"\xef\xbb\xbf" \
            and data[:2] not in (b"\xff\xfe", b"\xfe\xff"):
        # the common case: nothing to say (a UTF-16 file has NUL bytes)
        return (_line_ends(data) if b"\r" in data else data), []
    rep = Reporter(b"", rep_path, strict)
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        try:
            data = data.decode("utf-16").encode("utf-8")
        except UnicodeDecodeError:
            rep.fail("file starts with a UTF-16 byte-order mark but is not valid UTF-16",
                     line=1, code="bad-encoding")
        rep.note("utf16", Severity.WARNING, "file is UTF-16 encoded; read as text", line=1)
    elif data[:3] == b"\xef\xbb\xbf":
        data = data[3:]
        rep.note("bom", Severity.INFO, "UTF-8 byte-order mark skipped", line=1)
    if b"\x1a" in data:
        cut = data.index(b"\x1a")
        line = data.count(b"\n", 0, cut) + 1
        if data[cut + 1:].strip(b"\x00\x1a\r\n\t "):
            rep.note("ctrl-z", Severity.WARNING,
                     "ctrl-Z end-of-file marker followed by more data; the rest is ignored",
                     line=line)
        else:
            rep.note("ctrl-z", Severity.INFO, "ctrl-Z end-of-file marker", line=line)
        data = data[:cut]
    if b"\x00" in data:
        stripped = data.rstrip(b"\x00")
        if b"\x00" in stripped:
            line = stripped.count(b"\n", 0, stripped.index(b"\x00")) + 1
            rep.note("nul-bytes", Severity.WARNING, "NUL bytes inside the file are ignored",
                     line=line)
            stripped = stripped.replace(b"\x00", b"")
        else:
            rep.note("nul-bytes", Severity.WARNING, "NUL padding at the end of the file ignored",
                     line=stripped.count(b"\n") + 1)
        data = stripped
    if b"\r" in data:
        data = _line_ends(data)
    return data, rep.diagnostics


def _line_ends(data: bytes) -> bytes:
    """`data`, which holds a CR, with LF or CRLF line ends only."""
    if not _lone_cr(data):
        return data  # CRLF: left as it is, no copy; lines end in "\r", which every reader strips
    if b"\r\n" not in data:
        return data.replace(b"\r", b"\n")       # CR only (old Mac): same length
    return data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")   # mixed


def _lone_cr(data: bytes) -> bool:
    """True when `data` holds a CR that no LF follows. On the bytes as numbers, a block at a
    time: counting CRLF pairs and CRs took 60 microseconds for a file of 32 KB, this 7."""
    if len(data) < 4096:
        return data.count(b"\r\n") != data.count(b"\r")
    view = np.frombuffer(data, dtype=np.uint8)
    for lo in range(0, view.size, _BLOCK):
        block = view[lo:lo + _BLOCK + 1]  # one byte more: what follows the block's last
        cr = block[:-1] == 13
        if (cr & (block[1:] != 10)).any():
            return True
    return bool(view[-1] == 13)


def empty_message(src: Source, expected: str) -> str:
    """What to say about a file with no text: empty, blank, or a placeholder of NUL bytes."""
    if not src.data:
        return f"file is empty, expected {expected}"
    if not src.data.strip(b"\x00"):
        return f"file holds only {len(src.data)} NUL byte(s) (a placeholder), expected {expected}"
    return f"file holds no text, expected {expected}"


def decode_line(raw: bytes) -> str:
    """Decode one header line: UTF-8 if it is valid, else cp1252 (Latin-1 for its gaps)."""
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        pass
    try:
        return raw.decode("cp1252")
    except UnicodeDecodeError:
        return raw.decode("latin-1")

