"""Flowpipes and safety verdicts (verify.reachsets, ``hybrid verify``).

The soundness tests come first: 1,000 runs simulated from random points of the initial
set stay inside the flowpipe at every sampled time (and at every event), in the mode they
are in; a verdict ``unsafe`` comes with a run that, simulated again here, enters the
forbidden set.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from hybrid.builder import ModelBuilder
from hybrid.engines.base import Tolerances
from hybrid.registry import load_model
from hybrid.signals import InputSignal
from hybrid.simulation import simulate
from hybrid.spaceex import load as load_spaceex
from reports.cli import main
from verify.reachsets import parse_forbidden, starts, verify_safety
from hybrid.errors import ModelError
from verify.reachsets.falsify import first_hit, region_tests, time_symbol

RUNS = 1000
DATA = Path(__file__).parent / "data" / "spaceex"
TOL = 1e-9   # the simulator's floating-point roots against the proved enclosures


def random_points(start, count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield {n: float(rng.uniform(lo, hi)) if hi > lo else lo
               for n, (lo, hi) in start.state.items()}


def simulate_from(H, start, count, horizon, seed=0, tolerances=None):
    return [simulate(H, initial=x, mode=start.mode, t_end=horizon, max_events=400,
                     tolerances=tolerances)
            for x in random_points(start, count, seed)]


def points_of(traces):
    """mode -> (times, states) of every sampled point and event state of the traces."""
    out: dict[str, tuple[list, list]] = {}
    for tr in traces:
        for seg in tr.segments:
            t, X = seg.sample(25)
            out.setdefault(seg.mode, ([], []))
            out[seg.mode][0].append(t)
            out[seg.mode][1].append(X)
        for ev in tr.events:
            out.setdefault(ev.target, ([], []))
            out[ev.target][0].append(np.array([ev.t]))
            out[ev.target][1].append(np.array([[ev.post[n] for n in tr.variables]]))
    return {m: (np.concatenate(t), np.concatenate(X)) for m, (t, X) in out.items()}


def assert_inside(pipe, traces):
    for mode, (t, X) in points_of(traces).items():
        inside = pipe.contains_all(mode, t, X, tol=TOL)
        assert inside.all(), (f"{(~inside).sum()} of {len(t)} simulated states in {mode} "
                              f"lie outside the flowpipe, e.g. t = {t[~inside][0]}, "
                              f"state = {X[~inside][0]}")
        assert len(t) > 0


# -- soundness: random runs stay inside ---------------------------------------------------
@pytest.mark.parametrize("variant", ["GRBX01", "GRBX02"])
def test_gearbox_runs_stay_inside_the_flowpipe(variant):
    H = load_model(f"gearbox:{variant}")
    result = verify_safety(H)
    assert result.verdict == "safe"
    assert result.up_to == ()          # every run meshes: a proof for all time
    traces = simulate_from(H, result.starts[0], RUNS, 0.3)
    assert all(tr.final_mode == "meshed" for tr in traces)
    assert_inside(result.pipe, traces)


def _may_gearbox(variant: str):
    """The benchmark as SpaceEx files without ``asap``: every transition a may-transition,
    the competition's reading (read back through the importer, as a user's file is)."""
    from hybrid.spaceex import loads
    from hybrid.spaceex import to_spaceex_files
    files = to_spaceex_files(load_model(f"gearbox:{variant}"))
    assert files.xml.count(' asap="true"') == 3
    return loads(files.xml.replace(' asap="true"', ""), cfg=files.cfg, source="gearbox.xml")


def test_gearbox_under_may_transitions_is_safe_and_may_runs_stay_inside():
    H = _may_gearbox("GRBX01")
    assert len(H.may_edges) == 3 and H.specification.horizon == 0.2
    result = verify_safety(H)
    assert (result.semantics, result.verdict) == ("may", "safe")
    assert result.methods == ("affine (zonotope jumps)",) and result.up_to == ()
    assert result.bounds()["I"][1] < 20 and result.pipe.mode_bounds()["meshed"]["t"][1] < 0.2
    # the simulator's may policies: the latest instant, and random instants of each window
    points = list(random_points(result.starts[0], RUNS))
    traces = [simulate(H, initial=x, mode="free", t_end=0.3, max_events=400,
                       policy="latest" if k % 2 else f"random:{k}")
              for k, x in enumerate(points)]
    assert {tr.final_mode for tr in traces} == {"meshed"}
    assert_inside(result.pipe, traces)


def test_bouncing_ball_box_runs_stay_inside_over_eight_bounces():
    H = load_model("bouncing_ball")
    init = {"h": (9.9, 10.1), "v": (-0.1, 0.1)}
    forbidden = parse_forbidden("h >= 10.5", H.names, ["fall"])
    result = verify_safety(H, init=init, forbidden=forbidden, horizon=11.0)
    assert result.verdict == "safe" and result.up_to == ("horizon",)
    bounces = max(len(s.edges) for s in result.pipe.segments)
    assert bounces >= 8
    # the simulator would stop at its Zeno estimate after five bounces: not here
    traces = simulate_from(H, result.starts[0], RUNS, 11.0,
                           tolerances=Tolerances(zeno_cycles=1000))
    assert min(len(tr.events) for tr in traces) >= 8
    assert_inside(result.pipe, traces)
    # the invariant h >= 0 cuts every box but the entry instant's (a run entering outside
    # the invariant and inside a guard would jump from there at once)
    assert all((s.boxes[1:, 0, 0] >= 0.0).all() for s in result.pipe.segments)
    assert result.bounds()["h"][1] < 10.5


def test_thermostat_affine_flowpipe_runs_stay_inside():
    H = load_model("thermostat")
    forbidden = parse_forbidden("x <= 18.5 | x >= 21.5", H.names, ["off", "on"])
    result = verify_safety(H, init={"x": (19.5, 20.5)}, forbidden=forbidden, horizon=20.0)
    assert result.verdict == "safe" and result.methods == ("affine",)
    lo, hi = result.bounds()["x"]
    assert 18.9 < lo < 19.0 and 21.0 < hi < 21.1      # the hysteresis band, nearly exact
    traces = simulate_from(H, result.starts[0], RUNS, 20.0)
    assert min(len(tr.events) for tr in traces) >= 8
    assert_inside(result.pipe, traces)


def test_two_mode_oscillator_affine_flowpipe_runs_stay_inside():
    """A damped, driven oscillator switching to a stiffer spring and back: rotations (the
    zonotope's correlations matter), a reset, 8 jumps."""
    b = ModelBuilder("oscillator")
    x, v = b.variable("x"), b.variable("v")
    b.mode("soft", flow={x: v, v: -x - v / 10 + 1})
    b.mode("stiff", flow={x: v, v: -2 * x})
    b.edge("stiffen", "soft", "stiff", guard=x >= 1.5, reset={v: -v / 2})
    b.edge("soften", "stiff", "soft", guard=x <= -0.5)
    b.initial("soft", {x: 0, v: 0})
    H = b.build()
    forbidden = parse_forbidden("x >= 2", H.names, ["soft", "stiff"])
    result = verify_safety(H, init={"x": (-0.1, 0.1), "v": (-0.1, 0.1)},
                           forbidden=forbidden, horizon=15.0)
    assert result.verdict == "safe" and result.methods == ("affine",)
    traces = simulate_from(H, result.starts[0], RUNS, 15.0)
    assert min(len(tr.events) for tr in traces) >= 8
    assert_inside(result.pipe, traces)


def test_may_semantics_covers_every_switch_the_invariants_allow():
    """SpaceEx's reading: the thermostat may switch anywhere in its hysteresis band, so
    the reach set fills the invariants [18, 22]; the urgent runs lie inside it."""
    H = load_model("thermostat")
    forbidden = parse_forbidden("x <= 17.9 | x >= 22.1", H.names, ["off", "on"])
    result = verify_safety(H, init={"x": (19.5, 20.5)}, forbidden=forbidden, horizon=10.0,
                           semantics="may")
    assert result.verdict == "safe" and result.methods == ("affine (zonotope jumps)",)
    lo, hi = result.bounds()["x"]
    assert 17.9 < lo <= 18.0 + 1e-3 and 22.0 - 1e-3 <= hi < 22.1
    assert_inside(result.pipe, simulate_from(H, result.starts[0], 200, 10.0))
    urgent = parse_forbidden("x >= 21.5", H.names, ["off", "on"])
    assert verify_safety(H, init={"x": (19.5, 20.5)}, forbidden=urgent, horizon=10.0,
                         semantics="may", falsify=4, max_sets=4).verdict == "unknown"


def test_van_der_pol_linearised_flowpipe_runs_stay_inside():
    """A polynomial flow that is not affine: conservative linearisation step by step, the
    initial box halved where the remainder grows too fast."""
    b = ModelBuilder("van_der_pol")
    x, y = b.variable("x"), b.variable("y")
    b.mode("m", flow={x: y, y: (1 - x**2) * y - x})
    b.initial("m", {x: 1.4, y: 2.3})
    H = b.build()
    forbidden = parse_forbidden("y >= 2.75", H.names, ["m"])
    result = verify_safety(H, init={"x": (1.25, 1.55), "y": (2.25, 2.35)},
                           forbidden=forbidden, horizon=2.0)
    assert result.verdict == "safe" and result.methods == ("affine (linearised)",)
    assert result.boxes > 1                   # one box's remainder overflows: halves
    traces = simulate_from(H, result.starts[0], RUNS, 2.0)
    assert_inside(result.pipe, traces)
    lo, hi = result.bounds()["y"]
    reached = [float(X[:, 1].max()) for _, X in points_of(traces).values()]
    assert hi - max(reached) < 0.1            # within 0.1 of the highest simulated y


def cubic_decay(x0: float, name: str = "cubic"):
    """One mode, ``x' = -x**3`` from ``x0`` (the linearised method's test flow)."""
    b = ModelBuilder(name)
    x = b.variable("x")
    b.mode("m", flow={x: -x**3})
    b.initial("m", {x: x0})
    return b.build()


def test_cubic_decay_enclosure_brackets_the_closed_form():
    H = cubic_decay(1)
    result = verify_safety(H, init={"x": (0.9, 1.1)},
                           forbidden=parse_forbidden("x <= 0.5", H.names, ["m"]), horizon=1.0)
    assert result.verdict == "safe" and result.methods == ("affine (linearised)",)
    last = result.pipe.segments[-1].boxes[-1, 0]    # x(1) = x0 / sqrt(1 + 2 x0**2)
    exact = (0.9 / np.sqrt(1 + 2 * 0.81), 1.1 / np.sqrt(1 + 2 * 1.21))
    assert last[0] <= exact[0] and last[1] >= exact[1]
    assert exact[0] - last[0] < 0.01 and last[1] - exact[1] < 0.01


def _pushed_oscillator():
    """x'' = -x + u with an input u in [-0.1, 0.1]."""
    b = ModelBuilder("pushed")
    x, y = b.variable("x"), b.variable("y")
    b.parameter("u", 0.0, input_range=(-0.1, 0.1))
    b.mode("swing", flow={x: y, y: -x + sp.Symbol("u", real=True)})
    b.initial("swing", {x: 1, y: 0})
    return b.build()


def test_inputs_that_vary_in_time_random_signals_stay_inside_the_flowpipe():
    H = _pushed_oscillator()
    init = {"x": (0.9, 1.0), "y": (0.0, 0.0)}
    result = verify_safety(H, init=init, horizon=10.0,
                           forbidden=parse_forbidden("x >= 1.5", H.names, ["swing"]))
    assert result.verdict == "safe" and result.starts[0].varying == ("u",)
    traces = [simulate(H, initial=x, t_end=10.0, max_events=400,
                       signals=[InputSignal("u", -0.1, 0.1, period=0.5, seed=k)])
              for k, x in enumerate(random_points(result.starts[0], RUNS))]
    assert all(len(tr.inputs) == 19 for tr in traces)
    assert_inside(result.pipe, traces)


def test_a_proof_for_constant_inputs_does_not_carry_to_inputs_that_vary():
    """Pushing the swing with u = -0.1, +0.1, -0.1 over the half periods [0, pi), [pi, 2
    pi), [2 pi, 3 pi) (u y >= 0: resonance) takes x from 1 to -1.6 at 3 pi < 10: with x''
    = -x + u each half period turns x into 2 u - x. No constant u gets below -1.2."""
    H = _pushed_oscillator()
    x = 1.0
    for u in (-0.1, 0.1, -0.1):
        x = 2 * u - x
    assert x == pytest.approx(-1.6)
    init = {"x": (0.9, 1.0), "y": (0.0, 0.0)}
    forbidden = parse_forbidden("x <= -1.55", H.names, ["swing"])
    held = verify_safety(H, init=init, horizon=10.0, forbidden=forbidden,
                         constant_inputs=True)
    assert held.verdict == "safe" and held.bounds()["x"][0] > -1.25
    varying = verify_safety(H, init=init, horizon=10.0, forbidden=forbidden, max_sets=4,
                            falsify=4)
    assert varying.verdict == "unknown" and varying.bounds()["x"][0] <= -1.6


def test_tank_inflow_that_varies_in_time_stays_inside_the_flowpipe():
    H = load_spaceex(DATA / "inputs.xml")
    result = verify_safety(H, init={"x": (1.0, 1.5)}, horizon=20.0,
                           forbidden=parse_forbidden("x >= 7", H.names, ["fill", "drain"]))
    assert result.verdict == "safe" and result.methods == ("affine",)
    assert 6.0 <= result.bounds()["x"][1] < 6.2    # it drains from 6
    traces = [simulate(H, initial=x, t_end=20.0,
                       signals=[InputSignal("u", 0.5, 1.5, period=2.0, seed=k)])
              for k, x in enumerate(random_points(result.starts[0], RUNS))]
    assert min(len(tr.events) for tr in traces) >= 2
    assert_inside(result.pipe, traces)


def test_water_tank_box_runs_stay_inside():
    H = load_model("water_tank")
    init = {"x1": (0.9, 1.1), "x2": (0.9, 1.1)}
    forbidden = parse_forbidden("x1 >= 2 | x2 >= 2", H.names, ["fill1", "fill2"])
    result = verify_safety(H, init=init, forbidden=forbidden, horizon=6.0)
    assert result.verdict == "safe"
    traces = simulate_from(H, result.starts[0], RUNS, 6.0)
    assert {e.edge for tr in traces for e in tr.events} == {"to_tank2", "to_tank1"}
    assert_inside(result.pipe, traces)


def test_synchronizer_clutch_phase_runs_stay_inside_the_flowpipe():
    """A box of shift forces and tooth positions through the whole engagement: ring
    phase, then Σ13 with four restitution impacts on the clutch gear's chamfer, the
    plastic last one, sliding down the chamfer and engagement."""
    from hybrid.batch import simulate_batch
    from verify.reachsets.polynomial import flowpipe
    H = load_model("amt_synchronizer")
    box = {"Fs": (110.0, 110.02), "dtheta0": (-0.02, -0.0198)}
    (start,) = starts(H, box)
    pipe, runs = flowpipe(H, start, horizon=0.5)
    assert runs.complete and {s.end for s in pipe.segments} >= {"terminal"}
    rng = np.random.default_rng(0)
    points = [{n: float(rng.uniform(lo, hi)) for n, (lo, hi) in box.items()}
              for _ in range(RUNS)]
    traces = simulate_batch(H, points, t_end=0.5)
    assert all(tr.final_mode == "S15" for tr in traces)
    edges = [[e.edge for e in tr.events] for tr in traces]
    assert min(e.count("g43") for e in edges) >= 1 and all("g43s" in e for e in edges)
    assert {"S13", "slide_upper", "S14"} <= set(pipe.modes())
    assert_inside(pipe, traces)


# -- tightness: the gearbox's enclosures against what runs reach ----------------------------
@pytest.mark.parametrize("variant", ["GRBX01", "GRBX02"])
def test_gearbox_enclosures_stick_out_at_most_ten_percent(variant):
    H = load_model(f"gearbox:{variant}")
    result = verify_safety(H)
    meshed = result.pipe.bounds("meshed")
    traces = simulate_from(H, result.starts[0], RUNS, 0.3, seed=1)
    reached = {"I": [tr.final["I"] for tr in traces], "t": [tr.t_end for tr in traces]}
    for name, values in reached.items():
        lo, hi = meshed[name]
        span = max(values) - min(values)
        assert lo <= min(values) and max(values) <= hi
        assert (min(values) - lo) / span <= 0.10, (name, lo, min(values))
        assert (hi - max(values)) / span <= 0.10, (name, hi, max(values))
    assert 16.5 < meshed["I"][0] < meshed["I"][1] < 20.0
    assert 0.14 < meshed["t"][0] < meshed["t"][1] < 0.2


# -- counterexamples ------------------------------------------------------------------------
@pytest.mark.parametrize("reading", ["urgent", "may"])
def test_unsafe_variant_gives_a_replayed_counterexample(reading):
    H = load_model("gearbox:GRBX01-I16") if reading == "urgent" else \
        _may_gearbox("GRBX01-I16")
    result = verify_safety(H)
    assert (result.semantics, result.verdict) == (reading, "unsafe")
    ce = result.counterexample
    (start,) = result.starts
    for name, value in ce["initial"].items():
        lo, hi = start.state[name]
        assert lo <= value <= hi
    tests = region_tests(H, H.specification.forbidden)
    for engine in ("exact", "numeric"):
        trace = simulate(H, initial=ce["initial"], mode=ce["mode"], t_end=result.horizon,
                         engine=engine)
        hit = first_hit(trace, *tests)
        assert hit is not None and hit["state"]["I"] >= 16.0
    assert ce["hit"]["state"]["I"] >= 16.0
    assert [e["edge"] for e in ce["events"]][-1] == "mesh"


def test_a_flowpipe_that_meets_the_set_without_a_counterexample_is_unknown():
    H = load_model("gearbox")
    # the reach set's I ends in [16.68, 16.97]: I >= 16.96 meets it, and few runs reach it
    forbidden = parse_forbidden("I >= 16.965", H.names, ["free", "meshed"])
    result = verify_safety(H, forbidden=forbidden, max_sets=1, falsify=4)
    assert result.verdict == "unknown"
    assert result.meets and result.meets[0]["mode"] == "meshed"
    assert result.meets[0]["box"]["I"][1] >= 16.965


def test_flows_neither_polynomial_nor_affine_are_never_proved():
    b = ModelBuilder("sine")
    x = b.variable("x")
    b.mode("m", flow={x: -sp.sin(x)})
    b.initial("m", {x: 1})
    H = b.build()
    forbidden = parse_forbidden("x >= 1000", H.names, ["m"])
    result = verify_safety(H, init={"x": (0.9, 1.1)}, forbidden=forbidden, horizon=1.0,
                           falsify=2)
    assert result.verdict == "unknown"
    assert any("not nilpotent" in r for r in result.undecided)
    assert any("not affine" in r for r in result.undecided)


# -- regressions: wrong `safe` verdicts a review found (2026-12-23) ----------------------------
def _never_safe(H, init, text, horizon, **kw):
    """The verdict on a forbidden set that simulated runs from the box do reach: it must
    not be `safe`; an `unsafe` one's run enters the set when simulated again."""
    forbidden = parse_forbidden(text, H.names, [m.id for m in H.modes])
    result = verify_safety(H, init=init, forbidden=forbidden, horizon=horizon, falsify=16,
                           **kw)
    assert result.verdict != "safe"
    if result.verdict == "unsafe":
        ce = result.counterexample
        trace = simulate(H, initial=ce["initial"], parameters=ce["parameters"],
                         mode=ce["mode"], t_end=horizon)
        assert first_hit(trace, *region_tests(H, forbidden)) is not None
    return result


def _chain(flow_a, invariant_b=True):
    """A -> B (x := 5, inside B's guard) -> C: B is left at the instant it is entered."""
    b = ModelBuilder("chain")
    x = b.variable("x")
    b.mode("A", flow={x: flow_a(x)})
    b.mode("B", flow={x: 1}, invariant=invariant_b if invariant_b is True else x <= 2)
    b.mode("C", flow={x: -x})
    b.edge("ab", "A", "B", guard=x >= 1, reset={x: 5})
    b.edge("bc", "B", "C", guard=x >= 3)
    b.initial("A", {x: 0})
    return b.build()


def test_initial_values_follow_a_free_parameter():
    H = load_model("bouncing_ball")
    result = _never_safe(H, {"h0": (9.0, 11.0)}, "h >= 10.5", 3.0)
    assert result.starts[0].state["h"][1] >= 11.0 and result.verdict == "unsafe"


def test_invariant_bounds_that_depend_on_a_free_parameter_are_not_cut():
    b = ModelBuilder("free_invariant")
    x, L = b.variable("x"), b.parameter("L", 1.0)
    b.mode("A", flow={x: 1}, invariant=x <= L)
    b.mode("B", flow={x: 0})
    b.edge("go", "A", "B", guard=x >= L)
    b.initial("A", {x: 0})
    _never_safe(b.build(), {"x": (0.0, 0.1), "L": (1.0, 2.0)}, "loc() == A & x >= 1.5", 3.0)


@pytest.mark.parametrize("flow", [lambda x: -x + 2, lambda x: 1 + 0 * x],
                         ids=["affine", "polynomial"])
@pytest.mark.parametrize("invariant", [True, False], ids=["no-invariant", "outside-it"])
def test_a_mode_left_at_the_instant_it_is_entered_keeps_its_successors(flow, invariant):
    result = _never_safe(_chain(flow, invariant), {"x": (0.0, 0.5)}, "loc() == C", 5.0)
    assert {"B", "C"} <= set(result.pipe.modes())


def test_an_enclosure_that_overflows_is_never_a_proof():
    b = ModelBuilder("stiff")
    x, y = b.variable("x"), b.variable("y")
    b.mode("A", flow={x: -1000 * x + 1000, y: 1 - y})
    b.mode("B", flow={x: -1000 * x, y: -y})
    b.edge("go", "A", "B", guard=y >= 0.5)
    b.edge("back", "B", "A", guard=y <= 0.2)
    b.initial("A", {x: 0, y: 0})
    result = _never_safe(b.build(), {"x": (0.0, 0.5), "y": (0.0, 0.1)}, "loc() == B", 5.0)
    assert any("no longer finite" in r for r in result.undecided)


@pytest.mark.parametrize("region", ["disk", "union"])
def test_an_initial_set_no_finite_box_contains_is_refused(region):
    import sympy as sp
    b = ModelBuilder("m")
    x, y = b.variable("x"), b.variable("y")
    b.mode("a", flow={x: 0, y: 1})
    b.initial("a", {x: 0, y: 0})
    b.initial_set("a", x**2 + y**2 <= 1 if region == "disk" else
                  ((x >= 0) & (x <= 1) & sp.Eq(y, 0)) | ((x >= 2) & (x <= 3) & sp.Eq(y, 0)))
    H = b.build()
    with pytest.raises(ModelError, match="no finite bounds"):
        verify_safety(H, forbidden=parse_forbidden("x >= 0.9", H.names, ["a"]), horizon=1.0)


def test_a_zeno_run_is_not_a_counterexample_after_its_last_event():
    """The simulator stops this ball as Zeno after five bounces (t_end is the estimated
    accumulation time, 9 s); its state after the last bounce is not a state at t_end."""
    H = load_model("bouncing_ball")
    names = {**H.names, "t": time_symbol(H)}
    forbidden = parse_forbidden("t >= 6 & v >= 3", names, ["fall"])
    result = verify_safety(H, init={"h": (4.905, 4.905), "v": (0.0, 0.0)},
                           forbidden=forbidden, horizon=20.0)
    assert result.verdict != "unsafe"


# -- the command line ------------------------------------------------------------------------
def test_verify_json_has_the_contract_keys(capsys):
    assert main(["verify", "gearbox:GRBX02", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["verdict"] == "safe"
    for key in ("bounds", "modes", "counterexample", "sets", "seconds"):
        assert key in out
    assert set(out["modes"]) == {"free", "meshed"}
    assert out["modes"]["meshed"]["t"][1] < 0.2 and out["modes"]["meshed"]["bounds"]["I"][1] < 20
    assert out["counterexample"] is None and out["sets"] > 0


def test_verify_exit_status_and_plot(tmp_path, capsys):
    plot = tmp_path / "pipe.png"
    assert main(["verify", "gearbox:GRBX01-I16", "--plot", str(plot), "--vars", "px,py"]) == 1
    text = capsys.readouterr().out
    assert "UNSAFE" in text and "counterexample" in text
    assert plot.read_bytes()[:4] == b"\x89PNG"
    assert main(["verify", "gearbox", "--forbidden", "I >= 16.965", "--max-sets", "1",
                 "--falsify", "2"]) == 3
    assert main(["verify", "bouncing_ball", "--init", "h=9.9:10.1", "--forbidden",
                 "h >= 10.5", "--horizon", "5"]) == 0


def test_verify_output_is_deterministic(capsys):
    outs = []
    for _ in range(2):
        main(["verify", "gearbox:GRBX01-I16", "--json"])
        out = json.loads(capsys.readouterr().out)
        out.pop("seconds")
        outs.append(out)
    assert outs[0] == outs[1]


@pytest.mark.parametrize("argv, words", [
    (["gearbox", "--forbidden", "loc() == nowhere & t >= 1"], "unknown mode 'nowhere'"),
    (["gearbox", "--forbidden", "Q >= 1"], "Q"),
    (["gearbox", "--init", "px=1:0"], "low bound is above"),
    (["gearbox", "--init", "zz=1:2"], "no variable or parameter 'zz'"),
    (["gearbox", "--max-jumps", "0"], "at least 1"),
    (["gearbox", "--horizon", "-1"], "--horizon"),
    (["bouncing_ball"], "no forbidden set"),
    (["gearbox", "--plot", "x.pdf"], ".png or .svg"),
])
def test_verify_bad_input_is_one_line_exit_2(argv, words, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["verify", *argv]) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_starts_read_the_model_initial_set():
    H = load_model("gearbox:GRBX02")
    (s,) = starts(H)
    assert s.state["px"] == (-0.01675, -0.01665) and s.state["py"] == (0.00285, 0.00315)
    assert s.free.keys() == {"px", "py"}


@pytest.mark.parametrize("init, text, verdict", [
    ({"h0": (9.0, 11.0)}, "h >= 10.5", "unsafe"),      # found at a corner, not the centre
    ({"h0": (9.0, 10.0)}, "h >= 10.01", "unknown"),    # no run reaches it: all points tried
])
def test_falsification_on_two_workers_gives_the_answer_of_one(init, text, verdict):
    H = load_model("bouncing_ball")
    forbidden = parse_forbidden(text, H.names, ["fall"])
    one, two = (verify_safety(H, init=init, forbidden=forbidden, horizon=3.0, falsify=12,
                              max_sets=1, workers=w) for w in (1, 2))
    assert one.verdict == two.verdict == verdict
    a, b = one.to_json(segments=False), two.to_json(segments=False)
    assert a["counterexample"] == b["counterexample"] and a["tried"] == b["tried"]
    if verdict == "unsafe":
        assert a["counterexample"]["initial"]["h"] == 11.0


def test_a_guard_on_a_varying_input_does_not_narrow_it_after_the_jump():
    """u in [0, 1] varies: 'ab' needs u >= 0.9, then 'bc' needs u <= 0.1. The jump set of
    'ab' holds u in [0.9, 1] at the jump only; taking it into 'b' hid 'bc' (a false safe).
    The run of a random signal that reaches 'c' shows it can be reached."""
    b = ModelBuilder("input_guards")
    x = b.variable("x")
    u = b.parameter("u", 0.5, input_range=(0.0, 1.0))
    for mode in ("a", "b", "c"):
        b.mode(mode, flow={x: 1})
    b.edge("ab", "a", "b", guard=u >= 0.9)
    b.edge("bc", "b", "c", guard=u <= 0.1)
    b.initial("a", {x: 0})
    H = b.build()
    trace = simulate(H, t_end=10.0, signals=[InputSignal("u", 0.0, 1.0, 0.5, seed=1)])
    assert trace.modes == ("a", "b", "c")
    result = verify_safety(H, horizon=10.0, forbidden=parse_forbidden("x >= 0", H.names,
                                                                      ["c"]))
    assert result.verdict != "safe" and "c" in {m["mode"] for m in result.meets}


def _input_guarded(kind):
    """x counts in 'a'; u in [0, 1] varies. 'invariant': a's invariant says u <= 0.5 and
    'ab' needs u >= 0.9 (the simulator fires a guard before it tests the invariant);
    'stay': 'esc' (u >= 0.9) made the stay region cut u below 0.9 for 'go' (u >= 0.95,
    better priority) too. Both hid the jump after the entry instant (a false safe)."""
    b = ModelBuilder(f"input_{kind}")
    x = b.variable("x")
    b.parameter("u", 0.2, input_range=(0.0, 1.0))
    u = sp.Symbol("u", real=True)
    b.mode("a", flow={x: 1}, invariant=u <= 0.5 if kind == "invariant" else sp.true)
    b.mode("b", flow={x: 0})
    b.mode("c", flow={x: 0})
    b.edge("go", "a", "b", guard=u >= (0.9 if kind == "invariant" else 0.95), priority=1)
    if kind == "stay":
        b.edge("esc", "a", "c", guard=u >= 0.9, priority=2)
    b.initial("a", {x: 0})
    return b.build()


@pytest.mark.parametrize("kind, seed", [("invariant", 8), ("stay", 3)])
def test_edges_are_tested_with_a_varying_input_s_whole_range(kind, seed):
    H = _input_guarded(kind)
    trace = simulate(H, t_end=5.0, signals=[InputSignal("u", 0.0, 1.0, 0.5, seed=seed)])
    assert trace.final_mode == "b" and trace.final["x"] >= 1   # a run that gets there
    result = verify_safety(H, init={"x": (0, 0)}, horizon=5.0, falsify=0,
                           forbidden=parse_forbidden("x >= 1", H.names, ["b"]))
    assert result.verdict == "unknown"
    assert max(s.boxes[:, 0, 1].max() for s in result.pipe.segments if s.mode == "b") >= \
        trace.final["x"]
