"""PPO training for the cliff-descent team: ``cliffbot train`` (``python -m train``).

* :mod:`train.cli`: the command line (flags, config resolution, "did you mean").
* :mod:`train.config`: hyperparameter files ``train/configs/<route>.yaml`` and validation.
* :mod:`train.run`: one run, top to bottom (build, learn, evaluate, checkpoint, resume, Ctrl-C).
* :mod:`train.hyperparams`: a resolved config as SB3's ``PPO`` / ``VecNormalize`` arguments.
* :mod:`train.checkpoints`: checkpoint folders, RNG states, atomic saves.
* :mod:`train.provenance`: ``config.yaml``, ``command.txt``, ``versions.json``; ``--export``.
* :mod:`train.adapter`: PettingZoo ``ParallelEnv`` -> SB3 ``VecEnv`` (one row per robot).
* :mod:`train.policies`: the multi-agent policy (shared, MAPPO critic, per-role) and TeamPPO.
* :mod:`train.evaluate`: team-level evaluation over fixed seeds.
* :mod:`train.stats`: the statistics of evaluation episodes (training and the benchmark).
* :mod:`train.load`: :func:`load_policy` for trained runs and the pretrained policies.

Pretrained policies live in ``train/pretrained/`` (see its README)::

    from train import load_policy
    policy = load_policy("train/pretrained/ppo_train")
    action, _ = policy.predict(obs)          # CliffDescent-v0 observation -> joint action
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from train.load import LearnedPolicy

__all__ = ["PRETRAINED", "load_policy"]

PRETRAINED = Path(__file__).resolve().parent / "pretrained"


def load_policy(
    path: str | Path, device: str = "cpu", trust_pickle: bool | None = None
) -> LearnedPolicy:
    """A :class:`train.load.LearnedPolicy` from a policy folder, a run folder or a model zip
    (SB3's pickle formats only with ``trust_pickle``)."""
    from train.load import load_policy as _load

    return _load(path, device=device, trust_pickle=trust_pickle)
