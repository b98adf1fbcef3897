# Resolved config of this run (cliffbot train); every value used is here.
algo: residual-roles
env: CliffDescent-v0
scenario: train
env_kwargs:
  randomize:
    radio_latency_s:
    - 0.0
    - 0.3
    radio_dropout:
    - 0.0
    - 0.3
seed: 0
timesteps: 500000
n_envs: 16
vec_env: dummy
eval_freq: 50000
eval_episodes: 20
eval_seed: 10000
save_freq: 100000
device: cpu
threads: 1
config_file: /work/main/train/configs/residual-roles.yaml
config_sections:
- default
hyperparams:
  normalize:
    norm_obs: true
    norm_reward: true
  n_steps: 256
  batch_size: 1536
  n_epochs: 10
  learning_rate: lin_1e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  net_arch:
  - 64
  - 64
  activation_fn: tanh
  log_std_init: -1.0
  indicator: type
  value_norm: false
batch_size: 1536
rows_per_team_step: 3
layout:
  agents:
  - anchor_0
  - anchor_1
  - rappeller_0
  types:
  - anchor
  - rappeller
  indicator: type
  obs_dims:
  - 30
  - 30
  - 29
  act_dims:
  - 3
  - 3
  - 2
  state_dim: 0
  row_dim: 32
  n_indicator: 2
  indicator_types:
  - 0
  - 1
  type_act_dims:
  - 3
  - 2
  actor_dim: 32
