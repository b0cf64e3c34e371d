"""simulate(): semantics, statuses and the trace, on both engines against exact references."""
import json
import math

import pytest
import sympy as sp

from hybrid import ModelBuilder
from hybrid.errors import ModelError, OptionError
from hybrid.registry import load_model
from hybrid.simulation import Tolerances, simulate
from hybrid.trace import STATUSES

ENGINES = ["exact", "numeric"]
X, V = sp.symbols("x v", real=True)  # the symbols ModelBuilder creates


def ball_reference(h0=10.0, g=9.81, e=0.8, n=5):
    """Analytic impact times of the bouncing ball and its Zeno time."""
    t1 = math.sqrt(2 * h0 / g)
    v1 = g * t1
    times, t, v = [t1], t1, v1
    for _ in range(n - 1):
        v *= e
        t += 2 * v / g
        times.append(t)
    return times, t1 + 2 * e * v1 / (g * (1 - e)), v1


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("h0,e", [(10.0, 0.8), (2.0, 0.5), (7.3, 0.9)])
def test_bouncing_ball_impact_times_and_zeno_time_are_analytic(engine, h0, e):
    tr = simulate(load_model("bouncing_ball"), parameters={"h0": h0, "e": e}, engine=engine,
                  t_end=1000.0)
    times, t_zeno, v1 = ball_reference(h0=h0, e=e, n=len(tr.events))
    assert tr.status == "zeno"
    assert [ev.t for ev in tr.events] == pytest.approx(times, rel=1e-9)
    assert tr.t_end == pytest.approx(t_zeno, rel=1e-9)
    first = tr.events[0]
    assert first.pre["v"] == pytest.approx(-v1, rel=1e-9)
    assert first.post["v"] == pytest.approx(e * v1, rel=1e-9)
    assert first.impulse == pytest.approx((1 + e) * v1, rel=1e-9)
    assert tr.modes == ("fall",)
    assert tr.metrics == {"impacts": len(tr.events)}


@pytest.mark.parametrize("engine", ENGINES)
def test_bounce_does_not_retrigger_on_the_floor(engine):
    # starting on the floor moving up: h <= 0 and v <= 0 is false just after
    tr = simulate(load_model("bouncing_ball"), initial={"h": 0.0, "v": 4.905}, engine=engine)
    assert tr.events[0].t == pytest.approx(1.0, rel=1e-12)


def test_water_tank_zeno_time_is_the_volume_over_the_net_outflow():
    H = load_model("water_tank")
    for engine in ENGINES:
        tr = simulate(H, parameters={"x10": 1.5, "x20": 0.7}, engine=engine)
        assert tr.status == "zeno"
        assert tr.t_end == pytest.approx((1.5 + 0.7) / (0.5 + 0.5 - 0.75), rel=1e-9)


def test_exact_engine_integrates_the_thermostat_numerically_and_says_so():
    tr = simulate(load_model("thermostat"), t_end=10.0)
    assert tr.numeric_modes == ("off", "on")
    # x' = -K x from 20 to 19: t = ln(20/19)/K
    assert tr.events[0].t == pytest.approx(math.log(20 / 19) / 0.1, abs=1e-9)
    assert tr.events[0].edge == "turn_on"
    # x' = K (h - x) from 19 to 21: t = ln((h-19)/(h-21))/K
    assert tr.events[1].t - tr.events[0].t == pytest.approx(math.log(11 / 9) / 0.1, abs=1e-9)
    assert tr.status == "t_end" and tr.t_end == 10.0


def test_exact_engine_reports_no_numeric_modes_on_polynomial_models():
    assert simulate(load_model("bouncing_ball")).numeric_modes == ()
    assert simulate(load_model("bouncing_ball"), engine="numeric").numeric_modes == ("fall",)


