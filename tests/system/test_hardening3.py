"""Reliability, third pass: every value a DCC can author is a per-light answer (never the
stage's end), and a bug in one light costs that light alone. Each stage is built with plain
Sdf, as a DCC writes it: wrong types, non-finite, huge and odd values, on defaults and on time
samples, beside clean lights whose results must be those of a clean stage."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

import pytest
from pxr import Gf, Sdf

from usdies.usd import process as P
from usdies.usd import schema as S
from usdies.usd.process import process_stage

ROOT = Path(__file__).resolve().parents[2]
SPOT = ROOT / "stages" / "profiles" / "gallery_spot_15.ies"
vt = Sdf.ValueTypeNames

Value = tuple[Any, Any]   # (Sdf type, value)


def build(path: Path, lights: dict[str, dict[str, Any]]) -> Path:
    """A stage of sphere lights name -> {attr: (Sdf type, default) or (Sdf type, {time:
    value})}; photometric:file is the spot beside the stage unless given."""
    path.parent.mkdir(parents=True, exist_ok=True)
    (path.parent / "profiles").mkdir(exist_ok=True)
    shutil.copyfile(SPOT, path.parent / "profiles" / "spot.ies")
    layer = Sdf.Layer.CreateNew(str(path))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    layer.defaultPrim = "World"
    for name, attrs in lights.items():
        spec = Sdf.PrimSpec(world, name, Sdf.SpecifierDef, attrs.pop("type", "SphereLight"))
        spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["PhotometricLightAPI"]))
        attrs.setdefault(S.FILE, (vt.Asset, Sdf.AssetPath("./profiles/spot.ies")))
        for attr, (type_name, value) in attrs.items():
            a = Sdf.AttributeSpec(spec, attr, type_name)
            if isinstance(value, dict):
                for t, v in value.items():
                    layer.SetTimeSample(a.path, t, v)
            else:
                a.default = value
    layer.Save()
    return path


CLEAN = {"Clean0": {}, "Clean1": {S.MULTIPLIER: (vt.Float, 2.0)},
         "Clean2": {S.MODE: (vt.Token, "mask"), S.DESIRED_FLUX: (vt.Float, 900.0)}}

# (attribute, Sdf type, value, what the message must say); each is one light's one bad value
BAD: list[tuple[str, Any, Any, str]] = [
    ("inputs:exposure", vt.Float, 2000.0, "expected a number of stops from -126 to 126"),
    ("inputs:exposure", vt.Float, -2000.0, "expected a number of stops from -126 to 126"),
    ("inputs:exposure", vt.Double, math.inf, "expected a finite number"),
    ("inputs:exposure", vt.Float, math.nan, "expected a finite number"),
    ("inputs:exposure", vt.Bool, True, "expected a number"),
    ("inputs:exposure", vt.Color3f, Gf.Vec3f(1, 1, 1), "expected a number"),
    ("inputs:exposure", vt.Asset, Sdf.AssetPath("x"), "expected a number"),
    ("inputs:exposure", vt.String, "2", "expected a number"),
    ("inputs:exposure", vt.FloatArray, [1.0], "expected a number"),
    ("inputs:color", vt.Float, 1.0, "expected a colour"),
    ("inputs:color", vt.Int, 1, "expected a colour"),
    ("inputs:color", vt.Bool, True, "expected a colour"),
    ("inputs:color", vt.Asset, Sdf.AssetPath("white"), "expected a colour"),
    ("inputs:color", vt.String, "123", "expected a colour"),
    ("inputs:color", vt.Float3Array, [Gf.Vec3f(1, 1, 1)], "expected a colour"),
    ("inputs:color", vt.Float2, Gf.Vec2f(1, 1), "expected a colour"),
    ("inputs:color", vt.Float4, Gf.Vec4f(1, 1, 1, 1), "expected a colour"),
    ("inputs:color", vt.Color3f, Gf.Vec3f(math.nan, 1, 1), "expected three finite numbers"),
    ("inputs:color", vt.Color3f, Gf.Vec3f(-1, 1, 1), "expected three finite numbers >= 0"),
    ("inputs:color", vt.Color3d, Gf.Vec3d(1e300, 1, 1), "expected three finite numbers"),
    ("inputs:enableColorTemperature", vt.Float, 1.0, "expected a bool"),
    ("inputs:enableColorTemperature", vt.Int, 1, "expected a bool"),
    ("inputs:enableColorTemperature", vt.String, "true", "expected a bool"),
    ("inputs:colorTemperature", vt.Float, 1e30, "expected a number of kelvin"),
    ("inputs:colorTemperature", vt.Float, -3000.0, "expected a number of kelvin > 0"),
    ("inputs:colorTemperature", vt.Color3f, Gf.Vec3f(1, 1, 1), "expected a number"),
    (S.MULTIPLIER, vt.Bool, True, "expected a number"),
    (S.MULTIPLIER, vt.Double, 1e300, "overflow"),
    (S.MULTIPLIER, vt.Float, -1.0, "expected a number >= 0"),
    (S.MULTIPLIER, vt.Asset, Sdf.AssetPath("2"), "expected a number"),
    (S.MULTIPLIER, vt.Color3f, Gf.Vec3f(2, 2, 2), "expected a number"),
    (S.TILT, vt.Float, math.inf, "expected a finite number"),
    (S.TILT, vt.String, "10", "expected a number"),
    (S.MODE, vt.Int, 1, "expected a token"),
    (S.MODE, vt.Asset, Sdf.AssetPath("mask"), "expected a token"),
    (S.MODE, vt.Token, "Mask", "must be one of"),
    (S.BAKE_LAYOUT, vt.Bool, False, "expected a token"),
    (S.BAKE_TOLERANCE, vt.Float, 0.0, "expected a number > 0"),
    (S.BAKE_TOLERANCE, vt.Half, math.inf, "expected a finite number"),
    (S.FILE, vt.String, "./profiles/spot.ies", "expected an asset path"),
    (S.FILE, vt.Token, "spot", "expected an asset path"),
    (S.FILE, vt.AssetArray, [Sdf.AssetPath("./profiles/spot.ies")], "expected an asset path"),
]


# odd but right: (attribute, Sdf type, value, the multiplier it comes to)
FINE: list[tuple[str, Any, Any, float]] = [
    (S.MULTIPLIER, vt.Int64, 2**62, 2.0**62),
    (S.MULTIPLIER, vt.Half, 65504.0, 65504.0),
    (S.MULTIPLIER, vt.Int, 3, 3.0),
    (S.MULTIPLIER, vt.UInt, 0, 0.0),
    (S.MULTIPLIER, vt.Double, -0.0, 0.0),
    ("inputs:exposure", vt.Int, 3, 1.0),
    ("inputs:exposure", vt.Half, -14.0, 1.0),
    ("inputs:colorTemperature", vt.Int, 3000, 1.0),  # (not enabled: not read)
]


def _bad_lights() -> dict[str, dict[str, Any]]:
    lights: dict[str, dict[str, Any]] = {}
    for k, (attr, type_name, value, _why) in enumerate(BAD):
        extra: dict[str, Any] = {}
        if attr == "inputs:colorTemperature":
            extra["inputs:enableColorTemperature"] = (vt.Bool, True)
        if attr == S.MODE and value == "Mask":
            extra[S.DESIRED_FLUX] = (vt.Float, 900.0)
        lights[f"Bad{k}"] = {attr: (type_name, value), **extra}
    for k, (attr, type_name, value, _m) in enumerate(FINE):
        lights[f"Odd{k}"] = {attr: (type_name, value)}
    return lights


def _finite_everywhere(layer_path: Path) -> list[str]:
    """Every non-finite number authored in a layer (defaults and time samples)."""
    layer = Sdf.Layer.FindOrOpen(str(layer_path))
    bad: list[str] = []

    def numbers(v: Any) -> list[float]:
        if isinstance(v, bool):
            return []
        if isinstance(v, (int, float)):
            return [float(v)]
        if hasattr(v, "__len__") and not isinstance(v, str):
            return [x for item in v for x in numbers(item)]
        return []

    def visit(path: Sdf.Path) -> None:
        if not path.IsPropertyPath():
            return
        spec = layer.GetAttributeAtPath(path)
        if spec is None:
            return
        values = [spec.default] if spec.HasDefaultValue() else []
        values += [layer.QueryTimeSample(path, t) for t in layer.ListTimeSamplesForPath(path)]
        bad.extend(f"{path}: {v}" for v in values if not all(map(math.isfinite, numbers(v))))

    layer.Traverse(Sdf.Path.absoluteRootPath, visit)
    return bad


def test_every_odd_value_is_an_error_of_its_light_alone(tmp_path: Path) -> None:
    """42 lights, each with one kind of bad value (the stage used to end at the first with
    `internal error: OverflowError` or `TypeError: 'float' object is not iterable`)."""
    clean = process_stage(str(build(tmp_path / "clean" / "s.usda", dict(CLEAN))),
                          str(tmp_path / "clean" / "out"))
    assert clean.ok
    mixed = build(tmp_path / "mixed" / "s.usda", {**_bad_lights(), **CLEAN})
    r = process_stage(str(mixed), str(tmp_path / "mixed" / "out"))
    assert r.error is None and r.output is not None
    got = {lr.path: lr for lr in r.lights}
    assert len(got) == len(BAD) + len(FINE) + len(CLEAN)
    for lr in clean.lights:   # the clean lights, as in a stage without the bad ones
        assert (got[lr.path].status, got[lr.path].intensity, got[lr.path].texture) == \
            ("baked", lr.intensity, lr.texture)
    for k, (attr, _type, value, why) in enumerate(BAD):
        lr = got[f"/World/Bad{k}"]
        assert lr.status == "error", (attr, value, lr)
        assert lr.message.startswith(f"/World/Bad{k}"), lr.message
        assert attr in lr.message and why in lr.message, (why, lr.message)
        assert "internal error" not in lr.message
    one = got["/World/Clean0"].intensity
    for k, (attr, _type, value, multiplier) in enumerate(FINE):
        lr = got[f"/World/Odd{k}"]
        assert (lr.status, lr.intensity) == ("baked", pytest.approx(one * multiplier)), \
            (attr, value, lr)
    assert _finite_everywhere(tmp_path / "mixed" / "out" / "s.photometric.usda") == []
    json.dumps(r.to_json(), allow_nan=False)


def test_a_bad_time_sample_is_an_error_naming_its_time(tmp_path: Path) -> None:
    src = build(tmp_path / "s.usda", {
        "Flash": {"inputs:exposure": (vt.Float, {0: 0.0, 10: 500.0, 20: 1.0})},
        "Fine": {"inputs:exposure": (vt.Float, {0: 0.0, 10: 2.0})}})
    got = {lr.path: lr for lr in process_stage(str(src), str(tmp_path / "out")).lights}
    assert got["/World/Fine"].status == "baked" and got["/World/Fine"].samples == 2
    message = got["/World/Flash"].message
    assert got["/World/Flash"].status == "error"
    assert "at time 10" in message and "inputs:exposure is 500" in message


def test_results_past_a_32_bit_float_are_refused_not_authored_as_inf(tmp_path: Path) -> None:
    """photometric:baked:* and inputs:intensity are `float` attributes: a multiplier of 1e35
    gives a finite double that USD would write as inf."""
    src = build(tmp_path / "s.usda", {
        "Huge": {S.MULTIPLIER: (vt.Double, 1e35)},
        "Dim": {"inputs:exposure": (vt.Float, -126.0), S.MULTIPLIER: (vt.Float, 1e3)},
        "Ok": {"inputs:exposure": (vt.Float, 126.0)}})
    got = {lr.path: lr for lr in process_stage(str(src), str(tmp_path / "out")).lights}
    for name in ("Huge", "Dim"):
        assert got[f"/World/{name}"].status == "error"
        assert "the results overflow" in got[f"/World/{name}"].message
    assert got["/World/Ok"].status == "baked"
    assert _finite_everywhere(tmp_path / "out" / "s.photometric.usda") == []


@pytest.mark.parametrize("where", ["reading", "baking", "computing"])
def test_a_bug_in_one_light_fails_that_light_not_the_stage(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, where: str) -> None:
    """An internal error anywhere in a light's processing names the light and the exception;
    the stage's other lights are processed as if it were not there."""
    def boom(*_a: Any, **_k: Any) -> Any:
        raise ZeroDivisionError("planted")

    def unlucky(real: Any, light: Any) -> Any:
        def call(*a: Any, **k: Any) -> Any:
            return boom() if light(*a) else real(*a, **k)
        return call

    if where == "reading":
        from usdies.usd import reading as R

        monkeypatch.setattr(R, "_read", unlucky(R._read, lambda prim, *_: prim.GetName() == "B"))
    elif where == "baking":
        monkeypatch.setattr(P, "_bake", unlucky(P._bake, lambda s, *_: s.multiplier == 7.0))
    else:
        monkeypatch.setattr(P, "compute_result",
                            unlucky(P.compute_result, lambda s, *_: s.multiplier == 7.0))
    src = build(tmp_path / "s.usda", {"A": {}, "B": {S.MULTIPLIER: (vt.Float, 7.0)},
                                      "C": {S.MULTIPLIER: (vt.Float, 2.0)}})
    r = process_stage(str(src), str(tmp_path / "out"))
    assert r.error is None
    got = {lr.path: lr for lr in r.lights}
    assert [got[f"/World/{n}"].status for n in "ABC"] == ["baked", "error", "baked"]
    assert got["/World/B"].message.startswith("/World/B")
    assert "internal error: ZeroDivisionError: planted" in got["/World/B"].message
    assert got["/World/C"].intensity == pytest.approx(2 * got["/World/A"].intensity)


