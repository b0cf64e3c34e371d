"""The synchronizer model of Chen & Tian (2016): structure, the Sect. 4.1 run, its physics."""
import math
from pathlib import Path

import pytest
import sympy as sp

from hybrid.registry import load_model
from hybrid.simulation import simulate

PAPER_MODES = [f"S{i}" for i in range(1, 16)]
PAPER_EDGES = [f"g{i}" for i in range(1, 49)]


@pytest.fixture(scope="module")
def corrected():
    return load_model("amt_synchronizer")


@pytest.fixture(scope="module")
def published():
    return load_model("amt_synchronizer:as_published")


def test_as_published_has_exactly_the_papers_15_modes_and_48_guards(published):
    assert [m.id for m in published.modes] == PAPER_MODES
    assert [m.label for m in published.modes] == [f"Σ{i}" for i in range(1, 16)]
    assert sorted(e.id for e in published.edges) == sorted(PAPER_EDGES)
    assert published.mode("S15").terminal


def test_corrected_keeps_every_paper_id_and_names_its_additions_apart(corrected):
    ids = {m.id for m in corrected.modes}
    assert set(PAPER_MODES) <= ids
    assert not any(i.startswith("S") and i[1:].isdigit() and i not in PAPER_MODES for i in ids)
    assert set(PAPER_EDGES) <= {e.id for e in corrected.edges}
    self_loops = {e.id for e in corrected.edges if e.is_self_loop}
    assert {"g7", "g10", "g16", "g19", "g23", "g24", "g42", "g43"} <= self_loops
    assert corrected.graph.number_of_edges() == len(corrected.edges)


def test_ten_continuous_variables_of_sect_3_2(corrected):
    assert {v.name for v in corrected.variables} == {
        "v_slv", "omega_slv", "v_syn", "omega_syn", "omega_gr",
        "x_slv", "theta_slv", "x_syn", "theta_syn", "theta_gr"}


@pytest.mark.parametrize("engine", ["exact", "numeric"])
def test_sect_4_1_example_is_reproduced(corrected, engine):
    trace = simulate(corrected, t_end=1.0, engine=engine)
    assert trace.status == "terminal"
    paper_modes = [m for m in trace.modes if m in PAPER_MODES]
    assert paper_modes == ["S1", "S2", "S3", "S5", "S7", "S9", "S11", "S13", "S14", "S15"]
    m = trace.metrics
    assert 3 <= m["clutch_impacts"] <= 6
    assert m["t_sum"] == pytest.approx(0.1693, rel=0.02)
    assert m["I_max"] == pytest.approx(1.41, rel=0.05)
    assert m["I_max_source"] == "clutch"
    # Sect. 4.1: the ring phase is case 5 of Sect. 2.1, the clutch phase case 4 of Sect. 2.2
    # (all impacts on the reverse chamfer U)
    assert (m["ring_case"], m["clutch_case"]) == (5, 4)
    walls = {e.edge for e in trace.events if e.edge in ("g42", "g43", "g42s", "g43s")}
    assert walls <= {"g43", "g43s"}


def test_engines_agree_on_the_sect_4_1_run(corrected):
    exact = simulate(corrected, t_end=1.0, engine="exact")
    numeric = simulate(corrected, t_end=1.0, engine="numeric")
    assert [e.edge for e in exact.events] == [e.edge for e in numeric.events]
    for a, b in zip(exact.events, numeric.events):
        assert abs(a.t - b.t) < 1e-9
    assert exact.metrics["clutch_case"] == numeric.metrics["clutch_case"]


def _equalities(expr):
    if isinstance(expr, sp.Eq):
        return [expr]
    if isinstance(expr, sp.And):
        return [a for arg in expr.args for a in _equalities(arg)]
    return []


def _lie(mode, expr, state):
    f = expr.lhs - expr.rhs
    return sp.simplify(sum(sp.diff(f, x) * mode.flow[x] for x in state))


def _velocity_solution(H, equalities):
    """Solve the invariant's velocity-level equalities (no positions) for some velocities."""
    positions = {H.variable(n).symbol for n in ("x_slv", "theta_slv", "x_syn", "theta_syn",
                                                  "theta_gr")}
    velocity_level = [e.lhs - e.rhs for e in equalities if not (e.free_symbols & positions)]
    return sp.solve(velocity_level, dict=True)[0] if velocity_level else {}


