# Does the residual do better when its correction leaves the anchors' drives alone?
# `residual` whose learned correction changes the rappeller's drive and the two winches only
# (`residual_actions`), five seeds, the study's budget, family, curriculum and selection,
# against the study's own `residual` runs (the same config correcting all 8 entries).
#
# Why these four, set before any run from the train family alone: the controller keeps the
# anchors still except to relieve a caught line, and on the curriculum's widened train family
# (x4, validation seeds 10,000 + i) the study's shipped residual lets the anchors fall twice as
# often as the controller (6 vs 3 of 60 episodes); the controller's most common failure there,
# a line gone slack while the rappeller stands short of the waypoint, needs the drive and the
# winches. From:
#   python scripts/curriculum.py widen train 4 runs/residual_actions/train_x4.yaml
#   python scripts/failures.py --scenarios runs/residual_actions/train_x4.yaml --seed 10000 \
#       --episodes 60 --policies behavior residual:train/pretrained/residual_train \
#       --out runs/residual_actions/failures_x4_shipped.md
#
# The decision rule, fixed before the runs (the curriculum's): the route's config takes
# `residual_actions` if the selected policies (best/) win on 30 validation seeds of the train
# family widened x2 (disjoint 95% intervals, five seeds pooled by the two-level bootstrap) and
# do not lose on the train family's own 20 validation seeds. Test families never enter it;
# `python scripts/residual_variant.py residual_actions ...` computes the decision and reports
# the test families beside it.
#
#   cliffbot sweep train/sweeps/residual_actions.yaml --out runs/residual_actions
routes: [residual]
seeds: 5                      # 0..4
env: CliffDescent-v0
scenarios: [train]
timesteps: 500000             # team steps per run, as the study's
hparams: {residual_actions: [drive_x, drive_y, winch_l, winch_r]}
train: {eval_freq: 50000, eval_episodes: 20, save_freq: 100000}
