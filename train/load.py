"""Loading trained policies: one-line errors for broken files, and a team-level policy object.

A *policy folder* holds ``model.pt``, ``model.json``, ``vecnormalize.npz`` and
``checksums.json`` (:mod:`train.modelfiles`: formats that cannot carry code) and, up to a run
folder, ``config.yaml`` (the resolved config). The run folder's ``final/`` and ``best/``
folders, every checkpoint and ``train/pretrained/*`` are policy folders. :func:`load_policy`
accepts a policy folder, a run folder (takes ``best/``, then ``final/``) or a ``model.zip``
path.

SB3's ``model.zip`` and ``vecnormalize.pkl`` are pickles that can run code when loaded: they
are refused unless ``trust_pickle`` (``--trust-pickle``) is given, which prints a warning.
"""

from __future__ import annotations

import pickle
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from train.config import MULTI_AGENT, read_yaml
from train.modelfiles import (
    INFO,
    MODEL,
    PICKLED_MODEL,
    STATS,
    LoadError,
    build_policy,
    build_stats,
    bundle_of,
    read_folder,
    read_pickled,
    refuse_pickle,
    trust_pickle_default,
)

CONFIG = "config.yaml"
__all__ = ["CONFIG", "INFO", "MODEL", "STATS", "LearnedPolicy", "LoadError", "load_policy"]


def load_pickled_model(path: str | Path) -> Any:
    """``PPO.load`` (or ``TeamPPO.load``) of an SB3 zip, with one-line errors naming the file.

    Unpickles the zip's ``data``: only for files the user trusts (``--trust-pickle``). SB3
    raises ``ValueError ... wasn't a zip-file`` for garbage, ``AssertionError: No data found``
    for a truncated archive (docs/design.md, Known pitfalls); each becomes a :class:`LoadError`.
    """
    import json

    from stable_baselines3 import PPO

    from train.policies import TeamPPO

    p = Path(path)
    if not p.exists():
        raise LoadError(f"model file {str(p)!r} does not exist")
    if p.is_dir():
        raise LoadError(f"model file {str(p)!r} is a folder, not a model zip")
    if not zipfile.is_zipfile(p):
        raise LoadError(f"model file {str(p)!r} is not a model zip (corrupted or not a model)")
    try:
        with zipfile.ZipFile(p) as z:
            policy_class = json.loads(z.read("data")).get("policy_class", {})
        team = "TeamPolicy" in str(policy_class)
    except (KeyError, ValueError, zipfile.BadZipFile, OSError):
        team = False
    cls = TeamPPO if team else PPO
    try:
        return cls.load(p, device="cpu")
    except AssertionError as e:
        raise LoadError(f"model file {str(p)!r} is incomplete or truncated ({e})") from None
    except (ValueError, KeyError, EOFError, zipfile.BadZipFile, RuntimeError, OSError) as e:
        msg = " ".join(str(e).split())[:200]
        raise LoadError(
            f"model file {str(p)!r} cannot be loaded: {type(e).__name__}: {msg}"
        ) from None
    except (pickle.UnpicklingError, AttributeError, ImportError, TypeError) as e:
        msg = " ".join(str(e).split())[:200]
        raise LoadError(f"model file {str(p)!r} is corrupted ({type(e).__name__}: {msg})") from None


def load_pickled_stats(path: str | Path) -> Any:
    """The pickled ``VecNormalize`` of ``path`` (no venv attached), one-line errors.

    Unpickles: only for files the user trusts (``--trust-pickle``).
    """
    from stable_baselines3.common.vec_env import VecNormalize

    p = Path(path)
    if not p.exists():
        raise LoadError(f"normalisation file {str(p)!r} does not exist")
    try:
        with p.open("rb") as fh:
            stats = pickle.load(fh)
    except (OSError, MemoryError) as e:
        raise LoadError(f"normalisation file {str(p)!r} cannot be read: {e}") from None
    except Exception as e:  # noqa: BLE001 (a corrupt pickle raises anything: KeyError, ...)
        msg = " ".join(str(e).split())[:200] or "empty or truncated"
        raise LoadError(
            f"normalisation file {str(p)!r} is corrupted or truncated ({type(e).__name__}: {msg})"
        ) from None
    if not isinstance(stats, VecNormalize):
        raise LoadError(
            f"normalisation file {str(p)!r} holds a {type(stats).__name__}, not VecNormalize"
        )
    return stats


