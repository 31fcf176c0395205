# The paper's static scenario (Li & Yang 2024, Sec. V-A; SPEC section 6), run with plain BINN.
#
# 70 x 70 cells of 1 m, positions in the paper's 1-based cells (x right, y up).
# Robots at (1, 35) and (70, 35); ten targets. The figure with the obstacles is missing
# from the paper, whose text says only "a static obstacle environment without traps".
# Our layout: eight convex blocks (no dead ends, so no traps) spread so that every
# robot-target route has to bend around at least one of them:
#   A (18-26, 22-30) square left of centre      B (40-48, 14-22) square below centre
#   C (28-44, 40-42) a long horizontal bar, whose gap toward (20, 45) the moving
#     obstacle of the moving scenario closes into a U
#   D (52-56, 32-40) vertical bar right of centre   E (10-16, 42-46) block upper left
#   F (30-36, 52-62) tall block top centre        G (58-66, 54-58) block upper right
#   H (4-10, 20-24) block lower left
# All ten targets, the query robot (35, 2) and the query target (60, 52) are free.
#
# Parameters: the paper's, except A = 10 instead of 5. With A = 5 and mu = 1 the lateral
# gain 6.83 mu B exceeds A and free space settles on a plateau (zeta ~ 0.27) whose dips
# beside every obstacle outweigh a target's pull from about 15 cells on: the exact model
# has true local maxima there, and plain BINN robots stall (static-a5.yaml shows it:
# 19 stalls, 3 of 10 targets). At A = 10 the field decays and has no such maxima.
schema: flbbinn/scenario
version: 1
name: static
description: Paper static scenario, 70x70, two robots, ten targets, eight convex blocks.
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
