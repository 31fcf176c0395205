# The paper's moving-obstacle scenario (Li & Yang 2024, Sec. V-A; SPEC section 6).
#
# The static scenario's map, robots, targets and query (see static.yaml for the layout
# of the eight blocks A-H), with one more static wall W (57-70, 38-40) from bar D to the
# map's east edge, and the moving obstacle. The paper: "Moving obstacles move downward
# and stop at positions ranging from (20,45) to (50,39) ... [they] fully block the gap
# before the robot navigates through it and thereby form U-shaped obstacles. The robot
# has to move away from the target". Our layout (the paper's figures are missing): the
# obstacle is a bar of four discs by equation (6) (lambda = 30 m^2, radius 5.5 m, each
# overlapping the next) that moves down 7 m at 0.5 m/s and stops after 14 s spanning
# (20, 45)-(50, 39), from block E over bar C to bar D. Without it the way north from the
# query's start (35, 2) to its target (60, 52) runs through the gap between C and D
# (W closes the way east of D); with it, E, the bar, C, D and W form a U open to the
# south, closed 14 s after the start, long before a robot from (35, 2) reaches it, so
# the robot turns away from the target and goes round E in the west. On its way the
# bar rolls over C. Robots keep out of its way: the planning grid blocks what the
# discs sweep in the next second (dynamic.lookahead_s).
schema: flbbinn/scenario
version: 1
name: moving
description: Paper moving-obstacle scenario, the static map with wall W plus a bar of four discs moving down to span (20, 45)-(50, 39), closing a U.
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
  - rect: [[57, 38], [70, 40]]   # W: D continues east to the edge (ours)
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
  lookahead_s: 1.0
  moving_obstacles:
    # the bar: four discs moving down together, stopping on the line (20, 45)-(50, 39)
    - {from: [20, 52], to: [20, 45], speed_mps: 0.5, lambda_m2: 30}
    - {from: [30, 50], to: [30, 43], speed_mps: 0.5, lambda_m2: 30}
    - {from: [40, 48], to: [40, 41], speed_mps: 0.5, lambda_m2: 30}
    - {from: [50, 46], to: [50, 39], speed_mps: 0.5, lambda_m2: 30}
