"""Property tests: whatever the wrapping, separators and line endings, the numbers read back."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import usdies

finite = st.floats(min_value=0, max_value=1e6, allow_nan=False, allow_infinity=False,
                   allow_subnormal=False)
separator = st.sampled_from([" ", "  ", "\t", ",", ", ", " ,", "\t,\t"])
eol = st.sampled_from(["\n", "\r\n", "\r"])


def number_text(x: float, style: int) -> str:
    if style == 0:
        return repr(x)
    if style == 1:
        return f"{x:.17e}"
    return np.format_float_positional(x, unique=True)


@st.composite
def ies_files(draw: st.DrawFn) -> tuple[bytes, np.ndarray, np.ndarray, np.ndarray]:
    nv = draw(st.integers(1, 12))
    nh = draw(st.sampled_from([1, 3, 5]))
    steps = draw(st.lists(st.floats(0.5, 10), min_size=nv, max_size=nv))
    vert = np.minimum(np.cumsum([0.0, *steps[:-1]]), 180.0)
    vert = np.unique(vert)
    nv = vert.size
    horiz = {1: [0.0], 3: [0.0, 45.0, 90.0], 5: [0.0, 90.0, 180.0, 270.0, 360.0]}[nh]
    cand = np.array(draw(st.lists(finite, min_size=nv * nh, max_size=nv * nh))).reshape(nh, nv)
    style = draw(st.integers(0, 2))
    nums = ["1", "-1", "1", str(nv), str(nh), "1", "2", "0", "0", "0", "1", "1", "25"]
    nums += [number_text(float(x), style) for x in vert]
    nums += [number_text(float(x), style) for x in horiz]
    nums += [number_text(float(x), style) for x in cand.reshape(-1)]
    newline = draw(eol)
    parts: list[str] = []
    for tok in nums:
        parts.append(tok)
        parts.append(newline if draw(st.integers(0, 5)) == 0 else draw(separator))
    header = newline.join(["IESNA:LM-63-2002", "[TEST] generated", "[MANUFAC] hypothesis",
                           "TILT=NONE"]) + newline
    text = header + "".join(parts) + draw(st.sampled_from(["", newline, "\x1a", newline + "\x1a"]))
    data = text.encode("ascii")
    if draw(st.booleans()):
        data = b"\xef\xbb\xbf" + data
    return data, vert, np.array(horiz), cand


@settings(max_examples=150, deadline=None)
@given(ies_files())
def test_ies_tokenizer_reads_every_number_exactly(case: tuple[bytes, np.ndarray, np.ndarray,
                                                              np.ndarray]) -> None:
    data, vert, horiz, cand = case
    p = usdies.read_profile(data, format="ies")
    np.testing.assert_array_equal(p.vertical_angles, vert)
    np.testing.assert_array_equal(p.horizontal_angles, horiz)
    np.testing.assert_array_equal(p.candela, cand)
    assert not [d for d in p.diagnostics if d.severity is not usdies.Severity.INFO]


@st.composite
def ldt_files(draw: st.DrawFn) -> tuple[bytes, np.ndarray]:
    ng = draw(st.integers(2, 10))
    gam = np.linspace(0, 180, ng)
    vals = np.array(draw(st.lists(finite, min_size=ng, max_size=ng)))
    comma = draw(st.booleans())
    newline = draw(eol)

    def f(x: float) -> str:
        s = np.format_float_positional(x, unique=True)
        return s.replace(".", ",") if comma else s

    lines = ["Gen", "1", "1", "1", "0", str(ng), "0", "r", "n", "1", "f", "d",
             "100", "0", "10", "50", "0", "0", "0", "0", "0", "100", f(75.5), "1", "0", "1",
             "1", "LED", "1000", "3000K", "80", f(10.5)]
    lines += [f(0.1 * i) for i in range(10)] + ["0"] + [f(g) for g in gam] + [f(v) for v in vals]
    pad = draw(st.sampled_from(["", " ", "\t"]))
    return (newline.join(pad + x + pad for x in lines) + newline).encode("ascii"), vals


@settings(max_examples=100, deadline=None)
@given(ldt_files())
def test_eulumdat_tokenizer_reads_every_number_exactly(case: tuple[bytes, np.ndarray]) -> None:
    data, vals = case
    p = usdies.read_profile(data, format="eulumdat")
    np.testing.assert_array_equal(p.candela[0], vals)   # 1000 lm: cd/klm x 1 = cd
    assert p.eulumdat is not None and p.eulumdat.light_output_ratio == 75.5



# -- data of more than 256 KiB, read a block at a time (converted by np.fromstring where a block
# is all numbers): each number as splitting the whole text and converting the tokens reads it
def _large_ies(values: np.ndarray, sep: str = " ", eol: str = "\n", every: int = 9) -> bytes:
    """A type C file of 2 vertical (0, 90) x len(values) / 2 horizontal angles (0 to 360)
    holding `values`, written with `sep` between numbers and `eol` after every `every`."""
    nh = values.size // 2
    nums = ["1", "-1", "1", "2", str(nh), "1", "2", "0", "0", "0", "1", "1", "25", "0", "90"]
    nums += [repr(float(x)) for x in np.linspace(0, 360.0, nh)]
    nums += [repr(float(x)) for x in values]
    lines = [sep.join(nums[i:i + every]) for i in range(0, len(nums), every)]
    return ("IESNA:LM-63-2002" + eol + "[TEST] large" + eol + "TILT=NONE" + eol
            + eol.join(lines) + eol).encode("ascii")


def _at(data: bytes, token: bytes) -> tuple[int, int]:
    """1-based (line, column) of the first `token` in `data` that blanks surround."""
    off = data.index(b" " + token + b" ") + 1
    return data.count(b"\n", 0, off) + 1, off - (data.rfind(b"\n", 0, off) + 1) + 1


@pytest.mark.parametrize("sep, eol", [(" ", "\n"), ("\t", "\r\n"), (",", "\n"), (", ", "\r"),
                                      ("   ", "\n\n")])
def test_large_data_reads_every_number_exactly(sep: str, eol: str) -> None:
    rng = np.random.default_rng(7)
    # 0 to 17 decimals (repr's shortest digits beyond 12 or so)
    values = np.array([round(x, int(d)) for x, d in zip(
        rng.random(120_000) * 1e4, rng.integers(0, 18, 120_000), strict=True)])
    data = _large_ies(values, sep, eol)
    assert len(data) > 4 * 256 * 1024
    p = usdies.read_profile(data, format="ies")
    np.testing.assert_array_equal(p.candela, values.reshape(-1, 2))
    np.testing.assert_array_equal(p.horizontal_angles,
                                  [float(repr(float(x))) for x in np.linspace(0, 360.0, 60_000)])
    assert not [d for d in p.diagnostics if d.severity is not usdies.Severity.INFO]


def test_large_eulumdat_data_with_decimal_commas_reads_every_number_exactly() -> None:
    rng = np.random.default_rng(8)
    planes, gammas = 4000, np.linspace(0, 180, 37)
    values = np.round(rng.random(planes * 37) * 500, 3)
    lines = ["Large", "1", "0", str(planes), "0", "37", "5", "r", "n", "1", "f", "d",
             "100", "0", "10", "50", "0", "0", "0", "0", "0", "100", "75,5", "1", "0", "1",
             "1", "LED", "1000", "3000K", "80", "10,5"] + ["0,5"] * 10
    for column in (np.arange(planes) * (360 / planes), gammas, values):
        lines += [repr(float(x)).replace(".", ",") for x in column]
    data = ("\r\n".join(lines) + "\r\n").encode("ascii")
    assert len(data) > 4 * 256 * 1024
    p = usdies.read_profile(data, format="eulumdat")
    np.testing.assert_array_equal(p.candela, values.reshape(planes, 37))   # 1000 lm: cd/klm
    np.testing.assert_array_equal(p.vertical_angles, gammas)


@pytest.mark.parametrize("bad, message", [
    (b"nan(1)", "expected a number, found 'nan\\(1\\)'"),  # np.fromstring reads NaN there
    (b"1.5x", "expected a number, found '1.5x'"),
    (b"inf", "expected a finite number, found 'inf'"),
    (b"NaN", "expected a finite number, found 'NaN'"),
], ids=["nan-parenthesis", "letters", "inf", "nan"])
def test_a_bad_value_deep_in_large_data_is_reported_where_it_is(bad: bytes, message: str) \
        -> None:
    values = np.arange(120_000, dtype=float) % 977 + 0.5
    data = _large_ies(values)
    # the 100,000th candela value, in the fourth block of 256 KiB or later, becomes `bad`
    target = b" %s " % repr(float(values[100_000])).encode()
    cut = data.index(target, data.index(b"\n", len(data) * 3 // 4))
    data = data[:cut] + b" " + bad + b" " + data[cut + len(target):]
    with pytest.raises(usdies.ParseError, match=message) as e:
        usdies.read_profile(data, format="ies")
    assert (e.value.line, e.value.column) == _at(data, bad)


def test_a_block_of_blanks_in_large_data_is_no_number() -> None:
    # np.fromstring reads a text of blanks alone as [-1.0]: such a block must count as none
    values = np.arange(120_000, dtype=float) % 977
    data = _large_ies(values)
    mid = data.index(b"\n", len(data) // 2)
    data = data[:mid] + b" " * (3 * 256 * 1024) + data[mid:]
    p = usdies.read_profile(data, format="ies")
    np.testing.assert_array_equal(p.candela, values.reshape(-1, 2))


def test_trailing_values_after_large_data_are_counted_and_located() -> None:
    values = np.arange(120_000, dtype=float) % 977 + 0.5
    data = _large_ies(values) + b"7 8 9 " * 100_000
    p = usdies.read_profile(data, format="ies")
    d = next(d for d in p.diagnostics if d.code == "trailing-data")
    assert d.message == ("300000 token(s) after the candela values ignored (starting "
                         "'7 8 9')")
    off = data.index(b"\n7 8 9 ") + 1
    assert (d.line, d.column) == (data.count(b"\n", 0, off) + 1, 1)
    np.testing.assert_array_equal(p.candela, values.reshape(-1, 2))


@settings(max_examples=300, deadline=None)
@given(values=st.lists(st.floats(-1e300, 1e300, allow_nan=False, allow_subnormal=True),
                       min_size=1, max_size=12),
       scale=st.sampled_from([1.0, 2.0, 0.5, 1e-7, 1e-9, 0.0, -1.0, 1e3, 1e12, 1e300]),
       plain=st.booleans())
def test_the_quick_candela_path_is_finish_candela_where_it_speaks_for_it(
        values: list[float], scale: float, plain: bool) -> None:
    """scaled_if_clean gives what finish_candela's checks give, or None: never another table.
    (`plain` is the caller's promise that no value is subnormal: kept here by flushing
    them.)"""
    from usdies.errors import UsdiesError
    from usdies.formats.candela import CandelaWords, RawCandela, finish_candela, scaled_if_clean
    from usdies.formats.checks import SMALLEST_NORMAL
    from usdies.formats.report import Reporter
    from usdies.formats.tokens import BLANKS, Tokens

    raw = np.array(values)
    if plain:
        raw[np.abs(raw) < SMALLEST_NORMAL] = 0.0
    bounds = (float(raw.min()), float(raw.max()))
    quick = scaled_if_clean(raw.copy(), scale, bounds, plain)
    rep = Reporter(b"1", None, False)
    table = raw.copy()
    words = CandelaWords("candela value ", "", "candela", "scale", "overflow")
    try:   # bounds that let nothing through untouched: every check runs
        slow = finish_candela(rep, RawCandela(
            table.copy(), table, scale, (-np.inf, np.inf), plain, words, (),
            Tokens(b"1", 0, BLANKS, b" "), 0))
    except UsdiesError:
        assert quick is None
        return
    if quick is not None:
        assert not rep.diagnostics
        np.testing.assert_array_equal(quick, slow)


def test_the_quick_candela_path_takes_the_common_case_and_leaves_the_rest() -> None:
    from usdies.formats.candela import scaled_if_clean

    t = np.array([[0.0, 10.0, 250.5]])
    assert scaled_if_clean(t, 2.0, (0.0, 250.5), True) is t and t.tolist() == [[0, 20, 501]]
    for args in [(-1.0, 250.5, True),      # a negative value: finish_candela's note
                 (0.0, 250.5, False),      # perhaps subnormal: finish_candela looks
                 (0.0, 1e15, True)]:       # above the limit once scaled
        assert scaled_if_clean(np.array([[0.0, 1.0]]), 2.0, args[:2], args[2]) is None
    assert scaled_if_clean(np.array([[0.0, 1.0]]), 1e-9, (0.0, 1.0), True) is None
    frozen = np.array([[1.0, 2.0]])
    frozen.setflags(write=False)
    assert scaled_if_clean(frozen, 2.0, (1.0, 2.0), True) is None
    assert scaled_if_clean(frozen, 1.0, (1.0, 2.0), True) is frozen


_ANGLE = st.one_of(st.floats(-400, 400), st.sampled_from(
    [0.0, 90.0, 180.0, 360.0, -90.0, 1e-7, 180.0 + 1e-7]))
"""Finite angles: angle_pair_ok's callers have checked that every number is (see below)."""


