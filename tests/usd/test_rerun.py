"""A no-change rerun skips what it can prove unchanged, and every change it
depends on makes it process again: edited layers and profiles, a file that Ar would now find
first, a damaged output, other settings, another usdies."""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Any

import pytest
from pxr import Sdf, Usd

from usdies.usd import schema as S
from usdies.usd.process import process_stage
from usdies.usd.state import record_path

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "stages" / "profiles"
vt = Sdf.ValueTypeNames


def bump(path: Path) -> None:
    """Move a file's modification time on (an edit within one clock tick must count too)."""
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))


def shot(tmp_path: Path, lights: int = 4, file: str = "./profiles/spot.ies") -> Path:
    """shot.usda sublayering set.usda, which references rig.usda's lamp; lights on the shot
    and in the rig."""
    d = tmp_path / "shot"
    (d / "profiles").mkdir(parents=True)
    shutil.copyfile(PROFILES / "gallery_spot_15.ies", d / "profiles" / "spot.ies")
    shutil.copyfile(PROFILES / "gallery_flood_36.ies", d / "profiles" / "flood.ies")
    rig = Sdf.Layer.CreateNew(str(d / "rig.usda"))
    lamp = Sdf.PrimSpec(rig, "Lamp", Sdf.SpecifierDef, "DiskLight")
    lamp.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["PhotometricLightAPI"]))
    Sdf.AttributeSpec(lamp, S.FILE, vt.Asset).default = Sdf.AssetPath("./profiles/flood.ies")
    rig.defaultPrim = "Lamp"
    rig.Save()
    base = Sdf.Layer.CreateNew(str(d / "set.usda"))
    world = Sdf.PrimSpec(base, "World", Sdf.SpecifierDef, "Xform")
    prop = Sdf.PrimSpec(world, "Prop", Sdf.SpecifierDef)   # its type from the rig
    prop.referenceList.prependedItems.append(Sdf.Reference("./rig.usda"))
    base.Save()
    layer = Sdf.Layer.CreateNew(str(d / "shot.usda"))
    layer.subLayerPaths.append("./set.usda")
    layer.defaultPrim = "World"
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierOver, "")
    for k in range(lights):
        spec = Sdf.PrimSpec(world, f"L{k}", Sdf.SpecifierDef, "SphereLight")
        spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(
            prependedItems=["PhotometricLightAPI"]))
        Sdf.AttributeSpec(spec, S.FILE, vt.Asset).default = Sdf.AssetPath(file)
        Sdf.AttributeSpec(spec, S.MULTIPLIER, vt.Float).default = 1.0 + k
    layer.Save()
    return d / "shot.usda"


def intensity(out: Path, prim: str = "/World/L0") -> float:
    stage = Usd.Stage.Open(str(out / "shot.usda"))
    value: float = stage.GetPrimAtPath(prim).GetAttribute(S.BAKED["intensity"]).Get()
    return value


def test_a_no_change_rerun_is_skipped_and_costs_nothing_per_light(tmp_path: Path) -> None:
    from scaling import python_lines

    lines: dict[int, tuple[int, int]] = {}
    for n in (20, 200):
        src = shot(tmp_path / str(n), lights=n)
        out = tmp_path / str(n) / "out"
        first = python_lines(lambda s=src, o=out: process_stage(str(s), str(o)))
        before = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
        reports: list[Any] = []
        again = python_lines(lambda s=src, o=out, r=reports: r.append(
            process_stage(str(s), str(o))))
        (r,) = reports
        assert r.ok and r.unchanged and r.profiles_baked == 0 and len(r.lights) == n + 1
        assert {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()} == before
        lines[n] = (first, again)
    assert lines[200][1] < 0.05 * lines[200][0]          # well under 20% of a first run
    per_light = (lines[200][1] - lines[20][1]) / 180     # what a skipped light costs
    assert per_light < 0.02 * (lines[200][0] - lines[20][0]) / 180
    assert record_path(str(tmp_path / "200" / "out"), "shot.usda").endswith(
        os.path.join(".usdies", "shot.usda.json"))


def edit_sublayer(src: Path) -> None:
    layer = Sdf.Layer.FindOrOpen(str(src.parent / "set.usda"))
    spec = layer.GetPrimAtPath("/World")
    light = Sdf.PrimSpec(spec, "Extra", Sdf.SpecifierDef, "SphereLight")
    light.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["PhotometricLightAPI"]))
    Sdf.AttributeSpec(light, S.FILE, vt.Asset).default = Sdf.AssetPath("./profiles/spot.ies")
    layer.Save()
    bump(src.parent / "set.usda")