def test_corrected_flows_preserve_every_equality_invariant(corrected):
    """Each equality's Lie derivative vanishes on the invariant (position constraints
    differentiate into the velocity constraints)."""
    C = corrected.concrete(exact=True)
    for mode in C.modes:
        inv = mode.invariant
        if mode.id == "S6":  # one of the two slot walls: the wall disjunction drops out
            inv = sp.And(*[a for a in inv.args if not isinstance(a, sp.Or)])
        equalities = _equalities(inv)
        on_invariant = _velocity_solution(C, equalities)
        for eq in equalities:
            lie = _lie(mode, eq, C.state_symbols)
            assert sp.simplify(lie.subs(on_invariant)) == 0, (mode.id, eq, lie)


def test_printed_equation_15_violates_invariant_I11(published):
    """The sign of the chamfer torque on the ring in (15) contradicts (16) and I11."""
    C = published.concrete(exact=True)
    mode = C.mode("S11")
    eq = next(e for e in _equalities(mode.invariant) if e.has(C.variable("v_slv").symbol))
    lie = _lie(mode, eq, C.state_symbols)
    assert abs(float(lie)) > 1.0  # rad*m/s^2: the constraint drifts at once


def test_derived_axial_stops_follow_the_chamfer_geometry(corrected, published):
    p = corrected.parameter_values
    t = math.tan(p["alpha_gr"])
    half = math.pi * p["r_gr"] / (2 * p["N"] * t)
    subs = corrected.parameter_substitution()
    values = {a.name: float(a.expr.xreplace(subs))
              for a in corrected.auxiliaries if a.name in ("x4", "x5", "x7")}
    assert values["x4"] == pytest.approx(p["x3"] + half, rel=1e-12)
    assert values["x5"] == pytest.approx(p["x3"] + 2 * half, rel=1e-12)
    assert values["x7"] == pytest.approx(p["x6"] + (2 * half * t - p["c_gr"]) / t, rel=1e-12)
    for name, value in values.items():  # the printed variant starts from the same geometry
        assert published.parameter(name).value == pytest.approx(value, rel=1e-12)
    assert p["x3"] < values["x4"] < values["x5"] < p["x6"] < values["x7"] < p["x8"]


def test_dtheta0_sets_the_tooth_position_on_arrival_at_the_clutch_gear(corrected):
    trace = simulate(corrected, parameters={"dtheta0": 0.02}, t_end=1.0)
    arrival = next(e for e in trace.events if e.edge == "g40")
    assert arrival.post["theta_slv"] - arrival.post["theta_gr"] == pytest.approx(0.02, abs=1e-12)


def test_every_impact_edge_records_its_impulse(corrected):
    trace = simulate(corrected, t_end=1.0)
    for ev in trace.events:
        edge = corrected.edge(ev.edge)
        assert (ev.impulse is not None) == (edge.impulse is not None)
    first = next(e for e in trace.events if e.edge in ("g42", "g43"))
    assert first.impulse == pytest.approx(trace.metrics["I_max"])


def test_clutch_case_follows_the_papers_five_ways():
    from models.amt_synchronizer.metrics import CLUTCH_WAYS, clutch_way_of
    # with the sleeve faster, U is the reverse chamfer (Sect. 4.1), L the obverse (Sect. 4.2)
    assert [clutch_way_of(w, dw=3.0) for w in ([], ["L"], ["L", "U"], ["U", "U"], ["U", "L"])] \
        == [3, 1, 2, 4, 5]
    # the mirror: with the gear faster the chamfers swap roles
    assert [clutch_way_of(w, dw=-3.0) for w in (["U"], ["U", "L"], ["L"], ["L", "U"])] \
        == [1, 2, 4, 5]
    assert CLUTCH_WAYS[2] == "obverse contacting + forward + reverse contacting"


def test_retreat_behind_the_ring_is_found_without_the_release_edges_and_ended_with_them():
    from models.amt_synchronizer.model import declare
    printed = simulate(declare("corrected", release=False).build(), parameters={"Fs": 200.0},
                       t_end=1.0)
    behind = printed.metrics["retreat_behind_x1"]
    assert behind > 0.005   # 6.9 mm at the shipped parameters (docs, D19)
    # substitute back: a segment of a cone-torque mode holds a state that far behind x1
    k = printed.variables.index("x_slv")
    lowest = min(seg.sample(200)[1][:, k].min() for seg in printed.segments
                 if seg.mode in ("S3", "S5", "S7"))
    # (the metric takes the exact minimum of each closed-form segment: 200 samples come
    # within a micrometre of it from above)
    assert 0 <= behind - (printed.parameters["x1"] - lowest) < 1e-6
    fixed = simulate(load_model("amt_synchronizer"), parameters={"Fs": 200.0}, t_end=1.0)
    assert fixed.status == "terminal" and fixed.metrics["retreat_behind_x1"] == 0.0
    assert "back_S7" in [e.edge for e in fixed.events]


