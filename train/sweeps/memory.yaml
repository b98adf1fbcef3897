# Does a short memory help the from-scratch team policy? `ppo` with `frame_stack: 4` (the last
# four observations, train/memory.py), five seeds, the study's budget and family, against the
# study's own `ppo` runs (the same config without the stack, the same seeds and budget). The
# comparison is on the train family's validation seeds only (never a test family):
#
#   cliffbot sweep train/sweeps/memory.yaml --out runs/memory
#   python scripts/memory.py runs/learned_vs_scripted runs/memory     # writes docs/memory.md
routes: [ppo]
seeds: 5                      # 0..4
env: CliffDescent-v0
scenarios: [train]
timesteps: 500000             # team steps per run, as the study's
hparams: {frame_stack: 4}
train: {eval_freq: 50000, eval_episodes: 20, save_freq: 100000}
