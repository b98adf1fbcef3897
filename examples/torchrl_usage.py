"""cliffbot in TorchRL: both envs wrapped, checked, and rolled out with random actions.

Run (in an environment with cliffbot, pettingzoo and torchrl: ``pip install -e ".[dev]"``)::

    python examples/torchrl_usage.py --steps 200

TorchRL turns every info value into a tensor, so the envs are made with
``info_format="tensor"``: numbers and fixed-shape arrays only, ``reward/<term>`` for each
reward term and ``failure_code`` (0: none, else ``1 + FAILURE_REASONS.index(name)``).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
from torchrl.envs.libs.gym import GymWrapper
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.envs.utils import check_env_specs

import cliffbot_env  # noqa: F401  (registers CliffDescent-v0)
from cliffbot_env import cliff_descent_v0
from cliffbot_env.task import FAILURE_REASONS


def outcome(code: int, success: bool) -> str:
    """The name of an episode's end from the tensor info's ``failure_code``."""
    return "success" if success else "running" if code == 0 else FAILURE_REASONS[code - 1]


def main(argv: list[str] | None = None) -> dict[str, str]:
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    p.add_argument("--steps", type=int, default=100, help="random steps per env")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)

    # The three-robot PettingZoo env: one TensorDict group per robot type (anchor, rappeller).
    team = PettingZooWrapper(env=cliff_descent_v0.parallel_env(info_format="tensor"), use_mask=True)
    team.set_seed(args.seed)
    check_env_specs(team)
    rollout = team.rollout(args.steps, break_when_any_done=True)
    info = rollout["next", "rappeller", "info"][-1, 0]
    team_end = outcome(int(info["failure_code"]), bool(info["is_success"]))
    print(f"team env: {rollout.batch_size[0]} cycles, groups {list(team.group_map)}, {team_end}")
    print("  reward terms of the last cycle: " + ", ".join(
        f"{k.split('/')[1]} {float(v):+.3f}" for k, v in info.items() if k.startswith("reward/")
    ))  # fmt: skip

    # The single-policy Gymnasium env; the info reader turns the infos into TensorDict entries.
    single = GymWrapper(gym.make("CliffDescent-v0", info_format="tensor"))
    single.set_info_dict_reader()
    single.set_seed(args.seed)
    check_env_specs(single)
    rollout = single.rollout(args.steps, break_when_any_done=True)
    last = rollout["next"][-1]
    single_end = outcome(int(last["failure_code"]), bool(last["is_success"]))
    print(
        f"CliffDescent-v0: {rollout.batch_size[0]} steps, return "
        f"{float(rollout['next', 'reward'].sum()):.2f}, final error "
        f"{float(last['final_error_m']):.2f} m, {single_end}"
    )
    team.close()
    single.close()
    return {"team": team_end, "single": single_end}


if __name__ == "__main__":
    main()
