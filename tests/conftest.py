"""Shared fixtures: keep every test away from the real results/ folder."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _isolated_results(tmp_path_factory, monkeypatch):
    """Each test writes results to its own temporary folder (ROTORLIB_RESULTS_DIR) and runs
    outside any pipeline notebook (no ROTORLIB_NOTEBOOK / ROTORLIB_CACHE_KEY)."""
    monkeypatch.setenv("ROTORLIB_RESULTS_DIR", str(tmp_path_factory.mktemp("results")))
    monkeypatch.delenv("ROTORLIB_NOTEBOOK", raising=False)
    monkeypatch.delenv("ROTORLIB_CACHE_KEY", raising=False)


@pytest.fixture
def tmp_project(tmp_path, monkeypatch):
    """An empty project (pyproject.toml, data/, notebooks/, results/) used as the project root."""
    root = tmp_path / "project"
    for sub in ("data", "notebooks", "results"):
        (root / sub).mkdir(parents=True)
    (root / "pyproject.toml").write_text('[project]\nname = "toy"\nversion = "0"\n')
    monkeypatch.setenv("ROTORLIB_PROJECT_DIR", str(root))
    monkeypatch.setenv("ROTORLIB_RESULTS_DIR", str(root / "results"))
    return root
