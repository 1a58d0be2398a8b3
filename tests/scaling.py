"""Complexity assertions: how a call's cost grows with its input, never a wall-clock limit.

A loaded machine stretches every timing; it does not change how many Python lines a call
executes (:func:`python_lines`), and it stretches two timings taken side by side, interleaved,
alike (:func:`time_ratio`). So a test asserts that 8 times the input takes well under 64 times
as long (quadratic), or that the Python lines run do not grow with the input (a Python loop
over its bytes or tokens), instead of a time in seconds ("Tests that cannot flake").
Speed figures themselves are the benchmarks' (benchmarks/fuzz.py reports the large inputs').
"""

from __future__ import annotations

import gc
import math
import os
import sys
import time
from collections.abc import Callable
from types import FrameType
from typing import Any

import usdies

PACKAGE = os.path.dirname(os.path.abspath(usdies.__file__)) + os.sep


def python_lines(call: Callable[[], object], package: str = PACKAGE) -> int:
    """How many lines of Python in `package` (a folder; default usdies/) running `call`
    executes: an operation count, which no machine load changes. Exceptions propagate."""
    count = 0

    def local(frame: FrameType, event: str, arg: Any) -> Any:
        nonlocal count
        if event == "line":
            count += 1
        return local

    def glob(frame: FrameType, event: str, arg: Any) -> Any:
        return local if frame.f_code.co_filename.startswith(package) else None

    previous = sys.gettrace()
    sys.settrace(glob)
    try:
        call()
    finally:
        sys.settrace(previous)
    return count


def time_ratio(small: Callable[[], object], big: Callable[[], object], *,
               repeats: int = 5) -> float:
    """The time `big` takes over the time `small` takes: each the shortest of `repeats` runs,
    the two interleaved (so that a load that comes and goes slows both alike) and with the
    garbage collector off. Exceptions propagate."""
    best = [math.inf, math.inf]
    enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        for _ in range(repeats):
            for i, call in enumerate((small, big)):
                t0 = time.perf_counter()
                call()
                best[i] = min(best[i], time.perf_counter() - t0)
    finally:
        if enabled:
            gc.enable()
    return best[1] / best[0]