def test_a_tilted_profiles_renderer_file_carries_its_tilt_factor_once(tmp_path: Path) -> None:
    """TILT=INCLUDE with a factor of 0.5 at 0 degrees and 0.25 at 30: the renderer-facing file
    times inputs:intensity (by the independent UsdLux evaluator) emits the baked intensity,
    the factor applied once (it was applied twice: 250 cd where the stage means 500)."""
    import numpy as np
    from ies_text import ies_text
    from pxr import Usd
    from test_consumer_usdlux import consumer

    profile = tmp_path / "profiles" / "t.ies"
    profile.parent.mkdir(parents=True)
    profile.write_text(ies_text(tilt="TILT=INCLUDE", tilt_records=[1, 3, 0, 30, 90, 0.5, 0.25,
                                                                    0.1],
                                candela=[[1000, 500, 0]]))
    src = build(tmp_path / "s.usda", {
        name: {S.FILE: (vt.Asset, Sdf.AssetPath("./profiles/t.ies")), S.TILT: (vt.Float, t)}
        for name, t in (("Level", 0.0), ("Tilted", 30.0))})
    assert process_stage(str(src), str(tmp_path / "out")).ok
    stage = Usd.Stage.Open(str(tmp_path / "out" / "s.usda"))
    for name, want in (("Level", 500.0), ("Tilted", 250.0)):
        prim = stage.GetPrimAtPath(f"/World/{name}")
        assert S.baked(prim).intensity == pytest.approx(want)
        c = consumer(prim)
        nadir = np.array([[0.0, 0.0, -1.0]]) @ c.to_local
        assert float(c.emitted(nadir)[0]) == pytest.approx(want, rel=1e-6)


