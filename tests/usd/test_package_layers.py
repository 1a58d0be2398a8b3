"""usdies package on stages layered as DCCs layer them, by the consumer's measure: the package
opened with USD composes every prim of the processed stage, with the same baked values at the
same times, resolves everything it names (USD's own validators), and re-processes to the same
intensities. UsdUtils' localisation (usd-core 26.11) loses three things that usdies mends
(usdies.usd.package._repair_localised): a sublayer's offset inside the input stage, and one
layer or profile reached by two asset paths (written once, the other name pointing nowhere,
or a second copy keeping an unlocalised path)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from pxr import Usd

from usdies.cli import main
from usdies.usd import schema as S
from usdies.usd.process import process_stage
from usdies.usd.validators import validate_stage

ROOT = Path(__file__).resolve().parents[2]
SPOT = ROOT / "stages" / "profiles" / "gallery_spot_15.ies"
META = 'defaultPrim = "World"\n    metersPerUnit = 1\n    upAxis = "Y"'
LAMP = f"""#usda 1.0
(
    {META.replace('"World"', '"Lamp"')}
)
def Xform "Lamp"
{{
    def SphereLight "Bulb" (
        prepend apiSchemas = ["PhotometricLightAPI"]
    )
    {{
        asset photometric:file = @./spot.ies@
    }}
}}
"""


PAIR = """#usda 1.0
(
    defaultPrim = "Pair"
)
def Xform "Pair"
{
    def Xform "B" (
        prepend references = @./lamp.usda@
    )
    {
    }
}
"""
"""A layer beside the rig that names it its own way (./lamp.usda)."""


def rig(folder: Path) -> None:
    """The lamp rig (lamp.usda, its spot.ies) and pair.usda beside it, in `folder`."""
    shutil.copyfile(SPOT, write(folder / "spot.ies", ""))
    write(folder / "lamp.usda", LAMP)
    write(folder / "pair.usda", PAIR)


def shot_of(path: Path, lamp: str, pair: str) -> Path:
    """A shot naming the rig as `lamp` (/World/A) and the pair beside it as `pair`
    (/World/P): one layer reached by two asset paths."""
    return write(path, f"""#usda 1.0
(
    {META}
)
def Xform "World"
{{
    def Xform "A" (
        prepend references = @{lamp}@
    )
    {{
    }}
    def Xform "P" (
        prepend references = @{pair}@
    )
    {{
    }}
}}
""")


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def lights(stage: Usd.Stage) -> dict[str, tuple[object, ...]]:
    """Each light's baked intensity (samples, or the default) and multiplier samples."""
    out: dict[str, tuple[object, ...]] = {}
    for prim in stage.Traverse(Usd.TraverseInstanceProxies()):
        a = prim.GetAttribute(S.BAKED["intensity"])
        if not a:
            continue
        m = prim.GetAttribute(S.MULTIPLIER)
        times = a.GetTimeSamples()
        out[str(prim.GetPath())] = (
            tuple((t, round(a.Get(t), 3)) for t in times) or round(a.Get(), 3),
            tuple((t, m.Get(t)) for t in m.GetTimeSamples()) if m else ())
    return out


def package_both_ways(src: Path, tmp_path: Path) -> dict[str, tuple[object, ...]]:
    """Process `src`, package it baked and with profiles, and check both packages against
    the processed stage; re-process the one with profiles. The processed stage's lights."""
    assert process_stage(str(src), str(tmp_path / "out")).ok
    processed = Usd.Stage.Open(str(tmp_path / "out" / src.name))
    want = lights(processed)
    prims = {str(p.GetPath()) for p in processed.TraverseAll()}
    assert want
    for k, extra in enumerate(([], ["--with-profiles"], ["--baked-only"])):
        pkg = tmp_path / f"p{k}.usdz"
        assert main(["package", str(tmp_path / "out" / src.name), "-o", str(pkg), *extra]) == 0
        stage = Usd.Stage.Open(str(pkg))
        assert {str(p.GetPath()) for p in stage.TraverseAll()} == prims
        assert lights(stage) == want, extra
        findings = validate_stage(stage, builtin=True)
        names = {f.GetName() for f in findings}
        # with IES files in it, USD's file-extension validator on them is the one exception
        assert names <= ({"UnsupportedFileExtensionInPackage"} if k < 2 else set()), names
    again = process_stage(str(tmp_path / "p1.usdz"), str(tmp_path / "again"))
    assert again.ok
    redone = Usd.Stage.Open(str(tmp_path / "again" / "p1.usda"))
    assert lights(redone) == want
    return want


