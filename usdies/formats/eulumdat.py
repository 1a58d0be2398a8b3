"""EULUMDAT (.ldt) photometric files.

EULUMDAT is line-oriented: a fixed sequence of header lines (26 of them, then six per lamp set),
ten direct ratios, the C angles, the gamma angles and the intensities, one value a line. Numbers
may use a decimal comma, so its tokeniser never splits on commas (unlike IES, where a comma
separates values).

Intensities are stored in cd/klm and converted here to candela with the total flux of the
lamps: ``cd = value x flux / 1000 x conversion factor``. Only the planes the symmetry indicator
requires are stored (see :class:`usdies.profile.Symmetry`).

Over 600 lines because a format is one module (its sniffer, reader and writer); what every
format shares is in the modules beside it (source, text, report, tokens, numbers, checks,
candela).
"""

from __future__ import annotations

import math
import operator
import os
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from ..errors import WriteError
from ..luminaire import Luminaire
from ..profile import (
    EulumdatHeader,
    FloatArray,
    LampSet,
    LengthUnit,
    LuminousOpening,
    Multipliers,
    PhotometricProfile,
    PhotometricType,
    Severity,
    Symmetry,
    horizontal_symmetry,
    luminous_opening,
)
from .candela import CandelaWords, RawCandela, finish_candela, scaled_if_clean
from .checks import (
    ANGLE_EPS,
    angle_pair_ok,
    check_angles,
    check_finite,
    plain_numbers,
    reduce_max,
    reduce_min,
)
from .limits import MAX_ANGLES, MAX_LINE_CHARS, MAX_VALUES
from .registry import Format, register_format
from .report import Reporter
from .source import Source, load_source
from .text import decode_line, empty_message, normalise
from .tokens import BLANKS, NotANumber, Tokens, TooFewTokens, describe_token, nth_token, token_at

__all__ = ["FORMAT", "read_eulumdat", "sniff_eulumdat", "write_ldt"]

_MAX_LAMP_SETS = 20
_OVERFLOW = ("the first lamp set's flux {0:g} lm (line 29) / 1000 x the conversion factor {1:g} "
             "overflows")
_WORDS = CandelaWords(
    value="intensity", unit=" cd/klm", noun="intensity",
    scale="the first lamp set's flux {0:g} lm (line 29) / 1000 x the conversion factor {1:g} "
          "(line {2})", overflow=_OVERFLOW)
_WORDS_NO_SETS = CandelaWords(
    value="intensity", unit=" cd/klm", noun="intensity",
    scale="1000 lm (no lamp sets) / 1000 x the conversion factor {1:g} (line {2})",
    overflow=_OVERFLOW)
"""How messages name the intensities and their scale, of the terms (flux, lumens; conversion
factor; its line): a file without lamp sets has its values read as cd/klm of 1000 lm."""


def sniff_eulumdat(head: bytes) -> bool:
    """True when the first bytes look like EULUMDAT: lines 2-7 are small numbers."""
    lines = head.replace(b"\r\n", b"\n").replace(b"\r", b"\n").split(b"\n", 8)
    if len(lines) < 8:
        return False
    try:
        ityp, isym, mc, _dc, ng = (float(x.strip().replace(b",", b".")) for x in lines[1:6])
    except ValueError:
        return False
    # comparisons, not int(): a NaN or an infinity (1e999) there is simply not EULUMDAT
    return 0 <= ityp < 4 and 0 <= isym < 5 and 0 <= mc < 3601 and math.isfinite(ng)


def read_eulumdat(source: Source | str | os.PathLike[str] | bytes, *, strict: bool = False) \
        -> PhotometricProfile:
    """Read a EULUMDAT file into a :class:`PhotometricProfile` (intensities in candela).

    Raises:
        ParseError: a line is missing or not a number where one is required, counts do not
            match the data, or the angles are out of order or out of range.
    """
    src = source if isinstance(source, Source) else load_source(source)
    data, early = normalise(src, src.path, strict)
    rep = Reporter(data, src.path, strict)
    rep.diagnostics.extend(early)
    return _Reader(src, data, rep).read()


