"""Compute per frame paired between checkouts (scripts/compare_act_time.py): the trees take turns,
the same episodes, and identical trees give identical actions. No timing is asserted."""

import importlib.util
import json
from pathlib import Path

import pytest

from baselines.studies import act_time

ROOT = Path(__file__).resolve().parents[1]


def _script():
    spec = importlib.util.spec_from_file_location(
        "compare_act_time", ROOT / "scripts" / "compare_act_time.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_an_episode_times_act_and_keeps_its_actions():
    episode = act_time.act_episode("paper", 10_000_000, actions=True)
    assert episode["frames"] == len(episode["actions"]) > 0
    assert all(len(a) == 2 for a in episode["actions"])
    assert 0.0 < episode["cpu_s"]
    assert episode["success"]


def test_a_tree_against_itself_takes_turns_and_acts_the_same(monkeypatch):
    turns = []
    run = act_time._Worker.run

    def logged(self, episodes, actions=False):
        turns.append((id(self), len(episodes)))
        return run(self, episodes, actions)

    monkeypatch.setattr(act_time._Worker, "run", logged)
    episodes = [("paper", 10_000_000), ("paper", 10_000_001)]
    result = act_time.paired_act_time(ROOT, ROOT, episodes, rounds=2, chunk=1, actions=True)
    workers = list(dict.fromkeys(w for w, _ in turns))
    # Warm-up, then per round and chunk both trees, the order alternating from chunk to chunk.
    order = [w for w, _ in turns[2:]]
    assert order == [workers[i] for i in (0, 1, 1, 0, 1, 0, 0, 1)]
    assert result["max_abs_action_difference"] == 0.0
    assert result["frames_per_round"]["base"] == result["frames_per_round"]["new"] > 0
    assert len(result["ratios"]) == 2 and result["ratio"]["min"] <= result["ratio"]["median"]
    assert result["commits"]["base"] == result["commits"]["new"]


def test_script_writes_json_and_refuses_a_folder_that_is_no_checkout(tmp_path, capsys):
    script = _script()
    with pytest.raises(SystemExit):
        script.main(["--base", str(tmp_path)])
    assert "is not a checkout of this project" in capsys.readouterr().err
    out = tmp_path / "act.json"
    args = ["--base", str(ROOT), "--suites", "paper", "--episodes", "1", "--rounds", "1"]
    result = script.main([*args, "--out", str(out)])
    assert json.loads(out.read_text())["ratios"] == result["ratios"]
    assert "new / base: median" in capsys.readouterr().out
