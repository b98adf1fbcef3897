# Sensor bias (for `cliffbot eval --scenarios`): no training config uses it.
# The default cliff with a constant, one-sided bias on every tether-angle sensor (both ends,
# both tethers), drawn per episode in 3-8 deg: the paper's follower friction (section 6,
# 0 <= dphi_L <= 10 deg). The `hard` variant's bias is symmetric (-5..5 deg) and comes with
# rocks and a slope change; this one isolates the bias.
preset: default
name: heldout_sensor_bias
description: "default cliff, every tether-angle sensor biased by +3..+8 deg (follower friction)"
figure: "section 6"
randomize:
  phi_bias_deg: [3.0, 8.0]
