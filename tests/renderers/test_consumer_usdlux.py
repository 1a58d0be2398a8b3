"""What a `usdlux`-target renderer emits from the processed stage, by an independent evaluator.

The evaluator below is written from the renderers' documented and measured behaviour (Karma,
RenderMan RIS and OpenUSD's hdEmbree; usdies' field notes), not from the processor's code:

* it reads only the authored attributes: the light's type and transform, ``inputs:intensity``,
  ``inputs:exposure``, ``inputs:color``, ``inputs:normalize``, ``inputs:shaping:*`` and the IES
  file of ``inputs:shaping:ies:file``, which it parses itself (LM-63 type C, TILT=NONE);
* raw candela: with ``inputs:shaping:ies:normalize`` off the emission is multiplied by the
  file's candela, bilinear between the file's angles;
* azimuth: the file's C0 lies on the light's -X and C90 on -Y (phi taken from the direction
  towards the light), vertical angle 0 on -Z;
* per light type (normalize on): SphereLight I = intensity 2^exposure Y cd / 4; DiskLight and
  RectLight I = intensity 2^exposure Y cos(theta) cd in front, nothing behind; Y the luminance
  of the colour (Gf.ColorSpace's RGB-to-XYZ), flux by its own quadrature.

It must reproduce, for every readable corpus profile and every light type in both modes, what
usdies means: the multiplier times ``usdies.intensity`` (orientation included; on the axis only
for one-sided lights) in profile mode, the desired flux in mask mode, within 0.5%.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from corpus import PHOTOMETRY, corpus_files, require_corpus
from pxr import Gf, Sdf, Usd, UsdGeom

import usdies
from usdies.usd.process import process_stage

TYPES = ("SphereLight", "DiskLight", "RectLight")
TOL = 0.005


# -- the independent evaluator ----------------------------------------------------------------
@dataclass(frozen=True)
class IesTable:
    """A type C LM-63 table as a renderer reads it: angles in degrees, candela (H x V)."""

    vertical: np.ndarray
    horizontal: np.ndarray
    candela: np.ndarray


def parse_ies(path: str) -> IesTable:
    """Parse an LM-63 file written with TILT=NONE and a full type C set (what a usdlux
    renderer is given): no symmetry handling, no multipliers other than those in the file.
    A resolved path into a package (``p.usdz[a.ies]``) is read through Ar, as a renderer
    reads it."""
    if "[" in path:
        from pxr import Ar

        asset = Ar.GetResolver().OpenAsset(Ar.ResolvedPath(path))
        assert asset is not None, path
        text = bytes(asset.GetBuffer()).decode("latin-1")
    else:
        text = Path(path).read_text(encoding="latin-1")
    body = text.split("TILT=NONE", 1)[1].replace(",", " ").split()
    nums = [float(t) for t in body]
    multiplier, nv, nh, ptype = nums[2], int(nums[3]), int(nums[4]), int(nums[5])
    ballast, future = nums[10], nums[11]
    assert ptype == 1, "a renderer-facing file is type C"
    values = nums[13:]
    v = np.array(values[:nv])
    h = np.array(values[nv:nv + nh])
    cd = np.array(values[nv + nh:nv + nh + nv * nh]).reshape(nh, nv)
    # Cycles (and hdEmbree's parser) multiply the ballast and the third ballast-line field in:
    # a renderer-facing file must have them at 1 so that every reader agrees
    assert multiplier == 1.0 and ballast == 1.0 and future == 1.0
    return IesTable(v, h, cd * multiplier)


def bilinear(t: IesTable, c: np.ndarray, g: np.ndarray) -> np.ndarray:
    """The file's candela at (C, gamma) degrees, bilinear, zero outside its angles."""
    def cell(x: np.ndarray, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        inside = (x >= grid[0]) & (x <= grid[-1])
        i = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, grid.size - 2)
        f = np.clip((x - grid[i]) / (grid[i + 1] - grid[i]), 0.0, 1.0)
        return i, f, inside
    assert t.horizontal[0] == 0.0 and t.horizontal[-1] == 360.0
    ci, cf, _ = cell(np.mod(c, 360.0), t.horizontal)
    gi, gf, g_in = cell(g, t.vertical)
    a = t.candela[ci, gi] * (1 - gf) + t.candela[ci, gi + 1] * gf
    b = t.candela[ci + 1, gi] * (1 - gf) + t.candela[ci + 1, gi + 1] * gf
    return np.where(g_in, a * (1 - cf) + b * cf, 0.0)


