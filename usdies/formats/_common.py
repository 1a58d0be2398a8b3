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
import re
import stat
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import BinaryIO, NoReturn

import numpy as np
import numpy.typing as npt

from ..errors import LimitError, ParseError, UsdiesError
from ..profile import Diagnostic, FloatArray, Severity, Tilt, quick_init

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
    "quick_candela",
    "real_path",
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


MAX_DIAGNOSTICS_PER_CODE = 100
"""Diagnostics of one code a file keeps (then one saying more follow)."""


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
        self._counts: dict[str, int] = {}
        self._last = (0, 1)   # (offset, its line): lines are counted on from there

    def position(self, offset: int | None) -> tuple[int | None, int | None]:
        """1-based (line, column) of a byte offset into the normalised data."""
        if offset is None:
            return None, None
        # counted in C, on from the last position asked for (diagnostics come in file
        # order): a file with a diagnostic on each of a million lines costs one pass, not a
        # pass per diagnostic
        start, line = self._last if offset >= self._last[0] else (0, 1)
        line += self.data.count(b"\n", start, offset)
        self._last = (offset, line)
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
        """Record a diagnostic; in strict mode a WARNING or ERROR raises instead. Of one code,
        the first :data:`MAX_DIAGNOSTICS_PER_CODE` are kept and one more says that further
        ones are not listed (a file of a million odd lines costs no million objects)."""
        n = self._counts[code] = self._counts.get(code, 0) + 1
        if n > MAX_DIAGNOSTICS_PER_CODE + 1 and not self.strict:
            return
        col: int | None = None
        if line is None:
            line, col = self.position(offset)
        if self.strict and severity is not Severity.INFO:
            raise ParseError(f"{message} (strict mode)", path=self.path, line=line, column=col,
                             code=code)
        if n == MAX_DIAGNOSTICS_PER_CODE + 1:
            message = (f"more {code} diagnostics follow from here; only the first "
                       f"{MAX_DIAGNOSTICS_PER_CODE} of a code are listed")
        self.diagnostics.append(Diagnostic(code, severity, line, col, message))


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


SMALLEST_NORMAL = float(np.finfo(np.float64).tiny)
"""2.2e-308: intensities below it are subnormal floats, read as 0 (see flush_subnormal)."""
_SUBNORMAL_BITS = np.uint64(0x000F_FFFF_FFFF_FFFF)
_ONE = np.uint64(1)
_BLOCK_VALUES = 1 << 16
"""Values looked at per numpy call where a check needs a temporary array of 8 bytes a value:
the temporary stays at 512 KB whatever the table."""
# the ufunc reductions themselves: ndarray.max() and np.max() wrap them in Python, which costs
# a microsecond a call on a small file's arrays
reduce_max = np.maximum.reduce
reduce_min = np.minimum.reduce


def has_subnormal(cand: FloatArray) -> bool:
    """True when `cand` holds a value > 0 under 2.2e-308 (a subnormal float).

    For a C-contiguous array, on its bits: those of 0 < x < 2.2e-308 are 1 .. 2^52 - 1, so the
    bits minus 1 (0 wraps round to the largest) have a minimum under 2^52 - 1 exactly when
    there is one; negative values, with their sign bit, never do. A subtraction and a
    minimum a block, where (cand > 0) & (cand < tiny) took three passes and two temporaries."""
    if not cand.flags.c_contiguous or cand.dtype != np.float64:
        return bool(((cand > 0) & (cand < SMALLEST_NORMAL)).any())
    bits = cand.view(np.uint64)
    if bits.size <= _BLOCK_VALUES:
        return bool(reduce_min(bits - _ONE, axis=None) < _SUBNORMAL_BITS)
    bits = bits.reshape(-1)
    return any(reduce_min(bits[a:a + _BLOCK_VALUES] - _ONE) < _SUBNORMAL_BITS
               for a in range(0, bits.size, _BLOCK_VALUES))


