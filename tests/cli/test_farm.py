"""Farm runs: shards of a stage list, the stage list itself, the Open Job Description template
run by openjd, and the same task from Python; each against one plain `usdies process` run of
the whole list, byte for byte."""

from __future__ import annotations

import hashlib
import io
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from usdies.cli import main
from usdies.farm import job_template, read_stage_list, read_stage_list_file, run_shard
from usdies.usd.process import process, shard_of

ROOT = Path(__file__).resolve().parents[2]
STAGES = ROOT / "stages"
USDIES = [sys.executable, "-m", "usdies"]


def run(*argv: str, stdin: str | None = None) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    if stdin is None:
        status = main(list(argv), stdout=out, stderr=err)
    else:
        saved = sys.stdin
        sys.stdin = io.StringIO(stdin)
        try:
            status = main(list(argv), stdout=out, stderr=err)
        finally:
            sys.stdin = saved
    return status, out.getvalue(), err.getvalue()


def tree(folder: Path, skip: str = "usdies-report") -> dict[str, bytes]:
    """Every output under `folder` (relative path -> bytes): reports and the run records of
    .usdies/ (a cache of this machine's file times) left out."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and not p.name.startswith(skip)
            and ".usdies" not in p.relative_to(folder).parts}


def studio_list(tmp_path: Path) -> tuple[Path, list[str]]:
    """A shot tree of nine versioned stages (copies of the example stages, which share
    profiles) and two that would write one output, listed in shots.txt (relative paths,
    a comment, a blank line)."""
    shots = tmp_path / "shots"
    shutil.copytree(STAGES / "profiles", shots / "profiles")
    names = []
    for k in range(9):
        src = ["gallery", "street", "office"][k % 3]
        name = f"sq{k // 3:02d}_sh{k:03d}.lighting.v{k + 1:03d}.usda"
        shutil.copyfile(STAGES / f"{src}.usda", shots / name)
        names.append(name)
    for seq in ("seq01", "seq02"):   # the same file name in two folders: one output
        (shots / seq).mkdir()
        shutil.copyfile(STAGES / "gallery.usda", shots / seq / "lighting.usda")
        shutil.copytree(STAGES / "profiles", shots / seq / "profiles")
        names.append(f"{seq}/lighting.usda")
    listing = shots / "shots.txt"
    listing.write_text("# the sequence's lighting stages\n\n" + "\n".join(names) + "\n")
    return listing, [str(shots / n) for n in names]


def test_a_stage_lands_in_the_same_shard_whatever_its_folder() -> None:
    for name in ("shot010.v001.usda", "a.usda", "lighting.usda"):
        expected = int.from_bytes(hashlib.sha256(name.encode()).digest()[:8], "big") % 7 + 1
        assert shard_of(f"/mnt/farm/{name}", 7) == shard_of(f"../x/{name}", 7) == expected
    names = [f"sh{k:04d}.usda" for k in range(700)]
    counts = [sum(shard_of(n, 7) == i for n in names) for i in range(1, 8)]
    assert sum(counts) == 700 and min(counts) > 70       # every stage in one shard, spread


def test_the_stage_list_reads_relative_to_its_folder(tmp_path: Path) -> None:
    assert read_stage_list("# c\n\n a.usda \n/abs/b.usda\nsub/c.usd\n", "/lists") == \
        ["/lists/a.usda", "/abs/b.usda", "/lists/sub/c.usd"]
    assert read_stage_list("a.usda\n") == ["a.usda"]
    # a list saved on Windows: a byte-order mark, CRLF line ends
    assert read_stage_list("\ufeffa.usda\r\n# c\r\nb.usda\r\n", "/lists") == \
        ["/lists/a.usda", "/lists/b.usda"]
    (tmp_path / "bom.txt").write_bytes(b"\xef\xbb\xbfshots/a.usda\r\n")
    assert read_stage_list_file(str(tmp_path / "bom.txt")) == [str(tmp_path / "shots/a.usda")]
    listing, stages = studio_list(tmp_path)
    status, _out, err = run("process", "--files-from", str(listing), "-o",
                            str(tmp_path / "out"), "-q", "--report", str(tmp_path / "r.json"))
    doc = json.loads((tmp_path / "r.json").read_text())
    assert status == 1      # the two lighting.usda are refused; the other nine are processed
    assert [s["stage"] for s in doc["stages"]] == stages
    assert sum(1 for s in doc["stages"] if s["error"] is None) == 9
    assert "lighting.usda" in err and "would also be written" in err
    # standard input: relative to the current folder
    status, out, _err = run("process", "--files-from", "-", "-o", str(tmp_path / "out2"),
                            "-q", stdin=f"{stages[0]}\n{stages[1]}\n")
    assert status == 0 and out.count(" -> ") == 2


@pytest.mark.parametrize("argv", [
    ["process", "--shard", "0/3"], ["process", "--shard", "4/3"], ["process", "--shard", "x"],
    ["process", "-j", "0"], ["process", "-j", "-2"], ["process"]])
def test_bad_shard_jobs_or_no_stage_is_a_usage_error(tmp_path: Path, argv: list[str]) -> None:
    stage = [] if argv == ["process"] else [str(STAGES / "gallery.usda")]
    status, _out, err = run(*argv, *stage, "-o", str(tmp_path / "out"), "-q")
    assert status == 2 and "Traceback" not in err and err.strip()
    assert not (tmp_path / "out").exists()


def test_shards_run_at_once_into_one_folder_write_what_one_run_writes(tmp_path: Path) -> None:
    """Four shards of the list, started together as separate processes (as farm tasks on
    several machines would be) into one output folder, against one run of the whole list."""
    listing, stages = studio_list(tmp_path)
    one = process(stages, str(tmp_path / "one"), progress=False)
    assert sum(r.ok for r in one) == 9
    shared = tmp_path / "shared"
    tasks = [subprocess.Popen(
        [*USDIES, "process", "--files-from", str(listing), "-o", str(shared), "-q",
         "--shard", f"{i}/4", "--report", str(shared / f"usdies-report.shard{i}.json")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for i in range(1, 5)]
    results = [t.communicate(timeout=600) for t in tasks]
    reports = [json.loads((shared / f"usdies-report.shard{i}.json").read_text())
               for i in range(1, 5)]
    # every stage in exactly one shard, the refused pair in the same one
    done = [s["stage"] for doc in reports for s in doc["stages"]]
    assert sorted(done) == sorted(stages)
    pair = [i for i, doc in enumerate(reports) for s in doc["stages"]
            if s["stage"].endswith("lighting.usda")]
    assert len(pair) == 2 and pair[0] == pair[1]
    for t, (_out, err), doc in zip(tasks, results, reports, strict=True):
        refused = any(s["error"] for s in doc["stages"])
        assert t.returncode == (1 if refused else 0), err
    assert tree(shared) == tree(tmp_path / "one")
    assert not [p for p in shared.rglob("*") if ".tmp" in p.name]   # no temporaries left


def openjd() -> str:
    """The openjd command (installed by `make test` through the farm extra); under CI a
    missing one fails the test instead of skipping it."""
    exe = Path(sys.executable).parent / "openjd"
    if exe.is_file():
        return str(exe)
    found = shutil.which("openjd")
    if found:
        return found
    msg = "openjd (openjd-cli) is not installed: make test installs the farm extra"
    if os.environ.get("CI"):
        pytest.fail(msg + " (CI is set: the OpenJD test must run)")
    pytest.skip(msg)


def test_the_openjd_template_checks_and_runs_like_one_process_run(tmp_path: Path) -> None:
    exe = openjd()
    template = tmp_path / "job.yaml"
    status, out, _err = run("farm", "template", "--shards", "3")
    assert status == 0
    template.write_text(out)
    check = subprocess.run([exe, "check", str(template)], capture_output=True, text=True)
    assert check.returncode == 0 and "passes validation" in check.stdout, check.stdout
    listing = tmp_path / "stages.txt"
    listing.write_text("".join(f"{STAGES / n}.usda\n" for n in ("gallery", "street", "office")))
    usdies_exe = Path(sys.executable).parent / "usdies"
    r = subprocess.run(
        [exe, "run", str(template), "-p", f"StageList={listing}",
         "-p", f"OutputFolder={tmp_path / 'farm'}", "-p", "Shards=3",
         "-p", f"UsdiesCommand={usdies_exe}"],
        capture_output=True, text=True, timeout=900)
    assert r.returncode == 0 and "Session ended successfully" in r.stdout, r.stdout[-3000:]
    assert "Chunks run: 3" in r.stdout                      # three tasks
    reports = sorted((tmp_path / "farm").glob("usdies-report.shard*.json"))
    assert len(reports) == 3 and all(json.loads(p.read_text())["ok"] for p in reports)
    status, _out, _err = run("process", *(f"{STAGES / n}.usda" for n in
                                          ("gallery", "street", "office")),
                             "-o", str(tmp_path / "one"), "-q")
    assert status == 0
    assert tree(tmp_path / "farm") == tree(tmp_path / "one")


def test_a_farm_task_from_python_is_the_cli_task(tmp_path: Path) -> None:
    """What a PDG Python Script TOP would call: run_shard, in this process."""
    listing, stages = studio_list(tmp_path)
    got = [r for i in (1, 2, 3) for r in run_shard(str(listing), str(tmp_path / "py"), (i, 3))]
    assert sorted(r.stage for r in got) == sorted(stages)
    assert sum(r.ok for r in got) == 9
    process(stages, str(tmp_path / "one"), progress=False)
    assert tree(tmp_path / "py") == tree(tmp_path / "one")
    text = job_template(shards=5, target="cycles", command="/opt/usdies/bin/usdies")
    assert "default: 5" in text and "default: cycles" in text and "/opt/usdies/bin/usdies" in text


@pytest.mark.parametrize("order", ["outside last", "outside first"])
def test_a_profile_outside_a_stages_roots_is_refused_whatever_read_it_before(
        tmp_path: Path, order: str) -> None:
    """Profiles are read once per process (one bake per distinct profile); the roots check of
    a stage was skipped for a profile an earlier stage of the run had read, so a stage that
    alone (or in another shard, or first) is refused was processed after a stage allowed to
    read the same file: the union of shards differed from one run."""
    from pxr import Usd, UsdLux

    from usdies.cli import main
    from usdies.usd.schema import BAKED, apply_photometric

    (tmp_path / "lib").mkdir()
    shutil.copyfile(ROOT / "stages" / "profiles" / "gallery_spot_15.ies",
                    tmp_path / "lib" / "spot.ies")
    (tmp_path / "sub").mkdir()
    for name, file in (("ok.usda", "./lib/spot.ies"), ("sub/outside.usda", "../lib/spot.ies")):
        stage = Usd.Stage.CreateNew(str(tmp_path / name))
        apply_photometric(UsdLux.SphereLight.Define(stage, "/L").GetPrim(), file=file)
        stage.GetRootLayer().Save()
    stages = [str(tmp_path / "ok.usda"), str(tmp_path / "sub" / "outside.usda")]
    if order == "outside first":
        stages.reverse()
    out = tmp_path / "out"
    assert main(["process", *stages, "-o", str(out), "-q"]) == 1
    ok, outside = (Usd.Stage.Open(str(out / n)) for n in ("ok.usda", "outside.usda"))
    assert ok.GetPrimAtPath("/L").GetAttribute(BAKED["intensity"]).Get() > 0
    assert outside.GetPrimAtPath("/L").GetAttribute(BAKED["intensity"]).Get() is None