@pytest.mark.slow
def test_no_run_of_the_force_study_retreats_with_cone_torque():
    from hybrid.grid import parse_grid
    H = load_model("amt_synchronizer")
    grid = parse_grid(H, ["Fs=100:300:21", "dtheta0=-pi/N:pi/N:100"], H.parameter_values)
    worst = max(simulate(H, parameters=p, t_end=1.0).metrics["retreat_behind_x1"]
                for p in grid)
    assert worst == 0.0


def test_friction_on_the_splines_opposes_the_sleeve_in_the_corrected_model(corrected, published):
    for H, sign in ((corrected, -1), (published, 1)):
        p = H.parameter_values
        a = float(H.expand(H.mode("S14").flow[H.variable("v_slv").symbol]).subs(
            {H.parameter(n).symbol: v for n, v in p.items()}))
        assert sign * (a - p["Fs"] / p["m_slv"]) > 0


def test_the_ring_is_counted_once_in_the_sleeves_inertia(corrected, published):
    for H, inertia in ((corrected, "J_out"), (published, None)):
        p = H.parameter_values
        for mode in ("S3", "S5"):
            rate = float(H.expand(H.mode(mode).flow[H.variable("omega_slv").symbol]).subs(
                {H.parameter(n).symbol: v for n, v in p.items()}))
            J = p[inertia] if inertia else p["J_out"] + p["J_syn"]
            assert rate == pytest.approx(-p["T_fv"] / J, rel=1e-12)


def test_every_parameter_has_a_plausible_range_and_the_shipped_values_lie_inside():
    from models.amt_synchronizer.parameters import PARAMETERS, RANGES, outside_ranges
    assert set(RANGES) == {name for name, *_ in PARAMETERS}
    assert all(low <= high and reason for low, high, reason in RANGES.values())
    assert outside_ranges() == []


def test_the_fit_is_bounded_by_the_ranges_and_the_geometry_holds(corrected):
    from hybrid.calibrate import load_targets
    from models.amt_synchronizer.parameters import RANGES
    root = Path(__file__).resolve().parents[1] / "models" / "amt_synchronizer"
    spec = load_targets(root / "targets.toml")
    assert dict(spec.fit) == {n: RANGES[n][:2] for n in spec.fit}
    p = corrected.parameter_values
    # the ring's mass between r_cone and r_gr + 10 mm; the positions in the order of Table 1
    assert p["m_syn"] * p["r_cone"] ** 2 <= p["J_syn"] * (1 + 1e-3)
    assert p["J_syn"] <= p["m_syn"] * (p["r_gr"] + 0.01) ** 2 and p["r_cone"] < p["r_gr"]
    x5 = p["x3"] + math.pi * p["r_gr"] / (p["N"] * math.tan(p["alpha_gr"]))
    assert 0 < p["x1"] < p["x2"] < p["x3"] < x5 < p["x6"] < p["x8"]


@pytest.mark.slow
def test_the_case_map_of_sect_4_2():
    """Sect. 4.2 on the 100-point sweep: the order 2, 3, then 4 along dtheta, case 4 the
    largest share, case 2 the longest mean t_sum, the end points of cases 2 and 3 within
    5 mrad of the paper's, both by grid point (the issue's measure) and refined."""
    from hybrid.case_map import case_map
    m = case_map(load_model("amt_synchronizer"), "dtheta0=-pi/N:pi/N:100", "clutch_case")
    order = m.cases()
    assert order.index(2) < order.index(3) < order.index(4)
    assert max(m.cases(), key=m.share) == 4 and 0.50 <= m.share(4) <= 0.70
    assert max(m.cases(), key=lambda c: m.mean(c, "t_sum")) == 2
    paper = {2: (-0.056, -0.043), 3: (-0.042, -0.028)}
    for case, (low, high) in paper.items():
        assert abs(m.low(case) - low) <= 0.005 and abs(m.high(case) - high) <= 0.005
        on_grid = [x for x, c, _ in m.points if c == case]
        assert abs(min(on_grid) - low) <= 0.005 and abs(max(on_grid) - high) <= 0.005
    grid_share_4 = sum(c == 4 for _, c, _ in m.points) / len(m.points)
    assert 0.50 <= grid_share_4 <= 0.70
