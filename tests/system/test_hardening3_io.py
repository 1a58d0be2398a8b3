"""Hardening, third pass: the I/O of profiles and their companions. A profile republished
while a run reads it (a symlink put over it and a file back, in a tight loop), the bytes of a
TILT=<file> companion in the texture store's key, the diagnostics of a TILT file kept in a
package's inlined copy."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from pxr import Sdf
from test_hardening2 import light_stage

from usdies.errors import UsdiesError
from usdies.usd import schema as S

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "stages" / "profiles"
vt = Sdf.ValueTypeNames


def republishing(path: Path, target: Path, seconds: float = 15) -> subprocess.Popen[bytes]:
    """A process that republishes `path` as fast as it can for `seconds` (kill it when done):
    a symlink to `target` put over it with os.replace, then a copy of its first bytes, again
    and again. Returns once the swapping has begun."""
    swap = ("import os, sys, time\n"
            "path, target, seconds = sys.argv[1], sys.argv[2], float(sys.argv[3])\n"
            "data = open(path, 'rb').read()\n"
            "print('go', flush=True)\n"
            "end = time.monotonic() + seconds\n"
            "i = 0\n"
            "while time.monotonic() < end:\n"
            "    if i % 2:\n"
            "        with open(path + '.new', 'wb') as f:\n"
            "            f.write(data)\n"
            "        os.replace(path + '.new', path)\n"
            "    else:\n"
            "        os.symlink(target, path + '.lnk')\n"
            "        os.replace(path + '.lnk', path)\n"
            "    i += 1\n")
    proc = subprocess.Popen([sys.executable, "-c", swap, str(path), str(target), str(seconds)],
                            stdout=subprocess.PIPE)
    assert proc.stdout is not None and proc.stdout.readline() == b"go\n"
    return proc


def stop(proc: subprocess.Popen[bytes]) -> None:
    proc.kill()
    proc.wait()
    assert proc.stdout is not None
    proc.stdout.close()


# -- 1. a profile republished while it is read -------------------------------------------------
@pytest.mark.parametrize("link_to", ["inside", "outside"])
@pytest.mark.parametrize("reader", ["read_asset", "store"])
def test_a_profile_republished_while_reading_reads_whole_or_fails_clearly(
        tmp_path: Path, link_to: str, reader: str) -> None:
    """Python 3.11's realpath took the file for a symlink (lstat), then readlink met the file
    put back over it: OSError(EINVAL) escaped the roots check, some 150 of 20,000 reads."""
    from usdies.usd.assets import read_asset
    from usdies.usd.store import TextureStore

    lib, elsewhere = tmp_path / "lib", tmp_path / "elsewhere"
    (lib / "v2").mkdir(parents=True)
    elsewhere.mkdir()
    spot = lib / "spot.ies"
    spot.write_bytes(b"version 1")
    (lib / "v2" / "spot.ies").write_bytes(b"version 2")
    (elsewhere / "spot.ies").write_bytes(b"SECRET")
    target = lib / "v2" / "spot.ies" if link_to == "inside" else elsewhere / "spot.ies"
    roots = (str(lib),)
    store = TextureStore(str(tmp_path / "out"))
    store.roots = roots
    if reader == "store":
        store.profile_bytes(str(spot))   # read once: later reads check the roots again
    seen = {"version 1": 0, "version 2": 0, "refused": 0, "leaked": 0, "other": 0}
    raw: list[OSError] = []
    swapper = republishing(spot, target)
    try:
        end = time.monotonic() + 4
        for _ in range(20_000):
            if time.monotonic() > end:
                break
            try:
                data = read_asset(str(spot), roots) if reader == "read_asset" else \
                    store.profile_bytes(str(spot))[0]
            except UsdiesError as exc:
                assert str(exc).startswith(f"{spot}: "), exc   # names the file
                seen["refused"] += 1
                continue
            except OSError as exc:
                raw.append(exc)
                continue
            seen[{b"version 1": "version 1", b"version 2": "version 2",
                  b"SECRET": "leaked"}.get(data, "other")] += 1
    finally:
        stop(swapper)
    assert raw == [] and seen["leaked"] == 0 and seen["other"] == 0, (raw[:3], seen)
    if reader == "store":   # bytes read once: the roots are checked, the file is not read
        assert seen["version 2"] == 0 and seen["version 1"] > 0, seen
        assert (seen["refused"] > 0) is (link_to == "outside"), seen
    elif link_to == "inside":   # every read gets one version or the other, whole
        assert seen["refused"] == 0 and seen["version 1"] > 0 and seen["version 2"] > 0, seen
    else:
        assert seen["refused"] > 0 and seen["version 1"] > 0, seen


def test_a_symlink_to_a_fifo_swapped_in_after_the_stat_never_blocks_a_read(
        tmp_path: Path) -> None:
    """The reader looked with stat, then opened: a symlink to a FIFO put over the file in
    between blocked the open for good (no writer ever comes)."""
    from usdies.formats.source import load_source

    spot, fifo = tmp_path / "spot.ies", tmp_path / "pipe"
    spot.write_bytes(b"a profile")
    os.mkfifo(fifo)
    seen = {"read": 0, "refused": 0}
    failed: list[BaseException] = []

    def reads() -> None:
        end = time.monotonic() + 3
        for _ in range(20_000):
            if time.monotonic() > end:
                return
            try:
                assert load_source(str(spot)).data == b"a profile"
                seen["read"] += 1
            except UsdiesError as exc:
                assert "is not a regular file" in str(exc), exc
                seen["refused"] += 1
            except BaseException as exc:   # failed below, in the test's own thread
                failed.append(exc)
                return

    swapper = republishing(spot, fifo)
    try:
        reader = threading.Thread(target=reads, daemon=True)
        reader.start()
        reader.join(10)
        blocked = reader.is_alive()
    finally:
        stop(swapper)
    if blocked:   # let the blocked open go (a writer opens the FIFO), then fail
        fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
        os.close(fd)
        reader.join(5)
    assert not blocked, f"a read blocked on the FIFO after {seen}"
    assert failed == [] and seen["read"] > 0 and seen["refused"] > 0, (failed, seen)


def test_a_stage_whose_profile_is_republished_never_ends_with_an_internal_error(
        tmp_path: Path) -> None:
    from usdies.usd.process import process_stage
    from usdies.usd.store import TextureStore

    stage = light_stage(tmp_path / "shot" / "shot.usda")
    spot = tmp_path / "shot" / "profiles" / "spot.ies"
    v2 = tmp_path / "shot" / "profiles" / "v2" / "spot.ies"
    v2.parent.mkdir(parents=True)
    shutil.copyfile(PROFILES / "gallery_spot_15.ies", spot)
    shutil.copyfile(PROFILES / "gallery_flood_36.ies", v2)
    outside = tmp_path / "elsewhere" / "spot.ies"
    outside.parent.mkdir()
    shutil.copyfile(PROFILES / "gallery_flood_36.ies", outside)
    out = tmp_path / "out"
    shared = TextureStore(str(out))   # as a worker keeps it: bytes read once, roots each time
    internal: list[str] = []
    lights = {"baked": 0, "error": 0}
    for target in (v2, outside):
        swapper = republishing(spot, target)
        try:
            end = time.monotonic() + 2
            runs = 0
            while time.monotonic() < end and runs < 400:
                runs += 1
                try:
                    report = process_stage(str(stage), str(out),
                                           store=shared if runs % 2 else None)
                except Exception as exc:  # what the batch reports as an internal error
                    internal.append(f"{type(exc).__name__}: {exc}")
                    continue
                if report.error is not None:
                    internal.append(report.error)
                for light in report.lights:
                    lights[light.status] += 1
                    if light.status == "error":
                        assert str(spot) in light.message and \
                            "outside the folders" in light.message, light.message
                for record in (out / ".usdies").glob("*.json"):   # every run does the work
                    record.unlink()
        finally:
            stop(swapper)
    assert internal == [], internal[:3]
    assert lights["baked"] > 0 and lights["error"] > 0, lights


# -- 2. a TILT=<file> companion's bytes are part of the store's key ----------------------------
def tilted_pair(shot: Path) -> tuple[Path, Path]:
    """Two equal profiles naming TILT=lamp.tlt, in shot/a and shot/b, beside tilt files whose
    factor at 0 degrees is 1 and 0.5."""
    text = (PROFILES / "gallery_spot_15.ies").read_bytes().replace(b"TILT=NONE",
                                                                    b"TILT=lamp.tlt")
    pair = []
    for folder, factor in (("a", "1"), ("b", "0.5")):
        (shot / folder).mkdir(parents=True)
        (shot / folder / "spot.ies").write_bytes(text)
        (shot / folder / "lamp.tlt").write_text(f"1\n3\n0 45 90\n{factor} 0.8 0.5\n")
        pair.append(shot / folder / "spot.ies")
    return pair[0], pair[1]


def test_equal_profiles_beside_different_tilt_files_get_their_own_results(
        tmp_path: Path) -> None:
    """Keyed by the profile's bytes alone, the second of two equal files shared the first's
    parsed profile in the store (its tilt factors): its light got the first's intensity and
    renderer file, and the two renderer files were one name."""
    import usdies
    from usdies.usd.interop import DEFAULT_TARGET, TARGETS
    from usdies.usd.process import process_stage
    from usdies.usd.renderer_files import renderer_profile

    a, b = tilted_pair(tmp_path / "shot")
    assert a.read_bytes() == b.read_bytes()
    reference = {p: usdies.read_profile(p) for p in (a, b)}
    assert [float(reference[p].tilt.factors[0]) for p in (a, b)] == [1.0, 0.5]  # type: ignore[union-attr]
    stage = light_stage(tmp_path / "shot" / "shot.usda", lights=1, profile="./a/spot.ies")
    layer = Sdf.Layer.FindOrOpen(str(stage))
    spec = Sdf.PrimSpec(layer.GetPrimAtPath("/World"), "L1", Sdf.SpecifierDef, "SphereLight")
    spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["PhotometricLightAPI"]))
    Sdf.AttributeSpec(spec, S.FILE, vt.Asset).default = Sdf.AssetPath("./b/spot.ies")
    layer.Save()
    out = tmp_path / "out"
    report = process_stage(str(stage), str(out))
    assert report.ok, report
    got = {lr.path: lr for lr in report.lights}
    l0, l1 = got["/World/L0"], got["/World/L1"]
    assert l0.intensity is not None and l1.intensity is not None
    assert l1.intensity == pytest.approx(0.5 * l0.intensity, rel=1e-6)
    assert report.profiles_distinct == 2
    from pxr import Usd

    result = Usd.Stage.Open(str(out / "shot.usda"))
    files = [Path(result.GetPrimAtPath(p).GetAttribute("inputs:shaping:ies:file").Get()
                  .resolvedPath) for p in ("/World/L0", "/World/L1")]
    assert files[0] != files[1]   # one name, each light's file written over the other's
    for f, p in zip(files, (a, b), strict=True):   # each the one its own profile gives
        own = renderer_profile(reference[p], TARGETS[DEFAULT_TARGET], 0.0)
        assert usdies.read_profile(f).candela.tolist() == own.candela.tolist()
    hashes = [result.GetPrimAtPath(p).GetAttribute(S.BAKED["inputs_hash"]).Get()
              for p in ("/World/L0", "/World/L1")]
    assert hashes[0] != hashes[1]
    # validate judges the results by the same key: current now, stale once a tilt file alone
    # is edited (the profile's own bytes and stat unchanged)
    from usdies.usd.validators import validate_stage

    assert validate_stage(result, builtin=False) == []
    (b.parent / "lamp.tlt").write_text("1\n3\n0 45 90\n0.25 0.8 0.5\n")
    edited = Usd.Stage.Open(str(out / "shot.usda"))
    found = validate_stage(edited, builtin=False)
    assert [(e.GetName().rsplit(".", 1)[-1], str(site.GetProperty().GetPath()))
            for e in found for site in e.GetSites()] == \
        [("BakedResultsStale", f"/World/L1.{S.BAKED['inputs_hash']}")]


def test_editing_a_tilt_file_alone_changes_the_profiles_key(tmp_path: Path) -> None:
    import hashlib

    from usdies.usd.assets import profile_sha256, read_asset
    from usdies.usd.store import TextureStore

    a, b = tilted_pair(tmp_path / "shot")
    data = read_asset(str(a))
    plain = hashlib.sha256(data).hexdigest()
    key_a = TextureStore(str(tmp_path / "out")).profile_bytes(str(a))[1]
    key_b = TextureStore(str(tmp_path / "out")).profile_bytes(str(b))[1]
    assert len({plain, key_a, key_b}) == 3
    assert profile_sha256(data, str(a)) == key_a
    (a.parent / "lamp.tlt").write_text("1\n3\n0 45 90\n0.9 0.8 0.5\n")   # one factor edited
    edited = TextureStore(str(tmp_path / "out")).profile_bytes(str(a))[1]
    assert edited not in (plain, key_a, key_b)
    (a.parent / "lamp.tlt").write_text("1\n3\n0 45 90\n0.5 0.8 0.5\n")   # now b's bytes
    assert TextureStore(str(tmp_path / "out")).profile_bytes(str(a))[1] == key_b
    (a.parent / "lamp.tlt").unlink()      # no companion: the reader ignores the tilt
    assert TextureStore(str(tmp_path / "out")).profile_bytes(str(a))[1] == plain
    # no TILT file named, or inside a package: the bytes alone, as every key was before
    spot = (PROFILES / "gallery_spot_15.ies").read_bytes()
    assert profile_sha256(spot, str(PROFILES / "gallery_spot_15.ies")) == \
        hashlib.sha256(spot).hexdigest()
    assert profile_sha256(data, f"{tmp_path}/pkg.usdz[shot/a/spot.ies]") == plain


# -- 3. a TILT file's diagnostics survive its inlining into a package --------------------------
@pytest.mark.parametrize("eol", ["\n", "\r\n"])
def test_an_inlined_tilt_file_reads_to_the_same_factors_and_diagnostics(
        tmp_path: Path, eol: str) -> None:
    """The reader sets a negative TILT factor to 0 with an ERROR; the inlined copy was
    written with the 0, and reading it said nothing: a package's profile hid what its tilt
    file got wrong."""
    import usdies
    from usdies.formats.ies import inline_tilt

    prof = tmp_path / "spot.ies"
    text = (PROFILES / "gallery_spot_15.ies").read_text().replace("TILT=NONE", "TILT=lamp.tlt")
    prof.write_bytes(text.replace("\n", eol).encode())
    (tmp_path / "lamp.tlt").write_text("7\n4\n0 30 60 90\n1 -0.5 0.8 -1e-3\n")
    original = usdies.read_profile(prof)
    new = inline_tilt(str(prof))
    assert new is not None
    copy = usdies.read_profile(new, format="ies")
    assert original.tilt is not None and copy.tilt is not None
    assert copy.tilt.source == "include" and original.tilt.source == "lamp.tlt"
    assert copy.tilt.factors.tolist() == original.tilt.factors.tolist() == [1, 0, 0.8, 0]
    assert copy.tilt.angles.tolist() == original.tilt.angles.tolist() == [0, 30, 60, 90]
    assert copy.tilt.geometry == original.tilt.geometry == 7

    def said(p: usdies.PhotometricProfile) -> list[tuple[str, str]]:
        return [(d.code, d.severity.name) for d in p.diagnostics]

    assert said(original) == said(copy) == [("bad-tilt-geometry", "WARNING"),
                                            ("negative-tilt-factor", "ERROR")]
    (neg,) = [d for d in copy.diagnostics if d.code == "negative-tilt-factor"]
    assert "2 negative TILT multiplying factor(s) set to 0" in neg.message
    for field in ("vertical_angles", "horizontal_angles", "candela"):
        assert getattr(copy, field).tobytes() == getattr(original, field).tobytes()
    # the factors as the tilt file has them, in the profile's line ends
    assert f"TILT=INCLUDE{eol}7{eol}4{eol}0 30 60 90{eol}1 -0.5 0.8 -0.001{eol}".encode() in new


# -- 4. workers sharing one output folder -------------------------------------------------------
def test_every_output_is_in_the_ledger_before_it_is_written(tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch
                                                           ) -> None:
    """Workers writing into one folder at once (a farm's shards, overlapping batches): a
    worker that checks a path between another's rename and its ledger entry refused the
    other's output as 'a file usdies did not write' and failed its stage. So every output is
    claimed in the ledger before a byte of it is written: at the moment of each write of
    process and adopt (layers, renderer-facing profiles, textures) its path is already held."""
    from usdies.usd import adopt as A
    from usdies.usd import ledger
    from usdies.usd import process as P
    from usdies.usd import store as ST

    out = tmp_path / "out"
    seen: list[tuple[str, bool]] = []

    def held(*paths: str) -> None:
        for path in paths:
            seen.append((os.path.basename(path), ledger.wrote(str(out), path)))

    def spy(module: object, name: str, paths: object) -> None:
        original = getattr(module, name)

        def wrapped(*args: object, **kw: object) -> object:
            held(*paths(*args))  # type: ignore[operator]
            return original(*args, **kw)
        monkeypatch.setattr(module, name, wrapped)

    spy(P, "export_if_changed", lambda _layer, path: [path])
    spy(A, "export_if_changed", lambda _layer, path: [path])
    spy(ST, "write_ies", lambda _p, path: [path])
    spy(A, "write_ies", lambda _p, path: [path])
    spy(ST, "bake_profile", lambda _p, base: [base + ".png", base + ".exr"])
    stage = light_stage(tmp_path / "in" / "shot.usda", lights=2)
    report = P.process_stage(str(stage), str(out))
    assert report.error is None
    assert [lt.message for lt in report.lights if lt.status != "baked"] == []
    plain = tmp_path / "in" / "plain.usda"
    layer = Sdf.Layer.CreateNew(str(plain))
    spec = Sdf.PrimSpec(layer, "Spot", Sdf.SpecifierDef, "SphereLight")
    Sdf.AttributeSpec(spec, "inputs:shaping:ies:file", vt.Asset).default = \
        Sdf.AssetPath("./profiles/spot.ies")
    layer.Save()
    out = tmp_path / "adopted"   # (the spies read the ledger of the folder being written)
    adopted = A.adopt_stage(str(plain), str(out))
    assert adopted.error is None
    names = sorted(name for name, _ in seen)
    assert any(n.endswith(".png") for n in names) and any(n.endswith(".ies") for n in names)
    assert "shot.usda" in names and "shot.photometric.usda" in names
    assert [entry for entry in seen if not entry[1]] == []
