"""Scenarios: a prescribed path plus circular obstacles (centres, true radii).

Two families:

* :func:`paper_scenario`: the paper's Sec. IV example (docs/conventions.md, section 7). The paper does not
  give the path's end points; this project uses two G2 quintic segments through
  ``(0, 0, 0) -> (15, 1.5, atan2(3, 32)) -> (32, 3, 0)`` (x m, y m, heading rad, curvature 0), which passes
  through both danger zones. Obstacle 2 has ``L2 = 2.5 > L_max = 2``: the paper's own example violates
  its assumption ``L_i <= L_max``; the scenario reports it in :attr:`Scenario.oversize`.
* :func:`procedural_scenario`: a random path of quintic segments with obstacles placed on it so the
  undeformed path crosses every danger zone ``L_i + d``, danger zones of distinct obstacles apart by
  at least ``gap`` (so a way around each exists), start and goal clear; deterministic for a given
  generator state.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .config import ConfigError, EnvConfig, ScenarioConfig, TaskConfig
from .core import procedural as G
from .core.pcg64 import N_STREAM, restore, stream_of
from .paths import _CUSP, DEFAULT_DS, Path, Waypoint

#: Attempts of the procedural generator before it gives up on a configuration.
MAX_ATTEMPTS = 200
#: Procedural paths stay gentler than this curvature (1/m), so the prescribed path itself is easy.
_MAX_CURVATURE = 0.4
#: Most path table points the procedural generator tabulates for one scenario, over all its attempts:
#: 80 km of path. It binds only where paths are kilometres long (200 attempts at 400 m stay below
#: it), so that such settings fail in a second or two rather than after minutes.
MAX_TABLE_POINTS = 4_000_000


@dataclass(frozen=True)
class Scenario:
    """A prescribed path and static circular obstacles.

    Attributes
    ----------
    path : the prescribed path (what agents receive).
    centres : obstacle centres (n, 2), m. Privileged: agents never see them.
    radii : true obstacle radii L_i (n,), m. Privileged.
    name : a label for logs and plots.
    oversize : indices of obstacles with ``L_i > L_max`` (the agents' prior is violated).
    """

    path: Path
    centres: np.ndarray
    radii: np.ndarray
    name: str = "custom"
    oversize: tuple[int, ...] = field(default=())

    def validate(self, robot_radius: float, goal_tolerance: float) -> None:
        """Reject layouts the env cannot simulate meaningfully, with a one-line ValueError."""
        c, r = np.asarray(self.centres, dtype=float), np.asarray(self.radii, dtype=float)
        if c.ndim != 2 or c.shape[1] != 2 or r.shape != (c.shape[0],):
            raise ValueError(
                "scenario obstacles need centres of shape (n, 2) and radii of shape (n,)"
            )
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(r))):
            raise ValueError("scenario obstacle centres and radii must be finite")
        if np.any(r <= 0.0):
            raise ValueError("scenario obstacle radii must be positive")
        gaps = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1)) - (
            r[:, None] + r[None, :]
        )
        np.fill_diagonal(gaps, np.inf)
        if np.any(gaps < 0.0):
            i, j = np.unravel_index(np.argmin(gaps), gaps.shape)
            raise ValueError(f"scenario obstacles {i} and {j} overlap: give disjoint obstacles")
        goal = self.path.end
        if np.any(
            np.hypot(c[:, 0] - goal.x, c[:, 1] - goal.y) <= r + robot_radius + goal_tolerance
        ):
            raise ValueError("the path's goal lies on an obstacle: the goal must be reachable")
        self.check_start(None, robot_radius, goal_tolerance)

    def check_start(
        self, start: tuple[float, float] | None, robot_radius: float, goal_tolerance: float
    ) -> None:
        """Reject a start position ``(x, y)`` (m; None: the path's start) where the episode would
        end at its first step, with a one-line ValueError: the robot disc touching an obstacle
        (a collision), or within ``goal_tolerance`` of the goal (a success without a move, as on a
        closed path whose start is its goal)."""
        x, y = (self.path.start.x, self.path.start.y) if start is None else start[:2]
        where = "the path's start" if start is None else f"start_pose ({x:g}, {y:g})"
        c, r = np.asarray(self.centres, dtype=float).reshape(-1, 2), np.asarray(self.radii)
        touching = np.flatnonzero(np.hypot(c[:, 0] - x, c[:, 1] - y) <= r + robot_radius)
        if touching.size:
            raise ValueError(
                f"the robot would start on an obstacle (obstacle {touching[0]}) at {where}: move "
                "the start or the obstacle"
            )
        goal = self.path.end
        if math.hypot(goal.x - x, goal.y - y) <= goal_tolerance:
            raise ValueError(
                f"{where} lies within goal_tolerance ({goal_tolerance:g} m) of the goal (a closed "
                "path?): the episode would succeed without a move"
            )


@lru_cache(maxsize=8)
def paper_scenario(l_max: float = 2.0) -> Scenario:
    """The Sec. IV example: obstacles at (8, 1) with L = 1 and (20, 2.5) with L = 2.5."""
    path = Path.from_waypoints(
        [
            Waypoint(0.0, 0.0, 0.0),
            Waypoint(15.0, 1.5, math.atan2(3.0, 32.0)),
            Waypoint(32.0, 3.0, 0.0),
        ]
    )
    radii = np.array([1.0, 2.5])
    oversize = tuple(int(i) for i in np.flatnonzero(radii > l_max))
    return Scenario(
        path, np.array([[8.0, 1.0], [20.0, 2.5]]), radii, name="paper-sec4", oversize=oversize
    )


def generator_parameters(cfg: ScenarioConfig, task: TaskConfig, robot_radius: float) -> np.ndarray:
    """The parameter vector ``gp`` of the generator's kernels (:mod:`~vision_avoid_env.core.procedural`)."""
    gp = np.zeros(G.N_GP)
    gp[G.N_MIN], gp[G.N_MAX] = cfg.n_obstacles_min, cfg.n_obstacles_max
    gp[G.RADIUS_MIN], gp[G.RADIUS_MAX] = cfg.radius_min, cfg.radius_max
    gp[G.P_OVERSIZE] = cfg.oversize_probability
    gp[G.OVERSIZE_LOW], gp[G.OVERSIZE_HIGH] = task.l_max, cfg.oversize_factor * task.l_max
    gp[G.SAFETY], gp[G.GAP] = task.safety_distance, cfg.gap
    gp[G.LEAD_IN], gp[G.LEAD_OUT] = cfg.lead_in, cfg.lead_out
    gp[G.SEGMENT_MIN], gp[G.SEGMENT_MAX] = cfg.segment_length_min, cfg.segment_length_max
    gp[G.MAX_TURN] = math.radians(cfg.max_turn_deg)
    gp[G.DS], gp[G.MAX_CURVATURE] = DEFAULT_DS, _MAX_CURVATURE
    gp[G.ROBOT_RADIUS], gp[G.GOAL_TOLERANCE] = robot_radius, task.goal_tolerance
    return gp


def procedural_scenario(
    rng: np.random.Generator, cfg: ScenarioConfig, task: TaskConfig, robot_radius: float
) -> Scenario:
    """Draw a random scenario from ``rng`` (a PCG64 generator; see the module docstring for the
    invariants it guarantees and :mod:`~vision_avoid_env.core.procedural` for the draws).

    Settings under which no scenario can be drawn give a one-line :class:`ConfigError` naming the
    rule the attempts broke most and the settings that relax it: after ``MAX_ATTEMPTS``
    attempts, or at once when the paths grow so long that their tables pass
    ``MAX_TABLE_POINTS`` (a refusal never changes a draw that succeeds).
    """
    stream = stream_of(rng)
    try:
        return draw_procedural(stream, cfg, task, robot_radius)
    finally:
        restore(rng, stream)


def draw_procedural(
    stream: np.ndarray, cfg: ScenarioConfig, task: TaskConfig, robot_radius: float
) -> Scenario:
    """:func:`procedural_scenario` drawing from a PCG64 stream array
    (:mod:`~vision_avoid_env.core.pcg64`), which it moves on."""
    outcome, segments, nodes, step, size, centres, radii, oversize, refused, longest = (
        G.draw_scenario(
            stream, _parameters(cfg, task, robot_radius), MAX_ATTEMPTS, MAX_TABLE_POINTS
        )
    )
    if outcome != G.SCENARIO:
        raise refusal(outcome, refused, longest, cfg, task)
    path = Path.of_chain((segments, nodes), step, size)
    return Scenario(path, centres, radii, "procedural", _indices(oversize))


def _indices(flags: np.ndarray) -> tuple[int, ...]:
    """The indices of the True entries of a bool array, as a tuple of ints."""
    return tuple(np.flatnonzero(flags).tolist()) if flags.any() else ()


class ScenarioDraw:
    """A procedural scenario as the generator state it is drawn from, drawn when first read.

    The env draws an episode's scenario into its arrays (:mod:`~vision_avoid_env.core.episode`);
    the scenario's objects (:class:`DrawnScenario` and its path) hold this record of where the
    draw started and draw it again, the same numbers, when one of them is first read: an
    autoreset makes no copy of a scenario that nobody reads.
    """

    __slots__ = ("words", "gp", "_drawn")

    def __init__(self, words: bytes, gp: np.ndarray):
        self.words, self.gp = words, gp  # (a PCG64 stream's uint64 words; the generator's
        self._drawn = None  # parameters)

    def drawn(self) -> tuple:
        """``(segments, nodes, centres, radii)`` of the draw (made at the first call)."""
        if self._drawn is None:
            stream = np.frombuffer(self.words, dtype=np.uint64).copy()
            out = G.draw_scenario(stream, self.gp, MAX_ATTEMPTS, MAX_TABLE_POINTS)
            self._drawn = out[1], out[2], out[5], out[6]
        return self._drawn

    def chain(self) -> tuple:
        """The path's chain ``(segments, nodes)`` (:meth:`Path.of_chain`)."""
        return self.drawn()[:2]

    def __getstate__(self) -> tuple:
        """What ``pickle`` and ``copy`` keep: where the draw starts (the draw is made again)."""
        return self.words, self.gp

    def __setstate__(self, state: tuple) -> None:
        self.__init__(*state)


class DrawnScenario(Scenario):
    """A procedural :class:`Scenario` of a :class:`ScenarioDraw`: its path is sampled and its
    obstacles are read from the draw when first used; ``name`` and ``oversize`` are known at
    once (the env reports them at each reset)."""

    def __init__(self, draw: ScenarioDraw, step: float, size: int, oversize: tuple[int, ...]):
        path = Path.of_chain(draw, step, size)  # (a frozen dataclass: its fields set directly)
        vars(self).update(_draw=draw, path=path, name="procedural", oversize=oversize)

    def __getattr__(self, name: str):
        if name not in ("centres", "radii") or "_draw" not in self.__dict__:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        _, _, centres, radii = self._draw.drawn()
        object.__setattr__(self, "centres", centres)
        object.__setattr__(self, "radii", radii)
        return getattr(self, name)


def drawn_scenarios(words: bytes, gp: np.ndarray, drawn: list) -> list:
    """The :class:`DrawnScenario` of each episode the core drew
    (:func:`~vision_avoid_env.core.episode.start_procedural`): ``words`` the bytes of their
    generators' states before the draws (``N_STREAM`` uint64 words each); ``drawn`` (a row
    each) its table's spacing and size and its obstacles' oversize flags as the bits of a
    number."""
    w = 8 * N_STREAM  # (bytes of a state)
    return [
        DrawnScenario(
            ScenarioDraw(words[k * w : (k + 1) * w], gp), step, int(size),
            _bits(int(bits)) if bits else (),
        )
        for k, (step, size, bits) in enumerate(drawn)
    ]  # fmt: skip


def _bits(bits: int) -> tuple[int, ...]:
    """The indices of the set bits of ``bits``, in increasing order."""
    return tuple(j for j in range(bits.bit_length()) if bits >> j & 1)


def refusal(outcome: int, refused: np.ndarray, longest: float, cfg, task) -> Exception:
    """The error of an episode whose attempts drew no scenario: ``outcome``, ``refused`` and
    ``longest`` as :func:`~vision_avoid_env.core.procedural.draw_scenario` gives them."""
    if outcome == G.NOT_FINITE:
        return ValueError("a path table must be finite")
    if outcome == G.SCENARIO_CUSP:
        return ValueError(_CUSP)
    if outcome == G.TOO_LONG:
        return ConfigError(
            f"the procedural paths are too long to draw (about {longest:.0f} m "
            "each): lower scenario.n_obstacles_max, scenario.radius_max, scenario.gap, "
            "scenario.lead_in or scenario.lead_out"
        )
    reason = _REFUSALS[int(np.argmax(refused))]
    return ConfigError(
        f"the procedural generator drew no valid scenario in {MAX_ATTEMPTS} attempts "
        f"({int(refused.max())} with {_REFUSAL_HINTS[reason].format(cfg=cfg, task=task)}"
    )


#: Why a procedural attempt was refused: what the error says and the settings it names.
_REFUSAL_HINTS = {
    "curvature": (
        f"a path curvier than {_MAX_CURVATURE} 1/m): lower scenario.max_turn_deg "
        "({cfg.max_turn_deg:g}) or raise scenario.segment_length_min/max "
        "({cfg.segment_length_min:g}, {cfg.segment_length_max:g} m)"
    ),
    "gap": (
        "danger zones closer than scenario.gap = {cfg.gap:g} m): lower scenario.gap, "
        "scenario.radius_max ({cfg.radius_max:g} m), task.safety_distance "
        "({task.safety_distance:g} m) or scenario.n_obstacles_max ({cfg.n_obstacles_max}), or "
        "raise scenario.segment_length_min (straighter paths)"
    ),
    "ends": (
        "the start or the goal in a danger zone): raise scenario.lead_in ({cfg.lead_in:g} m) or "
        "scenario.lead_out ({cfg.lead_out:g} m), or lower task.goal_tolerance "
        "({task.goal_tolerance:g} m) or scenario.radius_max ({cfg.radius_max:g} m)"
    ),
}


#: The reason of each column of the kernels' refusal counts (too curved, then each layout fault
#: of :func:`~vision_avoid_env.core.procedural.layout_fault`).
_REFUSALS = ("curvature", "gap", "ends")


@lru_cache(maxsize=16)
def _parameters(cfg: ScenarioConfig, task: TaskConfig, robot_radius: float) -> np.ndarray:
    gp = generator_parameters(cfg, task, robot_radius)
    gp.setflags(write=False)
    return gp


#: Options a reset accepts (besides the vector env's ``reset_mask``).
RESET_OPTIONS = ("scenario", "start_pose")


def episode_start(options: Mapping, cfg: EnvConfig, stream: np.ndarray):
    """The scenario and start pose of a reset with ``options`` (see the env's Starting State).

    Returns ``(scenario, start_pose)``: the scenario of ``options["scenario"]`` (validated), else
    the config's (the paper's, or one drawn from the episode's PCG64 ``stream`` array);
    ``start_pose`` ``(x, y, psi)`` floats or None for the path start. Bad options raise a
    one-line ValueError, and so does a start where the episode would end at once
    (:meth:`Scenario.check_start`).
    """
    unknown = set(options) - set(RESET_OPTIONS)
    if unknown:
        raise ValueError(f"unknown reset option(s) {sorted(unknown)}; known: {list(RESET_OPTIONS)}")
    spec = options.get("scenario")
    if spec is None:
        if cfg.scenario.kind == "paper":
            scenario = paper_scenario(cfg.task.l_max)
        else:
            scenario = draw_procedural(stream, cfg.scenario, cfg.task, cfg.robot.radius)
    else:
        scenario = _scenario_of(spec, cfg.task.l_max)
        scenario.validate(cfg.robot.radius, cfg.task.goal_tolerance)
    start = options.get("start_pose")
    start = None if start is None else _start_pose(start)
    if start is not None:  # (a scenario's own start is checked by validate, or clear by design)
        scenario.check_start(start, cfg.robot.radius, cfg.task.goal_tolerance)
    return scenario, start


def _scenario_of(spec, l_max: float) -> Scenario:
    if isinstance(spec, Scenario):
        return spec
    if isinstance(spec, Mapping):
        keys = {"waypoints", "centres", "radii"}
        if keys - set(spec):
            raise ValueError(f"scenario mapping lacks {sorted(keys - set(spec))}")
        if set(spec) - keys:
            raise ValueError(
                f"unknown scenario key(s) {sorted(set(spec) - keys)}; known: {sorted(keys)}"
            )
        path = Path.from_waypoints(spec["waypoints"])
        radii = np.asarray(spec["radii"], dtype=float)
        oversize = tuple(int(i) for i in np.flatnonzero(radii > l_max))
        centres = np.asarray(spec["centres"], dtype=float).reshape(-1, 2)
        return Scenario(path, centres, radii, "custom", oversize)
    raise ValueError(
        f"reset option 'scenario' must be a Scenario or a mapping, got {type(spec).__name__}"
    )


def _start_pose(start) -> tuple[float, float, float]:
    """``(x, y, psi)`` of a ``start_pose`` reset option as floats; ValueError unless it is three
    finite numbers."""
    try:
        pose = tuple(float(v) for v in start)
    except (TypeError, ValueError):
        pose = ()
    if len(pose) != 3 or not all(math.isfinite(v) for v in pose):
        raise ValueError(
            f"reset option 'start_pose' must be three finite numbers (x, y, psi), got {start!r}"
        )
    return pose
