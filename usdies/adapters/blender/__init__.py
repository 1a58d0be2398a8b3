"""Blender: a stage processed for the ``cycles`` target, imported by Blender's own USD
importer and given its photometry (an IES Texture node on every light).

Two halves, one on each side of the process boundary:

* :mod:`.manifest` (this package's Python, with pxr): reads the processed stage into a JSON
  manifest and runs Blender's Python on it (:func:`build_blend`, ``usdies blender``);
* :mod:`.usdies_blender` (Blender's Python: standard library and ``bpy`` only, loaded by its
  path, never imported here): imports the stage and applies the manifest.
"""

from .manifest import (
    FORMAT,
    LUMENS_PER_WATT,
    MANIFEST_VERSION,
    blender_manifest,
    bpy_python,
    build_blend,
    to_blender_matrix,
    write_manifest,
)

__all__ = ["FORMAT", "LUMENS_PER_WATT", "MANIFEST_VERSION", "blender_manifest", "bpy_python",
           "build_blend", "to_blender_matrix", "write_manifest"]
