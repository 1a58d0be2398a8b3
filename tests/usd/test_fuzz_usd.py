"""Fuzzing the USD side: stages with bad values on every attribute usdies reads keep the
processor's promises (benchmarks/fuzz_usd.py is the engine and its long run, 10,000 stages).

A stage holds one or two clean photometric lights and one to a few bad ones (every light type,
every attribute the processor and adopt read, every Sdf value type, extreme and non-finite
values, defaults and time samples of another type); its invariants (fuzz_usd.INVARIANTS):
process_stage (and adopt_stage, and the processing of the adopted stage) never raises; no
stage-level error unless the stage's metadata causes it, none saying internal error; no light's
message says internal error; each clean light is processed exactly as in the same stage without
the bad lights; nothing non-finite in any output layer; the report is strict JSON; a bad light
is an error naming one of its attributes, or is baked with finite values.

Here: a bounded run, hypothesis-driven and derandomized so that CI sees the same stages every
time (failures are collected over every example and reported together, one line per class with
its smallest example: a seed shrinks to nothing useful), the long run's first stages, and one
regression case per class of failure the fuzz found.
"""

from __future__ import annotations

import itertools
import json
import math
import random
from pathlib import Path
from typing import Any

import fuzz_usd
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

_names = itertools.count()


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> str:
    """A folder with profiles/spot.ies, shared by the module's stages."""
    path = str(tmp_path_factory.mktemp("fuzz_usd"))
    fuzz_usd.setup_folder(path)
    return path


@pytest.fixture(scope="module")
def reference() -> fuzz_usd.Reference:
    return fuzz_usd.Reference()


def run(case: dict[str, Any], folder: str, reference: fuzz_usd.Reference,
        manifest: bool = True) -> list[fuzz_usd.Failure]:
    # (a new name for every stage: USD would reopen a layer still held by a traceback)
    return fuzz_usd.check_case(case, folder, reference, name=f"t{next(_names)}",
                               manifest=manifest)


def summary(found: list[tuple[Any, dict[str, Any], fuzz_usd.Failure]]) -> str:
    """One line per failure class: its count, its first case and what broke."""
    classes: dict[str, list[tuple[Any, dict[str, Any], fuzz_usd.Failure]]] = {}
    for item in found:
        classes.setdefault(fuzz_usd.signature(item[2]), []).append(item)
    lines = [f"{len(found)} failures in {len({id(c) for _s, c, _f in found})} stages, "
             f"{len(classes)} classes:"]
    for sig, items in sorted(classes.items(), key=lambda kv: -len(kv[1])):
        seed, case, f = items[0]
        lines.append(f"- {len(items)} x {sig}\n    stage {seed}: "
                     f"{fuzz_usd.describe_case(case)[:400]}\n    {f['detail'][:300]}")
    return "\n".join(lines)


# -- the bounded runs ----------------------------------------------------------------------------
def test_fuzzed_stages_keep_the_processors_promises(folder: str,
                                                    reference: fuzz_usd.Reference) -> None:
    """48 generated stages (one in four also processed for cycles and read by the Blender
    manifest); every invariant holds for each."""
    found: list[tuple[Any, dict[str, Any], fuzz_usd.Failure]] = []

    @settings(max_examples=48, deadline=None, derandomize=True, database=None,
              phases=[Phase.explicit, Phase.generate],
              suppress_health_check=[HealthCheck.too_slow])
    @given(seed=st.integers(0, 2**32 - 1))
    def one(seed: int) -> None:
        case = fuzz_usd.make_case(random.Random(seed))
        found.extend((seed, case, f) for f in run(case, folder, reference,
                                                  manifest=seed % 4 == 0))

    one()
    assert not found, summary(found)


