"""The fuzzing engine: mutations of real photometric files, one input's outcome, shrinking.

Used by the long run, benchmarks/fuzz.py (its command line, worker processes and report), and
by the CI-sized runs of tests/formats/test_fuzz.py, which import it as a plain module (pytest puts
benchmarks/ on sys.path: ``pythonpath`` in pyproject.toml; a script in benchmarks/ has it there
already).

Every input is a corpus file (corpus/ and extra/, MANIFEST.tsv skipped) with one to three
mutations applied (:data:`MUTATIONS`, each a function ``(data, rng) -> data``): bit flips and
byte overwrites, truncation, duplicated, deleted and swapped lines, huge and negative counts
(format-aware: the IES counts after TILT, the EULUMDAT Ityp, Isym, Mc, Ng and lamp-set lines),
NaN, infinity and subnormals, number tweaks and swaps, wrong separators, mixed encodings, stray
tokens, a tiny grid of notable angles under the file's own header (``regrid``), TILT=<file>
references, splices of another file (:func:`mutate`).

The outcome of an input (:func:`check`) is one of: parsed, a :class:`usdies.UsdiesError` (a
clean refusal), a crash (any other exception), an invalid result (the profile breaks the
model's promises, the flux is not finite and >= 0, or a bake's figures are not finite), or a
timeout (a hang). Only the first two may ever happen. Input ``i`` of seed ``s`` is a pure
function of ``(s, i)`` and the corpus (:func:`make_input`); :func:`shrink` reduces a failing
input to a minimal one by delta debugging.
"""

from __future__ import annotations

import contextlib
import math
import os
import random
import re
import signal
import time
import traceback
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import usdies
from usdies.formats import format_for_path

ROOT = Path(__file__).resolve().parent.parent
DEFAULT = ROOT.parent / "shared" / "photometry"

Mutation = Callable[[bytes, random.Random], bytes]

MAX_GROWTH = 4 * 1024 * 1024
"""Mutations that grow a file stop growing it past this many bytes."""


# -- seed files ------------------------------------------------------------------------------
def seed_files(root: Path = DEFAULT) -> list[Path]:
    """Every photometric file of corpus/ and extra/ (MANIFEST.tsv skipped), sorted."""
    out: list[Path] = []
    for sub in ("corpus", "extra"):
        folder = root / sub
        if folder.is_dir():
            out += sorted(p for p in folder.glob("*/*")
                          if p.is_file() and p.name != "MANIFEST.tsv")
    return out


def format_of(path: Path | str) -> str:
    """The format name read_profile is told for a seed file: by its suffix (the registry's)."""
    return format_for_path(str(path)) or "ies"


# -- helpers ---------------------------------------------------------------------------------
_NUM_RE = re.compile(rb"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?")
_TILT_RE = re.compile(rb"(?im)^[ \t]*TILT[ \t]*=[^\n]*\n?")


def _lines(data: bytes) -> list[bytes]:
    """Lines with their endings kept (so joining gives the data back)."""
    return data.splitlines(keepends=True) or [b""]


def _numbers(data: bytes, lo: int = 0, hi: int | None = None) -> list[tuple[int, int]]:
    """(start, end) spans of the numbers in data[lo:hi]."""
    return [m.span() for m in _NUM_RE.finditer(data, lo, len(data) if hi is None else hi)]


def _pick_number(data: bytes, rng: random.Random) -> tuple[int, int] | None:
    """The span of one number of the file; big files are searched in a random window."""
    if len(data) > 65536:
        lo = rng.randrange(len(data) - 32768)
        spans = _numbers(data, lo, lo + 32768)[1:]   # the first may be cut by the window
    else:
        spans = _numbers(data)
    return rng.choice(spans) if spans else None


def _replace(data: bytes, span: tuple[int, int], new: bytes) -> bytes:
    return data[:span[0]] + new + data[span[1]:]