# -- never replace a file usdies did not write --------------------------------------------------
def _cli(*argv: str) -> tuple[int, str]:
    import contextlib
    import io

    from usdies.cli import main

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        status = main(list(argv), stderr=err)
    return status, err.getvalue()


def test_a_binary_stage_processed_into_its_own_folder_never_replaces_the_users_text_stage(
        tmp_path: Path) -> None:
    """`usdies process in/shot.usdc -o in` wrote in/shot.usda over the user's own, unrelated
    in/shot.usda and exited 0."""
    text = build(tmp_path / "in" / "make.usda", {"L": {}})
    binary = tmp_path / "in" / "shot.usdc"
    assert Sdf.Layer.FindOrOpen(str(text)).Export(str(binary))
    mine = tmp_path / "in" / "shot.usda"
    mine.write_text("#usda 1.0\n# the user's own shot, not usdies'\n")
    status, err = _cli("process", str(binary), "-o", str(tmp_path / "in"), "-q")
    assert status == 1 and f"{mine}: a file usdies did not write" in err and "--overwrite" in err
    assert mine.read_text().endswith("not usdies'\n")
    assert not (tmp_path / "in" / "shot.photometric.usdc").exists()   # refused before writing
    status, err = _cli("process", str(binary), "-o", str(tmp_path / "in"), "-q", "--overwrite")
    assert status == 0, err
    assert "shot.photometric.usdc" in mine.read_text()
    # usdies wrote it now: a second run replaces it without being told
    layer = Sdf.Layer.FindOrOpen(str(binary))
    Sdf.AttributeSpec(layer.GetPrimAtPath("/World/L"), S.MULTIPLIER, vt.Float).default = 3.0
    layer.Save()
    status, err = _cli("process", str(binary), "-o", str(tmp_path / "in"), "-q")
    assert status == 0, err


