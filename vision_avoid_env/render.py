"""Rendering with pygame-ce (imported lazily): a top-down view and a strip with the camera's view.

The top-down view shows the prescribed path, the robot's trail, obstacles with their true danger zones,
the robot, its sensor range and field of view, and highlights the obstacles measured this frame. The
strip below maps bearing to the horizontal axis and draws each measured slot as a bar of width alpha,
as the image processing reports it (noisy). Works headless: ``rgb_array`` never opens a window.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from .core import layout as L

WIDTH, HEIGHT, STRIP = 800, 560, 90
_BG, _PATH, _TRAIL = (250, 250, 247), (150, 150, 150), (40, 90, 200)
_OBSTACLE, _DANGER, _SEEN = (70, 70, 70), (220, 80, 80), (40, 170, 60)


def _import_pygame():
    try:
        import pygame
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError("rendering needs pygame-ce: pip install pygame-ce") from exc
    return pygame


@dataclass(frozen=True)
class View:
    """What a frame draws: the env's state as :meth:`VisionAvoidEnv.render` hands it over."""

    config: object  # the env's EnvConfig
    scenario: object  # the episode's Scenario (path, centres, radii)
    danger_radii: np.ndarray
    trail: list  # (x, y) of the robot so far
    pose: tuple  # (x, y, psi)
    time: float  # s
    progress: float  # fraction of the path's length
    camera_rows: np.ndarray  # (n_slots, 5): s, alpha, beta, time_since_seen, track_age
    slot_obstacle: np.ndarray  # obstacle of each slot, -1 for a free slot


def episode_view(sim, i: int, config, scenario, trail: list) -> View:
    """The :class:`View` of episode ``i`` of a :class:`~vision_avoid_env.core.batch.EpisodeBatch`
    ``sim`` (the single env's one episode, or a sub-env of the vector env), whose ``scenario`` and
    robot ``trail`` the front end keeps."""
    pose = sim.pose[i]
    n_camera = 5 * config.camera.n_slots
    return View(
        config=config,
        scenario=scenario,
        danger_radii=np.asarray(scenario.radii, dtype=float) + config.task.safety_distance,
        trail=trail,
        pose=(pose[L.X].item(), pose[L.Y].item(), pose[L.PSI].item()),
        time=pose[L.T].item(),
        progress=(pose[L.S] / pose[L.LENGTH]).item(),
        camera_rows=sim.obs[i, :n_camera].reshape(-1, 5),
        slot_obstacle=sim.slot_obstacle[i],
    )


