"""Write the example stages: a gallery, a street and an office, lit by photometric lights.

Each stage has a camera, a few meshes with display colours, and lights marked with
PhotometricLightAPI that use the profiles in stages/profiles/ (written by
stages/generate_profiles.py). Y is up, one unit is one metre. The meshes carry extents and
normals, so that the stages pass the validators studios run (usdchecker, NVIDIA's Omniverse
Asset Validator: tests/usd/test_studio_validators.py).

    .venv/bin/python stages/generate_stages.py      # rewrites stages/*.usda
"""

from __future__ import annotations

from pathlib import Path

from pxr import Gf, Usd, UsdGeom, UsdLux

import usdies  # noqa: F401  (registers PhotometricLightAPI before any stage is made)
from usdies.usd.schema import apply_photometric

HERE = Path(__file__).resolve().parent


def new_stage(name: str) -> Usd.Stage:
    path = HERE / f"{name}.usda"
    if path.exists():
        path.unlink()
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())
    return stage


def box(stage: Usd.Stage, path: str, lo: tuple[float, float, float],
        hi: tuple[float, float, float], colour: tuple[float, float, float]) -> None:
    """An axis-aligned box mesh (outward normals, right-handed winding)."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    pts = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
           (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    faces = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (1, 2, 6, 5), (0, 4, 7, 3)]
    mesh(stage, path, pts, faces, colour)


def quad(stage: Usd.Stage, path: str, corners: list[tuple[float, float, float]],
         colour: tuple[float, float, float]) -> None:
    """A one-sided quad, its front face towards where its corners turn counter-clockwise."""
    mesh(stage, path, corners, [(0, 1, 2, 3)], colour)


def face_normal(pts: list[tuple[float, float, float]], face: tuple[int, ...]) -> Gf.Vec3f:
    """A planar face's unit normal, the side its corners turn counter-clockwise from (USD's
    rightHanded orientation): the normal the renderers take from each triangle's edges."""
    a, b, c = (Gf.Vec3d(*pts[i]) for i in face[:3])
    return Gf.Vec3f(Gf.Cross(b - a, c - a).GetNormalized())


def mesh(stage: Usd.Stage, path: str, pts: list[tuple[float, float, float]],
         faces: list[tuple[int, ...]], colour: tuple[float, float, float]) -> None:
    """A polygon mesh with what studio validators ask of one (usdchecker, the Omniverse Asset
    Validator): an extent, and normals since it is not subdivided (one a face, flat shaded)."""
    m = UsdGeom.Mesh.Define(stage, path)
    points = [Gf.Vec3f(*p) for p in pts]
    m.CreatePointsAttr(points)
    m.CreateFaceVertexCountsAttr([len(f) for f in faces])
    m.CreateFaceVertexIndicesAttr([i for f in faces for i in f])
    m.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    m.CreateNormalsAttr([face_normal(pts, f) for f in faces])
    m.SetNormalsInterpolation(UsdGeom.Tokens.uniform)
    m.CreateExtentAttr(UsdGeom.PointBased.ComputeExtent(points))
    m.CreateDisplayColorAttr([Gf.Vec3f(*colour)])


def light(stage: Usd.Stage, path: str, position: tuple[float, float, float],
          rotate_xyz: tuple[float, float, float], profile: str, **controls: object) -> None:
    """A small sphere light at `position`, turned so its -Z axis (the profile's nadir) points
    where the luminaire aims."""
    lt = UsdLux.SphereLight.Define(stage, path)
    lt.CreateRadiusAttr(0.03)
    lt.CreateTreatAsPointAttr(True)
    x = UsdGeom.Xformable(lt.GetPrim())
    x.AddTranslateOp().Set(Gf.Vec3d(*position))
    x.AddRotateXYZOp().Set(Gf.Vec3f(*rotate_xyz))
    # a tight bake tolerance: renders compare pixel by pixel, where dim spill light counts too
    controls.setdefault("tolerance", 0.0005)
    apply_photometric(lt.GetPrim(), file=f"./profiles/{profile}", **controls)  # type: ignore[arg-type]


def camera(stage: Usd.Stage, position: tuple[float, float, float],
           rotate_xyz: tuple[float, float, float], focal: float = 24.0) -> None:
    cam = UsdGeom.Camera.Define(stage, "/World/Camera")
    cam.CreateFocalLengthAttr(focal)
    cam.CreateHorizontalApertureAttr(36.0)
    cam.CreateVerticalApertureAttr(20.25)
    cam.CreateClippingRangeAttr(Gf.Vec2f(0.05, 500.0))
    x = UsdGeom.Xformable(cam.GetPrim())
    x.AddTranslateOp().Set(Gf.Vec3d(*position))
    x.AddRotateXYZOp().Set(Gf.Vec3f(*rotate_xyz))


