"""Calibrate parameters against event times and state values: bounded least squares.

Targets are observations of a simulated run: the time of the k-th firing of an edge (or of
any edge of a set), a state value just before or after it, its impulse, or a metric. Each
residual is ``weight · (simulated − target) / scale``, where ``scale`` is the resolution of
the observation (the digits the source prints). The fit runs
:func:`scipy.optimize.least_squares` (trust-region reflective, within bounds) over the named
parameters, from stated start values, so the result is reproducible.

A targets file is TOML::

    [calibration]
    t_end = 1.0                       # simulation horizon (s)

    [fit.m_slv]                       # a parameter to fit: bounds and start value
    low = 0.3
    high = 1.5
    start = 0.8

    [[target]]
    name = "synchro ring starts moving"
    edges = ["g1"]                    # the event: first firing of any of these edges
    occurrence = 1                    # optional, default 1
    quantity = "t"                    # t | pre.VAR | post.VAR | impulse | metric.NAME
    value = 0.0059
    scale = 0.0001                    # resolution of the value
    weight = 1.0                      # optional, default 1

Targets may also observe a one-parameter sweep through its case map
(:func:`hybrid.case_map.case_map`: where along the axis each case holds, end points refined
by bisection)::

    [sweep]
    grid = "dtheta0=-pi/N:pi/N:100"   # NAME=START:STOP:COUNT
    case = "clutch_case"              # the metric that classifies a run
    refine = 8                        # bisection steps per case boundary (default 8)

    [[sweep_target]]
    name = "case 3 ends"
    case = 3
    quantity = "high"                 # low | high | share | mean.METRIC | min.METRIC
    value = -0.028
    scale = 0.001

    [[sweep_target]]
    name = "case 2 has the longest mean t_sum"
    case = 2
    quantity = "mean.t_sum"
    above = [1, 3, 4, 5]              # an ordering instead of a value: the residual is the
    scale = 0.001                     # largest excess of another case's mean over this one's

Constraints keep the fitted parameters physically consistent where a box cannot (a ring's
inertia follows from its mass and radius); the residual is the violation over ``scale``::

    [[constraint]]
    name = "ring inertia at least m*r_cone^2"
    expr = "J_syn - m_syn*r_cone**2"  # an expression of the parameters (the model grammar)
    low = 0.0                         # and/or high
    scale = 1e-6

Example
-------
>>> from hybrid.registry import load_model
>>> H = load_model("bouncing_ball")
>>> spec = CalibrationSpec(
...     targets=(Target("first bounce", ("bounce",), 1, "t", 1.0, 1e-6),),
...     fit={"h0": (1.0, 20.0)}, start={"h0": 2.0}, t_end=5.0)
>>> result = calibrate(H, spec)
>>> round(result.values["h0"], 4)          # h0 = g/2 for a bounce at t = 1 s
4.905
"""
from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from .automaton import HybridAutomaton
from .errors import ModelError, OptionError
from .io import read_text
from .simulation import simulate

__all__ = ["Target", "SweepTarget", "SweepSpec", "Constraint", "CalibrationSpec", "CalibrationResult",
           "load_targets", "check_spec", "calibrate", "evaluate", "observe", "observe_case_map",
           "MAX_TARGETS_BYTES"]

MISSING_PENALTY = 100.0
"""Residual (in units of ``scale``, before weighting) of a target whose event never happens."""


@dataclass(frozen=True)
class Target:
    """One observation: ``quantity`` at the ``occurrence``-th firing of any of ``edges``."""

    name: str
    edges: tuple[str, ...]
    occurrence: int
    quantity: str
    value: float
    scale: float
    weight: float = 1.0


@dataclass(frozen=True)
class SweepTarget:
    """A property of the sweep's case map: ``quantity`` of ``case`` (a value or an order)."""

    name: str
    case: int | str
    quantity: str
    value: float | None
    scale: float
    weight: float = 1.0
    above: tuple[int | str, ...] = ()


@dataclass(frozen=True)
class Constraint:
    """``low <= expr <= high`` over the parameter values (either bound may be missing)."""

    name: str
    expr: str
    low: float | None
    high: float | None
    scale: float
    weight: float = 1.0


@dataclass(frozen=True)
class SweepSpec:
    """The sweep that :class:`SweepTarget` entries observe."""

    grid: str
    case: str
    refine: int = 8


