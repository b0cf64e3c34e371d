"""`hybrid check` on the synchronizer: the corrected model is clean, the printed one is not."""
import subprocess
import sys
from pathlib import Path

import pytest
import sympy as sp

from hybrid.registry import load_model
from models.amt_synchronizer.deviations import DEVIATIONS, explaining

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def corrected_report(check_of):
    return check_of("amt_synchronizer")


@pytest.fixture
def published_report(check_of):
    return check_of("amt_synchronizer:as_published")


@pytest.mark.slow
def test_corrected_model_has_no_error_and_only_zeno_warnings(corrected_report):
    assert corrected_report.ok
    assert {f.check for f in corrected_report.warnings} <= {"zeno"}


@pytest.mark.slow
def test_printed_model_has_errors(published_report):
    assert not published_report.ok
    kinds = {(f.check, e) for f in published_report.errors for e in f.edges}
    for edge in ("g4", "g12", "g21", "g25", "g26", "g27", "g40", "g41", "g46"):
        assert ("resets", edge) in kinds
    assert {f.mode for f in published_report.errors if f.check == "flows"} == {"S11", "S12"}


@pytest.mark.slow
def test_every_published_finding_maps_to_a_deviation_row(published_report):
    ids = {d.id for d in DEVIATIONS}
    for f in published_report.findings:
        if f.severity == "info":
            continue
        rows = explaining(f.check, f.mode, list(f.edges), f.message)
        assert rows and set(rows) <= ids, f


@pytest.mark.slow
def test_g12_witness_lands_outside_the_lower_wall_invariant(published_report):
    """Substitute the witness: the post-state of g12 violates I7 (printed pi/N vs pi/(2N))."""
    from verify.checks import prepare
    H = prepare(load_model("amt_synchronizer:as_published"))  # the checks' exact model
    finding = next(f for f in published_report.errors if f.check == "resets" and "g12" in f.edges)
    post = {H.variable(k).symbol: sp.Rational(v) for k, v in finding.witness.to_dict()["post"].items()}
    pre = {H.variable(k).symbol: sp.Rational(v) for k, v in finding.witness.to_dict()["state"].items()}
    edge = H.edge("g12")
    assert edge.guard.xreplace(pre) == sp.true
    assert H.mode("S7").invariant.xreplace(post) == sp.false


@pytest.mark.slow
def test_generated_docs_are_up_to_date():
    proc = subprocess.run([sys.executable, str(ROOT / "docs" / "generate.py"), "--check"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