def flush_subnormal(rep: Reporter, cand: FloatArray, offset_of: Callable[[int], int]) -> \
        FloatArray:
    """`cand` with its subnormal values (> 0 but under 2.2e-308 cd) set to 0 (in place when it
    is writeable), and an INFO diagnostic at the first (`offset_of` maps a flat index of
    `cand` to a byte offset). Such values are no light at all, and they underflow to 0 in
    every integral, which then leaves 0/0 wherever a result is normalised by its peak."""
    if not cand.size or not has_subnormal(cand):
        return cand
    sub = (cand > 0) & (cand < SMALLEST_NORMAL)
    k = int(np.argmax(sub.reshape(-1)))
    rep.note("subnormal-candela", Severity.INFO,
             f"{int(sub.sum())} intensity value(s) under {SMALLEST_NORMAL:.3g} cd (subnormal "
             "floats) read as 0", offset_of(k))
    if cand.flags.writeable:  # the reader's own array (see finish_candela): set in place
        cand[sub] = 0.0
        return cand
    out: FloatArray = np.where(sub, 0.0, cand)
    return out


def check_finite(rep: Reporter, values: FloatArray, token: Callable[[int], bytes],
                 offset_of: Callable[[int], int]) -> None:
    """Raise ParseError at the first NaN or infinity of `values` (`token` gives the text of
    value k, `offset_of` its byte offset)."""
    if values.size < _BLOCK_VALUES:
        if np.isfinite(values).all():
            return
    elif all(np.isfinite(values[a:a + _BLOCK_VALUES]).all()
             for a in range(0, values.size, _BLOCK_VALUES)):
        return
    k = int(np.argmax(~np.isfinite(values)))
    rep.fail(f"expected a finite number, found {describe_token(token(k))}", offset_of(k),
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
                   words: CandelaWords, *, token: Callable[[int], bytes],
                   offset_of: Callable[[int], int], scale_name: Callable[[], str],
                   overflow: Callable[[], str], overflow_offset: Callable[[], int] | None = None,
                   overflow_line: int | None = None, tilt: Tilt | None = None,
                   tilt_offset: int | None = None,
                   bounds: tuple[float, float] | None = None,
                   plain: bool = False) -> FloatArray:
    """The candela table every reader ends with: `table` x `scale`, checked and cleaned alike.

    `values` are the file's intensity values in file order, finite (value k's text is
    ``token(k)``, its byte offset ``offset_of(k)``); `table` holds the same values in the
    model's (horizontal, vertical) layout, its flat index k reported at value k too. `scale`
    is the factor, candela per file unit (cd per cd for IES, cd per cd/klm for EULUMDAT), that
    turns a value into candela; `bounds`, when the caller has them, are the smallest and the
    largest value; `plain` says that no value's text has an exponent or 300 zeros in a row
    (see :func:`plain_numbers`). In order:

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
    5. subnormal values set to 0 (:func:`flush_subnormal`); none are looked for when the
       values are `plain` and `scale` is at least 1e-7: written without an exponent, a value
       other than 0 needs 300 zeros to be under 1e-300, so a product is 0 or over 1e-307.

    Messages are made only when they are needed (`scale_name` and `overflow` are called then),
    and a table with no negative value is not searched for one, so the fast path pays a
    minimum and a maximum for the checks. Returns a C-contiguous array: `table` itself,
    scaled and cleaned in place, when it is C-contiguous and writeable (the reader's own
    array: `values` may share its memory, and is not looked at once scaling begins), else a
    new array.
    """
    if not math.isfinite(scale):  # each factor is finite: their product overflowed
        rep.fail(overflow(), None if overflow_offset is None else overflow_offset(),
                 line=overflow_line, code="too-large", limit=True)
    lo, hi = bounds if bounds is not None else (float(reduce_min(values)),
                                                float(reduce_max(values)))
    peak = (hi if scale >= 0 else lo) * scale  # a Python float: inf on overflow, never a warning
    if peak > MAX_CANDELA:
        k = int(np.argmax(values)) if scale >= 0 else int(np.argmin(values))
        rep.fail(f"{words.value} {describe_token(token(k))}{words.unit} x "
                 f"{scale_name()} is {peak:g} cd, more than the limit of {MAX_CANDELA:g} cd",
                 offset_of(k), code="too-large", limit=True)
    if tilt is not None and tilt.factors.size and peak > 0:
        top = float(tilt.factors.max())
        if peak * top > MAX_CANDELA:
            where = "TILT=INCLUDE data" if tilt.source == "include" else \
                f"tilt file {tilt.source}"
            rep.fail(f"TILT factor {top:g} ({where}) x peak intensity {peak:g} cd is more "
                     f"than the limit of {MAX_CANDELA:g} cd", tilt_offset, code="too-large",
                     limit=True)
    # the reader's own array, C-contiguous: scaled and cleaned where it is (a table of 10
    # million values is 80 MB: a scaled copy, a cleaned one would each be 80 MB more)
    own = table.flags.c_contiguous and table.flags.writeable
    if scale != 1.0:
        cand: FloatArray = table if own else np.empty(table.shape)
        # |value x scale| <= |value|, or no value below 0 (the peak, checked above, is the
        # largest product): nothing can overflow
        if -1.0 <= scale <= 1.0 or (lo >= 0 and scale > 0):
            np.multiply(table, scale, out=cand)
        else:
            with np.errstate(over="ignore"):  # only negative values can overflow: 0 below
                np.multiply(table, scale, out=cand)
    else:
        cand = table if table.flags.c_contiguous else np.ascontiguousarray(table)
    # no value below 0 and a scale >= 0: no product is below 0 (-0.0 is not), nothing to find
    if (lo < 0 or scale < 0) and (cand < 0).any():
        k = int(np.argmax(cand.reshape(-1) < 0))
        rep.note("negative-candela", Severity.ERROR,
                 f"{int((cand < 0).sum())} negative {words.noun} value(s) set to 0",
                 offset_of(k))
        if cand.flags.writeable:
            np.maximum(cand, 0.0, out=cand)
        else:
            cand = np.maximum(cand, 0.0)
    if plain and scale >= 1e-7:
        return cand
    return flush_subnormal(rep, cand, offset_of)


