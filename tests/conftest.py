from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
#: the benchmark maps the tests read, vendored (tests/data/maps/SOURCES.md)
MAPS = ROOT / "tests" / "data" / "maps"


@pytest.fixture
def maps_dir() -> Path:
    return MAPS
