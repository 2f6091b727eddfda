"""The speed benchmark of issue 6 behind ``vision-avoid bench``, every ratio measured in one run.

Sections (each a function below; the JSON has one entry per section):

1. ``single_env``: ``VisionAvoid-v1`` versus ``Pendulum-v1``, one env through ``gym.make`` (default
   wrappers: Pendulum's PassiveEnvChecker, OrderEnforcing, TimeLimit; VisionAvoid's none, as it
   enforces the order and its time limit itself; ``bench_core.json`` of 2026-12 was measured with
   VisionAvoid's passive checker, which it no longer gets), and the same unwrapped, which shows what
   the wrappers cost;
2. ``vector_env``: ``gym.make_vec("VisionAvoid-v1", num_envs=N)`` (the batched
   :class:`~vision_avoid_env.vector_env.VisionAvoidVectorEnv`) versus ``CartPoleVectorEnv`` at the
   same N and single-env ``Pendulum-v1``, with the autoresets' share of the time, count per step
   and cost (each runs the single env's reset: scenario generation);
3. ``reference_agent``: the paper's agent (``make_agent("reference")``) on the Sec. IV scenario
   (``VisionAvoidPaper-v1``) at the default step: simulated seconds per wall second of whole
   episodes (env and agent), the share of the time in the estimator, the criterion, the
   deformation and the follower (their methods timed by wrappers installed here, not in the
   library), and the re-planning cost (deformations per episode, ms per deformation);
4. ``ppo``: SB3 PPO timesteps/s, one torch thread, the same hyperparameters: ``Pendulum-v1``
   (``MlpPolicy``, a Box observation) versus ``VisionAvoid-v1`` (``MultiInputPolicy``: SB3's
   ``CombinedExtractor`` flattens each key of the Dict observation and concatenates them, then the
   same MLP), both on ``DummyVecEnv``; then ``VisionAvoid-v1`` with 64 envs on ``DummyVecEnv``
   versus the batched adapter (:mod:`baselines.training.sb3_vec`); each run's seconds split into
   rollout collection and PPO's update (SB3's ``collect_rollouts`` and ``train``, timed by
   wrapping the model's methods), which shows how far the batched adapter can go: its
   collection-only speedup, and the bound that PPO's update puts on the whole training's;
5. ``memory``: peak memory of a 1024-env vector env, measured in a fresh subprocess;
6. ``compile``: the first ``gym.make`` + ``reset`` + ``step`` in a fresh process, with a cold
   numba cache (an empty ``NUMBA_CACHE_DIR``) and a warm one.

The core's kernels run on one thread (no ``prange``), so a second thread does not change section
2's figures.

Random actions are drawn before every timed loop (``Box.sample()`` alone costs about 17 us, more
than half of Pendulum's step); episodes end and reset inside the loop as in training. Every figure
is the median of ``--repeats`` timed runs after a warm-up run. Absolute numbers drift on shared
machines (by up to 1.6x within a minute); the ratios measured in the same run are the figures to
quote. In sections 1 to 4 the runs take turns, round by round, and each ratio is the median of
the ratios of the same round. Section 3 also prices a frame in Pendulum-v1 steps of the same
round, and from that gives the rate where Pendulum steps in the 10.5 us that issue 6 quotes.

    vision-avoid bench [--quick] [--repeats 3] [--sections 1 2 3 4 5 6] [--out bench.json]
    python scripts/benchmark_speed.py ...        # the same
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import vision_avoid_env  # noqa: F401  (registers the ids)

from ..errors import UsageError
from ..harness.io import prepare_out_file, write_json
from .bench_rates import interleaved_rates, paired_ratio, single_env_run
from .bench_reference import _print_reference, reference_agent

#: Vector env sizes of section 2, and those up to which it also times ``SyncVectorEnv``.
VECTOR_SIZES = (1, 8, 64, 1024)
SYNC_MAX_ENVS = 64


# ---------------------------------------------------------------------------------- 1. single env
def single_env(quick: bool, repeats: int) -> dict:
    """Section 1, the four runs interleaved round by round; ratios are paired by round."""
    steps = 3_000 if quick else 20_000
    ids = ("VisionAvoid-v1", "Pendulum-v1")
    runs = {}
    for env_id in ids:
        runs[env_id, "steps_per_s"] = single_env_run(env_id, steps)
        runs[env_id, "unwrapped_steps_per_s"] = single_env_run(env_id, steps, unwrapped=True)
    rates = interleaved_rates(runs, repeats)
    out = {env_id: {} for env_id in ids}
    for (env_id, key), values in rates.items():
        out[env_id][key] = statistics.median(values)
        out[env_id][key.replace("steps_per_s", "us_per_step")] = 1e6 / out[env_id][key]
    for key, name in (("steps_per_s", "ratio"), ("unwrapped_steps_per_s", "ratio_unwrapped")):
        out[name] = paired_ratio(rates[ids[0], key], rates[ids[1], key])
    return out


def _print_single(r: dict) -> None:
    print("\n### 1. Single env (gym.make, default wrappers)\n")
    print("| env | steps/s | us/step | unwrapped steps/s | unwrapped us/step |")
    print("|---|---:|---:|---:|---:|")
    for env_id in ("VisionAvoid-v1", "Pendulum-v1"):
        e = r[env_id]
        print(
            f"| {env_id} | {e['steps_per_s']:,.0f} | {e['us_per_step']:.1f} | "
            f"{e['unwrapped_steps_per_s']:,.0f} | {e['unwrapped_us_per_step']:.1f} |"
        )
    print(
        f"\nratio VisionAvoid-v1 / Pendulum-v1 = {r['ratio']:.3f} (target >= 0.9); "
        f"unwrapped {r['ratio_unwrapped']:.3f}"
    )


# ---------------------------------------------------------------------------------- 2. vector env
def vector_env_run(
    env_id: str,
    num_envs: int,
    steps: int,
    warm_up: int,
    resets: list | None = None,
    mode: str = "vector_entry_point",
):
    """A callable timing env-steps/s of ``gym.make_vec(env_id, num_envs)`` (its vector entry
    point, or another ``vectorization_mode``) over ``steps`` pre-drawn batched actions.

    ``warm_up`` steps run first, so that episodes have desynchronised (all sub-envs start
    together) and autoresets run at their steady rate. With ``resets`` (a list), each call appends
    ``(resets per step, seconds per reset, share of the time in resets)`` of
    :class:`~vision_avoid_env.vector_env.VisionAvoidVectorEnv`'s autoresets.
    """
    env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode=mode)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    env.reset(seed=0)
    for k in range(warm_up):
        env.step(actions[k % steps])
    ours = env.unwrapped if resets is not None else None  # a VisionAvoidVectorEnv: its counters

    def run() -> float:
        count, seconds = (ours.episodes_started, ours.start_seconds) if ours else (0, 0.0)
        t0 = time.perf_counter()
        for a in actions:
            env.step(a)
        elapsed = time.perf_counter() - t0
        if ours is not None:
            count = ours.episodes_started - count
            spent = ours.start_seconds - seconds
            resets.append((count / steps, spent / max(count, 1), spent / elapsed))
        return steps * num_envs / elapsed

    return run


def vector_env(quick: bool, repeats: int) -> dict:
    """Section 2: per N, VisionAvoid's and CartPole's vector envs and single-env Pendulum-v1 take
    turns round by round; the ratio to Pendulum is paired by round. Up to ``SYNC_MAX_ENVS``
    envs, ``SyncVectorEnv`` over single VisionAvoid envs takes a turn too (where it is faster)."""
    out = {}
    warm_up = 100 if quick else 600  # random-action episodes last ~400 steps
    pendulum = single_env_run("Pendulum-v1", 3_000 if quick else 20_000)
    for n in VECTOR_SIZES:
        steps = max(50 if quick else 200, (3_000 if quick else 20_000) // n)
        resets = []
        runs = {
            "ours": vector_env_run("VisionAvoid-v1", n, steps, warm_up, resets),
            "cartpole": vector_env_run("CartPole-v1", n, steps, warm_up),
            "pendulum": pendulum,
        }
        if n <= SYNC_MAX_ENVS:
            runs["sync"] = vector_env_run("VisionAvoid-v1", n, steps, warm_up, mode="sync")
        if n == 1:  # the vector env at N = 1 against the single env
            runs["single"] = single_env_run("VisionAvoid-v1", 3_000 if quick else 20_000)
        rates = interleaved_rates(runs, repeats)
        timed = resets[1:]  # after the warm-up round
        out[str(n)] = {
            "VisionAvoid-v1_env_steps_per_s": statistics.median(rates["ours"]),
            "VisionAvoid-v1_reset_share": statistics.median(r[2] for r in timed),
            "VisionAvoid-v1_resets_per_step": statistics.median(r[0] for r in timed),
            "VisionAvoid-v1_us_per_reset": 1e6 * statistics.median(r[1] for r in timed),
            "CartPoleVectorEnv_env_steps_per_s": statistics.median(rates["cartpole"]),
            "Pendulum-v1_single_steps_per_s": statistics.median(rates["pendulum"]),
            "x_pendulum_single": paired_ratio(rates["ours"], rates["pendulum"]),
            "steps": steps,
            "warm_up": warm_up,
        }
        if "sync" in rates:
            out[str(n)]["VisionAvoid-v1_sync_env_steps_per_s"] = statistics.median(rates["sync"])
        if "single" in rates:
            out[str(n)]["x_single_env"] = paired_ratio(rates["ours"], rates["single"])
    return out


def _print_vector(r: dict) -> None:
    print("\n### 2. Vector env (gym.make_vec, env-steps/s, autoresets included)\n")
    print(
        "| N | VisionAvoid-v1 | of it in resets | resets per step | us per reset "
        "| VisionAvoid-v1 SyncVectorEnv | CartPoleVectorEnv | Pendulum-v1 single | x Pendulum-v1 |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    sizes = {n: e for n, e in r.items() if n != "wall_s"}
    for n, e in sizes.items():
        sync = e.get("VisionAvoid-v1_sync_env_steps_per_s")
        print(
            f"| {n} | {e['VisionAvoid-v1_env_steps_per_s']:,.0f} | "
            f"{100 * e['VisionAvoid-v1_reset_share']:.0f}% | "
            f"{e['VisionAvoid-v1_resets_per_step']:.2f} | {e['VisionAvoid-v1_us_per_reset']:.0f} | "
            f"{'-' if sync is None else f'{sync:,.0f}'} | "
            f"{e['CartPoleVectorEnv_env_steps_per_s']:,.0f} | "
            f"{e['Pendulum-v1_single_steps_per_s']:,.0f} | {e['x_pendulum_single']:.1f} |"
        )
    print(
        "\n(targets: N = 1024 >= 20x Pendulum-v1's single-env steps/s, paired by round, one "
        "thread; one autoreset <= 20 us)"
    )
    if "1" in sizes and "x_single_env" in sizes["1"]:
        print(f"N = 1: {sizes['1']['x_single_env']:.2f}x the single env (target >= 0.8)")
    big = sizes.get("1024")
    if big:
        # The budget of one batched step at the target, against what its autoresets alone cost.
        budget_ms = 1e3 * 1024 / (20.0 * big["Pendulum-v1_single_steps_per_s"])
        resets_ms = (
            1e-3 * big["VisionAvoid-v1_resets_per_step"] * big["VisionAvoid-v1_us_per_reset"]
        )
        print(
            f"at 20x a 1024-env step may take {budget_ms:.2f} ms; its autoresets alone take "
            f"{resets_ms:.2f} ms (each draws a procedural scenario, as the single env's reset)"
        )


# ---------------------------------------------------------------------------------- 4. PPO
def _ppo_run(make_env, policy: str, timesteps: int, ppo_kwargs: dict, phases: list):
    """A callable timing SB3 PPO timesteps/s (``learn`` wall time) of a fresh model on
    ``make_env()``; each call appends to ``phases`` the seconds of ``learn``, and of them in
    rollout collection (``collect_rollouts``) and in PPO's update (``train``), both timed by
    wrapping the model's bound methods."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger

    def run() -> float:
        env = make_env()
        model = PPO(policy, env, seed=0, device="cpu", **ppo_kwargs)
        # No output: SB3's default logger would make an empty /tmp/SB3-<date> folder per run.
        model.set_logger(Logger(folder=None, output_formats=[]))
        spent = {"collect_rollouts": 0.0, "train": 0.0}
        for name in spent:  # (learn calls them through the instance: these shadow the methods)
            setattr(model, name, _timed(getattr(model, name), spent, name))
        t0 = time.perf_counter()
        model.learn(timesteps)
        elapsed = time.perf_counter() - t0
        env.close()
        phases.append({"learn": elapsed, **spent})
        return timesteps / elapsed

    return run


