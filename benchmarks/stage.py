"""Benchmark: the stage processor end to end on 10,000 lights over 100 distinct profiles, an
animated case (a 1,000-frame flicker on 1,000 lights) and a variant case (a set of 1,000
variants with a light each).

Side by side in the same run with the floor: bare Sdf authoring of the same attributes (the
values precomputed) into a layer inside one Sdf.ChangeBlock, and writing it. The processor
does that too, plus opening the stage, finding the lights, reading their controls, reading and
baking every distinct profile once (into an empty texture store each run), and the interop.

The last line of output is one JSON object with the figures, including ``ratio_vs_sdf_floor``.

    .venv/bin/python benchmarks/stage.py [--lights N] [--profiles K] [--runs R] [--quick]
    .venv/bin/python benchmarks/stage.py --big 50000,100000 [--profiles 200]

Each run of the main case also validates the output (``usdies validate``: USD's validators and
usdies', the stage opened) and reruns the processor with nothing changed, side by side:
``validate_vs_process`` and ``rerun_vs_process`` are their medians over the first run's.

``--big``: for each size, a first run, a no-change rerun, a validation and one with usdies'
validators only, each in a process of its own, with the wall time and the peak resident memory
of that process; the memory per light is the peak less that of a process that only imported
usdies and pxr (``baseline``).

Animated: the same 1,000 lights processed unanimated and with ``photometric:multiplier``
keyed at every frame (10 flicker phases, so 10 distinct timelines), side by side with the
floor of authoring the samples the processor wrote with bare Sdf; ``animated_extra_vs_floor``
is (animated - unanimated) / that floor. Variants: 1,000 variants of one set, each holding a
light, against the same 1,000 lights without variants; ``variant_switches`` counts the
selections switched (one per variant, each recomposing only that prim's subtree).
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import usdies  # registers the schema before USD builds its registry
from usdies.usd import schema as S
from usdies.usd.process import process_stage


def make_profiles(folder: Path, count: int) -> list[Path]:
    """`count` distinct designed profiles: spots of many beams, a quarter of them asymmetric."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for k in range(count):
        v = np.arange(0, 90.01, 2.5)
        beam = 10 + 50 * k / count
        sigma = (beam / 2) / np.sqrt(np.log(2))
        if k % 4 == 3:
            h = np.arange(0, 360.01, 15.0)
            g, c = np.meshgrid(v, np.radians(h))
            cand = 1000 * np.exp(-((g / sigma) ** 2)) * (1 + 0.5 * np.cos(c))
        else:
            h = np.array([0.0])
            cand = 1000 * np.exp(-((v / sigma) ** 2))[None, :]
        cand[:, -1] = 0
        p = usdies.make_profile(v, h, cand, lumens_per_lamp=1000.0 + k)
        path = folder / f"p{k:03d}.ies"
        usdies.write_ies(p, path)
        out.append(path)
    return out


def make_stage(path: Path, profiles: list[Path], lights: int) -> None:
    from pxr import Sdf

    layer = Sdf.Layer.CreateNew(str(path))
    layer.defaultPrim = "World"
    layer.pseudoRoot.SetInfo("metersPerUnit", 1.0)   # (USD's validators want both)
    layer.pseudoRoot.SetInfo("upAxis", "Y")
    with Sdf.ChangeBlock():
        world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
        for i in range(lights):
            group = f"G{i // 100:03d}"
            parent = layer.GetPrimAtPath(f"/World/{group}") or Sdf.PrimSpec(
                world, group, Sdf.SpecifierDef, "Xform")
            prim = Sdf.PrimSpec(parent, f"L{i:05d}", Sdf.SpecifierDef, "SphereLight")
            prim.SetInfo("apiSchemas", Sdf.TokenListOp.Create(
                prependedItems=["PhotometricLightAPI"]))
            a = Sdf.AttributeSpec(prim, S.FILE, Sdf.ValueTypeNames.Asset)
            a.default = Sdf.AssetPath(f"./profiles/{profiles[i % len(profiles)].name}")
            if i % 3 == 0:
                m = Sdf.AttributeSpec(prim, S.MODE, Sdf.ValueTypeNames.Token,
                                      variability=Sdf.VariabilityUniform)
                m.default = "mask"
                Sdf.AttributeSpec(prim, S.DESIRED_FLUX, Sdf.ValueTypeNames.Float).default = 800.0
    layer.Save()


