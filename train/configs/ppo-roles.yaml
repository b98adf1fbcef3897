# Hyperparameters of `cliffbot train --algo ppo-roles`: one policy per robot type (the two
# anchors share one, the rappeller has its own), each with its own critic on its own input.
default:
  n_timesteps: 2000000      # team steps
  n_envs: 8
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 256
  batch_size: 768
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  net_arch: [64, 64]
  activation_fn: tanh
  log_std_init: 0.0
  indicator: type

CliffDescentField-v0:
  gamma: 0.995
