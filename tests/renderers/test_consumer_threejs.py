"""A real-time engine's own IES reader: three.js' IESLoader (0.187, run under node by
tests/node/read_ies.mjs) reads every renderer-facing IES file usdies writes, for every target,
from every readable corpus profile (tilts 0 and 30 degrees for TILT profiles), to the relative
candela usdies predicts from the original profile.

What the loader's texture holds (read in IESLoader.js): 180 x 360 Float32 values (180 x 1
for a file of one plane), value [v + 180 h] at vertical angle v x 180 / 179 degrees and file C
angle h degrees, the file's candela x multiplier x both ballast factors, read bilinearly
between the file's angles and divided by the largest of them. usdies' prediction there:
``usdies.intensity`` of the original profile (cd) x the TILT factor, towards the direction
where the target's renderers put that file angle (``Target.usdies_c``; gamma from -Z),
divided by the written file's largest candela. At the poles a direction has no C, so the
prediction takes the limit along the plane (gamma 1e-6 degree inside): a file whose planes
disagree at nadir (the corpus has such) reads each plane's own value there in three.js.

Each texture is compared twice (the figures are printed as one JSON line per target):

* with the file's own bilinear interpolant (``intensity_at`` of the profile written, at the
  texels' file angles): what the reader makes of the file, every file within 1e-6 of its peak
  (measured 3e-8, Float32 rounding);
* with usdies' prediction from the original, within ``BOUNDS``: for ``usdlux`` the file's
  interpolant is usdies' own, so type C reads to Float32 rounding (measured 1.2e-7 of the
  peak) and types A and B to the cost of their resampling onto type C (1.4e-3, 4.2e-5 RMS);
  for ``cycles`` the file is an even resample (measured 8.2e-3 and 6.7e-4 RMS for type C,
  0.25 and 1.3e-3 RMS for types A and B, next to their own poles);

and every file must parse, with no texel negative (three.js extrapolates past a file's last
vertical angle: a file that stops short of 180 degrees is named), non-finite or above 1; for
``usdlux`` the peak the loader divides by must be usdies' peak (type C at the tilt, what a 2D
bake's maxIntensity holds), which is what IESSpotLight.intensity has to give back.

A second test checks the frame with three.js' own IESSpotLight and shadow matrices: with the
shadow camera's up set to the light's +Y, three.js reads usdies' directions in front of the
light where the ``usdlux`` file puts them, and behind the light (gamma > 90) 180 degrees off
in C, which is three.js' projection (the docs say so: docs/consumers/threejs.md).

Needs node and tests/node/node_modules/three (``make node``); under CI a missing one fails.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from corpus import ROOT, readable_profiles, require_corpus

import usdies
from usdies.photometry import as_type_c, intensity_at, tilt_factor
from usdies.profile import PhotometricType
from usdies.usd.interop import TARGETS, Target
from usdies.usd.renderer_files import renderer_profile

NODE_DIR = ROOT / "tests" / "node"
SCRIPT = NODE_DIR / "read_ies.mjs"
POLE = 1e-6
"""Degrees inside a pole at which the prediction is taken (the limit along the plane)."""
READ_MAX = 1e-6
"""Largest |texture - the file's own bilinear interpolant| per texel, fraction of the file's
peak, every file: what three.js reads of the file, Float32 rounding aside."""
BOUNDS = {
    ("usdlux", False): (1e-6, 1e-7),
    ("usdlux", True): (3e-3, 1e-4),
    ("cycles", False): (0.02, 1e-3),
    ("cycles", True): (0.3, 2e-3),
}
"""(target, types A or B) -> largest and RMS |texture - usdies' prediction from the original|
per texel, fraction of the file's peak. usdlux: the file's bilinear interpolant is usdies' own,
so type C reads to Float32 rounding; types A and B to the cost of their resampling onto type C
(as_type_c, 0.5 degree). cycles: the file is usdies' interpolant sampled on an even grid (0.5
degree vertical, 1 degree horizontal at the coarsest, coarser within 400,000 values), read
bilinearly by three.js: it strays from usdies' reading next to the original's kinks, and
for types A and B next to their own poles (type B's at C90 on the horizon, type A's at C0),
where their intensity turns fast with C and the even grid's C step (1.26 degrees for them,
coarsened to stay within 400,000 values) is too coarse."""


def _node() -> str:
    """node, with three.js installed beside the script; skips (fails under CI) without."""
    exe = os.environ.get("USDIES_NODE") or shutil.which("node")
    three = NODE_DIR / "node_modules" / "three" / "package.json"
    missing = None
    if exe is None:
        missing = "no node on PATH (USDIES_NODE names one)"
    elif not three.is_file():
        missing = f"three.js is not installed in {three.parent.parent} (make node)"
    if missing is not None:
        if os.environ.get("CI"):
            pytest.fail(f"{missing} (CI is set: the three.js consumer test must run)")
        pytest.skip(missing)
    pinned = json.loads((NODE_DIR / "package.json").read_text())["dependencies"]["three"]
    installed = json.loads(three.read_text())["version"]
    assert installed == pinned, f"three {installed} installed, {pinned} pinned: make node"
    return str(exe)


@dataclass
class Case:
    target: str
    source: Path
    profile: usdies.PhotometricProfile
    tilt: float
    path: Path
    file_max: float
    """Largest candela of the written file (what IESLoader divides by)."""
    vertical: tuple[float, float]
    """The written file's first and last vertical angle."""
    reading: dict = field(default_factory=dict)
    read_err: float = math.nan
    """Largest |texture - the file's own bilinear interpolant|, fraction of the file's peak."""
    max_err: float = math.nan
    """Largest |texture - usdies' prediction from the original|, fraction of the file's peak."""
    rms_err: float = math.nan
    """RMS over the texels of the same."""

    @property
    def name(self) -> str:
        return f"{self.source.parent.name}/{self.source.name} (tilt {self.tilt:g})"


