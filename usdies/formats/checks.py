"""The checks every reader makes of the numbers it read, each with a fast path that costs a
few numpy calls when there is nothing to say: angles increasing and in range
(:func:`angles_ok`, :func:`angle_pair_ok`, else :func:`check_angles` says what is wrong),
values finite (:func:`check_finite`), subnormal intensities read as 0
(:func:`flush_subnormal`; :func:`plain_numbers` tells when none can be there).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..profile import FloatArray, Severity
from .report import Reporter
from .tokens import describe_token

__all__ = [
    "ANGLE_EPS",
    "SMALLEST_NORMAL",
    "angle_pair_ok",
    "angles_ok",
    "check_angles",
    "check_finite",
    "flush_subnormal",
    "has_subnormal",
    "plain_numbers",
    "reduce_max",
    "reduce_min",
]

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

