"""Bake a profile into the texture a renderer samples: Filament's 1D profile or lat-long 2D.

Layouts (texture coordinates as a shader samples them, linear filtering, clamp in v):

* ``1d``: N x 1 texels; texel i holds the mean over C of I(C, gamma) at
  gamma_i = (i + 0.5) x 180 / N, i.e. the integral over C divided by 2 pi (not a plain average
  of the stored planes, which would weight unevenly spaced or mirrored planes wrongly). A
  shader looks it up at u = gamma / 180 (Filament's listing 22: acos(cos theta) / pi).
* ``2d``: W x H texels, column i at C = (i + 0.5) x 360 / W (u wraps), row j at
  gamma = (j + 0.5) x 180 / H; row 0 is nearest nadir.

Values are normalised so that ``texel x BakeResult.max_intensity`` is the intensity in candela.
For 2D that maximum is the profile's peak candela; for 1D it is the peak of the C-mean curve,
which is what the 1D texture can reproduce: using it keeps the full 0..1 range (every bit of an
8-bit texture) and keeps ``max_intensity x multiplier`` (Filament's listing 23) the true mean
intensity. The 1D curve integrates to exactly the profile's flux.

The reconstruction error is measured against the full profile, as a renderer would see it:
the RMS, over lit directions (where either the profile or the texture exceeds 1% of the
maximum) weighted by solid angle, of the difference between the texture's reconstruction and
the profile's interpolated intensity, as a fraction of the profile's peak candela. The test
directions are evenly spaced in gamma (and C), shifted so they never fall on texel centres. ``auto``
picks the layout, size and bit depth with the fewest bytes that keep it under ``tolerance``.

Images are written through OpenImageIO: uint8 and uint16 as PNG, half and float as OpenEXR,
and a mip-mapped ``.tx`` through OpenImageIO's texture maker when the path asks for it.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._atomic import publish, temporary_beside
from ._image import write_image
from ._version import __version__
from .errors import UsdiesError
from .photometry import (
    as_type_c,
    closed_planes,
    intensity_at,
    interp_axis,
    luminous_flux,
    mean_over_c,
    resampling_error,
)
from .profile import FloatArray, PhotometricProfile

__all__ = ["DEFAULT_TOLERANCE", "DTYPES", "LAYOUTS", "BakeChoice", "BakeResult", "bake_profile",
           "choose_bake", "light_angles", "sample_texture", "texel_lookup"]

LAYOUTS = ("auto", "1d", "2d")
"""Layouts a bake may ask for (also the schema's photometric:bake:layout tokens)."""
DEFAULT_TOLERANCE = 0.005
"""The bake's default tolerance, fraction of the peak candela (also the schema's fallback of
photometric:bake:tolerance)."""
DTYPES = ("uint8", "uint16", "half", "float")
_BYTES = {"uint8": 1, "uint16": 2, "half": 2, "float": 4}
_SIZES_1D = tuple(2 ** k for k in range(3, 13))          # 8 .. 4096 texels
_HEIGHTS_2D = tuple(2 ** k for k in range(3, 10))        # 8 .. 512 rows, width = 2 x height
# tall and wide textures for hard edges across gamma or C (data that stop at full intensity,
# e.g. type A/B files ending on the horizon): tried only when no 2:1 texture meets the tolerance
_TALL_2D = tuple((h, w) for h in (1024, 2048, 4096) for w in (16, 32, 64, 128, 256, 512)) + \
    tuple((h, w) for w in (2048, 4096) for h in (32, 64, 128, 256, 512)) + ((1024, 2048),
                                                                         (2048, 2048))
_LIT = 0.01
_M = 1024                                                  # dense gamma samples for 1D error
_DENSE_2D = (64, 128)                                      # (gamma, C) strata for 2D error
_FIXED_DATETIME = "1970:01:01 00:00:00"


@dataclass(frozen=True)
class BakeChoice:
    """A texture layout, size and bit depth, and the reconstruction error it reaches."""

    layout: str
    """``"1d"`` or ``"2d"``."""
    width: int
    """Texels along u (gamma for 1D, C for 2D)."""
    height: int
    """Texels along v (1 for 1D, gamma for 2D)."""
    dtype: str
    """``uint8``, ``uint16``, ``half`` or ``float``."""
    error: float
    """RMS reconstruction error over lit directions, fraction of the peak candela."""
    max_error: float
    """Largest absolute reconstruction error on the dense set, fraction of the peak candela."""

    @property
    def bytes(self) -> int:
        """Size of the texel data, bytes (one channel)."""
        return self.width * self.height * _BYTES[self.dtype]


@dataclass(frozen=True)
class BakeResult:
    """What :func:`bake_profile` wrote."""

    path: str
    """The image written (its suffix follows the bit depth unless one was asked for)."""
    layout: str
    """``"1d"`` or ``"2d"``."""
    width: int
    """Texels along u."""
    height: int
    """Texels along v."""
    dtype: str
    """``uint8``, ``uint16``, ``half`` or ``float``."""
    max_intensity: float
    """Candela that a texel value of 1 stands for (see the module notes for which maximum)."""
    error: float
    """RMS reconstruction error reached over lit directions, fraction of the peak candela."""
    max_error: float
    """Largest absolute reconstruction error, fraction of the peak candela."""
    tolerance: float
    """The tolerance asked for (fraction of the peak candela)."""
    flux: float
    """The profile's luminous flux (exact integral), lumens."""
    resampling_error: float | None = None
    """Types A and B: RMS cost of the conversion to type C before baking, fraction of the peak
    candela (see :func:`usdies.photometry.resampling_error`); None for type C."""

    @property
    def met_tolerance(self) -> bool:
        """True when `error` is within `tolerance`."""
        return self.error <= self.tolerance


def _centres(n: int, span: float) -> FloatArray:
    """Texel centres of n texels over `span` degrees: (i + 0.5) x span / n."""
    out: FloatArray = (np.arange(n, dtype=np.float64) + 0.5) * (span / n)
    return out


_GOLDEN = 0.3819660112501051   # 2 - golden ratio: test points never on a power-of-2 texel grid


def _offset_rows(n: int) -> FloatArray:
    """n vertical angles (degrees) evenly spaced from nadir to zenith, shifted by an irrational
    fraction of a step so they never coincide with the texel centres of any texture size
    (uniform in gamma, not in solid angle, so narrow beams at nadir are still resolved)."""
    out: FloatArray = (np.arange(n, dtype=np.float64) + _GOLDEN) * (180.0 / n)
    return out


def _quantise(x: FloatArray, dtype: str) -> FloatArray:
    """Values as the texture stores them and a shader reads them back (0..1 for integers)."""
    if dtype == "uint8":
        return np.round(np.clip(x, 0, 1) * 255.0) / 255.0
    if dtype == "uint16":
        return np.round(np.clip(x, 0, 1) * 65535.0) / 65535.0
    if dtype == "half":
        return x.astype(np.float16).astype(np.float64)
    return x.astype(np.float32).astype(np.float64)


# -- the texture-sampling contract ------------------------------------------------------------
# One lookup, used by the bake's error measurement and by usdies' renderers alike (and stated
# for engines in usdies/shaders/photometric.glsl): bilinear, texel centres at (k + 0.5) / size,
# u (C) wrapping and v (gamma) clamped to the outermost texel centres.
def light_angles(local: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(gamma, C) in degrees of unit directions (N x 3) in the light's frame: gamma from the
    light's -Z axis (0..180), C from +X towards +Y (0..360)."""
    gamma = np.degrees(np.arccos(np.clip(-local[:, 2], -1.0, 1.0)))
    c = np.mod(np.degrees(np.arctan2(local[:, 1], local[:, 0])), 360.0)
    return gamma, c


def texel_lookup(gamma: FloatArray, c: FloatArray, h: int, w: int) -> tuple[Any, ...]:
    """Gather indices into the flattened h x w texture and weights of a bilinear lookup at
    (C, gamma) in degrees: (i00, i01, i10, i11, tu, tv), rows j = gamma, columns i = C."""
    fv = np.clip(gamma / 180.0 * h - 0.5, 0.0, h - 1.0)
    j0 = np.minimum(fv.astype(np.intp), h - 1)
    j1 = np.minimum(j0 + 1, h - 1)
    fu = c / 360.0 * w - 0.5
    i0 = np.floor(fu).astype(np.intp)
    tu = fu - i0
    i0 %= w
    i1 = (i0 + 1) % w
    return j0 * w + i0, j0 * w + i1, j1 * w + i0, j1 * w + i1, tu, fv - j0


def _gather(flat: FloatArray, lookup: tuple[Any, ...]) -> FloatArray:
    a, b, c, d, tu, tv = lookup
    top = flat[a] + (flat[b] - flat[a]) * tu
    bot = flat[c] + (flat[d] - flat[c]) * tu
    out: FloatArray = top + (bot - top) * tv
    return out


def sample_texture(texels: FloatArray, gamma: FloatArray,
                   c: FloatArray | None = None) -> FloatArray:
    """Texture values at vertical angles `gamma` (and horizontal angles `c` for 2D), degrees,
    as a shader samples the baked texture: a 1D texture is (N,), a 2D one (H, W)."""
    if texels.ndim == 1:
        n = texels.size
        out: FloatArray = np.interp(gamma, _centres(n, 180.0), texels)
        return out
    if c is None:
        raise ValueError("a 2D texture needs horizontal angles")
    h, w = texels.shape
    return _gather(texels.reshape(-1), texel_lookup(gamma, c, h, w))


class _Evaluator1D:
    """Error of 1D textures against the full profile, O(M) per candidate after a setup."""

    def __init__(self, profile: PhotometricProfile) -> None:
        v = profile.vertical_angles
        self.nodes = v
        self.curve = mean_over_c(profile)                           # at the nodes, cd
        self.peak = profile.max_candela
        self.curve_max = float(self.curve.max())
        g = _offset_rows(_M)
        self.g = g
        # true rows on the stored planes, weighted by each plane's share of the circle
        _, table, wc = _plane_weights(profile)
        gi, gt, inside = interp_axis(g, v)
        if v.size == 1:
            rows = np.repeat(table[:, :1], g.size, axis=1)
        else:
            rows = table[:, gi] * (1.0 - gt) + table[:, gi + 1] * gt
        rows = np.where(inside[None, :], rows, 0.0)
        self.w_total = float(wc.sum())
        self.s1 = wc @ rows                       # sum_p w_p T_pg
        self.s2 = wc @ (rows * rows)              # sum_p w_p T_pg^2
        self.row_max = rows.max(axis=0)
        self.row_min = rows.min(axis=0)
        self.sin = np.sin(np.radians(g))

    def texels(self, n: int) -> FloatArray:
        centres = _centres(n, 180.0)
        return self._curve_at(centres) / self.curve_max

    def _curve_at(self, g: FloatArray) -> FloatArray:
        v = self.nodes
        if v.size == 1:
            return np.where(np.isclose(g, v[0]), self.curve[0], 0.0)
        out = np.interp(g, v, self.curve)
        return np.where((g >= v[0]) & (g <= v[-1]), out, 0.0)

    def error(self, stored: FloatArray | None = None) -> tuple[float, float]:
        """(RMS, max) error of a texture's reconstruction (None: the ideal C-mean curve)."""
        if stored is None:
            r = self._curve_at(self.g)
        else:
            r = sample_texture(stored, self.g) * self.curve_max
        lit = (self.row_max > _LIT * self.peak) | (r > _LIT * self.peak)
        w = self.sin * lit
        sq = self.w_total * r * r - 2.0 * r * self.s1 + self.s2
        denom = float(w.sum()) * self.w_total
        rms = math.sqrt(max(float(w @ sq), 0.0) / denom) / self.peak if denom > 0 else 0.0
        dev = np.maximum(np.abs(r - self.row_max), np.abs(r - self.row_min))
        mx = float(np.max(dev * lit)) / self.peak
        return rms, mx


def _plane_weights(profile: PhotometricProfile) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Stored planes, their rows, and each plane's share of the full circle (trapezoid in C,
    times the symmetry's multiplicity), for errors weighted by solid angle."""
    from .profile import Symmetry

    sym = profile.symmetry
    if sym is Symmetry.ROTATIONAL:
        return profile.horizontal_angles, profile.candela, np.array([1.0])
    h, table = closed_planes(profile) if sym is Symmetry.NONE else (profile.horizontal_angles,
                                                              profile.candela)
    d = np.diff(h)
    w = np.zeros(h.size)
    w[:-1] += d / 2
    w[1:] += d / 2
    return h, table, w / w.sum()


class _Evaluator2D:
    """Error of lat-long textures against the full profile at stratified random directions:
    one jittered point in each cell of a (gamma, C) grid, weighted by sin(gamma), from a fixed
    seed (the same profile always gets the same figures)."""

    def __init__(self, profile: PhotometricProfile) -> None:
        ng, nc = _DENSE_2D
        rng = np.random.default_rng(20261213)
        j, i = np.meshgrid(np.arange(ng), np.arange(nc), indexing="ij")
        self.g = ((j + rng.random(j.shape)) * (180.0 / ng)).reshape(-1)
        self.c = ((i + rng.random(i.shape)) * (360.0 / nc)).reshape(-1)
        self.truth = intensity_at(profile, self.c, self.g)
        self.peak = profile.max_candela
        self.sin = np.sin(np.radians(self.g))
        self.profile = profile
        self._lookups: dict[tuple[int, int], tuple[Any, ...]] = {}

    def texels(self, shape: int | tuple[int, int]) -> FloatArray:
        h, w = (shape, 2 * shape) if isinstance(shape, int) else shape
        g = _centres(h, 180.0)
        c = _centres(w, 360.0)
        return intensity_at(self.profile, c[None, :], g[:, None]) / self.peak

    def error(self, stored: FloatArray) -> tuple[float, float]:
        h, w = stored.shape
        if (h, w) not in self._lookups:  # the same test directions for every candidate
            self._lookups[(h, w)] = texel_lookup(self.g, self.c, h, w)
        r = _gather(stored.reshape(-1), self._lookups[(h, w)]) * self.peak
        lit = (self.truth > _LIT * self.peak) | (r > _LIT * self.peak)
        wgt = self.sin * lit
        denom = float(wgt.sum())
        diff = r - self.truth
        rms = math.sqrt(float(wgt @ (diff * diff)) / denom) / self.peak if denom else 0.0
        mx = float(np.max(np.abs(diff) * lit)) / self.peak
        return rms, mx


def _check(profile: PhotometricProfile, converted: PhotometricProfile | None = None) -> None:
    name = profile.source_path or "<profile>"
    if profile.max_candela <= 0:
        raise UsdiesError(f"{name}: every candela value is 0; "
                          "there is no light to bake (check the file and its multipliers)")
    if converted is not None and converted.max_candela <= 0:
        # e.g. a single vertical or horizontal angle: light on a line of the sphere, which
        # measures no solid angle (the flux is 0) and which no texel sample can see
        raise UsdiesError(
            f"{name}: the type {profile.photometric_type.name} data light no solid angle that "
            "the type C grid they are resampled to can see (a single vertical or horizontal "
            "angle, or lit cells narrower than its step); there is no light to bake")


def choose_bake(profile: PhotometricProfile, *, layout: str = "auto",
                tolerance: float = DEFAULT_TOLERANCE, size: int | None = None,
                dtype: str | None = None,
                dtypes: tuple[str, ...] = DTYPES) -> tuple[BakeChoice, FloatArray]:
    """The texture :func:`bake_profile` would write, and its texels (0..1 before quantising).

    Candidates are tried in order of their byte size (ties: fewer texels first); the first whose
    reconstruction error is within `tolerance` wins. When none is, the most accurate one is
    returned (its error says by how much the tolerance was missed).
    """
    return _choose(_converted(profile), layout=layout, tolerance=tolerance, size=size,
                   dtype=dtype, dtypes=dtypes)


def _converted(profile: PhotometricProfile) -> PhotometricProfile:
    """The type C profile to bake (`profile` itself, or its type A/B data resampled), checked
    to hold light."""
    _check(profile)
    converted = as_type_c(profile)
    if converted is not profile:
        _check(profile, converted)
    return converted


def _choose(profile: PhotometricProfile, *, layout: str, tolerance: float, size: int | None,
            dtype: str | None, dtypes: tuple[str, ...]) -> tuple[BakeChoice, FloatArray]:
    """choose_bake for a type C profile that holds light."""
    if layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {', '.join(LAYOUTS)}, not {layout!r}")
    if dtype is not None and dtype not in DTYPES:
        raise ValueError(f"dtype must be one of {', '.join(DTYPES)}, not {dtype!r}")
    allowed = (dtype,) if dtype is not None else dtypes
    if layout in ("auto", "1d"):
        ev1 = _Evaluator1D(profile)
        floor = ev1.error(None)[0]
        if layout == "1d" or floor <= tolerance:
            sizes = (size,) if size is not None else _SIZES_1D
            best = _search(ev1.texels, ev1.error, sizes, allowed, tolerance, "1d")
            if layout == "1d" or best[0].error <= tolerance:
                return best
    ev2 = _Evaluator2D(profile)
    heights = (size,) if size is not None else _HEIGHTS_2D
    best = _search(ev2.texels, ev2.error, heights, allowed, tolerance, "2d")
    if best[0].error <= tolerance or size is not None:
        return best
    tall = _search(ev2.texels, ev2.error, _TALL_2D, allowed, tolerance, "2d")
    return tall if tall[0].error < best[0].error else best


_PRECISION = ("uint8", "half", "uint16", "float")   # least to most precise on 0..1


def _search(make: Callable[[Any], FloatArray],
            measure: Callable[[FloatArray], tuple[float, float]], sizes: tuple[Any, ...],
            dtypes: tuple[str, ...], tolerance: float,
            layout: str) -> tuple[BakeChoice, FloatArray]:
    """The candidate with the fewest bytes within `tolerance`; sizes are evaluated lazily."""
    texels: dict[Any, FloatArray] = {}
    exact: dict[Any, tuple[float, float]] = {}

    def unquantised(n: Any) -> tuple[float, float]:
        if n not in exact:
            texels[n] = make(n)
            exact[n] = measure(texels[n])
        return exact[n]

    def choice(n: Any, d: str) -> tuple[BakeChoice, FloatArray]:
        unquantised(n)
        t = texels[n]
        rms, mx = exact[n] if d == "float" else measure(_quantise(t, d))
        h, w = (1, t.size) if t.ndim == 1 else t.shape
        return BakeChoice(layout, w, h, d, rms, mx), t

    texel_count = {n: n if layout == "1d" else (2 * n * n if isinstance(n, int) else n[0] * n[1])
                   for n in sizes}
    candidates = sorted(((n, d) for n in sizes for d in dtypes),
                        key=lambda nd: (texel_count[nd[0]] * _BYTES[nd[1]], texel_count[nd[0]]))
    for n, d in candidates:
        if unquantised(n)[0] > tolerance:
            continue  # quantising cannot rescue a size that misses the tolerance unquantised
        c = choice(n, d)
        if c[0].error <= tolerance:
            return c
    # nothing meets the tolerance: the most accurate size, at the most precise depth
    best = min(sizes, key=lambda k: unquantised(k)[0])
    return choice(best, max(dtypes, key=_PRECISION.index))


_SUFFIX = {"uint8": ".png", "uint16": ".png", "half": ".exr", "float": ".exr"}


def bake_profile(profile: PhotometricProfile, path: str | os.PathLike[str], *,
                 layout: str = "auto", tolerance: float = DEFAULT_TOLERANCE,
                 size: int | None = None, dtype: str | None = None) -> BakeResult:
    """Bake `profile` into a texture at `path` (see the module notes for layouts and errors).

    Args:
        path: where to write. A ``.png`` suffix limits the bit depth to uint8/uint16, ``.exr``
            to half/float, ``.tx`` writes a mip-mapped texture of any depth; without one of
            these the suffix follows the chosen depth (``.png`` or ``.exr``) and is appended.
        layout: ``auto``, ``1d`` or ``2d``.
        tolerance: largest RMS reconstruction error, fraction of the peak candela.
        size: force the texel count (1D) or the height (2D; width is twice it).
        dtype: force ``uint8``, ``uint16``, ``half`` or ``float``.

    The same inputs give the same bytes; the file is written atomically.
    """
    target = os.fspath(path)
    suffix = os.path.splitext(target)[1].lower()
    allowed = {".png": ("uint8", "uint16"), ".exr": ("half", "float")}.get(suffix, DTYPES)
    if dtype is not None and dtype not in allowed:
        raise UsdiesError(f"{target}: a {suffix} file cannot hold {dtype} texels")
    converted = _converted(profile)  # resampled once (types A/B), used for all that follows
    choice, texels = _choose(converted, layout=layout, tolerance=tolerance, size=size,
                             dtype=dtype, dtypes=allowed)
    if suffix not in (".png", ".exr", ".tx"):
        target += _SUFFIX[choice.dtype]
    flux = luminous_flux(profile).value
    resampled = None
    if converted is not profile:
        resampled = resampling_error(profile, converted).rms
    max_int = converted.max_candela
    if choice.layout == "1d":
        max_int = float(mean_over_c(converted).max())
    meta = {
        "usdies:version": __version__,
        "usdies:layout": choice.layout,
        "usdies:maxIntensity": repr(max_int),
        "usdies:flux": repr(flux),
        "usdies:sourceSha256": profile.sha256,
        "usdies:tolerance": repr(tolerance),
        "usdies:error": repr(choice.error),
        "usdies:maxError": repr(choice.max_error),
        "usdies:resamplingError": repr(resampled),
        "usdies:convention": ("1d: texel i at gamma=(i+0.5)*180/N, mean over C" if
                              choice.layout == "1d" else
                              "2d: column i at C=(i+0.5)*360/W, row j at gamma=(j+0.5)*180/H"),
    }
    _write_image(target, texels, choice.dtype, meta)
    return BakeResult(target, choice.layout, choice.width, choice.height, choice.dtype, max_int,
                      choice.error, choice.max_error, tolerance, flux, resampled)


def _write_image(path: str, texels: FloatArray, dtype: str, meta: dict[str, str]) -> None:
    pixels = np.ascontiguousarray(
        (texels[None, :] if texels.ndim == 1 else texels)[:, :, None], dtype=np.float32)
    attributes: dict[str, Any] = {
        "ImageDescription": json.dumps(meta, sort_keys=True),
        "DateTime": _FIXED_DATETIME,      # pinned: the same inputs give the same bytes
        "oiio:ColorSpace": "Raw",         # data, not colour: no transfer function
        **meta,
    }
    if os.path.splitext(path)[1].lower() != ".tx":
        write_image(path, pixels, dtype, attributes)
        return
    import OpenImageIO as oiio

    h, w = pixels.shape[:2]
    spec = oiio.ImageSpec(w, h, 1, {"uint8": oiio.UINT8, "uint16": oiio.UINT16,
                                    "half": oiio.HALF, "float": oiio.FLOAT}[dtype])
    for k, v in attributes.items():
        spec.attribute(k, v)
    buf = oiio.ImageBuf(spec)
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, 1), pixels)
    config = oiio.ImageSpec(spec)
    config.attribute("maketx:filtername", "box")
    config.attribute("maketx:wrapmodes", "periodic,clamp" if h > 1 else "clamp,clamp")
    config.attribute("maketx:fixnan", "box3")
    config.attribute("maketx:constant_color_detect", 0)
    config.attribute("maketx:hash", 0)
    with temporary_beside(path) as tmp:
        if not oiio.ImageBufAlgo.make_texture(oiio.MakeTxTexture, buf, tmp, config):
            raise UsdiesError(f"{path}: cannot make a texture: {oiio.geterror()}")
        _fixed_dates(tmp)
        publish(tmp, path, sync=False)


_TIFF_DATE = re.compile(rb"\d{4}:\d\d:\d\d \d\d:\d\d:\d\d")


def _fixed_dates(path: str) -> None:
    """The same inputs give the same bytes: the texture maker stamps its mip levels' TIFF
    DateTime tags and the XMP CreateDate with the clock (the first level carries the fixed
    date usdies sets); every such date is set to that fixed date, of the same length, which
    keeps every offset in the file and so the file valid."""
    with open(path, "rb") as f:
        data = f.read()
    fixed = _TIFF_DATE.sub(_FIXED_DATETIME.encode(), data)
    if fixed != data:
        with open(path, "wb") as f:
            f.write(fixed)
