# Does the residual do better when it also sees what the controller believes? `residual` with
# and without `residual_context` (the controller's position belief relative to the waypoint,
# its sub-goal, each line's payout less the straight distance to the belief, the lines it
# believes caught, dead reckoning, its mode: train/residual.py CONTEXT_NAMES), five seeds each,
# the study's config, family, curriculum and selection, both arms on the same commit. Budget:
# 250,000 team steps a run, half the study's, for both arms alike (the ten runs share two
# cores: ~330 team steps/s each under the widened curriculum, ~13 min a run), so both arms
# see fewer curriculum stages and a faster learning-rate decay than the study's runs did.
#
# Why, set before any run: the controller's most common failure (docs/failures.md) is a line
# gone slack while its belief sits at the waypoint; from the observation alone a feed-forward
# correction cannot tell the controller believes it has arrived (the belief is the
# controller's memory, not a sensor), and the issue names the controller's mode as an input.
#
# The decision rule, fixed before the runs (the curriculum's and residual_actions'): the
# route's config takes `residual_context` if the selected policies (best/) win on 30
# validation seeds of the train family widened x2 (disjoint 95% intervals, five seeds pooled
# by the two-level bootstrap) and do not lose on the train family's own 20 validation seeds.
# Test families never enter it; scripts/residual_variant.py computes the decision and reports
# the test families beside it.
#
#   cliffbot sweep train/sweeps/residual_context.yaml --out runs/residual_context
routes: [residual]
seeds: 5                      # 0..4
env: CliffDescent-v0
scenarios: [train]
timesteps: 250000             # team steps per run (half the study's, both arms alike)
grid: {residual_context: [false, true]}
train: {eval_freq: 50000, eval_episodes: 20, save_freq: 100000}
