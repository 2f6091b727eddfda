"""Tests of baselines.agents.learned.loading: model paths, shipped models, the registry names, bad files."""

import json
import shutil

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from baselines.agents.learned.loading import (  # noqa: E402
    MODELS_DIR,
    SHIPPED_MODELS,
    LearnedAgent,
    load_learned_agent,
    load_shipped_agent,
    model_files,
)
from baselines.agents.registry import available_agents, make_agent  # noqa: E402
from baselines.harness.io import MANIFEST, commit_folder  # noqa: E402
from baselines.training.training import TrainSettings, train  # noqa: E402
from vision_avoid_env import make_config  # noqa: E402
from vision_avoid_env.env import VisionAvoidEnv  # noqa: E402

SHORT = {"task": {"time_limit_factor": 0.05}}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A tiny trained PPO run with normalisation, frame stacking, a best model and checkpoints."""
    root = tmp_path_factory.mktemp("learned")
    entry = {
        "n_timesteps": 256,
        "policy": "MultiInputPolicy",
        "n_envs": 2,
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 1,
        "normalize": True,
        "env_kwargs": SHORT,
        "env_wrapper": [{"baselines.agents.learned.wrappers.FrameStack": {"n_frames": 2}}],
        "policy_kwargs": "dict(net_arch=[8])",
    }
    config = root / "ppo.yaml"
    config.write_text(yaml.safe_dump({"VisionAvoid-v1": entry}))
    settings = TrainSettings(
        "ppo", config=str(config), eval_freq=128, eval_episodes=1, checkpoint_freq=128
    )
    train(settings, root / "run")
    return root / "run"


def _one_line_error(call, match):
    with pytest.raises(ValueError, match=match) as info:
        call()
    assert "\n" not in str(info.value)
    return str(info.value)


def _rollout(policy, config, steps=20):
    env = VisionAvoidEnv(config)
    obs, info = env.reset(seed=10_000_000)
    policy.reset(obs, info)
    actions = []
    for _ in range(steps):
        actions.append(policy.act(obs))
        obs, _, terminated, truncated, info = env.step(actions[-1])
        if terminated or truncated:
            break
    return np.array(actions)


def test_every_model_file_of_a_run_loads_and_acts_deterministically(run_dir):
    config = make_config(SHORT)
    checkpoint = sorted((run_dir / "checkpoints").glob("rl_model_*_steps.zip"))[-1]
    for path in (run_dir, run_dir / "model.zip", run_dir / "best" / "best_model.zip", checkpoint):
        policy = load_learned_agent(path, config)
        assert isinstance(policy, LearnedAgent)
        first = _rollout(policy, config)
        assert first.shape[1] == 2 and np.all(np.abs(first) <= 1.0)
        np.testing.assert_array_equal(_rollout(policy, config), first)
    _, _, stats = model_files(checkpoint)
    assert stats.name.startswith("rl_model_vecnormalize_") and stats.is_file()


def test_missing_paths_give_one_line_errors(tmp_path, run_dir):
    config = make_config()
    _one_line_error(lambda: load_learned_agent(tmp_path / "nope", config), "does not exist")
    _one_line_error(lambda: load_learned_agent(tmp_path, config), "no model.zip")
    lonely = tmp_path / "lonely.zip"
    shutil.copy(run_dir / "model.zip", lonely)
    _one_line_error(lambda: load_learned_agent(lonely, config), "no run.json")


def _recommit(folder):
    """Commit a damaged folder's files anew, so that the loader's own checks are what is tested."""
    names = ("model.zip", "vecnormalize.pkl", "run.json")
    commit_folder(folder, [n for n in names if (folder / n).is_file()])


def test_corrupt_files_give_one_line_errors(tmp_path, run_dir):
    config = make_config()
    bad = tmp_path / "corrupt"
    shutil.copytree(run_dir, bad, ignore=shutil.ignore_patterns("checkpoints", "tb", "best"))
    (bad / "model.zip").write_bytes(b"not a zip file at all")
    _one_line_error(lambda: load_learned_agent(bad, config), "model.zip' does not match manifest")
    (bad / MANIFEST).unlink()
    _one_line_error(lambda: load_learned_agent(bad, config), "has not finished")
    _recommit(bad)
    _one_line_error(lambda: load_learned_agent(bad, config), "cannot load model")
    stats = tmp_path / "stats"
    shutil.copytree(run_dir, stats, ignore=shutil.ignore_patterns("checkpoints", "tb", "best"))
    (stats / "vecnormalize.pkl").unlink()
    _recommit(stats)
    _one_line_error(lambda: load_learned_agent(stats, config), "statistics .* are missing")
    (stats / "vecnormalize.pkl").write_bytes(b"\x80\x04garbage")
    _recommit(stats)
    _one_line_error(lambda: load_learned_agent(stats, config), "cannot load normalisation")
    (stats / "run.json").write_text("{not json")
    _one_line_error(lambda: load_learned_agent(stats, config), "cannot read")


def test_a_model_of_another_algorithm_than_its_record_is_refused(tmp_path):
    """A shipped SAC model under PPO's run.json (a mixed-up folder): SB3 raises a TypeError."""
    mixed = tmp_path / "mixed"
    shutil.copytree(MODELS_DIR / "sac", mixed)
    shutil.copy(MODELS_DIR / "ppo" / "run.json", mixed / "run.json")
    _one_line_error(lambda: load_learned_agent(mixed, make_config()), "cannot load model .* as ppo")


