"""Regenerate the generated sections of the docs from the code.

    python docs/generate.py            # rewrite docs/*.md in place
    python docs/generate.py --check    # exit 1 if a generated section is out of date

A generated section sits between ``<!-- generated: KEY -->`` and ``<!-- end: KEY -->``;
the text around it says which command produced it. This script is a developer tool: it
may use the model packages directly (the library packages never import ``models``).
"""
from __future__ import annotations

import argparse
import re
import sys
from functools import lru_cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hybrid.calibrate import load_targets  # noqa: E402
from hybrid.registry import load_model  # noqa: E402
from reports.markdown import (auxiliaries_table, edges_table, modes_table,  # noqa: E402
                              parameters_table, table)

TARGETS = ROOT / "models" / "amt_synchronizer" / "targets.toml"
MARKER = re.compile(r"(<!-- generated: (?P<key>[\w-]+) -->\n)(?P<body>.*?)(<!-- end: (?P=key) -->)",
                    re.S)


@lru_cache(maxsize=None)
def _model(ref: str):
    return load_model(ref)


CHECK_TIMEOUT = 20.0
"""Seconds per solver query here: the command's 2 s default lets one query of the
synchronizer's Zeno check (the cycle g7 -> g10) time out under load or with z3 4.15, and
these pages must not depend on the machine's load (a finding the longer limit decides is the
same finding the 2 s limit reports when it does not time out)."""


@lru_cache(maxsize=None)
def _check(ref: str) -> dict:
    from verify.check import check
    return check(_model(ref), timeout=CHECK_TIMEOUT).to_dict()


def _witness(f: dict) -> str:
    w = f.get("witness") or {}
    state = w.get("state_float") or {}
    shown = ", ".join(f"{k} = {v:.4g}" for k, v in state.items() if v)
    return shown + (" (others 0)" if shown and len(shown.split(",")) < len(state) else "")


def published_findings() -> str:
    from models.amt_synchronizer.deviations import explaining
    findings = [f for f in _check("amt_synchronizer:as_published")["findings"]
                if f["severity"] != "info"]
    decided = [f for f in findings if "tan(theta_gr)" not in f["message"]]
    undecided = [f for f in findings if "tan(theta_gr)" in f["message"]]
    rows = [(f["check"], f["severity"], f.get("mode") or "", ", ".join(f["edges"]),
             f["message"], _witness(f),
             ", ".join(explaining(f["check"], f.get("mode"), f["edges"], f["message"])))
            for f in decided]
    by_check: dict[str, list[str]] = {}
    for f in undecided:
        by_check.setdefault(f"{f['check']} ({f['severity']})", []).extend(
            f["edges"] or [f.get("mode") or ""])
    for key, edges in sorted(by_check.items()):
        unique = sorted(set(edges), key=lambda e: (len(e), e))
        check, severity = key.split(" (")
        rows.append((check, severity.rstrip(")"), "", ", ".join(unique),
                     f"{sum(1 for f in undecided if f['check'] == check)} findings: "
                     "undecided or unsupported because the guard uses tan(θgr)", "", "D1"))
    return table(["check", "severity", "mode", "edges", "finding", "witness (floats)",
                  "deviation"], rows)


def corrected_findings() -> str:
    findings = _check("amt_synchronizer")["findings"]
    counts: dict[tuple[str, str], int] = {}
    for f in findings:
        counts[(f["check"], f["severity"])] = counts.get((f["check"], f["severity"]), 0) + 1
    return table(["check", "severity", "findings"],
                 ([c, s, n] for (c, s), n in sorted(counts.items())))


def corrected_warnings() -> str:
    findings = [f for f in _check("amt_synchronizer")["findings"] if f["severity"] == "warning"]
    return table(["check", "mode", "edges", "finding"],
                 ([f["check"], f.get("mode") or "", ", ".join(f["edges"]), f["message"]]
                  for f in findings))


def deviations() -> str:
    from models.amt_synchronizer.deviations import DEVIATIONS
    return table(["row", "printed", "model (corrected)", "reason"],
                 ([d.id, d.printed, d.model, d.reason] for d in DEVIATIONS))