def test_the_long_runs_first_stages_pass_too(folder: str,
                                             reference: fuzz_usd.Reference) -> None:
    """The first 24 stages of benchmarks/fuzz_usd.py (seed 0), as the long run makes them."""
    found = [(i, case, f) for i in range(24)
             for case in [fuzz_usd.case_for(0, i)]
             for f in run(case, folder, reference, manifest=i % fuzz_usd.MANIFEST_EVERY == 0)]
    assert not found, summary(found)


# -- regression cases: one per class of failure the fuzz found -----------------------------------
def light(name: str, type_name: str, value: Any = None, *, kind: str = "api",
          light_type: str = "SphereLight", samples: list[Any] | None = None,
          value_type: str | None = None, more: list[dict[str, Any]] | None = None,
          meta: dict[str, Any] | None = None, clean: tuple[str, ...] = ("SphereLight",),
          parent: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    """A stage with clean lights and one bad light: attribute `name` declared `type_name`
    with a default `value` (of `value_type`, by default the declared type) and `samples`
    [(time, type, value)]."""
    a: dict[str, Any] = {"name": name, "type": type_name, "uniform": False}
    if value is not None:
        a["default"] = [value_type or type_name, value]
    if samples:
        a["samples"] = [list(s) for s in samples]
    bad: dict[str, Any] = {"kind": kind, "type": light_type, "attrs": [a, *(more or [])]}
    if parent:
        bad["parent"] = parent
    return {"format": "usdc", "meta": meta or {}, "clean": list(clean), "bad": [bad]}


def attr(name: str, type_name: str, value: Any) -> dict[str, Any]:
    return {"name": name, "type": type_name, "uniform": False, "default": [type_name, value]}


REGRESSIONS = {
    # process: a value of the wrong type or out of range, read where a colour or a number is
    # expected, ended the whole stage with a raw exception
    "exposure 2000 (2.0 ** 2000 overflows)": light("inputs:exposure", "Float", 2000.0),
    "exposure 1024 on a disk light": light("inputs:exposure", "Float", 1024.0,
                                           light_type="DiskLight"),
    "exposure 65504 (half max)": light("inputs:exposure", "Half", 65504.0),
    "float inputs:color = 1": light("inputs:color", "Float", 1.0),
    "int inputs:color = 1": light("inputs:color", "Int", 1),
    "int64 inputs:color = 2**63 - 1": light("inputs:color", "Int64", 2**63 - 1),
    "bool inputs:color = true": light("inputs:color", "Bool", True),
    "asset inputs:color": light("inputs:color", "Asset", "./profiles/spot.ies"),
    "color3f inputs:color with a string time sample": light(
        "inputs:color", "Color3f", [1.0, 1.0, 1.0], samples=[(1.0, "String", "red")]),
    "float exposure with a string time sample": light(
        "inputs:exposure", "Float", 0.0, samples=[(1.0, "String", "hello")]),
    "multiplier animated to 1e38 (the result overflows a float)": light(
        "photometric:multiplier", "Float", None,
        samples=[(0.0, "Float", 1e38), (24.0, "Float", 2000.0)], light_type="DiskLight"),
    "half multiplier 70000 (inf once stored)": light("photometric:multiplier", "Half", 70000.0),
    "colour temperature nan": light("inputs:colorTemperature", "Float", math.nan,
                                    more=[attr("inputs:enableColorTemperature", "Bool", True)]),
    "bake layout 'nan' (the message must name photometric:bake:layout)": light(
        "photometric:bake:layout", "Token", "nan"),
    "bake tolerance -1": light("photometric:bake:tolerance", "Float", -1.0),
    "mode as a float": light("photometric:mode", "Float", 1.0),
    "photometric:file as a string": light("photometric:file", "String", "./profiles/spot.ies"),
    "photometric:file is a folder": light("photometric:file", "Asset", "./profiles"),
    # stage metadata: copied into the output root layer as it is
    "metersPerUnit = 0": light("photometric:multiplier", "Float", 2.0,
                               meta={"metersPerUnit": 0.0}),
    "metersPerUnit = nan": light("photometric:multiplier", "Float", 2.0,
                                 meta={"metersPerUnit": math.nan}),
    "metersPerUnit = inf, for cycles (the manifest)": light(
        "photometric:multiplier", "Float", 2.0, meta={"metersPerUnit": math.inf}),
    # adopt: every read of a UsdLux input assumed its schema's type
    "adopt: string inputs:intensity": light("inputs:intensity", "String", "bright",
                                            kind="adopt"),
    "adopt: double4 intensity (the old name)": light("intensity", "Double4", [2.0, 2.0, 2.0, 2.0],
                                                     kind="adopt"),
    "adopt: int3[] inputs:exposure": light("inputs:exposure", "Int3Array", [], kind="adopt"),
    "adopt: exposure 200 (the multiplier overflows a float)": light(
        "exposure", "Float", 200.0, kind="adopt"),
    "adopt: inputs:exposure 2000": light("inputs:exposure", "Float", 2000.0, kind="adopt"),
    "adopt: empty color3f[] color": light("color", "Color3fArray", [], kind="adopt",
                                          light_type="RectLight"),
    "adopt: int2[] color": light("color", "Int2Array", [[2, 2]], kind="adopt"),
    "adopt: quatf colour temperature switch": light(
        "inputs:enableColorTemperature", "Quatf", [90.0, 90.0, 90.0, 90.0], kind="adopt",
        light_type="DiskLight"),
    "adopt: int4[] inputs:radius": light("inputs:radius", "Int4Array", [[0, 0, 0, 0]],
                                         kind="adopt"),
    "adopt: quatd inputs:width": light("inputs:width", "Quatd", [1.0, 0.0, 0.0, 0.0],
                                       kind="adopt", light_type="RectLight"),
    "adopt: radius 1e308 (the area overflows)": light("inputs:radius", "Float", 1e308,
                                                      kind="adopt", light_type="DiskLight"),
    "adopt: color3f[] angle scale": light("inputs:shaping:ies:angleScale", "Color3fArray",
                                          [[1.0, 1.0, 1.0]], kind="adopt"),
    "adopt: asset cone angle": light("inputs:shaping:cone:angle", "Asset", "/nonexistent/lamp.ies",
                                     kind="adopt", light_type="DiskLight"),
    "adopt: string angle scale": light("inputs:shaping:ies:angleScale", "String",
                                       "lin_ap1_scene", kind="adopt", light_type="DiskLight"),
    "adopt: a string[] exposure time sample": light(
        "inputs:exposure", "StringArray", None, samples=[(1e6, "StringArray", [])],
        kind="adopt"),
    "adopt: float3[] cone angle": light("inputs:shaping:cone:angle", "Float3Array",
                                        [[1.0, 1.0, 1.0]], kind="adopt"),
    "adopt: quath xformOp:scale": light("xformOp:scale", "Quath", [1.0, 2.0, 2.0, 2.0],
                                        kind="adopt", light_type="RectLight"),
    "adopt: xformOp:scale inf": light("xformOp:scale", "Float3", [math.inf] * 3, kind="adopt",
                                      light_type="RectLight"),
    "adopt: a parent scaled by nan": light(
        "inputs:intensity", "Float", 1.0, kind="adopt", light_type="DiskLight",
        parent=[attr("xformOp:scale", "Double3", [math.nan] * 3)]),
    "adopt: an empty token in xformOpOrder (USD's raw verification error)": light(
        "xformOpOrder", "TokenArray", [""], kind="adopt"),
    "adopt: negative inputs:intensity (the message must name it)": light(
        "inputs:intensity", "Float", -1.0, kind="adopt"),
    "adopt: intensity 3.4e38 at 2 stops (the product overflows a float; name the inputs)":
        light("inputs:intensity", "Float", 3.4e38, kind="adopt", light_type="DiskLight",
              more=[attr("inputs:exposure", "Float", 2.0)]),
    "adopt: a radius sampled at 3.4e38 (the area overflows; name inputs:radius)": light(
        "inputs:radius", "Float", None, kind="adopt", light_type="DiskLight",
        samples=[(1.0, "Float", 3.4e38)]),
    "adopt: vector3d[] inputs:shaping:ies:file": light(
        "inputs:shaping:ies:file", "Vector3dArray", [], kind="file-only"),
    "adopt: string inputs:shaping:ies:file": light(
        "inputs:shaping:ies:file", "String", "./profiles/spot.ies", kind="adopt"),
    "adopt: an IES file that is a folder": light("inputs:shaping:ies:file", "Asset",
                                                 "./profiles", kind="adopt",
                                                 light_type="DiskLight"),
    # the Blender manifest of a stage processed for cycles
    "manifest: float2 inputs:width on a disk light": light(
        "inputs:width", "Float2", [2000.0, 2000.0], light_type="DiskLight"),
    "manifest: texCoord2f inputs:radius": light("inputs:radius", "TexCoord2f", [3.4e38, 0.0],
                                                light_type="DiskLight"),
    "manifest: token[] inputs:width on a disk light": light(
        "inputs:width", "TokenArray", ["1d"], light_type="DiskLight"),
    "manifest: half4[] inputs:height on a sphere light": light(
        "inputs:height", "Half4Array", [], light_type="SphereLight"),
    "manifest: matrix3d[] xformOp:scale": light(
        "xformOp:scale", "Matrix3dArray", [[1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]],
        light_type="RectLight"),
}
"""Each is the smallest form of a class of failure the fuzz found (one attribute of one
light), named by what it authors."""


@pytest.mark.parametrize("name", list(REGRESSIONS))
def test_regression(name: str, folder: str, reference: fuzz_usd.Reference) -> None:
    case = REGRESSIONS[name]
    # (processed for cycles and read by the Blender manifest where that is the point)
    found = run(case, folder, reference,
                manifest=name.startswith("manifest") or "metersPerUnit" in name)
    assert not found, summary([("regression", case, f) for f in found])


# -- the engine ----------------------------------------------------------------------------------
def test_cases_are_a_pure_function_of_seed_and_index() -> None:
    assert fuzz_usd.case_for(3, 17) == fuzz_usd.case_for(3, 17)
    assert fuzz_usd.case_for(3, 17) != fuzz_usd.case_for(3, 18)
    case = fuzz_usd.case_for(0, 5)
    text = json.dumps(fuzz_usd.enc(case), allow_nan=False)   # (failures files are strict JSON)
    assert json.dumps(fuzz_usd.enc(fuzz_usd.dec(json.loads(text))), allow_nan=False) == text


def test_every_type_builds_and_reads_back(tmp_path: Path) -> None:
    """Each Sdf type of fuzz_usd.TYPES, with each kind of extreme value, is authored as a
    default and as a time sample of another declared type, and a crate file holds it."""
    from pxr import Sdf, Usd

    import usdies  # noqa: F401

    rng = random.Random(0)
    fuzz_usd.setup_folder(str(tmp_path))
    for t in fuzz_usd.TYPES:
        a = {"name": "inputs:exposure", "type": "Float", "uniform": False,
             "default": [t, fuzz_usd.random_raw(t, rng)],
             "samples": [[1.0, t, fuzz_usd.random_raw(t, rng)]]}
        case = {"format": "usdc", "meta": {}, "clean": ["SphereLight"],
                "bad": [{"kind": "api", "type": "DiskLight", "attrs": [a]}]}
        path = fuzz_usd.build_stage(case, str(tmp_path), f"t_{t}")
        layer = Sdf.Layer.FindOrOpen(path)
        spec = layer.GetAttributeAtPath("/World/B0.inputs:exposure")
        assert str(spec.typeName) == "float", t
        stage = Usd.Stage.Open(layer)
        value = stage.GetPrimAtPath("/World/B0").GetAttribute("inputs:exposure").Get(1.0)
        want = getattr(Sdf.ValueTypeNames, t).type.pythonClass
        assert want is None or isinstance(value, want), (t, value)


def test_nonfinite_finds_nan_in_every_shape() -> None:
    from pxr import Gf, Vt

    nan = math.nan
    for v in (nan, math.inf, Gf.Vec3f(0, nan, 0), Gf.Matrix4d(nan), Gf.Quatf(nan, 0, 0, 0),
              Gf.Quath(1, Gf.Vec3h(0, math.inf, 0)), Vt.FloatArray([1, nan]),
              Vt.Vec3fArray([Gf.Vec3f(1, 1, nan)]), {"a": [nan]}):
        assert fuzz_usd.nonfinite(v), v
    for v in (0.0, -0.0, 1e-320, 3.4e38, Gf.Vec3f(1, 2, 3), Gf.Matrix4d(1), "nan", True,
              Vt.FloatArray()):
        assert not fuzz_usd.nonfinite(v), v


def test_the_invariants_see_a_clean_light_processed_otherwise(folder: str) -> None:
    """The clean lights' reference is what a changed result is measured against."""
    ref = fuzz_usd.Reference()
    case = light("photometric:multiplier", "Float", 2.0)
    assert run(case, folder, ref, manifest=False) == []
    for entry in ref.cache.values():
        for p, (status, intensity, texture, authored) in list(entry["lights"].items()):
            entry["lights"][p] = (status, intensity * 2, texture, authored)
    found = run(case, folder, ref, manifest=False)
    assert [f["invariant"] for f in found] == ["clean-changed"], found


def test_the_invariants_see_an_exception(folder: str, monkeypatch: pytest.MonkeyPatch) -> None:
    import usdies.usd.process

    def broken(*_args: Any, **_kw: Any) -> None:
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(usdies.usd.process, "process_stage", broken)
    found = run(light("photometric:multiplier", "Float", 2.0), folder, fuzz_usd.Reference(),
                manifest=False)
    assert [(f["invariant"], f["exception"]) for f in found] == [("raises", "ZeroDivisionError")]


def test_the_long_run_prints_its_figures_and_writes_its_failures(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    failures = tmp_path / "failures.jsonl"
    status = fuzz_usd.main(["--stages", "6", "--jobs", "1", "--failures", str(failures),
                            "--verbose"])
    figures = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert figures["stages"] == 6 and figures["lights"] > 6
    assert status == (1 if figures["failing_stages"] else 0)
    rows = [json.loads(line) for line in failures.read_text().splitlines()]
    assert len(rows) == figures["failures"]
    assert all(row["invariant"] in fuzz_usd.INVARIANTS for row in rows)
    for c in figures["classes"].values():   # each class's smallest case, and how to rerun it
        assert c["repro"].startswith("--repro ")


def test_a_stage_whose_worker_dies_is_counted_and_the_run_goes_on(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A segmentation fault in USD kills the worker process: that stage is a crash, the
    others are all checked (the workers are forked, so they see this patch)."""
    import faulthandler
    import os
    import signal

    def check(case: dict[str, Any], folder: str, ref: fuzz_usd.Reference, *, name: str = "s",
              **_kw: Any) -> list[fuzz_usd.Failure]:
        if name == "s3":
            faulthandler.disable()   # (pytest's: it would print the dead worker's stack)
            os.kill(os.getpid(), signal.SIGSEGV)
        return []

    monkeypatch.setattr(fuzz_usd, "check_case", check)
    failures = tmp_path / "failures.jsonl"
    status = fuzz_usd.main(["--stages", "10", "--jobs", "2", "--failures", str(failures)])
    figures = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert status == 1
    assert figures["stages"] == 10 and figures["failing_stages"] == 1
    assert figures["by_invariant"] == {"crashes": 1}
    assert [json.loads(line)["index"] for line in failures.read_text().splitlines()] == [3]
