# Does the residual do better when it trains again on the train family's levels that failed?
# `residual` with and without `replay` (failure replay, train/replay.py: with probability 0.5
# an episode replays one of the last 256 training seeds whose episode failed, until it
# succeeds or has been replayed 4 times; otherwise a fresh seed), five seeds each, the study's
# config, family, curriculum and selection, both arms on the same commit. Budget: 250,000 team
# steps a run for both arms alike (the residual_context sweep's), two runs at a time on two
# cores.
#
# Why, set before any run: the untrained residual is the controller, which solves about 90%
# of the train family's validation episodes, so about nine in ten training episodes are ones
# it already solves; its failures (rock catches above all, docs/failures.md) are rare in
# training. Replaying them is prioritised level replay's remedy (Jiang et al., 2021) for
# rare hard levels of a procedurally generated family.
#
# The decision rule, fixed before the runs (the curriculum's, residual_actions' and
# residual_context's): the route's config takes `replay` if the selected policies (best/) win
# on 30 validation seeds of the train family widened x2 (disjoint 95% intervals, five seeds
# pooled by the two-level bootstrap) and do not lose on the train family's own 20 validation
# seeds. Test families never enter it; scripts/residual_variant.py computes the decision and
# reports the test families beside it.
#
#   cliffbot sweep train/sweeps/residual_replay.yaml --out runs/residual_replay --max-parallel 2
routes: [residual]
seeds: 5                      # 0..4
env: CliffDescent-v0
scenarios: [train]
timesteps: 250000             # team steps per run (the residual_context sweep's)
grid: {replay: [null, {p: 0.5, size: 256, tries: 4}]}
train: {eval_freq: 50000, eval_episodes: 20, save_freq: 100000}
