"""Model files never run code (issue 13 items 1, 4, 6): crafted pickles, checksums, resume, locks.

Each attack writes a marker file when its payload runs; the loaders must refuse the file
without running it. One tiny training run (64 team steps, checkpoints at 32 and 64) is shared.
"""

from __future__ import annotations

import base64
import io
import json
import pickle
import shutil
import zipfile
from pathlib import Path

import pytest
import torch as th

from train import cli, load_policy
from train.checkpoints import checkpoints
from train.folder_lock import FolderBusy, folder_lock
from train.modelfiles import LoadError, write_checksums

TINY = [
    "--n-envs", "1", "--seed", "3", "--hparams", "n_steps=32", "batch_size=32", "n_epochs=1",
    "net_arch=[8,8]", "--env-kwargs", "max_episode_steps=50", "--eval-episodes", "0",
    "--save-freq", "32", "-v", "0",
]  # fmt: skip


class Payload:
    """Unpickling this writes ``marker``."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (exec, (f"open({self.marker!r}, 'w').write('ran')",))


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("m") / "run"
    assert cli.main(["-n", "64", *TINY, "--out", str(out)]) == 0
    return out


def _policy_copy(run: Path, tmp_path: Path) -> Path:
    d = tmp_path / "pol"
    shutil.copytree(run / "final", d)
    shutil.copy(run / "config.yaml", d / "config.yaml")
    return d


# ----------------------------------------------------------------------------- item 1
def test_malicious_zip_data_is_refused_and_never_runs(run: Path, tmp_path: Path) -> None:
    d = tmp_path / "foreign"
    d.mkdir()
    shutil.copy(run / "config.yaml", d / "config.yaml")
    marker = tmp_path / "zip_ran"
    payload = base64.b64encode(pickle.dumps(Payload(marker))).decode()
    data = {"policy_class": {":type:": "<class 'type'>", ":serialized:": payload}}
    with zipfile.ZipFile(d / "model.zip", "w") as z:
        z.writestr("data", json.dumps(data))
    for target in (d, d / "model.zip"):
        with pytest.raises(LoadError, match="pickle-based .*--trust-pickle") as e:
            load_policy(target)
        assert "\n" not in str(e.value)
    from eval.cli import main as cliffbot

    argv = ["eval", "--policies", f"ppo:{d}", "--episodes", "1", "--out", str(tmp_path / "o")]
    assert cliffbot(argv) != 0
    assert not marker.exists()


def test_malicious_pkl_stats_never_run(run: Path, tmp_path: Path) -> None:
    d = _policy_copy(run, tmp_path)
    marker = tmp_path / "pkl_ran"
    (d / "vecnormalize.pkl").write_bytes(pickle.dumps(Payload(marker)))
    (d / "vecnormalize.npz").unlink()
    write_checksums(d)
    load_policy(d)  # the new formats load; the pickle beside them is never read
    assert not marker.exists()
    # an old run (pickles only) is refused
    (d / "model.pt").rename(d / "model.zip")
    with pytest.raises(LoadError, match="pickle-based"):
        load_policy(d)
    assert not marker.exists()


def test_malicious_pth_never_runs_even_with_a_matching_checksum(run: Path, tmp_path: Path) -> None:
    d = _policy_copy(run, tmp_path)
    marker = tmp_path / "pth_ran"
    buf = io.BytesIO()
    th.save({"policy": Payload(marker)}, buf)
    (d / "model.pt").write_bytes(buf.getvalue())
    write_checksums(d)  # the checksum is not what stops it: weights_only is
    with pytest.raises(LoadError, match="cannot be loaded as tensors") as e:
        load_policy(d)
    assert "\n" not in str(e.value)
    assert not marker.exists()


def test_npz_with_objects_is_refused(run: Path, tmp_path: Path) -> None:
    import numpy as np

    d = _policy_copy(run, tmp_path)
    marker = tmp_path / "npz_ran"
    arr = np.empty(1, dtype=object)
    arr[0] = Payload(marker)
    with (d / "vecnormalize.npz").open("wb") as fh:
        np.savez(fh, obs_mean=arr)
    write_checksums(d)
    with pytest.raises(LoadError, match="normalisation file"):
        load_policy(d)
    assert not marker.exists()


def test_trust_pickle_loads_an_old_folder_with_a_warning_and_convert_keeps_its_actions(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    import numpy as np
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from cliffbot_env.envs import CliffDescentEnv
    from train.convert import main as convert

    d = tmp_path / "old"
    d.mkdir()
    venv = VecNormalize(DummyVecEnv([lambda: CliffDescentEnv("default")]))
    venv.obs_rms.mean[:] = np.linspace(-1, 1, 25)  # statistics that change the actions
    venv.obs_rms.var[:] = np.linspace(0.5, 2, 25)
    PPO("MlpPolicy", venv, seed=1, device="cpu").save(d / "model.zip")
    venv.save(str(d / "vecnormalize.pkl"))
    (d / "config.yaml").write_text("algo: ppo\nenv: CliffDescent-v0\n")
    with pytest.raises(LoadError, match="pickle-based"):
        load_policy(d)
    capsys.readouterr()
    old = load_policy(d, trust_pickle=True)
    assert "warning: unpickling" in capsys.readouterr().err
    obs = np.random.default_rng(5).uniform(-2, 2, (16, 25)).astype(np.float32)
    expected = old.predict(obs)[0]
    assert convert([str(d)]) == 0
    assert not (d / "model.zip").exists() and not (d / "vecnormalize.pkl").exists()
    new = load_policy(d)
    assert np.array_equal(new.predict(obs)[0], expected)


# ----------------------------------------------------------------------------- item 4
def test_one_flipped_byte_anywhere_is_detected(run: Path, tmp_path: Path) -> None:
    d = _policy_copy(run, tmp_path)
    for name in ("model.pt", "model.json", "vecnormalize.npz"):
        good = (d / name).read_bytes()
        for pos in (0, len(good) // 2, len(good) - 1):
            flipped = bytearray(good)
            flipped[pos] ^= 0x01
            (d / name).write_bytes(bytes(flipped))
            with pytest.raises(LoadError, match="does not match its checksum"):
                load_policy(d)
        (d / name).write_bytes(good)
    load_policy(d)


def _tree(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_resume_skips_a_corrupt_checkpoint_and_a_failed_resume_writes_nothing(
    run: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    r = tmp_path / "run"
    shutil.copytree(run, r)
    newest, older = checkpoints(r)[:2]
    flipped = bytearray((newest / "state.json").read_bytes())
    flipped[5] ^= 0x01
    (newest / "state.json").write_bytes(bytes(flipped))
    # every checkpoint broken: refused, nothing on disk changes
    (older / "vecnormalize.npz").write_bytes(b"x")
    before = _tree(r)
    capsys.readouterr()
    assert cli.main(["--resume", str(r), "-n", "96", "-v", "0"]) == 2
    err = capsys.readouterr().err
    assert "has no loadable checkpoint" in err and "Traceback" not in err
    assert _tree(r) == before
    # the older one repaired: resume falls back to it with one warning naming the skipped one
    shutil.copy(run / "checkpoints" / older.name / "vecnormalize.npz", older / "vecnormalize.npz")
    assert cli.main(["--resume", str(r), "-n", "96", "-v", "0"]) == 0
    err = capsys.readouterr().err
    warnings = [x for x in err.splitlines() if x.startswith("warning: skipping")]
    assert len(warnings) == 1 and newest.name in warnings[0] and "state.json" in warnings[0]
    final = json.loads((checkpoints(r)[0] / "state.json").read_text())
    assert final["team_steps"] == 96


# ----------------------------------------------------------------------------- item 6
def test_a_second_writer_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "busy"
    with folder_lock(out, "--out"):
        with pytest.raises(FolderBusy, match="in use by another cliffbot process"):
            with folder_lock(out, "--out"):
                pass
        capsys.readouterr()
        assert cli.main(["-n", "32", *TINY, "--out", str(out)]) == 2
        assert "in use by another" in capsys.readouterr().err
        assert [p.name for p in out.iterdir()] == [".cliffbot.lock"]
        from eval.benchmark import main as bench

        with pytest.raises(FolderBusy, match="--out: .* in use by another"):
            bench(["--policies", "random", "--scenarios", "default", "--episodes", "1",
                   "--out", str(out)])  # fmt: skip
        assert [p.name for p in out.iterdir()] == [".cliffbot.lock"]
    with folder_lock(out, "--out"):  # released: the next writer gets it
        pass


def test_eval_refuses_an_old_policy_unless_trust_pickle(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    import os

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from cliffbot_env.envs import CliffDescentEnv
    from eval.benchmark import cli as cliffbot_eval
    from train.modelfiles import TRUST_ENV

    d = tmp_path / "old"
    d.mkdir()
    venv = VecNormalize(DummyVecEnv([lambda: CliffDescentEnv("default")]))
    PPO("MlpPolicy", venv, seed=1, device="cpu").save(d / "model.zip")
    venv.save(str(d / "vecnormalize.pkl"))
    (d / "config.yaml").write_text("algo: ppo\nenv: CliffDescent-v0\n")
    argv = ["--policies", f"ppo:{d}", "--scenarios", "default", "--episodes", "1", "--video",
            "0", "--no-plots", "--no-progress"]  # fmt: skip
    assert cliffbot_eval([*argv, "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "pickle-based" in err and "--trust-pickle" in err
    try:
        assert cliffbot_eval([*argv, "--out", str(tmp_path / "b"), "--trust-pickle"]) == 0
    finally:
        os.environ.pop(TRUST_ENV, None)
    assert "warning: unpickling" in capsys.readouterr().err
    assert (tmp_path / "b" / "episodes.jsonl").exists()