def _timed(method, spent: dict, name: str):
    """``method`` adding its wall time to ``spent[name]``."""

    def timed(*args, **kwargs):
        t0 = time.perf_counter()
        result = method(*args, **kwargs)
        spent[name] += time.perf_counter() - t0
        return result

    return timed


def ppo_phases(phases: dict) -> dict:
    """From each PPO run's ``phases`` (key -> one dict per call, the warm-up round's first, as
    :func:`_ppo_run` appends them): the median seconds per run of ``learn`` and of its two phases;
    at 64 envs the collection-only speedup of the batched adapter over DummyVecEnv, and the most
    its whole-training speedup could be if its collection took no time (DummyVecEnv's ``learn``
    over the batched run's update, which the adapter does not change), each paired by round."""
    timed = {key: calls[1:] for key, calls in phases.items()}
    seconds = {
        key: {name: statistics.median(c[name] for c in calls) for name in calls[0]}
        for key, calls in timed.items()
    }
    dummy, batched = timed["VisionAvoid-v1_dummy_64"], timed["VisionAvoid-v1_batched_64"]
    return {
        "seconds_per_run": seconds,
        "batched_collect_speedup_64": statistics.median(
            d["collect_rollouts"] / b["collect_rollouts"]
            for d, b in zip(dummy, batched, strict=True)
        ),
        "batched_speedup_bound_64": statistics.median(
            d["learn"] / b["train"] for d, b in zip(dummy, batched, strict=True)
        ),
    }


