"""Learned baselines over several training seeds: the shipped layout (``models/<name>/seeds/seed-<k>/``),
loading a seed, shipping a sweep's seeds, the aggregates (rliable) and how ``compare`` shows them."""

import json
import shutil

import numpy as np
import pytest
from test_levels import load_script  # (the one loader of scripts/)

pytest.importorskip("stable_baselines3")
pytest.importorskip("rliable")

import baselines.agents.learned.loading as loading  # noqa: E402
from baselines.agents.learned.loading import (  # noqa: E402
    MODELS_DIR,
    load_shipped_agent,
    shipped_folder,
    shipped_seeds,
)
from baselines.agents.registry import AGENTS, AgentEntry, training_runs  # noqa: E402
from baselines.commands.cli import main  # noqa: E402
from baselines.errors import FileError, UsageError  # noqa: E402
from baselines.harness.aggregate import aggregate_runs, seeds_table  # noqa: E402
from baselines.harness.io import commit_folder  # noqa: E402
from baselines.training.shipping import ship_sweep  # noqa: E402
from vision_avoid_env import make_config  # noqa: E402

SHORT = {"task": {"time_limit_factor": 0.05}}
needs_ppo = pytest.mark.skipif(
    not (MODELS_DIR / "ppo" / "model.zip").is_file(), reason="the ppo model is not shipped"
)


def fake_run(folder, seed: int, **changes):
    """The shipped ppo model as a finished training run of another ``seed``."""
    shutil.copytree(MODELS_DIR / "ppo", folder, ignore=shutil.ignore_patterns("seeds", "card.json"))
    (folder / "manifest.json").unlink(missing_ok=True)
    record = json.loads((folder / "run.json").read_text())
    record.update(seed=seed, **changes)
    (folder / "run.json").write_text(json.dumps(record))
    commit_folder(folder, ["model.zip", "vecnormalize.pkl", "run.json"])
    return folder


def test_iqm_is_the_mean_of_the_middle_half_and_one_run_has_no_spread():
    stats = aggregate_runs({"a": [0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 10.0, -10.0], "b": [0.7]})
    # 8 runs: trim 2 each side -> mean of 0.2, 0.4, 0.6, 0.8
    assert stats["a"]["iqm"] == pytest.approx(0.5) and stats["a"]["runs"] == 8
    assert stats["a"]["mean"] == pytest.approx(np.mean([0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 10.0, -10.0]))
    low, high = stats["a"]["iqm_ci"]
    assert low < 0.5 < high  # the bootstrap interval holds the point, with spread
    assert stats["b"] == {
        "runs": 1,
        "iqm": 0.7,
        "iqm_ci": [0.7, 0.7],
        "mean": 0.7,
        "mean_ci": [0.7, 0.7],
    }
    assert aggregate_runs({"a": [0.1, 0.5, 0.9]}) == aggregate_runs({"a": [0.1, 0.5, 0.9]})


def test_an_interval_depends_on_its_own_scores_alone():
    """rliable resamples from NumPy's global generator: what ran before, and what is aggregated
    beside, must not move an interval (the headline table's rows once changed with test order)."""
    scores = [0.31, 0.52, 0.55, 0.58, 0.64, 0.66, 0.71, 0.93]
    alone = aggregate_runs({"a": scores})["a"]
    np.random.seed(12345)  # noqa: NPY002 (another user of the global generator)
    np.random.random(7)  # noqa: NPY002
    state = np.random.get_state()  # noqa: NPY002
    assert aggregate_runs({"a": scores})["a"] == alone
    assert aggregate_runs({"b": [0.2, 0.9, 0.4, 0.6], "a": scores})["a"] == alone
    after = np.random.get_state()  # noqa: NPY002
    assert after[0] == state[0] and np.array_equal(after[1], state[1])  # and left it as it was


@needs_ppo
def test_a_sweeps_seeds_ship_under_seeds_load_and_group(tmp_path, capsys):
    models = tmp_path / "models"
    shutil.copytree(MODELS_DIR / "ppo", models / "ppo", ignore=shutil.ignore_patterns("seeds"))
    default_seed = json.loads((models / "ppo" / "run.json").read_text())["seed"]
    sweep = tmp_path / "sweep"
    fake_run(sweep / "seed-7", 7)
    fake_run(sweep / f"seed-{default_seed}", default_seed)  # the default folder's own: skipped
    (sweep / "seed-8").mkdir()  # not finished: left out
    (sweep / "seed-7.log").write_text("a training log beside the runs: not a run\n")
    cards = ship_sweep(sweep, "ppo", source="final", episodes=2, models_dir=models)
    err = capsys.readouterr().err
    assert list(cards) == [7] and "seed-8 has not finished" in err and "seed-7.log" not in err
    card = json.loads((models / "ppo" / "seeds" / "seed-7" / "card.json").read_text())
    assert card["name"] == "ppo@seed-7" and card["seed"] == 7
    assert card["evaluation"]["episodes"] == 2
    assert "--sweep" in card["reproduce"]["ship"]
    assert shipped_seeds("ppo", models) == {
        default_seed: models / "ppo",
        7: models / "ppo" / "seeds" / "seed-7",
    }
    assert shipped_folder("ppo", None, models) == models / "ppo"
    agent = load_shipped_agent(make_config(SHORT), name="ppo", models_dir=models, training_seed=7)
    assert agent.name.endswith("seed-7")
    with pytest.raises(FileError, match="no shipped training seed 3 .*shipped: "):
        shipped_folder("ppo", 3, models)

    fake_run(sweep / "seed-9", 9, hyperparams={"policy": "MlpPolicy"})
    with pytest.raises(UsageError, match="not a further seed of 'ppo': its hyperparams differ"):
        ship_sweep(sweep, "ppo", source="final", episodes=2, models_dir=models)


