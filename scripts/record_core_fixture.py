"""Record the rollout fixture that pins the simulation's behaviour: tests/fixtures/core_rollouts.npz.

Run from the repository root: ``python scripts/record_core_fixture.py``. Episodes run on fixed
scenarios passed through ``reset(options={"scenario": ...})`` (so no scenario generator is
involved), with per-episode seeds for the camera's noise and drop-outs:

* random-action episodes over both registered ids and four camera configs (the default and three
  non-default ones): actions are a noisy path follower mixed with uniform noise, so episodes end by
  collision, success, time limit and corridor exit;
* episodes of the paper's reference agent (from :mod:`baselines`, used here only to produce actions).

Stored per episode (ragged arrays concatenated flat, with their row counts in ``*_sizes``):
the config index, env id, seed, scenario (waypoints, centres, radii), the
actions (float32), every step's reward (float64), the observation (float32, flattened camera, ego,
path) of every ``OBS_EVERY``-th step and of the last, and the episode's end (length, terminated,
truncated, is_success, collision). ``tests/test_core_fixture.py`` replays the actions and checks
that the env reproduces them. The fixture was recorded from the implementation before the
compiled core replaced it.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path as FilePath

import gymnasium as gym
import numpy as np

import vision_avoid_env  # noqa: F401  (registers the ids)
from vision_avoid_env import Path

OUT = FilePath(__file__).resolve().parents[1] / "tests" / "fixtures" / "core_rollouts.npz"
#: Camera configs (overrides of the ``camera`` section); index 0 is the default.
CAMERAS = (
    {},
    {
        "fov_deg": 60.0,
        "occlusion": True,
        "noise": {"model": "uniform", "level": 0.05},
        "dropout": {"kind": "markov", "loss_fraction": 0.3, "mean_burst": 0.4},
    },
    {
        "geometry": "circle",
        "noise": {"model": "gaussian", "level": 0.1},
        "dropout": {"kind": "bernoulli", "probability": 0.2},
        "n_slots": 12,
        "sensor_range": 7.0,
    },
    {
        "fov_deg": 200.0,
        "occlusion": False,
        "noise": {"model": "none"},
        "dropout": {"kind": "periodic", "period": 1.0, "fraction": 0.3},
        "n_slots": 3,
        "track_timeout": 0.5,
        "max_time_since_seen": 3.0,
    },
)
#: Shorter episodes than the default, so the fixture stays small.
TASK = {"time_limit_factor": 1.6, "corridor": 4.0}
IDS = ("VisionAvoid-v1", "VisionAvoidPaper-v1")
RANDOM_EPISODES = 224
REFERENCE_EPISODES = 50
OBS_EVERY = 4


def random_scenario(rng: np.random.Generator) -> dict:
    """A short random path (3 waypoints) with 2 to 6 disjoint obstacles near it, valid."""
    while True:
        heading = rng.uniform(-math.pi, math.pi)
        pts = [(0.0, 0.0)]
        dirs = []
        for _ in range(2):
            if dirs:
                heading += rng.uniform(-0.6, 0.6)
            dirs.append(heading)
            chord = rng.uniform(8.0, 12.0)
            pts.append(
                (pts[-1][0] + chord * math.cos(heading), pts[-1][1] + chord * math.sin(heading))
            )
        psis = [dirs[0], 0.5 * (dirs[0] + dirs[1]), dirs[1]]
        waypoints = [(x, y, p) for (x, y), p in zip(pts, psis, strict=True)]
        path = Path.from_waypoints(waypoints)
        n = int(rng.integers(2, 7))
        s = np.sort(rng.uniform(3.0, path.length - 3.0, n))
        px, py, psi, _ = path.at(s)
        offset = rng.uniform(-2.0, 2.0, n)
        cx, cy = px - offset * np.sin(psi), py + offset * np.cos(psi)
        radii = rng.uniform(0.3, 1.6, n)
        scenario = {"waypoints": waypoints, "centres": np.column_stack([cx, cy]), "radii": radii}
        gaps = np.hypot(cx[:, None] - cx, cy[:, None] - cy) - (radii[:, None] + radii) - 0.1
        np.fill_diagonal(gaps, 1.0)
        ends = [(path.x[0], path.y[0]), (path.x[-1], path.y[-1])]
        clear = all((np.hypot(cx - ex, cy - ey) > radii + 1.0).all() for ex, ey in ends)
        if (gaps > 0).all() and clear:
            return scenario


def paper_mapping() -> dict:
    s = vision_avoid_env.paper_scenario()
    waypoints = [(0.0, 0.0, 0.0), (15.0, 1.5, math.atan2(3.0, 32.0)), (32.0, 3.0, 0.0)]
    return {"waypoints": waypoints, "centres": np.asarray(s.centres), "radii": np.asarray(s.radii)}


def flat(obs: dict) -> np.ndarray:
    return np.concatenate([obs["camera"], obs["ego"], obs["path"]]).astype(np.float32)


def follower_action(obs: dict, rng: np.random.Generator, noise: float) -> np.ndarray:
    """A crude path follower on the observation, plus uniform noise."""
    cross, heading = float(obs["path"][0]), float(obs["path"][1])
    turn = -1.2 * heading - 0.5 * cross
    a = np.array([rng.uniform(-0.3, 0.6), turn]) + rng.uniform(-noise, noise, 2)
    return np.clip(a, -1.1, 1.1).astype(np.float32)


def run(env, scenario, seed, act) -> dict:
    obs, info = env.reset(seed=seed, options={"scenario": scenario})
    obs_rows, obs_steps = [flat(obs)], [0]
    actions, rewards = [], []
    step = 0
    while True:
        action = act(obs, info)
        obs, reward, terminated, truncated, info = env.step(action)
        step += 1
        actions.append(np.asarray(action, dtype=np.float32))
        rewards.append(reward)
        done = terminated or truncated
        if step % OBS_EVERY == 0 or done:
            obs_rows.append(flat(obs))
            obs_steps.append(step)
        if done:
            end = (step, terminated, truncated, info["is_success"], info["collision"])
            return {
                "actions": np.array(actions),
                "rewards": np.array(rewards),
                "obs": np.array(obs_rows),
                "obs_steps": np.array(obs_steps),
                "end": np.array(end, dtype=np.int64),
            }


def main() -> int:
    from baselines.agents.registry import make_agent

    rng = np.random.default_rng(20261221)
    episodes = []
    for k in range(RANDOM_EPISODES + REFERENCE_EPISODES):
        reference = k >= RANDOM_EPISODES
        env_id = IDS[k % 2]
        cam = 0 if reference and k % 3 == 0 else (k // 2) % len(CAMERAS)
        env = gym.make(env_id, camera=CAMERAS[cam], task=TASK)
        scenario = paper_mapping() if env_id == IDS[1] and k % 4 == 1 else random_scenario(rng)
        seed = int(rng.integers(2**31))
        if reference:
            agent = make_agent("reference", env.unwrapped.config, seed=seed)

            def act(obs, info, agent=agent, state={"started": False}):  # noqa: B006
                if not state["started"]:
                    agent.reset(obs, {k: v for k, v in info.items() if k != "privileged"})
                    state["started"] = True
                return agent.act(obs)
        else:
            noise = float(rng.choice([0.3, 1.0, 2.0]))

            def act(obs, info, noise=noise):
                return follower_action(obs, rng, noise)

        record = run(env, scenario, seed, act)
        record.update(
            camera=cam, env_id=IDS.index(env_id), seed=seed, reference=reference, **scenario
        )
        episodes.append(record)
        env.close()
    pack = {"cameras": np.array([repr(c) for c in CAMERAS]), "task": np.array(repr(TASK))}
    pack["obs_every"] = OBS_EVERY
    for name in ("camera", "env_id", "seed", "reference"):
        pack[name] = np.array([e[name] for e in episodes])
    pack["end"] = np.array([e["end"] for e in episodes])
    pack["obs_width"] = np.array([e["obs"].shape[1] for e in episodes])
    for name in ("actions", "rewards", "obs", "obs_steps", "waypoints", "centres", "radii"):
        arrays = [np.asarray(e[name]) for e in episodes]
        pack[f"{name}_sizes"] = np.array([len(a) for a in arrays])  # rows per episode
        pack[name] = np.concatenate([a.reshape(-1) for a in arrays])
    np.savez_compressed(OUT, **pack)
    ends = pack["end"]
    print(
        f"{len(episodes)} episodes, {ends[:, 0].sum()} steps -> {OUT} "
        f"({OUT.stat().st_size / 1e6:.2f} MB); terminated {ends[:, 1].sum()}, truncated "
        f"{ends[:, 2].sum()}, success {ends[:, 3].sum()}, collision {ends[:, 4].sum()}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
