"""Benchmark: read the whole photometric corpus, per size class, side by side with the floor
and with the peers.

The floor is bare numpy float tokenising of the same bytes: for each file, the numeric section
(after the IES TILT line, after the EULUMDAT lamp sets, up to the last number the profile holds)
converted with ``np.array(section.split(), dtype=float64)`` and with ``np.fromstring(section,
sep=" ")``, whichever is faster on that file (the cheaper of the two is the floor; both are
reported). Every reader must read the numbers at least once, so ``ratio_vs_floor`` = usdies
time / floor time says what the parsing, checking, diagnostics and model building cost on top.

The peer is the pure-Python eulumdat-py (``pyldt.LdtReader.read``, EULUMDAT) with eulumdat-ies
(``eulumdat_ies.ies_to_ldt``, IES): timed where it is installed (``pip install eulumdat-py
eulumdat-ies``, the ``bench`` extra), from the file's path as its API takes it, and compared with
usdies reading the same paths, over the files the peer reads without an exception (it reads type
C, TILT=NONE IES files only).

Everything is timed in one process, file by file, over several passes, in two rounds whose
passes alternate: the floor round (usdies from bytes and the two floors) and the mixed round
(the same three, usdies from the path and the peer). Within a round the contenders of a file run
in a new random order each pass (seeded: the same orders every run), so that each follows each
other as often, and a neighbour that slows the shared machine for a moment slows every
contender of that file alike. ``ratio_vs_floor`` comes from the floor round: usdies and the
floor alone, as the floor is defined. The peer, pure Python, leaves the most behind in the
caches and the allocator for whatever runs next, and a reader's longer path pays more for that
than the floor's few calls: ``ratio_vs_floor_mixed``, the same ratio from the mixed round, says
how much (``ratio_vs_peer`` comes from the mixed round too). (This once rotated one fixed order
of all five: usdies then always ran right after the peer.)
Per file the median of the passes counts; a class's time per file is the sum of its files'
medians over their number. Size classes: under 10 KB, 10 to 100 KB, over 100 KB (KB = 1,024
bytes).

usdies converts the numbers with fastnumbers where it is installed (``converter`` in the JSON
line); ``--converter numpy`` makes it convert them with numpy alone, as where fastnumbers is
missing, so that both are measured against the same floor.

The last line of output is one JSON object with the figures.

    .venv/bin/python benchmarks/parse.py [--passes N] [--corpus DIR] [--converter numpy]
"""

from __future__ import annotations

import argparse
import gc
import json
import random
import re
import statistics
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import usdies
from usdies.formats import numbers

ROOT = Path(__file__).resolve().parent.parent
DEFAULT = ROOT.parent / "shared" / "photometry"
TILT_LINE = re.compile(rb"(?im)^[ \t]*TILT[ \t]*=")
IES_TOKEN = re.compile(rb"[^\s,]+")   # IES: commas separate values
LDT_TOKEN = re.compile(rb"\S+")       # EULUMDAT: a comma is a decimal point
KB = 1024
CLASSES = (("<10KB", 0, 10 * KB), ("10-100KB", 10 * KB, 100 * KB), (">100KB", 100 * KB, 1 << 62))
PEER = "eulumdat-py+eulumdat-ies"
GOAL_VS_FLOOR = 1.3


def numeric_section(data: bytes, profile: usdies.PhotometricProfile) -> tuple[int, int, bytes, int]:
    """(start offset, end offset, what a comma stands for, number of values) of the numbers a
    file's profile holds: data[start:end] holds exactly them."""
    if profile.format == "ies":
        m = TILT_LINE.search(data)
        assert m is not None
        start = data.find(b"\n", m.start()) + 1
        n = 13 + profile.vertical_angles.size + profile.horizontal_angles.size \
            + profile.candela.size
        if profile.tilt is not None and profile.tilt.source == "include":
            n += 2 + 2 * profile.tilt.angles.size
        token, comma = IES_TOKEN, b" "
    else:   # the lines after the 26 fixed ones and the lamp sets; Mc, Ng on lines 4 and 6
        start = 0
        for _ in range(26 + 6 * len(profile.luminaire.lamp_sets)):
            start = data.find(b"\n", start) + 1
        mc, ng = (int(float(line.replace(b",", b"."))) for line in data.splitlines()[3:6:2])
        n = 10 + mc + ng + profile.candela.size
        token, comma = LDT_TOKEN, b"."
    end = start
    for i, m in enumerate(token.finditer(data, start)):
        if i == n - 1:
            end = m.end()
            break
    return start, end, comma, n