def count_fields(data: bytes) -> list[tuple[int, int]]:
    """Spans of the numbers that declare counts, types and sizes, if the data looks like a
    file of either format: IES lamps, vertical and horizontal counts, photometric and units
    type (and the TILT=INCLUDE count); EULUMDAT Ityp, Isym, Mc, Ng, the lamp-set count and
    the first set's lamp count."""
    m = _TILT_RE.search(data)
    if m is not None:
        spans = _numbers(data, m.end(), min(len(data), m.end() + 4096))
        if m.group(0).upper().replace(b" ", b"").startswith(b"TILT=INCLUDE") and len(spans) > 2:
            tilt_count = spans[1]
            try:
                n = int(float(data[tilt_count[0]:tilt_count[1]]))
            except (ValueError, OverflowError):
                n = 0
            skip = 2 + 2 * max(0, min(n, 1000))
            head = spans[skip:skip + 13]
            return [tilt_count] + [head[k] for k in (0, 3, 4, 5, 6) if k < len(head)]
        return [spans[k] for k in (0, 3, 4, 5, 6) if k < len(spans)]
    out: list[tuple[int, int]] = []
    pos = 0
    for i, line in enumerate(_lines(data[:65536])[:28]):
        if i in (1, 2, 3, 5, 25, 26):
            spans = _numbers(data, pos, pos + len(line))
            if spans:
                out.append(spans[0])
        pos += len(line)
    return out


def _pick_count(data: bytes, rng: random.Random) -> tuple[int, int] | None:
    spans = count_fields(data)
    if spans and rng.random() < 0.8:
        return rng.choice(spans)
    return _pick_number(data, rng)


# -- the mutations ---------------------------------------------------------------------------
_INTERESTING = b"\x00\xff\x1a\x80\x9f-+.,eE \t\r\n0123456789[]=;"


def flip_bits(data: bytes, rng: random.Random) -> bytes:
    """Flip one to eight random bits."""
    if not data:
        return bytes([rng.randrange(256)])
    b = bytearray(data)
    for _ in range(rng.randint(1, 8)):
        i = rng.randrange(len(b))
        b[i] ^= 1 << rng.randrange(8)
    return bytes(b)


def set_bytes(data: bytes, rng: random.Random) -> bytes:
    """Overwrite one to four bytes with bytes that matter to a tokeniser."""
    if not data:
        return bytes([rng.choice(_INTERESTING)])
    b = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        b[rng.randrange(len(b))] = rng.choice(_INTERESTING)
    return bytes(b)


def truncate(data: bytes, rng: random.Random) -> bytes:
    """Cut the file anywhere (often near its end, as interrupted downloads do)."""
    if not data:
        return data
    if rng.random() < 0.5:
        return data[:rng.randrange(len(data))]
    return data[:max(0, len(data) - rng.randint(1, 64))]


