"""A profile's diagrams in one image: the photometric web, the polar candela diagram, headlines.

:func:`render_profile` draws, side by side,

1. the photometric web: the intensity surface r(direction) = I(direction) / Imax in 3D, a
   shaded mesh in the light's frame (emission along -Z is gamma 0, so a downlight's web hangs
   below the origin; C0 is +X, C90 is +Y), with equal axis scales;
2. the polar candela diagram of the C0-C180 and C90-C270 planes in the lighting convention:
   nadir (gamma 0) down, C0 (C90) on the right and C180 (C270) on the left, rings in candela;
3. the headline figures: maximum intensity, exact luminous flux, beam and field angles, the
   luminaire's name and the file's name.

The intensity comes from :func:`usdies.photometry.intensity_at`, so every symmetry and the
photometric types A and B are drawn in the same frame as they are sampled everywhere else.
matplotlib (the ``chart`` extra) draws on its Agg canvas, never through pyplot's global state;
OpenImageIO writes the image, atomically. Both are imported only when a diagram is drawn.
"""

from __future__ import annotations

import math
import os
import textwrap
from dataclasses import dataclass
from importlib import import_module
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ..errors import UsdiesError
from ..photometry import beam_angles, intensity_at, luminous_flux, max_intensity
from ..profile import FloatArray, PhotometricProfile

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["ProfileFigures", "plane_curve", "render_profile", "web_points"]

WEB_C_SAMPLES = 73
"""C planes of the drawn web, 0..360 degrees inclusive (5 degree steps)."""
WEB_GAMMA_SAMPLES = 121
"""Vertical angles of the drawn web, 0..180 degrees inclusive (1.5 degree steps)."""
POLAR_STEP = 0.25
"""Vertical angle step of the polar diagram's curves, degrees."""


@dataclass(frozen=True)
class ProfileFigures:
    """What :func:`render_profile` wrote and the figures it printed on the image."""

    path: str
    """The image written, as given (``os.fspath`` of the argument)."""
    max_intensity: float
    """Largest intensity of the profile, candela (:func:`usdies.max_intensity`)."""
    flux: float
    """Luminous flux, lumens: the exact integral (:func:`usdies.luminous_flux`)."""
    beam_c0_c180: float | None
    """Beam angle (50% of the maximum) in the C0-C180 plane, degrees; None if undefined."""
    beam_c90_c270: float | None
    """Beam angle (50% of the maximum) in the C90-C270 plane, degrees; None if undefined."""
    field_c0_c180: float | None
    """Field angle (10% of the maximum) in the C0-C180 plane, degrees; None if undefined."""
    field_c90_c270: float | None
    """Field angle (10% of the maximum) in the C90-C270 plane, degrees; None if undefined."""


