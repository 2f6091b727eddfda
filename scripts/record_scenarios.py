"""Record the procedural scenarios that pin the generator: tests/fixtures/procedural_scenarios.npz.

Run from the repository root: ``python scripts/record_scenarios.py``. For seeds 0 to 49 of the
default config, the scenario ``procedural_scenario(default_rng(seed), ...)`` draws: one row each of
the obstacle count, the path's length and end pose ``(x, y, psi)``, then four obstacle rows
``(cx, cy, radius)`` (zeros past the count). ``tests/test_scenarios.py`` checks that the generator
still draws them. A change that alters a seed's scenario is a new version of the ids (``-v1`` was
recorded with the generator of 2026-12-22).
"""

from __future__ import annotations

from pathlib import Path as FilePath

import numpy as np

from vision_avoid_env import make_config, procedural_scenario

OUT = FilePath(__file__).resolve().parents[1] / "tests" / "fixtures" / "procedural_scenarios.npz"
SEEDS = 50
MAX_OBSTACLES = 4


def main() -> None:
    cfg, rows = make_config(), []
    for seed in range(SEEDS):
        sc = procedural_scenario(
            np.random.default_rng(seed), cfg.scenario, cfg.task, cfg.robot.radius
        )
        n, obstacles, path = len(sc.radii), np.zeros((MAX_OBSTACLES, 3)), sc.path
        obstacles[:n, :2], obstacles[:n, 2] = sc.centres, sc.radii
        rows.append([n, path.length, path.x[-1], path.y[-1], path.psi[-1], *obstacles.ravel()])
    np.savez_compressed(OUT, procedural=np.array(rows))
    print(f"wrote {OUT} ({SEEDS} seeds)")


if __name__ == "__main__":
    main()