@dataclass(frozen=True)
class Consumer:
    """One light as a usdlux renderer sees it."""

    light_type: str
    scale: float           # intensity x 2^exposure x Y
    table: IesTable
    to_local: np.ndarray   # world direction (row) @ to_local = light-frame direction

    def emitted(self, local: np.ndarray) -> np.ndarray:
        """Candela towards unit directions in the light's frame (from the light outwards)."""
        towards = -local                                   # the direction towards the light
        gamma = np.degrees(np.arccos(np.clip(-local[:, 2], -1.0, 1.0)))
        phi = np.mod(np.degrees(np.arctan2(towards[:, 1], towards[:, 0])), 360.0)
        cd = bilinear(self.table, phi, gamma)
        if self.light_type == "SphereLight":
            return self.scale * cd / 4.0
        cos = -local[:, 2]
        return np.where(cos > 0, self.scale * cos * cd, 0.0)

    def flux(self) -> float:
        """Luminous flux by quadrature: trapezoid in C (exact for the linear pieces), 8-point
        Gauss-Legendre in gamma inside each cell of the file's vertical grid (split at 90)."""
        v = np.union1d(self.table.vertical, [90.0])
        x, w = np.polynomial.legendre.leggauss(8)
        a, b = v[:-1, None], v[1:, None]
        g = ((a + b) / 2 + (b - a) / 2 * x[None, :]).reshape(-1)
        wg = ((b - a) / 2 * w[None, :]).reshape(-1) * math.pi / 180.0
        c = self.table.horizontal
        wc = np.zeros(c.size)
        wc[:-1] += np.diff(c) / 2
        wc[1:] += np.diff(c) / 2
        wc *= math.pi / 180.0
        gr = np.radians(g)
        total = 0.0
        for cj, wj in zip(c, wc, strict=True):
            # the local direction whose file azimuth is cj: towards-light phi = cj
            phi = math.radians(cj)
            local = np.stack([-np.sin(gr) * math.cos(phi), -np.sin(gr) * math.sin(phi),
                              -np.cos(gr)], axis=1)
            total += wj * float(np.sum(self.emitted(local) * np.sin(gr) * wg))
        return total


def consumer(prim: Usd.Prim) -> Consumer:
    assert prim.GetAttribute("inputs:normalize").Get() is True
    assert prim.GetAttribute("inputs:shaping:ies:normalize").Get() is False
    for name in ("inputs:shaping:ies:angleScale", "inputs:shaping:focus",
                 "inputs:shaping:cone:softness"):
        assert (prim.GetAttribute(name).Get() or 0.0) == 0.0
    assert (prim.GetAttribute("inputs:shaping:cone:angle").Get() or 180.0) >= 180.0
    intensity = prim.GetAttribute("inputs:intensity").Get()
    exposure = prim.GetAttribute("inputs:exposure").Get() or 0.0
    color = prim.GetAttribute("inputs:color").Get() or Gf.Vec3f(1, 1, 1)
    y = Gf.Vec3d(Gf.ColorSpace("lin_rec709_scene").GetRGBToXYZ().GetRow(1)) * Gf.Vec3d(color)
    table = parse_ies(prim.GetAttribute("inputs:shaping:ies:file").Get().resolvedPath)
    m = np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(Usd.TimeCode.Default()))
    rot = m[:3, :3] / np.linalg.norm(m[:3, :3], axis=1, keepdims=True)
    return Consumer(str(prim.GetTypeName()), intensity * 2.0 ** exposure * y, table, rot.T)


