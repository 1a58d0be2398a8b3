"""Measure how Blender's Cycles reads IES files, against usdies, by rendering with render_ies.py.

Run with the project venv (it imports usdies); render_ies.py runs under the bpy venv::

    .venv/bin/python tests/blender/measure_conventions.py [--bpy-python .venv-bpy/bin/python]

It writes its test IES files and renders to a temporary directory (``--work DIR`` keeps them) and
prints, as independent facts, each with the numbers that show it:

a. orientation: where C0 and C90 of a two-lobe file land on the floor, and which of the eight
   symmetries of the square maps the world direction into usdies' frame best;
b. scale: radiant intensity of a plain point light per watt, and of an IES light per
   (watt x candela);
c. shape: rendered irradiance against usdies' prediction for the example profiles and for
   files with unusual angle ranges (RMS difference / peak, ratio of the means);
d. runtime per render.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import usdies

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
PROFILES = ROOT / "stages" / "profiles"
KEYWORDS = (("TEST", "usdies-blender"), ("MANUFAC", "usdies tests"))

# The eight symmetries of the square as maps of a world direction (wx, wy) in the light's
# (unrotated) frame to usdies' frame (ux, uy); z is kept. Name: image of usdies (+X, +Y) axes,
# i.e. "C0 -> -Y, C90 -> -X" means usdies' C0 direction lands on world -Y.
CANDIDATES = {
    "C0->+X, C90->+Y (identity)": lambda wx, wy: (wx, wy),
    "C0->+Y, C90->-X (rot +90)": lambda wx, wy: (wy, -wx),
    "C0->-X, C90->-Y (rot 180)": lambda wx, wy: (-wx, -wy),
    "C0->-Y, C90->+X (rot -90)": lambda wx, wy: (-wy, wx),
    "C0->+X, C90->-Y (mirror y)": lambda wx, wy: (wx, -wy),
    "C0->-X, C90->+Y (mirror x)": lambda wx, wy: (-wx, wy),
    "C0->+Y, C90->+X (swap)": lambda wx, wy: (wy, wx),
    "C0->-Y, C90->-X (anti-swap)": lambda wx, wy: (-wy, -wx),
}


def run_render(bpy_python: str, out: Path, ies: Path | None, *, strength: float, height: float,
               half_size: float, res: int, samples: int, extra: tuple[str, ...] = ()) -> tuple[
                   np.ndarray, dict]:
    cmd = [bpy_python, "-W", "ignore", str(HERE / "render_ies.py"), "--strength", str(strength),
           "--height", str(height), "--half-size", str(half_size), "--res", str(res),
           "--samples", str(samples), "--out", str(out), *extra]
    if ies is not None:
        cmd += ["--ies", str(ies)]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    meta = json.loads(out.with_suffix(".json").read_text())
    meta["wall"] = wall
    return np.load(out), meta


def floor_grid(half_size: float, res: int) -> tuple[np.ndarray, np.ndarray]:
    """World x, y of pixel centres as render_ies.py lays them out (E[i, j]: y_i, x_j)."""
    c = -half_size + (np.arange(res) + 0.5) * 2.0 * half_size / res
    return np.meshgrid(c, c)


def predict(profile: usdies.PhotometricProfile, rule, *, k: float, strength: float,
            height: float, half_size: float, res: int) -> np.ndarray:
    """E = k x P x I(u) x cos / d^2, u = the world direction mapped into usdies' frame."""
    x, y = floor_grid(half_size, res)
    ux, uy = rule(x, y)
    d = np.stack([ux.ravel(), uy.ravel(), np.full(x.size, -height)], axis=1)
    i_cd = usdies.intensity(profile, d).reshape(x.shape)
    d2 = x * x + y * y + height * height
    return k * strength * i_cd * height / d2 ** 1.5


def _catmull_rom(a, b, c, d, t):
    """Cycles' cubic_interp (util/math_base.h): Catmull-Rom on equally spaced knots."""
    return 0.5 * (((d + 3.0 * (b - c) - a) * t + (2.0 * a - 5.0 * b + 4.0 * c - d)) * t
                  + (c - a)) * t + b


