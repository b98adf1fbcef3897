# Hyperparameters of `cliffbot train --algo residual-roles` (train/residual.py): every robot runs
# the behavior controller on its own view (its sensors and the radio's team state) and one
# actor per robot type (anchors share one, the rappeller has its own, each with its own critic)
# learns a correction to that robot's part of the controller's action. A robot observes its own
# PettingZoo observation (27) followed by its part of the controller's action (3 or 2) and
# outputs the correction of that part; the output layers start at zero, so the untrained policy
# is the decentralised controller. Noise and learning rate as the central residual's.
# Trained for the radio (docs/radio.md): every training episode (and every in-training
# evaluation episode) draws its radio latency (0-0.3 s) and dropout (0-30%), so each robot
# learns on stale and lost team state; the clean radio is inside that range.
default:
  n_timesteps: 500000       # team steps
  env_kwargs: {randomize: {radio_latency_s: [0.0, 0.3], radio_dropout: [0.0, 0.3]}}
  n_envs: 16
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 256              # per team copy: rollouts of 4096 team steps
  batch_size: 1536
  n_epochs: 10
  learning_rate: lin_1e-4   # linear decay to 0 over the budget
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  net_arch: [64, 64]
  activation_fn: tanh
  log_std_init: -1.0        # initial action noise std 0.37
  indicator: type

CliffDescentField-v0:
  gamma: 0.995
