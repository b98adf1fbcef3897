# Hyperparameters of `cliffbot train --algo ppo`: one PPO policy commands the whole team
# through the Gymnasium env (CliffDescent-v0's 25 observations -> 8 actions).
# `default` applies everywhere; a section named after an env id or a scenario preset
# overrides it (default < env id < scenario). Keys: see `cliffbot train --help`.
default:
  n_timesteps: 1500000      # team steps
  n_envs: 16
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 256              # per team copy: rollouts of 4096 team steps
  batch_size: 512
  n_epochs: 10
  learning_rate: lin_3e-4   # linear decay to 0 over the budget
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  net_arch: [64, 64]
  activation_fn: tanh
  log_std_init: -0.5        # initial action noise std 0.61

CliffDescentField-v0:       # 4000-step episodes on the 30 m field cliff
  gamma: 0.995