def cycles_table(profile: usdies.PhotometricProfile, c_offset: float = 0.0):
    """The full 0..360 table Cycles builds from a type C file (util/ies.cpp, process_type_c).

    Cycles mirrors the stored planes (0-90 -> 0-180 -> 0-360, 0-180 -> 0-360), appends 360 when
    it is missing, and subtracts 90 from files that start at C90. The knots are the file's
    angles and their mirror images; the values there are the file's own (usdies'
    reading is exact at the knots), looked up at C + `c_offset` (90 for a 90-270 file).
    """
    h = np.asarray(profile.horizontal_angles, dtype=np.float64) - c_offset
    if h.size == 1:
        h = np.array([0.0, 360.0])
    if h[-1] == 90.0:
        h = np.concatenate([h, 180.0 - h[-2::-1]])
    if h[-1] == 180.0:
        h = np.concatenate([h, 360.0 - h[-2::-1]])
    if h[-1] != 360.0:
        h = np.append(h, 360.0)
    v = np.asarray(profile.vertical_angles, dtype=np.float64)
    cc, vv = np.meshgrid(h, v, indexing="ij")
    table = usdies.intensity_at(profile, np.where(cc == 360.0, 0.0, cc) + c_offset, vv)
    return h, v, table


def cycles_lookup(h, v, table, c_cyc, v_deg):
    """Cycles' kernel_ies_interp (kernel/svm/ies.h, Blender 4.x-5.0): bicubic in the knot index,
    0 outside [first, last) angle. A missing outer neighbour falls back to the nearest inner
    one (vertical: a = b below the first knot, d = c past the last; horizontal: a = b and, as
    the source has it, d = b) unless the range "wraps": wrap_vlow (first v < 1e-7 rad: a = knot
    1), wrap_vhigh (last v > pi - 1e-7) and wrap_h (h from < 1e-7 to > 2 pi - 1e-7). The last
    two are tested in float32, where pi - 1e-7f and 2 pi - 1e-7f round back to pi and 2 pi, so
    for angles that end exactly at 180 or 360 they are false: the horizontal seam at C0/C360 is
    never wrapped. Negative results are clamped to 0."""
    c_cyc = np.asarray(c_cyc, dtype=np.float64).ravel()
    v_deg = np.asarray(v_deg, dtype=np.float64).ravel()
    nh, nv = h.size, v.size
    f32 = np.float32
    rad = f32(np.pi) / f32(180.0)
    h_hi, v_lo, v_hi = f32(h[-1]) * rad, f32(v[0]) * rad, f32(v[-1]) * rad
    wrap_h = bool(f32(h[0]) * rad < f32(1e-7) and h_hi > f32(2.0 * np.pi) - f32(1e-7))
    wrap_vlow = bool(v_lo < f32(1e-7))
    wrap_vhigh = bool(v_hi > f32(np.pi) - f32(1e-7))
    hi = np.clip(np.searchsorted(h, c_cyc, side="left") - 1, 0, nh - 2)
    vi = np.clip(np.searchsorted(v, v_deg, side="left") - 1, 0, nv - 2)
    ht = (c_cyc - h[hi]) / (h[hi + 1] - h[hi])
    vt = (v_deg - v[vi]) / (v[vi + 1] - v[vi])

    def vert(hrow):
        b = table[hrow, vi]
        c = table[hrow, vi + 1]
        a = np.where(vi > 0, table[hrow, np.maximum(vi - 1, 0)],
                     table[hrow, min(1, nv - 1)] if wrap_vlow else b)
        d = np.where(vi + 2 < nv, table[hrow, np.minimum(vi + 2, nv - 1)],
                     table[hrow, nv - 2] if wrap_vhigh else c)
        return _catmull_rom(a, b, c, d, vt)

    b, c = vert(hi), vert(hi + 1)
    a = np.where(hi > 0, vert(np.maximum(hi - 1, 0)), vert(np.full_like(hi, nh - 2)) if wrap_h
                 else b)
    d = np.where(hi + 2 < nh, vert(np.minimum(hi + 2, nh - 1)),
                 vert(np.ones_like(hi)) if wrap_h else b)
    out = np.maximum(_catmull_rom(a, b, c, d, ht), 0.0)
    inside = (v_deg >= v[0]) & (v_deg < v[-1]) & (c_cyc >= h[0]) & (c_cyc < h[-1])
    return np.where(inside, out, 0.0)