class _Reader:
    def __init__(self, src: Source, data: bytes, rep: Reporter) -> None:
        self.src = src
        self.data = data
        self.rep = rep
        # the 26 fixed header lines; the rest is split once the lamp-set count is known
        self.lines, self.rest_at = _first_lines(data, 0, 26)
        self.lineno = 0  # lines consumed so far

    def _line(self, what: str) -> bytes:
        if self.lineno >= len(self.lines):
            what = self._what(what)
            self.rep.fail(f"file ends before line {self.lineno + 1}, expected {what}",
                          line=max(1, self.lineno), code="truncated")
        raw = self.lines[self.lineno]
        self.lineno += 1
        return raw

    def _text(self, what: str) -> str:
        raw = self._line(what)
        if len(raw) > MAX_LINE_CHARS:
            self.rep.fail(f"line longer than {MAX_LINE_CHARS} characters", line=self.lineno,
                          code="line-too-long", limit=True)
        return decode_line(raw).strip()

    def _float(self, what: str) -> float:
        lineno = self.lineno
        if lineno < len(self.lines):  # _line, inlined: this runs for every header number
            raw = self.lines[lineno]
            self.lineno = lineno + 1
        else:
            raw = self._line(what)
        try:
            value = float(raw)
        except ValueError:
            value = self._float_slow(raw, what)
        if value - value != 0:  # nan or inf
            what = self._what(what)
            self.rep.fail(f"expected {what} (a finite number), found {describe_token(raw)}",
                          line=self.lineno, code="not-finite")
        return value

    def _what(self, what: str) -> str:
        return what.format(set=getattr(self, "set_no", 0), line=self.lineno)

    def _float_slow(self, raw: bytes, what: str) -> float:
        """A number written with a decimal comma or followed by more text, else an error."""
        what = self._what(what)
        tok = raw.strip().replace(b",", b".")
        try:
            return float(tok)
        except ValueError:
            pass
        parts = tok.split()
        if len(parts) > 1:
            try:
                value = float(parts[0])
            except ValueError:
                pass
            else:
                self.rep.note("extra-tokens", Severity.WARNING,
                              f"line {self.lineno} holds more than {what}; the rest ignored",
                              line=self.lineno)
                return value
        found = "an empty line" if not tok else describe_token(raw.strip())
        self.rep.fail(f"expected {what} (a number), found {found}", line=self.lineno,
                      code="not-a-number")

    def _int(self, what: str, lo: int | None = None, hi: int | None = None) -> int:
        return self._whole(self._float(what), what, lo, hi)

    def _whole(self, v: float, what: str, lo: int | None = None, hi: int | None = None) -> int:
        """`v`, the number on the line just read, as a whole number (within 1e-9), in lo..hi."""
        if not v.is_integer():
            if abs(v - round(v)) < 1e-9:
                v = round(v)
            else:
                self.rep.fail(f"expected {self._what(what)} (a whole number), found {v:g}",
                              line=self.lineno, code="not-an-integer")
        iv = int(v)
        if lo is not None and iv < lo:
            self.rep.fail(f"{self._what(what)} must be at least {lo}, found {iv}", line=self.lineno,
                          code="bad-count")
        if hi is not None and iv > hi:
            self.rep.fail(f"{self._what(what)} must be at most {hi}, found {iv}", line=self.lineno,
                          code="too-large", limit=True)
        return iv

    def read(self) -> PhotometricProfile:
        rep = self.rep
        if not self.data or self.data.isspace():  # as not data.strip(), without a copy
            rep.fail(empty_message(self.src, "a EULUMDAT header"), line=1, code="empty")
        nlines = len(self.lines) - (0 if self.lines[-1].strip() else 1)
        if nlines < 26:
            rep.fail(f"file has {nlines} line(s); a EULUMDAT file has at least 42 (26 header "
                     "lines, a lamp set, 10 direct ratios, the angles and intensities)",
                     line=nlines, code="truncated")
        head = self._fixed_lines()
        nsets = head[-1]
        more, self.rest_at = _first_lines(self.data, self.rest_at, 6 * nsets + 10)
        self.lines += more
        if nsets == 0:
            rep.note("no-lamp-sets", Severity.WARNING,
                     "number of lamp sets is 0; the intensities are read as candela",
                     line=self.lineno)
        sets, ratios = self._lamp_sets(nsets)
        (company, ityp, isym, mc, mc_line, dc, ng, ng_line, dg, report, name, number, file_name,
         date_user, luminaire, area, heights, dff, lor, conv, conv_line, mtilt, _) = head
        # positional (the names are _Header's fields, in order): built once a file
        return self._data(_Header(
            company, ityp, isym, mc, mc_line, dc, ng, ng_line, dg, report, name, number,
            file_name, date_user, luminaire, area, heights, dff, lor, conv, conv_line, mtilt,
            tuple(sets), ratios))

    def _fixed_lines(self) -> _Fixed:
        """Lines 1 to 26: (company, Ityp, Isym, Mc, Mc's line, Dc, Ng, Ng's line, Dg, the
        five text lines, the luminaire's three sizes, the luminous area's two, its four
        heights, DFF, LORL, the conversion factor, its line, the tilt, the lamp-set count).

        Where every number on them is one a plain float() reads (a decimal comma as a point)
        and finite, and no text line is too long, they are converted in one go and only the
        whole-number and range checks remain (in line order, as read one by one: the same
        diagnostics); otherwise line by line, each problem said where it is."""
        lines = self.lines
        if len(lines) == 26:
            nums = _plain_numbers(_FIXED_NUMBERS(lines))
            texts = _FIXED_TEXTS(lines)
            if nums is not None and max(map(len, texts)) <= MAX_LINE_CHARS:
                company, report, name, number, file_name, date_user = _decode_all(texts)
                rep = self.rep
                self.lineno = 2
                ityp = self._whole(nums[0], "the type indicator Ityp (0-3)")
                if not 0 <= ityp <= 3:
                    rep.note("bad-type-indicator", Severity.WARNING,
                             f"type indicator Ityp must be 0 to 3, found {ityp}", line=2)
                self.lineno = 3
                isym = self._whole(nums[1], "the symmetry indicator Isym (0-4)")
                if not 0 <= isym <= 4:
                    rep.fail(f"symmetry indicator Isym must be 0 to 4, found {isym}", line=3,
                             code="bad-symmetry")
                self.lineno = 4
                mc = self._whole(nums[2], "the number of C planes Mc", 1, MAX_ANGLES)
                self.lineno = 6
                ng = self._whole(nums[4], "the number of intensities per C plane Ng", 1,
                                 MAX_ANGLES)
                self.lineno = 26
                nsets = self._whole(nums[19], "the number of lamp sets n", 0, _MAX_LAMP_SETS)
                return (company, ityp, isym, mc, 4, nums[3], ng, 6, nums[5], report, name,
                        number, file_name, date_user, (nums[6], nums[7], nums[8]),
                        (nums[9], nums[10]), (nums[11], nums[12], nums[13], nums[14]),
                        nums[15], nums[16], nums[17], 24, nums[18], nsets)
        rep = self.rep
        company = self._text("the company identification")
        ityp = self._int("the type indicator Ityp (0-3)")
        if not 0 <= ityp <= 3:
            rep.note("bad-type-indicator", Severity.WARNING,
                     f"type indicator Ityp must be 0 to 3, found {ityp}", line=self.lineno)
        isym = self._int("the symmetry indicator Isym (0-4)")
        if not 0 <= isym <= 4:
            rep.fail(f"symmetry indicator Isym must be 0 to 4, found {isym}", line=self.lineno,
                     code="bad-symmetry")
        mc = self._int("the number of C planes Mc", 1, MAX_ANGLES)
        mc_line = self.lineno
        dc = self._float("the distance between C planes Dc")
        ng = self._int("the number of intensities per C plane Ng", 1, MAX_ANGLES)
        ng_line = self.lineno
        dg = self._float("the distance between gamma angles Dg")
        report = self._text("the measurement report number")
        name = self._text("the luminaire name")
        number = self._text("the luminaire number")
        file_name = self._text("the file name")
        date_user = self._text("the date and user")
        luminaire = (self._float("the luminaire length or diameter (mm)"),
                     self._float("the luminaire width (mm)"),
                     self._float("the luminaire height (mm)"))
        area = (self._float("the luminous area length or diameter (mm)"),
                self._float("the luminous area width (mm)"))
        heights = (self._float("the luminous area height in the C0 plane (mm)"),
                   self._float("the luminous area height in the C90 plane (mm)"),
                   self._float("the luminous area height in the C180 plane (mm)"),
                   self._float("the luminous area height in the C270 plane (mm)"))
        dff = self._float("the downward flux fraction DFF (%)")
        lor = self._float("the light output ratio LORL (%)")
        conv = self._float("the conversion factor for luminous intensities")
        conv_line = self.lineno
        mtilt = self._float("the tilt of the luminaire during measurement (degrees)")
        nsets = self._int("the number of lamp sets n", 0, _MAX_LAMP_SETS)
        return (company, ityp, isym, mc, mc_line, dc, ng, ng_line, dg, report, name, number,
                file_name, date_user, luminaire, area, heights, dff, lor, conv, conv_line, mtilt,
                nsets)

    def _lamp_sets(self, nsets: int) -> tuple[list[LampSet], tuple[float, ...]]:
        """The `nsets` lamp sets (six lines each) and the ten direct ratios after line 26:
        in one go where every number is plain and finite and no text line too long (the lamp
        counts' whole-number checks remain, set by set), else line by line."""
        lines = self.lines
        count = 6 * nsets + 10
        if len(lines) == 26 + count:
            end = 26 + 6 * nsets  # the lamp sets' lines end here, the ratios' begin
            nums = _plain_numbers([lines[i + k] for i in range(26, end, 6) for k in (0, 2, 5)]
                                  + lines[end:])
            texts = [lines[i + k] for i in range(26, end, 6) for k in (1, 3, 4)]
            if nums is not None and (not texts or max(map(len, texts)) <= MAX_LINE_CHARS):
                words = _decode_all(texts)
                sets: list[LampSet] = []
                for i in range(nsets):
                    self.set_no = i + 1
                    self.lineno = 27 + 6 * i
                    n = self._whole(nums[3 * i], "the number of lamps of lamp set {set}")
                    sets.append(LampSet(n, words[3 * i], nums[3 * i + 1], words[3 * i + 1],
                                        words[3 * i + 2], nums[3 * i + 2]))
                self.lineno = 26 + count
                return sets, tuple(nums[3 * nsets:])
        sets = []
        for i in range(nsets):
            self.set_no = i + 1
            n = self._int("the number of lamps of lamp set {set}")
            ltype = self._text("the type of lamps of lamp set {set}")
            flux = self._float("the total luminous flux of lamp set {set} (lm)")
            colour = self._text("the colour temperature of lamp set {set}")
            cri = self._text("the colour rendering index of lamp set {set}")
            watts = self._float("the wattage of lamp set {set} (W)")
            sets.append(LampSet(n, ltype, flux, colour, cri, watts))
        f = self._float
        what = "a direct ratio (line {line})"
        ratios = (f(what), f(what), f(what), f(what), f(what), f(what), f(what), f(what),
                  f(what), f(what))
        return sets, ratios

    def _data(self, h: _Header) -> PhotometricProfile:
        """The angles and intensities after the header: checked, expanded by the symmetry
        indicator, converted from cd/klm to candela, and the profile made."""
        rep = self.rep
        isym, mc, ng = h.isym, h.mc, h.ng
        if isym in (2, 3) and mc % 2:
            rep.fail(f"Isym {isym} needs an even number of C planes, Mc is {mc}",
                     line=h.mc_line, code="bad-count")
        if isym == 4 and mc % 4:
            rep.fail(f"Isym 4 needs a multiple of 4 C planes, Mc is {mc}", line=h.mc_line,
                     code="bad-count")
        stored = _stored_planes(isym, mc)
        if stored * ng > MAX_VALUES:
            rep.fail(f"{stored} C planes x {ng} gamma angles is more than the limit of "
                     f"{MAX_VALUES} values", line=h.mc_line, code="too-large", limit=True)
        start = self.rest_at
        start_line = self.lineno + 1
        needed = mc + ng + stored * ng
        toks = Tokens(self.data, start, BLANKS, b".")
        try:
            values = toks.floats(needed)
        except TooFewTokens as short:
            rep.fail(f"expected {mc} C angles, {ng} gamma angles and {stored} x {ng} intensities "
                     f"(Mc on line {h.mc_line}, Ng on line {h.ng_line}, Isym {isym}) from line "
                     f"{start_line} on, found {short.have} values before the end of the file",
                     line=self.data.count(b"\n") + (0 if self.data.endswith(b"\n") else 1),
                     code="truncated")
        except NotANumber as bad:
            rep.fail(f"expected a number, found {describe_token(self._token(start, bad.index))}",
                     self._token_offset(start, bad.index), code="not-a-number")
        trailing = len(toks.take(1))
        if trailing:
            trailing += toks.count_rest()

        def offset_of(k: int) -> int:
            return self._token_offset(start, k)

        def token(k: int) -> bytes:
            return self._token(start, k)

        c_all = values[:mc]
        gamma = values[mc:mc + ng]
        raw_cd = values[mc + ng:]
        # bounds of every number read, the angles' too: finite bounds say that all of them
        # are finite, and they bound the candela values (for finish_candela)
        lo, hi = float(reduce_min(values)), float(reduce_max(values))
        # finite, increasing angles in range: none of the checks below would speak
        fast = math.isfinite(lo) and math.isfinite(hi) and angle_pair_ok(
            values, mc, ng, (0.0, 360.0), (0.0, 180.0))
        if not fast:
            check_finite(rep, values, token, offset_of)
        if trailing:
            rep.note("trailing-data", Severity.WARNING,
                     f"{trailing} value(s) after the intensities ignored",
                     offset_of(needed))
        if not fast:
            check_angles(rep, c_all, "C angles", 0.0, 360.0, offset_of)
            check_angles(rep, gamma, "gamma angles", 0.0, 180.0, lambda k: offset_of(mc + k))
        horiz, table, sym = _expand_planes(rep, h, stored, c_all, raw_cd.reshape(stored, ng),
                                           offset_of)
        flux, factor = _cd_per_klm(rep, h)
        flux_scale = flux / 1000.0
        scale = flux_scale * factor

        plain = plain_numbers(self.data, start)
        # nearly every file: nothing to check, the table scaled without a record of it made
        quick = scaled_if_clean(table, scale, (lo, hi), plain)
        cand = quick if quick is not None else finish_candela(rep, RawCandela(
            raw_cd, table, scale, (lo, hi), plain, _WORDS if h.sets else _WORDS_NO_SETS,
            (flux, factor, h.conv_line), toks, mc + ng, scale_line=h.conv_line))
        first = h.sets[0] if h.sets else None
        # A negative lamp count marks absolute photometry: the flux is then the luminaire's.
        absolute = first is not None and first.count < 0
        lamp_count = abs(first.count) if first is not None else 0
        per_lamp = None if absolute or not lamp_count else flux / lamp_count
        declared = None if first is None else first.flux  # lumens, as read (not 0 -> 1000)
        # positional, in Luminaire's field order: name, manufacturer, catalogue number, lamp
        # sets, lamp flux (the first set's: none for absolute photometry), luminaire flux
        # (LORL x that), LORL, DFF
        luminaire = Luminaire(
            h.name, h.company, h.number, h.sets,
            None if per_lamp is None or declared is None else abs(declared),
            None if declared is None else h.lor / 100.0 * abs(declared), h.lor, h.dff)
        # positional, in Multipliers' field order (see the IES reader)
        mult = Multipliers(factor, 1.0, None, None, None, flux_scale, scale)
        # the reader's own float64 arrays frozen where they are, the profile made positionally
        # (see the IES reader)
        gamma.setflags(write=False)
        horiz.setflags(write=False)
        cand.setflags(write=False)
        c_all.setflags(write=False)
        return PhotometricProfile(
            "eulumdat",                 # format
            "EULUMDAT",                 # version
            PhotometricType.C,          # photometric_type
            gamma,                      # vertical_angles
            horiz,                      # horizontal_angles
            cand,                       # candela
            sym,                        # symmetry
            LengthUnit.MILLIMETERS,     # units
            _opening(h),                # opening
            lamp_count,                 # lamp_count
            per_lamp,                   # lumens_per_lamp
            mult,                       # multipliers
            first.wattage if first is not None else 0.0,   # input_watts
            None,                       # tilt
            (),                         # keywords
            (),                         # labels
            h.model(c_all, factor),     # eulumdat
            self.src.path,              # source_path
            tuple(rep.diagnostics),     # diagnostics
            self.src.data,              # content
            luminaire,                  # luminaire
        )

    def _token_offset(self, start: int, k: int) -> int:
        """Byte offset of token k of the data from `start` (only for diagnostics and errors)."""
        off = nth_token(self.data, start, k)
        return max(0, len(self.data) - 1) if off is None else off

    def _token(self, start: int, k: int) -> bytes:
        """The text of token k of the data from `start`, decimal commas as points (only for
        messages)."""
        off = nth_token(self.data, start, k)
        return b"" if off is None else token_at(self.data, off).replace(b",", b".")


