"""``vision-avoid reproduce``: the paper's Sec. IV scenario with the paper's gains, and its Fig. 3.

By default the run uses a fine step (1 ms, a camera measurement every step) as the paper's
continuous-time MATLAB simulation, the paper's estimator gains (Gamma = 7500, c = 50, A_m = -5 I,
Q = 2 I, omega_hat(0) = [0.008, 0.008]) and 1% uniform noise with the target lost for 10% of every
2 s. It writes

* ``fig3.png``: a) original and executed paths with obstacles and true danger zones, b) the
  path-following errors ``x_e``, ``y_e`` (robot minus virtual target, inertial axes) and ``v_e``,
  with the path switches marked, c) estimated sizes ``L_hat`` (Eq. 25, the estimator's own; and the
  agent's fused size) with the true sizes and drop-out intervals shaded, d) ``s(t)``;
* ``trajectory.npz``: the time series (same fields as ``evaluate --save-trajectories``);
* ``summary.json``: collision, minimum clearance, seconds inside true danger zones, path-length ratio,
  final size errors, switch count, deformations and reverts per obstacle
  (:func:`switches_per_obstacle`), wall time, simulated time;

and prints the summary. With ``--seeds N`` it runs the noise seeds ``seed .. seed + N - 1`` and
writes ``switching.json`` (:func:`switching_study`): deformations and reverts per obstacle of every
seed, their median and maximum; the figure and the other files are those of the first seed.

``L2 = 2.5 > L_max = 2`` in the paper's own example: flagged in the summary.
"""

from __future__ import annotations

import json
import time
from pathlib import Path as FilePath

import numpy as np

from vision_avoid_env.config import make_config

from ..agents.reference.agent import GAINS
from ..agents.reference.bounds import DANGER_RADIUS_RULES
from ..errors import UsageError
from ..harness import metrics
from ..harness.io import out_path, prepare_out_dir, write_json, write_npz, write_png


def add_arguments(parser) -> None:
    parser.add_argument("--out", required=True, type=out_path, help="output directory")
    parser.add_argument(
        "--seed", type=int, default=0, help="noise and drop-out phase seed (default 0)"
    )
    parser.add_argument(
        "--danger-radius",
        default="guaranteed_min",
        choices=DANGER_RADIUS_RULES,
        help="danger-radius rule of the reference agent (default guaranteed_min)",
    )
    parser.add_argument(
        "--dt", type=float, default=0.001, help="time step and camera period, s (default 0.001)"
    )
    parser.add_argument(
        "--seeds",
        type=int,
        default=1,
        help="number of noise seeds from --seed; above 1 also writes switching.json (default 1)",
    )
    parser.add_argument(
        "--gains",
        default="paper",
        choices=tuple(GAINS),
        help="estimator gains (default: the paper's)",
    )


def reproduce(
    out: FilePath,
    seed: int = 0,
    danger_radius: str = "guaranteed_min",
    dt: float = 0.001,
    gains: str = "paper",
) -> dict:
    """Run the Sec. IV episode and write ``fig3.png``, ``trajectory.npz`` and ``summary.json``."""
    out = prepare_out_dir(out)
    summary, traj = sec4_episode(seed, danger_radius, dt, gains)
    write_npz(out / "trajectory.npz", traj)
    write_png(out / "fig3.png", figure3(traj, summary))
    write_json(out / "summary.json", summary)
    return summary


