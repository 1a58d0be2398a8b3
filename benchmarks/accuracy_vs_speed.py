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
4. The reading between the stored angles: the flux of analytic beams (Gaussians of sigma 2.5
   to 20 degrees, rotational, and an elongated one on 15-degree planes) sampled on vertical
   grids of 0.5 to 10 degrees, read bilinearly (``linear``, what a texture lookup sees) and
   with the monotone cubic (``cubic``): relative error against the analytic flux and the
   time it takes, with the beam angle's error beside it; and on every corpus profile how far
   the two readings' fluxes are apart (``interpolation`` in the JSON line;
   ``--interpolation`` runs this part alone).

Writes ``results/flux_*.csv``, ``results/bake_*.csv`` and PNG charts (matplotlib, the
``chart`` extra) into ``benchmarks/results/``; the last line of output is one JSON object with
the headline figures.

    .venv/bin/python benchmarks/accuracy_vs_speed.py [--quick] [--bake-vs-write]
        [--interpolation] [--out DIR]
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
from usdies.photometry import beam_angles, luminous_flux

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

    from usdies._image import data_attributes, pixel_type, texture_pixels
    from usdies.bake import prepare_bake

    tmp = Path(tempfile.mkdtemp(prefix="usdies-bench-write-"))
    jobs = []
    for name, p in profiles:
        job = prepare_bake(p, tmp / "probe", layout="auto", tolerance=DEFAULT_TOLERANCE,
                           size=None, dtype=None)
        if job.result.layout == "1d":
            jobs.append((name, p, job, texture_pixels(job.texels), data_attributes(job.meta)))

    def bare(path: Path, pixels: Any, dtype: str, attributes: dict[str, Any]) -> None:
        spec = oiio.ImageSpec(pixels.shape[1], pixels.shape[0], 1, pixel_type(oiio, dtype))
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


# -- 4. the reading between the stored angles: linear against cubic ---------------------------
SIGMAS = (2.5, 5.0, 10.0, 20.0)
"""Gaussian beam widths (sigma, degrees) of the interpolation chart: narrow spots to floods."""
STEPS = (0.5, 1.0, 2.5, 5.0, 10.0)
"""Vertical grid spacings (degrees) the beams are sampled on."""
ELONGATED_SIGMA = 8.0
"""The non-rotational beam's width parameter: its sigma is 8 / sqrt(1.6) = 6.3 degrees in the
C0-C180 plane and 8 / sqrt(0.4) = 12.6 degrees in the C90-C270 plane."""


def _rotational_truth(sigma: float) -> float:
    """Flux of 1000 exp(-gamma^2 / 2 sigma^2), lumens (adaptive quadrature)."""
    from scipy import integrate

    s = math.radians(sigma)
    return 2 * math.pi * 1000 * integrate.quad(
        lambda g: math.exp(-0.5 * (g / s) ** 2) * math.sin(g), 0, math.pi,
        points=[k * s for k in range(1, 14) if k * s < math.pi], limit=400,
        epsabs=0, epsrel=1e-12)[0]


def _elongated(c: float, g: float) -> float:
    """1000 exp(-gamma^2 (1 + 0.6 cos 2C) / 2 sigma^2), C and gamma in radians."""
    s = math.radians(ELONGATED_SIGMA)
    return 1000 * math.exp(-g * g * (1 + 0.6 * math.cos(2 * c)) / (2 * s * s))


def _elongated_truth() -> float:
    from scipy import integrate

    # by symmetry a quarter of C; the beam is negligible past 60 degrees
    return 4 * integrate.dblquad(lambda g, c: _elongated(c, g) * math.sin(g), 0, math.pi / 2,
                                 0, math.pi, epsabs=0, epsrel=1e-11)[0]


def interpolation_beams(steps: tuple[float, ...]) \
        -> list[tuple[str, float, float, PhotometricProfile, float, str, float]]:
    """(beam, sigma, grid step, profile, true flux, plane, its sigma) for each analytic beam
    and vertical grid spacing: Gaussians of every sigma (rotational), and an elongated
    Gaussian on 15-degree planes (a bilateral 0-180 set), its beam angles read in the C0-C180
    plane, where its sigma is 8 / sqrt(1.6) degrees."""
    out = []
    for sigma in SIGMAS:
        truth = _rotational_truth(sigma)
        for step in steps:
            v = np.arange(0.0, 180.0 + step / 2, step)
            row = 1000 * np.exp(-0.5 * (v / sigma) ** 2)
            out.append((f"gauss-{sigma:g}", sigma, step, make_profile(v, [0], row[None, :]),
                        truth, "c0_c180", sigma))
    truth = _elongated_truth()
    h = np.arange(0.0, 180.1, 15.0)
    for step in steps:
        v = np.arange(0.0, 180.0 + step / 2, step)
        table = [[_elongated(math.radians(c), math.radians(g)) for g in v] for c in h]
        out.append((f"elongated-{ELONGATED_SIGMA:g}", ELONGATED_SIGMA, step,
                    make_profile(v, h, table), truth, "c0_c180",
                    ELONGATED_SIGMA / math.sqrt(1.6)))
    return out


