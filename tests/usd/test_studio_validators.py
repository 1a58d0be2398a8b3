"""The validators a studio runs, on what usdies ships and writes: USD's usdchecker and NVIDIA's
Omniverse Asset Validator (``omni_asset_validate``, Apache-2.0, the ``dev`` extra) report no
finding on the example stages (``stages/*.usda``), on what ``usdies process`` writes from them
(each root layer ``NAME.usda`` and override layer ``NAME.photometric.usda``) and on the package
``usdies package OUT/gallery.usda`` writes.

The one documented exception: a package that carries IES files gets USD's usdz file-type
finding for each (``FileExtensionValidator.UnsupportedFileExtensionInPackage``: ``.ies`` is not
a core usdz type, though UsdLux itself names IES files); nothing else is allowed.

usd-core (26.11) ships no ``usdchecker`` program and no ``UsdUtils.ComplianceChecker``, so
:data:`USDCHECKER` does what ``pxr/usdValidation/bin/usdchecker/usdchecker.cpp`` does: every
registered validator but ``RootPackageValidator``, on the stage as it opens and then under each
variant selection of each prim with variant sets (usdchecker's walk, its 1000-run limit). Both
validators run as subprocesses, as a studio runs them: with stock USD (``PXR_PLUGINPATH_NAME``
cleared, so neither sees usdies' plugin); usdchecker runs a second time with usdies' schema
plugin on the path (USD's validators then know PhotometricLightAPI: its attributes' types are
checked), leaving usdies' own validators out (``usdies validate`` runs those). Findings are
read as JSON (the usdchecker script's, ``omni_asset_validate --json-output``), so a failure
prints the list of findings itself.

Under CI a missing validator fails the tests instead of skipping them.
"""

from __future__ import annotations

import io
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from machine import need

from usdies.cli import main

ROOT = Path(__file__).resolve().parents[2]
STAGES = ("gallery", "street", "office")

USDCHECKER = r"""
import json, sys
from pxr import Usd, UsdValidation

skip_prefix = sys.argv[1]          # validators of this plugin are left out ("" : none)
LIMIT = 1000                       # usdchecker's default variant validation limit
registry = UsdValidation.ValidationRegistry()
names = [m.name for m in registry.GetAllValidatorMetadata()
         if m.name != "usdUtilsValidators:RootPackageValidator"
         and not (skip_prefix and m.name.startswith(skip_prefix))]
ctx = UsdValidation.ValidationContext(registry.GetOrLoadValidatorsByName(sorted(names)))


def site(s):
    if s.IsProperty():
        return str(s.GetProperty().GetPath())
    if s.IsPrim():
        return str(s.GetPrim().GetPath())
    return s.GetLayer().identifier if s.GetLayer() else ""


def findings(stage, variants):
    return [{"type": str(e.GetType()).rsplit(".", 1)[-1], "id": e.GetIdentifier(),
             "message": e.GetMessage(), "sites": [site(s) for s in e.GetSites()],
             "variants": variants} for e in ctx.Validate(stage)]


def walk(stage, prim, chosen, visited, out, runs):
    sets = prim.GetVariantSets()
    for name in sets.GetNames():
        if runs[0] >= LIMIT or name in visited:
            continue
        visited.add(name)
        vset = sets.GetVariantSet(name)
        for variant in [*vset.GetVariantNames(), ""]:
            if runs[0] >= LIMIT:
                break
            vset.SetVariantSelection(variant)
            chosen.append(f"{name}:{variant}")
            out += findings(stage, f"{prim.GetPath()} {','.join(chosen)}")
            runs[0] += 1
            walk(stage, prim, chosen, visited, out, runs)
            chosen.pop()
        vset.ClearVariantSelection()
        visited.discard(name)


result = {"validators": len(names)}
for path in sys.argv[2:]:
    try:
        stage = Usd.Stage.Open(path)
    except Exception as exc:          # usdchecker: "Failed to open stage", a failure
        result[path] = [{"type": "Error", "id": "open", "message": str(exc), "sites": [],
                         "variants": ""}]
        continue
    out = findings(stage, "")
    runs = [0]
    with Usd.EditContext(stage, stage.GetSessionLayer()):
        for p in [p.GetPath() for p in stage.Traverse() if p.HasVariantSets()]:
            walk(stage, stage.GetPrimAtPath(p), [], set(), out, runs)
    result[path] = out
print(json.dumps(result))
"""
"""usdchecker through the UsdValidation framework: argv = skip prefix, then the stages."""

