"""Policy files that cannot carry code: what a policy folder or checkpoint holds on disk.

=====================  =================================================================
``model.pt``           tensors only (``torch.load(weights_only=True)``): the policy's
                       ``state_dict``, the optimizer's, the observation and action bounds
``model.json``         the policy class, its keyword arguments (activation by name), SB3's
                       counters
``vecnormalize.npz``   the observation and return statistics (``allow_pickle=False``)
``checksums.json``     SHA-256 of every file of the folder, written last
=====================  =================================================================

Nothing here unpickles. SB3's own files (``model.zip``, whose ``data`` member is cloudpickle,
and ``vecnormalize.pkl``) can run code when loaded: :func:`read_folder` refuses them unless
``trust_pickle`` is set (``--trust-pickle`` on the command line), which prints a warning.
``python -m train.convert FOLDER`` rewrites a trusted old folder in these formats.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces

from train.config import ConfigError

MODEL = "model.pt"
INFO = "model.json"
STATS = "vecnormalize.npz"
CHECKSUMS = "checksums.json"
#: SB3's pickle-based files (older runs, foreign models)
PICKLED_MODEL = "model.zip"
PICKLED_STATS = "vecnormalize.pkl"
FORMAT = "cliffbot-policy/1"
#: the environment variable ``--trust-pickle`` sets, so worker processes inherit the choice
TRUST_ENV = "CLIFFBOT_TRUST_PICKLE"
POLICY_CLASSES = ("ActorCriticPolicy", "TeamPolicy")
#: policy keyword arguments a ``model.json`` may hold (JSON values; activation by name)
POLICY_ARGS = (
    "net_arch", "activation_fn", "ortho_init", "log_std_init", "n_indicator",
    "indicator_types", "type_act_dims", "actor_dim", "separate_roles", "critic", "value_norm",
    "use_sde",
)  # fmt: skip


class LoadError(ConfigError):
    """A model, statistics or config file that cannot be loaded (one line: file and problem)."""


@dataclass
class Bundle:
    """What a policy folder holds, in memory: ``model.json``, ``model.pt`` and the stats."""

    info: dict[str, Any]
    tensors: dict[str, Any]
    stats: dict[str, np.ndarray] | None = None
    source: str = ""
    files: list[Path] = field(default_factory=list)


def trust_pickle_default() -> bool:
    """Whether ``--trust-pickle`` was given (to this process or the one that started it)."""
    return os.environ.get(TRUST_ENV) == "1"


# ----------------------------------------------------------------------------- checksums
def sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes (hex)."""
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_checksums(folder: Path) -> None:
    """``checksums.json``: the SHA-256 of every other file in ``folder``."""
    sums = {p.name: sha256(p) for p in sorted(folder.iterdir()) if p.is_file()}
    sums.pop(CHECKSUMS, None)
    (folder / CHECKSUMS).write_text(json.dumps(sums, indent=1))


def verify_checksums(folder: Path, names: list[str]) -> None:
    """Each of ``names`` must be listed in ``checksums.json`` and match it (else LoadError)."""
    path = folder / CHECKSUMS
    try:
        sums = json.loads(path.read_text())
    except FileNotFoundError:
        raise LoadError(f"policy folder {str(folder)!r} has no {CHECKSUMS}") from None
    except (OSError, ValueError) as e:
        raise LoadError(f"{str(path)!r} is broken: {type(e).__name__}") from None
    if not isinstance(sums, dict):
        raise LoadError(f"{str(path)!r} is not a mapping of file names to SHA-256")
    for name in names:
        if name not in sums:
            raise LoadError(f"{str(path)!r} does not list {name}")
        if not (folder / name).is_file():
            raise LoadError(f"policy folder {str(folder)!r} has no {name}")
        if sha256(folder / name) != sums[name]:
            raise LoadError(
                f"{str(folder / name)!r} does not match its checksum (corrupted since it was "
                "written)"
            )


# ----------------------------------------------------------------------------- to disk
def _box(space: spaces.Box) -> dict[str, th.Tensor]:
    return {"low": th.as_tensor(space.low), "high": th.as_tensor(space.high)}


