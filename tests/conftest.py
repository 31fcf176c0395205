from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


def _shared() -> Path | None:
    for cand in (os.environ.get("FLBBINN_SHARED"), ROOT.parent / "shared"):
        if cand and (Path(cand) / "maps").is_dir():
            return Path(cand)
    return None


SHARED = _shared()
needs_shared = pytest.mark.skipif(SHARED is None, reason="../shared/maps (the benchmark maps) not found")


@pytest.fixture
def maps_dir() -> Path:
    assert SHARED is not None
    return SHARED / "maps"
