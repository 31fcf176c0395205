# The paper's moving-obstacle scenario (Li & Yang 2024, Sec. V-A; SPEC section 6).
#
# The static scenario's map, robots, targets and query (see static.yaml for the layout
# of the eight blocks A-H), plus one moving obstacle: a disc by equation (6),
# Gamma = |p - c|^2 / lambda < 1 with lambda = 30 m^2 (radius 5.5 m), whose centre moves
# at 0.5 m/s from (20, 45) down to (50, 39), where it stops (61 s after the start). There
# it fills the gap between the long bar C (28-44, 40-42) and the vertical bar D (52-56,
# 32-40): C, the disc and D form a U open to the south that a robot heading north-east
# must go around. On its way the disc rolls over bar C. Robots keep out of its way: the
# planning grid blocks what the disc sweeps in the next second (dynamic.lookahead_s).
schema: flbbinn/scenario
version: 1
name: moving
description: Paper moving-obstacle scenario, the static map plus a disc moving from (20, 45) to (50, 39).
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
  - {name: R1, start: [1, 35], speed_mps: 1.0, radius_m: 0.3}
  - {name: R2, start: [70, 35], speed_mps: 1.0, radius_m: 0.3}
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
parameters: {A: 10, B: 1, D: 1, mu: 1, E: 70, sigma: -0.5, beta: 0}
time:
  control_period_s: 0.1
  updates_per_s: 20        # on-board compute: 20 synchronous updates of every field per second
  max_time_s: 400
stall_timeout_s: 5
# Feature learning while the two robots rescue (Algorithm 2), then the paper's query:
# a new robot at (35, 2) and a new target at (60, 52), planned with the feature matrix
# and, for comparison, with plain BINN. Checks read the safety landscape (beta = 1,
# sigma = -0.5: a one-cell ring around obstacles).
features:
  th_theta_deg: 30
  th1: 3
  th2: 5
  beta: 1.0
  query_start: [35, 2]
  query_target: [60, 52]
dynamic:
  lookahead_s: 1.0
  moving_obstacles:
    - {from: [20, 45], to: [50, 39], speed_mps: 0.5, lambda_m2: 30}
