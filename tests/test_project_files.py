"""The files people look for: LICENSE, CITATION.cff, CHANGELOG.md, CONTRIBUTING.md, ``py.typed``,
and the wheel's licence metadata (an SPDX expression and the LICENSE file)."""

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import yaml

tomllib = pytest.importorskip("tomllib")  # Python 3.11+

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
VERSION = PYPROJECT["project"]["version"]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """A wheel built from a copy of the sources (no earlier build/ folder can supply a file)."""
    tmp = tmp_path_factory.mktemp("wheel")
    source = tmp / "src"
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, source / name)
    for name in ("configs", "vision_avoid_env", "baselines"):
        shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__"))
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q"]
        + ["-w", str(tmp), str(source)],
        check=True,
        capture_output=True,
    )
    (path,) = tmp.glob("*.whl")
    return zipfile.ZipFile(path)


def test_the_wheel_states_the_mit_licence_and_carries_the_file(wheel):
    names = set(wheel.namelist())
    dist_info = f"vision_avoid_env-{VERSION}.dist-info"
    assert f"{dist_info}/licenses/LICENSE" in names
    metadata = wheel.read(f"{dist_info}/METADATA").decode()
    assert "License-Expression: MIT" in metadata.splitlines()
    assert PYPROJECT["project"]["license"] == "MIT"


def test_both_packages_are_marked_typed(wheel):
    names = set(wheel.namelist())
    assert {"vision_avoid_env/py.typed", "baselines/py.typed"} <= names


def test_license_is_mit_with_the_copyright_holder():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License")
    assert "Copyright (c) 2026 The vision_avoid_env developers" in text
    assert "WITHOUT WARRANTY OF ANY KIND" in text


def test_citation_names_the_software_at_this_version_and_the_paper():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0"
    assert cff["type"] == "software"
    assert str(cff["version"]) == VERSION
    assert cff["license"] == "MIT"
    assert all(author.get("name") or author.get("family-names") for author in cff["authors"])
    (paper,) = cff["references"]
    assert paper["type"] == "article"
    assert (
        paper["title"] == "Vision-Based Obstacle Avoidance of Wheeled Robots Using Fast Estimation"
    )
    assert paper["authors"]


def test_changelog_has_an_unreleased_section_and_this_version():
    headings = [
        line for line in (ROOT / "CHANGELOG.md").read_text().splitlines() if line.startswith("## ")
    ]
    assert headings[0] == "## Unreleased"
    assert any(h.startswith(f"## {VERSION} - ") for h in headings)


def test_contributing_has_the_three_how_tos():
    text = (ROOT / "CONTRIBUTING.md").read_text()
    for heading in ("## A new scenario family", "## A new drop-out model", "## A new agent"):
        assert heading in text
    assert "--policy my_pkg.agents:make" in text


def requirement_names(requirements):
    return {
        r.split(";")[0].split("[")[0].split("=")[0].split(">")[0].split("<")[0].strip().lower()
        for r in requirements
    }


def test_the_extras_bring_what_the_readme_runs():
    """tqdm is core (every long command has a bar); rl brings moviepy (RecordVideo); zoo brings
    rl-zoo3 at the version the configs are written for and what enjoy / -optimize import; dev
    installs all of them and the docs toolchain; ray (the Ray backend) and stats (rliable) are extras,
    the core install is free of Ray and torch."""
    project = PYPROJECT["project"]
    extras = project["optional-dependencies"]
    assert "tqdm" in requirement_names(project["dependencies"])
    assert {"stable-baselines3", "sb3-contrib", "torch", "moviepy"} <= requirement_names(
        extras["rl"]
    )
    assert "rl-zoo3==2.9.2" in extras["zoo"]
    assert {"requests", "pandas", "vision-avoid-env"} <= requirement_names(extras["zoo"])
    assert {"sphinx", "furo", "myst-parser"} <= requirement_names(extras["docs"])
    assert "vision-avoid-env[rl,zoo,docs,ray]" in extras["dev"]
    assert "ray" in requirement_names(extras["ray"]) and "rliable" in requirement_names(
        extras["stats"]
    )
    assert "vision-avoid-env[stats]" in extras["rl"]  # learned agents are shown over their seeds
    assert not {"ray", "torch", "rliable"} & requirement_names(project["dependencies"])


def test_an_installed_wheel_finds_its_configs_by_name_from_any_folder(wheel, tmp_path):
    """``load_config("paper")`` and ``vision-avoid configs --path`` from a folder outside the
    checkout, with the wheel's packages (installed into a folder of their own) first on the path."""
    site = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site)]
        + [wheel.filename],
        check=True,
        capture_output=True,
    )
    script = (
        "import vision_avoid_env, baselines\n"
        "from vision_avoid_env import load_config\n"
        "from baselines.commands.cli import main\n"
        "print(vision_avoid_env.__file__)\n"
        "print(load_config('paper').scenario.kind)\n"
        "main(['configs', '--path', 'train/ppo.yaml'])\n"
    )
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"} | {"PYTHONPATH": str(site)}
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=elsewhere, env=env, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr[-2000:]
    module, kind, ppo = done.stdout.splitlines()
    assert module.startswith(str(site))
    assert kind == "paper"
    assert ppo == str(site / "baselines" / "configs" / "train" / "ppo.yaml")