_Fixed = tuple[str, int, int, int, int, float, int, int, float, str, str, str, str, str,
               tuple[float, float, float], tuple[float, float],
               tuple[float, float, float, float], float, float, float, int, float, int]
"""What :meth:`_Reader._fixed_lines` reads: _Header's fields up to the lamp sets, then the
lamp-set count."""
_FIXED_NUMBERS = operator.itemgetter(1, 2, 3, 4, 5, 6, *range(12, 26))
"""Lines 2 to 7 and 13 to 26 of the fixed header (0-based 1..6, 12..25): its numbers."""
_FIXED_TEXTS = operator.itemgetter(0, 7, 8, 9, 10, 11)
"""Lines 1 and 8 to 12 of the fixed header: its texts."""


def _plain_numbers(lines: Sequence[bytes]) -> list[float] | None:
    """The numbers on `lines` when float() reads each line as it is, or each with its decimal
    comma as a point, and all are finite; else None (some line needs a closer look: _float
    says what is wrong, or warns about more text after a number)."""
    try:
        nums = list(map(float, lines))
    except ValueError:
        try:
            nums = [float(x.replace(b",", b".")) for x in lines]
        except ValueError:
            return None
    return nums if math.isfinite(sum(nums)) else None


def _decode_all(lines: Sequence[bytes]) -> list[str]:
    """Each of `lines` decoded as :func:`decode_line` does, and stripped."""
    try:
        return [x.decode().strip() for x in lines]
    except UnicodeDecodeError:
        return [decode_line(x).strip() for x in lines]