def _json_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    from train.policies import ACTIVATIONS

    names = {cls: name for name, cls in ACTIVATIONS.items()}
    out: dict[str, Any] = {}
    for key, value in kwargs.items():
        if key not in POLICY_ARGS:
            raise ValueError(f"policy argument {key!r} has no file format (add it to POLICY_ARGS)")
        out[key] = names[value] if key == "activation_fn" else value
    json.dumps(out)  # a TypeError here is a programming error: every value must be JSON
    return out


def bundle_of(model: Any, venv: Any) -> Bundle:
    """A model and its normaliser as a :class:`Bundle`."""
    policy = model.policy
    kwargs = dict(model.policy_kwargs)
    if getattr(policy, "use_sde", False):  # SB3 passes it beside policy_kwargs
        kwargs["use_sde"] = True
    tensors: dict[str, Any] = {
        "policy": policy.state_dict(),
        "optimizer": policy.optimizer.state_dict(),
        "observation_space": _box(policy.observation_space),
        "action_space": _box(policy.action_space),
    }
    info = {
        "format": FORMAT,
        "policy_class": type(policy).__name__,
        "policy_kwargs": _json_kwargs(kwargs),
        "num_timesteps": int(model.num_timesteps),
        "n_updates": int(getattr(model, "_n_updates", 0)),
    }
    return Bundle(info, tensors, None if venv is None else stats_arrays(venv))


def stats_arrays(venv: Any) -> dict[str, np.ndarray]:
    """A ``VecNormalize`` (or ``RowNormalize``) as plain arrays."""
    from train.adapter import TypedRunningMeanStd

    obs = venv.obs_rms
    out = {
        "norm_obs": np.array(bool(venv.norm_obs)),
        "norm_reward": np.array(bool(venv.norm_reward)),
        "clip_obs": np.array(float(venv.clip_obs)),
        "clip_reward": np.array(float(venv.clip_reward)),
        "gamma": np.array(float(venv.gamma)),
        "epsilon": np.array(float(venv.epsilon)),
        "obs_mean": obs.mean, "obs_var": obs.var, "obs_count": np.array(float(obs.count)),
        "ret_mean": venv.ret_rms.mean, "ret_var": venv.ret_rms.var,
        "ret_count": np.array(float(venv.ret_rms.count)),
        "obs_low": venv.observation_space.low, "obs_high": venv.observation_space.high,
        "act_low": venv.action_space.low, "act_high": venv.action_space.high,
    }  # fmt: skip
    if isinstance(obs, TypedRunningMeanStd):
        out["own_mean"] = np.stack([r.mean for r in obs.own])
        out["own_var"] = np.stack([r.var for r in obs.own])
        out["own_count"] = np.array([float(r.count) for r in obs.own])
        if obs.state is not None:
            out["state_mean"], out["state_var"] = obs.state.mean, obs.state.var
            out["state_count"] = np.array(float(obs.state.count))
    return {k: np.asarray(v) for k, v in out.items()}


def write_bundle(folder: Path, bundle: Bundle) -> None:
    """``model.pt``, ``model.json`` and ``vecnormalize.npz`` of ``bundle`` into ``folder``."""
    th.save(bundle.tensors, folder / MODEL)
    (folder / INFO).write_text(json.dumps(bundle.info, indent=1))
    if bundle.stats is not None:
        with (folder / STATS).open("wb") as fh:
            np.savez(fh, **bundle.stats)


# ----------------------------------------------------------------------------- from disk
def is_pickled(folder: Path) -> bool:
    """A folder in SB3's pickle formats only (``model.zip`` and no ``model.pt``)."""
    return (folder / PICKLED_MODEL).exists() and not (folder / MODEL).exists()


def refuse_pickle(path: Path) -> LoadError:
    """The one-line refusal of a pickle-based file."""
    return LoadError(
        f"{str(path)!r} is a pickle-based SB3 file, which can run code when loaded; if you "
        "trust it, pass --trust-pickle (or convert it: python -m train.convert FOLDER)"
    )