# -- the stage, built with plain Sdf as a DCC would ---------------------------------------------
def build_stage(path: Path, profiles: list[Path]) -> list[tuple[str, Path, str, str, float]]:
    """One light per (profile, light type, mode), with varied exposure, colour and transforms;
    returns (prim path, profile, type, mode, desired flux or multiplier)."""
    layer = Sdf.Layer.CreateNew(str(path))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    layer.defaultPrim = "World"
    rng = np.random.default_rng(7)
    made = []
    for k, profile in enumerate(profiles):
        for light_type in TYPES:
            for mode in ("profile", "mask"):
                name = f"L{k}_{light_type[0]}_{mode[0]}"
                spec = Sdf.PrimSpec(world, name, Sdf.SpecifierDef, light_type)
                spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(
                    prependedItems=["PhotometricLightAPI"]))
                vt = Sdf.ValueTypeNames
                Sdf.AttributeSpec(spec, "photometric:file", vt.Asset).default = \
                    Sdf.AssetPath(str(profile))
                Sdf.AttributeSpec(spec, "photometric:mode", vt.Token,
                                  variability=Sdf.VariabilityUniform).default = mode
                value = float(rng.uniform(100, 5000)) if mode == "mask" \
                    else float(rng.uniform(0.2, 3.0))
                Sdf.AttributeSpec(spec, "photometric:desiredFlux" if mode == "mask"
                                  else "photometric:multiplier", vt.Float).default = value
                Sdf.AttributeSpec(spec, "inputs:exposure", vt.Float).default = \
                    float(rng.uniform(-2, 3))
                Sdf.AttributeSpec(spec, "inputs:color", vt.Color3f).default = \
                    Gf.Vec3f(*rng.uniform(0.3, 1.0, 3))
                Sdf.AttributeSpec(spec, "xformOp:rotateXYZ", vt.Float3).default = \
                    Gf.Vec3f(*rng.uniform(-180, 180, 3))
                order = Sdf.AttributeSpec(spec, "xformOpOrder", vt.TokenArray,
                                          variability=Sdf.VariabilityUniform)
                order.default = ["xformOp:rotateXYZ"]
                made.append((f"/World/{name}", profile, light_type, mode, value))
    layer.Save()
    return made


def readable_profiles() -> list[Path]:
    require_corpus()
    out = []
    for f in corpus_files():
        try:
            p = usdies.read_profile(f)
        except usdies.UsdiesError:
            continue
        if p.max_candela > 0:
            out.append(f)
    return out


