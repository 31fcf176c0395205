# The paper's house-like scenario (Li & Yang 2024, Sec. V-A; SPEC section 6), door L closed.
#
# 70 x 70 cells of 1 m, the paper's 1-based cells. The figure is missing from the paper;
# our layout from its text ("rooms with dead ends and doors"):
#   a hall across the middle (y 31-39) between two walls (y 29-30 and 40-41), the robots
#   at its ends (1, 35) and (70, 35); four rooms: SW and SE below (doors at x 11-15 and
#   56-60), NW and NE above (door L at x 11-15, the NE door at x 56-60), SW | SE and
#   NW | NE split by a wall at x 35-36 that has one passage, between NW and NE at
#   y 61-65. Dead ends: a wall up from the floor of SW (x 22-23, y 1-20), one down from
#   the ceiling of SE (x 45-46, y 10-28) and a shelf across NE (x 45-62, y 50-51).
#   Targets (12, 12) SW, (59, 12) SE, (60, 35) hall, (13, 57) NW, (59, 60) NE.
# Door L (x 11-15, y 40-41) is closed from the start: room NW is reached only through
# room NE and the passage between the north rooms, the far longer way; plain BINN
# robots wait at first while activity propagates that way.
schema: flbbinn/scenario
version: 1
name: house-closed
description: Paper house-like scenario, door L closed.
seed: 1
coordinates: cell1
map:
  size: [70, 70]
  resolution_m: 1.0
obstacles:
  # the hall's south wall, with the doors of rooms SW and SE
  - rect: [[1, 29], [10, 30]]
  - rect: [[16, 29], [55, 30]]
  - rect: [[61, 29], [70, 30]]
  # the hall's north wall, with door L (11-15) to room NW and the door of room NE
  - rect: [[1, 40], [10, 41]]
  - rect: [[16, 40], [55, 41]]
  - rect: [[61, 40], [70, 41]]
  # SW | SE, and NW | NE with the passage (61-65) between the north rooms
  - rect: [[35, 1], [36, 28]]
  - rect: [[35, 42], [36, 60]]
  - rect: [[35, 66], [36, 70]]
  # dead ends: a wall up from the floor of SW, one down from the ceiling of SE, a shelf in NE
  - rect: [[22, 1], [23, 20]]
  - rect: [[45, 10], [46, 28]]
  - rect: [[45, 50], [62, 51]]
robots:
  - {name: R1, start: [1, 35], speed_mps: 1.4, radius_m: 0.3}
  - {name: R2, start: [70, 35], speed_mps: 1.4, radius_m: 0.3}
targets:
  - [12, 12]
  - [59, 12]
  - [60, 35]
  - [13, 57]
  - [59, 60]
# beta unset: the paper's under its rules (robots climb (7)), 0 under ours (plain BINN)
parameters: {A: 10, B: 1, D: 1, mu: 1, E: 70, sigma: -0.5}
time:
  control_period_s: 0.1
  neuron_updates_per_s: 26300   # calibrated: python -m flbbinn.reproduce.calibrate
  max_time_s: 600
stall_timeout_s: 5
# Learning while the two robots rescue, then the query: a new robot in the hall at
# (40, 35) for a new rescue at (13, 57) in room NW.
features:
  th_theta_deg: 30
  th1: 3
  th2: 5
  query_start: [40, 35]
  query_target: [13, 57]
dynamic:
  doors:
    - shapes: [{rect: [[11, 40], [15, 41]]}]    # door L
      open: false
