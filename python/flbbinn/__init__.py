"""flbbinn: the feature-learning bio-inspired neural network planner of Li & Yang
(IEEE TIE 2024) for real-time collision-free rescue by teams of robots.

    >>> import flbbinn
    >>> sc = flbbinn.load_scenario("scenarios/paper/static.yaml")   # doctest: +SKIP
    >>> res = flbbinn.run(sc)                                        # doctest: +SKIP
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("flbbinn")
except PackageNotFoundError:  # pragma: no cover
    __version__ = "0.0.0"

from . import errors
from ._core import FeatureMap, Field
from .errors import FlbbinnError
from .maps import OccupancyMap, load_map, read_movingai, read_ros, read_scen, write_movingai, write_ros
from .scenario import Scenario, load_scenario


def run(scenario: Scenario, progress=None) -> dict:
    """Runs a scenario and returns its results document (see ``flbbinn.results``)."""
    return run_with_features(scenario, progress)[0]


def run_with_features(scenario: Scenario, progress=None):
    """Runs a scenario; returns (results document, learned FeatureMap or None)."""
    from . import results, sim

    fs = scenario.spec.features
    fmap = sim.feature_map_for(scenario) if fs is not None and fs.enabled else None
    raw = sim.simulate(scenario, progress, fmap)
    feats = results.features_section(scenario, fmap, raw) if fmap is not None else None
    q = sim.query(scenario, fmap) if fmap is not None and scenario.query_m is not None else None
    return results.build(scenario, raw, feats, q), fmap


__all__ = [
    "FeatureMap",
    "Field",
    "FlbbinnError",
    "OccupancyMap",
    "Scenario",
    "errors",
    "load_map",
    "load_scenario",
    "read_movingai",
    "read_ros",
    "read_scen",
    "run",
    "run_with_features",
    "write_movingai",
    "write_ros",
]