@pytest.mark.parametrize("change", ["profile", "referenced layer", "sublayer", "shot layer",
                                    "texture removed", "override truncated", "target",
                                    "allowed roots", "version"])
def test_every_change_a_run_depends_on_processes_the_stage_again(
        tmp_path: Path, change: str, monkeypatch: pytest.MonkeyPatch) -> None:
    src = shot(tmp_path)
    out = tmp_path / "out"
    first = process_stage(str(src), str(out))
    assert first.ok and not first.unchanged
    base = intensity(out)
    kwargs: dict[str, Any] = {}
    if change == "profile":   # the same profile twice as bright
        text = (src.parent / "profiles" / "spot.ies").read_text()
        head, _sep, rest = text.partition("TILT=NONE\n")
        parts = rest.split()
        parts[2] = str(float(parts[2]) * 2)          # the candela multiplier
        (src.parent / "profiles" / "spot.ies").write_text(head + "TILT=NONE\n" +
                                                          " ".join(parts) + "\n")
        bump(src.parent / "profiles" / "spot.ies")
    elif change == "referenced layer":
        layer = Sdf.Layer.FindOrOpen(str(src.parent / "rig.usda"))
        Sdf.AttributeSpec(layer.GetPrimAtPath("/Lamp"), S.MULTIPLIER, vt.Float).default = 3.0
        layer.Save()
        bump(src.parent / "rig.usda")
    elif change == "sublayer":
        edit_sublayer(src)
    elif change == "shot layer":
        layer = Sdf.Layer.FindOrOpen(str(src))
        layer.GetAttributeAtPath(f"/World/L0.{S.MULTIPLIER}").default = 5.0
        layer.Save()
        bump(src)
    elif change == "texture removed":
        for p in (out / "textures").glob("*.png"):
            p.unlink()
    elif change == "override truncated":
        photo = out / "shot.photometric.usda"
        photo.write_bytes(photo.read_bytes()[:200])
    elif change == "target":
        kwargs["target"] = "cycles"
    elif change == "allowed roots":
        kwargs["allow_roots"] = (str(tmp_path),)
    elif change == "version":
        import usdies.usd.state as state

        monkeypatch.setattr(state, "__version__", "99.0")
    again = process_stage(str(src), str(out), **kwargs)
    assert again.ok and not again.unchanged, change
    if change == "profile":
        assert intensity(out) == pytest.approx(2 * base, rel=1e-6)
    elif change == "referenced layer":   # the rig's lamp, three times as bright
        (before,) = [lr.intensity for lr in first.lights if lr.path == "/World/Prop"]
        assert intensity(out, "/World/Prop") == pytest.approx(3 * before, rel=1e-6)
    elif change == "sublayer":
        assert len(again.lights) == len(first.lights) + 1
    elif change == "shot layer":
        assert intensity(out) == pytest.approx(5 * base, rel=1e-6)
    else:   # the outputs are whole again, the same as the first run's
        assert intensity(out) == pytest.approx(base, rel=1e-6) or change == "target"
        assert all((out / lr.texture).is_file() for lr in again.lights if lr.texture)
    # and the record now holds: the next run is skipped
    assert process_stage(str(src), str(out), **kwargs).unchanged


