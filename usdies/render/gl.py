"""Render a processed stage with OpenGL: the real downstream consumer of the baked results.

The same image as :func:`usdies.render.stage.render_stage` (``reference=False``), computed the
way an engine would: the stage's meshes rasterised by moderngl on a headless EGL context into a
float32 framebuffer, and a fragment shader built on ``usdies/shaders/photometric.glsl`` (the
snippet engine developers copy) that sums every photometric light at each visible point,

    L = (albedo / pi) x sum over lights of  evaluatePhotometricLight(...)    cd/m2

with evaluatePhotometricLight = photometric:baked:intensity x texture(direction) x N.L / d^2.
Only the baked results are read from the stage (texture, layout, intensity), never the
profile files. Everything else follows the numpy renderer: the same triangles (polygons fanned,
display colour as albedo), two-sided surfaces with the normal flipped towards the eye, no
shadows, the stage's first camera (or the same view of the whole scene from +Z) with its
horizontal aperture fitted to the image width, pixel centres sampled once.

Needs moderngl (``pip install moderngl``) and an EGL implementation (Debian: ``libegl1
libegl-mesa0 libgl1-mesa-dri``; without a GPU Mesa's llvmpipe renders in software).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from typing import Any

import numpy as np

from ..errors import UsdiesError
from ..profile import FloatArray

__all__ = [
    "MAX_LIGHTS",
    "GLRender",
    "create_context",
    "photometric_glsl",
    "render_stage_gl",
    "render_stage_gl_buffers",
]

MAX_LIGHTS = 16
"""Lights one render handles: one sampler per light, within GL 3.3's 16 fragment units."""

_HELP = ("no headless OpenGL context could be created (moderngl on EGL). Install the EGL "
         "driver (Debian/Ubuntu: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri) and "
         "moderngl (pip install moderngl)")

_Y709 = (0.2126, 0.7152, 0.0722)


def photometric_glsl() -> str:
    """The text of ``usdies/shaders/photometric.glsl`` (no #version line)."""
    snippet = resources.files("usdies").joinpath("shaders").joinpath("photometric.glsl")
    return snippet.read_text(encoding="utf-8")


def create_context() -> Any:
    """A standalone moderngl context on headless EGL (needs GL 3.3).

    Raises:
        UsdiesError: moderngl is missing or no EGL context can be created; the message names
            the packages to install.
    """
    try:
        import moderngl
    except ImportError as e:
        raise UsdiesError(f"{_HELP}: moderngl is not importable ({e})") from e
    mgl: Any = moderngl          # its stubs type create_standalone_context's kwargs oddly
    try:
        ctx = mgl.create_standalone_context(backend="egl", require=330)
    except Exception as e:  # moderngl/glcontext raise bare Exceptions
        raise UsdiesError(f"{_HELP}: {e}") from e
    return ctx


@dataclass(frozen=True)
class GLRender:
    """What the GL render writes per pixel (row 0 at the top, as in the numpy renderer)."""

    luminance: FloatArray
    """Luminance, cd/m2, shape (H, W); 0 where no surface is hit."""
    illuminance: FloatArray
    """Illuminance on the visible surface, lux, shape (H, W); 0 where no surface is hit."""
    triangle: Any
    """Index of the visible triangle in usdies.render.scene.stage_meshes order, -1 for none."""
    hit: Any
    """Boolean mask of pixels that see a surface, shape (H, W)."""


@dataclass(frozen=True)
class _GLLight:
    position: FloatArray      # world, metres
    to_local: FloatArray      # 3x3, world direction (row vector) @ to_local = light frame
    intensity: float          # photometric:baked:intensity, cd
    layout: str               # "1d" or "2d"
    texture: str              # resolved path of the baked texture


def _gl_lights(stage: Any) -> list[_GLLight]:
    """The processed photometric lights, from their baked results only."""
    from .scene import processed_lights

    out = [_GLLight(position, to_local, float(b.intensity), str(b.layout), str(b.texture))
           for _prim, b, position, to_local in processed_lights(stage)]
    if len(out) > MAX_LIGHTS:
        raise UsdiesError(f"the GL renderer handles at most {MAX_LIGHTS} lights; the stage "
                          f"has {len(out)}")
    return out


