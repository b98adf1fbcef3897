"""Policy specs for the benchmark: parsing, validation and the batch interface the runner drives.

A spec names one policy of ``cliffbot eval --policies``:

=====================================  ===========================================================
spec                                   policy
=====================================  ===========================================================
``behavior``                           our reconstruction of the paper's controller
                                       (``baselines.BehaviorController``, preset ``behavior``)
``behavior-paper``                     the paper's controller as published (preset
                                       ``behavior-paper``, :data:`baselines.params.PAPER`)
``behavior:anchor_placement=true,...`` either with options (any :class:`baselines.Params` field)
``random``                             uniform actions in [-1, 1], seeded by the episode seed
``velocity-sync``                      Velocity Sync alone toward the goal (a weak scripted
                                       reference: :class:`baselines.reference.VelocitySyncPolicy`)
``ppo:PATH``                           a trained run folder, policy folder or ``model.zip``
``residual:PATH``                      the behavior controller plus a trained correction
                                       (:class:`train.residual.ResidualPolicy`)
``ppo-shared:PATH``, ``mappo:PATH``,   the multi-agent routes (the same ``PATH`` forms)
``ppo-roles:PATH``
``residual-roles:PATH``                each robot's controller plus its trained correction
                                       (:func:`train.residual.roles_correction`)
``ppo:RUN1,RUN2,...`` or ``ppo:runs/*``  several training seeds evaluated as one policy
``pretrained``                         every policy shipped in ``train/pretrained/``
``sb3:MODEL.zip[,VECNORMALIZE.pkl]``   a plain SB3 ``PPO`` trained on ``CliffDescent-v0`` (no
                                       run folder; :func:`train.load.load_sb3`)
=====================================  ===========================================================

Learned policies load through :func:`train.load_policy` (model, VecNormalize statistics with
``training=False, norm_reward=False``, config). Multi-agent routes run on the joint env through
:class:`train.load.LearnedPolicy`, which rebuilds each robot's observation exactly as the
PettingZoo env builds it under the default (clean) radio, so every policy meets bit-identical
episodes.

The runner (:func:`cliffbot_env.runner.run_episodes`) sees a policy through
:class:`cliffbot_env.runner.BatchPolicy`: ``begin`` when the episode in a batch slot starts
(with its seed), ``act`` for a batch of observations.
"""

from __future__ import annotations

import difflib
import glob
import hashlib
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cliffbot_env.runner import BatchPolicy
from cliffbot_env.scenario import Scenario

CONTROLLERS = ("behavior", "behavior-paper")  # the controller's presets (baselines.params)
SCRIPTED = (*CONTROLLERS, "random", "velocity-sync")
LEARNED = ("ppo", "residual", "ppo-shared", "mappo", "ppo-roles", "residual-roles")
SB3 = "sb3"  # a plain SB3 model zip and its VecNormalize, no run folder
KINDS = (*SCRIPTED, *LEARNED, SB3, "pretrained")
GLOB_CHARS = frozenset("*?[")


@dataclass(frozen=True)
class PolicyGroup:
    """One policy of the benchmark: its label and the member specs that are evaluated.

    ``members`` holds one spec per training seed (one for scripted policies and single runs);
    every member meets every episode, and the statistics pool them (intervals span seeds).
    ``fingerprint`` identifies the files a learned member was loaded from (run.json).
    """

    label: str
    kind: str
    members: tuple[str, ...]
    fingerprints: tuple[str, ...] = ()


def usage() -> str:
    """The policy specs, in one line (errors and help texts)."""
    learned = ", ".join(f"{kind}:PATH" for kind in LEARNED)
    return (
        "behavior[:key=value,...], behavior-paper[:key=value,...], random, velocity-sync, "
        f"{learned} (PATH: run folder, policy folder, model.zip; RUN1,RUN2 or a glob for "
        "training seeds), sb3:MODEL.zip[,VECNORMALIZE.pkl], pretrained"
    )


