"""Targeted mutation testing: each listed bug must make its named tests fail.

Every mutation is an exact text replacement in one file, with the tests that must catch it.
A mutation is caught when every one of its named tests fails.
The repository is copied once to a temporary folder (tracked and untracked, not ignored files);
each mutation is applied there, its tests run, and the file restored: the working tree is never
touched. A mutation whose old text is not found exactly once is STALE (the code moved on: update
the list) and counts as a failure, as does a mutation that survives.

    python scripts/mutants.py              # all; exit status 1 unless every one is caught
    python scripts/mutants.py -k stats     # those whose name contains "stats"
    python scripts/mutants.py --list       # the table of mutations and their tests

Run by ``make mutants`` (not part of ``make test``: it runs the named tests once per mutation).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutation:
    """One bug: replace ``old`` (exactly once) by ``new`` in ``path``; ``tests`` must fail."""

    name: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]


ST = "tests/test_stats.py"
RW = "tests/test_reward.py"
SEED = "tests/test_seeding.py"
FUS = "tests/test_fusion.py"
ROLL = "tests/test_rolling.py"
SHIP = "tests/test_shipped_policies.py"
FALL = "tests/test_fallbacks.py"
ACT = "tests/test_actuators.py"
SNATCH = "tests/test_snatch.py"
WRAP = "tests/test_wrapping.py"
END = "tests/test_episode_end.py"
VEC = "tests/test_vector.py"
KERNEL = "cliffbot_env/sim/kernel.py"
BEGIN = "cliffbot_env/sim/begin.py"
TASK_ROWS = "cliffbot_env/task_rows.py"
PRE = "tests/test_presets.py"
TB = "tests/test_team_batch.py"
RC = "tests/test_residual_context.py"
RG = "tests/test_residual_goal.py"
FAM = "tests/test_families.py"
VIA = "tests/test_via_oracle.py"

MUTATIONS: tuple[Mutation, ...] = (
    Mutation(
        "via oracle: the plan's via-point never given",
        "scripts/via_oracle.py",
        "given[WAYPOINT] += plan[leg]",
        "given[WAYPOINT] += 0 * plan[leg]",
        (f"{VIA}::test_a_held_via_point_is_where_the_controller_stops",),
    ),
    Mutation(
        "via oracle: a push's segment one step late",
        "scripts/via_oracle.py",
        "segment = t // max(",
        "segment = max(0, t - 1) // max(",
        (f"{VIA}::test_a_push_plan_drives_the_team_segment_by_segment",),
    ),
    Mutation(
        "via oracle: in reach when the bound's high end clears the controller's",
        "scripts/via_oracle.py",
        "if b_ci[0] > c_ci[1]",
        "if b_ci[1] > c_ci[1]",
        (f"{VIA}::test_rows_count_plans_and_judge_the_bound",),
    ),
    Mutation(
        "residual goal: the waypoint moved the other way",
        "train/residual.py",
        "moved[..., _WAYPOINT] += np.asarray(offset, np.float32)",
        "moved[..., _WAYPOINT] -= np.asarray(offset, np.float32)",
        (f"{RG}::test_the_learner_moves_the_waypoint_the_controller_is_given",),
    ),
    Mutation(
        "residual goal: the output not clipped before the scale",
        "train/residual.py",
        "(scale * np.clip(np.asarray(output, np.float32), -1.0, 1.0))",
        "(scale * np.asarray(output, np.float32))",
        (f"{RG}::test_an_output_beyond_one_moves_the_waypoint_by_the_scale",),
    ),
    Mutation(
        "residual goal: the benchmark's policy keeps the first move of a slot",
        "train/residual.py",
        "                self._offsets[s] = out\n",
        "                self._offsets.setdefault(s, out)\n",
        (f"{RG}::test_training_view_and_benchmark_policy_run_the_same_episodes",),
    ),
    Mutation(
        "residual goal: the benchmark's policy ignores it",
        "eval/policies.py",
        "goal=spec.residual_goal,",
        "goal=0.0,",
        (f"{RG}::test_a_run_with_residual_goal_is_benchmarked_with_it",),
    ),
    Mutation(
        "residual context: belief to waypoint sign flipped",
        "train/residual.py",
        'est.x - obs[OBS["waypoint_x"]],',
        'obs[OBS["waypoint_x"]] - est.x,',
        (f"{RC}::test_context_of_a_known_command",),
    ),
    Mutation(
        "residual context: the benchmark's policy ignores it",
        "eval/policies.py",
        "context=spec.residual_context,",
        "context=False,",
        (f"{RC}::test_a_run_with_residual_context_is_benchmarked_with_it",),
    ),
    Mutation(
        "families: drawn rocks may cross the lines from the winches to the start",
        "cliffbot_env/randomize.py",
        "and all(segment_distance(w, s.start, v) > CLEARANCE for w in winches)",
        "and True",
        (f"{FAM}::test_drawn_rocks_keep_clear_of_the_start_the_waypoints_and_the_start_lines",),
    ),
    Mutation(
        "task rows: truncated one step after the budget",
        TASK_ROWS,
        "k[K_TRUNCATED] = k[K_STEP] >= k[K_BUDGET] and not terminated",
        "k[K_TRUNCATED] = k[K_STEP] > k[K_BUDGET] and not terminated",
        (f"{END}::test_the_time_budget_truncates_and_the_time_left_counts_down",),
    ),
    Mutation(
        "task rows: the time left one step behind",
        TASK_ROWS,
        "left = 1.0 - k[K_STEP] / k[K_BUDGET]",
        "left = 1.0 - (k[K_STEP] - 1.0) / k[K_BUDGET]",
        (f"{END}::test_the_time_budget_truncates_and_the_time_left_counts_down",),
    ),
    Mutation(
        "actions: the winches' commands swapped",
        "cliffbot_env/envs/actions.py",
        "pr[kn.P_WINCH_L], pr[kn.P_WINCH_R] = w * a[2], w * a[3]",
        "pr[kn.P_WINCH_L], pr[kn.P_WINCH_R] = w * a[3], w * a[2]",
        ("tests/test_trajectories.py::test_episodes_agree_with_the_recorded_ones_to_1e_9",),
    ),
    Mutation(
        "batched env: no bump forces",
        "cliffbot_env/envs/vector.py",
        "self._parts[:, j] = sim.has_rocks, sim.has_bumps, task.has_unsafe",
        "self._parts[:, j] = sim.has_rocks, False, task.has_unsafe",
        ("tests/test_vector.py::test_teams_follow_the_single_env_with_next_step_autoreset",),
    ),
    # ------------------------------------------------------------------ statistics (eval/)
    Mutation(
        "stats: pooled IQM -> mean",
        "train/stats.py",
        "return _scipy_stats().trim_mean(np.concatenate(xs, axis=axis), 0.25, axis=axis)",
        "return np.mean(np.concatenate(xs, axis=axis), axis=axis)",
        (f"{ST}::test_pooled_iqm_on_asymmetric_data_is_the_middle_half",),
    ),
    Mutation(
        "stats: pooled IQM -> 10% trimmed mean",
        "train/stats.py",
        "return _scipy_stats().trim_mean(np.concatenate(xs, axis=axis), 0.25, axis=axis)",
        "return _scipy_stats().trim_mean(np.concatenate(xs, axis=axis), 0.1, axis=axis)",
        (f"{ST}::test_report_return_iqm_is_the_pooled_25_percent_trimmed_mean",),
    ),
    Mutation(
        "stats: IQM -> 10% trimmed mean",
        "train/stats.py",
        "return float(_scipy_stats().trim_mean(a, 0.25)) if a.size else math.nan",
        "return float(_scipy_stats().trim_mean(a, 0.1)) if a.size else math.nan",
        (f"{ST}::test_normalisation_references_are_the_iqm_not_the_mean",),
    ),
    Mutation(
        "stats: Wilson centre without its z^2 / 2",
        "train/stats.py",
        "center = (2 * n * p + z * z) / denom",
        "center = 2 * n * p / denom",
        (f"{ST}::test_wilson_interval_is_scipys",),
    ),
    Mutation(
        "stats: scipy.stats imported with the module",
        "train/stats.py",
        "import numpy as np\n",
        "import numpy as np\nimport scipy.stats  # noqa: F401\n",
        (f"{ST}::test_training_imports_no_scipy_stats",),
    ),
    Mutation(
        "stats: percentile bootstrap -> basic",
        "train/stats.py",
        'method="percentile",',
        'method="basic",',
        (f"{ST}::test_iqm_interval_is_scipys_95_percent_percentile_bootstrap_with_2000_resamples",),
    ),
    Mutation(
        "stats: 95% -> 50% confidence",
        "train/stats.py",
        "CONFIDENCE = 0.95",
        "CONFIDENCE = 0.50",
        (f"{ST}::test_iqm_interval_covers_the_known_centre_about_95_percent_of_the_time",),
    ),
    Mutation(
        "stats: 2000 -> 50 resamples",
        "train/stats.py",
        "N_RESAMPLES = 2000",
        "N_RESAMPLES = 50",
        (f"{ST}::test_iqm_interval_is_scipys_95_percent_percentile_bootstrap_with_2000_resamples",),
    ),
    Mutation(
        "report: pairing by seed reversed",
        "eval/summary.py",
        'for r in self.by.get((label, s), []) if r["seed"] in ref]',
        'for r in self.by.get((label, s), []) if r["seed"] in ref]\n'
        "        mine = [(a, b) for (a, _), (_, b) in zip(mine, mine[::-1])]",
        (f"{ST}::test_probability_of_improvement_pairs_episodes_by_seed",),
    ),
    Mutation(
        "report: policy and reference swapped in the pairing",
        "eval/summary.py",
        "return stats.improvement(a, b, higher_is_better=higher)",
        "return stats.improvement(b, a, higher_is_better=higher)",
        (f"{ST}::test_probability_of_improvement_pairs_episodes_by_seed",),
    ),
    Mutation(
        "report: normalisation references from the mean",
        "eval/summary.py",
        'lo = stats.iqm(self.values(self.low_ref, s, "return"))',
        'lo = float(np.nanmean(self.values(self.low_ref, s, "return")))',
        (f"{ST}::test_normalisation_references_are_the_iqm_not_the_mean",),
    ),
    Mutation(
        "stats: unpaired improvement counts ties as losses",
        "train/stats.py",
        "out.append((a > b).mean(axis=(-2, -1)) + 0.5 * (a == b).mean(axis=(-2, -1)))",
        "out.append((a > b).mean(axis=(-2, -1)))",
        (f"{ST}::test_paired_and_unpaired_probability_of_improvement_differ_as_documented",),
    ),
    # ------------------------------------------------------------------ reward (task.py)
    Mutation(
        "reward: progress sign flipped",
        TASK_ROWS,
        "progress = k[W_PROGRESS] * (k[K_D] - d) / k[K_LEG]",
        "progress = k[W_PROGRESS] * (d - k[K_D]) / k[K_LEG]",
        (f"{RW}::test_progress_is_the_distance_gained_over_the_leg",),
    ),
    Mutation(
        "reward: no failure penalty",
        TASK_ROWS,
        "        -k[W_FAILURE] if failure else 0.0,\n",
        "        0.0,\n",
        (f"{RW}::test_failure_penalty_once_on_the_step_that_ends_the_episode",),
    ),
    Mutation(
        "reward: tension penalty from 0.7 F_max",
        TASK_ROWS,
        "over = ratio - 0.8",
        "over = ratio - 0.7",
        (f"{RW}::test_tension_penalty_above_0_8_f_max",),
    ),
    Mutation(
        "reward: slack on every slope",
        TASK_ROWS,
        "SIN_STEEP = math.sin(math.radians(30.0))",
        "SIN_STEEP = math.sin(math.radians(10.0))",
        (f"{RW}::test_slack_penalty_per_slack_tether_only_on_steep_slopes",),
    ),
    Mutation(
        "reward: slack counted once for two tethers",
        TASK_ROWS,
        "slack = (t0 < SLACK_TENSION and not b0) + (t1 < SLACK_TENSION and not b1)",
        "slack = (t0 < SLACK_TENSION and not b0) or (t1 < SLACK_TENSION and not b1)",
        (f"{RW}::test_slack_penalty_per_slack_tether_only_on_steep_slopes",),
    ),
    Mutation(
        "reward: anchor slip total, not this step's",
        TASK_ROWS,
        "-k[W_ANCHOR_SLIP] * (slip - k[K_SLIP]),",
        "-k[W_ANCHOR_SLIP] * slip,",
        (f"{RW}::test_anchor_slip_penalty_is_20_per_metre_slid",),
    ),
    Mutation(
        "reward: leg switch forgotten after a reach",
        "cliffbot_env/task.py",
        "                self._set_leg()\n                d = self._distance()",
        "                d = self._distance()",
        (f"{RW}::test_reach_pays_once_and_the_next_leg_is_measured_from_the_next_waypoint",),
    ),
    # ------------------------------------------------------------------ seeding
    Mutation(
        "seeding: sensor noise from a fixed generator",
        "cliffbot_env/envs/cliff_descent.py",
        "return self.sensors.observe(self.sim, self.np_random, self.task.rows, OBSERVED)",
        "return self.sensors.observe(self.sim, np.random.default_rng(0), self.task.rows, OBSERVED)",
        (
            f"{SEED}::test_gym_seeds_give_different_sensor_noise",
            f"{SEED}::test_pettingzoo_seeds_give_different_sensor_noise",
        ),
    ),
    # ------------------------------------------------------------------ fusion (baselines/)
    Mutation(
        "fusion: minimum instead of product",
        "baselines/fusion.py",
        "out = out * m",
        "out = np.minimum(out, m)",
        (
            f"{FUS}::test_product_and_minimum_fusion_give_different_headings",
            f"{FUS}::test_two_triangles_multiply",
        ),
    ),
    Mutation(
        "fusion: goal half-width 7.8 deg",
        "baselines/params.py",
        "goal_half_width_deg: float = 7.5",
        "goal_half_width_deg: float = 7.8",
        (
            f"{FUS}::test_the_goal_half_width_is_calibrated_on_fig6",
            "tests/test_baselines.py::test_fig6_through_the_whole_hierarchy",
        ),
    ),
    # ------------------------------------------------------------------ rolling resistance
    Mutation(
        "physics: rolling resistance x3",
        BEGIN,
        "froll = -pr[kn.P_ROLLING_MU] * load if v_cmd else 0.0",
        "froll = -3.0 * pr[kn.P_ROLLING_MU] * load if v_cmd else 0.0",
        (f"{ROLL}::test_climb_or_stall_uphill", f"{ROLL}::test_hold_or_run_away_downhill"),
    ),
    Mutation(
        "physics: rolling resistance pushes",
        BEGIN,
        "froll = -pr[kn.P_ROLLING_MU] * load if v_cmd else 0.0",
        "froll = pr[kn.P_ROLLING_MU] * load if v_cmd else 0.0",
        (f"{ROLL}::test_climb_or_stall_uphill", f"{ROLL}::test_hold_or_run_away_downhill"),
    ),
    # ------------------------------------------------------------------ shipped policies
    Mutation(
        "policies: PPO actions halved",
        "train/load.py",
        "            return actions, None",
        "            return 0.5 * actions, None",
        (f"{SHIP}::test_shipped_policy_succeeds_within_its_recorded_interval",),
    ),
    Mutation(
        "policies: multi-agent actions halved",
        "train/load.py",
        "return np.stack([actions[..., k, i] for k, i in self._joint_index], axis=-1)",
        "return 0.5 * np.stack([actions[..., k, i] for k, i in self._joint_index], axis=-1)",
        (f"{SHIP}::test_shipped_policy_succeeds_within_its_recorded_interval",),
    ),
    Mutation(
        "policies: stochastic actions by default",
        "train/load.py",
        "        deterministic: bool = True,\n    ) -> tuple[np.ndarray, None]:",
        "        deterministic: bool = False,\n    ) -> tuple[np.ndarray, None]:",
        (f"{SHIP}::test_shipped_policy_actions_are_deterministic",),
    ),
    # ------------------------------------------------------------------ silent fallbacks
    Mutation(
        "fallback: eval drops a broken pretrained folder",
        "eval/benchmark.py",
        '    return [*DEFAULT_POLICIES, "pretrained"]',
        "    specs = list(DEFAULT_POLICIES)\n"
        "    try:\n"
        "        from eval.policies import _pretrained\n\n"
        "        if _pretrained():\n"
        '            specs.append("pretrained")\n'
        "    except (ImportError, ValueError):\n"
        "        pass\n"
        "    return specs",
        (f"{FALL}::test_broken_pretrained_folder_fails_in_one_line",),
    ),
    Mutation(
        "fallback: training loses the controller reference quietly",
        "train/evaluate.py",
        "    episodes = [_episode(ep) for ep in runner.run_episodes(make_single_env, policy, "
        "seeds, batch=1)]",
        "    try:\n"
        "        episodes = [_episode(ep) for ep in runner.run_episodes(make_single_env, policy, "
        "seeds, batch=1)]\n"
        "    except Exception:\n"
        "        return None",
        (f"{FALL}::test_controller_level_raises_instead_of_returning_none",),
    ),
    Mutation(
        "fallback: a pretrained folder without config skipped",
        "eval/policies.py",
        '            raise ValueError(f"pretrained policy folder {_display_path(d)!r} has no '
        '{CONFIG}")',
        "            continue",
        (f"{FALL}::test_broken_pretrained_folder_fails_in_one_line",),
    ),
    Mutation(
        "physics: friction box instead of the ellipse",
        KERNEL,
        "    scale = 1.0 / math.sqrt(q) if q > 1.0 else 1.0  # onto the ellipse, same direction",
        "    scale = min(1.0, 1.0 / abs(qa)) if qa else 1.0",
        (f"{ACT}::test_braked_slide_follows_the_friction_ellipse",),
    ),
    Mutation(
        "physics: the motor caps braking (no separate brake)",
        KERNEL,
        "    cap = motor if drive > 0.0 and v_cmd else brake",
        "    cap = motor if v_cmd else brake",
        (f"{ACT}::test_brake_holds_a_downhill_crawl_that_the_motor_cannot",),
    ),
    Mutation(
        "physics: no snatch substeps",
        BEGIN,
        "    if fine <= n:\n        return n\n",
        "    if True:\n        return n\n",
        (f"{SNATCH}::test_breaking_decision_converges",),
    ),
    Mutation(
        "physics: no substep floor for stiff lines",
        BEGIN,
        "    if stable > n:\n",
        "    if False:\n",
        (f"{ACT}::test_substep_counts_that_were_unstable_are_now_stable",),
    ),
    Mutation(
        "physics: winches ignore their rated pull",
        KERNEL,
        "    if w < 0.0 and f > pr[P_PULL]:",
        "    if False:",
        (f"{ACT}::test_winch_cannot_reel_in_against_more_than_its_rated_pull",),
    ),
    Mutation(
        "physics: drum capacity not enforced",
        KERNEL,
        "    if L > lmax and w > 0.0:",
        "    if False:",
        (f"{ACT}::test_drum_capacity_stops_payout_exactly",),
    ),
    Mutation(
        "physics: braking work counted as motoring",
        KERNEL,
        "            st[S_BRAKING] += f * w * h",
        "            st[S_MOTORING] += f * w * h",
        (f"{ACT}::test_winch_work_of_a_lift_and_a_descent",),
    ),
    Mutation(
        "physics: pymunk's world built at the start, at rest (not where the sim is)",
        "cliffbot_env/sim/world.py",
        "        body.position, body.velocity = self.pos, self.vel",
        "        body.position, body.velocity = self._scenario.start, (0.0, 0.0)",
        ("tests/test_physics.py::test_inline_integration_equals_pymunk",),
    ),
    Mutation(
        "physics: a free substep integrates velocity before position (pymunk: position first)",
        KERNEL,
        "            st[S_PX] = st[S_PX] + st[S_VX] * h\n"
        "            st[S_PY] = st[S_PY] + st[S_VY] * h\n"
        "            st[S_VX] = st[S_VX] + (fx * inv_m) * h\n"
        "            st[S_VY] = st[S_VY] + (fy * inv_m) * h\n",
        "            st[S_VX] = st[S_VX] + (fx * inv_m) * h\n"
        "            st[S_VY] = st[S_VY] + (fy * inv_m) * h\n"
        "            st[S_PX] = st[S_PX] + st[S_VX] * h\n"
        "            st[S_PY] = st[S_PY] + st[S_VY] * h\n",
        ("tests/test_physics.py::test_inline_integration_equals_pymunk",),
    ),
    Mutation(
        "physics: pymunk engaged only when the rappeller already touches a rock's box",
        "cliffbot_env/sim/reach.py",
        "    reach = radius + MARGIN + 2.0 * kn.norm(st[kn.S_VX], st[kn.S_VY]) * kn.CONTROL_DT",
        "    reach = 0.0",
        ("tests/test_physics.py::test_wheels_slip_against_a_rock_and_encoders_show_it",),
    ),
    Mutation(
        "physics: straight lines' wraps never checked",
        "cliffbot_env/sim/reach.py",
        "    return x1 < min(xs) or x0 > max(xs) or y1 < min(ys) or y0 > max(ys)",
        "    return True",
        (f"{WRAP}::test_anchor_sweep_catches_the_corner",),
    ),
    Mutation(
        "physics: anchors do not wrap their lines",
        "cliffbot_env/sim/tether_path.py",
        "        if old_anchor != anchor:",
        "        if False:",
        (f"{WRAP}::test_anchor_sweep_catches_the_corner",),
    ),
    Mutation(
        "physics: load cells clipped at 0",
        "cliffbot_env/sensors.py",
        "               -2 * t.breaking_force]  # fmt: skip",
        "               0.0]  # fmt: skip",
        (f"{ACT}::test_load_cells_read_signed_noise_around_zero",),
    ),
    Mutation(
        "task: success despite a failure in the same step",
        "cliffbot_env/envs/cliff_descent.py",
        'info["is_success"] = self.task.success',
        'info["is_success"] = self.task.done',
        (f"{END}::test_goal_reached_as_a_tether_parts_is_a_failure",),
    ),
    # ------------------------------------------------------------------ controller presets
    Mutation(
        "preset: the paper's estimate uses the lengths",
        "baselines/motion_to_goal.py",
        'if params.position_from != "angles" and path > 0.0:',
        "if path > 0.0:",
        (f"{PRE}::test_paper_position_is_the_plain_fit_of_the_angles_alone",),
    ),
    Mutation(
        "preset: widening before an abort whatever the preset",
        "baselines/waypoint_navigation.py",
        "for width in params.goal_widening_deg:",
        "for width in (*params.goal_widening_deg, 100.0):",
        (f"{PRE}::test_paper_preset_aborts_where_ours_widens_the_goal_membership",),
    ),
    Mutation(
        "preset: the benchmark runs behavior-paper with our parameters",
        "eval/policies.py",
        "return ControllerPolicy(scenario, preset=kind, **parse_options(member, arg))",
        "return ControllerPolicy(scenario, **parse_options(member, arg))",
        (f"{PRE}::test_both_presets_are_benchmark_policies_and_the_paper_command_uses_the_same",),
    ),
    Mutation(
        "report: improvement over behavior-paper measured against behavior",
        "eval/summary.py",
        'label, scen, where, self.paper_ref, ("behavior-paper",)',
        'label, scen, where, self.high_ref, ("behavior-paper",)',
        (f"{PRE}::test_report_compares_with_both_controllers_and_normalises_by_ours",),
    ),
    # ------------------------------------------------------------------ the team batch
    Mutation(
        "team batch: every team's radio read as the clean link",
        "cliffbot_env/envs/team_vector.py",
        "        clean = self._clean\n",
        "        clean = np.ones(self.num_envs, np.bool_)\n",
        (f"{TB}::test_team_vector_env_follows_the_team_env", f"{TB}::test_rock_contacts_match"),
    ),
    Mutation(
        "team batch: the terminal observation a view of the reset row",
        "cliffbot_env/envs/team_vector.py",
        "            out.final_obs[j] = obs[j].copy()\n",
        "            out.final_obs[j] = obs[j]\n",
        (
            f"{TB}::test_team_vector_env_follows_the_team_env",
            f"{TB}::test_episodes_that_end_before_the_step_limit_match",
        ),
    ),
    # ------------------------------------------------------------------ the batched env
    Mutation(
        "batched env: a team's reset not flagged for rebinding",
        "cliffbot_env/envs/cliff_descent.py",
        "        self.sensors = SensorSuite(self.scenario, self._bounds)\n"
        "        self.replaced[0] = True\n",
        "        self.sensors = SensorSuite(self.scenario, self._bounds)\n",
        (f"{VEC}::test_teams_follow_the_single_env_with_next_step_autoreset[default]",),
    ),
    Mutation(
        "batched env: a team's restored snapshot not flagged for rebinding",
        "cliffbot_env/envs/cliff_descent.py",
        '        self.sensors, self._np_random = s["sensors"], s["np_random"]\n'
        "        self.replaced[0] = True\n",
        '        self.sensors, self._np_random = s["sensors"], s["np_random"]\n',
        (f"{VEC}::test_a_team_snapshot_is_its_own_and_a_restored_team_steps_in_the_batch",),
    ),
    Mutation(
        "batched env: the unsafe regions never scored",
        "cliffbot_env/envs/vector.py",
        "                envs[j].task.before_score()\n",
        "                pass\n",
        (f"{VEC}::test_teams_follow_the_single_env_with_next_step_autoreset[unsafe]",),
    ),
    Mutation(
        "batched env: the tethers never wrap on rocks",
        "cliffbot_env/envs/vector.py",
        "                sims[j].end_step()  # the wraps\n",
        "                pass\n",
        (f"{VEC}::test_teams_follow_the_single_env_with_next_step_autoreset[rock-contact]",),
    ),
    Mutation(
        "kernel: the slope profile's last segment never read",
        KERNEL,
        "    for k in range(int(pr[P_NSLOPE]) - 1, -1, -1):\n",
        "    for k in range(int(pr[P_NSLOPE]) - 2, -1, -1):\n",
        (
            "tests/test_scenario.py::"
            "test_the_sim_reads_the_longest_slope_profile_allowed_and_refuses_a_longer_one",
            "tests/test_physics.py::test_static_tension_below_midpoint[0.3-60.0]",
        ),
    ),
    Mutation(
        "bench: the first steps timed (numba's loading or compiling counted)",
        "eval/bench.py",
        "    for k in range(WARM_UP):  # the",
        "    for k in range(0):  # the",
        ("tests/test_bench.py::test_the_timed_loop_starts_after_the_warm_up",),
    ),
    Mutation(
        "info: the tensions read in swapped order",
        "cliffbot_env/sim/world.py",
        "            (st[a + kn.T_TENSION], st[b + kn.T_TENSION]),\n",
        "            (st[b + kn.T_TENSION], st[a + kn.T_TENSION]),\n",
        (f"{ACT}::test_info_metrics_are_the_sims_and_tasks_own_readings",),
    ),
    Mutation(
        "bench: every ratio taken against the peer's first slice",
        "eval/bench.py",
        "            ratios.append(r / p)\n",
        "            ratios.append(r / seen[0])\n",
        ("tests/test_bench.py::test_each_ratio_is_taken_against_the_peer_timed_beside_it",),
    ),
    # ------------------------------------------------------------------ compiled caches
    Mutation(
        "cache: a dependent's stale cache kept after a kernel edit",
        "cliffbot_env/compiled_cache.py",
        "        for cache in caches:\n            cache.flush()\n",
        "",
        (
            "tests/test_compiled_cache.py::"
            "test_a_cached_dependent_follows_an_edit_of_the_kernels_columns",
        ),
    ),
)


def _files(repo: Path) -> list[str]:
    out = subprocess.run(
        ["git", "ls-files", "-co", "--exclude-standard", "-z"],
        cwd=repo, check=True, capture_output=True, text=True,
    ).stdout  # fmt: skip
    return [f for f in out.split("\0") if f and (repo / f).is_file()]


def copy_repo(repo: Path, dest: Path) -> None:
    """Copy the repository's tracked and untracked (not ignored) files to ``dest``."""
    for f in _files(repo):
        target = dest / f
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(repo / f, target)


