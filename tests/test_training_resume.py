"""A training stopped at any moment and resumed ends bit for bit where the undisturbed run ends:
the same parameters, optimiser state, normalisation statistics and validation curve."""

import json
import pickle
import shlex
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
import torch  # noqa: E402
import yaml  # noqa: E402

from baselines.training import training  # noqa: E402
from baselines.training.checkpoints import latest_checkpoint  # noqa: E402

#: Tiny runs of every algorithm (a few hundred timesteps, 2 envs, 128-step checkpoints).
ENTRIES = {
    "ppo": {"policy": "MultiInputPolicy", "n_steps": 32, "batch_size": 32, "n_epochs": 2,
            "env_wrapper": [{"baselines.learned.wrappers.FrameStack": {"n_frames": 2, "stride": 3}}]},
    "recurrent-ppo": {"policy": "MultiInputLstmPolicy", "n_steps": 32, "batch_size": 32,
                      "n_epochs": 1, "policy_kwargs": "dict(lstm_hidden_size=8, net_arch=[8])"},
    "sac": {"policy": "MultiInputPolicy", "learning_starts": 100, "buffer_size": 2000,
            "batch_size": 16, "train_freq": 2},
    "td3": {"policy": "MultiInputPolicy", "learning_starts": 100, "buffer_size": 2000,
            "batch_size": 16, "train_freq": 2, "noise_type": "normal", "noise_std": 0.1},
}  # fmt: skip


def settings(tmp_path, algo="ppo", timesteps=448, **overrides):
    entry = {"n_timesteps": timesteps, "n_envs": 2, "normalize": True,
             "policy_kwargs": "dict(net_arch=[8])",
             "env_kwargs": {"task": {"time_limit_factor": 0.05}}, **ENTRIES[algo]}  # fmt: skip
    if overrides.get("vec_env") == "batched":  # the batched env takes no gym wrappers
        entry.pop("env_wrapper", None)
    config = tmp_path / f"{algo}.yaml"
    config.write_text(yaml.safe_dump({"VisionAvoid-v1": entry}))
    options = {"config": str(config), "eval_freq": 96, "eval_episodes": 2,
               "checkpoint_freq": 128, **overrides}  # fmt: skip
    return training.TrainSettings(algo, **options)


def interrupt_at(steps: int):
    from stable_baselines3.common.callbacks import BaseCallback

    class InterruptAt(BaseCallback):
        def _on_step(self):
            if self.num_timesteps >= steps:
                raise KeyboardInterrupt
            return True

    return InterruptAt()


def final_state(out):
    """The final model's parameters and optimiser state, the normalisation statistics and the
    validation curve of the run in ``out``."""
    from baselines.agents.learned.loading import algo_class

    record = json.loads((out / "run.json").read_text())
    model = algo_class(record["algo"]).load(out / "model.zip", device="cpu")
    with open(out / "vecnormalize.pkl", "rb") as fh:
        normalize = pickle.load(fh)
    stats = [normalize.obs_rms[key] for key in sorted(normalize.obs_rms)] + [normalize.ret_rms]
    stats = [(s.mean, s.var, s.count) for s in stats]
    return model.get_parameters(), stats, record["validation"]


def assert_identical(a, b):
    params_a, stats_a, curve_a = a
    params_b, stats_b, curve_b = b
    assert params_a.keys() == params_b.keys()
    for name in params_a:  # the policy's state dict and each optimiser's
        flat_a, flat_b = _tensors(params_a[name]), _tensors(params_b[name])
        assert len(flat_a) == len(flat_b), name
        assert all(torch.equal(x, y) for x, y in zip(flat_a, flat_b)), name
    for (mean_a, var_a, count_a), (mean_b, var_b, count_b) in zip(stats_a, stats_b, strict=True):
        assert np.array_equal(mean_a, mean_b) and np.array_equal(var_a, var_b)
        assert count_a == count_b
    assert curve_a == curve_b


def _tensors(tree):
    if isinstance(tree, torch.Tensor):
        return [tree]
    if isinstance(tree, dict):
        return [t for key in sorted(tree, key=str) for t in _tensors(tree[key])]
    if isinstance(tree, (list, tuple)):
        return [t for item in tree for t in _tensors(item)]
    return [torch.tensor(tree)] if isinstance(tree, (int, float)) else []


@pytest.mark.parametrize(
    "algo, vec_env, stop",
    [("ppo", "dummy", 200), ("ppo", "batched", 330), ("recurrent-ppo", "dummy", 290),
     ("sac", "dummy", 270), ("td3", "dummy", 170)],
)  # fmt: skip
def test_a_stopped_and_resumed_training_is_bit_identical(tmp_path, algo, vec_env, stop):
    run = settings(tmp_path, algo, vec_env=vec_env)
    training.train(run, tmp_path / "clean")
    with pytest.raises(KeyboardInterrupt):
        training.train(run, tmp_path / "stopped", callback=interrupt_at(stop))
    assert latest_checkpoint(tmp_path / "stopped" / "checkpoints") < stop
    training.train(run, tmp_path / "stopped", resume=True)
    assert_identical(final_state(tmp_path / "clean"), final_state(tmp_path / "stopped"))


def cli_train(run: training.TrainSettings, out) -> list[str]:
    """The ``vision-avoid train`` command line of ``run``, as a subprocess."""
    words = shlex.split(training.train_command(run, out))[1:]
    return [sys.executable, "-m", "baselines.commands.cli", *words, "--no-progress"]


@pytest.mark.slow
@pytest.mark.parametrize("vec_env, sig", [("dummy", signal.SIGKILL), ("subproc", signal.SIGTERM)])
def test_a_killed_and_resumed_training_is_bit_identical(tmp_path, vec_env, sig):
    """Killed at an arbitrary moment after its first checkpoint (not aligned with it)."""
    run = settings(tmp_path, "ppo", timesteps=1024, vec_env=vec_env)
    subprocess.run(cli_train(run, tmp_path / "clean"), check=True, capture_output=True)
    cmd = cli_train(run, tmp_path / "killed")
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline and latest_checkpoint(tmp_path / "killed" / "checkpoints") is None:
        time.sleep(0.05)
    time.sleep(0.7)
    proc.send_signal(sig)
    proc.wait(timeout=60)
    assert not (tmp_path / "killed" / "model.zip").exists()  # killed before the end
    subprocess.run([*cmd, "--resume"], check=True, capture_output=True, timeout=300)
    record = json.loads((tmp_path / "killed" / "run.json").read_text())
    assert record["sessions"][-1]["resumed_from_checkpoint"]
    assert_identical(final_state(tmp_path / "clean"), final_state(tmp_path / "killed"))