class Renderer:
    """Draws a :class:`View` of a :class:`~vision_avoid_env.env.VisionAvoidEnv`; one per env."""

    def __init__(self, mode: str, fps: int):
        if mode == "rgb_array":
            os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        # SDL's SIGINT/SIGTERM handlers would outlive a fork: the workers of an AsyncVectorEnv
        # forked after a render then ignore close(terminate=True).
        os.environ.setdefault("SDL_NO_SIGNAL_HANDLERS", "1")
        self.pygame = pg = _import_pygame()
        pg.display.init()
        pg.font.init()
        self.mode, self.fps = mode, fps
        self.surface = pg.Surface((WIDTH, HEIGHT + STRIP))
        self.window = pg.display.set_mode((WIDTH, HEIGHT + STRIP)) if mode == "human" else None
        self.clock = pg.time.Clock() if mode == "human" else None
        self.font = pg.font.Font(None, 18)
        self._view = None

    def _fit(self, env) -> None:
        """World-to-screen transform that fits the path, obstacles and sensor range."""
        path, c, r = env.scenario.path, np.reshape(env.scenario.centres, (-1, 2)), env.danger_radii
        xs = np.concatenate((path.x, c[:, 0] - r, c[:, 0] + r))
        ys = np.concatenate((path.y, c[:, 1] - r, c[:, 1] + r))
        margin = env.config.camera.sensor_range
        x0, x1 = xs.min() - margin, xs.max() + margin
        y0, y1 = ys.min() - margin, ys.max() + margin
        scale = min(WIDTH / (x1 - x0), HEIGHT / (y1 - y0))
        self._view = (x0, y0, x1, y1, scale, env.scenario)  # (the object: an id can be reused)

    def _px(self, x, y):
        x0, y0, x1, y1, k, _ = self._view
        cx = 0.5 * (WIDTH - k * (x1 - x0))
        cy = 0.5 * (HEIGHT - k * (y1 - y0))
        return int(cx + k * (x - x0)), int(HEIGHT - cy - k * (y - y0))

    def draw(self, env: View):
        pg = self.pygame
        if self._view is None or self._view[5] is not env.scenario:
            self._fit(env)
        k = self._view[4]
        surf = self.surface
        surf.fill(_BG)
        path = env.scenario.path
        step = max(1, path.x.size // 400)
        pg.draw.lines(
            surf, _PATH, False, [self._px(x, y) for x, y in zip(path.x[::step], path.y[::step])], 2
        )
        if len(env.trail) > 1:
            pg.draw.lines(surf, _TRAIL, False, [self._px(x, y) for x, y in env.trail], 2)
        seen = set(int(i) for i in env.slot_obstacle[env.camera_rows[:, 0] > 0.5])
        obstacles = zip(
            np.reshape(env.scenario.centres, (-1, 2)), env.scenario.radii, env.danger_radii
        )
        for i, ((cx, cy), radius, danger) in enumerate(obstacles):
            centre = self._px(cx, cy)
            pg.draw.circle(surf, _DANGER, centre, max(1, int(danger * k)), 1)
            pg.draw.circle(surf, _OBSTACLE, centre, max(1, int(radius * k)))
            if i in seen:
                pg.draw.circle(surf, _SEEN, centre, max(2, int(radius * k)) + 2, 3)
        x, y, psi = env.pose
        cam = env.config.camera
        rs = cam.sensor_range
        pg.draw.circle(surf, (200, 200, 230), self._px(x, y), max(1, int(rs * k)), 1)
        half = math.radians(cam.fov_deg) / 2
        if half < math.pi:
            for side in (-1, 1):
                ex, ey = x + rs * math.cos(psi + side * half), y + rs * math.sin(psi + side * half)
                pg.draw.line(surf, (160, 160, 220), self._px(x, y), self._px(ex, ey), 1)
        body = max(3, int(env.config.robot.radius * k))
        nose = self._px(
            x + 2 * env.config.robot.radius * math.cos(psi),
            y + 2 * env.config.robot.radius * math.sin(psi),
        )
        pg.draw.circle(surf, _TRAIL, self._px(x, y), body)
        pg.draw.line(surf, (0, 0, 0), self._px(x, y), nose, 2)
        self._draw_strip(env)
        label = f"t = {env.time:5.2f} s   progress {100 * env.progress:5.1f} %"
        surf.blit(self.font.render(label, True, (0, 0, 0)), (8, 8))
        if self.mode == "human":
            pg.event.pump()
            self.window.blit(surf, (0, 0))
            pg.display.flip()
            self.clock.tick(self.fps)
            return None
        return np.transpose(np.array(pg.surfarray.pixels3d(surf)), (1, 0, 2)).copy()

    def _draw_strip(self, env) -> None:
        """Camera view: bearing across (left of the robot on the left), subtended angle as bar width."""
        pg = self.pygame
        top = HEIGHT
        pg.draw.rect(self.surface, (30, 30, 40), (0, top, WIDTH, STRIP))
        half = min(math.radians(env.config.camera.fov_deg) / 2, math.pi)
        for s, alpha, beta in env.camera_rows[:, :3]:
            if s < 0.5:
                continue
            # beta = psi - lambda > 0 for obstacles on the right: they appear right of centre.
            u0 = (beta - alpha / 2 + half) / (2 * half)
            u1 = (beta + alpha / 2 + half) / (2 * half)
            x0, x1 = int(max(u0, 0.0) * WIDTH), int(min(u1, 1.0) * WIDTH)
            if x1 > x0:
                pg.draw.rect(self.surface, (200, 200, 210), (x0, top + 15, x1 - x0, STRIP - 30))
        pg.draw.line(self.surface, (90, 90, 110), (WIDTH // 2, top), (WIDTH // 2, top + STRIP), 1)

    def close(self) -> None:
        if self.window is not None:
            self.pygame.display.quit()
