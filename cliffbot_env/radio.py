"""The team radio: how the robots share their sensor readings (paper section 4.1, *Communicate*).

In the paper each robot broadcasts its sensor readings over RF at a fixed 10 Hz so that every
robot "has complete knowledge of the system's state". :class:`Radio` models that link with three
parameters (:class:`RadioConfig`); the defaults are the paper's clean link:

=============  =======  =========================================================================
parameter      default  meaning
=============  =======  =========================================================================
``rate_hz``    10.0     broadcast rate. Every robot broadcasts at cycles ``t`` with
                        ``t % period == 0``, ``period = max(1, round(10 / rate_hz))`` control
                        cycles (the rate is rounded to whole 0.1 s cycles: 3 Hz gives 3.33 Hz).
                        Range (0, 10]: the sensors are read once per 0.1 s cycle.
``latency_s``  0.0      delay of every message: a message sent at cycle ``t`` is delivered at
                        cycle ``t + ceil(latency_s / 0.1)`` (0.25 s arrives 3 cycles later).
``dropout``    0.0      probability that a message is lost, drawn independently for each
                        sender-receiver link (a broadcast may reach one robot and miss the other).
=============  =======  =========================================================================

A message that does not arrive leaves the last received one in place; the receiver also knows
its age (the time since it was *sent*, in seconds). With latency the freshest content a robot can
hold is ``ceil(latency_s / 0.1) * 0.1`` s old.

**Initial exchange.** At reset every robot receives every other robot's first readings at once,
whatever the latency and the dropout (the team handshakes before it starts), so each robot starts
with a complete team state of age 0. With ``dropout=1`` the team state keeps these values for the
whole episode while their age grows.

**Randomness.** Dropouts come from the radio's own generator, seeded at reset from the env's seed
through ``np.random.SeedSequence(seed).spawn(1)[0]`` (an independent child stream: the env's own
generator is built from ``SeedSequence(seed)`` itself). The radio never touches the env's
``np_random``, so the sensor noise is the same with and without dropouts, and the default clean
link (which draws nothing) leaves the trajectories bit-identical to ``CliffDescent-v0``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from cliffbot_env.sim import CONTROL_DT

_EPS = 1e-9  # so that 0.3 s / 0.1 s counts as 3 cycles, not 4


@dataclass(frozen=True)
class RadioConfig:
    """Parameters of the team radio (see the module docstring); validated on construction."""

    rate_hz: float = 10.0
    latency_s: float = 0.0
    dropout: float = 0.0

    def __post_init__(self) -> None:
        for name in ("rate_hz", "latency_s", "dropout"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"radio.{name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"radio.{name} must be finite, got {value!r}")
        if not 0.0 < self.rate_hz <= 1.0 / CONTROL_DT + _EPS:
            raise ValueError(
                f"radio.rate_hz must be in (0, {1.0 / CONTROL_DT:g}] Hz (one reading per "
                f"{CONTROL_DT:g} s cycle), got {self.rate_hz!r}"
            )
        if self.latency_s < 0.0:
            raise ValueError(f"radio.latency_s must be >= 0 s, got {self.latency_s!r}")
        if not 0.0 <= self.dropout <= 1.0:
            raise ValueError(f"radio.dropout must be in [0, 1], got {self.dropout!r}")

    @property
    def period(self) -> int:
        """Control cycles between two broadcasts."""
        return max(1, round(1.0 / (self.rate_hz * CONTROL_DT)))

    @property
    def delay(self) -> int:
        """Control cycles between sending a message and its delivery."""
        return max(0, math.ceil(self.latency_s / CONTROL_DT - _EPS))

    @property
    def clean(self) -> bool:
        """True for the paper's link: every reading delivered in the cycle it is taken."""
        return self.period == 1 and self.delay == 0 and self.dropout == 0.0

    @classmethod
    def make(cls, spec: RadioConfig | Mapping[str, Any] | None) -> RadioConfig:
        """A config from ``None`` (the default link), a mapping of fields, or a config."""
        if spec is None:
            return cls()
        if isinstance(spec, RadioConfig):
            return spec
        if isinstance(spec, Mapping):
            unknown = sorted(set(spec) - set(asdict(cls())))
            if unknown:
                raise ValueError(
                    f"unknown radio option(s) {unknown}; options are rate_hz, latency_s, dropout"
                )
            return cls(**spec)
        raise ValueError(f"radio must be None, a dict or a RadioConfig, got {spec!r}")


