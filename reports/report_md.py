"""``report.md``: the report in GitHub-flavoured Markdown, figures as SVG files beside it.

The sections follow ``index.html`` (summary, model, findings, sequences, the reachable
set of a model with a specification, default run, analyses, cross-check and coverage);
figures are written to ``figures/NAME.svg`` and referenced relatively, so the report
renders on a code-hosting site. The model tables come from :mod:`reports.markdown`.

Example
-------
>>> print(verdict_line({"verdict": "fail", "reasons": ["2 check error(s)"]}))
**Verdict: FAIL** — 2 check error(s)
"""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .markdown import (auxiliaries_table, code, edges_table, escape, findings_table,
                       modes_table, parameters_table, table)

if TYPE_CHECKING:  # pragma: no cover
    from .data import ReportData

__all__ = ["write", "render", "verdict_line"]


def verdict_line(summary: Mapping[str, Any]) -> str:
    """The first line of the report: the verdict and its reasons."""
    word = {"pass": "PASS", "warn": "PASS WITH WARNINGS", "fail": "FAIL"}[summary["verdict"]]
    reasons = "; ".join(summary["reasons"]) or "no errors, warnings, contradictions or unknowns"
    return f"**Verdict: {word}** — {reasons}"


def _fmt(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, float) else ("" if value is None else str(value))


def _figure(figures, name: str) -> list[str]:
    if name not in figures:
        return []
    caption = escape(figures[name][0])
    return [f"![{caption}](figures/{name}.svg)", "", f"*{caption}*", ""]


def _summary(doc) -> list[str]:
    s = doc["summary"]
    c, r, x, d = s["checks"], s["reach"], s["crosscheck"], s["default_run"]
    rows = [["checks", f'{c["error"]} errors, {c["warning"]} warnings, {c["info"]} info '
             f'({c["checks"]} checks, {c["queries"]} solver queries)']]
    rows.append(["reachability", "not available" if r is None else
                 f'{r["graph_paths"]} graph paths: {r["feasible"]} feasible, '
                 f'{r["infeasible"]} infeasible, {r["unknown"]} unknown'])
    rows.append(["cross-check", "not available" if x is None else
                 f'{x["runs"]} runs: {x["contradictions"]} contradictions; '
                 f'{x["engine_disagreements"]} engine disagreements ({x["engines_compared"]} '
                 f'runs rerun by the other engine); {x["confirmed_witnesses"]} witnesses '
                 f'confirmed in the simulator, {x["feasible_not_simulated"]} not'])
    metrics = ", ".join(f"{k} = {_fmt(v)}" for k, v in d["metrics"].items())
    if s.get("reachsets"):
        v = s["reachsets"]
        rows.append(["reachable set", f'{v["verdict"]} ({v["sets"]} sets)'])
    rows.append(["default run", f'{d["status"]} at t = {_fmt(d["t_end"])}, {d["events"]} '
                 f"events" + (f"; {metrics}" if metrics else "")])
    rows.append(["analyses", "; ".join(f'{a["name"]}: {a["runs"]} runs' for a in s["analyses"])
                 or "the model declares none"])
    out = [verdict_line(s), "", table(["", "result"], rows), ""]
    out += [f"*{part}: {escape(reason)}*" for part, reason in s["unavailable"].items()]
    return out


def _model(data: "ReportData", figures) -> list[str]:
    H = data.model
    out = ["## The model", "", escape(H.description), ""] + _figure(figures, "mode_graph")
    out += ["### Parameters", "", parameters_table(H), ""] if H.parameters else []
    out += ["### Auxiliary expressions", "", auxiliaries_table(H), ""] if H.auxiliaries else []
    return out + ["### Modes", "", modes_table(H), "", "### Edges", "", edges_table(H), ""]


def _witness(f: Mapping[str, Any]) -> str:
    w = f.get("witness") or {}
    return escape(", ".join(f"{k} = {v:.6g}" for k, v in (w.get("state_float") or {}).items()))


def _findings(data: "ReportData") -> list[str]:
    out = ["## Findings of the checks", ""]
    for name in data.checks.get("checks") or ():
        found = [f for f in data.checks["findings"] if f["check"] == name]
        grave = sorted((f for f in found if f["severity"] != "info"),
                       key=lambda f: f["severity"] != "error")
        infos = len(found) - len(grave)
        out += [f"### {name}: " + (f"{len(grave)} errors/warnings, {infos} info" if found
                                   else "ok"), ""]
        if grave:
            out += [findings_table(grave, extra={"witness": _witness}), ""]
        if infos:
            out += [f"{infos} info findings (listed in index.html and report.json).", ""]
    return out


