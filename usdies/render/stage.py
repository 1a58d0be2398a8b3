"""Render a processed stage's photometric lights onto its meshes, in numpy.

This is what a downstream engine does with the baked results: for every visible surface point
Filament's equation 67 for a Lambertian surface,

    L = (albedo / pi) x sum over lights of  I(l) x max(0, n . l) / d^2

with I(l) = photometric:baked:intensity x the baked texture looked up for the direction from
the light to the point in the light's frame (1D: u = gamma / 180, gamma the angle from the
light's -Z axis; 2D: u = C / 360 with C from its +X towards +Y, v = gamma / 180; bilinear,
texel centres at (k + 0.5) / size, u wrapping and v clamped). ``reference=True`` evaluates the
full profile instead (usdies.photometry.intensity, times the baked multiplier and the TILT
factor): the difference between the two is what the bake costs a renderer.

Surfaces are the stage's UsdGeom meshes (polygons fanned into triangles) with their display
colour as albedo; there are no shadows and no interreflection, so every light reaches every
point that faces it. The camera is the stage's first UsdGeom camera (or a view of the whole
scene from +Z), its horizontal aperture fitted to the image width. Results are luminance in
cd/m2 (nits) per pixel, and illuminance in lux.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..bake import light_angles, sample_texture
from ..errors import UsdiesError
from ..profile import FloatArray
from .scene import processed_lights, read_texture, stage_camera, stage_meshes

__all__ = ["Comparison", "Render", "camera_rays", "compare", "false_colour", "intersect",
           "render_stage", "tone_map", "write_rgb"]


@dataclass(frozen=True)
class Render:
    """A rendered view of a stage."""

    luminance: FloatArray
    """Luminance of each pixel, cd/m2, shape (H, W); 0 where no surface is hit."""
    rgb: FloatArray
    """Linear RGB radiance-like values (albedo x irradiance / pi), shape (H, W, 3)."""
    illuminance: FloatArray
    """Illuminance on the surface seen in each pixel, lux, shape (H, W)."""
    hit: Any
    """Boolean mask of pixels that see a surface, shape (H, W)."""


@dataclass(frozen=True)
class _Light:
    position: FloatArray          # world, metres
    to_local: FloatArray          # 3x3: world direction -> light frame
    intensity: float              # photometric:baked:intensity, cd
    layout: str
    texture: FloatArray           # 1D (N,) or 2D (H, W), 0..1
    profile: Any                  # PhotometricProfile for the reference
    scale: float                  # reference: multiplier x tilt factor
    consumer: Any = None          # as a target's renderers read the UsdLux inputs (_Consumer)


@dataclass(frozen=True)
class _Consumer:
    """A light as a target's renderers emit it, from the UsdLux inputs alone: the IES file
    they read, its raw candela, the target's azimuth rule and light-type emission rule."""

    ies: Any                      # PhotometricProfile of inputs:shaping:ies:file
    target: Any                   # usdies.usd.interop.Target
    scale: float                  # candela per file candela on the axis
    cosine: bool                  # one-sided emitter (x cos, nothing behind)

    def emitted(self, local: FloatArray) -> FloatArray:
        gamma, c = light_angles(local)
        # the renderer reads the file at its own azimuth: the file angle whose usdies C this is
        file_c = self.target.file_c(c)
        from ..photometry import intensity_at

        out: FloatArray = intensity_at(self.ies, file_c, gamma) * self.scale
        if self.cosine:
            out = out * np.clip(-local[:, 2], 0.0, None)
        return out


def _consumer(prim: Any, target_name: str, time: float | None = None) -> _Consumer:
    """How `target_name`'s renderers would emit a processed light (see
    :mod:`usdies.usd.interop`); a light they would not light up is an error."""
    from ..usd import values as V
    from ..usd.assets import parse_profile, read_asset
    from ..usd.controls import read_light
    from ..usd.interop import TARGETS, emitted_candela, luminance
    from .scene import time_code as code_of

    target = TARGETS[target_name]
    s = read_light(prim, time)
    code = code_of(time)

    def value(name: str) -> Any:
        attr = prim.GetAttribute(name)
        return V.get(attr, code) if attr and attr.HasAuthoredValue() else None

    problems = list(s.problems)
    asset = V.asset(problems, "inputs:shaping:ies:file", value("inputs:shaping:ies:file"))
    intensity = V.number(problems, "inputs:intensity", value("inputs:intensity"), 1.0,
                         minimum=-V.FLOAT_MAX, maximum=V.FLOAT_MAX)
    normalize = V.flag(problems, "inputs:normalize", value("inputs:normalize"), False)
    if problems:
        raise UsdiesError(f"{prim.GetPath()}: {'; '.join(problems)}")
    rule = target.emission.get(s.prim_type)
    if rule is None or asset is None or not asset.resolvedPath:
        raise UsdiesError(f"{prim.GetPath()}: a {s.prim_type} light with "
                          f"{'no IES file' if rule is not None else 'no emission rule'} for "
                          f"target {target_name}: it cannot be rendered as that renderer")
    if not normalize:
        raise UsdiesError(f"{prim.GetPath()}: inputs:normalize is off; render it --as a target "
                          "after usdies process (which turns it on)")
    scale = emitted_candela(rule.factor, intensity, s.exposure,
                            luminance(s.emitted_color(), s.color_space))
    return _Consumer(parse_profile(read_asset(asset.resolvedPath), asset.resolvedPath), target,
                     scale, rule.cosine)


