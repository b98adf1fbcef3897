"""SB3 policy and algorithm for the multi-agent routes (rows of :mod:`train.adapter`).

:class:`TeamPolicy` is one ``ActorCriticPolicy`` that serves the three routes:

==============  ===================================  =======================================
route           actor                                critic
==============  ===================================  =======================================
ppo-shared      one MLP for all robots               one MLP on the same input
                (indicator + own observation)
mappo           one MLP for all robots (decentral:   one MLP on the agent-specific global
                indicator + own observation only)    state: indicator + own obs + state()
ppo-roles       one MLP per robot type (anchors      one MLP per robot type on the actor's
                share one, the rappeller has its     input
                own), chosen per row by the type
==============  ===================================  =======================================

The actor is a diagonal Gaussian with a state-independent log std per robot type (per net).
Padded action entries (the rappeller's third) are masked out of the log-probability and the
entropy, so the PPO ratio and the entropy bonus see only the actions the robot really takes.

With ``value_norm`` (MAPPO's advice, Yu et al. 2022, "The Surprising Effectiveness of PPO in
Cooperative Multi-Agent Games", section 4) the critic predicts *normalised* values: the policy
keeps running statistics of the value targets (:class:`ValueNorm`), returns de-normalised values
to the rollout (GAE and bootstrapping stay in reward units), and :class:`TeamPPO` fits the
critic to normalised targets. Use it with ``normalize: {norm_reward: false}``.

Separate roles in one policy: each type's nets see gradients only from its own rows, so this is
the same as two PPO learners stepping together, except that they share the Adam instance (per
parameter anyway), the minibatches and the global gradient-norm clip.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

ACTIVATIONS: dict[str, type[nn.Module]] = {
    "tanh": nn.Tanh,
    "relu": nn.ReLU,
    "elu": nn.ELU,
    "leaky_relu": nn.LeakyReLU,
}


class MaskedDiagGaussian(DiagGaussianDistribution):
    """A diagonal Gaussian whose log-probability and entropy sum only unmasked entries."""

    mask: th.Tensor

    def masked(self, mean: th.Tensor, log_std: th.Tensor, mask: th.Tensor) -> MaskedDiagGaussian:
        """Set the parameters (per-row ``log_std``) and the 0/1 ``mask`` (per row)."""
        self.proba_distribution(mean, log_std)
        self.mask = mask
        return self

    def log_prob(self, actions: th.Tensor) -> th.Tensor:
        """Log-probability of ``actions`` summed over the unmasked entries."""
        return (self.distribution.log_prob(actions) * self.mask).sum(dim=-1)

    def entropy(self) -> th.Tensor:
        """Entropy summed over the unmasked entries."""
        return (self.distribution.entropy() * self.mask).sum(dim=-1)


class ValueNorm(nn.Module):
    """Running mean and variance of the value targets (float64 buffers, saved with the policy).

    Cumulative over the run, as MAPPO's ``ValueNorm`` with ``beta = 0.99999`` is for runs of
    fewer than ~1e5 updates.
    """

    def __init__(self, epsilon: float = 1e-5) -> None:
        super().__init__()
        self.epsilon = epsilon
        self.register_buffer("mean", th.zeros((), dtype=th.float64))
        self.register_buffer("var", th.ones((), dtype=th.float64))
        self.register_buffer("count", th.zeros((), dtype=th.float64))

    def update(self, x: np.ndarray) -> None:
        """Add a batch of targets."""
        x = np.asarray(x, np.float64).ravel()
        n, m, v = float(x.size), float(x.mean()), float(x.var())
        c = float(self.count)
        if c == 0.0:
            new_mean, new_var = m, v
        else:
            mean = float(self.mean)
            delta = m - mean
            tot = c + n
            new_mean = mean + delta * n / tot
            new_var = (float(self.var) * c + v * n + delta * delta * c * n / tot) / tot
        self.mean.fill_(new_mean)
        self.var.fill_(max(new_var, 0.0))
        self.count.fill_(c + n)

    @property
    def std(self) -> float:
        """The standard deviation of the value targets (never below sqrt(epsilon))."""
        return float(np.sqrt(float(self.var) + self.epsilon))

    def normalize(self, x: np.ndarray) -> np.ndarray:
        """``(x - mean) / std`` (numpy, float32)."""
        return ((np.asarray(x, np.float64) - float(self.mean)) / self.std).astype(np.float32)

    def denormalize(self, v: th.Tensor) -> th.Tensor:
        """``v * std + mean`` (torch)."""
        return v * self.std + float(self.mean)


def _mlp(n_in: int, layers: list[int], act: type[nn.Module]) -> tuple[nn.Sequential, int]:
    mods: list[nn.Module] = []
    for n in layers:
        mods += [nn.Linear(n_in, n), act()]
        n_in = n
    return nn.Sequential(*mods), n_in


def _ortho(module: nn.Module, gain: float) -> None:
    for m in module.modules():
        if isinstance(m, nn.Linear):
            nn.init.orthogonal_(m.weight, gain=gain)
            nn.init.zeros_(m.bias)


class TeamPolicy(ActorCriticPolicy):
    """Actor-critic over agent rows (see the module docstring).

    :param n_indicator: number of indicator columns at the start of a row
    :param indicator_types: the robot type of each indicator column
    :param type_act_dims: the action size of each robot type (the rest of a row's action is
        padding)
    :param actor_dim: columns the actor reads (indicator + own observation); the critic reads
        the whole row when ``critic == "state"``
    :param separate_roles: one actor and one critic per robot type
    :param critic: ``"own"`` (the actor's input) or ``"state"`` (the whole row)
    :param value_norm: the critic predicts normalised values (:class:`ValueNorm`)
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Schedule,
        *args: Any,
        n_indicator: int = 1,
        indicator_types: list[int] | None = None,
        type_act_dims: list[int] | None = None,
        actor_dim: int | None = None,
        separate_roles: bool = False,
        critic: str = "own",
        value_norm: bool = False,
        **kwargs: Any,
    ) -> None:
        if kwargs.get("use_sde"):
            raise ValueError("TeamPolicy does not support gSDE (use_sde)")
        if critic not in ("own", "state"):
            raise ValueError(f"critic must be 'own' or 'state', got {critic!r}")
        self.n_indicator = n_indicator
        self.indicator_types = list(indicator_types or [0] * n_indicator)
        self.type_act_dims = list(type_act_dims or [action_space.shape[0]])
        self.actor_dim = int(actor_dim or observation_space.shape[0])
        self.separate_roles = separate_roles
        self.critic = critic
        self.use_value_norm = value_norm
        self.normalized_values = False  # TeamPPO.train sets it while fitting the critic
        super().__init__(observation_space, action_space, lr_schedule, *args, **kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            n_indicator=self.n_indicator,
            indicator_types=self.indicator_types,
            type_act_dims=self.type_act_dims,
            actor_dim=self.actor_dim,
            separate_roles=self.separate_roles,
            critic=self.critic,
            value_norm=self.use_value_norm,
        )
        return data

    def _build(self, lr_schedule: Schedule) -> None:
        arch = self.net_arch
        pi_arch, vf_arch = (arch["pi"], arch["vf"]) if isinstance(arch, dict) else (arch, arch)
        n_act = self.action_space.shape[0]
        n_types = len(self.type_act_dims)
        n_nets = n_types if self.separate_roles else 1
        critic_in = self.observation_space.shape[0] if self.critic == "state" else self.actor_dim
        act = self.activation_fn
        self.actors, self.action_heads = nn.ModuleList(), nn.ModuleList()
        self.critics, self.value_heads = nn.ModuleList(), nn.ModuleList()
        for _ in range(n_nets):
            net, n = _mlp(self.actor_dim, list(pi_arch), act)
            self.actors.append(net)
            self.action_heads.append(nn.Linear(n, n_act))
            net, n = _mlp(critic_in, list(vf_arch), act)
            self.critics.append(net)
            self.value_heads.append(nn.Linear(n, 1))
        self.log_stds = nn.Parameter(th.full((n_nets, n_act), float(self.log_std_init)))
        mask = th.zeros(self.n_indicator, n_act)
        role = th.zeros(self.n_indicator, n_nets)
        for k, t in enumerate(self.indicator_types):
            mask[k, : self.type_act_dims[t]] = 1.0
            role[k, t if self.separate_roles else 0] = 1.0
        self.register_buffer("indicator_mask", mask)
        self.register_buffer("indicator_role", role)
        self.value_norm = ValueNorm() if self.use_value_norm else None
        if self.ortho_init:
            for m in (*self.actors, *self.critics):
                _ortho(m, float(np.sqrt(2)))
            for m in self.action_heads:
                _ortho(m, 0.01)
            for m in self.value_heads:
                _ortho(m, 1.0)
        self.action_dist = MaskedDiagGaussian(n_act)
        self.optimizer = self.optimizer_class(
            self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )

    # ------------------------------------------------------------------ pieces
    def _select(self, outs: list[th.Tensor], role: th.Tensor) -> th.Tensor:
        if len(outs) == 1:
            return outs[0]
        return (th.stack(outs, dim=1) * role.unsqueeze(-1)).sum(dim=1)

    def _distribution(self, x: th.Tensor) -> MaskedDiagGaussian:
        ind = x[:, : self.n_indicator]
        role = ind @ self.indicator_role
        a_in = x[:, : self.actor_dim]
        means = [head(net(a_in)) for net, head in zip(self.actors, self.action_heads)]
        mean = self._select(means, role)
        log_std = role @ self.log_stds
        mask = ind @ self.indicator_mask
        return MaskedDiagGaussian(mean.shape[-1]).masked(mean, log_std, mask)

    def _values(self, x: th.Tensor) -> th.Tensor:
        role = x[:, : self.n_indicator] @ self.indicator_role
        c_in = x if self.critic == "state" else x[:, : self.actor_dim]
        values = self._select(
            [head(net(c_in)) for net, head in zip(self.critics, self.value_heads)], role
        )
        if self.value_norm is not None and not self.normalized_values:
            values = self.value_norm.denormalize(values)
        return values

    @staticmethod
    def _rows(obs: Any) -> th.Tensor:
        x = obs.float()
        return x.reshape(x.shape[0], -1)

    # ------------------------------------------------------------------ SB3 API
    def forward(
        self, obs: th.Tensor, deterministic: bool = False
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """Actions, values and log-probabilities for a batch of rows (rollouts)."""
        x = self._rows(obs)
        dist = self._distribution(x)
        actions = dist.get_actions(deterministic=deterministic)
        log_prob = dist.log_prob(actions)
        actions = actions.reshape((-1, *self.action_space.shape))
        return actions, self._values(x), log_prob

    def evaluate_actions(
        self, obs: th.Tensor, actions: th.Tensor
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """Values, log-probabilities and entropies of ``actions`` (PPO's update)."""
        x = self._rows(obs)
        dist = self._distribution(x)
        return self._values(x), dist.log_prob(actions), dist.entropy()

    def get_distribution(self, obs: th.Tensor) -> MaskedDiagGaussian:
        """The action distribution for a batch of rows."""
        return self._distribution(self._rows(obs))

    def predict_values(self, obs: th.Tensor) -> th.Tensor:
        """The (de-normalised) values of a batch of rows."""
        return self._values(self._rows(obs))


class TeamPPO(PPO):
    """PPO that fits a :class:`TeamPolicy` critic to normalised targets when it has ValueNorm.

    Before each update the value-target statistics absorb the rollout's returns; the buffer's
    returns and old values are normalised with them, and the policy outputs normalised values
    while ``PPO.train`` runs (so the value loss and ``clip_range_vf`` act in normalised units).
    Without ValueNorm this is plain PPO.
    """

    def train(self) -> None:
        """One PPO update, with the critic fitted to normalised targets under ValueNorm."""
        vn = getattr(self.policy, "value_norm", None)
        if vn is None:
            return super().train()
        buf = self.rollout_buffer
        vn.update(buf.returns)
        buf.returns = vn.normalize(buf.returns)
        buf.values = vn.normalize(buf.values)
        self.policy.normalized_values = True
        try:
            super().train()
        finally:
            self.policy.normalized_values = False
        self.logger.record("train/value_norm_mean", float(vn.mean))
        self.logger.record("train/value_norm_std", vn.std)
