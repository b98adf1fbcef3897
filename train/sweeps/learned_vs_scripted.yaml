# The learned-vs-scripted study (docs/results.md): every learned route, five training seeds
# each, on the `train` family (domain randomisation of faces, breaks, rocks, masses, traction,
# gravity and sensors), each with its route's hyperparameters (train/configs/<route>.yaml) and
# one budget: 500,000 team steps a run (about 4 min of one quiet core for ppo, ~2,800 team
# steps/s; the residual routes run the controller inside and are slower; residual trains with
# the curriculum that widens the training ranges, residual-roles, one controller per robot,
# with radio faults drawn per episode: their configs). Selection (each run's best/) uses only
# the train family's validation seeds (10,000 + i, never a training episode's seed). Then the full suite of test families, every route's seeds pooled, against the behavior
# controller and the references on the same paired episodes.
#
#   cliffbot sweep train/sweeps/learned_vs_scripted.yaml --out runs/study
#   cliffbot sweep train/sweeps/learned_vs_scripted.yaml --backend ray --address auto ...
routes: [residual, ppo, mappo, ppo-roles, residual-roles]
seeds: 5                      # 0..4
env: CliffDescent-v0
scenarios: [train]
timesteps: 500000             # team steps per run
train: {eval_freq: 50000, eval_episodes: 20, save_freq: 100000}
evaluate:                     # 30 seeds a family: 27 policies x 6 families x 30 = 4,860 episodes
  suite: full
  episodes: 30
  policies: [behavior, behavior-paper]
