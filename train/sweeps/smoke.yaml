# Four short runs (two routes x two seeds, 2,048 team steps each, one env copy): checks that a
# sweep works end to end on a new machine or cluster in a few minutes, and times the backends.
#
#   cliffbot sweep train/sweeps/smoke.yaml --out runs/smoke --max-parallel 2
routes: [ppo, mappo]
seeds: 2
timesteps: 2048
hparams: {n_envs: 1, n_steps: 512, batch_size: 256, n_epochs: 2}
train: {eval_freq: 0, eval_episodes: 3, save_freq: 1024}
