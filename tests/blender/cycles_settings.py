"""The Cycles settings under which a render is exact irradiance (run inside the bpy venv).

Shared by render_ies.py and render_stage.py: direct light only (no bounces, no light tree, no
light-sampling threshold, no clamping, no guiding), CPU, a fixed seed, no adaptive sampling or
denoising, film exposure 1, and a pixel filter that samples each pixel at its centre
(Blackman-Harris of width 0.01 px) or averages it (a box of 1 px). See render_ies.py's header
for what each one is measured to do.
"""

from __future__ import annotations

from typing import Any


def exact_render(scene: Any, *, width: int, height: int, threads: int, samples: int,
                 seed: int = 0, pixel: str = "point") -> None:
    """Set `scene` up to render exact direct irradiance: Cycles at `width` x `height` px on
    `threads` CPU threads, no world light, the settings of :func:`direct_light_only`, and a
    raw scene-linear 32-bit float OpenEXR output (view transform Standard, no look, exposure
    0, gamma 1, no curve)."""
    scene.world = None
    r = scene.render
    r.engine = "CYCLES"
    r.resolution_x, r.resolution_y = width, height
    r.resolution_percentage = 100
    r.pixel_aspect_x = r.pixel_aspect_y = 1.0
    r.film_transparent = False
    r.threads_mode = "FIXED"
    r.threads = threads
    r.use_persistent_data = False
    direct_light_only(scene, samples=samples, seed=seed, pixel=pixel)
    vs = scene.view_settings
    for name in ("Standard", "Raw"):
        try:
            vs.view_transform = name
            break
        except TypeError:
            continue
    vs.look = "None"
    vs.exposure = 0.0
    vs.gamma = 1.0
    vs.use_curve_mapping = False
    im = r.image_settings
    im.file_format = "OPEN_EXR"
    im.color_depth = "32"
    im.color_mode = "RGB"
    im.exr_codec = "ZIP"


def direct_light_only(scene: Any, *, samples: int, seed: int = 0, pixel: str = "point") -> None:
    """Set `scene`'s Cycles settings for exact, noise-free direct irradiance."""
    c = scene.cycles
    c.device = "CPU"
    c.samples = samples
    c.use_adaptive_sampling = False
    c.seed = seed
    c.use_animated_seed = False
    c.use_denoising = False
    c.max_bounces = 0
    c.diffuse_bounces = c.glossy_bounces = c.transmission_bounces = 0
    c.volume_bounces = c.transparent_max_bounces = 0
    c.use_light_tree = False
    c.light_sampling_threshold = 0.0
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = 0.0
    c.film_exposure = 1.0
    c.use_guiding = False
    if pixel == "point":
        c.pixel_filter_type = "BLACKMAN_HARRIS"
        c.filter_width = 0.01
    else:
        c.pixel_filter_type = "BOX"
        c.filter_width = 1.0


def white_lambert(bpy: Any, name: str = "usdies_white_lambert") -> tuple[Any, Any]:
    """A material of albedo exactly 1 (Diffuse BSDF, colour (1, 1, 1), roughness 0: Lambert,
    not Oren-Nayar) for Cycles, and its BSDF node."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True  # needed before Blender 6; harmless (deprecation warning) in 5.x
    nt = mat.node_tree
    nt.nodes.clear()
    bsdf = nt.nodes.new("ShaderNodeBsdfDiffuse")
    bsdf.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.0
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    out.target = "CYCLES"
    nt.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    return mat, bsdf
