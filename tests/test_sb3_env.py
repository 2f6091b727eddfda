"""The public loading API: ``baselines.load_agent`` and ``baselines.make_env_for``, and the two
examples of docs/agents.md run verbatim."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import baselines  # noqa: E402
from baselines.agents.learned.loading import MODELS_DIR, LearnedAgent  # noqa: E402
from baselines.harness.episode import run_episode  # noqa: E402
from baselines.harness.stats import wilson_interval  # noqa: E402
from baselines.harness.suites import get_suite  # noqa: E402

DOCS = Path(__file__).resolve().parents[1] / "docs" / "agents.md"


def python_blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(), flags=re.S)


def test_importing_baselines_imports_no_torch():
    code = "import sys, baselines; baselines.load_agent; assert 'torch' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_load_agent_is_the_harness_loader():
    assert (
        baselines.load_agent
        is __import__("baselines.harness.episode").harness.episode.resolve_agent
    )
    assert isinstance(baselines.load_agent("ppo"), LearnedAgent)
    assert isinstance(baselines.load_agent(str(MODELS_DIR / "ppo")), LearnedAgent)
    with pytest.raises(ValueError, match="unknown agent 'nope'"):
        baselines.load_agent("nope")
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        baselines.nope  # noqa: B018


def test_make_env_for_rebuilds_the_training_env_of_a_model(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    env = baselines.make_env_for("ppo", n_envs=2)
    model = PPO.load(MODELS_DIR / "ppo" / "model.zip", device="cpu")
    assert isinstance(env, VecNormalize) and not env.training and not env.norm_reward
    assert env.num_envs == 2
    assert env.observation_space == model.observation_space
    assert env.reset()["camera"].shape == (2, *model.observation_space["camera"].shape)
    env.close()
    with pytest.raises(ValueError, match="does not exist"):
        baselines.make_env_for(tmp_path / "absent")
    run = tmp_path / "run"
    run.mkdir()
    (run / "model.zip").write_bytes((MODELS_DIR / "ppo" / "model.zip").read_bytes())
    (run / "run.json").write_text(
        json.dumps(json.loads((MODELS_DIR / "ppo" / "run.json").read_text()))
    )
    with pytest.raises(ValueError, match="normalisation statistics .* are missing"):
        baselines.make_env_for(run)


def test_the_load_agent_example_runs():
    code = python_blocks(DOCS)[0]
    exec(compile(code, str(DOCS), "exec"), {})


def test_the_plain_sb3_example_reaches_the_card_success_and_agrees_with_the_harness(capsys):
    """Five episodes of the docs' example: the card's success rate lies in their Wilson interval,
    and each episode ends as the harness's own episode on the same seed."""
    code = python_blocks(DOCS)[1]
    exec(compile(code, str(DOCS), "exec"), {})
    successes = int(capsys.readouterr().out.split("/")[0])
    card = json.loads((MODELS_DIR / "ppo" / "card.json").read_text())["evaluation"]
    assert card["suite"] == "standard"
    low, high = wilson_interval(successes, 5)
    assert low <= card["success_rate"] <= high
    suite = get_suite("standard")
    seeds = suite.seeds(5)
    assert seeds == list(range(11_000_000, 11_000_005))
    harness = sum(run_episode("ppo", suite.env_config(), s).metrics["success"] for s in seeds)
    assert harness == successes


def plain_sb3_successes(name: str, seeds) -> list[bool]:
    """Each episode's success of the shipped model ``name`` driven by plain SB3 calls on
    :func:`baselines.make_env_for`'s env (the class named in its run.json; recurrent models carry
    their LSTM state)."""
    import importlib

    run = json.loads((MODELS_DIR / name / "run.json").read_text())
    module, _, cls = run["sb3_class"].rpartition(".")
    model = getattr(importlib.import_module(module), cls).load(
        MODELS_DIR / name / "model.zip", device="cpu"
    )
    env = baselines.make_env_for(name)
    successes = []
    for seed in seeds:
        env.seed(seed)
        obs, done, state, start = env.reset(), False, None, np.ones(1, dtype=bool)
        while not done:
            action, state = model.predict(obs, state=state, episode_start=start, deterministic=True)
            obs, _, dones, infos = env.step(action)
            done, start = dones[0], dones
        successes.append(bool(infos[0]["is_success"]))
    env.close()
    return successes


@pytest.mark.parametrize("name", ["sac", "td3", "recurrent-ppo", "ppo-hybrid", "ppo-hybrid-level2"])
def test_every_shipped_model_reaches_its_card_with_plain_sb3(name):
    card = json.loads((MODELS_DIR / name / "card.json").read_text())["evaluation"]
    suite = get_suite(card["suite"])
    seeds = suite.seeds(5)
    successes = plain_sb3_successes(name, seeds)
    low, high = wilson_interval(sum(successes), len(successes))
    assert low <= card["success_rate"] <= high, successes
    harness = [bool(run_episode(name, suite.env_config(), s).metrics["success"]) for s in seeds]
    assert successes == harness
