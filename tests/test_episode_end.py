"""Success and failure are exclusive: a failure in the step that reaches the goal wins."""

from __future__ import annotations

import numpy as np

from cliffbot_env import make_env
from cliffbot_env.scenario import Scenario, Tether


def goal_and_break_in_one_step() -> Scenario:
    """The only waypoint is the start (reached in step 1) and the lines part under the static
    load (about 45 N each at 60 deg) in that same step: breaking force 2 N."""
    return Scenario(
        slope=((0.0, 60.0),), width=1.0, length=2.5, start=(1.0, 0.5), waypoints=((1.0, 0.5),),
        tether=Tether(f_max=1.0, breaking_force=2.0),
    )  # fmt: skip


def test_goal_reached_as_a_tether_parts_is_a_failure() -> None:
    env = make_env(goal_and_break_in_one_step())
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(np.zeros(8, dtype=np.float32))
    assert terminated
    assert info["waypoint_index"] == 1  # the goal was reached in this step
    assert info["failure_reason"] == "tether_broken"
    assert info["is_success"] is False
    assert info["reward_terms"]["failure"] < 0.0
    env.close()


def test_pettingzoo_agrees() -> None:
    from cliffbot_env import cliff_descent_v0

    env = cliff_descent_v0.parallel_env(scenario=goal_and_break_in_one_step())
    env.reset(seed=0)
    actions = {a: np.zeros(env.action_space(a).shape, dtype=np.float32) for a in env.agents}
    _, _, terms, _, infos = env.step(actions)
    assert all(terms.values())
    for info in infos.values():
        assert info["is_success"] is False and info["failure_reason"] == "tether_broken"
    env.close()


def test_benchmark_row_counts_it_as_a_failure() -> None:
    from eval.episodes import episode_row

    env = make_env(goal_and_break_in_one_step())
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(np.zeros(8, dtype=np.float32))
    row = episode_row("p", "s", 0, reward, info, truncated)
    assert row["success"] is False and row["failure_reason"] == "tether_broken"


def test_the_time_budget_truncates_and_the_time_left_counts_down() -> None:
    """A 0.7 s budget is 7 control steps: the time left reads 1 - k/7 after step k (1 at the
    reset), the episode is truncated at step 7 and not before, never terminated; the batched
    env's team reads the same and ends at the same step."""
    import gymnasium as gym

    from cliffbot_env.layout import OBS

    scenario = {"preset": "default", "time_limit_s": 0.7}
    env = make_env(scenario, max_episode_steps=None)
    obs, _ = env.reset(seed=0)
    venv = gym.make_vec("CliffDescent-v0", num_envs=1, vectorization_mode="vector_entry_point",
                        scenario=scenario)  # fmt: skip
    vobs, _ = venv.reset(seed=0)
    left = OBS["time_left"]
    assert obs[left] == vobs[0, left] == 1.0
    idle = np.zeros(8, dtype=np.float32)
    for k in range(1, 8):
        obs, _, terminated, truncated, _ = env.step(idle)
        vobs, _, vterm, vtrunc, _ = venv.step(idle[None])
        assert obs[left] == vobs[0, left] == np.float32(max(0.0, 1.0 - k / 7)), k
        assert not terminated and not vterm[0]
        assert truncated == vtrunc[0] == (k == 7), k
    env.close()
    venv.close()
