"""The generated blocks of the paper's results: the Sec. IV run (Fig. 3), the path switches per
obstacle over noise seeds, the estimator's discretisation table (Eq. 25) and the findings on the
guarantees (Prop. 1, Theorem 1), each rendered from its result committed under ``docs/results/``
(:mod:`report_blocks` places them in the pages)."""

from __future__ import annotations

from block_markup import RESULTS, block

#: The committed Sec. IV run: ``summary.json`` of ``vision-avoid reproduce`` (1 ms, paper gains,
#: seed 0), rewritten by every full run of ``scripts/make_report.py``.
SEC4_RESULT = RESULTS / "reproduce_sec4.json"
#: The committed switching studies (``switching.json`` of ``vision-avoid reproduce --seeds N``), by
#: label: the reproduce arguments of each (``--switching`` re-measures them).
SWITCHING_RUNS = {
    "1 ms, paper gains": (
        RESULTS / "switching_1ms.json",
        ["--seeds", "20"],
    ),
    "20 Hz, the agent's default gains": (
        RESULTS / "switching_20hz.json",
        ["--seeds", "100", "--dt", "0.05", "--gains", "camera-20hz"],
    ),
}
#: The committed discretisation table (``--discretisation``):
#: :func:`baselines.studies.estimator_study.discretisation_table` plus ``sec4``, the agent's
#: noise-free Sec. IV size errors (:func:`~baselines.studies.estimator_study.sec4_size_errors`).
DISCRETISATION_RESULT = RESULTS / "discretisation.json"
#: The committed figures of the vacuous guarantees (:func:`~baselines.agents.reference.bounds.vacuity_figures`
#: at the env's limits, ``--bounds``) behind the findings of the reference agent's page.
BOUNDS_RESULT = RESULTS / "bounds.json"


def sec4_block(summary: dict) -> str:
    """The Sec. IV run (Fig. 3) in numbers, from :data:`SEC4_RESULT`."""
    sizes = ", ".join(f"{v:.2f}" for v in summary["final_size_estimates"])
    true = ", ".join(f"{v:g}" for v in summary["true_sizes"])
    deform = ", ".join(str(n) for n in summary["deformations_per_obstacle"])
    revert = ", ".join(str(n) for n in summary["reverts_per_obstacle"])
    return block(
        "sec4 run",
        f"`vision-avoid reproduce` (Sec. IV, {summary['dt'] * 1000:g} ms step, {summary['gains']} "
        f"gains, seed {summary['seed']}; `docs/results/reproduce_sec4.json`): outcome "
        f"**{summary['outcome']}**, minimum clearance {summary['min_clearance']:.2f} m, "
        f"{summary['seconds_in_danger']:.2f} s inside true danger zones, path-length ratio "
        f"{summary['path_length_ratio']:.3f}; final size estimates {sizes} m (true {true} m); "
        f"deformations per obstacle {deform}, reverts per obstacle {revert}; "
        f"{summary['wall_time_s']:.1f} s of wall time for {summary['simulated_time_s']:.1f} s simulated.",
    )


def switching_block(studies: dict) -> str:
    """Deformations and reverts per obstacle over noise seeds, from :data:`SWITCHING_RUNS`."""
    lines = [
        "| Sec. IV run | seeds | deformations per obstacle: median / max | reverts per obstacle: min "
        "| collisions |",
        "|---|---:|---:|---:|---:|",
    ]
    for label, study in studies.items():
        first, last = study["seeds"]
        lines.append(
            f"| {label} | {last - first + 1} | {study['median_deformations_per_obstacle']:g} / "
            f"{study['max_deformations_per_obstacle']} | {study['min_reverts_per_obstacle']} | "
            f"{study['collisions']} |"
        )
    return block(
        "switching table",
        "From `docs/results/switching_*.json` (`vision-avoid reproduce --seeds N`; a switch is "
        "counted for the obstacle nearest the robot).\n\n" + "\n".join(lines),
    )


