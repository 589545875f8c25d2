"""Shared fixtures: the reference scenes (packaged copies of ../shared/scenarios)."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

from flypath.world import bundled_scenario, bundled_scenario_names  # noqa: E402


@pytest.fixture(scope="session")
def medium():
    return bundled_scenario("medium")


@pytest.fixture(scope="session", params=[n for n in bundled_scenario_names()])
def scene(request):
    return bundled_scenario(request.param)
