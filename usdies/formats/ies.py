"""IES LM-63 photometric files: every header version from 1986 to 2019, read and written.

Reading follows ANSI/IES LM-63 (1986, 1991, 1995, 2002, 2019) and the variations found in real
files: no version line (1986) or a vendor first line, keyword and label lines, ``TILT=NONE``,
``TILT=INCLUDE`` and ``TILT=<file>``, values wrapping anywhere with blanks, tabs or commas between
them, integers written as ``3.0``, trailing tokens, and any line ending and 8-bit encoding.

The candela scale is multiplier x ballast factor, times the ballast-lamp photometric factor only
for files older than LM-63-1995 (whose 12th number means something else: "future use" in 1995
and 2002, the file generation type in 2019, which is recorded and never multiplied).

Over 600 lines because a format is one module (its sniffer, reader, TILT lookups and writer);
what every format shares is in the modules beside it (source, text, report, tokens, numbers,
checks, candela).
"""

from __future__ import annotations

import functools
import math
import os
import re
from collections.abc import Iterator
from typing import NoReturn

import numpy as np

from ..errors import UsdiesError, WriteError
from ..luminaire import keyword_luminaire
from ..profile import (
    Diagnostic,
    FloatArray,
    LengthUnit,
    Multipliers,
    PhotometricProfile,
    PhotometricType,
    Severity,
    Symmetry,
    Tilt,
    horizontal_symmetry,
    luminous_opening,
    readonly,
)
from .candela import CandelaWords, RawCandela, finish_candela, scaled_if_clean
from .checks import (
    angle_pair_ok,
    check_angles,
    check_finite,
    plain_numbers,
    reduce_max,
    reduce_min,
)
from .limits import MAX_ANGLES, MAX_CANDELA, MAX_LINE_CHARS, MAX_VALUES
from .numbers import first_non_number
from .registry import Format, register_format
from .report import Reporter
from .source import Source, load_source, read_beside, real_path
from .text import decode_line, empty_message, normalise
from .tokens import (
    BLANKS,
    NotANumber,
    Tokens,
    TooFewTokens,
    describe_token,
    nth_token,
    token_at,
)

__all__ = ["FORMAT", "inline_tilt", "read_ies", "sniff_ies", "write_ies"]

_VERSION_RE = re.compile(
    r"^\s*(?:IESNA|IES)\s*(?::\s*(?:LM-?63-?)?\s*(\d{2,4})?|(\d{2,4}))?", re.IGNORECASE)
# Every pattern here runs in linear time on any line (lines are up to MAX_LINE_CHARS long): no
# lazy group before a trailing \s*$ (quadratic on long blank runs; values are stripped in
# Python instead), and one way only to match a number (``\d+\.?\d*`` splits "10" two ways,
# exponential in the numbers on a line that finally fails to match).
_KEYWORD_RE = re.compile(r"^\s*\[([^\]]*)\](.*)$")
_KEYWORD_LINES_RE = re.compile(r"^\[([^\]\n]*)\]([^\n]*)$", re.MULTILINE)
"""Lines of nothing but a keyword line each (see _Reader._keyword_header)."""
_TILT_RE = re.compile(rb"^\s*TILT\s*=(.*)$", re.IGNORECASE)
_SEPARATORS = BLANKS + b","
_NUMBER = rb"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
_NUMERIC_LINE_RE = re.compile(rb"^\s*" + _NUMBER + rb"(?:[\s,]+" + _NUMBER + rb")*[\s,]*$")
_VERSION_START_RE = re.compile(r"^\s*IES(NA)?\s*(:|\d)", re.IGNORECASE)
_FEET = 0.3048
_PHOTOMETRIC_TYPES = {1: PhotometricType.C, 2: PhotometricType.B, 3: PhotometricType.A}
_ANGLE_RANGES = {
    PhotometricType.C: ((0.0, 180.0), (0.0, 360.0)),
    PhotometricType.B: ((-90.0, 90.0), (-90.0, 90.0)),
    PhotometricType.A: ((-90.0, 90.0), (-90.0, 90.0)),
}
"""(vertical, horizontal) angle ranges, degrees, by photometric type."""
_WORDS = CandelaWords(
    value="candela value", unit="", noun="candela", scale="candela scale {0:g}",
    overflow=f"candela scale (multiplier x ballast factor) is {{0:g}}: more than the limit of "
             f"{MAX_CANDELA:g} cd once applied")
_WORDS_BEFORE_1995 = CandelaWords(
    value="candela value", unit="", noun="candela", scale="candela scale {0:g}",
    overflow=f"candela scale (multiplier x ballast factor x ballast-lamp factor) is {{0:g}}: "
             f"more than the limit of {MAX_CANDELA:g} cd once applied")
"""How messages name the candela values and their scale: LM-63-1986 and 1991 multiply the
ballast-lamp photometric factor into it too."""


def sniff_ies(head: bytes) -> bool:
    """True when the first bytes of a file look like IES LM-63."""
    h = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    if h[:5].upper().startswith((b"IESNA", b"IES:")):  # most files: no need to look further
        return True
    h = h.upper()
    return b"TILT=" in h.replace(b" ", b"") or b"[TEST]" in h or b"[MANUFAC]" in h


