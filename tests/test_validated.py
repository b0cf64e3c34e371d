"""Validated runs over parameter boxes: enclosures that hold, proofs that are not too strong."""
import math
import random

import numpy as np
import sympy as sp
import pytest
from hypothesis import given, settings, strategies as st

from hybrid import ModelBuilder, load_model, simulate
from verify.affine import Affine, FUNCTIONS
from verify.validated import ProofOptions, validated_runs


# -- affine arithmetic ------------------------------------------------------------------
finite = st.floats(-100, 100, allow_nan=False, allow_infinity=False)
radius = st.floats(0, 10, allow_nan=False, allow_infinity=False)


@settings(max_examples=200, deadline=None)
@given(finite, radius, finite, radius, st.floats(-1, 1), st.floats(-1, 1))
def test_affine_enclosure_contains_the_value_at_every_parameter(cx, rx, cy, ry, e0, e1):
    x = Affine.symbol(cx, rx, 0, 2)
    y = Affine.symbol(cy, ry, 1, 2)
    xv, yv = cx + rx * e0, cy + ry * e1
    cases = [(x * y - x * x + 3.5 * y, xv * yv - xv * xv + 3.5 * yv),
             ((x - y) ** 3 / 7.0, (xv - yv) ** 3 / 7.0),
             (FUNCTIONS["Abs"](x - y) + FUNCTIONS["Max"](x, y), abs(xv - yv) + max(xv, yv))]
    for form, value in cases:
        lo, hi = form.interval()
        assert lo <= value <= hi


def test_affine_keeps_correlations_that_intervals_lose():
    x = Affine.symbol(2.0, 0.5, 0, 1)
    lo, hi = (x - x).interval()
    assert abs(lo) < 1e-14 and abs(hi) < 1e-14
    lo, hi = (3 * x - 2 * x - x).interval()
    assert max(abs(lo), abs(hi)) < 1e-13


# -- small models -------------------------------------------------------------------------
def test_water_tank_proof_matches_the_simulation():
    H = load_model("water_tank")
    r = validated_runs(H, free={"w": (0.6, 0.7)}, t_end=4.0)
    assert r.complete and r.never_fired == ("to_tank1",)
    for w in np.linspace(0.6, 0.7, 5):
        trace = simulate(H, parameters={"w": float(w)}, t_end=4.0)
        assert [e.edge for e in trace.events] == ["to_tank2"]


def test_an_edge_that_fires_for_part_of_the_box_is_never_claimed_unreachable():
    # tank 1 empties at t = 2 + 2w / 0.5: before t_end = 4.5 only for w < 0.625
    H = load_model("water_tank")
    r = validated_runs(H, free={"w": (0.6, 0.7)}, t_end=4.5, max_boxes=200)
    assert "to_tank1" in r.fired and "to_tank1" not in r.never_fired
    fires = [b for b in r.boxes if b.decided and any("to_tank1" in e for e, _ in b.runs)]
    assert fires and all(b.box["w"][0] < 0.625 for b in fires)
    trace = simulate(H, parameters={"w": 0.61}, t_end=4.5)
    assert [e.edge for e in trace.events] == ["to_tank2", "to_tank1"]


def test_bad_intervals_are_refused():
    from hybrid.errors import ModelError, OptionError
    H = load_model("water_tank")
    with pytest.raises(OptionError):
        validated_runs(H, free={"w": (0.7, 0.6)})
    with pytest.raises(OptionError):
        validated_runs(H, free={})
    with pytest.raises(ModelError):
        validated_runs(H, free={"nope": (0, 1)})


# -- where a box straddles a boundary: branches, not splits without end -----------------
def _gate():
    """x starts anywhere in [-0.1, 0.1]: 'now' at x = 0 (at once when x0 >= 0), 'late' at
    t = 0.05 first when x0 < -0.05."""
    b = ModelBuilder("gate")
    x, c = b.variable("x"), b.variable("c")
    x0 = b.parameter("x0", 0.0)
    b.mode("A", flow={x: 1, c: 1})
    b.mode("B", flow={x: 0, c: 0}, terminal=True)
    b.mode("C", flow={x: 0, c: 0}, terminal=True)
    b.edge("now", "A", "B", guard=x >= 0, priority=1)
    b.edge("late", "A", "C", guard=c >= 0.05, priority=2)
    b.initial("A", {x: x0, c: 0})
    return b.build(), {"x0": (-0.1, 0.1)}, 1.0


