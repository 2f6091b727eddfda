"""Section 3 of ``vision-avoid bench``: the reference agent on the Sec. IV scenario, timed as a
whole (simulated seconds per wall second) and by the parts of the paper's pipeline (the fast
estimator, the collision criterion, the path deformation, the path follower; their methods timed
by wrappers installed here, not in the library), with the re-planning cost."""

from __future__ import annotations

import statistics
import time

import gymnasium as gym

import vision_avoid_env  # noqa: F401  (registers the ids)

from ..harness.episode import agent_info
from .bench_rates import interleaved_rates, paired_ratio, single_env_run

#: Seeds of section 3 (noise and drop-out phase of the Sec. IV scenario); ``--quick`` uses the first.
REFERENCE_SEEDS = (0, 1, 2)
#: Pendulum-v1's step (s, actions drawn beforehand) on the machine whose peer figures issue 6
#: quotes ("about 10.5 us ... about 95,000 steps/s").
ISSUE_PENDULUM_STEP_S = 10.5e-6
#: Parts of the reference agent timed in section 3 and what each covers (``owner.attribute``).
REFERENCE_PARTS = {
    "estimator": ("beliefs.observe", "beliefs.step", "beliefs.beliefs"),
    "criterion": ("planner.violations", "planner.may_revert"),
    "deformation": ("module.choose_window", "module.deform_path"),
    "follower": ("follower.command", "follower.set_path"),
}


def _install_timers(owners: dict, totals: dict) -> list:
    """Wrap every callable of :data:`REFERENCE_PARTS` so that its wall time adds to ``totals``.

    ``owners`` maps ``beliefs``, ``planner``, ``follower`` to instances (the wrapper is set on the
    instance) and ``module`` to :mod:`baselines.agents.reference.planner` (its imported functions are
    replaced). Returns ``(owner, name, original)`` for :func:`_remove_timers`. Parts do not nest.
    """
    installed = []
    for part, targets in REFERENCE_PARTS.items():
        for target in targets:
            owner_key, name = target.split(".")
            owner = owners[owner_key]
            inner = getattr(owner, name)

            def timed(*args, _inner=inner, _part=part, **kwargs):
                t0 = time.perf_counter()
                try:
                    return _inner(*args, **kwargs)
                finally:
                    totals[_part] += time.perf_counter() - t0

            installed.append((owner, name, owner.__dict__.get(name)))
            setattr(owner, name, timed)
    return installed


def _remove_timers(installed: list) -> None:
    for owner, name, original in reversed(installed):
        if original is None:
            delattr(owner, name)  # an instance attribute shadowing the class's method
        else:
            setattr(owner, name, original)


def reference_episode(seed: int, totals: dict | None = None) -> dict:
    """One Sec. IV episode of the reference agent at the default step, reset included in the wall
    time; with ``totals`` (part -> seconds) the parts are timed too (small wrapper overhead)."""
    from baselines.agents.reference import planner as planner_module
    from baselines.agents.registry import make_agent

    env = gym.make("VisionAvoidPaper-v1")
    agent = make_agent("reference", env.unwrapped.config)
    t0 = time.perf_counter()
    observation, info = env.reset(seed=seed)
    agent.reset(observation, agent_info(info, privileged=False))
    installed = []
    if totals is not None:
        owners = {
            "beliefs": agent.estimates,
            "planner": agent.planner,
            "follower": agent.planner.follower,  # set_path keeps the same follower
            "module": planner_module,
        }
        installed = _install_timers(owners, totals)
    try:
        while True:
            observation, _, terminated, truncated, info = env.step(agent.act(observation))
            if terminated or truncated:
                break
    finally:
        _remove_timers(installed)
    wall = time.perf_counter() - t0
    diagnostics = agent.diagnostics()
    deformations = sum(e["kind"].startswith("deform") for e in diagnostics["events"])
    env.close()
    return {
        "sim_s": float(info["time"]),
        "wall_s": wall,
        "frames": int(round(info["time"] / env.unwrapped.config.dt)),
        "deformations": deformations,
        "replan_s": diagnostics["replan_time"],
        "success": bool(info["is_success"]),
    }


