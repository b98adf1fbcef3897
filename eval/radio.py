"""Decentralised evaluation over the team radio: ``cliffbot eval --radio COND [COND ...]``.

With ``--radio`` every policy runs through the PettingZoo env
(:class:`cliffbot_env.envs.team.CliffDescentTeamEnv`): each robot acts on its own observation,
its own sensors plus the team state it last received over the radio (delayed, lossy), on the
same paired seeds as the central benchmark. Each condition is one radio for every episode:

=========================  =====================================================================
condition                  radio
=========================  =====================================================================
``clean``                  the paper's link (10 Hz, no latency, no loss)
``latency_s=0.2``          any :class:`cliffbot_env.radio.RadioConfig` fields, comma-separated:
``dropout=0.1``            ``rate_hz``, ``latency_s``, ``dropout`` (the rest at their defaults)
``latency_s=0.2,dropout=0.1``
``scenario``               the scenario's own radio (``Scenario.radio``; drawn per episode in a
                           family such as ``radio_faults``)
=========================  =====================================================================

A scenario evaluated under a condition is labelled ``SCENARIO@CONDITION`` in the rows, so every
table of the report holds it as a scenario of its own (the comparison with the decentralised
controller, ``behavior``, on paired episodes included), and :func:`section` adds a table per
condition and a computed sentence on how each policy degrades against ``clean``.

The decentralised policies: the controller run by each robot
(:class:`baselines.decentralised.DecentralisedController`, ``behavior`` and ``behavior-paper``
with their options), ``random``, and the multi-agent routes (``ppo-shared``, ``mappo``,
``ppo-roles``: each robot's actor on its own observation, :class:`LearnedTeam`;
``residual-roles``: each robot's controller plus its actor's correction,
:class:`ResidualRolesTeam`). The episodes
run through :func:`cliffbot_env.runner.run_episodes` on :class:`FlatTeam`, in the central
form's batches, so on the clean radio every policy meets its central episodes bit for bit. A
central
policy (``ppo``, ``sb3``, ``velocity-sync``) reads the whole team's observation and is refused.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cliffbot_env.layout import AGENT_ACTION_COLS, AGENTS, N_ACTIONS
from cliffbot_env.radio import RadioConfig
from cliffbot_env.runner import BatchPolicy
from cliffbot_env.scenario import Scenario
from eval import report
from eval.policies import CONTROLLERS, PolicyGroup, parse_options, split_spec
from eval.summary import bootstrap_seed, summarize
from train import stats

CLEAN, SCENARIO = "clean", "scenario"
DECENTRALISED = (*CONTROLLERS, "random", "ppo-shared", "mappo", "ppo-roles", "residual-roles")
SEP = "@"  # SCENARIO@CONDITION


@dataclass(frozen=True)
class Condition:
    """One radio condition: its label and its radio (``None``: the scenario's own)."""

    label: str
    radio: RadioConfig | None

    def drops(self, spec: Scenario) -> bool:
        """Whether the radio draws per episode (message loss): every seed is its own episode."""
        if self.radio is not None:
            return self.radio.dropout > 0.0
        r = spec.randomize
        return spec.radio.dropout > 0.0 or (
            r is not None and r.radio_dropout is not None and r.radio_dropout[1] > 0.0
        )


def has_radio_faults(spec: Scenario) -> bool:
    """Whether a scenario's own radio is not the clean link (fixed or drawn per episode)."""
    fixed = RadioConfig(**dataclasses.asdict(spec.radio))
    r = spec.randomize
    drawn = r is not None and any(
        rng is not None and rng[1] > 0.0 for rng in (r.radio_latency_s, r.radio_dropout)
    )
    return not fixed.clean or drawn


def _label(config: RadioConfig) -> str:
    if config.clean:
        return CLEAN
    default = RadioConfig()
    parts = [
        f"{f.name}={getattr(config, f.name):g}"
        for f in dataclasses.fields(config)
        if getattr(config, f.name) != getattr(default, f.name)
    ]
    return ",".join(parts)


def parse_condition(text: str) -> Condition:
    """A ``--radio`` condition; ``ValueError`` in one line naming the bad field or value."""
    text = text.strip()
    if text == SCENARIO:
        return Condition(SCENARIO, None)
    if text == CLEAN:
        return Condition(CLEAN, RadioConfig())
    fields: dict[str, Any] = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise ValueError(
                f"--radio {text!r}: {item!r} must be key=value (keys: rate_hz, latency_s, "
                "dropout), or the condition clean or scenario"
            )
        try:
            fields[key.strip()] = float(value)
        except ValueError:
            raise ValueError(f"--radio {text!r}: {key.strip()} must be a number") from None
    if not fields:
        raise ValueError(f"--radio {text!r}: give key=value, clean or scenario")
    try:
        config = RadioConfig.make(fields)
    except ValueError as e:
        raise ValueError(f"--radio {text!r}: {e}") from None
    return Condition(_label(config), config)


def parse_conditions(texts: Sequence[str]) -> list[Condition]:
    """Every ``--radio`` condition, in order; a condition given twice is refused."""
    conditions = [parse_condition(t) for t in texts]
    labels = [c.label for c in conditions]
    for label in labels:
        if labels.count(label) > 1:
            raise ValueError(f"--radio: the condition {label!r} is given twice")
    return conditions


def check_policies(groups: Sequence[PolicyGroup]) -> None:
    """Refuse a central policy under ``--radio`` (one line naming it)."""
    for g in groups:
        if g.kind not in DECENTRALISED:
            raise ValueError(
                f"policy {g.label!r} acts on the whole team's observation; --radio evaluates "
                f"decentralised policies: {', '.join(DECENTRALISED)}"
            )


def default_policies() -> list[str]:
    """The decentralised controller (ours and the paper's), ``random`` and every shipped
    multi-agent pretrained policy."""
    from eval.policies import _pretrained

    try:
        shipped = _pretrained()
    except ImportError:
        shipped = []
    learned = [f"{route}:{folder}" for route, folder in shipped if route in DECENTRALISED]
    return [*CONTROLLERS, "random", *learned]


def label(scenario: str, condition: Condition) -> str:
    """The rows' scenario label of ``scenario`` under ``condition``."""
    return f"{scenario}{SEP}{condition.label}"


# ----------------------------------------------------------------------------- the episodes
class FlatTeam:
    """The PettingZoo env as the episode runner's env (:func:`cliffbot_env.runner.run_episodes`).

    An observation is the three robots' observations side by side (``possible_agents``
    order, :func:`split_observations` takes them apart); an action is ``CliffDescent-v0``'s
    joint action, split by robot before the step; the reward, end and info are the team's. So
    a decentralised unit runs through the same loop, batch and hooks as a central one.
    """

    def __init__(self, scenario: Scenario, radio: RadioConfig | None) -> None:
        from cliffbot_env.envs.team import CliffDescentTeamEnv

        self.team = CliffDescentTeamEnv(scenario=scenario, max_cycles=None, radio=radio)
        self.core = self.team.core  # scenario, sim, task and renderer for the hooks
        self.metadata = self.core.metadata

    def __getattr__(self, name: str) -> Any:  # scenario, base_scenario, sim, task
        return getattr(self.__dict__["core"], name)

    def reset(self, seed: int | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        observations, infos = self.team.reset(seed=seed)
        return _flat(observations), infos[AGENTS[0]]

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        team = self.team
        observations, rewards, terminated, truncated, infos = team.step(team.split_action(action))
        a = AGENTS[0]
        return _flat(observations), rewards[a], terminated[a], truncated[a], infos[a]

    def close(self) -> None:
        self.team.close()


def _flat(observations: Mapping[str, np.ndarray]) -> np.ndarray:
    return np.concatenate([observations[a] for a in AGENTS])


def split_observations(flat: np.ndarray) -> dict[str, np.ndarray]:
    """``{agent: observation}`` from a :class:`FlatTeam` observation."""
    return dict(zip(AGENTS, np.split(np.asarray(flat), len(AGENTS))))


def _joint(actions: Mapping[str, np.ndarray]) -> np.ndarray:
    joint = np.empty(N_ACTIONS, np.float32)
    for agent, cols in AGENT_ACTION_COLS.items():
        joint[list(cols)] = actions[agent]
    return joint


class ControllerTeam:
    """The behavior controller run by each robot (a fresh one per episode), per batch slot."""

    def __init__(self, scenario: Scenario, options: dict[str, Any]) -> None:
        self.scenario, self.options = scenario, options
        self.slots: dict[int, Any] = {}

    def begin(self, slot: int, seed: int) -> None:
        from baselines.decentralised import DecentralisedController

        self.slots[slot] = DecentralisedController(self.scenario, **self.options)

    def act(self, obs: np.ndarray, slots: Sequence[int]) -> np.ndarray:
        return np.stack(
            [_joint(self.slots[k].act(split_observations(o))) for k, o in zip(slots, obs)]
        )


class LearnedTeam:
    """A multi-agent route: each robot's actor on its own observation (deterministic).

    Every robot of every slot in one forward pass, in the order the central form batches
    them (slot by slot, the policy's agent order), so that on the clean radio the actions
    are bit-identical to the central form's.
    """

    def __init__(self, learned: Any) -> None:
        self._learned = learned
        layout = learned._layout  # the run's agent rows (train.adapter.RowLayout)
        self._agents = list(layout.agents)
        self._n, self._dim = layout.n_indicator, layout.row_dim
        self._indicator = np.stack([layout.indicator_row(a) for a in self._agents])

    def begin(self, slot: int, seed: int) -> None:
        """Feed-forward actors keep no per-episode state."""

    def rows(self, obs: np.ndarray) -> np.ndarray:
        """The agent rows ``(slots, agents, row_dim)`` of a batch of :class:`FlatTeam`
        observations."""
        per_agent = np.asarray(obs, np.float32).reshape(len(obs), len(AGENTS), -1)
        order = [AGENTS.index(a) for a in self._agents]
        rows = np.zeros((len(obs), len(self._agents), self._dim), np.float32)
        rows[:, :, : self._n] = self._indicator
        rows[:, :, self._n : self._n + per_agent.shape[-1]] = per_agent[:, order]
        return rows

    def act(self, obs: np.ndarray, slots: Sequence[int]) -> np.ndarray:
        learned = self._learned
        return learned.joint_from_rows(learned.predict_rows(self.rows(obs), deterministic=True))


class ResidualRolesTeam(LearnedTeam):
    """``residual-roles``: each robot's own controller (a fresh one per episode) plus its
    actor's correction of its part, both on the robot's own observation."""

    def __init__(self, learned: Any, scenario: Scenario) -> None:
        from train.residual import PRESET

        super().__init__(learned)
        self._controllers = ControllerTeam(scenario, {"preset": PRESET})

    def begin(self, slot: int, seed: int) -> None:
        self._controllers.begin(slot, seed)

    def act(self, obs: np.ndarray, slots: Sequence[int]) -> np.ndarray:
        from train.residual import compose, place_controller

        learned = self._learned
        ctrl = self._controllers.act(obs, slots)
        rows = place_controller(self.rows(obs), learned.layout, ctrl)
        return compose(ctrl, learned.joint_from_rows(learned.predict_rows(rows)))


def make_team_policy(member: str, scenario: Scenario) -> BatchPolicy:
    """The decentralised policy of one member spec on ``scenario`` (the a priori one), as the
    runner's :class:`~cliffbot_env.runner.BatchPolicy` on :class:`FlatTeam` observations."""
    kind, arg = split_spec(member)
    if kind in CONTROLLERS:
        return ControllerTeam(scenario, {"preset": kind, **parse_options(member, arg)})
    if kind == "random":
        from eval.policies import RandomPolicy

        return RandomPolicy()  # joint actions, the same draws as the central form's
    if kind in DECENTRALISED:
        from eval.policies import loaded

        if kind == "residual-roles":
            return ResidualRolesTeam(loaded(member), scenario)
        return LearnedTeam(loaded(member))
    raise ValueError(f"policy {member!r} is not decentralised; --radio runs {DECENTRALISED}")


# ----------------------------------------------------------------------------- the report
def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.0f}%"


def _m(x: float | None) -> str:
    return "–" if x is None or not math.isfinite(x) else f"{x:.3g} m"


def _cell(c: Mapping[str, Any]) -> str:
    err = c["final_error_m"]
    success = report._pct(c["success_rate"], c["success_ci95"])
    return f"{success}; {report._ci(err['iqm'], err['ci95'])} m"


def _versus(c: Mapping[str, Any]) -> str:
    poi = c["improvement_over_behavior"]
    if not poi:
        return "–"
    p = poi["final_error_m"]
    return report._ci(p["p"], p["ci95"], 2)


def condition_cells(
    rows: Sequence[dict],
    groups: Sequence[PolicyGroup],
    scenarios: Sequence[str],
    conditions: Sequence[Condition],
    seed: int,
    distinct: Mapping[str, int] | None,
) -> dict[str, dict[str, Any]]:
    """Per condition, per policy: :func:`eval.summary.summarize`'s cell over every scenario
    under that condition (stratified by scenario; training seeds pooled)."""
    out: dict[str, dict[str, Any]] = {}
    for c in conditions:
        labels = [label(s, c) for s in scenarios]
        mine = [r for r in rows if r["scenario"] in labels]
        sub = summarize(mine, groups, labels, seed=seed, distinct=distinct)
        out[c.label] = sub["aggregate"]
    return out


def degradation(
    rows: Sequence[dict],
    groups: Sequence[PolicyGroup],
    scenarios: Sequence[str],
    condition: Condition,
    cells: Mapping[str, Mapping[str, Any]],
    seed: int,
) -> dict[str, dict[str, Any]]:
    """Per policy: how ``condition`` compares with ``clean`` on paired episodes.

    A pair is the same member (training seed), scenario and episode seed under both radios.
    ``p_worse`` is the probability that the final error under ``condition`` is higher than on
    the clean radio (1/2 on a tie; per scenario, then averaged; stratified bootstrap 95%
    interval). ``verdict``: ``degrades`` when the interval lies above 1/2, ``improves`` below,
    ``unchanged`` when every pair ties, else ``no clear change``. ``lost``: pairs solved on
    the clean radio and not under ``condition``; ``gained`` the reverse.
    """
    clean = cells[CLEAN]
    mine = cells[condition.label]
    out: dict[str, dict[str, Any]] = {}
    for g in groups:
        strata = []
        ties = True
        lost = gained = 0
        for s in scenarios:
            ref = {(r["policy"], r["seed"]): r for r in rows if r["scenario"] == f"{s}{SEP}{CLEAN}"}
            both = [
                (ref[(r["policy"], r["seed"])], r)
                for r in rows
                if r["scenario"] == label(s, condition)
                and r["policy"] in g.members
                and (r["policy"], r["seed"]) in ref
            ]
            lost += sum(a["success"] and not b["success"] for a, b in both)
            gained += sum(b["success"] and not a["success"] for a, b in both)
            pairs = [(a["final_error_m"], b["final_error_m"]) for a, b in both]
            pairs = [(a, b) for a, b in pairs if a is not None and b is not None]
            if pairs:
                a, b = zip(*pairs)
                strata.append(stats.improvement(a, b, higher_is_better=False))
                ties = ties and all(x == y for x, y in pairs)
        p, ci = stats.probability_of_improvement(
            strata, bootstrap_seed(seed, g.label, condition.label, "radio")
        )
        if not strata or not math.isfinite(p):
            verdict = "not compared"
        elif ties:
            verdict = "unchanged"
        elif math.isfinite(ci[0]) and ci[0] > 0.5:
            verdict = "degrades"
        elif math.isfinite(ci[1]) and ci[1] < 0.5:
            verdict = "improves"
        else:
            verdict = "no clear change"
        out[g.label] = {
            "p_worse": p if math.isfinite(p) else None,
            "p_worse_ci95": [x if math.isfinite(x) else None for x in ci],
            "success_clean": clean[g.label]["success_rate"],
            "success": mine[g.label]["success_rate"],
            "error_clean": clean[g.label]["final_error_m"]["iqm"],
            "error": mine[g.label]["final_error_m"]["iqm"],
            "lost": lost,
            "gained": gained,
            "verdict": verdict,
        }
    return out


def sentence(policy: str, condition: str, d: Mapping[str, Any]) -> str:
    """One computed sentence on how ``policy`` does under ``condition`` against ``clean``."""
    s0, s1 = d["success_clean"], d["success"]
    change = "" if s0 is None or s1 is None else f" ({100 * (s1 - s0):+.0f} points)"
    text = (
        f"`{policy}` with `{condition}`: success {_pct(s0)} on the clean radio, {_pct(s1)} here"
        f"{change}, {d['lost']} paired episode{'' if d['lost'] == 1 else 's'} solved on the "
        f"clean radio and not here, {d['gained']} the other way; final error IQM "
        f"{_m(d['error_clean'])} -> {_m(d['error'])}"
    )
    if d["verdict"] == "not compared":
        return text + "; no paired episodes to compare."
    if d["verdict"] == "unchanged":
        return text + "; every paired episode ends with the same final error: unchanged."
    p = report._ci(d["p_worse"], d["p_worse_ci95"], 2)
    words = {
        "degrades": "it degrades",
        "improves": "it does better than on the clean radio",
        "no clear change": "no clear change (the interval holds 1/2)",
    }[d["verdict"]]
    return (
        text + f"; on paired episodes its final error is higher than on the clean radio with "
        f"probability {p}: {words}."
    )


def section(
    rows: Sequence[dict],
    groups: Sequence[PolicyGroup],
    scenarios: Sequence[str],
    conditions: Sequence[Condition],
    seed: int,
    distinct: Mapping[str, int] | None,
) -> tuple[str, dict[str, Any]]:
    """The report's radio section (markdown) and its numbers for ``summary.json``."""
    cells = condition_cells(rows, groups, scenarios, conditions, seed, distinct)
    names = [c.label for c in conditions]
    where = "every scenario" if len(scenarios) > 1 else f"`{scenarios[0]}`"
    lines = [
        f"Decentralised: every robot acts on its own observation and the team state received "
        f"over the radio (PettingZoo env). Paired episodes: the same seeds under every "
        f"condition. Over {where}; each cell: success [95%: Wilson, or for training runs a "
        "two-level bootstrap over runs and episodes]; final error IQM "
        "[stratified bootstrap 95%]. The other tables hold each `SCENARIO@CONDITION` as a "
        "scenario of its own (*All scenarios* pools the conditions).",
        "",
        report.table(
            ["policy", *[f"`{n}`" for n in names]],
            [[f"`{g.label}`", *[_cell(cells[n][g.label]) for n in names]] for g in groups],
        ),
        "",
    ]
    high = next((g.label for g in groups if g.kind == "behavior"), None)
    if high is not None and len(groups) > 1:
        lines += [
            f"P(final error < `{high}`, the decentralised controller) on paired episodes "
            "[95%], per condition:",
            "",
            report.table(
                ["policy", *[f"`{n}`" for n in names]],
                [
                    [f"`{g.label}`", *[_versus(cells[n][g.label]) for n in names]]
                    for g in groups
                    if g.label != high
                ],
            ),
            "",
        ]
    compared: dict[str, Any] = {}
    if CLEAN in names:
        for c in conditions:
            if c.label == CLEAN:
                continue
            compared[c.label] = degradation(rows, groups, scenarios, c, cells, seed)
        if compared:
            lines += ["How each policy degrades against the clean radio:", ""]
            for cond, per in compared.items():
                lines += [f"- {sentence(p, cond, d)}" for p, d in per.items()]
            lines.append("")
    else:
        lines += ["Add `--radio clean` to compare each condition with the clean radio.", ""]
    return "\n".join(lines), {"conditions": names, "cells": cells, "against_clean": compared}