def read_ies(source: Source | str | os.PathLike[str] | bytes, *, strict: bool = False) \
        -> PhotometricProfile:
    """Read an IES LM-63 file (any version) into a :class:`PhotometricProfile`.

    Args:
        source: a :class:`Source`, a path or the file's bytes.
        strict: raise :class:`ParseError` on the first deviation instead of recording it.

    Raises:
        ParseError: the data cannot be recovered (missing or non-numeric values, counts that do
            not match the data, angles out of order or out of range); names the line and column.
    """
    src = source if isinstance(source, Source) else load_source(source)
    data, early = normalise(src, src.path, strict)
    rep = Reporter(data, src.path, strict)
    rep.diagnostics.extend(early)
    return _Reader(src, data, rep).read()


def _header_blocks(data: bytes) -> Iterator[tuple[int, list[bytes]]]:
    """(byte offset, lines without their LF) of the lines of `data`, in order, a block of
    them at a time: 4 KiB first (a small file's header is in it), then twice as much each time
    up to 64 KiB, so that neither a long header nor a long file is split whole for a short
    one. A line longer than a block comes as a block of its own: only such a line can be
    longer than MAX_LINE_CHARS."""
    n = len(data)
    pos = 0
    size = 4096
    while pos < n:
        hi = pos + size
        size = min(2 * size, 1 << 16)
        block = data[pos:hi].split(b"\n")
        if hi < n:
            if len(block) == 1:  # a line longer than the block
                end = data.find(b"\n", hi)
                end = n if end < 0 else end
                yield pos, [data[pos:end]]
                pos = end + 1
                continue
            block.pop()  # the last line may go on in the next block
        elif not block[-1]:
            block.pop()  # the data ends with LF: no line after it
        yield pos, block
        pos += sum(map(len, block)) + len(block)


def _line_offset(pos: int, lines: list[bytes], i: int) -> int:
    """Byte offset of ``lines[i]``, the lines of a block starting at `pos`."""
    return pos + sum(map(len, lines[:i])) + i


def _version(raw: bytes) -> str | None:
    """The LM-63 version a first line names, or None when it is no version line."""
    if len(raw) > 80:  # no version line is this long; the others are not worth keeping
        return _version_of(raw)
    return _cached_version(raw)


def _version_of(raw: bytes) -> str | None:
    text = raw.decode("latin-1").strip()
    if text[:3].upper() != "IES":  # what both patterns need first (a vendor line: no)
        return None
    m = _VERSION_RE.match(text)
    if not m or not _VERSION_START_RE.match(text):
        return None
    year = m.group(1) or m.group(2)
    if year is None:
        return "LM-63-unknown"
    y = int(year)
    if y < 100:
        y += 1900 if y > 50 else 2000
    return f"LM-63-{y}"


_cached_version = functools.lru_cache(maxsize=256)(_version_of)
"""_version_of, remembered: a library's files share a handful of first lines."""