def load_peer() -> Callable[[Path], object] | None:
    """The peer's reader of a path, or None when eulumdat-py and eulumdat-ies are missing."""
    try:
        from eulumdat_ies import ies_to_ldt  # type: ignore[import-not-found]
        from pyldt import LdtReader  # type: ignore[import-not-found]
    except ImportError:
        return None
    warnings.filterwarnings("ignore", message="lamp_lumens=-1")  # absolute photometry: a warning

    def read(path: Path) -> object:
        if path.suffix.lower() == ".ies":
            return ies_to_ldt(path)
        return LdtReader.read(path)

    return read


@dataclass
class Case:
    """One corpus file and its timings, seconds, one per pass, by contender."""

    path: Path
    fmt: str
    data: bytes
    start: int
    end: int
    comma: bytes
    values: int
    peer_reads: bool
    times: dict[str, list[float]] = field(default_factory=dict)

    def median(self, who: str) -> float:
        return statistics.median(self.times[who])


def contenders(case: Case, peer: Callable[[Path], object] | None, mixed: bool = True) -> \
        list[tuple[str, Callable[[], object]]]:
    """The timed calls of a file: usdies and the floors, and in the `mixed` round (names
    ending in ``_mixed``) those, usdies from the path and the peer as well."""
    data, fmt, path = case.data, case.fmt, case.path
    start, end, comma = case.start, case.end, case.comma

    def usdies_bytes() -> object:
        return usdies.read_profile(data, format=fmt)

    def floor_split() -> object:
        section = data[start:end]
        if b"," in section:
            section = section.replace(b",", comma)
        return np.array(section.split(), dtype=np.float64)

    def floor_fromstring() -> object:
        section = data[start:end]
        if b"," in section:
            section = section.replace(b",", comma)
        return np.fromstring(section, dtype=np.float64, sep=" ")

    def usdies_path() -> object:
        return usdies.read_profile(path)

    out: list[tuple[str, Callable[[], object]]] = [
        ("usdies", usdies_bytes), ("floor_split", floor_split),
        ("floor_fromstring", floor_fromstring)]
    if not mixed:
        return out
    out = [(f"{who}_mixed", call) for who, call in out]
    out.append(("usdies_path", usdies_path))
    if peer is not None and case.peer_reads:
        out.append(("peer", lambda: peer(path)))
    return out


def time_file(case: Case, todo: list[tuple[str, Callable[[], object]]],
              order: random.Random) -> None:
    """One call of each contender of a file, in a random order, each timed."""
    order.shuffle(todo)
    for who, call in todo:
        t0 = time.perf_counter()
        call()
        case.times.setdefault(who, []).append(time.perf_counter() - t0)


