"""What both renderers read from a processed stage: meshes, the camera, the lights' results.

Shared by the numpy renderer (:mod:`usdies.render.stage`) and the OpenGL one
(:mod:`usdies.render.gl`), so that both see the same triangles, the same view and the same
baked results.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..errors import UsdiesError
from ..profile import FloatArray
from ..usd.schema import BAKED_LAYOUTS

__all__ = ["meters_per_unit", "processed_lights", "read_texture", "stage_camera", "stage_meshes",
           "time_code"]


def time_code(time: float | None) -> Any:
    """A Usd.TimeCode for a stage time (None: the default time)."""
    from pxr import Usd

    return Usd.TimeCode.Default() if time is None else Usd.TimeCode(time)


def meters_per_unit(stage: Any) -> float:
    """The stage's metersPerUnit (USD's fallback, 0.01, where it is not authored): every
    distance the renderers hand to photometry is in metres."""
    from pxr import UsdGeom

    return float(UsdGeom.GetStageMetersPerUnit(stage))


def stage_meshes(stage: Any, time: float | None = None) -> tuple[FloatArray, FloatArray]:
    """World-space triangles (T, 3, 3) in metres (metersPerUnit applied), their albedo
    (T, 3)."""
    from pxr import Usd, UsdGeom

    tris: list[FloatArray] = []
    cols: list[FloatArray] = []
    code = time_code(time)
    mpu = meters_per_unit(stage)
    for prim in Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies()):
        if not prim.IsA(UsdGeom.Mesh):
            continue
        mesh = UsdGeom.Mesh(prim)
        if UsdGeom.Imageable(prim).ComputeVisibility(code) == UsdGeom.Tokens.invisible:
            continue
        pts = np.array(mesh.GetPointsAttr().Get(code) or [], dtype=np.float64)
        counts = list(mesh.GetFaceVertexCountsAttr().Get(code) or [])
        idx = list(mesh.GetFaceVertexIndicesAttr().Get(code) or [])
        if pts.size == 0 or not counts:
            continue
        m = np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(code),
                     dtype=np.float64)
        world = (pts @ m[:3, :3] + m[3, :3]) * mpu              # metres
        colour = mesh.GetDisplayColorAttr().Get(code)
        albedo = np.array(colour[0] if colour else (0.5, 0.5, 0.5), dtype=np.float64)
        k = 0
        for n in counts:
            face = idx[k:k + n]
            k += n
            for j in range(1, n - 1):
                tris.append(world[[face[0], face[j], face[j + 1]]])
                cols.append(albedo)
    if not tris:
        raise UsdiesError("the stage has no meshes to light")
    return np.stack(tris), np.stack(cols)


def processed_lights(stage: Any, time: float | None = None
                     ) -> list[tuple[Any, Any, FloatArray, FloatArray]]:
    """Every photometric light of a processed stage: (prim, its BakedResults, world position,
    world-to-light rotation (world row vector @ it = the light's frame)). A light without
    baked results is an error (run usdies process first)."""
    from pxr import Usd, UsdGeom

    from ..usd import schema as S

    code = time_code(time)
    out = []
    for prim in Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies()):
        if not prim.HasAPI(S.API_NAME):
            continue
        b = S.baked(prim, time)
        if b.intensity is None or b.texture is None or b.layout is None:
            raise UsdiesError(f"{prim.GetPath()}: not processed (no baked results); run "
                              "usdies process first")
        if b.layout not in BAKED_LAYOUTS:
            raise UsdiesError(f"{prim.GetPath()}: unknown baked layout {b.layout!r}")
        m = np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(code),
                     dtype=np.float64)
        rot = m[:3, :3]
        axes = rot / np.linalg.norm(rot, axis=1, keepdims=True)   # rows: local X, Y, Z in world
        out.append((prim, b, m[3, :3] * meters_per_unit(stage), axes.T))
    if not out:
        raise UsdiesError("the stage has no photometric lights")
    return out


def read_texture(path: str) -> FloatArray:
    """A baked texture's first channel as floats (0..1), (H, W). A texture inside a .usdz
    package (``pkg.usdz[textures/x.png]``) is read through Ar into a temporary file first,
    since OpenImageIO opens files, not package members."""
    import OpenImageIO as oiio

    from ..usd.assets import read_asset, split_package
    from ..usd.layers import check_regular

    inner = split_package(path)[1]
    if inner is None:
        check_regular(path, "the baked texture")   # OpenImageIO would block on a FIFO
        return _pixels(oiio.ImageBuf(path), path)
    import tempfile

    with tempfile.TemporaryDirectory(prefix="usdies-texture-") as folder:
        local = os.path.join(folder, "texture" + os.path.splitext(inner)[1])
        with open(local, "wb") as f:
            f.write(read_asset(path))
        return _pixels(oiio.ImageBuf(local), path)


def _pixels(buf: Any, path: str) -> FloatArray:
    import OpenImageIO as oiio

    if buf.has_error:
        raise UsdiesError(f"{path}: cannot read the baked texture: {buf.geterror()}")
    px = buf.get_pixels(oiio.FLOAT)
    out: FloatArray = np.asarray(px, dtype=np.float64)[:, :, 0].copy()
    return out


def stage_camera(stage: Any, tris: FloatArray,
                 time: float | None = None) -> tuple[FloatArray, float, float]:
    """The view both renderers use: camera-to-world matrix (4x4, row vectors as USD writes
    them; its position in metres), focal length and horizontal aperture (same units as each
    other). The stage's first
    UsdGeom camera, else a 35 mm lens on a 36 mm aperture framing the whole scene from +Z at a
    distance of its diagonal (`tris`: the world-space triangles, (T, 3, 3))."""
    from pxr import UsdGeom

    cam_prim = next((p for p in stage.Traverse() if p.IsA(UsdGeom.Camera)), None)
    if cam_prim is not None:
        cam = UsdGeom.Camera(cam_prim).GetCamera(time_code(time))
        m = np.array(cam.transform, dtype=np.float64)
        m[3, :3] *= meters_per_unit(stage)        # metres, as the meshes are
        return (m, float(cam.focalLength),
                float(cam.horizontalAperture))
    lo, hi = tris.reshape(-1, 3).min(0), tris.reshape(-1, 3).max(0)
    centre, size = (lo + hi) / 2, float(np.linalg.norm(hi - lo))
    m = np.eye(4)
    m[3, :3] = centre + np.array([0.0, 0.0, size])
    return m, 35.0, 36.0