_VERTEX = """
uniform mat4 u_worldToClip;     // world (metres) -> clip space
uniform mat4 u_worldToView;     // world -> camera space (camera looks along its -Z)
in vec3 in_position;            // metres, world space
in vec3 in_normal;              // unit face normal, world space
in vec3 in_albedo;              // display colour, linear, 0..1
out vec3 v_position;
out float v_depth;              // metres along the camera's view axis
flat out vec3 v_normal;
flat out vec3 v_albedo;
void main() {
    v_position = in_position;
    v_depth = -(u_worldToView * vec4(in_position, 1.0)).z;
    v_normal = in_normal;
    v_albedo = in_albedo;
    gl_Position = u_worldToClip * vec4(in_position, 1.0);
}
"""

_FRAGMENT = """
#define USDIES_LIGHTS {n}
uniform vec3 u_eye;                                   // camera position, metres, world
uniform float u_far;                                  // metres; linear depth scale
uniform vec3 u_lightPosition[USDIES_LIGHTS];          // metres, world
uniform mat3 u_worldToLight[USDIES_LIGHTS];           // world -> light frame
uniform float u_intensity[USDIES_LIGHTS];             // photometric:baked:intensity, cd
{samplers}
in vec3 v_position;
in float v_depth;
flat in vec3 v_normal;
flat in vec3 v_albedo;
out vec4 f_out;    // luminance cd/m2, illuminance lux, triangle index + 1, coverage
void main() {{
    // linear depth: 24-bit precision of far / 2^24 everywhere, coplanar-close surfaces resolve
    gl_FragDepth = clamp(v_depth / u_far, 0.0, 1.0);
    vec3 n = v_normal;
    if (dot(n, v_position - u_eye) > 0.0) {{
        n = -n;                                       // two-sided, towards the eye
    }}
    float e = 0.0;                                    // lux
{sum}
    float luminance = dot(v_albedo * (e / 3.14159265358979), vec3({y709}));
    f_out = vec4(luminance, e, float(gl_PrimitiveID + 1), 1.0);
}}
"""


def _program_sources(lights: list[_GLLight]) -> tuple[str, str, list[str]]:
    """Vertex and fragment shaders (GLSL 330 core) and the sampler uniform of each light."""
    samplers = [f"u_profile{k}" for k in range(len(lights))]
    decl = "\n".join(f"uniform sampler2D {s};" for s in samplers)
    terms = "\n".join(
        f"    e += evaluatePhotometricLight({s}, {'true' if lt.layout == '2d' else 'false'}, "
        f"u_intensity[{k}], u_lightPosition[{k}], u_worldToLight[{k}], v_position, n);"
        for k, (s, lt) in enumerate(zip(samplers, lights, strict=True)))
    head = "#version 330 core\n"
    frag = (head + photometric_glsl() + "\n"
            + _FRAGMENT.format(n=len(lights), samplers=decl, sum=terms,
                               y709=", ".join(repr(c) for c in _Y709)))
    return head + _VERTEX, frag, samplers


def _f4(a: Any) -> bytes:
    return np.ascontiguousarray(a, dtype=np.float32).tobytes()


