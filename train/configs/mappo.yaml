# Hyperparameters of `cliffbot train --algo mappo`: decentralised shared actor (own
# observation + robot-type one-hot), centralised critic on the agent-specific global state
# (one-hot + own observation + state()). MAPPO's advice (Yu et al. 2022): value normalisation
# instead of reward scaling, few epochs, few large minibatches, clip 0.2.
# Radio faults (docs/radio.md): to train on stale team state, draw the radio per episode with
# scenario overrides of the PettingZoo env (the in-training evaluation draws them too):
#   cliffbot train --algo mappo --scenario train \
#     --env-kwargs 'randomize.radio_latency_s=[0.0,0.3]' 'randomize.radio_dropout=[0.0,0.3]'
# or `env_kwargs: {randomize: {radio_latency_s: [0.0, 0.3], radio_dropout: [0.0, 0.3]}}` in a
# section below.
default:
  n_timesteps: 1500000      # team steps
  n_envs: 16
  normalize: {norm_obs: true, norm_reward: false}
  value_norm: true
  n_steps: 256              # per team copy: rollouts of 4096 team steps
  n_minibatches: 4
  n_epochs: 5
  learning_rate: lin_5e-4   # linear decay to 0 over the budget
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 10.0
  net_arch: [64, 64]
  activation_fn: tanh
  log_std_init: -0.5        # initial action noise std 0.61
  indicator: type

CliffDescentField-v0:
  gamma: 0.995
