"""Reading what a DCC authored, defensively: every value usdies takes from a stage goes through
one of these readers.

A stage can hold anything Sdf allows on any attribute: a float where UsdLux declares a colour,
an int, a bool or an asset where a number is expected, a time sample of another type than its
attribute, NaN, 1e-320, 65504 (half's largest), 1e38. Each reader takes the composed value
(what ``Usd.Attribute.Get`` returned, or :data:`UNREADABLE` when USD itself could not read
it) and returns the value the processor uses, or the fallback with a problem recorded: one
line naming the attribute, what was found and what was expected, which the caller turns into
an error of that light alone (the time a sample is read at is named by the caller, which
knows it). None of them raises, whatever the value.

The ranges keep the arithmetic on accepted values finite: a renderer computes
``intensity x 2^exposure`` in 32-bit floats, so an exposure past 2^127 cannot be rendered by
anyone and is refused here (``2.0 ** 2000`` would raise OverflowError in Python); what usdies
authors as ``float`` must be a finite 32-bit float (:func:`fits_float`).
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["EXPOSURE_LIMIT", "FLOAT_MAX", "UNREADABLE", "all_finite", "asset", "color", "describe",
           "fits_float", "flag", "get", "number", "reason", "token"]

FLOAT_MAX = 3.4028234663852886e38
"""The largest finite 32-bit float: what USD's ``float`` attributes hold."""

EXPOSURE_LIMIT = 126.0
"""inputs:exposure is accepted from -126 to 126 stops: renderers compute 2^exposure in 32-bit
floats, which hold it up to 2^127 (normal numbers from 2^-126)."""


class _Unreadable:
    """A value USD could not read (its Get raised); see :data:`UNREADABLE`."""

    def __init__(self, reason: str = "") -> None:
        self.reason = reason

    def __repr__(self) -> str:
        return f"unreadable ({self.reason})" if self.reason else "unreadable"


UNREADABLE = _Unreadable()
"""Stands for a value whose read raised (:func:`get` returns a fresh one with the reason)."""


def get(attr: Any, code: Any = None) -> Any:
    """``attr.Get(code)`` (the default time when `code` is None), or an unreadable marker
    (with USD's reason) when USD raises reading it: a time sample that does not convert to
    its attribute's type, a value clip that does not read."""
    try:
        return attr.Get() if code is None else attr.Get(code)
    except Exception as exc:   # Tf.ErrorException, and whatever a broken clip gives
        return _Unreadable(reason(exc))


def reason(exc: BaseException) -> str:
    """What an exception says, in one line; for USD's, without the C++ function and source
    line it comes from: the message of its last error (USD's parse errors name the file,
    line and column)."""
    import re

    text = str(exc).strip()
    found = re.findall(r" : '(.*?)'\s*$", text, flags=re.MULTILINE | re.DOTALL)
    lines = (found[-1] if found else text).strip().splitlines()
    said = lines[-1].strip() if lines else type(exc).__name__
    return re.sub(r"pxrInternal_v\w+?__pxrReserved__::", "", said)


