# Resolved config of this run (cliffbot train); every value used is here.
algo: residual
env: CliffDescent-v0
scenario: train
env_kwargs: {}
seed: 3
timesteps: 500000
n_envs: 16
vec_env: dummy
eval_freq: 50000
eval_episodes: 20
eval_seed: 10000
save_freq: 100000
device: cpu
threads: 1
config_file: /work/main/train/configs/residual.yaml
config_sections:
- default
hyperparams:
  normalize:
    norm_obs: true
    norm_reward: true
  n_steps: 256
  batch_size: 512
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
  curriculum:
    max_scale: 4.0
    stages: 6
    success: 0.8
    window: 64
batch_size: 512
rows_per_team_step: 1