def sec4_episode(seed: int, danger_radius: str, dt: float, gains: str) -> tuple[dict, dict]:
    """The Sec. IV episode of the reference agent: its summary (module docstring) and trajectory."""
    from ..harness.episode import run_episode

    if not dt > 0:
        raise UsageError(f"--dt must be positive, got {dt}")
    if seed < 0:
        raise UsageError(f"--seed must be a non-negative integer, got {seed}")
    config = make_config(dt=dt, scenario={"kind": "paper"})
    t0 = time.perf_counter()
    result = run_episode(
        "reference",
        config,
        seed,
        keep_trajectory=True,
        agent_kwargs={"danger_radius": danger_radius, "gains": gains},
    )
    wall = time.perf_counter() - t0
    traj = result.trajectory
    row = result.metrics
    sizes_final = _final_sizes(traj)
    kinds = [str(k) for k in traj.get("switch_kinds", [])]
    per_obstacle = switches_per_obstacle(traj)
    summary = {
        "scenario": "paper-sec4",
        "seed": seed,
        "dt": dt,
        "gains": gains,
        "danger_radius": danger_radius,
        "outcome": row["outcome"],
        "collision": bool(row["collision"]),
        "min_clearance": row["min_clearance"],
        "seconds_in_danger": row["cost"],
        "path_length_ratio": row["path_length_ratio"],
        "final_size_estimates": sizes_final.tolist(),
        "true_sizes": traj["radii"].tolist(),
        "final_size_errors": (np.abs(sizes_final - traj["radii"]) / traj["radii"]).tolist(),
        "switches": int(sum(k in ("deform", "revert") for k in kinds)),
        "deformations": kinds.count("deform"),
        "reverts": kinds.count("revert"),
        "deformation_failures": kinds.count("deform_failed"),
        "deformations_per_obstacle": per_obstacle["deform"],
        "reverts_per_obstacle": per_obstacle["revert"],
        "switch_times": {
            k: [float(t) for t, kk in zip(traj["switch_times"], kinds) if kk == k]
            for k in set(kinds)
        },
        "oversize_obstacles": traj["oversize"].tolist(),
        "note": "L2 = 2.5 > L_max = 2: the paper's own example violates its assumption L_i <= L_max",
        "wall_time_s": wall,
        "simulated_time_s": row["sim_time"],
        "realtime_factor": row["sim_time"] / wall,
    }
    return summary, traj


def switches_per_obstacle(traj) -> dict:
    """Deformations and reverts per obstacle: ``{"deform": [n_1, ...], "revert": [...]}``.

    Each switch is attributed to the obstacle whose true centre is nearest the robot at the switch
    (the scenario's obstacles are met one at a time: a deformation is made while approaching its
    obstacle, a revert when leaving it behind); a failed deformation is not a switch.
    """
    out = {kind: [0] * traj["radii"].size for kind in ("deform", "revert")}
    times, centres = traj["t"], traj["centres"]
    for ts, kind in zip(traj.get("switch_times", []), traj.get("switch_kinds", [])):
        if str(kind) in out and centres.size:
            x, y = traj["pose"][int(np.searchsorted(times, ts - 1e-9)), :2]
            out[str(kind)][int(np.argmin(np.hypot(centres[:, 0] - x, centres[:, 1] - y)))] += 1
    return out


def switching_study(out: FilePath, first: int, n: int, **kwargs) -> dict:
    """Deformations and reverts per obstacle over the noise seeds ``first .. first + n - 1``.

    Writes :func:`reproduce`'s files for the first seed and ``switching.json``: per seed
    the outcome and the per-obstacle counts, and over all seeds and obstacles the median and
    maximum deformations and the minimum reverts per obstacle.
    """
    rows = []
    for seed in range(first, first + n):
        if seed == first:
            summary = reproduce(out, seed, **kwargs)
        else:
            summary = sec4_episode(seed, **kwargs)[0]
        rows.append(
            {
                "seed": seed,
                "outcome": summary["outcome"],
                "min_clearance": summary["min_clearance"],
                "deformations": summary["deformations_per_obstacle"],
                "reverts": summary["reverts_per_obstacle"],
            }
        )
    deform = [d for row in rows for d in row["deformations"]]
    revert = [r for row in rows for r in row["reverts"]]
    study = {
        "seeds": [first, first + n - 1],
        **{k: kwargs[k] for k in sorted(kwargs)},
        "median_deformations_per_obstacle": float(np.median(deform)),
        "max_deformations_per_obstacle": int(max(deform)),
        "min_reverts_per_obstacle": int(min(revert)),
        "collisions": sum(row["outcome"] == "collision" for row in rows),
        "runs": rows,
    }
    write_json(out / "switching.json", study)
    return study


def _final_sizes(traj) -> np.ndarray:
    """Last finite ``L_hat`` of each obstacle (the agent's size estimate when it stopped tracking)."""
    l_hat = traj["l_hat"]
    out = np.full(l_hat.shape[1], np.nan)
    for k in range(l_hat.shape[1]):
        finite = np.flatnonzero(np.isfinite(l_hat[:, k]))
        if finite.size:
            out[k] = l_hat[finite[-1], k]
    return out


