# Test family "radio_faults": the training family's cliffs, team and sensors (every range as in
# train.yaml) with a faulty team radio drawn per episode: 0-0.3 s latency (0-3 control cycles)
# and 0-30% of the messages lost on each sender-receiver link (training: the clean radio).
# CliffDescent-v0 (the central team) has no radio: evaluate this family decentralised, through
# the PettingZoo env (`cliffbot eval --radio scenario`).
preset: default
name: radio_faults
description: "Test: the training cliffs with 0-0.3 s radio latency and 0-30% message loss"
figure: "family: test"
anchor_x: -1.0  # the largest setback drawn (the observation bounds are built from it)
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
  phi_bias_deg: [-2.0, 2.0]
  slope_breaks: [0, 1]
  slope_break_x: [1.5, 4.0]
  slope_break_deg: [-10.0, 10.0]
  slope_limits_deg: [35.0, 70.0]
  rocks: [0, 2]
  rock_size: [0.1, 0.2]
  rock_x: [1.2, 4.0]
  rock_y_frac: [0.1, 0.9]
  bumps: [0, 1]
  rappeller_mass: [8.0, 12.0]
  motor_force: [18.0, 25.0]
  anchor_mass: [50.0, 70.0]
  anchor_mu: [0.5, 0.8]
  anchor_setback: [0.4, 1.0]
  gravity: [earth, mars]
  angle_noise_std_deg: [0.2, 0.8]
  angle_dropout: [0.0, 0.05]
  tension_noise_std: [0.5, 2.0]
  radio_latency_s: [0.0, 0.3]
  radio_dropout: [0.0, 0.3]