def quick_candela(table: FloatArray, scale: float, bounds: tuple[float, float],
                  plain: bool) -> FloatArray | None:
    """:func:`finish_candela`'s result where it would find nothing to say, without its
    message makers (the closures a reader builds for them cost more than a small file's
    scaling): `table` x `scale` when the values (`bounds`: at most their smallest, at least
    their largest; a reader passes those of every number it read, angles too) are none below
    0, the peak times `scale` (at least 1e-7) is within MAX_CANDELA, they are `plain` (no
    subnormal can come of them) and no TILT factor is to be checked (the caller's part:
    `plain` false with TILT data). Scaled in place, as finish_candela does: only the reader's
    own C-contiguous, writeable table. None otherwise: then finish_candela says what it
    finds."""
    lo, hi = bounds
    if not (plain and scale >= 1e-7 and lo >= 0.0 and hi * scale <= MAX_CANDELA) \
            or not table.flags.c_contiguous:
        return None   # (NaN compares false: such a scale or bound goes the long way)
    if scale != 1.0:
        if not table.flags.writeable:
            return None
        np.multiply(table, scale, out=table)
    return table


_ZEROS = b"0" * 300


def plain_numbers(data: bytes, start: int) -> bool:
    """True when no number in ``data[start:]`` (a file's numeric data, up to 64 KiB) can be
    under 1e-300 unless it is 0: no exponent (no e or E anywhere) and no 300 zeros in a row.
    Three scans at C speed, where looking for subnormal values among the numbers takes three
    numpy calls."""
    return len(data) - start <= 1 << 16 and data.find(b"e", start) < 0 and \
        data.find(b"E", start) < 0 and data.find(_ZEROS, start) < 0


ANGLE_EPS = 1e-6
"""Angles closer than this, degrees, are the same angle written twice (the symmetry tests use
the same tolerance); integrals would divide by such steps (5e-324 is 0 in radians)."""


def angles_ok(angles: FloatArray, lo: float, hi: float) -> bool:
    """True when `angles` (degrees, at least one) increase by more than ANGLE_EPS and lie in
    lo..hi (so are finite): the fast path of :func:`check_angles`, one subtraction and one
    minimum. False for anything else, NaN included; check_angles then says what is wrong."""
    n = angles.size
    if not (lo - ANGLE_EPS <= angles.item(0) and angles.item(n - 1) <= hi + ANGLE_EPS):
        return False  # NaN compares false too
    # increasing, so the ends bound every angle (finite first: inf - inf would warn)
    return n == 1 or (math.isfinite(reduce_max(angles)) and math.isfinite(reduce_min(angles))
                      and float(reduce_min(angles[1:] - angles[:-1])) > ANGLE_EPS)


