"""Shared test fixtures and markers. The tests live in folders by area (formats, photometry,
bake, usd, renderers, adapters, cli, system); helpers they import are plain modules beside this
one (corpus.py: the real-profile corpus; ies_text.py: generated files; scaling.py: complexity
assertions; machine.py: what some tests need of the machine; bpy_support.py: Blender's
Python) and benchmarks/fuzzing.py (the fuzzing engine); pytest puts both folders on sys.path
(``pythonpath`` in pyproject.toml).

Markers (:data:`NEEDS`, :data:`SLOW`): ``bpy`` (real Blender Cycles), ``node`` (three.js
under node), ``radiance`` (Radiance's tools), ``gl`` (OpenGL on EGL), ``openjd`` (the Open Job
Description CLI) and ``slow`` (the corpus-wide and process-heavy tests). ``make test`` runs
everything; ``make test-fast`` runs ``-m "not (bpy or node or radiance or gl or openjd or
slow)"`` for the inner loop."""

from __future__ import annotations

from pathlib import Path

import pytest
from corpus import require_corpus


@pytest.fixture
def corpus() -> Path:
    """Path of ../shared/photometry/corpus (fails under CI when missing)."""
    return require_corpus()


NEEDS = {
    "bpy": ("test_cycles", "test_blender_interchange", "test_blender_balance"),
    "node": ("test_consumer_threejs",),
    "radiance": ("test_consumer_radiance",),
    "gl": ("test_gl",),
    "openjd": ("test_farm",),
}
"""Marker -> the test modules that need that program."""

SLOW = ("test_consumer_usdlux", "test_renderer_files", "test_hardening", "test_hardening2",
        "test_hardening3_io", "test_clip_fifo", "test_bounded_cost", "test_fuzz_usd",
        "test_parse_cost::test_the_largest_table_in_the_largest_file",
        "test_parse_cost::test_a_header_of_a_million_odd_lines",
        "test_fuzz::test_the_long_runs_first_inputs_pass_too",
        "test_install")
"""Modules, or module::test-name prefixes, marked ``slow`` (each takes seconds: the corpus
through every consumer, processes killed and raced, the largest tables)."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        module = Path(str(item.fspath)).stem
        for mark, modules in NEEDS.items():
            if module in modules:
                item.add_marker(mark)
        name = f"{module}::{item.name}"
        if any(name.startswith(s) if "::" in s else module == s for s in SLOW):
            item.add_marker("slow")
