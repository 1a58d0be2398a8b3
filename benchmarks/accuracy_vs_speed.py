"""Accuracy against speed for every method that trades one for the other.

1. Luminous flux: relative error against time for each method (exact, monte-carlo, stratified,
   sobol) and sample count,
   a. on analytic profiles with known flux (isotropic, cos^n up to narrow beams, a hard-edged
      cone, an asymmetric distribution) sampled on grids like real files' (the error then
      includes the grid's own interpolation error, which `exact` shows alone), and
   b. on every profile of the corpus, against the exact integral of its interpolant.
2. Textures: reconstruction error against size and bit depth for each layout (1D, 2D) on the
   corpus, and the auto bake's choice for every profile (layout, size, dtype, error, time).
3. The cost of a bake against the cost of writing its image: the 1D auto bake with its PNG
   write, side by side (interleaved, profile by profile) with a bare OpenImageIO write of the
   same image, on every corpus profile the auto bake gives a 1D texture; twice over: the same
   file (pixels and metadata: the same bytes, which is checked) and the pixels alone
   (``bake_vs_write`` in the JSON line; ``--bake-vs-write`` runs this part alone).

Writes ``results/flux_*.csv``, ``results/bake_*.csv`` and PNG charts (matplotlib, the
``chart`` extra) into ``benchmarks/results/``; the last line of output is one JSON object with
the headline figures.

    .venv/bin/python benchmarks/accuracy_vs_speed.py [--quick] [--bake-vs-write] [--out DIR]
"""

from __future__ import annotations

import argparse
import csv
import gc
import json
import math
import statistics
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import usdies
from usdies import PhotometricProfile, make_profile
from usdies.bake import DEFAULT_TOLERANCE, choose_bake
from usdies.photometry import luminous_flux

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT.parent / "shared" / "photometry" / "corpus"
METHODS = ("monte-carlo", "stratified", "sobol")


def timed(fn: Callable[[], Any], repeat: int = 3) -> tuple[float, Any]:
    """Median wall time (s) of `repeat` calls, and the last result."""
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def analytic_profiles() -> list[tuple[str, PhotometricProfile, float]]:
    """(name, profile on a file-like grid, the analytic flux of the continuous distribution)."""
    out = []
    v = np.arange(0, 180.01, 2.5)
    out.append(("isotropic", make_profile(v, [0], np.full((1, v.size), 100.0)), 400 * math.pi))
    for n in (1, 5, 20, 100, 1000):
        vv = np.concatenate([np.arange(0, 10, 0.25), np.arange(10, 90.01, 2.5)]) if n >= 100 \
            else np.arange(0, 90.01, 2.5)
        row = 1000 * np.cos(np.radians(vv)) ** n
        out.append((f"cos^{n}", make_profile(vv, [0], row[None, :]), 2000 * math.pi / (n + 1)))
    cone = np.array([0, 5, 10, 15, 20, 20.5, 25, 90])
    out.append(("cone-20deg", make_profile(cone, [0], [[500, 500, 500, 500, 500, 0, 0, 0]]),
                # the file's last lit angle is 20, the first dark 20.5: the interpolant's edge
                # is linear between them; analytic cone of 20.25 deg half-angle
                2 * math.pi * 500 * (1 - math.cos(math.radians(20.25)))))
    h = np.arange(0, 360.01, 15.0)
    G, C = np.meshgrid(np.radians(v), np.radians(h))
    asym = 100 * (1 + 0.8 * np.sin(G) * np.cos(C))
    out.append(("asymmetric", make_profile(v, h, asym), 400 * math.pi))
    return out


def corpus_profiles() -> list[tuple[str, PhotometricProfile]]:
    out = []
    for p in sorted(CORPUS.glob("*/*")):
        if p.name == "MANIFEST.tsv":
            continue
        try:
            prof = usdies.read_profile(p)
        except usdies.UsdiesError:
            continue
        if prof.max_candela > 0:
            out.append((f"{p.parent.name}/{p.name}", prof))
    return out


def flux_rows(name: str, p: PhotometricProfile, reference: float, sizes: list[int],
              kind: str) -> list[dict[str, Any]]:
    rows = []
    t, r = timed(lambda: luminous_flux(p), repeat=5)
    rows.append({"kind": kind, "profile": name, "method": "exact", "samples": r.samples,
                 "seconds": t, "value": r.value, "reference": reference,
                 "rel_error": abs(r.value - reference) / reference, "rel_estimate": 0.0,
                 "converged": True})
    for m in METHODS:
        for n in sizes:
            t, r = timed(lambda m=m, n=n: luminous_flux(p, m, samples=n, seed=1), repeat=1)
            rows.append({"kind": kind, "profile": name, "method": m, "samples": r.samples,
                         "seconds": t, "value": r.value, "reference": reference,
                         "rel_error": abs(r.value - reference) / reference,
                         "rel_estimate": r.error / reference, "converged": r.converged})
    return rows


