"""Test support: the Python with Blender's bpy module (``.venv-bpy``, built by ``make bpy`` and
by ``make test``; ``USDIES_BPY_PYTHON`` names another). Under CI a missing bpy fails the test
that asks for it instead of skipping it, so a CI run cannot pass by testing nothing."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from corpus import ROOT


def bpy_python(what: str = "the Blender tests") -> str:
    """The interpreter to run bpy scripts with; skips (fails under CI) when there is none."""
    exe = os.environ.get("USDIES_BPY_PYTHON") or str(ROOT / ".venv-bpy" / "bin" / "python")
    ok = Path(exe).is_file() and subprocess.run(
        [exe, "-c", "import bpy"], capture_output=True, timeout=300).returncode == 0
    if not ok:
        msg = f"no Python with bpy at {exe} (make bpy builds .venv-bpy)"
        if os.environ.get("CI"):
            pytest.fail(f"{msg} (CI is set: {what} must run)")
        pytest.skip(msg)
    return exe