def _first_lines(data: bytes, start: int, count: int) -> tuple[list[bytes], int]:
    """The first `count` lines of ``data[start:]`` (every piece of it, the last one possibly
    empty, when it has fewer line ends: as ``data[start:].split(b"\\n", count)`` gives them
    without its last piece, the rest) and the byte offset where the rest starts (len(data)
    when there is none). The rest, most of a large file, is never copied: the lines are split
    from a prefix of 64 KiB, which holds them but in files with lines of kilobytes."""
    head = data[start:start + 65536]
    pieces = head.split(b"\n", count)
    if len(pieces) > count:
        rest_at = start + len(head) - len(pieces.pop())
        return pieces, rest_at
    if start + len(head) >= len(data):
        return pieces, len(data)
    end = start  # longer lines than the prefix holds: find their ends one by one
    for _ in range(count):
        end = data.find(b"\n", end)
        if end < 0:
            return data[start:].split(b"\n"), len(data)
        end += 1
    return data[start:end - 1].split(b"\n"), end


class _Header(NamedTuple):
    """EULUMDAT lines 1 to 27 as read (every field of :class:`EulumdatHeader` but the C
    angles), with the line numbers that error messages cite.

    A NamedTuple rather than a frozen dataclass (immutable all the same): one is made for
    every file read, and a frozen dataclass of 24 fields takes some 4 microseconds longer to
    build."""

    company: str
    """Line 1: company, data bank and version (text)."""
    ityp: int
    """Line 2: type indicator Ityp, 0 to 3 (a code, no unit)."""
    isym: int
    """Line 3: symmetry indicator Isym, 0 to 4 (a code, no unit)."""
    mc: int
    """Line 4: number of C planes Mc in 0..360 degrees, stored or not (a count)."""
    mc_line: int
    """1-based line number of Mc (line 4, a count of lines)."""
    dc: float
    """Line 5: distance between C planes Dc, degrees (0 for uneven spacing)."""
    ng: int
    """Line 6: number of intensities (gamma angles) per C plane Ng (a count)."""
    ng_line: int
    """1-based line number of Ng (line 6, a count of lines)."""
    dg: float
    """Line 7: distance between gamma angles Dg, degrees (0 for uneven spacing)."""
    report: str
    """Line 8: measurement report number (text)."""
    name: str
    """Line 9: luminaire name (text)."""
    number: str
    """Line 10: luminaire number (text)."""
    file_name: str
    """Line 11: file name as written (text)."""
    date_user: str
    """Line 12: date and user (text)."""
    luminaire: tuple[float, float, float]
    """Lines 13-15: luminaire length (or diameter), width (0 for round) and height,
    millimetres."""
    area: tuple[float, float]
    """Lines 16-17: luminous area length (or diameter) and width (0 for round), millimetres."""
    heights: tuple[float, float, float, float]
    """Lines 18-21: luminous area height in the C0, C90, C180 and C270 planes, millimetres."""
    dff: float
    """Line 22: downward flux fraction DFF, percent."""
    lor: float
    """Line 23: light output ratio LORL, percent."""
    conv: float
    """Line 24: conversion factor for luminous intensities as written, dimensionless (may be
    <= 0: see :func:`_cd_per_klm`)."""
    conv_line: int
    """1-based line number of the conversion factor (line 24, a count of lines)."""
    mtilt: float
    """Line 25: tilt of the luminaire during measurement, degrees."""
    sets: tuple[LampSet, ...]
    """Lines 26-26f: the lamp sets (flux in lumens, wattage in watts)."""
    ratios: tuple[float, ...]
    """Line 27: the 10 direct ratios for room indices 0.6 to 5, dimensionless."""

    def model(self, c_angles: FloatArray, conversion_factor: float) -> EulumdatHeader:
        """The profile's :class:`EulumdatHeader`: these fields, every C angle of the file
        (degrees, read-only) and the conversion factor as applied (dimensionless)."""
        lum, area, h = self.luminaire, self.area, self.heights
        # positional, in EulumdatHeader's field order: a frozen dataclass of 25 fields builds
        # in half the time so (3 microseconds a file); test_format_registry checks the order
        return EulumdatHeader(
            self.company, self.ityp, self.isym, self.mc, self.dc, self.ng, self.dg,
            self.report, self.name, self.number, self.file_name, self.date_user,
            lum[0], lum[1], lum[2], area[0], area[1], (h[0], h[1], h[2], h[3]), self.dff,
            self.lor, conversion_factor, self.mtilt, self.sets, self.ratios, c_angles)