class _DictObservation(gym.ObservationWrapper):
    """A Box observation as ``{"obs": ...}``: Pendulum through the Dict path VisionAvoid takes."""

    def __init__(self, env):
        super().__init__(env)
        self.observation_space = gym.spaces.Dict({"obs": env.observation_space})

    def observation(self, observation):
        return {"obs": observation}


def _dict_pendulum():
    return _DictObservation(gym.make("Pendulum-v1"))


def _flat_vision_avoid():
    """VisionAvoid-v1 through the flattening wrapper (one Box observation for ``MlpPolicy``)."""
    return gym.wrappers.FlattenObservation(gym.make("VisionAvoid-v1"))


#: PPO runs of section 4: key -> (label, env, policy, vec env, n_envs), in the order they run:
#: the runs a ratio compares follow each other, so that they see the same machine speed.
PPO_RUNS = {
    "Pendulum-v1_dummy": ("Pendulum-v1", "Pendulum-v1", "MlpPolicy", "dummy", 8),
    "VisionAvoid-v1_dummy": ("VisionAvoid-v1", "VisionAvoid-v1", "MultiInputPolicy", "dummy", 8),
    "Pendulum-v1_dict_dummy": (
        "Pendulum-v1 as a Dict observation",
        _dict_pendulum,
        "MultiInputPolicy",
        "dummy",
        8,
    ),
    "VisionAvoid-v1_flat_dummy": (
        "VisionAvoid-v1, flattened",
        _flat_vision_avoid,
        "MlpPolicy",
        "dummy",
        8,
    ),
    "VisionAvoid-v1_batched": (
        "VisionAvoid-v1",
        "VisionAvoid-v1",
        "MultiInputPolicy",
        "batched",
        8,
    ),
    "VisionAvoid-v1_dummy_64": (
        "VisionAvoid-v1",
        "VisionAvoid-v1",
        "MultiInputPolicy",
        "dummy",
        64,
    ),
    "VisionAvoid-v1_batched_64": (
        "VisionAvoid-v1",
        "VisionAvoid-v1",
        "MultiInputPolicy",
        "batched",
        64,
    ),
}


