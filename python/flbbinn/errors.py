"""The exceptions of flbbinn: one base class, one subclass per kind of failure.

The Rust core's error enum is mapped to these classes in one place
(``crates/flbbinn-py/src/errors.rs``)."""

from __future__ import annotations


class FlbbinnError(Exception):
    """Base class of every error flbbinn raises on purpose."""


class ParameterError(FlbbinnError, ValueError):
    """A parameter is NaN, negative where it must not be, or absurd."""


class MapError(FlbbinnError, ValueError):
    """A map file or grid is malformed."""


class MapFormatError(MapError):
    """A map file is not in a format flbbinn reads, or is malformed (names file and line)."""


class MapTooLargeError(MapError, MemoryError):
    """A map would need more memory than this machine has."""


class ScenarioError(FlbbinnError, ValueError):
    """A scenario file is invalid; ``problems`` lists every problem with its place."""

    def __init__(self, message: str, problems: list[str] | None = None):
        self.problems = problems or [message]
        super().__init__(message)


class OutOfMapError(ScenarioError):
    """A position lies outside the map."""


class OccupiedError(ScenarioError):
    """A robot or target stands inside an obstacle."""


class UnreachableError(ScenarioError):
    """No robot can reach a target."""


class PlanningError(FlbbinnError):
    """A planner could not return a path (the subclass says why). Each class carries the
    error code Nav2's ComputePathToPose action gives the same failure
    (``NAV2_ERROR_CODE``: 300 unknown, 303/304 start/goal outside the map, 305/306
    start/goal occupied, 307 timeout, 308 no valid path), so a Nav2 planner plugin or a
    behaviour tree can pass it on."""

    NAV2_ERROR_CODE = 300


class StartBlockedError(PlanningError):
    """The start is off the map or in collision."""

    NAV2_ERROR_CODE = 305


class GoalBlockedError(PlanningError):
    """The goal is off the map or in collision."""

    NAV2_ERROR_CODE = 306


class StartOutsideMapError(StartBlockedError):
    """The start lies off the map."""

    NAV2_ERROR_CODE = 303


class GoalOutsideMapError(GoalBlockedError):
    """The goal lies off the map."""

    NAV2_ERROR_CODE = 304


class StartOccupiedError(StartBlockedError):
    """The start is inside an obstacle, or closer to one than the robot's radius."""

    NAV2_ERROR_CODE = 305


class GoalOccupiedError(GoalBlockedError):
    """The goal is inside an obstacle, or closer to one than the robot's radius."""

    NAV2_ERROR_CODE = 306


class PlanTimeoutError(PlanningError):
    """The time budget of a plan (``timeout_s``, ``--timeout``) ran out before it had a
    path: while the feature map was being learned, or before planning began."""

    NAV2_ERROR_CODE = 307


class NoPathError(PlanningError):
    """No collision-free path joins start and goal."""

    NAV2_ERROR_CODE = 308


class IncompleteError(NoPathError):
    """By the paper's rules (feature parameter ``plan_incomplete`` off) the feature
    matrix is not established before R_rep = 1: no plan, the robot uses BINN."""


class LoopDoesNotTerminateError(NoPathError):
    """Algorithm 3's loop as printed (``rules: printed``) would run for ever: it starts
    at f_target, whose cost is infinite, so it never improves a neighbour (docs/design.md)."""


class OutputError(FlbbinnError):
    """An output place (--out, a database) cannot be written: not a folder, not a
    regular file, or not writable. Checked before any work starts."""


class CancelledError(FlbbinnError):
    """A long computation was cancelled (Ctrl-C, a progress callback's False, or the
    `cancel` event of `flbbinn.learn` and `flbbinn.plan` set)."""


__all__ = [
    "CancelledError",
    "FlbbinnError",
    "GoalBlockedError",
    "GoalOccupiedError",
    "GoalOutsideMapError",
    "IncompleteError",
    "LoopDoesNotTerminateError",
    "NoPathError",
    "PlanTimeoutError",
    "PlanningError",
    "StartBlockedError",
    "StartOccupiedError",
    "StartOutsideMapError",
    "MapError",
    "MapFormatError",
    "MapTooLargeError",
    "OccupiedError",
    "OutOfMapError",
    "OutputError",
    "ParameterError",
    "ScenarioError",
    "UnreachableError",
]
