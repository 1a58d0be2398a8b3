"""What the command line refuses, it refuses before anything is written, and says once."""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import pytest
from pxr import Sdf

from usdies.cli import main
from usdies.usd import schema as S

ROOT = Path(__file__).resolve().parents[2]


def _stage(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(ROOT / "stages" / "profiles" / "gallery_spot_15.ies", folder / "spot.ies")
    layer = Sdf.Layer.CreateNew(str(folder / "shot.usda"))
    spec = Sdf.PrimSpec(layer, "Spot", Sdf.SpecifierDef, "SphereLight")
    spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=[S.API_NAME]))
    Sdf.AttributeSpec(spec, S.FILE, Sdf.ValueTypeNames.Asset).default = \
        Sdf.AssetPath("./spot.ies")
    layer.Save()
    return folder / "shot.usda"


def _run(*argv: str) -> tuple[int, str]:
    err = io.StringIO()
    code = main(list(argv), stdout=io.StringIO(), stderr=err)
    return code, err.getvalue()


@pytest.mark.parametrize("overwrite", [False, True])
def test_a_report_path_that_is_a_folder_is_refused_before_processing(
        tmp_path: Path, overwrite: bool) -> None:
    stage = _stage(tmp_path / "in")
    (tmp_path / "reports").mkdir()
    code, err = _run("process", str(stage), "-o", str(tmp_path / "out"), "-q",
                     "--report", str(tmp_path / "reports"),
                     *(["--overwrite"] if overwrite else []))
    assert code == 1 and "is a directory" in err
    assert not (tmp_path / "out").exists()      # nothing processed, nothing written


def test_a_report_over_an_input_stage_is_refused_before_processing(tmp_path: Path) -> None:
    stage = _stage(tmp_path / "in")
    before = stage.read_bytes()
    code, err = _run("process", str(stage), "-o", str(tmp_path / "out"), "-q",
                     "--report", str(stage), "--overwrite")
    assert code == 1 and "is a layer of an input stage" in err
    assert stage.read_bytes() == before and not (tmp_path / "out").exists()


def test_render_stage_names_a_missing_stage_once(tmp_path: Path) -> None:
    missing = str(tmp_path / "missing.usda")
    code, err = _run("render", "stage", missing, "-o", str(tmp_path / "view.png"))
    assert code == 1 and f"{missing}: {missing}" not in err and err.count(f"{missing}:") == 1, err


def test_blender_samples_must_be_positive(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["blender", str(tmp_path / "s.usda"), "-o", str(tmp_path / "s.blend"),
                 "--samples", "0"])   # a usage error
    assert code == 2 and "expected at least 1" in capsys.readouterr().err


def test_validate_says_a_stage_it_cannot_open_as_an_error(tmp_path: Path) -> None:
    missing = str(tmp_path / "missing.usda")
    code, err = _run("validate", missing)
    assert code == 1 and err.startswith(f"error: {missing}"), err
