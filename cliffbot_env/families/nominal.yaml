# Test family "nominal": planar faces inside the training slopes, no rocks, bumps or breaks,
# nominal robots on earth and mild sensing. Where the controller is good: a learned policy
# should show no loss here.
preset: default
name: nominal
description: "Test: nominal planar cliffs on earth, no rocks, mild sensing"
figure: "family: test"
anchor_x: -1.0
time_limit_s: 90.0
randomize:
  slope_deg: [45.0, 65.0]
  width: [3.0, 5.0]
  start_x: [0.5, 1.0]
  start_y_frac: [0.3, 0.7]
  waypoints: [1, 3]
  waypoint_x: [1.2, 4.0]
  waypoint_y_frac: [0.2, 0.8]
  traction_mu: [0.4, 0.7]
  rappeller_mass: [9.0, 11.0]
  anchor_mu: [0.5, 0.8]
  anchor_setback: [0.4, 1.0]
  angle_noise_std_deg: [0.2, 0.5]