class _Reader:
    def __init__(self, src: Source, data: bytes, rep: Reporter) -> None:
        self.src = src
        self.data = data
        self.rep = rep
        self.start = 0

    # -- header ----------------------------------------------------------------------------
    def read(self) -> PhotometricProfile:
        data, rep = self.data, self.rep
        if not data or data.isspace():  # as not data.strip(), without copying the data
            rep.fail(empty_message(self.src, "an IES LM-63 header"), line=1, code="empty")
        keywords: list[tuple[str, str]] = []
        # [MORE] lines by the index of the keyword they continue, joined once at the end
        # (joining each onto the value read so far copied the value every time: quadratic)
        more: dict[int, list[str]] = {}
        labels: list[str] = []
        lineno, version, tilt_value, body_start = self._header(keywords, more, labels)
        if tilt_value is None:
            rep.fail("no TILT= line: expected TILT=NONE, TILT=INCLUDE or TILT=<file> after the "
                     "header", line=lineno, code="missing-tilt")
        for i, parts in more.items():
            key, first = keywords[i]
            keywords[i] = (key, "\n".join([first, *parts]))
        if version is None:
            version = "LM-63-1986"
            rep.note("no-version", Severity.INFO,
                     "no version line: read as LM-63-1986", line=1)
        elif version == "LM-63-unknown":
            rep.note("bare-version", Severity.WARNING,
                     "version line names no year: read as LM-63-1995 or later", line=1)
        if version == "LM-63-2019" and keywords:
            present = {k for k, _ in keywords}
            missing = [k for k in ("TEST", "TESTLAB", "ISSUEDATE", "MANUFAC") if k not in present]
            if missing:
                rep.note("missing-keyword", Severity.INFO,
                         "LM-63-2019 requires the keywords " + ", ".join(f"[{k}]" for k in missing),
                         line=1)
        self.version = version
        return self._body(body_start, tilt_value, version, tuple(keywords), tuple(labels))

    def _keyword_header(self, keywords: list[tuple[str, str]], more: dict[int, list[str]],
                        labels: list[str]) -> tuple[int, str, bytes, int] | None:
        """The header most files have, read in a few calls: a version line, then nothing
        but [KEYWORD] lines (in UTF-8), then a line starting ``TILT=``. As :meth:`_header`
        reads it (its result), or None, with nothing read, for any other header."""
        data = self.data
        tilt = data.find(b"\nTILT=")
        if tilt < 0 or tilt > MAX_LINE_CHARS:  # no line of it can be too long
            return None
        first = data.find(b"\n")
        version = _version(data[:first])
        if version is None:
            return None
        rest = data[first + 1:tilt]  # the keyword lines
        n = rest.count(b"\n") + 1 if first < tilt else 0
        if n and not (rest.startswith(b"[") and rest.count(b"\n[") == n - 1):
            return None  # a line that is not a [KEYWORD] line
        end = data.find(b"\n", tilt + 1)
        end = len(data) if end < 0 else end
        if end - tilt - 1 > MAX_LINE_CHARS:
            return None
        m = _TILT_RE.match(data[tilt + 1:end])
        if m is None:
            return None
        if n:
            try:
                pairs = _KEYWORD_LINES_RE.findall(rest.decode())
            except UnicodeDecodeError:
                return None
            if len(pairs) != n:
                return None  # a line without its ]
            for key, value in pairs:
                key, value = key.strip().upper(), value.strip()
                if key != "MORE":
                    keywords.append((key, value))
                elif keywords:
                    more.setdefault(len(keywords) - 1, []).append(value)
                else:  # [MORE] first: a label, with a warning, as _header says
                    return None
        return n + 2, version, m.group(1).strip(), end + 1

    def _header(self, keywords: list[tuple[str, str]], more: dict[int, list[str]],
                labels: list[str]) -> tuple[int, str | None, bytes | None, int]:
        """Read the header lines up to the TILT line into `keywords`, `more` and `labels`:
        (lines read, the version or None, the TILT value or None when there is no TILT line,
        the byte offset of the numeric data)."""
        quick = self._keyword_header(keywords, more, labels)
        if quick is not None:
            return quick
        rep = self.rep
        lineno = 0
        version: str | None = None

        def keyword(key: str, value: str, text: str, line: int) -> None:
            """One keyword line: a [MORE] continues the keyword before it (joined once, at
            the end); one with no keyword before it is a label, with a warning."""
            if key != "MORE":
                keywords.append((key, value))
            elif keywords:
                more.setdefault(len(keywords) - 1, []).append(value)
            else:
                rep.note("orphan-more", Severity.WARNING,
                         "[MORE] with no keyword before it; kept as a label", line=line)
                labels.append(text)

        for pos, lines in _header_blocks(self.data):
            if len(lines) == 1 and len(lines[0]) > MAX_LINE_CHARS:
                rep.fail(f"header line longer than {MAX_LINE_CHARS} characters",
                         line=lineno + 1, code="line-too-long", limit=True)
            first = lineno + 1  # the line number of lines[0]
            for lineno, raw in enumerate(lines, first):
                if raw[:1] == b"[":  # a keyword line: no TILT, version or number line
                    try:
                        text = raw.decode().strip()
                    except UnicodeDecodeError:
                        text = decode_line(raw).strip()
                    close = text.find("]")
                    if close > 0:  # what _KEYWORD_RE matches, without the regex
                        keyword(text[1:close].strip().upper(), text[close + 1:].strip(), text,
                                lineno)
                        continue
                m = _TILT_RE.match(raw)
                if m:
                    return lineno, version, m.group(1).strip(), \
                        _line_offset(pos, lines, lineno - first) + len(raw) + 1
                if lineno == 1:
                    version = _version(raw)
                    if version is not None:
                        continue
                if not raw.strip():
                    continue
                text = decode_line(raw).strip()
                km = _KEYWORD_RE.match(text)
                if km:
                    keyword(km.group(1).strip().upper(), km.group(2).strip(), text, lineno)
                    continue
                if _NUMERIC_LINE_RE.match(raw) and len(raw.replace(b",", b" ").split()) >= 10:
                    rep.note("missing-tilt", Severity.WARNING,
                             "no TILT= line before the numeric data; assumed TILT=NONE",
                             line=lineno)
                    return lineno, version, b"NONE", _line_offset(pos, lines, lineno - first)
                if version is not None:
                    rep.note("label-line", Severity.WARNING,
                             f"header line without a [KEYWORD] in an {version} file; kept as "
                             "a label", line=lineno)
                labels.append(text)
        return lineno, version, None, -1

    # -- body ------------------------------------------------------------------------------
    def _body(self, start: int, tilt_value: bytes, version: str,
              keywords: tuple[tuple[str, str], ...], labels: tuple[str, ...]) -> \
            PhotometricProfile:
        rep = self.rep
        data = self.data
        self.start = start
        toks = Tokens(data, start, _SEPARATORS, b" ")
        tilt: Tilt | None = None
        tv = tilt_value.upper()
        if tv == b"INCLUDE":
            tilt = self._tilt_records(toks, "include")
        elif tv != b"NONE":
            tilt = self._tilt_file(decode_line(tilt_value).strip())
        idx = toks.taken
        t = toks.take(13)
        if len(t) < 13:
            rep.fail(f"expected the 13 numbers of the luminaire records after TILT, found "
                     f"{len(t)} before the end of the file",
                     len(data) - 1 if data else 0, code="truncated")
        try:
            head = list(map(float, t))  # float() reads a token as np.array(..., float64) does
        except ValueError:
            self._not_a_number(t, idx)
        if not math.isfinite(sum(head)):  # finite numbers may overflow a sum: then none found
            for k, x in enumerate(head):
                if not math.isfinite(x):
                    rep.fail(f"expected a finite number, found {describe_token(t[k])}",
                             self._offset(idx + k), code="not-finite")
        lamps_v, lumens, multiplier, nv_v, nh_v, ptype_v, units_v = head[:7]
        if lamps_v.is_integer() and nv_v.is_integer() and nh_v.is_integer() \
                and ptype_v.is_integer() and units_v.is_integer() \
                and 1 <= nv_v <= MAX_ANGLES and 1 <= nh_v <= MAX_ANGLES:
            # whole numbers, the counts in range: _int would find nothing to say
            lamps, nv, nh = int(lamps_v), int(nv_v), int(nh_v)
            ptype_code, units_code = int(ptype_v), int(units_v)
        else:
            lamps = self._int(lamps_v, t[0], idx, "number of lamps")
            if lamps < 0:  # the note comes before the counts' checks, as it always did
                rep.note("negative-lamps", Severity.WARNING,
                         f"number of lamps is {lamps}; read as {-lamps}", self._offset(idx))
                lamps = -lamps
            nv = self._int(nv_v, t[3], idx + 3, "number of vertical angles", minimum=1,
                           maximum=MAX_ANGLES)
            nh = self._int(nh_v, t[4], idx + 4, "number of horizontal angles", minimum=1,
                           maximum=MAX_ANGLES)
            ptype_code = self._int(ptype_v, t[5], idx + 5, "photometric type (1=C, 2=B, 3=A)")
            units_code = self._int(units_v, t[6], idx + 6, "units type (1=feet, 2=meters)")
        if lamps < 0:
            rep.note("negative-lamps", Severity.WARNING,
                     f"number of lamps is {lamps}; read as {-lamps}", self._offset(idx))
            lamps = -lamps
        width, length, height = head[7], head[8], head[9]
        ballast, third, watts = head[10], head[11], head[12]
        if b"." in t[0] or b"." in t[3] or b"." in t[4] or b"." in t[5] or b"." in t[6]:
            rep.note("integer-as-decimal", Severity.INFO,
                     "integer fields written with a decimal point (e.g. 3.0)",
                     self._offset(idx))
        ptype = _PHOTOMETRIC_TYPES.get(ptype_code)
        if ptype is None:
            rep.fail(f"photometric type must be 1 (C), 2 (B) or 3 (A), found {ptype_code}",
                     self._offset(idx + 5), code="bad-type")
        if units_code not in (1, 2):
            rep.note("bad-units", Severity.WARNING,
                     f"units type must be 1 (feet) or 2 (meters), found {units_code}; "
                     "read as meters", self._offset(idx + 6))
        units = LengthUnit.FEET if units_code == 1 else LengthUnit.METERS
        if nv * nh > MAX_VALUES:
            rep.fail(f"{nv} vertical x {nh} horizontal angles is more than the limit of "
                     f"{MAX_VALUES} candela values", self._offset(idx + 3), code="too-large",
                     limit=True)
        idx += 13
        needed = nv + nh + nv * nh
        try:
            values = toks.floats(needed)
        except TooFewTokens as short:
            line, _ = rep.position(self._offset(idx - 10))
            rep.fail(f"expected {needed} numbers ({nv} vertical angles, {nh} horizontal angles, "
                     f"{nh} x {nv} candela values, declared on line {line}), found "
                     f"{short.have} before the end of the file", len(data) - 1,
                     code="truncated")
        except NotANumber as bad:
            rep.fail(f"expected a number, found {describe_token(self._token(bad.index))}",
                     self._offset(bad.index), code="not-a-number")
        extra = toks.take(3)
        trailing = len(extra) + toks.count_rest() if extra else 0
        vert = values[:nv]
        horiz = values[nv:nv + nh]
        first = idx + nv + nh  # the token index of the first candela value
        raw_cd = values[nv + nh:]
        cand = raw_cd.reshape(nh, nv)
        # bounds of every number read, the angles' too: finite bounds say that all of them
        # are finite, and they bound the candela values (for finish_candela)
        lo, hi = float(reduce_min(values)), float(reduce_max(values))
        v_range, h_range = _ANGLE_RANGES[ptype]
        # finite, increasing angles in range: then none of the checks below would speak
        fast = math.isfinite(lo) and math.isfinite(hi) and angle_pair_ok(
            values, nv, nh, v_range, h_range)
        if not fast:
            check_finite(rep, values, lambda k: self._token(idx + k),
                         lambda k: self._offset(idx + k))
        if trailing:
            rep.note("trailing-data", Severity.WARNING,
                     f"{trailing} token(s) after the candela values ignored (starting "
                     f"{' '.join(t.decode('latin-1') for t in extra)[:60]!r})",
                     self._offset(idx + needed))
        if not fast:
            # angles listed in decreasing order: the same data, read the other way round
            if nv > 1 and bool((vert[1:] < vert[:-1]).all()):
                rep.note("angles-decreasing", Severity.WARNING,
                         "vertical angles are listed in decreasing order; reversed",
                         self._offset(idx))
                vert, cand = vert[::-1].copy(), cand[:, ::-1].copy()
            if nh > 1 and bool((horiz[1:] < horiz[:-1]).all()):
                rep.note("angles-decreasing", Severity.WARNING,
                         "horizontal angles are listed in decreasing order; reversed",
                         self._offset(idx + nv))
                horiz, cand = horiz[::-1].copy(), cand[::-1].copy()
            self._check_angles(vert, idx, "vertical", ptype)
            self._check_angles(horiz, idx + nv, "horizontal", ptype)
        old = version in ("LM-63-1986", "LM-63-1991")
        blp = third if old else None
        scale = multiplier * ballast * (third if old else 1.0)
        plain = plain_numbers(data, start)
        # nearly every file: nothing to check, the table scaled without a record of it made
        quick = scaled_if_clean(cand, scale, (lo, hi), plain and tilt is None)
        cand = quick if quick is not None else finish_candela(rep, RawCandela(
            raw_cd, cand, scale, (lo, hi), plain, _WORDS_BEFORE_1995 if old else _WORDS,
            (scale,), toks, first, scale_at=idx - 11, tilt=tilt, tilt_at=self.start - 1))
        if scale <= 0:
            rep.note("bad-multiplier", Severity.ERROR,
                     f"candela scale (multiplier x ballast factor) is {scale:g}; expected > 0",
                     self._offset(idx - 11))
        # positional, in Multipliers' field order: candela multiplier, ballast factor,
        # ballast-lamp factor, future use, file generation type, flux scale, scale
        mult = Multipliers(
            multiplier, ballast, blp,
            third if version in ("LM-63-1995", "LM-63-2002", "LM-63-unknown") else None,
            third if version == "LM-63-2019" else None, 1.0, scale)
        symmetry = self._symmetry(horiz, ptype, idx + nv)
        f = _FEET if units is LengthUnit.FEET else 1.0
        opening = luminous_opening(width * f, length * f, height * f)
        per_lamp = None if lumens < 0 else lumens
        # the reader's own float64 arrays, frozen where they are (what readonly() does, without
        # its calls); the profile made positionally, in PhotometricProfile's field order: by
        # keyword, its 21 fields cost half a microsecond more a file
        vert.setflags(write=False)
        horiz.setflags(write=False)
        cand.setflags(write=False)
        return PhotometricProfile(
            "ies",                      # format
            version,                    # version
            ptype,                      # photometric_type
            vert,                       # vertical_angles
            horiz,                      # horizontal_angles
            cand,                       # candela
            symmetry,                   # symmetry
            units,                      # units
            opening,                    # opening
            lamps,                      # lamp_count
            per_lamp,                   # lumens_per_lamp
            mult,                       # multipliers
            watts,                      # input_watts
            tilt,                       # tilt
            keywords,                   # keywords
            labels,                     # labels
            None,                       # eulumdat
            self.src.path,              # source_path
            tuple(rep.diagnostics),     # diagnostics
            self.src.data,              # content
            keyword_luminaire(keywords, lamps, per_lamp, watts),   # luminaire
        )

    # -- helpers ---------------------------------------------------------------------------
    def _offset(self, k: int) -> int:
        """Byte offset of body token k (only for diagnostics and errors)."""
        off = nth_token(self.data, self.start, k, _SEPARATORS)
        return len(self.data) - 1 if off is None else off

    def _token(self, k: int) -> bytes:
        """The text of body token k (only for messages)."""
        off = nth_token(self.data, self.start, k, _SEPARATORS)
        return b"" if off is None else token_at(self.data, off, _SEPARATORS)

    def _not_a_number(self, tokens: list[bytes], base: int) -> NoReturn:
        """Raise at the first of `tokens` (body tokens `base` on) that is not a number."""
        k = first_non_number(tokens, 0, len(tokens))
        assert k is not None, "float() refused a token that it reads"
        self.rep.fail(f"expected a number, found {describe_token(tokens[k])}",
                      self._offset(base + k), code="not-a-number")

    def _int(self, value: float, token: bytes, k: int, what: str, minimum: int | None = None,
             maximum: int | None = None) -> int:
        """`value`, the number of body token k (`token`), as a whole number."""
        if not value.is_integer():
            self.rep.fail(f"{what} must be a whole number, found {describe_token(token)}",
                          self._offset(k), code="not-an-integer")
        iv = int(value)
        if minimum is not None and iv < minimum:
            self.rep.fail(f"{what} must be at least {minimum}, found {iv}", self._offset(k),
                          code="bad-count")
        if maximum is not None and iv > maximum:
            self.rep.fail(f"{what} is {iv}, more than the limit of {maximum}", self._offset(k),
                          code="too-large", limit=True)
        return iv

    def _check_angles(self, angles: FloatArray, base: int, axis: str,
                      ptype: PhotometricType) -> None:
        vertical, horizontal = _ANGLE_RANGES[ptype]
        lo, hi = vertical if axis == "vertical" else horizontal
        check_angles(self.rep, angles, f"{axis} angles", lo, hi,
                     lambda k: self._offset(base + k), f" for type {ptype.name}")

    def _symmetry(self, horiz: FloatArray, ptype: PhotometricType, base: int) -> Symmetry:
        sym = horizontal_symmetry(horiz, ptype)
        if sym is Symmetry.PARTIAL:
            self.rep.note("partial-horizontal", Severity.WARNING,
                          f"horizontal angles {horiz[0]:g}..{horiz[-1]:g} match no symmetry of "
                          f"type {ptype.name}; intensity outside them is zero",
                          self._offset(base))
        elif sym is Symmetry.NONE and ptype is PhotometricType.C and horiz[-1] < 360:
            self.rep.note("open-360", Severity.INFO,
                          f"horizontal angles end at {horiz[-1]:g}: the 360 plane is closed "
                          "with the 0 plane", self._offset(base + horiz.size - 1))
        return sym

    def _tilt_records(self, toks: Tokens, source: str) -> Tilt:
        """The tilt records at `toks` (the body's, or a tilt file's), consumed."""
        rep = self.rep
        idx = toks.taken
        t = toks.take(2)
        if len(t) < 2:
            rep.fail("TILT=INCLUDE: expected the lamp-to-luminaire geometry and the number of "
                     "tilt angles", len(self.data) - 1, code="truncated")
        try:
            head = list(map(float, t))
        except ValueError:
            self._not_a_number(t, idx)
        geometry = self._int(head[0], t[0], idx, "TILT lamp-to-luminaire geometry (1, 2 or 3)")
        if geometry not in (1, 2, 3):
            rep.note("bad-tilt-geometry", Severity.WARNING,
                     f"TILT lamp-to-luminaire geometry must be 1, 2 or 3, found {geometry}",
                     self._offset(idx))
        count = self._int(head[1], t[1], idx + 1, "number of tilt angles", minimum=0,
                          maximum=MAX_ANGLES)
        idx += 2
        try:
            vals = toks.floats(2 * count)
        except TooFewTokens as short:
            rep.fail(f"TILT: expected {count} angles and {count} factors, found "
                     f"{short.have} numbers", len(self.data) - 1, code="truncated")
        except NotANumber as bad:
            rep.fail(f"expected a number, found {describe_token(self._token(bad.index))}",
                     self._offset(bad.index), code="not-a-number")
        check_finite(rep, vals, lambda k: self._token(idx + k), lambda k: self._offset(idx + k))
        angles, factors = vals[:count], vals[count:]
        if count > 1 and (np.diff(angles) <= 0).any():
            k = int(np.argmax(np.diff(angles) <= 0)) + 1
            rep.fail(f"tilt angles must increase: {angles[k]:g} follows {angles[k - 1]:g}",
                     self._offset(idx + k), code="angles-not-increasing")
        if (factors < 0).any():  # as for candela: a negative output factor means no light
            k = int(np.argmax(factors < 0))
            rep.note("negative-tilt-factor", Severity.ERROR,
                     f"{int((factors < 0).sum())} negative TILT multiplying factor(s) set to 0",
                     self._offset(idx + count + k))
            factors = np.maximum(factors, 0.0)
        return Tilt(source, geometry, readonly(angles), readonly(factors))

    def _tilt_file(self, name: str) -> Tilt | None:
        rep = self.rep
        tilt_line = rep.position(self.start - 1)[0]
        if self.src.path is None:
            rep.note("tilt-file-unresolved", Severity.WARNING,
                     f"TILT={name}: no folder to look in (data given as bytes); tilt ignored",
                     line=tilt_line)
            return None
        folder = os.path.dirname(os.path.abspath(self.src.path))
        path, by_last_part = tilt_file(folder, name)
        if path is None:
            rep.note("tilt-file-unresolved", Severity.WARNING,
                     f"TILT={name}: no such file in {folder} (tilt files are looked up beside "
                     "the photometric file only); tilt ignored", line=tilt_line)
            return None
        if by_last_part:
            rep.note("tilt-file-folder", Severity.WARNING,
                     f"TILT={name} names a folder (of the machine that wrote the file): read "
                     f"{os.path.basename(path)} beside the photometric file, where tilt files "
                     "are looked up", line=tilt_line)
        raw = read_beside(path, folder)   # opened once, checked where it really is
        if raw is None:
            rep.note("tilt-file-unresolved", Severity.WARNING,
                     f"TILT={name}: {path} is not a regular file in {folder}; tilt ignored",
                     line=tilt_line)
            return None
        tsrc = Source(raw, path)
        tdata, _ = normalise(tsrc, path, False)
        sub = _Reader(tsrc, tdata, Reporter(tdata, path, rep.strict))
        tilt = sub._tilt_records(Tokens(tdata, 0, _SEPARATORS, b" "), name)
        # what the tilt file's reader recovered from (a bad geometry, negative factors set to
        # 0) is part of reading this file: recorded at its TILT line, naming the tilt file
        # and the line there
        for d in sub.rep.diagnostics:
            where = f", line {d.line}" if d.line is not None else ""
            rep.diagnostics.append(Diagnostic(d.code, d.severity, tilt_line, None,
                                              f"tilt file {name}{where}: {d.message}"))
        return tilt


