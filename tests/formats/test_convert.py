"""The converter of numbers: fastnumbers where it is installed, numpy otherwise, and the same
values, refusals and errors whichever converts (usdies.formats.numbers.convert).

fastnumbers (fast_float in C) converts a file's numbers 1.7 to 2 times as fast as numpy,
which is what brings reading the corpus within its floor (benchmarks/parse.py). These tests
hold it to numpy's conversion: token by token (bitwise, signed zeros and subnormals
included), on every corpus file, and on fuzzed files whose outcome (a profile, its
diagnostics, or the error) must not depend on the converter.
"""

from __future__ import annotations

import random
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import usdies
from usdies.formats import numbers

EDGE_TOKENS = [
    b"0", b"-0", b"+0", b"0.0", b"-0.0", b"00001", b"1.", b".5", b"+.5", b"-.5", b"1.e5",
    b"1E+05", b"1e-05", b"2.2250738585072014e-308", b"4.9e-324", b"1e-320", b"2e-400",
    b"1.7976931348623157e308", b"1e400", b"-1e400", b"9007199254740993",
    b"0.1000000000000000055511151231257827", b"1" * 400, b"0" * 400 + b"1",
    b"0." + b"0" * 330 + b"1", b"123456789012345678901234567890e-10",
    b"inf", b"-inf", b"+inf", b"INF", b"Infinity", b"-infinity",
    b"nan", b"-nan", b"NaN", b"nan(1)", b"nan(0x7ff)", b"snan",
    b"1_0", b"1e1_0", b"_1", b"1__0", b"1e", b".e1", b"e5", b"-.", b".", b"+", b"-", b"--1",
    b"+-1", b"1e+", b"1..2", b"1.2.3", b"0x10", b"0x1p3", b"1d5", b"1.5f", b"1,5", b"infinit",
    b"infinityx", b"\xb2", b"\xd9\xa1", b"\xef\xbc\x91", b"1\xa0", b"\x00", b"",
]
"""Tokens either converter might read differently: signs, zeros, subnormals, overflow,
long mantissas, infinities, NaNs, PEP 515 underscores (float() reads 1_0; numpy does, as it
converts by float()), malformed numbers, non-ASCII digits."""


def numpy_convert(tokens: list[bytes]) -> np.ndarray | type[ValueError]:
    try:
        return np.array(tokens, dtype=np.float64)
    except ValueError:
        return ValueError


def ours(tokens: list[bytes]) -> np.ndarray | type[ValueError]:
    try:
        return numbers.convert(tokens)
    except ValueError:
        return ValueError


def same(a: np.ndarray | type[ValueError], b: np.ndarray | type[ValueError]) -> bool:
    """Both refused, or the same float64 bits (any NaN equal to any NaN)."""
    if a is ValueError or b is ValueError:
        return a is b
    assert isinstance(a, np.ndarray) and isinstance(b, np.ndarray)
    if a.dtype != np.float64 or b.dtype != np.float64 or a.shape != b.shape:
        return False
    nan = np.isnan(a)
    return bool((nan == np.isnan(b)).all()
                and (a.view(np.uint64)[~nan] == b.view(np.uint64)[~nan]).all())


@pytest.fixture
def numpy_only() -> Iterator[None]:
    """Every conversion by numpy, as where fastnumbers is not installed."""
    numbers.use_converter("numpy")
    try:
        yield
    finally:
        numbers.use_converter("auto")


def test_fastnumbers_is_the_converter_here() -> None:
    # a declared dependency: without it the reader still reads, at numpy's speed
    assert numbers.converter().startswith("fastnumbers ")


def test_numpy_only_is_numpy(numpy_only: None) -> None:
    assert numbers.converter() == "numpy"
    assert same(ours([b"1.5", b"-0"]), np.array([1.5, -0.0]))


@pytest.mark.parametrize("token", EDGE_TOKENS, ids=repr)
def test_edge_token_converts_as_numpy_converts_it(token: bytes) -> None:
    for tokens in ([token], [b"1", token], [token, b"2.5"]):
        assert same(ours(tokens), numpy_convert(tokens)), tokens


def test_empty_list() -> None:
    out = numbers.convert([])
    assert isinstance(out, np.ndarray) and out.dtype == np.float64 and out.size == 0


def _text(x: float, style: int) -> str:
    return (repr(x), f"{x:.17e}", f"{x:.3f}", f"{x:g}", np.format_float_positional(x))[style]


number_tokens = st.builds(lambda x, s: _text(x, s).encode(),
                          st.floats(allow_nan=False, width=64), st.integers(0, 4))
