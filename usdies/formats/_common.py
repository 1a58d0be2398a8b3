"""What every format reader shares: getting the bytes, decoding them, reporting deviations.

Readers work on bytes whose lines end in LF or CRLF (see :func:`normalise`): header lines are
decoded one by one, numeric data is tokenised straight from the bytes (fast, and positions stay
byte offsets that :class:`Reporter` turns into line and column numbers only when something is
wrong).
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import stat
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import BinaryIO, NoReturn

import numpy as np
import numpy.typing as npt

from ..errors import LimitError, ParseError, UsdiesError
from ..profile import Diagnostic, FloatArray, Severity, Tilt

__all__ = [
    "MAX_ANGLES",
    "MAX_CANDELA",
    "MAX_FILE_BYTES",
    "MAX_LINE_CHARS",
    "MAX_VALUES",
    "CandelaWords",
    "Reporter",
    "Source",
    "check_finite",
    "decode_line",
    "finish_candela",
    "load_source",
    "normalise",
]

MAX_FILE_BYTES = 64 * 1024 * 1024
"""Largest photometric file read, bytes (real files are under 1 MiB)."""
MAX_ANGLES = 100_000
"""Most angles on either axis (real files have at most a few thousand)."""
MAX_VALUES = 10_000_000
"""Most candela values in one table (horizontal x vertical)."""
MAX_LINE_CHARS = 1_000_000
"""Longest header line, characters."""
MAX_CANDELA = 1e15
"""Largest intensity, candela, after every multiplier (and times any TILT factor). The
brightest searchlights reach about 4e10 cd; the limit keeps every integral, square and
float32 attribute downstream far from overflow."""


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


def _read_path(path: str) -> bytes:
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise UsdiesError(f"{path}: no such file") from None
    except OSError as exc:  # symlink loops, permissions on a parent, name too long
        raise UsdiesError(f"{path}: cannot be read ({exc.strerror or exc})") from None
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
    try:
        with open(path, "rb") as fh:
            return fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise UsdiesError(f"{path}: cannot be read ({exc.strerror or exc})") from None


class Reporter:
    """Collects diagnostics for one file and raises :class:`ParseError` where it must.

    Positions are byte offsets into the normalised data; they become 1-based line and column
    numbers only when a diagnostic or an error is made, so the fast path pays nothing for them.
    """

    def __init__(self, data: bytes, path: str | None, strict: bool) -> None:
        self.data = data
        self.path = path
        self.strict = strict
        self.diagnostics: list[Diagnostic] = []

    def position(self, offset: int | None) -> tuple[int | None, int | None]:
        """1-based (line, column) of a byte offset into the normalised data."""
        if offset is None:
            return None, None
        # counted in C each time (a few diagnostics per file): a Python loop over the lines
        # of a file of a million lines would take longer than reading it
        line = self.data.count(b"\n", 0, offset) + 1
        return line, offset - (self.data.rfind(b"\n", 0, offset) + 1) + 1

    def fail(self, message: str, offset: int | None = None, *, code: str = "parse-error",
             line: int | None = None, limit: bool = False) -> NoReturn:
        """Raise a ParseError at a byte offset (or at an explicit line)."""
        col: int | None = None
        if line is None:
            line, col = self.position(offset)
        cls = LimitError if limit else ParseError
        raise cls(message, path=self.path, line=line, column=col, code=code)

    def note(self, code: str, severity: Severity, message: str, offset: int | None = None, *,
             line: int | None = None) -> None:
        """Record a diagnostic; in strict mode a WARNING or ERROR raises instead."""
        col: int | None = None
        if line is None:
            line, col = self.position(offset)
        if self.strict and severity is not Severity.INFO:
            raise ParseError(f"{message} (strict mode)", path=self.path, line=line, column=col,
                             code=code)
        self.diagnostics.append(Diagnostic(code, severity, line, col, message))


def normalise(src: Source, rep_path: str | None, strict: bool) -> tuple[bytes, list[Diagnostic]]:
    """Bytes with LF (or CRLF) line endings, no BOM, no NUL padding, cut at a ctrl-Z marker.

    UTF-16 files (with a byte-order mark) are re-encoded as UTF-8 first. Returns the bytes and
    the INFO/WARNING diagnostics about what was changed (strict mode raises on the warnings).
    """
    data = src.data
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
        crlf = data.count(b"\r\n")
        if crlf == 0:
            data = data.replace(b"\r", b"\n")       # CR only (old Mac): same length
        elif crlf != data.count(b"\r"):
            data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")   # mixed
        # CRLF: left as it is, no copy; lines end in "\r", which every reader strips
    return data, rep.diagnostics


SMALLEST_NORMAL = float(np.finfo(np.float64).tiny)
"""2.2e-308: intensities below it are subnormal floats, read as 0 (see flush_subnormal)."""


def flush_subnormal(rep: Reporter, cand: FloatArray, offset_of: Callable[[int], int]) -> \
        FloatArray:
    """`cand` with its subnormal values (> 0 but under 2.2e-308 cd) set to 0, and an INFO
    diagnostic at the first (`offset_of` maps a flat index of `cand` to a byte offset).
    Such values are no light at all, and they underflow to 0 in every integral, which then
    leaves 0/0 wherever a result is normalised by its peak."""
    sub = (cand > 0) & (cand < SMALLEST_NORMAL)
    if not sub.any():
        return cand
    k = int(np.argmax(sub.reshape(-1)))
    rep.note("subnormal-candela", Severity.INFO,
             f"{int(sub.sum())} intensity value(s) under {SMALLEST_NORMAL:.3g} cd (subnormal "
             "floats) read as 0", offset_of(k))
    out: FloatArray = np.where(sub, 0.0, cand)
    return out


def check_finite(rep: Reporter, values: FloatArray, tokens: Sequence[bytes], base: int,
                 offset_of: Callable[[int], int]) -> None:
    """Raise ParseError at the first NaN or infinity of `values`, the numbers of
    ``tokens[base:]`` (`offset_of` maps an index into `tokens` to a byte offset)."""
    if np.isfinite(values).all():
        return
    k = base + int(np.argmax(~np.isfinite(values)))
    rep.fail(f"expected a finite number, found {describe_token(tokens[k])}", offset_of(k),
             code="not-finite")


@dataclass(frozen=True)
class CandelaWords:
    """How one format's messages name its intensity values (see :func:`finish_candela`)."""

    value: str
    """A value in a limit error, before its token: ``"candela value"``, ``"intensity"``."""
    unit: str
    """The values' unit after the token: ``""`` (candela) or ``" cd/klm"``."""
    noun: str
    """In "<n> negative <noun> value(s) set to 0": ``"candela"``, ``"intensity"``."""