_TILT_LINE_RE = re.compile(rb"(?im)^[ \t]*TILT[ \t]*=[^\r\n]*")


def inline_tilt(path: str) -> bytes | None:
    """The bytes of the IES file `path` with its tilt file inlined, or None when it names
    none (TILT=NONE or INCLUDE), the file is not found beside it, or it does not read.

    The ``TILT=<file>`` line becomes a ``[_TILTFILE] <file>`` keyword line (LM-63's user
    keywords start with an underscore: the name stays on record) and ``TILT=INCLUDE`` with
    the tilt file's records (geometry, count, angles, factors as read, each in its shortest
    exact text), in the file's line ends; every other byte stays. The copy reads to the same
    tilt data (``Tilt.source`` is then "include"), the same candela and diagnostics of the
    same codes: what a package carries, since it holds no file that no asset path names and
    a profile read from inside one has no folder to look a tilt file up in.

    A negative factor, which the reader sets to 0 with an ERROR, is written as the tilt file
    has it (read from it again), so that a reader of the copy sets it to 0 with the same
    ERROR: written as 0, the copy read without a word of it. None when the tilt file changed
    since it was read (its factors no longer give the profile's)."""
    try:
        profile = read_ies(path)
    except UsdiesError:
        return None
    tilt, data = profile.tilt, profile.content
    if tilt is None or tilt.source == "include":
        return None
    m = _TILT_LINE_RE.search(data)
    if m is None:  # pragma: no cover - the reader found the line
        return None
    eol = b"\r\n" if data[m.end():m.end() + 2] == b"\r\n" else b"\n"
    factors = tilt.factors
    if any(d.code == "negative-tilt-factor" for d in profile.diagnostics):
        folder = os.path.dirname(os.path.abspath(path))
        try:
            found = tilt_file(folder, tilt.source)[0]
        except OSError:   # (being replaced as it was looked up)
            return None
        raw = None if found is None else read_beside(found, folder)
        if raw is None:
            return None
        try:
            toks = Tokens(normalise(Source(raw, found), found, False)[0], 0, _SEPARATORS,
                          b" ")
            toks.take(2)   # the geometry and the count, as the profile has them
            values = toks.floats(2 * tilt.angles.size)
        except (TooFewTokens, NotANumber, UsdiesError):
            return None
        factors = values[tilt.angles.size:]
        if not (np.array_equal(values[:tilt.angles.size], tilt.angles)
                and np.array_equal(np.maximum(factors, 0.0), tilt.factors)):
            return None
    records = [str(tilt.geometry), str(tilt.angles.size),
               " ".join(_fmt(a) for a in tilt.angles), " ".join(_fmt(f) for f in factors)]
    head = m.group(0)[:len(m.group(0)) - len(m.group(0).lstrip())]   # its indentation, if any
    lines = [b"[_TILTFILE] " + tilt.source.encode("utf-8"), head + b"TILT=INCLUDE",
             *(r.encode("ascii") for r in records)]
    return data[:m.start()] + eol.join(lines) + data[m.end():]


