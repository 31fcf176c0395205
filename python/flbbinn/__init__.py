"""flbbinn: the feature-learning bio-inspired neural network planner of Li & Yang
(IEEE TIE 2024) for real-time collision-free rescue by teams of robots.

    >>> import flbbinn
    >>> sc = flbbinn.load_scenario("static")   # a paper scenario, by name  # doctest: +SKIP
    >>> res = flbbinn.run(sc)                                        # doctest: +SKIP
    >>> res.success, res.mission_time_s, res.robots[0].trajectory    # doctest: +SKIP
    >>> fm = flbbinn.learn(flbbinn.load_map("map.yaml"), robot_radius_m=0.3)  # doctest: +SKIP
    >>> fm.plan((-3.2, 1.1), (2.0, 4.0)).path_m                      # doctest: +SKIP

Positions are world metres everywhere in this API (`flbbinn.api`); the native module
`flbbinn._core` works in cells.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from . import errors
from ._core import Field
from ._version import __version__
from .errors import FlbbinnError

# the rest loads when first used (``flbbinn.run`` loads flbbinn.api, and numpy with it),
# so that ``import flbbinn`` and ``flbbinn --help`` start fast
if TYPE_CHECKING:
    from .api import FeatureMap, Plan, RunResult, learn, plan, run
    from .maps import OccupancyMap, load_map, read_movingai, read_ros, read_scen, write_movingai, write_ros
    from .scenario import Scenario, load_scenario
    from .sim import run_with_features

#: where each name of the API lives (the imports above, for the type checker)
_LAZY = {
    **dict.fromkeys(["FeatureMap", "Plan", "RunResult", "learn", "plan", "run"], "api"),
    **dict.fromkeys(["OccupancyMap", "load_map", "read_movingai", "read_ros", "read_scen", "write_movingai", "write_ros"], "maps"),
    **dict.fromkeys(["Scenario", "load_scenario"], "scenario"),
    "run_with_features": "sim",
}


def __getattr__(name: str) -> Any:
    """A name of `_LAZY`, from its module, loaded now (PEP 562)."""
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "FeatureMap",
    "Field",
    "FlbbinnError",
    "OccupancyMap",
    "Plan",
    "RunResult",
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