def _outputs(tmp_path: Path) -> tuple[Path, list[str]]:
    """A stage and the names (relative to the output folder) of everything a run writes."""
    src = build(tmp_path / "in" / "shot.usda", {"L": {}, "M": {S.MODE: (vt.Token, "mask"),
                                                           S.DESIRED_FLUX: (vt.Float, 90.0)}})
    scratch = tmp_path / "scratch"
    assert process_stage(str(src), str(scratch)).ok
    names = sorted(str(p.relative_to(scratch)) for p in scratch.rglob("*")
                   if p.is_file() and ".usdies" not in p.parts)
    shutil.rmtree(scratch)
    return src, names


@pytest.mark.parametrize("kind", ["root", "override", "texture", "renderer"])
def test_a_user_file_at_any_output_name_is_never_replaced(tmp_path: Path, kind: str) -> None:
    src, names = _outputs(tmp_path)
    pick = {"root": lambda n: n == "shot.usda",
            "override": lambda n: n == "shot.photometric.usda",
            "texture": lambda n: n.endswith((".png", ".exr")),
            "renderer": lambda n: n.endswith(".ies")}[kind]
    chosen = [n for n in names if pick(n)]
    assert chosen, names
    out = tmp_path / "out"
    victim = out / chosen[0]
    victim.parent.mkdir(parents=True)
    victim.write_bytes(b"the user's own file\n")
    r = process_stage(str(src), str(out))
    assert victim.read_bytes() == b"the user's own file\n"
    message = f"{victim}: a file usdies did not write"
    if kind in ("root", "override"):    # the stage is refused, naming the file
        assert r.error is not None and message in r.error and r.output is None
    else:                               # the lights that would write it, naming the file
        bad = [lr for lr in r.lights if lr.status == "error"]
        assert bad and all(message in lr.message for lr in bad), r.lights
        assert r.error is None
    r = process_stage(str(src), str(out), overwrite=True)
    assert r.ok and victim.read_bytes() != b"the user's own file\n"


