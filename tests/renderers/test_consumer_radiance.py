"""A real, independent consumer: Radiance 6 (pyradiance's ies2rad, oconv and rtrace) reads every
renderer-facing IES file usdies writes for the ``usdlux`` target, and emits the absolute candela
usdies predicts, within 0.1%, for every readable corpus profile (at a tilt of 0 and 30 degrees
where it has TILT data), by itself and through a processed stage's sphere lights.

How Radiance is asked, with its default settings: ``ies2rad -dm -t default f.ies`` converts the
file (a white light at the origin, in metres, its candela in ``f.dat``), ``oconv f.rad > f.oct``
compiles it, and one ``rtrace -h -I -ab 0 -ov -w f.oct`` call per file gives the irradiance at
every receiver (a point ``DISTANCE`` metres from the luminaire facing it, one line of stdin
each; ``-ab 0``: direct light only, there is nothing to reflect). The irradiance is in W/m2 of
Radiance's white light, 179 lm/W: candela = E x 179 x d^2. Radiance's frame (source.cal):
vertical angle 0 on -Z, C0 on +X, C90 on +Y, as usdies'. The ``usdlux`` file is turned 180
degrees about Z (Karma, RenderMan and hdEmbree put its C0 on the light's -X), so usdies' local
direction (x, y, z) is Radiance's (-x, -y, z).

ies2rad builds the light's geometry from the file's luminous opening (width, length, height):
a 1 mm sphere for a point, a pair of one-sided polygons or rings for a flat rectangle or disk
(nothing in their own plane: the horizon reads 0), a box, or a cylinder with its caps (rtrace
aims at the side through the caps, which hide it: a squat cylinder loses its side's light), and
it refuses sign patterns its LM-63-2002 table lacks (the older files' encodings). So a file
whose opening is not a point can fail here for its opening alone.

What usdies predicts: ``usdies.intensity(profile, d, tilt)``, every multiplier and the TILT
factor at `tilt` in it. Types A and B are written as usdies' type C resampling
(:func:`usdies.photometry.as_type_c`; what that costs against the original is
:func:`usdies.photometry.resampling_error`'s business, not Radiance's): the prediction is that
profile's. Through a stage, the UsdLux sphere rule (usdies.usd.interop) turns Radiance's raw
file candela into the light's, ``inputs:intensity x 2^exposure x Y x cd / 4``, which must be
the multiplier (profile mode) or desired flux / flux (mask mode) times the prediction.

Directions, per file: the profile's measured nodes (every stored plane's images under its
symmetry by every vertical angle, up to 700, one per pole), its peak, the middle of its cells
(up to 300: where an interpolant not linear in both angles strays furthest from the bilinear
one) and 300 random directions; cell middles and random directions within 0.01 degree of a
measured range's edge or a sharp drop (where the file falls to zero over 0.001 degree and usdies
at once) are left out. A point passes within 0.1% of the prediction, or within 1e-5 of the
peak (ies2rad writes the data file with 6 significant digits). At a pole where the planes
disagree, any of their values passes (every plane meets there: usdies reads C0, Radiance the
plane its atan2 finds). A file any of Radiance's tools refuses fails.

``DISTANCE`` is 10 km: far enough that an opening of 1.5 m reads as a point to 1e-8 and the
shadow rays to each of its faces run within 0.004 degree of the intended direction, near
enough for the 1 mm sphere of a point opening (at 100 km rtrace misses it). Under CI a missing
pyradiance fails the test instead of skipping it.
"""

from __future__ import annotations

import hashlib
import math
import os
import subprocess
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from corpus import PHOTOMETRY, readable_profiles, require_corpus
from pxr import Gf, Sdf, Usd

import usdies
from usdies import write_ies
from usdies.photometry import as_type_c, intensity_at, tilt_factor
from usdies.profile import PhotometricProfile, PhotometricType, Symmetry
from usdies.usd.interop import TARGETS
from usdies.usd.renderer_files import SEAM, renderer_profile

