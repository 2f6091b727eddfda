"""The env reproduces the rollouts recorded from the implementation before the compiled core.

``tests/fixtures/core_rollouts.npz`` (written by ``scripts/record_core_fixture.py``) holds 274
episodes on fixed scenarios (224 with random actions over both ids and four camera configs, 50 of
the reference agent): their actions, every reward, every fourth observation and how each ended.
Replaying the actions must give the same observations and rewards to 1e-6 and the same ends.
"""

from __future__ import annotations

import ast
import os
from pathlib import Path as FilePath

import gymnasium as gym
import numpy as np
import pytest

import vision_avoid_env  # noqa: F401  (registers the ids)

FIXTURE = FilePath(__file__).parent / "fixtures" / "core_rollouts.npz"
IDS = ("VisionAvoid-v1", "VisionAvoidPaper-v1")
#: Every how many episodes one is replayed (all of them by default; the plain-Python run, which
#: is slower, sets it through the environment).
EVERY = int(os.environ.get("CORE_FIXTURE_EVERY", "1"))


def _episodes():
    data = np.load(FIXTURE)
    cameras = [ast.literal_eval(c) for c in data["cameras"]]
    task = ast.literal_eval(str(data["task"]))
    n = len(data["seed"])
    widths = {"actions": 2, "waypoints": 3, "centres": 2, "obs": data["obs_width"]}
    offsets = {}
    for name in ("actions", "rewards", "obs", "obs_steps", "waypoints", "centres", "radii"):
        width = np.broadcast_to(widths.get(name, 1), n)
        sizes = data[f"{name}_sizes"] * width  # entries per episode in the flat array
        offsets[name] = (np.concatenate(([0], np.cumsum(sizes))), data[name], width)
    for i in range(n):
        ep = {}
        for name, (starts, flat, width) in offsets.items():
            rows = flat[starts[i] : starts[i + 1]]
            ep[name] = rows.reshape(-1, width[i]) if width[i] > 1 else rows
        ep.update(
            camera=cameras[data["camera"][i]],
            env_id=IDS[data["env_id"][i]],
            seed=int(data["seed"][i]),
            end=data["end"][i],
            task=task,
        )
        yield ep


def _flat(obs) -> np.ndarray:
    return np.concatenate([obs["camera"], obs["ego"], obs["path"]])


def test_fixture_covers_what_it_claims():
    data = np.load(FIXTURE)
    assert len(data["seed"]) >= 250 and data["reference"].sum() >= 50
    assert (~data["reference"]).sum() >= 200
    assert set(data["camera"].tolist()) == {0, 1, 2, 3} and set(data["env_id"].tolist()) == {0, 1}
    end = data["end"]
    assert end[:, 3].sum() > 0 and end[:, 4].sum() > 0 and end[:, 2].sum() > 0  # every kind of end


def test_env_reproduces_the_recorded_rollouts():
    replayed = 0
    for k, ep in enumerate(_episodes()):
        if k % EVERY:
            continue
        env = gym.make(ep["env_id"], camera=ep["camera"], task=ep["task"])
        scenario = {key: ep[key] for key in ("waypoints", "centres", "radii")}
        obs, _ = env.reset(seed=ep["seed"], options={"scenario": scenario})
        stored = iter(zip(ep["obs_steps"].tolist(), ep["obs"], strict=True))
        step, expected = next(stored)
        np.testing.assert_allclose(_flat(obs), expected, rtol=1e-6, atol=1e-6)
        step, expected = next(stored)
        for t, action in enumerate(ep["actions"], start=1):
            obs, reward, terminated, truncated, info = env.step(action)
            where = f"episode {k} step {t}"
            assert reward == pytest.approx(ep["rewards"][t - 1], rel=1e-6, abs=1e-6), where
            if t == step:
                np.testing.assert_allclose(
                    _flat(obs), expected, rtol=1e-6, atol=1e-6, err_msg=where
                )
                step, expected = next(stored, (None, None))
            done = terminated or truncated
            assert done == (t == len(ep["actions"])), where
        length, term, trunc, success, collision = ep["end"].tolist()
        assert (t, terminated, truncated) == (length, bool(term), bool(trunc)), k
        assert (info["is_success"], info["collision"]) == (bool(success), bool(collision)), k
        replayed += 1
    assert replayed >= 274 // EVERY
