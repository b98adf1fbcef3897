# Four short runs (two routes x two seeds, 4,096 team steps each, one env copy): checks that a
# sweep works end to end on a new machine or cluster in a few minutes, and times the backends.
#
#   cliffbot sweep train/sweeps/smoke.yaml --out runs/smoke --max-parallel 2
routes: [ppo, mappo]
seeds: 2
timesteps: 4096
hparams: {n_envs: 1, n_steps: 512, batch_size: 256, n_epochs: 2}
train: {eval_freq: 0, eval_episodes: 5, save_freq: 2048}