@dataclass(frozen=True)
class CalibrationSpec:
    """Targets, the parameters to fit with their bounds, start values and run options."""

    targets: tuple[Target, ...]
    fit: Mapping[str, tuple[float, float]]
    start: Mapping[str, float]
    t_end: float = 1.0
    engine: str = "exact"
    fixed: Mapping[str, float] = field(default_factory=dict)
    sweep: SweepSpec | None = None
    sweep_targets: tuple[SweepTarget, ...] = ()
    constraints: tuple[Constraint, ...] = ()


@dataclass(frozen=True)
class CalibrationResult:
    """Fitted values, the residual of every target, and the optimizer's verdict."""

    values: Mapping[str, float]
    rows: tuple[dict, ...]
    cost: float
    success: bool
    message: str
    nfev: int

    def to_json(self) -> dict[str, Any]:
        return {"values": dict(self.values), "targets": list(self.rows), "cost": self.cost,
                "success": self.success, "message": self.message, "nfev": self.nfev}


MAX_TARGETS_BYTES = 1024 * 1024
"""Largest targets file accepted (1 MiB)."""

_TABLES = {"calibration": "options", "fit": "parameters to fit", "target": "targets",
           "fixed": "fixed parameter values", "sweep": "the sweep of the sweep targets",
           "sweep_target": "targets on the sweep's case map",
           "constraint": "relations the parameters must keep"}
_CONSTRAINT_KEYS = {"name", "expr", "low", "high", "scale", "weight"}
_SWEEP_KEYS = {"grid", "case", "refine"}
_SWEEP_TARGET_KEYS = {"name", "case", "quantity", "value", "scale", "weight", "above"}
_SWEEP_QUANTITY = re.compile(r"low|high|share|(mean|min)\.[A-Za-z_][A-Za-z0-9_]*")
_OPTION_KEYS = {"t_end", "engine"}
_FIT_KEYS = {"low", "high", "start"}
_TARGET_KEYS = {"name", "edges", "occurrence", "quantity", "value", "scale", "weight"}