def gallery() -> None:
    """A gallery room 8 x 3.2 x 6 m: three paintings on the back wall, each lit by a 15 degree
    spot from the ceiling, and two masked 36 degree floods washing the side walls."""
    s = new_stage("gallery")
    box(s, "/World/Floor", (-4, -0.1, -3), (4, 0, 3), (0.45, 0.40, 0.35))
    quad(s, "/World/BackWall", [(-4, 0, -3), (4, 0, -3), (4, 3.2, -3), (-4, 3.2, -3)],
         (0.85, 0.84, 0.80))
    quad(s, "/World/LeftWall", [(-4, 0, 3), (-4, 0, -3), (-4, 3.2, -3), (-4, 3.2, 3)],
         (0.80, 0.78, 0.74))
    quad(s, "/World/RightWall", [(4, 0, -3), (4, 0, 3), (4, 3.2, 3), (4, 3.2, -3)],
         (0.80, 0.78, 0.74))
    colours = [(0.70, 0.15, 0.10), (0.12, 0.30, 0.60), (0.80, 0.65, 0.15)]
    for i, (x, c) in enumerate(zip((-2.5, 0.0, 2.5), colours, strict=True)):
        box(s, f"/World/Painting{i}", (x - 0.6, 1.1, -2.99), (x + 0.6, 2.0, -2.93), c)
        # from the ceiling 1.5 m in front of the wall, aimed at the painting's centre
        light(s, f"/World/Spot{i}", (x, 3.1, -1.5), (-46.0, 0.0, 0.0), "gallery_spot_15.ies")
    for i, (x, yaw) in enumerate(((-3.0, 35.0), (3.0, -35.0))):
        light(s, f"/World/Flood{i}", (x, 3.1, 1.0), (-60.0, yaw, 0.0),
              "gallery_flood_36.ies", mode="mask", desired_flux=900.0)
    camera(s, (0.0, 1.6, 5.0), (-4.0, 0.0, 0.0), focal=20.0)
    s.GetRootLayer().Save()


def street() -> None:
    """A 7 m road between two pavements and facades, lit by three 8 m road luminaires whose
    asymmetric distribution throws across the road (their C90 half-plane)."""
    s = new_stage("street")
    box(s, "/World/Road", (-3.5, -0.1, -40), (3.5, 0, 10), (0.12, 0.12, 0.13))
    box(s, "/World/PavementL", (-6.5, -0.1, -40), (-3.5, 0.15, 10), (0.45, 0.45, 0.45))
    box(s, "/World/PavementR", (3.5, -0.1, -40), (6.5, 0.15, 10), (0.45, 0.45, 0.45))
    box(s, "/World/FacadeL", (-7.5, 0, -40), (-6.5, 9, 10), (0.60, 0.52, 0.45))
    box(s, "/World/FacadeR", (6.5, 0, -40), (7.5, 9, 10), (0.55, 0.55, 0.60))
    for i, z in enumerate((0.0, -15.0, -30.0)):
        box(s, f"/World/Pole{i}", (-3.9, 0.15, z - 0.08), (-3.75, 8.0, z + 0.08),
            (0.3, 0.3, 0.32))
        # rotate X -90 (nadir down), then Y -90: the C90 half-plane faces across the road
        # (world +X) and C0 runs along it; the 2D texture is baked finer (grazing light)
        light(s, f"/World/Luminaire{i}", (-3.2, 8.0, z), (-90.0, -90.0, 0.0),
              "street_type2.ies", tolerance=0.0002)
    camera(s, (0.0, 1.7, 8.0), (-6.0, 0.0, 0.0), focal=22.0)
    s.GetRootLayer().Save()


def office() -> None:
    """An office 9 x 2.8 x 7 m with four desks under six recessed LED panels (EULUMDAT)."""
    s = new_stage("office")
    box(s, "/World/Floor", (-4.5, -0.1, -3.5), (4.5, 0, 3.5), (0.35, 0.38, 0.42))
    quad(s, "/World/BackWall", [(-4.5, 0, -3.5), (4.5, 0, -3.5), (4.5, 2.8, -3.5),
                                (-4.5, 2.8, -3.5)], (0.80, 0.80, 0.78))
    quad(s, "/World/LeftWall", [(-4.5, 0, 3.5), (-4.5, 0, -3.5), (-4.5, 2.8, -3.5),
                                (-4.5, 2.8, 3.5)], (0.78, 0.78, 0.76))
    for i, (x, z) in enumerate(((-2.2, -1.5), (2.2, -1.5), (-2.2, 1.5), (2.2, 1.5))):
        box(s, f"/World/Desk{i}", (x - 0.8, 0.72, z - 0.4), (x + 0.8, 0.75, z + 0.4),
            (0.72, 0.60, 0.45))
    k = 0
    for x in (-3.0, 0.0, 3.0):
        for z in (-1.5, 1.5):
            light(s, f"/World/Panel{k}", (x, 2.78, z), (-90.0, 0.0, 0.0), "office_panel.ldt")
            k += 1
    camera(s, (0.0, 1.5, 6.5), (-8.0, 0.0, 0.0), focal=18.0)
    s.GetRootLayer().Save()


def main() -> None:
    gallery()
    street()
    office()


if __name__ == "__main__":
    main()