def _stored_planes(isym: int, mc: int) -> int:
    """How many of the `mc` C planes a file with symmetry indicator `isym` stores (a count)."""
    if isym == 0:
        return mc
    if isym == 1:
        return 1
    return mc // 4 + 1 if isym == 4 else mc // 2 + 1


def _expand_planes(rep: Reporter, h: _Header, stored: int, c_all: FloatArray, raw: FloatArray,
                   offset_of: Callable[[int], int]) -> tuple[FloatArray, FloatArray, Symmetry]:
    """(horizontal angles, degrees; the stored rows in their order; symmetry) of the `stored`
    planes the symmetry indicator says the file holds. `c_all` holds every C angle of the
    file, degrees, `raw` the stored rows in file order (cd/klm), `offset_of` maps a token index
    of the data (C angles first) to a byte offset. Isym 3 data, stored from C270 through C0 to
    C90, are mirrored onto C90..C270 (the IES convention for that symmetry)."""
    isym, mc = h.isym, h.mc
    if isym == 1:
        horiz = np.array([0.0])
        sym = Symmetry.ROTATIONAL
    elif isym == 0:
        horiz = c_all.copy()
        sym = horizontal_symmetry(horiz, PhotometricType.C)
        if sym is not Symmetry.NONE:
            rep.note("isym0-planes", Severity.WARNING,
                     f"Isym 0 (no symmetry) but the C planes span only "
                     f"C{horiz[0]:g}..C{horiz[-1]:g}: read as {sym.value}", line=h.mc_line)
    elif isym == 2:
        horiz = c_all[:stored].copy()
        sym = Symmetry.BILATERAL_0_180
    elif isym == 4:
        horiz = c_all[:stored].copy()
        sym = Symmetry.QUADRANT
    else:  # isym 3: stored from C270 through C0 to C90; mirror onto C90..C270
        c270 = 3 * mc // 4
        idx = (c270 + np.arange(stored)) % mc
        planes = c_all[idx]
        horiz = np.mod(180.0 - planes[::-1], 360.0)
        horiz[-1] = 270.0 if abs(horiz[-1] - 270.0) < 1e-6 else horiz[-1]
        steps = np.diff(horiz)
        if (steps <= ANGLE_EPS).any():
            # C angles that do not turn through C270, C0, C90 in order: the mirrored
            # planes would be out of order (and every integral over them wrong)
            j = int(np.argmax(steps <= ANGLE_EPS))
            bad = int(idx[stored - 2 - j])
            more = ", ..." if stored > 8 else ""
            rep.fail(f"Isym 3 stores the planes from C270 through C0 to C90 (C angles "
                     f"number {', '.join(str(int(i) + 1) for i in idx[:8])}{more}), but "
                     f"those listed are C{', C'.join(f'{x:g}' for x in planes[:8])}{more}: "
                     "mirrored onto C90..C270 they do not increase",
                     offset_of(bad), code="angles-not-increasing")
        raw = raw[::-1]
        sym = Symmetry.BILATERAL_90_270
    expect = {2: (0.0, 180.0), 3: (90.0, 270.0), 4: (0.0, 90.0)}.get(isym)
    if expect and (abs(horiz[0] - expect[0]) > 1e-6 or abs(horiz[-1] - expect[1]) > 1e-6):
        rep.note("plane-range", Severity.WARNING,
                 f"Isym {isym} stores C{expect[0]:g}..C{expect[1]:g}, but the listed "
                 f"C angles give C{horiz[0]:g}..C{horiz[-1]:g}", line=h.mc_line)
    return horiz, raw, sym


