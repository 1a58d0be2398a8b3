"""Fuzz the readers: mutate the real files of ../shared/photometry and feed them to usdies.

The long run of the fuzzing engine, benchmarks/fuzzing.py (the mutations, what one input's
outcome is, shrinking: see its docstring), which tests/formats/test_fuzz.py runs CI-sized. Each
input goes through :func:`usdies.read_profile` (given the format by the seed file's suffix, or
left to detect it; strict in one in ten; read from a file beside a tilt file in one in ten)
and, when it parses, :func:`usdies.luminous_flux`; one in ``--bake-every`` parsed profiles is
also baked (``1d`` auto-sized, or ``2d`` at a forced 16 x 8). Input ``i`` of seed ``s`` is a
pure function of ``(s, i)`` and the corpus, so a run is reproducible whatever the number of
worker processes, and any input can be rebuilt with :func:`fuzzing.make_input`.

    .venv/bin/python benchmarks/fuzz.py [--inputs 100000] [--seed 0] [--jobs 2] [--out DIR]

Progress goes to stderr; the last line of stdout is one JSON object with the figures: inputs
tried, parsed, UsdiesErrors, other exceptions (must be 0), invalid results and timeouts (must
be 0), the slowest input, its mutations, the stage it was decided in, whether it was baked,
its candela values and its seconds per million of them (must stay under 1 s; and the
largest parsed input's values, seconds and seconds per million: README's "at most ... per
million candela values" is the bound both are held to), peak memory (the largest
ru_maxrss of the main process and the workers, under 500 MB; and the largest Python heap of an
input, traced by tracemalloc on one input in ``--trace-every``, in a second run so that the
timings stay untraced), the numpy RuntimeWarnings seen, the time to read each of the large
inputs that once took seconds (:func:`fuzzing.large_inputs`, each must stay under 1 s),
seconds. ``--out`` receives the slowest input and every failing one (data and a JSON of what
happened). The exit status is 1 when any input failed.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import re
import resource
import sys
import tempfile
import time
import tracemalloc
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar

from fuzzing import (
    DEFAULT,
    check,
    large_inputs,
    make_input,
    read_seconds,
    same_failure,
    seed_files,
    shrink,
)

from usdies.formats import FORMATS


# -- the long run ----------------------------------------------------------------------------
class _Worker:
    """The state of one worker process: the corpus, read once, and a folder for bakes."""

    files: ClassVar[list[Path]] = []
    contents: ClassVar[list[bytes]] = []
    root: Path = DEFAULT
    seed = 0
    bake_every = 20
    trace_every = 0
    timeout = 10.0
    tmp = ""


def _init_worker(root: str, seed: int, bake_every: int, trace_every: int,
                 timeout: float, scratch: str) -> None:
    w = _Worker
    w.timeout = timeout
    w.files = seed_files(Path(root))
    w.contents = [p.read_bytes() for p in w.files]
    w.root, w.seed, w.bake_every, w.trace_every = Path(root), seed, bake_every, trace_every
    w.tmp = tempfile.mkdtemp(prefix=f"worker-{os.getpid()}-", dir=scratch)


def _run_one(index: int) -> dict[str, Any]:
    w = _Worker
    inp = make_input(w.seed, index, w.files, w.contents, w.root, w.bake_every)
    bake_to = os.path.join(w.tmp, f"t{index % 4}") if inp.bake else None
    folder = w.tmp if inp.by_path else None
    out = check(inp.data, inp.format, strict=inp.strict, bake_to=bake_to,
                bake_layout=inp.bake_layout, timeout=w.timeout, folder=folder,
                suffix=inp.suffix, tilt=inp.tilt)
    heap = 0
    if w.trace_every and index % w.trace_every == 0:
        # tracing slows Python loops several times over: the traced run is a second run,
        # for its heap peak only; the timing above is untraced
        tracemalloc.start()
        check(inp.data, inp.format, strict=inp.strict, bake_to=bake_to,
              bake_layout=inp.bake_layout, timeout=10 * w.timeout, folder=folder,
              suffix=inp.suffix, tilt=inp.tilt)
        heap = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return {
        "index": index, "status": out.status, "seconds": out.seconds, "kind": inp.kind,
        "seed_file": inp.seed_file, "bytes": len(inp.data), "error": out.error,
        "traceback": out.traceback, "baked": out.baked, "stage": out.stage,
        "warnings": out.runtime_warnings, "heap": heap, "values": out.values,
        "rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
        "code": out.error.split(":", 1)[0] if out.error else None,
    }


def _signature(r: dict[str, Any]) -> str:
    """What identifies a crash: its exception type and the innermost usdies frame."""
    tb = str(r.get("traceback") or "")
    frames = re.findall(r'File "([^"]*usdies[^"]*)", line (\d+), in (\w+)', tb)
    where = f"{os.path.basename(frames[-1][0])}:{frames[-1][1]}:{frames[-1][2]}" if frames \
        else "?"
    return f"{r['code']} at {where}"


def _per_million(r: dict[str, Any]) -> float | None:
    """An input's seconds per million candela values (None when it did not parse: then its
    cost is that of refusing its bytes, which has no candela values to count)."""
    values = int(r.get("values") or 0)
    return float(f"{float(r['seconds']) / values * 1e6:.3g}") if values else None


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--inputs", type=int, default=100_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--bake-every", type=int, default=20,
                    help="bake one in N inputs whose profile parses (0: never)")
    ap.add_argument("--out", type=Path, default=None,
                    help="write the slowest input and every failing one here (and the first "
                         "of each distinct failure shrunk to a minimal input, *.min.*)")
    ap.add_argument("--timeout", type=float, default=10.0,
                    help="stop an input after this many seconds and count it as a hang")
    ap.add_argument("--photometry", type=Path, default=DEFAULT)
    ap.add_argument("--trace-every", type=int, default=50,
                    help="also run one in N inputs under tracemalloc for its Python heap peak "
                         "(0: never; RSS is measured on every input)")
    args = ap.parse_args(argv)
    files = seed_files(args.photometry)
    if not files:
        print(f"no photometric files under {args.photometry}", file=sys.stderr)
        return 2
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    scratch = tempfile.TemporaryDirectory(prefix="usdies-fuzz-")   # the workers' files
    init = (str(args.photometry), args.seed, args.bake_every, args.trace_every, args.timeout,
            scratch.name)
    statuses: Counter[str] = Counter()
    crashes: dict[str, dict[str, Any]] = {}
    crash_count = 0
    warn_msgs: Counter[str] = Counter()
    warned_inputs = 0
    baked = 0
    slowest: dict[str, Any] = {"seconds": 0.0}
    largest: dict[str, Any] = {"values": 0, "seconds": 0.0}
    peak_heap: dict[str, Any] = {"heap": 0}
    worker_rss = 0
    bad: list[dict[str, Any]] = []
    step = max(1, args.inputs // 100)
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(args.jobs, initializer=_init_worker, initargs=init) as pool:
        results = pool.imap(_run_one, range(args.inputs), chunksize=64)
        for n, r in enumerate(results, 1):
            status = str(r["status"])
            statuses[status] += 1
            baked += bool(r["baked"])
            if r["warnings"]:
                warned_inputs += 1
                warn_msgs.update(str(m) for m in r["warnings"])
            if float(r["seconds"]) > float(slowest["seconds"]):
                slowest = r
            if int(r["values"]) > int(largest["values"]):
                largest = r
            if int(r["heap"]) > int(peak_heap["heap"]):
                peak_heap = r
            worker_rss = max(worker_rss, int(r["rss"]))
            if status in ("crash", "invalid", "timeout"):
                crash_count += 1
                bad.append(r)
                sig = f"invalid: {r['error']}" if status == "invalid" else _signature(r)
                if sig not in crashes:
                    crashes[sig] = r
                    print(f"[{n}] {status}: {sig} (input {r['index']}, {r['kind']}, "
                          f"{r['seed_file']})\n{r['traceback'] or r['error']}", file=sys.stderr)
            if n % step == 0 or n == args.inputs:
                el = time.perf_counter() - t0
                print(f"{n}/{args.inputs} inputs, {el:.0f} s, parsed {statuses['parsed']}, "
                      f"errors {statuses['usdies-error']}, crashes {crash_count}, slowest "
                      f"{float(slowest['seconds']):.3f} s", file=sys.stderr)
    seconds = time.perf_counter() - t0
    scratch.cleanup()
    if args.out is not None:
        contents = [p.read_bytes() for p in files]
        keep = [("slowest", slowest)] + [(f"crash-{r['index']}", r) for r in bad[:200]]
        for name, r in keep:
            if "index" not in r:
                continue
            inp = make_input(args.seed, int(r["index"]), files, contents,
                             args.photometry, args.bake_every)
            ext = FORMATS[inp.format].suffixes[0] if inp.format else ".bin"
            (args.out / f"{name}{ext}").write_bytes(inp.data)
            meta = {k: v for k, v in r.items() if k != "warnings"}
            (args.out / f"{name}.json").write_text(json.dumps(meta, indent=1))
            if name != "slowest" and any(c is r for c in crashes.values()):
                # the first input of each distinct failure, reduced to a minimal one (the
                # regression test's input); read as bytes, without the tilt file or a bake
                ref = check(inp.data, inp.format, strict=inp.strict, timeout=5.0)
                if ref.status in ("crash", "invalid", "timeout"):
                    small = shrink(inp.data, same_failure(inp.format, ref), max_tests=3000)
                    (args.out / f"{name}.min{ext}").write_bytes(small)
                    print(f"{name}: {len(inp.data)} bytes shrunk to {small!r}"[:400],
                          file=sys.stderr)
    self_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    figures = {
        "inputs": sum(statuses.values()),
        "parsed": statuses["parsed"],
        "usdies_errors": statuses["usdies-error"],
        "other_exceptions": statuses["crash"],
        "invalid_results": statuses["invalid"],
        "timeouts": statuses["timeout"],
        "distinct_crashes": len(crashes),
        "baked": baked,
        "slowest_s": round(float(slowest["seconds"]), 4),
        "slowest_kind": slowest.get("kind"),
        "slowest_input": slowest.get("index"),
        "slowest_seed_file": slowest.get("seed_file"),
        "slowest_stage": slowest.get("stage"),
        "slowest_baked": slowest.get("baked"),
        "slowest_values": slowest.get("values", 0),
        "slowest_s_per_million_values": _per_million(slowest),
        "largest_values": largest["values"],
        "largest_s": round(float(largest["seconds"]), 4),
        "largest_s_per_million_values": _per_million(largest),
        "peak_rss_mb": round(max(self_rss, children, worker_rss) / 1024, 1),
        "peak_heap_mb": round(int(peak_heap["heap"]) / 2**20, 1),
        "peak_heap_kind": peak_heap.get("kind"),
        "runtime_warning_inputs": warned_inputs,
        "runtime_warnings": dict(warn_msgs.most_common(5)),
        "large_inputs_s": {name: float(f"{read_seconds(data, fmt):.3g}")
                           for name, (data, fmt) in large_inputs().items()},
        "seed": args.seed,
        "jobs": args.jobs,
        "seconds": round(seconds, 1),
    }
    print(json.dumps(figures))
    return 1 if crash_count else 0


if __name__ == "__main__":
    sys.exit(main())
