"""Hardening: bad files and stages in a batch, killed runs, a full disk, concurrent workers,
confined paths, and installs beside a DCC's USD. Nothing is lost, nothing gets out."""

from __future__ import annotations

import hashlib
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from machine import tmpfs
from pxr import Sdf

import usdies
from usdies._atomic import TEMP_PREFIX
from usdies.cli import main
from usdies.usd.process import process_stage

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "stages" / "profiles"


def digest(folder: Path) -> dict[str, str]:
    """sha256 of every output under `folder` (the run records of .usdies/ are a cache of
    this machine's file times, not outputs: left out)."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()
            and ".usdies" not in p.relative_to(folder).parts}


def snapshot(folder: Path, skip: Path | None = None) -> dict[str, str]:
    return {k: v for k, v in digest(folder).items()
            if skip is None or not (folder / k).is_relative_to(skip)}


def stage_with(path: Path, files: list[str], lights_per_file: int = 1,
               reference: str | None = None) -> None:
    layer = Sdf.Layer.CreateNew(str(path))
    layer.defaultPrim = "World"
    layer.pseudoRoot.SetInfo("upAxis", "Y")
    layer.pseudoRoot.SetInfo("metersPerUnit", 1.0)
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    k = 0
    for f in files:
        for _ in range(lights_per_file):
            prim = Sdf.PrimSpec(world, f"L{k}", Sdf.SpecifierDef, "SphereLight")
            prim.SetInfo("apiSchemas", Sdf.TokenListOp.Create(
                prependedItems=["PhotometricLightAPI"]))
            Sdf.AttributeSpec(prim, "photometric:file", Sdf.ValueTypeNames.Asset).default = \
                Sdf.AssetPath(f)
            k += 1
    if reference is not None:
        ref = Sdf.PrimSpec(world, "Asset", Sdf.SpecifierDef, "Xform")
        ref.referenceList.Prepend(Sdf.Reference(reference))
    layer.Save()


@pytest.fixture
def farm(tmp_path: Path) -> Path:
    """A folder of stages and profiles: the good, the bad and the broken."""
    shutil.copytree(PROFILES, tmp_path / "profiles")
    p = tmp_path / "profiles"
    (p / "truncated.ies").write_bytes((PROFILES / "gallery_spot_15.ies").read_bytes()[:500])
    (p / "junk.ies").write_bytes(bytes(random.Random(3).randrange(256) for _ in range(4000)))
    (p / "empty.ldt").write_bytes(b"")
    (p / "folder.ies").mkdir()
    os.mkfifo(p / "fifo.ies")
    (p / "loop.ies").symlink_to(p / "loop.ies")
    stage_with(tmp_path / "good1.usda", ["./profiles/gallery_spot_15.ies",
                                          "./profiles/office_panel.ldt"])
    stage_with(tmp_path / "good2.usda", ["./profiles/street_type2.ies"])
    stage_with(tmp_path / "bad.usda", ["./profiles/office_downlight.ies",
                                        "./profiles/missing.ies", "./profiles/truncated.ies",
                                        "./profiles/junk.ies", "./profiles/empty.ldt",
                                        "./profiles/folder.ies", "./profiles/fifo.ies",
                                        "./profiles/loop.ies"])
    stage_with(tmp_path / "brokenref.usda", ["./profiles/gallery_flood_36.ies"],
               reference="./nowhere.usda")
    (tmp_path / "notusd.usda").write_text("#usda 1.0\n(\n  this is not usd\n")
    return tmp_path


def test_a_batch_of_bad_files_and_stages_loses_nothing(farm: Path) -> None:
    inputs = snapshot(farm)
    out = farm / "out"
    stages = [str(farm / n) for n in ("good1.usda", "bad.usda", "brokenref.usda",
                                      "notusd.usda", "missing.usda", "good2.usda")]
    # a FIFO never blocks the run: were it opened, the run would wait forever, so a watchdog
    # turns that hang into a failure (no wall-clock figure is asserted: the run takes ~2 s)
    def hung(_signum: int, _frame: object) -> None:
        raise AssertionError("usdies process blocked (on the FIFO?) for 300 s")

    previous = signal.signal(signal.SIGALRM, hung)
    signal.alarm(300)
    try:
        status = main(["process", *stages, "-o", str(out), "-q", "--report",
                       str(farm / "report.json")])
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    assert status == 1
    report = json.loads((farm / "report.json").read_text())
    by_stage = {Path(s["stage"]).name: s for s in report["stages"]}
    assert by_stage["good1.usda"]["ok"] and by_stage["good2.usda"]["ok"]
    bad = by_stage["bad.usda"]
    assert bad["output"] is not None                # its good light is still processed
    errors = {e["file"]: e["message"] for e in bad["errors"]}
    assert len(errors) == 7 and "./profiles/office_downlight.ies" not in errors
    assert "does not resolve" in errors["./profiles/missing.ies"]
    assert "truncated.ies" in errors["./profiles/truncated.ies"]
    assert "junk.ies" in errors["./profiles/junk.ies"]
    assert "empty" in errors["./profiles/empty.ldt"]
    assert "is a directory" in errors["./profiles/folder.ies"]
    assert "not a regular file" in errors["./profiles/fifo.ies"]
    assert "loop.ies" in errors["./profiles/loop.ies"]
    for e in bad["errors"]:
        assert e["path"].startswith("/World/L")      # every bad light named by prim path
    assert not by_stage["brokenref.usda"]["ok"]
    assert "nowhere.usda" in by_stage["brokenref.usda"]["errors"][0]["message"]
    assert by_stage["notusd.usda"]["error"] and by_stage["missing.usda"]["error"]
    assert snapshot(farm, skip=out) == {**inputs, "report.json": snapshot(farm)["report.json"]}
    assert main(["validate", str(out / "good1.usda"), str(out / "good2.usda")]) == 0


def slow_batch(folder: Path) -> list[str]:
    """Stages with enough distinct work that a run takes a second or two."""
    shutil.copytree(PROFILES, folder / "profiles", dirs_exist_ok=True)
    for k in range(12):
        p = usdies.read_profile(PROFILES / ("street_type2.ies" if k % 2 else
                                            "gallery_spot_15.ies"))
        q = usdies.make_profile(p.vertical_angles, p.horizontal_angles,
                                p.candela * (1 + k / 10), lumens_per_lamp=1000.0 + k)
        usdies.write_ies(q, folder / "profiles" / f"v{k}.ies")
    stages = []
    for s in range(6):
        stage = folder / f"s{s}.usda"
        stage_with(stage, [f"./profiles/v{(s * 2 + j) % 12}.ies" for j in range(4)],
                   lights_per_file=50)
        stages.append(str(stage))
    return stages


def run_cli(args: list[str]) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-m", "usdies", *args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def test_killed_runs_leave_nothing_and_a_rerun_gives_the_same_bytes(tmp_path: Path) -> None:
    stages = slow_batch(tmp_path)
    inputs = snapshot(tmp_path)
    clean = tmp_path / "clean"
    assert run_cli(["process", *stages, "-o", str(clean), "-q"]).wait() == 0
    expected = digest(clean)
    rng = random.Random(11)
    for attempt in range(3):
        out = tmp_path / f"killed{attempt}"
        proc = run_cli(["process", *stages, "-o", str(out), "-q"])
        time.sleep(rng.uniform(0.4, 2.5))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        assert run_cli(["process", *stages, "-o", str(out), "-q"]).wait() == 0
        assert digest(out) == expected
        assert not [p for p in out.rglob("*") if p.name.startswith(TEMP_PREFIX)]
    now = {k: v for k, v in snapshot(tmp_path).items()
           if not k.startswith(("clean/", "killed"))}
    assert now == inputs                             # the input layers and profiles untouched


def test_four_concurrent_workers_give_the_bytes_of_one(tmp_path: Path) -> None:
    stages = slow_batch(tmp_path)
    single = tmp_path / "single"
    assert run_cli(["process", *stages, "-o", str(single), "-q"]).wait() == 0
    shared = tmp_path / "shared"
    overlapping = [stages[0:4], stages[1:5], stages[2:6], [stages[5], stages[0], stages[3]]]
    procs = [run_cli(["process", *group, "-o", str(shared), "-q"]) for group in overlapping]
    assert [p.wait() for p in procs] == [0, 0, 0, 0]
    assert digest(shared) == digest(single)
    import OpenImageIO as oiio

    for tex in (shared / "textures").iterdir():
        if tex.suffix == ".ies":               # a renderer-facing profile: complete and readable
            assert usdies.read_profile(tex, strict=True).max_candela > 0
            continue
        buf = oiio.ImageBuf(str(tex))
        assert not buf.has_error and buf.spec().getattribute("usdies:sourceSha256")


@pytest.fixture
def tiny_disk(tmp_path: Path) -> Iterator[Path]:
    with tmpfs(tmp_path / "disk", "64k") as mnt:
        yield mnt


def test_a_full_disk_is_a_clear_error_with_nothing_half_written(tmp_path: Path,
                                                                 tiny_disk: Path) -> None:
    stages = slow_batch(tmp_path)
    inputs = snapshot(tmp_path, skip=tiny_disk)
    r = process_stage(stages[0], str(tiny_disk / "out"))
    assert not r.ok
    text = json.dumps(r.to_json())
    assert "No space left on device" in text or "cannot write" in text
    for p in (tiny_disk / "out").rglob("*"):
        assert not p.name.startswith(TEMP_PREFIX)
        if p.suffix == ".png":
            import OpenImageIO as oiio

            assert not oiio.ImageBuf(str(p)).has_error       # complete, or not there at all
        if p.suffix == ".usda":
            assert Sdf.Layer.FindOrOpen(str(p)) is not None
    assert snapshot(tmp_path, skip=tiny_disk) == inputs


def test_profiles_are_read_only_inside_the_allowed_roots(tmp_path: Path) -> None:
    outside = tmp_path / "outside"
    outside.mkdir()
    shutil.copyfile(PROFILES / "office_downlight.ies", outside / "secret.ies")
    scene = tmp_path / "scene"
    scene.mkdir()
    (scene / "link.ies").symlink_to(outside / "secret.ies")
    stage_with(scene / "s.usda", ["../outside/secret.ies", str(outside / "secret.ies"),
                                  "./link.ies"])
    before = snapshot(tmp_path)
    r = process_stage(str(scene / "s.usda"), str(tmp_path / "out"))
    assert [lr.status for lr in r.lights] == ["error"] * 3
    assert all("outside the folders profiles may be read from" in lr.message
               for lr in r.lights)
    ok = process_stage(str(scene / "s.usda"), str(tmp_path / "out2"),
                       allow_roots=(str(outside),))
    assert ok.ok
    after = snapshot(tmp_path)
    # nothing written outside the output folders
    assert {k: v for k, v in after.items() if not k.startswith(("out/", "out2/"))} == before


def test_outputs_never_leave_the_output_folder(tmp_path: Path) -> None:
    shutil.copytree(PROFILES, tmp_path / "profiles")
    stage_with(tmp_path / "s.usda", ["./profiles/gallery_spot_15.ies"])
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    (out / "textures").symlink_to(elsewhere)
    r = process_stage(str(tmp_path / "s.usda"), str(out))
    assert r.error and "leads outside the output folder" in r.error
    assert list(elsewhere.iterdir()) == []


def test_nothing_in_a_stage_or_a_profile_is_executed(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    text = (PROFILES / "gallery_spot_15.ies").read_text().replace(
        "[MANUFAC] usdies examples", f"[MANUFAC] $(touch {marker}) `touch {marker}`")
    (tmp_path / f"$(touch {marker.name}).ies").write_text(text)
    stage_with(tmp_path / "s.usda", [f"./$(touch {marker.name}).ies",
                                     f"./`touch {marker.name}`.ies"])
    r = process_stage(str(tmp_path / "s.usda"), str(tmp_path / "out"))
    assert r.lights[0].status == "baked" and r.lights[1].status == "error"
    assert main(["inspect", str(tmp_path / f"$(touch {marker.name}).ies")]) == 0
    assert not marker.exists()


def test_installing_beside_a_dccs_usd_pulls_no_second_usd(tmp_path: Path) -> None:
    """pip resolving `usdies` (no extra) where usd-core is installed, as in a DCC's Python,
    installs no other USD; the usd extra is the only way usd-core is required."""
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--dry-run", "--no-deps",
                        "--report", str(tmp_path / "r.json"), "--quiet", str(ROOT)],
                       capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stderr
    from importlib.metadata import requires

    reqs = requires("usdies") or []
    usd = [q for q in reqs if q.lower().startswith(("usd-core", "usd_core", "pxr"))]
    assert usd and all('extra == "usd"' in q for q in usd)
    report = json.loads((tmp_path / "r.json").read_text())
    names = {i["metadata"]["name"].lower() for i in report["install"]}
    assert names == {"usdies"}
