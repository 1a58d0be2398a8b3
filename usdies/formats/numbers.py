"""Number conversion: byte tokens to float64, as numpy converts them, by the fastest means
installed.

fastnumbers (a dependency: fast_float in C) converts where it is installed, numpy where it
is not (a DCC's Python): the same values, refusals and errors either way
(tests/formats/test_convert.py holds the two to that). :func:`use_converter` picks one for the rest
of the process (the parse benchmark's ``--converter numpy``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ..profile import FloatArray

__all__ = [
    "convert",
    "converter",
    "fastnumbers_in_use",
    "first_non_number",
    "to_floats",
    "use_converter",
]

_try_array: Callable[..., FloatArray] | None
try:  # the converter of numbers, where it is installed (a dependency; numpy alone reads too)
    from fastnumbers import try_array as _try_array
except ImportError:  # pragma: no cover - numpy alone (a DCC's Python without it)
    _try_array = None


def use_converter(name: str) -> None:
    """Convert with ``"numpy"`` alone from now on, as where fastnumbers is not installed, or
    with ``"auto"``: fastnumbers where it is (the default).

    Raises:
        ValueError: another name."""
    global _try_array
    if name == "numpy":
        _try_array = None
    elif name == "auto":
        try:
            from fastnumbers import try_array
        except ImportError:  # pragma: no cover - numpy alone
            _try_array = None
        else:
            _try_array = try_array
    else:
        raise ValueError(f"converter must be 'auto' or 'numpy', not {name!r}")


def fastnumbers_in_use() -> bool:
    """True when :func:`convert` converts with fastnumbers (see :func:`use_converter`)."""
    return _try_array is not None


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
    numpy's whichever converter ran. tests/formats/test_convert.py holds the two to that."""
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

