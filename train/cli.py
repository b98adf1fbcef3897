"""``cliffbot train`` (also ``python -m train``): PPO on the cliff-descent team from the shell.

Examples::

    cliffbot train                                   # central PPO on CliffDescent-v0
    cliffbot train --algo mappo -n 500000 -P         # MAPPO, 500k team steps, progress bar
    cliffbot train --algo ppo-shared --scenario lab_triangle_60 --hparams n_steps=256 ent_coef=0.01
    cliffbot train --env CliffDescentMars-v0 --env-kwargs rappeller.mass=20
    cliffbot train --resume runs/ppo/CliffDescent-v0_s0_1 -n 2000000

Routes (``--algo``): ``ppo`` (one policy commands the whole team through the Gymnasium env),
``ppo-shared`` (one policy shared by the three robots, PettingZoo env through our adapter),
``mappo`` (shared decentralised actor, centralised critic on ``state()``), ``ppo-roles`` (one
policy per robot type), ``residual`` (a correction to the behavior controller's team action)
and ``residual-roles`` (per robot type, a correction to each robot's own controller's part:
:mod:`train.residual`). Budgets (``-n``, ``--eval-freq``, ``--save-freq``) are in team steps.
The run folder's layout is described in :mod:`train.run`.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from pathlib import Path
from typing import Any, NoReturn

from train.config import (
    HYPERPARAMS,
    MULTI_AGENT,
    ROUTES,
    ConfigError,
    check_hyperparams,
    deep_merge,
    load_route_config,
    parse_pairs,
    route_file,
    suggest,
)

PROG = "cliffbot train"
DEFAULTS: dict[str, Any] = {
    "algo": "ppo",
    "env": "CliffDescent-v0",
    "seed": 0,
    "vec_env": "dummy",
    "eval_freq": 25_000,
    "eval_episodes": 20,
    "eval_seed": 10_000,
    "save_freq": 100_000,
    "device": "cpu",
    "threads": 1,
    "verbose": 1,
}
#: flags that may be given with --resume (the rest comes from the run's config.yaml)
#: keys a run's config.yaml must hold to be resumed
REQUIRED = (
    "algo", "env", "seed", "timesteps", "n_envs", "vec_env", "eval_freq", "eval_episodes",
    "eval_seed", "save_freq", "device", "threads", "hyperparams", "batch_size",
)  # fmt: skip
RESUME_FLAGS = (
    "timesteps", "device", "threads", "verbose", "progress", "tensorboard", "export",
    "trust_pickle",
)  # fmt: skip


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors suggest the closest flag or choice."""

    def error(self, message: str) -> NoReturn:
        """Print the usage and ``message`` with a suggestion, exit with status 2."""
        flags = [s for a in self._actions for s in a.option_strings if s.startswith("--")]
        m = re.match(r"unrecognized arguments: (.*)", message)
        if m:
            hints = []
            for token in m.group(1).split():
                if token.startswith("-"):
                    hint = suggest(token.split("=")[0], flags)
                    if hint:
                        hints.append(f"{token}{hint}")
            if hints:
                message += "; " + "; ".join(hints)
        m = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
        if m:
            choices = [c.strip(" '\"") for c in m.group(2).split(",")]
            message += suggest(m.group(1), choices)
        super().error(message)


