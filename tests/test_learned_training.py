"""Tests of baselines.training.training and ``vision-avoid train``: short runs of every algorithm,
reloading, the observation pipeline of a loaded model, checkpoints and ``--resume``."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")

from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402

from baselines.agents.learned.loading import load_learned_agent  # noqa: E402
from baselines.agents.learned.wrappers import make_transforms  # noqa: E402
from baselines.commands.cli import main  # noqa: E402
from baselines.training.checkpoints import checkpoint_files, latest_checkpoint  # noqa: E402
from baselines.training.training import (  # noqa: E402
    CONFIG_DIR,
    LinearSchedule,
    TrainSettings,
    make_vec_env,
    parse_literal,
    read_hyperparams,
    resolve_hyperparams,
    train,
    train_command,
)
from vision_avoid_env import make_config  # noqa: E402
from vision_avoid_env.env import VisionAvoidEnv  # noqa: E402

#: Short episodes (a time limit of 5% of the nominal traversal) keep the evaluations cheap.
SHORT = {"task": {"time_limit_factor": 0.05}}
FRAMES = [{"baselines.agents.learned.wrappers.FrameStack": {"n_frames": 2, "stride": 3}}]
TINY = {
    "ppo": {
        "policy": "MultiInputPolicy",
        "n_envs": 2,
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 2,
        "learning_rate": "lin_3e-4",
        "policy_kwargs": "dict(net_arch=[16], activation_fn=nn.ReLU)",
        "env_wrapper": FRAMES,
        "normalize": True,
    },
    "sac": {
        "policy": "MultiInputPolicy",
        "learning_starts": 64,
        "buffer_size": 2000,
        "batch_size": 32,
        "policy_kwargs": "dict(net_arch=[16])",
        "env_wrapper": FRAMES,
        "normalize": "dict(norm_obs=True, norm_reward=False)",
    },
    "td3": {
        "policy": "MultiInputPolicy",
        "learning_starts": 64,
        "buffer_size": 2000,
        "batch_size": 32,
        "noise_type": "normal",
        "noise_std": 0.2,
        "train_freq": [1, "step"],
        "policy_kwargs": "dict(net_arch=[16])",
        "env_wrapper": FRAMES,
    },
    "recurrent-ppo": {
        "policy": "MultiInputLstmPolicy",
        "n_envs": 2,
        "n_steps": 32,
        "batch_size": 32,
        "n_epochs": 2,
        "policy_kwargs": "dict(lstm_hidden_size=8, net_arch=[8])",
        "normalize": True,
    },
}


def tiny_config(tmp_path: Path, algo: str, n_timesteps=256, **extra) -> str:
    entry = {"n_timesteps": n_timesteps, "env_kwargs": SHORT, **TINY[algo], **extra}
    path = tmp_path / f"{algo}.yaml"
    path.write_text(yaml.safe_dump({"VisionAvoid-v1": entry}))
    return str(path)


def settings(tmp_path, algo, **kwargs):
    config = tiny_config(tmp_path, algo, **kwargs.pop("config_extra", {}))
    defaults = {"eval_freq": 0, "checkpoint_freq": 128}
    return TrainSettings(algo, config=config, **{**defaults, **kwargs})


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3", "recurrent-ppo"])
def test_each_algorithm_trains_saves_reloads_and_acts(tmp_path, algo):
    out = tmp_path / "run"
    record = train(settings(tmp_path, algo), out)
    assert record["status"] == "complete" and record["final_timesteps"] >= 256
    assert (out / "model.zip").is_file()
    assert (out / "vecnormalize.pkl").is_file() == (algo != "td3")
    ckpt = out / "checkpoints"
    steps = latest_checkpoint(ckpt)
    assert steps is not None and steps >= 128
    has_buffer = checkpoint_files(ckpt, steps)["replay_buffer"].is_file()
    assert has_buffer == (algo in ("sac", "td3"))
    on_disk = json.loads((out / "run.json").read_text())
    assert on_disk["sessions"][0]["end_timesteps"] == record["final_timesteps"]
    assert on_disk["versions"]["stable-baselines3"]

    config = make_config(SHORT)
    policy = load_learned_agent(out, config)
    env = VisionAvoidEnv(config)
    obs, info = env.reset(seed=10_000_000)
    policy.reset(obs, info)
    for _ in range(30):
        action = policy.act(obs)
        assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break


def test_batched_vec_env_trains_and_refuses_wrappers(tmp_path):
    pytest.importorskip("vision_avoid_env.vector_env")
    run = settings(tmp_path, "recurrent-ppo", vec_env="batched", eval_freq=128, eval_episodes=1)
    record = train(run, tmp_path / "run")
    assert record["status"] == "complete" and record["validation"]["episodes"] == 1
    assert load_learned_agent(tmp_path / "run", make_config(SHORT)).recurrent
    with pytest.raises(ValueError, match="batched does not support env_wrapper"):
        train(settings(tmp_path, "ppo", vec_env="batched"), tmp_path / "wrapped")


@pytest.mark.parametrize("algo", ["ppo", "recurrent-ppo"])
def test_loaded_policy_acts_exactly_as_the_model_on_the_training_pipeline(tmp_path, algo):
    """The agent's replayed transforms + frozen normalisation = SB3's wrapped, normalised env."""
    from stable_baselines3.common.vec_env import VecNormalize

    extra = {}
    if algo == "ppo":
        extra = {"env_wrapper": ["baselines.agents.learned.wrappers.HybridEstimates", *FRAMES]}
    out = tmp_path / "run"
    train(settings(tmp_path, algo, config_extra=extra, timesteps=128), out)
    policy = load_learned_agent(out, make_config(SHORT))
    model = policy.model

    hp = resolve_hyperparams(read_hyperparams(tmp_path / f"{algo}.yaml", "VisionAvoid-v1"))
    venv = VecNormalize.load(
        str(out / "vecnormalize.pkl"), make_vec_env("VisionAvoid-v1", hp, 1, 0)
    )
    venv.training = False
    raw = VisionAvoidEnv(make_config(SHORT))
    venv.seed(10_000_001)
    wrapped_obs = venv.reset()
    obs, info = raw.reset(seed=10_000_001)
    policy.reset(obs, info)
    state, start = None, np.array([True])
    for _ in range(40):
        expected, state = model.predict(
            wrapped_obs, state=state, episode_start=start, deterministic=True
        )
        action = policy.act(obs)
        np.testing.assert_array_equal(action, expected[0])
        wrapped_obs, _, done, _ = venv.step(expected)
        obs, _, terminated, truncated, info = raw.step(action)
        assert done[0] == (terminated or truncated)
        if done[0]:
            break
        start = np.array([False])
    venv.close()


class Interrupt(BaseCallback):
    """Raise KeyboardInterrupt (a Ctrl-C) once ``at`` timesteps are reached."""

    def __init__(self, at):
        super().__init__()
        self.at = at

    def _on_step(self):
        if self.num_timesteps >= self.at:
            raise KeyboardInterrupt
        return True


class StartProbe(BaseCallback):
    """Record the model's state when (resumed) training starts."""

    def _on_training_start(self):
        self.timesteps = self.model.num_timesteps
        self.params = {k: v.clone() for k, v in self.model.policy.state_dict().items()}
        buffer = getattr(self.model, "replay_buffer", None)
        self.buffer_size = None if buffer is None else buffer.size()

    def _on_step(self):
        return True


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_resume_after_interruption_continues_from_the_newest_checkpoint(tmp_path, algo):
    import torch

    algo_cls = {"ppo": "PPO", "sac": "SAC"}[algo]
    run = settings(tmp_path, algo, timesteps=768, checkpoint_freq=256, eval_freq=256)
    run = TrainSettings(**{**run.__dict__, "eval_episodes": 1})
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        train(run, out, callback=Interrupt(600))
    assert latest_checkpoint(out / "checkpoints") == 512
    assert json.loads((out / "run.json").read_text())["status"] == "interrupted"

    probe = StartProbe()
    record = train(run, out, resume=True, callback=probe)
    assert probe.timesteps == 512  # from the checkpoint, not from scratch
    import stable_baselines3

    saved = getattr(stable_baselines3, algo_cls).load(
        checkpoint_files(out / "checkpoints", 512)["model"], device="cpu"
    )
    for key, value in saved.policy.state_dict().items():
        assert torch.equal(probe.params[key], value), key
    if algo == "sac":
        # The replay buffer came back with the checkpoint: taken at a rollout's start, a
        # checkpoint at 512 steps holds all 512 transitions before it.
        assert probe.buffer_size == 512
    first, second = record["sessions"]
    assert first["start_timesteps"] == 0 and first["end_timesteps"] >= 600
    assert second["start_timesteps"] == 512 and second["resumed_from_checkpoint"]
    assert 768 <= record["final_timesteps"] < 768 + 128
    assert record["status"] == "complete"
    # One TensorBoard run and one evaluation log across both sessions.
    assert [p.name for p in (out / "tb").iterdir()] == ["run_1"]
    with np.load(out / "eval" / "evaluations.npz") as log:
        assert log["timesteps"].tolist() == [256, 512, 768]
        assert log["successes"].shape == (3, 1)
    assert (out / "best" / "best_model.zip").is_file()
    assert (out / "best" / "vecnormalize.pkl").is_file()


