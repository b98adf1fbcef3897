"""From a resolved config to the arguments of SB3's ``PPO``, ``VecNormalize`` and the env spec.

The config's ``hyperparams`` (``train/configs/<route>.yaml``, validated by :mod:`train.config`)
name SB3's own arguments; this module is the one place that translates them: schedules
(``lin_<x>``), activation names, and the multi-agent policy's layout and critic.
"""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.utils import LinearSchedule

from train.config import MULTI_AGENT
from train.envs import EnvSpec
from train.policies import ACTIVATIONS

PPO_KEYS = (
    "learning_rate", "n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "clip_range",
    "clip_range_vf", "normalize_advantage", "ent_coef", "vf_coef", "max_grad_norm", "target_kl",
    "use_sde", "sde_sample_freq",
)  # fmt: skip
POLICY_KEYS = ("net_arch", "activation_fn", "ortho_init", "log_std_init")


def spec_of(cfg: dict[str, Any]) -> EnvSpec:
    """The env spec of a resolved config."""
    return EnvSpec(
        route=cfg["algo"],
        env_id=cfg["env"],
        scenario=cfg.get("scenario"),
        env_kwargs=dict(cfg.get("env_kwargs") or {}),
        indicator=cfg["hyperparams"].get("indicator", "type"),
        frame_stack=cfg["hyperparams"].get("frame_stack", 1),
        residual_actions=residual_actions(cfg),
        residual_context=bool(cfg["hyperparams"].get("residual_context", False)),
        residual_goal=float(cfg["hyperparams"].get("residual_goal", 0.0)),
    )


def residual_actions(cfg: dict[str, Any]) -> tuple[str, ...] | None:
    """The action entries a ``residual`` run's correction changes (``None``: all of them)."""
    names = cfg["hyperparams"].get("residual_actions")
    return tuple(names) if names else None


def _schedule(value: float | str) -> Any:
    if isinstance(value, str) and value.startswith("lin_"):
        return LinearSchedule(float(value[4:]), 0.0, 1.0)
    return value


def ppo_arguments(cfg: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """SB3 ``PPO`` keyword arguments and ``policy_kwargs`` from a resolved config."""
    hp = cfg["hyperparams"]
    kwargs = {k: hp[k] for k in PPO_KEYS if k in hp}
    for key in ("learning_rate", "clip_range"):
        if key in kwargs:
            kwargs[key] = _schedule(kwargs[key])
    kwargs["batch_size"] = cfg["batch_size"]
    policy_kwargs: dict[str, Any] = {}
    for key in POLICY_KEYS:
        if key in hp:
            policy_kwargs[key] = hp[key]
    if "activation_fn" in policy_kwargs:
        policy_kwargs["activation_fn"] = ACTIVATIONS[policy_kwargs["activation_fn"]]
    if cfg["algo"] in MULTI_AGENT:
        layout = cfg["layout"]
        policy_kwargs.update(
            n_indicator=layout["n_indicator"],
            indicator_types=layout["indicator_types"],
            type_act_dims=layout["type_act_dims"],
            actor_dim=layout["actor_dim"],
            separate_roles=cfg["algo"] in ("ppo-roles", "residual-roles"),
            critic="state" if cfg["algo"] == "mappo" else "own",
            value_norm=bool(hp.get("value_norm", cfg["algo"] == "mappo")),
        )
    return kwargs, policy_kwargs


def normalize_arguments(cfg: dict[str, Any]) -> dict[str, Any]:
    """``VecNormalize`` keyword arguments (defaults: normalise observations and rewards)."""
    norm = {"norm_obs": True, "norm_reward": True, **cfg["hyperparams"].get("normalize", {})}
    norm["gamma"] = cfg["hyperparams"].get("gamma", 0.99)
    return norm
