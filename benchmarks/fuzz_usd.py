"""Fuzz the USD side: stages with bad values on every attribute the processor reads.

The readers' fuzz (benchmarks/fuzz.py) mutates profiles; this one mutates stages. Each stage
(:func:`make_case`, a pure function of the seed and the stage's index) holds one or two CLEAN
photometric lights (``profiles/spot.ies``, a good profile, and nothing else authored) and one
to a few BAD ones, lights of every type (sphere, disk, rect, cylinder, distant, dome, portal,
a typeless prim, a typeless prim with LightAPI, an Xform) whose attributes are authored with:

* every attribute usdies reads (:data:`ATTRIBUTES`: the photometric controls, the UsdLux
  inputs, sizes, the shaping inputs, xformOp:scale and xformOpOrder on the light or on a
  parent, ``colorSpace:name`` with ColorSpaceAPI, and the unprefixed names adopt reads);
* every Sdf value type (:data:`TYPES`: scalars, vectors, colours, matrices, quaternions and
  arrays of them), declared as such or as the schema's type with a value of another type
  (a default set with ``SetInfo``, time samples authored under another type name: a crate
  file holds them, as a broken exporter writes them);
* extreme values (:data:`FLOATS`: 0, -0, 1, -1, a subnormal, the half, float and double
  limits, inf, -inf, nan; :data:`INTS`: the integer limits; empty strings and arrays,
  tokens that are almost right, assets that do not resolve or are a folder);
* defaults only, time samples only, or both; uniform or varying; a ``colorSpace`` on
  inputs:color; and stage metadata (``metersPerUnit`` 0, negative, non-finite, subnormal;
  ``upAxis`` X or empty or garbage).

Some bad lights carry PhotometricLightAPI (``usdies process``), some only photometric:file,
some only ``inputs:shaping:ies:file`` (``usdies adopt``, whose output is then processed too);
one stage in :data:`MANIFEST_EVERY` is also processed for the cycles target and given to
:func:`usdies.adapters.blender.blender_manifest`. :func:`check_case` builds the stage
and holds the results to the invariants (:data:`INVARIANTS`); a failing case is reduced
to its smallest failing form (:func:`minimise`) for its report.

    .venv/bin/python benchmarks/fuzz_usd.py [--stages 10000] [--seed 0] [--jobs 2]
        [--failures /tmp/usdies-fuzz-usd-failures.jsonl]
    .venv/bin/python benchmarks/fuzz_usd.py --repro FAILURES.jsonl[:N] [--keep DIR]

The last line of stdout is one JSON object: stages, lights (clean, bad), failing stages,
failures by invariant and by exception class, distinct failure classes, seconds. Every
failure goes to ``--failures`` (one JSON line each: the invariant, the exception, the
attribute, its type and value, the whole case and, for the first ones of each class, the
minimal case): ``--repro`` rebuilds one and runs it again. tests/usd/test_fuzz_usd.py runs a
bounded run of the same engine. The exit status is 1 when any stage failed.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import multiprocessing
import os
import random
import re
import shutil
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, ClassVar

ROOT = Path(__file__).resolve().parent.parent
PROFILE = ROOT / "stages" / "profiles" / "gallery_spot_15.ies"
"""The clean lights' profile, copied beside the stages as ``profiles/spot.ies``."""

MANIFEST_EVERY = 8
"""One stage in this many is also processed for cycles and read by blender_manifest."""

# -- what is generated -----------------------------------------------------------------------
ATTRIBUTES: dict[str, str] = {
    "photometric:file": "Asset", "photometric:mode": "Token",
    "photometric:desiredFlux": "Float", "photometric:multiplier": "Float",
    "photometric:tilt": "Float", "photometric:bake:layout": "Token",
    "photometric:bake:tolerance": "Float",
    "inputs:intensity": "Float", "inputs:exposure": "Float", "inputs:color": "Color3f",
    "inputs:enableColorTemperature": "Bool", "inputs:colorTemperature": "Float",
    "inputs:shaping:cone:angle": "Float", "inputs:shaping:cone:softness": "Float",
    "inputs:shaping:focus": "Float", "inputs:shaping:ies:angleScale": "Float",
    "inputs:shaping:ies:file": "Asset", "inputs:shaping:ies:normalize": "Bool",
    "inputs:normalize": "Bool", "inputs:radius": "Float", "inputs:width": "Float",
    "inputs:height": "Float", "inputs:length": "Float", "treatAsPoint": "Bool",
    "xformOp:scale": "Float3", "xformOpOrder": "TokenArray", "colorSpace:name": "Token",
    # the older, unprefixed names adopt also reads
    "intensity": "Float", "exposure": "Float", "color": "Color3f", "radius": "Float",
    "width": "Float", "normalize": "Bool",
}
"""Every attribute usdies reads from a light (usdies/usd/controls.py, schema.py, adopt.py,
adapters/blender/manifest.py), with the type its schema declares."""

UNIFORM = {"photometric:mode", "photometric:bake:layout", "xformOpOrder", "colorSpace:name"}
"""Attributes the schemas declare uniform."""

CONTROLS = ("photometric:mode", "photometric:desiredFlux", "photometric:multiplier",
            "photometric:tilt", "photometric:bake:layout", "photometric:bake:tolerance",
            "inputs:exposure", "inputs:color", "inputs:enableColorTemperature",
            "inputs:colorTemperature")
"""The attributes the processor's results depend on (drawn more often)."""

ADOPT_READS = ("inputs:intensity", "inputs:exposure", "inputs:color",
               "inputs:enableColorTemperature", "inputs:colorTemperature", "inputs:normalize",
               "inputs:radius", "inputs:width", "inputs:height", "inputs:shaping:ies:normalize",
               "inputs:shaping:ies:angleScale", "inputs:shaping:cone:angle",
               "inputs:shaping:ies:file", "xformOp:scale", "xformOpOrder", "colorSpace:name",
               "intensity", "exposure", "color", "radius", "width", "normalize")
"""What adopt reads of a light."""

SCALAR_TYPES = ("Bool", "Int", "Int64", "UInt", "UInt64", "UChar", "Half", "Float", "Double",
                "TimeCode", "String", "Token", "Asset")
VECTOR_TYPES = ("Float2", "Float3", "Float4", "Double2", "Double3", "Double4", "Half2",
                "Half3", "Half4", "Int2", "Int3", "Int4", "Color3f", "Color3d", "Color3h",
                "Color4f", "Point3f", "Normal3f", "Vector3d", "TexCoord2f")
OTHER_TYPES = ("Matrix2d", "Matrix3d", "Matrix4d", "Quatf", "Quatd", "Quath")
TYPES = (*SCALAR_TYPES, *VECTOR_TYPES, *OTHER_TYPES,
         *(t + "Array" for t in (*SCALAR_TYPES, *VECTOR_TYPES, *OTHER_TYPES)
           if t != "TimeCode"))
"""Every Sdf value type generated, by its Sdf.ValueTypeNames name."""