def detected_per_obstacle(traj) -> np.ndarray:
    """``s(t)`` per obstacle, ``(T, n)``: 1 when the slot tracking it measured it (Eq. 33)."""
    cam, slots = traj["camera"], traj["slot_obstacle"]
    out = np.zeros((cam.shape[0], traj["radii"].size))
    for t in range(cam.shape[0]):
        out[t] = np.nan_to_num(metrics.slots_to_obstacles(cam[t, :, 0], slots[t], out.shape[1]))
    return out


def figure3(traj, summary):
    """The paper's Fig. 3 from a trajectory: four panels (module docstring)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = traj["t"]
    fig, axes = plt.subplots(4, 1, figsize=(8, 13), gridspec_kw={"height_ratios": [1.4, 1, 1, 0.6]})
    ax = axes[0]
    orig = traj["path_original"]
    ax.plot(orig[:, 0], orig[:, 1], "k--", lw=1, label="original path")
    ax.plot(traj["pose"][:, 0], traj["pose"][:, 1], "C0", lw=2, label="executed path")
    for i, ((cx, cy), radius, danger) in enumerate(
        zip(traj["centres"], traj["radii"], traj["danger_radii"])
    ):
        ax.add_patch(plt.Circle((cx, cy), radius, color="0.4"))
        ax.add_patch(
            plt.Circle(
                (cx, cy),
                danger,
                fill=False,
                color="C3",
                ls=":",
                label="true danger zone" if i == 0 else None,
            )
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(f"a) paths ({summary['outcome']}, min clearance {summary['min_clearance']:.2f} m)")

    ax = axes[1]
    steps = t[:-1]
    for key, label in (("trace_x_e", "$x_e$"), ("trace_y_e", "$y_e$"), ("trace_v_e", "$v_e$")):
        if key in traj:
            ax.plot(steps, traj[key], label=label)
    for ts, kind in zip(traj.get("switch_times", []), traj.get("switch_kinds", [])):
        if kind in ("deform", "revert"):
            ax.axvline(ts, color="C3" if kind == "deform" else "C2", lw=0.6, alpha=0.5)
    ax.set_ylabel("m, m/s")
    ax.legend(fontsize=8)
    ax.set_title("b) path-following errors (red: deformation, green: revert)")

    detected = detected_per_obstacle(traj)
    ax = axes[2]
    for k, radius in enumerate(traj["radii"]):
        color = f"C{k}"
        if "trace_l_hat_eq25" in traj:
            ax.plot(
                steps,
                traj["trace_l_hat_eq25"][:, k],
                color=color,
                lw=0.8,
                alpha=0.6,
                label=f"$\\hat L_{k + 1}$ Eq. (25)",
            )
        ax.plot(
            steps,
            traj["l_hat"][:-1, k],
            color=color,
            lw=2,
            label=f"$\\hat L_{k + 1}$ (agent, fused)",
        )
        ax.axhline(radius, color=color, ls="--", lw=1, label=f"$L_{k + 1}$ = {radius:g}")
        tracked = np.isfinite(traj["l_hat"][:, k])
        lost = tracked & (detected[:, k] < 0.5)
        ax.fill_between(
            t, 0, 1, where=lost, color=color, alpha=0.12, transform=ax.get_xaxis_transform(), lw=0
        )
    ax.set_ylim(0, 2 * max(traj["radii"].max(), 2.0))
    ax.set_ylabel("size (m)")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("c) estimated sizes (shaded: target lost, s = 0)")

    ax = axes[3]
    for k in range(detected.shape[1]):
        ax.step(t, detected[:, k] + 1.2 * k, where="post", color=f"C{k}", label=f"obstacle {k + 1}")
    ax.set_xlabel("t (s)")
    ax.set_yticks([])
    ax.legend(fontsize=8)
    ax.set_title("d) out-of-frame signal s(t)")
    fig.tight_layout()
    return fig


def run(args) -> int:
    if args.seeds < 1:
        raise UsageError(f"--seeds must be a positive integer, got {args.seeds}")
    kwargs = {"danger_radius": args.danger_radius, "dt": args.dt, "gains": args.gains}
    if args.seeds == 1:
        print(json.dumps(reproduce(args.out, args.seed, **kwargs), indent=2))
    else:
        study = switching_study(args.out, args.seed, args.seeds, **kwargs)
        print(json.dumps({k: v for k, v in study.items() if k != "runs"}, indent=2))
    return 0