def calibration() -> str:
    """The fit's parameters (start, shipped, range) and every residual at the shipped values
    (tests/test_calibrate.py re-runs the fit and compares it with the shipped values)."""
    from hybrid.calibrate import evaluate
    from models.amt_synchronizer.parameters import RANGES
    H = _model("amt_synchronizer")
    spec = load_targets(TARGETS)
    params = table(["parameter", "start", "fitted (shipped)", "range", "unit"],
                   ([f"`{n}`", f"{spec.start[n]:.6g}", f"{H.parameter(n).value:.6g}",
                     f"{RANGES[n][0]:.6g} to {RANGES[n][1]:.6g}", H.parameter(n).unit]
                    for n in spec.fit))
    rows = evaluate(H, spec)
    cost = 0.5 * sum((r["weight"] * (100.0 if r["residual"] is None else r["residual"])) ** 2
                     for r in rows)

    def goal(r: dict) -> str:
        if r["quantity"].startswith("constraint"):
            return r["quantity"].removeprefix("constraint ")
        if " above " in r["quantity"]:
            return "longer than cases " + r["quantity"].split(" above ")[1]
        return f"{r['target']:.6g}"
    residuals = table(["target", "paper", "model", "residual (resolutions)", "weight"],
                      ([r["name"], goal(r),
                        "—" if r["simulated"] is None else f"{r['simulated']:.4g}",
                        "missing" if r["residual"] is None else f"{r['residual']:.1f}",
                        r["weight"]] for r in rows))
    return f"{params}\n\n{residuals}\n\nCost {cost:.1f} at the shipped values."


def impact_algebra() -> str:
    """The printed first clutch impact against the frictionless Poisson impact of Sect. 3.3."""
    spec = load_targets(TARGETS)
    value = {t.name: t.value for t in spec.targets}
    I = value["impulse of the first clutch impact (I_max)"]
    v0, v1 = (value["sleeve speed before the first clutch impact"],
              value["sleeve speed after the first clutch impact"])
    w0, w1 = (value["clutch gear speed before the first clutch impact"],
              value["clutch gear speed after the first clutch impact"])
    H = _model("amt_synchronizer")
    p = H.parameter_values
    zeta = p["zeta"]
    import math
    base = w0 + (w1 - w0) / (1 + zeta)
    slope = (v0 - v1) / (1 + zeta) - v0
    rows = [("m_slv / sin(alpha_gr) = I / (v_before - v_after)", f"{I / (v0 - v1):.4g} kg"),
            ("J_in / (r_gr cos(alpha_gr)) = I / (omega_gr_after - omega_gr_before)",
             f"{I / (w1 - w0):.4g} kg*m"),
            ("sleeve speed the Poisson law then needs: omega_slv = A + B * tan(alpha_gr)/r_gr",
             f"A = {base:.4g} rad/s, B = {slope:.4g} m^2/s")]
    for label, alpha, r in (("model (calibrated)", p["alpha_gr"], p["r_gr"]),
                            ("a 57 degree chamfer at r_gr = 45 mm", 1.0, 0.045)):
        rows.append((f"... for {label}: alpha_gr = {alpha:.3g} rad, r_gr = {r * 1000:.3g} mm",
                     f"omega_slv = {base + slope * math.tan(alpha) / r:.4g} rad/s"))
    rows.append(("tan(alpha_gr)/r_gr that omega_slv = omega_slv0 = "
                 f"{p['omega_slv0']} rad/s would need",
                 f"{(p['omega_slv0'] - base) / slope:.3g} 1/m "
                 f"(alpha_gr = {math.degrees(math.atan((p['omega_slv0'] - base) / slope * p['r_gr'])):.3g}"
                 f" degrees at r_gr = {p['r_gr'] * 1000:.3g} mm)"))
    return table(["relation (printed numbers of Sect. 4.1)", "value"], rows)


def ranges() -> str:
    from models.amt_synchronizer.parameters import PARAMETERS, RANGES, outside_ranges
    outside = set(outside_ranges())
    return table(["name", "value", "plausible range", "unit", "reason"],
                 ([f"`{name}`", f"{value:.6g}" + (" **outside**" if name in outside else ""),
                   f"{RANGES[name][0]:.6g} to {RANGES[name][1]:.6g}", unit, RANGES[name][2]]
                  for name, value, unit, *_ in PARAMETERS))