def run_tests(root: Path, tests: tuple[str, ...], python: str) -> tuple[int, set[str], float]:
    """pytest on ``tests`` in ``root``: (exit status, ids of the failed tests, seconds).

    Failed ids are ``path::name``, with and without the parameters (a mutation names a test
    or one of its parameter sets).
    """
    env = dict(os.environ, PYTHONPATH=str(root), PYTHONDONTWRITEBYTECODE="1")
    env.setdefault("SDL_VIDEODRIVER", "dummy")
    env.setdefault("SDL_AUDIODRIVER", "dummy")
    xml = root / ".mutants-junit.xml"
    xml.unlink(missing_ok=True)
    t0 = time.perf_counter()
    rc = subprocess.run(
        [python, "-m", "pytest", "-q", "-p", "no:cacheprovider", f"--junitxml={xml}", *tests],
        cwd=root, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    ).returncode  # fmt: skip
    failed: set[str] = set()
    if xml.exists():
        for case in ET.parse(xml).iter("testcase"):
            if case.find("failure") is not None or case.find("error") is not None:
                path = case.get("classname", "").replace(".", "/") + ".py"
                name = case.get("name", "")
                failed |= {f"{path}::{name}", f"{path}::{name.split('[')[0]}"}
    return rc, failed, time.perf_counter() - t0


