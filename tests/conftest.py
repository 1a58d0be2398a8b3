"""Shared test fixtures. Helpers that tests import are plain modules beside this one
(corpus.py: the real-profile corpus; ies_text.py: generated files; scaling.py: complexity
assertions) and benchmarks/fuzzing.py (the fuzzing engine); pytest puts both folders on
sys.path (``pythonpath`` in pyproject.toml)."""

from __future__ import annotations

from pathlib import Path

import pytest
from corpus import require_corpus


@pytest.fixture
def corpus() -> Path:
    """Path of ../shared/photometry/corpus (fails under CI when missing)."""
    return require_corpus()
