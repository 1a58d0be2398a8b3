"""The install claim: with numpy alone, usdies imports, reads profiles and integrates them.

The core (the readers in usdies/formats/, usdies/profile.py, usdies/photometry/, and the bake's
work up to the write) imports nothing beyond numpy; fastnumbers (a faster number conversion,
with a numpy fallback), scipy (the Sobol flux method), colour-science, OpenImageIO (writing
images), tqdm and pxr are imported where they are used, and a missing one is named by a
:class:`usdies.errors.MissingDependencyError` (a UsdiesError and an ImportError) when
something needs it.

This module builds, once per session, a virtual environment holding numpy alone in a temporary
folder, without pip and offline: ``venv`` without pip, numpy's installed files copied from this
interpreter's own installation (the same build, so the numbers compare bit for bit), and usdies
as a wheel would install it, the packages and package data that pyproject.toml's
``[tool.setuptools]`` lists copied from this checkout (so a package missing from that list
fails here). There it imports usdies, reads the example IES and EULUMDAT profiles, computes
fluxes, intensities (linear and cubic), beam angles, type A/B resampling and the bake's choice,
and requires the very numbers that this environment's Python (every dependency installed)
computes by the same code, ``sys.modules`` free of every optional dependency, and clear errors
where one is needed (a texture bake without OpenImageIO, the Sobol method without scipy). Under
this environment's Python the same work must not import scipy, colour, OpenImageIO or tqdm
either. About 4 seconds: the environment in a quarter of one, the two runs in the rest.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import venv
from importlib.metadata import distribution
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
OPTIONAL = ("fastnumbers", "scipy", "colour", "OpenImageIO", "pxr", "tqdm")
"""Import names of the dependencies beyond numpy (colour is colour-science's)."""

PROBE = r'''
import json, sys
from dataclasses import asdict

import numpy as np

import usdies
from usdies import PhotometricType, make_profile, read_profile
from usdies.bake import choose_bake
from usdies.photometry import (as_type_c, beam_angles, intensity, intensity_at, lamp_flux,
                               luminaire_flux, luminous_flux, mean_over_c, projected_flux)


def numbers(paths):
    """Every figure the core computes with numpy alone, JSON-ready."""
    out = {}
    dirs = np.random.default_rng(7).normal(size=(64, 3))
    profiles = [(p, read_profile(p)) for p in paths]
    v = np.array([-90.0, -60.0, -30.0, 0.0, 30.0, 60.0, 90.0])
    h = np.array([-90.0, -45.0, 0.0, 45.0, 90.0])
    table = 1000.0 * np.cos(np.radians(h))[:, None] ** 2 * np.cos(np.radians(v))[None, :] ** 4
    profiles.append(("type B", make_profile(v, h, table, photometric_type=PhotometricType.B)))
    for name, p in profiles:
        r = {}
        for interp in ("linear", "cubic"):
            r[interp + " flux"] = asdict(luminous_flux(p, interpolation=interp))
            r[interp + " intensity"] = intensity(p, dirs, interpolation=interp).tolist()
            r[interp + " beam"] = [asdict(beam_angles(p, f, interpolation=interp))
                                   for f in (0.5, 0.1)]
        r["monte-carlo"] = asdict(luminous_flux(p, "monte-carlo", samples=4096))
        r["stratified"] = asdict(luminous_flux(p, "stratified", samples=4096))
        r["projected"] = projected_flux(p)
        r["declared"] = [lamp_flux(p), luminaire_flux(p)]
        c = as_type_c(p, step=2.0)
        r["type C"] = [c.candela.tolist(), c.vertical_angles.tolist(),
                       c.horizontal_angles.tolist(), asdict(luminous_flux(c))]
        r["mean over C"] = mean_over_c(c).tolist()
        r["intensity_at"] = intensity_at(p, [0.0, 45.0, 90.0], [0.0, 10.0, 60.0]).tolist()
        choice, texels = choose_bake(p)
        r["bake"] = [asdict(choice), texels.tolist()]
        out[str(name)] = r
    return json.loads(json.dumps(out))


def refusals(profile_path, image_path):
    """What needs a missing dependency: the exception's class, bases and message."""
    p = read_profile(profile_path)
    out = {}
    for what, call in (("bake", lambda: usdies.bake_profile(p, image_path)),
                       ("sobol", lambda: luminous_flux(p, "sobol"))):
        try:
            call()
            out[what] = None
        except Exception as exc:
            out[what] = [type(exc).__name__, isinstance(exc, usdies.UsdiesError),
                         isinstance(exc, ImportError), str(exc)]
    return out


if __name__ == "__main__":
    paths, image = json.loads(sys.argv[1]), sys.argv[2]
    result = {"numbers": numbers(paths)}
    result["core modules"] = sorted({name.split(".")[0] for name in sys.modules})
    result["refusals"] = refusals(paths[0], image)
    import sysconfig
    site = sysconfig.get_paths()["purelib"]
    result["installed"] = sorted({name.split(".")[0] for name, m in list(sys.modules.items())
                                  if (getattr(m, "__file__", None) or "").startswith(site)})
    result["modules"] = sorted({name.split(".")[0] for name in sys.modules})
    print(json.dumps(result))
'''


def _copy_numpy(site: Path) -> None:
    """numpy's installed files (its RECORD), copied from this interpreter's installation."""
    dist = distribution("numpy")
    for f in dist.files or ():
        if f.parts[0] == "..":                       # scripts beside the environment: f2py
            continue
        src = Path(str(dist.locate_file(f)))
        if src.is_file():
            dst = site / f
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dst)


