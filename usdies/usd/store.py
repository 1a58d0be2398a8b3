"""The content-addressed texture store: each distinct profile and bake settings baked once.

Textures live in ``<output>/textures/`` named by a hash of the profile's bytes (and of its
TILT=<file> companion's), the bake settings and the usdies version, so equal inputs map to
one file whatever the light, the stage or the run, and several runs sharing one output folder
write the same bytes. A texture already in the store is reused when its metadata say it is a
complete usdies bake of the same profile; anything else is baked again (atomically replacing
it).
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
from dataclasses import dataclass

from .._atomic import remove_stale_temporaries
from .._version import __version__
from ..bake import BakeResult, bake_profile
from ..errors import UsdiesError
from ..formats import write_ies
from ..profile import PhotometricProfile
from .assets import check_roots, parse_profile, profile_sha256, read_asset
from .interop import Target
from .ledger import claim
from .renderer_files import reader_flux, renderer_profile

__all__ = ["RendererFile", "TextureStore", "prepare_output"]

BakeKey = tuple[str, str, float]
"""(profile key, layout, tolerance): what a texture is baked from (the key: see
:meth:`TextureStore.profile_bytes`)."""


@dataclass(frozen=True)
class RendererFile:
    """A profile written for a target's renderers (see
    :func:`usdies.usd.renderer_files.renderer_profile`), in the store."""

    path: str
    """The LM-63-2002 file."""
    flux: float
    """Its luminous flux as the target's renderers read it (:func:`usdies.usd.renderer_files.
    reader_flux`), lumens (lm)."""
    projected: float
    """Its cos-weighted flux over the front hemisphere as they read it, lumens (lm)."""


class TextureStore:
    """Bakes each distinct (profile bytes, layout, tolerance) once per process into
    ``<outdir>/textures`` and remembers the results (and the errors)."""

    def __init__(self, outdir: str) -> None:
        self.outdir = outdir
        """The output folder the store is in (its ledger says what usdies wrote there)."""
        self.textures = os.path.join(outdir, "textures")
        """The store's folder."""
        self.overwrite = False
        """Replace files in the store's way that usdies did not write (see :mod:`.ledger`);
        set per stage."""
        self.roots: tuple[str, ...] | None = None
        """Folders profiles may be read from (None: anywhere); set per stage."""
        self.baked = 0
        """Textures baked (not reused) so far."""
        self._results: dict[BakeKey, tuple[BakeResult, PhotometricProfile]] = {}
        self._errors: dict[BakeKey, UsdiesError] = {}
        self._profiles: dict[str, tuple[bytes, str]] = {}
        self._renderer: dict[tuple[str, float, str], RendererFile] = {}

    def profile_bytes(self, resolved: str) -> tuple[bytes, str]:
        """A resolved profile's bytes and its key (read once per process): the sha256 of its
        bytes and of its TILT=<file> companion's (:func:`~.assets.profile_sha256`; keyed by
        its own bytes alone, two equal files beside different tilt files shared one bake and
        one renderer file). Each time checked against the current stage's allowed roots:
        read for one stage, a file outside the next stage's folders is refused there all the
        same (a run's order, its workers and its shards must not decide what a stage may
        read)."""
        if resolved not in self._profiles:
            data = read_asset(resolved, self.roots)
            self._profiles[resolved] = (data, profile_sha256(data, resolved))
        else:
            check_roots(resolved, self.roots)
        return self._profiles[resolved]

    def bake(self, data: bytes, sha: str, resolved: str, layout: str, tolerance: float) -> None:
        """Parse and bake a profile now, unless these inputs were baked (or failed) before;
        :meth:`result` gives what came of it."""
        key = (sha, layout, tolerance)
        if key in self._results or key in self._errors:
            return
        try:
            result, profile, baked = _bake_into(self, data, sha, resolved, layout, tolerance)
        except UsdiesError as exc:
            self._errors[key] = exc
            return
        self._results[key] = (result, profile)
        self.baked += baked

    def result(self, sha: str, layout: str, tolerance: float) -> tuple[BakeResult,
                                                                       PhotometricProfile]:
        """The bake of earlier :meth:`bake` inputs and the parsed profile; raises the error
        the bake raised."""
        key = (sha, layout, tolerance)
        if key in self._errors:
            raise self._errors[key]
        return self._results[key]


    def renderer_file(self, sha: str, profile: PhotometricProfile, tilt: float,
                      target: Target) -> RendererFile:
        """The renderer-facing profile of a parsed profile at a tilt for a target, written
        once into the store (``<hash>.ies``, named by the profile's key, the tilt, the target
        and the usdies version; a file already there is complete: writes are atomic)."""
        if profile.tilt is None:   # (no TILT data: every tilt gives the same file)
            tilt = 0.0
        key = (sha, tilt, target.name)
        if key not in self._renderer:
            name = hashlib.sha256(f"{sha}|{tilt!r}|{target.name}|{__version__}".encode()) \
                .hexdigest()[:24]
            path = os.path.join(self.textures, f"{name}.ies")
            rp = renderer_profile(profile, target, tilt)
            if not _complete_ies(path, rp):   # (a file cut short by a full disk is not)
                os.makedirs(self.textures, exist_ok=True)
                claim(self.outdir, path, overwrite=self.overwrite)
                write_ies(rp, path, version="2002")
            self._renderer[key] = RendererFile(path, *reader_flux(rp, target))
        return self._renderer[key]


def _bake_into(store: TextureStore, data: bytes, sha: str, resolved: str, layout: str,
               tolerance: float) -> tuple[BakeResult, PhotometricProfile, bool]:
    """Parse and bake one profile into the store (a texture already there with the right
    content is reused; anything else there is replaced only if usdies wrote it): the
    result, the profile and whether it was baked now."""
    profile = parse_profile(data, resolved)
    name = hashlib.sha256(f"{sha}|{layout}|{tolerance!r}|{__version__}".encode()) \
        .hexdigest()[:24]
    textures = store.textures
    os.makedirs(textures, exist_ok=True)
    candidates = [os.path.join(textures, name + ext) for ext in (".png", ".exr")]
    existing = [f for f in candidates if os.path.isfile(f)]
    result = _read_baked(existing[0], profile) if existing else None
    if result is not None:
        return result, profile, False
    claim(store.outdir, *candidates, overwrite=store.overwrite)   # (the bake picks one)
    result = bake_profile(profile, os.path.join(textures, name), layout=layout,
                          tolerance=tolerance)
    return result, profile, True


def _read_baked(path: str, profile: PhotometricProfile) -> BakeResult | None:
    """The BakeResult of a texture already in the store (from its metadata), or None if the
    file is not a complete usdies texture of this profile."""
    try:
        import OpenImageIO as oiio

        if not stat.S_ISREG(os.stat(path).st_mode):
            return None   # a FIFO or a device would block OpenImageIO: baked anew over it
        inp = oiio.ImageInput.open(path)
        if inp is None:
            oiio.geterror()   # (taken: OpenImageIO prints errors nobody took at exit)
            return None
        spec = inp.spec()
        # every pixel must decode: a file cut short (a full disk) keeps its header
        pixels = inp.read_image(0, 0, 0, spec.nchannels, "float")
        failed = bool(inp.has_error)
        inp.close()
        if failed or pixels is None or pixels.size != spec.width * spec.height * spec.nchannels:
            return None
        meta = json.loads(spec.getattribute("ImageDescription") or "{}")
        if meta.get("usdies:sourceSha256") != profile.sha256:
            return None
        dtype = {oiio.UINT8: "uint8", oiio.UINT16: "uint16", oiio.HALF: "half",
                 oiio.FLOAT: "float"}.get(spec.format.basetype, "float")
        res = meta.get("usdies:resamplingError")
        return BakeResult(path, meta["usdies:layout"], spec.width, spec.height, dtype,
                          float(meta["usdies:maxIntensity"]), float(meta["usdies:error"]),
                          float(meta.get("usdies:maxError", "nan")),
                          float(meta["usdies:tolerance"]), float(meta["usdies:flux"]),
                          None if res in (None, "None") else float(res),
                          meta.get("usdies:unreachable") or None)
    except Exception:  # unreadable or foreign file: bake again (atomically replacing it)
        return None


def _complete_ies(path: str, rp: PhotometricProfile) -> bool:
    """Whether the renderer-facing file at `path` is there and reads back to `rp` (written
    files read back exactly; a truncated or foreign one does not)."""
    import numpy as np

    from ..formats import read_profile

    if not os.path.isfile(path):
        return False
    try:
        got = read_profile(path)
    except (UsdiesError, OSError):
        return False
    return bool(got.candela.shape == rp.candela.shape
                and np.array_equal(got.candela, rp.candela)
                and np.array_equal(got.vertical_angles, rp.vertical_angles)
                and np.array_equal(got.horizontal_angles, rp.horizontal_angles))


def prepare_output(outdir: str) -> None:
    """Create the output folder and its texture store, refuse a texture folder that leads
    outside the output (a symlink), and clear the temporaries that killed runs left behind."""
    os.makedirs(outdir, exist_ok=True)
    textures = os.path.join(outdir, "textures")
    os.makedirs(textures, exist_ok=True)
    real_out = os.path.realpath(outdir)
    if os.path.commonpath([os.path.realpath(textures), real_out]) != real_out:
        raise UsdiesError(f"{textures}: leads outside the output folder {outdir}; textures are "
                          "never written outside it")
    remove_stale_temporaries(outdir)
    remove_stale_temporaries(textures)