def interpolation_rows(steps: tuple[float, ...], repeat: int) -> list[dict[str, Any]]:
    """Flux (and beam angle) of each analytic beam read linearly and cubically: relative error
    against the analytic truth and the time the flux takes (median of `repeat` calls)."""
    rows = []
    for name, sigma, step, p, truth, plane, plane_sigma in interpolation_beams(steps):
        beam_truth = 2 * plane_sigma * math.sqrt(2 * math.log(2))
        field_truth = 2 * plane_sigma * math.sqrt(2 * math.log(10))
        for interp in ("linear", "cubic"):
            t, r = timed(lambda p=p, i=interp: luminous_flux(p, interpolation=i), repeat=repeat)
            b = getattr(beam_angles(p, interpolation=interp), plane)
            f = getattr(beam_angles(p, 0.1, interpolation=interp), plane)
            rows.append({"beam": name, "sigma": sigma, "step": step, "step_over_sigma":
                         step / sigma, "interpolation": interp, "seconds": t,
                         "value": r.value, "reference": truth,
                         "rel_error": (r.value - truth) / truth,
                         "rel_estimate": r.error / truth, "plane": plane,
                         "beam_deg": b, "beam_rel_error": None if b is None
                         else b / beam_truth - 1,
                         "field_deg": f, "field_rel_error": None if f is None
                         else f / field_truth - 1})
    return rows


def interpolation_corpus(profiles: list[tuple[str, PhotometricProfile]],
                         repeat: int) -> list[dict[str, Any]]:
    """On every corpus profile: the exact flux of either reading and its time."""
    rows = []
    for name, p in profiles:
        tl, lin = timed(lambda p=p: luminous_flux(p), repeat=repeat)
        tc, cub = timed(lambda p=p: luminous_flux(p, interpolation="cubic"), repeat=repeat)
        rows.append({"profile": name, "type": p.photometric_type.name,
                     "symmetry": p.symmetry.value, "values": int(p.candela.size),
                     "linear": lin.value, "cubic": cub.value, "cubic_error": cub.error,
                     "rel_diff": cub.value / lin.value - 1 if lin.value else 0.0,
                     "linear_seconds": tl, "cubic_seconds": tc})
    return rows


def interpolation_summary(rows: list[dict[str, Any]],
                          corpus: list[dict[str, Any]]) -> dict[str, Any]:
    """The headline figures of part 4."""
    def err(beam: str, step: float, interp: str, key: str) -> float | None:
        for r in rows:
            if r["beam"] == beam and r["step"] == step and r["interpolation"] == interp:
                return None if r[key] is None else float(f"{r[key]:.3g}")
        return None

    beams = sorted({r["beam"] for r in rows}, key=[r["beam"] for r in rows].index)
    steps = sorted({r["step"] for r in rows})
    out: dict[str, Any] = {
        key: {f"{b}@{s:g}": {"linear": err(b, s, "linear", key),
                             "cubic": err(b, s, "cubic", key)} for b in beams for s in steps}
        for key in ("rel_error", "beam_rel_error", "field_rel_error")}
    for interp in ("linear", "cubic"):
        t = [r["seconds"] for r in rows if r["interpolation"] == interp]
        out[f"{interp}_us_median_analytic"] = round(statistics.median(t) * 1e6, 1)
    if corpus:
        d = [abs(r["rel_diff"]) for r in corpus]
        worst = max(corpus, key=lambda r: abs(r["rel_diff"]))
        out["corpus"] = {
            "profiles": len(corpus),
            "abs_rel_diff_median": float(np.median(d)),
            "abs_rel_diff_p90": float(np.percentile(d, 90)),
            "abs_rel_diff_max": float(max(d)),
            "worst": worst["profile"],
            "cubic_higher": sum(r["rel_diff"] > 0 for r in corpus),
            "cubic_error_max_rel": max(r["cubic_error"] / r["cubic"] for r in corpus
                                       if r["cubic"]),
            "linear_us_median": round(statistics.median(r["linear_seconds"] for r in corpus)
                                      * 1e6, 1),
            "cubic_us_median": round(statistics.median(r["cubic_seconds"] for r in corpus)
                                     * 1e6, 1),
            "cubic_ms_max": round(max(r["cubic_seconds"] for r in corpus) * 1e3, 2),
        }
    return out


