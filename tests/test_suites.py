"""Suites: the shipped file validates, seed blocks are disjoint from training and each other, bad
entries give one-line errors naming the key."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from baselines.agents.learned.loading import SHIPPED_MODELS
from baselines.harness.suites import (
    DEFAULT_SUITES_FILE,
    SEED_BLOCK,
    TRAINING_SEED_LIMIT,
    Suite,
    check_seed_range,
    get_suite,
    load_suites,
    parse_suites,
)
from vision_avoid_env import VisionAvoidEnv
from vision_avoid_env.config import ConfigError

REQUIRED = ("paper", "standard", "dense", "noisy", "blackout", "narrow-fov", "mismatch", "oversize")


def minimal(**suite):
    entry = {"description": "x", "episodes": 3, "seed_start": 20_000_000, **suite}
    return {"suites": {"tiny": entry}}


@pytest.fixture(scope="module")
def suites():
    return load_suites()


def test_required_suites_exist_with_their_settings(suites):
    assert set(REQUIRED) <= set(suites)
    cfg = {name: suites[name].env_config() for name in REQUIRED}
    assert cfg["paper"].scenario.kind == "paper"
    assert suites["paper"].episodes == 20
    assert (cfg["standard"].scenario.n_obstacles_min, cfg["standard"].scenario.n_obstacles_max) == (
        1,
        4,
    )
    assert cfg["standard"].camera.noise.level == 0.01
    assert (cfg["standard"].camera.dropout.period, cfg["standard"].camera.dropout.fraction) == (
        2.0,
        0.1,
    )
    assert (cfg["dense"].scenario.n_obstacles_min, cfg["dense"].scenario.n_obstacles_max) == (6, 8)
    assert cfg["noisy"].camera.noise.level == 0.05
    assert cfg["blackout"].camera.dropout.kind == "markov"
    assert cfg["blackout"].camera.dropout.loss_fraction == pytest.approx(0.3)
    assert cfg["narrow-fov"].camera.fov_deg == 60.0
    assert cfg["mismatch"].camera.geometry == "circle"
    assert suites["mismatch"].agent_config().camera.geometry == "paper"
    assert cfg["oversize"].scenario.oversize_probability > 0.0
    for name in REQUIRED:
        if name != "mismatch":
            assert suites[name].agent_config() == cfg[name]


def test_seed_blocks_are_disjoint_and_above_training(suites):
    blocks = sorted((s.seed_start, s.seed_start + SEED_BLOCK) for s in suites.values())
    assert blocks[0][0] >= 10 * TRAINING_SEED_LIMIT
    for (_, end), (start, _) in zip(blocks[:-1], blocks[1:]):
        assert end <= start


def test_seeds_and_shift(suites):
    s = suites["standard"]
    assert s.seeds() == list(range(s.seed_start, s.seed_start + s.episodes))
    assert s.seeds(3, shift=100) == [s.seed_start + 100, s.seed_start + 101, s.seed_start + 102]
    assert s.seeds(1, shift=SEED_BLOCK - 1) == [s.seed_start + SEED_BLOCK - 1]
    with pytest.raises(ValueError, match="exceeds"):
        s.seeds(2, shift=SEED_BLOCK - 1)
    for episodes, shift, match in ((0, 0, "episodes"), (3, -1, "seed"), (2.5, 0, "episodes")):
        with pytest.raises(ValueError, match=match):
            check_seed_range(episodes, shift)


@pytest.mark.parametrize("name", REQUIRED)
def test_every_suite_resets_deterministically(suites, name):
    env = VisionAvoidEnv(suites[name].env_config())
    seed = suites[name].seeds(1)[0]
    obs_a, info_a = env.reset(seed=seed)
    obs_b, info_b = env.reset(seed=seed)
    assert (obs_a["camera"] == obs_b["camera"]).all()
    assert (info_a["privileged"]["centres"] == info_b["privileged"]["centres"]).all()
    if name == "dense":
        assert 6 <= info_a["privileged"]["radii"].size <= 8


def test_paper_suite_varies_noise_and_dropout_phase_with_the_seed(suites):
    suite = suites["paper"]
    env = VisionAvoidEnv(suite.env_config())
    streams = []
    for seed in suite.seeds(2):
        obs, _ = env.reset(seed=seed)
        rows = []
        for _ in range(120):  # 1 m/s straight on: obstacle 1 at (8, 1) enters the 5 m range
            obs, *_ = env.step([0.0, 0.0])
            rows.append(obs["camera"].reshape(-1, 5)[0])
        streams.append(np.array(rows))
    a, b = streams
    seen = (a[:, 0] == 1) & (b[:, 0] == 1)
    assert seen.sum() > 10
    assert np.all(a[seen, 1] != b[seen, 1])  # noise on alpha differs frame by frame
    assert (a[:, 0] != b[:, 0]).any()  # drop-out frames differ (phase)


def test_unknown_suite_and_shipped_file_round_trip(suites):
    with pytest.raises(ValueError, match="unknown suite 'nope'.*standard"):
        get_suite("nope", suites)
    data = yaml.safe_load(DEFAULT_SUITES_FILE.read_text())
    assert set(parse_suites(data)) == set(suites)


@pytest.mark.parametrize(
    "doc,match",
    [
        (minimal(epsiodes=3), "suite 'tiny': unknown key 'epsiodes'"),
        (minimal(env={"camera": {"fov": 60}}), "suite 'tiny'.*'camera.fov'"),
        (minimal(env={"camera": {"fov_deg": -5}}), "suite 'tiny'.*camera.fov_deg"),
        (minimal(agent={"task": {"l_maxx": 2}}), "suite 'tiny'.*'task.l_maxx'"),
        (minimal(seed_start=5), "seed_start"),
        (minimal(seed_start=10_000_001), "seed_start"),
        (minimal(episodes=0), "episodes"),
        (minimal(episodes="many"), "episodes"),
        (minimal(env=[1, 2]), "'env' must be a mapping"),
        ({"suites": {"tiny": {"description": "x", "episodes": 3}}}, "missing key 'seed_start'"),
        ({"suite": {}}, "unknown key 'suite'"),
        ({"suites": {}}, "non-empty"),
        ([1, 2], "mapping"),
    ],
)
def test_bad_entries_give_one_line_errors(doc, match):
    with pytest.raises(ConfigError, match=match) as err:
        parse_suites(doc)
    assert "\n" not in str(err.value)


def test_shared_seed_block_is_rejected():
    doc = minimal()
    doc["suites"]["other"] = dict(doc["suites"]["tiny"])
    with pytest.raises(ConfigError, match="share seed_start"):
        parse_suites(doc)


def test_unreadable_and_malformed_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read suites file"):
        load_suites(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("suites: {tiny: [\n")
    with pytest.raises(ConfigError, match="malformed YAML"):
        load_suites(bad)


def test_suite_object_builds_configs():
    s = Suite("t", "d", 2, 30_000_000, {"camera": {"fov_deg": 90.0}}, {"task": {"l_max": 3.0}})
    assert s.env_config().camera.fov_deg == 90.0
    assert s.env_config().task.l_max == 2.0
    assert s.agent_config().task.l_max == 3.0
    assert s.agent_config().camera.fov_deg == 90.0


def test_the_wheel_carries_the_configs_and_models(tmp_path):
    """``pip install .`` (a wheel, not the editable checkout) must find suites, hyperparameters
    and shipped models: the wheel holds configs/ as baselines/configs. Built from a copy of the
    sources, so that no earlier build/ folder can supply a file."""
    import shutil
    import subprocess
    import sys
    import zipfile

    root = Path(__file__).resolve().parents[1]
    source = tmp_path / "src"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(root / name, source / name)
    for name in ("configs", "vision_avoid_env", "baselines"):
        shutil.copytree(root / name, source / name, ignore=shutil.ignore_patterns("__pycache__"))
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q"]
        + ["-w", str(tmp_path), str(source)],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for path in sorted(root.glob("configs/**/*.yaml")):
        assert f"baselines/{path.relative_to(root).as_posix()}" in names
    for model in SHIPPED_MODELS:
        assert f"baselines/models/{model}/model.zip" in names
    # pyproject lists the packages by hand (for the configs mapping): a new one must be added there.
    for init in sorted(root.glob("*/**/__init__.py")):
        if init.parts[len(root.parts)] in ("vision_avoid_env", "baselines"):
            assert init.relative_to(root).as_posix() in names