def _copy_usdies(site: Path) -> None:
    """usdies as its wheel installs it: the packages and package data pyproject.toml lists."""
    import tomllib

    setup = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = setup.get("package-dir", {})
    data = setup.get("package-data", {})
    for package in setup["packages"]:
        src = ROOT / folders.get(package, package.replace(".", "/"))
        dst = site / package.replace(".", "/")
        dst.mkdir(parents=True, exist_ok=True)
        files = [*src.glob("*.py"), *(f for g in data.get(package, ()) for f in src.glob(g))]
        for f in files:
            target = dst / f.relative_to(src)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(f, target)


@pytest.fixture(scope="session")
def numpy_only(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The Python of a fresh virtual environment holding numpy and usdies alone."""
    if sys.platform == "win32":
        pytest.skip("the numpy-only environment is built for POSIX layouts")
    pytest.importorskip("tomllib")
    env = tmp_path_factory.mktemp("numpy-only")
    venv.EnvBuilder(with_pip=False, symlinks=True).create(env)
    site = Path(sysconfig.get_path("purelib", vars={"base": str(env), "platbase": str(env)}))
    _copy_numpy(site)
    _copy_usdies(site)
    return env / "bin" / "python"


def _probe(python: Path, paths: list[str], image: Path) -> dict[str, Any]:
    """Run PROBE under `python`, isolated (no PYTHONPATH, no user site, not this checkout)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    done = subprocess.run([str(python), "-I", "-c", PROBE, json.dumps(paths), str(image)],
                          capture_output=True, text=True, cwd=image.parent, env=env,
                          timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    out: dict[str, Any] = json.loads(done.stdout)
    return out


def test_numpy_alone_reads_and_integrates_with_the_same_numbers(numpy_only: Path,
                                                                tmp_path: Path) -> None:
    """With numpy alone usdies imports, reads an IES and a EULUMDAT profile (and the other
    example profiles), integrates, samples, resamples and chooses a bake, to the very numbers
    of this environment (which has every dependency); no optional module is imported, and
    what needs one names it."""
    paths = [str(p) for p in sorted((ROOT / "stages" / "profiles").iterdir())]
    assert {Path(p).suffix for p in paths} >= {".ies", ".ldt"}
    (tmp_path / "alone").mkdir()
    (tmp_path / "here").mkdir()
    alone = _probe(numpy_only, paths, tmp_path / "alone" / "texture.png")
    here = _probe(Path(sys.executable), paths, tmp_path / "here" / "texture.png")

    assert alone["numbers"] == here["numbers"]
    assert alone["installed"] == ["numpy", "usdies"], alone["installed"]   # from site-packages
    assert not set(OPTIONAL) & set(alone["modules"]), alone["modules"]
    # and where every dependency is installed, the same work imports none of those used
    # elsewhere (fastnumbers converts the numbers read; importing usdies registers the USD
    # schema through pxr.Plug where pxr is installed)
    lazy = set(OPTIONAL) - {"fastnumbers", "pxr"}
    assert not lazy & set(here["core modules"]), here["core modules"]

    bake, sobol = alone["refusals"]["bake"], alone["refusals"]["sobol"]
    assert bake[:3] == ["MissingDependencyError", True, True], bake
    assert "OpenImageIO" in bake[3] and "pip install OpenImageIO" in bake[3], bake
    assert "baking a texture" in bake[3], bake
    assert not (tmp_path / "alone" / "texture.png").exists()
    assert sobol[:3] == ["MissingDependencyError", True, True], sobol
    assert "pip install scipy" in sobol[3] and "sobol" in sobol[3], sobol
    assert here["refusals"] == {"bake": None, "sobol": None}