def test_a_sublayer_offset_inside_the_input_survives_packaging(tmp_path: Path) -> None:
    shutil.copyfile(SPOT, write(tmp_path / "in/set/spot.ies", ""))
    write(tmp_path / "in/set/set.usda", f"""#usda 1.0
(
    {META}
)
def Xform "World"
{{
    def SphereLight "L" (
        prepend apiSchemas = ["PhotometricLightAPI"]
    )
    {{
        asset photometric:file = @./spot.ies@
        float photometric:multiplier.timeSamples = {{ 1: 1, 2: 2 }}
    }}
}}
""")
    src = write(tmp_path / "in/shot_v012.usda", f"""#usda 1.0
(
    {META}
    subLayers = [
        @./set/set.usda@ (offset = 100)
    ]
)
""")
    want = package_both_ways(src, tmp_path)
    samples, multiplier = want["/World/L"]
    assert [t for t, _ in samples] == [101.0, 102.0]          # type: ignore[union-attr]
    assert multiplier == ((101.0, 1.0), (102.0, 2.0))


def test_one_rig_named_by_two_paths_is_whole_in_the_package(tmp_path: Path) -> None:
    rig(tmp_path / "lib/rigs/lamp")
    src = shot_of(tmp_path / "shot/shot.usda", "../lib/rigs/lamp/lamp.usda",
                  "../lib/rigs/lamp/pair.usda")
    want = package_both_ways(src, tmp_path)
    assert set(want) == {"/World/A/Bulb", "/World/P/B/Bulb"}