class Radio:
    """The link between ``len(owners)`` robots; robot ``s`` broadcasts channels ``owners[s]``.

    After :meth:`reset` and each :meth:`step`, ``known[r]`` is the full reading vector as robot
    ``r`` knows it (each sender's channels as last received; the robot's own channels as of its
    last message, which a robot does not need: it reads its own sensors), and ``sent_at[r, s]``
    is the cycle at which the last message robot ``r`` received from ``s`` was sent.
    """

    def __init__(self, config: RadioConfig, owners: Sequence[Sequence[int]]) -> None:
        self.config = config
        self.owners = [np.asarray(cols, dtype=np.intp) for cols in owners]
        self.n = len(self.owners)
        self._period, self._delay, self._dropout = config.period, config.delay, config.dropout
        self._links = ~np.eye(self.n, dtype=bool)  # a robot does not radio itself
        width = max((int(c.max()) + 1 for c in self.owners if c.size), default=0)
        self._owned = np.zeros((self.n, width), np.uint8)  # [s, c]: sender s owns channel c
        for s, cols in enumerate(self.owners):
            self._owned[s, cols] = 1
        counts = self._owned.sum(axis=0)
        # each channel's one owner (then a receiver's channels are one gather), else None
        self._owner = np.argmax(self._owned, axis=0) if (counts == 1).all() else None
        self._all_links = self._columns(self._links)  # the columns every receiver gets
        self.cycle = 0
        self.known = np.zeros((self.n, 0), dtype=np.float32)
        self.sent_at = np.zeros((self.n, self.n), dtype=np.int64)
        self._pending: deque[tuple[int, int, np.ndarray, np.ndarray]] = deque()
        self._rng = np.random.default_rng(0)

    def reset(self, readings: np.ndarray, seed: int | None, reseed: bool) -> None:
        """Start an episode: the initial exchange of ``readings`` (delivered to all, age 0).

        ``reseed`` rebuilds the generator from ``seed`` (``None``: fresh entropy); otherwise
        the generator continues its stream, as the env's ``np_random`` does on an unseeded reset.
        """
        if reseed:
            self._rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
        self.cycle = 0
        self.known = np.repeat(readings[np.newaxis, :], self.n, axis=0)
        self.sent_at = np.zeros((self.n, self.n), dtype=np.int64)
        self._pending.clear()

    def step(self, readings: np.ndarray) -> None:
        """One control cycle: broadcast ``readings`` if due, then deliver what has arrived."""
        self.cycle += 1
        t = self.cycle
        if t % self._period == 0:
            delivered = self._links
            if self._dropout > 0.0:
                delivered = self._links & (self._rng.random((self.n, self.n)) >= self._dropout)
            self._pending.append((t + self._delay, t, readings.copy(), delivered))
        while self._pending and self._pending[0][0] <= t:
            _, sent, values, delivered = self._pending.popleft()
            columns = self._all_links if delivered is self._links else self._columns(delivered)
            known, width = self.known, columns.shape[1]
            if width == known.shape[1]:
                np.copyto(known, values, where=columns)
            else:  # the owners leave the last channels out
                np.copyto(known[:, :width], values[:width], where=columns)
            self.sent_at[delivered.T] = sent

    def _columns(self, delivered: np.ndarray) -> np.ndarray:
        """``[r, c]``: whether receiver ``r`` gets channel ``c`` of a broadcast whose links
        are ``delivered[s, r]`` (each sender's own channels over each link that holds)."""
        if self._owner is not None:
            return delivered[self._owner].T
        return (delivered.T.astype(np.uint8) @ self._owned) > 0

    def ages(self) -> np.ndarray:
        """``ages()[r, s]``: age (s) of the last message robot ``r`` received from ``s``."""
        return (self.cycle - self.sent_at) * CONTROL_DT
