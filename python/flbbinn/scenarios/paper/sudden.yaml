# The paper's sudden-obstacle scenario (Li & Yang 2024, Sec. V-A; SPEC section 6).
#
# The static scenario's map, robots, targets and query (see static.yaml for the layout
# of the eight blocks A-H), plus two L-shaped obstacles that appear in front of a moving
# robot:
#   L1: a bar (33-45, 10-11) and a leg (44-45, 6-11), appearing 4 s after the start.
#       A robot that left (35, 2) heading north or north-east is then a few metres short
#       of it and inside the pocket it forms (open to the south-west): it must back out
#       and go round by the west or the east.
#   L2: a bar (45-52, 41-42) and a leg (45-46, 36-42). It closes the gap between bar C
#       (28-44, 40-42) and bar D (52-56, 32-40), the way north-east from the centre, and
#       appears when a robot first crosses the line y = 30 from x = 30 to x = 50. The bar
#       reaches over D's top so that no diagonal pinhole is left between them (the field
#       passes activity through one, a robot may not: see docs/design.md).
# Neither covers a target, a robot start or the query's ends.
schema: flbbinn/scenario
version: 1
name: sudden
description: Paper sudden-obstacle scenario, the static map plus two L-shaped obstacles that appear in front of moving robots.
seed: 1
coordinates: cell1
map:
  size: [70, 70]
  resolution_m: 1.0
obstacles:
  - rect: [[18, 22], [26, 30]]   # A
  - rect: [[40, 14], [48, 22]]   # B
  - rect: [[28, 40], [44, 42]]   # C
  - rect: [[52, 32], [56, 40]]   # D
  - rect: [[10, 42], [16, 46]]   # E
  - rect: [[30, 52], [36, 62]]   # F
  - rect: [[58, 54], [66, 58]]   # G
  - rect: [[4, 20], [10, 24]]    # H
robots:
  - {name: R1, start: [1, 35], speed_mps: 1.4, radius_m: 0.3}
  - {name: R2, start: [70, 35], speed_mps: 1.4, radius_m: 0.3}
targets:
  - [8, 35]
  - [15, 15]
  - [30, 10]
  - [54, 11]
  - [36, 29]
  - [59, 28]
  - [60, 45]
  - [63, 67]
  - [23, 55]
  - [7, 52]
# beta unset: the paper's under its rules (robots climb (7)), 0 under ours (plain BINN)
parameters: {A: 10, B: 1, D: 1, mu: 1, E: 70, sigma: -0.5}
time:
  control_period_s: 0.1
  neuron_updates_per_s: 26300   # calibrated: python -m flbbinn.reproduce.calibrate
  max_time_s: 400
stall_timeout_s: 5
# Feature learning while the two robots rescue (Algorithm 2), then the paper's query:
# a new robot at (35, 2) and a new target at (60, 52), planned with the feature matrix
# and, for comparison, with plain BINN. Under our rules the checks read the safety
# landscape (beta = 1, sigma = -0.5: a one-cell ring around obstacles); under the
# paper's the robots climb (7) with its beta and the checks read that landscape.
features:
  th_theta_deg: 30
  th1: 3
  th2: 5
  query_start: [35, 2]
  query_target: [60, 52]
dynamic:
  sudden_obstacles:
    - shapes: [{rect: [[33, 10], [45, 11]]}, {rect: [[44, 6], [45, 11]]}]    # L1
      at_s: 4
    - shapes: [{rect: [[45, 41], [52, 42]]}, {rect: [[45, 36], [46, 42]]}]    # L2
      trigger_line: [[30, 30], [50, 30]]