def _falling(name: str, parameter: str, *rest: str):
    """A builder with height h and speed v under gravity in mode 'fly' and terminal modes
    ``rest``, and the free parameter."""
    b = ModelBuilder(name)
    h, v = b.variable("h"), b.variable("v")
    p = b.parameter(parameter, 1.0)
    b.mode("fly", flow={h: v, v: -9.81})
    for mode in rest:
        b.mode(mode, flow={h: 0, v: 0}, terminal=True)
    return b, h, v, p


def _ceiling():
    """Thrown up at v0: the apex touches the ceiling h = 0.05 at v0 = 0.9905."""
    b, h, v, v0 = _falling("ceiling", "v0", "top", "ground")
    b.edge("hit", "fly", "top", guard=h >= 0.05)
    b.edge("land", "fly", "ground", guard=(h <= 0) & (v < 0))
    b.initial("fly", {h: 0, v: v0})
    return b.build(), {"v0": (0.9, 1.1)}, 1.0


def _stick():
    """Dropped from h0: bounces when faster than 2 m/s at the floor (h0 > 0.2039 m)."""
    b, h, v, h0 = _falling("stick", "h0", "rest")
    b.edge("bounce", "fly", "fly", guard=(h <= 0) & (v < -2), reset={v: -0.5 * v},
           priority=1)
    b.edge("stop", "fly", "rest", guard=(h <= 0) & (v >= -2), reset={v: 0}, priority=1)
    b.initial("fly", {h: h0, v: 0})
    return b.build(), {"h0": (0.1, 0.4)}, 5.0


@pytest.mark.parametrize("make, fired", [
    (_gate, {"now", "late"}),            # a guard undecided at the instant of entry
    (_ceiling, {"hit", "land"}),          # a trigger that touches zero at its vertex
    (_stick, {"bounce", "stop"}),         # two guards split by a threshold at the crossing
])
def test_boxes_on_a_boundary_branch_and_contain_every_simulated_run(make, fired):
    H, free, t_end = make()
    r = validated_runs(H, free=free, t_end=t_end, max_boxes=400)
    assert r.complete and r.fired == fired
    (name, (lo, hi)), = free.items()
    seen = set()
    for p in np.linspace(lo, hi, 41):
        trace = simulate(H, parameters={name: float(p)}, t_end=t_end)
        edges = tuple(e.edge for e in trace.events)
        inside = [b for b in r.boxes if b.box[name][0] <= p <= b.box[name][1]]
        assert any(edges == e for b in inside for e, _ in b.runs)
        seen.add(edges)
    assert seen == set(r.sequences)    # the boxes add no sequence no run shows


def test_cases_give_one_function_one_sign():
    from hybrid.semantics import Truth
    from verify.validated.cases import completions
    atoms = [(0, ">"), (0, "<="), (1, "==")]
    tree = ("and", (("atom", 0), ("atom", 1), ("atom", 2)))
    cases = list(completions([Truth.UNKNOWN] * 3, [tree], atoms))
    assert len(cases) == 4
    assert all(c[0] != c[1] for c in cases) and {c[2] for c in cases} == {Truth.TRUE,
                                                                          Truth.FALSE}


# -- the synchronizer ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def synchronizer():
    return load_model("amt_synchronizer")


@pytest.mark.slow
def test_synchronizer_box_runs_contain_the_simulated_runs(synchronizer):
    H = synchronizer
    box = {"Fs": (100.0, 100.5), "dtheta0": (0.0, 1e-4)}
    r = validated_runs(H, free=box, max_boxes=400)
    assert r.complete
    rng = random.Random(7)
    for _ in range(6):
        point = {k: rng.uniform(*v) for k, v in box.items()}
        trace = simulate(H, parameters=point, t_end=1.0)
        edges = tuple(e.edge for e in trace.events)
        inside = [b for b in r.boxes
                  if all(b.box[k][0] <= point[k] <= b.box[k][1] for k in box)]
        assert inside and any(edges == e for b in inside for e, _ in b.runs)