def _reach(data: "ReportData", doc) -> list[str]:
    out = ["## Reachable mode sequences", ""]
    if data.reach is None:
        return out + [f"*{escape(data.unavailable.get('reach'))}*", ""]
    r = doc["summary"]["reach"]
    if not any(m.terminal for m in data.model.modes):
        out += [f"Model `{escape(data.model.name)}` has no terminal mode: no sequence ends, "
                "so there are no sequences to enumerate (a run ends at its horizon, its event "
                "budget or as Zeno)"
                + ("; its forbidden set is decided under *Reachable set*."
                   if data.model.specification else "."), ""]
    out += [f'{r["graph_paths"]} graph paths: {r["feasible"]} feasible, {r["infeasible"]} '
            f'infeasible, {r["unknown"]} unknown.', ""]
    sim = doc["simulated_sequences"]
    sources = ["default run"] + [escape(it.analysis.name) for it in data.analyses]
    seqs = [s for s in data.reach.get("sequences") or []
            if s["status"] == "feasible" or " ".join(s.get("edges") or ()) in sim]
    rows = ([escape(" → ".join(s.get("modes") or ())), escape(" ".join(s.get("edges") or ())),
             s["status"]]
            + [str(sim.get(" ".join(s.get("edges") or ()), {}).get(src, "")) for src in sources]
            for s in seqs)
    return out + ["Feasible or simulated sequences (all of them in report.json):", "",
                  table(["modes", "edges", "status", *[f"runs: {s}" for s in sources]], rows),
                  ""]


def _reachsets(data: "ReportData", doc, figures) -> list[str]:
    """The specification's verdict (``hybrid verify``), for a model that has one."""
    r = doc.get("reachsets")
    if r is None:
        reason = data.unavailable.get("reachsets")
        return ["## Reachable set", "", f"*{escape(reason)}*", ""] if reason else []
    forbidden = " or ".join(
        f"{code(f['condition'])}" + (f" in {code(f['mode'])}" if f["mode"] else "")
        for f in r["forbidden"])
    limit = (f"up to the {' and '.join(r['up_to'])} limit (horizon {_fmt(r['horizon'])})"
             if r["up_to"] else "for all time (every run ends in a terminal mode)")
    out = ["## Reachable set", "",
           f"**{r['verdict'].upper()}**: can a run from the initial set reach {forbidden}? "
           f"Flowpipes of {r['boxes']} box(es) of the initial set, {r['sets']} sets, "
           f"{limit}; methods: {', '.join(r['methods']) or 'none'} (docs/reachsets.md).", ""]
    names = list(data.safety.pipe.variables)
    names += [] if "t" in names else ["t"]
    rows = [[code(mode)] + [f"[{_fmt(lo)}, {_fmt(hi)}]" for lo, hi in
                            (info["bounds"].get(v, (None, None)) for v in names)]
            for mode, info in r["modes"].items()]
    out += ["Bounds of the reachable set in each mode:", "",
            table(["mode", *names], rows), ""]
    ce = r["counterexample"]
    if ce:
        start = ", ".join(f"{k} = {_fmt(v)}" for k, v in ce["initial"].items())
        out += [f"Counterexample, from {code(ce['mode'])} with {start}: it enters the "
                f"forbidden set at t = {_fmt(ce['hit']['t'])} in {code(ce['hit']['mode'])} "
                "(both engines).", ""]
        out += [table(["t", "edge", "from", "to"],
                      [[_fmt(e["t"]), code(e["edge"]), code(e["source"]), code(e["target"])]
                       for e in ce["events"]]), ""]
    elif r["verdict"] == "unknown":
        out += [f"- meets {code(m['region']['condition'])} in {code(m['mode'])} at t in "
                f"[{_fmt(m['t'][0])}, {_fmt(m['t'][1])}]" for m in r["meets"][:5]]
        out += [f"- undecided: {escape(u)}" for u in r["undecided"][:5]] + [""]
    return out + _figure(figures, "reachset")


def _default_run(data: "ReportData", figures) -> list[str]:
    tr = data.default_run
    out = ["## Default run", "", f"{tr.engine} engine: **{tr.status}** at t = {tr.t_end:.9g} "
           f"({escape(tr.message)}); modes {escape(' → '.join(tr.modes))}.", ""]
    if tr.metrics:
        out += [table(["metric", "value"], ([escape(k), escape(_fmt(v))]
                                            for k, v in tr.metrics.items())), ""]
    out += _figure(figures, "trajectory")
    if tr.events:
        out += [table(["#", "t", "edge", "from → to", "impulse"],
                      ([k, f"{e.t:.10g}", code(e.edge), escape(f"{e.source} → {e.target}"),
                        _fmt(e.impulse)] for k, e in enumerate(tr.events, 1))), ""]
    return out