odd_tokens = st.text(alphabet="0123456789.+-eE_infatyINFATY()x", min_size=1,
                     max_size=12).map(str.encode)
digit_runs = st.builds(lambda sign, a, b, e: (sign + a + ("." + b if b else "") + e).encode(),
                       st.sampled_from(["", "-", "+"]),
                       st.text(alphabet="0123456789", min_size=1, max_size=40),
                       st.text(alphabet="0123456789", max_size=40),
                       st.sampled_from(["", "e5", "e-300", "E+22", "e-22", "e308", "e-330"]))


@settings(max_examples=600, deadline=None)
@given(st.lists(st.one_of(number_tokens, odd_tokens, digit_runs), min_size=1, max_size=30))
def test_any_tokens_convert_as_numpy_converts_them(tokens: list[bytes]) -> None:
    assert same(ours(tokens), numpy_convert(tokens))
    for token in tokens:  # one refused token refuses the list: each alone as well
        assert same(ours([token]), numpy_convert([token])), token


def outcome(data: bytes, fmt: str | None, strict: bool = False) -> tuple[object, ...]:
    """What reading `data` gives, to compare: every field of the profile that reading
    decides (arrays bitwise), or the error's type, message, line, column and code."""
    try:
        p = usdies.read_profile(data, format=fmt, strict=strict)
    except usdies.UsdiesError as exc:
        return ("error", type(exc).__name__, str(exc), getattr(exc, "line", None),
                getattr(exc, "column", None), getattr(exc, "code", None))
    arrays = tuple(a.tobytes() for a in (p.vertical_angles, p.horizontal_angles, p.candela))
    tilt = None if p.tilt is None else (p.tilt.source, p.tilt.geometry, p.tilt.angles.tobytes(),
                                        p.tilt.factors.tobytes())
    return ("profile", arrays, p.candela.shape, tilt, p.version, p.multipliers, p.keywords,
            p.labels, p.eulumdat, p.lamp_count, p.lumens_per_lamp, p.input_watts, p.opening,
            p.symmetry, p.units, p.diagnostics)


def both_ways(data: bytes, fmt: str | None,
              strict: bool = False) -> tuple[tuple[object, ...], tuple[object, ...]]:
    fast = outcome(data, fmt, strict)
    numbers.use_converter("numpy")
    try:
        slow = outcome(data, fmt, strict)
    finally:
        numbers.use_converter("auto")
    return fast, slow


def test_every_corpus_file_reads_the_same_with_either_converter(
        corpus: Path) -> None:
    from corpus import corpus_files

    files = corpus_files()
    assert len(files) > 250
    profiles = 0
    for path in files:
        fmt = "ies" if path.suffix.lower() == ".ies" else "eulumdat"
        fast, slow = both_ways(path.read_bytes(), fmt)
        assert fast == slow, path
        profiles += fast[0] == "profile"
    assert profiles > 250


def test_large_tables_read_the_same_with_either_converter() -> None:
    """Numeric data over 256 KiB goes by blocks (fastnumbers: split and converted; numpy:
    np.fromstring where a block is all finite numbers): the same table either way, and the
    same error for a bad token in a late block."""
    from ies_text import ies_grid

    data, _, _, _ = ies_grid(2000, 60, wide=True)
    assert len(data) > 1 << 19
    fast, slow = both_ways(data, "ies")
    assert fast == slow and fast[0] == "profile"
    for bad in (b"12x5", b"nan", b"1e400", b"nan(2)"):
        k = data.rfind(b" ", 0, len(data) - 5000)   # a value in the last block
        broken = data[:k + 1] + bad + data[data.index(b" ", k + 1):]
        fast, slow = both_ways(broken, "ies")
        assert fast == slow and fast[0] == "error", bad


def test_fuzzed_files_read_the_same_with_either_converter(
        corpus: Path) -> None:
    """Mutated corpus files (benchmarks/fuzzing.py: NaN, infinity, subnormals, bit flips,
    wrong separators, stray tokens...): the same profile or the same error either way."""
    import fuzzing

    files = fuzzing.seed_files(corpus.parent)
    contents = [p.read_bytes() for p in files]
    rng = random.Random(11)
    errors = 0
    for index in rng.sample(range(100_000), 600):
        case = fuzzing.make_input(5, index, files, contents, corpus.parent, bake_every=0)
        fast, slow = both_ways(case.data, case.format, case.strict)
        assert fast == slow, (index, case.kind)
        errors += fast[0] == "error"
    assert 0 < errors < 600