def reference_agent(quick: bool, repeats: int) -> dict:
    """Realtime factor of the reference agent on Sec. IV, shares of its parts, re-planning cost."""
    seeds = REFERENCE_SEEDS[:1] if quick else REFERENCE_SEEDS
    episodes: list[list[dict]] = []

    def run() -> float:
        episodes.append([reference_episode(seed) for seed in seeds])
        return sum(e["sim_s"] for e in episodes[-1]) / sum(e["wall_s"] for e in episodes[-1])

    # Pendulum-v1 takes turns with the episodes: a frame's cost in Pendulum steps is a ratio of
    # the same round, which the machine's speed phases do not move.
    pendulum = single_env_run("Pendulum-v1", 1_000 if quick else 20_000)
    rates = interleaved_rates({"reference": run, "pendulum": pendulum}, repeats)
    rate = statistics.median(rates["reference"])
    timed = episodes[1:]  # after the warm-up
    # A frame in Pendulum steps, and the rate on a machine where Pendulum steps in the issue's
    # 10.5 us: both ratios of the same round.
    per_pendulum = paired_ratio(rates["reference"], rates["pendulum"])  # sim s per Pendulum step
    dt = timed[0][0]["sim_s"] / timed[0][0]["frames"]
    frames = sum(e["frames"] for e in timed[0])
    wall = statistics.median(sum(e["wall_s"] for e in rep) for rep in timed)
    deformations = sum(e["deformations"] for rep in timed for e in rep)
    replan_s = sum(e["replan_s"] for rep in timed for e in rep)

    totals = dict.fromkeys(REFERENCE_PARTS, 0.0)  # one more pass, with the parts timed
    instrumented = [reference_episode(seed, totals) for seed in seeds]
    instrumented_wall = sum(e["wall_s"] for e in instrumented)
    shares = {part: t / instrumented_wall for part, t in totals.items()}
    shares["env_and_rest"] = 1.0 - sum(shares.values())
    return {
        "env_id": "VisionAvoidPaper-v1",
        "seeds": list(seeds),
        "sim_s_per_wall_s": rate,
        "us_per_frame": 1e6 * wall / frames,
        "frames_per_repeat": frames,
        "success": all(e["success"] for rep in timed for e in rep),
        "share": shares,
        "us_per_frame_part": {
            part: 1e6 * t / sum(e["frames"] for e in instrumented) for part, t in totals.items()
        },
        "pendulum_steps_per_frame": dt / per_pendulum,
        "Pendulum-v1_steps_per_s": statistics.median(rates["pendulum"]),
        "sim_s_per_wall_s_at_issue_speed": per_pendulum / ISSUE_PENDULUM_STEP_S,
        "deformations_per_episode": deformations / (len(timed) * len(seeds)),
        "ms_per_deformation": 1e3 * replan_s / max(deformations, 1),
    }


def _print_reference(r: dict) -> None:
    print("\n### 3. Reference agent on Sec. IV (VisionAvoidPaper-v1, default step)\n")
    print(
        f"{r['sim_s_per_wall_s']:,.0f}x faster than simulated time (target >= 500x), "
        f"{r['us_per_frame']:.0f} us per frame (env + agent), seeds {r['seeds']}; a frame costs "
        f"{r['pendulum_steps_per_frame']:.1f} Pendulum-v1 steps (Pendulum at "
        f"{r['Pendulum-v1_steps_per_s']:,.0f} steps/s in the same rounds), so "
        f"{r['sim_s_per_wall_s_at_issue_speed']:,.0f}x where Pendulum steps in the issue's 10.5 us\n"
    )
    print("| part | share of the episode | us/frame |\n|---|---:|---:|")
    for part, share in r["share"].items():
        us = r["us_per_frame_part"].get(part)
        print(f"| {part} | {100 * share:.0f}% | {'-' if us is None else f'{us:.1f}'} |")
    print(
        f"\nre-planning: {r['deformations_per_episode']:.1f} deformations per episode, "
        f"{r['ms_per_deformation']:.2f} ms each (shares from one extra pass with timers on "
        f"the parts; their overhead lands in the parts)"
    )
