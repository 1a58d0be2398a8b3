"""The format registry: every format usdies reads, by name, chosen by suffix, else by content.

A format is a :class:`Format` (its name, the suffixes it claims, a content sniffer, a reader
and, optionally, a writer) that its module registers when it is imported:
``register_format(Format(...))``. usdies' own, IES LM-63 and EULUMDAT, are imported by
:mod:`usdies.formats`; a studio's package adds its own without editing usdies, through an
entry point of the group ``usdies.formats`` naming the module (or a :class:`Format`, or a
function returning formats), loaded on the first lookup of a format
(docs/adding-a-format.md walks through one). A plugin that cannot be loaded is left out with
a :class:`~usdies.errors.FormatPluginWarning` naming it, and every other format still reads;
a plugin's reader or writer that raises anything but a :class:`~usdies.UsdiesError` raises a
:class:`~usdies.errors.FormatPluginError` naming it, and a sniffer that raises is taken as
not recognising the file.

Everything else that needs the list of formats (the command line's ``--format`` choices, the
package writer's suffixes, the benchmarks) derives it from :data:`FORMATS` through
:func:`format_names`, :func:`format_for_path`, :func:`read_profile` and :func:`write_profile`.

A file whose content clearly is another registered format than its suffix says (a EULUMDAT
file named ``.ies``, as real libraries hold) is read as what it is, with a WARNING diagnostic
``format-mismatch`` on line 1; strict mode raises :class:`~usdies.ParseError` instead. When the
content does not read as that other format either, the suffix decides, as for any file.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import threading
import types
import warnings
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, NoReturn

from ..errors import FormatError, FormatPluginError, FormatPluginWarning, ParseError, UsdiesError
from ..profile import PhotometricProfile, Severity
from .report import Reporter
from .source import Source, SourceLike, load_source

__all__ = [
    "ENTRY_POINT_GROUP",
    "FORMATS",
    "Format",
    "detect_format",
    "format_for_path",
    "format_names",
    "get_format",
    "read_profile",
    "register_format",
    "unregister_format",
    "write_profile",
]

ENTRY_POINT_GROUP = "usdies.formats"
"""The entry-point group whose entry points name format plugins (modules that register
formats when imported, :class:`Format` objects, or functions returning formats)."""
_SNIFF_BYTES = 4096
"""How much of the start of a file the sniffers look at, bytes."""


@dataclass(frozen=True)
class Format:
    """A photometric file format that usdies reads (and, with a `write`, writes)."""

    name: str
    """Short name, lower case, as given to ``read_profile(format=...)`` and ``usdies inspect
    --format``; also the :attr:`PhotometricProfile.format` of what its reader returns."""
    title: str
    """Short human-readable name, for messages (``"IES LM-63"``, ``"EULUMDAT"``)."""
    description: str
    """Human-readable name of the format with the versions read."""
    suffixes: tuple[str, ...]
    """File name endings (lower case, with the dot) that select this format; no two formats
    claim the same one."""
    sniff: Callable[[bytes], bool]
    """True when the first bytes of a file (up to 4096; UTF-16 re-encoded as UTF-8) look like
    this format. Only content the format clearly is: a file named for another format is
    read as this one when this sniffer alone recognises it."""
    read: Callable[..., PhotometricProfile]
    """Reader: ``read(source: Source, *, strict: bool) -> PhotometricProfile``; raises
    :class:`~usdies.ParseError` (with the line) for data it cannot recover from."""
    write: Callable[[PhotometricProfile, str | os.PathLike[str]], None] | None = None
    """Writer: ``write(profile, path)``, atomically; raises :class:`~usdies.WriteError` for a
    profile the format cannot hold. None for a format that is only read."""


_registry: dict[str, Format] = {}
"""The registered formats by name, in registration order (the order they are sniffed in)."""
_foreign: dict[str, str] = {}
"""Of each format that does not come with usdies, the words naming where it came from (its
plugin, else its reader's module), by format name."""
_failed: list[str] = []
"""What was said of each format plugin that could not be loaded (for error messages)."""
_warned: set[str] = set()
"""Formats whose raising sniffer was warned about already."""
_plugins_loaded = False
_lock = threading.RLock()
_loading: str | None = None
"""While a plugin loads, the words naming it (its formats are recorded as from there)."""


def register_format(fmt: Format) -> Format:
    """Add `fmt` to the registry, after every format registered so far (so sniffed after
    them), and return it. A format module calls this when it is imported; registering the
    same object again does nothing.

    Raises:
        ValueError: another format has the name or claims one of the suffixes, the name is
            empty or not lower case, a suffix is not lower case with its leading dot, or
            `sniff`, `read` or `write` is not callable."""
    with _lock:
        if _registry.get(fmt.name) is fmt:
            return fmt
        _check(fmt)
        _registry[fmt.name] = fmt
        if _loading is not None:
            _foreign[fmt.name] = _loading
        elif not getattr(fmt.read, "__module__", "").startswith("usdies."):
            _foreign[fmt.name] = f"registered by {getattr(fmt.read, '__module__', '?')}"
        return fmt


def _check(fmt: Format) -> None:
    """Raise ValueError unless `fmt` can join the registry (see :func:`register_format`)."""
    what = f"format {fmt.name!r}"
    if not isinstance(fmt.name, str) or not fmt.name or fmt.name != fmt.name.lower() \
            or fmt.name != fmt.name.strip():
        raise ValueError(f"{what}: a format's name is lower case, without blanks at its ends")
    if fmt.name in _registry:
        raise ValueError(f"{what} is registered already ({_registry[fmt.name].title})")
    if isinstance(fmt.suffixes, str) or not all(
            isinstance(s, str) and len(s) > 1 and s.startswith(".") and s == s.lower()
            for s in fmt.suffixes):
        raise ValueError(f"{what}: suffixes must be a tuple of lower-case endings with their "
                         f"dot, such as ('.ies',), not {fmt.suffixes!r}")
    for other in _registry.values():
        taken = set(fmt.suffixes) & set(other.suffixes)
        if taken:
            raise ValueError(f"{what}: {', '.join(sorted(taken))} is claimed by format "
                             f"{other.name!r} ({other.title}) already")
    for field in ("sniff", "read"):
        if not callable(getattr(fmt, field)):
            raise ValueError(f"{what}: {field} must be callable")
    if fmt.write is not None and not callable(fmt.write):
        raise ValueError(f"{what}: write must be callable, or None for a format only read")


def unregister_format(name: str) -> Format:
    """Remove the format `name` from the registry and return it (a test's own format; a
    plugin's, to register a replacement).

    Raises:
        FormatError: no format has that name."""
    with _lock:
        fmt = _formats().get(name)
        if fmt is None:
            _unknown(name, None)
        del _registry[name]
        _foreign.pop(name, None)
        _warned.discard(name)
        return fmt


def _formats() -> dict[str, Format]:
    """The registry, with the plugins loaded (once, on the first lookup)."""
    if not _plugins_loaded:
        _load_plugins()
    return _registry


def _load_plugins() -> None:
    """Load every entry point of :data:`ENTRY_POINT_GROUP`, in the order of their names; one
    that fails is left out with a FormatPluginWarning (see :func:`_load_plugin`)."""
    global _plugins_loaded
    with _lock:
        if _plugins_loaded:
            return
        _plugins_loaded = True  # first: a plugin's own lookups as it loads find what there is
        import importlib.metadata

        try:
            found = importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)
        except Exception as exc:  # a broken distribution's metadata: no plugin is loaded
            _fail(f"the format plugins (entry points of {ENTRY_POINT_GROUP!r})", exc)
            return
        for ep in sorted(found, key=lambda e: (e.name, e.value)):
            _load_plugin(ep)


