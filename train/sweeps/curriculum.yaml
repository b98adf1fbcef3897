# Does widening the training ranges as success grows help the residual routes generalise?
# `residual` and `residual-roles` with the curriculum of train/curriculum.py, five seeds each,
# the study's budget, family and selection, against the study's own runs of both routes (the
# same configs without the curriculum, the same seeds and budget). Only the training copies
# widen: selection (`best/`) stays on the train family's own validation seeds (10,000 + i).
#
# The curriculum's options were set before any run, from the controller on widened train-family
# episodes alone (40 training-seed episodes a scale; never a test family): it succeeds on 95%
# of them as they are, 88% at x2, 72% at x3, 55% at x4 (anchors fall). The ranges widen in
# steps of x0.5 up to x4 while 80% of the last 64 episodes of a stage succeed, so the policy
# widens them past x2 or so only by doing better than the controller there.
#
#   cliffbot sweep train/sweeps/curriculum.yaml --out runs/curriculum --max-parallel 10
routes: [residual, residual-roles]
seeds: 5                      # 0..4
env: CliffDescent-v0
scenarios: [train]
timesteps: 500000             # team steps per run, as the study's
hparams: {curriculum: {max_scale: 4.0, stages: 6, success: 0.8, window: 64}}
train: {eval_freq: 50000, eval_episodes: 20, save_freq: 100000}