def test_a_symlink_at_an_output_name_to_a_users_file_is_never_followed(tmp_path: Path) -> None:
    src, _names = _outputs(tmp_path)
    precious = tmp_path / "precious.usda"
    precious.write_text("#usda 1.0\n")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "shot.usda").symlink_to(precious)
    r = process_stage(str(src), str(tmp_path / "out"))
    assert r.error is not None and "a file usdies did not write" in r.error
    assert precious.read_text() == "#usda 1.0\n"


def test_an_output_folder_written_before_the_ledger_is_rerun_without_refusal(
        tmp_path: Path) -> None:
    """A folder whose outputs only its run records list (written by a usdies that kept no
    ledger) is still usdies': a changed input reprocesses into it."""
    src, _names = _outputs(tmp_path)
    out = tmp_path / "out"
    assert process_stage(str(src), str(out)).ok
    shutil.rmtree(out / ".usdies" / "written")
    layer = Sdf.Layer.FindOrOpen(str(src))
    layer.GetAttributeAtPath(f"/World/M.{S.DESIRED_FLUX}").default = 120.0
    layer.Save()
    r = process_stage(str(src), str(out))
    assert r.ok and not r.unchanged


def test_a_report_or_package_over_a_users_file_is_refused(tmp_path: Path) -> None:
    src, _names = _outputs(tmp_path)
    out = tmp_path / "out"
    report, pkg = tmp_path / "notes.json", tmp_path / "shot.usdz"
    report.write_text('{"my": "notes"}\n')
    pkg.write_bytes(b"PK\x05\x06" + bytes(18))   # the user's own (empty) zip
    status, err = _cli("process", str(src), "-o", str(out), "-q", "--report", str(report))
    assert status == 1 and "--report" in err and "usdies did not write" in err
    assert report.read_text() == '{"my": "notes"}\n'
    assert not out.exists()   # refused before anything was processed
    assert process_stage(str(src), str(out)).ok
    status, err = _cli("package", str(out / "shot.usda"), "-o", str(pkg))
    assert status == 1 and f"{pkg}: a file usdies did not write" in err
    assert pkg.read_bytes() == b"PK\x05\x06" + bytes(18)
    for args in (["process", str(src), "-o", str(out), "-q", "--report", str(report)],
                 ["package", str(out / "shot.usda"), "-o", str(pkg)]):
        status, err = _cli(*args, "--overwrite")
        assert status == 0, err
        status, err = _cli(*args)   # usdies' own now: replaced without being told
        assert status == 0, err
    assert json.loads(report.read_text())["generator"].startswith("usdies ")


