"""The time model of the paper's scenarios, calibrated once and then held.

Robots drive at the speed the paper's FLBBINN rows imply (`paper.robot_speed`, 1.4
m/s). BINN's fields are updated under one compute budget shared by every neuron of
every field (``time.neuron_updates_per_s``), so a larger network, or more targets,
waits longer for activity, as the paper argues. The budget is found once, here, on
the static scenario's query: the one at which plain BINN's robot waits as long as the
paper's static BINN row implies (`paper.implied_waits`: 52.6 s - 60.4 m / 1.4 m/s =
9.46 s). Every scenario file of ``scenarios/paper`` then carries that one number;
`flbbinn reproduce` reports each scenario's BINN wait beside the paper's implied one.

Run from the repository's root: ``python -m flbbinn.reproduce.calibrate`` prints the
budget and the waits it gives; ``--write`` puts it (rounded to three digits) and the
speed into every scenario file of ``scenarios/paper``.
"""

from __future__ import annotations

import argparse
import copy
import re
from pathlib import Path

from .. import sim
from .._yaml import read_yaml
from ..errors import ScenarioError
from ..scenario import build_scenario
from .paper import implied_waits, robot_speed


def binn_wait(path: Path, budget: float, speed: float) -> tuple[float, dict]:
    """Plain BINN's wait on the scenario's query (its time minus its path at `speed`)
    with the compute budget `budget` and robots at `speed`; and the run."""
    _, data, _ = read_yaml(path, ScenarioError)
    d = copy.deepcopy(data)
    d["time"] = {**d.get("time", {}), "neuron_updates_per_s": budget}
    d["time"].pop("updates_per_s", None)
    d["time"]["max_time_s"] = max(float(d["time"].get("max_time_s", 600)), 5000.0)
    for r in d["robots"]:
        r["speed_mps"] = speed
    sc = build_scenario(d, path)
    s, g = sim.query_ends(sc)
    run = sim.drive(sc, s, g)
    if not run["success"]:
        raise ScenarioError(f"{path}: BINN did not reach the query's target with budget {budget:g}")
    return run["mission_time_s"] - run["path_length_m"] / speed, run


def calibrate(static: Path, target_wait_s: float | None = None, speed: float | None = None, rel: float = 1e-3) -> float:
    """The budget (neuron updates per second) at which BINN's static query waits
    `target_wait_s` (the paper's implied 9.46 s by default). The wait falls as the
    budget grows: bisection on its logarithm."""
    v = speed if speed is not None else robot_speed()
    want = target_wait_s if target_wait_s is not None else implied_waits(v)["static"]
    lo, hi = 1e3, 1e6
    if not binn_wait(static, hi, v)[0] < want < binn_wait(static, lo, v)[0]:
        raise ScenarioError(f"{static}: a wait of {want:.2f} s is not between budgets {lo:g} and {hi:g}")
    while hi / lo > 1 + rel:
        mid = (lo * hi) ** 0.5
        if binn_wait(static, mid, v)[0] > want:
            lo = mid
        else:
            hi = mid
    return (lo * hi) ** 0.5


def write_into(folder: Path, budget: float, speed: float) -> list[Path]:
    """Puts `budget` and `speed` into every scenario file of `folder` (its time block's
    compute line and every robot's speed), keeping the files' comments."""
    done = []
    for p in sorted(folder.glob("*.yaml")):
        text = p.read_text()
        new = re.sub(
            r"(?m)^(  )(updates_per_s|neuron_updates_per_s): [^\n]*$",
            rf"\1neuron_updates_per_s: {budget:.0f}   # calibrated: python -m flbbinn.reproduce.calibrate",
            text,
        )
        new = re.sub(r"speed_mps: [0-9.]+(, radius_m)", rf"speed_mps: {speed:g}\1", new)
        if new != text:
            p.write_text(new)
            done.append(p)
    return done


def main() -> None:
    """The command line: ``python -m flbbinn.reproduce.calibrate [--write]``."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenarios", type=Path, default=Path("scenarios/paper"))
    ap.add_argument("--write", action="store_true", help="write the budget and the speed into every scenario file")
    a = ap.parse_args()
    v = robot_speed()
    budget = calibrate(a.scenarios / "static.yaml", speed=v)
    rounded = float(f"{budget:.3g}")
    print(f"robots at {v} m/s; budget {budget:.1f} neuron updates/s (written {rounded:g})")
    waits = implied_waits(v)
    for name in waits:
        p = a.scenarios / f"{name}.yaml"
        w, run = binn_wait(p, rounded, v)
        print(f"  {name}: BINN waits {w:.1f} s (paper implies {waits[name]:.1f} s), path {run['path_length_m']:.1f} m")
    if a.write:
        for p in write_into(a.scenarios, rounded, v):
            print(f"wrote {p}")


if __name__ == "__main__":
    main()
