"""RLlib PPO on the three-robot PettingZoo env, one policy per robot type, a few iterations.

RLlib pins ``gymnasium==1.2.2`` and cliffbot's constraints pin 1.4.0, so give RLlib its own
virtual environment (cliffbot itself declares ``gymnasium>=1.1`` and runs on 1.2.2)::

    python3 -m venv .venv-rllib
    .venv-rllib/bin/pip install "ray[rllib]==2.60.0" torch==2.13.0 -e ".[multiagent]"
    .venv-rllib/bin/python examples/rllib_ppo.py --iterations 3

(``torch==2.13.0`` with ``--index-url https://download.pytorch.org/whl/cpu`` where no local CPU
wheel exists, or pip pulls the CUDA build.) The env is wrapped in RLlib's
``ParallelPettingZooEnv``; the two anchors share the ``anchor`` policy and the rappeller has
its own. Each iteration prints the mean episode return (RLlib sums the three agents' rewards:
three times the team return).
"""

from __future__ import annotations

import argparse
from typing import Any


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    p.add_argument("--iterations", type=int, default=3)
    p.add_argument("--batch", type=int, default=2000, help="agent steps per training batch")
    p.add_argument("--max-cycles", type=int, default=200, help="episode length in cycles")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)

    import ray
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
    from ray.tune.registry import register_env

    def make(config: dict[str, Any]) -> ParallelPettingZooEnv:
        from cliffbot_env import cliff_descent_v0

        return ParallelPettingZooEnv(cliff_descent_v0.parallel_env(**config))

    register_env("cliff_descent_v0", make)
    config = (
        PPOConfig()
        .environment("cliff_descent_v0", env_config={"max_cycles": args.max_cycles})
        .multi_agent(
            policies={"anchor", "rappeller"},
            policy_mapping_fn=lambda agent_id, *_, **__: agent_id.rsplit("_", 1)[0],
        )
        .env_runners(num_env_runners=0)
        .training(train_batch_size_per_learner=args.batch, minibatch_size=200, num_epochs=2)
        .debugging(seed=args.seed)
    )
    ray.init(address="local", num_cpus=1, include_dashboard=False, log_to_driver=False)
    algo = config.build_algo()
    results = []
    try:
        for i in range(1, args.iterations + 1):
            result = algo.train()
            runners = result.get("env_runners", {})
            row = {
                "iteration": i,
                "agent_steps": runners.get("num_agent_steps_sampled_lifetime"),
                "episodes": runners.get("num_episodes_lifetime"),
                "return_mean": runners.get("episode_return_mean"),
            }
            results.append(row)
            print(
                f"iteration {i}: {row['episodes']} episodes so far, mean return (the three agents "
                f"summed) {row['return_mean']}",
                flush=True,
            )
    finally:
        algo.stop()
        ray.shutdown()
    return results


if __name__ == "__main__":
    main()
