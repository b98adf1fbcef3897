"""One training run: its folder, PPO, evaluation, checkpoints, resume and Ctrl-C.

Run folder::

    RUN/
      config.yaml            resolved config (every hyperparameter, env, seed, budgets)
      command.txt            the exact command line(s), the first one and each resume
      versions.json          python, package versions, git commit (and whether dirty)
      evaluations.jsonl      one line per evaluation: team steps, wall/training time,
                             success rate (+ Wilson 95%), return, final error, per episode
      controller.json        the behavior controller on the same seeds (every run that evaluates)
      summary.json           throughput (team steps/s), env-time fraction, final and best eval
      learning_curve.png     success and return against team steps and wall time (redrawn
                             at checkpoints a minute apart or more, and at the end)
      progress*.csv          SB3's training log (one file per session)
      tensorboard/           TensorBoard events (or under --tensorboard DIR/<run name>)
      final/  best/          model.pt, model.json, vecnormalize.npz, checksums.json
                             (+ eval.json for best): train.modelfiles, no pickles
      checkpoints/step_<team steps>/
                             the same files and state.json (step counter, RNG states of
                             python/numpy/torch and of every env, timers, bookkeeping)

Budgets, frequencies and the step counter are in **team steps** (one 0.1 s control cycle of
the whole team). For the multi-agent routes SB3 counts agent rows (3 per team step): its
``num_timesteps`` is 3x ours, and its logs say so under ``time/total_timesteps``; we log
``team/steps`` beside it.

Evaluations and checkpoints happen at rollout boundaries (after an update): the first boundary
at or after each multiple of ``eval_freq`` / ``save_freq``, plus one at the start (evaluation)
and one at the end (both). Each evaluation is written to ``progress.csv`` and TensorBoard at its
own step (its own row, flushed then, as SB3's ``EvalCallback`` does); ``team/steps`` is logged
with SB3's row at the end of each rollout. ``train_time_s`` is one clock (evaluations,
checkpoints, ``summary.json``, the console): it starts at the first rollout and leaves out
evaluation and saving. A budget that is not a whole number of rollouts is rounded up (the
console says so). ``--resume`` loads the newest checkpoint that loads and passes its
checksums (each newer one skipped is named in a warning): weights, optimizer,
VecNormalize statistics, step counter, timers and RNG states (python, numpy, torch and each
env's generator, so the scenario stream continues instead of replaying the first seeds). The
episodes that were in progress at the checkpoint restart (the simulator state is not saved):
a resumed run is reproducible (the same checkpoint always continues the same way) but not
bit-identical to an uninterrupted one. Ctrl-C saves a checkpoint first; a rollout in progress
is discarded, its steps are not counted, and the checkpoint holds the state at that rollout's
start (normalisation statistics and RNG states as they were then), the same files a periodic
checkpoint at that step holds.
"""

from __future__ import annotations

import contextlib
import copy
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger, make_output_format
from stable_baselines3.common.vec_env import VecNormalize

from train import evaluate as ev
from train.adapter import RowNormalize
from train.checkpoints import rng_state, save_folder, set_rng_state
from train.config import RESIDUAL, ConfigError
from train.curriculum import Curriculum, CurriculumRun
from train.envs import TimedVecEnv, base_scenario, make_learner, make_single, make_vec_env
from train.hyperparams import normalize_arguments, ppo_arguments, spec_of
from train.modelfiles import Bundle, apply_to_model, build_stats, bundle_of
from train.policies import TeamPolicy, TeamPPO
from train.replay import Replay, ReplayRun
from train.residual import zero_output

REDRAW_S = 60.0  # least seconds between two drawings of the learning curve at checkpoints


def _fmt_time(seconds: float) -> str:
    s = int(seconds)
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


