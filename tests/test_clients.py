"""Third-party clients: the ``"tensor"`` info format, TorchRL, Gymnasium vector envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from test_episode_end import goal_and_break_in_one_step

import cliffbot_env  # noqa: F401  (registers the ids)
from cliffbot_env import make_env

# Written out here, not imported: the names and codes the docstring documents.
DOCUMENTED_CODES = {
    None: 0, "tether_broken": 1, "anchor_fell": 2, "left_workspace": 3, "unsafe_region": 4,
    "unstable": 5,
}  # fmt: skip
TERMS = ("progress", "reach", "tension", "slack", "anchor_slip", "time", "failure")


def _numeric(value: object) -> bool:
    if isinstance(value, np.ndarray):
        return value.dtype == np.float64
    return type(value) in (np.bool_, np.int64, np.float64)


def _pair(seed: int, steps: int, **kwargs):
    """The same episode in both formats: (dict infos, tensor infos), reset first."""
    out = []
    for fmt in ("dict", "tensor"):
        env = gym.make("CliffDescent-v0", info_format=fmt, **kwargs)
        rng = np.random.default_rng(seed)
        _, info = env.reset(seed=seed)
        infos = [info]
        for _ in range(steps):
            _, _, te, tr, info = env.step(rng.uniform(-1, 1, 8).astype(np.float32))
            infos.append(info)
            if te or tr:
                break
        env.close()
        out.append(infos)
    return out


def test_tensor_infos_have_fixed_keys_and_shapes_and_match_the_dict_infos() -> None:
    dicts, tensors = _pair(seed=4, steps=30)
    assert len(dicts) == len(tensors) == 31
    keys = set(tensors[0])
    for d, t in zip(dicts, tensors):
        assert set(t) == keys  # the same keys at reset and at every step
        assert all(_numeric(v) for v in t.values()), {k: type(v) for k, v in t.items()}
        assert t["position"].shape == t["velocity"].shape == t["tension_n"].shape == (2,)
        assert t["anchor_positions"].shape == (2, 2)
        np.testing.assert_array_equal(t["position"], d["position"])
        np.testing.assert_array_equal(t["anchor_positions"], d["anchor_positions"])
        assert bool(t["is_success"]) is d["is_success"]
        assert t["failure_code"] == DOCUMENTED_CODES[d["failure_reason"]]
        for name in TERMS:  # flattened terms; 0 where the dict has none (reset)
            assert t[f"reward/{name}"] == d["reward_terms"].get(name, 0.0)
    assert all(tensors[0][f"reward/{name}"] == 0.0 for name in TERMS)
    assert "reward_terms" not in keys and "failure_reason" not in keys


def test_failure_code_of_a_tether_that_parts() -> None:
    env = make_env(goal_and_break_in_one_step(), info_format="tensor")
    _, info = env.reset(seed=0)
    assert info["failure_code"] == 0
    _, _, terminated, _, info = env.step(np.zeros(8, np.float32))
    assert terminated and info["failure_code"] == DOCUMENTED_CODES["tether_broken"]
    assert not info["is_success"] and info["reward/failure"] == -20.0


def test_unknown_info_format_is_refused() -> None:
    with pytest.raises(ValueError, match="info_format"):
        gym.make("CliffDescent-v0", info_format="torch")


def test_vector_env_stacks_tensor_infos_into_numeric_arrays() -> None:
    envs = gym.make_vec("CliffDescent-v0", num_envs=2, info_format="tensor")
    _, infos = envs.reset(seed=[1, 2])
    _, _, _, _, infos = envs.step(np.zeros((2, 8), np.float32))
    assert infos["position"].dtype == np.float64 and infos["position"].shape == (2, 2)
    assert infos["anchor_positions"].shape == (2, 2, 2)
    assert infos["failure_code"].dtype.kind == "i"
    for k, seed in enumerate([1, 2]):  # each row is that env's own episode
        env = gym.make("CliffDescent-v0")
        env.reset(seed=seed)
        info = env.step(np.zeros(8, np.float32))[-1]
        np.testing.assert_array_equal(infos["position"][k], info["position"])
    envs.close()


def test_pettingzoo_tensor_infos_are_per_agent_copies() -> None:
    pytest.importorskip("pettingzoo")
    from cliffbot_env import cliff_descent_v0

    env = cliff_descent_v0.parallel_env(info_format="tensor")
    _, infos = env.reset(seed=0)
    a, b = infos["anchor_0"], infos["rappeller_0"]
    a["position"][0] = 99.0
    assert b["position"][0] != 99.0
    single = gym.make("CliffDescent-v0")
    _, info = single.reset(seed=0)
    np.testing.assert_array_equal(b["position"], info["position"])


# ----------------------------------------------------------------------------- TorchRL


@pytest.mark.slow
@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_torchrl_pettingzoo_wrapper_rolls_out_and_passes_check_env_specs() -> None:
    pytest.importorskip("torchrl")
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper
    from torchrl.envs.utils import check_env_specs

    from cliffbot_env import cliff_descent_v0

    env = PettingZooWrapper(env=cliff_descent_v0.parallel_env(info_format="tensor"), use_mask=True)
    env.set_seed(0)
    td = env.reset()
    assert set(td.keys()) >= {"anchor", "rappeller"}
    rollout = env.rollout(50)
    assert rollout.batch_size[0] == 50  # random actions from the default scenario: 50 cycles
    pos = rollout["next", "rappeller", "info", "position"]
    assert pos.shape == (50, 1, 2)
    check_env_specs(env)
    env.close()


@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_torchrl_pettingzoo_wrapper_fails_on_the_dict_infos() -> None:
    """The reason the tensor format exists (if this starts passing, reconsider the default)."""
    pytest.importorskip("torchrl")
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper

    from cliffbot_env import cliff_descent_v0

    with pytest.raises(Exception):  # noqa: B017, PT011  (TorchRL's own error type varies)
        PettingZooWrapper(env=cliff_descent_v0.parallel_env())


@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_torchrl_gym_wrapper_reads_the_tensor_infos() -> None:
    pytest.importorskip("torchrl")
    from torchrl.envs.libs.gym import GymWrapper
    from torchrl.envs.utils import check_env_specs

    env = GymWrapper(gym.make("CliffDescent-v0", info_format="tensor"))
    env.set_info_dict_reader()  # TorchRL's default reader: the keys of the first info
    env.set_seed(3)
    rollout = env.rollout(50)
    assert rollout["next", "observation"].shape == (50, 25)
    assert rollout["next", "position"].shape == (50, 2)
    assert rollout["next", "reward/time"].flatten().tolist() == pytest.approx([-0.01] * 50)
    check_env_specs(env)
    env.close()