def split_spec(spec: str) -> tuple[str, str]:
    """``(kind, argument)`` of a spec; ``ValueError`` naming an unknown kind."""
    kind, _, arg = spec.partition(":")
    kind = kind.strip()
    if kind not in KINDS:
        close = difflib.get_close_matches(kind, KINDS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"unknown policy {spec!r}{hint}; policies are {usage()}")
    return kind, arg.strip()


def parse_options(spec: str, arg: str) -> dict[str, Any]:
    """``key=value,...`` of a behavior spec (values parsed by :mod:`cliffbot_env.safe_yaml`)."""
    from cliffbot_env.safe_yaml import YamlError, load_text

    options: dict[str, Any] = {}
    for item in filter(None, (s.strip() for s in arg.split(","))):
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise ValueError(f"policy {spec!r}: option {item!r} must be key=value")
        try:
            options[key.strip()] = load_text(value)
        except YamlError:
            raise ValueError(
                f"policy {spec!r}: cannot parse the value of {key.strip()!r}"
            ) from None
    return options


def _expand_paths(spec: str, kind: str, arg: str) -> list[str]:
    if not arg:
        raise ValueError(f"policy {spec!r} needs a path: {kind}:PATH")
    paths: list[str] = []
    for part in filter(None, (s.strip() for s in arg.split(","))):
        if GLOB_CHARS & set(part):
            found = sorted(glob.glob(part))
            if not found:
                raise ValueError(f"policy {spec!r}: no run matches {part!r}")
            paths += found
        else:
            paths.append(part)
    paths = [p.rstrip("/") or p for p in paths]
    if len(set(paths)) != len(paths):
        raise ValueError(f"policy {spec!r} lists a run twice")
    return paths


def _pretrained() -> list[tuple[str, str]]:
    """``(route, folder)`` of each shipped pretrained policy, sorted by folder name.

    Raises:
        ValueError: a folder there without a readable run config (one line).
    """
    from train import PRETRAINED
    from train.load import CONFIG, load_config

    if not PRETRAINED.is_dir():
        return []
    found = []
    for d in sorted(PRETRAINED.iterdir()):
        if not d.is_dir():
            continue
        if not (d / CONFIG).exists():
            raise ValueError(f"pretrained policy folder {_display_path(d)!r} has no {CONFIG}")
        found.append((str(load_config(d / CONFIG)["algo"]), _display_path(d)))
    return found


def _display_path(path: Path) -> str:
    """``path`` relative to the working folder when it lies below it, else absolute."""
    try:
        return os.path.relpath(path) if Path.cwd() in path.resolve().parents else str(path)
    except ValueError:  # another drive
        return str(path)


def parse_policies(specs: Sequence[str]) -> list[PolicyGroup]:
    """The groups named by ``specs``, validated (learned policies are loaded once to check them).

    Raises:
        ValueError: an unknown kind or option, a missing or broken model file, a route that
            does not match the run's config, or a policy listed twice.
    """
    groups: list[PolicyGroup] = []
    for spec in specs:
        spec = spec.strip()
        kind, arg = split_spec(spec)
        if kind == "pretrained":
            if arg:
                raise ValueError(f"policy {spec!r}: 'pretrained' takes no argument")
            try:
                shipped = _pretrained()
            except ImportError as e:
                raise ValueError(
                    f"policy 'pretrained': the train package cannot be imported ({e}); "
                    "install it or leave 'pretrained' out of --policies"
                ) from e
            if not shipped:
                raise ValueError(
                    "policy 'pretrained': no pretrained policies in train/pretrained/ "
                    "(train one with `cliffbot train`, then pass ppo:RUN)"
                )
            for route, folder in shipped:
                member = f"{route}:{folder}"
                groups.append(PolicyGroup(member, route, (member,), (check_learned(member),)))
            continue
        if kind == SB3:
            groups.append(PolicyGroup(spec, kind, (spec,), (check_learned(spec),)))
            continue
        if kind in LEARNED:
            paths = _expand_paths(spec, kind, arg)
            members = tuple(f"{kind}:{p}" for p in paths)
            label = members[0] if len(members) == 1 else spec
            prints = tuple(check_learned(m) for m in members)
            groups.append(PolicyGroup(label, kind, members, prints))
            continue
        if kind in CONTROLLERS:
            check_behavior(spec, parse_options(spec, arg), kind)
        elif arg:
            raise ValueError(f"policy {spec!r}: {kind!r} takes no options")
        groups.append(PolicyGroup(spec, kind, (spec,)))
    labels = [g.label for g in groups]
    members = [m for g in groups for m in g.members]
    for name in (*labels, *members):
        if labels.count(name) > 1 or members.count(name) > 1:
            raise ValueError(f"policy {name!r} is listed twice")
    return groups