def camera_rays(stage: Any, width: int, height: int, tris: FloatArray,
                time: float | None = None) -> tuple[FloatArray, FloatArray]:
    """Ray origins (3,) and unit directions (H, W, 3) through pixel centres."""
    m, focal, h_ap = stage_camera(stage, tris, time)
    v_ap = h_ap * height / width
    xs = ((np.arange(width) + 0.5) / width - 0.5) * h_ap / focal
    ys = (0.5 - (np.arange(height) + 0.5) / height) * v_ap / focal
    d = np.stack(np.broadcast_arrays(xs[None, :], ys[:, None], -np.ones((1, 1))), axis=-1)
    d = d @ m[:3, :3]
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    return m[3, :3].copy(), d


def intersect(origin: FloatArray, dirs: FloatArray,
               tris: FloatArray) -> tuple[FloatArray, Any]:
    """Nearest triangle hit per ray (Moller-Trumbore): distance (N,) and triangle index (N,)."""
    n = dirs.shape[0]
    best = np.full(n, np.inf)
    which = np.full(n, -1, dtype=np.intp)
    for k, (a, b, c) in enumerate(tris):
        e1, e2 = b - a, c - a
        p = np.cross(dirs, e2)
        det = p @ e1
        ok = np.abs(det) > 1e-12
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = origin - a
        u = (p @ s) * inv
        q = np.cross(s, e1)
        v = (dirs @ q) * inv
        t = (q @ e2) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-6) & (t < best)
        best = np.where(hit, t, best)
        which = np.where(hit, k, which)
    return best, which


def _lights(stage: Any, as_target: str | None = None,
            time: float | None = None) -> list[_Light]:
    from ..photometry import tilt_factor
    from ..usd.assets import parse_profile, read_asset
    from ..usd.controls import read_light

    out = []
    for prim, b, position, to_local in processed_lights(stage, time):
        tex = read_texture(b.texture)
        s = read_light(prim, time)
        profile = None
        scale = 0.0
        if s.resolved is not None:
            profile = parse_profile(read_asset(s.resolved), s.resolved)
            scale = float(b.multiplier or 0.0) * tilt_factor(profile, s.tilt)
        out.append(_Light(position, to_local, float(b.intensity), b.layout,
                          tex[0] if b.layout == "1d" else tex, profile, scale,
                          _consumer(prim, as_target, time) if as_target else None))
    return out


def render_stage(stage_path: str, *, width: int = 480, height: int = 270,
                 reference: bool = False, as_target: str | None = None,
                 time: float | None = None) -> Render:
    """Render a processed stage (the output of ``usdies process``) from its camera.

    By default from the baked results (texture x photometric:baked:intensity), as a real-time
    engine would; with `reference` from the full profiles; with `as_target` (``usdlux``,
    ``cycles``) as that target's renderers would from the UsdLux inputs alone (the IES file of
    inputs:shaping:ies:file, its raw candela, inputs:intensity, exposure and colour, the
    target's azimuth and light-type rules: see :mod:`usdies.usd.interop`). `time` is the stage
    time code to render at (None: the default time).
    """
    from ..photometry import intensity
    from ..usd.layers import open_stage
    from ..usd.schema import ensure_registered

    ensure_registered()
    stage = open_stage(stage_path)
    tris, albedo = stage_meshes(stage, time)
    if as_target is not None:
        from ..usd.interop import TARGETS

        if as_target not in TARGETS:
            raise UsdiesError(f"unknown target {as_target!r}; known: {', '.join(TARGETS)}")
    lights = _lights(stage, as_target, time)
    origin, dirs = camera_rays(stage, width, height, tris, time)
    flat = dirs.reshape(-1, 3)
    t, which = intersect(origin, flat, tris)
    hit = which >= 0
    p = origin + flat[hit] * t[hit, None]
    tri = tris[which[hit]]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    facing = np.einsum("ij,ij->i", normal, flat[hit])
    normal[facing > 0] *= -1.0                                   # two-sided, towards the eye
    e = np.zeros(p.shape[0])
    for light in lights:
        v = light.position - p                                   # surface to light
        d2 = np.einsum("ij,ij->i", v, v)
        lvec = v / np.sqrt(d2)[:, None]
        cos = np.clip(np.einsum("ij,ij->i", normal, lvec), 0.0, None)
        local = (-lvec) @ light.to_local                         # light to surface, light frame
        if light.consumer is not None:
            i = light.consumer.emitted(local)
        elif reference:
            if light.profile is None:
                raise UsdiesError("reference render needs the lights' profiles")
            i = intensity(light.profile, local) * light.scale
        else:
            gamma, c = light_angles(local)
            i = light.intensity * sample_texture(light.texture, gamma, c)
        e += i * cos / d2
    lum = np.zeros(flat.shape[0])
    illum = np.zeros(flat.shape[0])
    rgb = np.zeros((flat.shape[0], 3))
    rgb[hit] = albedo[which[hit]] * (e / math.pi)[:, None]
    illum[hit] = e
    lum[hit] = rgb[hit] @ np.array([0.2126, 0.7152, 0.0722])
    shape = (height, width)
    return Render(lum.reshape(shape), rgb.reshape((*shape, 3)), illum.reshape(shape),
                  hit.reshape(shape))