def test_a_file_ar_would_now_find_first_processes_again(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A profile named by a search-path asset path resolves through Ar's search path; a file
    of that name that appears beside the stage is what Ar finds first from then on."""
    import subprocess
    import sys

    library = tmp_path / "studio"
    (library / "lib").mkdir(parents=True)
    shutil.copyfile(PROFILES / "gallery_spot_15.ies", library / "lib" / "spot.ies")
    src = shot(tmp_path, lights=2, file="lib/spot.ies")
    env = {**os.environ, "PXR_AR_DEFAULT_SEARCH_PATH": str(library)}
    out = tmp_path / "out"
    probe = ("import sys; from usdies.usd.process import process_stage; "
             "r = process_stage(sys.argv[1], sys.argv[2]); "
             "print(r.ok, r.unchanged, [lr.intensity for lr in r.lights "
             "if lr.path == '/World/L0'][0])")

    def run() -> list[str]:
        r = subprocess.run([sys.executable, "-c", probe, str(src), str(out)], env=env,
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        return r.stdout.split()

    (src.parent / "lib").mkdir()   # an empty folder beside the stage: no file time moves
    ok, unchanged, first = run()   # when a file appears in it
    assert ok == "True" and unchanged == "False"
    assert run()[:2] == ["True", "True"]
    # the flood profile, found beside the stage from now on
    shutil.copyfile(PROFILES / "gallery_flood_36.ies", src.parent / "lib" / "spot.ies")
    ok, unchanged, now = run()
    assert ok == "True" and unchanged == "False" and float(now) != pytest.approx(float(first))


def test_a_stage_with_an_error_is_never_skipped(tmp_path: Path) -> None:
    src = shot(tmp_path, lights=2, file="./profiles/missing.ies")
    out = tmp_path / "out"
    first = process_stage(str(src), str(out))
    assert not first.ok and not first.unchanged
    assert not Path(record_path(str(out), str(out / "shot.usda"))).exists()
    shutil.copyfile(PROFILES / "gallery_spot_15.ies", src.parent / "profiles" / "missing.ies")
    again = process_stage(str(src), str(out))
    assert again.ok and not again.unchanged


def test_an_unrelated_file_beside_the_stage_does_not_make_a_rerun_work(tmp_path: Path) -> None:
    src = shot(tmp_path)
    out = tmp_path / "out"
    assert process_stage(str(src), str(out)).ok
    (src.parent / "shot.v002.usda").write_text("#usda 1.0\n")   # another version, saved
    (src.parent / "profiles" / "other.ies").write_bytes(b"x")  # another profile, copied in
    assert process_stage(str(src), str(out)).unchanged


def test_a_search_path_sublayer_shadowed_beside_the_stage_processes_again(
        tmp_path: Path) -> None:
    import subprocess
    import sys

    library = tmp_path / "studio"
    (library / "sets").mkdir(parents=True)
    src = shot(tmp_path, lights=1)
    shutil.move(str(src.parent / "set.usda"), str(library / "sets" / "set.usda"))
    shutil.move(str(src.parent / "rig.usda"), str(library / "sets" / "rig.usda"))
    shutil.copytree(src.parent / "profiles", library / "sets" / "profiles")
    layer = Sdf.Layer.FindOrOpen(str(src))
    layer.subLayerPaths[0] = "sets/set.usda"              # found through the search path
    layer.Save()
    (src.parent / "sets").mkdir()                          # (an empty folder beside it)
    env = {**os.environ, "PXR_AR_DEFAULT_SEARCH_PATH": str(library)}
    probe = ("import sys; from usdies.usd.process import process_stage; "
             "r = process_stage(sys.argv[1], sys.argv[2]); print(r.ok, r.unchanged, "
             "len(r.lights))")

    def run() -> list[str]:
        r = subprocess.run([sys.executable, "-c", probe, str(src), str(tmp_path / "out")],
                           env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        return r.stdout.split()

    assert run() == ["True", "False", "2"]
    assert run() == ["True", "True", "2"]
    # a set without the rig's lamp, beside the shot: Ar finds it first from now on
    bare = Sdf.Layer.CreateNew(str(src.parent / "sets" / "set.usda"))
    Sdf.PrimSpec(bare, "World", Sdf.SpecifierDef, "Xform")
    bare.Save()
    assert run() == ["True", "False", "1"]


def renderer_file(out: Path, prim: str = "/World/L0") -> Path:
    """The IES file the output hands a renderer (inputs:shaping:ies:file) for `prim`."""
    stage = Usd.Stage.Open(str(out / "shot.usda"))
    asset = stage.GetPrimAtPath(prim).GetAttribute("inputs:shaping:ies:file").Get()
    return Path(asset.resolvedPath)


@pytest.mark.parametrize("written", ["lamp.tlt", "LAMP.TLT", r"C:\lamps\lamp.tlt"])
def test_an_edited_tilt_file_alone_changes_the_intensity_and_the_renderer_file(
        tmp_path: Path, written: str) -> None:
    """A profile's TILT=<file> data is read from beside it: editing only that file (the
    profile's bytes, which name its textures and renderer files in the store, unchanged)
    must process the stage again and author what the new factors give, with a renderer file
    of its own, not the one the old factors made."""
    src = shot(tmp_path, lights=2)
    prof = src.parent / "profiles" / "spot.ies"
    text = prof.read_text()
    # (as written: found case-insensitively or by its last part, and watched as the file
    # read; the name joined as written watched no file, and every run counted as changed)
    prof.write_text(text.replace("TILT=NONE", f"TILT={written}"))
    tilt = src.parent / "profiles" / "lamp.tlt"
    tilt.write_text("1\n3\n0 45 90\n1.0 0.8 0.5\n")
    layer = Sdf.Layer.FindOrOpen(str(src))
    Sdf.AttributeSpec(layer.GetPrimAtPath("/World/L0"), S.TILT, vt.Float).default = 45.0
    layer.Save()
    out = tmp_path / "out"
    first = process_stage(str(src), str(out))
    assert first.ok and not first.unchanged
    (l0,) = [lr for lr in first.lights if lr.path == "/World/L0"]
    (l1,) = [lr for lr in first.lights if lr.path == "/World/L1"]   # tilt 0: factor 1
    old_ies = renderer_file(out).read_bytes()
    assert process_stage(str(src), str(out)).unchanged
    tilt.write_text("1\n3\n0 45 90\n1.0 0.4 0.5\n")   # only the factor at 45 degrees halves
    bump(tilt)
    again = process_stage(str(src), str(out))
    assert again.ok and not again.unchanged
    (m0,) = [lr for lr in again.lights if lr.path == "/World/L0"]
    (m1,) = [lr for lr in again.lights if lr.path == "/World/L1"]
    assert intensity(out) == pytest.approx(0.5 * l0.intensity, rel=1e-6)
    assert m1.intensity == pytest.approx(l1.intensity, rel=1e-12)
    assert m0.intensity == pytest.approx(0.5 * l0.intensity, rel=1e-6)
    assert renderer_file(out).read_bytes() != old_ies
    assert process_stage(str(src), str(out)).unchanged


def test_a_package_with_profiles_carries_a_tilt_file_inlined(tmp_path: Path) -> None:
    """UsdUtils packages only the files asset paths name: a profile's TILT=<file> was left
    behind, and the package, re-processed, lit without the tilt (read from inside a package,
    a profile has no folder to look the file up in). The packaged copy carries the tilt data
    inlined (TILT=INCLUDE, the name kept as a [_TILTFILE] keyword); the stage's own profile
    is untouched."""
    import zipfile

    import usdies
    from usdies.cli import main

    src = shot(tmp_path, lights=2)
    prof = src.parent / "profiles" / "spot.ies"
    original = prof.read_text().replace("TILT=NONE\n", "TILT=lamp.tlt\r\n")
    prof.write_bytes(original.replace("\n", "\r\n").replace("\r\r\n", "\r\n").encode())
    (src.parent / "profiles" / "lamp.tlt").write_text("1\n3\n0 45 90\n1.0 0.8 0.5\n")
    before = prof.read_bytes()
    layer = Sdf.Layer.FindOrOpen(str(src))
    Sdf.AttributeSpec(layer.GetPrimAtPath("/World/L0"), S.TILT, Sdf.ValueTypeNames.Float
                      ).default = 45.0
    layer.Save()
    first = process_stage(str(src), str(tmp_path / "out"))
    assert first.ok
    pkg = tmp_path / "dist" / "shot.usdz"
    assert main(["package", str(tmp_path / "out" / src.name), "-o", str(pkg),
                 "--with-profiles"]) == 0
    with zipfile.ZipFile(pkg) as z:
        (name,) = [n for n in z.namelist() if n.endswith("/spot.ies")]
        data = z.read(name)
    assert b"[_TILTFILE] lamp.tlt\r\nTILT=INCLUDE\r\n1\r\n3\r\n0 45 90\r\n1 0.8 0.5\r\n" in data
    packaged = usdies.read_profile(data, format="ies")
    reference = usdies.read_profile(prof)
    assert packaged.tilt is not None and packaged.tilt.source == "include"
    assert reference.tilt is not None and reference.tilt.source == "lamp.tlt"
    assert packaged.tilt.geometry == reference.tilt.geometry
    assert packaged.tilt.angles.tolist() == reference.tilt.angles.tolist() == [0, 45, 90]
    assert packaged.tilt.factors.tolist() == reference.tilt.factors.tolist() == [1, 0.8, 0.5]
    for field in ("vertical_angles", "horizontal_angles", "candela"):
        assert getattr(packaged, field).tobytes() == getattr(reference, field).tobytes()
    assert packaged.keyword("_TILTFILE") == "lamp.tlt" and packaged.diagnostics == ()
    assert prof.read_bytes() == before
    again = process_stage(str(pkg), str(tmp_path / "again"))
    assert again.ok
    got = {lr.path: lr for lr in again.lights}
    for lr in first.lights:
        assert got[lr.path].intensity == pytest.approx(lr.intensity, rel=1e-9)
        assert not [w for w in got[lr.path].warnings if "TILT" in w]
    (l0,) = [lr for lr in first.lights if lr.path == "/World/L0"]
    (l1,) = [lr for lr in first.lights if lr.path == "/World/L1"]
    # L0 tilted 45 degrees: factor 0.8; L1 upright: 1 (multipliers 1 and 2, see shot)
    assert l0.intensity is not None and l1.intensity is not None
    assert l0.intensity == pytest.approx(0.8 * l1.intensity / 2, rel=1e-9)


@pytest.mark.parametrize("with_profiles", [False, True])
def test_a_package_of_a_layered_stage_holds_every_layer(tmp_path: Path,
                                                         with_profiles: bool) -> None:
    """The processed root sublayers the shot, which sublayers the set, which references the
    rig: the baked package (localised, then zipped) held the root and the shot alone, no
    prim at all, because the localised folder was packaged again by CreateNewUsdzPackage,
    which could not resolve the shot's package-root paths from its subfolder."""
    from usdies.cli import main
    from usdies.usd.validators import validate_stage

    src = shot(tmp_path, lights=2)
    layer = Sdf.Layer.FindOrOpen(str(src))
    layer.pseudoRoot.SetInfo("upAxis", "Y")
    layer.pseudoRoot.SetInfo("metersPerUnit", 0.01)
    layer.Save()
    first = process_stage(str(src), str(tmp_path / "out"))
    assert first.ok
    pkg = tmp_path / "dist" / "shot.usdz"
    assert main(["package", str(tmp_path / "out" / src.name), "-o", str(pkg),
                 *(["--with-profiles"] if with_profiles else [])]) == 0
    stage = Usd.Stage.Open(str(pkg))
    prims = {str(p.GetPath()) for p in stage.Traverse()}
    assert {"/World/Prop", "/World/L0", "/World/L1"} <= prims
    processed = Usd.Stage.Open(str(tmp_path / "out" / src.name))
    for path in ("/World/Prop", "/World/L0", "/World/L1"):
        got, want = (s.GetPrimAtPath(path) for s in (stage, processed))
        assert got.GetTypeName() == want.GetTypeName() == ("DiskLight" if path == "/World/Prop"
                                                          else "SphereLight")
        value = got.GetAttribute(S.BAKED["intensity"]).Get()
        assert value is not None and value == pytest.approx(
            want.GetAttribute(S.BAKED["intensity"]).Get())
        texture = got.GetAttribute(S.BAKED["texture"]).Get()
        assert texture is not None and ".usdz[" in texture.resolvedPath
    # (the .ies files in it: USD's file-type finding, the one documented exception)
    assert {e.GetName() for e in validate_stage(stage, builtin=True)} <= \
        {"UnsupportedFileExtensionInPackage"}


def test_a_profile_named_without_dot_slash_reruns_unchanged_from_any_folder(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """@profiles/spot.ies@ (as Houdini writes it: a search path, found beside its layer): the
    rerun resolved it again unanchored, from the working folder, and every run outside the
    layer's folder counted as changed. A file of that name appearing beside any layer of the
    stage still counts (conservatively: beside the layer that names it, Ar finds it first;
    the record does not keep which layer that is)."""
    src = shot(tmp_path, lights=2, file="profiles/spot.ies")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    out = tmp_path / "out"
    first = process_stage(str(src), str(out))
    assert first.ok and not first.unchanged
    assert process_stage(str(src), str(out)).unchanged
    (elsewhere / "profiles").mkdir()   # the working folder is not where Ar looks
    shutil.copyfile(PROFILES / "gallery_flood_36.ies", elsewhere / "profiles" / "spot.ies")
    assert process_stage(str(src), str(out)).unchanged
    rig_folder = src.parent / "rig"    # a new layer in a folder of its own
    layer = Sdf.Layer.FindOrOpen(str(src))
    layer.subLayerPaths.append("./rig/extra.usda")
    rig_folder.mkdir()
    Sdf.Layer.CreateNew(str(rig_folder / "extra.usda")).Save()
    layer.Save()
    again = process_stage(str(src), str(out))
    assert again.ok and not again.unchanged
    assert process_stage(str(src), str(out)).unchanged
    (rig_folder / "profiles").mkdir()
    shutil.copyfile(PROFILES / "gallery_flood_36.ies", rig_folder / "profiles" / "spot.ies")
    assert not process_stage(str(src), str(out)).unchanged
