# Fig. 4 of the paper (Sec. III; the figure is missing): "three typical examples of one
# robot" rescuing one target at sigma = -1.5, -0.5 and -0.1, the first clipping the
# obstacles' corners, the last keeping far from them. Our layout: a 40 x 30 field of
# 1 m cells with four blocks between the robot at (2, 3) and the target at (38, 27),
# with gaps of 4 to 7 cells between them (a two-cell ring on each side, sigma = -0.1
# with beta = 1, closes the narrowest under (7)).
#   A (8-14, 8-13)   B (18-24, 16-22)   C (27-32, 6-12)   D (10-14, 20-26)
# `flbbinn reproduce` runs it at each sigma under the paper's method (its robot climbs
# (7)) and under ours (a plan over the learned neurons through the safety landscape),
# each after learning from this mission; the query is the mission's own way.
schema: flbbinn/scenario
version: 1
name: fig4
description: Fig. 4, one robot and one target across four blocks (40x30, 1 m cells).
seed: 1
coordinates: cell1
map:
  size: [40, 30]
  resolution_m: 1.0
obstacles:
  - rect: [[8, 8], [14, 13]]    # A
  - rect: [[18, 16], [24, 22]]  # B
  - rect: [[27, 6], [32, 12]]   # C
  - rect: [[10, 20], [14, 26]]  # D
robots:
  - {name: R1, start: [2, 3], speed_mps: 1.4, radius_m: 0.3}
targets:
  - [38, 27]
# beta unset: the paper's under its rules (robots climb (7)), 0 under ours (plain BINN)
parameters: {A: 10, B: 1, D: 1, mu: 1, E: 70, sigma: -0.5}
time:
  control_period_s: 0.1
  neuron_updates_per_s: 26300   # the calibrated budget of static.yaml
  max_time_s: 400
stall_timeout_s: 5
features:
  th_theta_deg: 30
  th1: 3
  th2: 5
  query_start: [2, 3]
  query_target: [38, 27]