def check_behavior(spec: str, options: dict[str, Any], preset: str = "behavior") -> None:
    """Build the controller once with ``options`` so that a bad option fails here, in one line.

    Args:
        spec: the policy spec (for the message).
        options: its ``key=value`` options.
        preset: the controller preset the spec names (its kind).
    """
    if "preset" in options:
        raise ValueError(f"policy {spec!r}: name the preset as the policy, not as an option")
    try:
        from baselines import BehaviorController
    except ImportError as e:
        raise ValueError(
            f"policy {spec!r}: the behavior controller cannot be imported ({e})"
        ) from e
    try:
        BehaviorController(None, preset=preset, **options)
    except (TypeError, ValueError) as e:
        raise ValueError(f"policy {spec!r}: {e}") from None


def _policy_files(path: str) -> list[Path]:
    from train.load import MODEL, STATS, find_policy_dir

    p = Path(path)
    d = find_policy_dir(p)
    model = p if p.suffix == ".zip" else d / MODEL
    return [f for f in (model, d / STATS) if f.exists()]


def sb3_files(member: str) -> tuple[str, str | None]:
    """``(model zip, VecNormalize pickle or None)`` of an ``sb3:`` spec."""
    _, arg = split_spec(member)
    parts = [p.strip() for p in arg.split(",")]
    if not parts[0] or len(parts) > 2 or not parts[0].endswith(".zip"):
        raise ValueError(f"policy {member!r}: expected sb3:MODEL.zip or sb3:MODEL.zip,STATS.pkl")
    return parts[0], (parts[1] if len(parts) == 2 else None)


def _load(member: str) -> Any:
    """The :class:`train.load.LearnedPolicy` of a learned or ``sb3:`` member."""
    kind, path = split_spec(member)
    if kind == SB3:
        from train.load import load_sb3

        return load_sb3(*sb3_files(member))
    from train import load_policy

    return load_policy(path)


def check_learned(member: str) -> str:
    """Load a learned member once (one-line errors); returns the fingerprint of its files."""
    kind, path = split_spec(member)
    if kind == SB3:
        try:
            _load(member)  # LoadError (a ValueError) names the file and the problem
        except ImportError as e:
            raise ValueError(
                f"policy {member!r}: the train package cannot be imported ({e})"
            ) from e
        return _digest([Path(f) for f in sb3_files(member) if f is not None])
    try:
        from train import load_policy
    except ImportError as e:
        raise ValueError(f"policy {member!r}: the train package cannot be imported ({e})") from e
    policy = load_policy(path)  # LoadError (a ValueError) names the file and the problem
    if policy.algo != kind:
        raise ValueError(
            f"policy {member!r}: the run was trained with route {policy.algo!r}; "
            f"use {policy.algo}:{path}"
        )
    return _digest(_policy_files(path))


def _digest(files: Sequence[Path]) -> str:
    digest = hashlib.sha256()
    for f in files:
        digest.update(f.name.encode())
        digest.update(f.read_bytes())
    return digest.hexdigest()[:16]


