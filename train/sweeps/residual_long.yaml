# Does the residual do better with eight times the budget? `residual` with the study's config,
# family, curriculum and selection, five seeds, 2,000,000 team steps a run (the study's runs had
# 500,000, this sweep's base arm, train/sweeps/residual_goal.yaml's `residual_goal: 0` runs,
# 250,000). Why, set before any run: the study's budget was what its runs cost (172 team
# steps/s, 53 min a run, docs/results.md); since the speed work a residual run trains at about
# 2,500 team steps/s on one core, and the longer runs also reach the curriculum's widest stages
# (the study's reached x3-x4 by 500,000). The learning rate decays linearly over the budget
# in both arms, so the longer runs also take smaller late steps.
#
# The decision rule, fixed before the runs (the other residual options'): the route's config
# takes the budget if the selected policies (best/) win on 30 validation seeds of the train
# family widened x2 (disjoint 95% intervals, five seeds pooled by the two-level bootstrap)
# against the base arm and do not lose on the train family's own 20 validation seeds. Test
# families never enter it; scripts/residual_variant.py computes the decision and reports the
# test families beside it.
#
#   cliffbot sweep train/sweeps/residual_long.yaml --out runs/residual_long --max-parallel 5
routes: [residual]
seeds: 5                      # 0..4
env: CliffDescent-v0
scenarios: [train]
timesteps: 2000000            # team steps per run
train: {eval_freq: 100000, eval_episodes: 20, save_freq: 500000}