def angle_pair_ok(values: FloatArray, n1: int, n2: int, first: tuple[float, float],
                  second: tuple[float, float]) -> bool:
    """:func:`angles_ok` of two sets of angles at once: ``values[:n1]`` in the range `first`
    and ``values[n1:n1 + n2]`` in `second` (degrees; at least one angle each), as a file
    lists them, one after the other, all of them finite (the caller's part: inf - inf would
    warn). One subtraction and one minimum for both (the step from the last angle of one set
    to the first of the other is left out): a small file's arrays cost a numpy call more than
    their values."""
    n = n1 + n2
    if not (first[0] - ANGLE_EPS <= values.item(0) and values.item(n1 - 1) <= first[1] + ANGLE_EPS
            and second[0] - ANGLE_EPS <= values.item(n1)
            and values.item(n - 1) <= second[1] + ANGLE_EPS):
        return False  # NaN compares false too
    if n == 2:
        return True
    steps = values[1:n] - values[:n - 1]
    steps[n1 - 1] = math.inf  # from one set to the other: no step
    return float(reduce_min(steps)) > ANGLE_EPS


def check_angles(rep: Reporter, angles: FloatArray, plural: str, lo: float, hi: float,
                 offset_of: Callable[[int], int], suffix: str = "") -> None:
    """Raise ParseError unless `angles` increase by more than ANGLE_EPS and lie in lo..hi
    degrees; `plural` names them ("vertical angles"), `offset_of` maps an index to a byte
    offset, `suffix` ends the out-of-range message (" for type C")."""
    if angles_ok(angles, lo, hi):
        return
    with np.errstate(invalid="ignore"):  # inf - inf is NaN, no step: said as not finite
        d = np.diff(angles)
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


_try_array: Callable[..., FloatArray] | None
try:  # the converter of numbers, where it is installed (a dependency; numpy alone reads too)
    from fastnumbers import try_array as _try_array
except ImportError:  # pragma: no cover - numpy alone (a DCC's Python without it)
    _try_array = None


def _no_nan(token: object) -> float:
    """fastnumbers' handler of a NaN token: none is converted there (see :func:`convert`)."""
    raise ValueError("NaN: converted by numpy")


def convert(tokens: Sequence[bytes]) -> FloatArray:
    """Byte tokens as float64, exactly as ``np.array(tokens, dtype=np.float64)`` converts them
    (each as ``float()`` reads it, correctly rounded), and raising ValueError where it does.

    By fastnumbers' ``try_array`` where it is installed: the numbers of a file converted in C
    with fast_float, 1.7 to 2 times as fast as numpy's conversion of the same tokens (the
    bench in benchmarks/parse.py), which reads every number by a Python float first. What
    fastnumbers does not read (anything that is no plain number: ``1_0``, which float()
    reads, and every token numpy refuses) and every NaN (``nan(1)`` it reads, numpy refuses)
    go to numpy instead, so that a value, a refusal and the error that names the token are
    numpy's whichever converter ran. tests/test_convert.py holds the two to that."""
    if _try_array is not None:
        try:
            out: FloatArray = _try_array(tokens, nan=_no_nan)
            return out
        except (ValueError, OverflowError, TypeError):
            pass
    return np.array(tokens, dtype=np.float64)


def converter() -> str:
    """Which converter :func:`convert` uses: ``"fastnumbers <version>"`` or ``"numpy"``."""
    if _try_array is None:
        return "numpy"
    from importlib.metadata import version

    return f"fastnumbers {version('fastnumbers')}"


def to_floats(tokens: Sequence[bytes]) -> FloatArray | None:
    """Convert byte tokens to float64 (:func:`convert`); None if any token is not a number."""
    try:
        return convert(tokens)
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


@functools.lru_cache(maxsize=8)
def _separator_re(separators: bytes) -> re.Pattern[bytes]:
    return re.compile(b"[" + b"".join(re.escape(bytes([c])) for c in separators) + b"]")


def token_at(data: bytes, offset: int, separators: bytes = BLANKS) -> bytes:
    """The token that starts at byte `offset` of `data` (for messages)."""
    m = _separator_re(separators).search(data, offset)
    return data[offset:len(data) if m is None else m.start()]


class TooFewTokens(Exception):
    """Fewer tokens are left than :meth:`Tokens.floats` was asked for."""

    def __init__(self, have: int) -> None:
        super().__init__(have)
        self.have = have
        """How many tokens were left (a count)."""


