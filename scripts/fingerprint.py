"""Fingerprints of what flbbinn computes, for checking that a change which should not
change results (a redesign, a speed-up) did not: learned feature sets, plans of every
kind (the paper's rules, the defaults, corners; with and without the planning index
built up front), the paper scenarios' results, steady fields in changing worlds (the
scale benchmark's dynamic cases) and the bench adapters' paths.

    python scripts/fingerprint.py --out before.json          # on the old build
    python scripts/fingerprint.py --out after.json           # on the new one
    python scripts/fingerprint.py --compare before.json after.json

Timings (wall and compute seconds) are left out of every hash; everything else is
hashed as the public API returns it. A build that adds outputs is compared with one
from before them by leaving the new keys out of the new build's hashes:

    python scripts/fingerprint.py --out after.json --drop livelocks livelocks_resolved

Needs the benchmark maps of ../shared/maps.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MAPS = ROOT.parent / "shared" / "maps"

#: map, learning missions, queries, with the paper-rule variant
PLAN_MAPS = [
    ("movingai/Boston_2_256.map", 2, 150, True),
    ("movingai/maze512-32-9.map", 2, 150, False),
    ("movingai/AR0011SR.map", 2, 150, False),
    ("movingai/den312d.map", 2, 150, True),
    ("movingai/room-32-32-4.map", 2, 60, True),
    ("ros/willow-garage/willow-2010-02-18-0.10.yaml", 2, 40, False),
    ("ros/aws-small-house/map.yaml", 2, 60, True),
]
#: keys left out of every hash (`--drop`)
DROPPED: set[str] = set()
TIMING_KEYS = {"wall_time_s", "compute_time_s", "wall_s", "elapsed_s", "learn_time_s", "time_per_period_s"}


def digest(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=repr).encode()).hexdigest()[:16]


#: the words and the numbers of an event as results files held them before events
#: carried typed fields (which repeat what the words say)
EVENT_KEYS = {"time_s", "kind", "robot", "target", "detail"}


def strip_timings(obj):
    if isinstance(obj, dict) and "kind" in obj and "detail" in obj:
        obj = {k: v for k, v in obj.items() if k in EVENT_KEYS}
    if isinstance(obj, dict):
        return {k: strip_timings(v) for k, v in obj.items() if k not in TIMING_KEYS and k not in DROPPED and not k.endswith("_wall_s")}
    if isinstance(obj, list):
        return [strip_timings(v) for v in obj]
    return obj


def plan_record(fmap, s, g):
    from flbbinn.errors import FlbbinnError

    try:
        p = fmap.plan_info(s, g)
    except FlbbinnError as e:
        return [type(e).__name__]
    return [p["waypoints"], p["via"], repr(p["length"]), p["searched_cells"], p["corners"]]


def queries(blocked: np.ndarray, n: int, seed: int):
    from flbbinn.featuremap import largest_region

    rng = np.random.default_rng(seed)
    cells = np.argwhere(largest_region(blocked, rng))
    pick = cells[rng.choice(len(cells), size=2 * n, replace=False)]
    return [((int(a[1]), int(a[0])), (int(b[1]), int(b[0]))) for a, b in zip(pick[::2], pick[1::2])]


def plans_section(out: dict) -> None:
    from flbbinn.bench.adapters import learn_point_robot
    from flbbinn.featuremap import learn_random
    from flbbinn.maps import OccupancyMap, load_map

    for rel, k, n, paper in PLAN_MAPS:
        t0 = time.perf_counter()
        m = load_map(MAPS / rel)
        blocked = np.ascontiguousarray(m.blocked)
        qs = queries(blocked, n, 7)
        name = Path(rel).stem if rel.startswith("movingai") else Path(rel).parent.name
        fmap = learn_point_robot(blocked, name, k, 0)
        out[f"{name}/learned"] = digest([fmap.neurons, fmap.matrix().tolist(), repr(fmap.representativeness())])
        # lazily: the index is built when plans ask for it
        out[f"{name}/default/lazy"] = digest([plan_record(fmap, s, g) for s, g in qs])
        fmap2 = learn_point_robot(blocked, name, k, 0)
        fmap2.prepare_planning()
        out[f"{name}/default/prepared"] = digest([plan_record(fmap2, s, g) for s, g in qs])
        fmap2.set_corners(True)
        out[f"{name}/corners/lazy"] = digest([plan_record(fmap2, s, g) for s, g in qs])
        fmap3 = learn_point_robot(blocked, name, k, 0)
        fmap3.set_corners(True)
        fmap3.prepare_planning()
        out[f"{name}/corners/prepared"] = digest([plan_record(fmap3, s, g) for s, g in qs] + [fmap3.corner_count()])
        if paper:
            grid = OccupancyMap.from_blocked(blocked, 1.0, (0.0, 0.0), name)
            fp = learn_random(grid, 0.0, missions=k, seed=0, field={"sigma": -1.5}, features={"chain": False, "repair": False, "join_radius": 0})
            out[f"{name}/paper/learned"] = digest([fp.neurons, fp.matrix().tolist()])
            out[f"{name}/paper/plans"] = digest([plan_record(fp, s, g) for s, g in qs])
        print(f"{name}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)


def scenarios_section(out: dict, names: list[str]) -> None:
    import flbbinn

    for name in names:
        t0 = time.perf_counter()
        sc = flbbinn.load_scenario(ROOT / "scenarios" / "paper" / f"{name}.yaml")
        doc, fmap = flbbinn.run_with_features(sc)
        out[f"scenario/{name}"] = digest(strip_timings(doc))
        if fmap is not None:
            out[f"scenario/{name}/features"] = digest(fmap.neurons)
        print(f"scenario {name}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)


#: the scale benchmark's cases whose steady fields follow a changing world (the
#: in-place and whole-map solves after each change, `SteadyField::settle`), which no
#: paper scenario runs: their compute model steps the fields
STEADY_DYNAMIC = [(64, 2, 4, "steady"), (128, 4, 8, "steady"), (128, 4, 8, "steady-1e-6")]


def steady_dynamic_section(out: dict) -> None:
    from flbbinn import sim
    from flbbinn.bench.scale import Case, scenario_data
    from flbbinn.scenario import build_scenario

    for size, robots, targets, compute in STEADY_DYNAMIC:
        t0 = time.perf_counter()
        case = Case(size, robots, targets, compute, True)
        doc = sim.simulate(build_scenario(scenario_data(case, 0)))
        out[f"steady-dynamic/{case.label}"] = digest(strip_timings(doc))
        print(f"steady-dynamic {case.label}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)


def bench_section(out: dict, planners: list[str]) -> None:
    import sqlite3
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        db = Path(d) / "bench.sqlite"
        cmd = [sys.executable, "-m", "flbbinn.cli", "bench", "--quick", "--db", str(db), "--maps", str(MAPS)]
        for p in planners:
            cmd += ["--planner", p]
        subprocess.run(cmd, check=True, capture_output=True, cwd=d)
        con = sqlite3.connect(db)
        rows = con.execute(
            "SELECT p.name, m.name, q.id, r.success, r.valid, r.failure, r.message, r.length, r.ratio_optimal, r.ratio_reference, r.waypoints "
            "FROM runs r JOIN planners p ON p.id = r.planner_id JOIN queries q ON q.id = r.query_id JOIN maps m ON m.id = q.map_id ORDER BY p.name, m.name, q.id"
        ).fetchall()
        for p in planners:
            out[f"bench/{p}"] = digest([[repr(v) for v in r] for r in rows if r[0] == p])


def reproduce_section(out: dict) -> None:
    import tempfile

    from flbbinn import reproduce

    with tempfile.TemporaryDirectory() as d:
        doc = reproduce.reproduce(Path(d), quick=True, scenarios=ROOT / "scenarios" / "paper")
        for k, v in strip_timings(doc).items():
            out[f"reproduce/{k}"] = digest(strip_timings(v))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path)
    ap.add_argument("--compare", nargs=2, type=Path)
    ap.add_argument("--only", choices=["plans", "scenarios", "steady-dynamic", "bench", "reproduce"], help="one section only")
    ap.add_argument("--scenarios", nargs="*", default=["static", "moving", "sudden", "house-open", "house-closed", "real-map", "static-a5"])
    ap.add_argument("--drop", nargs="*", default=[], metavar="KEY", help="keys left out of every hash (outputs added since the build compared with)")
    a = ap.parse_args()
    DROPPED.update(a.drop)
    if a.compare:
        x, y = (json.loads(p.read_text()) for p in a.compare)
        diff = sorted(k for k in x.keys() | y.keys() if x.get(k) != y.get(k))
        for k in diff:
            print(f"DIFFERENT {k}: {x.get(k)} -> {y.get(k)}")
        print(f"{len(x.keys() & y.keys()) - len([k for k in diff if k in x and k in y])} of {len(x.keys() | y.keys())} identical")
        return 1 if diff else 0
    out: dict = {}
    if a.only in (None, "plans"):
        plans_section(out)
    if a.only in (None, "scenarios"):
        scenarios_section(out, a.scenarios)
    if a.only in (None, "steady-dynamic"):
        steady_dynamic_section(out)
    if a.only in (None, "bench"):
        bench_section(out, ["flbbinn", "flbbinn-neurons", "binn"])
    if a.only in (None, "reproduce"):
        reproduce_section(out)
    text = json.dumps(out, indent=1, sort_keys=True)
    if a.out:
        a.out.write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