def _load_plugin(ep: Any) -> None:
    """Load the entry point `ep` and register the formats it brings: a module registers its
    own as it is imported; a :class:`Format` is registered; a function is called, and the
    Format or the formats it returns are registered. On any exception, what it registered
    is taken back and a FormatPluginWarning says why."""
    global _loading
    dist = getattr(ep, "dist", None)
    origin = f"{dist.name} {dist.version}" if dist is not None else None
    label = f"format plugin {ep.name!r} ({ep.value}{', from ' + origin if origin else ''})"
    before = set(_registry)
    _loading = label
    try:
        obj = ep.load()
        if isinstance(obj, Format):
            register_format(obj)
        elif callable(obj) and not isinstance(obj, type):  # a function making formats
            made = obj()
            for fmt in [made] if isinstance(made, Format) else list(made or ()):
                if not isinstance(fmt, Format):
                    raise TypeError(f"{ep.value} returned {fmt!r}, not a usdies Format")
                register_format(fmt)
        elif isinstance(obj, types.ModuleType):  # imported before: its formats are its
            for name, fmt in _registry.items():
                if name in _foreign and getattr(fmt.read, "__module__", None) == obj.__name__:
                    _foreign[name] = label
        else:
            raise TypeError(f"{ep.value} is {obj!r}: name a module, a usdies Format or a "
                            "function returning formats")
    except Exception as exc:
        for name in set(_registry) - before:
            del _registry[name]
            _foreign.pop(name, None)
        _fail(label, exc)
    finally:
        _loading = None