def _analyses(data: "ReportData", figures) -> list[str]:
    out = ["## Declared analyses", ""]
    if not data.analyses:
        return out + [f"Model {code(data.model.name)} declares no analyses; none were run.",
                      ""]
    for item in data.analyses:
        a = item.analysis
        grid = ", ".join(code(f"{k} = {v}") for k, v in a.grid.items())
        out += [f"### {escape(a.title)}", "", escape(a.description), "",
                f"Grid {grid}: {len(item.indices)} runs; the case of each run is "
                f"{code(item.case)}.", ""] + _figure(figures, f"analysis-{a.name}")
    return out


def _params(values: Mapping[str, Any] | None) -> str:
    return escape(", ".join(f"{k} = {_fmt(v)}" for k, v in (values or {}).items()))


def _crosscheck(data: "ReportData", doc, figures) -> list[str]:
    out = ["## Cross-validation and coverage", ""]
    c, x = doc["summary"]["crosscheck"], data.crosscheck
    if x is None:
        out += [f"*{escape(data.unavailable.get('crosscheck'))}*", ""]
    else:
        out += [f'{c["runs"]} runs: **{c["contradictions"]} contradictions**, '
                f'**{c["engine_disagreements"]} engine disagreements** on '
                f'{c["engines_compared"]} runs rerun by the other engine, '
                f'{c["confirmed_witnesses"]} witnesses confirmed in the simulator, '
                f'{c["feasible_not_simulated"]} not.', ""]
        bad = list(x.get("contradictions") or []) + list(x.get("engine_disagreements") or [])
        if bad:
            out += [table(["kind", "run", "parameters", "what"],
                          ([b.get("kind", "engines"), b.get("run"), _params(b.get("point")),
                            escape(b.get("message") or b.get("reason"))] for b in bad)), ""]
        seqs = x.get("simulated_sequences") or []
        if seqs:
            out += [table(["simulated sequence", "runs", "reachability", "first run"],
                          ([escape(" ".join(q["edges"])), q["runs"], q["status"],
                            _params(q.get("example"))] for q in seqs)), ""]
        cov = x.get("coverage") or {}
        pct = ", ".join(f"{k} {v:.4g} %" for k, v in (cov.get("percent") or {}).items())
        if pct:
            out += [f"Coverage of these runs: {pct}.", ""]
        why = cov.get("explanations") or {}
        if why:
            out += [table(["edge never taken", "verdict", "explanation"],
                          ([code(e), escape(v.get("kind")), escape(v.get("message"))]
                           for e, v in why.items())),
                    ""]
    out += _figure(figures, "coverage")
    never = [e for e, cell in data.coverage["edges"].items() if not any(cell.values())]
    if never:
        out += [f"Edges no run of the report took: {', '.join(code(e) for e in never)}.", ""]
    return out


def render(data: "ReportData", document: Mapping[str, Any],
           figures: Mapping[str, tuple[str, str]]) -> str:
    """The Markdown text (figures referenced as ``figures/NAME.svg``)."""
    H = data.model
    name = H.name + (f":{H.variant}" if H.variant else "")
    lines = [f"# {escape(name)}: verification report", ""] + _summary(document) + [""]
    lines += _model(data, figures) + _findings(data) + _reach(data, document)
    lines += _reachsets(data, document, figures)
    lines += _default_run(data, figures) + _analyses(data, figures)
    lines += _crosscheck(data, document, figures)
    lines += ["---", "", "Written by `hybrid report`; every number is in report.json, the raw "
              "sweep results in sweep.jsonl.", ""]
    return "\n".join(lines)


def write(data: "ReportData", document: Mapping[str, Any],
          figures: Mapping[str, tuple[str, str]], directory: Path) -> None:
    """Write ``report.md`` and ``figures/*.svg`` into ``directory``."""
    fig_dir = Path(directory) / "figures"
    fig_dir.mkdir(exist_ok=True)
    for name, (_, svg) in figures.items():
        (fig_dir / f"{name}.svg").write_text(svg, encoding="utf-8")
    (Path(directory) / "report.md").write_text(render(data, document, figures),
                                               encoding="utf-8")