def render_stage_gl_buffers(stage_path: str, *, width: int, height: int) -> GLRender:
    """Render a processed stage with OpenGL; luminance, illuminance, triangle ids and hits.

    Raises:
        UsdiesError: the stage cannot be opened, has no meshes or unprocessed lights, more than
            MAX_LIGHTS lights, or no GL context can be created.
    """

    from ..usd.schema import ensure_registered
    from .scene import read_texture, stage_camera, stage_meshes

    if width < 1 or height < 1:
        raise UsdiesError(f"image size must be positive, not {width}x{height}")
    ensure_registered()
    from ..usd.layers import open_stage

    stage = open_stage(stage_path)
    tris, albedo = stage_meshes(stage)
    if tris.shape[0] >= 1 << 24:
        raise UsdiesError("the GL renderer handles fewer than 2^24 triangles")
    lights = _gl_lights(stage)
    cam, focal, h_ap = stage_camera(stage, tris)
    v_ap = h_ap * height / width

    # the projection equivalent to the numpy rays: camera-space direction (x, y, -1) with
    # x = ndc_x * h_ap / (2 focal), y = ndc_y * v_ap / (2 focal)
    view = np.linalg.inv(cam)                                  # world -> camera, row vectors
    pts = tris.reshape(-1, 3)
    depth = -(pts @ view[:3, 2] + view[3, 2])
    far = max(float(depth.max()) * 1.25, 1e-3) + 1.0
    near = min(1e-4, far * 1e-7)   # clipping only; depth precision comes from linear depth
    proj = np.zeros((4, 4))                                    # column-vector convention
    proj[0, 0] = 2.0 * focal / h_ap
    proj[1, 1] = 2.0 * focal / v_ap
    proj[2, 2] = -(far + near) / (far - near)
    proj[2, 3] = -2.0 * far * near / (far - near)
    proj[3, 2] = -1.0
    # a USD row-vector matrix's bytes, read column-major by GL, are its column-vector form;
    # clip = p_row @ view @ proj.T, so the row-vector world->clip matrix is view @ proj.T
    world_to_clip = view @ proj.T

    normal = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    normal = normal / np.where(length > 0, length, 1.0)
    verts = np.concatenate([tris, np.repeat(normal[:, None, :], 3, axis=1),
                            np.repeat(albedo[:, None, :], 3, axis=1)], axis=2)

    textures: dict[str, FloatArray] = {}
    for lt in lights:
        if lt.texture not in textures:
            tex = read_texture(lt.texture)
            textures[lt.texture] = tex[:1] if lt.layout == "1d" else tex

    ctx = create_context()
    try:
        import moderngl

        vsrc, fsrc, samplers = _program_sources(lights)
        try:
            prog = ctx.program(vertex_shader=vsrc, fragment_shader=fsrc)
        except Exception as e:  # moderngl raises a bare Exception with the compiler log
            raise UsdiesError(f"the photometric shader does not compile: {e}") from e
        prog["u_worldToClip"].write(_f4(world_to_clip))
        prog["u_worldToView"].write(_f4(view))
        prog["u_eye"].write(_f4(cam[3, :3]))
        prog["u_far"].value = far
        prog["u_lightPosition"].write(_f4(np.stack([lt.position for lt in lights])))
        # to_local (world row vector @ to_local = local) has C-order bytes equal to the
        # column-major layout of the GLSL worldToLight (worldToLight * v_world = v_local)
        prog["u_worldToLight"].write(_f4(np.stack([lt.to_local for lt in lights])))
        prog["u_intensity"].write(_f4(np.array([lt.intensity for lt in lights])))

        gl_textures: dict[str, Any] = {}
        for path, data in textures.items():
            rows, cols = data.shape
            # numpy row 0 (the image's first row, gamma nearest 0) becomes t = 0: no flip
            t = ctx.texture((cols, rows), 1, data=_f4(data), dtype="f4")
            t.filter = (moderngl.LINEAR, moderngl.LINEAR)
            gl_textures[path] = t
        for unit, (name, lt) in enumerate(zip(samplers, lights, strict=True)):
            t = gl_textures[lt.texture]
            t.repeat_x = lt.layout == "2d"      # C wraps (GL_REPEAT); 1D u clamps
            t.repeat_y = False                  # gamma clamps (GL_CLAMP_TO_EDGE)
            prog[name].value = unit
            t.use(location=unit)

        vbo = ctx.buffer(_f4(verts))
        vao = ctx.vertex_array(prog, [(vbo, "3f 3f 3f", "in_position", "in_normal",
                                       "in_albedo")])
        colour = ctx.texture((width, height), 4, dtype="f4")       # RGBA32F
        depth_rb = ctx.depth_renderbuffer((width, height))
        fbo = ctx.framebuffer(color_attachments=[colour], depth_attachment=depth_rb)
        fbo.use()
        ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        vao.render(moderngl.TRIANGLES)
        raw = fbo.read(components=4, dtype="f4")
    finally:
        ctx.release()
    img = np.frombuffer(raw, dtype=np.float32).reshape(height, width, 4)[::-1]  # top row first
    hit = img[:, :, 3] > 0.5
    tri = np.where(hit, np.rint(img[:, :, 2]).astype(np.intp) - 1, -1)
    lum = np.where(hit, img[:, :, 0], 0.0).astype(np.float64)
    illum = np.where(hit, img[:, :, 1], 0.0).astype(np.float64)
    if not (np.isfinite(lum).all() and np.isfinite(illum).all()):
        raise UsdiesError("the GL render produced non-finite values")
    return GLRender(lum, illum, tri, hit)


def render_stage_gl(stage_path: str, *, width: int, height: int) -> FloatArray:
    """Luminance (cd/m2, shape (H, W), row 0 at the top) of a processed stage rendered with
    OpenGL from its baked results: the quantity of ``render_stage(...).luminance``.

    Raises:
        UsdiesError: as :func:`render_stage_gl_buffers`, including when no headless GL context
            can be created (the message names the packages to install).
    """
    return render_stage_gl_buffers(stage_path, width=width, height=height).luminance