def _cd_per_klm(rep: Reporter, h: _Header) -> tuple[float, float]:
    """(flux, lumens; conversion factor, dimensionless) that turn the intensities from cd/klm
    into candela: cd = value x flux / 1000 x factor. With a diagnostic where the header's
    flux or factor cannot be used as written: a flux of 0 lm is read as 1000 lm (and no lamp
    set means 1000 lm: the values are candela), a factor <= 0 as 1.

    The first lamp set's total flux (its magnitude) counts: further sets are alternative
    equipment for the same luminaire (DIALux, EULUMDAT description), never summed."""
    declared = h.sets[0].flux if h.sets else None
    flux = 1000.0 if declared is None else abs(declared)
    if flux == 0:
        rep.note("bad-lamp-flux", Severity.ERROR,
                 "the first lamp set's flux is 0 lm; intensities read as cd/klm of 1000 lm",
                 line=h.conv_line)
        flux = 1000.0
    conv = h.conv
    if conv <= 0:
        rep.note("bad-conversion-factor", Severity.WARNING,
                 f"conversion factor is {conv:g}; expected > 0, read as 1", line=h.conv_line)
        conv = 1.0
    return flux, conv


def _opening(h: _Header) -> LuminousOpening:
    """The luminous opening, metres, from the luminous area (lines 16-21, millimetres): width
    0 means round, with the length as its diameter; the height is the mean of the four."""
    area, heights = h.area, h.heights
    mean_h = (heights[0] + heights[1] + heights[2] + heights[3]) / 4000.0
    if area[1] == 0 and area[0] > 0:
        return luminous_opening(-area[0] / 1000.0, -area[0] / 1000.0, mean_h)
    return luminous_opening(area[1] / 1000.0, area[0] / 1000.0, mean_h)


