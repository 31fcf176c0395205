"""What the paper reports, and what follows from it by arithmetic alone: its Tables I-III,
the robots' speed its FLBBINN rows imply, and the wait for activity its BINN rows imply.

Nothing here runs a simulation; every number is the paper's or computed from the
paper's numbers in the functions below.
"""

from __future__ import annotations

#: Tables I and II of the paper: scenario -> method -> (neurons, path length m, time s)
PAPER: dict[str, dict[str, tuple[int, float, float]]] = {
    "static": {"binn": (4900, 60.4, 52.6), "flbbinn": (18, 49.5, 35.4)},
    "moving": {"binn": (4900, 60.4, 51.9), "flbbinn": (19, 59.1, 42.2)},
    "sudden": {"binn": (4900, 65.8, 57.4), "flbbinn": (26, 65.2, 46.6)},
    "house-open": {"binn": (4900, 69.4, 60.3), "flbbinn": (18, 67.5, 48.2)},
    "house-closed": {"binn": (4900, 149.3, 143.3), "flbbinn": (18, 148.6, 110.3)},
    "real-map": {"binn": (33372, 49.2, 75.4), "flbbinn": (21, 45.5, 25.2)},
}
#: Table III of the paper: sigma -> (travel distance m, successes of 20); Yuan et al.'s row apart
PAPER_SIGMA: dict[float, tuple[float, int]] = {-1.5: (41.6, 20), -0.5: (45.5, 20), -0.1: (58.2, 20)}
PAPER_YUAN: tuple[float, int] = (42.3, 13)
#: the waits the paper's text states for its BINN robot (s): "waits for 10.1 s to stay at
#: the start position" (the house-like scenario, door closed) and "costs 45.3 s for the
#: robot to remain in the starting position" (the real map)
PAPER_STATED_WAITS: dict[str, float] = {"house-closed": 10.1, "real-map": 45.3}

TABLE1 = ["static", "moving", "sudden", "house-open", "house-closed"]
#: The scenarios whose FLBBINN rows give the robots' speed: the four whose path / time
#: ratios agree to two decimals (house-closed gives 1.35, the real map 1.81: see
#: `implied_speeds`).
SPEED_FROM = ["static", "moving", "sudden", "house-open"]


def implied_speeds() -> dict[str, float]:
    """FLBBINN plans at once, so its time is its path over the robots' speed: each
    scenario's path / time of the FLBBINN row (m/s)."""
    return {k: v["flbbinn"][1] / v["flbbinn"][2] for k, v in PAPER.items()}


def robot_speed() -> float:
    """The paper's robots' speed (m/s): the mean of `implied_speeds` over
    `SPEED_FROM`, rounded to 0.1 m/s (1.398, 1.400, 1.399, 1.400: 1.4)."""
    s = implied_speeds()
    return round(sum(s[k] for k in SPEED_FROM) / len(SPEED_FROM), 1)


def implied_waits(speed: float | None = None) -> dict[str, float]:
    """The time each BINN row spends not driving: its time minus its path at the
    robots' speed (s). BINN's robot waits until activity from the target reaches it."""
    v = speed if speed is not None else robot_speed()
    return {k: row["binn"][2] - row["binn"][1] / v for k, row in PAPER.items()}
