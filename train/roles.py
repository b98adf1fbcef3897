"""One robot's learned policy as its own files: the anchors' and the rappeller's, apart.

A multi-agent run (``ppo-roles``: one actor per robot type; ``mappo``, ``ppo-shared``: one
actor for all) is one team model. :func:`export_roles` writes, per robot type, a folder a user
can load alone, with nothing of the other robots' networks or of the critic::

    python -m train.roles export train/pretrained/ppo-roles_train roles/
    # roles/anchor/ and roles/rappeller/: actor.pt, role.json, checksums.json

    from train.roles import load_role
    anchor = load_role("roles/anchor")
    action = anchor.act(observations["anchor_0"])   # the PettingZoo observation of one robot

``actor.pt`` holds the type's actor and action head (a torch state dict, read with
``weights_only=True``); ``role.json`` the observation layout (the agent row: indicator,
own observation, zero padding), that row's normalisation moments and the network's shape. The
result equals the team policy's action for that robot (``tests/test_roles.py``).

A ``residual-roles`` role is a correction to the robot's own controller: ``act(obs, part)``
takes the robot's observation and its part of its controller's action (the robot runs
:class:`baselines.DecentralisedController`'s hierarchy on its own view) and returns
``clip(part + correction)``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from train.modelfiles import LoadError, verify_checksums, write_checksums

ACTOR, ROLE = "actor.pt", "role.json"


def export_roles(policy_path: str | Path, out: str | Path) -> list[Path]:
    """Write one folder per robot type of a multi-agent policy under ``out``; their paths."""
    import torch as th

    from train.load import load_policy

    learned = load_policy(policy_path)
    if not learned.multi_agent:
        raise LoadError(f"{str(policy_path)!r} is a {learned.algo} policy: one team, no roles")
    layout, policy = learned.layout, learned.model
    hp = learned.config["hyperparams"]
    folders = []
    for t, robot_type in enumerate(layout.types):
        agent = next(a for a in layout.agents if a.startswith(robot_type))
        k = layout.agents.index(agent)
        net = t if policy.separate_roles else 0
        row = np.zeros((1, layout.row_dim), np.float32)
        row[0, : layout.n_indicator] = layout.indicator_row(agent)
        stats = learned.stats
        if stats is not None and stats.norm_obs:
            mean, var = stats.obs_rms.moments(row)
            epsilon, clip = float(stats.epsilon), float(stats.clip_obs)
        else:  # trained on raw observations: the identity
            mean, var, epsilon, clip = np.zeros_like(row), np.ones_like(row), 0.0, 1e30
        folder = Path(out) / robot_type
        folder.mkdir(parents=True, exist_ok=True)
        state = {f"actor.{n}": v for n, v in policy.actors[net].state_dict().items()}
        state |= {f"head.{n}": v for n, v in policy.action_heads[net].state_dict().items()}
        th.save(state, folder / ACTOR)
        role = {
            "algo": learned.algo,
            "residual": learned.algo == "residual-roles",
            "robot_type": robot_type,
            "indicator": layout.indicator_row(agent).tolist(),
            "obs_dim": layout.obs_dims[k],
            "act_dim": layout.act_dims[k],
            "actor_dim": layout.actor_dim,
            "net_arch": list(hp.get("net_arch", [64, 64])),
            "activation_fn": hp.get("activation_fn", "tanh"),
            "obs_mean": mean[0, : layout.actor_dim].tolist(),
            "obs_var": var[0, : layout.actor_dim].tolist(),
            "epsilon": epsilon,
            "clip_obs": clip,
        }
        (folder / ROLE).write_text(json.dumps(role, indent=1))
        write_checksums(folder)
        folders.append(folder)
    return folders


class RolePolicy:
    """One robot's deterministic policy on its own PettingZoo observation."""

    def __init__(self, role: dict[str, Any], state: dict[str, Any]) -> None:
        import torch as th

        from train.policies import ACTIVATIONS, _mlp

        self.role = role
        n_ind = len(role["indicator"])
        self.n_indicator, self.obs_dim, self.act_dim = n_ind, role["obs_dim"], role["act_dim"]
        self.actor, n = _mlp(
            role["actor_dim"], role["net_arch"], ACTIVATIONS[role["activation_fn"]]
        )
        self.head = th.nn.Linear(n, len(state["head.bias"]))
        self.actor.load_state_dict({k[6:]: v for k, v in state.items() if k.startswith("actor.")})
        self.head.load_state_dict({k[5:]: v for k, v in state.items() if k.startswith("head.")})
        self.row = np.zeros(role["actor_dim"], np.float32)
        self.row[:n_ind] = role["indicator"]
        self.mean = np.asarray(role["obs_mean"], np.float64)
        self.scale = np.sqrt(np.asarray(role["obs_var"], np.float64) + role["epsilon"])

    def act(self, obs: np.ndarray, controller_part: np.ndarray | None = None) -> np.ndarray:
        """The robot's action (``act_dim`` floats in [-1, 1]) for its observation; a residual
        role also takes its part of its controller's action and corrects it."""
        import torch as th

        obs = np.asarray(obs, np.float32)
        residual = bool(self.role.get("residual"))
        if residual != (controller_part is not None):
            need = "needs" if residual else "takes no"
            raise ValueError(f"a {self.role['algo']} role {need} the controller's action part")
        part = np.asarray(controller_part if residual else [], np.float32)
        obs = np.concatenate([obs, part])
        if obs.shape != (self.obs_dim,):
            raise ValueError(f"expected an observation of shape ({self.obs_dim},), got {obs.shape}")
        row = self.row.copy()
        row[self.n_indicator : self.n_indicator + self.obs_dim] = obs
        clip = self.role["clip_obs"]
        x = np.clip((row - self.mean) / self.scale, -clip, clip).astype(np.float32)
        x[: self.n_indicator] = row[: self.n_indicator]
        with th.no_grad():
            out = self.head(self.actor(th.as_tensor(x[None]))).numpy()[0]
        action = np.clip(out[: self.act_dim], -1.0, 1.0)  # as the team policy's predict clips
        return np.clip(part + action, -1.0, 1.0) if residual else action


def load_role(folder: str | Path) -> RolePolicy:
    """A :class:`RolePolicy` from an exported role folder (checksums verified)."""
    import torch as th

    folder = Path(folder)
    if not (folder / ROLE).is_file():
        raise LoadError(f"{str(folder)!r} is not a role folder (no {ROLE})")
    verify_checksums(folder, [ACTOR, ROLE])
    try:
        role = json.loads((folder / ROLE).read_text())
        state = th.load(folder / ACTOR, weights_only=True)
        return RolePolicy(role, state)
    except (OSError, ValueError, KeyError, RuntimeError) as e:
        raise LoadError(f"role folder {str(folder)!r} is broken: {type(e).__name__}") from None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m train.roles", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser("export", help="one folder per robot type of a multi-agent policy")
    e.add_argument("policy", help="a multi-agent run, policy folder or pretrained folder")
    e.add_argument("out", help="the folder to write <robot type>/ folders into")
    args = p.parse_args(argv)
    try:
        for folder in export_roles(args.policy, args.out):
            print(f"wrote {folder}")
    except (LoadError, OSError) as e:
        print(f"python -m train.roles: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