def summarise(cases: list[Case], peer: bool) -> dict[str, object]:
    """Per-file figures, microseconds, of a group of files, and their ratios."""
    n = len(cases)
    if not n:
        return {"files": 0}

    def per_file(who: str, group: list[Case]) -> float:
        return sum(c.median(who) for c in group) / len(group) * 1e6

    ours = per_file("usdies", cases)
    split = per_file("floor_split", cases)
    fromstring = per_file("floor_fromstring", cases)
    floor = sum(min(c.median("floor_split"), c.median("floor_fromstring"))
                for c in cases) / n * 1e6
    floor_mixed = sum(min(c.median("floor_split_mixed"), c.median("floor_fromstring_mixed"))
                      for c in cases) / n * 1e6
    ours_mixed = per_file("usdies_mixed", cases)
    out: dict[str, object] = {
        "files": n,
        "kb_per_file": round(sum(len(c.data) for c in cases) / n / KB, 2),
        "values_per_file": round(sum(c.values for c in cases) / n, 1),
        "usdies_us": round(ours, 2),
        "floor_us": round(floor, 2),
        "floor_split_us": round(split, 2),
        "floor_fromstring_us": round(fromstring, 2),
        "ratio_vs_floor": round(ours / floor, 3),
        # what reading costs beyond converting the numbers once with numpy: the per-file
        # work (header, checks, the model) plus or minus the converter's gain on the numbers
        "beyond_floor_us": round(ours - floor, 2),
        "ratio_vs_fromstring": round(ours / fromstring, 3),
        "usdies_mixed_us": round(ours_mixed, 2),
        "floor_mixed_us": round(floor_mixed, 2),
        "ratio_vs_floor_mixed": round(ours_mixed / floor_mixed, 3),
        "usdies_path_us": round(per_file("usdies_path", cases), 2),
    }
    read = [c for c in cases if c.peer_reads]
    if peer and read:
        mine, theirs = per_file("usdies_path", read), per_file("peer", read)
        out.update({"peer_files": len(read), "peer_us": round(theirs, 2),
                    "usdies_path_us_on_peer_files": round(mine, 2),
                    "ratio_vs_peer": round(mine / theirs, 3)})
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--passes", type=int, default=25)
    ap.add_argument("--corpus", type=Path, default=DEFAULT)
    ap.add_argument("--converter", choices=("auto", "numpy"), default="auto",
                    help="numpy: convert numbers with numpy alone, as where fastnumbers is not "
                         "installed (auto: fastnumbers where it is)")
    args = ap.parse_args(argv)
    if args.converter == "numpy":
        numbers.use_converter("numpy")
    paths = sorted(p for p in args.corpus.glob("*/*/*") if p.is_file()
                   and p.name != "MANIFEST.tsv")
    if not paths:
        print(f"no photometric files under {args.corpus}", file=sys.stderr)
        return 1
    peer = load_peer()
    cases: list[Case] = []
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
        start, end, comma, n = numeric_section(data, prof)
        reads = False
        if peer is not None:
            try:
                peer(p)
                reads = True
            except Exception:  # the peer's own errors, whatever their type
                reads = False
        case = Case(p, fmt, data, start, end, comma, n, reads)
        for who, call in contenders(case, peer):  # warm up; each floor reads every number
            got = call()
            if who.startswith("floor"):
                assert isinstance(got, np.ndarray) and got.size == n, (p, who)
        cases.append(case)
    order = random.Random(13)
    for _ in range(args.passes):
        for mixed in (False, True):
            gc.collect()
            for case in cases:
                time_file(case, contenders(case, peer, mixed), order)
    classes = {name: summarise([c for c in cases if lo <= len(c.data) < hi], peer is not None)
               for name, lo, hi in CLASSES}
    by_format = {f"{name} {fmt}": summarise([c for c in cases if lo <= len(c.data) < hi
                                             and c.fmt == fmt], peer is not None)
                 for name, lo, hi in CLASSES for fmt in ("ies", "eulumdat")}
    overall = summarise(cases, peer is not None)
    nbytes = sum(len(c.data) for c in cases)
    total = sum(c.median("usdies") for c in cases)
    result = {
        "benchmark": "parse",
        "files": len(cases),
        "failed_files": failed,
        "bytes": nbytes,
        "passes": args.passes,
        "peer": PEER if peer is not None else None,
        "converter": numbers.converter(),
        "usdies_ms_per_pass": round(total * 1e3, 3),
        "tokenize_ms_per_pass": round(sum(c.median("floor_split") for c in cases) * 1e3, 3),
        "usdies_us_per_file": overall["usdies_us"],
        "usdies_mb_per_s": round(nbytes / total / 1e6, 2),
        "ratio_vs_tokenize": round(total / sum(c.median("floor_split") for c in cases), 3),
        "ratio_vs_floor": overall["ratio_vs_floor"],
        "ratio_vs_fromstring": overall["ratio_vs_fromstring"],
        "ratio_vs_floor_mixed": overall["ratio_vs_floor_mixed"],
        "ratio_vs_peer": overall.get("ratio_vs_peer"),
        # the goals: overall within 1.3x of the floor, and no slower than the peer in
        # any size class
        "floor_goal": GOAL_VS_FLOOR,
        "floor_goal_met": bool(overall["ratio_vs_floor"] <= GOAL_VS_FLOOR),
        "peer_goal_met": None if peer is None else all(
            row.get("ratio_vs_peer", 0.0) <= 1.0 for row in classes.values()),
        "classes": classes,
        "by_format": by_format,
    }
    print(f"{len(cases)} files ({nbytes / 1e6:.2f} MB), {failed} broken skipped, {args.passes} "
          f"passes; peer: {PEER if peer is not None else 'not installed'}; converter: "
          f"{numbers.converter()}")
    print(f"{'class':<20}{'files':>6}{'usdies':>10}{'floor':>10}{'ratio':>7}{'mixed':>7}"
          f"{'path':>10}{'peer':>10}{'ratio':>7}   (microseconds per file)")
    for name, row in [*classes.items(), *by_format.items(), ("overall", overall)]:
        if not row.get("files"):
            continue
        print(f"{name:<20}{row['files']:>6}{row['usdies_us']:>10}{row['floor_us']:>10}"
              f"{row['ratio_vs_floor']:>7}{row['ratio_vs_floor_mixed']:>7}"
              f"{row['usdies_path_us']:>10}"
              f"{row.get('peer_us', '-')!s:>10}{row.get('ratio_vs_peer', '-')!s:>7}")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