def test_a_model_for_another_env_or_observation_layout_is_refused(tmp_path, run_dir):
    other = tmp_path / "other"
    shutil.copytree(run_dir, other, ignore=shutil.ignore_patterns("checkpoints", "tb", "best"))
    _one_line_error(
        lambda: load_learned_agent(other, make_config(camera={"n_slots": 4})),
        "expects observations",
    )
    record = json.loads((other / "run.json").read_text())
    (other / "run.json").write_text(json.dumps({**record, "env_id": "Pendulum-v1"}))
    _recommit(other)
    _one_line_error(lambda: load_learned_agent(other, make_config()), "not a VisionAvoid env")


def test_registry_lists_the_learned_names_and_explains_an_unshipped_model(tmp_path, run_dir):
    names = available_agents()
    for name in ("ppo", "sac", "td3", "recurrent-ppo", "ppo-hybrid"):
        assert name in names and name in SHIPPED_MODELS
    message = _one_line_error(
        lambda: load_shipped_agent(make_config(), name="sac", models_dir=tmp_path),
        "not shipped yet",
    )
    assert "vision-avoid train --algo sac" in message
    shipped = tmp_path / "ppo"
    shutil.copytree(run_dir, shipped, ignore=shutil.ignore_patterns("checkpoints", "tb", "best"))
    policy = load_shipped_agent(make_config(SHORT), name="ppo", models_dir=tmp_path)
    assert _rollout(policy, make_config(SHORT)).shape[1] == 2


@pytest.mark.parametrize(
    "name", [n for n in SHIPPED_MODELS if (MODELS_DIR / n / "model.zip").is_file()]
)
def test_shipped_models_load_by_name_act_and_have_a_card(name):
    policy = make_agent(name, make_config())
    actions = _rollout(policy, make_config(), steps=50)
    assert np.all(np.isfinite(actions)) and np.all(np.abs(actions) <= 1.0)
    card = json.loads((MODELS_DIR / name / "card.json").read_text())
    for key in ("algorithm", "env_id", "timesteps", "seed", "wall_time_s", "versions", "reproduce"):
        assert key in card, key
    assert (MODELS_DIR / name / "model.zip").stat().st_size < 5_000_000


@pytest.mark.slow
@pytest.mark.parametrize(
    "name", [n for n in SHIPPED_MODELS if (MODELS_DIR / n / "model.zip").is_file()]
)
def test_card_numbers_are_reproduced_by_vision_avoid_evaluate(name, tmp_path):
    """``vision-avoid evaluate --policy <name> --suite standard`` gives the card's rates."""
    import subprocess
    import sys

    card = json.loads((MODELS_DIR / name / "card.json").read_text())["evaluation"]
    out = tmp_path / name
    cmd = [sys.executable, "-m", "baselines.commands.cli", "evaluate", "--policy", name]
    cmd += ["--suite", "standard", "--episodes", str(card["episodes"]), "--out", str(out)]
    subprocess.run(cmd, check=True, capture_output=True)
    summary = json.loads((out / "summary.json").read_text())
    for rate in ("success", "collision"):
        low, high = card[f"{rate}_ci95"]
        assert low <= summary[f"{rate}_rate"] <= high, (rate, summary[f"{rate}_rate"], card)
