# The learned-vs-scripted study: the two learned routes, five training seeds each, on the
# training distribution (CliffDescent-v0, the randomised `default` scenario), each with the
# route's own hyperparameters (train/configs/<route>.yaml) and the budget of the shipped
# policies; then the benchmark's standard suite with the seeds of each route pooled, against
# the behavior controller and the two references. No residual route exists yet: add it to
# `routes` when it does.
#
#   cliffbot sweep train/sweeps/learned_vs_scripted.yaml --out runs/learned_vs_scripted
#   cliffbot sweep train/sweeps/learned_vs_scripted.yaml --backend ray --address auto ...
routes: [ppo, mappo]
seeds: 5                      # 0..4
env: CliffDescent-v0
timesteps: 1500000            # team steps per run
train: {eval_freq: 25000, eval_episodes: 20, save_freq: 100000}
evaluate:
  suite: standard
  episodes: 50
  policies: [behavior, random, velocity-sync]
