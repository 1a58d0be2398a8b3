"""The candela table every reader ends with: the file's values times their scale, checked and
cleaned alike whatever the format.

A reader hands :func:`finish_candela` a :class:`RawCandela`, what it found: the intensity
values as the file holds them and in the model's layout, the scale that turns them into
candela, any TILT data, and where they are (the token stream they came from, for messages),
with its format's :class:`CandelaWords`. A table about which there is nothing to say is
scaled and returned in one multiplication (:func:`scaled_if_clean`, the common case, which a
reader may call first, before it makes the record); any other goes through every check, in
order, each one's diagnostic or error worded and placed
alike for every format. No message is made, nor any position looked for, unless one is
needed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._frozen import quick_init
from ..profile import FloatArray, Severity, Tilt
from .checks import flush_subnormal, reduce_max, reduce_min
from .limits import MAX_CANDELA
from .report import Reporter
from .tokens import Tokens, describe_token

__all__ = ["CandelaWords", "RawCandela", "finish_candela", "scaled_if_clean"]


@dataclass(frozen=True)
class CandelaWords:
    """How one format's messages name its intensity values and their scale (see
    :func:`finish_candela`). A reader keeps one for each way its scale is made up.

    `scale` and `overflow` are :meth:`str.format` templates of the reader's
    :attr:`RawCandela.terms`, by position (``"candela scale {0:g}"``), filled in only when
    a message is made."""

    value: str
    """A value in a limit error, before its token: ``"candela value"``, ``"intensity"``."""
    unit: str
    """The values' unit after the token: ``""`` (candela) or ``" cd/klm"``."""
    noun: str
    """In "<n> negative <noun> value(s) set to 0": ``"candela"``, ``"intensity"``."""
    scale: str
    """Template naming the scale (candela per file unit) after "x" in the limit error of a
    peak above MAX_CANDELA: ``"candela scale {0:g}"``."""
    overflow: str
    """Template of the LimitError of a scale whose factors' product overflowed (not
    finite)."""


@quick_init
@dataclass(frozen=True)
class RawCandela:
    """What a reader found of a file's intensities, and what turns them into candela."""

    values: FloatArray
    """The file's intensity values in file order, in the file's unit, finite."""
    table: FloatArray
    """The same values in the model's (horizontal, vertical) layout, shape (H, V); its flat
    index k is reported at value k too. The reader's own array when it is C-contiguous and
    writeable: then it is scaled and cleaned in place (`values` may share its memory and is
    not looked at once scaling begins)."""
    scale: float
    """The factor that turns a value into candela: candela per file unit (cd per cd for IES,
    cd per cd/klm for EULUMDAT)."""
    bounds: tuple[float, float]
    """At most the values' smallest and at least their largest, in the file's unit (a reader
    passes those of every number it read, angles too): they let a table through untouched,
    and nothing else (the checks find the values' own)."""
    plain: bool
    """True when no value's text has an exponent or 300 zeros in a row
    (:func:`~usdies.formats.checks.plain_numbers`): no subnormal value can be there."""
    words: CandelaWords
    """How the format's messages name the values and the scale."""
    terms: tuple[object, ...]
    """What `words`' templates name, by position (the scale, its factors, a line number)."""
    tokens: Tokens
    """The token stream the values were read from (their text and byte offset, for
    messages)."""
    first: int
    """The index in `tokens` of the first value's token (a count of tokens)."""
    scale_at: int | None = None
    """The index in `tokens` of the token where a scale that overflowed is reported (IES:
    the candela multiplier), or None."""
    scale_line: int | None = None
    """The 1-based line where a scale that overflowed is reported (EULUMDAT: the conversion
    factor's), or None."""
    tilt: Tilt | None = None
    """The file's TILT data, whose largest factor x the peak must stay within MAX_CANDELA."""
    tilt_at: int | None = None
    """Byte offset, in the normalised data, where the TILT limit error is reported (the TILT
    line), or None."""