def describe(value: Any) -> str:
    """A found value as a message names it: its type and (the start of) its repr."""
    if isinstance(value, _Unreadable):
        return repr(value)
    try:
        text = repr(value)
    except Exception:   # a broken __repr__ must not cost the light its message
        text = "?"
    return f"{type(value).__name__} {text[:60]}{'...' if len(text) > 60 else ''}"


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def number(problems: list[str], name: str, value: Any, default: float, *,
           minimum: float | None = None, maximum: float | None = None,
           above: float | None = None, unit: str = "") -> float:
    """A scalar control (an int or a float of any width; not a bool, a string, an array or a
    vector), finite and inside its range; `default` (with a problem) otherwise, and `default`
    (without one) when nothing is authored (`value` None)."""
    if value is None:
        return default
    if not _is_number(value):
        problems.append(f"{name} is {describe(value)}; expected a number{unit}")
        return default
    try:
        v = float(value)
    except OverflowError:   # an int past the largest double
        v = math.inf if value > 0 else -math.inf
    if not math.isfinite(v):
        problems.append(f"{name} is {v}; expected a finite number{unit}")
        return default
    if minimum is not None and maximum is not None and not minimum <= v <= maximum:
        problems.append(f"{name} is {v:g}; expected a number{unit} from {minimum:g} to "
                        f"{maximum:g}")
        return default
    if minimum is not None and v < minimum:
        problems.append(f"{name} is {v:g}; expected a number{unit} >= {minimum:g}")
        return default
    if maximum is not None and v > maximum:
        problems.append(f"{name} is {v:g}; expected a number{unit} <= {maximum:g}")
        return default
    if above is not None and not v > above:
        problems.append(f"{name} is {v:g}; expected a number{unit} > {above:g}")
        return default
    return v


def color(problems: list[str], name: str, value: Any,
          default: tuple[float, float, float] = (1.0, 1.0, 1.0)
          ) -> tuple[float, float, float]:
    """A colour: a vector of three finite numbers >= 0 (``color3f`` and the other Gf.Vec3
    types; not a scalar, a string, an array or a vector of another size)."""
    if value is None:
        return default
    from pxr import Gf

    if not isinstance(value, (Gf.Vec3f, Gf.Vec3d, Gf.Vec3h, Gf.Vec3i)):
        problems.append(f"{name} is {describe(value)}; expected a colour (three numbers)")
        return default
    try:
        c = (float(value[0]), float(value[1]), float(value[2]))
    except (OverflowError, TypeError, ValueError):
        c = (math.nan, math.nan, math.nan)
    if not all(0 <= x <= FLOAT_MAX for x in c):   # (NaN fails the test too)
        problems.append(f"{name} is {c}; expected three finite numbers >= 0 (that a 32-bit "
                        "float holds)")
        return default
    return c


def _typed(problems: list[str], name: str, value: Any, default: Any, kind: Any,
           expected: str) -> Any:
    if value is None:
        return default
    if not isinstance(value, kind):
        problems.append(f"{name} is {describe(value)}; expected {expected}")
        return default
    return value


def token(problems: list[str], name: str, value: Any, default: str) -> str:
    """A token (a ``token`` or ``string`` attribute's text)."""
    return str(_typed(problems, name, value, default, str, "a token"))


def flag(problems: list[str], name: str, value: Any, default: bool) -> bool:
    """A ``bool``: True or False, not a number standing for one."""
    return bool(_typed(problems, name, value, default, bool, "a bool (true or false)"))


def asset(problems: list[str], name: str, value: Any) -> Any:
    """An asset path (``Sdf.AssetPath``), or None (with a problem for anything else)."""
    from pxr import Sdf

    return _typed(problems, name, value, None, Sdf.AssetPath, "an asset path (@...@)")


def all_finite(value: Any) -> bool:
    """True when every number in `value` is finite: a scalar, a Gf vector, matrix or
    quaternion, a Vt array, a list, a dict (metadata, customData) of them; other values (a
    string, an asset path) hold none."""
    if isinstance(value, bool) or value is None or isinstance(value, (str, bytes)):
        return True
    if isinstance(value, (int, float)):
        return math.isfinite(value)
    if isinstance(value, dict):
        return all(all_finite(v) for v in value.values())
    for part in ("GetReal", "GetImaginary"):   # a Gf quaternion
        if hasattr(value, part) and not all_finite(getattr(value, part)()):
            return False
    try:
        items = list(value)
    except TypeError:
        return True
    return all(all_finite(v) for v in items)


def fits_float(*values: float | None) -> bool:
    """True when every value that is not None is a finite number a 32-bit ``float``
    attribute holds as finite (what USD would write as inf is not)."""
    return all(v is None or (math.isfinite(v) and abs(v) <= FLOAT_MAX) for v in values)
