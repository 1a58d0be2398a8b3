"""IES LM-63 photometric files: every header version from 1986 to 2019, read and written.

Reading follows ANSI/IES LM-63 (1986, 1991, 1995, 2002, 2019) and the variations found in real
files: no version line (1986) or a vendor first line, keyword and label lines, ``TILT=NONE``,
``TILT=INCLUDE`` and ``TILT=<file>``, values wrapping anywhere with blanks, tabs or commas between
them, integers written as ``3.0``, trailing tokens, and any line ending and 8-bit encoding.

The candela scale is multiplier x ballast factor, times the ballast-lamp photometric factor only
for files older than LM-63-1995 (whose 12th number means something else: "future use" in 1995
and 2002, the file generation type in 2019, which is recorded and never multiplied).
"""

from __future__ import annotations

import os
import re

import numpy as np

from ..errors import WriteError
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
from ._common import (
    BLANKS,
    MAX_ANGLES,
    MAX_CANDELA,
    MAX_LINE_CHARS,
    MAX_VALUES,
    CandelaWords,
    Reporter,
    Source,
    check_angles,
    check_finite,
    decode_line,
    describe_token,
    empty_message,
    finish_candela,
    first_non_number,
    load_source,
    normalise,
    nth_token,
    to_floats,
)

__all__ = ["read_ies", "sniff_ies", "write_ies"]

_VERSION_RE = re.compile(
    r"^\s*(?:IESNA|IES)\s*(?::\s*(?:LM-?63-?)?\s*(\d{2,4})?|(\d{2,4}))?", re.IGNORECASE)
# Every pattern here runs in linear time on any line (lines are up to MAX_LINE_CHARS long): no
# lazy group before a trailing \s*$ (quadratic on long blank runs; values are stripped in
# Python instead), and one way only to match a number (``\d+\.?\d*`` splits "10" two ways,
# exponential in the numbers on a line that finally fails to match).
_KEYWORD_RE = re.compile(r"^\s*\[([^\]]*)\](.*)$")
_TILT_RE = re.compile(rb"^\s*TILT\s*=(.*)$", re.IGNORECASE)
_SEPARATORS = BLANKS + b","
_NUMBER = rb"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
_NUMERIC_LINE_RE = re.compile(rb"^\s*" + _NUMBER + rb"(?:[\s,]+" + _NUMBER + rb")*[\s,]*$")
_FEET = 0.3048
_WORDS = CandelaWords(value="candela value", unit="", noun="candela")


def sniff_ies(head: bytes) -> bool:
    """True when the first bytes of a file look like IES LM-63."""
    h = head.lstrip(b"\xef\xbb\xbf \t\r\n").upper()
    return h.startswith((b"IESNA", b"IES:")) or b"TILT=" in h.replace(b" ", b"") or (
        b"[TEST]" in h or b"[MANUFAC]" in h)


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


