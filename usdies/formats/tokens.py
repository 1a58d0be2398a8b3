"""The tokeniser: a file's numeric data, split into tokens and converted, a block at a time.

A token is a run of bytes that are no separators (the blanks; for IES the comma too). The
readers take their numbers from a :class:`Tokens` stream straight from the normalised bytes,
never from a decoded text, and only a message ever asks where token k is (:func:`nth_token`,
:meth:`Tokens.offset`) or what it says (:func:`token_at`, :meth:`Tokens.text`,
:func:`describe_token`).
"""

from __future__ import annotations

import functools
import re
import warnings
from typing import NoReturn

import numpy as np
import numpy.typing as npt

from ..profile import FloatArray
from .numbers import convert, fastnumbers_in_use, first_non_number

__all__ = [
    "BLANKS",
    "NotANumber",
    "Tokens",
    "TooFewTokens",
    "describe_token",
    "nth_token",
    "token_at",
]

BLANKS = b" \t\n\r\v\f"
"""The bytes bytes.split() splits on (and rb"\\s" matches)."""
_BLOCK = 1 << 20


@functools.lru_cache(maxsize=8)
def _separator_table(separators: bytes) -> npt.NDArray[np.bool_]:
    table = np.zeros(256, dtype=bool)
    table[np.frombuffer(separators, dtype=np.uint8)] = True
    table.setflags(write=False)
    return table


def nth_token(data: bytes, start: int, k: int, separators: bytes = BLANKS) -> int | None:
    """Byte offset of token `k` (0-based) of ``data[start:]``, a token being a run of bytes not
    in `separators`; None when there are `k` tokens or fewer. For error messages: it runs at C
    speed block by block (a Python loop over the bytes of a large file takes seconds) and
    holds no more than a block of flags at a time."""
    if k < 0:
        return None
    table = _separator_table(separators)
    view = np.frombuffer(data, dtype=np.uint8)
    seen = 0
    previous_blank = True
    for lo in range(start, len(data), _BLOCK):
        blank = table[view[lo:lo + _BLOCK]]
        begins = ~blank
        begins[0] &= previous_blank
        begins[1:] &= blank[:-1]
        n = int(np.count_nonzero(begins))
        if seen + n > k:
            return lo + int(np.flatnonzero(begins)[k - seen])
        seen += n
        previous_blank = bool(blank[-1])
    return None


@functools.lru_cache(maxsize=8)
def _separator_re(separators: bytes) -> re.Pattern[bytes]:
    return re.compile(b"[" + b"".join(re.escape(bytes([c])) for c in separators) + b"]")


def token_at(data: bytes, offset: int, separators: bytes = BLANKS) -> bytes:
    """The token that starts at byte `offset` of `data` (for messages)."""
    m = _separator_re(separators).search(data, offset)
    return data[offset:len(data) if m is None else m.start()]


class TooFewTokens(Exception):
    """Fewer tokens are left than :meth:`Tokens.floats` was asked for."""

    def __init__(self, have: int) -> None:
        super().__init__(have)
        self.have = have
        """How many tokens were left (a count)."""


class NotANumber(Exception):
    """A token that :meth:`Tokens.floats` was to convert is not a number."""

    def __init__(self, index: int) -> None:
        super().__init__(index)
        self.index = index
        """The token's index, counted from the stream's start (0-based)."""


_TOKEN_BLOCK = 1 << 18
"""How many bytes of numeric data :class:`Tokens` takes at a time (a large file's blocks):
their numbers (and, for a block that must be split, its tokens) are what is held besides
the values read."""
_SPLIT_WHOLE = 1 << 18
"""Numeric data up to 256 KiB is split into tokens at once: below some 50,000 values that and
converting the tokens in one numpy call is the fastest there is (np.fromstring is 5 % slower
there, 10 to 40 % faster above)."""
_FIRST_BLOCK = 1 << 16
"""The first block of a large file is split in 64 KiB: the few tokens read one by one (the
IES luminaire records, the TILT records) are in it, the rest goes by whole blocks."""


