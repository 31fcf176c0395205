"""Learn a feature map on a ROS map once, plan in metres, keep the map for later.

Run from the repository root: ``python examples/plan_on_a_map.py [MAP.yaml [FIGURE.png]]`` (default:
the AWS small house, a ROS map with a negative origin, from tests/data). The tests
run it.
"""

from __future__ import annotations

import pickle
import sys
import tempfile
from pathlib import Path

import numpy as np

import flbbinn
from flbbinn import plots

ROOT = Path(__file__).resolve().parents[1]
map_file = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "tests" / "data" / "maps" / "ros" / "aws-small-house" / "map.yaml"

# 1. a map in the robot's frame: resolution and origin come from the yaml
m = flbbinn.load_map(map_file)
x0, x1, y0, y1 = m.extent_m()
print(f"{m.source}: {m.width}x{m.height} cells at {m.resolution_m} m, x {x0:.1f}..{x1:.1f} m, y {y0:.1f}..{y1:.1f} m")

# 2. learn once (seeded random BINN missions), for a robot of radius 0.3 m
fm = flbbinn.learn(m, robot_radius_m=0.3, missions=4, seed=0)
print(fm)

# 3. plan in world metres between two points the robot fits at: here the two feature
# neurons farthest apart
pts = fm.neurons_m
d = np.linalg.norm(pts[:, None] - pts[None], axis=2)
a, b = np.unravel_index(d.argmax(), d.shape)
start, goal = (float(pts[a][0]), float(pts[a][1])), (float(pts[b][0]), float(pts[b][1]))
p = fm.plan(start, goal)
print(p)
print("first waypoints (m):", p.path_m[:3].round(2).tolist())

# 4. look at it: the figure functions take an `ax` and return the figure
out = Path(sys.argv[2]) if len(sys.argv) > 2 else None
fig = plots.plan_on_map(m, p, fm, path=out)
print("figure with", len(fig.axes), "axes" + (f", written to {out}" if out else ""))

# 5. keep it: a feature-map file (what `flbbinn learn` writes) or a pickle
with tempfile.TemporaryDirectory() as d:
    fm.save(Path(d) / "fm.json")
    again = flbbinn.FeatureMap.load(Path(d) / "fm.json", m)
    same = pickle.loads(pickle.dumps(fm))
    for other in (again, same):
        q = other.plan(start, goal)
        assert q.length_m == p.length_m and (q.path_m == p.path_m).all()
print("the saved and the pickled feature map plan the same path")