def web_points(profile: PhotometricProfile, n_c: int = WEB_C_SAMPLES,
               n_gamma: int = WEB_GAMMA_SAMPLES) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Points of the photometric web, r(direction) = I(direction) / Imax, in the light's frame.

    The grid has `n_c` C planes from 0 to 360 degrees (both included, so the mesh closes) and
    `n_gamma` vertical angles from 0 to 180 degrees; the point at (C, gamma) is

        r x (sin gamma cos C, sin gamma sin C, -cos gamma),

    r the intensity there (:func:`usdies.intensity_at`) over :func:`usdies.max_intensity`
    (dimensionless, 0..1; 0 everywhere for a profile without light). Emission along -Z is
    gamma 0, C0 points to +X and C90 to +Y.

    Returns:
        x, y, z: arrays of shape (n_c, n_gamma), in units of Imax; row i is the plane
        C = 360 i / (n_c - 1), column j the angle gamma = 180 j / (n_gamma - 1).
    """
    if n_c < 2 or n_gamma < 2:
        raise ValueError("web_points needs at least 2 C planes and 2 vertical angles")
    c = np.linspace(0.0, 360.0, n_c)[:, None]
    g = np.linspace(0.0, 180.0, n_gamma)[None, :]
    peak = max_intensity(profile)
    cd = intensity_at(profile, c, g)
    r = cd / peak if peak > 0 else np.zeros_like(cd)
    cr, gr = np.radians(c), np.radians(g)
    sg = np.sin(gr)
    x: FloatArray = r * sg * np.cos(cr)
    y: FloatArray = r * sg * np.sin(cr)
    z: FloatArray = -r * np.cos(gr) * np.ones_like(cr)
    return x, y, z


def plane_curve(profile: PhotometricProfile, c: float,
                step: float = POLAR_STEP) -> tuple[FloatArray, FloatArray]:
    """The intensity in the half-plane `c` (degrees), as (gamma in degrees 0..180, candela)."""
    g = np.linspace(0.0, 180.0, round(180.0 / step) + 1)
    return g, intensity_at(profile, np.full_like(g, c), g)


def render_profile(profile: PhotometricProfile, path: str | os.PathLike[str], *,
                   size: tuple[int, int] = (1600, 800)) -> ProfileFigures:
    """Draw the profile's photometric web, polar candela diagram and figures into one image.

    Args:
        profile: the profile to draw (any photometric type and symmetry).
        path: the image to write; OpenImageIO picks the format from the suffix (``.png``
            usually). Written as 8-bit sRGB through a temporary file in the same folder and a
            rename, so a reader never sees a partial image.
        size: width and height of the image, pixels (at least 640 x 320; the width 1.6 to 3.5
            times the height). Text and lines scale with the height.

    Returns:
        The path and the figures printed on the image.

    Raises:
        UsdiesError: matplotlib is missing (install ``usdies[chart]``), OpenImageIO is missing,
            or the image cannot be written.
    """
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise UsdiesError("render_profile needs matplotlib: install 'usdies[chart]' "
                          f"(pip install 'usdies[chart]'); {exc}") from exc
    try:
        import OpenImageIO as oiio
    except ImportError as exc:
        raise UsdiesError(f"render_profile needs OpenImageIO to write images; {exc}") from exc

    target = os.fspath(path)
    width, height = (int(v) for v in size)
    if width < 640 or height < 320 or not 1.6 <= width / height <= 3.5:
        raise ValueError(f"size must be at least 640 x 320 pixels, width / height 1.6 to 3.5, "
                         f"not {width} x {height}")
    folder = os.path.dirname(os.path.abspath(target))
    if not os.path.isdir(folder):
        raise UsdiesError(f"{target}: the folder {folder} does not exist")

    beam, field = beam_angles(profile, 0.5), beam_angles(profile, 0.1)
    figures = ProfileFigures(
        path=target, max_intensity=max_intensity(profile), flux=luminous_flux(profile).value,
        beam_c0_c180=beam.c0_c180, beam_c90_c270=beam.c90_c270,
        field_c0_c180=field.c0_c180, field_c90_c270=field.c90_c270)

    # the layout is made for a page 8 inches high: the resolution follows the height asked for
    dpi = height / 8.0
    fig = Figure(figsize=(width / dpi, 8.0), dpi=dpi, facecolor="white")
    canvas: Any = FigureCanvasAgg(fig)  # its draw() and buffer_rgba() carry no annotations
    font = 11.0
    # the figures' column keeps its width (3.3 inches), the two diagrams share the rest
    left, right, wspace, text_width = 0.01, 0.985, 0.24, 3.3
    cells = (right - left) * fig.get_figwidth() / (1.0 + 2.0 * wspace / 3.0)
    panel = (cells - text_width) / 2.0
    grid = fig.add_gridspec(1, 3, width_ratios=(1.0, 1.0, text_width / panel), left=left,
                            right=right, bottom=0.08, top=0.84, wspace=wspace)
    _draw_web(fig, grid[0, 0], profile, font)
    _draw_polar(fig, grid[0, 1], profile, font)
    _draw_figures(fig, grid[0, 2], profile, figures, font)
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    _write_rgb(oiio, target, _exact_size(rgba[:, :, :3], width, height))
    return figures


# -- the three panels -----------------------------------------------------------------------------
def _draw_web(fig: Figure, cell: Any, profile: PhotometricProfile, font: float) -> None:
    """The photometric web: a Lambert-shaded mesh coloured by I / Imax."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import ListedColormap, Normalize
    from matplotlib.ticker import MaxNLocator

    elev, azim = 18.0, -58.0
    x, y, z = web_points(profile)
    quads, normals, radius = _web_mesh(x, y, z)
    cmap = ListedColormap(colormaps["plasma"](np.linspace(0.0, 0.9, 256)))  # no pale yellow
    norm = Normalize(0.0, 1.0)
    colours = cmap(norm(0.08 + 0.92 * radius))
    colours[:, :3] *= _lambert(normals, elev, azim)[:, None]
    ax: Any = fig.add_subplot(cell, projection="3d")  # Axes3D: mpl_toolkits has no type hints
    art3d: Any = import_module("mpl_toolkits.mplot3d.art3d")
    if len(quads):
        # edges in the faces' own colour close the hairline seams between neighbouring faces
        mesh = art3d.Poly3DCollection(quads, facecolors=colours, edgecolors=colours,
                                      linewidths=0.3)
        ax.add_collection3d(mesh)
    ax.scatter([0.0], [0.0], [0.0], color="black", s=10, depthshade=False)  # the luminaire

    lo = np.minimum([x.min(), y.min(), z.min()], 0.0)
    hi = np.maximum([x.max(), y.max(), z.max()], 0.0)
    half = float((hi - lo).max()) * 0.55 or 1.0
    mid = (lo + hi) / 2.0
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0), zoom=1.02)
    ax.view_init(elev=elev, azim=azim)
    ax.set_xlabel("X  (C0)", fontsize=font, labelpad=2)
    ax.set_ylabel("Y  (C90)", fontsize=font, labelpad=2)
    ax.set_zlabel("Z  (nadir = -Z)", fontsize=font, labelpad=2)
    ax.tick_params(labelsize=font * 0.75, pad=0)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(nbins=5, steps=[1, 2, 2.5, 5, 10]))
    _panel_title(fig, cell, "Photometric web, r = I / Imax", font)
    box = cell.get_position(fig)
    bar_ax = fig.add_axes((box.x0 + 0.3 * box.width, box.y0 + 0.005, 0.4 * box.width,
                           0.018 * font / 11.0))
    bar = fig.colorbar(ScalarMappable(norm=Normalize(-0.08 / 0.92, 1.0), cmap=cmap),
                       cax=bar_ax, orientation="horizontal")
    bar.set_ticks([0.0, 0.5, 1.0], labels=["0", "0.5", "1"])
    bar.ax.set_xlim(0.0, 1.0)
    bar.set_label("colour: I / Imax", fontsize=font * 0.8, labelpad=1)
    bar.ax.tick_params(labelsize=font * 0.75, pad=1)