def two_edges(priority_a=None, priority_b=None):
    b = ModelBuilder("race")
    x = b.variable("x")
    y = b.variable("y")
    b.mode("run", flow={x: 1, y: 2})
    b.mode("A", flow={x: 0, y: 0}, terminal=True)
    b.mode("B", flow={x: 0, y: 0}, terminal=True)
    b.edge("a", "run", "A", guard=x >= 1, priority=priority_a)
    b.edge("b", "run", "B", guard=y >= 2, priority=priority_b)
    b.initial("run", {x: 0, y: 0})
    return b.build()


@pytest.mark.parametrize("engine", ENGINES)
def test_two_guards_true_at_the_same_instant_without_priority_is_nondeterministic(engine):
    tr = simulate(two_edges(), engine=engine)
    assert tr.status == "nondeterministic"
    assert "'a'" in tr.message and "'b'" in tr.message and "mode 'run'" in tr.message
    assert tr.t_end == pytest.approx(1.0, rel=1e-12)
    assert tr.events == ()


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("pa,pb,winner", [(1, 2, "A"), (2, 1, "B"), (1, None, "A")])
def test_priority_picks_the_lower_number(engine, pa, pb, winner):
    tr = simulate(two_edges(pa, pb), engine=engine)
    assert tr.status == "terminal"
    assert tr.modes == ("run", winner)
    assert tr.events[0].t == pytest.approx(1.0, rel=1e-12)


def clock_model(**edge):
    b = ModelBuilder("clock")
    x = b.variable("x")
    v = b.variable("v")
    b.mode("m", flow={x: v, v: -2}, invariant=edge.pop("invariant", True))
    b.mode("done", flow={x: 0, v: 0}, terminal=True)
    if edge:
        b.edge("e", "m", "done", **edge)
    b.initial("m", {x: 0, v: 2})
    return b.build()


@pytest.mark.parametrize("engine", ENGINES)
def test_tangential_touch_from_outside_does_not_fire_but_equality_does(engine):
    # x(t) = 2t - t^2 touches 1 at t = 1 from below
    H = clock_model(guard=X > 1)
    assert simulate(H, engine=engine, t_end=3.0).status == "t_end"
    H = clock_model(guard=sp.Eq(X, 1))
    tr = simulate(H, engine=engine, t_end=3.0)
    assert tr.status == "terminal"
    assert tr.events[0].t == pytest.approx(1.0, abs=1e-7)


@pytest.mark.parametrize("engine", ENGINES)
def test_guard_true_at_entry_fires_at_once(engine):
    H = clock_model(guard=V >= 1)
    tr = simulate(H, engine=engine)
    assert tr.events[0].t == 0.0 and tr.status == "terminal"


@pytest.mark.parametrize("engine", ENGINES)
def test_strict_guard_reached_on_its_boundary_fires_at_the_crossing(engine):
    # v = 2 - 2t crosses 0.5 at t = 0.75
    H = clock_model(guard=V < 0.5)
    assert simulate(H, engine=engine).events[0].t == pytest.approx(0.75, rel=1e-12)


@pytest.mark.parametrize("engine", ENGINES)
def test_abs_guard_fires_at_the_first_case_boundary(engine):
    # |x - 0.5| <= 0.25 first holds at x = 0.25: 2t - t^2 = 0.25
    H = clock_model(guard=sp.Abs(X - 0.5) <= 0.25)
    t = 1 - math.sqrt(0.75)
    assert simulate(H, engine=engine).events[0].t == pytest.approx(t, rel=1e-12)


@pytest.mark.parametrize("engine", ENGINES)
def test_leaving_the_invariant_with_no_guard_blocks(engine):
    # x <= 0.75 left at 2t - t^2 = 0.75 -> t = 0.5
    H = clock_model(invariant=X <= 0.75, guard=X >= 2)
    tr = simulate(H, engine=engine)
    assert tr.status == "blocked"
    assert tr.t_end == pytest.approx(0.5, rel=1e-12)
    assert "mode 'm'" in tr.message