class _Spec:
    """Reads the decoded TOML of a targets file; every error names the file and the key."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, where: str, message: str):
        raise ModelError(f"{self.path}: {where}: {message}")

    def table(self, value: Any, where: str, keys: set[str] | None = None) -> dict:
        if not isinstance(value, dict):
            self.fail(where, f"expected a table, got {_kind(value)}")
        unknown = sorted(set(value) - keys) if keys is not None else []
        if unknown:
            self.fail(where, f"unknown key {unknown[0]!r} (allowed: {', '.join(sorted(keys))})")
        return value

    def number(self, value: Any, where: str, *, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(where, f"expected a number, got {_kind(value)}")
        if not math.isfinite(value) or abs(value) > 1e300:
            self.fail(where, f"expected a finite number, got {value!r}")
        if positive and not value > 0:
            self.fail(where, f"must be positive, got {value!r}")
        return float(value)

    def integer(self, value: Any, where: str, *, minimum: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(where, f"expected an integer, got {_kind(value)}")
        if value < minimum:
            self.fail(where, f"must be at least {minimum}, got {value}")
        return value

    def string(self, value: Any, where: str) -> str:
        if not isinstance(value, str) or not value:
            self.fail(where, f"expected a non-empty string, got {_kind(value)}")
        return value

    def strings(self, value: Any, where: str) -> tuple[str, ...]:
        if not isinstance(value, list) or not value:
            self.fail(where, f"expected a non-empty list of edge ids (edges = [\"g1\"]), "
                      f"got {_kind(value)}")
        return tuple(self.string(v, f"{where}[{i}]") for i, v in enumerate(value))


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {value[:40]!r}" if value else "an empty string"
    if isinstance(value, list):
        return "an empty list" if not value else "a list"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


def load_targets(path: str | Path) -> CalibrationSpec:
    """Read a targets file (see the module docstring); errors name the file and the key.

    Every key is checked for its type and range before anything runs: numbers finite,
    ``scale`` positive, ``occurrence`` an integer of at least 1, ``edges`` a list of ids,
    ``low < high`` and ``start`` between them, no key the format does not define.

    Raises
    ------
    ModelError
        One line naming the file and the key.
    """
    path = Path(path)
    text = read_text(path, max_bytes=MAX_TARGETS_BYTES, what="targets file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{path}: not valid TOML: {exc}") from None
    r = _Spec(path)
    unknown = sorted(set(data) - set(_TABLES))
    if unknown:
        r.fail(unknown[0], f"unknown table (allowed: {', '.join(_TABLES)})")
    options = r.table(data.get("calibration", {}), "calibration", _OPTION_KEYS)
    t_end = r.number(options.get("t_end", 1.0), "calibration.t_end", positive=True)
    engine = r.string(options.get("engine", "exact"), "calibration.engine")
    fit, start = {}, {}
    for name, spec in r.table(data.get("fit", {}), "fit").items():
        where = f"fit.{name}"
        spec = r.table(spec, where, _FIT_KEYS)
        missing = sorted(_FIT_KEYS - set(spec))
        if missing:
            r.fail(where, f"missing key {missing[0]!r} (needs low, high and start)")
        low, high, first = (r.number(spec[k], f"{where}.{k}") for k in ("low", "high", "start"))
        if not low < high:
            r.fail(where, f"low {low:g} must be below high {high:g}")
        if not low <= first <= high:
            r.fail(where, f"start {first} outside [{low}, {high}]")
        fit[name], start[name] = (low, high), first
    fixed = {name: r.number(value, f"fixed.{name}")
             for name, value in r.table(data.get("fixed", {}), "fixed").items()}
    entries = data.get("target", [])
    if not isinstance(entries, list):
        r.fail("target", "expected [[target]] tables")
    targets = []
    for i, t in enumerate(entries):
        where = f"target[{i}]"
        t = r.table(t, where, _TARGET_KEYS)
        missing = sorted({"name", "edges", "quantity", "value", "scale"} - set(t))
        if missing and not (missing == ["edges"] and str(t.get("quantity", "")).startswith(
                "metric.")):
            r.fail(where, f"missing key {missing[0]!r}")
        targets.append(Target(
            r.string(t["name"], f"{where}.name"),
            r.strings(t["edges"], f"{where}.edges") if "edges" in t else (),
            r.integer(t.get("occurrence", 1), f"{where}.occurrence", minimum=1),
            _quantity(r, t["quantity"], f"{where}.quantity"),
            r.number(t["value"], f"{where}.value"),
            r.number(t["scale"], f"{where}.scale", positive=True),
            r.number(t.get("weight", 1.0), f"{where}.weight")))
        if targets[-1].weight < 0:
            r.fail(f"{where}.weight", f"must be at least 0, got {targets[-1].weight:g}")
    sweep, sweep_targets = _sweep_spec(r, data)
    if not targets and not sweep_targets:
        raise ModelError(f"{path}: no [[target]] entries")
    return CalibrationSpec(tuple(targets), fit, start, t_end, engine, fixed, sweep,
                           sweep_targets, _constraints(r, data))


def _constraints(r: _Spec, data: dict) -> tuple[Constraint, ...]:
    entries = data.get("constraint", [])
    if not isinstance(entries, list):
        r.fail("constraint", "expected [[constraint]] tables")
    out = []
    for i, c in enumerate(entries):
        where = f"constraint[{i}]"
        c = r.table(c, where, _CONSTRAINT_KEYS)
        missing = sorted({"name", "expr", "scale"} - set(c))
        if missing:
            r.fail(where, f"missing key {missing[0]!r}")
        if "low" not in c and "high" not in c:
            r.fail(where, "needs low, high or both")
        low = r.number(c["low"], f"{where}.low") if "low" in c else None
        high = r.number(c["high"], f"{where}.high") if "high" in c else None
        if low is not None and high is not None and not low <= high:
            r.fail(where, f"low {low:g} must not exceed high {high:g}")
        weight = r.number(c.get("weight", 1.0), f"{where}.weight")
        if weight < 0:
            r.fail(f"{where}.weight", f"must be at least 0, got {weight:g}")
        out.append(Constraint(r.string(c["name"], f"{where}.name"),
                              r.string(c["expr"], f"{where}.expr"), low, high,
                              r.number(c["scale"], f"{where}.scale", positive=True), weight))
    return tuple(out)


def _case_value(r: _Spec, value: Any, where: str) -> int | str:
    if isinstance(value, bool) or not isinstance(value, (int, str)) or value == "":
        r.fail(where, f"expected a case (an integer or a string), got {_kind(value)}")
    return value


def _sweep_spec(r: _Spec, data: dict) -> tuple[SweepSpec | None, tuple[SweepTarget, ...]]:
    entries = data.get("sweep_target", [])
    if not isinstance(entries, list):
        r.fail("sweep_target", "expected [[sweep_target]] tables")
    if "sweep" not in data:
        if entries:
            r.fail("sweep_target", "needs a [sweep] table (grid and case)")
        return None, ()
    table = r.table(data["sweep"], "sweep", _SWEEP_KEYS)
    for key in ("grid", "case"):
        if key not in table:
            r.fail("sweep", f"missing key {key!r}")
    from .case_map import MAX_REFINE
    refine = r.integer(table.get("refine", 8), "sweep.refine", minimum=0)
    if refine > MAX_REFINE:
        r.fail("sweep.refine", f"must be at most {MAX_REFINE}, got {refine}")
    sweep = SweepSpec(r.string(table["grid"], "sweep.grid"), r.string(table["case"], "sweep.case"),
                      refine)
    targets = []
    for i, t in enumerate(entries):
        where = f"sweep_target[{i}]"
        t = r.table(t, where, _SWEEP_TARGET_KEYS)
        missing = sorted({"name", "case", "quantity", "scale"} - set(t))
        if missing:
            r.fail(where, f"missing key {missing[0]!r}")
        quantity = r.string(t["quantity"], f"{where}.quantity")
        if not _SWEEP_QUANTITY.fullmatch(quantity):
            r.fail(f"{where}.quantity", f"unknown quantity {quantity!r} (low, high, share, "
                   "mean.METRIC, min.METRIC)")
        above = t.get("above", [])
        if not isinstance(above, list):
            r.fail(f"{where}.above", f"expected a list of cases, got {_kind(above)}")
        above = tuple(_case_value(r, v, f"{where}.above[{k}]") for k, v in enumerate(above))
        if above and not quantity.startswith("mean."):
            r.fail(f"{where}.above", "an ordering needs quantity = \"mean.METRIC\"")
        if ("value" in t) == bool(above):
            r.fail(where, "give either value or above")
        weight = r.number(t.get("weight", 1.0), f"{where}.weight")
        if weight < 0:
            r.fail(f"{where}.weight", f"must be at least 0, got {weight:g}")
        targets.append(SweepTarget(
            r.string(t["name"], f"{where}.name"), _case_value(r, t["case"], f"{where}.case"),
            quantity, r.number(t["value"], f"{where}.value") if "value" in t else None,
            r.number(t["scale"], f"{where}.scale", positive=True), weight, above))
    return sweep, tuple(targets)


_QUANTITY = re.compile(r"t|impulse|(pre|post|metric)\.[A-Za-z_][A-Za-z0-9_]*")


def _quantity(r: _Spec, value: Any, where: str) -> str:
    text = r.string(value, where)
    if not _QUANTITY.fullmatch(text):
        r.fail(where, f"unknown quantity {text!r} (t, pre.VAR, post.VAR, impulse, "
               "metric.NAME)")
    return text


def check_spec(H: HybridAutomaton, spec: CalibrationSpec) -> None:
    """Check every name of ``spec`` against the model before anything runs.

    Raises
    ------
    ModelError
        An unknown edge, variable, metric or parameter, or an unknown engine.
    """
    from .simulation import check_run_options
    check_run_options(t_end=spec.t_end, engine=spec.engine)
    edges = {e.id for e in H.edges}
    for t in spec.targets:
        for edge in t.edges:
            if edge not in edges:
                raise ModelError(f"target {t.name!r}: model '{H.name}' has no edge {edge!r}")
        kind, _, name = t.quantity.partition(".")
        if kind in ("pre", "post"):
            H.variable(name)
        elif kind == "metric" and name not in H.metrics:
            raise ModelError(f"target {t.name!r}: model '{H.name}' has no metric {name!r} "
                             f"(metrics: {', '.join(H.metrics) or 'none'})")
        elif kind != "metric" and not t.edges:
            raise ModelError(f"target {t.name!r}: {t.quantity!r} needs edges")
    for name in (*spec.fit, *spec.start, *spec.fixed):
        H.parameter(name)
    from .grid import evaluate_value
    for c in spec.constraints:
        try:
            evaluate_value(H, c.expr, H.parameter_values, what=f"constraint {c.name!r}")
        except (ModelError, OptionError) as exc:
            raise ModelError(f"constraint {c.name!r}: {exc}") from None
    if spec.sweep is not None:
        from .grid import parse_axis
        parse_axis(H, spec.sweep.grid, H.parameter_values)
        for name in {spec.sweep.case} | {t.quantity.partition(".")[2]
                                         for t in spec.sweep_targets if "." in t.quantity}:
            if name not in H.metrics:
                raise ModelError(f"sweep: model '{H.name}' has no metric {name!r} "
                                 f"(metrics: {', '.join(H.metrics) or 'none'})")


def observe_case_map(m, target: SweepTarget) -> float | None:
    """The value of ``target`` on the case map ``m``; for an ordering (``above``), the
    largest excess of another case's mean over this case's (0 when the order holds)."""
    if target.quantity == "low":
        return m.low(target.case)
    if target.quantity == "high":
        return m.high(target.case)
    if target.quantity == "share":
        return m.share(target.case) if target.case in m.cases() else None
    kind, _, metric = target.quantity.partition(".")
    if kind == "min":
        return m.min(target.case, metric)
    mine = m.mean(target.case, metric)
    if not target.above:
        return mine
    others = [m.mean(c, metric) for c in target.above]
    if mine is None:
        return None
    return max([0.0] + [o - mine for o in others if o is not None])


def _constraint_rows(H: HybridAutomaton, spec: CalibrationSpec, values: Mapping[str, float]
                     ) -> list[dict]:
    from .grid import evaluate_value
    full = {**H.parameter_values, **values}
    rows = []
    for c in spec.constraints:
        got = float(evaluate_value(H, c.expr, full, what=f"constraint {c.name!r}"))
        below = 0.0 if c.low is None else max(0.0, c.low - got)
        above = 0.0 if c.high is None else max(0.0, got - c.high)
        bound = c.low if below or c.high is None else c.high
        rows.append({"name": c.name, "quantity": f"constraint {c.expr}", "edges": [],
                     "target": bound, "simulated": got, "scale": c.scale, "weight": c.weight,
                     "residual": (above - below) / c.scale, "relative": None})
    return rows


def _sweep_rows(H: HybridAutomaton, spec: CalibrationSpec, values: Mapping[str, float]
                ) -> list[dict]:
    if spec.sweep is None:
        return []
    from .case_map import case_map
    m = case_map(H, spec.sweep.grid, spec.sweep.case, parameters=values, t_end=spec.t_end,
                 engine=spec.engine, refine=spec.sweep.refine)
    rows = []
    for t in spec.sweep_targets:
        got = observe_case_map(m, t)
        goal = 0.0 if t.above else t.value
        residual = None if got is None else (got - goal) / t.scale
        rows.append({"name": t.name, "quantity": f"{spec.sweep.case} = {t.case}: {t.quantity}"
                     + (f" above {', '.join(map(str, t.above))}" if t.above else ""),
                     "edges": [], "target": goal, "simulated": got, "scale": t.scale,
                     "weight": t.weight, "residual": residual,
                     "relative": None if got is None or goal == 0 else (got - goal) / abs(goal)})
    return rows


def observe(trace, target: Target) -> float | None:
    """The simulated value of ``target`` in ``trace``, or ``None`` if the event is missing."""
    kind, _, name = target.quantity.partition(".")
    if kind == "metric":
        value = trace.metrics.get(name)
        return None if value is None else float(value)
    hits = [ev for ev in trace.events if ev.edge in target.edges]
    if len(hits) < target.occurrence:
        return None
    ev = hits[target.occurrence - 1]
    if kind == "t":
        return float(ev.t)
    if kind == "impulse":
        return None if ev.impulse is None else float(ev.impulse)
    if kind in ("pre", "post"):
        state = ev.pre if kind == "pre" else ev.post
        if name not in state:
            raise ModelError(f"target {target.name!r}: unknown variable {name!r}")
        return float(state[name])
    raise ModelError(f"target {target.name!r}: unknown quantity {target.quantity!r} "
                     "(t, pre.VAR, post.VAR, impulse, metric.NAME)")


def _rows(trace, targets: Sequence[Target]) -> list[dict]:
    rows = []
    for t in targets:
        got = observe(trace, t)
        residual = None if got is None else (got - t.value) / t.scale
        rows.append({"name": t.name, "quantity": t.quantity, "edges": list(t.edges),
                     "target": t.value, "simulated": got, "scale": t.scale, "weight": t.weight,
                     "residual": residual,
                     "relative": None if got is None or t.value == 0
                     else (got - t.value) / abs(t.value)})
    return rows


def _all_rows(H: HybridAutomaton, spec: CalibrationSpec, values: Mapping[str, float]
              ) -> list[dict]:
    trace = simulate(H, parameters=values, t_end=spec.t_end, engine=spec.engine)
    return (_rows(trace, spec.targets) + _sweep_rows(H, spec, values)
            + _constraint_rows(H, spec, values))


def evaluate(H: HybridAutomaton, spec: CalibrationSpec,
             values: Mapping[str, float] | None = None) -> list[dict]:
    """The residual rows of every target, sweep target and constraint of ``spec`` at
    ``values`` (default: the model's own parameter values, ``spec.fixed`` applied), without
    fitting anything; the rows have the form of :attr:`CalibrationResult.rows`.
    """
    check_spec(H, spec)
    return _all_rows(H, spec, {**dict(spec.fixed), **dict(values or {})})


def calibrate(H: HybridAutomaton, spec: CalibrationSpec, *, fit: Sequence[str] | None = None,
              max_nfev: int = 400, progress: Callable[[int, float], None] | None = None
              ) -> CalibrationResult:
    """Fit ``spec.fit`` parameters (or the subset ``fit``) to the targets.

    ``progress(evaluations, cost)`` is called after every evaluation of the residuals (the
    finite-difference Jacobian's included), for a long fit's progress display.

    Parameters left out of the fit keep their start value from the file if it gives one,
    else the model's default. Raises ``ModelError`` for unknown parameter names.
    """
    check_spec(H, spec)
    names = list(spec.fit) if not fit else list(fit)
    for name in names:
        if name not in spec.fit:
            raise ModelError(f"parameter {name!r} has no [fit.{name}] bounds in the targets "
                             f"file (fittable: {', '.join(spec.fit) or 'none'})")
        H.parameter(name)  # raises with the known names
    base = {name: value for name, value in spec.start.items() if name not in names}
    base.update(spec.fixed)
    for name in base:
        H.parameter(name)
    low = np.array([spec.fit[n][0] for n in names])
    high = np.array([spec.fit[n][1] for n in names])
    span = high - low

    def values_of(z: np.ndarray) -> dict[str, float]:
        return {**base, **{n: float(low[i] + span[i] * z[i]) for i, n in enumerate(names)}}

    def all_rows(values: Mapping[str, float]) -> list[dict]:
        return _all_rows(H, spec, values)

    count = [0]

    def residuals(z: np.ndarray) -> np.ndarray:
        out = np.array([row["weight"] * (MISSING_PENALTY if row["residual"] is None
                                         else row["residual"]) for row in all_rows(values_of(z))])
        count[0] += 1
        if progress is not None:
            progress(count[0], 0.5 * float(out @ out))
        return out

    z0 = np.array([(spec.start[n] - low[i]) / span[i] for i, n in enumerate(names)])
    if names:
        sol = least_squares(residuals, z0, bounds=(0.0, 1.0), method="trf", diff_step=1e-3,
                            x_scale=1.0, max_nfev=max_nfev)
        z, cost, ok, msg, nfev = sol.x, float(sol.cost), bool(sol.success), sol.message, sol.nfev
    else:
        z, ok, msg, nfev = z0, True, "nothing to fit", 0
        cost = 0.5 * float(np.sum(residuals(z0) ** 2))
    values = values_of(z)
    rows = all_rows(values)
    fitted = {n: _round(values[n]) for n in names}
    return CalibrationResult(fitted, tuple(rows), cost, ok, str(msg), int(nfev))


def _round(x: float, digits: int = 6) -> float:
    """Round to ``digits`` significant digits (the precision the model file ships)."""
    if x == 0 or not math.isfinite(x):
        return x
    return float(f"{x:.{digits}g}")