def read_folder(folder: Path, trust_pickle: bool | None = None, stats: bool = True) -> Bundle:
    """The :class:`Bundle` of a policy folder or checkpoint (one-line :class:`LoadError`)."""
    if trust_pickle is None:
        trust_pickle = trust_pickle_default()
    if is_pickled(folder):
        if not trust_pickle:
            raise refuse_pickle(folder / PICKLED_MODEL)
        return read_pickled(folder)
    names = [MODEL, INFO] + ([STATS] if stats and (folder / STATS).exists() else [])
    verify_checksums(folder, names)
    info = _read_info(folder / INFO)
    try:
        tensors = th.load(folder / MODEL, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 (torch raises many kinds; each becomes one line)
        msg = " ".join(str(e).split())[:200]
        raise LoadError(
            f"model file {str(folder / MODEL)!r} cannot be loaded as tensors: "
            f"{type(e).__name__}: {msg}"
        ) from None
    if not isinstance(tensors, dict) or not {"policy", "observation_space"} <= set(tensors):
        raise LoadError(f"model file {str(folder / MODEL)!r} is not a cliffbot policy")
    arrays = _read_npz(folder / STATS) if STATS in names else None
    return Bundle(info, tensors, arrays, str(folder), [folder / n for n in names])


def _read_info(path: Path) -> dict[str, Any]:
    try:
        info = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise LoadError(f"{str(path)!r} is broken: {type(e).__name__}") from None
    if not isinstance(info, dict) or info.get("format") != FORMAT:
        raise LoadError(f"{str(path)!r} is not a {FORMAT} file")
    if info.get("policy_class") not in POLICY_CLASSES:
        raise LoadError(f"{str(path)!r}: unknown policy class {info.get('policy_class')!r}")
    kwargs = info.get("policy_kwargs")
    if not isinstance(kwargs, dict) or set(kwargs) - set(POLICY_ARGS):
        raise LoadError(f"{str(path)!r}: policy_kwargs must be a mapping of {POLICY_ARGS}")
    return info


STATS_KEYS = (
    "norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon", "obs_mean",
    "obs_var", "obs_count", "ret_mean", "ret_var", "ret_count", "obs_low", "obs_high",
    "act_low", "act_high",
)  # fmt: skip


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except Exception as e:  # noqa: BLE001 (zip, npy and value errors: one line each)
        msg = " ".join(str(e).split())[:200]
        raise LoadError(
            f"normalisation file {str(path)!r} cannot be read: {type(e).__name__}: {msg}"
        ) from None
    missing = [k for k in STATS_KEYS if k not in arrays]
    if missing:
        raise LoadError(f"normalisation file {str(path)!r} lacks {', '.join(missing)}")
    return arrays


def read_pickled(folder: Path, model_path: Path | None = None) -> Bundle:
    """A folder in SB3's pickle formats as a :class:`Bundle` (runs any code the files hold)."""
    from train.load import load_pickled_model, load_pickled_stats

    print(
        f"warning: unpickling {str(folder)!r} (trusted pickle): a crafted file can run code",
        file=sys.stderr,
        flush=True,
    )
    model = load_pickled_model(model_path or folder / PICKLED_MODEL)
    venv = None
    if (folder / PICKLED_STATS).exists():
        venv = load_pickled_stats(folder / PICKLED_STATS)
    bundle = bundle_of(model, venv)
    bundle.source = str(folder)
    return bundle


# ----------------------------------------------------------------------------- objects
def _space(d: dict[str, Any]) -> spaces.Box:
    low, high = np.asarray(d["low"]), np.asarray(d["high"])
    return spaces.Box(low, high, dtype=low.dtype)


def policy_kwargs(info: dict[str, Any]) -> dict[str, Any]:
    """The policy's keyword arguments from ``model.json`` (activation names -> classes)."""
    from train.policies import ACTIVATIONS

    kwargs = dict(info["policy_kwargs"])
    if "activation_fn" in kwargs:
        if kwargs["activation_fn"] not in ACTIVATIONS:
            raise LoadError(f"unknown activation {kwargs['activation_fn']!r} in model.json")
        kwargs["activation_fn"] = ACTIVATIONS[kwargs["activation_fn"]]
    return kwargs


def build_policy(bundle: Bundle, device: str = "cpu") -> Any:
    """The SB3 policy of ``bundle`` (evaluation mode), without an algorithm or an env."""
    from stable_baselines3.common.policies import ActorCriticPolicy

    from train.policies import TeamPolicy

    t = bundle.tensors
    cls = TeamPolicy if bundle.info["policy_class"] == "TeamPolicy" else ActorCriticPolicy
    try:
        policy = cls(
            _space(t["observation_space"]),
            _space(t["action_space"]),
            lambda _: 0.0,
            **policy_kwargs(bundle.info),
        )
        policy.load_state_dict(t["policy"])
    except (TypeError, ValueError, KeyError, RuntimeError) as e:
        msg = " ".join(str(e).split())[:200]
        raise LoadError(f"{bundle.source!r}: the weights do not fit the policy ({msg})") from None
    policy.set_training_mode(False)
    return policy.to(device)


def apply_to_model(model: Any, bundle: Bundle) -> None:
    """Put ``bundle``'s weights, optimizer state and counters into ``model``.

    The envs are reset when training continues, as after SB3's ``PPO.load(env=...)``.
    """
    t = bundle.tensors
    try:
        model.policy.load_state_dict(t["policy"])
        if "optimizer" in t:
            model.policy.optimizer.load_state_dict(t["optimizer"])
    except (ValueError, KeyError, RuntimeError) as e:
        msg = " ".join(str(e).split())[:200]
        raise LoadError(f"{bundle.source!r}: the weights do not fit the run ({msg})") from None
    model.num_timesteps = int(bundle.info["num_timesteps"])
    model._n_updates = int(bundle.info.get("n_updates", 0))


def build_stats(arrays: dict[str, np.ndarray], layout: Any = None) -> Any:
    """A ``VecNormalize`` (``RowNormalize`` with ``layout``) from :func:`stats_arrays`' arrays,
    with no venv attached (``set_venv`` it to train on)."""
    from stable_baselines3.common.running_mean_std import RunningMeanStd
    from stable_baselines3.common.vec_env import VecNormalize

    from train.adapter import RowNormalize, TypedRunningMeanStd

    a = arrays

    def rms(prefix: str, i: int | None = None) -> RunningMeanStd:
        mean, var, count = a[f"{prefix}_mean"], a[f"{prefix}_var"], a[f"{prefix}_count"]
        if i is not None:
            mean, var, count = mean[i], var[i], count[i]
        r = RunningMeanStd(shape=mean.shape)
        r.mean, r.var, r.count = mean.astype(np.float64), var.astype(np.float64), float(count)
        return r

    typed = "own_mean" in a
    if typed and layout is None:
        raise LoadError("per-type statistics need the run's layout (config.yaml)")
    obs_rms: RunningMeanStd = rms("obs")
    if typed:
        t = TypedRunningMeanStd(layout)
        t.mean, t.var, t.count = obs_rms.mean, obs_rms.var, obs_rms.count
        t.own = [rms("own", i) for i in range(len(a["own_mean"]))]
        t.state = rms("state") if "state_mean" in a else None
        obs_rms = t
    cls = RowNormalize if typed else VecNormalize
    obs_space = spaces.Box(a["obs_low"], a["obs_high"], dtype=a["obs_low"].dtype)
    act_space = spaces.Box(a["act_low"], a["act_high"], dtype=a["act_low"].dtype)
    state: dict[str, Any] = {
        "num_envs": 1, "observation_space": obs_space, "action_space": act_space,
        "reset_infos": [{}], "_seeds": [None], "_options": [{}], "render_mode": None,
        "metadata": {}, "norm_obs": bool(a["norm_obs"]), "norm_obs_keys": None,
        "obs_rms": obs_rms, "ret_rms": rms("ret"), "clip_obs": float(a["clip_obs"]),
        "clip_reward": float(a["clip_reward"]), "gamma": float(a["gamma"]),
        "epsilon": float(a["epsilon"]), "training": False,
        "norm_reward": bool(a["norm_reward"]), "old_reward": np.array([]),
        "old_obs": np.array([]),
    }  # fmt: skip
    if typed:
        state["layout"] = layout
    stats = cls.__new__(cls)
    stats.__setstate__(state)  # SB3's own path for a VecNormalize without its venv
    return stats