def sdf_floor(out_layer: Path, reference: Path) -> float:
    """Author exactly the attributes the processor wrote (read back beforehand) with bare Sdf
    into a new layer, and write it: the time, in seconds."""
    from pxr import Sdf

    src = Sdf.Layer.FindOrOpen(str(reference))
    items = []

    def collect(spec: Sdf.PrimSpec) -> None:
        attrs = [(a.name, a.typeName, a.default) for a in spec.attributes]
        api = spec.GetInfo("apiSchemas") if spec.HasInfo("apiSchemas") else None
        inst = spec.HasInfo("instanceable")
        items.append((str(spec.path), attrs, api, inst))
        for child in spec.nameChildren:
            collect(child)

    for root in src.rootPrims:
        collect(root)
    t0 = time.perf_counter()
    layer = Sdf.Layer.CreateAnonymous(".usda")
    with Sdf.ChangeBlock():
        for path, attrs, api, inst in items:
            spec = Sdf.CreatePrimInLayer(layer, path)
            if inst:
                spec.instanceable = False
            if api is not None:
                spec.SetInfo("apiSchemas", api)
            for name, type_name, default in attrs:
                Sdf.AttributeSpec(spec, name, type_name).default = default
    out_layer.write_bytes(layer.ExportToString().encode())
    return time.perf_counter() - t0


def make_animated(path: Path, profile: Path, lights: int, frames: int, phases: int,
                  animated: bool) -> None:
    from pxr import Sdf

    layer = Sdf.Layer.CreateNew(str(path))
    layer.defaultPrim = "World"
    times = np.arange(1, frames + 1, dtype=np.float64)
    curves = [0.6 + 0.4 * np.sin(times * 0.7 + k) for k in range(phases)]
    with Sdf.ChangeBlock():
        world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
        for i in range(lights):
            prim = Sdf.PrimSpec(world, f"L{i:05d}", Sdf.SpecifierDef, "SphereLight")
            prim.SetInfo("apiSchemas", Sdf.TokenListOp.Create(
                prependedItems=["PhotometricLightAPI"]))
            Sdf.AttributeSpec(prim, S.FILE, Sdf.ValueTypeNames.Asset).default = \
                Sdf.AssetPath(f"./profiles/{profile.name}")
            m = Sdf.AttributeSpec(prim, S.MULTIPLIER, Sdf.ValueTypeNames.Float)
            if animated:
                for t, v in zip(times, curves[i % phases], strict=True):
                    layer.SetTimeSample(m.path, float(t), float(v))
            else:
                m.default = 0.6
    layer.Save()


def samples_floor(out_layer: Path, reference: Path) -> float:
    """Author the time samples the processor wrote (read back beforehand) with bare Sdf into
    a new layer, and write it: the time, in seconds."""
    from pxr import Sdf

    src = Sdf.Layer.FindOrOpen(str(reference))
    items = []
    for path in src.ListAllTimeSamples() and _attribute_paths(src):
        a = src.GetAttributeAtPath(path)
        items.append((path, a.typeName, [(t, src.QueryTimeSample(path, t))
                                          for t in src.ListTimeSamplesForPath(path)]))
    t0 = time.perf_counter()
    layer = Sdf.Layer.CreateAnonymous(".usda")
    with Sdf.ChangeBlock():
        for path, type_name, samples in items:
            spec = Sdf.CreatePrimInLayer(layer, path.GetPrimPath())
            attr = Sdf.AttributeSpec(spec, path.name, type_name)
            for t, v in samples:
                layer.SetTimeSample(attr.path, t, v)
    out_layer.write_bytes(layer.ExportToString().encode())
    return time.perf_counter() - t0


def _attribute_paths(layer: object) -> list:  # type: ignore[type-arg]
    out = []
    layer.Traverse("/", lambda p: out.append(p) if p.IsPropertyPath()  # type: ignore[attr-defined]
                   and layer.GetNumTimeSamplesForPath(p) else None)  # type: ignore[attr-defined]
    return out


def animated_case(work: Path, profile: Path, lights: int, frames: int) -> dict[str, object]:
    times = {}
    for animated in (False, True):
        stage = work / f"anim{int(animated)}.usda"
        print(f"  animated={animated}: writing the stage", file=sys.stderr, flush=True)
        make_animated(stage, profile, lights, frames, 10, animated)
        print("  processing", file=sys.stderr, flush=True)
        out = work / f"anim_out{int(animated)}"
        t0 = time.perf_counter()
        report = process_stage(str(stage), str(out))
        times[animated] = time.perf_counter() - t0
        assert report.ok and report.profiles_baked <= 1
    print("  samples floor", file=sys.stderr, flush=True)
    floor = samples_floor(work / "anim_floor.usda", work / "anim_out1" / "anim1.photometric.usda")
    from pxr import Sdf

    out_layer = Sdf.Layer.FindOrOpen(str(work / "anim_out1" / "anim1.photometric.usda"))
    written = sum(out_layer.GetNumTimeSamplesForPath(p) for p in _attribute_paths(out_layer))
    return {"animated_lights": lights, "frames": frames,
            "unanimated_s": round(times[False], 3), "animated_s": round(times[True], 3),
            "samples_written": written, "samples_floor_s": round(floor, 3),
            "animated_extra_vs_floor": round((times[True] - times[False]) / floor, 3)}


