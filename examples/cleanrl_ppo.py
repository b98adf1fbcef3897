"""PPO on ``CliffDescent-v0`` in one file, in the style of CleanRL (plain PyTorch, no framework).

Run (in an environment with cliffbot and torch, e.g. ``pip install -e ".[train]"``)::

    python examples/cleanrl_ppo.py --total-timesteps 200000 --num-envs 8

Everything a reader needs is here: a Gymnasium vector env of ``CliffDescent-v0`` with the usual
wrappers (episode statistics, observation and reward normalisation), an actor-critic MLP with a
state-independent log-std, generalised advantage estimation and the clipped PPO loss. It
prints the mean return and success rate of the episodes that ended in each iteration.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch
from torch import nn

import cliffbot_env  # noqa: F401  (registers CliffDescent-v0)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    p.add_argument("--env-id", default="CliffDescent-v0")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument(
        "--max-episode-steps", type=int, default=None, help="shorter episodes (default: the env's)"
    )
    p.add_argument("--total-timesteps", type=int, default=100_000)
    p.add_argument("--num-envs", type=int, default=4)
    p.add_argument("--num-steps", type=int, default=512, help="steps per env per rollout")
    p.add_argument("--learning-rate", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--num-minibatches", type=int, default=4)
    p.add_argument("--update-epochs", type=int, default=5)
    p.add_argument("--clip-coef", type=float, default=0.2)
    p.add_argument("--ent-coef", type=float, default=0.0)
    p.add_argument("--vf-coef", type=float, default=0.5)
    p.add_argument("--max-grad-norm", type=float, default=0.5)
    return p.parse_args(argv)


def make_env(env_id: str, gamma: float, max_episode_steps: int | None):
    def thunk() -> gym.Env:
        env = gym.make(env_id, max_episode_steps=max_episode_steps)
        env = gym.wrappers.RecordEpisodeStatistics(env)
        env = gym.wrappers.NormalizeObservation(env)
        env = gym.wrappers.TransformObservation(
            env, lambda o: np.clip(o, -10, 10), env.observation_space
        )
        env = gym.wrappers.NormalizeReward(env, gamma=gamma)
        return gym.wrappers.TransformReward(env, lambda r: float(np.clip(r, -10, 10)))

    return thunk


def layer(n_in: int, n_out: int, gain: float = np.sqrt(2)) -> nn.Linear:
    lin = nn.Linear(n_in, n_out)
    nn.init.orthogonal_(lin.weight, gain)
    nn.init.zeros_(lin.bias)
    return lin


class Agent(nn.Module):
    def __init__(self, n_obs: int, n_act: int) -> None:
        super().__init__()
        self.critic = nn.Sequential(
            layer(n_obs, 64), nn.Tanh(), layer(64, 64), nn.Tanh(), layer(64, 1, 1.0)
        )
        self.actor = nn.Sequential(
            layer(n_obs, 64), nn.Tanh(), layer(64, 64), nn.Tanh(), layer(64, n_act, 0.01)
        )
        self.log_std = nn.Parameter(torch.zeros(1, n_act))

    def value(self, x: torch.Tensor) -> torch.Tensor:
        return self.critic(x).squeeze(-1)

    def act(self, x: torch.Tensor, action: torch.Tensor | None = None):
        mean = self.actor(x)
        dist = torch.distributions.Normal(mean, self.log_std.expand_as(mean).exp())
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action).sum(-1), dist.entropy().sum(-1), self.value(x)


def main(argv: list[str] | None = None) -> dict[str, float]:
    args = parse_args(argv)
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)  # small MLPs: one thread is fastest
    thunk = make_env(args.env_id, args.gamma, args.max_episode_steps)
    envs = gym.vector.SyncVectorEnv([thunk] * args.num_envs)
    envs = gym.wrappers.vector.ClipAction(envs)
    n_obs, n_act = envs.single_observation_space.shape[0], envs.single_action_space.shape[0]
    agent = Agent(n_obs, n_act)
    optim = torch.optim.Adam(agent.parameters(), lr=args.learning_rate, eps=1e-5)
    T, N = args.num_steps, args.num_envs
    obs_buf = torch.zeros(T, N, n_obs)
    act_buf = torch.zeros(T, N, n_act)
    logp_buf, rew_buf, done_buf, val_buf = (torch.zeros(T, N) for _ in range(4))
    batch = T * N
    minibatch = batch // args.num_minibatches
    obs, _ = envs.reset(seed=args.seed)
    next_obs, next_done = torch.tensor(obs, dtype=torch.float32), torch.zeros(N)
    iterations = max(1, args.total_timesteps // batch)
    start, last = time.time(), {}
    for it in range(1, iterations + 1):
        returns, successes = [], []
        for t in range(T):
            obs_buf[t], done_buf[t] = next_obs, next_done
            with torch.no_grad():
                action, logp, _, value = agent.act(next_obs)
            act_buf[t], logp_buf[t], val_buf[t] = action, logp, value
            obs, reward, term, trunc, info = envs.step(action.numpy())
            rew_buf[t] = torch.tensor(reward, dtype=torch.float32)
            next_obs = torch.tensor(obs, dtype=torch.float32)
            next_done = torch.tensor(np.logical_or(term, trunc), dtype=torch.float32)
            if "episode" in info:  # the episodes that ended in this step
                ended = info["_episode"]
                returns += list(info["episode"]["r"][ended])
                successes += list(info["is_success"][ended])
        with torch.no_grad():  # generalised advantage estimation
            adv = torch.zeros(T, N)
            gae = torch.zeros(N)
            next_value = agent.value(next_obs)
            for t in reversed(range(T)):
                value_next = next_value if t == T - 1 else val_buf[t + 1]
                alive = 1.0 - (next_done if t == T - 1 else done_buf[t + 1])
                delta = rew_buf[t] + args.gamma * value_next * alive - val_buf[t]
                gae = delta + args.gamma * args.gae_lambda * alive * gae
                adv[t] = gae
            ret = adv + val_buf
        b_obs, b_act = obs_buf.reshape(batch, n_obs), act_buf.reshape(batch, n_act)
        b_logp, b_adv, b_ret = logp_buf.reshape(-1), adv.reshape(-1), ret.reshape(-1)
        for _ in range(args.update_epochs):
            for idx in torch.randperm(batch).split(minibatch):
                _, logp, entropy, value = agent.act(b_obs[idx], b_act[idx])
                ratio = (logp - b_logp[idx]).exp()
                a = b_adv[idx]
                a = (a - a.mean()) / (a.std() + 1e-8)
                pg = torch.max(-a * ratio, -a * ratio.clamp(1 - args.clip_coef, 1 + args.clip_coef))
                loss = (
                    pg.mean()
                    + args.vf_coef * 0.5 * ((value - b_ret[idx]) ** 2).mean()
                    - args.ent_coef * entropy.mean()
                )
                optim.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                optim.step()
        last = {
            "iteration": it,
            "steps": it * batch,
            "episodes": len(returns),
            "return_mean": float(np.mean(returns)) if returns else float("nan"),
            "success_rate": float(np.mean(successes)) if successes else float("nan"),
            "loss": float(loss.detach()),
        }
        print(
            f"iteration {it}/{iterations}: {it * batch} steps, {len(returns)} episodes ended, "
            f"return {last['return_mean']:.2f}, success {last['success_rate']:.2f}, "
            f"{it * batch / (time.time() - start):.0f} steps/s",
            flush=True,
        )
    envs.close()
    return last


if __name__ == "__main__":
    main()