def _fail(label: str, exc: BaseException) -> None:
    """Record and warn that `label` could not be loaded because of `exc`."""
    why = f"{type(exc).__name__}: {exc}"
    _failed.append(f"{label}: {why}")
    warnings.warn(f"usdies: the {label} could not be loaded, so its formats are not "
                  f"available ({why}); every other format reads as ever", FormatPluginWarning,
                  stacklevel=4)


class _Registered(Mapping[str, Format]):
    """The registered formats by name, read-only, in registration order; looking at it loads
    the format plugins first (once)."""

    def __getitem__(self, name: str) -> Format:
        return _formats()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(_formats()))

    def __len__(self) -> int:
        return len(_formats())

    def __repr__(self) -> str:
        return f"FORMATS({', '.join(_formats())})"


FORMATS: Mapping[str, Format] = _Registered()
"""Every format usdies reads, by name, in the order formats are sniffed: usdies' own first
(``ies``, ``eulumdat``), then those of plugins. Read-only: add one with
:func:`register_format`."""


def format_names() -> tuple[str, ...]:
    """The names of the registered formats (``("ies", "eulumdat")`` and any plugin's), in
    registry order."""
    return tuple(_formats())


def get_format(name: str) -> Format:
    """The registered format `name` (case-insensitive).

    Raises:
        FormatError: no format has that name (the message lists the supported formats)."""
    fmt = _formats().get(name.lower())
    if fmt is None:
        _unknown(name, None)
    return fmt


def _unknown(name: str, path: str | os.PathLike[str] | None) -> NoReturn:
    raise FormatError(f"unknown format {name!r}; supported formats: {_supported()}", path)


def _by_suffix(path: str | os.PathLike[str]) -> Format | None:
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    for fmt in _formats().values():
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
    text = "; ".join(f"{f.name} ({f.description}: {', '.join(f.suffixes)})"
                     for f in _formats().values())
    if _failed:
        text += "; format plugins that could not be loaded: " + "; ".join(_failed)
    return text


def _head(src: Source) -> bytes:
    """The first bytes of a source as the sniffers expect them (UTF-16 re-encoded as UTF-8)."""
    head = src.data[:_SNIFF_BYTES]
    if head[:2] in (b"\xff\xfe", b"\xfe\xff"):
        with contextlib.suppress(UnicodeDecodeError):
            head = head.decode("utf-16").encode("utf-8")
    return head


def _sniffs(fmt: Format, head: bytes) -> bool:
    """`fmt`'s sniffer on `head`; a plugin's that raises is taken as False, with a warning
    (once a format) naming it."""
    if fmt.name not in _foreign:
        return fmt.sniff(head)
    try:
        return bool(fmt.sniff(head))
    except Exception as exc:
        if fmt.name not in _warned:
            _warned.add(fmt.name)
            warnings.warn(f"usdies: the sniffer of format {fmt.name!r} ({_foreign[fmt.name]}) "
                          f"raised {type(exc).__name__}: {exc}; it is taken as not recognising "
                          "the file (this is said once)", FormatPluginWarning, stacklevel=4)
        return False


def _sniff(src: Source) -> Format | None:
    head = _head(src)
    for fmt in _formats().values():
        if _sniffs(fmt, head):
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
    if _sniffs(named, head):
        return None
    others = [f for f in _formats().values() if f is not named and _sniffs(f, head)]
    return others[0] if len(others) == 1 else None