@pytest.mark.slow
def test_synchronizer_proof_rules_out_the_mirror_modes_on_a_box(synchronizer):
    H = synchronizer
    r = validated_runs(H, free={"Fs": (100.0, 100.5), "dtheta0": (0.0, 1e-4)}, max_boxes=400)
    assert r.complete
    assert {"g1", "g2", "g11", "g40", "g48"} <= r.fired
    # the ring synchronises with the gear before any chamfer contact in S3
    assert {"g5", "g6", "g7", "g8", "g9", "g10", "g12", "g13"} <= set(r.never_fired)
    assert {e.id for e in H.out_edges("S4")} <= set(r.never_fired)


def test_crosscheck_explains_an_unexercised_edge_by_the_validated_runs():
    from verify.crosscheck import crosscheck
    r = crosscheck(load_model("water_tank"), grid=["w=0.6:0.7:3"], workers=1, t_end=4.0,
                   prove=True, reach_options={"depth": 3, "targets": ("fill1", "fill2")})
    assert r.ok and r.validated.complete
    why = r.coverage.explanations["to_tank1"]
    assert why["kind"] == "unreachable" and why["proof"] == "validated_runs"
    skipped = crosscheck(load_model("water_tank"), grid=["w=0.6:0.7:2"], workers=1,
                         prove=True, reach_options={"depth": 3, "targets": ("fill1",)})
    assert skipped.validated is None and "zeno" in skipped.settings["prove_skipped"]


def test_a_proof_until_a_mode_is_no_proof_of_unreachability():
    from verify.crosscheck import crosscheck
    # tank 1 empties after the switch to tank 2 for w < 0.625 (t_end 4.5): to_tank1 fires,
    # but never before the runs first enter fill2
    r = crosscheck(load_model("water_tank"), grid=["w=0.6:0.7:5"], workers=1, t_end=4.5,
                   prove=ProofOptions(stop_at=("fill2",)),
                   reach_options={"depth": 3, "targets": ("fill1", "fill2")})
    assert r.validated.complete and "to_tank1" in r.validated.never_fired
    assert r.ok and not r.contradictions
    assert r.coverage.edges["to_tank1"] > 0


def test_restricting_an_enclosure_to_a_sub_box_is_exact_for_its_linear_part():
    from verify.validated.polynomials import restrict
    x = Affine.symbol(150.0, 50.0, 0, 1) * 3.0 + 1.0        # 3 Fs + 1 over Fs in [100, 200]
    y = restrict(x, [(100.0, 200.0)], [(120.0, 130.0)])
    lo, hi = y.interval()
    assert lo == pytest.approx(361.0, rel=1e-12) and hi == pytest.approx(391.0, rel=1e-12)


def test_worker_processes_give_the_same_proof():
    H = load_model("water_tank")
    one = validated_runs(H, free={"w": (0.6, 0.7)}, t_end=4.0)
    two = validated_runs(H, free={"w": (0.6, 0.7)}, t_end=4.0, workers=2)
    assert two.complete and two.never_fired == one.never_fired == ("to_tank1",)
    assert len(two.boxes) == 8   # four pieces per worker


@pytest.mark.slow
def test_the_whole_initial_set_reaches_sigma13_by_three_prefixes(synchronizer):
    H = synchronizer
    N = H.parameter_values["N"]
    whole = {"Fs": (100.0, 300.0), "dtheta0": (-math.pi / N, math.pi / N)}
    r = validated_runs(H, free=whole, stop_at=["S13"], max_boxes=400)
    assert r.complete
    # directly, or (at high forces) after the sleeve rebounds from the ring chamfer (g23),
    # goes back behind the ring (D19) and meets it again, with or without a second impact
    retreat = ("g1", "g2", "g11", "g23", "g25", "back_S7", "g1", "g2")
    prefixes = {("g1", "g2", "g11", "g25", "g34", "g38", "g40"),
                retreat + ("g12", "g34", "g38", "g40"),
                retreat + ("g7", "g12", "g34", "g38", "g40")}
    assert set(r.sequences) == prefixes
    assert all(status == "stopped" for b in r.boxes for _, status in b.runs)
    rng = random.Random(11)
    for _ in range(4):
        point = {k: rng.uniform(*v) for k, v in whole.items()}
        trace = simulate(H, parameters=point, t_end=1.0)
        edges = [e.edge for e in trace.events]
        assert tuple(edges[:edges.index("g40") + 1]) in prefixes