def predict_cycles(profile, *, k, strength, height, half_size, res, c_offset=0.0):
    """Like predict(), with Cycles' own table and lookup: h = atan2(x, y) + pi, v = acos(-z)."""
    x, y = floor_grid(half_size, res)
    d2 = x * x + y * y + height * height
    c_cyc = np.degrees(np.arctan2(x, y) + np.pi)
    v_deg = np.degrees(np.arccos(np.clip(height / np.sqrt(d2), -1.0, 1.0)))
    h, v, table = cycles_table(profile, c_offset)
    i_cd = cycles_lookup(h, v, table, c_cyc, v_deg).reshape(x.shape)
    return k * strength * i_cd * height / d2 ** 1.5


def compare(rendered: np.ndarray, predicted: np.ndarray) -> dict:
    peak = float(max(rendered.max(), predicted.max()))
    diff = rendered - predicted
    return {
        "rms_over_peak": float(np.sqrt(np.mean(diff * diff)) / peak),
        "max_abs_over_peak": float(np.abs(diff).max() / peak),
        "mean_ratio": float(rendered.mean() / predicted.mean()) if predicted.mean() else math.nan,
        "peak_ratio": float(rendered.max() / predicted.max()) if predicted.max() else math.nan,
    }


def write(path: Path, v, h, cd) -> Path:
    usdies.write_ies(usdies.make_profile(v, h, cd, keywords=KEYWORDS), path)
    return path