def write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def bake_sweep(profiles: list[tuple[str, PhotometricProfile]], quick: bool) \
        -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    sweep: list[dict[str, Any]] = []
    choices: list[dict[str, Any]] = []
    sizes_1d = [8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096]
    heights_2d = [8, 16, 32, 64, 128] if quick else [8, 16, 32, 64, 128, 256]
    tmp = Path(tempfile.mkdtemp(prefix="usdies-bench-"))
    for i, (name, p) in enumerate(profiles):
        t, res = timed(lambda p=p: usdies.bake_profile(p, tmp / "auto"), repeat=3)
        choices.append({"profile": name, "layout": res.layout, "width": res.width,
                        "height": res.height, "dtype": res.dtype, "error": res.error,
                        "max_error": res.max_error, "met_tolerance": res.met_tolerance,
                        "seconds_with_write": t, "symmetry": p.symmetry.value,
                        "type": p.photometric_type.name})
        for n in sizes_1d:
            for d in usdies.bake.DTYPES:
                c, _ = choose_bake(p, layout="1d", size=n, dtype=d)
                sweep.append({"profile": name, "layout": "1d", "size": n, "dtype": d,
                              "bytes": c.bytes, "error": c.error})
        if res.layout == "1d" and (quick or i % 3):
            continue  # 2D sizes measured on every profile that needs 2D, a third of the rest
        for h in heights_2d:
            for d in usdies.bake.DTYPES:
                c, _ = choose_bake(p, layout="2d", size=h, dtype=d)
                sweep.append({"profile": name, "layout": "2d", "size": h, "dtype": d,
                              "bytes": c.bytes, "error": c.error})
    return sweep, choices


def bake_against_write(profiles: list[tuple[str, PhotometricProfile]],
                       repeats: int) -> dict[str, Any]:
    """The 1D auto bake with its PNG write, side by side with a bare OpenImageIO write of the
    same image (ImageOutput create, open, write_image, close; nothing else), on every profile
    whose auto bake is 1D.

    Interleaved: each round times, profile after profile, the bake, then the bare write of the
    same file (the same pixels and attributes: the same bytes, checked once per profile), then
    the bare write of its pixels alone; a load that comes and goes slows all three alike. Each
    figure is the shortest of `repeats` rounds per profile, with the garbage collector off.
    Every file is written under a new name, as the processor writes each texture once under a
    content-addressed name (rewriting one file costs ext4 a forced allocation that is no part
    of either); the files are removed between rounds, outside the timings.
    """
    import OpenImageIO as oiio

    from usdies.bake import _attributes, _pixels, _prepare

    types = {"uint8": oiio.UINT8, "uint16": oiio.UINT16, "half": oiio.HALF,
             "float": oiio.FLOAT}
    tmp = Path(tempfile.mkdtemp(prefix="usdies-bench-write-"))
    jobs = []
    for name, p in profiles:
        job = _prepare(p, tmp / "probe", layout="auto", tolerance=DEFAULT_TOLERANCE, size=None,
                       dtype=None)
        if job.result.layout == "1d":
            jobs.append((name, p, job, _pixels(job.texels), _attributes(job.meta)))

    def bare(path: Path, pixels: Any, dtype: str, attributes: dict[str, Any]) -> None:
        spec = oiio.ImageSpec(pixels.shape[1], pixels.shape[0], 1, types[dtype])
        for k, v in attributes.items():
            spec.attribute(k, v)
        out = oiio.ImageOutput.create(str(path))
        if out is None or not out.open(str(path), spec) or not out.write_image(pixels) \
                or not out.close():
            raise RuntimeError(f"{path}: {oiio.geterror()}")

    best = {k: [math.inf] * len(jobs) for k in ("bake", "same_file", "pixels")}
    same_bytes = 0
    enabled = gc.isenabled()
    gc.disable()
    try:
        for r in range(repeats):
            for i, (_, p, job, pixels, attributes) in enumerate(jobs):
                dtype = job.result.dtype
                t0 = time.perf_counter()
                res = usdies.bake_profile(p, tmp / f"b{r}.{i}")
                t1 = time.perf_counter()
                bare(tmp / f"f{r}.{i}.png", pixels, dtype, attributes)
                t2 = time.perf_counter()
                bare(tmp / f"p{r}.{i}.png", pixels, dtype, {})
                t3 = time.perf_counter()
                for key, t in (("bake", t1 - t0), ("same_file", t2 - t1), ("pixels", t3 - t2)):
                    best[key][i] = min(best[key][i], t)
                if r == 0:
                    same_bytes += Path(res.path).read_bytes() == \
                        (tmp / f"f{r}.{i}.png").read_bytes()
            for f in tmp.iterdir():
                f.unlink()
    finally:
        if enabled:
            gc.enable()
    tmp.rmdir()
    total = {k: sum(v) for k, v in best.items()}
    return {
        "profiles": len(jobs),
        "repeats": repeats,
        "same_bytes": same_bytes,
        "bake_ms_median": round(statistics.median(best["bake"]) * 1e3, 4),
        "bare_same_file_ms_median": round(statistics.median(best["same_file"]) * 1e3, 4),
        "bare_pixels_ms_median": round(statistics.median(best["pixels"]) * 1e3, 4),
        "ratio_vs_same_file": round(total["bake"] / total["same_file"], 2),
        "ratio_vs_pixels": round(total["bake"] / total["pixels"], 2),
    }