TOL = 1e-3
FLOOR = 1e-5
DISTANCE = 1e4
EFFICACY = 179.0                     # lm/W of Radiance's white light (ies2rad's WHTEFFICACY)
LUMINANCE = (0.265, 0.670, 0.065)    # Radiance's photopic weights of its RGB
TOOLS = ("ies2rad", "oconv", "rtrace")
EDGE = 0.01                          # degrees kept clear of a measured range's edge
NODES, CELLS, RANDOM = 700, 300, 300
TILTS = (0.0, 30.0)


# -- Radiance ---------------------------------------------------------------------------------
def radiance_tools(what: str = "the Radiance consumer test") -> tuple[Path, dict[str, str]]:
    """pyradiance's binary folder and an environment whose RAYPATH finds source.cal; skips
    (fails under CI) when pyradiance or one of its tools is missing."""
    msg = ""
    try:
        import pyradiance
    except ImportError as exc:
        msg = f"pyradiance is not installed ({exc}; the dev extra installs it)"
    else:
        base = Path(pyradiance.__file__).resolve().parent
        missing = [t for t in TOOLS if not (base / "bin" / t).is_file()]
        if missing:
            msg = f"pyradiance at {base} lacks {', '.join(missing)}"
    if msg:
        if os.environ.get("CI"):
            pytest.fail(f"{msg} (CI is set: {what} must run)")
        pytest.skip(msg)
    env = dict(os.environ, RAYPATH=os.pathsep.join([".", str(base / "lib")]))
    return base / "bin", env


class Refused(Exception):
    """One of Radiance's tools refused the file (its message)."""


@dataclass
class Radiance:
    bin: Path
    env: dict[str, str]
    warnings: list[str] = field(default_factory=list)

    def _run(self, tool: str, args: list[str], folder: Path, stdin: str | None = None,
             stdout: object = subprocess.PIPE, label: str = "") -> str:
        r = subprocess.run([str(self.bin / tool), *args], cwd=folder, env=self.env,
                           input=stdin, stdout=stdout, stderr=subprocess.PIPE, text=True,
                           timeout=300, check=False)
        if r.returncode != 0:
            raise Refused(f"{tool} {' '.join(args)}: exit {r.returncode}: {r.stderr.strip()}")
        if r.stderr.strip():
            self.warnings.append(f"{label or folder.name}: {r.stderr.strip()}")
        return r.stdout if isinstance(r.stdout, str) else ""

    def candela(self, ies: Path, local: np.ndarray, label: str = "") -> np.ndarray:
        """Candela Radiance emits from `ies` towards unit directions in usdies' light frame."""
        folder, stem = ies.parent, ies.stem
        self._run("ies2rad", ["-dm", "-t", "default", ies.name], folder, label=label)
        with open(folder / f"{stem}.oct", "w") as out:
            self._run("oconv", [f"{stem}.rad"], folder, stdout=out, label=label)
        toward = local * np.array([-1.0, -1.0, 1.0])        # the file is turned 180 degrees
        at = toward * DISTANCE
        lines = "".join(f"{a[0]!r} {a[1]!r} {a[2]!r} {-t[0]!r} {-t[1]!r} {-t[2]!r}\n"
                        for a, t in zip(at.tolist(), toward.tolist(), strict=True))
        text = self._run("rtrace", ["-h", "-I", "-ab", "0", "-ov", f"{stem}.oct"],
                         folder, stdin=lines, label=label)
        rgb = np.array([[float(v) for v in line.split()] for line in text.splitlines()
                        if line.strip()], dtype=np.float64).reshape(-1, 3)
        if rgb.shape[0] != local.shape[0]:
            raise Refused(f"rtrace answered {rgb.shape[0]} of {local.shape[0]} receivers")
        return (rgb @ np.array(LUMINANCE)) * EFFICACY * DISTANCE ** 2


@pytest.fixture(scope="module")
def radiance() -> Radiance:
    return Radiance(*radiance_tools())