IES_IN_USDZ = re.compile(r"File '[^']*\.ies' in package '[^']*' has an unknown unsupported "
                         r"extension 'ies'\.", re.IGNORECASE)


def ies_in_usdz(finding: dict[str, Any]) -> bool:
    """The documented exception: USD's usdz file-type finding on an .ies file of a package."""
    return (finding.get("id") == "usdUtilsValidators:FileExtensionValidator."
            "UnsupportedFileExtensionInPackage"
            and IES_IN_USDZ.fullmatch(finding.get("message", "")) is not None)


def stock_env(plugins: str | None = None) -> dict[str, str]:
    """The environment the validators run in: stock USD (no PXR_PLUGINPATH_NAME) or
    `plugins` as the only plugin path."""
    env = {k: v for k, v in os.environ.items() if k != "PXR_PLUGINPATH_NAME"}
    if plugins:
        env["PXR_PLUGINPATH_NAME"] = plugins
    return env


def omni_validate() -> str:
    """The omni_asset_validate command (the dev extra); skips, or fails under CI, without it."""
    exe = Path(sys.executable).parent / "omni_asset_validate"
    found = str(exe) if exe.is_file() else shutil.which("omni_asset_validate")
    need(found is not None, "omni_asset_validate (omniverse-asset-validator) is not installed: "
         "make test installs the dev extra")
    assert found is not None
    return found


def usdies(*argv: str) -> None:
    """Run the usdies command line; it must succeed."""
    out, err = io.StringIO(), io.StringIO()
    status = main(list(argv), stdout=out, stderr=err)
    assert status == 0, f"usdies {' '.join(argv)}: exit {status}\n{out.getvalue()}{err.getvalue()}"


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The example stages, processed into a temporary folder, and the gallery's package:
    name -> path (``gallery``, ``gallery.photometric``, ..., ``gallery.usdz``)."""
    tmp = tmp_path_factory.mktemp("studio")
    out = tmp / "out"
    stages = [str(ROOT / "stages" / f"{s}.usda") for s in STAGES]
    usdies("process", *stages, "-o", str(out), "-q")
    package = tmp / "gallery.usdz"
    usdies("package", str(out / "gallery.usda"), "-o", str(package))
    paths = {"gallery.usdz": package}
    for s in STAGES:
        paths[s] = out / f"{s}.usda"
        paths[f"{s}.photometric"] = out / f"{s}.photometric.usda"
    assert all(p.is_file() for p in paths.values()), paths
    return paths


def shown(found: Any) -> str:
    """Findings as the failure message shows them, one a line."""
    return "\n" + "\n".join(json.dumps(f) for f in found or [])


def all_paths(written: dict[str, Path]) -> list[Path]:
    return [*(ROOT / "stages" / f"{s}.usda" for s in STAGES), *written.values()]


def run_usdchecker(paths: list[Path], plugins: str | None) -> dict[str, Any]:
    try:
        import pxr.UsdValidation  # noqa: F401
    except ImportError:
        need(False, "usd-core without UsdValidation (usdchecker's framework): make test "
             "installs the usd extra")
    r = subprocess.run([sys.executable, "-c", USDCHECKER, "usdies" if plugins else "",
                        *map(str, paths)], capture_output=True, text=True, timeout=300,
                       env=stock_env(plugins), cwd=ROOT)
    assert r.returncode == 0, r.stderr[-3000:]
    found: dict[str, Any] = json.loads(r.stdout)
    assert found["validators"] > 20, found["validators"]   # USD's own: 29 in usd-core 26.11
    return found


@pytest.fixture(scope="module")
def usdchecker(written: dict[str, Path]) -> dict[str, Any]:
    """usdchecker's findings on every path, stock USD: path -> list of findings."""
    return run_usdchecker(all_paths(written), None)


@pytest.fixture(scope="module")
def usdchecker_schema(written: dict[str, Path]) -> dict[str, Any]:
    """The same with usdies' schema plugin registered (usdies' own validators left out)."""
    from usdies.usd.schema import plugin_folder

    return run_usdchecker(all_paths(written), str(plugin_folder()))