def _panel_title(fig: Figure, cell: Any, title: str, font: float) -> None:
    """A panel's title, centred over its grid cell at the top of the figure."""
    box = cell.get_position(fig)
    fig.text((box.x0 + box.x1) / 2.0, 0.95, title, ha="center", va="top",
             fontsize=font * 1.2)


def _web_mesh(x: FloatArray, y: FloatArray,
              z: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The web's quads (N x 4 x 3), unit outward normals (N x 3) and mean radius (N,).

    Quads that collapse to a point or a line (dark directions, the poles) are left out, and
    long jumps between vertical angles (a cut-off) are split so that depth sorting holds.
    """
    p = _refine_gamma(np.stack([x, y, z], axis=-1))
    a, b, c, d = p[:-1, :-1], p[1:, :-1], p[1:, 1:], p[:-1, 1:]
    quads = np.stack([a, b, c, d], axis=2).reshape(-1, 4, 3)
    n = np.cross(c - a, d - b).reshape(-1, 3)   # the diagonals' cross product: area x 2
    length = np.linalg.norm(n, axis=1)
    keep = length > 1e-9 * max(float(length.max(initial=0.0)), 1e-300)
    quads, n, length = quads[keep], n[keep], length[keep]
    n = n / length[:, None]
    centre = quads.mean(axis=1)
    n = np.where((np.einsum("ij,ij->i", n, centre) < 0)[:, None], -n, n)
    radius = np.clip(np.linalg.norm(quads, axis=2).mean(axis=1), 0.0, 1.0)
    return quads, n, radius


def _refine_gamma(p: FloatArray, step: float = 0.04) -> FloatArray:
    """Points (n_c x n_gamma x 3) with rows inserted, by linear blending, between neighbouring
    vertical angles whose points lie more than `step` (units of Imax) apart in some plane.

    matplotlib sorts faces by their mean depth: a long face, such as the flat lid a cut-off at
    the horizon draws from the rim to the origin, would otherwise be painted over its
    neighbours."""
    gap = np.linalg.norm(np.diff(p, axis=1), axis=2).max(axis=0)
    pieces = np.clip(np.ceil(gap / step), 1, 40).astype(int)
    if int(pieces.max()) == 1:
        return p
    rows = [p[:, :1]]
    for j, k in enumerate(pieces):
        t = (np.arange(1, k + 1) / k)[None, :, None]
        rows.append(p[:, j:j + 1] * (1.0 - t) + p[:, j + 1:j + 2] * t)
    return np.concatenate(rows, axis=1)


def _lambert(normals: FloatArray, elev: float, azim: float) -> FloatArray:
    """Brightness of faces (outward normals) lit from over the viewer's left shoulder, 0.4..1."""
    e, a = math.radians(elev + 30.0), math.radians(azim - 35.0)
    light = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    out: FloatArray = 0.4 + 0.6 * np.clip(normals @ light, 0.0, 1.0)
    return out


def _draw_polar(fig: Figure, cell: Any, profile: PhotometricProfile, font: float) -> None:
    """Polar candela diagram: nadir down, C0 / C90 to the right, C180 / C270 to the left."""
    from matplotlib.projections.polar import PolarAxes
    from matplotlib.ticker import MaxNLocator

    ax = fig.add_subplot(cell, projection="polar")
    assert isinstance(ax, PolarAxes)
    ax.set_theta_zero_location("S")   # theta 0 (gamma 0, nadir) points down
    ax.set_theta_direction(1)         # counter-clockwise from the bottom: right is +theta
    peak = 0.0
    styles = (((0.0, 180.0), "C0-C180", "#c62828", "-"),
              ((90.0, 270.0), "C90-C270", "#1565c0", "--"))
    for (right, left), label, colour, style in styles:
        g, right_cd = plane_curve(profile, right)
        _, left_cd = plane_curve(profile, left)
        theta = np.radians(np.concatenate([-g[::-1], g[1:]]))
        cd = np.concatenate([left_cd[::-1], right_cd[1:]])
        ax.plot(theta, cd, style, color=colour, linewidth=1.6, label=label)
        peak = max(peak, float(cd.max()))
    if peak <= 0.0:
        peak = max_intensity(profile) or 1.0
    ticks = [float(t) for t in MaxNLocator(nbins=4, steps=[1, 2, 2.5, 5, 10]).tick_values(0, peak)
             if t > 0]
    top = max(ticks[-1] if ticks else peak, peak)
    ax.set_ylim(0.0, top)
    ring_ticks = [t for t in ticks if t <= top * (1 + 1e-9)]
    ax.set_yticks(ring_ticks, [_cd_label(t) for t in ring_ticks], fontsize=font * 0.8)
    ax.set_rlabel_position(172.0)     # the rings' labels, up and to the right of the zenith
    angles = np.arange(0.0, 360.0, 30.0)
    ax.set_thetagrids(angles, [f"{a if a <= 180 else 360 - a:.0f}°" for a in angles],
                      fontsize=font * 0.85)
    ax.grid(True, color="#b0b0b0", linewidth=0.6)
    _panel_title(fig, cell, "Polar candela diagram, candela", font)
    box = cell.get_position(fig)
    fig.legend(*ax.get_legend_handles_labels(), loc="upper center", ncols=2, frameon=False,
               bbox_to_anchor=((box.x0 + box.x1) / 2.0, 0.915), fontsize=font * 0.9)
    for xpos, text, align in ((0.0, "C180 / C270", "left"), (1.0, "C0 / C90", "right")):
        ax.text(xpos, -0.04, text, transform=ax.transAxes, ha=align, va="top",
                fontsize=font * 0.85, color="#444444")


def _draw_figures(fig: Figure, cell: Any, profile: PhotometricProfile, figures: ProfileFigures,
                  font: float) -> None:
    """The headline figures as a two-column table of text."""
    ax = fig.add_subplot(cell)
    ax.set_axis_off()
    name, file_name = _luminaire_name(profile), _file_name(profile)
    column = cell.get_position(fig).width * fig.get_figwidth() * 72.0   # points
    wrap = max(12, int(column / (font * 1.05 * 0.56)))                  # characters a line
    y = 1.0
    step = 0.06
    for title, value in (("Luminaire", name), ("File", file_name)):
        ax.text(0.0, y, title, fontsize=font * 0.85, color="#666666", va="top",
                transform=ax.transAxes)
        y -= step * 0.7
        lines = textwrap.wrap(value.replace("\n", " "), wrap) or ["-"]
        for line in lines[:3]:
            ax.text(0.0, y, line, fontsize=font * 1.05, va="top", transform=ax.transAxes)
            y -= step * 0.8
        y -= step * 0.4
    y -= step * 0.3
    rows = (
        ("Max intensity", f"{_number(figures.max_intensity)} cd"),
        ("Luminous flux", f"{_number(figures.flux)} lm"),
        ("Beam angle C0-C180", _angle(figures.beam_c0_c180)),
        ("Beam angle C90-C270", _angle(figures.beam_c90_c270)),
        ("Field angle C0-C180", _angle(figures.field_c0_c180)),
        ("Field angle C90-C270", _angle(figures.field_c90_c270)),
        ("Type, symmetry", f"{profile.photometric_type.name}, {profile.symmetry.value}"),
    )
    for title, value in rows:
        ax.text(0.0, y, title, fontsize=font, va="top", transform=ax.transAxes)
        ax.text(1.0, y, value, fontsize=font, va="top", ha="right", weight="bold",
                transform=ax.transAxes)
        y -= step
    ax.text(0.0, y - step * 0.3, "beam: 50% of max, field: 10% (full angles)",
            fontsize=font * 0.75, color="#666666", va="top", transform=ax.transAxes)


# -- formatting and output -------------------------------------------------------------------------
def _luminaire_name(profile: PhotometricProfile) -> str:
    """The luminaire's name (IES ``[LUMINAIRE]``, EULUMDAT line 9: its luminaire metadata),
    else "-"."""
    name = profile.luminaire.name
    return name.strip() if name and name.strip() else "-"


def _file_name(profile: PhotometricProfile) -> str:
    """The base name of the file the profile was read from, or "-"."""
    return os.path.basename(profile.source_path) if profile.source_path else "-"


def _number(v: float) -> str:
    """A candela or lumen figure: thousands separated, one decimal below 10,000."""
    if not math.isfinite(v):
        return str(v)
    return f"{v:,.0f}" if abs(v) >= 10_000 else f"{v:,.1f}"


def _angle(v: float | None) -> str:
    """A full angle in degrees, or "-" when undefined."""
    return "-" if v is None else f"{v:.1f}°"


def _cd_label(v: float) -> str:
    """A ring label of the polar diagram, candela."""
    return f"{v:,.0f}" if v >= 10 else f"{v:g}"


def _exact_size(rgb: npt.NDArray[np.uint8], width: int, height: int) -> npt.NDArray[np.uint8]:
    """`rgb` cropped or padded with white to exactly height x width (Agg rounds sizes down)."""
    out = np.full((height, width, 3), 255, dtype=np.uint8)
    h, w = min(height, rgb.shape[0]), min(width, rgb.shape[1])
    out[:h, :w] = rgb[:h, :w]
    return out


def _write_rgb(oiio: Any, path: str, rgb: npt.NDArray[np.uint8]) -> None:
    """Write 8-bit sRGB pixels (height x width x 3) through OpenImageIO, atomically."""
    from .._image import write_image

    del oiio  # imported by the caller to fail early; the writer imports it itself
    write_image(path, rgb.astype(np.float32) / 255.0, "uint8",
                {"oiio:ColorSpace": "sRGB",
                 "ImageDescription": "usdies photometric profile diagram"})
