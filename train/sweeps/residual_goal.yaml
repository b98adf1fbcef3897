# Does the residual do better when it moves the controller's goal instead of correcting its
# action? `residual` with `residual_goal: 0` (the study's route: a correction of the 8 action
# entries) and `residual_goal: 2.0` (two outputs that move the waypoint the controller is given
# by up to 2 m an axis; the team acts the controller's action on it: train/residual.py), five
# seeds each, the study's config, family, curriculum and selection, both arms on the same
# commit. Budget: 250,000 team steps a run for both arms alike (half the study's), so both arms
# see fewer curriculum stages and a faster learning-rate decay than the study's runs did.
#
# Why, set before any run: told its true position, the controller still fails most of its
# rock_corners episodes with a line caught on rock corners (docs/oracle_position.md); freeing a
# line takes a move of metres over seconds (back over the corner, to one side), which a
# per-cycle correction of the drives has not found in any variant so far (docs/residual_*.md).
# A moved goal is such a move, and the controller's own behaviors carry it out. The scale,
# 2 m, is about the largest distance between belief and truth in its failures
# (docs/failures.md), chosen before the runs; it is not tuned.
#
# The decision rule, fixed before the runs (the curriculum's and residual_context's): the
# route's config takes `residual_goal` if the selected policies (best/) win on 30 validation
# seeds of the train family widened x2 (disjoint 95% intervals, five seeds pooled by the
# two-level bootstrap) and do not lose on the train family's own 20 validation seeds. Test
# families never enter it; scripts/residual_variant.py computes the decision and reports the
# test families beside it.
#
#   cliffbot sweep train/sweeps/residual_goal.yaml --out runs/residual_goal
routes: [residual]
seeds: 5                      # 0..4
env: CliffDescent-v0
scenarios: [train]
timesteps: 250000             # team steps per run (half the study's, both arms alike)
grid: {residual_goal: [0, 2.0]}
train: {eval_freq: 50000, eval_episodes: 20, save_freq: 100000}