# -- writer --------------------------------------------------------------------------------------
def _read_from(profile: PhotometricProfile) -> str:
    """Words naming where a profile was read from, for messages ("" when not from a file)."""
    return f" (read from {profile.source_path})" if profile.source_path else ""


def _full_planes(profile: PhotometricProfile, path: str | os.PathLike[str]) -> \
        tuple[int, FloatArray, FloatArray]:
    """(Isym, every C angle in 0..360, the stored planes' rows in file order); WriteError
    naming `path` when the profile's symmetry has no EULUMDAT form."""
    h = profile.horizontal_angles
    cand = profile.candela
    sym = profile.symmetry
    if sym is Symmetry.ROTATIONAL:
        return 1, np.array([0.0]), cand[:1]
    if sym is Symmetry.BILATERAL_0_180:
        full = np.concatenate([h, 360.0 - h[-2:0:-1]])
        return 2, full, cand
    if sym is Symmetry.QUADRANT:
        q2 = 180.0 - h[-2::-1]
        half = np.concatenate([h, q2])
        full = np.concatenate([half, 360.0 - half[-2:0:-1]])
        return 4, full, cand
    if sym is Symmetry.BILATERAL_90_270:
        steps = np.diff(h)
        if h.size % 2 == 1 and np.allclose(steps, steps[0]):
            # file planes C270 .. C360/C0 .. C90 hold the model's rows C = 180 - c (mod 360)
            n = h.size - 1
            full = np.sort(np.concatenate([h[:-1], np.mod(180.0 - h[1:], 360.0)]))
            if full.size == 2 * n and full.size % 4 == 0:
                return 3, full, cand[::-1]
        # uneven planes: write the whole distribution without symmetry
    if sym in (Symmetry.BILATERAL_90_270, Symmetry.NONE):
        c = np.unique(np.concatenate([h, np.mod(180.0 - h, 360.0)])) \
            if sym is Symmetry.BILATERAL_90_270 else h
        c = c[c < 360.0]  # EULUMDAT has no C360 plane: a closing one is dropped
        rows = np.stack([cand[_plane_index(profile, x)] for x in c])
        if c.size == 1:
            return 1, np.array([0.0]), rows
        return 0, c, rows
    raise WriteError(f"the profile{_read_from(profile)} has symmetry {sym.value}, which cannot "
                     "be written as EULUMDAT (its horizontal angles cover no EULUMDAT "
                     "symmetry)", path)


def _plane_index(profile: PhotometricProfile, c: float) -> int:
    """Row of the stored plane that holds C angle `c` after mirroring (for Isym 0 output)."""
    h = profile.horizontal_angles
    if profile.symmetry is Symmetry.BILATERAL_90_270 and not 90.0 <= c <= 270.0:
        c = float(np.mod(180.0 - c, 360.0))
    k = int(np.argmin(np.abs(h - c)))
    return k


_TEXT_LINES = frozenset({0, 7, 8, 9, 10, 11, 27, 29, 30})  # 0-based: company, names, lamp text