def test_resume_refuses_other_settings_and_a_second_run_refuses_the_folder(tmp_path):
    run = settings(tmp_path, "ppo", timesteps=128)
    out = tmp_path / "run"
    train(run, out)
    with pytest.raises(ValueError, match="already holds a run"):
        train(run, out)
    with pytest.raises(ValueError, match="complete"):
        train(run, out, resume=True)
    record = json.loads((out / "run.json").read_text())
    (out / "run.json").write_text(json.dumps({**record, "status": "interrupted"}))
    with pytest.raises(ValueError, match="seed"):
        train(TrainSettings(**{**run.__dict__, "seed": 1}), out, resume=True)
    with pytest.raises(ValueError, match="nothing to resume"):
        train(run, tmp_path / "empty", resume=True)


def test_train_cli_runs_and_bad_input_is_one_line(tmp_path, capsys):
    config = tiny_config(tmp_path, "ppo")
    out = tmp_path / "cli"
    argv = ["train", "--algo", "ppo", "--config", config, "--timesteps", "128", "--eval-freq", "0"]
    assert main([*argv, "--no-progress", "--out", str(out)]) == 0
    assert "trained" in capsys.readouterr().out
    record = json.loads((out / "run.json").read_text())
    assert record["command"].startswith("vision-avoid train --algo ppo --config ")
    assert "--timesteps 128 --seed 0" in record["command"]
    assert (
        main(["train", "--algo", "ppo", "--config", str(tmp_path / "nope.yaml"), "--out", "x"]) == 2
    )
    err = capsys.readouterr().err
    assert "cannot read hyperparameter file" in err and err.count("\n") == 1
    assert main([*argv, "--env", "CartPole-v1", "--out", str(tmp_path / "y")]) == 2
    assert "no entry 'CartPole-v1'" in capsys.readouterr().err


