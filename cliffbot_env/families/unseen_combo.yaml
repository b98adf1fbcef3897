# Test family "unseen_combo": parts training has, in combinations it never shows: the Moon's
# gravity (training: earth or Mars) on wide cliffs (5-6.5 m, training 3-5) with two or three
# slope breaks, convex and concave (training at most one), plus a few rocks and bumps.
preset: default
name: unseen_combo
description: "Test: Moon gravity, wide cliffs, 2-3 convex and concave breaks, rocks and bumps"
figure: "family: test"
anchor_x: -1.0
width: 6.0
length: 6.5
start: [0.8, 3.0]
time_limit_s: 120.0
randomize:
  slope_deg: [45.0, 65.0]
  width: [5.0, 6.5]
  start_x: [0.5, 1.0]
  start_y_frac: [0.35, 0.65]
  waypoints: [2, 3]
  waypoint_x: [1.5, 5.0]
  waypoint_y_frac: [0.2, 0.8]
  traction_mu: [0.4, 0.7]
  gravity: [moon]
  slope_breaks: [2, 3]
  slope_break_x: [1.0, 5.0]
  slope_break_deg: [-20.0, 20.0]
  slope_limits_deg: [30.0, 80.0]
  rocks: [1, 3]
  rock_size: [0.1, 0.2]
  rock_x: [1.2, 5.0]
  bumps: [1, 2]
  anchor_setback: [0.4, 1.0]
  angle_noise_std_deg: [0.2, 0.8]