FLOATS = (0.0, -0.0, 1.0, -1.0, 1e-320, 65504.0, 70000.0, 1e38, 3.4e38, 1e308, math.inf,
          -math.inf, math.nan, 0.5, 2.0, 90.0, 180.0, 200.0, 2000.0, -2000.0, 6500.0, 1e-6,
          -1e-300, 127.0, 1024.0)
"""Floats: the extremes (subnormal, the half, float and double limits, non-finite) and a
few values that are in range for one control and out of it for another."""
INTS = (0, 1, -1, 2, 255, 2000, 2**31 - 1, -2**31, 2**32 - 1, 2**63 - 1, -2**63, 2**64 - 1)
"""Integers, clipped to each type's range."""
_RANGES = {"Int": (-2**31, 2**31 - 1), "Int64": (-2**63, 2**63 - 1), "UInt": (0, 2**32 - 1),
           "UInt64": (0, 2**64 - 1), "UChar": (0, 255)}
STRINGS = ("", "profile", "mask", "auto", "1d", "2d", "Profile", " mask", "nan", "inf", "1",
           "0.5", "x" * 300, "a\nb", "\u00e9t\u00e9", "lin_ap1_scene", "./profiles/spot.ies")
ASSETS = ("", "./profiles/spot.ies", "profiles/spot.ies", "./profiles/missing.ies",
          "./profiles", "/nonexistent/lamp.ies", "./profiles/spot.ies[x]")
COLOR_SPACES = ("lin_rec709_scene", "lin_ap1_scene", "srgb_rec709_scene", "raw", "data",
                "identity", "bogus_space", "")
TIMES = (0.0, 1.0, 2.0, 24.0, -1.0, 1.5, 1e6, 0.0, 1.0, 24.0, 5e-324, 1e300, math.inf,
         -math.inf)
"""Time codes of samples: Sdf takes infinite ones (and nan ones, but USD 26.11's crate
writer then crashes with a segmentation fault, so no stage can carry them)."""
LIGHT_TYPES = ("SphereLight", "DiskLight", "RectLight", "CylinderLight", "DistantLight",
               "DomeLight", "PortalLight", "", "LightAPI", "Xform")
"""Bad lights' prim types: "" a typeless prim, "LightAPI" a typeless prim with LightAPI."""
CLEAN_TYPES = ("SphereLight", "DiskLight", "RectLight", "CylinderLight")
PROFILE_TYPES = CLEAN_TYPES
ADOPT_TYPES = ("SphereLight", "DiskLight", "RectLight")
"""Types adopt carries an intensity over for."""
"""Types a photometric profile applies to (the others' errors need not name an attribute)."""
METERS = (0.0, -0.0, -1.0, 1e-320, 1e308, math.inf, -math.inf, math.nan, 5)
UP_AXES = ("X", "", "y", "banana")

INVARIANTS = {
    "raises": "process_stage (or adopt_stage) raised",
    "stage-internal-error": "a stage-level error says internal error",
    "stage-error": "a stage-level error that the stage's metadata does not cause",
    "light-internal-error": "a light's message says internal error (or is USD's raw error)",
    "clean-changed": "a clean light is not processed as in the stage without the bad lights",
    "light-missing": "a photometric light is missing from the report (or listed twice)",
    "nonfinite-authored": "an output layer holds a nan or inf (default or time sample)",
    "nonfinite-metadata": "an output layer's metadata holds a nan or inf",
    "report-not-strict-json": "json.dumps(report.to_json(), allow_nan=False) fails",
    "unnamed-error": "a bad light's error does not name any attribute it was given",
    "baked-nonfinite": "a bad light is baked with a non-finite intensity",
    "adopted-nonfinite": "adopt chose a non-finite or negative multiplier",
    "manifest-raises": "blender_manifest raised something else than UsdiesError",
    "manifest-not-strict-json": "the blender manifest is not strict JSON",
    "crashes": "the process checking the stage died (a segmentation fault in USD...)",
}
"""What every stage is held to (the name of each broken invariant is what is counted)."""


# -- values ----------------------------------------------------------------------------------
def _scalar_raw(kind: str, rng: random.Random) -> Any:
    if kind == "Bool":
        return rng.random() < 0.5
    if kind in _RANGES:
        lo, hi = _RANGES[kind]
        return rng.choice([i for i in INTS if lo <= i <= hi])
    if kind in ("Half", "Float", "Double", "TimeCode"):
        return rng.choice(FLOATS)
    if kind == "Asset":
        return rng.choice(ASSETS)
    return rng.choice(STRINGS)


def _components(base: str) -> tuple[str, int]:
    """(scalar kind, count) of a vector, matrix or quaternion type."""
    if base.startswith("Matrix"):
        n = int(base[6])
        return "Double", n * n
    if base.startswith("Quat"):
        return {"f": "Float", "d": "Double", "h": "Half"}[base[-1]], 4
    n = int(next(c for c in base if c.isdigit()))
    for prefix in ("Float", "Double", "Half", "Int"):
        if base.startswith(prefix):
            return prefix, n
    return {"f": "Float", "d": "Double", "h": "Half"}[base[-1]], n   # Color3f, Point3f...


def _element_raw(base: str, rng: random.Random) -> Any:
    if base in SCALAR_TYPES:
        return _scalar_raw(base, rng)
    kind, n = _components(base)
    if kind == "Int":
        pool = [i for i in INTS if -2**31 <= i < 2**31]
        if rng.random() < 0.5:
            return [rng.choice(pool)] * n
        return [rng.choice(pool) for _ in range(n)]
    if base.startswith("Matrix") and rng.random() < 0.6:   # a scaled identity
        v, k = rng.choice(FLOATS), int(base[6])
        return [v if i % (k + 1) == 0 else 0.0 for i in range(n)]
    if rng.random() < 0.5:
        return [rng.choice(FLOATS)] * n
    return [rng.choice((*FLOATS, 1.0, 1.0, 0.5)) for _ in range(n)]


def random_raw(type_name: str, rng: random.Random) -> Any:
    """A value for an Sdf type, as plain data (lists for vectors, matrices (flat, row by row),
    quaternions (real first) and arrays): :func:`to_value` makes the Sdf value of it."""
    if type_name.endswith("Array"):
        base = type_name[:-5]
        return [_element_raw(base, rng) for _ in range(rng.choice((0, 1, 1, 3)))]
    return _element_raw(type_name, rng)