def variant_case(work: Path, profile: Path, variants: int) -> dict[str, object]:
    from pxr import Sdf

    result: dict[str, object] = {"variants": variants}
    for with_variants in (False, True):
        path = work / f"var{int(with_variants)}.usda"
        layer = Sdf.Layer.CreateNew(str(path))
        world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
        lib = Sdf.PrimSpec(world, "Library", Sdf.SpecifierDef, "Xform")
        with Sdf.ChangeBlock():
            if with_variants:
                vs = Sdf.VariantSetSpec(lib, "fixture")
                lib.variantSetNameList.prependedItems.append("fixture")
                lib.variantSelections["fixture"] = "v00000"
            for k in range(variants):
                parent = Sdf.VariantSpec(vs, f"v{k:05d}").primSpec if with_variants else lib
                prim = Sdf.PrimSpec(parent, "Lamp" if with_variants else f"Lamp{k:05d}",
                                    Sdf.SpecifierDef, "SphereLight")
                prim.SetInfo("apiSchemas", Sdf.TokenListOp.Create(
                    prependedItems=["PhotometricLightAPI"]))
                Sdf.AttributeSpec(prim, S.FILE, Sdf.ValueTypeNames.Asset).default = \
                    Sdf.AssetPath(f"./profiles/{profile.name}")
                Sdf.AttributeSpec(prim, S.MULTIPLIER, Sdf.ValueTypeNames.Float).default = \
                    1.0 + k
        layer.Save()
        t0 = time.perf_counter()
        report = process_stage(str(path), str(work / f"var_out{int(with_variants)}"))
        elapsed = time.perf_counter() - t0
        assert report.ok and len(report.lights) == variants
        key = "variants_s" if with_variants else "same_lights_without_variants_s"
        result[key] = round(elapsed, 3)
        if with_variants:
            result["variant_switches"] = report.variant_switches
    result["variant_ratio"] = round(float(result["variants_s"])  # type: ignore[arg-type]
                                    / float(result["same_lights_without_variants_s"]),  # type: ignore[arg-type]
                                    3)
    return result


def validate(stage: Path, builtin: bool = True) -> list[str]:
    """What ``usdies validate`` does (``--usdies-only`` without `builtin`): open the stage,
    run USD's and usdies' validators; the errors (findings of the Error kind), as text."""
    from pxr import Usd, UsdValidation

    from usdies.usd.validators import validate_stage

    found = validate_stage(Usd.Stage.Open(str(stage)), builtin=builtin)
    return [e.GetMessage() for e in found
            if e.GetType() == UsdValidation.ValidationErrorType.Error
            and "FileExtension" not in e.GetIdentifier()]


def child(phase: str, stage: str, out: str) -> int:
    """One phase of --big in this process: prints {"s": wall time, "peak_mb": peak RSS}."""
    import resource

    t0 = time.perf_counter()
    if phase in ("process", "rerun"):
        report = process_stage(stage, out)
        if not report.ok:
            print(json.dumps(report.to_json())[:2000], file=sys.stderr)
            return 1
    elif phase in ("validate", "validate_usdies_only"):
        errors = validate(Path(out) / Path(stage).name, builtin=phase == "validate")
        if errors:
            print(errors[:5], file=sys.stderr)
            return 1
    elapsed = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024   # KiB on Linux
    print(json.dumps({"s": round(elapsed, 3), "peak_mb": round(peak, 1)}))
    return 0