class Tokens:
    """The tokens of ``data[start:]`` in order, a block at a time.

    A token is a run of bytes that are not `separators` (the blanks, and for IES the comma); a
    comma in a block becomes `comma` first (a blank where commas separate values, a point
    where they are decimal commas), as replacing them in the whole text and splitting it
    would. Token k (0-based, counted from `start`) is at the byte offset
    ``nth_token(data, start, k, separators)``.

    Data of up to 256 KiB (nearly every real file) is split into tokens at once, and numbers
    are converted from them (:func:`convert`: fastnumbers, else numpy; below some 50,000
    values splitting and converting the tokens in one numpy call is the fastest numpy does).
    Larger data go by blocks: with fastnumbers, blocks of 64 KiB split and converted; with
    numpy alone, blocks of 256 KiB (the first of 64 KiB, split: the few tokens taken one by
    one are there), of which a block that holds
    nothing but finite numbers, all of them wanted, is converted straight from its bytes by
    ``np.fromstring`` (15 % faster, and no token objects, some 50 bytes each, are made at
    all); any other block (a bad token, NaN, the end of the numbers wanted, trailing data) is
    split into tokens and converted from them, which says exactly what is wrong. So 10 million
    numbers read into their 80 MB of float64 and 4 MB more, where splitting the whole text
    made 500 MB of tokens first.
    """

    __slots__ = ("_buf", "_k", "_pos", "comma", "data", "separators", "start", "taken")

    def __init__(self, data: bytes, start: int, separators: bytes, comma: bytes) -> None:
        self.data = data
        self.start = start
        self.separators = separators
        self.comma = comma
        self.taken = 0
        """Tokens consumed so far: the index of the next one."""
        self._k = 0  # _buf[_k:] are the tokens split and not consumed yet
        if len(data) - start <= _SPLIT_WHOLE:  # all of it one block: split it now
            chunk = data[start:]
            if b"," in chunk:
                chunk = chunk.replace(b",", comma)
            self._buf = chunk.split()
            self._pos = len(data)  # where the bytes not split yet begin
        else:
            self._buf = []
            self._pos = start

    def offset(self, k: int) -> int:
        """Byte offset of token `k` (0-based, counted from `start`), or of the data's last byte
        when there are `k` tokens or fewer: for messages only (:func:`nth_token`)."""
        off = nth_token(self.data, self.start, k, self.separators)
        return max(0, len(self.data) - 1) if off is None else off

    def text(self, k: int) -> bytes:
        """The text of token `k` with a comma as `comma` makes it (b"" when there are `k`
        tokens or fewer): for messages only."""
        off = nth_token(self.data, self.start, k, self.separators)
        if off is None:
            return b""
        return token_at(self.data, off, self.separators).replace(b",", self.comma)

    def _block(self) -> tuple[bytes, int]:
        """The next block of the bytes not split yet, commas replaced, and where it ends (it
        ends at a separator: no token is cut in two)."""
        data, pos = self.data, self._pos
        end = len(data)
        # split for fastnumbers, a block holds 64 KiB: its tokens (some 40 bytes each) stay
        # near 1 MB; np.fromstring reads 256 KiB at a time without making any
        hi = pos + (_FIRST_BLOCK if pos == self.start or fastnumbers_in_use()
                    else _TOKEN_BLOCK)
        if hi < end:
            m = _separator_re(self.separators).search(data, hi)
            hi = end if m is None else m.start()
        else:
            hi = end
        chunk = data[pos:hi]
        if b"," in chunk:
            chunk = chunk.replace(b",", self.comma)
        return chunk, hi

    def _fill(self) -> bool:
        """Split the next block onto the tokens not consumed yet; False at the end."""
        if self._pos >= len(self.data):
            return False
        chunk, self._pos = self._block()
        tokens = chunk.split()
        self._buf = self._buf[self._k:] + tokens if self._k < len(self._buf) else tokens
        self._k = 0
        return True

    def _block_numbers(self, most: int) -> FloatArray | None:
        """The numbers of the next block, converted straight from its bytes, consumed: when
        the tokens split so far are all consumed and the block holds nothing but finite
        numbers, at most `most` of them. None otherwise, with nothing consumed.

        ``np.fromstring(text, sep=" ")`` reads what float() reads, as Python's own strtod
        does (what it reads beyond that, "nan(...)", is not finite), and it succeeds only
        when every run of blanks separates two numbers that it read whole: then it made one
        number of each token. A block of blanks alone it would read as [-1.0]: such a block
        is no numbers, consumed.

        Never with fastnumbers (see :func:`convert`): splitting a block and converting its
        tokens so is a third faster than np.fromstring (1.2 MB of IES numbers: 77 against 110
        ms, side by side), with the same 256 KiB of tokens at a time."""
        if fastnumbers_in_use() or self._k < len(self._buf) or self._pos >= len(self.data):
            return None
        chunk, hi = self._block()
        if not chunk or chunk.isspace():
            self._pos = hi
            return np.empty(0)
        try:
            with warnings.catch_warnings():  # numpy < 2.3 warns, then returns what it read
                warnings.simplefilter("error", DeprecationWarning)
                values = np.fromstring(chunk, dtype=np.float64, sep=" ")
        except (ValueError, DeprecationWarning):
            return None
        if values.size > most or not np.isfinite(values).all():
            return None
        self._pos = hi
        return values

    def take(self, n: int) -> list[bytes]:
        """The next `n` tokens (fewer at the end of the data), consumed."""
        if len(self._buf) - self._k < n:
            while len(self._buf) - self._k < n and self._fill():
                pass
        k = self._k
        out = self._buf[k:k + n]
        self._k = k + len(out)
        self.taken += len(out)
        return out

    def count_rest(self) -> int:
        """How many tokens are left (a count); consumes them, a block at a time."""
        count = len(self._buf) - self._k
        self._buf, self._k = [], 0
        while self._fill():
            count += len(self._buf)
            self._buf = []
        self.taken += count
        return count

    def floats(self, n: int) -> FloatArray:
        """The next `n` tokens as float64 (as ``np.array(tokens, dtype=np.float64)`` converts
        them), consumed.

        Raises:
            TooFewTokens: fewer than `n` tokens are left (checked first, as when every
                token was split before any was converted); the stream is then consumed.
            NotANumber: a token is not a number (the first of them).
        """
        buf, k = self._buf, self._k
        if len(buf) - k >= n:  # the common case: all of them in the block split already
            chunk = buf[k:k + n] if k or n < len(buf) else buf
            try:
                out: FloatArray = convert(chunk)
            except ValueError:
                self._not_a_number(chunk, 0, n)
            self._k = k + n
            self.taken += n
            return out
        # n tokens take at least 2n - 1 bytes: a count the data cannot hold allocates nothing
        if len(buf) - k + (len(self.data) - self._pos + 1) // 2 < n:
            raise TooFewTokens(self.count_rest())
        out = np.empty(n, dtype=np.float64)
        done = 0
        while done < n:
            block = self._block_numbers(n - done)
            if block is not None:
                out[done:done + block.size] = block
                self.taken += block.size
                done += block.size
                continue
            if self._k >= len(self._buf) and not self._fill():
                raise TooFewTokens(done)
            buf, k = self._buf, self._k
            m = min(n - done, len(buf) - k)
            chunk = buf[k:k + m] if k or m < len(buf) else buf
            try:
                out[done:done + m] = convert(chunk)
            except ValueError:
                self._not_a_number(chunk, done, n)
            self._k = k + m
            self.taken += m
            done += m
        return out

    def _not_a_number(self, chunk: list[bytes], done: int, n: int) -> NoReturn:
        """Raise for `chunk`, the next tokens (the `done` before them converted already)."""
        j = first_non_number(chunk, 0, len(chunk))
        assert j is not None, "numpy refused a token that float() reads"
        first = self.taken
        have = done + self.count_rest()
        if have < n:
            raise TooFewTokens(have)
        raise NotANumber(first + j)


def describe_token(token: bytes) -> str:
    """A short printable rendering of a token for error messages."""
    text = token[:40].decode("latin-1")
    return repr(text + ("..." if len(token) > 40 else ""))
