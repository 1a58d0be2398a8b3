"""The real-profile corpus in ../shared/photometry (or $USDIES_PHOTOMETRY), for tests.

A plain module (pytest puts tests/ on sys.path, see ``pythonpath`` in pyproject.toml), so test
modules import it as ``from corpus import ...``; the ``corpus`` fixture is in conftest.py.
Tests that use the corpus fail (not skip) when CI is set and the corpus is missing, so a CI run
can never pass by silently testing nothing.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

import pytest

import usdies

ROOT = Path(__file__).resolve().parent.parent
PHOTOMETRY = Path(os.environ.get("USDIES_PHOTOMETRY", ROOT.parent / "shared" / "photometry"))
CORPUS = PHOTOMETRY / "corpus"
EXTRA = PHOTOMETRY / "extra"


def _files(folder: Path) -> list[Path]:
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.glob("*/*") if p.is_file() and p.name != "MANIFEST.tsv")


def corpus_files() -> list[Path]:
    """Every photometric file of corpus/ and extra/ (empty when the corpus is missing)."""
    return _files(CORPUS) + _files(EXTRA)


@functools.cache
def readable_profiles() -> tuple[tuple[Path, usdies.PhotometricProfile], ...]:
    """(path, profile) of every corpus file that reads (UsdiesError skipped), read once per
    test session: profiles are frozen, so tests share them."""
    out = []
    for path in corpus_files():
        try:
            out.append((path, usdies.read_profile(path)))
        except usdies.UsdiesError:
            continue
    return tuple(out)


def require_corpus() -> Path:
    """The corpus folder; fails under CI and skips elsewhere when it is missing."""
    if not CORPUS.is_dir():
        msg = f"photometric corpus not found at {PHOTOMETRY}"
        if os.environ.get("CI"):
            pytest.fail(msg + " (CI is set: corpus tests must run)")
        pytest.skip(msg)
    return CORPUS


def corpus_file(rel: str) -> Path:
    """A file of the corpus by its path relative to corpus/ (or extra/)."""
    require_corpus()
    for base in (CORPUS, EXTRA):
        p = base / rel
        if p.is_file():
            return p
    pytest.fail(f"corpus file {rel} is missing")
