# Test family "steep_heavy_noisy": every range outside training's: steeper faces (70-80 deg,
# training 45-65 with breaks up to 70), a heavier rappeller (12-15 kg, training 8-12) and
# noisier tether angles and load cells (training: 0.2-0.8 deg, 0.5-2 N).
preset: default
name: steep_heavy_noisy
description: "Test: steeper (70-80 deg), heavier (12-15 kg), noisier sensing than training"
figure: "family: test"
anchor_x: -1.0
time_limit_s: 90.0
randomize:
  slope_deg: [70.0, 80.0]
  width: [3.0, 5.0]
  start_x: [0.5, 1.0]
  start_y_frac: [0.35, 0.65]
  waypoints: [1, 3]
  waypoint_x: [1.2, 4.0]
  waypoint_y_frac: [0.25, 0.75]
  traction_mu: [0.4, 0.7]
  rappeller_mass: [12.0, 15.0]
  motor_force: [18.0, 25.0]
  anchor_mass: [60.0, 80.0]
  anchor_mu: [0.6, 0.8]
  anchor_setback: [0.4, 1.0]
  angle_noise_std_deg: [1.0, 2.0]
  angle_dropout: [0.0, 0.05]
  tension_noise_std: [3.0, 5.0]
