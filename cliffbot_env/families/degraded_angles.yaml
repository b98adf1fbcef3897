# Test family "degraded_angles": the nominal cliff seen through poor tether-angle sensors:
# a constant bias of -8..8 deg per sensor (training -2..2), gaussian noise of 1.5-3 deg
# (training 0.2-0.8) and 20-50% of the readings lost (training 0-5%).
preset: default
name: degraded_angles
description: "Test: tether-angle sensors with bias (+-8 deg), noise and 20-50% dropout"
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
  phi_bias_deg: [-8.0, 8.0]
  anchor_setback: [0.4, 1.0]
  angle_noise_std_deg: [1.5, 3.0]
  angle_dropout: [0.2, 0.5]