def finish_candela(rep: Reporter, values: FloatArray, table: FloatArray, scale: float,
                   words: CandelaWords, *, tokens: Sequence[bytes], base: int,
                   offset_of: Callable[[int], int], scale_name: Callable[[], str],
                   overflow: Callable[[], str], overflow_offset: Callable[[], int] | None = None,
                   overflow_line: int | None = None, tilt: Tilt | None = None,
                   tilt_offset: int | None = None) -> FloatArray:
    """The candela table every reader ends with: `table` x `scale`, checked and cleaned alike.

    `values` are the file's intensity values in file order (value k is token ``base + k`` of
    `tokens`; `offset_of` maps a token index to a byte offset); `table` holds the same values
    in the model's (horizontal, vertical) layout, its flat index k reported at token
    ``base + k`` too. `scale` is the factor, candela per file unit (cd per cd for IES, cd per
    cd/klm for EULUMDAT), that turns a value into candela. In order:

    1. a `scale` that overflowed (not finite): LimitError ``overflow()`` (at the byte offset
       ``overflow_offset()``, else at line `overflow_line`), whatever the values (0 x inf is
       not 0);
    2. the largest value x `scale` above MAX_CANDELA (1e15 cd): LimitError "<words.value>
       <token><words.unit> x <scale_name()> is <peak> cd, more than the limit of 1e+15 cd";
       checked in file order before anything is scaled, so nothing overflows to infinity;
    3. with `tilt`, its largest factor x that peak above MAX_CANDELA: LimitError at
       `tilt_offset` (the TILT line);
    4. scaled (a negative value that overflows becomes -inf, then 0); negative values set to
       0 with an ERROR ``negative-candela`` diagnostic "<n> negative <words.noun> value(s)
       set to 0" at the first;
    5. subnormal values set to 0 (:func:`flush_subnormal`).

    Messages are made only when they are needed (`scale_name` and `overflow` are called then),
    so the fast path pays nothing for them. Returns a C-contiguous array: `table` itself, not
    a copy, when `scale` is 1 and there is nothing to clean.
    """
    if not math.isfinite(scale):  # each factor is finite: their product overflowed
        rep.fail(overflow(), None if overflow_offset is None else overflow_offset(),
                 line=overflow_line, code="too-large", limit=True)
    k = int(np.argmax(values)) if scale >= 0 else int(np.argmin(values))
    peak = float(values[k]) * scale  # a Python float: inf on overflow, never a warning
    if peak > MAX_CANDELA:
        rep.fail(f"{words.value} {describe_token(tokens[base + k])}{words.unit} x "
                 f"{scale_name()} is {peak:g} cd, more than the limit of {MAX_CANDELA:g} cd",
                 offset_of(base + k), code="too-large", limit=True)
    if tilt is not None and tilt.factors.size and peak > 0:
        top = float(tilt.factors.max())
        if peak * top > MAX_CANDELA:
            where = "TILT=INCLUDE data" if tilt.source == "include" else \
                f"tilt file {tilt.source}"
            rep.fail(f"TILT factor {top:g} ({where}) x peak intensity {peak:g} cd is more "
                     f"than the limit of {MAX_CANDELA:g} cd", tilt_offset, code="too-large",
                     limit=True)
    if scale != 1.0:
        if -1.0 <= scale <= 1.0:  # |value x scale| <= |value|: nothing can overflow
            cand: FloatArray = table * scale
        else:
            with np.errstate(over="ignore"):  # only negative values can overflow: 0 below
                cand = table * scale
    else:
        cand = table if table.flags.c_contiguous else np.ascontiguousarray(table)
    if (cand < 0).any():
        k = int(np.argmax(cand.reshape(-1) < 0))
        rep.note("negative-candela", Severity.ERROR,
                 f"{int((cand < 0).sum())} negative {words.noun} value(s) set to 0",
                 offset_of(base + k))
        cand = np.maximum(cand, 0.0)
    return flush_subnormal(rep, cand, lambda k: offset_of(base + k))