# -- what usdies predicts, and where to look ---------------------------------------------------
def reference(profile: PhotometricProfile) -> PhotometricProfile:
    """The type C profile the renderer file holds: the profile, or its resampling (A, B)."""
    return profile if profile.photometric_type is PhotometricType.C else as_type_c(profile)


def unit(c_deg: np.ndarray, g_deg: np.ndarray) -> np.ndarray:
    c, g = np.radians(c_deg), np.radians(g_deg)
    return np.stack([np.sin(g) * np.cos(c), np.sin(g) * np.sin(c), -np.cos(g)], axis=1)


def planes(p: PhotometricProfile) -> np.ndarray:
    """usdies C angles of the stored planes and their images under the profile's symmetry."""
    h = np.asarray(p.horizontal_angles, dtype=np.float64)
    images = {Symmetry.ROTATIONAL: [np.arange(0.0, 360.0, 45.0)],
              Symmetry.QUADRANT: [h, 180.0 - h, 180.0 + h, 360.0 - h],
              Symmetry.BILATERAL_0_180: [h, 360.0 - h],
              Symmetry.BILATERAL_90_270: [h, 180.0 - h]}.get(p.symmetry, [h])
    return np.unique(np.mod(np.concatenate(images), 360.0))


def split(x: np.ndarray, period: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Sorted angles without the far side of each sharp drop (an angle within two SEAMs of
    the one before it, which the file moves a SEAM on), and the angles of those drops."""
    gap = np.diff(x, append=x[0] + period if period else np.inf)
    near = gap < 2 * SEAM
    far = np.roll(near, 1) if period else np.concatenate([[False], near[:-1]])
    return x[~far], np.concatenate([x[near], x[far]])


@dataclass(frozen=True)
class Probes:
    """Directions to measure a profile at (usdies' frame) and what they are."""

    local: np.ndarray
    node: np.ndarray   # a measured node (else a cell's middle, a random direction)
    lo: np.ndarray     # where the profile has many values (a pole its planes disagree at):
    hi: np.ndarray     # their range, untilted; NaN elsewhere

    def every(self, n: int) -> Probes:
        return Probes(self.local[::n], self.node[::n], self.lo[::n], self.hi[::n])

    def predict(self, ref: PhotometricProfile, tilt: float, scale: float = 1.0
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """usdies' candela there, and the range a reader may take (lo, hi)."""
        want = scale * usdies.intensity(ref, self.local, tilt)
        f = scale * tilt_factor(ref, tilt)
        many = ~np.isnan(self.lo)
        return want, np.where(many, self.lo * f, want), np.where(many, self.hi * f, want)


def probes(p: PhotometricProfile, seed: int) -> Probes:
    """The profile's measured nodes (one per pole), the middle of its cells, random directions
    and its peak; none but the nodes within EDGE of a measured range's edge or a sharp drop."""
    rng = np.random.default_rng(seed)
    c, c_drops = split(planes(p), 360.0)
    v, v_drops = split(np.asarray(p.vertical_angles, dtype=np.float64))
    cc, gg = np.meshgrid(c, v[(v > 0.0) & (v < 180.0)], indexing="ij")
    k = pick(cc.size, NODES, rng)
    nodes = unit(cc.reshape(-1)[k], gg.reshape(-1)[k])
    lo, hi = np.full(nodes.shape[0], np.nan), np.full(nodes.shape[0], np.nan)
    for pole in (0.0, 180.0):
        if pole not in v:
            continue
        # every plane meets at a pole: a reader takes one of them (usdies C0, Radiance the
        # one atan2 finds), so where they disagree any of their values is right
        at = intensity_at(p, c, np.full(c.size, pole))
        nodes = np.concatenate([nodes, unit(np.zeros(1), np.array([pole]))])
        many = float(at.max() - at.min()) > 1e-9 * float(at.max())
        lo = np.append(lo, at.min() if many else np.nan)
        hi = np.append(hi, at.max() if many else np.nan)
    c_mid = (c + np.append(c[1:], c[0] + 360.0)) / 2.0 if c.size > 1 else c + 22.5
    cm, gm = np.meshgrid(c_mid, (v[:-1] + v[1:]) / 2.0, indexing="ij")
    k = pick(cm.size, CELLS, rng)
    rand = rng.normal(size=(RANDOM, 3))
    off = np.concatenate([unit(cm.reshape(-1)[k], gm.reshape(-1)[k]),
                          rand / np.linalg.norm(rand, axis=1, keepdims=True)])
    gamma = np.degrees(np.arccos(np.clip(-off[:, 2], -1.0, 1.0)))
    az = np.mod(np.degrees(np.arctan2(off[:, 1], off[:, 0])), 360.0)
    keep = np.ones(off.shape[0], bool)
    for e in np.concatenate([[x for x in (v[0], v[-1]) if 0.0 < x < 180.0], v_drops]):
        keep &= np.abs(gamma - e) > EDGE
    seams = list(c_drops) + ([0.0] if p.symmetry is Symmetry.NONE else [])  # C0 vs C360
    for e in seams:
        keep &= np.abs(np.mod(az - e + 180.0, 360.0) - 180.0) > EDGE
    i, j = np.unravel_index(int(np.argmax(p.candela)), p.candela.shape)
    if 0.0 < p.vertical_angles[j] < 180.0:   # (a peak on a pole is a pole node already)
        h_peak = p.horizontal_angles[i] if p.symmetry is not Symmetry.ROTATIONAL else 0.0
        nodes = np.concatenate([nodes, unit(np.array([h_peak]),
                                            np.array([p.vertical_angles[j]]))])
        lo, hi = np.append(lo, np.nan), np.append(hi, np.nan)
    local = np.concatenate([nodes, off[keep]])
    node = np.arange(local.shape[0]) < nodes.shape[0]
    n_off = local.shape[0] - nodes.shape[0]
    return Probes(local, node, np.append(lo, np.full(n_off, np.nan)),
                  np.append(hi, np.full(n_off, np.nan)))


def pick(n: int, cap: int, rng: np.random.Generator) -> np.ndarray:
    return np.arange(n) if n <= cap else np.sort(rng.choice(n, cap, replace=False))


def describe(d: np.ndarray) -> str:
    c = math.degrees(math.atan2(d[1], d[0])) % 360.0
    g = math.degrees(math.acos(max(-1.0, min(1.0, -d[2]))))
    return f"C {c:.3f} gamma {g:.3f}"


@dataclass
class Tally:
    """Every point compared, and the failures among them."""

    failures: list[str] = field(default_factory=list)
    points: int = 0
    files: int = 0
    lights: int = 0
    worst: dict[str, tuple[float, str]] = field(
        default_factory=lambda: {"node": (0.0, ""), "off-node": (0.0, "")})

    def compare(self, name: str, at: Probes, want: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                got: np.ndarray) -> None:
        """Radiance's `got` against usdies' `want`: within TOL of it (of the range lo..hi a
        reader may take), or within FLOOR of the peak."""
        floor = FLOOR * float(np.max(hi)) if hi.size else 0.0
        bad = ~((got >= lo * (1 - TOL) - floor) & (got <= hi * (1 + TOL) + floor))
        self.points += want.size
        single = np.isnan(at.lo) & (want >= 1e-3 * float(np.max(hi)))
        for kind, where in (("node", at.node), ("off-node", ~at.node)):
            sel = np.flatnonzero(single & where)
            if sel.size:
                rel = np.abs(got[sel] / want[sel] - 1.0)
                i = int(np.argmax(rel))
                if rel[i] > self.worst[kind][0]:
                    self.worst[kind] = (float(rel[i]), f"{name} {describe(at.local[sel[i]])}")
        shown = np.flatnonzero(bad)[:3]
        for i in shown:
            self.failures.append(
                f"{name}: {'node' if at.node[i] else 'off-node'} {describe(at.local[i])}: "
                f"expected {want[i]:.6g} cd"
                + (f" ({lo[i]:.6g}..{hi[i]:.6g}: a pole)" if lo[i] != hi[i] else "")
                + f", Radiance {got[i]:.6g} cd, ratio "
                f"{got[i] / want[i] if want[i] > 0 else float('inf'):.6f}"
                + (f" ({int(bad.sum())} of {bad.size} points fail)" if i == shown[-1] else ""))

    def refused(self, name: str, exc: Refused) -> None:
        self.failures.append(f"{name}: refused: {exc}")

    def report(self, what: str, count: int, minimum: int) -> None:
        worst = "; ".join(f"{k} {e:.2e} ({at})" for k, (e, at) in self.worst.items())
        lights = f"{self.lights} lights, " if self.lights else ""
        print(f"\n{what}: {count} profiles, {lights}{self.files} files, {self.points} points; "
              f"worst relative error (where usdies predicts >= 1e-3 of the peak): {worst}; "
              f"{len(self.failures)} failing")
        assert not self.failures, f"{len(self.failures)} failures:\n" + "\n".join(
            self.failures[:40]) + ("\n..." if len(self.failures) > 40 else "")
        assert count >= minimum


def profiles() -> list[tuple[Path, PhotometricProfile]]:
    require_corpus()
    return [(path, p) for path, p in readable_profiles() if p.max_candela > 0]


def files_of(items: Iterable[tuple[Path, PhotometricProfile]]):  # type: ignore[no-untyped-def]
    for k, (path, p) in enumerate(items):
        for tilt in (TILTS if p.tilt is not None else (0.0,)):
            yield k, path, p, tilt


# -- every renderer file, read by Radiance -----------------------------------------------------
def test_radiance_reads_every_usdlux_file_to_the_candela_usdies_predicts(
        radiance: Radiance, tmp_path_factory: pytest.TempPathFactory) -> None:
    tmp = tmp_path_factory.mktemp("radiance-files")
    tally = Tally()
    items = profiles()
    for k, path, p, tilt in files_of(items):
        name = f"{path.parent.name}/{path.name} (tilt {tilt:g})"
        folder = tmp / f"p{k}-t{tilt:g}"
        folder.mkdir()
        ies = folder / "r.ies"
        write_ies(renderer_profile(p, TARGETS["usdlux"], tilt), ies, version="2002")
        ref = reference(p)
        at = probes(ref, seed=k)
        tally.files += 1
        try:
            got = radiance.candela(ies, at.local, name)
        except Refused as exc:
            tally.refused(name, exc)
            continue
        tally.compare(name, at, *at.predict(ref, tilt), got)
    for w in radiance.warnings[:20]:
        print("Radiance said:", w)
    tally.report("usdlux files in Radiance", len(items), 140)


# -- the processed stage: inputs:intensity x the UsdLux sphere rule x Radiance's candela --------
MULTIPLIER, EXPOSURE, DESIRED, MASK_EXPOSURE = 1.5, 0.5, 1000.0, -1.0
MASK_COLOUR = (0.9, 0.7, 0.5)


@pytest.fixture(scope="module")
def processed(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    """A stage with two sphere lights per profile, processed for the usdlux target: profile
    mode (multiplier 1.5, exposure 0.5, tilt 30) and mask mode (1000 lm, exposure -1, a
    colour)."""
    from usdies.usd.process import process_stage

    tmp = tmp_path_factory.mktemp("radiance-stage")
    items = profiles()
    layer = Sdf.Layer.CreateNew(str(tmp / "lights.usda"))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    layer.defaultPrim = "World"
    vt = Sdf.ValueTypeNames
    lights = []
    for k, (path, _p) in enumerate(items):
        for mode in ("profile", "mask"):
            spec = Sdf.PrimSpec(world, f"L{k}_{mode}", Sdf.SpecifierDef, "SphereLight")
            spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(
                prependedItems=["PhotometricLightAPI"]))
            Sdf.AttributeSpec(spec, "photometric:file", vt.Asset).default = \
                Sdf.AssetPath(str(path))
            Sdf.AttributeSpec(spec, "photometric:mode", vt.Token,
                              variability=Sdf.VariabilityUniform).default = mode
            if mode == "profile":
                Sdf.AttributeSpec(spec, "photometric:multiplier", vt.Float).default = MULTIPLIER
                Sdf.AttributeSpec(spec, "photometric:tilt", vt.Float).default = TILTS[1]
                Sdf.AttributeSpec(spec, "inputs:exposure", vt.Float).default = EXPOSURE
            else:
                Sdf.AttributeSpec(spec, "photometric:desiredFlux", vt.Float).default = DESIRED
                Sdf.AttributeSpec(spec, "inputs:exposure", vt.Float).default = MASK_EXPOSURE
                Sdf.AttributeSpec(spec, "inputs:color", vt.Color3f).default = \
                    Gf.Vec3f(*MASK_COLOUR)
            lights.append((f"/World/L{k}_{mode}", k, mode))
    layer.Save()
    report = process_stage(str(tmp / "lights.usda"), str(tmp / "out"),
                           allow_roots=(str(PHOTOMETRY),))
    return items, lights, report, Usd.Stage.Open(str(tmp / "out" / "lights.usda"))


def test_radiance_and_the_usdlux_sphere_rule_emit_the_light_usdies_means(
        radiance: Radiance, processed,  # type: ignore[no-untyped-def]
        tmp_path_factory: pytest.TempPathFactory) -> None:
    items, lights, report, stage = processed
    tmp = tmp_path_factory.mktemp("radiance-stage-files")
    status = {lr.path: lr for lr in report.lights}
    tally = Tally()
    measured: dict[str, tuple[Probes, np.ndarray] | Refused] = {}
    for path, k, mode in lights:
        source, p = items[k]
        name = f"{path} {source.name} {mode}"
        if status[path].status != "baked":
            tally.failures.append(f"{name}: {status[path].status}: {status[path].message}")
            continue
        prim = stage.GetPrimAtPath(path)
        assert prim.GetAttribute("photometric:baked:target").Get() == "usdlux"
        assert prim.GetAttribute("inputs:shaping:ies:normalize").Get() is False
        assert prim.GetAttribute("inputs:normalize").Get() is True
        ies = Path(prim.GetAttribute("inputs:shaping:ies:file").Get().resolvedPath)
        intensity = prim.GetAttribute("inputs:intensity").Get()
        exposure = prim.GetAttribute("inputs:exposure").Get() or 0.0
        colour = prim.GetAttribute("inputs:color").Get() or Gf.Vec3f(1, 1, 1)
        y = Gf.Vec3d(Gf.ColorSpace("lin_rec709_scene").GetRGBToXYZ().GetRow(1)) \
            * Gf.Vec3d(colour)
        ref = reference(p)
        tilt = TILTS[1] if mode == "profile" else 0.0
        key = hashlib.sha256(ies.read_bytes()).hexdigest()
        if key not in measured:   # (lights whose files say the same are measured once)
            at = probes(ref, seed=1000 + k).every(4)
            copy = tmp / f"f{len(measured)}" / "r.ies"   # (Radiance's files beside it)
            copy.parent.mkdir()
            copy.write_bytes(ies.read_bytes())
            try:
                measured[key] = (at, radiance.candela(copy, at.local, name))
            except Refused as exc:
                measured[key] = exc
            tally.files += 1
        got_file = measured[key]
        if isinstance(got_file, Refused):
            tally.refused(name, got_file)
            continue
        at, raw = got_file
        emitted = intensity * 2.0 ** exposure * y * raw / 4.0
        tally.lights += 1
        scale = MULTIPLIER if mode == "profile" else DESIRED / usdies.luminous_flux(ref).value
        tally.compare(name, at, *at.predict(ref, tilt, scale), emitted)
    tally.report("processed sphere lights in Radiance", len(items), 140)
    assert tally.lights == len(lights)