@pytest.mark.parametrize("engine", ENGINES)
def test_equality_invariants_are_not_events(engine):
    H = clock_model(invariant=sp.Eq(X, X), guard=X >= 0.75)
    H2 = clock_model(invariant=sp.Eq(V, 2), guard=X >= 0.75)
    for model in (H, H2):
        tr = simulate(model, engine=engine)
        assert tr.status == "terminal"
        assert tr.events[0].t == pytest.approx(0.5, rel=1e-12)


@pytest.mark.parametrize("engine", ENGINES)
def test_reset_uses_the_pre_state_simultaneously(engine):
    b = ModelBuilder("swap")
    x, y = b.variable("x"), b.variable("y")
    b.mode("m", flow={x: 1, y: 0})
    b.mode("end", flow={x: 0, y: 0}, terminal=True)
    b.edge("swap", "m", "end", guard=x >= 1, reset={x: y, y: x}, impulse=x + y)
    b.initial("m", {x: 0, y: 5})
    tr = simulate(b.build(), engine=engine)
    ev = tr.events[0]
    assert ev.post == {"x": 5.0, "y": pytest.approx(1.0, rel=1e-12)}
    assert ev.impulse == pytest.approx(6.0, rel=1e-12)
    assert tr.final == ev.post and tr.final_mode == "end"


def test_max_events_and_t_end_statuses():
    H = load_model("thermostat")
    tr = simulate(H, max_events=3)
    assert tr.status == "max_events" and len(tr.events) == 3
    tr = simulate(load_model("bouncing_ball"), t_end=2.0)
    assert tr.status == "t_end" and tr.t_end == 2.0 and len(tr.events) == 1
    assert tr.final["h"] == pytest.approx(
        ball_reference()[2] * 0.8 * (2.0 - ball_reference()[0][0])
        - 9.81 / 2 * (2.0 - ball_reference()[0][0]) ** 2, rel=1e-12)


def test_zero_time_cycle_is_zeno_at_that_instant():
    b = ModelBuilder("pingpong")
    x = b.variable("x")
    b.mode("a", flow={x: 1})
    b.mode("b", flow={x: 1})
    b.edge("ab", "a", "b", guard=x >= 1)
    b.edge("ba", "b", "a", guard=x >= 1)
    b.initial("a", {x: 0})
    for engine in ENGINES:
        tr = simulate(b.build(), engine=engine)
        assert tr.status == "zeno"
        assert tr.t_end == pytest.approx(1.0, rel=1e-12)


def test_numerical_failure_in_a_reset_ends_with_error():
    b = ModelBuilder("div")
    x = b.variable("x")
    b.mode("m", flow={x: -1})
    b.edge("e", "m", "m", guard=x <= 0, reset={x: 1 / x})
    b.initial("m", {x: 1})
    tr = simulate(b.build())
    assert tr.status == "error" and "edge 'e'" in tr.message


def test_initial_and_mode_overrides():
    H = load_model("thermostat")
    tr = simulate(H, initial={"x": 21.5}, mode="on", t_end=1.0)
    assert tr.initial_mode == "on" and tr.initial == {"x": 21.5}
    assert tr.events[0].t == 0.0 and tr.events[0].edge == "turn_off"


def test_bad_input_raises_the_toolkit_errors_naming_the_known_names():
    H = load_model("bouncing_ball")
    with pytest.raises(ModelError, match="known: g, e, h0, v0"):
        simulate(H, parameters={"gravity": 1.0})
    with pytest.raises(ModelError, match="known: h, v"):
        simulate(H, initial={"z": 1.0})
    with pytest.raises(ModelError, match="fall"):
        simulate(H, mode="rise")
    with pytest.raises(OptionError, match="exact, numeric"):
        simulate(H, engine="rk4")
    with pytest.raises(OptionError, match="t_end"):
        simulate(H, t_end=-1.0)
    with pytest.raises(OptionError, match="zeno_cycles"):
        Tolerances(zeno_cycles=1)