def tilt_file(folder: str, name: str) -> tuple[str | None, bool]:
    """The tilt file a profile in `folder` names by ``TILT=<name>``, looked up in that folder
    only (:func:`resolve_beside`): (its real path, or None; True when only the name's last
    part was found there). A name with a folder part (``C:\\lamps\\a.tlt``, as the
    machine that wrote the profile had it) is looked up by its last part: the tilt file
    travels beside the profile."""
    path = resolve_beside(folder, name)
    if path is not None:
        return path, False
    last = re.split(r"[\\/]", name)[-1]
    if last != name and last not in ("", ".", ".."):
        path = resolve_beside(folder, last)
        if path is not None:
            return path, True
    return None, False


def resolve_beside(folder: str, name: str) -> str | None:
    """The file `name` inside `folder` (case-insensitive fallback), never outside it.

    Returns None when the name has a folder part, is absolute, or is not there.
    """
    if not name or os.path.isabs(name) or "/" in name or "\\" in name or name in (".", ".."):
        return None
    candidate = os.path.join(folder, name)
    if not os.path.isfile(candidate):
        try:
            matches = [e for e in os.listdir(folder) if e.lower() == name.lower()]
        except OSError:
            return None
        if not matches:
            return None
        candidate = os.path.join(folder, matches[0])
    real, root = real_path(candidate), real_path(folder)
    if os.path.dirname(real) != root or not os.path.isfile(real):
        return None
    return real