def finish_candela(rep: Reporter, raw: RawCandela) -> FloatArray:
    """The candela table: ``raw.table`` x ``raw.scale``, checked and cleaned alike for every
    format. When the bounds show nothing to check (:func:`scaled_if_clean`: no value below 0,
    the peak within MAX_CANDELA, `plain` values and a scale of at least 1e-7, no TILT data),
    the table scaled; otherwise, in order:

    1. a scale that overflowed (not finite): LimitError ``words.overflow`` (at the token
       ``scale_at``, else at line ``scale_line``), whatever the values (0 x inf is not 0);
    2. the largest value x scale above MAX_CANDELA (1e15 cd): LimitError "<words.value>
       <token><words.unit> x <words.scale> is <peak> cd, more than the limit of 1e+15 cd";
       checked in file order before anything is scaled, so nothing overflows to infinity;
    3. with TILT data, its largest factor x that peak above MAX_CANDELA: LimitError at
       ``tilt_at`` (the TILT line);
    4. scaled (a negative value that overflows becomes -inf, then 0); negative values set to
       0 with an ERROR ``negative-candela`` diagnostic "<n> negative <words.noun> value(s)
       set to 0" at the first;
    5. subnormal values set to 0 (:func:`~usdies.formats.checks.flush_subnormal`); none are
       looked for when the values are `plain` and the scale is at least 1e-7: written
       without an exponent, a value other than 0 needs 300 zeros to be under 1e-300, so a
       product is 0 or over 1e-307.

    A table with no negative value is not searched for one, so the checked path pays a
    minimum and a maximum for the checks. Returns a C-contiguous array: ``raw.table`` itself,
    scaled and cleaned in place, when it is C-contiguous and writeable, else a new array.

    The readers try :func:`scaled_if_clean` themselves first and make the record only when
    it says no: a small file's read then pays nothing for it.
    """
    quick = scaled_if_clean(raw.table, raw.scale, raw.bounds, raw.plain and raw.tilt is None)
    if quick is not None:
        return quick
    values, table, scale, words = raw.values, raw.table, raw.scale, raw.words
    tokens, first = raw.tokens, raw.first

    def offset_of(k: int) -> int:
        return tokens.offset(first + k)

    if not math.isfinite(scale):  # each factor is finite: their product overflowed
        rep.fail(words.overflow.format(*raw.terms),
                 None if raw.scale_at is None else tokens.offset(raw.scale_at),
                 line=raw.scale_line, code="too-large", limit=True)
    lo, hi = float(reduce_min(values)), float(reduce_max(values))
    peak = (hi if scale >= 0 else lo) * scale  # a Python float: inf on overflow, never a warning
    if peak > MAX_CANDELA:
        k = int(np.argmax(values)) if scale >= 0 else int(np.argmin(values))
        rep.fail(f"{words.value} {describe_token(tokens.text(first + k))}{words.unit} x "
                 f"{words.scale.format(*raw.terms)} is {peak:g} cd, more than the limit of "
                 f"{MAX_CANDELA:g} cd", offset_of(k), code="too-large", limit=True)
    tilt = raw.tilt
    if tilt is not None and tilt.factors.size and peak > 0:
        top = float(tilt.factors.max())
        if peak * top > MAX_CANDELA:
            where = "TILT=INCLUDE data" if tilt.source == "include" else \
                f"tilt file {tilt.source}"
            rep.fail(f"TILT factor {top:g} ({where}) x peak intensity {peak:g} cd is more "
                     f"than the limit of {MAX_CANDELA:g} cd", raw.tilt_at, code="too-large",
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
    if raw.plain and scale >= 1e-7:
        return cand
    return flush_subnormal(rep, cand, offset_of)


def scaled_if_clean(table: FloatArray, scale: float, bounds: tuple[float, float],
                    plain: bool) -> FloatArray | None:
    """`table` x `scale` where :func:`finish_candela` would find nothing to say, else None:
    when the values (`bounds`: at most their smallest, at least their largest) are none below
    0, the peak times `scale` (at least 1e-7) is within MAX_CANDELA and they are `plain` (no
    subnormal can come of them; the caller passes False when a TILT factor is to be
    checked). Scaled in place, as finish_candela does: only a C-contiguous, writeable table
    (a read-only one only with a scale of 1, returned as it is). The first step of
    finish_candela, and all of it for nearly every file."""
    lo, hi = bounds
    if not (plain and scale >= 1e-7 and lo >= 0.0 and hi * scale <= MAX_CANDELA) \
            or not table.flags.c_contiguous:
        return None   # (NaN compares false: such a scale or bound goes the long way)
    if scale != 1.0:
        if not table.flags.writeable:
            return None
        np.multiply(table, scale, out=table)
    return table