def test_trace_json_has_the_contract_keys_and_is_deterministic():
    H = load_model("bouncing_ball")
    a, b = simulate(H), simulate(H)
    assert a.dumps() == b.dumps()
    data = json.loads(a.dumps())
    for key in ("parameters", "status", "t_end", "modes", "events", "metrics"):
        assert key in data
    assert set(data["events"][0]) == {"t", "edge", "source", "target", "impulse", "pre", "post"}
    assert data["parameters"] == {"g": 9.81, "e": 0.8, "h0": 10.0, "v0": 0.0}
    assert a.status in STATUSES


def test_dense_output_follows_the_flow_and_jumps_at_events():
    tr = simulate(load_model("bouncing_ball"), t_end=2.0)
    t, y = tr.sample(20)
    t1 = ball_reference()[0][0]
    before = t <= t1
    assert y[before, 0] == pytest.approx(10.0 - 9.81 / 2 * t[before] ** 2, abs=1e-9)
    assert tr.variable("v").shape == tr.t.shape
    numeric = simulate(load_model("bouncing_ball"), t_end=2.0, engine="numeric")
    tn, yn = numeric.sample(20)
    assert yn[tn <= t1, 0] == pytest.approx(10.0 - 9.81 / 2 * tn[tn <= t1] ** 2, abs=1e-9)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("x0", [0.99, 0.9999])
def test_a_brief_dip_through_a_guard_inside_one_solver_step_is_found(engine, x0):
    # x = x0 - 2t + t^2 dips below 0 between 1 -+ sqrt(1 - x0); plain solve_ivp steps over
    # both crossings, the numeric engine finds them through the extremum of x (v = 0)
    b = ModelBuilder("dip")
    x, v = b.variable("x"), b.variable("v")
    b.mode("m", flow={x: v, v: 2})
    b.mode("end", flow={x: 0, v: 0}, terminal=True)
    b.edge("e", "m", "end", guard=x <= 0)
    b.initial("m", {x: x0, v: -2})
    tr = simulate(b.build(), engine=engine)
    assert tr.status == "terminal"
    assert tr.events[0].t == pytest.approx(1 - math.sqrt(1 - x0), rel=1e-9)


def test_engines_agree_on_the_synchronizer():
    # both engines: same edges, event times within 1e-9 s (constant accelerations, so the
    # numeric engine integrates exactly; this guards the event location against missed
    # crossing pairs and entry-instant noise)
    H = load_model("amt_synchronizer")
    n = H.parameter_values["N"]
    for fs, k in [(100.0, 0), (130.0, 60), (130.0, 72), (250.0, 33), (300.0, 99)]:
        params = {"Fs": fs, "dtheta0": -math.pi / n + 2 * math.pi / n * k / 99}
        a = simulate(H, parameters=params)
        b = simulate(H, parameters=params, engine="numeric")
        assert a.status == b.status and a.modes == b.modes, params
        assert [e.edge for e in a.events] == [e.edge for e in b.events], params
        assert max(abs(x.t - y.t) for x, y in zip(a.events, b.events)) <= 1e-9
        assert a.numeric_modes == ()


# -- piecewise flows, awkward names, no real value (hardening issue #14, items 1-3, 22) -----
def _kink(flow_x):
    """x' = flow_x(v), v' = -1 from x = 0, v = 1; the edge fires when x reaches 1."""
    b = ModelBuilder("kink")
    x, v = b.variable("x"), b.variable("v")
    b.mode("m", flow={x: flow_x(v), v: -1})
    b.mode("end", flow={x: 0, v: 0}, terminal=True)
    b.edge("reach", "m", "end", guard=x >= 1)
    b.initial("m", {x: 0, v: 1})
    return b.build()


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("flow_x, t_reach", [
    (sp.Abs, 2.0),                                     # x = t - t²/2, then 1/2 + (t-1)²/2
    (lambda v: sp.Max(v, 0), None),                    # stops at x = 1/2: never reaches 1
    (lambda v: -sp.Min(v, 0) + sp.Max(v, 0), 2.0),     # Abs written with Min and Max
])
def test_abs_min_max_of_the_state_in_a_flow_follow_the_analytic_solution(engine, flow_x,
                                                                        t_reach):
    tr = simulate(_kink(flow_x), engine=engine, t_end=5.0)
    if t_reach is None:
        assert tr.status == "t_end" and tr.final["x"] == pytest.approx(0.5, abs=1e-9)
    else:
        assert tr.status == "terminal"
        assert tr.events[0].t == pytest.approx(t_reach, abs=1e-9)


