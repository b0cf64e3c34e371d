"""Shared fixtures: small models built fresh for each test, and the test-data folder."""
from __future__ import annotations

import atexit
import contextlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from hybrid.builder import ModelBuilder
from hybrid.registry import GROUP

DATA = Path(__file__).parent / "data"

# The compiled-code cache of the test session lives in a folder of its own (inherited by
# the command-line runs and worker processes the tests start), never in the user's.
_CACHE = tempfile.mkdtemp(prefix="hybrid-test-cache-")
os.environ["HYBRID_CACHE_DIR"] = _CACHE
os.environ.pop("HYBRID_NO_CACHE", None)
atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)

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


THIRD_PARTY = '''\
"""Gear: a third-party model found through the entry-point group."""
from hybrid import ModelBuilder

VARIANTS = ("slow", "fast")


def build(variant=None):
    rate = {"slow": 1.0, "fast": 10.0}[variant or "slow"]
    b = ModelBuilder("gear", variant=variant)
    x = b.variable("x")
    k = b.parameter("k", rate)
    b.mode("turn", flow={x: k})
    b.initial("turn", {x: 0})
    return b.build()
'''


@pytest.fixture
def third_party(tmp_path, monkeypatch):
    """An installed-looking package: a module and a dist-info with entry_points.txt."""
    site = tmp_path / "site"
    (site / "gearpkg").mkdir(parents=True)
    (site / "gearpkg" / "__init__.py").write_text("")
    (site / "gearpkg" / "gear.py").write_text(THIRD_PARTY)
    (site / "gearpkg" / "broken.py").write_text("import no_such_module_xyz\n")
    dist = site / "gearpkg-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: gearpkg\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(
        f"[{GROUP}]\ngear = gearpkg.gear\nbroken_gear = gearpkg.broken\n")
    monkeypatch.syspath_prepend(str(site))
    yield site
    for name in [m for m in sys.modules if m.startswith("gearpkg")]:
        del sys.modules[name]


@pytest.fixture(scope="session")
def synchronizer_report(tmp_path_factory, request):
    """``hybrid report amt_synchronizer`` rendered once for the whole session (the main
    job takes a minute): ``(folder, result)``. Tests read it and must not change it. It
    is rendered alone, as the tests marked ``alone`` run (see ``_suite_lock``)."""
    from reports.report import render_report
    out = tmp_path_factory.mktemp("sync") / "report"
    with _suite_lock(request.config, True):
        return out, render_report("amt_synchronizer", out, progress=False)


@pytest.fixture(scope="session")
def check_of():
    """``check(load_model(ref))`` computed once per model reference for the session."""
    from hybrid.registry import load_model
    from verify.check import check
    done: dict[str, object] = {}

    def of(ref: str):
        if ref not in done:
            done[ref] = check(load_model(ref))
        return done[ref]
    return of


_SHARED = {"synchronizer_report", "sync_report", "check_of"}
"""Session fixtures that are expensive to build: the tests using them run in one test
process (``--dist loadgroup``), so that each is built once."""
_ALONE = {"synchronizer_report", "sync_report"}
"""Tests of the synchronizer's report run alone: they are the heaviest, and when the solver
budgets were 2 s wall-clock time-outs a second test process beside them changed their
verdicts (budgets are z3 resource units with a wall-clock limit of 3 s now:
docs/checks.md)."""


def pytest_collection_modifyitems(config, items):
    for item in items:
        names = set(getattr(item, "fixturenames", ()))
        if _SHARED & names:
            item.add_marker(pytest.mark.xdist_group("synchronizer"))
        if _ALONE & names or item.path.name == "test_browser.py":
            item.add_marker(pytest.mark.alone)


@contextlib.contextmanager
def _suite_lock(config, exclusive: bool):
    """A lock over the test processes of one run (a file beside their temporary
    folders): ``exclusive`` for a test that must run alone, shared for the others."""
    import fcntl
    factory = getattr(config, "_tmp_path_factory", None)
    if factory is None or not hasattr(config, "workerinput"):
        yield  # one process: nothing runs beside the test
        return
    path = factory.getbasetemp().parent / "alone.lock"
    with open(path, "a+") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


@pytest.fixture(autouse=True)
def _run_alone_or_beside(request):
    """Tests marked ``alone`` hold the suite lock exclusively, the others shared."""
    with _suite_lock(request.config, request.node.get_closest_marker("alone") is not None):
        yield
