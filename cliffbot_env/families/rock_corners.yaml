# Test family "rock_corners": steep faces strewn with many, larger rocks (5-9 of 0.15-0.35 m,
# training 0-2 of 0.1-0.2 m) between the start and the goals, where a tether swept across the
# field catches on several corners at once; 2-3 waypoints, 120 s.
preset: default
name: rock_corners
description: "Test: steep faces strewn with 5-9 rocks where lines catch on several corners"
figure: "family: test"
anchor_x: -1.0
time_limit_s: 120.0
randomize:
  slope_deg: [55.0, 70.0]
  width: [3.0, 5.0]
  start_x: [0.5, 1.0]
  start_y_frac: [0.3, 0.7]
  waypoints: [2, 3]
  waypoint_x: [1.5, 4.5]
  waypoint_y_frac: [0.15, 0.85]
  traction_mu: [0.4, 0.7]
  rocks: [5, 9]
  rock_size: [0.15, 0.35]
  rock_corners: [4, 8]
  rock_x: [1.0, 4.0]
  rock_y_frac: [0.05, 0.95]
  anchor_setback: [0.4, 1.0]
  angle_noise_std_deg: [0.2, 0.8]