def _texel_angles(width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """File angles (degrees) of IESLoader's texels: C of row h (h degrees) and gamma of
    column v (v x 180 / (width - 1))."""
    return np.arange(height, dtype=np.float64), np.arange(width) * 180.0 / (width - 1)


def _rows(target: Target, height: int) -> np.ndarray:
    """usdies' C angle (whole degrees) of each texture row: where `target`'s renderers put
    that file C angle (both targets map whole degrees onto whole degrees)."""
    c = target.usdies_c(_texel_angles(180, height)[0])
    assert np.array_equal(c, np.rint(c)), f"{target.name}: file C lands between degrees"
    return np.rint(c).astype(int) % 360


def _prediction(profile: usdies.PhotometricProfile, tilt: float) -> np.ndarray:
    """usdies' candela from the original profile, shape (360, 180): usdies C of 0..359
    degrees by IESLoader's vertical samples (gamma from -Z, taken POLE inside the poles: the
    limit along the plane, where a direction has no C)."""
    gamma = np.radians(np.clip(_texel_angles(180, 1)[1], POLE, 180.0 - POLE))
    g, c = np.meshgrid(gamma, np.radians(np.arange(360.0)))
    d = np.stack([np.sin(g) * np.cos(c), np.sin(g) * np.sin(c), -np.cos(g)], axis=-1)
    out: np.ndarray = (usdies.intensity(profile, d.reshape(-1, 3))
                       * tilt_factor(profile, tilt)).reshape(360, 180)
    return out


def _compare(case: Case, written: usdies.PhotometricProfile, predicted: np.ndarray) -> None:
    """Sets the case's errors: its texture against the file's own bilinear interpolant and
    against usdies' prediction (`predicted`, from :func:`_prediction`)."""
    r = case.reading
    if not r["ok"] or r["nonfinite"] or r["type"] != "float" or r["width"] != 180:
        return
    data = Path(r["data"])
    texture = np.fromfile(data, dtype="<f4").astype(np.float64).reshape(r["height"], 180)
    data.unlink()
    file_c, file_gamma = _texel_angles(180, r["height"])
    own = intensity_at(written, file_c[:, None], file_gamma[None, :]) / case.file_max
    case.read_err = float(np.abs(texture - own).max())
    diff = texture - predicted[_rows(TARGETS[case.target], r["height"])] / case.file_max
    case.max_err = float(np.abs(diff).max())
    case.rms_err = float(np.sqrt(np.mean(diff * diff)))


@pytest.fixture(scope="module")
def readings(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """Every renderer file of both targets, read by IESLoader in one node process (each path
    sent to it as soon as the file is written) and compared as its reading arrives."""
    require_corpus()
    node = _node()
    tmp = tmp_path_factory.mktemp("threejs")
    cases: list[Case] = []
    pending: dict[int, tuple[Case, usdies.PhotometricProfile, np.ndarray]] = {}
    rest = ""

    def take(text: str) -> None:   # the complete JSON lines of the readings so far
        nonlocal rest
        *lines, rest = (rest + text).split("\n")
        for line in lines:
            record = json.loads(line)
            case, written, predicted = pending.pop(record["index"])
            assert record["path"] == str(case.path), (record, case.path)
            case.reading = record
            _compare(case, written, predicted)

    t0 = time.perf_counter()
    with open(tmp / "readings.jsonl", "w") as out, open(tmp / "stderr.txt", "w") as err, \
            open(tmp / "readings.jsonl") as back:
        proc = subprocess.Popen([node, str(SCRIPT), "--out", str(tmp / "textures")],
                                stdin=subprocess.PIPE, stdout=out, stderr=err, text=True,
                                cwd=NODE_DIR)
        assert proc.stdin is not None
        try:
            for k, (src, profile) in enumerate(readable_profiles()):
                if profile.max_candela <= 0:
                    continue
                for tilt in (0.0, 30.0) if profile.tilt is not None else (0.0,):
                    predicted = _prediction(profile, tilt)
                    for target in TARGETS:
                        written = renderer_profile(profile, TARGETS[target], tilt)
                        path = tmp / f"{k:03d}-{tilt:g}-{target}.ies"
                        usdies.write_ies(written, path, version="2002")
                        v = written.vertical_angles
                        case = Case(target, src, profile, tilt, path,
                                    float(written.max_candela), (float(v[0]), float(v[-1])))
                        pending[len(cases)] = (case, written, predicted)
                        cases.append(case)
                        proc.stdin.write(f"{path}\n")
                        proc.stdin.flush()
                    take(back.read())
        except BrokenPipeError:
            pass   # node has gone: its status and its stderr say why, below
        finally:
            with contextlib.suppress(BrokenPipeError):
                proc.stdin.close()
            try:
                rc = proc.wait(timeout=300)
            except subprocess.TimeoutExpired:
                proc.kill()
                rc = proc.wait()
        take(back.read())
    assert rc == 0, f"node exited {rc} after {len(cases) - len(pending)} of {len(cases)} " \
        f"files:\n" + (tmp / "stderr.txt").read_text()[-2000:]
    assert not pending and not rest, f"{len(pending)} of {len(cases)} files not read"
    return {"cases": cases, "seconds": time.perf_counter() - t0}


def _resampled(case: Case) -> bool:
    """True for types A and B, which the file holds resampled onto type C (as_type_c)."""
    return case.profile.photometric_type is not PhotometricType.C


def _stats(cases: list[Case]) -> dict:
    rms = [c.rms_err for c in cases]
    return {"files": len(cases), "max_err": max((c.max_err for c in cases), default=None),
            "rms_err_max": max(rms, default=None),
            "rms_err_median": float(np.median(rms)) if rms else None,
            "read_err_max": max((c.read_err for c in cases), default=None)}


@pytest.mark.parametrize("target", list(TARGETS))
def test_threejs_reads_every_renderer_file_as_usdies_predicts(readings: dict,
                                                              target: str) -> None:
    cases = [c for c in readings["cases"] if c.target == target]
    bad: list[str] = []
    short = [c for c in cases if c.vertical != (0.0, 180.0)]
    for c in cases:
        r = c.reading
        if not r["ok"]:
            bad.append(f"{c.name}: IESLoader failed: {r['error']}")
            continue
        if r["type"] != "float" or r["width"] != 180 or r["height"] not in (1, 360) \
                or r["values"] != r["width"] * r["height"]:
            bad.append(f"{c.name}: a {r['width']} x {r['height']} {r['type']} texture")
        if r["nonfinite"]:
            bad.append(f"{c.name}: {r['nonfinite']} non-finite texels")
            continue
        span = f"the file's vertical angles run {c.vertical[0]:g}..{c.vertical[1]:g}"
        if r["min"] < 0:
            bad.append(f"{c.name}: a texel of {r['min']:.4g} ({span})")
        if not 0 < r["max"] <= 1:
            bad.append(f"{c.name}: the texture's largest value is {r['max']:.6g} ({span})")
        if not c.read_err <= READ_MAX:
            bad.append(f"{c.name}: {c.read_err:.3g} of the peak off the file's own bilinear "
                       f"reading ({span})")
        top, top_rms = BOUNDS[target, _resampled(c)]
        if not (c.max_err <= top and c.rms_err <= top_rms):
            bad.append(f"{c.name}: {c.max_err:.3g} max, {c.rms_err:.3g} RMS of the file's peak "
                       f"off usdies' prediction ({span})")
    # the peak IESLoader divides by against the peak a 2D bake's maxIntensity holds (the type
    # C profile's, at the tilt): what IESSpotLight.intensity has to give back
    peaks = [c.file_max / (as_type_c(c.profile).max_candela * tilt_factor(c.profile, c.tilt))
             for c in cases]
    figures = {
        "target": target, "files": len(cases),
        "profiles": len({c.source for c in cases}),
        "crashed": sum(not c.reading["ok"] for c in cases),
        "with_negative_texels": sum(bool(c.reading["ok"]) and c.reading["min"] < 0
                                    for c in cases),
        "stopping_short_of_180": len(short),
        "type_c": _stats([c for c in cases if not _resampled(c)]),
        "types_a_b": _stats([c for c in cases if _resampled(c)]),
        "file_peak_over_usdies_peak": [min(peaks), max(peaks)],
        "loader_seconds": round(sum(c.reading.get("ms", 0.0) for c in cases) / 1e3, 1),
        "module_seconds": round(readings["seconds"], 1),
    }
    print(json.dumps(figures))
    assert figures["profiles"] >= 140, figures
    assert not bad, "\n".join(bad[:25]) + f"\n({len(bad)} in all; {len(short)} of " \
        f"{len(cases)} files stop short of 180 degrees)\n" + json.dumps(figures)
    if target == "usdlux":   # the file holds usdies' peak itself
        assert all(abs(x - 1.0) < 1e-12 for x in peaks), figures


def _rotation(seed: int) -> np.ndarray:
    """A random rotation (columns: the light's local axes in world space)."""
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def test_threejs_iesspotlight_frame_is_usdlux_in_front() -> None:
    """IESSpotLight (three/webgpu) with position, target = position + the light's -Z and
    shadow.camera.up = the light's +Y: the texture coordinates IESSpotLightNode computes from
    three.js' own shadow matrices land, for directions in front of the light, on the file
    angles where the usdlux target puts usdies' directions (C0 on the light's -X); behind it
    (gamma > 90) three.js reads C turned 180 degrees (its projection's divide by a negative
    w)."""
    node = _node()
    usdlux = TARGETS["usdlux"]
    gamma, c = np.meshgrid(np.array([1.0, 10.0, 45.0, 80.0, 100.0, 135.0, 179.0]),
                           np.arange(0.0, 360.0, 15.0))
    gamma, c = gamma.ravel(), c.ravel()
    g, cr = np.radians(gamma), np.radians(c)
    local = np.stack([np.sin(g) * np.cos(cr), np.sin(g) * np.sin(cr), -np.cos(g)], axis=-1)
    lights = []
    for seed in range(4):
        rot = _rotation(seed)
        pos = np.array([1.0, 2.0, 3.0]) * seed
        lights.append({"position": pos.tolist(), "target": (pos - 2.0 * rot[:, 2]).tolist(),
                       "up": rot[:, 1].tolist(), "angle": math.pi / 3,
                       "points": (pos + 3.0 * local @ rot.T).tolist()})
    r = subprocess.run([node, str(SCRIPT), "--frame"], input=json.dumps({"lights": lights}),
                       capture_output=True, text=True, timeout=120, cwd=NODE_DIR)
    assert r.returncode == 0, r.stderr[-2000:]
    for line in r.stdout.splitlines():
        got = json.loads(line)
        read_gamma, file_c = np.asarray(got["gamma"]), np.asarray(got["c"])
        np.testing.assert_allclose(read_gamma, gamma, atol=1e-6)
        turned = np.mod(usdlux.usdies_c(file_c) - c + 180.0, 360.0) - 180.0   # read - meant
        front = gamma < 90.0
        np.testing.assert_allclose(turned[front], 0.0, atol=1e-6)
        np.testing.assert_allclose(np.abs(turned[~front]), 180.0, atol=1e-6)
