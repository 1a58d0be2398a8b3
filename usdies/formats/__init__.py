"""The format registry: one module per file format, chosen by suffix, else by content.

Each format registers, once, its name, the suffixes it claims, a content sniffer, a reader and a
writer; everything else that needs the list of formats (the command line's ``--format`` choices,
the benchmarks, the stage processor's choice of reader) derives it from :data:`FORMATS` through
:func:`format_names`, :func:`format_for_path` and :func:`write_profile`. Add a format by writing
a module with a ``read_*``, a ``sniff_*`` and a ``write_*`` function and adding a
:class:`Format` here.

A file whose content clearly is another registered format than its suffix says (a EULUMDAT
file named ``.ies``, as real libraries hold) is read as what it is, with a WARNING diagnostic
``format-mismatch`` on line 1; strict mode raises :class:`~usdies.ParseError` instead. When the
content does not read as that other format either, the suffix decides, as for any file.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
from collections.abc import Callable
from dataclasses import dataclass

from ..errors import FormatError, ParseError
from ..profile import PhotometricProfile, Severity
from .eulumdat import read_eulumdat, sniff_eulumdat, write_ldt
from .ies import read_ies, sniff_ies, write_ies
from .report import Reporter
from .source import Source, SourceLike, load_source

__all__ = [
    "FORMATS",
    "Format",
    "detect_format",
    "format_for_path",
    "format_names",
    "read_profile",
    "write_ies",
    "write_ldt",
    "write_profile",
]

_SNIFF_BYTES = 4096
"""How much of the start of a file the sniffers look at, bytes."""


@dataclass(frozen=True)
class Format:
    """A photometric file format that usdies reads and writes."""

    name: str
    """Short name, as given to ``read_profile(format=...)`` and ``usdies inspect --format``;
    also the :attr:`PhotometricProfile.format` of what its reader returns."""
    title: str
    """Short human-readable name, for messages (``"IES LM-63"``, ``"EULUMDAT"``)."""
    description: str
    """Human-readable name of the format with the versions read."""
    suffixes: tuple[str, ...]
    """File name endings (lower case, with the dot) that select this format."""
    sniff: Callable[[bytes], bool]
    """True when the first bytes of a file (up to 4096) look like this format."""
    read: Callable[..., PhotometricProfile]
    """Reader: ``read(source: Source, *, strict: bool) -> PhotometricProfile``."""
    write: Callable[[PhotometricProfile, str | os.PathLike[str]], None]
    """Writer: ``write(profile, path)``, atomically; raises :class:`~usdies.WriteError` for a
    profile the format cannot hold."""


FORMATS: dict[str, Format] = {
    "ies": Format("ies", "IES LM-63", "IES LM-63 (1986, 1991, 1995, 2002, 2019)", (".ies",),
                  sniff_ies, read_ies, write_ies),
    "eulumdat": Format("eulumdat", "EULUMDAT", "EULUMDAT", (".ldt", ".eul"), sniff_eulumdat,
                       read_eulumdat, write_ldt),
}
"""Every format usdies reads and writes, by name, in the order formats are sniffed."""


def format_names() -> tuple[str, ...]:
    """The names of the registered formats (``("ies", "eulumdat")``), in registry order."""
    return tuple(FORMATS)


def _by_suffix(path: str | os.PathLike[str]) -> Format | None:
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    for fmt in FORMATS.values():
        if suffix in fmt.suffixes:
            return fmt
    return None


def format_for_path(path: str | os.PathLike[str]) -> str | None:
    """The name of the registered format that a file name's suffix claims (case-insensitive:
    ``"a.IES"`` is ``"ies"``, ``"b.ldt"`` and ``"c.eul"`` are ``"eulumdat"``), or None when no
    format claims it. Only the name is looked at, never the content; for a file inside a
    package (``pkg.usdz[inner.ies]``) pass the inner name."""
    fmt = _by_suffix(path)
    return None if fmt is None else fmt.name


def _supported() -> str:
    return "; ".join(f"{f.name} ({f.description}: {', '.join(f.suffixes)})"
                     for f in FORMATS.values())


def _head(src: Source) -> bytes:
    """The first bytes of a source as the sniffers expect them (UTF-16 re-encoded as UTF-8)."""
    head = src.data[:_SNIFF_BYTES]
    if head[:2] in (b"\xff\xfe", b"\xfe\xff"):
        with contextlib.suppress(UnicodeDecodeError):
            head = head.decode("utf-16").encode("utf-8")
    return head


def _sniff(src: Source) -> Format | None:
    head = _head(src)
    for fmt in FORMATS.values():
        if fmt.sniff(head):
            return fmt
    return None


def detect_format(src: Source) -> Format:
    """The format of a source: the one its suffix claims, else the first whose sniffer
    recognises its content (this ignores a content that disagrees with the suffix; see
    :func:`read_profile` for that)."""
    if src.path is not None:
        fmt = _by_suffix(src.path)
        if fmt is not None:
            return fmt
    fmt = _sniff(src)
    if fmt is None:
        raise FormatError(f"cannot tell the format of the data; supported formats: "
                          f"{_supported()}", src.path)
    return fmt


def _misnamed(src: Source, named: Format) -> Format | None:
    """The format a file's content clearly is when its suffix claims `named`: the single
    other registered format whose sniffer recognises it while `named`'s does not; else None
    (the content is `named`, or unrecognisable, or ambiguous: the suffix then decides)."""
    head = _head(src)
    if named.sniff(head):
        return None
    others = [f for f in FORMATS.values() if f is not named and f.sniff(head)]
    return others[0] if len(others) == 1 else None


def read_profile(source: SourceLike, *, format: str | None = None,
                 strict: bool = False) -> PhotometricProfile:
    """Read a photometric file (IES LM-63 or EULUMDAT) into a :class:`PhotometricProfile`.

    Args:
        source: a path, the file's bytes, or a binary file object.
        format: a name of :func:`format_names` (``"ies"`` or ``"eulumdat"``): read as that
            format, whatever the name or content. By default the format the file's suffix
            claims (see :func:`format_for_path`), else the one its content looks like. When
            the suffix claims one format and the content clearly is another (a EULUMDAT file
            named ``.ies``: it sniffs as EULUMDAT, not as IES, and reads as EULUMDAT), the
            content wins, with a WARNING diagnostic ``format-mismatch`` on line 1.
        strict: raise :class:`~usdies.ParseError` on the first deviation from the format
            instead of recording it as a diagnostic (a suffix that the content contradicts
            is one).

    Raises:
        FormatError: the format is unknown or cannot be determined.
        ParseError: the file cannot be read as that format (names the line and column).
        UsdiesError: the file cannot be read at all (missing, a directory, too large...).
    """
    if format is not None and format.lower() not in FORMATS:
        raise FormatError(f"unknown format {format!r}; supported formats: {_supported()}",
                          source if isinstance(source, (str, os.PathLike)) else None)
    src = load_source(source)
    if format is not None:
        return FORMATS[format.lower()].read(src, strict=strict)
    named = _by_suffix(src.path) if src.path is not None else None
    if named is None:
        return detect_format(src).read(src, strict=strict)
    actual = _misnamed(src, named)
    if actual is None:
        return named.read(src, strict=strict)
    return _read_misnamed(src, named, actual, strict)


def _read_misnamed(src: Source, named: Format, actual: Format,
                   strict: bool) -> PhotometricProfile:
    """Read a file whose suffix claims `named` but whose content sniffs as `actual`.

    As `actual` when it reads so, with a ``format-mismatch`` WARNING on line 1 (in strict mode
    that is a ParseError on line 1). When it does not (a broken file can fool a sniffer), as
    `named`, the format its name claims: its result, or its error with a word about
    `actual`."""
    suffix = os.path.splitext(src.path or "")[1]
    try:
        profile = actual.read(src, strict=False)
    except ParseError as wrong:
        try:
            return named.read(src, strict=strict)
        except ParseError as exc:
            where = f"line {wrong.line}: " if wrong.line is not None else ""
            raise type(exc)(f"{exc.message} (the content looked like {actual.title}, but "
                            f"does not read as {actual.title} either: {where}"
                            f"{wrong.message})", path=exc.path, line=exc.line,
                            column=exc.column, code=exc.code) from exc
    rep = Reporter(b"", src.path, strict)
    rep.note("format-mismatch", Severity.WARNING,  # raises in strict mode
             f"named {suffix} but the content is {actual.title}; read as {actual.title}",
             line=1)
    return dataclasses.replace(profile, diagnostics=(*rep.diagnostics, *profile.diagnostics))


def write_profile(profile: PhotometricProfile, path: str | os.PathLike[str],
                  format: str | None = None) -> None:
    """Write `profile` to `path` in `format` (a name of :func:`format_names`), by default the
    format that `path`'s suffix claims (``.ies`` IES LM-63-2019, ``.ldt``/``.eul`` EULUMDAT),
    with that format's writer (:func:`write_ies`, :func:`write_ldt`), atomically.

    Raises:
        FormatError: `format` is unknown, or it is None and no format claims the suffix.
        WriteError: the format cannot hold the profile (e.g. type B photometry as EULUMDAT).
    """
    if format is not None:
        fmt = FORMATS.get(format.lower())
        if fmt is None:
            raise FormatError(f"unknown format {format!r}; supported formats: {_supported()}",
                              path)
    else:
        found = _by_suffix(path)
        if found is None:
            raise FormatError(f"no format claims the suffix "
                              f"{os.path.splitext(os.fspath(path))[1] or '(none)'!r}; name the "
                              f"file with one of the supported formats' suffixes or pass "
                              f"format=: {_supported()}", path)
        fmt = found
    fmt.write(profile, path)
