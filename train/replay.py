"""Failure replay (``replay:`` in a config): train again on the levels that failed.

A simple form of prioritised level replay (Jiang, Grefenstette & Rocktaschel, 2021), with an
episode's failure as its level's score. Under ``replay: {p: P, size: N, tries: T}`` every
training episode after the first of each team copy resets with a seed that the run picks:

* with probability ``P``, when any is held, one of the held seeds (uniformly): the last ``N``
  seeds whose episode failed;
* otherwise a fresh seed from ``[FRESH, 2**31)``, drawn by the run's own generator (seeded by
  the run's seed), so never a validation seed (10,000 + i) nor a test seed (100,000 + i).

A held seed leaves once an episode on it succeeds, or after ``T`` replays. Seeding an episode
seeds its scenario draw and its sensor noise, so a replayed seed is the same cliff, start,
waypoints and noise; only the policy's actions differ (under a curriculum, a seed replayed
after the ranges widened draws from the wider ranges).

Why: the residual route starts as the controller, which already solves about 90% of the train
family's episodes, so most of a run's episodes teach nothing about the ones it fails (rock
catches above all, docs/failures.md). Only the training copies replay; the in-training
evaluation, and so the selection of ``best/``, stays on the validation seeds. The single-agent
routes on the ``dummy`` and ``subproc`` VecEnvs take it (the seed reaches each copy through
:meth:`train.adapter.RngAccess.set_next_seed`); checkpoints keep the held seeds. Beside a
curriculum, the replayed episodes do not count towards a stage's success window (they are
the failed levels, no sample of the stage): ``Replay.replaying`` marks them.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

import numpy as np

DEFAULTS = {"p": 0.5, "size": 256, "tries": 4}
FRESH = 1_000_000  # fresh seeds start above every validation and test seed


@dataclass
class Replay:
    """The held seeds of a run and the seed of each team copy's episodes."""

    p: float
    size: int
    tries: int
    n_teams: int
    seed: int = 0
    held: dict[int, int] = field(default_factory=dict)  # failed seed -> replays so far
    current: list[int | None] = field(default_factory=list)  # copy i's episode (None: unseen)
    pending: list[int] = field(default_factory=list)  # copy i's next episode
    replaying: list[bool] = field(default_factory=list)  # copy i's episode replays a held seed
    replayed: int = 0  # episodes that replayed a held seed
    episodes: int = 0  # episodes ended (with a known seed)

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng([self.seed, 0x5EED])
        if not self.current:
            self.current = [None] * self.n_teams  # the first episodes: the run's own seeds
        if not self.pending:
            self.pending = [self._pick() for _ in range(self.n_teams)]
        if not self.replaying:
            self.replaying = [False] * self.n_teams

    @classmethod
    def of(cls, options: dict[str, Any] | None, n_teams: int, seed: int) -> Replay | None:
        """The replay of a config's ``replay`` value (``None``: none)."""
        if options is None:
            return None
        return cls(**{**DEFAULTS, **options}, n_teams=n_teams, seed=seed)

    def _pick(self) -> int:
        """The seed of a new episode: a held one with probability ``p``, else a fresh one."""
        if self.held and self._rng.random() < self.p:
            seeds = sorted(self.held)
            return int(seeds[self._rng.integers(len(seeds))])
        return int(self._rng.integers(FRESH, 2**31))

    def record(self, dones: np.ndarray, infos: list[dict[str, Any]]) -> list[tuple[int, int]]:
        """Note the episodes one VecEnv step ended (each copy has reset onto its pending seed);
        returns ``(copy, seed)`` for each copy's next pending seed, to send to it."""
        out = []
        for i in np.flatnonzero(np.asarray(dones)).tolist():
            seed, success = self.current[i], bool(infos[i].get("is_success", False))
            if seed is not None:
                self._score(seed, success)
            self.current[i] = self.pending[i]
            self.replaying[i] = self.current[i] in self.held
            if self.replaying[i]:
                self.held[self.current[i]] += 1
                self.replayed += 1
            self.pending[i] = self._pick()
            out.append((i, self.pending[i]))
        return out

    def _score(self, seed: int, success: bool) -> None:
        self.episodes += 1
        if success or self.held.get(seed, 0) >= self.tries:
            self.held.pop(seed, None)
        elif seed not in self.held:
            self.held[seed] = 0
            while len(self.held) > self.size:  # the oldest failure goes (dicts keep order)
                self.held.pop(next(iter(self.held)))

    def state(self) -> dict[str, Any]:
        """What a checkpoint keeps (JSON)."""
        return {
            "held": [[s, n] for s, n in self.held.items()],
            "current": self.current,
            "pending": self.pending,
            "replaying": self.replaying,
            "replayed": self.replayed,
            "episodes": self.episodes,
            "rng": copy.deepcopy(self._rng.bit_generator.state),
        }

    def restore(self, state: dict[str, Any]) -> None:
        """Go back to :meth:`state`."""
        self.held = {int(s): int(n) for s, n in state["held"]}
        self.current = [None if s is None else int(s) for s in state["current"]]
        self.pending = [int(s) for s in state["pending"]]
        self.replaying = [bool(x) for x in state["replaying"]]
        self.replayed, self.episodes = int(state["replayed"]), int(state["episodes"])
        self._rng.bit_generator.state = state["rng"]


class ReplayRun:
    """A run's replay wired to its team copies: sends each copy the seed of its next episode
    and keeps the state a checkpoint (or an interrupted rollout) needs."""

    def __init__(self, replay: Replay, team_venv: Any) -> None:
        self.replay, self.team_venv = replay, team_venv
        self._start = replay.state()

    def send(self, pairs: list[tuple[int, int]] | None = None) -> None:
        """Copy ``i`` resets onto ``seed`` next, for each ``(i, seed)`` of ``pairs`` (default:
        every copy onto its pending seed)."""
        for i, seed in enumerate(self.replay.pending) if pairs is None else pairs:
            self.team_venv.env_method("set_next_seed", seed, indices=[i])

    def on_step(self, dones: np.ndarray, infos: list[dict[str, Any]]) -> None:
        """Note the episodes one VecEnv step ended; send the copies their next seeds."""
        self.send(self.replay.record(dones, infos))

    def state(self) -> dict[str, Any]:
        """What a checkpoint keeps."""
        return self.replay.state()

    def on_rollout_start(self) -> None:
        """Remember the state a rewound rollout goes back to."""
        self._start = self.replay.state()

    def rewind(self) -> None:
        """Back to the interrupted rollout's start."""
        self.restore(self._start)

    def restore(self, state: dict[str, Any]) -> None:
        """Resume at a checkpoint's held seeds; the copies' episodes of the resumed session
        start from the run's derived seeds (unscored), then the pending ones."""
        self.replay.restore(state)
        self.replay.current = [None] * self.replay.n_teams
        self.replay.replaying = [False] * self.replay.n_teams  # the derived seeds: fresh
        self.send()

    def summary(self) -> dict[str, Any]:
        """Counts for the run's summary."""
        r = self.replay
        return {"episodes": r.episodes, "replayed": r.replayed, "held": len(r.held)}
