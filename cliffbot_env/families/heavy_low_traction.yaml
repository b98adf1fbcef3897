# Test family "heavy_low_traction": a heavy rappeller (15-20 kg, training 8-12) held by light,
# low-traction anchors (40-50 kg, mu 0.35-0.5; training 50-70 kg, 0.5-0.8) set back only
# 0.15-0.4 m from the edge (training 0.4-1.0): a slipping anchor soon goes over. The static
# tension at the start and at every waypoint stays below the anchors' traction (checked).
preset: default
name: heavy_low_traction
description: "Test: heavy rappeller, light low-traction anchors near the edge (slip and fall)"
figure: "family: test"
anchor_x: -0.4
time_limit_s: 90.0
randomize:
  slope_deg: [50.0, 60.0]
  width: [3.0, 4.0]
  start_x: [1.0, 1.5]
  start_y_frac: [0.4, 0.6]
  waypoints: [1, 3]
  waypoint_x: [2.0, 4.0]
  waypoint_y_frac: [0.3, 0.7]
  traction_mu: [0.4, 0.7]
  rappeller_mass: [15.0, 20.0]
  anchor_mass: [40.0, 50.0]
  anchor_mu: [0.35, 0.5]
  anchor_setback: [0.15, 0.4]
  angle_noise_std_deg: [0.2, 0.8]
