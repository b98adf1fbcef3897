"""Hyperparameter files, ``k=v`` overrides and their validation.

Each training route has one YAML file, ``train/configs/<route>.yaml``, read with the bounded
reader of :mod:`cliffbot_env.safe_yaml` (no aliases, size-capped)::

    default:              # every scenario
      n_timesteps: 1000000
      n_steps: 512
      ...
    lab_triangle_60:      # a scenario preset (or an env id): overrides default
      n_timesteps: 300000

Sections merge ``default`` < env-id section (e.g. ``CliffDescentHard-v0``) < scenario section
(a preset name of :mod:`cliffbot_env.presets`); ``--config FILE`` replaces the route's file
(same format), ``--hparams k=v`` overrides the result. Every key is checked against
:data:`HYPERPARAMS` (an unknown key is an error naming the file, the section and the key, with
"did you mean"), every value against its type. Values given as ``k=v`` are parsed with
the same reader (never ``eval``): ``net_arch=[128,128]``, ``target_kl=null``,
``learning_rate=lin_3e-4`` (a linear schedule from 3e-4 to 0, RL Zoo's spelling).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from cliffbot_env import safe_yaml

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
ROUTES = ("ppo", "residual", "ppo-shared", "mappo", "ppo-roles", "residual-roles")
MULTI_AGENT = ("ppo-shared", "mappo", "ppo-roles", "residual-roles")
RESIDUAL = ("residual", "residual-roles")  # routes that correct the behavior controller
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu")


class ConfigError(ValueError):
    """A bad configuration: the message is one line naming the file or flag and the problem."""


def suggest(name: str, valid: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` for the closest valid name, or ``""``."""
    close = difflib.get_close_matches(str(name), list(valid), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


# ----------------------------------------------------------------------------- validators
Check = Callable[[Any], Any]


def _positive_int(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise ValueError("must be a positive integer")
    return v


def _non_negative_int(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < 0:
        raise ValueError("must be an integer >= 0")
    return v


def _number(lo: float = -math.inf, hi: float = math.inf, open_lo: bool = False) -> Check:
    def check(v: Any) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError("must be a finite number")
        if v < lo or v > hi or (open_lo and v == lo):
            raise ValueError(f"must be in {'(' if open_lo else '['}{lo}, {hi}]")
        return float(v)

    return check


def _optional(check: Check) -> Check:
    def wrapped(v: Any) -> Any:
        return None if v is None else check(v)

    return wrapped


def _schedule(lo: float, hi: float) -> Check:
    """A number, or ``lin_<number>`` for a linear decay to 0 over the run."""
    number = _number(lo, hi, open_lo=True)

    def check(v: Any) -> float | str:
        if isinstance(v, str) and v.startswith("lin_"):
            try:
                number(float(v[4:]))
            except ValueError:
                raise ValueError(f"'lin_X' needs a number X in ({lo}, {hi}], got {v!r}") from None
            return v
        return number(v)

    return check


def _sample_freq(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or (v < 1 and v != -1):
        raise ValueError("must be -1 (once a rollout) or an integer >= 1")
    return v


def _bool(v: Any) -> bool:
    if not isinstance(v, bool):
        raise ValueError("must be true or false")
    return v


def _choice(*options: str) -> Check:
    def check(v: Any) -> str:
        if v not in options:
            raise ValueError(f"must be one of {', '.join(options)}{suggest(str(v), options)}")
        return v

    return check


def _action_names(v: Any) -> list[str]:
    from cliffbot_env.layout import ACTION_NAMES

    if not isinstance(v, list) or not v or not all(isinstance(x, str) for x in v):
        raise ValueError("must be a non-empty list of action names")
    for name in v:
        if name not in ACTION_NAMES:
            raise ValueError(f"has unknown action {name!r}{suggest(name, ACTION_NAMES)}")
    if len(set(v)) != len(v):
        raise ValueError("names an action twice")
    return [n for n in ACTION_NAMES if n in v]  # in the action's order


def _layers(v: Any) -> list[int]:
    if not isinstance(v, list) or not all(
        isinstance(x, int) and not isinstance(x, bool) and x > 0 for x in v
    ):
        raise ValueError("must be a list of positive layer sizes, e.g. [64, 64]")
    return list(v)


def _net_arch(v: Any) -> list[int] | dict[str, list[int]]:
    if isinstance(v, Mapping):
        if set(v) != {"pi", "vf"}:
            raise ValueError("as a mapping must have exactly the keys pi and vf")
        return {"pi": _layers(v["pi"]), "vf": _layers(v["vf"])}
    return _layers(v)


def _options(v: Any, keys: Mapping[str, Check], what: str) -> dict[str, Any]:
    """A mapping whose every key is one of ``keys``, each value checked by its check."""
    if not isinstance(v, Mapping):
        raise ValueError(f"must be {what} a mapping of " + ", ".join(keys))
    out = {}
    for key, value in v.items():
        if key not in keys:
            raise ValueError(f"has unknown key {key!r}{suggest(str(key), keys)}")
        try:
            out[key] = keys[key](value)
        except ValueError as e:
            raise ValueError(f"{key} {e}") from None
    return out


NORMALIZE_KEYS = {
    "norm_obs": _bool,
    "norm_reward": _bool,
    "clip_obs": _number(0.0, math.inf, open_lo=True),
    "clip_reward": _number(0.0, math.inf, open_lo=True),
}


def _normalize(v: Any) -> dict[str, Any]:
    """``true``/``false`` or a mapping of VecNormalize options."""
    if isinstance(v, bool):
        return {"norm_obs": v, "norm_reward": v}
    return _options(v, NORMALIZE_KEYS, "true, false or")


CURRICULUM_KEYS = {
    "max_scale": _number(1.0, 10.0),
    "stages": _positive_int,
    "success": _number(0.0, 1.0),
    "window": _positive_int,
}


def _curriculum(v: Any) -> dict[str, Any] | None:
    """``null`` (none) or a mapping of the curriculum's options (train/curriculum.py)."""
    return None if v is None else _options(v, CURRICULUM_KEYS, "null or")


REPLAY_KEYS = {"p": _number(0.0, 1.0), "size": _positive_int, "tries": _positive_int}


def _replay(v: Any) -> dict[str, Any] | None:
    """``null`` (none) or a mapping of failure replay's options (train/replay.py)."""
    return None if v is None else _options(v, REPLAY_KEYS, "null or")


def _mapping(v: Any) -> dict[str, Any]:
    if not isinstance(v, Mapping):
        raise ValueError("must be a mapping")
    return dict(v)


#: Every hyperparameter key, its check, and the routes that accept it (None: all routes).
HYPERPARAMS: dict[str, tuple[Check, tuple[str, ...] | None, str]] = {
    # the run
    "n_timesteps": (_positive_int, None, "budget in team steps"),
    "n_envs": (_positive_int, None, "parallel team copies"),
    "normalize": (_normalize, None, "VecNormalize: true/false or {norm_obs, norm_reward, ...}"),
    "env_kwargs": (_mapping, None, "keyword arguments of the env (scenario overrides)"),
    "curriculum": (
        _curriculum,
        None,
        "widen the training ranges as success grows (train/curriculum.py)",
    ),
    "replay": (
        _replay,
        ("ppo", "residual"),
        "train again on the train family's seeds that failed (train/replay.py)",
    ),
    # PPO
    "learning_rate": (_schedule(0.0, 1.0), None, "Adam step size, or lin_X"),
    "n_steps": (_positive_int, None, "team steps per env copy per rollout"),
    "batch_size": (_optional(_positive_int), None, "minibatch size in samples (agent rows)"),
    "n_minibatches": (_optional(_positive_int), None, "minibatches per epoch (instead of size)"),
    "n_epochs": (_positive_int, None, "passes over each rollout"),
    "gamma": (_number(0.0, 1.0), None, "discount"),
    "gae_lambda": (_number(0.0, 1.0), None, "GAE lambda"),
    "clip_range": (_schedule(0.0, 10.0), None, "PPO clip, or lin_X"),
    "clip_range_vf": (_optional(_number(0.0, math.inf, open_lo=True)), None, "value clip"),
    "normalize_advantage": (_bool, None, "normalise advantages per minibatch"),
    "ent_coef": (_number(0.0, math.inf), None, "entropy bonus"),
    "vf_coef": (_number(0.0, math.inf), None, "value loss weight"),
    "max_grad_norm": (_number(0.0, math.inf, open_lo=True), None, "gradient clip"),
    "target_kl": (_optional(_number(0.0, math.inf, open_lo=True)), None, "early stop on KL"),
    # the policy
    "net_arch": (_net_arch, None, "hidden layers, [64, 64] or {pi: [...], vf: [...]}"),
    "activation_fn": (_choice(*ACTIVATIONS), None, "hidden activation"),
    "ortho_init": (_bool, None, "orthogonal initialisation"),
    "log_std_init": (_number(-20.0, 2.0), None, "initial log std of the Gaussian"),
    "use_sde": (_bool, ("ppo", "residual"), "gSDE: exploration noise a function of the state"),
    "sde_sample_freq": (
        _sample_freq,
        ("ppo", "residual"),
        "gSDE: draw the noise's matrix every N team steps (-1: once a rollout)",
    ),
    "frame_stack": (_positive_int, ("ppo",), "observe the last k observations (train/memory.py)"),
    "residual_actions": (
        _action_names,
        ("residual",),
        "the action entries the correction changes (default all)",
    ),
    "residual_context": (
        _bool,
        ("residual",),
        "also observe the controller's belief, sub-goal, catches and mode (train/residual.py)",
    ),
    "residual_goal": (
        _number(0.0, 10.0),
        ("residual",),
        "learn to move the controller's waypoint by up to this many m an axis instead of "
        "correcting its action (0: off; train/residual.py)",
    ),
    # multi-agent
    "indicator": (_choice("type", "agent"), MULTI_AGENT, "one-hot of the robot type or id"),
    "value_norm": (_bool, MULTI_AGENT, "MAPPO value normalisation (running mean/std)"),
}


def check_hyperparams(hp: Mapping[str, Any], route: str, where: str) -> dict[str, Any]:
    """Validate ``hp`` for ``route``; ``where`` names the file/section or flag in errors."""
    out = {}
    for key, value in hp.items():
        if key not in HYPERPARAMS:
            raise ConfigError(
                f"{where}: unknown hyperparameter {key!r}{suggest(str(key), HYPERPARAMS)}"
            )
        check, routes, _ = HYPERPARAMS[key]
        if routes is not None and route not in routes:
            raise ConfigError(f"{where}: {key!r} applies only to {', '.join(routes)}")
        try:
            out[key] = check(value)
        except ValueError as e:
            raise ConfigError(f"{where}: {key} {e}, got {value!r}") from None
    if out.get("batch_size") is not None and out.get("n_minibatches") is not None:
        raise ConfigError(f"{where}: give batch_size or n_minibatches, not both")
    if out.get("residual_goal") and out.get("residual_actions"):
        raise ConfigError(f"{where}: residual_goal moves the waypoint: give no residual_actions")
    return out


# ----------------------------------------------------------------------------- files
def route_file(route: str) -> Path:
    """The built-in hyperparameter file of ``route``."""
    return CONFIG_DIR / f"{route}.yaml"


def read_yaml(path: str | Path, what: str = "config file") -> Any:
    """The bounded YAML of ``path`` (:mod:`cliffbot_env.safe_yaml`); any fault: one-line
    ConfigError naming the file."""
    try:
        return safe_yaml.read_file(path, what)
    except safe_yaml.YamlError as e:
        raise ConfigError(str(e)) from None


def load_route_config(
    route: str,
    path: str | Path | None,
    sections: Iterable[str],
    valid_sections: Iterable[str],
) -> tuple[dict[str, Any], list[str]]:
    """The merged hyperparameters of ``route`` for the given sections, and the sections used.

    ``path`` is the file (``None``: the route's built-in file); ``sections`` are tried in
    order after ``default`` (later ones win); ``valid_sections`` are the names a section may
    have besides ``default`` (env ids and preset names).
    """
    p = Path(path) if path is not None else route_file(route)
    data = read_yaml(p)
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"config file {str(p)!r} must hold a mapping of sections (default: ...)")
    valid = {"default", *valid_sections}
    checked: dict[str, dict[str, Any]] = {}
    for name, section in data.items():
        if name not in valid:
            if str(name) in HYPERPARAMS:
                raise ConfigError(
                    f"{p}: top-level key {name!r} is a hyperparameter; put it under 'default:'"
                )
            raise ConfigError(
                f"{p}: unknown section {name!r} (sections are 'default', env ids and scenario "
                f"presets){suggest(str(name), valid)}"
            )
        if section is None:
            section = {}
        if not isinstance(section, Mapping):
            raise ConfigError(f"{p}: section {name!r} must be a mapping of hyperparameters")
        checked[str(name)] = check_hyperparams(section, route, f"{p}: {name}")
    merged: dict[str, Any] = {}
    used = []
    for name in dict.fromkeys(("default", *sections)):
        if name in checked:
            merged.update(checked[name])
            used.append(name)
    return merged, used


# ----------------------------------------------------------------------------- k=v
def parse_value(text: str) -> Any:
    """A value from the command line: YAML scalar/list/mapping, numbers like ``3e-4`` too."""
    try:
        value = safe_yaml.load_text(text, f"value {safe_yaml.clip(text, 60)!r}")
    except safe_yaml.YamlError as e:
        raise ValueError(str(e)) from None
    if isinstance(value, str):
        for conv in (int, float):
            try:
                return conv(value)
            except ValueError:
                pass
    return value


def parse_pairs(pairs: Iterable[str], flag: str, nested: bool = False) -> dict[str, Any]:
    """``["a=1", "b.c=x"]`` -> ``{"a": 1, "b": {"c": "x"}}`` (dots nest when ``nested``)."""
    out: dict[str, Any] = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"{flag}: expected key=value, got {pair!r}")
        try:
            value = parse_value(text)
        except ValueError as e:
            raise ConfigError(f"{flag} {key}: {e}") from None
        if nested and "." in key:
            *parents, leaf = key.split(".")
            node = out
            for part in parents:
                child = node.setdefault(part, {})
                if not isinstance(child, dict):
                    raise ConfigError(f"{flag}: {part!r} is given both as a value and a mapping")
                node = child
            node[leaf] = value
        else:
            out[key] = value
    return out


def deep_merge(base: Mapping[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` updated with ``extra``, merging nested mappings key by key."""
    out = dict(base)
    for key, value in extra.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = value
    return out