def case_map_section() -> str:
    """Sect. 4.2's case map at the shipped parameters, and the targets of case_map.toml."""
    from hybrid.case_map import case_map
    from models.amt_synchronizer.metrics import CLUTCH_WAYS
    H = _model("amt_synchronizer")
    spec = load_targets(TARGETS)
    m = case_map(H, spec.sweep.grid, spec.sweep.case, refine=spec.sweep.refine)
    pieces = table(["along dtheta0 (rad)", "clutch_case", "way (Fig. 8)"],
                   ([f"{lo:+.4f} to {hi:+.4f}", c, CLUTCH_WAYS.get(c, "none")]
                    for c, lo, hi in m.intervals))
    cases = table(["clutch_case", "share", "mean t_sum (s)", "mean I_max (N*s)"],
                  ([c, f"{m.share(c):.0%}", f"{m.mean(c, 't_sum'):.4f}",
                    f"{m.mean(c, 'I_max'):.3f}"] for c in sorted(m.cases())))
    return f"{pieces}\n\n{cases}"


def gearbox_verdicts() -> str:
    """``hybrid verify gearbox:GRBX01`` and ``GRBX02`` under the urgent and the may reading:
    verdicts, enclosures, and the range 1,000 simulations from the box reach (the same
    runs as benchmarks/bench_reachsets.py)."""
    import numpy as np
    from hybrid.simulation import simulate
    from verify.reachsets import verify_safety
    rows = []
    for instance in ("GRBX01", "GRBX02"):
        H = _model(f"gearbox:{instance}")
        reached = None
        for semantics in ("urgent", "may"):
            r = verify_safety(H, semantics=semantics)
            meshed = r.pipe.bounds("meshed")
            if reached is None:
                rng = np.random.default_rng(1)
                start = {n: iv for n, iv in r.starts[0].state.items() if iv[1] > iv[0]}
                finals = [simulate(H, initial={n: float(rng.uniform(*iv))
                                               for n, iv in start.items()}, t_end=0.3)
                          for _ in range(1000)]
                reached = {"I": [tr.final["I"] for tr in finals],
                           "t": [tr.t_end for tr in finals]}
            for name, label in (("I", "I [N·s]"), ("t", "meshing time [s]")):
                lo, hi = meshed[name]
                a, b = min(reached[name]), max(reached[name])
                rows.append((instance, semantics, r.verdict, str(r.pipe.pieces), label,
                             f"[{lo:.6f}, {hi:.6f}]", f"[{a:.6f}, {b:.6f}]",
                             f"{100 * (a - lo) / (b - a):.1f} %",
                             f"{100 * (hi - b) / (b - a):.1f} %"))
    return table(["instance", "reading", "verdict", "sets", "quantity",
                  "enclosure (flowpipe)", "1,000 simulations", "out below", "out above"],
                 rows)


GENERATORS = {
    "gearbox-verdicts": gearbox_verdicts,
    "amt-ranges": ranges,
    "amt-case-map": case_map_section,
    "amt-parameters": lambda: parameters_table(_model("amt_synchronizer")),
    "amt-auxiliaries": lambda: auxiliaries_table(_model("amt_synchronizer")),
    "amt-modes": lambda: modes_table(_model("amt_synchronizer")),
    "amt-edges": lambda: edges_table(_model("amt_synchronizer")),
    "amt-deviations": deviations,
    "amt-published-findings": published_findings,
    "amt-corrected-findings": corrected_findings,
    "amt-corrected-warnings": corrected_warnings,
    "amt-calibration": calibration,
    "amt-impact-algebra": impact_algebra,
}


def regenerate(text: str) -> str:
    """The text with every generated section rebuilt."""
    def body(m: re.Match) -> str:
        key = m.group("key")
        if key not in GENERATORS:
            raise SystemExit(f"unknown generated section {key!r}")
        return f"{m.group(1)}{GENERATORS[key]().rstrip()}\n{m.group(4)}"
    return MARKER.sub(body, text)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only report stale sections")
    parser.add_argument("files", nargs="*", type=Path)
    args = parser.parse_args(argv)
    files = [p.resolve() for p in args.files] or sorted((ROOT / "docs").glob("*.md"))
    stale = []
    for path in files:
        text = path.read_text(encoding="utf-8")
        new = regenerate(text)
        if new != text:
            stale.append(path)
            if not args.check:
                path.write_text(new, encoding="utf-8")
    for path in stale:
        print(f"{'stale' if args.check else 'regenerated'}: {path.relative_to(ROOT)}")
    return 1 if (args.check and stale) else 0


if __name__ == "__main__":
    sys.exit(main())