def interpolation_chart(out: Path, rows: list[dict[str, Any]],
                        corpus: list[dict[str, Any]]) -> list[str]:
    """flux_interpolation.png: per beam, the relative flux error of either reading against
    its cost over the grid spacings (the flux chart's style), then all beams against
    step / sigma, then the corpus' spread between the two readings."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.ticker import NullFormatter
    except ImportError:
        return []
    beams = sorted({r["beam"] for r in rows}, key=[r["beam"] for r in rows].index)
    panels = len(beams) + 2
    cols = math.ceil(panels / 2)
    fig, axes = plt.subplots(2, cols, figsize=(4.2 * cols, 7.4))
    style = {"linear": ("o--", "tab:red"), "cubic": ("s-", "tab:blue")}
    times = [r["seconds"] * 1e3 for r in rows]
    span = (min(times) / 1.5, max(times) * 1.5)
    for ax, beam in zip(axes.flat, beams, strict=False):
        for interp in ("linear", "cubic"):
            rs = sorted((r for r in rows if r["beam"] == beam and r["interpolation"] == interp),
                        key=lambda r: r["step"])
            mark, colour = style[interp]
            ax.loglog([r["seconds"] * 1e3 for r in rs],
                      [max(abs(r["rel_error"]), 1e-9) for r in rs], mark, color=colour,
                      label=interp, markersize=5)
            if interp == "linear":
                for r in rs:
                    ax.annotate(f"{r['step']:g} deg", (r["seconds"] * 1e3,
                                                      max(abs(r["rel_error"]), 1e-9)),
                                fontsize=7, textcoords="offset points", xytext=(4, 3))
        sigma = next(r["sigma"] for r in rows if r["beam"] == beam)
        ax.set_title(f"{beam} (sigma {sigma:g} deg)" if beam.startswith("gauss")
                     else f"elongated, sigma {sigma / math.sqrt(1.6):.1f} to "
                          f"{sigma / math.sqrt(0.4):.1f} deg, 15-deg planes", fontsize=9)
        ax.set_xlabel("flux time per profile (ms)")
        ax.set_ylabel("|relative flux error| vs analytic")
        ax.set_xlim(*span)
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
    axes.flat[0].legend(fontsize=8)
    ax = axes.flat[len(beams)]
    for interp in ("linear", "cubic"):
        rs = sorted((r for r in rows if r["interpolation"] == interp and
                     r["beam"].startswith("gauss")), key=lambda r: r["step_over_sigma"])
        mark, colour = style[interp]
        ax.loglog([r["step_over_sigma"] for r in rs],
                  [max(abs(r["rel_error"]), 1e-9) for r in rs], mark, color=colour,
                  label=f"{interp} (Gaussians)", markersize=4)
    ax.axvline(1.0, color="grey", linestyle=":")
    ax.set_xlabel("grid step / beam sigma")
    ax.set_ylabel("|relative flux error| vs analytic")
    ax.set_title("all Gaussian beams: the error follows step / sigma", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax = axes.flat[len(beams) + 1]
    if corpus:
        d = np.sort([max(abs(r["rel_diff"]), 1e-9) for r in corpus])
        ax.semilogx(d, np.arange(1, d.size + 1) / d.size, "-", color="black")
        ax.set_xlabel("|cubic / linear flux - 1|")
        ax.set_ylabel("fraction of corpus profiles")
        ax.set_title(f"corpus: {d.size} profiles, the two readings' fluxes", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    for extra in list(axes.flat)[panels:]:
        extra.axis("off")
    fig.suptitle("Flux read bilinearly (texture lookups) or with the monotone cubic: error "
                 "against cost and against grid spacing")
    fig.tight_layout()
    p = out / "flux_interpolation.png"
    fig.savefig(p, dpi=90)
    plt.close(fig)
    return [p.name]


def interpolation_part(out: Path, profiles: list[tuple[str, PhotometricProfile]],
                       quick: bool) -> tuple[dict[str, Any], list[str]]:
    """Part 4: rows, CSVs, chart and summary."""
    steps = (1.0, 2.5, 5.0, 10.0) if quick else STEPS
    rows = interpolation_rows(steps, 3 if quick else 7)
    corpus = interpolation_corpus(profiles, 1 if quick else 3)
    write_csv(out / "flux_interpolation.csv", rows)
    if corpus:
        write_csv(out / "flux_interpolation_corpus.csv", corpus)
    return interpolation_summary(rows, corpus), interpolation_chart(out, rows, corpus)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer sample counts and 2D sizes")
    ap.add_argument("--bake-vs-write", action="store_true",
                    help="only the side-by-side 1D bake against its bare image write")
    ap.add_argument("--interpolation", action="store_true",
                    help="only the linear against cubic reading (analytic beams, corpus)")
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
    if args.interpolation:
        summary, written = interpolation_part(args.out, corpus_profiles(), args.quick)
        print(json.dumps({"benchmark": "accuracy_vs_speed", "interpolation": summary,
                          "charts": written}))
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
    interp, interp_charts = interpolation_part(args.out, profiles, args.quick)
    write_csv(args.out / "flux_analytic.csv", analytic)
    write_csv(args.out / "flux_corpus.csv", corpus)
    write_csv(args.out / "bake_sweep.csv", sweep)
    write_csv(args.out / "bake_auto_choices.csv", choices)
    written = charts(args.out, analytic, corpus, sweep, choices) + interp_charts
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
        "interpolation": interp,
        "charts": written,
    }
    print(json.dumps(headline))
    return 0


if __name__ == "__main__":
    sys.exit(main())