def _read(fmt: Format, src: Source, strict: bool) -> PhotometricProfile:
    """`fmt`'s reader on `src`; a plugin's that raises anything but a UsdiesError raises a
    FormatPluginError naming it and the file instead."""
    if fmt.name not in _foreign:
        return fmt.read(src, strict=strict)
    try:
        return fmt.read(src, strict=strict)
    except UsdiesError:
        raise
    except Exception as exc:
        raise FormatPluginError(f"{src.path or '<data>'}: the reader of format {fmt.name!r} "
                                f"({_foreign[fmt.name]}) failed: {type(exc).__name__}: "
                                f"{exc}") from exc


def read_profile(source: SourceLike, *, format: str | None = None,
                 strict: bool = False) -> PhotometricProfile:
    """Read a photometric file (IES LM-63, EULUMDAT, or a plugin's format) into a
    :class:`PhotometricProfile`.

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
        FormatPluginError: a plugin's reader failed (raised something but a UsdiesError).
    """
    formats = _registry if _plugins_loaded else _formats()
    if format is not None and format.lower() not in formats:
        _unknown(format, source if isinstance(source, (str, os.PathLike)) else None)
    src = load_source(source)
    if format is not None:
        fmt = formats[format.lower()]
        # usdies' own formats called straight (their reads are the benchmark's)
        return _read(fmt, src, strict) if fmt.name in _foreign else fmt.read(src, strict=strict)
    named = _by_suffix(src.path) if src.path is not None else None
    if named is None:
        return _read(detect_format(src), src, strict)
    actual = _misnamed(src, named)
    if actual is None:
        return _read(named, src, strict)
    return _read_misnamed(src, named, actual, strict)


def _read_misnamed(src: Source, named: Format, actual: Format,
                   strict: bool) -> PhotometricProfile:
    """Read a file whose suffix claims `named` but whose content sniffs as `actual`.

    As `actual` when it reads so, with a ``format-mismatch`` WARNING on line 1 (in strict mode
    that is a ParseError on line 1). When it does not (a broken file can fool a sniffer; a
    plugin's reader may fail on it in any way), as `named`, the format its name claims: its
    result, or its error with a word about `actual`."""
    suffix = os.path.splitext(src.path or "")[1]
    fails: tuple[type[Exception], ...] = (ParseError,) if actual.name not in _foreign else (
        UsdiesError,)
    try:
        profile = _read(actual, src, False)
    except fails as wrong:
        try:
            return _read(named, src, strict)
        except ParseError as exc:
            line = getattr(wrong, "line", None)
            where = f"line {line}: " if line is not None else ""
            message = getattr(wrong, "message", str(wrong))
            raise type(exc)(f"{exc.message} (the content looked like {actual.title}, but "
                            f"does not read as {actual.title} either: {where}"
                            f"{message})", path=exc.path, line=exc.line,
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
    with that format's writer (:func:`~usdies.write_ies`, :func:`~usdies.write_ldt`),
    atomically.

    Raises:
        FormatError: `format` is unknown, or it is None and no format claims the suffix, or
            the format has no writer.
        WriteError: the format cannot hold the profile (e.g. type B photometry as EULUMDAT).
        FormatPluginError: a plugin's writer failed (raised something but a UsdiesError).
    """
    if format is not None:
        fmt = _formats().get(format.lower())
        if fmt is None:
            _unknown(format, path)
    else:
        found = _by_suffix(path)
        if found is None:
            raise FormatError(f"no format claims the suffix "
                              f"{os.path.splitext(os.fspath(path))[1] or '(none)'!r}; name the "
                              f"file with one of the supported formats' suffixes or pass "
                              f"format=: {_supported()}", path)
        fmt = found
    if fmt.write is None:
        writers = ", ".join(f.name for f in _formats().values() if f.write is not None)
        raise FormatError(f"format {fmt.name!r} ({fmt.title}) is read, not written; the "
                          f"formats written: {writers}", path)
    if fmt.name not in _foreign:
        fmt.write(profile, path)
        return
    try:
        fmt.write(profile, path)
    except UsdiesError:
        raise
    except Exception as exc:
        raise FormatPluginError(f"{os.fspath(path)}: the writer of format {fmt.name!r} "
                                f"({_foreign[fmt.name]}) failed: {type(exc).__name__}: "
                                f"{exc}") from exc
