"""Fuzzing the readers: mutated corpus files parse or raise UsdiesError, nothing else
(and warn nothing on the way: a RuntimeWarning is an exception under ``-W error``).

The fuzzing engine is benchmarks/fuzzing.py (imported as a plain module: pytest puts
benchmarks/ on sys.path); its long run, benchmarks/fuzz.py, does 100,000 inputs. Here are
CI-sized runs of it, hypothesis-driven and derandomized so that CI sees the same inputs every
time, and tests of the engine itself. The regression tests of the crashes the fuzzer found,
each with its minimal input inline, are beside the tests of the code they were in:
test_ies_reader.py, test_eulumdat_reader.py and test_bake.py.

An input that runs past 5 s of CPU time is a hang (catastrophic backtracking, a runaway loop):
CPU time, which a loaded machine does not stretch, with a wall-clock backstop at 10 times that
for an input that waits (fuzzing.check with cpu=True). The slowest input takes about 0.25 s.
"""

from __future__ import annotations

import math
import random
from pathlib import Path
from typing import Any

import fuzzing
from corpus import corpus_files, require_corpus
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

HANG = 5.0
"""Seconds of CPU time after which an input counts as a hang."""


def describe(o: Any, kinds: list[str], name: str) -> str:
    return f"{name} after {'+'.join(kinds)}: {o.status}: {o.error}\n{o.traceback or ''}"


# -- the CI-sized runs ---------------------------------------------------------------------------
def test_mutated_corpus_files_parse_or_raise_usdies_error(tmp_path: Path) -> None:
    """Hypothesis picks a corpus file and a mutation seed (one to three mutations of every
    kind); every input must either parse, with a finite, non-negative flux and a profile
    that keeps the model's promises, or raise a UsdiesError. One in ten parsed profiles is
    baked too, one in ten inputs is read by path (TILT=<file> lookups). 1,000 examples."""
    require_corpus()
    files = corpus_files()
    contents = [p.read_bytes() for p in files]
    folder = str(tmp_path)

    @settings(max_examples=1000, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(k=st.integers(0, len(files) - 1), seed=st.integers(0, 2**32 - 1),
           detect=st.integers(0, 6), strict=st.integers(0, 9), bake=st.integers(0, 9),
           by_path=st.integers(0, 9))
    def run(k: int, seed: int, detect: int, strict: int, bake: int, by_path: int) -> None:
        kinds: list[str] = []
        data = fuzzing.mutate(contents[k], random.Random(seed), donors=contents, kinds=kinds)
        fmt = None if detect == 0 else fuzzing.format_of(files[k])
        out = fuzzing.check(data, fmt, strict=strict == 0, timeout=HANG, cpu=True,
                            bake_to=f"{folder}/t" if bake == 0 else None,
                            bake_layout="2d" if seed % 2 else "1d",
                            folder=folder if by_path == 0 else None, suffix=files[k].suffix,
                            tilt=b"1\n3\n0 45 90\n1.0 0.9 0.8\n")
        assert out.status in ("parsed", "usdies-error"), describe(out, kinds, files[k].name)
        # nor a numpy warning on the way: under -W error it would be raised instead
        assert not out.runtime_warnings, (files[k].name, kinds, out.runtime_warnings)
        if out.status == "parsed":
            assert out.flux is not None and math.isfinite(out.flux) and out.flux >= 0

    run()


def test_the_long_runs_first_inputs_pass_too(tmp_path: Path) -> None:
    """The first 5,000 inputs of the long run (benchmarks/fuzz.py, seed 0) in-process, one in
    twenty parsed profiles baked, one in ten read by path."""
    require_corpus()
    files = corpus_files()
    contents = [p.read_bytes() for p in files]
    bad = []
    folder = str(tmp_path)
    for i in range(5000):
        inp = fuzzing.make_input(0, i, files, contents)
        out = fuzzing.check(inp.data, inp.format, strict=inp.strict, timeout=HANG, cpu=True,
                            bake_to=f"{folder}/t" if inp.bake else None,
                            bake_layout=inp.bake_layout,
                            folder=folder if inp.by_path else None, suffix=inp.suffix,
                            tilt=inp.tilt)
        if out.status not in ("parsed", "usdies-error"):
            bad.append(f"input {i} ({inp.seed_file}, {inp.kind}): {out.error}")
        elif out.runtime_warnings:   # raised instead under -W error
            bad.append(f"input {i} ({inp.seed_file}, {inp.kind}): {out.runtime_warnings}")
    assert not bad, "\n".join(bad)


# -- the engine ----------------------------------------------------------------------------------
def test_the_mutations_are_deterministic_and_each_changes_data() -> None:
    data = (b"IESNA:LM-63-2002\n[TEST] x\nTILT=NONE\n1 1000 1 3 1 1 2 0 0 0 1 1 10\n"
            b"0 45 90\n0\n100 50 0\n")
    for name, mutation in fuzzing.MUTATIONS.items():
        outs = [mutation(data, random.Random(s)) for s in range(20)]
        assert outs == [mutation(data, random.Random(s)) for s in range(20)], name
        assert all(isinstance(o, bytes) for o in outs), name
        assert any(o != data for o in outs), f"{name} never changed the data"
        assert mutation(b"", random.Random(0)) is not None
    a = [fuzzing.mutate(data, random.Random(7), kinds=[]) for _ in range(2)]
    assert a[0] == a[1]


def test_count_fields_find_the_declared_counts() -> None:
    ies = b"IESNA:LM-63-2002\nTILT=NONE\n1 1000 1 3 5 1 2 0 0 0 1 1 10\n"
    got = [ies[a:b] for a, b in fuzzing.count_fields(ies)]
    assert got == [b"1", b"3", b"5", b"1", b"2"]          # lamps, nv, nh, type, units


def test_the_shrinker_finds_a_minimal_failing_input() -> None:
    data = b"a\nbb\nccc\nNEEDLE\nddd\n"
    small = fuzzing.shrink(data, lambda d: b"NEEDLE" in d)
    assert small == b"NEEDLE"


def test_an_outcome_counts_the_candela_values_its_cost_is_judged_by() -> None:
    """benchmarks/fuzz.py reports the slowest input's seconds per million candela values:
    the count is the parsed table's, 0 for an input that does not parse."""
    data = (b"IESNA:LM-63-2002\nTILT=NONE\n1 1000 1 3 2 1 2 0 0 0 1 1 10\n0 45 90\n0 90\n"
            b"100 50 0 100 50 0\n")
    out = fuzzing.check(data, "ies")
    assert out.status == "parsed" and out.values == 6
    bad = fuzzing.check(data[:40], "ies")
    assert bad.status == "usdies-error" and bad.values == 0
    from fuzz import _per_million

    assert _per_million({"seconds": 0.5, "values": 2_000_000}) == 0.25
    assert _per_million({"seconds": 0.5, "values": 0}) is None