def to_value(type_name: str, raw: Any) -> Any:
    """The Python value of `raw` that Sdf stores as `type_name` exactly."""
    from pxr import Gf, Sdf

    vtn = getattr(Sdf.ValueTypeNames, type_name)
    if type_name.endswith("Array"):
        base = type_name[:-5]
        return vtn.type.pythonClass([to_value(base, r) for r in raw])
    if type_name == "Bool":
        return bool(raw)
    if type_name in _RANGES:
        return int(raw)
    if type_name in ("Half", "Float", "Double"):
        return float(raw)
    if type_name == "TimeCode":
        return Sdf.TimeCode(float(raw))
    if type_name == "Asset":
        return Sdf.AssetPath(str(raw))
    if type_name in ("String", "Token"):
        return str(raw)
    cls = vtn.type.pythonClass
    kind, _n = _components(type_name)
    comps = [int(c) for c in raw] if kind == "Int" else [float(c) for c in raw]
    if type_name.startswith("Quat"):
        im = {"Quatf": Gf.Vec3f, "Quatd": Gf.Vec3d, "Quath": Gf.Vec3h}[type_name]
        return cls(comps[0], im(*comps[1:]))
    return cls(*comps)


def enc(v: Any) -> Any:
    """Plain data as strict JSON (a non-finite float as {"float": "nan"})."""
    if isinstance(v, float) and not math.isfinite(v):
        return {"float": repr(v)}
    if isinstance(v, (list, tuple)):
        return [enc(x) for x in v]
    if isinstance(v, dict):
        return {k: enc(x) for k, x in v.items()}
    return v


def dec(v: Any) -> Any:
    """The inverse of :func:`enc`."""
    if isinstance(v, dict):
        if set(v) == {"float"}:
            return float(v["float"])
        return {k: dec(x) for k, x in v.items()}
    if isinstance(v, list):
        return [dec(x) for x in v]
    return v


# -- cases -----------------------------------------------------------------------------------
def _attr_case(name: str, rng: random.Random) -> dict[str, Any]:
    """One attribute of a bad light: its declared type, default and time samples, as data."""
    schema_type = ATTRIBUTES[name]
    r = rng.random()
    declared = schema_type if r < 0.45 else rng.choice(TYPES)
    how = rng.choice(("default", "default", "samples", "both"))
    a: dict[str, Any] = {"name": name, "type": declared,
                         "uniform": (name in UNIFORM) != (rng.random() < 0.15)}

    def value() -> list[Any]:
        # mostly of the declared type; sometimes of another (SetInfo / a renamed type)
        t = declared if rng.random() < 0.8 else rng.choice((schema_type, *TYPES))
        return [t, random_raw(t, rng)]

    if how in ("default", "both"):
        a["default"] = value()
    if how in ("samples", "both"):
        times = sorted(set(rng.sample(TIMES, rng.choice((1, 1, 2, 3)))))
        a["samples"] = [[t, *value()] for t in times]
    if name == "inputs:color" and rng.random() < 0.2:
        a["colorSpace"] = rng.choice(COLOR_SPACES)
    return a


def make_case(rng: random.Random) -> dict[str, Any]:
    """A stage to build (:func:`build_stage`), as plain data."""
    case: dict[str, Any] = {"format": rng.choice(("usda", "usdc")), "meta": {}}
    if rng.random() < 0.25:
        case["meta"]["metersPerUnit"] = rng.choice(METERS)
    elif rng.random() < 0.3:
        case["meta"]["metersPerUnit"] = rng.choice((0.01, 1.0))
    if rng.random() < 0.15:
        case["meta"]["upAxis"] = rng.choice(UP_AXES)
    elif rng.random() < 0.3:
        case["meta"]["upAxis"] = rng.choice(("Y", "Z"))
    case["clean"] = [rng.choice(CLEAN_TYPES) for _ in range(rng.choice((1, 1, 2)))]
    if rng.random() < 0.1:
        case["world_color_space"] = rng.choice(COLOR_SPACES)
    bad = []
    for _ in range(rng.choice((1, 1, 2, 3))):
        kind = rng.choice(("api", "api", "api", "api", "file-only", "adopt", "adopt"))
        light: dict[str, Any] = {"kind": kind}
        if kind == "adopt":
            light["type"] = rng.choice(LIGHT_TYPES[:6])
            pool: Sequence[str] = ADOPT_READS
        else:
            light["type"] = rng.choice(LIGHT_TYPES) if rng.random() < 0.4 else \
                rng.choice(CLEAN_TYPES)
            pool = list(ATTRIBUTES)
        names: list[str] = []
        for _k in range(rng.choice((1, 1, 2, 3))):
            name = rng.choice(CONTROLS) if kind != "adopt" and rng.random() < 0.4 else \
                rng.choice(pool)
            if name not in names:
                names.append(name)
        light["attrs"] = [_attr_case(n, rng) for n in names]
        if rng.random() < 0.12:   # a parent transform with a fuzzed scale
            light["parent"] = [_attr_case("xformOp:scale", rng)]
        bad.append(light)
    case["bad"] = bad
    return case


def case_for(seed: int, index: int) -> dict[str, Any]:
    """Stage `index` of the run with `seed` (a pure function of both)."""
    return make_case(random.Random(f"usdies-fuzz-usd:{seed}:{index}"))


# -- building a stage ------------------------------------------------------------------------
def _author_attr(layer: Any, prim: Any, a: dict[str, Any]) -> None:
    """Author one attribute case: values of another type than the declared one go in under
    that type's name, which is then changed back (Sdf checks a value against the spec's type
    name when it is set, never after)."""
    from pxr import Sdf

    declared = a["type"]
    var = Sdf.VariabilityUniform if a.get("uniform") else Sdf.VariabilityVarying
    spec = Sdf.AttributeSpec(prim, a["name"], getattr(Sdf.ValueTypeNames, declared), var)
    if spec is None:   # (a name Sdf refuses)
        return
    current = declared

    def as_type(t: str) -> None:
        nonlocal current
        if t != current:
            spec.SetInfo("typeName", str(getattr(Sdf.ValueTypeNames, t)))
            current = t

    if "default" in a:
        t, raw = a["default"]
        as_type(t)
        spec.default = to_value(t, raw)
    for time_, t, raw in a.get("samples", ()):
        as_type(t)
        layer.SetTimeSample(spec.path, float(time_), to_value(t, raw))
    as_type(declared)
    if "colorSpace" in a:
        spec.SetInfo("colorSpace", a["colorSpace"])


def _author_attrs(layer: Any, prim: Any, attrs: list[dict[str, Any]]) -> None:
    """Author attribute cases, and an xformOpOrder naming xformOp:scale when it is one of
    them (unless xformOpOrder is one too)."""
    from pxr import Sdf

    for a in attrs:
        _author_attr(layer, prim, a)
    names = {a["name"] for a in attrs}
    if "xformOp:scale" in names and "xformOpOrder" not in names:
        order = Sdf.AttributeSpec(prim, "xformOpOrder", Sdf.ValueTypeNames.TokenArray,
                                  Sdf.VariabilityUniform)
        order.default = ["xformOp:scale"]


def mismatched(case: dict[str, Any]) -> bool:
    """True when the case authors a value of another type than its attribute's declared one
    (which only a crate file can hold: the text format refuses to read it back)."""
    for light in case["bad"]:
        for a in [*light["attrs"], *light.get("parent", ())]:
            types = ([a["default"][0]] if "default" in a else []) + \
                [s[1] for s in a.get("samples", ())]
            if any(t != a["type"] for t in types):
                return True
    return False