def test_the_lie_derivative_of_abs_takes_the_side_the_flow_goes_to():
    from hybrid.closed_form import lie_derivative
    flow = {X: sp.Abs(V), V: sp.Integer(-1)}
    second = lie_derivative(lie_derivative(X, flow), flow)   # d²x/dt² = d|v|/dt
    assert second.xreplace({V: 0}) == 1       # v = 0 and falling: |v| grows like -v
    assert second.xreplace({V: sp.Rational(1, 2)}) == -1
    assert not second.has(sp.DiracDelta, sp.sign)


@pytest.mark.parametrize("name", ["abs", "min", "max", "math", "pow", "float"])
def test_a_variable_may_be_called_like_a_python_function(name):
    def ball(var):
        b = ModelBuilder("ball")
        h, v = b.variable(var), b.variable("v")
        b.mode("fall", flow={h: v, v: -9.81}, invariant=h >= 0)
        b.edge("bounce", "fall", "fall", guard=(h <= 0) & (v < 0), reset={v: -0.5 * v})
        b.initial("fall", {h: 10, v: 0})
        return simulate(b.build(), t_end=5.0)
    named, plain = ball(name), ball("h")
    assert [e.t for e in named.events] == [e.t for e in plain.events]
    assert named.final[name] == plain.final["h"]


@pytest.mark.parametrize("engine", ENGINES)
def test_a_flow_with_no_real_value_ends_the_run_naming_mode_time_and_state(engine):
    b = ModelBuilder("root")
    x, g = b.variable("x"), b.parameter("g", 9.81)
    b.mode("m", flow={x: (-g) ** sp.Rational(1, 3)})
    b.initial("m", {x: 0})
    tr = simulate(b.build(), engine=engine)
    assert tr.status == "error" and tr.t_end == 0.0
    assert tr.message.startswith("mode 'm' at t=0: ") and tr.message.endswith(
        "no real value (a square root or fractional power of a negative number?) at x=0")


def test_a_tank_that_drains_below_zero_says_where_the_flow_has_no_value():
    b = ModelBuilder("tank")
    h = b.variable("h")
    b.mode("drain", flow={h: -sp.sqrt(h)})
    b.initial("drain", {h: 1})
    tr = simulate(b.build(), engine="numeric", t_end=5.0)
    assert tr.status == "error" and tr.t_end == pytest.approx(2.0, abs=1e-3)
    assert tr.message.startswith(f"mode 'drain' at t={tr.t_end:.12g}: the flow of mode "
                                 "'drain' has no real value")
    assert tr.final["h"] < 0 and f"h={tr.final['h']:.12g}" in tr.message


def test_a_run_that_leaves_its_invariant_at_once_says_what_happened():
    """On the boundary of the invariant with the flow leaving (van der Pol's (0, 1) with
    invariant x <= 0): the state satisfies the invariant, the run cannot stay."""
    b = ModelBuilder("edge_of_quadrant")
    x = b.variable("x")
    b.mode("p", flow={x: 1}, invariant=x <= 0)
    b.initial("p", {x: 0})
    H = b.build()
    for engine in ("exact", "numeric"):
        trace = simulate(H, t_end=1.0, engine=engine)
        assert trace.status == "blocked" and trace.t_end == 0.0
        assert "fails at once on entry (the state is outside it, or on its boundary with " \
               "the flow leaving)" in trace.message