@settings(max_examples=400, deadline=None)
@given(first=st.lists(_ANGLE, min_size=1, max_size=6), second=st.lists(_ANGLE, min_size=1,
                                                                        max_size=6),
       ranges=st.sampled_from([((0.0, 180.0), (0.0, 360.0)), ((-90.0, 90.0), (-90.0, 90.0))]),
       sort=st.booleans())
def test_the_angle_pair_check_is_two_angle_checks(first: list[float], second: list[float],
                                                  ranges: tuple[tuple[float, float], ...],
                                                  sort: bool) -> None:
    """angle_pair_ok on two sets listed one after the other says what angles_ok says of each
    (whatever the step from the last of the first set to the first of the second)."""
    from usdies.formats import checks as C

    if sort:  # mostly valid sets, so that the True side is exercised as well
        first, second = sorted(first), sorted(second)
    values = np.array(first + second)
    expected = C.angles_ok(np.array(first), *ranges[0]) and \
        C.angles_ok(np.array(second), *ranges[1])
    assert C.angle_pair_ok(values, len(first), len(second), *ranges) is expected
    assert values.tolist() == first + second or np.isnan(values).any()  # not written to


def test_the_angle_pair_check_ignores_the_step_between_the_sets() -> None:
    from usdies.formats import checks as C

    v = np.array([0.0, 45.0, 90.0, 0.0, 90.0])  # vertical 0..90, then horizontal 0, 90
    assert C.angle_pair_ok(v, 3, 2, (0.0, 180.0), (0.0, 360.0))
    assert C.angle_pair_ok(np.array([90.0, 0.0]), 1, 1, (0.0, 180.0), (0.0, 360.0))
    assert not C.angle_pair_ok(np.array([0.0, 90.0, 90.0, 0.0]), 3, 1, (0.0, 180.0),
                               (0.0, 360.0))          # a repeated vertical angle
    assert not C.angle_pair_ok(np.array([0.0, 90.0, 0.0, 0.0]), 2, 2, (0.0, 180.0),
                               (0.0, 360.0))          # a repeated horizontal angle
    assert not C.angle_pair_ok(np.array([0.0, 190.0, 0.0]), 2, 1, (0.0, 180.0),
                               (0.0, 360.0))          # out of range


@pytest.mark.parametrize("inside", [[np.inf, np.inf], [-np.inf, -np.inf], [np.nan, np.nan],
                                    [np.inf, -np.inf], [np.nan, 10.0]])
def test_angles_that_are_not_finite_fail_the_angle_check_without_a_warning(
        inside: list[float]) -> None:
    import warnings

    from usdies.formats import checks as C

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not C.angles_ok(np.array([0.0, *inside, 90.0]), 0.0, 180.0)