def stage_name(case: dict[str, Any], name: str) -> str:
    fmt = "usdc" if case["format"] == "usdc" or mismatched(case) else "usda"
    return f"{name}.{fmt}"


def build_stage(case: dict[str, Any], folder: str, name: str, *,
                with_bad: bool = True) -> str:
    """Write the case's stage into `folder` (which holds ``profiles/spot.ies``); its path.
    Clean lights are /World/C<k>, bad ones /World/B<k> (or /World/G<k>/B<k> under a parent
    with a fuzzed transform)."""
    from pxr import Sdf

    path = os.path.join(folder, stage_name(case, name))
    layer = Sdf.Layer.CreateAnonymous(".usda")
    with Sdf.ChangeBlock():
        for key, value in case["meta"].items():
            layer.pseudoRoot.SetInfo(key, value)
        world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
        layer.defaultPrim = "World"
        if "world_color_space" in case:
            world.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["ColorSpaceAPI"]))
            Sdf.AttributeSpec(world, "colorSpace:name", Sdf.ValueTypeNames.Token,
                              Sdf.VariabilityUniform).default = case["world_color_space"]
        for k, t in enumerate(case["clean"]):
            spec = Sdf.PrimSpec(world, f"C{k}", Sdf.SpecifierDef, t)
            spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(
                prependedItems=["PhotometricLightAPI"]))
            Sdf.AttributeSpec(spec, "photometric:file", Sdf.ValueTypeNames.Asset).default = \
                Sdf.AssetPath("./profiles/spot.ies")
        for k, light in enumerate(case["bad"] if with_bad else ()):
            parent = world
            if light.get("parent"):
                parent = Sdf.PrimSpec(world, f"G{k}", Sdf.SpecifierDef, "Xform")
                _author_attrs(layer, parent, light["parent"])
            t = light["type"]
            spec = Sdf.PrimSpec(parent, f"B{k}", Sdf.SpecifierDef,
                                "" if t == "LightAPI" else t)
            apis = ["LightAPI"] if t == "LightAPI" else []
            names = [a["name"] for a in light["attrs"]]
            if light["kind"] == "api":
                apis.append("PhotometricLightAPI")
            if "colorSpace:name" in names:
                apis.append("ColorSpaceAPI")
            if apis:
                spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=apis))
            base = "inputs:shaping:ies:file" if light["kind"] == "adopt" else "photometric:file"
            if base not in names:
                Sdf.AttributeSpec(spec, base, Sdf.ValueTypeNames.Asset).default = \
                    Sdf.AssetPath("./profiles/spot.ies")
            _author_attrs(layer, spec, light["attrs"])
    layer.Export(path)
    return path


def bad_paths(case: dict[str, Any]) -> list[str]:
    return [f"/World/G{k}/B{k}" if light.get("parent") else f"/World/B{k}"
            for k, light in enumerate(case["bad"])]


# -- checking outputs ------------------------------------------------------------------------
def nonfinite(v: Any) -> bool:
    """True when a value (float, Gf vector, matrix, quaternion, Vt array, dictionary) holds a
    nan or an infinity."""
    if isinstance(v, bool) or v is None or isinstance(v, (int, str, bytes)):
        return False
    if isinstance(v, float):
        return not math.isfinite(v)
    if hasattr(v, "GetReal") and hasattr(v, "GetImaginary"):
        return nonfinite(float(v.GetReal())) or nonfinite(v.GetImaginary())
    if hasattr(v, "GetRow") and hasattr(v, "dimension"):
        return any(nonfinite(v.GetRow(i)) for i in range(v.dimension[0]))
    if hasattr(v, "GetValue") and type(v).__name__ == "TimeCode":
        return nonfinite(float(v.GetValue()))
    if isinstance(v, dict):
        return any(nonfinite(x) for x in v.values())
    try:
        items = list(v)
    except TypeError:
        return False
    return any(nonfinite(x) for x in items)


def walk_layer(path: str) -> tuple[list[str], list[str]]:
    """(attributes, metadata fields) of an output layer that hold a non-finite value, as
    ``/Prim.attr (default|t=...) = value`` lines."""
    from pxr import Sdf

    layer = Sdf.Layer.OpenAsAnonymous(path)
    bad: list[str] = []
    meta = [f"{key} = {layer.pseudoRoot.GetInfo(key)!r}"
            for key in layer.pseudoRoot.ListInfoKeys()
            if key not in ("subLayers", "subLayerOffsets")
            and nonfinite(layer.pseudoRoot.GetInfo(key))]
    found: list[Any] = []
    layer.Traverse(Sdf.Path.absoluteRootPath, found.append)
    for p in found:
        if not p.IsPropertyPath():
            if p.IsPrimPath():
                prim = layer.GetPrimAtPath(p)
                if prim is not None:
                    meta += [f"{p} {k}" for k in prim.ListInfoKeys()
                             if k in ("customData", "assetInfo", "kind") and
                             nonfinite(prim.GetInfo(k))]
            continue
        spec = layer.GetAttributeAtPath(p)
        if spec is None:
            continue
        if spec.HasDefaultValue() and nonfinite(spec.default):
            bad.append(f"{p} (default) = {spec.default!r}")
        for t in layer.ListTimeSamplesForPath(p):
            v = layer.QueryTimeSample(p, t)
            if nonfinite(v) or not math.isfinite(t):
                bad.append(f"{p} (t={t:g}) = {v!r}")
    return bad, meta


def _output_layers(outdir: str) -> list[str]:
    out = []
    for folder, _dirs, files in os.walk(outdir):
        out += [os.path.join(folder, f) for f in files
                if f.endswith((".usda", ".usdc", ".usd")) and not f.startswith(".")]
    return sorted(out)


def _prim_results(layer_path: str, prim_path: str) -> dict[str, Any] | None:
    """Every attribute the override layer authors on a prim: name -> (type, default, time
    samples), as repr strings (what "processed the same" compares)."""
    from pxr import Sdf

    layer = Sdf.Layer.OpenAsAnonymous(layer_path)
    prim = layer.GetPrimAtPath(prim_path)
    if prim is None:
        return None
    out: dict[str, Any] = {}
    for name, spec in prim.attributes.items():
        out[name] = (str(spec.typeName), repr(spec.default) if spec.HasDefaultValue() else None,
                     [(t, repr(layer.QueryTimeSample(spec.path, t)))
                      for t in layer.ListTimeSamplesForPath(spec.path)])
    if prim.HasInfo("apiSchemas"):
        out["apiSchemas"] = str(prim.GetInfo("apiSchemas").GetAddedOrExplicitItems())
    return out


def _where(exc: BaseException) -> str:
    """The innermost usdies frame of an exception's traceback (file:line:function)."""
    frames = [f for f in traceback.extract_tb(exc.__traceback__)
              if "usdies" in f.filename and "benchmarks" not in f.filename]
    if not frames:
        return "?"
    f = frames[-1]
    return f"{os.path.basename(f.filename)}:{f.lineno}:{f.name}"