def discretisation_block(result: dict) -> str:
    """The estimator's discretisation table and the agent's Sec. IV size errors, from
    :data:`DISCRETISATION_RESULT`."""

    def pct(value: float) -> str:
        return f"{100 * value:.2f}%"

    lines = [
        "| gains | yaw rate (rad/s) | frame (s) | held (ZOH) | known input | continuous time |",
        "|---|---:|---:|---:|---:|---:|",
        *(
            f"| {r['gains']} | {r['yaw_rate']:g} | {r['dt']:g} | {pct(r['held'])} | "
            f"{pct(r['known_input'])} | {pct(r['continuous'])} |"
            for r in result["rows"]
        ),
    ]
    sec4 = {(r["gains"], r["known_input"]): r for r in result["sec4"]}
    agent = "; ".join(
        f"{gains} gains {pct(sec4[gains, False]['size_error'])} held, "
        f"{pct(sec4[gains, True]['size_error'])} with the known input"
        for gains in dict.fromkeys(g for g, _ in sec4)
    )
    ob = result["obstacle"]
    return block(
        "discretisation table",
        "Median relative error of Eq. (25)'s size, noise-free, from "
        f"{result['settle']:g} s to {result['seconds']:g} s of a pass (obstacle L = "
        f"{ob['radius']:g} m at {ob['range']:g} m, bearing {ob['bearing']:g} rad on the inside of a "
        f"constant-rate turn at {result['speed']:g} m/s; continuous time: the estimator fed the exact "
        f"geometry every {result['continuous_dt'] * 1000:g} ms). From `docs/results/discretisation.json`."
        "\n\n" + "\n".join(lines) + "\n\n"
        f"The agent's median size error on the noise-free Sec. IV episode at "
        f"{result['sec4'][0]['dt'] * 1000:g} ms frames: {agent}.",
    )


def bounds_block(result: dict) -> str:
    """The findings on the guarantees (Prop. 1, Theorem 1), from :data:`BOUNDS_RESULT`."""
    track, lim = result["tracking_term"], result["limits"]
    others = ", ".join(
        f"the {name} gains: {value:.0f}" for name, value in track.items() if name != "paper"
    )
    fast, *slower = result["theorem1"]
    slow = "; ".join(
        f"{row['xi_1_over_alpha_1']:.0f} against {row['V_Omega']:.0f} at {row['v_max']:g} m/s"
        for row in slower
    )
    return block(
        "bounds findings",
        "From `docs/results/bounds.json` (`python scripts/make_report.py --bounds`: "
        f"`v_max = {lim['v_max']:g} m/s`, `r_max = {lim['r_max']:g} rad/s`, "
        f"`|v'| <= {lim['a_max']:g} m/s^2`, `z_min = L_min = {lim['z_min']:g} m`).\n\n"
        "- **The guaranteed danger radius is vacuous.** With the paper's numbers "
        f"`gamma_c / sqrt(Gamma)` is {track['paper']:.0f} rad/s ({others}) against "
        f"`|omega| <= {result['omega_max']:g} rad/s`, so `L_max^2 gamma_2` is hundreds of metres: "
        "`reference-paper` cannot find admissible deformations and `guaranteed_min` equals "
        "`L_max + d` in every frame.\n"
        "- **Theorem 1 admits nothing with the paper's gains**: Eq. (48)'s interval is empty "
        f"(`xi_1 / alpha_1 = {fast['xi_1_over_alpha_1']:.0f} >= V_Omega = {fast['V_Omega']:.0f}` "
        f"at `v_max = {fast['v_max']:g} m/s`; {slow}); even with `d_omega = 0` the gains would "
        f"need `Gamma > {result['gamma_needed']:.0f}`. The calculator reproduces a hand-computed "
        "case (`c = 10`, `Gamma = 4500`: `a* = 5/6`, `T0_max = ln 2 / 12`) in "
        "`tests/test_bounds.py`. The periodic drop-out of Sec. IV has `a = 0.1`, `T0 = 0.18 s` "
        "(`bounds.dropout_T0_a`).",
    )
