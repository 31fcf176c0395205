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
from ._core import Field
from .errors import FlbbinnError
from .maps import OccupancyMap, load_map, read_movingai, read_ros, read_scen, write_movingai, write_ros
from .scenario import Scenario, load_scenario


def run(scenario: Scenario, progress=None) -> dict:
    """Runs a scenario and returns its results document (see ``flbbinn.results``)."""
    from . import results, sim

    return results.build(scenario, sim.simulate(scenario, progress))


__all__ = [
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
    "write_movingai",
    "write_ros",
]