def _count(text: str, minimum: int = 0) -> int:
    """A whole number >= ``minimum``; accepts 1e6, 1_000_000 and 1,000,000."""
    t = text.replace("_", "").replace(",", "")
    try:
        value = float(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not math.isfinite(value) or value < minimum or value != int(value):
        raise argparse.ArgumentTypeError(f"expected a whole number >= {minimum}, got {text!r}")
    return int(value)


def _positive(text: str) -> int:
    return _count(text, minimum=1)


def build_parser() -> Parser:
    """The argument parser of ``cliffbot train``."""
    p = Parser(
        prog=PROG,
        allow_abbrev=False,
        description="Train PPO policies for the cliff-descent team (stable-baselines3). "
        "Budgets and frequencies are in team steps: one 0.1 s control cycle of all robots.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Hyperparameters: train/configs/<algo>.yaml ('default' section, per-scenario "
        "sections). Keys: " + ", ".join(HYPERPARAMS),
    )
    p.add_argument("--algo", choices=ROUTES, help="training route (default ppo)")
    p.add_argument("--env", help="env id, e.g. CliffDescent-v0 (default) or CliffDescentHard-v0")
    p.add_argument("--scenario", help="scenario preset name or YAML file (default: the env's)")
    p.add_argument(
        "-n",
        "--timesteps",
        type=_positive,
        help="budget in team steps (default: n_timesteps of train/configs/<algo>.yaml)",
    )
    p.add_argument("--seed", type=_count, help="random seed (default 0)")
    p.add_argument("--n-envs", type=_positive, help="parallel team copies (default: config)")
    p.add_argument(
        "--vec-env", choices=("dummy", "subproc", "batched"), help="VecEnv type (default dummy)"
    )
    p.add_argument(
        "--eval-freq",
        type=_count,
        help="evaluate every N team steps (0: only at the end; default 25000)",
    )
    p.add_argument("--eval-episodes", type=_count, help="episodes per evaluation (default 20)")
    p.add_argument(
        "--eval-seed", type=_count, help="seed of the first evaluation episode (default 10000)"
    )
    p.add_argument(
        "--save-freq",
        type=_count,
        help="checkpoint every N team steps (0: only at the end; default 100000)",
    )
    p.add_argument(
        "--hparams", nargs="+", metavar="K=V", default=[], help="hyperparameter overrides"
    )
    p.add_argument(
        "--env-kwargs",
        nargs="+",
        metavar="K=V",
        default=[],
        help="env keyword arguments; dots nest (rappeller.mass=20)",
    )
    p.add_argument(
        "--config", metavar="FILE", help="hyperparameter YAML replacing train/configs/<algo>.yaml"
    )
    p.add_argument(
        "--tensorboard", metavar="DIR", help="TensorBoard folder (default RUN_DIR/tensorboard)"
    )
    p.add_argument("-P", "--progress", action="store_true", help="show a progress bar")
    p.add_argument(
        "--export",
        metavar="DIR",
        help="after training, copy the final policy with its stats, config and curve to DIR "
        "(how train/pretrained/* are made)",
    )
    p.add_argument(
        "--trust-pickle",
        action="store_true",
        help="--resume: allow a run saved in SB3's pickle formats (model.zip, vecnormalize.pkl), "
        "which can run code when loaded",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--out", metavar="RUN_DIR", help="run folder (default runs/<algo>/<env>_s<seed>_<k>)"
    )
    where.add_argument(
        "--resume", metavar="RUN_DIR", help="continue a run from its last checkpoint"
    )
    p.add_argument("--device", help="torch device (default cpu: MLP PPO is faster there)")
    p.add_argument("--threads", type=_positive, help="torch CPU threads (default 1)")
    p.add_argument(
        "-v",
        "--verbose",
        type=int,
        choices=(0, 1, 2),
        help="0 quiet, 1 evaluations (default), 2 SB3 tables too",
    )
    return p


# ----------------------------------------------------------------------------- resolution
def _check_device(device: str) -> str:
    import torch as th

    try:
        dev = th.device(device)
    except (RuntimeError, ValueError):
        raise ConfigError(
            f"--device: {device!r} is not a torch device (cpu, cuda, cuda:0, auto)"
        ) from None
    if dev.type == "cuda" and not th.cuda.is_available():
        raise ConfigError(f"--device {device}: no CUDA device is available here")
    return device


def resolve(args: argparse.Namespace) -> dict[str, Any]:
    """The resolved config of a new run from the parsed flags (validated)."""
    import cliffbot_env
    from cliffbot_env.families import names as family_names
    from cliffbot_env.presets import PRESETS
    from cliffbot_env.scenario import make_scenario
    from train.envs import ENV_IDS, check_env_id, check_spec, layout_of
    from train.hyperparams import spec_of

    a = {k: (v if v is not None else DEFAULTS.get(k)) for k, v in vars(args).items()}
    route = a["algo"]
    env_id = check_env_id(a["env"])
    scenario = a["scenario"]
    named = [*PRESETS, *family_names()]
    if scenario is not None:
        make_scenario(scenario)  # ScenarioError with "did you mean" for a bad preset / file
        if scenario not in named:
            scenario = str(Path(scenario).resolve())
    scenario_name = scenario if scenario in named else cliffbot_env.VARIANTS[env_id][0]
    if a["config"] is not None and not Path(a["config"]).is_file():
        raise ConfigError(f"--config: file {a['config']!r} does not exist")
    hp, sections = load_route_config(
        route, a["config"], [env_id, scenario_name], [*ENV_IDS, *named]
    )
    hp.update(check_hyperparams(parse_pairs(a["hparams"], "--hparams"), route, "--hparams"))
    env_kwargs = deep_merge(
        hp.pop("env_kwargs", {}), parse_pairs(a["env_kwargs"], "--env-kwargs", nested=True)
    )
    timesteps = a["timesteps"] or hp.pop("n_timesteps", 1_000_000)
    hp.pop("n_timesteps", None)
    n_envs = a["n_envs"] or hp.pop("n_envs", 1)
    hp.pop("n_envs", None)
    if route in MULTI_AGENT:
        hp.setdefault("indicator", "type")
        hp.setdefault("value_norm", route == "mappo")
    hp.setdefault("n_steps", 2048)
    cfg: dict[str, Any] = {
        "algo": route,
        "env": env_id,
        "scenario": scenario,
        "env_kwargs": env_kwargs,
        "seed": a["seed"],
        "timesteps": timesteps,
        "n_envs": n_envs,
        "vec_env": a["vec_env"],
        "eval_freq": a["eval_freq"],
        "eval_episodes": a["eval_episodes"],
        "eval_seed": a["eval_seed"],
        "save_freq": a["save_freq"],
        "device": _check_device(a["device"]),
        "threads": a["threads"],
        "config_file": str(Path(a["config"]).resolve()) if a["config"] else str(route_file(route)),
        "config_sections": sections,
        "hyperparams": hp,
    }
    if hp.get("curriculum") and a["vec_env"] == "batched":
        raise ConfigError(
            "curriculum: widens the copies of --vec-env dummy or subproc, not batched"
        )
    if hp.get("replay") and a["vec_env"] == "batched":
        raise ConfigError("replay: seeds the copies of --vec-env dummy or subproc, not batched")
    spec = spec_of(cfg)
    try:
        check_spec(spec)
    except TypeError as e:  # an unknown keyword argument of the env constructor
        raise ConfigError(f"--env-kwargs: {e}") from None
    rows = spec.rows_per_team
    rollout = hp["n_steps"] * n_envs * rows
    if hp.get("n_minibatches"):
        batch = max(2, rollout // hp["n_minibatches"])
    else:
        batch = hp.get("batch_size") or 64
    cfg["batch_size"] = min(batch, rollout)
    cfg["rows_per_team_step"] = rows
    if route in MULTI_AGENT:
        layout = layout_of(spec)
        cfg["layout"] = {**layout.to_dict(), **layout.policy_kwargs()}
    return cfg


def _default_out(cfg: dict[str, Any]) -> Path:
    name = cfg["env"]
    if cfg.get("scenario"):
        name += "_" + Path(cfg["scenario"]).stem
    base = Path("runs") / cfg["algo"]
    k = 1
    while (base / f"{name}_s{cfg['seed']}_{k}").exists():
        k += 1
    return base / f"{name}_s{cfg['seed']}_{k}"


def _resume_config(args: argparse.Namespace) -> tuple[dict[str, Any], Path, Any]:
    """The run's config, folder and newest loadable checkpoint; reads, never writes."""
    from train.checkpoints import load_latest
    from train.load import CONFIG, load_config

    run_dir = Path(args.resume)
    if run_dir.is_file():
        raise ConfigError(f"--resume: {str(run_dir)!r} is a file; give the run folder")
    if not run_dir.is_dir():
        raise ConfigError(f"--resume: run folder {str(run_dir)!r} does not exist")
    changed = [
        k for k, v in vars(args).items()
        if k not in RESUME_FLAGS and k != "resume" and v not in (None, [], False)
    ]  # fmt: skip
    if changed:
        flags = ", ".join("--" + k.replace("_", "-") for k in changed)
        raise ConfigError(
            f"--resume continues the run with its own config.yaml; {flags} cannot change "
            "(only -n/--timesteps, --device, --threads, -P, -v, --tensorboard, --export, "
            "--trust-pickle); start a new run with --out to change them"
        )
    cfg = load_config(run_dir / CONFIG)
    missing = [k for k in REQUIRED if k not in cfg]
    if missing:
        raise ConfigError(
            f"run config {str(run_dir / CONFIG)!r} lacks {', '.join(missing)}: not written by "
            "cliffbot train, or edited"
        )
    loaded = load_latest(run_dir, args.trust_pickle, warn=lambda m: print(m, file=sys.stderr))
    state = loaded[2]
    try:
        done = int(state["team_steps"])
    except (KeyError, TypeError, ValueError) as e:
        raise ConfigError(f"checkpoint {str(loaded[0])!r}: state.json is broken: {e}") from None
    if args.timesteps:
        cfg["timesteps"] = args.timesteps
    if done >= cfg["timesteps"]:
        raise ConfigError(
            f"run {str(run_dir)!r} is complete at {done:,} team steps (budget "
            f"{cfg['timesteps']:,}); give -n N with N > {done} to train on"
        )
    if args.device:
        cfg["device"] = _check_device(args.device)
    if args.threads:
        cfg["threads"] = args.threads
    return cfg, run_dir, loaded


def _check_tensorboard(path: str | None) -> None:
    if path and Path(path).exists() and not Path(path).is_dir():
        raise ConfigError(f"--tensorboard: {path!r} is a file, not a folder")


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``cliffbot train``; returns the exit status."""
    from cliffbot_env.scenario import ScenarioError
    from train.lifetime import exit_with_parent, interrupt_once

    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    exit_with_parent()  # a run started by ``cliffbot sweep`` ends when the sweep ends
    try:
        from train.folder_lock import folder_lock, holds_files
        from train.modelfiles import TRUST_ENV
        from train.provenance import check_export_dir, command_line, write_run_files
        from train.run import Trainer

        if args.trust_pickle:
            os.environ[TRUST_ENV] = "1"
        _check_tensorboard(args.tensorboard)
        loaded = None
        if args.resume:
            cfg, run_dir, loaded = _resume_config(args)
        else:
            cfg = resolve(args)
            run_dir = Path(args.out) if args.out else _default_out(cfg)
            if holds_files(run_dir):
                raise ConfigError(
                    f"--out: {str(run_dir)!r} already holds files; continue it with --resume "
                    "or choose another folder"
                )
        if args.export:
            check_export_dir(Path(args.export))
        with folder_lock(run_dir, "--resume" if args.resume else "--out"):
            write_run_files(run_dir, cfg, command_line(argv), resume=bool(args.resume))
            trainer = Trainer(
                cfg,
                run_dir,
                resume=bool(args.resume),
                progress=args.progress,
                verbose=DEFAULTS["verbose"] if args.verbose is None else args.verbose,
                tensorboard=args.tensorboard,
                checkpoint=loaded,
            )
            with interrupt_once():  # SIGTERM as Ctrl-C: a checkpoint, then exit
                trainer.run()
        if args.export:
            from train.provenance import export_policy

            folder = export_policy(run_dir, Path(args.export))
            print(f"exported the final policy to {folder}")
    except (ConfigError, ScenarioError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