# -- writer --------------------------------------------------------------------------------
_REQUIRED_2019 = ("TEST", "TESTLAB", "ISSUEDATE", "MANUFAC")


def _fmt(x: float) -> str:
    """Shortest text that reads back to exactly `x` (no exponent for ordinary values)."""
    x = float(x)
    if x == 0:
        return "0"
    if x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    return np.format_float_positional(x, unique=True, trim="-") if 1e-4 <= abs(x) < 1e15 \
        else repr(x)


def _wrap(values: FloatArray | list[float], width: int = 132) -> list[str]:
    lines: list[str] = []
    cur = ""
    for v in values:
        s = _fmt(float(v))
        if cur and len(cur) + 1 + len(s) > width:
            lines.append(cur)
            cur = s
        else:
            cur = f"{cur} {s}" if cur else s
    if cur:
        lines.append(cur)
    return lines


def write_ies(profile: PhotometricProfile, path: str | os.PathLike[str], *,
              version: str = "2019") -> None:
    """Write `profile` as an LM-63-2019 (or, with ``version="2002"``, LM-63-2002) file that
    reads back to an equal profile.

    LM-63-2002 is what renderers' IES readers know best: its third number on the ballast line
    is "future use", written as 1, where 2019 writes the file-generation type (which some
    readers wrongly multiply into the candela). The candela values are written after every
    multiplier (multiplier and ballast factor 1);
    angles and candela are written with the shortest digits that read back exactly, the opening
    in metres. Keywords are
    kept in order (with ``[MORE]`` for multi-line values) and the keywords LM-63-2019 requires
    are added when missing; a profile without keywords gets those of its EULUMDAT header, else
    of its luminaire metadata ([MANUFAC], [LUMCAT], [LUMINAIRE], [LAMP]). The file is written
    atomically (a temporary file, then renamed).
    """
    if version not in ("2019", "2002"):
        raise WriteError(f"LM-63 version must be 2019 or 2002, not {version!r}", path)
    lines = ["IES:LM-63-2019" if version == "2019" else "IESNA:LM-63-2002"]
    present = {k for k, _ in profile.keywords}
    kws = list(profile.keywords)
    if profile.eulumdat is not None and not kws:
        e = profile.eulumdat
        kws = [(k, v) for k, v in (("MANUFAC", e.company), ("LUMCAT", e.luminaire_number),
                                    ("LUMINAIRE", e.luminaire_name), ("TEST", e.report_number),
                                    ("ISSUEDATE", e.date_user)) if v]
        present = {k for k, _ in kws}
    elif not kws:   # a profile of another format: what its luminaire metadata name
        lum = profile.luminaire
        lamp = lum.lamp_sets[0].lamp_type if lum.lamp_sets else ""
        kws = [(k, v) for k, v in (("MANUFAC", lum.manufacturer), ("LUMCAT", lum.catalogue_number),
                                    ("LUMINAIRE", lum.name), ("LAMP", lamp)) if v]
        present = {k for k, _ in kws}
    for k in _REQUIRED_2019 if version == "2019" else ("TEST", "MANUFAC"):
        if k not in present:
            kws.append((k, ""))
    for k, v in kws:
        parts = v.split("\n")
        lines.append(f"[{k}] {parts[0]}".rstrip())
        lines.extend(f"[MORE] {p}".rstrip() for p in parts[1:])
    for label in profile.labels:
        lines.append(f"[OTHER] {label}".rstrip())
    tilt = profile.tilt
    if tilt is None:
        lines.append("TILT=NONE")
    else:
        lines.append("TILT=INCLUDE")
        lines.append(str(tilt.geometry))
        lines.append(str(tilt.angles.size))
        lines.extend(_wrap(tilt.angles))
        lines.extend(_wrap(tilt.factors))
    dims = profile.opening.signed
    lumens = -1.0 if profile.lumens_per_lamp is None else profile.lumens_per_lamp
    ptype = {PhotometricType.C: 1, PhotometricType.B: 2, PhotometricType.A: 3}[
        profile.photometric_type]
    lines.append(" ".join([str(profile.lamp_count), _fmt(lumens), "1",
                           str(profile.vertical_angles.size), str(profile.horizontal_angles.size),
                           str(ptype), "2"] + [_fmt(d) for d in dims]))
    gen = profile.multipliers.file_generation_type
    if version == "2002":
        lines.append(f"1 1 {_fmt(profile.input_watts)}")
    else:
        lines.append(f"1 {_fmt(gen) if gen is not None else '1.00001'} "
                     f"{_fmt(profile.input_watts)}")
    lines.extend(_wrap(profile.vertical_angles))
    lines.extend(_wrap(profile.horizontal_angles))
    for row in profile.candela:
        lines.extend(_wrap(row))
    from .._atomic import atomic_write_bytes

    atomic_write_bytes(os.fspath(path), ("\r\n".join(lines) + "\r\n").encode("utf-8"))


FORMAT = register_format(Format(
    name="ies", title="IES LM-63", description="IES LM-63 (1986, 1991, 1995, 2002, 2019)",
    suffixes=(".ies",), sniff=sniff_ies, read=read_ies, write=write_ies))
"""IES LM-63 in the format registry (registered as this module is imported)."""
