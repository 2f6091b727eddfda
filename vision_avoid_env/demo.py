"""A short episode of each registered env with a simple path-following agent (``make demo``).

The agent is pure pursuit on the observation's path preview: it steers towards the previewed point
about 2 m ahead, at the nominal speed, and ignores the camera. It shows the env working end to end;
the benchmark's real agents live in ``baselines``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from . import ENV_IDS


def pure_pursuit(obs, env) -> np.ndarray:
    """Normalised action steering at the second previewed path point (robot frame) at nominal speed."""
    cfg = env.unwrapped.config
    px, py = obs["path"][5], obs["path"][6]
    lookahead2 = px * px + py * py
    r = 2.0 * cfg.robot.nominal_speed * py / max(lookahead2, 1e-6)
    v = cfg.robot.nominal_speed
    a0 = (v - cfg.robot.v_min) / (cfg.robot.v_max - cfg.robot.v_min) * 2.0 - 1.0
    return np.array([a0, np.clip(r / cfg.robot.r_max, -1.0, 1.0)], dtype=np.float32)


def run(env_id: str, seed: int = 0) -> dict:
    env = gym.make(env_id)
    obs, info = env.reset(seed=seed)
    total, steps, seen, cost = 0.0, 0, 0, 0.0
    terminated = truncated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(pure_pursuit(obs, env))
        total += reward
        steps += 1
        seen = max(seen, int(obs["camera"][:, 0].sum()))
        cost += info["cost"] * env.unwrapped.dt
    env.close()
    outcome = "goal" if info["is_success"] else "collision" if info["collision"] else "truncated"
    return {
        "env": env_id,
        "outcome": outcome,
        "steps": steps,
        "time_s": info["time"],
        "return": total,
        "seconds_in_danger": cost,
        "max_obstacles_seen_at_once": seen,
        "final_progress": info["progress"],
    }


def main() -> None:
    print("One episode per registered env, pure-pursuit agent (no avoidance):")
    for env_id in ENV_IDS:
        r = run(env_id)
        print(
            f"  {r['env']:<22} {r['outcome']:<10} {r['steps']:5d} steps  {r['time_s']:6.1f} s  "
            f"return {r['return']:8.2f}  in danger {r['seconds_in_danger']:5.2f} s  "
            f"progress {100 * r['final_progress']:5.1f} %  (max {r['max_obstacles_seen_at_once']} seen)"
        )
    print("A lower bound: this agent ignores the camera, so it collides or crosses danger zones.")


if __name__ == "__main__":
    main()
