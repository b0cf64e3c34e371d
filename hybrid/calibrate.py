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
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from .automaton import HybridAutomaton
from .errors import ModelError
from .simulation import simulate

__all__ = ["Target", "CalibrationSpec", "CalibrationResult", "load_targets", "calibrate",
           "observe"]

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
class CalibrationSpec:
    """Targets, the parameters to fit with their bounds, start values and run options."""

    targets: tuple[Target, ...]
    fit: Mapping[str, tuple[float, float]]
    start: Mapping[str, float]
    t_end: float = 1.0
    engine: str = "exact"
    fixed: Mapping[str, float] = field(default_factory=dict)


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


def load_targets(path: str | Path) -> CalibrationSpec:
    """Read a targets file (see the module docstring); errors name the file and the key."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ModelError(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{path}: not valid TOML: {exc}") from None
    unknown = set(data) - {"calibration", "fit", "target", "fixed"}
    if unknown:
        raise ModelError(f"{path}: unknown table {sorted(unknown)[0]!r}")
    options = data.get("calibration", {})
    fit, start = {}, {}
    for name, spec in data.get("fit", {}).items():
        try:
            low, high, first = float(spec["low"]), float(spec["high"]), float(spec["start"])
        except (KeyError, TypeError, ValueError):
            raise ModelError(f"{path}: fit.{name} needs numbers low, high and start") from None
        if not low <= first <= high:
            raise ModelError(f"{path}: fit.{name}: start {first} outside [{low}, {high}]")
        fit[name], start[name] = (low, high), first
    targets = []
    for i, t in enumerate(data.get("target", [])):
        where = f"{path}: target[{i}]"
        try:
            targets.append(Target(str(t["name"]), tuple(t["edges"]), int(t.get("occurrence", 1)),
                                  str(t["quantity"]), float(t["value"]), float(t["scale"]),
                                  float(t.get("weight", 1.0))))
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelError(f"{where}: missing or bad key {exc}") from None
    if not targets:
        raise ModelError(f"{path}: no [[target]] entries")
    return CalibrationSpec(tuple(targets), fit, start, float(options.get("t_end", 1.0)),
                           str(options.get("engine", "exact")),
                           {k: float(v) for k, v in data.get("fixed", {}).items()})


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


def calibrate(H: HybridAutomaton, spec: CalibrationSpec, *, fit: Sequence[str] | None = None,
              max_nfev: int = 400) -> CalibrationResult:
    """Fit ``spec.fit`` parameters (or the subset ``fit``) to the targets.

    Parameters left out of the fit keep their start value from the file if it gives one,
    else the model's default. Raises ``ModelError`` for unknown parameter names.
    """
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

    def residuals(z: np.ndarray) -> np.ndarray:
        trace = simulate(H, parameters=values_of(z), t_end=spec.t_end, engine=spec.engine)
        out = []
        for row, t in zip(_rows(trace, spec.targets), spec.targets):
            r = MISSING_PENALTY if row["residual"] is None else row["residual"]
            out.append(t.weight * r)
        return np.array(out)

    z0 = np.array([(spec.start[n] - low[i]) / span[i] for i, n in enumerate(names)])
    if names:
        sol = least_squares(residuals, z0, bounds=(0.0, 1.0), method="trf", diff_step=1e-3,
                            x_scale=1.0, max_nfev=max_nfev)
        z, cost, ok, msg, nfev = sol.x, float(sol.cost), bool(sol.success), sol.message, sol.nfev
    else:
        z, ok, msg, nfev = z0, True, "nothing to fit", 0
        cost = 0.5 * float(np.sum(residuals(z0) ** 2))
    values = values_of(z)
    trace = simulate(H, parameters=values, t_end=spec.t_end, engine=spec.engine)
    rows = _rows(trace, spec.targets)
    fitted = {n: _round(values[n]) for n in names}
    return CalibrationResult(fitted, tuple(rows), cost, ok, str(msg), int(nfev))


def _round(x: float, digits: int = 6) -> float:
    """Round to ``digits`` significant digits (the precision the model file ships)."""
    if x == 0 or not math.isfinite(x):
        return x
    return float(f"{x:.{digits}g}")