def load_config(path: str | Path) -> dict[str, Any]:
    """A run's resolved ``config.yaml`` (one-line errors)."""
    data = read_yaml(path, "run config")
    if not isinstance(data, dict) or "algo" not in data or "env" not in data:
        raise LoadError(f"run config {str(path)!r} is not a cliffbot train config (no algo/env)")
    return data


def find_policy_dir(path: str | Path) -> Path:
    """The policy folder for ``path``: itself, a run's ``best/`` or ``final/``, a zip's folder."""
    p = Path(path)
    if p.suffix == ".zip":
        return p.parent
    if not p.exists():
        raise LoadError(f"policy {str(p)!r} does not exist")
    for d in (p, p / "best", p / "final"):
        if (d / MODEL).exists() or (d / PICKLED_MODEL).exists():
            return d
    raise LoadError(f"policy {str(p)!r} holds no {MODEL} (nor best/ or final/ with one)")


def find_config(policy_dir: Path) -> Path:
    """``config.yaml`` in the policy folder or the nearest folder above it (up to 3 levels)."""
    for d in (policy_dir, *list(policy_dir.parents)[:3]):
        if (d / CONFIG).exists():
            return d / CONFIG
    raise LoadError(f"no {CONFIG} in {str(policy_dir)!r} or its run folder")


