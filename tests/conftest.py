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


def foreign_sqlite(path: Path) -> Path:
    """An SQLite file of someone else's (one table of its own) at `path`: what no bench,
    sweep or export may change."""
    import sqlite3

    con = sqlite3.connect(path)
    con.execute("CREATE TABLE mine (x)")
    con.commit()
    con.close()
    return path
