"""Hardening, second pass: odd layers, orphans, bad arguments, broken writes,
shared output folders. Each case is built here, from generated inputs."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from machine import need, tmpfs
from pxr import Sdf

from usdies.usd import schema as S

ROOT = Path(__file__).resolve().parents[2]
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
def small_disk(tmp_path: Path) -> Iterator[Path]:
    """A tmpfs (root ignores permission bits: a read-only mount is what refuses root)."""
    with tmpfs(tmp_path / "disk", "16m") as mnt:
        yield mnt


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


# -- 9. an output folder shared between hosts or containers --------------------------------------
def test_a_temporary_of_another_pid_namespace_is_left_alone(tmp_path: Path) -> None:
    """A writer in another PID namespace (a container) holds a live temporary in the shared
    output folder; a run here must not take its process id for one of its own dead ones."""
    probe = subprocess.run(["unshare", "--pid", "--fork", "--mount-proc", "true"],
                           capture_output=True, text=True, check=False)
    need(probe.returncode == 0, f"cannot make a PID namespace: {probe.stderr.strip()}")
    folder = tmp_path / "shared"
    folder.mkdir()
    hold = ("import sys, time; from usdies._atomic import temporary_beside\n"
            "with temporary_beside(sys.argv[1] + '/tex.png') as t:\n"
            "    open(t, 'wb').write(b'x'); print(t, flush=True); time.sleep(60)\n")
    writer = subprocess.Popen(["unshare", "--pid", "--fork", "--mount-proc", sys.executable,
                               "-c", hold, str(folder)], stdout=subprocess.PIPE, text=True,
                              env={**os.environ, "PYTHONPATH": str(ROOT)})
    try:
        assert writer.stdout is not None
        held = Path(writer.stdout.readline().strip())
        assert held.is_file()
        clean = ("import sys; from usdies._atomic import remove_stale_temporaries\n"
                 "print(remove_stale_temporaries(sys.argv[1]))\n")
        for ns in (["unshare", "--pid", "--fork", "--mount-proc"], []):   # another one, here
            r = subprocess.run([*ns, sys.executable, "-c", clean, str(folder)],
                               capture_output=True, text=True, timeout=60,
                               env={**os.environ, "PYTHONPATH": str(ROOT)})
            assert r.returncode == 0, r.stderr
            assert r.stdout.strip() == "0" and held.is_file(), ns
        # and this machine's own leftovers of a process that is gone are still removed
        from usdies._atomic import TEMP_PREFIX, writer_id

        dead = folder / f"{TEMP_PREFIX}{writer_id()}-999999.tex.png.abc.png"
        dead.write_bytes(b"x")
        from usdies._atomic import remove_stale_temporaries

        assert remove_stale_temporaries(str(folder)) == 1 and not dead.exists()
        assert held.is_file()
    finally:
        writer.kill()
        writer.wait()


# -- 3. confinement before any read ----------------------------------------------------------------
def outside_package(tmp_path: Path) -> tuple[Path, Path]:
    """A .usdz holding a profile, outside the stage's folder, and a stage that names it."""
    outside = tmp_path / "outside"
    outside.mkdir()
    shutil.copyfile(PROFILES / "gallery_spot_15.ies", outside / "spot.ies")
    (outside / "readme.usda").write_text("#usda 1.0\n")
    cwd = os.getcwd()
    os.chdir(outside)
    try:
        w = Sdf.ZipFileWriter.CreateNew("pkg.usdz")
        w.AddFile("readme.usda")
        w.AddFile("spot.ies")
        w.Save()
    finally:
        os.chdir(cwd)
    stage = light_stage(tmp_path / "shot" / "shot.usda", lights=1,
                        profile=f"{outside / 'pkg.usdz'}[spot.ies]")
    return stage, outside / "pkg.usdz"


def strace() -> str:
    exe = shutil.which("strace")
    need(exe is not None, "strace is not installed (.ci/run installs it)")
    assert exe is not None
    return exe


