"""flbbinn: the feature-learning bio-inspired neural network planner of Li & Yang
(IEEE TIE 2024) for real-time collision-free rescue by teams of robots.

    >>> import flbbinn
    >>> sc = flbbinn.load_scenario("scenarios/paper/static.yaml")   # doctest: +SKIP
    >>> res = flbbinn.run(sc)                                        # doctest: +SKIP
    >>> fm = flbbinn.learn(flbbinn.load_map("map.yaml"), robot_radius_m=0.3)  # doctest: +SKIP
    >>> fm.plan((-3.2, 1.1), (2.0, 4.0)).path_m                      # doctest: +SKIP

Positions are world metres everywhere in this API (`flbbinn.api`); the native module
`flbbinn._core` works in cells.
"""

from __future__ import annotations

from . import errors
from ._core import Field
from ._version import __version__
from .api import FeatureMap, Plan, learn, plan
from .errors import FlbbinnError
from .maps import OccupancyMap, load_map, read_movingai, read_ros, read_scen, write_movingai, write_ros
from .scenario import Scenario, load_scenario
from .sim import run, run_with_features

__all__ = [
    "FeatureMap",
    "Field",
    "FlbbinnError",
    "OccupancyMap",
    "Plan",
    "Scenario",
    "__version__",
    "errors",
    "learn",
    "load_map",
    "load_scenario",
    "plan",
    "read_movingai",
    "read_ros",
    "read_scen",
    "run",
    "run_with_features",
    "write_movingai",
    "write_ros",
]
