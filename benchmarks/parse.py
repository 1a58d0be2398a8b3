"""Benchmark: read the whole photometric corpus, side by side with the floor.

The floor is bare numpy float tokenising of the same bytes: for each file, split its numeric
section (after the IES TILT line, after the EULUMDAT lamp sets) and convert the numbers the
profile holds with one ``np.array(tokens, dtype=float64)`` call. Every reader must read the
numbers at least once, so ``ratio_vs_tokenize`` = usdies time / floor time says how much the
parsing, checking, diagnostics and model building cost on top.

Both are timed in the same process, interleaved, over several passes; the medians are reported.
The ratio is of CPU time (process_time), which neighbours on a shared machine cannot inflate;
the wall-clock ratio is reported beside it.
The last line of output is one JSON object with the figures.

    .venv/bin/python benchmarks/parse.py [--passes N] [--corpus DIR]
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import usdies

ROOT = Path(__file__).resolve().parent.parent
DEFAULT = ROOT.parent / "shared" / "photometry"
TILT_LINE = re.compile(rb"(?im)^[ \t]*TILT[ \t]*=")


def numeric_section(data: bytes, profile: usdies.PhotometricProfile) -> tuple[int, bytes, int]:
    """(start offset, what a comma stands for, number of values) of a file's numeric data."""
    if profile.format == "ies":
        m = TILT_LINE.search(data)
        assert m is not None
        start = data.find(b"\n", m.start()) + 1
        n = 13 + profile.vertical_angles.size + profile.horizontal_angles.size \
            + profile.candela.size
        if profile.tilt is not None and profile.tilt.source == "include":
            n += 2 + 2 * profile.tilt.angles.size
        return start, b" ", n
    e = profile.eulumdat
    assert e is not None
    start = 0
    for _ in range(26 + 6 * len(e.lamp_sets)):
        start = data.find(b"\n", start) + 1
    n = 10 + e.c_plane_count + e.gamma_count + profile.candela.size
    return start, b".", n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--passes", type=int, default=25)
    ap.add_argument("--corpus", type=Path, default=DEFAULT)
    args = ap.parse_args(argv)
    paths = sorted(p for p in args.corpus.glob("*/*/*") if p.is_file()
                   and p.name != "MANIFEST.tsv")
    if not paths:
        print(f"no photometric files under {args.corpus}", file=sys.stderr)
        return 1
    blobs: list[tuple[str, bytes]] = []
    plans: list[tuple[bytes, int, bytes, int]] = []
    failed = 0
    for p in paths:
        data = p.read_bytes()
        # the registry picks the reader as for any file (the suffix, or the content where it
        # clearly disagrees); the timed runs then read the bytes with that reader
        try:
            fmt = usdies.read_profile(p).format
            prof = usdies.read_profile(data, format=fmt)
        except usdies.UsdiesError:
            failed += 1
            continue
        blobs.append((fmt, data))
        start, sep, n = numeric_section(data, prof)
        plans.append((data, start, sep, n))

    def run_usdies() -> None:
        for fmt, data in blobs:
            usdies.read_profile(data, format=fmt)

    def run_floor() -> None:
        for data, start, sep, n in plans:
            section = data[start:]
            if b"," in section:
                section = section.replace(b",", sep)
            np.array(section.split()[:n], dtype=np.float64)

    ours: list[float] = []
    floor: list[float] = []
    cpu_ours: list[float] = []
    cpu_floor: list[float] = []
    run_usdies()
    run_floor()
    clock, cpu = time.perf_counter, time.process_time
    for _ in range(args.passes):
        t0, c0 = clock(), cpu()
        run_usdies()
        t1, c1 = clock(), cpu()
        run_floor()
        t2, c2 = clock(), cpu()
        ours.append(t1 - t0)
        floor.append(t2 - t1)
        cpu_ours.append(c1 - c0)
        cpu_floor.append(c2 - c1)
    # the ratio uses CPU time: on a shared machine, time stolen by neighbours shows in wall
    # time but not in the process's CPU time (both sides are single-threaded and CPU-bound)
    ratios = [a / b for a, b in zip(cpu_ours, cpu_floor, strict=True)]
    wall_ratios = [a / b for a, b in zip(ours, floor, strict=True)]
    m_ours, m_floor = statistics.median(ours), statistics.median(floor)
    nbytes = sum(len(d) for _, d in blobs)
    result = {
        "benchmark": "parse",
        "files": len(blobs),
        "failed_files": failed,
        "bytes": nbytes,
        "passes": args.passes,
        "usdies_ms_per_pass": round(m_ours * 1e3, 3),
        "tokenize_ms_per_pass": round(m_floor * 1e3, 3),
        "usdies_us_per_file": round(m_ours / len(blobs) * 1e6, 2),
        "usdies_mb_per_s": round(nbytes / m_ours / 1e6, 2),
        "ratio_vs_tokenize": round(statistics.median(ratios), 3),
        "ratio_min": round(min(ratios), 3),
        "ratio_max": round(max(ratios), 3),
        "ratio_wall_clock": round(statistics.median(wall_ratios), 3),
    }
    print(f"{len(blobs)} files ({nbytes / 1e6:.2f} MB), {failed} broken skipped; "
          f"usdies {result['usdies_ms_per_pass']} ms/pass, floor "
          f"{result['tokenize_ms_per_pass']} ms/pass")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