def ppo(quick: bool, repeats: int) -> dict:
    """PPO timesteps/s; the same hyperparameters everywhere, 1024 env steps per update."""
    import torch
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv

    from baselines.training.sb3_vec import make_batched_vec_env

    torch.set_num_threads(1)
    timesteps = 2_048 if quick else 8_192
    out = {"timesteps": timesteps, "batch_size": 256, "n_epochs": 4, "net_arch": "64-64"}
    runs, phases = {}, {}
    for key, (_, env_id, policy, vec, n) in PPO_RUNS.items():
        if vec == "batched":
            make = lambda env_id=env_id, n=n: make_batched_vec_env(env_id, n_envs=n, seed=0)  # noqa: E731
        else:
            make = lambda env_id=env_id, n=n: make_vec_env(  # noqa: E731
                env_id, n_envs=n, seed=0, vec_env_cls=DummyVecEnv
            )
        kwargs = {"n_steps": 1024 // n, "batch_size": 256, "n_epochs": 4}
        phases[key] = []
        runs[key] = _ppo_run(make, policy, timesteps, kwargs, phases[key])
    rates = interleaved_rates(runs, repeats)  # the runs take turns: ratios are paired by round
    out.update({key: statistics.median(values) for key, values in rates.items()})
    for name, ours, peer in (
        ("ratio", "VisionAvoid-v1_dummy", "Pendulum-v1_dummy"),
        ("ratio_like_for_like", "VisionAvoid-v1_dummy", "Pendulum-v1_dict_dummy"),
        ("ratio_flattened", "VisionAvoid-v1_flat_dummy", "Pendulum-v1_dummy"),
        ("batched_speedup_64", "VisionAvoid-v1_batched_64", "VisionAvoid-v1_dummy_64"),
    ):
        out[name] = paired_ratio(rates[ours], rates[peer])
    out.update(ppo_phases(phases))
    return out


def _print_ppo(r: dict) -> None:
    print("\n### 4. SB3 PPO timesteps/s (one torch thread)\n")
    print(
        "| env | policy | vec env | timesteps/s | s per run | of it collecting rollouts "
        "| of it in the update |\n|---|---|---|---:|---:|---:|---:|"
    )
    for key, (label, _, policy, vec, n) in PPO_RUNS.items():
        kind = "DummyVecEnv" if vec == "dummy" else "batched adapter"
        s = r["seconds_per_run"][key]
        print(
            f"| {label} | {policy} | {kind} x {n} | {r[key]:,.0f} | {s['learn']:.2f} | "
            f"{s['collect_rollouts']:.2f} | {s['train']:.2f} |"
        )
    print(
        f"\nratio VisionAvoid / Pendulum = {r['ratio']:.3f} (target >= 0.8); like for like "
        f"(both Dict observations, MultiInputPolicy) {r['ratio_like_for_like']:.3f}; VisionAvoid "
        f"flattened (MlpPolicy, like Pendulum) {r['ratio_flattened']:.3f}; batched / "
        f"dummy at 64 envs = {r['batched_speedup_64']:.2f} (target >= 2). The same "
        f"hyperparameters throughout: 1024 env steps per update (n_steps = 1024 / n_envs), "
        f"batch {r['batch_size']}, {r['n_epochs']} epochs, SB3's default {r['net_arch']} MLP, "
        f"{r['timesteps']} timesteps per run."
    )
    print(
        f"At 64 envs the batched adapter collects rollouts {r['batched_collect_speedup_64']:.2f}x "
        f"as fast as DummyVecEnv; PPO's update is the same for both, so with these settings the "
        f"whole training could be at most {r['batched_speedup_bound_64']:.2f}x as fast even if "
        f"collecting took no time (DummyVecEnv's seconds per run over the batched run's update)."
    )


# ---------------------------------------------------------------------------------- 5. memory
_MEMORY_PROBE = textwrap.dedent(
    """
    import json, resource, sys, tracemalloc
    import numpy as np, gymnasium as gym, vision_avoid_env

    def peak_rss_mb():
        # VmHWM: this process's high-water mark (ru_maxrss may carry the parent's over fork)
        try:
            with open("/proc/self/status") as f:
                return next(int(l.split()[1]) for l in f if l.startswith("VmHWM")) / 1024
        except (OSError, StopIteration):
            return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    base = peak_rss_mb()
    traced = sys.argv[3] == "traced"
    if traced:
        tracemalloc.start()
    env = gym.make_vec("VisionAvoid-v1", num_envs=int(sys.argv[1]))
    env.action_space.seed(0)
    env.reset(seed=0)
    for _ in range(int(sys.argv[2])):
        env.step(env.action_space.sample())
    out = {"peak_rss_mb": peak_rss_mb(), "rss_after_imports_mb": base,
           "state_mb": env.unwrapped.nbytes / 2**20}
    if traced:
        out["tracemalloc_peak_mb"] = tracemalloc.get_traced_memory()[1] / 2**20
    print(json.dumps(out))
    """
)


def memory(quick: bool, repeats: int, num_envs: int = 1024) -> dict:
    """Peak memory of a ``num_envs`` vector env stepped a while, in a fresh process; the
    allocations' peak (tracemalloc) in a second one, since tracing costs memory of its own (a
    traceback per allocation) that would inflate the first's RSS."""

    def probe(mode: str) -> dict:
        result = subprocess.run(
            [sys.executable, "-c", _MEMORY_PROBE, str(num_envs), str(steps), mode],
            capture_output=True,
            text=True,
            check=True,
        )
        return json.loads(result.stdout)

    steps = 50 if quick else 500
    out = probe("plain")
    out["tracemalloc_peak_mb"] = probe("traced")["tracemalloc_peak_mb"]
    out["growth_mb"] = out["peak_rss_mb"] - out["rss_after_imports_mb"]
    out.update(num_envs=num_envs, steps=steps)
    return out


def _print_memory(r: dict) -> None:
    print(f"\n### 5. Memory of the {r['num_envs']}-env vector env ({r['steps']} steps)\n")
    print(
        f"peak RSS {r['peak_rss_mb']:.0f} MB ({r['rss_after_imports_mb']:.0f} MB after imports, "
        f"so {r['growth_mb']:.0f} MB for the env; target < 300 MB); numpy and Python "
        f"allocations (traced in another run) peak at {r['tracemalloc_peak_mb']:.0f} MB, of which "
        f"the episodes' state "
        f"arrays (padded path tables included) {r['state_mb']:.0f} MB"
    )


# ---------------------------------------------------------------------------------- 6. compile
_COMPILE_PROBE = textwrap.dedent(
    """
    import time
    t0 = time.perf_counter()
    import gymnasium as gym, numpy as np
    t1 = time.perf_counter()
    import vision_avoid_env
    env = gym.make("VisionAvoid-v1")
    env.reset(seed=0)
    env.step(np.zeros(2, dtype=np.float32))
    print(time.perf_counter() - t0, t1 - t0)
    """
)


def _first_step_s(cache_dir: str | None) -> tuple[float, float]:
    """Seconds to the first step in a fresh process, and of them the imports of gymnasium and
    numpy; ``cache_dir`` as ``NUMBA_CACHE_DIR`` (None: numba's default, beside the sources)."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    result = subprocess.run(
        [sys.executable, "-c", _COMPILE_PROBE], env=env, capture_output=True, text=True, check=True
    )
    total, imports = (float(v) for v in result.stdout.split())
    return total, imports


def compile_cost(quick: bool, repeats: int) -> dict:
    """Section 6: the first make + reset + step, cold (empty cache) and warm, in fresh processes."""
    with tempfile.TemporaryDirectory() as cache:
        cold, imports = _first_step_s(cache)
        warm = [_first_step_s(cache)[0] for _ in range(repeats)]
    default = [_first_step_s(None)[0] for _ in range(repeats)]
    return {
        "cold_s": cold,
        "warm_s": statistics.median(warm),
        "warm_default_cache_s": statistics.median(default),
        "numpy_gymnasium_import_s": imports,
    }


def _print_compile(r: dict) -> None:
    print("\n### 6. Compile cost (first gym.make + reset + step in a fresh process)\n")
    print(
        f"cold numba cache {r['cold_s']:.1f} s; warm {r['warm_s']:.2f} s (target < 2 s; "
        f"{r['warm_default_cache_s']:.2f} s with the cache beside the sources); of it "
        f"{r['numpy_gymnasium_import_s']:.2f} s importing numpy and gymnasium"
    )


# ---------------------------------------------------------------------------------- main
#: Section number -> (JSON key, measure, print).
SECTIONS = {
    1: ("single_env", single_env, _print_single),
    2: ("vector_env", vector_env, _print_vector),
    3: ("reference_agent", reference_agent, _print_reference),
    4: ("ppo", ppo, _print_ppo),
    5: ("memory", memory, _print_memory),
    6: ("compile", compile_cost, _print_compile),
}


def benchmark(quick: bool, repeats: int, sections, out: Path | None = None) -> dict:
    """Run ``sections`` (numbers of :data:`SECTIONS`), print their tables, write the JSON to
    ``out`` if given; the results."""
    if repeats < 1:
        raise UsageError("--repeats must be positive")
    if out is not None:  # before minutes of timing, not after
        prepare_out_file(out)
    result = {
        "repeats": repeats,
        "quick": quick,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "gymnasium": gym.__version__,
        "cpu_count": os.cpu_count(),
        # how loaded the machine was (1-minute load average at the start and at the end): the
        # absolute rates scale with it, the paired ratios much less
        "load_average": os.getloadavg()[0],
    }
    for number in sections:
        key, measure, show = SECTIONS[number]
        t0 = time.perf_counter()
        result[key] = measure(quick, repeats)
        result[key]["wall_s"] = time.perf_counter() - t0
        show(result[key])
    result["load_average_end"] = os.getloadavg()[0]
    if out is not None:
        write_json(out, result)
    return result
