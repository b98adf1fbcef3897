# The per-robot residual (`residual-roles`: each robot's own controller on its own view over the
# radio, plus its type's learned correction) for the decentralised benchmark: five seeds, the
# study's family and selection, its config (train/configs/residual-roles.yaml: radio
# faults drawn per episode in training and validation). Then every radio condition against the
# decentralised controller on paired episodes (scripts/radio_page.py writes the page):
#
#   cliffbot sweep train/sweeps/radio_roles.yaml --out runs/radio_roles
#   cliffbot eval --radio clean latency_s=0.2 dropout=0.1 dropout=0.3 --suite full \
#       --episodes 5 --policies behavior 'residual-roles:runs/radio_roles/residual-roles_s*' \
#       --video 0 --out runs/radio_roles/radio
#   python scripts/radio_page.py runs/radio_roles/radio --out docs/radio_roles.md
routes: [residual-roles]
seeds: 5                      # 0..4
env: CliffDescent-v0
scenarios: [train]
# Budget: 200,000 team steps a run, two fifths of the study's (the shipped residual-roles
# policy was selected at 151,552), so that the five runs (~220 team steps/s each, two at a
# time on two cores, the controllers in Python dominating) and the benchmark fit one session.
timesteps: 200000             # team steps per run
train: {eval_freq: 50000, eval_episodes: 20, save_freq: 100000}