class LearnedPolicy:
    """A trained policy at the team level, with its observation statistics applied.

    * :meth:`predict` takes ``CliffDescent-v0``'s joint observation (25 floats, or a batch) and
      returns the joint action (8), for every route: SB3's signature, so
      ``evaluate_policy`` and the benchmark run it on the single-agent env. For the
      multi-agent routes each robot's observation is rebuilt from the joint one exactly as
      the PettingZoo env builds it under the default (clean) radio.
    * :meth:`act` takes the PettingZoo observations ``{agent: obs}`` (any radio) and returns
      ``{agent: action}`` (multi-agent routes only).
    * :meth:`predict_rows` takes the adapter's agent rows (what the policy was trained on).
    """

    def __init__(self, model: Any, stats: Any, config: dict[str, Any], path: Path) -> None:
        self.model, self.stats, self.config, self.path = model, stats, config, path
        self.algo: str = config["algo"]
        self.multi_agent = self.algo in MULTI_AGENT
        if stats is not None:
            stats.training = False
            stats.norm_reward = False
        self._layout = None
        self._rows_index = None
        if self.multi_agent:
            from train.adapter import RowLayout

            self._layout = RowLayout(**_layout_args(config["layout"]))
            self._build_joint_maps()

    @property
    def layout(self) -> Any:
        """The agent-row layout (:class:`train.adapter.RowLayout`; ``None`` for one team)."""
        return self._layout

    # ------------------------------------------------------------------ team rows
    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` normalised with the training statistics (unchanged without them)."""
        if self.stats is None:
            return np.asarray(obs, np.float32)
        return self.stats.normalize_obs(np.asarray(obs, np.float32))

    def predict_rows(self, rows: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """Actions ``(..., act_dim)`` for agent rows ``(..., row_dim)`` (raw, not normalised)."""
        rows = np.asarray(rows, np.float32)
        flat = rows.reshape(-1, rows.shape[-1])
        actions, _ = self.model.predict(self.normalize(flat), deterministic=deterministic)
        return actions.reshape(*rows.shape[:-1], -1)

    # ------------------------------------------------------------------ joint form
    def _build_joint_maps(self) -> None:
        from cliffbot_env.layout import AGENTS, N_OBS, OBS, joint_action_map, observation_names

        L = self._layout
        zero = N_OBS  # index of a 0 appended to the joint observation (radio ages)
        n_rows = len(L.agents)
        src = np.full((n_rows, L.row_dim), zero + 1, np.intp)  # zero + 1: a 0 for padding
        const = np.zeros((n_rows, L.row_dim), np.float32)
        for k, agent in enumerate(L.agents):
            const[k, : L.n_indicator] = L.indicator_row(agent)
            for j, name in enumerate(observation_names(agent)):
                base = name.split(".", 1)[1] if "." in name else name
                src[k, L.n_indicator + j] = zero if base == "age" else OBS[base]
        src[:, : L.n_indicator] = zero + 1
        self._rows_index, self._rows_const = src, const
        self._joint_index = [(L.agents.index(AGENTS[k]), i) for k, i in joint_action_map()]

    def rows_from_joint(self, obs: np.ndarray) -> np.ndarray:
        """Agent rows ``(..., n_agents, row_dim)`` from joint observations ``(..., 25)``.

        State columns (MAPPO's critic input) are zero: the actor does not read them.
        """
        obs = np.asarray(obs, np.float32)
        pad = np.zeros((*obs.shape[:-1], 2), np.float32)
        src = np.concatenate([obs, pad], axis=-1)
        return src[..., self._rows_index] + self._rows_const

    def joint_from_rows(self, actions: np.ndarray) -> np.ndarray:
        """Joint actions ``(..., 8)`` from per-row actions ``(..., n_agents, act_dim)``."""
        return np.stack([actions[..., k, i] for k, i in self._joint_index], axis=-1)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """Joint actions for ``CliffDescent-v0`` observations (SB3's ``predict`` signature)."""
        obs = np.asarray(observation, np.float32)
        if not self.multi_agent:
            actions, _ = self.model.predict(self.normalize(obs), deterministic=deterministic)
            return actions, None
        rows = self.rows_from_joint(obs)
        return self.joint_from_rows(self.predict_rows(rows, deterministic)), None

    def act(self, observations: dict[str, np.ndarray], deterministic: bool = True) -> dict:
        """PettingZoo actions ``{agent: action}`` from ``{agent: observation}``."""
        if not self.multi_agent:
            raise ValueError("act() is for multi-agent policies; use predict() for ppo")
        L = self._layout
        rows = np.zeros((len(L.agents), L.row_dim), np.float32)
        for k, agent in enumerate(L.agents):
            o = np.asarray(observations[agent], np.float32)
            rows[k, : L.n_indicator] = L.indicator_row(agent)
            rows[k, L.n_indicator : L.n_indicator + o.shape[0]] = o
        actions = self.predict_rows(rows, deterministic)
        return {a: actions[k, : L.act_dims[k]] for k, a in enumerate(L.agents)}


def _layout_args(d: dict[str, Any]) -> dict[str, Any]:
    return {
        "agents": tuple(d["agents"]),
        "types": tuple(d["types"]),
        "indicator": d["indicator"],
        "obs_dims": tuple(d["obs_dims"]),
        "act_dims": tuple(d["act_dims"]),
        "state_dim": int(d["state_dim"]),
    }


def load_policy(
    path: str | Path, device: str = "cpu", trust_pickle: bool | None = None
) -> LearnedPolicy:
    """A :class:`LearnedPolicy` from a policy folder, a run folder or a ``model.zip``.

    ``trust_pickle`` (default: whether ``--trust-pickle`` was given) allows SB3's pickle
    formats; without it they are refused in one line.
    """
    if trust_pickle is None:
        trust_pickle = trust_pickle_default()
    p = Path(path)
    policy_dir = find_policy_dir(p)
    config = load_config(find_config(policy_dir))
    if p.suffix == ".zip":
        if not trust_pickle:
            raise refuse_pickle(p)
        bundle = read_pickled(policy_dir, p)
    else:
        bundle = read_folder(policy_dir, trust_pickle)
    stats = None
    if bundle.stats is not None:
        layout = None
        if config["algo"] in MULTI_AGENT:
            from train.adapter import RowLayout

            layout = RowLayout(**_layout_args(config["layout"]))
        stats = build_stats(bundle.stats, layout)
    return LearnedPolicy(build_policy(bundle, device), stats, config, policy_dir)


def load_sb3(
    model: str | Path,
    stats: str | Path | None = None,
    device: str = "cpu",
    trust_pickle: bool | None = None,
) -> LearnedPolicy:
    """A :class:`LearnedPolicy` from a plain SB3 ``PPO`` zip trained on ``CliffDescent-v0``
    (no run folder), with its ``VecNormalize`` pickle when given (else raw observations).

    Both files are pickles: refused in one line unless ``trust_pickle`` (``--trust-pickle``).
    """
    if trust_pickle is None:
        trust_pickle = trust_pickle_default()
    model = Path(model)
    for f in (model, stats):
        if f is not None and not Path(f).is_file():
            raise LoadError(f"{str(f)!r} does not exist")
    if not trust_pickle:
        raise refuse_pickle(model)
    print(
        f"warning: unpickling {str(model)!r} (trusted pickle): a crafted file can run code",
        file=sys.stderr,
        flush=True,
    )
    venv = load_pickled_stats(stats) if stats is not None else None
    bundle = bundle_of(load_pickled_model(model), venv)
    vecnorm = build_stats(bundle.stats) if bundle.stats is not None else None
    config = {"algo": "ppo", "env": "CliffDescent-v0"}
    return LearnedPolicy(build_policy(bundle, device), vecnorm, config, model.parent)