def test_train_command_reproduces_the_settings_and_leaves_file_values_out():
    settings = TrainSettings("sac", seed=3, eval_freq=25000)
    assert train_command(settings, "runs/x") == (
        "vision-avoid train --algo sac --seed 3 --eval-freq 25000 --out runs/x"
    )
    settings = TrainSettings("ppo", timesteps=800000, n_envs=4)
    command = train_command(settings, "runs/y")
    assert "--timesteps 800000" in command and "--n-envs 4" in command and "None" not in command


def test_parse_literal_reads_rl_zoo_strings_without_executing_them():
    import torch.nn as nn

    value = parse_literal(
        "dict(net_arch=dict(pi=[64, 64], vf=[32]), activation_fn=nn.ReLU, x=-1.5)"
    )
    assert value == {"net_arch": {"pi": [64, 64], "vf": [32]}, "activation_fn": nn.ReLU, "x": -1.5}
    assert parse_literal("th.nn.Tanh") is nn.Tanh
    for bad in ("__import__('os').system('true')", "nn.functional", "open('f')", "1 +"):
        with pytest.raises(ValueError):
            parse_literal(bad)


def test_resolve_hyperparams_follows_rl_zoo_conventions():
    hp = resolve_hyperparams(
        {
            "n_timesteps": 1e5,
            "policy": "MultiInputPolicy",
            "n_envs": 4,
            "normalize": "dict(norm_obs=True, norm_reward=False)",
            "gamma": 0.98,
            "learning_rate": "lin_1e-3",
            "train_freq": [4, "step"],
        }
    )
    assert hp.n_timesteps == 100_000 and hp.n_envs == 4
    assert hp.normalize == {"norm_obs": True, "norm_reward": False, "gamma": 0.98}
    schedule = hp.algo_kwargs["learning_rate"]
    assert isinstance(schedule, LinearSchedule) and schedule(0.5) == pytest.approx(5e-4)
    assert hp.algo_kwargs["train_freq"] == (4, "step") and "n_envs" not in hp.algo_kwargs
    with pytest.raises(ValueError, match="frame_stack"):
        resolve_hyperparams({"n_timesteps": 1, "policy": "MlpPolicy", "frame_stack": 4})
    with pytest.raises(ValueError, match="missing required key 'policy'"):
        resolve_hyperparams({"n_timesteps": 1})
    with pytest.raises(ValueError, match="lin_"):
        resolve_hyperparams({"n_timesteps": 1, "policy": "P", "learning_rate": "exp_3"})