def tone_map(rgb: FloatArray, white: float) -> FloatArray:
    """Display values 0..1: exposure so that luminance `white` maps to 0.8 under Reinhard's
    x / (1 + x) curve (applied to luminance, hue kept), then the sRGB transfer function."""
    y = rgb @ np.array([0.2126, 0.7152, 0.0722])
    k = 4.0 / white if white > 0 else 1.0                         # 0.8 = 4 / (1 + 4)
    x = y * k
    scale = np.where(y > 0, (x / (1 + x)) / np.maximum(y, 1e-30), 0.0)
    lin = np.clip(rgb * scale[..., None], 0.0, 1.0)
    return np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)


def write_rgb(path: str, rgb: FloatArray) -> None:
    """Write display values (0..1, H x W x 3) as an 8-bit image through OpenImageIO, atomically."""
    from .._image import write_image

    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    write_image(path, rgb, "uint8")


@dataclass(frozen=True)
class Comparison:
    """Baked render against the reference render, over lit pixels."""

    rms_relative: float
    """RMS of (baked - reference) / reference over lit pixels (dimensionless)."""
    max_relative: float
    """Largest |baked - reference| / reference over lit pixels (dimensionless)."""
    lit_pixels: int
    """Pixels whose reference luminance exceeds 1% of the image's 99th percentile."""


def compare(baked: Render, reference: Render) -> Comparison:
    """Relative luminance errors of the baked render over the reference's lit pixels."""
    ref = reference.luminance
    top = float(np.percentile(ref[reference.hit], 99)) if reference.hit.any() else 0.0
    lit = reference.hit & (ref > 0.01 * top)
    if not lit.any():
        return Comparison(0.0, 0.0, 0)
    rel = (baked.luminance[lit] - ref[lit]) / ref[lit]
    return Comparison(float(np.sqrt(np.mean(rel * rel))), float(np.abs(rel).max()),
                      int(lit.sum()))


def false_colour(values: FloatArray, mask: Any, *, label: str = "lux",
                 vmax: float | None = None) -> FloatArray:
    """A false-colour image (0..1 RGB) of `values` with a labelled colour bar on the right.

    The scale is linear from 0 to `vmax` (default: the 99th percentile inside `mask`), through
    blue, cyan, green, yellow and red; pixels outside the mask are dark grey.
    """
    import OpenImageIO as oiio

    h, w = values.shape
    top = vmax if vmax is not None else (float(np.percentile(values[mask], 99))
                                         if mask.any() else 1.0)
    top = top or 1.0
    stops = np.array([[0.05, 0.05, 0.45], [0.0, 0.45, 1.0], [0.0, 0.85, 0.6],
                      [0.95, 0.9, 0.1], [0.9, 0.15, 0.05]])

    def ramp(x: FloatArray) -> FloatArray:
        f = np.clip(x, 0.0, 1.0) * (len(stops) - 1)
        i = np.minimum(f.astype(np.intp), len(stops) - 2)
        t = (f - i)[..., None]
        out: FloatArray = stops[i] * (1 - t) + stops[i + 1] * t
        return out

    img = np.where(mask[..., None], ramp(values / top), 0.12)
    bar_w = max(90, w // 6)
    canvas = np.full((h, w + bar_w, 3), 0.08)
    canvas[:, :w] = img
    y0, y1 = int(0.08 * h), int(0.92 * h)
    ys = np.linspace(1.0, 0.0, y1 - y0)
    canvas[y0:y1, w + 10:w + 30] = ramp(ys)[:, None, :]
    buf = oiio.ImageBuf(oiio.ImageSpec(w + bar_w, h, 3, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(0, w + bar_w, 0, h, 0, 1, 0, 3),
                   np.ascontiguousarray(canvas, dtype=np.float32))
    size = max(10, h // 28)
    for k in range(5):
        frac = k / 4
        y = int(y1 - frac * (y1 - y0))
        oiio.ImageBufAlgo.render_text(buf, w + 34, y + size // 3, f"{frac * top:.0f}", size,
                                      "", (1.0, 1.0, 1.0))
    oiio.ImageBufAlgo.render_text(buf, w + 10, max(size, y0 - size // 2), label, size, "",
                                  (1.0, 1.0, 1.0))
    return np.asarray(buf.get_pixels(oiio.FLOAT), dtype=np.float64)