class NotANumber(Exception):
    """A token that :meth:`Tokens.floats` was to convert is not a number."""

    def __init__(self, index: int) -> None:
        super().__init__(index)
        self.index = index
        """The token's index, counted from the stream's start (0-based)."""


_TOKEN_BLOCK = 1 << 18
"""How many bytes of numeric data :class:`Tokens` takes at a time (a large file's blocks):
their numbers (and, for a block that must be split, its tokens) are what is held besides
the values read."""
_SPLIT_WHOLE = 1 << 18
"""Numeric data up to 256 KiB is split into tokens at once: below some 50,000 values that and
converting the tokens in one numpy call is the fastest there is (np.fromstring is 5 % slower
there, 10 to 40 % faster above)."""
_FIRST_BLOCK = 1 << 16
"""The first block of a large file is split in 64 KiB: the few tokens read one by one (the
IES luminaire records, the TILT records) are in it, the rest goes by whole blocks."""


class Tokens:
    """The tokens of ``data[start:]`` in order, a block at a time.

    A token is a run of bytes that are not `separators` (the blanks, and for IES the comma); a
    comma in a block becomes `comma` first (a blank where commas separate values, a point
    where they are decimal commas), as replacing them in the whole text and splitting it
    would. Token k (0-based, counted from `start`) is at the byte offset
    ``nth_token(data, start, k, separators)``.

    Data of up to 256 KiB (nearly every real file) is split into tokens at once, and numbers
    are converted from them (:func:`convert`: fastnumbers, else numpy; below some 50,000
    values splitting and converting the tokens in one numpy call is the fastest numpy does).
    Larger data go by blocks: with fastnumbers, blocks of 64 KiB split and converted; with
    numpy alone, blocks of 256 KiB (the first of 64 KiB, split: the few tokens taken one by
    one are there), of which a block that holds
    nothing but finite numbers, all of them wanted, is converted straight from its bytes by
    ``np.fromstring`` (15 % faster, and no token objects, some 50 bytes each, are made at
    all); any other block (a bad token, NaN, the end of the numbers wanted, trailing data) is
    split into tokens and converted from them, which says exactly what is wrong. So 10 million
    numbers read into their 80 MB of float64 and 4 MB more, where splitting the whole text
    made 500 MB of tokens first.
    """

    __slots__ = ("_buf", "_k", "_pos", "comma", "data", "separators", "start", "taken")

    def __init__(self, data: bytes, start: int, separators: bytes, comma: bytes) -> None:
        self.data = data
        self.start = start
        self.separators = separators
        self.comma = comma
        self.taken = 0
        """Tokens consumed so far: the index of the next one."""
        self._k = 0  # _buf[_k:] are the tokens split and not consumed yet
        if len(data) - start <= _SPLIT_WHOLE:  # all of it one block: split it now
            chunk = data[start:]
            if b"," in chunk:
                chunk = chunk.replace(b",", comma)
            self._buf = chunk.split()
            self._pos = len(data)  # where the bytes not split yet begin
        else:
            self._buf = []
            self._pos = start

    def _block(self) -> tuple[bytes, int]:
        """The next block of the bytes not split yet, commas replaced, and where it ends (it
        ends at a separator: no token is cut in two)."""
        data, pos = self.data, self._pos
        end = len(data)
        # split for fastnumbers, a block holds 64 KiB: its tokens (some 40 bytes each) stay
        # near 1 MB; np.fromstring reads 256 KiB at a time without making any
        hi = pos + (_FIRST_BLOCK if pos == self.start or _try_array is not None
                    else _TOKEN_BLOCK)
        if hi < end:
            m = _separator_re(self.separators).search(data, hi)
            hi = end if m is None else m.start()
        else:
            hi = end
        chunk = data[pos:hi]
        if b"," in chunk:
            chunk = chunk.replace(b",", self.comma)
        return chunk, hi

    def _fill(self) -> bool:
        """Split the next block onto the tokens not consumed yet; False at the end."""
        if self._pos >= len(self.data):
            return False
        chunk, self._pos = self._block()
        tokens = chunk.split()
        self._buf = self._buf[self._k:] + tokens if self._k < len(self._buf) else tokens
        self._k = 0
        return True

    def _block_numbers(self, most: int) -> FloatArray | None:
        """The numbers of the next block, converted straight from its bytes, consumed: when
        the tokens split so far are all consumed and the block holds nothing but finite
        numbers, at most `most` of them. None otherwise, with nothing consumed.

        ``np.fromstring(text, sep=" ")`` reads what float() reads, as Python's own strtod
        does (what it reads beyond that, "nan(...)", is not finite), and it succeeds only
        when every run of blanks separates two numbers that it read whole: then it made one
        number of each token. A block of blanks alone it would read as [-1.0]: such a block
        is no numbers, consumed.

        Never with fastnumbers (see :func:`convert`): splitting a block and converting its
        tokens so is a third faster than np.fromstring (1.2 MB of IES numbers: 77 against 110
        ms, side by side), with the same 256 KiB of tokens at a time."""
        if _try_array is not None or self._k < len(self._buf) or self._pos >= len(self.data):
            return None
        chunk, hi = self._block()
        if not chunk or chunk.isspace():
            self._pos = hi
            return np.empty(0)
        try:
            with warnings.catch_warnings():  # numpy < 2.3 warns, then returns what it read
                warnings.simplefilter("error", DeprecationWarning)
                values = np.fromstring(chunk, dtype=np.float64, sep=" ")
        except (ValueError, DeprecationWarning):
            return None
        if values.size > most or not np.isfinite(values).all():
            return None
        self._pos = hi
        return values

    def take(self, n: int) -> list[bytes]:
        """The next `n` tokens (fewer at the end of the data), consumed."""
        if len(self._buf) - self._k < n:
            while len(self._buf) - self._k < n and self._fill():
                pass
        k = self._k
        out = self._buf[k:k + n]
        self._k = k + len(out)
        self.taken += len(out)
        return out

    def count_rest(self) -> int:
        """How many tokens are left (a count); consumes them, a block at a time."""
        count = len(self._buf) - self._k
        self._buf, self._k = [], 0
        while self._fill():
            count += len(self._buf)
            self._buf = []
        self.taken += count
        return count

    def floats(self, n: int) -> FloatArray:
        """The next `n` tokens as float64 (as ``np.array(tokens, dtype=np.float64)`` converts
        them), consumed.

        Raises:
            TooFewTokens: fewer than `n` tokens are left (checked first, as when every
                token was split before any was converted); the stream is then consumed.
            NotANumber: a token is not a number (the first of them).
        """
        buf, k = self._buf, self._k
        if len(buf) - k >= n:  # the common case: all of them in the block split already
            chunk = buf[k:k + n] if k or n < len(buf) else buf
            try:
                out: FloatArray = convert(chunk)
            except ValueError:
                self._not_a_number(chunk, 0, n)
            self._k = k + n
            self.taken += n
            return out
        # n tokens take at least 2n - 1 bytes: a count the data cannot hold allocates nothing
        if len(buf) - k + (len(self.data) - self._pos + 1) // 2 < n:
            raise TooFewTokens(self.count_rest())
        out = np.empty(n, dtype=np.float64)
        done = 0
        while done < n:
            block = self._block_numbers(n - done)
            if block is not None:
                out[done:done + block.size] = block
                self.taken += block.size
                done += block.size
                continue
            if self._k >= len(self._buf) and not self._fill():
                raise TooFewTokens(done)
            buf, k = self._buf, self._k
            m = min(n - done, len(buf) - k)
            chunk = buf[k:k + m] if k or m < len(buf) else buf
            try:
                out[done:done + m] = convert(chunk)
            except ValueError:
                self._not_a_number(chunk, done, n)
            self._k = k + m
            self.taken += m
            done += m
        return out

    def _not_a_number(self, chunk: list[bytes], done: int, n: int) -> NoReturn:
        """Raise for `chunk`, the next tokens (the `done` before them converted already)."""
        j = first_non_number(chunk, 0, len(chunk))
        assert j is not None, "numpy refused a token that float() reads"
        first = self.taken
        have = done + self.count_rest()
        if have < n:
            raise TooFewTokens(have)
        raise NotANumber(first + j)


def describe_token(token: bytes) -> str:
    """A short printable rendering of a token for error messages."""
    text = token[:40].decode("latin-1")
    return repr(text + ("..." if len(token) > 40 else ""))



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
