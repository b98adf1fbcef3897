# Hyperparameters of `cliffbot train --algo ppo-roles`: one policy per robot type (the two
# anchors share one, the rappeller has its own), each with its own critic on its own input.
# Radio faults (docs/radio.md): to train on stale team state, draw the radio per episode with
# scenario overrides of the PettingZoo env (the in-training evaluation draws them too):
#   cliffbot train --algo ppo-roles --scenario train \
#     --env-kwargs 'randomize.radio_latency_s=[0.0,0.3]' 'randomize.radio_dropout=[0.0,0.3]'
# or `env_kwargs: {randomize: {radio_latency_s: [0.0, 0.3], radio_dropout: [0.0, 0.3]}}` in a
# section below.
default:
  n_timesteps: 1500000      # team steps
  n_envs: 16
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 256
  batch_size: 1536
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
  indicator: type

CliffDescentField-v0:
  gamma: 0.995
