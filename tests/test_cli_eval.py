"""``vision-avoid evaluate`` and ``compare`` through ``baselines.commands.cli.main``: files,
identical results for any worker count, one-line errors with exit code 2."""

import csv
import importlib.util
import json

import pytest

from baselines.agents.learned.loading import SHIPPED_MODELS
from baselines.agents.registry import AGENTS
from baselines.commands import cli
from baselines.commands.compare import default_agents
from baselines.harness.evaluation import EPISODE_COLUMNS, SUMMARY_KEYS, TIMING_COLUMNS
from baselines.harness.suites import SEED_BLOCK, get_suite


@pytest.fixture(autouse=True)
def importable_commands(monkeypatch):
    """Only the subcommands whose modules exist (others land in parallel work)."""
    commands = {k: v for k, v in cli.COMMANDS.items() if importlib.util.find_spec(v[0])}
    monkeypatch.setattr(cli, "COMMANDS", commands)


def read_rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_evaluate_writes_episodes_and_summary(tmp_path, capsys):
    out = tmp_path / "naive"
    rc = cli.main(
        [
            "evaluate",
            "--policy",
            "naive",
            "--suite",
            "standard",
            "--episodes",
            "3",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    rows = read_rows(out / "episodes.csv")
    start = get_suite("standard").seed_start
    assert [int(r["seed"]) for r in rows] == [start, start + 1, start + 2]
    assert list(rows[0]) == list(EPISODE_COLUMNS)
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary) == [*SUMMARY_KEYS, "ci"]
    assert (summary["policy"], summary["suite"], summary["episodes"], summary["seed"]) == (
        "naive",
        "standard",
        3,
        0,
    )
    assert summary["success_rate"] == pytest.approx(
        sum(r["outcome"] == "success" for r in rows) / 3
    )
    printed = capsys.readouterr().out
    assert "naive on 'standard' (3 episodes, seed 0): success" in printed
    assert not (out / "trajectories").exists()


def test_evaluate_workers_1_and_2_give_identical_episodes_csv(tmp_path):
    for workers in ("1", "2"):
        args = ["evaluate", "--policy", "random", "--suite", "standard", "--episodes", "4"]
        assert cli.main(args + ["--workers", workers, "--out", str(tmp_path / workers)]) == 0
    one, two = (read_rows(tmp_path / w / "episodes.csv") for w in ("1", "2"))
    drop = set(TIMING_COLUMNS)
    assert [{k: v for k, v in r.items() if k not in drop} for r in one] == [
        {k: v for k, v in r.items() if k not in drop} for r in two
    ]
    assert len({r["return"] for r in one}) > 1


def test_evaluate_seed_shift_and_trajectories(tmp_path):
    out = tmp_path / "shifted"
    args = ["evaluate", "--policy", "naive", "--suite", "paper", "--episodes", "2", "--seed", "500"]
    assert cli.main(args + ["--save-trajectories", "--out", str(out)]) == 0
    start = get_suite("paper").seed_start
    assert [int(r["seed"]) for r in read_rows(out / "episodes.csv")] == [start + 500, start + 501]
    assert json.loads((out / "summary.json").read_text())["seed"] == 500
    names = sorted(p.name for p in (out / "trajectories").iterdir())
    assert names == [
        f"episode_00000_seed_{start + 500}.npz",
        f"episode_00001_seed_{start + 501}.npz",
    ]


@pytest.mark.parametrize(
    "extra,match",
    [
        (["--policy", "nope"], "unknown agent 'nope'"),
        (["--suite", "nope"], "unknown suite 'nope'"),
        (["--episodes", "0"], "--episodes must be a positive integer"),
        (["--episodes", "-3"], "--episodes must be a positive integer"),
        (["--workers", "0"], "--workers must be a positive integer"),
        (["--seed", "-1"], "--seed must be a non-negative integer"),
        (["--seed", str(SEED_BLOCK - 1), "--episodes", "2"], "exceeds the suite's block"),
        (["--seed", str(SEED_BLOCK)], "exceeds the suite's block"),
    ],
)
def test_evaluate_bad_input_is_one_line_exit_2(tmp_path, capsys, extra, match):
    base = {
        "--policy": "naive",
        "--suite": "standard",
        "--episodes": "2",
        "--out": str(tmp_path / "o"),
    }
    for flag, value in zip(extra[::2], extra[1::2]):
        base[flag] = value
    argv = ["evaluate"] + [x for kv in base.items() for x in kv]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("vision-avoid evaluate: error: ") and "\n" not in err
    assert match in err
    assert not (tmp_path / "o").exists()


def test_evaluate_unwritable_out_dir_and_model_path(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    argv = ["evaluate", "--policy", "naive", "--suite", "standard", "--episodes", "1"]
    assert cli.main(argv + ["--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err.strip()
    assert "cannot write to output directory" in err and "\n" not in err
    assert cli.main(argv + ["--out", str(blocker)]) == 2
    assert "is not a directory" in capsys.readouterr().err
    model = tmp_path / "model.zip"
    model.write_bytes(b"PK")
    argv = ["evaluate", "--policy", str(model), "--suite", "standard", "--out", str(tmp_path / "o")]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "no run.json next to" in err and "\n" not in err


def test_unknown_flag_and_non_integer_exit_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["evaluate", "--policy", "naive", "--suite", "standard", "--out", "x", "--bogus"])
    assert exc.value.code == 2
    with pytest.raises(SystemExit) as exc:
        cli.main(
            [
                "evaluate",
                "--policy",
                "naive",
                "--suite",
                "standard",
                "--out",
                "x",
                "--episodes",
                "abc",
            ]
        )
    assert exc.value.code == 2
    assert "invalid int value" in capsys.readouterr().err


def test_compare_grid_with_reference_variants(tmp_path, capsys):
    out = tmp_path / "cmp"
    policies = "naive,reference-worst_case,reference-estimate,oracle"
    argv = [
        "compare",
        "--policies",
        policies,
        "--suites",
        "paper",
        "--episodes",
        "1",
        "--out",
        str(out),
    ]
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    table = (out / "table.md").read_text()
    assert table in printed
    assert len(table.strip().splitlines()) == 2 + 4
    for name in (
        "table.csv",
        "summary.json",
        "rates.png",
        "tradeoff.png",
        "gallery_paper.png",
        "estimator_error.png",
    ):
        assert (out / name).stat().st_size > 0, name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["policies"] == policies.split(",") and summary["suites"] == ["paper"]
    assert list(summary["results"]["paper"]["naive"]) == [*SUMMARY_KEYS, "ci"]
    rows = read_rows(out / "table.csv")
    assert [r["policy"] for r in rows] == policies.split(",")
    assert [r["privileged"] for r in rows] == ["0", "0", "0", "1"]  # from the registry
    assert rows[0]["median_size_error"] == "nan" and float(rows[1]["median_size_error"]) < 0.5
    for policy in policies.split(","):
        assert len(read_rows(out / "runs" / "paper" / policy / "episodes.csv")) == 1


def test_compare_skips_plots_whose_agents_are_absent(tmp_path, capsys):
    out = tmp_path / "cmp"
    argv = [
        "compare",
        "--policies",
        "naive,random",
        "--suites",
        "standard,paper",
        "--episodes",
        "1",
    ]
    assert cli.main(argv + ["--workers", "1", "--out", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"rates.png", "gallery_standard.png", "gallery_paper.png", "table.md"} <= names
    assert "tradeoff.png" not in names and "estimator_error.png" not in names
    assert "| standard | random |" in capsys.readouterr().out


@pytest.mark.parametrize(
    "extra,match",
    [
        (["--policies", "naive,,random"], "comma-separated"),
        (["--policies", "naive,nope"], "unknown agent 'nope'"),
        (["--suites", "paper,nope"], "unknown suite 'nope'"),
        (["--episodes", "0"], "--episodes must be a positive integer"),
        (["--workers", "-1"], "--workers must be a positive integer"),
    ],
)
def test_compare_bad_input_is_one_line_exit_2(tmp_path, capsys, extra, match):
    argv = ["compare", "--policies", "naive", "--suites", "paper", "--episodes", "1"]
    argv += extra + ["--out", str(tmp_path / "o")]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("vision-avoid compare: error: ") and "\n" not in err and match in err
    assert not (tmp_path / "o").exists()


def test_default_policies_take_learned_agents_only_when_shipped():
    from baselines.agents.learned.loading import MODELS_DIR

    names = set(default_agents())
    assert {"naive", "random", "reference", "oracle", "ekf"} <= names
    learned = [name for name, entry in AGENTS.items() if entry.family == "learned"]
    assert {AGENTS[name].kwargs["name"] for name in learned} == set(SHIPPED_MODELS)
    for name in learned:  # a learned model by its training seeds, each only when shipped
        if "training_seed" in AGENTS[name].kwargs:
            assert name in names, name
        else:
            assert name not in names
            shipped = (MODELS_DIR / name / "model.zip").is_file()
            assert shipped == any(n.startswith(f"{name}@seed-") for n in names), name


def test_compare_says_which_agents_it_left_out_and_why(tmp_path, monkeypatch, capsys):
    from baselines.agents.learned import loading
    from baselines.commands import compare as compare_cmd

    default_seed = next(n for n in AGENTS if n.startswith("ppo@seed-"))
    registered = {"naive": "n", "ppo": "p", default_seed: "p", "sac": "s", "td3": "t"}
    monkeypatch.setattr(compare_cmd, "available_agents", lambda: registered)
    models = tmp_path / "models"
    (models / "ppo").mkdir(parents=True)
    (models / "ppo" / "model.zip").write_bytes(b"")
    monkeypatch.setattr(loading, "MODELS_DIR", models)
    assert compare_cmd.left_out_agents() == {f"no model shipped in {models}": ["sac", "td3"]}
    assert compare_cmd.default_agents() == ["naive", default_seed]

    monkeypatch.setattr(compare_cmd, "rl_extra_installed", lambda: False)
    assert compare_cmd.default_agents() == ["naive"]
    rc = cli.main(
        ["compare", "--suites", "paper", "--episodes", "1"] + ["--out", str(tmp_path / "out")]
    )
    assert rc == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0] == (
        f"compare: left out ppo, {default_seed}, sac, td3: the rl extra is not installed "
        "(pip install 'vision-avoid-env[rl]')"
    )
    assert (tmp_path / "out" / "runs" / "paper" / "naive" / "summary.json").is_file()