def _meta_bad(case: dict[str, Any]) -> bool:
    m = case["meta"]
    mpu = m.get("metersPerUnit", 1.0)
    return not (isinstance(mpu, (int, float)) and math.isfinite(mpu) and mpu > 1e-300) \
        or m.get("upAxis", "Y") not in ("Y", "Z")


def _strict_json(doc: Any) -> str | None:
    try:
        json.dumps(doc, allow_nan=False)
    except (ValueError, TypeError) as exc:
        return f"{type(exc).__name__}: {exc}"
    return None


def _internal(message: str | None) -> bool:
    return bool(message) and ("internal error" in str(message)
                              or "Traceback" in str(message) or "Error in '" in str(message))


def _names_attribute(message: str, light: dict[str, Any],
                     types: Sequence[str] = PROFILE_TYPES, *,
                     world: dict[str, Any] | None = None) -> bool:
    """True when an error message names an attribute the light was given (or the light is
    of a type that is an error by itself; or the stage's colour space, when /World has a
    fuzzed one; or photometric:multiplier, for a light adopt wrote it on)."""
    names = {a["name"] for a in [*light["attrs"], *light.get("parent", ())]}
    if light["type"] not in types:   # the type alone is an error
        return True
    accepted = set(names)
    if world is not None and "world_color_space" in world:
        accepted |= {"colour space", "color space", "colorSpace"}
    if light["kind"] == "adopted":
        accepted |= {"photometric:multiplier"}
    if "photometric:file" in names:
        accepted |= {"profile"}
    if "photometric:mode" in names:
        accepted |= {"mode"}
    for a in [*light["attrs"], *light.get("parent", ())]:   # an asset named by its path
        for t, raw in [a.get("default") or ("", None),
                       *((t, raw) for _time, t, raw in a.get("samples", ()))]:
            if t == "Asset" and raw and os.path.basename(str(raw).rstrip("/")):
                accepted.add(os.path.basename(str(raw).rstrip("/")))
    if "xformOp:scale" in names or "xformOpOrder" in names:
        accepted |= {"xformOp", "transform", "scale"}
    if names & {"intensity", "exposure", "color", "radius", "width", "normalize"}:
        accepted |= {"multiplier"}   # (adopt: what the old names give)
    return any(n in message for n in accepted)


class Failure(dict):  # type: ignore[type-arg]
    """One broken invariant: invariant, exception, where, detail, light, attrs."""


def _fail(out: list[Failure], invariant: str, detail: str, *, exc: BaseException | None = None,
          light: dict[str, Any] | None = None, path: str | None = None) -> None:
    f = Failure(invariant=invariant, detail=detail[:600],
                exception=type(exc).__name__ if exc is not None else None,
                where=_where(exc) if exc is not None else None, path=path)
    if light is not None:
        f["light_type"] = light["type"]
        f["kind"] = light["kind"]
        f["attrs"] = [{"name": a["name"], "type": a["type"],
                       "default": a.get("default"), "samples": a.get("samples")}
                      for a in [*light["attrs"], *light.get("parent", ())]]
    out.append(f)


class Reference:
    """What the clean lights get in a stage without the bad lights (per format, metadata,
    clean types and target), computed once per worker."""

    def __init__(self) -> None:
        self.cache: dict[str, dict[str, Any]] = {}

    def get(self, case: dict[str, Any], folder: str, target: str) -> dict[str, Any]:
        from usdies.usd.process import output_names, process_stage

        key = json.dumps([stage_name({**case, "bad": []}, "r"), enc(case["meta"]),
                          case["clean"], case.get("world_color_space"), target])
        if key not in self.cache:
            clean = {**case, "bad": []}
            name = f"ref{len(self.cache)}"
            path = build_stage(clean, folder, name, with_bad=False)
            outdir = os.path.join(folder, f"{name}-out")
            try:
                r = process_stage(path, outdir, target=target)
                photo = output_names(path, outdir, "usdc" if path.endswith("usdc")
                                     else "usda")[1]
                lights = {lr.path: (lr.status, lr.intensity, lr.texture,
                                    _prim_results(photo, lr.path) if r.output else None)
                          for lr in r.lights}
                self.cache[key] = {"error": r.error, "lights": lights}
            except Exception as exc:
                self.cache[key] = {"error": f"raised {type(exc).__name__}: {exc}",
                                   "lights": {}}
            finally:
                shutil.rmtree(outdir, ignore_errors=True)
                with contextlib.suppress(OSError):
                    os.remove(path)
        return self.cache[key]


def _check_layers(case: dict[str, Any], outdir: str, out: list[dict[str, Any]],
                  tag: str) -> None:
    """Every output layer in `outdir` holds no nan or inf (attributes and metadata)."""
    for layer in _output_layers(outdir):
        try:
            attrs, meta = walk_layer(layer)
        except Exception as exc:
            _fail(out, "nonfinite-authored", f"{os.path.basename(layer)} does not open: {exc}")
            continue
        for line in attrs:
            prim = line.split(".", 1)[0].split(" ", 1)[0].split("{", 1)[0]
            _fail(out, "nonfinite-authored", f"{os.path.basename(layer)}: {line}{tag}",
                  light=_light_at(case, prim), path=prim)
        for line in meta:
            _fail(out, "nonfinite-metadata", f"{os.path.basename(layer)}: {line}{tag}")