class _Reader:
    def __init__(self, src: Source, data: bytes, rep: Reporter) -> None:
        self.src = src
        self.data = data
        self.rep = rep

    # -- header ----------------------------------------------------------------------------
    def read(self) -> PhotometricProfile:
        data, rep = self.data, self.rep
        if not data.strip():
            rep.fail(empty_message(self.src, "an IES LM-63 header"), line=1, code="empty")
        pos = 0
        lineno = 0
        version: str | None = None
        keywords: list[tuple[str, str]] = []
        labels: list[str] = []
        tilt_value: bytes | None = None
        body_start = -1
        n = len(data)
        while pos < n:
            end = data.find(b"\n", pos)
            if end < 0:
                end = n
            raw = data[pos:end]
            lineno += 1
            line_start = pos
            pos = end + 1
            if len(raw) > MAX_LINE_CHARS:
                rep.fail(f"header line longer than {MAX_LINE_CHARS} characters",
                         line=lineno, code="line-too-long", limit=True)
            m = _TILT_RE.match(raw)
            if m:
                tilt_value = m.group(1).strip()
                body_start = pos
                break
            if lineno == 1:
                version = self._version(raw)
                if version is not None:
                    continue
            if not raw.strip():
                continue
            text = decode_line(raw).strip()
            km = _KEYWORD_RE.match(text)
            if km:
                key, value = km.group(1).strip().upper(), km.group(2).strip()
                if key == "MORE":
                    if keywords:
                        k, v = keywords[-1]
                        keywords[-1] = (k, v + "\n" + value)
                    else:
                        rep.note("orphan-more", Severity.WARNING,
                                 "[MORE] with no keyword before it; kept as a label",
                                 line=lineno)
                        labels.append(text)
                else:
                    keywords.append((key, value))
                continue
            if _NUMERIC_LINE_RE.match(raw) and len(raw.replace(b",", b" ").split()) >= 10:
                rep.note("missing-tilt", Severity.WARNING,
                         "no TILT= line before the numeric data; assumed TILT=NONE",
                         line=lineno)
                tilt_value = b"NONE"
                body_start = line_start
                break
            if version is not None:
                rep.note("label-line", Severity.WARNING,
                         f"header line without a [KEYWORD] in an {version} file; kept as a label",
                         line=lineno)
            labels.append(text)
        if tilt_value is None:
            rep.fail("no TILT= line: expected TILT=NONE, TILT=INCLUDE or TILT=<file> after the "
                     "header", line=lineno, code="missing-tilt")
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

    def _version(self, raw: bytes) -> str | None:
        text = raw.decode("latin-1").strip()
        m = _VERSION_RE.match(text)
        if not m or not re.match(r"^\s*IES(NA)?\s*(:|\d)", text, re.IGNORECASE):
            return None
        year = m.group(1) or m.group(2)
        if year is None:
            return "LM-63-unknown"
        y = int(year)
        if y < 100:
            y += 1900 if y > 50 else 2000
        return f"LM-63-{y}"

    # -- body ------------------------------------------------------------------------------
    def _body(self, start: int, tilt_value: bytes, version: str,
              keywords: tuple[tuple[str, str], ...], labels: tuple[str, ...]) -> \
            PhotometricProfile:
        rep = self.rep
        data = self.data
        body = data[start:]
        tokens = (body.replace(b",", b" ") if b"," in body else body).split()
        self.start = start
        self.tokens = tokens
        idx = 0
        tilt: Tilt | None = None
        tv = tilt_value.upper()
        if tv == b"INCLUDE":
            tilt, idx = self._tilt_records(tokens, 0, "include")
        elif tv != b"NONE":
            tilt = self._tilt_file(decode_line(tilt_value).strip())
        if len(tokens) - idx < 13:
            rep.fail(f"expected the 13 numbers of the luminaire records after TILT, found "
                     f"{max(0, len(tokens) - idx)} before the end of the file",
                     len(data) - 1 if data else 0, code="truncated")
        head = to_floats(tokens[idx:idx + 13])
        if head is None:
            self._bad_number(idx, idx + 13)
            raise AssertionError("unreachable")
        check_finite(rep, head, tokens, idx, self._offset)
        lamps = self._int(head[0], idx, "number of lamps")
        if lamps < 0:
            rep.note("negative-lamps", Severity.WARNING,
                     f"number of lamps is {lamps}; read as {-lamps}", self._offset(idx))
            lamps = -lamps
        lumens = float(head[1])
        multiplier = float(head[2])
        nv = self._int(head[3], idx + 3, "number of vertical angles", minimum=1,
                       maximum=MAX_ANGLES)
        nh = self._int(head[4], idx + 4, "number of horizontal angles", minimum=1,
                       maximum=MAX_ANGLES)
        ptype_code = self._int(head[5], idx + 5, "photometric type (1=C, 2=B, 3=A)")
        units_code = self._int(head[6], idx + 6, "units type (1=feet, 2=meters)")
        width, length, height = float(head[7]), float(head[8]), float(head[9])
        ballast, third, watts = float(head[10]), float(head[11]), float(head[12])
        if any(b"." in tokens[idx + k] for k in (0, 3, 4, 5, 6)):
            rep.note("integer-as-decimal", Severity.INFO,
                     "integer fields written with a decimal point (e.g. 3.0)",
                     self._offset(idx))
        if ptype_code not in (1, 2, 3):
            rep.fail(f"photometric type must be 1 (C), 2 (B) or 3 (A), found {ptype_code}",
                     self._offset(idx + 5), code="bad-type")
        ptype = {1: PhotometricType.C, 2: PhotometricType.B, 3: PhotometricType.A}[ptype_code]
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
        have = len(tokens) - idx
        if have < needed:
            line, _ = rep.position(self._offset(idx - 10))
            rep.fail(f"expected {needed} numbers ({nv} vertical angles, {nh} horizontal angles, "
                     f"{nh} x {nv} candela values, declared on line {line}), found {have} "
                     "before the end of the file", len(data) - 1, code="truncated")
        values = to_floats(tokens[idx:idx + needed])
        if values is None:
            self._bad_number(idx, idx + needed)
            raise AssertionError("unreachable")
        check_finite(rep, values, tokens, idx, self._offset)
        if have > needed:
            extra = tokens[idx + needed:idx + needed + 3]
            rep.note("trailing-data", Severity.WARNING,
                     f"{have - needed} token(s) after the candela values ignored "
                     f"(starting {' '.join(t.decode('latin-1') for t in extra)[:60]!r})",
                     self._offset_from_end(have - needed))
        vert = values[:nv]
        horiz = values[nv:nv + nh]
        cand = values[nv + nh:].reshape(nh, nv)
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
        cand = finish_candela(
            rep, values[nv + nh:], cand, scale, _WORDS, tokens=tokens, base=idx + nv + nh,
            offset_of=self._offset, scale_name=lambda: f"candela scale {scale:g}",
            overflow=lambda: f"candela scale (multiplier x ballast factor"
                             f"{' x ballast-lamp factor' if old else ''}) is {scale:g}: more "
                             f"than the limit of {MAX_CANDELA:g} cd once applied",
            overflow_offset=lambda: self._offset(idx - 11), tilt=tilt,
            tilt_offset=self.start - 1)
        if scale <= 0:
            rep.note("bad-multiplier", Severity.ERROR,
                     f"candela scale (multiplier x ballast factor) is {scale:g}; expected > 0",
                     self._offset(idx - 11))
        mult = Multipliers(
            candela_multiplier=multiplier,
            ballast_factor=ballast,
            ballast_lamp_factor=blp,
            future_use=third if version in ("LM-63-1995", "LM-63-2002", "LM-63-unknown")
            else None,
            file_generation_type=third if version == "LM-63-2019" else None,
            flux_scale=1.0,
            scale=scale,
        )
        symmetry = self._symmetry(horiz, ptype, idx + nv)
        f = _FEET if units is LengthUnit.FEET else 1.0
        opening = luminous_opening(width * f, length * f, height * f)
        return PhotometricProfile(
            format="ies",
            version=version,
            photometric_type=ptype,
            vertical_angles=readonly(vert),
            horizontal_angles=readonly(horiz),
            candela=readonly(cand),
            symmetry=symmetry,
            units=units,
            opening=opening,
            lamp_count=lamps,
            lumens_per_lamp=None if lumens < 0 else lumens,
            multipliers=mult,
            input_watts=watts,
            tilt=tilt,
            keywords=keywords,
            labels=labels,
            eulumdat=None,
            source_path=self.src.path,
            content=self.src.data,
            diagnostics=tuple(rep.diagnostics),
        )

    # -- helpers ---------------------------------------------------------------------------
    def _offset(self, k: int) -> int:
        """Byte offset of body token k (only for diagnostics and errors)."""
        off = nth_token(self.data, self.start, k, _SEPARATORS)
        return len(self.data) - 1 if off is None else off

    def _offset_from_end(self, count: int) -> int:
        """Byte offset of the count-th token from the end of the body."""
        off = nth_token(self.data, self.start, len(self.tokens) - count, _SEPARATORS)
        return self.start if off is None else off

    def _bad_number(self, lo: int, hi: int) -> None:
        k = first_non_number(self.tokens, lo, hi)
        if k is not None:
            self.rep.fail(f"expected a number, found {describe_token(self.tokens[k])}",
                          self._offset(k), code="not-a-number")

    def _int(self, value: float, k: int, what: str, minimum: int | None = None,
             maximum: int | None = None) -> int:
        if not float(value).is_integer():
            self.rep.fail(f"{what} must be a whole number, found {describe_token(self.tokens[k])}",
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
        if ptype is PhotometricType.C:
            lo, hi = (0.0, 180.0) if axis == "vertical" else (0.0, 360.0)
        else:
            lo, hi = -90.0, 90.0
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

    def _tilt_records(self, tokens: list[bytes], idx: int, source: str) -> tuple[Tilt, int]:
        rep = self.rep
        if len(tokens) - idx < 2:
            rep.fail("TILT=INCLUDE: expected the lamp-to-luminaire geometry and the number of "
                     "tilt angles", len(self.data) - 1, code="truncated")
        head = to_floats(tokens[idx:idx + 2])
        if head is None:
            self._bad_number(idx, idx + 2)
            raise AssertionError("unreachable")
        geometry = self._int(head[0], idx, "TILT lamp-to-luminaire geometry (1, 2 or 3)")
        if geometry not in (1, 2, 3):
            rep.note("bad-tilt-geometry", Severity.WARNING,
                     f"TILT lamp-to-luminaire geometry must be 1, 2 or 3, found {geometry}",
                     self._offset(idx))
        count = self._int(head[1], idx + 1, "number of tilt angles", minimum=0,
                          maximum=MAX_ANGLES)
        idx += 2
        if len(tokens) - idx < 2 * count:
            rep.fail(f"TILT: expected {count} angles and {count} factors, found "
                     f"{len(tokens) - idx} numbers", len(self.data) - 1, code="truncated")
        vals = to_floats(tokens[idx:idx + 2 * count])
        if vals is None:
            self._bad_number(idx, idx + 2 * count)
            raise AssertionError("unreachable")
        check_finite(rep, vals, tokens, idx, self._offset)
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
        return Tilt(source, geometry, readonly(angles), readonly(factors)), idx + 2 * count

    def _tilt_file(self, name: str) -> Tilt | None:
        rep = self.rep
        tilt_line = rep.position(self.start - 1)[0]
        if self.src.path is None:
            rep.note("tilt-file-unresolved", Severity.WARNING,
                     f"TILT={name}: no folder to look in (data given as bytes); tilt ignored",
                     line=tilt_line)
            return None
        folder = os.path.dirname(os.path.abspath(self.src.path))
        path = resolve_beside(folder, name)
        if path is None:
            rep.note("tilt-file-unresolved", Severity.WARNING,
                     f"TILT={name}: no such file in {folder} (tilt files are looked up beside "
                     "the photometric file only); tilt ignored", line=tilt_line)
            return None
        tsrc = load_source(path)
        tdata, _ = normalise(tsrc, path, False)
        sub = _Reader(tsrc, tdata, Reporter(tdata, path, rep.strict))
        sub.start = 0
        sub.tokens = tdata.replace(b",", b" ").split()
        tilt, _end = sub._tilt_records(sub.tokens, 0, name)
        # what the tilt file's reader recovered from (a bad geometry, negative factors set to
        # 0) is part of reading this file: recorded at its TILT line, naming the tilt file
        # and the line there
        for d in sub.rep.diagnostics:
            where = f", line {d.line}" if d.line is not None else ""
            rep.diagnostics.append(Diagnostic(d.code, d.severity, tilt_line, None,
                                              f"tilt file {name}{where}: {d.message}"))
        return tilt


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
    real, root = os.path.realpath(candidate), os.path.realpath(folder)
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
    are added when missing. The file is written atomically (a temporary file, then renamed).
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

