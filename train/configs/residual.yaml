# Hyperparameters of `cliffbot train --algo residual` (train/residual.py): one PPO policy learns
# a correction to the behavior controller's action. It observes CliffDescent-v0's 25
# observations followed by the controller's 8 actions (33 in) and outputs the correction (8 out);
# the team acts clip(controller + correction). The actor's output layer starts at zero, so the
# untrained policy is the controller; the exploration noise is smaller than ppo's (the
# controller tolerates it: 95% of 20 train-family episodes with N(0, 0.6) added to its actions,
# 90% without) and the learning rate lower, since the starting point is already good.
# `default` applies everywhere; a section named after an env id or a scenario preset
# overrides it (default < env id < scenario). Keys: see `cliffbot train --help`.
default:
  n_timesteps: 500000       # team steps
  n_envs: 16
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 256              # per team copy: rollouts of 4096 team steps
  batch_size: 512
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
  # Widen the training ranges as success grows (train/curriculum.py): in steps of x0.5 up to
  # x4 while 80% of a stage's last 64 episodes succeed. Kept because it won on validation
  # (the train family widened x2, validation seeds): docs/curriculum.md.
  curriculum: {max_scale: 4.0, stages: 6, success: 0.8, window: 64}

CliffDescentField-v0:       # 4000-step episodes on the 30 m field cliff
  gamma: 0.995
