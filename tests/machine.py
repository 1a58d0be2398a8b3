"""What some tests need of the machine (a mount, a PID namespace, strace): under CI a missing
facility fails the test that needs it, elsewhere it skips, so a CI run cannot pass by testing
nothing. A plain module (tests/ is on sys.path)."""

from __future__ import annotations

import os
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest


def need(ok: bool, msg: str) -> None:
    """Go on when `ok`; else fail under CI, skip elsewhere, saying `msg`."""
    if ok:
        return
    if os.environ.get("CI"):
        pytest.fail(f"{msg} (CI is set: this test must run)")
    pytest.skip(msg)


@contextmanager
def tmpfs(mnt: Path, size: str) -> Iterator[Path]:
    """A tmpfs of `size` (mount's syntax: 64k, 16m) mounted at `mnt` for the block."""
    mnt.mkdir(exist_ok=True)
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(mnt)],
                       capture_output=True, text=True, check=False)
    need(r.returncode == 0, f"cannot mount a tmpfs: {r.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], check=False)