def omni(path: Path, tmp: Path) -> list[dict[str, Any]]:
    """The Omniverse Asset Validator's findings on `path`: every issue of every rule, each
    {severity, rule, message, at}."""
    report = tmp / (path.name + ".omni.json")
    r = subprocess.run([omni_validate(), str(path), "--json-output", str(report)],
                       capture_output=True, text=True, timeout=300, env=stock_env(), cwd=ROOT)
    assert report.is_file(), f"no JSON report (exit {r.returncode}): {r.stderr[-3000:]}"
    doc = json.loads(report.read_text())
    issues = [{"severity": i.get("severity"), "rule": (i.get("rule") or {}).get("name"),
               "message": i.get("message"), "at": (i.get("at") or {}).get("path")}
              for rule in doc["rules"] for i in rule["issues"]]
    assert (doc["status"] == "PASS") == (not issues), doc["status"]
    return issues


DOCUMENTED = {"DanglingOverPrimChecker"}
"""The one finding an override layer read alone may have: every prim of it is an `over` (of
/World and each light), which is what an override layer is; composed under the processed
stage's root, as every consumer reads it, nothing dangles (the root layer's own run finds
nothing)."""
OUTPUTS = [*(pytest.param(s, id=s) for s in STAGES),
           *(pytest.param(f"{s}.photometric", id=f"{s}.photometric") for s in STAGES)]


def assert_none(name: str, found: list[dict[str, Any]]) -> None:
    """No finding; on an override layer, only the DOCUMENTED one."""
    if name.endswith(".photometric"):
        found = [f for f in found if (f.get("id") or f.get("rule")) not in DOCUMENTED]
    assert found == [], shown(found)


@pytest.mark.parametrize("name", STAGES)
def test_usdchecker_passes_the_example_stage(name: str, usdchecker: dict[str, Any],
                                             usdchecker_schema: dict[str, Any]) -> None:
    path = str(ROOT / "stages" / f"{name}.usda")
    assert usdchecker[path] == [], shown(usdchecker[path])
    assert usdchecker_schema[path] == [], shown(usdchecker_schema[path])


@pytest.mark.parametrize("name", OUTPUTS)
def test_usdchecker_passes_the_processed_output(name: str, written: dict[str, Path],
                                                usdchecker: dict[str, Any],
                                                usdchecker_schema: dict[str, Any]) -> None:
    path = str(written[name])
    assert_none(name, usdchecker[path])
    assert_none(name, usdchecker_schema[path])


def test_usdchecker_passes_the_package_but_for_its_ies_files(
        written: dict[str, Path], usdchecker: dict[str, Any],
        usdchecker_schema: dict[str, Any]) -> None:
    path = str(written["gallery.usdz"])
    for found in (usdchecker[path], usdchecker_schema[path]):
        others = [f for f in found if not ies_in_usdz(f)]
        assert others == [], shown(others)


@pytest.mark.parametrize("name", STAGES)
def test_omni_asset_validator_passes_the_example_stage(name: str, tmp_path: Path) -> None:
    found = omni(ROOT / "stages" / f"{name}.usda", tmp_path)
    assert found == [], shown(found)


@pytest.mark.parametrize("name", OUTPUTS)
def test_omni_asset_validator_passes_the_processed_output(name: str, written: dict[str, Path],
                                                          tmp_path: Path) -> None:
    assert_none(name, omni(written[name], tmp_path))


def test_omni_asset_validator_passes_the_package(written: dict[str, Path],
                                                 tmp_path: Path) -> None:
    """No exception here: the validator's usdz rule is USD's UsdzPackageValidator (compression
    and alignment of the members), which does not judge file types."""
    found = omni(written["gallery.usdz"], tmp_path)
    assert found == [], shown(found)


def test_the_ies_exception_is_exactly_the_file_type_finding() -> None:
    """The allowance matches USD's message on an .ies member, and nothing near it."""
    rule = "usdUtilsValidators:FileExtensionValidator.UnsupportedFileExtensionInPackage"
    ok = {"id": rule, "message": "File 'textures/a.ies' in package '/x/g.usdz' has an unknown "
                                 "unsupported extension 'ies'."}
    assert ies_in_usdz(ok)
    assert not ies_in_usdz({**ok, "message": ok["message"].replace("ies", "abc")})
    assert not ies_in_usdz({**ok, "message": ok["message"].replace(".ies'", ".ldt'")})
    assert not ies_in_usdz({**ok, "id": "usdUtilsValidators:UsdzPackageValidator.Compressed"})
    assert not ies_in_usdz({"severity": "FAILURE", "rule": "UsdzPackageValidator",
                            "message": ok["message"]})