def big_case(work: Path, sizes: list[int], profiles: int) -> dict[str, object]:
    import subprocess

    def phase(name: str, stage: Path, out: Path) -> dict[str, float]:
        r = subprocess.run([sys.executable, __file__, "--child", name, str(stage), str(out)],
                           capture_output=True, text=True)
        if r.returncode:
            raise SystemExit(f"{name} failed: {r.stdout[-2000:]}{r.stderr[-2000:]}")
        return json.loads(r.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]

    files = make_profiles(work / "profiles", profiles)
    base = phase("baseline", work, work)["peak_mb"]
    result: dict[str, object] = {"profiles": profiles, "baseline_peak_mb": base}
    for n in sizes:
        stage = work / f"big{n}.usda"
        print(f"  {n} lights: writing the stage", file=sys.stderr, flush=True)
        make_stage(stage, files, n)
        out = work / f"big_out{n}"
        row: dict[str, float] = {}
        for name in ("process", "rerun", "validate", "validate_usdies_only"):
            print(f"  {n} lights: {name}", file=sys.stderr, flush=True)
            got = phase(name, stage, out)
            row[f"{name}_s"] = got["s"]
            row[f"{name}_peak_mb"] = got["peak_mb"]
            row[f"{name}_kb_per_light"] = round((got["peak_mb"] - base) * 1024 / n, 2)
            row[f"{name}_us_per_light"] = round(got["s"] / n * 1e6, 1)
        row["rerun_vs_process"] = round(row["rerun_s"] / row["process_s"], 3)
        row["validate_vs_process"] = round(row["validate_s"] / row["process_s"], 3)
        row["validate_usdies_only_vs_process"] = round(
            row["validate_usdies_only_s"] / row["process_s"], 3)
        result[str(n)] = row
        print(f"{n} lights: process {row['process_s']} s ({row['process_peak_mb']} MB), "
              f"rerun {row['rerun_s']} s, validate {row['validate_s']} s "
              f"({row['validate_peak_mb']} MB)")
        shutil.rmtree(out)
        stage.unlink()
    return result


def main(argv: list[str] | None = None) -> int:
    if argv is None and sys.argv[1:2] == ["--child"]:
        return child(*sys.argv[2:5])
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--lights", type=int, default=10_000)
    ap.add_argument("--profiles", type=int, default=100)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="smaller animated and variant cases")
    ap.add_argument("--big", help="comma-separated light counts: time and memory of a first "
                                  "run, a rerun and a validation each (e.g. 50000,100000)")
    args = ap.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="usdies-stage-bench-"))
    try:
        if args.big:
            big = big_case(work, [int(x) for x in args.big.split(",")],
                           200 if args.profiles == 100 else args.profiles)
            print(json.dumps({"benchmark": "stage-big", **big}))
            return 0
        profiles = make_profiles(work / "profiles", args.profiles)
        stage = work / "city.usda"
        make_stage(stage, profiles, args.lights)
        ours, floor, baked, reruns, validations = [], [], [], [], []
        for run in range(args.runs):
            out = work / f"out{run}"
            t0 = time.perf_counter()
            report = process_stage(str(stage), str(out))
            ours.append(time.perf_counter() - t0)
            if not report.ok:
                print(json.dumps(report.to_json())[:2000], file=sys.stderr)
                return 1
            baked.append(report.profiles_baked)
            floor.append(sdf_floor(work / f"floor{run}.usda", out / "city.photometric.usda"))
            t0 = time.perf_counter()
            assert process_stage(str(stage), str(out)).ok
            reruns.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            errors = validate(out / "city.usda")
            validations.append(time.perf_counter() - t0)
            if errors:
                print(errors[:5], file=sys.stderr)
                return 1
            shutil.rmtree(out)
        ratios = [a / b for a, b in zip(ours, floor, strict=True)]
        result = {
            "benchmark": "stage",
            "lights": args.lights,
            "distinct_profiles": args.profiles,
            "profiles_baked_per_run": baked,
            "each_profile_baked_once": all(b == args.profiles for b in baked),
            "process_s_median": round(statistics.median(ours), 3),
            "sdf_floor_s_median": round(statistics.median(floor), 3),
            "ratio_vs_sdf_floor": round(statistics.median(ratios), 3),
            "rerun_s_median": round(statistics.median(reruns), 3),
            "validate_s_median": round(statistics.median(validations), 3),
            "rerun_vs_process": round(statistics.median(
                [a / b for a, b in zip(reruns, ours, strict=True)]), 3),
            "validate_vs_process": round(statistics.median(
                [a / b for a, b in zip(validations, ours, strict=True)]), 3),
            "runs": args.runs,
        }
        n = 200 if args.quick else 1000
        result.update(animated_case(work, profiles[0], n, n))
        result.update(variant_case(work, profiles[0], n))
        print(f"{args.lights} lights, {args.profiles} profiles: process "
              f"{result['process_s_median']} s, Sdf floor {result['sdf_floor_s_median']} s, "
              f"no-change rerun {result['rerun_s_median']} s, validate "
              f"{result['validate_s_median']} s")
        print(f"animated {n} lights x {n} frames: {result['animated_s']} s against "
              f"{result['unanimated_s']} s unanimated; samples floor {result['samples_floor_s']} s")
        print(f"{n} variants: {result['variants_s']} s against "
              f"{result['same_lights_without_variants_s']} s for the same lights unvaried")
        print(json.dumps(result))
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
