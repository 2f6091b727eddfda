"""The fault campaign (slow): runs killed by SIGKILL or SIGTERM at random moments and resumed give
the results of an undisturbed run, commit, and leave no process behind.

``FAULT_CAMPAIGN=E,T FAULT_CAMPAIGN_SUMMARY=FILE pytest -m slow tests/test_fault_campaign.py`` runs
``E`` evaluations and ``T`` trainings and writes the counts to ``FILE``
(``docs/results/fault_campaign*.json``, rendered into ``docs/reliability.md`` and the README)."""

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from processes import alive, children, cli, rows, wait_for

from baselines.errors import FileError
from baselines.harness.io import check_committed


def _committed(folder) -> bool:
    try:
        return bool(check_committed(folder))
    except FileError:
        return False


def _kill_at_random(cmd, rng, ready, budget_s):
    """Start ``cmd``, wait until ``ready()`` and then a random moment, kill it by SIGKILL or SIGTERM;
    return the signal's name (None if it had finished first) and the descendants it had, to check
    that none outlives it."""
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wait_for(lambda: ready() or proc.poll() is not None, timeout=120)
    time.sleep(rng.uniform(0.0, budget_s))
    kids = children(proc.pid)
    sig = rng.choice([signal.SIGKILL, signal.SIGTERM])
    finished = proc.poll() is not None
    proc.send_signal(sig)
    proc.wait(timeout=120)
    return (None if finished else sig.name), kids


#: The fault campaign's size: ``FAULT_CAMPAIGN=5,2`` runs a smaller one.
CAMPAIGN = tuple(int(n) for n in os.environ.get("FAULT_CAMPAIGN", "50,20").split(","))
#: Where the campaign writes its summary when set (``docs/results/fault_campaign.json``).
CAMPAIGN_SUMMARY = os.environ.get("FAULT_CAMPAIGN_SUMMARY")
#: A campaign training: tiny PPO (FrameStack, VecNormalize), validation and checkpoint every 128.
CAMPAIGN_TRAINING = {"timesteps": 768, "eval_freq": 128, "checkpoint_freq": 128}


@pytest.mark.slow
@pytest.mark.parametrize("evaluations, trainings", [CAMPAIGN])
def test_fault_campaign(tmp_path, evaluations, trainings):
    """Runs killed (SIGKILL or SIGTERM) at random moments and resumed give the results of an
    undisturbed run (evaluations: the same ``episodes.csv``; trainings: bit for bit the same final
    parameters, optimiser state, normalisation statistics and validation curve), commit, and leave
    no process behind. With ``FAULT_CAMPAIGN_SUMMARY`` set, the counts go to that JSON file."""
    import random

    from test_training_resume import assert_identical, cli_train, final_state, settings

    tic = time.perf_counter()
    rng = random.Random(16)
    kills = {"SIGKILL": 0, "SIGTERM": 0, "finished_before_kill": 0}
    same = {"evaluations": 0, "trainings": 0}
    resumed_from_checkpoint = 0
    base = ["evaluate", "--agent", "reference", "--suite", "standard", "--episodes", "6"]
    clean = tmp_path / "clean"
    subprocess.run(
        cli(*base, "--workers", "2", "--out", str(clean)), check=True, capture_output=True
    )
    leftovers = set()
    for i in range(evaluations):
        out = tmp_path / f"eval{i}"
        cmd = cli(*base, "--workers", str(rng.choice([1, 2])), "--out", str(out))
        sig, kids = _kill_at_random(cmd, rng, lambda o=out: (o / ".episodes").is_dir(), 3.0)
        kills[sig or "finished_before_kill"] += 1
        leftovers |= kids
        if not _committed(out):
            subprocess.run([*cmd, "--resume"], check=True, capture_output=True, timeout=300)
        same["evaluations"] += rows(out / "episodes.csv") == rows(clean / "episodes.csv")
        assert check_committed(out), i
    references, learn_s = {}, {}
    for i in range(trainings):
        vec_env = rng.choice(["dummy", "subproc"])
        run = settings(tmp_path, "ppo", vec_env=vec_env, **CAMPAIGN_TRAINING)
        if vec_env not in references:
            subprocess.run(cli_train(run, tmp_path / vec_env), check=True, capture_output=True)
            references[vec_env] = final_state(tmp_path / vec_env)
            record = json.loads((tmp_path / vec_env / "run.json").read_text())
            learn_s[vec_env] = record["sessions"][0]["wall_s"]
        out = tmp_path / f"train{i}"
        cmd = cli_train(run, out)
        # a random moment of the learning (from run.json's first write to the final model)
        budget = 1.2 * learn_s[vec_env]
        sig, kids = _kill_at_random(cmd, rng, lambda o=out: (o / "run.json").is_file(), budget)
        kills[sig or "finished_before_kill"] += 1
        leftovers |= kids
        for _ in range(3):  # killed before run.json: start again; after: resume
            if _committed(out):
                break
            again = [*cmd, "--resume"] if (out / "run.json").is_file() else cmd
            subprocess.run(again, capture_output=True, timeout=600)
        record = json.loads((out / "run.json").read_text())
        assert record["status"] == "complete", i
        assert check_committed(out) == ["model.zip", "vecnormalize.pkl", "run.json"], i
        resumed_from_checkpoint += any(s["resumed_from_checkpoint"] for s in record["sessions"])
        try:
            assert_identical(references[vec_env], final_state(out))
            same["trainings"] += 1
        except AssertionError:
            pass
    wait_for(lambda: not alive(leftovers), timeout=15)
    orphans = len(alive(leftovers))
    if CAMPAIGN_SUMMARY:
        summary = {
            "evaluations": evaluations,
            "trainings": trainings,
            "evaluation_unit": " ".join([*base, "--workers 1|2"]),
            "training_unit": "train --algo ppo (tiny config: FrameStack, VecNormalize, 2 envs), "
            + ", ".join(f"{k} {v}" for k, v in CAMPAIGN_TRAINING.items())
            + ", --vec-env dummy|subproc",
            "kills": kills,
            "trainings_resumed_from_a_checkpoint": resumed_from_checkpoint,
            "identical": same,
            "orphans": orphans,
            "duration_s": round(time.perf_counter() - tic),
        }
        Path(CAMPAIGN_SUMMARY).write_text(json.dumps(summary, indent=2) + "\n")
    assert same == {"evaluations": evaluations, "trainings": trainings}
    assert orphans == 0, alive(leftovers)
