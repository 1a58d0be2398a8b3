"""Value clips that are FIFOs (or name one), every placement that once blocked a command for
good: each is refused before USD (or UsdUtils, behind usdies package and USD's validators)
opens it, with an error naming the FIFO, and the batch goes on. Each command runs as a
subprocess with a timeout: a hang fails the test instead of blocking the suite."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PROFILE = ROOT / "stages" / "profiles" / "gallery_spot_15.ies"
USDIES = [sys.executable, "-m", "usdies"]
TIMEOUT = float(os.environ.get("USDIES_TEST_FIFO_TIMEOUT", "60"))   # a few seconds each

LIGHT = '''    def SphereLight "L0" (
        prepend apiSchemas = ["PhotometricLightAPI"]
    )
    {
        asset photometric:file = @./profiles/spot.ies@
    }
'''


def _stage(path: Path, inner: str = "") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    (path.parent / "profiles").mkdir(exist_ok=True)
    shutil.copyfile(PROFILE, path.parent / "profiles" / "spot.ies")
    path.write_text(f'#usda 1.0\n(\n    defaultPrim = "World"\n)\n\ndef Xform "World"\n{{\n'
                    f"{LIGHT}{inner}}}\n")
    return path


def _layer(path: Path, body: str = 'over "Lamp"\n{\n    double x.timeSamples = {0: 1}\n}\n',
           meta: str = "") -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"#usda 1.0\n{f'({meta})' if meta else ''}\n{body}")


def _clips(fields: str, name: str = "Anim", spec: str = "def") -> str:
    return (f'{spec} Xform "{name}" (\n    clips = {{\n        dictionary default = {{\n'
            f'            string primPath = "/Lamp"\n{fields}        }}\n    }}\n)\n{{\n}}\n')


def _paths(*paths: str) -> str:
    return ("            asset[] assetPaths = [" + ", ".join(f"@{p}@" for p in paths) + "]\n"
            "            double2[] active = [(0, 0), (5, 1)]\n")


def _template(template: str) -> str:
    return (f'            string templateAssetPath = "{template}"\n'
            "            double templateStartTime = 1\n            double templateEndTime = 3\n"
            "            double templateStride = 1\n")


def _indent(text: str) -> str:
    return "".join(f"    {line}\n" for line in text.splitlines())


def _build(case: str, d: Path) -> Path:
    """The stage of `case` in `d` (d/shot.usda), every file regular; returns the file that is
    to become a FIFO."""
    clips = d / "clips"
    _layer(clips / "lamp.1.usda")
    fifo = d / "other" / "sub.usda"
    two = _paths("./clips/lamp.1.usda", "./clips/lamp.2.usda")
    inner = _indent(_clips(two))
    if case == "a search-path template":
        fifo = clips / "lamp.2.usda"
        inner = _indent(_clips(_template("clips/lamp.#.usda")))
    elif case == "a search-path template in a referenced layer":
        fifo = d / "assets" / "clips" / "lamp.2.usda"
        _layer(d / "assets" / "clips" / "lamp.1.usda")
        _layer(d / "assets" / "ref.usda", _clips(_template("clips/lamp.#.usda")),
               meta='defaultPrim = "Anim"')
        inner = ('    def Xform "Inst" (\n        references = @./assets/ref.usda@\n    )\n'
                 '    {\n    }\n')
    elif case == "a clip layer's sublayer":
        _layer(clips / "lamp.2.usda", meta="subLayers = [@../other/sub.usda@]")
    elif case == "a clip layer's reference":
        _layer(clips / "lamp.2.usda",
               'over "Lamp" (\n    references = @../other/sub.usda@\n)\n{\n}\n')
    elif case == "a clip layer's payload":
        _layer(clips / "lamp.2.usda",
               'over "Lamp" (\n    payload = @../other/sub.usda@\n)\n{\n}\n')
    elif case == "a clip layer's own clips":
        _layer(d / "other" / "ok.usda")
        _layer(clips / "lamp.2.usda", _clips(_paths("../other/ok.usda", "../other/sub.usda"),
                                              name="Lamp", spec="over"))
    elif case == "a layer asset value in a clip layer":
        _layer(clips / "lamp.2.usda", 'over "Lamp"\n{\n    asset a = @../other/sub.usda@\n}\n')
    elif case == "a binary clip layer's sublayer":
        from pxr import Sdf

        _layer(clips / "tmp.usda", meta="subLayers = [@../other/sub.usda@]")
        Sdf.Layer.FindOrOpen(str(clips / "tmp.usda")).Export(str(clips / "lamp.2.usdc"))
        (clips / "tmp.usda").unlink()
        inner = _indent(_clips(_paths("./clips/lamp.1.usda", "./clips/lamp.2.usdc")))
    elif case == "a clip layer's sublayer's sublayer":
        _layer(d / "other" / "mid.usda", meta="subLayers = [@./sub.usda@]")
        _layer(clips / "lamp.2.usda", meta="subLayers = [@../other/mid.usda@]")
    elif case == "a manifest's sublayer":
        _layer(clips / "manifest.usda", meta="subLayers = [@../other/sub.usda@]")
        inner = _indent(_clips(_paths("./clips/lamp.1.usda") +
                               "            asset manifestAssetPath = @./clips/manifest.usda@\n"))
    elif case == "a template frame's sublayer":
        _layer(clips / "lamp.2.usda", meta="subLayers = [@../other/sub.usda@]")
        inner = _indent(_clips(_template("./clips/lamp.#.usda")))
    elif case == "a layer asset value in the stage":
        inner = '    def Xform "A"\n    {\n        asset a = @./other/sub.usda@\n    }\n'
    _stage(d / "shot.usda", inner)
    if not fifo.exists():
        _layer(fifo)
    return fifo


def _run(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*USDIES, *argv], capture_output=True, text=True, timeout=TIMEOUT,
                          check=False)


@pytest.mark.parametrize("case", [
    "a search-path template",                 # blocked every command
    "a search-path template in a referenced layer",
    "a clip layer's sublayer",                # these blocked usdies validate and package
    "a clip layer's reference",
    "a clip layer's payload",
    "a clip layer's own clips",
    "a layer asset value in a clip layer",
    "a binary clip layer's sublayer",
    "a clip layer's sublayer's sublayer",
    "a manifest's sublayer",
    "a template frame's sublayer",
    "a layer asset value in the stage",
])
def test_a_fifo_a_value_clip_reaches_is_refused_and_never_blocks(tmp_path: Path,
                                                                 case: str) -> None:
    d = tmp_path / "shot"
    fifo = _build(case, d)
    bad = d / "shot.usda"
    r = _run("process", str(bad), "-o", str(d / "out"), "-q")   # (to package)
    assert r.returncode == 0, r.stderr
    fifo.unlink()
    os.mkfifo(fifo)   # nobody ever writes: opening it for reading would block for good
    v = _run("validate", str(bad))   # (UsdUtils, behind USD's validators, follows clips)
    assert v.returncode == 1 and f"{fifo}: is not a regular file" in v.stderr, v.stderr
    p = _run("package", str(d / "out" / "shot.usda"), "-o", str(tmp_path / "p.usdz"))
    assert p.returncode == 1 and f"{fifo}: is not a regular file" in p.stderr, p.stderr
    good = _stage(tmp_path / "other" / "good.usda")
    r = _run("process", str(bad), str(good), "-o", str(tmp_path / "out"), "-q",
             "--report", str(tmp_path / "r.json"))
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert f"{fifo}: is not a regular file" in r.stderr, r.stderr
    doc = json.loads((tmp_path / "r.json").read_text())
    assert [s["error"] is None for s in doc["stages"]] == [False, True]   # the batch went on
    assert (tmp_path / "out" / "good.usda").is_file()
    assert not (tmp_path / "p.usdz").exists()
