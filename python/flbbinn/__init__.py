"""flbbinn: the feature-learning bio-inspired neural network planner of Li & Yang
(IEEE TIE 2024) for real-time collision-free rescue by teams of robots.

    >>> import flbbinn
    >>> sc = flbbinn.load_scenario("scenarios/paper/static.yaml")   # doctest: +SKIP
    >>> res = flbbinn.run(sc)                                        # doctest: +SKIP
"""

from __future__ import annotations

from . import errors
from ._core import FeatureMap, Field
from ._version import __version__
from .errors import FlbbinnError
from .maps import OccupancyMap, load_map, read_movingai, read_ros, read_scen, write_movingai, write_ros
from .scenario import Scenario, load_scenario
from .sim import run, run_with_features

__all__ = [
    "FeatureMap",
    "Field",
    "FlbbinnError",
    "OccupancyMap",
    "Scenario",
    "__version__",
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