def verdict(rc: int, failed: set[str], tests: tuple[str, ...]) -> str:
    """``caught`` when every named test fails; ``SURVIVED`` when none does."""
    if rc not in (0, 1):
        return f"ERROR (pytest exit {rc})"
    hit = [t for t in tests if t in failed]
    if len(hit) == len(tests):
        return "caught"
    return "SURVIVED" if not hit else f"PARTLY ({len(hit)} of {len(tests)} tests fail)"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("-k", default="", help="only mutations whose name contains this")
    p.add_argument("--list", action="store_true", help="print the mutations and exit")
    p.add_argument("--python", default=sys.executable, help="interpreter that runs pytest")
    args = p.parse_args(argv)
    chosen = [m for m in MUTATIONS if args.k.lower() in m.name.lower()]
    if not chosen:
        print(f"no mutation matches {args.k!r}", file=sys.stderr)
        return 2
    if args.list:
        for m in chosen:
            print(f"{m.name} | {m.path} | {' '.join(m.tests)}")
        return 0
    rows: list[tuple[str, str, str, float]] = []
    with tempfile.TemporaryDirectory(prefix="cliffbot-mutants-") as tmp:
        root = Path(tmp)
        copy_repo(REPO, root)
        tests = tuple(sorted({t for m in chosen for t in m.tests}))
        rc, _, secs = run_tests(root, tests, args.python)
        if rc != 0:
            print(f"the tests fail without any mutation (pytest exit {rc}): fix them first")
            return 1
        print(f"unmutated: {len(tests)} test ids pass ({secs:.0f} s)", flush=True)
        for m in chosen:
            target = root / m.path
            original = target.read_text() if target.exists() else ""
            if original.count(m.old) != 1:
                stale = f"STALE (old text found {original.count(m.old)} times)"
                rows.append((m.name, stale, " ".join(m.tests), 0.0))
                print(f"{rows[-1][1]:<10} {m.name}", flush=True)
                continue
            target.write_text(original.replace(m.old, m.new))
            try:
                rc, failed, secs = run_tests(root, m.tests, args.python)
            finally:
                target.write_text(original)
            rows.append((m.name, verdict(rc, failed, m.tests), " ".join(m.tests), secs))
            print(f"{rows[-1][1]:<10} {m.name} ({secs:.0f} s)", flush=True)
    print("\n| mutation | verdict | tests that must catch it |\n|---|---|---|")
    for name, v, tests_, _ in rows:
        print(f"| {name} | {v} | {tests_} |")
    caught = sum(v == "caught" for _, v, _, _ in rows)
    print(f"\n{caught} of {len(rows)} caught")
    return 0 if caught == len(rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