def _check_process(case: dict[str, Any], stage: str, outdir: str, ref: Reference,
                   folder: str, target: str, out: list[Failure], *,
                   adopted: bool = False, stats: Counter[str] | None = None) -> Any:
    """Process a stage and hold the report and the outputs to the invariants; the report
    (None when it raised)."""
    from usdies.usd.process import output_names, process_stage

    tag = " (adopted stage)" if adopted else "" if target == "usdlux" else f" ({target})"
    try:
        report = process_stage(stage, outdir, target=target)
    except Exception as exc:
        _fail(out, "raises", f"process_stage{tag}: {type(exc).__name__}: {exc}", exc=exc)
        return None
    if report.error is not None:
        if _internal(report.error):
            _fail(out, "stage-internal-error", report.error + tag)
        elif not _meta_bad(case):
            _fail(out, "stage-error", report.error + tag)
    err = _strict_json(report.to_json())
    if err is not None:
        _fail(out, "report-not-strict-json", err + tag)
    by_path: dict[str, list[Any]] = {}
    for lr in report.lights:
        by_path.setdefault(lr.path, []).append(lr)
        if _internal(lr.message):
            light = _light_at(case, lr.path)
            _fail(out, "light-internal-error", f"{lr.message}{tag}", light=light, path=lr.path)
    if report.error is None:
        expected = [f"/World/C{k}" for k in range(len(case["clean"]))]
        expected += [p for p, light in zip(bad_paths(case), case["bad"], strict=True)
                     if light["kind"] in ("api", "file-only", "adopted")]
        for p in expected:
            if len(by_path.get(p, [])) != 1:
                _fail(out, "light-missing", f"{p}: {len(by_path.get(p, []))} entries{tag}",
                      light=_light_at(case, p), path=p)
    for p, light in zip(bad_paths(case), case["bad"], strict=True):
        for lr in by_path.get(p, []):
            if stats is not None:
                stats[f"bad {lr.status}"] += 1
            if lr.status == "error" and not _internal(lr.message) and \
                    not _names_attribute(lr.message, light, world=case):
                _fail(out, "unnamed-error", f"{lr.message}{tag}", light=light, path=p)
            if lr.status == "baked" and not (lr.intensity is not None
                                             and math.isfinite(lr.intensity)):
                _fail(out, "baked-nonfinite", f"{p}: intensity {lr.intensity}{tag}",
                      light=light, path=p)
    _check_layers(case, outdir, out, tag)
    if report.output is not None:
        reference = ref.get(case, folder, target)
        photo = output_names(stage, outdir, "usdc" if stage.endswith("usdc") else "usda")[1]
        for k in range(len(case["clean"])):
            p = f"/World/C{k}"
            want = reference["lights"].get(p)
            got = by_path.get(p, [])
            if want is None or len(got) != 1:
                if want is None and reference["error"] is None:
                    _fail(out, "clean-changed", f"{p}: not in the reference{tag}", path=p)
                continue
            lr = got[0]
            have = (lr.status, lr.intensity, lr.texture,
                    _prim_results(photo, p) if os.path.isfile(photo) else None)
            if have != want:
                diff = [f"{n}: {a!r} != {b!r}" for n, a, b in
                        zip(("status", "intensity", "texture", "authored"), have, want,
                            strict=True) if a != b]
                if have[3] is not None and want[3] is not None and have[3] != want[3]:
                    diff[-1] = "authored: " + ", ".join(
                        f"{n}: {have[3].get(n)} != {want[3].get(n)}"
                        for n in sorted(set(have[3]) | set(want[3]))
                        if have[3].get(n) != want[3].get(n))
                _fail(out, "clean-changed", f"{p}: {'; '.join(diff)}; message "
                      f"{lr.message!r}{tag}"[:600], path=p)
    return report


def _light_at(case: dict[str, Any], path: str) -> dict[str, Any] | None:
    for p, light in zip(bad_paths(case), case["bad"], strict=True):
        if path == p or path.startswith(p + "{") or path.startswith(p + "/"):
            return light
        if light.get("parent") and path == p.rsplit("/", 1)[0]:
            return light
    return None


def check_case(case: dict[str, Any], folder: str, ref: Reference, *, name: str = "s",
               manifest: bool = False, keep: bool = False,
               stats: Counter[str] | None = None) -> list[Failure]:
    """Build the case's stage in `folder` (which holds profiles/spot.ies), process it (and
    adopt it, and process the adopted stage, when it has lights to adopt; and, with
    `manifest`, process it for cycles and read its Blender manifest) and return every broken
    invariant. The outputs are removed after, unless `keep`."""
    from usdies.errors import UsdiesError

    out: list[Failure] = []
    stats = Counter() if stats is None else stats
    stage = build_stage(case, folder, name)
    dirs = [os.path.join(folder, f"{name}-{what}") for what in ("out", "adopt", "adopted",
                                                                  "cycles")]
    try:
        _check_process(case, stage, dirs[0], ref, folder, "usdlux", out, stats=stats)
        if any(light["kind"] == "adopt" for light in case["bad"]):
            _check_adopt(case, stage, dirs[1], dirs[2], ref, folder, out, stats)
        if manifest:
            stats["manifests"] += 1
            report = _check_process(case, stage, dirs[3], ref, folder, "cycles", out)
            if report is not None and report.output is not None:
                from usdies.adapters.blender import blender_manifest

                try:
                    m = blender_manifest(report.output)
                except UsdiesError:
                    pass
                except Exception as exc:
                    _fail(out, "manifest-raises", f"{type(exc).__name__}: {exc}", exc=exc)
                else:
                    err = _strict_json(m)
                    if err is not None:
                        _fail(out, "manifest-not-strict-json", err)
    finally:
        if not keep:
            for d in dirs:
                shutil.rmtree(d, ignore_errors=True)
            with contextlib.suppress(OSError):
                os.remove(stage)
    return out


def _check_adopt(case: dict[str, Any], stage: str, outdir: str, processed: str,
                 ref: Reference, folder: str, out: list[Failure],
                 stats: Counter[str]) -> None:
    from usdies.usd.adopt import adopt_stage

    try:
        report = adopt_stage(stage, outdir)
    except Exception as exc:
        _fail(out, "raises", f"adopt_stage: {type(exc).__name__}: {exc}", exc=exc)
        return
    if report.error is not None:
        if _internal(report.error):
            _fail(out, "stage-internal-error", f"{report.error} (adopt)")
        elif not _meta_bad(case):
            _fail(out, "stage-error", f"{report.error} (adopt)")
    from dataclasses import asdict

    err = _strict_json(asdict(report))
    if err is not None:
        _fail(out, "report-not-strict-json", f"{err} (adopt)")
    for entry in report.lights:
        stats[f"adopt {entry.status}"] += 1
        light = _light_at(case, entry.path)
        if _internal(entry.message):
            _fail(out, "light-internal-error", f"{entry.message} (adopt)", light=light,
                  path=entry.path)
        if entry.status == "adopted" and not (
                entry.multiplier is not None and math.isfinite(entry.multiplier)
                and entry.multiplier >= 0):
            _fail(out, "adopted-nonfinite", f"{entry.path}: multiplier {entry.multiplier}",
                  light=light, path=entry.path)
        if entry.status == "error" and light is not None and \
                not _internal(entry.message) and \
                not _names_attribute(entry.message, light, ADOPT_TYPES) \
                and "does not resolve" not in entry.message:
            _fail(out, "unnamed-error", f"{entry.message} (adopt)", light=light,
                  path=entry.path)
    _check_layers(case, outdir, out, " (adopt)")
    if report.output is not None:
        adopted_case = {**case, "bad": [
            {**light, "kind": "adopted"} if light["kind"] == "adopt" and any(
                e.path == p and e.status == "adopted" for e in report.lights) else
            {**light, "kind": "gone"} if light["kind"] == "adopt" else light
            for p, light in zip(bad_paths(case), case["bad"], strict=True)]}
        _check_process(adopted_case, report.output, processed, ref, folder, "usdlux", out,
                       adopted=True)


# -- signatures and minimising ---------------------------------------------------------------
def _gist(text: str, words: int = 9) -> str:
    """A message without its paths, numbers and quoted values (what two instances of one
    problem share)."""
    text = re.sub(r"\S*/\S*", "<path>", text)
    text = re.sub(r"'[^']*'|\"[^\"]*\"", "<q>", text)
    text = re.sub(r"\(profile [^)]*\)", "", text)
    text = re.sub(r"[-+]?(?:\d+\.?\d*(?:e[-+]?\d+)?|inf|nan)\b", "<n>", text)
    return " ".join(text.split()[:words])