ANGLE_EPS = 1e-6
"""Angles closer than this, degrees, are the same angle written twice (the symmetry tests use
the same tolerance); integrals would divide by such steps (5e-324 is 0 in radians)."""


def check_angles(rep: Reporter, angles: FloatArray, plural: str, lo: float, hi: float,
                 offset_of: Callable[[int], int], suffix: str = "") -> None:
    """Raise ParseError unless `angles` increase by more than ANGLE_EPS and lie in lo..hi
    degrees; `plural` names them ("vertical angles"), `offset_of` maps an index to a byte
    offset, `suffix` ends the out-of-range message (" for type C")."""
    d = np.diff(angles)
    if lo - ANGLE_EPS <= angles[0] and angles[-1] <= hi + ANGLE_EPS and bool(
            (d > ANGLE_EPS).all()):
        return  # the fast path: increasing, so the ends bound every angle
    if (d <= ANGLE_EPS).any():
        k = int(np.argmax(d <= ANGLE_EPS)) + 1
        if (d == 0).all():
            msg = f"all {angles.size} {plural} are equal ({angles[0]:g})"
        elif d[k - 1] > 0:
            msg = (f"{plural} must increase by more than {ANGLE_EPS:g} degrees: "
                   f"{float(angles[k])!r} follows {float(angles[k - 1])!r}")
        else:
            msg = f"{plural} must increase: {angles[k]:g} follows {angles[k - 1]:g}"
        rep.fail(msg, offset_of(k), code="angles-not-increasing")
    bad = (angles < lo - ANGLE_EPS) | (angles > hi + ANGLE_EPS)
    if bad.any():
        k = int(np.argmax(bad))
        rep.fail(f"{plural[:-1]} {angles[k]:g} is outside {lo:g}..{hi:g} degrees{suffix}",
                 offset_of(k), code="angle-out-of-range")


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


def to_floats(tokens: Sequence[bytes]) -> FloatArray | None:
    """Convert byte tokens to float64 in one numpy call; None if any token is not a number."""
    try:
        return np.array(tokens, dtype=np.float64)
    except ValueError:
        return None


def first_non_number(tokens: Sequence[bytes], lo: int, hi: int) -> int | None:
    """Index of the first of tokens[lo:hi] that is not a number, or None (slow path for
    errors: blocks of tokens are converted at numpy speed, one by one only in the block that
    fails, so a bad token at the end of a large file is found in a fraction of a second)."""
    step = 4096
    for a in range(lo, hi, step):
        b = min(hi, a + step)
        if to_floats(tokens[a:b]) is not None:
            continue
        for k in range(a, b):
            try:
                float(tokens[k])
            except ValueError:
                return k
    return None


BLANKS = b" \t\n\r\v\f"
"""The bytes bytes.split() splits on (and rb"\\s" matches)."""
_BLOCK = 1 << 20


@functools.lru_cache(maxsize=8)
def _separator_table(separators: bytes) -> npt.NDArray[np.bool_]:
    table = np.zeros(256, dtype=bool)
    table[np.frombuffer(separators, dtype=np.uint8)] = True
    table.setflags(write=False)
    return table


def nth_token(data: bytes, start: int, k: int, separators: bytes = BLANKS) -> int | None:
    """Byte offset of token `k` (0-based) of ``data[start:]``, a token being a run of bytes not
    in `separators`; None when there are `k` tokens or fewer. For error messages: it runs at C
    speed block by block (a Python loop over the bytes of a large file takes seconds) and
    holds no more than a block of flags at a time."""
    if k < 0:
        return None
    table = _separator_table(separators)
    view = np.frombuffer(data, dtype=np.uint8)
    seen = 0
    previous_blank = True
    for lo in range(start, len(data), _BLOCK):
        blank = table[view[lo:lo + _BLOCK]]
        begins = ~blank
        begins[0] &= previous_blank
        begins[1:] &= blank[:-1]
        n = int(np.count_nonzero(begins))
        if seen + n > k:
            return lo + int(np.flatnonzero(begins)[k - seen])
        seen += n
        previous_blank = bool(blank[-1])
    return None


def describe_token(token: bytes) -> str:
    """A short printable rendering of a token for error messages."""
    text = token[:40].decode("latin-1")
    return repr(text + ("..." if len(token) > 40 else ""))

