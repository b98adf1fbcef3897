# Does the residual learn more when it explores with gSDE? `residual` with `use_sde: true`
# (SB3's generalised state-dependent exploration, Raffin et al. 2022: the noise is
# latent(s) @ W, W drawn once a rollout of 256 steps, so a perturbation persists over
# seconds instead of changing every 0.1 s cycle), five seeds, the study's config, family,
# curriculum and selection. `log_std_init: -2.5` gives the same initial noise as the config's
# Gaussian at -1.0 (std 0.377 per action entry over a rollout of the untrained policy on the
# train family, against 0.368). Budget: 250,000 team steps a run; the base arm is the
# `residual_context: false` arm of train/sweeps/residual_context.yaml (the same config and
# budget, seeds 0-4), which these runs are compared with seed for seed.
#
# Why, set before any run: the controller's failures on rocks (docs/failures.md) need a
# maneuver of seconds (reel a slack line in, back off a caught one); independent Gaussian
# noise every cycle averages such a maneuver away, so PPO rarely sees one pay off. gSDE's
# correlated noise is the standard remedy for that on robots.
#
# The decision rule, fixed before the runs (the curriculum's and residual_context's): the
# route's config takes `use_sde` if the selected policies (best/) win on 30 validation seeds
# of the train family widened x2 (disjoint 95% intervals, five seeds pooled by the two-level
# bootstrap) and do not lose on the train family's own 20 validation seeds. Test families
# never enter it; scripts/residual_variant.py computes the decision and reports the test
# families beside it.
#
#   cliffbot sweep train/sweeps/residual_sde.yaml --out runs/residual_sde
routes: [residual]
seeds: 5                      # 0..4
env: CliffDescent-v0
scenarios: [train]
timesteps: 250000             # team steps per run, as the base arm
grid: {use_sde: [true], log_std_init: [-2.5]}
train: {eval_freq: 50000, eval_episodes: 20, save_freq: 100000}