def charts(out: Path, analytic: list[dict[str, Any]], corpus: list[dict[str, Any]],
           sweep: list[dict[str, Any]], choices: list[dict[str, Any]]) -> list[str]:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed (pip install 'usdies[chart]'): no charts",
              file=sys.stderr)
        return []
    colours = {"exact": "black", "monte-carlo": "tab:red", "stratified": "tab:orange",
               "sobol": "tab:blue"}
    written = []
    # 1a. analytic: one panel per profile
    names = sorted({r["profile"] for r in analytic}, key=[r["profile"] for r in analytic].index)
    fig, axes = plt.subplots(2, math.ceil(len(names) / 2), figsize=(16, 7), sharex=True,
                             sharey=True)
    for ax, name in zip(axes.flat, names, strict=False):
        for m in ("exact", *METHODS):
            rs = [r for r in analytic if r["profile"] == name and r["method"] == m]
            ax.loglog([r["seconds"] * 1e3 for r in rs],
                      [max(r["rel_error"], 1e-16) for r in rs], "o-" if m != "exact" else "*",
                      color=colours[m], label=m, markersize=4 if m != "exact" else 12)
        ax.set_title(name)
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (ms)")
    for ax in axes[:, 0]:
        ax.set_ylabel("relative flux error vs analytic")
    axes.flat[0].legend()
    fig.suptitle("Flux of analytic profiles on file-like grids: error against time")
    fig.tight_layout()
    p = out / "flux_analytic.png"
    fig.savefig(p, dpi=90)
    plt.close(fig)
    written.append(p.name)
    # 1b. corpus: median over profiles per (method, samples), with the 90th percentile
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for m in ("exact", *METHODS):
        by_n: dict[int, list[dict[str, Any]]] = defaultdict(list)
        for r in corpus:
            if r["method"] == m:
                by_n[r["samples"] if m != "exact" else 0].append(r)
        ns = sorted(by_n)
        t = [statistics.median(r["seconds"] for r in by_n[n]) * 1e3 for n in ns]
        e = [statistics.median(max(r["rel_error"], 1e-16) for r in by_n[n]) for n in ns]
        e90 = [float(np.percentile([max(r["rel_error"], 1e-16) for r in by_n[n]], 90))
               for n in ns]
        if m == "exact":
            ax.loglog(t, [1e-15] * len(t), "*", color="black", markersize=14,
                      label="exact (reference; error 0 by definition)")
            continue
        ax.loglog(t, e, "o-", color=colours[m], label=f"{m} (median)")
        ax.loglog(t, e90, ":", color=colours[m], label=f"{m} (90th percentile)")
    ax.set_xlabel("time per profile (ms)")
    ax.set_ylabel("relative flux error vs exact")
    ax.set_title(f"Flux on {len({r['profile'] for r in corpus})} corpus profiles")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = out / "flux_corpus.png"
    fig.savefig(p, dpi=90)
    plt.close(fig)
    written.append(p.name)
    # 2. bake: median error against bytes per (layout, dtype), each layout on the profiles
    # that the auto bake gives that layout (1D on symmetric ones, 2D on the rest)
    auto = {c["profile"]: c["layout"] for c in choices}
    fig, axes = plt.subplots(1, 2, figsize=(13, 5), sharey=True)
    for ax, layout in zip(axes, ("1d", "2d"), strict=True):
        count = sum(v == layout for v in auto.values())
        for d, colour in zip(usdies.bake.DTYPES, ("tab:red", "tab:green", "tab:purple",
                                                  "tab:blue"), strict=True):
            by_size: dict[int, list[float]] = defaultdict(list)
            nbytes: dict[int, int] = {}
            for r in sweep:
                if r["layout"] == layout and r["dtype"] == d and auto[r["profile"]] == layout:
                    by_size[r["size"]].append(r["error"])
                    nbytes[r["size"]] = r["bytes"]
            sizes = sorted(by_size)
            ax.loglog([nbytes[s] for s in sizes],
                      [statistics.median(by_size[s]) for s in sizes], "o-", color=colour,
                      label=f"{d} (median)")
            ax.loglog([nbytes[s] for s in sizes],
                      [float(np.percentile(by_size[s], 90)) for s in sizes], ":",
                      color=colour, label=f"{d} (90th pct)")
        ax.axhline(0.005, color="grey", linestyle="--", label="default tolerance 0.005")
        ax.set_title(f"{layout.upper()} textures, {count} profiles auto-baked {layout.upper()}")
        ax.set_xlabel("texture bytes")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("RMS reconstruction error (fraction of peak cd)")
    axes[0].legend(fontsize=7)
    fig.suptitle("Texture reconstruction error against size and bit depth (corpus)")
    fig.tight_layout()
    p = out / "bake_error_vs_bytes.png"
    fig.savefig(p, dpi=90)
    plt.close(fig)
    written.append(p.name)
    return written


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer sample counts and 2D sizes")
    ap.add_argument("--bake-vs-write", action="store_true",
                    help="only the side-by-side 1D bake against its bare image write")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.bake_vs_write:
        profiles = corpus_profiles()
        if not profiles:
            print(f"no corpus at {CORPUS}", file=sys.stderr)
            return 1
        print(json.dumps({"benchmark": "accuracy_vs_speed",
                          "bake_vs_write": bake_against_write(profiles, 7 if args.quick
                                                              else 15)}))
        return 0
    sizes = [2 ** k for k in range(8, 21, 2 if args.quick else 1)]
    analytic: list[dict[str, Any]] = []
    for name, p, ref in analytic_profiles():
        analytic += flux_rows(name, p, ref, sizes, "analytic")
    profiles = corpus_profiles()
    if not profiles:
        print(f"no corpus at {CORPUS}", file=sys.stderr)
        return 1
    corpus: list[dict[str, Any]] = []
    for name, p in profiles:
        corpus += flux_rows(name, p, luminous_flux(p).value, sizes, "corpus")
    sweep, choices = bake_sweep(profiles, args.quick)
    versus_write = bake_against_write(profiles, 7 if args.quick else 15)
    write_csv(args.out / "flux_analytic.csv", analytic)
    write_csv(args.out / "flux_corpus.csv", corpus)
    write_csv(args.out / "bake_sweep.csv", sweep)
    write_csv(args.out / "bake_auto_choices.csv", choices)
    written = charts(args.out, analytic, corpus, sweep, choices)
    exact_us = [r["seconds"] * 1e6 for r in corpus if r["method"] == "exact"]
    sobol_big = [r for r in corpus if r["method"] == "sobol" and r["samples"] >= 1_000_000]
    # sampled results judged against the exact integral of the same interpolant
    exact_of = {r["profile"]: r["value"] for r in corpus + analytic if r["method"] == "exact"}
    sampled = [dict(r, true_error=abs(r["value"] - exact_of[r["profile"]])
                    / exact_of[r["profile"]])
               for r in corpus + analytic if r["method"] != "exact"]
    false_converged = [r for r in sampled if r["converged"] and r["true_error"] > 1e-2]
    within_2 = sum(r["true_error"] <= 2 * r["rel_estimate"] + 1e-15 for r in sampled)
    one_d = [c["seconds_with_write"] * 1e3 for c in choices if c["layout"] == "1d"]
    headline = {
        "benchmark": "accuracy_vs_speed",
        "corpus_profiles": len(profiles),
        "exact_us_per_profile_median": round(statistics.median(exact_us), 2),
        "exact_us_per_profile_p90": round(float(np.percentile(exact_us, 90)), 2),
        "sobol_1e6_max_rel_diff_vs_exact": max(r["rel_error"] for r in sobol_big),
        "analytic_exact_max_rel_error": max(r["rel_error"] for r in analytic
                                            if r["method"] == "exact"),
        "converged_but_true_error_above_rtol": len(false_converged),
        "sampled_true_error_within_2x_estimate": round(within_2 / len(sampled), 4),
        "auto_bake_met_tolerance": sum(c["met_tolerance"] for c in choices),
        "auto_bake_profiles": len(choices),
        "auto_bake_layouts": {k: sum(c["layout"] == k for c in choices) for k in ("1d", "2d")},
        "auto_bake_1d_ms_with_write_median": round(statistics.median(one_d), 3),
        "bake_vs_write": versus_write,
        "charts": written,
    }
    print(json.dumps(headline))
    return 0


if __name__ == "__main__":
    sys.exit(main())