@pytest.mark.parametrize("name", ["ppo", "ppo-hybrid", "sac", "td3", "recurrent-ppo"])
def test_shipped_hyperparameter_files_resolve_for_both_env_ids(name):
    config = make_config()
    space = VisionAvoidEnv(config).observation_space
    for env_id in ("VisionAvoid-v1", "VisionAvoidPaper-v1"):
        hp = resolve_hyperparams(read_hyperparams(CONFIG_DIR / f"{name}.yaml", env_id))
        assert hp.policy.startswith("MultiInput")
        make_transforms([{n: k} for n, k in hp.env_wrapper], config, space)


@pytest.mark.slow
def test_rl_zoo_trains_with_the_shipped_ppo_config(tmp_path):
    """The README's rl-zoo3 command, shortened to 2,000 steps."""
    pytest.importorskip("rl_zoo3")
    root = CONFIG_DIR.parents[1]
    cmd = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        "ppo",
        "--env",
        "VisionAvoid-v1",
        "--gym-packages",
        "vision_avoid_env",
        "-conf",
        str(CONFIG_DIR / "ppo.yaml"),
        "-n",
        "2000",
        "--n-eval-envs",
        "1",
        "--eval-freq",
        "1000",
        "--eval-episodes",
        "1",
        "--env-kwargs",
        "task:dict(time_limit_factor=0.05)",
        "-f",
        str(tmp_path),
        "--seed",
        "1",
    ]
    subprocess.run(cmd, check=True, cwd=root, timeout=600, capture_output=True)
    run_dir = tmp_path / "ppo" / "VisionAvoid-v1_1"
    assert (run_dir / "VisionAvoid-v1.zip").is_file()
    assert (run_dir / "VisionAvoid-v1" / "vecnormalize.pkl").is_file()
    enjoy = [sys.executable, "-m", "rl_zoo3.enjoy", "--algo", "ppo", "--env", "VisionAvoid-v1"]
    enjoy += ["--gym-packages", "vision_avoid_env", "-f", str(tmp_path), "--exp-id", "1"]
    enjoy += ["-n", "200", "--no-render"]
    subprocess.run(enjoy, check=True, cwd=root, timeout=300, capture_output=True)


def test_the_default_eval_freq_evaluates_a_run_at_least_five_times(tmp_path):
    from baselines.training.training import MAX_EVAL_FREQ, MIN_EVALUATIONS

    assert MIN_EVALUATIONS == 5
    assert TrainSettings("ppo").evaluation_interval(800_000) == MAX_EVAL_FREQ == 50_000
    assert TrainSettings("ppo").evaluation_interval(100_000) == 20_000
    assert TrainSettings("ppo").evaluation_interval(3) == 1
    assert TrainSettings("ppo", eval_freq=0).evaluation_interval(100_000) == 0
    assert TrainSettings("ppo", eval_freq=7).evaluation_interval(100_000) == 7
    with pytest.raises(ValueError, match="eval_freq"):
        TrainSettings("ppo", eval_freq=-1)
    out = tmp_path / "run"
    train(settings(tmp_path, "ppo", eval_freq=None, eval_episodes=1), out)  # 256 timesteps
    evaluated = np.load(out / "eval" / "evaluations.npz")["timesteps"]
    assert len(evaluated) >= MIN_EVALUATIONS
    assert (out / "best" / "best_model.zip").is_file()
