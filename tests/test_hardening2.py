"""Hardening, second pass (issue 14): odd layers, orphans, bad arguments, broken writes,
shared output folders. Each case is built here, from generated inputs."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pxr import Sdf

from usdies.usd import schema as S

ROOT = Path(__file__).resolve().parent.parent
PROFILES = ROOT / "stages" / "profiles"
USDIES = [sys.executable, "-m", "usdies"]
vt = Sdf.ValueTypeNames


def light_stage(path: Path, lights: int = 2, profile: str = "./profiles/spot.ies") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not (path.parent / "profiles").exists():
        (path.parent / "profiles").mkdir()
        shutil.copyfile(PROFILES / "gallery_spot_15.ies", path.parent / "profiles" / "spot.ies")
    layer = Sdf.Layer.CreateNew(str(path))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    layer.defaultPrim = "World"
    for k in range(lights):
        spec = Sdf.PrimSpec(world, f"L{k}", Sdf.SpecifierDef, "SphereLight")
        spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(
            prependedItems=["PhotometricLightAPI"]))
        Sdf.AttributeSpec(spec, S.FILE, vt.Asset).default = Sdf.AssetPath(profile)
    layer.Save()
    return path


def cli(*argv: str, timeout: float = 120, **kw: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*USDIES, *argv], capture_output=True, text=True, timeout=timeout,
                          **kw)  # type: ignore[call-overload]


# -- 2. no hangs on odd layers ------------------------------------------------------------------
@pytest.mark.parametrize("arc", ["sublayer", "reference", "payload in a variant"])
def test_a_layer_that_is_a_fifo_is_refused_before_usd_opens_it(tmp_path: Path, arc: str) -> None:
    fifo = tmp_path / "shots" / "set.usda"
    fifo.parent.mkdir(parents=True)
    os.mkfifo(fifo)          # nobody ever writes: opening it for reading would block
    bad = light_stage(tmp_path / "shots" / "bad.usda")
    layer = Sdf.Layer.FindOrOpen(str(bad))
    if arc == "sublayer":
        layer.subLayerPaths.append("./set.usda")
    else:
        prop = Sdf.PrimSpec(layer.GetPrimAtPath("/World"), "Prop", Sdf.SpecifierDef)
        if arc == "reference":
            prop.referenceList.prependedItems.append(Sdf.Reference("./set.usda"))
        else:
            vs = Sdf.VariantSetSpec(prop, "look")
            Sdf.VariantSpec(vs, "a").primSpec.payloadList.prependedItems.append(
                Sdf.Payload("./set.usda"))
            prop.variantSelections["look"] = "a"
    layer.Save()
    good = light_stage(tmp_path / "other" / "good.usda")
    r = cli("process", str(bad), str(good), "-o", str(tmp_path / "out"), "-q",
            "--report", str(tmp_path / "r.json"), timeout=120)
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert f"{fifo}: is not a regular file" in r.stderr and "bad.usda" in r.stderr
    doc = json.loads((tmp_path / "r.json").read_text())
    assert [s["error"] is None for s in doc["stages"]] == [False, True]   # the batch went on
    assert (tmp_path / "out" / "good.usda").is_file()
    v = cli("validate", str(bad), timeout=120)
    assert v.returncode == 1 and "is not a regular file" in v.stderr


# -- 4. no orphans --------------------------------------------------------------------------------
def test_workers_end_when_their_parent_is_killed(tmp_path: Path) -> None:
    # stages long enough (seconds each) that a worker left alone would still be busy
    stages = [str(light_stage(tmp_path / f"s{k}" / f"s{k}.usda", lights=6000))
              for k in range(4)]
    proc = subprocess.Popen([*USDIES, "process", *stages, "-o", str(tmp_path / "out"), "-q",
                             "-j", "2"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    children: set[int] = set()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(children) < 2:
        children |= _descendants(proc.pid)
        time.sleep(0.05)
    assert children, "no worker process started"
    time.sleep(1.0)       # the workers are at work
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 3
    alive = {pid for pid in children if _alive(pid)}
    while alive and time.monotonic() < deadline:
        time.sleep(0.1)
        alive = {pid for pid in children if _alive(pid)}
    for pid in alive:   # (clean up before failing)
        os.kill(pid, signal.SIGKILL)
    assert not alive, f"workers outlived their parent: {sorted(alive)}"


def _descendants(pid: int) -> set[int]:
    found: set[int] = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.add(int(entry))
    for child in list(found):
        found |= _descendants(child)
    return found


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            state = f.read().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


# -- 5. a clear error for every bad argument -----------------------------------------------------
@pytest.fixture
def small_disk(tmp_path: Path):  # type: ignore[no-untyped-def]
    """A tmpfs (root ignores permission bits: a read-only mount is what refuses root)."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16m", "tmpfs", str(mnt)],
                       capture_output=True, text=True, check=False)
    if r.returncode != 0:
        msg = f"cannot mount a tmpfs: {r.stderr.strip()}"
        if os.environ.get("CI"):
            pytest.fail(msg)
        pytest.skip(msg)
    yield mnt
    subprocess.run(["umount", str(mnt)], check=False)


def read_only(mnt: Path) -> None:
    subprocess.run(["mount", "-o", "remount,ro", str(mnt)], check=True)


def test_bad_report_paths_and_missing_stages_are_one_line_errors(
        tmp_path: Path, small_disk: Path) -> None:
    stage = light_stage(tmp_path / "shot" / "shot.usda")
    (small_disk / "reports").mkdir()
    read_only(small_disk)
    cases = {
        "missing folder": ["process", str(stage), "-o", str(tmp_path / "o1"), "-q",
                           "--report", str(tmp_path / "nowhere" / "r.json")],
        "a directory": ["process", str(stage), "-o", str(tmp_path / "o2"), "-q",
                        "--report", str(tmp_path)],
        "read-only": ["process", str(stage), "-o", str(tmp_path / "o3"), "-q",
                      "--report", str(small_disk / "reports" / "r.json")],
        "render a missing stage": ["render", "stage", str(tmp_path / "none.usda"), "-o",
                                   str(tmp_path / "x.png")],
        "validate a missing stage": ["validate", str(tmp_path / "none.usda")],
    }
    for what, argv in cases.items():
        r = cli(*argv)
        lines = [line for line in r.stderr.splitlines() if line.strip()]
        assert r.returncode == 1, (what, r.stderr)
        assert "Traceback" not in r.stderr and len(lines) == 1, (what, r.stderr)
        assert "error" in lines[0] or "cannot open" in lines[0], (what, r.stderr)
    # the processing itself was done, and said so, before the report failed
    assert (tmp_path / "o1" / "shot.usda").is_file()


def test_a_read_only_output_folder_with_an_earlier_output_says_so(
        tmp_path: Path, small_disk: Path) -> None:
    stage = light_stage(tmp_path / "shot" / "shot.usda")
    out = small_disk / "out"
    assert cli("process", str(stage), "-o", str(out), "-q").returncode == 0
    layer = Sdf.Layer.FindOrOpen(str(stage))    # a change, so that the rerun must write
    Sdf.AttributeSpec(layer.GetPrimAtPath("/World/L0"), S.MULTIPLIER, vt.Float).default = 2.0
    layer.Save()
    read_only(small_disk)
    r = cli("process", str(stage), "-o", str(out), "-q", "--report", str(tmp_path / "r.json"))
    assert r.returncode == 1 and "internal error" not in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and str(out) in r.stderr
    assert "Read-only file system" in r.stderr
    doc = json.loads((tmp_path / "r.json").read_text())
    assert "Read-only file system" in doc["stages"][0]["error"]