def test_a_package_outside_the_roots_is_refused_before_it_is_opened(tmp_path: Path) -> None:
    stage, package = outside_package(tmp_path)
    trace = tmp_path / "trace.txt"
    env = {**os.environ, "USDIES_CONFIG": str(tmp_path / "none.toml")}
    env.pop("USDIES_ALLOWED_ROOTS", None)
    r = subprocess.run([strace(), "-f", "-qq", "-e", "trace=open,openat,openat2", "-o",
                        str(trace), *USDIES, "process", str(stage), "-o", str(tmp_path / "out"),
                        "-q"], capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 1 and "is outside the folders" in r.stderr, r.stderr
    opened = [line for line in trace.read_text().splitlines() if str(package) in line]
    assert opened == [], opened[:3]       # the package was never opened, only refused
    # allowed, it is read (through one descriptor, the inner file from the zip)
    ok = subprocess.run([*USDIES, "process", str(stage), "-o", str(tmp_path / "out2"), "-q",
                         "--allow-root", str(package.parent)], capture_output=True, text=True,
                        timeout=300, env=env)
    assert ok.returncode == 0, ok.stderr


def test_outside_the_roots_says_nothing_of_what_the_file_is(tmp_path: Path) -> None:
    from usdies.errors import UsdiesError
    from usdies.usd.assets import read_asset

    inside, outside = tmp_path / "in", tmp_path / "out"
    inside.mkdir()
    outside.mkdir()
    big = outside / "huge.ies"
    big.write_bytes(b"x" * (65 * 1024 * 1024 + 1))   # over the size limit
    os.mkfifo(outside / "pipe.ies")
    (outside / "dir.ies").mkdir()
    for name in ("huge.ies", "pipe.ies", "dir.ies", "missing.ies"):
        with pytest.raises(UsdiesError) as exc:
            read_asset(str(outside / name), roots=(str(inside),))
        text = str(exc.value)
        assert "is outside the folders" in text, text
        for leak in ("bytes", "FIFO", "directory", "No such file"):
            assert leak not in text, text


# -- 8. check-then-open races ----------------------------------------------------------------------
def swapping(link: Path, inside: Path, outside: Path) -> subprocess.Popen[bytes]:
    """A process that points the symlink `link` at `inside` and `outside` in turn, as fast as
    it can, for 20 s (kill it when done)."""
    swap = ("import os, sys, time\n"
            "a, b, link = sys.argv[1:4]\n"
            "end = time.monotonic() + 20\n"
            "i = 0\n"
            "while time.monotonic() < end:\n"
            "    os.symlink(a if i % 2 else b, link + '.swap')\n"
            "    os.replace(link + '.swap', link)\n"
            "    i += 1\n")
    return subprocess.Popen([sys.executable, "-c", swap, str(inside), str(outside), str(link)])


def test_a_symlink_swapped_while_reading_never_reads_outside(tmp_path: Path) -> None:
    from usdies.errors import UsdiesError
    from usdies.usd.assets import read_asset

    inside, outside = tmp_path / "in", tmp_path / "out"
    inside.mkdir()
    outside.mkdir()
    (inside / "real.ies").write_bytes(b"inside")
    (outside / "secret.ies").write_bytes(b"SECRET")
    link = inside / "spot.ies"
    link.symlink_to(inside / "real.ies")
    swapper = swapping(link, inside / "real.ies", outside / "secret.ies")
    try:
        got = {"inside": 0, "refused": 0, "leaked": 0}
        for _ in range(4000):
            try:
                data = read_asset(str(link), roots=(str(inside),))
            except UsdiesError:
                got["refused"] += 1
                continue
            got["leaked" if data == b"SECRET" else "inside"] += 1
    finally:
        swapper.kill()
        swapper.wait()
    assert got["leaked"] == 0, got
    assert got["inside"] > 0 and got["refused"] > 0, got   # both sides of the swap were seen


# -- 6. a broken texture in the store is not reused ------------------------------------------------
def test_textures_and_renderer_files_cut_short_are_made_again(tmp_path: Path) -> None:
    import OpenImageIO as oiio

    stage = light_stage(tmp_path / "shot" / "shot.usda", lights=1)
    out = tmp_path / "out"
    assert cli("process", str(stage), "-o", str(out), "-q").returncode == 0
    png = next((out / "textures").glob("*.png"))
    ies = next((out / "textures").glob("*.ies"))
    whole_png, whole_ies = png.read_bytes(), ies.read_bytes()
    png.write_bytes(whole_png[: len(whole_png) // 2])   # header intact, pixels cut
    ies.write_bytes(whole_ies[: len(whole_ies) // 2])
    for record in (out / ".usdies").glob("*.json"):      # no record: the store decides
        record.unlink()                                   # (the ledger says usdies wrote them)
    assert cli("process", str(stage), "-o", str(out), "-q").returncode == 0
    assert png.read_bytes() == whole_png and ies.read_bytes() == whole_ies
    assert not oiio.ImageBuf(str(png)).has_error


# -- 10. what TILT files say reaches the report ----------------------------------------------------
def test_a_tilt_files_warnings_reach_the_report(tmp_path: Path) -> None:
    stage = light_stage(tmp_path / "shot" / "shot.usda", lights=1)
    spot = tmp_path / "shot" / "profiles" / "spot.ies"
    spot.write_bytes(spot.read_bytes().replace(b"TILT=NONE", b"TILT=lamp.tlt"))
    (spot.parent / "lamp.tlt").write_text("7\n3\n0 45 90\n1 -0.5 0.8\n")
    r = cli("process", str(stage), "-o", str(tmp_path / "out"), "-q", "--report",
            str(tmp_path / "r.json"))
    assert r.returncode == 0, r.stderr
    (light,) = json.loads((tmp_path / "r.json").read_text())["stages"][0]["lights"]
    text = " | ".join(light["warnings"])
    assert "tilt file lamp.tlt, line 1" in text and "bad-tilt-geometry" in text
    assert "negative-tilt-factor" in text
    assert "tilt file lamp.tlt" in r.stderr


# -- 6. a full disk mid-run -------------------------------------------------------------------
def test_a_full_disk_names_the_stages_it_failed_and_a_rerun_completes_them(
        tmp_path: Path) -> None:
    import OpenImageIO as oiio
    from test_hardening import slow_batch

    stages = slow_batch(tmp_path / "in")
    with tmpfs(tmp_path / "disk", "96k") as disk:
        out = disk / "out"
        r = cli("process", *stages, "-o", str(out), "-q", "--report", str(tmp_path / "r.json"))
        assert r.returncode == 1 and "Traceback" not in r.stderr
        doc = json.loads((tmp_path / "r.json").read_text())
        failed = [s["stage"] for s in doc["stages"] if not s["ok"]]
        assert failed and all(s in r.stderr for s in failed)   # each failed stage named
        text = json.dumps(doc)
        assert "No space left on device" in text
        for p in out.rglob("*"):   # what was published is whole (or not there)
            assert ".usdies-tmp." not in p.name
            if p.suffix == ".png":
                assert p.stat().st_size > 0 and not oiio.ImageBuf(str(p)).has_error, p
            if p.suffix == ".ies":
                assert usdies_profile_reads(p), p
        subprocess.run(["mount", "-o", "remount,size=64m", str(disk)], check=True)
        again = cli("process", *stages, "-o", str(out), "-q")
        assert again.returncode == 0, again.stderr
        assert len(list(out.glob("s*.usda"))) == 2 * len(stages)   # root and override each
        for p in (out / "textures").glob("*.png"):
            buf = oiio.ImageBuf(str(p))
            assert not buf.has_error and buf.spec().width > 0


def usdies_profile_reads(path: Path) -> bool:
    import usdies

    try:
        return usdies.read_profile(path, strict=True).max_candela > 0
    except usdies.UsdiesError:
        return False


def test_a_tolerance_no_texture_meets_is_clamped_and_said_once_per_light(tmp_path: Path) -> None:
    stage = light_stage(tmp_path / "shot" / "shot.usda", lights=8)
    layer = Sdf.Layer.FindOrOpen(str(stage))
    for k in range(8):
        Sdf.AttributeSpec(layer.GetPrimAtPath(f"/World/L{k}"), S.BAKE_TOLERANCE,
                          vt.Float, variability=Sdf.VariabilityUniform).default = 1e-12
    layer.Save()
    r = cli("process", str(stage), "-o", str(tmp_path / "out"), "-q", "--report",
            str(tmp_path / "r.json"), timeout=300)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["profiles_baked"] == 1                     # one bake for the eight lights
    for light in doc["stages"][0]["lights"]:
        said = [w for w in light["warnings"] if "cannot be met" in w]
        assert len(said) == 1 and "1e-12" in said[0], light["warnings"]
        assert light["status"] == "baked"


def test_a_tilt_file_swapped_for_a_link_outside_is_never_read() -> None:
    import tempfile

    import usdies

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        inside, outside = root / "lib", root / "elsewhere"
        inside.mkdir()
        outside.mkdir()
        spot = inside / "spot.ies"
        spot.write_bytes((PROFILES / "gallery_spot_15.ies").read_bytes().replace(
            b"TILT=NONE", b"TILT=lamp.tlt"))
        (inside / "real.tlt").write_text("1\n3\n0 45 90\n1 0.9 0.8\n")
        (outside / "secret.tlt").write_text("1\n3\n0 45 90\n0.123 0.456 0.789\n")
        link = inside / "lamp.tlt"
        link.symlink_to(inside / "real.tlt")
        swapper = swapping(link, inside / "real.tlt", outside / "secret.tlt")
        seen = {"inside": 0, "ignored": 0, "leaked": 0}
        try:
            for _ in range(1500):
                tilt = usdies.read_profile(spot).tilt
                if tilt is None:
                    seen["ignored"] += 1
                elif abs(float(tilt.factors[0]) - 0.123) < 1e-9:
                    seen["leaked"] += 1
                else:
                    seen["inside"] += 1
        finally:
            swapper.kill()
            swapper.wait()
        assert seen["leaked"] == 0, seen
        assert seen["inside"] > 0 and seen["ignored"] > 0, seen


@pytest.mark.parametrize("how", ["asset paths", "manifest", "template", "in a usdc sublayer",
                                 "in a variant"])
def test_a_value_clip_that_is_a_fifo_is_refused_before_usd_opens_it(
        tmp_path: Path, how: str) -> None:
    """USD opens a prim's clip layers as it composes the stage (to make the manifest of a set
    that authors none): a clip that is a FIFO would block the run for good."""
    from pxr import Vt

    shots = tmp_path / "shots"
    bad = light_stage(shots / "bad.usda")
    clip_dir = shots / "clips"
    clip_dir.mkdir()
    for frame in (1, 3):   # real clips around the FIFO
        layer = Sdf.Layer.CreateNew(str(clip_dir / f"lamp.{frame}.usda"))
        Sdf.PrimSpec(layer, "Lamp", Sdf.SpecifierOver)
        layer.Save()
    fifo = clip_dir / ("lamp.2.usda" if how == "template" else "manifest.usda"
                       if how == "manifest" else "lamp.fifo.usda")
    os.mkfifo(fifo)
    target = Sdf.Layer.FindOrOpen(str(bad))
    if how == "in a usdc sublayer":
        sub = Sdf.Layer.CreateNew(str(shots / "anim.usdc"))
        Sdf.PrimSpec(sub, "World", Sdf.SpecifierOver)
        sub.Save()
        target.subLayerPaths.append("./anim.usdc")
        target.Save()
        target = sub
    prim = target.GetPrimAtPath("/World")
    if how == "in a variant":
        vs = Sdf.VariantSetSpec(prim, "anim")
        prim = Sdf.VariantSpec(vs, "flicker").primSpec
        target.GetPrimAtPath("/World").variantSelections["anim"] = "flicker"
    clip: dict[str, object] = {"primPath": "/Lamp"}
    if how == "template":
        clip.update(templateAssetPath="./clips/lamp.#.usda", templateStartTime=1.0,
                    templateEndTime=3.0, templateStride=1.0)
    else:
        clip.update(assetPaths=Sdf.AssetPathArray(["./clips/lamp.1.usda", "./clips/lamp.fifo.usda"
                                                   if how != "manifest" else
                                                   "./clips/lamp.3.usda"]),
                    active=Vt.Vec2dArray([(0.0, 0.0), (1.0, 1.0)]),
                    times=Vt.Vec2dArray([(0.0, 0.0), (1.0, 1.0)]))
        if how == "manifest":
            clip["manifestAssetPath"] = Sdf.AssetPath("./clips/manifest.usda")
    prim.SetInfo("clips", {"default": clip})
    target.Save()
    good = light_stage(tmp_path / "other" / "good.usda")
    r = cli("process", str(bad), str(good), "-o", str(tmp_path / "out"), "-q",
            "--report", str(tmp_path / "r.json"), timeout=120)
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert f"{fifo}: is not a regular file" in r.stderr and "value clip" in r.stderr, r.stderr
    doc = json.loads((tmp_path / "r.json").read_text())
    assert [s["error"] is None for s in doc["stages"]] == [False, True]   # the batch went on
    v = cli("validate", str(bad), timeout=120)
    assert v.returncode == 1 and "is not a regular file" in v.stderr


def test_a_stage_that_does_not_parse_is_a_one_line_error_naming_its_line(
        tmp_path: Path) -> None:
    bad = tmp_path / "shot.usda"
    bad.write_text('#usda 1.0\ndef Xform "World" {\n    float x = [1, 2\n}\n')
    good = light_stage(tmp_path / "other" / "good.usda")
    r = cli("process", str(bad), str(good), "-o", str(tmp_path / "out"), "-q")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    (line,) = [ln for ln in r.stderr.splitlines() if "shot.usda" in ln]
    assert "cannot open the stage" in line and "internal error" not in line
    assert f"{bad}:4:1: parse error" in line   # USD's: the file, line and column ("}")
    assert "pxrInternal" not in line
    assert (tmp_path / "out" / "good.usda").is_file()


@pytest.mark.parametrize("what", ["value clip", "profile with profiles", "texture"])
def test_usdies_package_refuses_a_fifo_it_would_read(tmp_path: Path, what: str) -> None:
    """UsdUtils follows every asset path into the package: a FIFO among them would block
    `usdies package` for good. A baked package localises the profiles too (and leaves them
    out after: localising without them, through a processing callback, made USD raise on a
    referenced .usdz), so a FIFO in place of a profile is refused there as well."""
    src = light_stage(tmp_path / "shot" / "shot.usda")
    out = tmp_path / "out"
    assert cli("process", str(src), "-o", str(out), "-q").returncode == 0
    fifo = tmp_path / "shot" / "odd.fifo"
    os.mkfifo(fifo)
    layer = Sdf.Layer.FindOrOpen(str(out / "shot.usda"))
    world = layer.GetPrimAtPath("/World") or Sdf.PrimSpec(layer, "World", Sdf.SpecifierOver)
    if what == "value clip":
        world.SetInfo("clips", {"default": {"primPath": "/Lamp", "assetPaths":
                                            Sdf.AssetPathArray([str(fifo)])}})
    else:
        spec = Sdf.PrimSpec(world, "Extra", Sdf.SpecifierDef, "SphereLight")
        name = S.FILE if what.startswith("profile") else "inputs:texture:file"
        Sdf.AttributeSpec(spec, name, vt.Asset).default = Sdf.AssetPath(
            str(fifo.with_suffix(".ies")) if what.startswith("profile") else str(fifo))
        if what.startswith("profile"):
            fifo.rename(fifo.with_suffix(".ies"))
            fifo = fifo.with_suffix(".ies")
    layer.Save()
    args = ["--with-profiles"] if what == "profile with profiles" else []
    r = cli("package", str(out / "shot.usda"), "-o", str(tmp_path / "p.usdz"), *args)
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert f"{fifo}: is not a regular file" in r.stderr, r.stderr
    assert not (tmp_path / "p.usdz").exists()
    if what == "profile with profiles":   # baked: refused alike, before anything blocks
        r = cli("package", str(out / "shot.usda"), "-o", str(tmp_path / "p.usdz"))
        assert r.returncode == 1 and f"{fifo}: is not a regular file" in r.stderr, r.stderr
        assert not (tmp_path / "p.usdz").exists()


def test_a_fifo_in_place_of_a_baked_texture_blocks_neither_process_nor_render(
        tmp_path: Path) -> None:
    from test_render_stage import floor_stage

    src = tmp_path / "shot" / "shot.usda"
    src.parent.mkdir()
    shutil.copyfile(PROFILES / "gallery_spot_15.ies", src.parent / "spot.ies")
    floor_stage(src, Path("./spot.ies"))
    out = tmp_path / "out"
    assert cli("process", str(src), "-o", str(out), "-q", "--report",
               str(tmp_path / "r.json")).returncode == 0
    (texture,) = {lr["texture"] for s in json.loads((tmp_path / "r.json").read_text())["stages"]
                  for lr in s["lights"]}
    (out / texture).unlink()
    os.mkfifo(out / texture)        # the store's texture: now a FIFO
    r = cli("render", "stage", str(out / "shot.usda"), "-o", str(tmp_path / "v.png"))
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert f"{out / texture}: is not a regular file" in r.stderr, r.stderr
    r = cli("process", str(src), "-o", str(out), "-q")   # baked anew, over the FIFO
    assert r.returncode == 0, r.stderr
    assert (out / texture).is_file()
    assert cli("render", "stage", str(out / "shot.usda"), "-o",
               str(tmp_path / "v.png")).returncode == 0


@pytest.mark.parametrize("arc", ["sublayer", "reference"])
def test_a_layer_named_by_a_variable_expression_is_checked_as_usd_evaluates_it(
        tmp_path: Path, arc: str) -> None:
    """An asset path may be an expression (```"./${SHOT}.usda"```) that USD evaluates with the
    stage's expression variables: the layer it names is checked like any other, and one that
    is a regular file composes as before."""
    shots = tmp_path / "shots"
    shots.mkdir()
    os.mkfifo(shots / "sh010.usda")
    good = Sdf.Layer.CreateNew(str(shots / "sh020.usda"))
    Sdf.PrimSpec(good, "World", Sdf.SpecifierDef, "Xform")
    good.defaultPrim = "World"
    good.Save()
    src = light_stage(shots / "seq.usda")
    layer = Sdf.Layer.FindOrOpen(str(src))
    layer.expressionVariables = {"SHOT": "sh010"}
    if arc == "sublayer":
        layer.subLayerPaths.append('`"./${SHOT}.usda"`')
    else:
        prop = Sdf.PrimSpec(layer.GetPrimAtPath("/World"), "Shot", Sdf.SpecifierDef)
        prop.referenceList.prependedItems.append(Sdf.Reference('`"./${SHOT}.usda"`'))
    layer.Save()
    r = cli("process", str(src), "-o", str(tmp_path / "out"), "-q")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert f"{shots / 'sh010.usda'}: is not a regular file" in r.stderr, r.stderr
    layer.expressionVariables = {"SHOT": "sh020"}   # the next shot: a real layer
    layer.Save()
    r = cli("process", str(src), "-o", str(tmp_path / "out"), "-q")
    assert r.returncode == 0, r.stderr


def _expression_layers(folder: Path, case: str) -> tuple[Path, str]:
    """A stage whose arcs USD evaluates with expression variables composed across arcs: the
    root stage path and the name of the layer USD opens through the expression."""
    def layer(name: str, variables: dict[str, str] | None = None, ref: str | None = None,
              sub: str | None = None) -> None:
        lr = Sdf.Layer.CreateNew(str(folder / name))
        prim = Sdf.PrimSpec(lr, "W", Sdf.SpecifierDef, "Xform")
        lr.defaultPrim = "W"
        if variables:
            lr.expressionVariables = variables
        if ref:
            prim.referenceList.prependedItems.append(Sdf.Reference(ref))
        if sub:
            lr.subLayerPaths.append(sub)
        lr.Save()

    for name in ("fromB.usda", "fromC.usda", "fromRoot.usda", "fromS.usda"):
        layer(name)
    expr = '`"./${X}.usda"`'
    if case == "a referenced layer's variables override those of the layer it references":
        layer("C.usda", {"X": "fromC"}, ref=expr)
        layer("B.usda", {"X": "fromB"}, ref="./C.usda")
        layer("root.usda", {"Y": "1"}, ref="./B.usda")
        return folder / "root.usda", "fromB.usda"
    if case == "the stage's variables override every referenced layer's":
        layer("C.usda", {"X": "fromC"}, ref=expr)
        layer("B.usda", {"X": "fromB"}, ref="./C.usda")
        layer("root.usda", {"X": "fromRoot"}, ref="./B.usda")
        return folder / "root.usda", "fromRoot.usda"
    if case == "a sublayer's own variables are not its layer stack's":
        layer("S.usda", {"X": "fromS"}, ref=expr)
        layer("root.usda", {"X": "fromRoot"}, sub="./S.usda")
        return folder / "root.usda", "fromRoot.usda"
    assert case == "a referenced layer's sublayer sees the referenced stack's variables"
    layer("S.usda", {"X": "fromS"}, ref=expr)
    layer("B.usda", {"X": "fromB"}, sub="./S.usda")
    layer("root.usda", {"Y": "1"}, ref="./B.usda")
    return folder / "root.usda", "fromB.usda"


@pytest.mark.parametrize("case", [
    "a referenced layer's variables override those of the layer it references",
    "the stage's variables override every referenced layer's",
    "a sublayer's own variables are not its layer stack's",
    "a referenced layer's sublayer sees the referenced stack's variables"])
def test_expression_variables_compose_across_arcs_as_usd_composes_them(
        tmp_path: Path, case: str) -> None:
    """The layer check evaluates an expression with the variables USD composes for the layer
    stack it is in (a stack's root layer's; those of a referencing stack override a
    referenced one's), so it checks the very layer USD opens: a FIFO there is refused
    (open_layers raises; USD would block opening it), and with regular files every layer
    USD uses was checked. (The check once used the stage's variables over the layer's own:
    it looked at fromC.usda or fromS.usda while USD opened another.)"""
    from pxr import Usd

    from usdies.errors import UsdiesError
    from usdies.usd.layers import open_layers

    root, target = _expression_layers(tmp_path, case)
    held = open_layers(str(root))
    checked = {Path(lr.realPath) for lr in held}
    stage = Usd.Stage.Open(str(root))
    used = {Path(lr.realPath) for lr in stage.GetUsedLayers() if lr.realPath}
    del stage, held
    assert tmp_path / target in used and used <= checked, (used, checked)
    (tmp_path / target).unlink()
    os.mkfifo(tmp_path / target)
    with pytest.raises(UsdiesError, match=f"{tmp_path / target}: is not a regular"):
        open_layers(str(root))