# ----------------------------------------------------------------------------- the policies
class RandomPolicy:
    """Uniform actions in [-1, 1]; slot ``k``'s generator is seeded with its episode's seed."""

    def __init__(self) -> None:
        self._rng: dict[int, np.random.Generator] = {}

    def begin(self, slot: int, seed: int) -> None:
        self._rng[slot] = np.random.default_rng([seed, 0x52414E44])  # "RAND": not the env's stream

    def act(self, obs: np.ndarray, slots: Sequence[int]) -> np.ndarray:
        return np.stack([self._rng[s].uniform(-1.0, 1.0, 8) for s in slots]).astype(np.float32)


class LearnedBatchPolicy:
    """A trained policy (any route) on the joint observation, the whole batch in one call; a
    policy trained with ``frame_stack: k`` sees each slot's last ``k`` observations, stacked
    as in training (:class:`train.memory.FrameStacker`).

    Torch runs on one thread so that results do not depend on the process it runs in.
    """

    def __init__(self, learned: Any) -> None:
        from train.memory import FrameStacker

        self._learned = learned
        k = (learned.config.get("hyperparams") or {}).get("frame_stack", 1)
        self._stacker = FrameStacker(k) if k > 1 else None

    def begin(self, slot: int, seed: int) -> None:
        """A new episode in ``slot`` (a frame-stacking policy starts a new stack)."""
        if self._stacker is not None:
            self._stacker.begin(slot)

    def act(self, obs: np.ndarray, slots: Sequence[int]) -> np.ndarray:
        obs = np.asarray(obs, np.float32)
        if self._stacker is not None:
            obs = np.stack([self._stacker.push(s, o) for s, o in zip(slots, obs, strict=True)])
        actions, _ = self._learned.predict(obs, deterministic=True)
        return np.asarray(actions, np.float32).reshape(len(slots), -1)


_LOADED: dict[str, Any] = {}  # member spec -> LearnedPolicy, per process


def loaded(member: str) -> Any:
    """The :class:`train.load.LearnedPolicy` of a learned member, loaded once per process.

    Torch runs on one thread so that results do not depend on the process it runs in.
    """
    if member not in _LOADED:
        import torch

        torch.set_num_threads(1)
        _LOADED[member] = _load(member)
    return _LOADED[member]


def make_policy(member: str, scenario: Scenario) -> BatchPolicy:
    """The runner's policy for one member spec on ``scenario`` (the a priori, unsampled one)."""
    kind, arg = split_spec(member)
    if kind == "random":
        return RandomPolicy()
    if kind == "velocity-sync":
        from baselines.reference import VelocitySyncPolicy

        return VelocitySyncPolicy(scenario)
    if kind in CONTROLLERS:
        from baselines import ControllerPolicy

        return ControllerPolicy(scenario, preset=kind, **parse_options(member, arg))
    if kind in LEARNED or kind == SB3:
        learned = loaded(member)
        if kind == "residual":
            from train.hyperparams import spec_of
            from train.residual import ResidualPolicy

            spec = spec_of(learned.config)
            return ResidualPolicy(
                lambda x: learned.predict(x)[0],
                scenario,
                actions=spec.residual_actions,
                context=spec.residual_context,
                goal=spec.residual_goal,
            )
        if kind == "residual-roles":
            from train.residual import ResidualPolicy, roles_correction

            return ResidualPolicy(roles_correction(learned), scenario)
        return LearnedBatchPolicy(learned)
    raise ValueError(f"policy {member!r} cannot be run directly; policies are {usage()}")


def step_cost(member: str) -> float:
    """A rough relative cost of a member's step, to start the slow work first."""
    kind, _ = split_spec(member)
    costs = {"behavior": 2.0, "behavior-paper": 2.0, "random": 0.7, "velocity-sync": 1.0}
    costs["residual"] = costs["residual-roles"] = 2.2
    return costs.get(kind, 1.2)