@pytest.fixture(scope="module")
def processed(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    tmp = tmp_path_factory.mktemp("consumer")
    profiles = readable_profiles()
    lights = build_stage(tmp / "lights.usda", profiles)
    report = process_stage(str(tmp / "lights.usda"), str(tmp / "out"),
                           allow_roots=(str(PHOTOMETRY),))
    stage = Usd.Stage.Open(str(tmp / "out" / "lights.usda"))
    return profiles, lights, report, stage


def directions(n: int, seed: int) -> np.ndarray:
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def test_every_light_type_and_mode_emits_what_usdies_means(processed) -> None:  # type: ignore[no-untyped-def]
    profiles, lights, report, stage = processed
    status = {lr.path: lr for lr in report.lights}
    checked = 0
    failures = []
    for path, file, light_type, mode, value in lights:
        lr = status[path]
        if lr.status != "baked":
            failures.append(f"{path} {file.name}: {lr.message}")
            continue
        prim = stage.GetPrimAtPath(path)
        source = usdies.read_profile(file)
        if not prim.GetAttribute("inputs:intensity").HasAuthoredValue():
            # only where nothing can be emitted: a one-sided light in mask mode whose file
            # has no light in front of it; the report says so
            table = parse_ies(prim.GetAttribute("inputs:shaping:ies:file").Get().resolvedPath)
            front = table.vertical < 90.0
            if not (light_type != "SphereLight" and mode == "mask"
                    and float(table.candela[:, front].max()) == 0.0
                    and any("inputs:intensity is not authored" in w for w in lr.warnings)):
                failures.append(f"{path} {file.name}: no inputs:intensity ({lr.warnings})")
            checked += 1
            continue
        c = consumer(prim)
        world = directions(4000, checked)
        local = world @ c.to_local
        # the file drops to zero over 1e-5 degrees past the measured vertical range, where
        # usdies' zero starts at once: directions in that sliver are left out
        g = np.degrees(np.arccos(np.clip(-local[:, 2], -1.0, 1.0)))
        edges = source.vertical_angles[[0, -1]] if source.photometric_type.name == "C" \
            else np.array([])
        keep = np.all(np.abs(g[:, None] - edges[None, :]) > 0.01, axis=1) if edges.size \
            else np.ones(g.size, bool)
        local = local[keep]
        got = c.emitted(local)
        b = usdies.usd.schema.baked(prim)
        sphere = light_type == "SphereLight"
        factor = 0.25 if sphere else 1.0
        if mode == "profile":
            want = usdies.intensity(source, local) * value
            peak = source.max_candela * value
            # the peak: the largest candela the renderer can emit (a sphere everywhere, a
            # one-sided light on its axis, where cos = 1)
            if sphere:
                got_peak = c.scale * factor * float(c.table.candela.max())
            else:
                axis = np.array([[0.0, 0.0, -1.0]])
                got_peak = float(c.emitted(axis)[0])
                peak = float(usdies.intensity(source, axis)[0]) * value
                want = want * np.clip(-local[:, 2], 0.0, None)
            # orientation and shape: RMS over directions (a turned or mirrored asymmetric
            # profile is off by a large fraction of its peak)
            rms = float(np.sqrt(np.mean((got - want) ** 2))) / (source.max_candela * value)
            if abs(got_peak - peak) > TOL * max(peak, 1e-300) or rms > TOL:
                failures.append(f"{path} {file.name} {light_type}: peak {got_peak:.6g} cd, "
                                f"expected {peak:.6g}; RMS error {rms:.2e} of the peak")
        else:
            flux = c.flux()
            if abs(flux - value) > TOL * value:
                failures.append(f"{path} {file.name} {light_type} mask: {flux:.6g} lm emitted, "
                                f"{value:.6g} desired")
            if sphere:   # the shape is the file's, scaled to the flux
                scale = value / usdies.luminous_flux(source).value
                want = usdies.intensity(source, local) * scale
                rms = float(np.sqrt(np.mean((got - want) ** 2))) / (source.max_candela * scale)
                if rms > TOL:
                    failures.append(f"{path} {file.name} sphere mask: RMS error {rms:.2e}")
        assert b.target == "usdlux"
        checked += 1
    assert not failures, "\n".join(failures[:20]) + f"\n({len(failures)} in all)"
    assert checked == len(lights) and len(profiles) >= 140


def test_the_renderer_file_is_a_full_type_c_set_that_no_symmetry_rule_can_turn(processed) -> None:  # type: ignore[no-untyped-def]
    _profiles, lights, _report, stage = processed
    seen = set()
    for path, *_ in lights[::6]:
        f = stage.GetPrimAtPath(path).GetAttribute("inputs:shaping:ies:file").Get().resolvedPath
        if f in seen:
            continue
        seen.add(f)
        head = Path(f).read_text(encoding="latin-1").splitlines()
        assert head[0] == "IESNA:LM-63-2002" and "TILT=NONE" in head
        t = parse_ies(f)
        assert t.horizontal[0] == 0.0 and t.horizontal[-1] == 360.0
        assert t.vertical[0] == 0.0 and t.vertical[-1] == 180.0
        assert np.all(np.isfinite(t.candela)) and np.all(t.candela >= 0)
    assert len(seen) >= 140


def test_every_light_of_every_package_emits_what_the_processed_stage_emits(
        processed, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """`usdies package` by the same evaluator: the default package and --with-profiles carry
    the renderer-facing files, and every light in them emits, towards every direction, what
    it emits in the processed stage (the default package used to empty the IES paths and
    leave inputs:intensity as it was: 0 of 132 example lights right). A --baked-only package
    keeps the baked results and authors inputs:intensity 0: no UsdLux renderer reads a
    light of it wrongly (it is off for them), and the CLI says so."""
    from usdies.cli import main

    _profiles, lights, _report, stage = processed
    out = Path(stage.GetRootLayer().realPath)
    world = directions(500, 1)
    want = {}
    for path, *_ in lights:
        prim = stage.GetPrimAtPath(path)
        if prim.GetAttribute("inputs:intensity").HasAuthoredValue():
            c = consumer(prim)
            want[path] = c.emitted(world @ c.to_local)
    assert len(want) > 800
    for contents, flag in (("renderer", []), ("profiles", ["--with-profiles"]),
                           ("baked", ["--baked-only"])):
        pkg = tmp_path / f"{contents}.usdz"
        assert main(["package", str(out), "-o", str(pkg), *flag]) == 0
        packed = Usd.Stage.Open(str(pkg))
        wrong = []
        for path, *_ in lights:
            prim = packed.GetPrimAtPath(path)
            b, b0 = usdies.usd.schema.baked(prim), usdies.usd.schema.baked(
                stage.GetPrimAtPath(path))
            assert (b.intensity, b.layout) == (b0.intensity, b0.layout), path
            if contents == "baked":
                assert prim.GetAttribute("inputs:intensity").Get() == 0.0, path
                assert not prim.GetAttribute("inputs:shaping:ies:file").Get().path
                continue
            if path not in want:   # (a one-sided mask light that emits nothing in front)
                assert not prim.GetAttribute("inputs:intensity").HasAuthoredValue()
                continue
            c = consumer(prim)
            got = c.emitted(world @ c.to_local)
            if not np.allclose(got, want[path], rtol=1e-6, atol=1e-9 * want[path].max()):
                wrong.append(path)
        assert not wrong, f"{contents}: {len(wrong)} lights emit otherwise: {wrong[:5]}"
