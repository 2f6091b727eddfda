"""Configuration: defaults, validation errors naming the key and range, YAML presets."""

import pytest

import baselines
import vision_avoid_env
from vision_avoid_env.config import ConfigError, EnvConfig, describe, load_config, make_config

CONFIGS = str(baselines.CONFIGS / "env")


def test_defaults_are_the_paper_settings():
    cfg = make_config()
    assert cfg.dt == 0.05
    assert (cfg.camera.sensor_range, cfg.task.safety_distance) == (5.0, 1.0)
    assert (cfg.task.l_min, cfg.task.l_max) == (0.5, 2.0)
    assert (cfg.camera.noise.model, cfg.camera.noise.level) == ("uniform", 0.01)
    assert (cfg.camera.dropout.kind, cfg.camera.dropout.period, cfg.camera.dropout.fraction) == (
        "periodic",
        2.0,
        0.1,
    )


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"camera": {"sensor_range": -1}}, "camera.sensor_range.*out of range"),
        ({"camera": {"sensor_rang": 6}}, "unknown config key 'camera.sensor_rang'"),
        ({"bogus": 1}, "unknown config key 'bogus'"),
        ({"dt": "fast"}, "'dt' must be a number"),
        ({"dt": float("nan")}, "'dt' must be finite"),
        ({"camera": {"noise": {"model": "laplace"}}}, "camera.noise.model.*one of"),
        ({"camera": {"occlusion": "yes"}}, "camera.occlusion.*true or false"),
        ({"camera": {"n_slots": 2.5}}, "camera.n_slots.*integer"),
        ({"camera": 5}, "'camera' is a section"),
        ({"task": {"l_min": 3.0}}, "l_min must not exceed task.l_max"),
        ({"camera": {"sensor_range": 0.5}}, "sensor_range must exceed task.safety_distance"),
        ({"robot": {"v_min": 3.0}}, "v_min must be below"),
        ({"robot": {"nominal_speed": 2.5}}, "nominal_speed must lie between"),
        (
            {
                "dt": 0.1,
                "camera": {
                    "dropout": {"kind": "markov", "loss_fraction": 0.75, "mean_burst": 0.25}
                },
            },
            "loss probability of 1.2 per frame",
        ),
        ({"scenario": {"n_obstacles_min": 5}}, "n_obstacles_min must not exceed"),
    ],
)
def test_bad_values_raise_one_clear_error(overrides, message):
    with pytest.raises(ConfigError, match=message):
        make_config(overrides)


def test_replace_and_round_trip():
    cfg = make_config(camera={"fov_deg": 60})
    assert cfg.camera.fov_deg == 60.0 and isinstance(cfg.camera.fov_deg, float)
    assert make_config(cfg.to_dict()) == cfg
    assert cfg.replace(dt=0.01).dt == 0.01 and cfg.replace(dt=0.01).camera.fov_deg == 60.0


def test_every_parameter_documented_with_unit():
    rows = describe()
    assert len(rows) > 40
    for key, _default, unit, doc in rows:
        assert unit and doc, key


def test_yaml_presets_match_registered_ids():
    assert load_config(f"{CONFIGS}/paper.yaml") == make_config(
        vision_avoid_env.ENV_IDS["VisionAvoidPaper-v1"]
    )
    assert load_config(f"{CONFIGS}/standard.yaml") == make_config(
        vision_avoid_env.ENV_IDS["VisionAvoid-v1"]
    )
    assert load_config(f"{CONFIGS}/paper.yaml") != EnvConfig()


def test_yaml_errors(tmp_path):
    with pytest.raises(ConfigError, match="cannot read config file"):
        load_config(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("camera: {sensor_range: [1, 2\n")
    with pytest.raises(ConfigError, match="malformed YAML"):
        load_config(bad)
    listy = tmp_path / "list.yaml"
    listy.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="must hold a mapping"):
        load_config(listy)
    typo = tmp_path / "typo.yaml"
    typo.write_text("camera:\n  fov: 60\n")
    with pytest.raises(ConfigError, match="camera.fov"):
        load_config(typo)