def duplicate_line(data: bytes, rng: random.Random) -> bytes:
    """Repeat a line or a run of lines, once or many times."""
    lines = _lines(data)
    i = rng.randrange(len(lines))
    j = min(len(lines), i + rng.choice((1, 1, 1, 2, 5, 20)))
    chunk = b"".join(lines[i:j])
    if chunk and not chunk.endswith((b"\n", b"\r")):
        chunk += b"\n"
    times = rng.choice((1, 1, 1, 2, 10, 1000))
    times = max(1, min(times, MAX_GROWTH // max(1, len(chunk))))
    return b"".join(lines[:j]) + chunk * times + b"".join(lines[j:])


def delete_line(data: bytes, rng: random.Random) -> bytes:
    """Delete a line or a run of lines."""
    lines = _lines(data)
    i = rng.randrange(len(lines))
    j = min(len(lines), i + rng.choice((1, 1, 1, 2, 3, 10, 100)))
    return b"".join(lines[:i] + lines[j:])


def swap_lines(data: bytes, rng: random.Random) -> bytes:
    """Exchange two lines (angles out of order, header fields in the wrong place)."""
    lines = _lines(data)
    if len(lines) < 2:
        return data
    i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
    a, b = lines[i].rstrip(b"\r\n"), lines[j].rstrip(b"\r\n")
    lines[i], lines[j] = b + lines[i][len(a):], a + lines[j][len(b):]
    return b"".join(lines)


_HUGE = (b"1000000000", b"2147483647", b"2147483648", b"4294967297", b"9223372036854775808",
         b"1e9", b"1e18", b"1e308", b"1.7976931348623157e308", b"99999999999999999999999999",
         b"100001", b"100000", b"10000001", b"3163", b"65536", b"1e5", b"100000.0",
         b"1000000000.5", b"1" + b"0" * 400)


def huge_count(data: bytes, rng: random.Random) -> bytes:
    """Replace a count (or another number) with a huge one: 10^9 angles, 2^31, 2^63, 1e308."""
    span = _pick_count(data, rng)
    return data if span is None else _replace(data, span, rng.choice(_HUGE))


_NEGATIVE = (b"-1", b"-0", b"-2", b"-1000000000", b"-2147483649", b"-1e308", b"-0.0",
             b"-9223372036854775809", b"-100001", b"-3")


def negative_count(data: bytes, rng: random.Random) -> bytes:
    """Replace a count (or another number) with a negative one."""
    span = _pick_count(data, rng)
    return data if span is None else _replace(data, span, rng.choice(_NEGATIVE))


_NONFINITE = (b"nan", b"NaN", b"-nan", b"inf", b"-inf", b"Infinity", b"-Infinity", b"INF",
              b"1e999", b"-1e999", b"1e-400", b"5e-324", b"nan(0x1)", b"1.#INF", b"1.#QNAN")


def nan_inf(data: bytes, rng: random.Random) -> bytes:
    """Replace a number (a count, an angle, a candela value) with NaN, infinity or a
    subnormal."""
    span = _pick_count(data, rng) if rng.random() < 0.3 else _pick_number(data, rng)
    return data if span is None else _replace(data, span, rng.choice(_NONFINITE))


def tweak_number(data: bytes, rng: random.Random) -> bytes:
    """Change a number slightly or oddly: 0, +-1, x10, an exponent, underscores, '3.0',
    leading zeros, a lone sign or dot, hexadecimal."""
    span = _pick_count(data, rng) if rng.random() < 0.3 else _pick_number(data, rng)
    if span is None:
        return data
    tok = data[span[0]:span[1]]
    try:
        x = float(tok)
    except ValueError:
        x = 0.0
    choices = [b"0", b"1", b"2", b"3", b"4", b"-", b".", b"+", b"1e", b"e5", b"0x10", b"1_000",
               b"--1", b"1..2", b"1e+", b"00" + tok, tok + b".0", tok + b"e0", tok + b"e-5",
               tok + b"e5",
               b"+" + tok, tok + tok, repr(x * 10).encode(), repr(x / 10).encode(),
               repr(x + 1).encode(), repr(x - 1).encode(), repr(-x).encode(),
               repr(math.nextafter(x, math.inf)).encode(), b"1e-300", b"180.0000001",
               b"360.000001", b"90", b"-90", b"0.0000001"]
    return _replace(data, span, rng.choice(choices))


def swap_numbers(data: bytes, rng: random.Random) -> bytes:
    """Exchange two numbers near each other (angles out of order, counts swapped)."""
    if len(data) > 65536:
        lo = rng.randrange(len(data) - 32768)
        spans = _numbers(data, lo, lo + 32768)[1:]
    else:
        spans = _numbers(data)
    if len(spans) < 2:
        return data
    i = rng.randrange(len(spans))
    j = min(len(spans) - 1, max(0, i + rng.choice((-3, -2, -1, 1, 2, 3, 10, 50))))
    a, b = sorted((spans[i], spans[j]))
    if a == b:
        return data
    return (data[:a[0]] + data[b[0]:b[1]] + data[a[1]:b[0]] + data[a[0]:a[1]] + data[b[1]:])


def wrong_separator(data: bytes, rng: random.Random) -> bytes:
    """Separators a writer got wrong, in the whole file or a stretch of it: commas for blanks
    and back, decimal commas, semicolons, lines joined or split, tabs, other line endings."""
    swaps = ((b" ", b","), (b",", b" "), (b".", b","), (b",", b"."), (b" ", b";"),
             (b"\n", b" "), (b" ", b"\n"), (b" ", b"\t"), (b"\r\n", b"\n"), (b"\n", b"\r\n"),
             (b"\n", b"\r"), (b"\r\n", b"\r"), (b"\n", b"\n\n"), (b" ", b""), (b"\n", b""),
             (b"\n", b" ,\n"), (b" ", b", "), (b".", b""))
    old, new = rng.choice(swaps)
    if rng.random() < 0.5 or len(data) < 16:
        out = data.replace(old, new)
    else:
        i = rng.randrange(len(data))
        j = min(len(data), i + rng.choice((16, 64, 256, 4096)))
        out = data[:i] + data[i:j].replace(old, new) + data[j:]
    return out if len(out) <= MAX_GROWTH else data


def mixed_encoding(data: bytes, rng: random.Random) -> bytes:
    """Encodings mixed up: UTF-16 (either order, with or without BOM, cut to an odd length,
    only half of it), BOMs in odd places, cp1252 and invalid UTF-8 bytes, NUL and ctrl-Z."""
    k = rng.randrange(11)
    text = data.decode("latin-1")
    if k == 0:
        enc = rng.choice(("utf-16", "utf-16-le", "utf-16-be"))
        out = text.encode(enc)
        if rng.random() < 0.3:
            out = out[:-1]                          # odd length
        return out
    if k == 1:                                      # UTF-16 BOM, then half of it UTF-16
        cut = rng.randrange(len(text) + 1)
        return b"\xff\xfe" + text[:cut].encode("utf-16-le") + text[cut:].encode("latin-1")
    if k == 2:
        return b"\xef\xbb\xbf" + data
    i = rng.randrange(len(data) + 1)
    insert = {
        3: b"\xef\xbb\xbf",                         # a BOM mid-file
        4: bytes(rng.randrange(0x80, 0x100) for _ in range(rng.randint(1, 6))),   # cp1252
        5: rng.choice((b"\xc3", b"\xe2\x82", b"\xed\xa0\x80", b"\xf8\x88\x80\x80\x80")),
        6: b"\x00" * rng.randint(1, 8),
        7: b"\x1a",
        8: "\u00b0\u00e9\u2013\u00b5".encode(rng.choice(("utf-8", "cp1252", "utf-16-le"))),
        9: b"\xff\xfe",
        10: b"\r",
    }[k]
    return data[:i] + insert + data[i:]


def insert_token(data: bytes, rng: random.Random) -> bytes:
    """Insert a stray token: a number, a word, a keyword line, a TILT line."""
    tok = rng.choice((b" 0 ", b" 1 ", b" -1 ", b" x ", b" 1e400 ", b"\nTILT=NONE\n",
                      b"\nTILT=INCLUDE\n", b"\n[MORE] x\n", b"\n[TEST]\n", b" , ", b"\n\n",
                      b"\nIESNA:LM-63-2002\n", b" 12345678901234567890 ", b"\t"))
    i = rng.randrange(len(data) + 1)
    return data[:i] + tok + data[i:]


def splice(data: bytes, rng: random.Random, donors: Sequence[bytes] = ()) -> bytes:
    """Replace the tail (or a middle stretch) with part of another file."""
    if not donors:
        return truncate(data, rng)
    other = rng.choice(donors)
    i = rng.randrange(len(data) + 1)
    j = rng.randrange(len(other) + 1)
    return (data[:i] + other[j:])[:MAX_GROWTH]


_V_C = (0.0, 0.5, 5.0, 45.0, 89.9, 90.0, 90.1, 135.0, 179.9, 180.0)
_H_C = (0.0, 1e-7, 0.2, 45.0, 89.9999995, 90.0, 90.0000005, 135.0, 180.0, 225.0, 270.0,
        345.0, 355.0, 359.9999995, 360.0)
_AB = (-90.0, -89.9, -45.0, -1e-7, 0.0, 0.1, 45.0, 89.9, 90.0)
_CD = (0.0, 0.0, 1.0, 100.0, 1e-300, 5e-324, 1e15, 1234.5)


def _fmt(x: float) -> bytes:
    return repr(float(x)).encode()


def _tiny_grid(rng: random.Random, vals: Sequence[float], most: int) -> list[float]:
    return sorted(rng.sample(list(vals), rng.randint(1, min(most, len(vals)))))


def regrid(data: bytes, rng: random.Random) -> bytes:
    """Keep the file's header, write a tiny grid of notable angles after it: one to four
    angles on each axis (0, 90, 359.9999995, -90, 1e-7...), any photometric type or symmetry
    indicator, candela of 0, 1e-300 or 1e15. Edge cases of symmetry and integration that
    real files rarely reach."""
    m = _TILT_RE.search(data)
    if m is not None:                                       # IES
        spans = _numbers(data, m.end(), min(len(data), m.end() + 4096))
        if not m.group(0).upper().replace(b" ", b"").startswith(b"TILT=NONE") or \
                len(spans) < 13:
            return data
        head = [data[a:b] for a, b in spans[:13]]
        ptype = rng.choice((1, 1, 2, 3))
        v = _tiny_grid(rng, _V_C if ptype == 1 else _AB, 4)
        h = _tiny_grid(rng, _H_C if ptype == 1 else _AB, 4)
        head[3], head[4], head[5] = b"%d" % len(v), b"%d" % len(h), b"%d" % ptype
        cd = [rng.choice(_CD) for _ in range(len(v) * len(h))]
        body = b" ".join(head + [_fmt(x) for x in (*v, *h, *cd)])
        return data[:m.end()] + body + b"\n"
    lines = _lines(data)                                    # EULUMDAT
    try:
        nsets = int(lines[25])
    except (IndexError, ValueError):
        return data
    keep = 26 + 6 * nsets + 10
    if not 0 <= nsets <= 20 or len(lines) < keep:
        return data
    isym = rng.randrange(5)
    mc = rng.choice((1, 2, 4, 8, 12)) if isym in (0, 1) else rng.choice((4, 8, 12))
    c = sorted(rng.sample(range(360), mc)) if rng.random() < 0.5 else \
        [i * 360.0 / mc for i in range(mc)]
    g = _tiny_grid(rng, _V_C, 4)
    stored = {0: mc, 1: 1, 2: mc // 2 + 1, 3: mc // 2 + 1, 4: mc // 4 + 1}[isym]
    eol = b"\r\n" if lines[0].endswith(b"\r\n") else b"\n"
    head = [ln.rstrip(b"\r\n") for ln in lines[:keep]]
    head[2], head[3], head[5] = b"%d" % isym, b"%d" % mc, b"%d" % len(g)
    values = [rng.choice(_CD) for _ in range(stored * len(g))]
    return eol.join(head + [_fmt(x) for x in (*c, *g, *values)]) + eol


_TILT_NAMES = (b"tilt.dat", b"TILT.DAT", b"Tilt.Dat", b"missing.dat", b"../tilt.dat",
               b"/etc/hostname", b"sub/tilt.dat", b"", b".", b"..", b"tilt.dat\x00x",
               b"INCLUDE", b"include", b"none", b"input.ies", b"input.ldt")


def tilt_reference(data: bytes, rng: random.Random) -> bytes:
    """Point the TILT= line at a file: the tilt file beside the input, a case variant, a
    missing one, one outside the folder, the input itself, odd names."""
    m = _TILT_RE.search(data)
    if m is None:
        return data
    line = b"TILT=" + rng.choice(_TILT_NAMES) + (b"\r\n" if m.group(0).endswith(b"\r\n")
                                                 else b"\n")
    return data[:m.start()] + line + data[m.end():]


MUTATIONS: dict[str, Mutation] = {
    "flip_bits": flip_bits,
    "set_bytes": set_bytes,
    "truncate": truncate,
    "duplicate_line": duplicate_line,
    "delete_line": delete_line,
    "swap_lines": swap_lines,
    "huge_count": huge_count,
    "negative_count": negative_count,
    "nan_inf": nan_inf,
    "tweak_number": tweak_number,
    "swap_numbers": swap_numbers,
    "wrong_separator": wrong_separator,
    "mixed_encoding": mixed_encoding,
    "insert_token": insert_token,
    "regrid": regrid,
    "tilt_reference": tilt_reference,
}
"""Every mutation by name (``splice`` needs donors and is applied by :func:`mutate`)."""


def mutate(data: bytes, rng: random.Random, *, donors: Sequence[bytes] = (),
           kinds: list[str] | None = None) -> bytes:
    """One to three mutations of `data`, chosen with `rng`; their names are appended to
    `kinds` when given."""
    names = [*MUTATIONS, "splice"] if donors else list(MUTATIONS)
    for _ in range(rng.choice((1, 1, 1, 2, 2, 3))):
        name = rng.choice(names)
        data = splice(data, rng, donors) if name == "splice" else MUTATIONS[name](data, rng)
        if kinds is not None:
            kinds.append(name)
    return data


# -- running one input -----------------------------------------------------------------------
@dataclass
class Outcome:
    """What one input did."""

    status: str
    """``parsed``, ``usdies-error``, ``crash`` (an exception that is not a UsdiesError),
    ``invalid`` (parsed, but the flux is not a finite number >= 0) or ``timeout`` (a hang)."""
    seconds: float
    """Wall time of read_profile + luminous_flux (+ bake_profile), seconds."""
    error: str | None = None
    """``Type: message`` of the exception, or what is wrong with the result."""
    traceback: str | None = None
    """Traceback of a crash."""
    flux: float | None = None
    """The exact flux of a parsed profile, lumens."""
    baked: bool = False
    """True when the profile was baked (whatever the bake's outcome)."""
    stage: str = "read"
    """Where the outcome was decided: ``read``, ``flux`` or ``bake``."""
    runtime_warnings: list[str] = field(default_factory=list)
    """Messages of the RuntimeWarnings (numpy overflow, invalid value...) raised on the way."""
    values: int = 0
    """Candela values of the profile read (0 when the input did not parse): what the cost of
    reading, integrating and baking it may grow with."""


def profile_problems(profile: usdies.PhotometricProfile) -> list[str]:
    """What a parsed profile breaks of the model's promises (see PhotometricProfile): angle
    arrays finite and strictly increasing, candela (H, V), finite and >= 0, TILT factors
    finite and >= 0. Empty when it keeps them all."""
    import numpy as np

    out: list[str] = []
    v, h, c = profile.vertical_angles, profile.horizontal_angles, profile.candela
    for name, a in (("vertical", v), ("horizontal", h)):
        if a.ndim != 1 or a.size == 0 or not np.isfinite(a).all():
            out.append(f"{name} angles are not a finite non-empty vector")
        elif a.size > 1 and not (np.diff(a) > 0).all():
            out.append(f"{name} angles do not increase")
    if c.shape != (h.size, v.size):
        out.append(f"candela has shape {c.shape}, expected {(h.size, v.size)}")
    elif not (np.isfinite(c).all() and (c >= 0).all()):
        out.append("candela values are not all finite and >= 0")
    t = profile.tilt
    if t is not None and not (np.isfinite(t.factors).all() and (t.factors >= 0).all()):
        out.append("TILT factors are not all finite and >= 0")
    return out


class Timeout(BaseException):
    """An input ran past the time limit (a hang: catastrophic backtracking, a runaway loop)."""


def _alarm(signum: int, frame: object) -> None:
    raise Timeout(signum)


CPU_BACKSTOP = 10.0
"""With ``cpu=True``, :func:`check` also stops an input after this many times its timeout of
wall-clock time: a wait that burns no CPU (a read that blocks) is a hang too."""


def check(data: bytes, fmt: str | None, *, strict: bool = False, bake_to: str | None = None,
          bake_layout: str = "1d", timeout: float = 0.0, folder: str | None = None,
          suffix: str = ".ies", tilt: bytes | None = None, cpu: bool = False) -> Outcome:
    """Read `data` as `fmt` (None: detect), integrate the flux and, with `bake_to`, bake it
    there (``1d`` auto-sized, or ``2d`` at a forced 16 x 8). With `folder` the data are
    written there as ``input<suffix>`` (beside `tilt` as ``tilt.dat``) and read by path, so
    that TILT=<file> lookups and detection by suffix run too. With `timeout` (seconds, main
    thread only) an input that runs longer is stopped and reported as ``timeout``: seconds of
    wall-clock time, or with `cpu` seconds of this process's CPU time (what the tests use: a
    loaded machine stretches wall-clock time, not CPU time; :data:`CPU_BACKSTOP` times the
    timeout of wall-clock time still stops an input that waits)."""
    source: bytes | str = data
    if folder is not None:
        source = os.path.join(folder, "input" + suffix)
        with open(source, "wb") as fh:
            fh.write(data)
        tilt_path = os.path.join(folder, "tilt.dat")
        if tilt is None:
            if os.path.exists(tilt_path):
                os.remove(tilt_path)
        else:
            with open(tilt_path, "wb") as fh:
                fh.write(tilt)
    stage = "read"
    baked = False
    values = 0
    flux: float | None = None
    error: str | None = None
    tb: str | None = None
    timers: list[tuple[int, signal.Signals, float]] = []
    if timeout > 0:
        timers = [(signal.ITIMER_REAL, signal.SIGALRM, CPU_BACKSTOP * timeout if cpu
                   else timeout)]
        if cpu:
            timers.append((signal.ITIMER_PROF, signal.SIGPROF, timeout))
    previous = [(sig, signal.signal(sig, _alarm)) for _, sig, _ in timers]
    for which, _, seconds in timers:
        signal.setitimer(which, seconds)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        try:
            profile = usdies.read_profile(source, format=fmt, strict=strict)
            values = int(profile.candela.size)
            problems = profile_problems(profile)
            stage = "flux"
            flux = usdies.luminous_flux(profile).value
            if not (math.isfinite(flux) and flux >= 0):
                problems.append(f"luminous flux is {flux!r}, expected a finite number >= 0")
            if bake_to is not None and not problems:
                stage = "bake"
                baked = True
                if bake_layout == "2d":
                    r = usdies.bake_profile(profile, bake_to, layout="2d", size=8)
                else:
                    r = usdies.bake_profile(profile, bake_to, layout="1d")
                if not (math.isfinite(r.error) and math.isfinite(r.max_intensity)
                        and r.max_intensity > 0):
                    problems.append(f"bake error {r.error!r}, max intensity "
                                    f"{r.max_intensity!r}: expected finite, > 0")
        except usdies.UsdiesError as exc:
            status, error = "usdies-error", f"{type(exc).__name__}: {exc}"
        except Exception as exc:  # the point of fuzzing: anything else is a crash
            status, error = "crash", f"{type(exc).__name__}: {exc}"
            tb = traceback.format_exc()
        except Timeout as exc:
            limit = f"{timeout:g} s of CPU time" if exc.args == (signal.SIGPROF,) else \
                f"{timers[0][2]:g} s"
            status, error = "timeout", f"Timeout: still running after {limit}"
            tb = traceback.format_exc()
        else:
            status = "parsed"
        finally:
            for which, _, _ in timers:
                signal.setitimer(which, 0)
            for sig, handler in previous:
                signal.signal(sig, handler)
    seconds = time.perf_counter() - t0
    if status == "parsed" and problems:
        status, error = "invalid", "; ".join(problems)
    msgs = [f"{w.message} ({os.path.basename(w.filename)}:{w.lineno})" for w in caught
            if issubclass(w.category, RuntimeWarning)]
    return Outcome(status, seconds, error, tb, flux, baked, stage, msgs, values)


@dataclass(frozen=True)
class Input:
    """One fuzz input, rebuilt from (seed, index) alone."""

    index: int
    seed_file: str
    """The corpus file it was made from, relative to the photometry folder."""
    kinds: tuple[str, ...]
    """The mutations applied, in order."""
    data: bytes
    format: str | None
    """The format read_profile is told (None: let it detect)."""
    strict: bool
    bake: bool
    """Whether to bake the profile if it parses."""
    bake_layout: str
    by_path: bool = False
    """Read from a file (with `tilt` beside it) instead of bytes."""
    suffix: str = ".ies"
    tilt: bytes | None = None

    @property
    def kind(self) -> str:
        return "+".join(self.kinds)


def make_input(seed: int, index: int, files: Sequence[Path], contents: Sequence[bytes],
               root: Path = DEFAULT, bake_every: int = 20) -> Input:
    """Input `index` of a run with `seed`: a pure function of both (and of the corpus)."""
    rng = random.Random(f"usdies-fuzz:{seed}:{index}")
    k = rng.randrange(len(files))
    kinds: list[str] = []
    data = mutate(contents[k], rng, donors=contents, kinds=kinds)
    fmt: str | None = None if rng.random() < 0.15 else format_of(files[k])
    strict = rng.random() < 0.1
    bake = bake_every > 0 and rng.randrange(bake_every) == 0
    layout = rng.choice(("1d", "2d"))
    by_path = rng.random() < 0.1
    tilt = None
    if by_path and rng.random() < 0.8:
        tilt = b"1\n3\n0 45 90\n1.0 0.9 0.8\n"
        if rng.random() < 0.5:
            tilt = mutate(tilt, rng)
    try:
        rel = str(files[k].relative_to(root))
    except ValueError:
        rel = str(files[k])
    return Input(index, rel, tuple(kinds), data, fmt, strict, bake, layout, by_path,
                 files[k].suffix, tilt)


# -- shrinking -------------------------------------------------------------------------------
def _ddmin(parts: list[bytes], still_fails: Callable[[list[bytes]], bool]) -> list[bytes]:
    """Zeller's delta debugging: a 1-minimal sublist of `parts` that still fails."""
    n = 2
    while len(parts) >= 2:
        chunk = max(1, len(parts) // n)
        subsets = [parts[i:i + chunk] for i in range(0, len(parts), chunk)]
        reduced = False
        for i in range(len(subsets)):
            complement = [p for j, s in enumerate(subsets) if j != i for p in s]
            if still_fails(complement):
                parts, n, reduced = complement, max(n - 1, 2), True
                break
        if not reduced:
            if n >= len(parts):
                break
            n = min(len(parts), 2 * n)
    return parts


def shrink(data: bytes, fails: Callable[[bytes], bool], *, max_tests: int = 20_000) -> bytes:
    """The smallest input found that still `fails`: delta debugging over lines, then over
    tokens, then over bytes (when small), then each number replaced by 0, 1, 2 or 9 where
    it still fails. At most `max_tests` candidates are tried."""
    tests = 0

    def ok(candidate: bytes) -> bool:
        nonlocal tests
        tests += 1
        return tests <= max_tests and fails(candidate)

    if not fails(data):
        raise ValueError("the input does not fail to begin with")
    lines = _ddmin(data.splitlines(keepends=True), lambda p: ok(b"".join(p)))
    data = b"".join(lines)
    tokens = re.split(rb"(?<=[ \t,\n])", data)
    data = b"".join(_ddmin(tokens, lambda p: ok(b"".join(p))))
    if len(data) <= 4096:
        data = b"".join(_ddmin([bytes([c]) for c in data], lambda p: ok(b"".join(p))))
    for simpler in (b"0", b"1", b"2", b"9"):
        i = 0
        while True:
            spans = _numbers(data)
            if i >= len(spans):
                break
            a, b = spans[i]
            if data[a:b] != simpler:
                candidate = data[:a] + simpler + data[b:]
                if ok(candidate):
                    data = candidate
            i += 1
    return data


def same_failure(fmt: str | None, reference: Outcome) -> Callable[[bytes], bool]:
    """A predicate for :func:`shrink`: the candidate fails as `reference` did (the same
    status and exception type, raised in the same usdies function)."""
    def where(o: Outcome) -> tuple[str, str | None, str]:
        frames = re.findall(r'File "[^"]*usdies[^"]*", line \d+, in (\w+)', o.traceback or "")
        return o.status, (o.error or "").split(":", 1)[0], frames[-1] if frames else ""

    want = where(reference)

    def fails(candidate: bytes) -> bool:
        return where(check(candidate, fmt, timeout=5.0)) == want

    return fails


# -- large inputs ----------------------------------------------------------------------------
def large_inputs() -> dict[str, tuple[bytes, str]]:
    """Inputs (data, format) that the readers once took seconds or minutes on, each a crash
    the fuzzer found: a Python loop over every byte or token of a large file on an error
    path, a quadratic or exponential regex on a long header line. The long run reports how
    long reading each takes (under 1 s each); tests/formats/test_ies_reader.py asserts that the time
    grows linearly with their size, which a loaded machine cannot fail."""
    return {
        "ies-trailing-data-8mb": (b"TILT=NONE\n1 1000 1 1 1 1 2 0 0 0 1 1 0\n0\n0\n10\n"
                                  + b"1.5 " * 2_000_000, "ies"),
        "ies-bad-number-at-the-end-4mb": (b"TILT=NONE\n1 1000 1 100000 20 1 2 0 0 0 1 1 0\n"
                                          + b"0 " * (100_020 + 2_000_000 - 1) + b"x\n", "ies"),
        "ies-keyword-line-200k-blanks": (b"[TEST]a" + b" " * 200_000 + b"b\nTILT=NONE\n",
                                         "ies"),
        "ies-tilt-line-200k-blanks": (b"TILT=a" + b" " * 200_000 + b"b\n", "ies"),
        "ies-numeric-looking-header-line": (b" ".join([b"10"] * 40) + b" x\n", "ies"),
    }


def read_seconds(data: bytes, fmt: str, repeats: int = 3) -> float:
    """The shortest of `repeats` wall-clock times of reading `data` (a UsdiesError counts as
    read: these inputs are errors)."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        with contextlib.suppress(usdies.UsdiesError):
            usdies.read_profile(data, format=fmt)
        best = min(best, time.perf_counter() - t0)
    return best
