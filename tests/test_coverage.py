"""Coverage of modes, edges, guard conditions and decisions, counted at the jumps."""
import sympy as sp

from hybrid import simulate
from hybrid.builder import ModelBuilder
from verify.coverage import FloatConditions, coverage


def _fork():
    """x' = k from 0; 'up' at (x >= 1) & (k > 0) into U, 'down' at x <= -1 into D."""
    b = ModelBuilder("fork")
    x = b.variable("x")
    k = b.parameter("k", 1.0)
    b.mode("run", flow={x: k})
    b.mode("U", flow={x: 0}, terminal=True)
    b.mode("D", flow={x: 0}, terminal=True)
    b.edge("up", "run", "U", guard=(x >= 1) & (k > 0))
    b.edge("down", "run", "D", guard=x <= -1)
    b.initial("run", {x: 0})
    return b.build()


def test_one_direction_covers_no_condition_both_cover_the_state_atoms():
    H = _fork()
    up = simulate(H).to_json()
    down = simulate(H, parameters={"k": -2.0}).to_json()
    one = coverage(H, [up])
    assert one.modes == {"run": 1, "U": 1, "D": 0} and one.edges == {"up": 1, "down": 0}
    assert one.unexercised == ("down",)
    assert [(c.edge, c.atom, c.true, c.false) for c in one.conditions] == [
        ("up", "x - 1 >= 0", 1, 0), ("up", "k > 0", 1, 0), ("down", "x + 1 <= 0", 0, 1)]
    both = coverage(H, [up, down])
    assert [(c.true, c.false) for c in both.conditions] == [(1, 1), (1, 1), (1, 1)]
    assert both.decisions == {"up": (1, 1), "down": (1, 1)}
    assert both.percent() == {"modes": 100.0, "edges": 100.0, "conditions": 100.0,
                              "decisions": 100.0}


def test_equality_atoms_are_judged_relative_to_the_scale_of_their_terms():
    b = ModelBuilder("eq")
    x, y = b.variable("x"), b.variable("y")
    b.mode("m", flow={x: 0, y: 0}, invariant=sp.Eq(x, y))
    b.initial("m", {x: 0, y: 0})
    H = b.build()
    C = FloatConditions(H, rtol=1e-6, time_tol=0.0)
    inv = H.mode("m").invariant
    assert C.holds(inv, "m", {"x": 1e6 + 0.5, "y": 1e6}, {})       # 0.5 < 1e-6 * 2e6
    assert not C.holds(inv, "m", {"x": 1.5, "y": 1.0}, {})
    assert C.holds(inv, "m", {"x": 0.0, "y": 0.0}, {})


def test_bouncing_ball_edge_count_is_the_number_of_events():
    from hybrid import load_model
    H = load_model("bouncing_ball")
    runs = [simulate(H, parameters={"e": e}, t_end=8.0).to_json() for e in (0.5, 0.6)]
    cov = coverage(H, runs)
    assert cov.edges["bounce"] == sum(len(r["events"]) for r in runs)
    assert cov.runs == 2 and cov.to_dict()["percent"]["edges"] == 100.0


def _one_by_one(H, runs, conditions):
    """Condition and decision counts from the scalar path (FloatConditions.atoms and
    .holds at every jump of each edge's source mode): what coverage() must equal."""
    counts, decided = {}, {}
    for run in runs:
        for ev in run["events"]:
            if any(v is None for v in ev["pre"].values()):
                continue
            for e in H.edges:
                if e.source != ev["source"]:
                    continue
                truth = conditions.atoms(e.guard, e.source, ev["pre"], run["parameters"])
                for k, value in enumerate(truth):
                    counts.setdefault((e.id, k), [0, 0])[0 if value else 1] += 1
                held = conditions.holds(e.guard, e.source, ev["pre"], run["parameters"])
                decided.setdefault(e.id, [0, 0])[0 if held else 1] += 1
    return counts, decided


def test_conditions_counted_at_once_equal_the_one_by_one_truths():
    """coverage() evaluates each guard at all the jumps of its source mode in one array
    call: it must count what the scalar evaluation counts, atom by atom."""
    from hybrid import load_model
    from hybrid.grid import parse_grid
    from hybrid.sweeps import sweep
    H = load_model("amt_synchronizer")
    runs = sweep(H, parse_grid(H, ["dtheta0=-pi/N:pi/N:9", "Fs=100:300:5"]), workers=1).runs
    conditions = FloatConditions(H)
    cov = coverage(H, runs, conditions=conditions)
    counts, decided = _one_by_one(H, runs, conditions)
    atoms = {}
    for c in cov.conditions:
        atoms.setdefault(c.edge, []).append((c.true, c.false))
    assert sum(t + f for t, f in cov.decisions.values()) > 1000
    for e in H.edges:
        assert cov.decisions[e.id] == tuple(decided.get(e.id, (0, 0)))
        assert atoms[e.id] == [tuple(counts.get((e.id, k), (0, 0)))
                               for k in range(len(atoms[e.id]))]
