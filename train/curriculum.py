"""A curriculum that widens the training ranges as success grows (``curriculum:`` in a config).

The hyperparameter ``curriculum: {max_scale: S, stages: K, success: p, window: W}`` trains in
stages ``k = 0 .. K``: stage ``k`` draws every training episode from the route's scenario
widened by ``1 + (S - 1) k / K`` (:func:`cliffbot_env.randomize.widen`: each range about its
midpoint, the rock, bump and break counts upwards). Training starts on the scenario as it is;
after a rollout, once ``W`` training episodes have ended under the current stage and at least
a share ``p`` of the last ``W`` succeeded, the next stage begins (one stage a rollout, never
back), in the spirit of automatic domain randomisation (OpenAI et al., 2019: widen a range when
the policy does well at it). An episode counts for a stage only if it started under it: a team
copy's first episode to end after a change is skipped; so is an episode that failure replay
drew from the levels that failed (train/replay.py), which is no sample of the stage.

Only the training copies widen: the in-training evaluation, and so the selection of ``best/``,
stays on the scenario's own validation episodes. The stage changes are written to
``curriculum.jsonl`` in the run folder and the current scale is logged as ``curriculum/scale``;
checkpoints keep the stage, so a resumed run goes on where it was.
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cliffbot_env.randomize import widen
from cliffbot_env.scenario import Scenario

DEFAULTS = {"max_scale": 2.0, "stages": 4, "success": 0.8, "window": 64}


@dataclass
class Curriculum:
    """The stage of a run and the outcomes that decide when it widens."""

    max_scale: float
    stages: int
    success: float
    window: int
    n_teams: int
    stage: int = 0
    outcomes: list[bool] = field(default_factory=list)  # episodes ended under this stage
    fresh: list[bool] = field(default_factory=list)  # team copy i's episode began under it

    def __post_init__(self) -> None:
        if not self.fresh:
            self.fresh = [True] * self.n_teams

    @classmethod
    def of(cls, options: dict[str, Any] | None, n_teams: int) -> Curriculum | None:
        """The curriculum of a config's ``curriculum`` value (``None``: none)."""
        if options is None:
            return None
        return cls(**{**DEFAULTS, **options}, n_teams=n_teams)

    @property
    def scale(self) -> float:
        """How much wider than the scenario's the ranges of this stage are."""
        return 1.0 + (self.max_scale - 1.0) * self.stage / self.stages

    def scenario(self, base: Scenario) -> Scenario:
        """``base`` as this stage draws it."""
        return widen(base, self.scale)

    def record(
        self,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
        rows: int = 1,
        replayed: list[bool] | None = None,
    ) -> None:
        """Note the team episodes that ended in one VecEnv step (``rows`` agent rows a team:
        team ``i`` is rows ``i * rows ..``; its ending row 0 carries its outcome). An episode
        that ``replayed[i]`` marks (failure replay's pick of a failed level, train/replay.py)
        does not count: the window measures the stage's own draws."""
        for team in np.flatnonzero(np.asarray(dones)[::rows]):
            if self.fresh[team] and not (replayed and replayed[team]):
                self.outcomes.append(bool(infos[team * rows].get("is_success", False)))
            self.fresh[team] = True

    def advance(self) -> float | None:
        """Move to the next stage if this one is mastered; returns the share of the window
        that succeeded when it does, else ``None``."""
        if self.stage >= self.stages or len(self.outcomes) < self.window:
            return None
        rate = sum(self.outcomes[-self.window :]) / self.window
        if rate < self.success:
            return None
        self.stage += 1
        self.outcomes = []
        self.fresh = [False] * self.n_teams
        return rate

    def state(self) -> dict[str, Any]:
        """What a checkpoint keeps."""
        return {"stage": self.stage, "outcomes": self.outcomes, "fresh": self.fresh}

    def restore(self, state: dict[str, Any]) -> None:
        """Go back to :meth:`state`'s stage and outcomes."""
        self.stage = int(state["stage"])
        self.outcomes = [bool(x) for x in state["outcomes"]]
        self.fresh = [bool(x) for x in state["fresh"]]


class CurriculumRun:
    """A run's curriculum wired to its team copies: widens them, logs the stages, and keeps
    the state a checkpoint (or an interrupted rollout) needs.

    Args:
        curriculum: the schedule.
        team_venv: the team-level VecEnv (``set_scenario`` of each copy, see
            :class:`train.adapter.RngAccess`).
        base: the scenario the copies draw from at stage 0.
        rows: agent rows per team step (the rows VecEnv's ``dones``/``infos``).
        run_dir: where ``curriculum.jsonl`` goes.
    """

    def __init__(
        self, curriculum: Curriculum, team_venv: Any, base: Scenario, rows: int, run_dir: Path
    ) -> None:
        self.curriculum, self.team_venv, self.base = curriculum, team_venv, base
        self.rows, self.path = rows, run_dir / "curriculum.jsonl"
        self._start: dict[str, Any] = curriculum.state()

    @property
    def scale(self) -> float:
        """The current stage's widening."""
        return self.curriculum.scale

    def state(self) -> dict[str, Any]:
        """What a checkpoint keeps."""
        return self.curriculum.state()

    def apply(self) -> None:
        """Every team copy draws its next episodes from the current stage."""
        self.team_venv.env_method("set_scenario", self.curriculum.scenario(self.base))

    def on_step(
        self, dones: np.ndarray, infos: list[dict[str, Any]], replayed: list[bool] | None = None
    ) -> None:
        """Note the team episodes one VecEnv step ended (those ``replayed`` marks left out)."""
        self.curriculum.record(dones, infos, self.rows, replayed)

    def on_rollout_start(self) -> None:
        """Remember the state a rewound rollout goes back to."""
        self._start = copy.deepcopy(self.curriculum.state())

    def rewind(self) -> None:
        """Back to the interrupted rollout's start (its episodes are trained again)."""
        self.curriculum.restore(self._start)

    def on_rollout_end(self, team_steps: int) -> str | None:
        """Widen if the stage is mastered; returns a line for the user when it does."""
        rate = self.curriculum.advance()
        if rate is None:
            return None
        self.apply()
        c = self.curriculum
        row = {"team_steps": team_steps, "stage": c.stage, "scale": c.scale, "success": rate}
        with self.path.open("a") as f:
            f.write(json.dumps(row) + "\n")
        return (
            f"curriculum: {100 * rate:.0f}% of the last {c.window} episodes succeeded; stage "
            f"{c.stage}/{c.stages}, ranges x{c.scale:g}, from {team_steps:,} team steps"
        )

    def restore(self, state: dict[str, Any], team_steps: int) -> None:
        """Resume at a checkpoint's stage (``state``, at ``team_steps``): widen the copies and
        drop the stage changes logged after it."""
        self.curriculum.restore(state)
        self._start = copy.deepcopy(self.curriculum.state())
        if self.path.exists():
            rows = [json.loads(x) for x in self.path.read_text().splitlines() if x.strip()]
            kept = [r for r in rows if r["team_steps"] <= team_steps]
            self.path.write_text("".join(json.dumps(r) + "\n" for r in kept))
        self.apply()