def test_a_rig_by_search_path_and_by_its_own_folder(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """The shot names the rig by a search path (PXR_AR_DEFAULT_SEARCH_PATH), a layer beside
    the rig by ./: two copies of the rig, the second keeping ./spot.ies, which it did not
    hold."""
    from pxr import Ar

    rig(tmp_path / "lib/rigs/lamp")
    src = shot_of(tmp_path / "shot/shot.usda", "rigs/lamp/lamp.usda", "rigs/lamp/pair.usda")
    monkeypatch.setenv("PXR_AR_DEFAULT_SEARCH_PATH", str(tmp_path / "lib"))
    Ar.DefaultResolver.SetDefaultSearchPath([str(tmp_path / "lib")])
    try:
        want = package_both_ways(src, tmp_path)
    finally:
        Ar.DefaultResolver.SetDefaultSearchPath([])
    assert set(want) == {"/World/A/Bulb", "/World/P/B/Bulb"}


def test_kept_instances_package_without_a_dangling_reference(tmp_path: Path) -> None:
    """The wrapper of kept instances names the asset by another path than the input does
    (from the output folder): the package named a copy that was never written, and USD's
    MissingReferenceValidator failed it."""
    shutil.copyfile(SPOT, write(tmp_path / "in/asset/spot.ies", ""))
    write(tmp_path / "in/asset/lamp.usda", LAMP)
    src = write(tmp_path / "in/shot/shot.usda", f"""#usda 1.0
(
    {META}
)
def Xform "World"
{{
    def Xform "A" (
        instanceable = true
        prepend references = @../asset/lamp.usda@
    )
    {{
    }}
    def Xform "B" (
        instanceable = true
        prepend references = @../asset/lamp.usda@
    )
    {{
    }}
}}
""")
    want = package_both_ways(src, tmp_path)
    assert set(want) == {"/World/A/Bulb", "/World/B/Bulb"}
    stage = Usd.Stage.Open(str(tmp_path / "p0.usdz"))
    assert stage.GetPrimAtPath("/World/A").IsInstance()


def test_a_package_that_would_lose_prims_is_refused(tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """Whatever UsdUtils' localisation loses that the repairs do not mend is said, and no
    package is written (here the repairs are switched off on a stage they are needed for)."""
    import usdies.usd.package as package

    rig(tmp_path / "in/asset")
    src = shot_of(tmp_path / "in/shot/shot.usda", "../asset/lamp.usda", "../asset/pair.usda")
    assert process_stage(str(src), str(tmp_path / "out")).ok
    monkeypatch.setattr(package, "_repair_localised", lambda *args: None)
    pkg = tmp_path / "p.usdz"
    assert main(["package", str(tmp_path / "out" / "shot.usda"), "-o", str(pkg)]) == 1
    err = capsys.readouterr().err
    assert "cannot package the stage: the package would lose /World/A/Bulb" in err
    assert not pkg.exists() and not [p for p in tmp_path.iterdir() if ".usdies-tmp" in p.name]


def test_a_referenced_usdz_asset_goes_in_whole(tmp_path: Path) -> None:
    """A stage referencing a packaged asset (lamp.usdz, its profile inside): emptying the
    profile path inside that package raised USD's raw error out of the localisation."""
    from pxr import Sdf, UsdUtils

    shutil.copyfile(SPOT, write(tmp_path / "asset/spot.ies", ""))
    write(tmp_path / "asset/lamp.usda", LAMP)
    assert UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(str(tmp_path / "asset/lamp.usda")),
                                         str(tmp_path / "asset/lamp.usdz"))
    src = write(tmp_path / "shot/shot.usda", f"""#usda 1.0
(
    {META}
)
def Xform "World"
{{
    def Xform "A" (
        prepend references = @../asset/lamp.usdz@
    )
    {{
    }}
}}
""")
    want = package_both_ways(src, tmp_path)
    assert set(want) == {"/World/A/Bulb"}


def test_a_stage_that_was_not_processed_is_refused(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    shutil.copyfile(SPOT, write(tmp_path / "asset/spot.ies", ""))
    src = write(tmp_path / "asset/lamp.usda", LAMP)
    for extra in ([], ["--with-profiles"]):
        assert main(["package", str(src), "-o", str(tmp_path / "p.usdz"), *extra]) == 1
        err = capsys.readouterr().err
        assert "1 photometric light(s) carry no baked results (/Lamp/Bulb)" in err
        assert "package the output of usdies process" in err
    assert not (tmp_path / "p.usdz").exists()


def test_a_plain_ies_light_keeps_its_file_but_in_a_baked_only_package_where_it_is_said(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A UsdLux light shaped by an IES file but no photometric light: the default package
    carries the file it names, as it carries the photometric lights' renderer-facing files;
    a --baked-only package leaves IES files out, with a warning naming it."""
    rig(tmp_path / "asset")
    src = write(tmp_path / "shot.usda", f"""#usda 1.0
(
    {META}
)
def Xform "World"
{{
    def Xform "A" (
        prepend references = @./asset/lamp.usda@
    )
    {{
    }}
    def SphereLight "Plain" (
        prepend apiSchemas = ["ShapingAPI"]
    )
    {{
        asset inputs:shaping:ies:file = @./asset/spot.ies@
    }}
}}
""")
    assert process_stage(str(src), str(tmp_path / "out")).ok
    assert main(["package", str(tmp_path / "out" / "shot.usda"), "-o",
                 str(tmp_path / "b.usdz"), "--baked-only"]) == 0
    err = capsys.readouterr().err
    assert "warning:" in err and "1 UsdLux light(s) shaped by an IES file" in err
    assert "(/World/Plain) lose it in the baked-only package" in err
    assert "1 photometric light(s) carry only their baked results" in err
    for k, extra in enumerate(([], ["--with-profiles"])):
        pkg = tmp_path / f"p{k}.usdz"
        assert main(["package", str(tmp_path / "out" / "shot.usda"), "-o", str(pkg),
                     *extra]) == 0
        assert "warning:" not in capsys.readouterr().err
        packed = Usd.Stage.Open(str(pkg))
        ies = packed.GetPrimAtPath("/World/Plain").GetAttribute("inputs:shaping:ies:file").Get()
        assert ies.resolvedPath.startswith(f"{pkg}[") and ies.resolvedPath.endswith(".ies]")