# -- the same stage twice ---------------------------------------------------------------------
def test_the_same_stage_given_twice_is_processed_once_with_one_note(tmp_path: Path) -> None:
    """`usdies process shots/*.usda shots/hero.usda`: one stage, by two spellings and a
    symlink, used to fail with "give the stages distinct names", printed twice."""
    hero = build(tmp_path / "shots" / "hero.usda", {"L": {}})
    other = build(tmp_path / "shots" / "other.usda", {"L": {}})
    link = tmp_path / "hero-link.usda"
    link.symlink_to(hero)
    spelled = str(tmp_path / "shots" / "." / "hero.usda")
    status, err = _cli("process", str(hero), str(other), spelled, str(link), "-o",
                       str(tmp_path / "out"), "-q")
    assert status == 0, err
    assert err.count("note:") == 1 and "given 3 times" in err and "processed once" in err
    assert "distinct names" not in err
    assert sorted(p.name for p in (tmp_path / "out").glob("*.usda")) == [
        "hero.photometric.usda", "hero.usda", "other.photometric.usda", "other.usda"]


# -- one message per cause ----------------------------------------------------------------------
def test_the_terminal_says_each_distinct_problem_once_and_the_report_keeps_every_light(
        tmp_path: Path) -> None:
    """600 lights on 3 profiles, two of them with a problem every light using them shares (a
    claim its data contradict, trailing tokens), and 100 lights naming a profile that is not
    there: one line per distinct problem with the count and a few paths (it was one line per
    light: 13,750 warning lines for a 50,000-light stage on 200 profiles)."""
    from ies_text import ies_text

    folder = tmp_path / "in" / "profiles"
    folder.mkdir(parents=True)
    (folder / "claims.ies").write_text(ies_text(lumens=10, candela=[[1000, 900, 800]]))
    (folder / "trailing.ies").write_text(ies_text(trailer="1 2 3\n"))
    lights: dict[str, dict[str, Any]] = {}
    for k in range(600):
        name = ("claims.ies", "trailing.ies", "spot.ies")[k % 3]
        lights[f"L{k}"] = {S.FILE: (vt.Asset, Sdf.AssetPath(f"./profiles/{name}"))}
    for k in range(100):
        lights[f"Lost{k}"] = {S.FILE: (vt.Asset, Sdf.AssetPath("./profiles/gone.ies"))}
    src = build(tmp_path / "in" / "shot.usda", lights)
    report = tmp_path / "report.json"
    status, err = _cli("process", str(src), "-o", str(tmp_path / "out"), "-q", "--report",
                       str(report))
    assert status == 1
    lines = [line for line in err.splitlines() if line.strip()]
    warnings = [line for line in lines if line.startswith("  warning: ")]
    errors = [line for line in lines if line.startswith("  error: ")]
    assert len(errors) == 1 and len(warnings) == 2, lines
    assert errors[0].startswith("  error: 100 lights (/World/Lost0, /World/Lost1, /World/Lost2"
                                " and 97 more) (profile ./profiles/gone.ies): ")
    assert any(w.startswith("  warning: 200 lights (") and "flux-above-lamp-flux" in w
               for w in warnings), warnings
    assert any(w.startswith("  warning: 200 lights (") and "trailing-data" in w
               for w in warnings), warnings
    doc = json.loads(report.read_text())
    assert len(doc["stages"][0]["warnings"]) == 400 and len(doc["stages"][0]["errors"]) == 100


def test_adopt_never_replaces_a_users_file_either(tmp_path: Path) -> None:
    """`usdies adopt in/shot.usdc -o in` would write in/shot.usda like process."""
    folder = tmp_path / "in"
    folder.mkdir()
    shutil.copyfile(SPOT, folder / "spot.ies")
    layer = Sdf.Layer.CreateNew(str(folder / "make.usda"))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    lamp = Sdf.PrimSpec(world, "Lamp", Sdf.SpecifierDef, "SphereLight")
    lamp.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["ShapingAPI"]))
    Sdf.AttributeSpec(lamp, "inputs:shaping:ies:file", vt.Asset).default = \
        Sdf.AssetPath("./spot.ies")
    layer.Save()
    binary = folder / "shot.usdc"
    assert layer.Export(str(binary))
    mine = folder / "shot.usda"
    mine.write_text("#usda 1.0\n# mine\n")
    status, err = _cli("adopt", str(binary), "-o", str(folder))
    assert status == 1 and f"{mine}: a file usdies did not write" in err
    assert mine.read_text() == "#usda 1.0\n# mine\n"
    status, err = _cli("adopt", str(binary), "-o", str(folder), "--overwrite")
    assert status == 0, err
    assert "shot.adopted.usda" in mine.read_text()
    status, err = _cli("adopt", str(binary), "-o", str(folder))   # its own now
    assert status == 0, err