@needs_ppo
def test_compare_aggregates_learned_agents_over_their_seeds(tmp_path, monkeypatch):
    default_seed = json.loads((MODELS_DIR / "ppo" / "run.json").read_text())["seed"]
    loader = AGENTS["ppo"].factory

    def same_model(settings, seed=0, name="", training_seed=None):  # a stand-in further seed
        module, _, attr = loader.partition(":")
        return getattr(__import__(module, fromlist=[attr]), attr)(settings, seed=seed, name=name)

    real_folder = loading.shipped_folder
    monkeypatch.setattr(  # the cache's fingerprint reads the stand-in's model files: ppo's
        loading,
        "shipped_folder",
        lambda n, k=None, d=None: real_folder(n, None if k == 99 else k, d),
    )
    monkeypatch.setitem(
        AGENTS,
        "ppo@seed-99",
        AgentEntry(same_model, "x", "learned", kwargs={"name": "ppo", "training_seed": 99}),
    )
    names = ["ppo", f"ppo@seed-{default_seed}", "ppo@seed-99", "reference"]
    assert training_runs(names) == {"ppo": ["ppo", "ppo@seed-99"]}  # ppo is its default seed
    out = tmp_path / "cmp"
    args = ["compare", "--agents", ",".join(names), "--suites", "standard", "--episodes", "2"]
    assert main([*args, "--out", str(out)]) == 0
    data = json.loads((out / "aggregate.json").read_text())
    row = data["suites"]["standard"]["learned"]["ppo"]
    assert row["agents"] == ["ppo", "ppo@seed-99"] and row["success"]["runs"] == 2
    assert "reference" in data["suites"]["standard"]["beside"]
    table = (out / "table.md").read_text()
    assert (
        "| standard | ppo | 2 training seeds |" in table
        and "| standard | reference | 1 (2 episodes) |" in table
    )
    assert "| standard | ppo@seed-99 |" not in table  # per-seed rows only with --per-seed
    assert (out / "performance_profile.png").is_file()
    assert seeds_table(data) in table
    assert main([*args, "--per-seed", "--resume", "--out", str(out)]) == 0
    assert "| standard | ppo@seed-99 |" in (out / "table.md").read_text()


def test_learned_seeds_blocks_equal_the_generator_output():
    """README and REPORT hold the block the report script makes of the committed aggregate (or
    the line saying how to measure it)."""
    report = load_script("report_blocks")
    for path, base in (
        (report.ROOT / "README.md", report.ROOT),
        (report.ROOT / "docs" / "REPORT.md", report.ROOT / "docs"),
    ):
        block = report.learned_seeds_block(report.LEARNED_SEEDS_FIGURE.relative_to(base).as_posix())
        text = path.read_text()
        assert text.count(report.LEARNED_BEGIN) == 1
        assert (
            report.replace_between(text, block, report.LEARNED_BEGIN, report.LEARNED_END, path.name)
            == text
        )


def test_the_learned_seeds_section_renders_the_aggregate():
    report = load_script("report_blocks")
    success = {"runs": 3, "iqm": 0.9, "iqm_ci": [0.8, 1.0], "mean": 0.85, "mean_ci": [0.7, 1.0]}
    ret = {"runs": 3, "iqm": 10.0, "iqm_ci": [8.0, 12.0], "mean": 9.5, "mean_ci": [7.0, 12.0]}
    beside = {"episodes": 100, "success": {"mean": 1.0, "mean_ci": [0.96, 1.0]},
              "return": {"mean": 20.0, "mean_ci": [19.0, 21.0]}}  # fmt: skip
    data = {"suites": {"standard": {"learned": {"ppo": {"agents": [], "success": success, "return": ret}},
                                    "beside": {"reference": beside}}}}  # fmt: skip
    block = report.learned_seeds_section(data, "figures/x.png")
    assert "| standard | ppo | 3 training seeds | 0.90 [0.80, 1.00] | 0.85 [0.70, 1.00] |" in block
    assert "| standard | reference | 1 (100 episodes) | - | 1.00 [0.96, 1.00] |" in block
    assert block.startswith(report.LEARNED_BEGIN) and block.endswith(report.LEARNED_END)