def lobe(c_deg, g_deg, c0, g0, width_c, width_g):
    dc = (np.asarray(c_deg) - c0 + 180.0) % 360.0 - 180.0
    return np.exp(-(dc / width_c) ** 2 - ((np.asarray(g_deg) - g0) / width_g) ** 2)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bpy-python", default=os.environ.get("BPY_PYTHON",
                                                          str(ROOT / ".venv-bpy/bin/python")))
    ap.add_argument("--work", help="keep files here (default: a temporary directory)")
    ap.add_argument("--res", type=int, default=128)
    ap.add_argument("--samples", type=int, default=1)
    ap.add_argument("--json", help="also write every figure to this JSON file")
    args = ap.parse_args()
    tmp = None
    if args.work:
        work = Path(args.work)
        work.mkdir(parents=True, exist_ok=True)
    else:
        tmp = tempfile.TemporaryDirectory(prefix="measure_conventions_")
        work = Path(tmp.name)
    res, spp = args.res, args.samples
    facts: dict = {"res": res, "samples": spp}
    walls: list[float] = []

    def render(name, ies, *, strength=1.0, height=2.0, half_size=4.0, extra=()):
        e, meta = run_render(args.bpy_python, work / f"{name}.npy", ies, strength=strength,
                             height=height, half_size=half_size, res=res, samples=spp,
                             extra=extra)
        walls.append(meta["wall"])
        return e, meta

    # -- b. scale ---------------------------------------------------------------------------
    h_, s_ = 2.0, 4.0
    x, y = floor_grid(s_, res)
    d2 = x * x + y * y + h_ * h_
    geom = h_ / d2 ** 1.5  # cos / d^2
    p_plain = 100.0
    e_plain, _ = render("plain_point", None, strength=p_plain, height=h_, half_size=s_)
    i_plain = e_plain / geom
    facts["plain_point_W_per_sr_per_W"] = {
        "mean": float(i_plain.mean() / p_plain), "min": float(i_plain.min() / p_plain),
        "max": float(i_plain.max() / p_plain), "expected_1_over_4pi": 1.0 / (4.0 * math.pi)}
    iso = write(work / "iso_1000.ies", [0.0, 90.0, 180.0], [0.0], [[1000.0, 1000.0, 1000.0]])
    scale = {}
    for p in (1.0, 100.0):
        e_iso, _ = render(f"iso_P{p:g}", iso, strength=p, height=h_, half_size=s_)
        i_iso = e_iso / geom
        k = i_iso / (p * 1000.0)
        scale[p] = {"mean": float(k.mean()), "min": float(k.min()), "max": float(k.max()),
                    "nadir_E": float(e_iso[res // 2, res // 2]),
                    "one_over_k": float(1.0 / k.mean())}
    # the same at another height, and with the node in EXTERNAL mode
    e_iso_h, _ = render("iso_H5", iso, strength=1.0, height=5.0, half_size=s_)
    xg, yg = floor_grid(s_, res)
    k_h5 = e_iso_h / (5.0 / (xg * xg + yg * yg + 25.0) ** 1.5) / 1000.0
    e_iso_ext, _ = render("iso_ext", iso, strength=1.0, height=h_, half_size=s_,
                          extra=("--ies-mode", "external"))
    scale["H5"] = {"mean": float(k_h5.mean()), "min": float(k_h5.min()),
                   "max": float(k_h5.max())}
    scale["external"] = {"mean": float((e_iso_ext / geom / 1000.0).mean())}
    facts["ies_W_per_sr_per_W_cd"] = scale
    k_ies = scale[1.0]["mean"]

    # noise: two seeds at 1 sample, and 1 sample against 64 (later --samples wins)
    st = PROFILES / "street_type2.ies"
    e_a, _ = render("noise_s1_seed0", st, extra=("--samples", "1", "--seed", "0"))
    e_b, _ = render("noise_s1_seed1", st, extra=("--samples", "1", "--seed", "1"))
    e_c, _ = render("noise_s64", st, extra=("--samples", "64"))
    facts["noise"] = {
        "seed0_vs_seed1_1spp_max_over_peak": float(np.abs(e_a - e_b).max() / e_a.max()),
        "1spp_vs_64spp_max_over_peak": float(np.abs(e_a - e_c).max() / e_c.max()),
        "1spp_vs_64spp_rms_over_peak": float(np.sqrt(np.mean((e_a - e_c) ** 2)) / e_c.max()),
    }

    # -- a. orientation ---------------------------------------------------------------------
    hs = np.arange(0.0, 360.0, 5.0)
    vs = np.arange(0.0, 181.0, 5.0)
    cc, gg = np.meshgrid(hs, vs, indexing="ij")
    cd = 1000.0 * lobe(cc, gg, 0.0, 40.0, 12.0, 10.0) + 400.0 * lobe(cc, gg, 90.0, 40.0, 12.0,
                                                                     10.0) + 5.0
    two = write(work / "lobes_C0_1000_C90_400.ies", vs, hs, cd)
    e_two, _ = render("orientation", two, height=h_, half_size=s_)
    r = h_ * math.tan(math.radians(40.0))
    probe = axis_probe(e_two, x, y, r)
    i_pk, j_pk = np.unravel_index(np.argmax(e_two), e_two.shape)
    prof_two = usdies.read_profile(two)
    fits = {}
    for name, rule in CANDIDATES.items():
        pred = predict(prof_two, rule, k=k_ies, strength=1.0, height=h_, half_size=s_, res=res)
        fits[name] = compare(e_two, pred)["rms_over_peak"]
    facts["orientation"] = {
        "E_at_r_along_axis": probe, "r": r,
        "peak_pixel_xy": [float(x[i_pk, j_pk]), float(y[i_pk, j_pk])],
        "rms_over_peak_by_rule": fits,
    }
    best = min(fits, key=fits.get)
    rule = CANDIDATES[best]
    facts["orientation"]["best_rule"] = best
    # the same light turned +90 deg about Z: the rule is in the light's own frame
    e_rot, _ = render("orientation_rz90", two, height=h_, half_size=s_,
                      extra=("--rotation", "0", "0", "90"))
    facts["orientation"]["rz90_E_at_r_along_axis"] = axis_probe(e_rot, x, y, r)

    # -- b'. other light types with the same files -----------------------------------------
    cosg = h_ / np.sqrt(d2)
    others = {}
    for light in ("spot", "area"):
        e_pl, _ = render(f"plain_{light}", None, strength=p_plain, height=h_, half_size=s_,
                         extra=("--light", light))
        e_is, _ = render(f"iso_{light}", iso, strength=1.0, height=h_, half_size=s_,
                         extra=("--light", light))
        ip, ii = e_pl / geom / p_plain, e_is / geom / 1000.0
        others[light] = {"plain_I_over_P_nadir": float(ip[res // 2, res // 2]),
                         "plain_I_over_P_cos_mean": float((ip / cosg).mean()),
                         "plain_I_over_P_mean": float(ip.mean()),
                         "ies_I_over_Pcd_nadir": float(ii[res // 2, res // 2]),
                         "ies_I_over_Pcd_mean": float(ii.mean()),
                         "ies_I_over_Pcd_cos_mean": float((ii / cosg).mean()),
                         "ies_over_plain": float((ii / ip).mean())}
    facts["other_lights"] = others

    # -- c. shape ---------------------------------------------------------------------------
    shapes = {}

    def shape(name, path, *, height=2.0, half_size=4.0, alt_rules=()):
        prof = usdies.read_profile(path)
        e, _ = render("shape_" + name, path, height=height, half_size=half_size)
        row = {"file": str(path), "symmetry": prof.symmetry.value,
               "v_range": [float(prof.vertical_angles[0]), float(prof.vertical_angles[-1])],
               "h_range": [float(prof.horizontal_angles[0]),
                           float(prof.horizontal_angles[-1])]}
        row.update(compare(e, predict(prof, rule, k=k_ies, strength=1.0, height=height,
                                      half_size=half_size, res=res)))
        row["vs_cycles_model_rms_over_peak"] = compare(e, predict_cycles(
            prof, k=k_ies, strength=1.0, height=height, half_size=half_size, res=res,
            c_offset=90.0 if prof.horizontal_angles[0] == 90.0 else 0.0))["rms_over_peak"]
        for alt_name, alt in alt_rules:
            row["alt: " + alt_name] = compare(e, predict(prof, alt, k=k_ies, strength=1.0,
                                                         height=height, half_size=half_size,
                                                         res=res))["rms_over_peak"]
        shapes[name] = row
        return e

    # the best rule is a mirror: usdies C(rule(R(t) w)) = Cycles C(w) - t for a world rotation
    # R(t) about Z, so these give "Cycles shows at C what usdies reads at C + 90 / C - 90"
    rot90 = ("Cycles C = usdies C - 90 (file C90 shown at C0)",
             lambda wx, wy: rule(*_rot(wx, wy, -90.0)))
    rotm90 = ("Cycles C = usdies C + 90 (file C0 shown at C90)",
              lambda wx, wy: rule(*_rot(wx, wy, 90.0)))
    shape("street_type2", PROFILES / "street_type2.ies", half_size=8.0,
          alt_rules=[(n, CANDIDATES[n]) for n in CANDIDATES if n != best])
    shape("gallery_spot_15", PROFILES / "gallery_spot_15.ies", half_size=1.0)
    shape("gallery_flood_36", PROFILES / "gallery_flood_36.ies", half_size=2.5)
    shape("office_downlight", PROFILES / "office_downlight.ies", half_size=4.0)

    # synthetic files with unusual ranges; an asymmetric pattern so mistakes show
    v90 = np.arange(0.0, 91.0, 5.0)
    v180 = np.arange(0.0, 181.0, 5.0)

    def pattern(c, g):
        return (200.0 + 1500.0 * lobe(c, g, 30.0, 45.0, 20.0, 15.0)
                + 700.0 * lobe(c, g, 130.0, 30.0, 25.0, 12.0)) * (g <= 90.0)

    hfull = np.arange(0.0, 361.0, 10.0)
    c2, g2 = np.meshgrid(hfull, v90, indexing="ij")
    shape("v0_90_full", write(work / "v0_90_full.ies", v90, hfull, pattern(c2, g2)))
    c2, g2 = np.meshgrid(hfull, v180, indexing="ij")
    shape("v0_180_full", write(work / "v0_180_full.ies", v180, hfull, pattern(c2, g2)))
    hopen = np.arange(0.0, 360.0, 10.0)  # 0..350, the closing 360 missing
    c2, g2 = np.meshgrid(hopen, v90, indexing="ij")
    shape("full_no_360", write(work / "full_no_360.ies", v90, hopen, pattern(c2, g2)))
    # non-uniform angle spacing in both directions
    vnu = np.array([0, 1, 2, 4, 7, 11, 16, 22, 29, 37, 46, 56, 67, 79, 90], dtype=float)
    hnu = np.array([0, 5, 15, 30, 50, 75, 105, 140, 180, 220, 255, 285, 310, 330, 345, 360.0])
    c2, g2 = np.meshgrid(hnu, vnu, indexing="ij")
    shape("nonuniform", write(work / "nonuniform.ies", vnu, hnu, pattern(c2, g2)))
    # bilateral 0-180 (symmetric about the C0-C180 plane)
    hb = np.arange(0.0, 181.0, 10.0)
    c2, g2 = np.meshgrid(hb, v90, indexing="ij")
    shape("bilateral_0_180", write(work / "bilateral_0_180.ies", v90, hb, pattern(c2, g2)))
    # bilateral 90-270 (symmetric about the C90-C270 plane)
    hb2 = np.arange(90.0, 271.0, 10.0)
    c2, g2 = np.meshgrid(hb2, v90, indexing="ij")
    shape("bilateral_90_270", write(work / "bilateral_90_270.ies", v90, hb2, pattern(c2, g2)),
          alt_rules=[rot90, rotm90])
    # quadrant 0-90
    hq = np.arange(0.0, 91.0, 10.0)
    c2, g2 = np.meshgrid(hq, v90, indexing="ij")
    shape("quadrant_0_90", write(work / "quadrant_0_90.ies", v90, hq, pattern(c2, g2)))
    # upward-only 90-180 (the floor sees nothing) is skipped: the light points down.
    facts["shape"] = shapes

    # -- d. runtime -------------------------------------------------------------------------
    facts["runtime_s"] = {"renders": len(walls), "mean_wall": float(np.mean(walls)),
                          "max_wall": float(np.max(walls)), "total": float(np.sum(walls))}

    report(facts)
    if args.json:
        Path(args.json).write_text(json.dumps(facts, indent=1))
    if tmp is not None:
        tmp.cleanup()
    return 0


def axis_probe(e, x, y, r) -> dict:
    """E at distance r from the nadir along each world axis (nearest pixel centre)."""
    out = {}
    for name, (px, py) in {"+X": (r, 0), "-X": (-r, 0), "+Y": (0, r), "-Y": (0, -r)}.items():
        j = int(np.argmin(np.abs(x[0] - px)))
        i = int(np.argmin(np.abs(y[:, 0] - py)))
        out[name] = float(e[i, j])
    return out


def _rot(wx, wy, deg):
    a = math.radians(deg)
    return wx * math.cos(a) - wy * math.sin(a), wx * math.sin(a) + wy * math.cos(a)


def report(f: dict) -> None:
    print(f"render settings: {f['res']}x{f['res']} px, {f['samples']} samples")
    pp = f["plain_point_W_per_sr_per_W"]
    print("\n[b] scale")
    print(f"  plain point light: I/P = {pp['mean']:.6g} W/sr per W "
          f"(pixels {pp['min']:.6g}..{pp['max']:.6g}); 1/(4 pi) = {pp['expected_1_over_4pi']:.6g}")
    for key, v in f["ies_W_per_sr_per_W_cd"].items():
        extra = f", 1/k = {v['one_over_k']:.5g}" if "one_over_k" in v else ""
        rng = f" (pixels {v['min']:.6g}..{v['max']:.6g})" if "min" in v else ""
        print(f"  IES 1000 cd isotropic, case {key}: I/(P cd) = {v['mean']:.6g}{rng}{extra}")
    print(f"  1/177.83 = {1 / 177.83:.6g}")
    n = f["noise"]
    print("  noise (street_type2): seed 0 vs 1 at 1 spp max |dE|/peak = "
          f"{n['seed0_vs_seed1_1spp_max_over_peak']:.2e}; 1 vs 64 spp max "
          f"{n['1spp_vs_64spp_max_over_peak']:.2e}, rms {n['1spp_vs_64spp_rms_over_peak']:.2e}")
    o = f["orientation"]
    print("\n[a] orientation (file: lobe 1000 cd at C0, 400 cd at C90, both at gamma 40)")
    print(f"  E at r = {o['r']:.3f} m along each world axis: "
          + ", ".join(f"{k} {v:.4g}" for k, v in o["E_at_r_along_axis"].items()))
    print(f"  brightest pixel at (x, y) = ({o['peak_pixel_xy'][0]:.3f}, "
          f"{o['peak_pixel_xy'][1]:.3f})")
    for k, v in sorted(o["rms_over_peak_by_rule"].items(), key=lambda kv: kv[1]):
        print(f"  rule {k:32s} RMS/peak {v:.4f}")
    print(f"  best: {o['best_rule']}")
    print("  light turned +90 deg about Z, E along each world axis: "
          + ", ".join(f"{k} {v:.4g}" for k, v in o["rz90_E_at_r_along_axis"].items()))
    print("\n[b'] other light types (radius 0 spot of 180 deg; 1 cm square area light)")
    for light, v in f["other_lights"].items():
        print(f"  {light}: plain I/P nadir {v['plain_I_over_P_nadir']:.6g} (mean over floor "
              f"{v['plain_I_over_P_mean']:.6g}, of I/(P cos) {v['plain_I_over_P_cos_mean']:.6g});"
              f" IES I/(P cd) nadir {v['ies_I_over_Pcd_nadir']:.6g} (mean "
              f"{v['ies_I_over_Pcd_mean']:.6g}); IES/plain per cd {v['ies_over_plain']:.6g}")
    print(f"  4 pi / 177.83 = {4 * math.pi / 177.83:.6g}")
    print("\n[c] shape (rendered vs usdies prediction with the best rule and measured k)")
    for name, row in f["shape"].items():
        alts = "".join(f"; {k[5:]} RMS/peak {v:.4f}" for k, v in row.items()
                       if k.startswith("alt: "))
        print(f"  {name:18s} {row['symmetry']:17s} v {row['v_range'][0]:g}-{row['v_range'][1]:g}"
              f" h {row['h_range'][0]:g}-{row['h_range'][1]:g}: RMS/peak "
              f"{row['rms_over_peak']:.4f}, max/peak {row['max_abs_over_peak']:.4f}, "
              f"mean ratio {row['mean_ratio']:.4f}, peak ratio {row['peak_ratio']:.4f}; vs "
              f"Cycles-lookup model RMS/peak {row['vs_cycles_model_rms_over_peak']:.1e}{alts}")
    r = f["runtime_s"]
    print(f"\n[d] runtime: {r['renders']} renders, mean {r['mean_wall']:.2f} s wall each "
          f"(max {r['max_wall']:.2f} s), total {r['total']:.1f} s")


if __name__ == "__main__":
    sys.exit(main())