def signature(f: Failure) -> str:
    """What makes two failures the same class: the invariant, and the exception and where it
    was raised, or the attribute authored with a non-finite value, or the message's gist."""
    if f.get("exception"):
        return f"{f['invariant']}: {f['exception']} at {f['where']}"
    detail = str(f["detail"])
    if f["invariant"] in ("nonfinite-authored", "nonfinite-metadata"):
        m = re.search(r"\.([\w:]+) \(|^[^:]+: (\w+) =|(\w+) =", detail)
        name = next((g for g in m.groups() if g), "?") if m else "?"
        return f"{f['invariant']}: {name}{' (adopt)' if '(adopt' in detail else ''}"
    if f["invariant"] == "clean-changed":
        return f"clean-changed: {_gist(detail.split(': ', 1)[-1], 3)}"
    return f"{f['invariant']}: {_gist(detail.split(': ', 1)[-1] if f.get('path') else detail)}"


def minimise(case: dict[str, Any], fails: Callable[[dict[str, Any]], bool],
             budget: int = 40) -> dict[str, Any]:
    """The smallest case (fewest bad lights, attributes, samples; one clean light; plain
    metadata) for which `fails` still holds, by removing one part at a time."""
    import copy

    best = copy.deepcopy(case)
    tries = [0]

    def attempt(candidate: dict[str, Any]) -> bool:
        nonlocal best
        if tries[0] >= budget:
            return False
        tries[0] += 1
        try:
            ok = fails(candidate)
        except Exception:
            ok = False
        if ok:
            best = candidate
        return ok

    for key in list(best["meta"]):
        c = copy.deepcopy(best)
        del c["meta"][key]
        attempt(c)
    if "world_color_space" in best:
        c = copy.deepcopy(best)
        del c["world_color_space"]
        attempt(c)
    if len(best["clean"]) > 1:
        c = copy.deepcopy(best)
        c["clean"] = c["clean"][:1]
        attempt(c)
    k = 0
    while k < len(best["bad"]) and len(best["bad"]) > 1:
        c = copy.deepcopy(best)
        del c["bad"][k]
        if not attempt(c):
            k += 1
    for light_index in range(len(best["bad"])):
        if best["bad"][light_index].get("parent"):
            c = copy.deepcopy(best)
            del c["bad"][light_index]["parent"]
            attempt(c)
        k = 0
        while k < len(best["bad"][light_index]["attrs"]):
            c = copy.deepcopy(best)
            del c["bad"][light_index]["attrs"][k]
            if not attempt(c):
                k += 1
        for a_index in range(len(best["bad"][light_index]["attrs"])):
            a = best["bad"][light_index]["attrs"][a_index]
            if "default" in a and "samples" in a:
                for drop in ("samples", "default"):
                    c = copy.deepcopy(best)
                    del c["bad"][light_index]["attrs"][a_index][drop]
                    if attempt(c):
                        break
            a = best["bad"][light_index]["attrs"][a_index]
            while len(a.get("samples", ())) > 1:
                c = copy.deepcopy(best)
                c["bad"][light_index]["attrs"][a_index]["samples"] = a["samples"][1:]
                if not attempt(c):
                    break
                a = best["bad"][light_index]["attrs"][a_index]
    return best


def describe_case(case: dict[str, Any]) -> str:
    """A one-line account of a (minimal) case: each bad light's type and attributes."""
    parts = []
    if case["meta"]:
        parts.append(", ".join(f"{k}={v!r}" for k, v in case["meta"].items()))
    if "world_color_space" in case:
        parts.append(f"/World colorSpace:name={case['world_color_space']!r}")
    for light in case["bad"]:
        attrs = []
        for a in [*light["attrs"], *light.get("parent", ())]:
            bits = []
            if "default" in a:
                t, raw = a["default"]
                bits.append(f"= {'(as ' + t + ') ' if t != a['type'] else ''}{raw!r}")
            for time_, t, raw in a.get("samples", ()):
                bits.append(f"@{time_:g}: {'(as ' + t + ') ' if t != a['type'] else ''}"
                            f"{raw!r}")
            uni = "uniform " if a.get("uniform") else ""
            attrs.append(f"{uni}{a['type']} {a['name']} {' '.join(bits)}".strip())
        parts.append(f"{light['type'] or 'typeless'} ({light['kind']}): {'; '.join(attrs)}")
    return " | ".join(parts)


# -- the long run ----------------------------------------------------------------------------
class _Worker:
    scratch = ""
    folder = ""
    seed = 0
    ref: Reference | None = None
    minimised: ClassVar[Counter[str]] = Counter()


def setup_folder(folder: str) -> None:
    """Put the clean profile in `folder`/profiles/spot.ies (once)."""
    os.makedirs(os.path.join(folder, "profiles"), exist_ok=True)
    target = os.path.join(folder, "profiles", "spot.ies")
    if not os.path.isfile(target):
        shutil.copyfile(PROFILE, target)


def _init_worker(scratch: str, seed: int, quiet: bool) -> None:
    import usdies  # noqa: F401  (registers the schema before USD builds its registry)

    w = _Worker
    w.scratch = scratch
    w.folder = tempfile.mkdtemp(prefix=f"w{os.getpid()}-", dir=scratch)
    setup_folder(w.folder)
    w.seed, w.ref = seed, Reference()
    if quiet:   # USD's own warnings (type mismatches, by the thousand) go nowhere
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)


def _run_one(index: int) -> dict[str, Any]:
    w = _Worker
    assert w.ref is not None
    with open(os.path.join(w.scratch, f"{os.getpid()}.current"), "w") as f:
        f.write(str(index))   # (which stage a worker that dies was on: see _stages)
    case = case_for(w.seed, index)
    t0 = time.perf_counter()
    stats: Counter[str] = Counter()
    try:
        fails = check_case(case, w.folder, w.ref, name=f"s{index}",
                           manifest=index % MANIFEST_EVERY == 0, stats=stats)
    except Exception as exc:   # the fuzzer's own bug: counted, never lost
        fails = [Failure(invariant="fuzzer-error", detail=f"{type(exc).__name__}: {exc}",
                         exception=type(exc).__name__, where=_where(exc), path=None,
                         traceback=traceback.format_exc()[-2000:])]
    seconds = time.perf_counter() - t0
    sigs = sorted({signature(f) for f in fails})
    minimal: dict[str, Any] = {}
    attempt = iter(range(10**9))
    for sig in sigs:   # the first two stages of each class (in this worker) reduced
        if sig.startswith("fuzzer-error") or w.minimised[sig] >= 2:
            continue
        w.minimised[sig] += 1

        def still(c: dict[str, Any], sig: str = sig) -> bool:
            # (a new name each time: USD keeps a layer that is still referenced, say by the
            # traceback of an exception, and would open it again instead of the new file)
            name = f"m{index}-{next(attempt)}"
            return sig in {signature(f) for f in check_case(
                c, w.folder, w.ref, name=name, manifest=index % MANIFEST_EVERY == 0)}

        minimal[sig] = minimise(case, still)
    return {"index": index, "seconds": seconds, "failures": fails, "minimal": minimal,
            "clean": len(case["clean"]), "bad": len(case["bad"]), "signatures": sigs,
            "stats": dict(stats)}