@settings(max_examples=12, deadline=None)
@given(ceiling=st.floats(0.02, 0.2), threshold=st.floats(0.5, 3.0),
       restitution=st.floats(0.2, 0.8), centre=st.floats(0.5, 2.5),
       width=st.floats(0.005, 0.5))
def test_decided_boxes_contain_the_simulated_runs_of_random_throws(
        ceiling, threshold, restitution, centre, width):
    # a ceiling the apex may touch, bounces that may stop at a threshold speed: boxes
    # straddle every kind of boundary the branching handles
    b, h, v, v0 = _falling("throw", "v0", "top", "rest")
    b.edge("hit", "fly", "top", guard=h >= ceiling)
    b.edge("bounce", "fly", "fly", guard=(h <= 0) & (v < -threshold),
           reset={v: -restitution * v}, priority=1)
    b.edge("stop", "fly", "rest", guard=(h <= 0) & (v >= -threshold), reset={v: 0},
           priority=1)
    b.initial("fly", {h: 0, v: v0})
    H = b.build()
    box = (centre - width / 2, centre + width / 2)
    r = validated_runs(H, free={"v0": box}, t_end=5.0, max_boxes=200)
    for p in np.linspace(*box, 9):
        inside = [bx for bx in r.boxes if bx.box["v0"][0] <= p <= bx.box["v0"][1]]
        if not all(bx.decided for bx in inside):
            continue
        trace = simulate(H, parameters={"v0": float(p)}, t_end=5.0)
        edges = tuple(e.edge for e in trace.events)
        assert any(edges == e for bx in inside for e, _ in bx.runs), (p, edges)


def _toy(name, variables, flows, edges, initial, terminal=("B", "C")):
    """A small automaton: ``flows(s)`` maps modes to flows (the first is initial),
    ``edges(s)`` lists (id, source, target, guard, reset, priority); ``s`` holds the
    variables and the free parameter ``p``."""
    from types import SimpleNamespace
    b = ModelBuilder(name)
    s = SimpleNamespace(**{n: b.variable(n) for n in variables})
    s.p = b.parameter("p", 0.0)
    modes = flows(s)
    for mode, flow in modes.items():
        b.mode(mode, flow=flow)
    for mode in terminal:
        b.mode(mode, flow={getattr(s, n): 0 for n in variables}, terminal=True)
    for eid, source, target, guard, reset, priority in edges(s):
        b.edge(eid, source, target, guard=guard, reset=reset, priority=priority)
    b.initial(next(iter(modes)), initial(s))
    return b.build()


# found in review: each one a box the validated runs once decided without a run it has
TOYS = {
    # a parabola that touches h = 0.05 near its apex; 'down' needs it to come back to it
    "touch": (_toy("touch", "hv", lambda s: {"A": {s.h: s.v, s.v: -9.81}},
                   lambda s: [("down", "A", "B", sp.Eq(s.h, 0.05) & (s.h <= 0.05), {}, None),
                              ("land", "A", "C", (s.h <= 0) & (s.v < 0), {}, None)],
                   lambda s: {s.h: 0, s.v: s.p}), (0.9, 1.1), 1.0),
    # undecided atoms of a guard another atom keeps false
    "decided": (_toy("decided", "xyc", lambda s: {"A": {s.x: -1, s.y: -1, s.c: 1}},
                     lambda s: [("e1", "A", "B", s.x >= 0, {}, None),
                                ("e2", "A", "C", (s.y > 0) & (s.y < 0.0005) & (s.c >= 0.001),
                                 {}, None)],
                     lambda s: {s.x: s.p, s.y: -s.p, s.c: 0}), (-0.1, 0.1), 0.002),
    # a guard that holds just after its trigger crossed without enabling it
    "window": (_toy("window", "xc", lambda s: {"A": {s.x: 1, s.c: 1}},
                    lambda s: [("win", "A", "B", (s.x >= 1) & ((s.x - 1) ** 2 - 1e-4 >= 0)
                                & (0.6 * s.x + 0.4 * s.c - 1.02 <= 0), {}, None)],
                    lambda s: {s.x: s.p, s.c: 0}), (-0.1, 0.0), 3.0),
    # != holds just after an instant where its function leaves zero
    "unequal": (_toy("unequal", "xc", lambda s: {"A": {s.x: 1, s.c: 1}},
                     lambda s: [("moving", "A", "B", sp.Ne(s.x, 0), {}, 1),
                                ("clock", "A", "C", s.c >= 0, {}, 2)],
                     lambda s: {s.x: 0, s.c: s.p}), (0.5, 0.6), 3.0),
    # a function that is zero all along the flow for one parameter
    "still": (_toy("still", "yc", lambda s: {"A": {s.y: 0, s.c: 1}},
                   lambda s: [("still", "A", "B", (s.y >= 0) & (s.y <= 0), {}, 1),
                              ("off", "A", "C", (s.y > 0) | (s.y < 0), {}, 2)],
                   lambda s: {s.y: s.p, s.c: 0}), (-0.1, 0.1), 1.0),
    # an event that lies beyond the horizon for part of the box
    "horizon": (_toy("horizon", "xc", lambda s: {"A": {s.x: 1, s.c: 0}, "B": {s.x: 0, s.c: 1}},
                     lambda s: [("e1", "A", "B", s.x >= s.p, {s.c: 0}, None),
                                ("e2", "B", "C", s.c >= 1, {}, None)],
                     lambda s: {s.x: 0, s.c: 0}, terminal=("C",)), (0.9, 1.1), 2.0),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(TOYS))
