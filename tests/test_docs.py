"""The docs site builds with no warnings (``sphinx-build -W``, as ``make docs``), with an API page
for every module of both packages."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("sphinx")
pytest.importorskip("furo")
pytest.importorskip("myst_parser")

ROOT = Path(__file__).resolve().parents[1]


def modules(package: str) -> list[str]:
    names = []
    for path in sorted((ROOT / package).rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def test_the_docs_build_without_warnings_and_document_every_module(tmp_path):
    out = tmp_path / "html"
    env = os.environ | {"PYTHONPATH": str(ROOT)}
    done = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
        + ["-d", str(tmp_path / "doctrees"), str(ROOT / "docs"), str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-5000:]
    for page in ("index", "env", "configuration", "agents", "benchmark", "report", "training"):
        assert (out / f"{page}.html").is_file(), page
    for page in ("reproducing", "speed", "reliability", "api", "contributing", "changelog"):
        assert (out / f"{page}.html").is_file(), page
    for name in modules("vision_avoid_env") + modules("baselines"):
        assert (out / "api" / f"{name}.html").is_file(), name
    report = (out / "report.html").read_text()
    assert "Benchmark report" in report and "figures/fig3.png" not in report  # copied as an image
    assert "<table" in (out / "configuration.html").read_text()
