"""Shared fixtures: small models built fresh for each test, and the test-data folder."""
from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from hybrid.builder import ModelBuilder

DATA = Path(__file__).parent / "data"

# sympy is slow to build large trees: no per-example deadline. On CI the examples are
# derandomized so that a run is reproducible.
settings.register_profile("hybrid", deadline=None, derandomize=bool(os.environ.get("CI")),
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("hybrid")


@pytest.fixture
def data_dir() -> Path:
    """The folder of model files used by the tests."""
    return DATA


def ball_builder(name: str = "ball") -> tuple[ModelBuilder, dict]:
    """A well-formed bouncing-ball declaration, not yet built, and its symbols."""
    b = ModelBuilder(name)
    h, v = b.variable("h", "m"), b.variable("v", "m/s")
    g = b.parameter("g", 9.81, "m/s^2", "gravity")
    e = b.parameter("e", 0.8, "1", "restitution")
    b.mode("fall", flow={h: v, v: -g}, invariant=h >= 0)
    b.edge("bounce", "fall", "fall", guard=(h <= 0) & (v < 0), reset={v: -e * v})
    b.initial("fall", {h: 1, v: 0})
    return b, {"h": h, "v": v, "g": g, "e": e}


@pytest.fixture
def ball():
    """The built bouncing ball of :func:`ball_builder`."""
    return ball_builder()[0].build()
