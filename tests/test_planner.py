"""The planner's event-driven re-planning: hysteresis, minimum interval, imminent collisions, and the
revert held while an obstacle in range blocks the original path."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.agents.reference.follower import FollowerGains
from baselines.agents.reference.planner import Belief, Planner, PlannerSettings
from vision_avoid_env.paths import Path, Waypoint

DT = 0.05


def straight_planner() -> Planner:
    planner = Planner(PlannerSettings(sensor_range=6.0), FollowerGains(), 2.0, 1.5)
    path = Path.from_waypoints([Waypoint(0.0, 0.0, 0.0), Waypoint(30.0, 0.0, 0.0)])
    planner.reset(path, 0.0, 0.0, 0.0)
    return planner


def belief(cx: float, cy: float, r_d: float = 2.0) -> dict:
    return {"obstacle": Belief(np.array([cx, cy]), r_d, True, 0.0)}


def deforms(planner: Planner) -> list[float]:
    return [e["t"] for e in planner.events if e["kind"] == "deform"]


def test_a_new_obstacle_deforms_at_once_and_estimate_noise_within_the_hysteresis_does_not():
    planner = straight_planner()
    planner.command(0.0, 0.0, 0.0, 0.0, 1.0, DT, belief(6.0, 0.3))
    assert deforms(planner) == [0.0]
    hysteresis = planner.settings.hysteresis
    rng = np.random.default_rng(0)
    for k in range(1, 60):  # the disc moves about by less than the hysteresis, for 3 s
        wobble = rng.uniform(-0.4, 0.4, 2) * hysteresis
        planner.command(k * DT, 0.0, 0.0, 0.0, 1.0, DT, belief(6.0 + wobble[0], 0.3 + wobble[1]))
    assert deforms(planner) == [0.0]


def test_a_far_violation_waits_for_the_interval_an_imminent_one_does_not():
    planner = straight_planner()
    planner.command(0.0, 0.0, 0.0, 0.0, 1.0, DT, belief(8.0, 0.3))
    first = planner.path
    # The estimate moves by 1 m towards the deformed path: the criterion fires, far ahead.
    moved = belief(8.0, 0.3 + 1.0 * np.sign(first.at(8.0)[1] - 0.3))
    t = DT
    while t < planner.settings.replan_interval - 1e-9:
        planner.command(t, 0.0, 0.0, 0.0, 1.0, DT, moved)
        assert planner.path is first, t
        t += DT
    planner.command(planner.settings.replan_interval, 0.0, 0.0, 0.0, 1.0, DT, moved)
    assert len(deforms(planner)) == 2
    # The same obstacle's estimate jumping onto the path just ahead of the robot (a collision is
    # imminent) is re-planned once imminent_interval (0.1 s, two frames) has passed, not frame
    # after frame.
    planner = straight_planner()
    planner.command(0.0, 0.0, 0.0, 0.0, 1.0, DT, belief(8.0, 0.3))
    planner.command(DT, 0.0, 0.0, 0.0, 1.0, DT, belief(2.5, 0.0))
    assert deforms(planner) == [0.0]
    planner.command(2 * DT, 0.0, 0.0, 0.0, 1.0, DT, belief(2.5, 0.0))
    assert deforms(planner) == pytest.approx([0.0, 2 * DT])


def test_a_plan_on_a_spread_belief_clears_the_disc_anywhere_along_its_bearing_ray():
    """A young estimate's centre slides along the bearing ray; a plan made on its spread is not
    violated by the estimate moving within it (no re-plan), one made on the centre alone is."""

    def along(lam: float, spread=(1.0, 1.0)) -> dict:
        return {"obstacle": Belief(lam * np.array([8.0, 0.6]), 2.0, True, 0.0, spread)}

    for spread, replans in (((0.75, 1.25), 1), ((1.0, 1.0), 2)):
        planner = straight_planner()
        planner.command(0.0, 0.0, 0.0, 0.0, 1.0, DT, along(1.0, spread))
        for k, lam in enumerate(np.linspace(1.0, 0.78, 10), start=1):  # towards the robot
            planner.command(k * 0.2, 0.0, 0.0, 0.0, 1.0, DT, along(lam, spread))
        assert len(deforms(planner)) == replans, spread


def test_spread_discs_cover_the_ray_and_keep_the_robot_outside():
    from baselines.agents.reference.planner import INSIDE_MARGIN, SPREAD_SPACING, spread_discs

    beliefs = {"a": Belief(np.array([6.0, 0.0]), 3.0, True, 0.0, (0.5, 1.5)),
               "b": Belief(np.array([0.0, 9.0]), 1.0, False, 0.0)}  # fmt: skip
    discs = [(6.0, 0.0, 3.0), (0.0, 9.0, 1.0)]
    centres, radii, owner, own = spread_discs(beliefs, discs, 0.0, 0.0)
    assert centres[owner == 1].tolist() == [[0.0, 9.0]] and own[owner == 1].all()
    assert centres[own & (owner == 0)].tolist() == [[6.0, 0.0]]
    ray = centres[owner == 0]
    assert np.all(ray[:, 1] == 0.0) and ray[:, 0].min() == 3.0 and ray[:, 0].max() == 9.0
    assert np.all(np.diff(np.sort(ray[:, 0])) <= SPREAD_SPACING * 3.0 + 1e-12)
    clear = np.hypot(*ray.T) - radii[owner == 0]
    assert np.all(clear >= INSIDE_MARGIN - 1e-12) and clear.min() == pytest.approx(INSIDE_MARGIN)


def test_a_remembered_obstacle_is_seen_again_within_the_subtended_angle():
    from baselines.agents.reference.planner import seen_again

    released = {"old": Belief(np.array([4.0, 1.0]), 3.0, False, 0.0)}
    bearing = np.arctan2(1.0, 4.0)  # beta is measured to the right: psi - beta points at it
    assert seen_again(released, 0.0, 0.0, 0.0, 0.2, -bearing + 0.09)
    assert not seen_again(released, 0.0, 0.0, 0.0, 0.2, -bearing + 0.11)
    assert not seen_again({}, 0.0, 0.0, 0.0, 0.2, -bearing)


def test_no_revert_while_an_obstacle_in_range_blocks_the_original_path():
    planner = straight_planner()
    planner.command(0.0, 0.0, 0.0, 0.0, 1.0, DT, belief(6.0, 0.3))
    planner.deformed_for = {"obstacle"}
    # The deformation's obstacle is behind, out of range; a second one ahead is on the original
    # path: no revert (one plan for both), and the revert comes once the path ahead is clear.
    beliefs = {
        "obstacle": Belief(np.array([6.0, 0.3]), 2.0, False, 0.0),
        "next": Belief(np.array([22.0, 0.0]), 2.0, True, 0.0),
    }
    assert not planner.may_revert(13.0, 0.0, beliefs)
    assert planner.may_revert(13.0, 0.0, {"obstacle": beliefs["obstacle"]})


def test_switches_are_attributed_to_the_nearest_obstacle():
    from baselines.commands.reproduce import switches_per_obstacle

    t = np.arange(0.0, 10.0, 1.0)
    traj = {
        "t": t,
        "pose": np.stack([t * 3.0, np.zeros_like(t), np.zeros_like(t)], axis=1),
        "centres": np.array([[8.0, 1.0], [20.0, 2.5]]),
        "radii": np.array([1.0, 2.5]),
        "switch_times": np.array([2.0, 2.5, 4.0, 6.0, 9.0]),
        "switch_kinds": np.array(["deform", "deform_failed", "revert", "deform", "revert"]),
    }
    # x = 6 (obstacle 1), 9 (failed: not a switch), 12 (obstacle 1), 18 and 27 (obstacle 2).
    assert switches_per_obstacle(traj) == {"deform": [1, 1], "revert": [1, 1]}