def _crashed(index: int, status: str) -> dict[str, Any]:
    case = case_for(_Worker.seed, index)
    f = Failure(invariant="crashes", detail=f"the process checking stage {index} died ({status})",
                exception=status, where="?", path=None)
    return {"index": index, "seconds": 0.0, "failures": [f], "minimal": {},
            "clean": len(case["clean"]), "bad": len(case["bad"]),
            "signatures": [signature(f)], "stats": {}}


def _dead(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] in ("Z", "X")
    except OSError:
        return True


def _stages(total: int, jobs: int, scratch: str, seed: int, quiet: bool):  # type: ignore[no-untyped-def]
    """Every stage's result, from `jobs` worker processes. A worker that dies (a segmentation
    fault in USD) costs its stage only: that stage is reported as a crash (each worker
    writes the stage it is on to ``<pid>.current``), the pool is made again and the stages
    not done yet go on in it."""
    ctx = multiprocessing.get_context("fork")
    _Worker.seed = seed
    remaining = set(range(total))
    while remaining:
        with ctx.Pool(jobs, initializer=_init_worker, initargs=(scratch, seed, quiet)) as pool:
            it = pool.imap_unordered(_run_one, sorted(remaining))   # (chunks of 1: .next)
            while remaining:
                try:
                    r = it.next(timeout=2.0)
                except StopIteration:
                    break
                except multiprocessing.TimeoutError:
                    dead = [(int(name.split(".")[0]), os.path.join(scratch, name))
                            for name in os.listdir(scratch) if name.endswith(".current")]
                    dead = [(pid, path) for pid, path in dead if _dead(pid)]
                    if not dead:
                        continue
                    for pid, path in dead:
                        with open(path) as f:
                            index = int(f.read())
                        os.remove(path)
                        remaining.discard(index)
                        yield _crashed(index, f"worker {pid} died")
                    break   # the pool lost that worker's other stages too: a new pool
                remaining.discard(r["index"])
                yield r
            pool.terminate()
        for name in os.listdir(scratch):
            if name.endswith(".current"):
                os.remove(os.path.join(scratch, name))


def repro(spec: str, keep: str | None) -> int:
    """Rebuild and check one failure of a failures file (``FILE[:N]``, N its line, from 1)."""
    import usdies  # noqa: F401

    file, _, line = spec.partition(":")
    rows = Path(file).read_text().splitlines()
    row = json.loads(rows[int(line) - 1 if line else 0])
    case = dec(row.get("minimal") or row["case"])
    folder = keep or tempfile.mkdtemp(prefix="usdies-fuzz-usd-repro-")
    setup_folder(folder)
    print(describe_case(case))
    fails = check_case(case, folder, Reference(), name="repro", keep=True, manifest=True)
    for f in fails:
        print(json.dumps(enc(dict(f)))[:1000])
    print(f"stage and outputs in {folder}")
    return 1 if fails else 0


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stages", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--failures", type=Path,
                    default=Path(tempfile.gettempdir()) / "usdies-fuzz-usd-failures.jsonl",
                    help="one JSON line per failure (the case, and the minimal case for the "
                         "first two of each class)")
    ap.add_argument("--repro", default=None, metavar="FILE[:N]",
                    help="rebuild line N of a failures file and check it again")
    ap.add_argument("--keep", default=None, help="with --repro: build it in this folder")
    ap.add_argument("--verbose", action="store_true", help="keep USD's warnings on stderr")
    args = ap.parse_args(argv)
    if args.repro:
        return repro(args.repro, args.keep)
    import usdies

    t0 = time.perf_counter()
    scratch = tempfile.TemporaryDirectory(prefix="usdies-fuzz-usd-")
    by_invariant: Counter[str] = Counter()
    by_exception: Counter[str] = Counter()
    classes: dict[str, dict[str, Any]] = {}
    failing = clean = bad = lines = 0
    outcomes: Counter[str] = Counter()
    slowest = 0.0
    step = max(1, args.stages // 20)
    with open(args.failures, "w") as log:
        for n, r in enumerate(_stages(args.stages, args.jobs, scratch.name, args.seed,
                                      not args.verbose), 1):
            clean += r["clean"]
            bad += r["bad"]
            outcomes.update(r["stats"])
            slowest = max(slowest, r["seconds"])
            if r["failures"]:
                failing += 1
                case = case_for(args.seed, r["index"])
                for f in r["failures"]:
                    by_invariant[f["invariant"]] += 1
                    if f.get("exception"):
                        by_exception[f["exception"]] += 1
                    sig = signature(f)
                    row = {"index": r["index"], "signature": sig, **f, "case": case,
                           "minimal": r["minimal"].pop(sig, None)}
                    log.write(json.dumps(enc(row)) + "\n")
                    lines += 1
                    if sig not in classes:
                        classes[sig] = {"count": 0, "first": r["index"], "example": None,
                                        "line": lines}
                        print(f"[{n}] new class: {sig}\n    {f['detail'][:300]}",
                              file=sys.stderr)
                    classes[sig]["count"] += 1
                    if classes[sig]["example"] is None and row["minimal"] is not None:
                        classes[sig]["example"] = describe_case(row["minimal"])
                        classes[sig]["line"] = lines
            if n % step == 0 or n == args.stages:
                print(f"{n}/{args.stages} stages, {time.perf_counter() - t0:.0f} s, failing "
                      f"{failing}, classes {len(classes)}", file=sys.stderr)
    scratch.cleanup()
    seconds = time.perf_counter() - t0
    figures = {
        "stages": args.stages, "lights": clean + bad, "clean_lights": clean, "bad_lights": bad,
        "outcomes": dict(sorted(outcomes.items())),
        "failing_stages": failing, "failures": sum(by_invariant.values()),
        "by_invariant": dict(by_invariant.most_common()),
        "by_exception": dict(by_exception.most_common()),
        "classes": {sig: {"count": c["count"], "first_stage": c["first"],
                          "minimal": c["example"],
                          "repro": f"--repro {args.failures}:{c['line']}"}
                    for sig, c in sorted(classes.items(), key=lambda kv: -kv[1]["count"])},
        "slowest_stage_s": round(slowest, 3), "seed": args.seed, "jobs": args.jobs,
        "usdies": os.path.dirname(os.path.abspath(usdies.__file__)),
        "failures_file": str(args.failures), "seconds": round(seconds, 1),
    }
    print(json.dumps(figures))
    return 1 if failing else 0


if __name__ == "__main__":
    sys.exit(main())