def test_every_decided_box_holds_the_sequence_of_every_run_in_it(name):
    H, box, t_end = TOYS[name]
    r = validated_runs(H, free={"p": box}, t_end=t_end, max_boxes=400)
    fired, checked = set(), 0
    for p in np.linspace(*box, 201):
        trace = simulate(H, parameters={"p": float(p)}, t_end=t_end)
        edges = tuple(e.edge for e in trace.events)
        fired |= set(edges)
        inside = [b for b in r.boxes if b.box["p"][0] <= p <= b.box["p"][1]]
        assert inside, p                        # the boxes cover the whole initial set
        if all(b.decided for b in inside):
            assert any(edges == e for b in inside for e, _ in b.runs), (p, edges)
            checked += 1
    # the proof decides almost all of the set, so almost every run was checked
    assert r.volume(decided=False) < 1e-4 and checked >= 199, (checked, r.volume(False))
    assert not fired & set(r.never_fired)


def _atom_rule(op, lo, hi, zero):
    """One atom over a piece, the rules of hybrid.guards written out (Kleene: 1, 0, 2)."""
    if zero:
        return 1 if op in ("<=", ">=", "==") else 0
    pos, neg = lo > 0, hi < 0
    if op in ("<", "<="):
        return 1 if neg else 0 if pos else 2
    if op in (">", ">="):
        return 1 if pos else 0 if neg else 2
    off = 0 if (pos or neg) else 2          # "==" is false where the range excludes 0
    return off if op == "==" else (2 if off == 2 else 1)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["<", "<=", ">", ">=", "==", "!="]),
                          st.integers(0, 3)), min_size=1, max_size=12),
       st.lists(st.tuples(st.floats(-2, 2), st.floats(0, 2), st.booleans()),
                min_size=4, max_size=4))
def test_atoms_decided_together_follow_the_rules_one_by_one(atoms, ranges):
    """The vectorised decision of a piece's atoms equals the atom-by-atom rules."""
    from types import SimpleNamespace
    from verify.validated.entry import piece_truth
    from verify.validated.forms import atom_rules
    lo = np.array([c - w for c, w, _ in ranges])
    hi = np.array([c + w for c, w, _ in ranges])
    zero = np.array([z for *_, z in ranges])
    exact_zero = np.ones((4, 3), dtype=bool)
    mode = SimpleNamespace(atom_function=np.array([f for _, f in atoms]),
                           exact_zero=exact_zero, **atom_rules([op for op, _ in atoms]),
                           still=lambda z: z & exact_zero[:, 1:].all(axis=1))
    E = SimpleNamespace(zero=zero)
    got = piece_truth(mode, E, lo, hi)
    assert list(got) == [_atom_rule(op, lo[f], hi[f], zero[f]) for op, f in atoms]
