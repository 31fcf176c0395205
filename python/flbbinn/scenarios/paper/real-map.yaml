# The paper's real-world experiment (Li & Yang 2024, Sec. V-B; SPEC section 6) on a real
# building: the Willow Garage office map (scenarios/maps/willow-garage, 0.1 m cells,
# walls mostly "unknown" grey, read as obstacles), cropped to the 324 x 103 cells
# (32.4 m x 10.3 m, 33,372 neurons, the paper's count) whose lower-left cell is the
# file's cell (180, 150): offices and corridors, the free space one connected region.
# Positions are 0-based cells of the crop (coordinates: cell), each at least two cells
# clear of the obstacles inflated by the robot radius (0.3 m):
#   robots R1 (8, 50) west, R2 (150, 58) centre, R3 (233, 40) in the east corridor;
#   targets (60, 50), (95, 10), (197, 76), (120, 80), (272, 90), (41, 25);
#   afterwards a new robot at (10, 10) and a new target at (250, 82), across the map
#   (the corridor end beyond x = 255 is too narrow for the one-cell safety ring, so
#   FLBBINN could not reach a query target there; BINN, with no ring, can).
# Feature thresholds are in cells: at 0.1 m cells the paper's Th1 = 3, Th2 = 5 (metres
# on its 1 m grid) would put a neuron every 0.3 m, so Th1 = 15 and Th2 = 30 (1.5 m, 3 m).
schema: flbbinn/scenario
version: 1
name: real-map
description: Paper real-world experiment on a 324x103 crop of the Willow Garage map, three robots, six targets.
seed: 1
coordinates: cell
map:
  file: ../maps/willow-garage/willow-2010-02-18-0.10.yaml
  crop: [180, 150, 324, 103]
  unknown: obstacle
robots:
  - {name: R1, start: [8, 50], speed_mps: 1.4, radius_m: 0.3}
  - {name: R2, start: [150, 58], speed_mps: 1.4, radius_m: 0.3}
  - {name: R3, start: [233, 40], speed_mps: 1.4, radius_m: 0.3}
targets:
  - [60, 50]
  - [95, 10]
  - [197, 76]
  - [120, 80]
  - [272, 90]
  - [41, 25]
# beta unset: the paper's under its rules (robots climb (7)), 0 under ours (plain BINN)
parameters: {A: 10, B: 1, D: 1, mu: 1, E: 70, sigma: -0.5}
time:
  control_period_s: 0.1
  neuron_updates_per_s: 26300   # calibrated: python -m flbbinn.reproduce.calibrate
  max_time_s: 1500
stall_timeout_s: 5
features:
  th_theta_deg: 30
  th1: 15
  th2: 30
  query_start: [10, 10]
  query_target: [250, 82]