# ----------------------------------------------------------------------------- the run
class Trainer:
    """Build (or resume) a run from a resolved config and train it to its budget."""

    def __init__(
        self,
        cfg: dict[str, Any],
        run_dir: Path,
        resume: bool = False,
        progress: bool = False,
        verbose: int = 1,
        tensorboard: str | None = None,
        checkpoint: tuple[Path, Bundle, dict[str, Any]] | None = None,
    ) -> None:
        """``checkpoint`` (``resume``): :func:`train.checkpoints.load_latest`'s result."""
        if resume and checkpoint is None:
            raise ValueError("resume needs the loaded checkpoint (train.checkpoints.load_latest)")
        self.checkpoint_loaded = checkpoint
        self.cfg, self.run_dir, self.resume = cfg, Path(run_dir), resume
        self.progress, self.verbose, self.tensorboard = progress, verbose, tensorboard
        self.spec = spec_of(cfg)
        self.rows = self.spec.rows_per_team
        self.n_teams = cfg["n_envs"]
        self.rollout_team_steps = cfg["hyperparams"].get("n_steps", 2048) * self.n_teams
        self.evals: list[dict[str, Any]] = []
        self.best: dict[str, Any] | None = None
        self.controller: dict[str, Any] | None = None
        self.train_time_prev = 0.0
        self.eval_time = 0.0
        self.save_time = 0.0
        self._plotted = -math.inf  # perf_counter of the last drawing of the learning curve
        self.env_time_prev = 0.0
        self.wall_prev = 0.0
        self.next_eval = 0
        self.next_save = cfg["save_freq"] or 0
        self.env_rng: list[Any] = []
        self._rollout_start_state: tuple[Any, Any, Any] | None = None
        self.session_start_steps = 0
        self._bar: Any = None
        self._clock: float | None = None  # the training clock's start, this session
        self._stopped: float | None = None  # training time when learning ended
        self._paused0 = self._env0 = 0.0
        self.curriculum: CurriculumRun | None = None
        self.replay: ReplayRun | None = None

    # ------------------------------------------------------------------ output
    def say(self, text: str) -> None:
        """A line for the user (through the progress bar when there is one)."""
        if self.verbose < 1:
            return
        if self._bar is not None:
            self._bar.write(text)
        else:
            print(text, flush=True)

    @property
    def team_steps(self) -> int:
        """Team steps so far (SB3's ``num_timesteps`` over the rows per team step)."""
        return self.model.num_timesteps // self.rows

    def train_time(self) -> float:
        """Training wall time so far (all sessions), evaluation and saving excluded.

        One clock for evaluations, checkpoints, ``summary.json`` and the console: it starts at
        the first rollout of a session (building the model and SB3's set-up are not training)
        and stops when learning ends, so the final evaluation and the summary agree.
        """
        if self._stopped is not None:
            return self._stopped
        if self._clock is None:
            return self.train_time_prev
        now = time.perf_counter() - self._clock
        return self.train_time_prev + now - (self.eval_time + self.save_time - self._paused0)

    def _log_now(self, values: dict[str, Any]) -> None:
        """Write ``values`` to progress.csv and TensorBoard at the current step, now.

        SB3's pending values (the last update's ``train/*``) stay pending for its own dump, so
        its rows are unchanged and an evaluation gets its own row at its own step.
        """
        logger = self.model.logger
        pending = (
            dict(logger.name_to_value),
            dict(logger.name_to_count),
            dict(logger.name_to_excluded),
        )
        logger.name_to_value.clear()
        logger.name_to_count.clear()
        logger.name_to_excluded.clear()
        for key, value in values.items():
            logger.record(key, value)
        logger.record("time/total_timesteps", self.model.num_timesteps)
        logger.dump(step=self.model.num_timesteps)
        logger.name_to_value.update(pending[0])
        logger.name_to_count.update(pending[1])
        logger.name_to_excluded.update(pending[2])

    def env_fraction(self) -> float:
        """Fraction of the training wall time spent inside the environments (0 before any
        training: the first evaluation comes before the clock starts)."""
        env = self.env_time_prev
        if self._clock is not None:  # this session's env time since its clock started
            env += self.timed.env_time - self._env0
        train = self.train_time()
        return env / train if train > 0.0 else 0.0

    # ------------------------------------------------------------------ setup
    def _make_logger(self) -> Logger:
        formats = []
        suffix = "" if not self.resume else f".resume-{self.team_steps}"
        formats.append(make_output_format("csv", str(self.run_dir), suffix))
        tb_dir = self.run_dir / "tensorboard"
        if self.tensorboard:
            tb_dir = Path(self.tensorboard) / self.run_dir.name
        try:
            formats.append(make_output_format("tensorboard", str(tb_dir)))
        except (AssertionError, ImportError):
            self.say("note: tensorboard is not installed (pip install tensorboard): no TB logs")
        if self.verbose >= 2:
            formats.append(make_output_format("stdout", str(self.run_dir)))
        return Logger(folder=str(self.run_dir), output_formats=formats)

    def _build(self) -> None:
        cfg = self.cfg
        th.set_num_threads(cfg["threads"])
        base = make_vec_env(self.spec, self.n_teams, cfg["vec_env"])
        self.team_venv = base.venv if self.spec.multi_agent else base
        schedule = Curriculum.of(cfg["hyperparams"].get("curriculum"), self.n_teams)
        if schedule is not None:
            self.curriculum = CurriculumRun(
                schedule, self.team_venv, base_scenario(self.spec), self.rows, self.run_dir
            )
        replay = Replay.of(cfg["hyperparams"].get("replay"), self.n_teams, cfg["seed"])
        if replay is not None:  # (the command line refuses it with --vec-env batched)
            self.replay = ReplayRun(replay, self.team_venv)
            self.replay.send()
        self.timed = TimedVecEnv(base)
        norm = normalize_arguments(cfg)
        if self.resume:
            assert self.checkpoint_loaded is not None
            self.ckpt, bundle, _ = self.checkpoint_loaded
            layout = base.layout if self.spec.multi_agent else None
            if bundle.stats is None:
                raise ValueError(f"checkpoint {str(self.ckpt)!r} has no normalisation file")
            stats = build_stats(bundle.stats, layout)
            stats.set_venv(self.timed)
            stats.training = True
            self.venv = stats
        elif self.spec.multi_agent:
            self.venv = RowNormalize(self.timed, base.layout, **norm)
        else:
            self.venv = VecNormalize(self.timed, **norm)
        kwargs, policy_kwargs = ppo_arguments(cfg)
        cls, policy = (TeamPPO, TeamPolicy) if self.spec.multi_agent else (PPO, "MlpPolicy")
        self.model = cls(
            policy,
            self.venv,
            seed=cfg["seed"],
            device=cfg["device"],
            policy_kwargs=policy_kwargs,
            verbose=0,
            **kwargs,
        )
        if self.resume:
            apply_to_model(self.model, bundle)
            self._restore(self.checkpoint_loaded[2])
        elif cfg["algo"] in RESIDUAL:
            zero_output(self.model)  # the untrained policy is the controller
        self.model.set_logger(self._make_logger())

    def _restore(self, state: dict[str, Any]) -> None:
        self.model.num_timesteps = state["num_timesteps"]
        if self.curriculum is not None and "curriculum" in state:
            self.curriculum.restore(state["curriculum"], state["team_steps"])
        if self.replay is not None and "replay" in state:
            self.replay.restore(state["replay"])
        t = state["timers"]
        self.train_time_prev, self.env_time_prev, self.wall_prev = t["train"], t["env"], t["wall"]
        self.next_eval, self.next_save = state["next_eval"], state["next_save"]
        self.best = state.get("best")
        # Re-seed the env copies once, derived from the seed and the step, (so generators
        # that only reseed on a seeded reset, such as the radio's, are deterministic), then
        # put the env generators back where they were: the scenario stream continues.
        derived = (self.cfg["seed"] * 1_000_003 + state["num_timesteps"]) % (2**31)
        self.team_venv.seed(derived)
        self.team_venv.reset()
        if state.get("env_rng"):
            for i, s in enumerate(state["env_rng"][: self.n_teams]):
                self.team_venv.env_method("set_rng_state", s, indices=[i])
        set_rng_state(state["rng"])
        evals_path = self.run_dir / "evaluations.jsonl"
        if evals_path.exists():
            lines = [json.loads(x) for x in evals_path.read_text().splitlines() if x.strip()]
            self.evals = [e for e in lines if e["team_steps"] <= state["team_steps"]]
            self._write_evals()
        if (self.run_dir / "controller.json").exists():
            self.controller = json.loads((self.run_dir / "controller.json").read_text()) or None

    # ------------------------------------------------------------------ evaluation
    def _act(self) -> Any:
        model, venv, rows = self.model, self.venv, self.rows

        def act(obs: np.ndarray) -> np.ndarray:
            flat = obs.reshape(-1, obs.shape[-1]) if rows > 1 else obs
            actions, _ = model.predict(venv.normalize_obs(flat), deterministic=True)
            return actions.reshape(obs.shape[0], rows, -1) if rows > 1 else actions

        return act

    def eval_seeds(self) -> list[int]:
        """The fixed seeds of the evaluation episodes."""
        base = self.cfg["eval_seed"]
        return list(range(base, base + self.cfg["eval_episodes"]))

    def evaluate(self) -> dict[str, Any]:
        """Evaluate the current policy on the fixed seeds; log, keep the best."""
        train_s = self.train_time()  # before the episodes: evaluating is not training
        t = time.perf_counter()
        spec = self.spec
        episodes = ev.run_episodes(lambda: make_learner(spec), self._act(), self.eval_seeds())
        summary = ev.summarize(episodes)
        entry = {
            "team_steps": self.team_steps,
            "sb3_timesteps": self.model.num_timesteps,
            "train_time_s": round(train_s, 3),
            "wall_time_s": round(self.wall_prev + time.perf_counter() - self.t0, 3),
            **summary,
            "per_episode": episodes,
        }
        self.evals.append(entry)
        self._write_evals()
        keys = ("success_rate", "return_mean", "final_error_m_mean")
        self._log_now({**{f"eval/{k}": summary[k] for k in keys}, "team/steps": self.team_steps})
        improved = self.best is None or (summary["success_rate"], summary["return_mean"]) > (
            self.best["success_rate"],
            self.best["return_mean"],
        )
        if improved:
            self.best = {k: entry[k] for k in ("team_steps", "success_rate", "return_mean")}
            self._save_policy(self.run_dir / "best", extra={"eval": entry})
        self.eval_time += time.perf_counter() - t
        lo, hi = summary["success_ci95"]
        self.say(
            f"[{entry['team_steps']:>10,} team steps | {_fmt_time(entry['train_time_s'])} | "
            f"{self.throughput():>6,.0f} team steps/s | env {100 * self.env_fraction():.0f}%] "
            f"eval: success {100 * summary['success_rate']:.0f}% [{100 * lo:.0f}-{100 * hi:.0f}] "
            f"return {summary['return_mean']:.1f} ± {summary['return_std']:.1f}  "
            f"final error {summary['final_error_m_mean']:.2f} m" + (" *best" if improved else "")
        )
        return entry

    def _write_evals(self) -> None:
        with (self.run_dir / "evaluations.jsonl").open("w") as fh:
            for e in self.evals:
                fh.write(json.dumps(e) + "\n")

    def throughput(self) -> float:
        """Team steps per second of training time (:meth:`train_time`), this session."""
        done = self.team_steps - self.session_start_steps
        return done / max(self.train_time() - self.train_time_prev, 1e-9)

    def controller_reference(self) -> None:
        """The behavior controller on the evaluation seeds, once per run."""
        if self.controller is not None or self.cfg["eval_episodes"] == 0:
            return
        t = time.perf_counter()
        spec = self.spec
        self.controller = ev.controller_level(lambda: make_single(spec), self.eval_seeds())
        self.eval_time += time.perf_counter() - t
        (self.run_dir / "controller.json").write_text(json.dumps(self.controller, indent=1))
        self.say(
            f"behavior controller on the same seeds: success "
            f"{100 * self.controller['success_rate']:.0f}%, return "
            f"{self.controller['return_mean']:.1f}"
        )

    # ------------------------------------------------------------------ saving
    def _save_policy(self, folder: Path, extra: dict[str, Any] | None = None) -> None:
        files = {f"{name}.json": json.dumps(data, indent=1) for name, data in (extra or {}).items()}
        save_folder(folder, bundle_of(self.model, self.venv), files)

    def checkpoint(self, reason: str, rng: dict[str, Any] | None = None) -> Path:
        """Save a checkpoint of everything resume needs (the global RNG states ``rng``, or
        the current ones); returns its folder."""
        t = time.perf_counter()
        folder = self.run_dir / "checkpoints" / f"step_{self.team_steps:09d}"
        state = {
            "team_steps": self.team_steps,
            "num_timesteps": self.model.num_timesteps,
            "reason": reason,
            "timers": {
                "train": self.train_time(),
                "env": self.env_time_prev + self.timed.env_time,
                "wall": self.wall_prev + time.perf_counter() - self.t0,
            },
            "next_eval": self.next_eval,
            "next_save": self.next_save,
            "best": self.best,
            "rng": rng or rng_state(),
            "env_rng": self.env_rng,
        }
        if self.curriculum is not None:
            state["curriculum"] = self.curriculum.state()
        if self.replay is not None:
            state["replay"] = self.replay.state()
        save_folder(folder, bundle_of(self.model, self.venv), {"state.json": json.dumps(state)})
        self.save_time += time.perf_counter() - t
        return folder

    def plot(self) -> None:
        """Redraw ``learning_curve.png`` from the evaluations so far."""
        if not self.evals:
            return
        from train.plot import learning_curve

        t = time.perf_counter()
        title = f"{self.cfg['algo']} on {self.cfg['env']}"
        if self.cfg.get("scenario"):
            title += f" ({self.cfg['scenario']})"
        title += f", seed {self.cfg['seed']}"
        learning_curve(self.evals, self.run_dir / "learning_curve.png", title, self.controller)
        self._plotted = time.perf_counter()
        self.save_time += self._plotted - t

    # ------------------------------------------------------------------ rollout hook
    def on_rollout_start(self) -> None:
        """Called after each update: evaluation and checkpoints when due."""
        first = self._clock is None  # the first rollout of this session
        steps = self.team_steps
        self.env_rng = self.team_venv.env_method("get_rng_state")
        eval_freq, save_freq = self.cfg["eval_freq"], self.cfg["save_freq"]
        if self.cfg["eval_episodes"] and eval_freq and steps >= self.next_eval:
            if not self.evals or self.evals[-1]["team_steps"] != steps:
                self.evaluate()
            self.next_eval = (steps // eval_freq + 1) * eval_freq
        if save_freq and steps >= self.next_save and steps > 0:
            self.next_save = (steps // save_freq + 1) * save_freq
            self.checkpoint("periodic")
            if time.perf_counter() - self._plotted >= REDRAW_S:
                self.plot()
        if self.curriculum is not None:
            self.curriculum.on_rollout_start()
        if self.replay is not None:
            self.replay.on_rollout_start()
        self._rollout_start_state = (
            rng_state(),
            copy.deepcopy(getattr(self.venv, "obs_rms", None)),
            copy.deepcopy(getattr(self.venv, "ret_rms", None)),
        )
        if first:  # training starts now, after the session's first evaluation
            self._clock = time.perf_counter()
            self._paused0 = self.eval_time + self.save_time  # before the clock started
            self._env0 = self.timed.env_time  # SB3's first reset is set-up too

    def _rewind_rollout(self) -> dict[str, Any] | None:
        """Put the normalisation statistics back to the interrupted rollout's start; returns
        the global RNG states of then (``None`` outside a rollout)."""
        if self._rollout_start_state is None:
            return None
        rng, obs_rms, ret_rms = self._rollout_start_state
        if self.curriculum is not None:
            self.curriculum.rewind()
        if self.replay is not None:
            self.replay.rewind()
        if obs_rms is not None:
            self.venv.obs_rms, self.venv.ret_rms = obs_rms, ret_rms
        return rng

    def on_rollout_end(self) -> None:
        """Called after each rollout, before SB3 writes its row at this step."""
        logger = self.model.logger
        logger.record("team/steps", self.team_steps)
        logger.record("team/steps_per_s", self.throughput())
        logger.record("team/env_time_fraction", self.env_fraction())
        if self.curriculum is not None:
            line = self.curriculum.on_rollout_end(self.team_steps)
            if line is not None:
                self.say(line)
            logger.record("curriculum/scale", self.curriculum.scale)

    # ------------------------------------------------------------------ main
    def run(self) -> dict[str, Any]:
        """Train to the budget; returns the summary (also written to summary.json)."""
        cfg = self.cfg
        self.t0 = time.perf_counter()
        self._build()
        self.t0 = time.perf_counter()  # building is not training
        self.session_start_steps = self.team_steps
        budget = cfg["timesteps"]
        if self.team_steps >= budget:
            raise ConfigError(
                f"run {str(self.run_dir)!r} is complete at {self.team_steps:,} team steps "
                f"(budget {budget:,}); give -n N with N > {self.team_steps} to train on"
            )
        self._intro()
        self.controller_reference()
        callback = _Callback(self)
        if self.progress:
            from tqdm import tqdm

            self._bar = tqdm(
                total=budget, initial=self.team_steps, unit=" team steps", dynamic_ncols=True
            )
        remaining_rows = (budget - self.team_steps) * self.rows
        try:
            self.model.learn(
                total_timesteps=remaining_rows,
                callback=callback,
                reset_num_timesteps=not self.resume,
                progress_bar=False,
            )
        except KeyboardInterrupt:
            rng = None
            if callback.in_rollout:
                self.model.num_timesteps = callback.rollout_start
                rng = self._rewind_rollout()
            self._stopped = self.train_time()
            if self._bar is not None:
                self._bar.close()
                self._bar = None
            folder = self.checkpoint("interrupted", rng)
            self.plot()
            self.say(
                f"interrupted: checkpoint at {self.team_steps:,} team steps in {folder}; "
                f"continue with: cliffbot train --resume {self.run_dir}"
            )
            self._close()
            raise
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        self._stopped = self.train_time()
        if cfg["eval_episodes"] and (
            not self.evals or self.evals[-1]["team_steps"] != self.team_steps
        ):
            self.evaluate()
        self._save_policy(self.run_dir / "final")
        self.checkpoint("final")
        self.plot()
        summary = self._summary()
        (self.run_dir / "summary.json").write_text(json.dumps(summary, indent=1))
        self.say(
            f"done: {self.team_steps:,} team steps in {_fmt_time(summary['train_time_s'])} of "
            f"training ({summary['team_steps_per_s']:,.0f} team steps/s this session, env time "
            f"{100 * summary['env_time_fraction']:.0f}%); run folder {self.run_dir}"
        )
        self._close()
        return summary

    def _intro(self) -> None:
        cfg = self.cfg
        scen = cfg.get("scenario") or self.spec.scenario_name
        rows = ""
        if self.rows > 1:
            total = cfg["timesteps"] * self.rows
            rows = f"; SB3 counts {self.rows} agent rows per team step: {total:,} rows"
        verb = "resuming" if self.resume else "training"
        self.say(
            f"cliffbot train: {verb} {cfg['algo']} on {cfg['env']} (scenario {scen}), seed "
            f"{cfg['seed']}, {self.n_teams} env(s) ({cfg['vec_env']}), device {cfg['device']}"
        )
        start = f" from {self.team_steps:,}" if self.resume else ""
        self.say(
            f"  budget {cfg['timesteps']:,} team steps{start} (1 team step = one 0.1 s control "
            f"cycle of all three robots{rows}); rollout {self.rollout_team_steps:,} team steps"
        )
        end = self.planned_end()
        if end != cfg["timesteps"]:
            self.say(
                f"  note: the budget is rounded up to {end:,} team steps: SB3 trains whole "
                f"rollouts ({self.rollout_team_steps:,} team steps = n_steps x n_envs)"
            )
        self.say(f"  run folder {self.run_dir}")

    def planned_end(self) -> int:
        """The team steps training will end at: the budget rounded up to whole rollouts."""
        remaining = self.cfg["timesteps"] - self.team_steps
        rollouts = -(-remaining // self.rollout_team_steps)
        return self.team_steps + rollouts * self.rollout_team_steps

    def _summary(self) -> dict[str, Any]:
        final = self.evals[-1] if self.evals else None
        return {
            "algo": self.cfg["algo"],
            "env": self.cfg["env"],
            "team_steps": self.team_steps,
            "sb3_timesteps": self.model.num_timesteps,
            "train_time_s": round(self.train_time(), 3),
            "eval_time_s_session": round(self.eval_time, 2),
            "team_steps_per_s": round(self.throughput(), 1),
            "env_time_fraction": round(self.env_fraction(), 4),
            "final_eval": None
            if final is None
            else {k: v for k, v in final.items() if k != "per_episode"},
            "best": self.best,
            "curriculum_scale": None if self.curriculum is None else self.curriculum.scale,
            "replay": None if self.replay is None else self.replay.summary(),
            "controller": None
            if self.controller is None
            else {k: v for k, v in self.controller.items() if k != "per_episode"},
        }

    def _close(self) -> None:
        with contextlib.suppress(Exception):
            self.model.logger.close()
        with contextlib.suppress(Exception):
            self.venv.close()


class _Callback(BaseCallback):
    """Hooks the trainer into SB3's loop (rollout boundaries, progress, Ctrl-C bookkeeping)."""

    def __init__(self, trainer: Trainer) -> None:
        super().__init__(verbose=0)
        self.trainer = trainer
        self.in_rollout = False
        self.rollout_start = 0

    def _on_rollout_start(self) -> None:
        self.trainer.on_rollout_start()
        self.rollout_start = self.model.num_timesteps
        self.in_rollout = True

    def _on_rollout_end(self) -> None:
        self.in_rollout = False
        self.trainer.on_rollout_end()

    def _on_step(self) -> bool:
        dones, infos, replay = self.locals["dones"], self.locals["infos"], self.trainer.replay
        if self.trainer.curriculum is not None:  # before the replay moves on to new episodes
            replayed = None if replay is None else list(replay.replay.replaying)
            self.trainer.curriculum.on_step(dones, infos, replayed)
        if replay is not None:
            replay.on_step(dones, infos)
        bar = self.trainer._bar
        if bar is not None:
            bar.update(self.trainer.n_teams)
        return True