def write_ldt(profile: PhotometricProfile, path: str | os.PathLike[str]) -> None:
    """Write a type C profile as EULUMDAT, with the smallest symmetry indicator that holds it.

    Intensities are written in cd/klm of the lamps' flux (lamp count x lumens per lamp; for
    absolute photometry one lamp set of -1 lamps and 1000 lm, so cd/klm equals cd). Header
    fields come from the profile's EULUMDAT header when it has one, else from its IES keywords
    ([MANUFAC], [LUMINAIRE], [LUMCAT], [TEST], [ISSUEDATE], [LAMP]) and, where those are
    missing, its luminaire metadata (names, the first lamp set's type and colour), with the
    light output ratio LORL and the downward flux fraction DFF the data give (the integrated
    flux over the lamps' flux; the share emitted below the horizontal; LORL 100% for absolute
    photometry), so that the file's claims agree with its data (:mod:`usdies.claims`).
    Values read back equal to within floating-point rounding of the cd/klm conversion. A
    closing C360 plane is dropped (EULUMDAT has none: C360 is C0), so a file whose 360 plane
    differs from its 0 plane reads back with the 0 plane there.

    Raises:
        WriteError: the profile has no EULUMDAT form (type A or B photometry, a PARTIAL
            horizontal range, lamp lumens of 0 or less); nothing is written.
    """
    if profile.photometric_type is not PhotometricType.C:
        raise WriteError(f"EULUMDAT holds type C photometry only, the profile"
                         f"{_read_from(profile)} is type {profile.photometric_type.name}; "
                         "convert it with usdies.photometry.as_type_c first", path)
    isym, full, rows = _full_planes(profile, path)
    e = profile.eulumdat
    lum = profile.luminaire   # where neither the header nor a keyword says (another format)
    lamps = lum.lamp_sets[0] if lum.lamp_sets else None
    if profile.lumens_per_lamp is None:
        count, flux = -1, 1000.0
    else:
        count = max(profile.lamp_count, 1)
        flux = count * profile.lumens_per_lamp
    if not flux > 0:
        raise WriteError(f"the lamp flux must be > 0 lm to write cd/klm, the profile"
                         f"{_read_from(profile)} has {count} lamp(s) of "
                         f"{profile.lumens_per_lamp:g} lm", path)
    kw = profile.keyword_dict()
    gamma = profile.vertical_angles
    lorl = dff = 100.0
    if e is None:   # what the data say (never a made-up 100%)
        from ..claims import downward_fraction
        from ..photometry import luminous_flux

        if count >= 0:
            lorl = round(100.0 * luminous_flux(profile).value / flux, 3)
        share = downward_fraction(profile)
        dff = 100.0 if share is None else round(share, 3)

    def num(x: float) -> str:
        x = float(x)
        return str(int(x)) if x.is_integer() and abs(x) < 1e15 else repr(x)

    o = profile.opening
    lines = [
        (e.company if e else kw.get("MANUFAC", lum.manufacturer or ""))[:78],
        str(e.type_indicator if e else (1 if isym == 1 else 3)),
        str(isym),
        str(full.size),
        num(full[1] - full[0]) if full.size > 1 and np.allclose(np.diff(full), full[1] - full[0])
        else "0",
        str(gamma.size),
        num(gamma[1] - gamma[0]) if gamma.size > 1 and np.allclose(np.diff(gamma),
                                                                  gamma[1] - gamma[0]) else "0",
        e.report_number if e else kw.get("TEST", ""),
        e.luminaire_name if e else kw.get("LUMINAIRE", lum.name or ""),
        e.luminaire_number if e else kw.get("LUMCAT", lum.catalogue_number or ""),
        os.path.basename(os.fspath(path)),
        e.date_user if e else kw.get("ISSUEDATE", ""),
        num(e.luminaire_length if e else o.length * 1000),
        num(e.luminaire_width if e else o.width * 1000),
        num(e.luminaire_height if e else o.height * 1000),
        num(o.length * 1000 if o.shape != "circular" else o.width * 1000),
        num(0 if o.shape in ("circular", "vertical-cylinder") else o.width * 1000),
        *(num(x) for x in (e.luminous_heights if e else (o.height * 1000,) * 4)),
        num(e.downward_flux_fraction if e else dff),
        num(e.light_output_ratio if e else lorl),
        "1",
        num(e.measurement_tilt if e else 0),
        "1",
        str(count),
        e.lamp_sets[0].lamp_type if e and e.lamp_sets else kw.get(
            "LAMP", lamps.lamp_type if lamps and lamps.lamp_type else "lamp"),
        num(flux),
        e.lamp_sets[0].colour if e and e.lamp_sets else lamps.colour if lamps else "",
        e.lamp_sets[0].colour_rendering if e and e.lamp_sets else
        lamps.colour_rendering if lamps else "",
        num(profile.input_watts),
    ]
    # text fields are single lines: fold multi-line keyword values
    lines = [" ".join(x.split()) if i in _TEXT_LINES else x for i, x in enumerate(lines)]
    lines += [num(x) for x in (e.direct_ratios if e else (0.0,) * 10)]
    lines += [num(x) for x in full]
    lines += [num(x) for x in gamma]
    scale = 1000.0 / flux
    for row in rows:
        lines += [num(x * scale) for x in row]
    from .._atomic import atomic_write_bytes

    atomic_write_bytes(os.fspath(path), ("\r\n".join(lines) + "\r\n").encode("utf-8"))


FORMAT = register_format(Format(
    name="eulumdat", title="EULUMDAT", description="EULUMDAT", suffixes=(".ldt", ".eul"),
    sniff=sniff_eulumdat, read=read_eulumdat, write=write_ldt))
"""EULUMDAT in the format registry (registered as this module is imported)."""
