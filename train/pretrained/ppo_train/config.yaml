# Resolved config of this run (cliffbot train); every value used is here.
algo: ppo
env: CliffDescent-v0
scenario: train
env_kwargs: {}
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
config_file: /work/main/train/configs/ppo.yaml
config_sections:
- default
hyperparams:
  normalize:
    norm_obs: true
    norm_reward: true
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  learning_rate: lin_3e-4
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
  log_std_init: -0.5
batch_size: 512
rows_per_team_step: 1
