"""``index.html``: the report as one self-contained page.

Figures are inline SVG (ids prefixed per figure so that they cannot clash), the style is
inline CSS, there is no script and no network request; the page reads without JavaScript
and prints. Every text that comes from a model or a result is escaped. Expressions are
sympy's one-line Unicode (``ω_slv - ω_gr < -ε_ω``), conjunctions one conjunct per line.

Example
-------
>>> inline_svg('<?xml version="1.0"?><svg width="9pt" height="5pt"><g id="a"/></svg>', "f-")
'<svg width="9pt" style="max-width:100%;height:auto"><g id="f-a"/></svg>'
>>> conjuncts_html(__import__("sympy").Symbol("x") >= 0)
'<code class="x">x ≥ 0</code>'
"""
from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from html import escape
from typing import TYPE_CHECKING, Any

import sympy as sp

from hybrid.printing import pretty


if TYPE_CHECKING:  # pragma: no cover
    from .data import ReportData

__all__ = ["render", "inline_svg", "conjuncts_html", "CSS"]

CSS = """
:root{--fg:#1d2430;--muted:#5b6575;--line:#d8dde6;--pass:#1e7b34;--warn:#9a6700;--fail:#b42318;
--bg-pass:#e8f5ec;--bg-warn:#fff5d6;--bg-fail:#fdecea}
*{box-sizing:border-box}
body{font:15px/1.5 -apple-system,"Segoe UI",Helvetica,Arial,sans-serif;color:var(--fg);
margin:0 auto;max-width:1180px;padding:0 24px 48px;overflow-wrap:break-word}
h1{font-size:26px;margin:28px 0 4px}h2{font-size:21px;margin:36px 0 10px;padding-top:8px;
border-top:2px solid var(--line)}h3{font-size:17px;margin:22px 0 8px}
p.lead{color:var(--muted);margin:0 0 12px}
nav{font-size:14px;margin:10px 0 18px}nav a{margin-right:14px;color:#1a4d8f;text-decoration:none}
code,.mono{font-family:"DejaVu Sans Mono",Menlo,Consolas,monospace;font-size:13px}
pre{white-space:pre-wrap;overflow-wrap:anywhere}
table{border-collapse:collapse;margin:8px 0 14px;font-size:13.5px}table.wide{width:100%}
th,td{border-bottom:1px solid var(--line);padding:4px 8px;text-align:left;vertical-align:top;
overflow-wrap:break-word}td code.x{overflow-wrap:anywhere}.nw{white-space:nowrap}
th{background:#f3f5f9;font-weight:600}
td.num,th.num{text-align:right;font-variant-numeric:tabular-nums}
tr{break-inside:avoid}
.verdict{border-radius:10px;padding:14px 18px;margin:14px 0}
.verdict .word{font-size:22px;font-weight:700;letter-spacing:.04em}
.pass{background:var(--bg-pass);color:var(--pass)}.warn{background:var(--bg-warn);color:var(--warn)}
.fail{background:var(--bg-fail);color:var(--fail)}
.verdict ul{margin:6px 0 0;color:var(--fg)}
.cards{display:grid;grid-template-columns:repeat(auto-fit,minmax(210px,1fr));gap:12px;margin:12px 0}
.card{border:1px solid var(--line);border-radius:8px;padding:10px 14px}
.card h3{margin:0 0 6px;font-size:14px;text-transform:uppercase;letter-spacing:.05em;
color:var(--muted)}
.card .big{font-size:20px;font-weight:650}.card p{margin:2px 0;font-size:13.5px}
.sev{display:inline-block;border-radius:4px;padding:0 6px;font-size:12px;font-weight:650}
.sev.error{background:var(--bg-fail);color:var(--fail)}.sev.warning{background:var(--bg-warn);
color:var(--warn)}.sev.info{background:#eef1f6;color:var(--muted)}
.st-feasible{color:var(--pass)}.st-infeasible{color:var(--muted)}.st-unknown{color:var(--warn)}
figure{margin:12px 0 18px;break-inside:avoid}figure svg{display:block;max-width:100%;height:auto}
figcaption{font-size:13px;color:var(--muted);margin-top:4px}
details{margin:6px 0}summary{cursor:pointer;color:#1a4d8f}
.note{color:var(--muted);font-size:13.5px}
footer{margin-top:40px;color:var(--muted);font-size:12.5px;border-top:1px solid var(--line);
padding-top:8px}
@media print{body{max-width:none;padding:0;font-size:11pt}nav{display:none}
h2{break-after:avoid}figure{break-inside:avoid}a{color:inherit;text-decoration:none}}
"""

_ID = re.compile(r'\bid="([^"]+)"')
_METADATA = re.compile(r"<metadata>.*?</metadata>\s*", re.S)
_REF = re.compile(r'(url\(#|href="#)([^)"]+)')


def esc(value: Any) -> str:
    """Escaped text of a value (``None`` as an empty string)."""
    return "" if value is None else escape(str(value))


def inline_svg(svg: str, prefix: str) -> str:
    """An SVG document ready to inline: no prolog or metadata, ids prefixed, responsive."""
    svg = _METADATA.sub("", svg[svg.index("<svg"):])
    svg = _ID.sub(lambda m: f'id="{prefix}{m.group(1)}"', svg)
    svg = _REF.sub(lambda m: f"{m.group(1)}{prefix}{m.group(2)}", svg)
    head_end = svg.index(">")
    head = re.sub(r'\s+height="[^"]*"', "", svg[:head_end], count=1)
    return head + ' style="max-width:100%;height:auto"' + svg[head_end:]


def conjuncts_html(expr: sp.Basic) -> str:
    """A condition as code, one conjunct per line."""
    parts = expr.args if isinstance(expr, sp.And) else (expr,)
    return "<br>".join(f'<code class="x">{esc(pretty(p))}</code>' for p in parts)


def _num(value: Any, digits: int = 6) -> str:
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return esc(value)


def _table(header: Sequence[str], rows: Iterable[Sequence[str]], *,
           numeric: Sequence[int] = (), nowrap: Sequence[int] = (), wide: bool = False) -> str:
    """A table whose cells are HTML already; ``numeric`` columns right-aligned,
    ``nowrap`` columns kept on one line, ``wide`` tables as wide as the page."""
    def cls(k: int) -> str:
        names = (["num"] if k in numeric else []) + (["nw"] if k in nowrap else [])
        return f' class="{" ".join(names)}"' if names else ""
    head = "".join(f"<th{cls(k)}>{esc(h)}</th>" for k, h in enumerate(header))
    body = "".join("<tr>" + "".join(f"<td{cls(k)}>{c}</td>" for k, c in enumerate(row))
                   + "</tr>" for row in rows)
    attrs = ' class="wide"' if wide else ""
    return f"<table{attrs}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _figure(figures: Mapping[str, tuple[str, str]], name: str) -> str:
    if name not in figures:
        return ""
    caption, svg = figures[name]
    return (f'<figure id="fig-{esc(name)}">{inline_svg(svg, f"{name}-")}'
            f"<figcaption>{esc(caption)}</figcaption></figure>")


# -- summary --------------------------------------------------------------------------------
def _summary(doc: Mapping[str, Any]) -> str:
    s = doc["summary"]
    reasons = "".join(f"<li>{esc(r)}</li>" for r in s["reasons"]) or \
        "<li>no errors, warnings, contradictions or unknowns</li>"
    word = {"pass": "PASS", "warn": "PASS WITH WARNINGS", "fail": "FAIL"}[s["verdict"]]
    c = s["checks"]
    cards = [("Checks", f'{c["error"]} errors', f'{c["warning"]} warnings, {c["info"]} info; '
              f'{c["checks"]} checks, {c["queries"]} solver queries')]
    r = s["reach"]
    cards.append(("Reachability", "not available" if r is None else
                  f'{r["feasible"]} feasible', "" if r is None else
                  f'{r["graph_paths"]} graph paths: {r["infeasible"]} infeasible, '
                  f'{r["unknown"]} unknown'))
    x = s["crosscheck"]
    cards.append(("Cross-check", "not available" if x is None else
                  f'{x["contradictions"]} contradictions', "" if x is None else
                  f'{x["runs"]} runs; {x["engine_disagreements"]} engine disagreements '
                  f'({x["engines_compared"]} runs rerun by the other engine); '
                  f'{x["confirmed_witnesses"]} witnesses confirmed in the simulator, '
                  f'{x["feasible_not_simulated"]} not'))
    if s.get("reachsets"):
        v = s["reachsets"]
        cards.append(("Reachable set", esc(v["verdict"]),
                      f'{v["sets"]} sets; horizon {_num(v["horizon"])}'))
    d = s["default_run"]
    metrics = ", ".join(f"{esc(k)} = {_num(v)}" for k, v in d["metrics"].items())
    cards.append(("Default run", esc(d["status"]),
                  f't_end = {_num(d["t_end"])}, {d["events"]} events' +
                  (f"<br>{metrics}" if metrics else "")))
    runs = sum(a["runs"] for a in s["analyses"])
    cards.append(("Analyses", f'{len(s["analyses"])} declared',
                  "; ".join(f'{esc(a["name"])}: {a["runs"]} runs' for a in s["analyses"])
                  or "the model declares no analyses" + (f" ({runs})" if runs else "")))
    html = [f'<section id="summary"><div class="verdict {s["verdict"]}">'
            f'<div class="word">{word}</div><ul>{reasons}</ul></div><div class="cards">']
    for title, big, small in cards:
        html.append(f'<div class="card"><h3>{esc(title)}</h3><div class="big">{big}</div>'
                    f"<p>{small}</p></div>")
    html.append("</div>")
    for part, reason in s["unavailable"].items():
        html.append(f'<p class="note">{esc(part)}: {esc(reason)}</p>')
    return "".join(html) + "</section>"


# -- the model ------------------------------------------------------------------------------
def _flows(H, mode) -> str:
    lines = [f'<code class="x">d{esc(pretty(v.symbol))}/dt = {esc(pretty(mode.flow[v.symbol]))}'
             "</code>"
             for v in H.variables if mode.flow[v.symbol] != 0]
    zero = [pretty(v.symbol) for v in H.variables if mode.flow[v.symbol] == 0]
    if zero:
        lines.append(f'<span class="note">constant: {esc(", ".join(zero))}</span>')
    return "<br>".join(lines)


def _model(data: "ReportData", figures) -> str:
    H = data.model
    out = ['<section id="model"><h2>The model</h2>']
    if H.description:
        out.append(f'<p class="lead">{esc(H.description)}</p>')
    out.append(f"<p>{len(H.modes)} modes, {len(H.edges)} edges "
               f"({sum(1 for e in H.edges if e.is_self_loop)} self-loops), "
               f"{len(H.variables)} state variables, {len(H.parameters)} parameters; "
               f"initial mode <code>{esc(H.initial_mode)}</code>.</p>")
    out.append(_figure(figures, "mode_graph"))
    out.append("<h3>Variables</h3>" + _table(
        ["name", "unit", "initial value", "description"],
        ([f"<code>{esc(v.name)}</code>", esc(v.unit),
          f"<code>{esc(pretty(H.initial[v.symbol]))}</code>", esc(v.description)]
         for v in H.variables), nowrap=(0,), wide=True))
    if H.parameters:
        out.append("<h3>Parameters</h3>" + _table(
            ["name", "value", "unit", "description", "source"],
            ([f"<code>{esc(p.name)}</code>", _num(p.value, 8), esc(p.unit), esc(p.description),
              esc(p.source)] for p in H.parameters), numeric=(1,), nowrap=(0, 1), wide=True))
    if H.auxiliaries:
        out.append("<h3>Auxiliary expressions</h3>" + _table(
            ["name", "definition", "unit", "description"],
            ([f"<code>{esc(a.name)}</code>", f'<code class="x">{esc(pretty(a.expr))}</code>',
              esc(a.unit), esc(a.description)] for a in H.auxiliaries), nowrap=(0, 2), wide=True))
    out.append("<h3>Modes</h3>" + _table(
        ["id", "label", "flow", "invariant", ""],
        ([f"<code>{esc(m.id)}</code>", esc(m.label), _flows(H, m), conjuncts_html(m.invariant),
          "terminal" if m.terminal else ("initial" if m.id == H.initial_mode else "")]
         for m in H.modes), nowrap=(0, 1), wide=True))
    out.append("<h3>Edges</h3>" + _table(
        ["id", "from → to", "guard", "reset", "priority", "impulse", "description"],
        ([f"<code>{esc(e.id)}</code>", f"{esc(e.source)} → {esc(e.target)}",
          conjuncts_html(e.guard),
          "<br>".join(f'<code class="x">{esc(pretty(x))}′ := {esc(pretty(r))}</code>'
                      for x, r in e.reset.items()) or "—",
          esc(e.priority),
          "" if e.impulse is None else f'<code class="x">{esc(pretty(e.impulse))}</code>',
          esc(e.description)] for e in H.edges), nowrap=(0, 1), wide=True))
    return "".join(out) + "</section>"


# -- findings -------------------------------------------------------------------------------
def _witness(w: Mapping[str, Any] | None) -> str:
    if not w:
        return ""
    names = list(w.get("state_float") or {})
    post = w.get("post_float")
    rows = [[f"<code>{esc(n)}</code>", _num(w["state_float"][n], 9)]
            + ([_num(post.get(n), 9)] if post else []) for n in names]
    floats = _table(["variable", "state"] + (["after"] if post else []), rows, numeric=(1, 2))
    exact = _table(["variable", "exact state"] + (["exact after"] if w.get("post") else []),
                   ([f"<code>{esc(n)}</code>", f'<code class="x">{esc(w["state"][n])}</code>']
                    + ([f'<code class="x">{esc(w["post"].get(n))}</code>'] if w.get("post")
                       else []) for n in names))
    approx = "" if w.get("exact", True) else " (a rational approximation of an algebraic number)"
    return (f"<details><summary>witness{esc(approx)}</summary>{floats}"
            f"<details><summary>exact values</summary>{exact}</details></details>")


_SHOWN = 12
"""Errors and warnings of one check shown before the rest is folded."""


def _finding_rows(findings) -> list[list[str]]:
    return [[f'<span class="sev {esc(f["severity"])}">{esc(f["severity"])}</span>',
             esc(f.get("kind")), f'<code>{esc(f.get("mode"))}</code>' if f.get("mode") else "",
             esc(", ".join(f.get("edges") or ())), esc(f["message"]) + _witness(f["witness"])]
            for f in findings]


def _findings(data: "ReportData") -> str:
    checks = data.checks
    out = ['<section id="findings"><h2>Findings of the checks</h2>',
           f'<p class="lead">{len(checks.get("checks") or ())} checks, '
           f'{checks.get("queries", 0)} solver queries (time-out '
           f'{_num((checks.get("settings") or {}).get("timeout"))} s per query). A time-out is '
           "reported as unknown, never as a pass.</p>"]
    header = ["severity", "kind", "mode", "edges", "message and witness"]
    for name in checks.get("checks") or ():
        found = [f for f in checks["findings"] if f["check"] == name]
        grave = sorted((f for f in found if f["severity"] != "info"),
                       key=lambda f: f["severity"] != "error")  # errors first, else in order
        infos = [f for f in found if f["severity"] == "info"]
        counts = ", ".join(f"{n} {s}{'s' if n != 1 and s != 'info' else ''}"
                           for s in ("error", "warning", "info")
                           if (n := sum(1 for f in found if f["severity"] == s)))
        out.append(f'<h3 id="check-{esc(name)}">{esc(name)}: {esc(counts or "ok")}</h3>')
        if grave:
            out.append(_table(header, _finding_rows(grave[:_SHOWN]), nowrap=(0, 1, 2),
                              wide=True))
        if len(grave) > _SHOWN:
            more = _table(header, _finding_rows(grave[_SHOWN:]), nowrap=(0, 1, 2), wide=True)
            out.append(f"<details><summary>{len(grave) - _SHOWN} more errors and warnings of "
                       f"{esc(name)}</summary>{more}</details>")
        if infos:
            out.append(f"<details><summary>{len(infos)} info finding"
                       f"{'s' if len(infos) != 1 else ''}</summary>"
                       f"{_table(header, _finding_rows(infos), nowrap=(0, 1, 2), wide=True)}"
                       "</details>")
    return "".join(out) + "</section>"


# -- reachability ---------------------------------------------------------------------------
def _seq_key(seq: Mapping[str, Any]) -> str:
    return " ".join(seq.get("edges") or ())


def _reach(data: "ReportData", doc: Mapping[str, Any]) -> str:
    out = ['<section id="reach"><h2>Reachable mode sequences</h2>']
    if data.reach is None:
        return "".join(out) + f'<p class="note">{esc(data.unavailable.get("reach"))}</p></section>'
    counts, reach = doc["summary"]["reach"], data.reach
    free = (reach.get("settings") or {}).get("free") or {}
    widened = "; ".join(f"{esc(k)} ∈ [{_num(lo)}, {_num(hi)}]" for k, (lo, hi) in free.items()
                        if lo < hi)
    if not any(m.terminal for m in data.model.modes):
        out.append(f'<p class="lead">Model <code>{esc(data.model.name)}</code> has no terminal '
                   "mode: no sequence ends, so there are no sequences to enumerate (a run ends "
                   "at its horizon, its event budget or as Zeno)"
                   + ("; its forbidden set is decided under <i>Reachable set</i>"
                      if data.model.specification else "") + ".</p>")
    out.append(f'<p class="lead">{counts["graph_paths"]} graph paths from '
               f'<code>{esc(data.model.initial_mode)}</code> to a terminal mode: '
               f'<b>{counts["feasible"]} feasible</b>, {counts["infeasible"]} infeasible, '
               f'{counts["unknown"]} unknown ({reach.get("queries", 0)} solver queries'
               + (f"; initial set widened to {widened}" if widened else "") + "). "
               "Self-loops are not spelled out in a sequence. Runs: how many simulated runs "
               "of each source followed the sequence.</p>")
    sim = doc["simulated_sequences"]
    sources = ["default run"] + [it.analysis.name for it in data.analyses]
    seqs = reach.get("sequences") or []
    shown = [q for q in seqs if q["status"] == "feasible" or _seq_key(q) in sim]
    if shown:
        out.append("<h3>Feasible and simulated sequences</h3>"
                   + _sequence_table(shown, sim, sources))
    out.append(_refuted(reach, seqs))
    out.append(_unknown(seqs, sim, sources))
    out.append(_unenumerated(seqs, sim, sources))
    out.append(_witness_runs(reach))
    notes = "".join(f"<li>{esc(n)}</li>" for n in reach.get("approximations") or ())
    if notes:
        out.append("<details><summary>What the encoding over-approximates</summary>"
                   f"<ul>{notes}</ul></details>")
    return "".join(out) + "</section>"


def _sequence_table(seqs, sim, sources) -> str:
    def row(seq) -> list[str]:
        got = sim.get(_seq_key(seq), {})
        step = seq.get("step")
        status = esc(seq["status"]) + (f" at step {esc(step)}" if step is not None else "")
        return ([" → ".join(esc(m) for m in seq.get("modes") or ()),
                 f'<code>{esc(_seq_key(seq))}</code>',
                 f'<span class="st-{esc(seq["status"])}">{status}</span>']
                + [str(got.get(s, "")) for s in sources] + [_reach_witness(seq)])
    header = ["modes", "edges", "status", *[f"runs: {s}" for s in sources], "witness or reason"]
    return _table(header, (row(q) for q in seqs), numeric=tuple(range(3, 3 + len(sources))),
                  wide=True)


def _refuted(reach, seqs) -> str:
    prefixes = reach.get("refuted_prefixes") or []
    if not prefixes:
        return ""
    below = {tuple(p): 0 for p in prefixes}
    for q in seqs:
        edges = tuple(q.get("edges") or ())
        for p in below:
            if edges[:len(p)] == p:
                below[p] += 1
    rows = ([f"<code>{esc(' '.join(p))}</code>", str(n)] for p, n in below.items())
    return ("<h3>Refuted prefixes</h3><p>No run from the initial set takes these prefixes "
            "(a proof in exact arithmetic); every graph path that starts with one is "
            "infeasible.</p>" + _table(["prefix", "graph paths below it"], rows, numeric=(1,)))


_EXAMPLES = 50
"""Unknown sequences listed per reason."""


def _unknown(seqs, sim, sources) -> str:
    groups: dict[str, list] = {}
    for q in seqs:
        if q["status"] == "unknown" and _seq_key(q) not in sim:
            groups.setdefault(q.get("reason") or "no reason given", []).append(q)
    if not groups:
        return ""
    out = ["<h3>Sequences of unknown feasibility</h3>"]
    for reason, items in sorted(groups.items(), key=lambda kv: -len(kv[1])):
        shown = items[:_EXAMPLES]
        more = (f" (the first {len(shown)} listed; all in report.json)"
                if len(items) > len(shown) else "")
        out.append(f"<details><summary>{len(items)} sequences: {esc(reason)}{more}</summary>"
                   f"{_sequence_table(shown, sim, sources)}</details>")
    return "".join(out)


def _unenumerated(seqs, sim, sources) -> str:
    known = {_seq_key(q) for q in seqs}
    extra = {k: v for k, v in sim.items() if k not in known}
    if not extra:
        return ""
    rows = ([f"<code>{esc(k)}</code>" if k else "(no transition: self-loops only)"]
            + [str(v.get(s, "")) for s in sources] for k, v in sorted(extra.items()))
    return ("<h3>Simulated paths outside the enumeration</h3><p>Longer than the depth bound, "
            "with more loops, or not ending in a terminal mode (self-loops left out):</p>"
            + _table(["edges", *[f"runs: {s}" for s in sources]], rows,
                     numeric=tuple(range(1, 1 + len(sources)))))


def _witness_runs(reach) -> str:
    runs = reach.get("witness_runs") or []
    if not runs:
        return ""
    rows = ([esc(", ".join(f"{k} = {_num(v)}" for k, v in (r.get("point") or {}).items())
                 or "defaults"),
             f"<code>{esc(' '.join(r.get('reached') or ()))}</code>", esc(r.get("reason"))]
            for r in runs)
    return (f"<details><summary>{len(runs)} witness runs (where the search for witnesses "
            f"started)</summary>{_table(['start', 'path reached', 'note'], rows, wide=True)}"
            "</details>")


def _reach_witness(seq: Mapping[str, Any]) -> str:
    """A sequence's witness: free parameters and dwell times in the summary line, the
    initial state and every jump (pre- and post-state) inside."""
    w = seq.get("witness")
    if not w:
        return esc(seq.get("reason") or "")
    head = ", ".join(f"{esc(k)} = {_num(v)}" for k, v in (w.get("parameters") or {}).items())
    jumps = w.get("jumps") or []
    if jumps:
        head += ("; " if head else "") + f"{len(jumps)} jumps to t = {_num(jumps[-1].get('t'))}"
    return (f"<details><summary>{head or 'witness'}</summary>"
            f'<pre class="mono">{esc(_compact(w))}</pre></details>')


def _compact(value: Any, indent: int = 0) -> str:
    """A readable multi-line rendering of nested JSON data."""
    pad = "  " * indent
    if isinstance(value, Mapping):
        return "\n".join(f"{pad}{k}:" + (("\n" + _compact(v, indent + 1))
                                          if isinstance(v, (Mapping, list)) and v else
                                          f" {_scalar(v)}") for k, v in value.items())
    if isinstance(value, list):
        return "\n".join(f"{pad}- " + (_compact(v, indent + 1).lstrip()
                                       if isinstance(v, (Mapping, list)) else _scalar(v))
                         for v in value)
    return pad + _scalar(value)


def _scalar(v: Any) -> str:
    return f"{v:.9g}" if isinstance(v, float) else str(v)


# -- default run ----------------------------------------------------------------------------
def _reachsets(data: "ReportData", doc, figures) -> str:
    """The specification's verdict (``hybrid verify``), for a model that has one."""
    r = doc.get("reachsets")
    if r is None:
        reason = data.unavailable.get("reachsets")
        return (f'<section id="reachsets"><h2>Reachable set</h2><p class="note">'
                f"{esc(reason)}</p></section>") if reason else ""
    forbidden = " or ".join(f"<code>{esc(f['condition'])}</code>"
                            + (f" in <code>{esc(f['mode'])}</code>" if f["mode"] else "")
                            for f in r["forbidden"])
    limit = (f"up to the {esc(' and '.join(r['up_to']))} limit (horizon "
             f"{_num(r['horizon'])})" if r["up_to"]
             else "for all time (every run ends in a terminal mode)")
    out = ['<section id="reachsets"><h2>Reachable set</h2>',
           f"<p><strong>{esc(r['verdict'].upper())}</strong>: can a run from the initial set "
           f"reach {forbidden}? Flowpipes of {r['boxes']} box(es) of the initial set, "
           f"{r['sets']} sets, {limit}; methods: {esc(', '.join(r['methods']) or 'none')}."
           "</p>"]
    names = list(data.safety.pipe.variables)
    names += [] if "t" in names else ["t"]
    rows = [[f"<code>{esc(mode)}</code>"] + [f"[{_num(lo)}, {_num(hi)}]" for lo, hi in
                                             (info["bounds"].get(v, (None, None))
                                              for v in names)]
            for mode, info in r["modes"].items()]
    out.append("<p>Bounds of the reachable set in each mode:</p>")
    out.append(_table(["mode", *names], rows, nowrap=range(1, len(names) + 1)))
    ce = r["counterexample"]
    if ce:
        start = ", ".join(f"{esc(k)} = {_num(v)}" for k, v in ce["initial"].items())
        out.append(f"<p>Counterexample, from <code>{esc(ce['mode'])}</code> with {start}: it "
                   f"enters the forbidden set at t = {_num(ce['hit']['t'])} in "
                   f"<code>{esc(ce['hit']['mode'])}</code> (both engines).</p>")
        out.append(_table(["t", "edge", "from", "to"],
                          [[_num(e["t"]), f"<code>{esc(e['edge'])}</code>",
                            f"<code>{esc(e['source'])}</code>",
                            f"<code>{esc(e['target'])}</code>"] for e in ce["events"]],
                          numeric=(0,)))
    elif r["verdict"] == "unknown":
        items = [f"<li>meets <code>{esc(m['region']['condition'])}</code> in "
                 f"<code>{esc(m['mode'])}</code> at t in [{_num(m['t'][0])}, "
                 f"{_num(m['t'][1])}]</li>" for m in r["meets"][:5]]
        items += [f"<li>undecided: {esc(u)}</li>" for u in r["undecided"][:5]]
        out.append(f"<ul>{''.join(items)}</ul>")
    out.append(_figure(figures, "reachset"))
    return "".join(out) + "</section>"


def _default_run(data: "ReportData", figures) -> str:
    tr = data.default_run
    out = ['<section id="default-run"><h2>Default run</h2>',
           f'<p class="lead">{esc(tr.engine)} engine, default parameters: '
           f"<b>{esc(tr.status)}</b> at t = {_num(tr.t_end, 9)} ({esc(tr.message)}); "
           f"{len(tr.events)} events; modes {esc(' → '.join(tr.modes))}.</p>"]
    if tr.numeric_modes and tr.engine != "numeric":
        out.append(f'<p class="note">integrated numerically: {esc(", ".join(tr.numeric_modes))}'
                   "</p>")
    if tr.metrics:
        out.append(_table(["metric", "value"], ([f"<code>{esc(k)}</code>", _num(v, 9)]
                                                for k, v in tr.metrics.items()), numeric=(1,)))
    out.append(_figure(figures, "trajectory"))
    out.append("<h3>Events</h3>" + (_table(
        ["#", "t", "edge", "from → to", "impulse"],
        ([str(k), _num(e.t, 10), f"<code>{esc(e.edge)}</code>",
          f"{esc(e.source)} → {esc(e.target)}", _num(e.impulse, 6)]
         for k, e in enumerate(tr.events, 1)), numeric=(0, 1, 4)) if tr.events
        else '<p class="note">no events</p>'))
    return "".join(out) + "</section>"


# -- analyses -------------------------------------------------------------------------------
def _analyses(data: "ReportData", figures) -> str:
    out = ['<section id="analyses"><h2>Declared analyses</h2>']
    if not data.analyses:
        out.append(f'<p class="note">Model <code>{esc(data.model.name)}</code> declares no '
                   "analyses (named parameter sweeps); none were run.</p>")
    for item in data.analyses:
        a = item.analysis
        rows = data.analysis_rows(item)
        statuses = {}
        for r in rows:
            statuses[r["status"]] = statuses.get(r["status"], 0) + 1
        grid = ", ".join(f"<code>{esc(k)} = {esc(v)}</code>" for k, v in a.grid.items())
        out.append(f'<h3 id="analysis-{esc(a.name)}">{esc(a.title)} '
                   f'<span class="note">({esc(a.name)})</span></h3>'
                   f"<p>{esc(a.description)}</p><p>Grid {grid}: {len(rows)} runs ("
                   + ", ".join(f"{n} {esc(s)}" for s, n in statuses.items())
                   + f"); metrics {esc(', '.join(a.metrics))}; the case of each run is "
                   f"<code>{esc(item.case)}</code>.</p>")
        out.append(_figure(figures, f"analysis-{a.name}"))
        out.append(_case_table(rows, item.case))
    return "".join(out) + "</section>"


def _case_table(rows, case: str) -> str:
    from .analysis_figures import case_values
    values = case_values(rows, case)
    def of(r):
        return r.get("status") if case == "status" else (r.get("metrics") or {}).get(case)
    return _table([case, "runs", "share"],
                  ([esc("none" if v is None else v), str(n := sum(1 for r in rows if of(r) == v)),
                    f"{100 * n / max(1, len(rows)):.1f} %"] for v in values), numeric=(1, 2))


# -- cross-check and coverage ------------------------------------------------------------------
def _crosscheck(data: "ReportData", doc, figures) -> str:
    out = ['<section id="crosscheck"><h2>Cross-validation and coverage</h2>']
    x = data.crosscheck
    if x is None:
        out.append(f'<p class="note">{esc(data.unavailable.get("crosscheck"))}</p>')
    else:
        out.append(_cross_lead(x, doc["summary"]["crosscheck"]))
        out.append(_contradictions(x))
        out.append(_replays(x))
        out.append(_simulated_sequences(x))
        out.append(_condition_coverage(x.get("coverage") or {}))
    out.append(_figure(figures, "coverage"))
    out.append(_coverage_table(data))
    return "".join(out) + "</section>"


def _cross_lead(x, c) -> str:
    st = x.get("settings") or {}
    grid = ", ".join(f"<code>{esc(k)}</code> {_num(lo)}…{_num(hi)} ({n} values)"
                     for k, (lo, hi, n) in (st.get("grid") or {}).items())
    engines = st.get("engines") or []
    statuses = ", ".join(f"{n} {esc(k)}" for k, n in (x.get("statuses") or {}).items())
    compare = (f"{esc(engines[1])} engine reran {x.get('engines_compared', 0)} of "
               f"{c['runs']} runs (evenly spread; same status, same edges, event times "
               f"within {_num(st.get('time_tolerance'))} s): <b>{c['engine_disagreements']} "
               "disagreements</b>" if len(engines) > 1 else "one engine only")
    return (f'<p class="lead">{c["runs"]} runs of the {esc(engines[0] if engines else "")} '
            f"engine over {grid or 'the default parameters'} ({statuses}): every jump "
            "checked against its guard and the target invariant, the invariants at "
            f"{esc(st.get('dense'))} points of every dwell, every sequence against "
            f'reachability: <b>{c["contradictions"]} contradictions</b>. The {compare}. '
            f'{c["simulated_sequences"]} distinct sequences simulated; '
            f'{x.get("beyond_bounds", 0)} runs beyond the enumeration bounds.</p>')


def _contradictions(x) -> str:
    out = []
    for key, title in (("contradictions", "Contradictions"),
                       ("engine_disagreements", "Engine disagreements")):
        items = x.get(key) or []
        if not items:
            continue
        rows = ([esc(it.get("kind", "engines")), esc(it.get("run")),
                 esc(", ".join(f"{k} = {_num(v)}" for k, v in (it.get("point") or {}).items())),
                 esc(it.get("edge") or ""), esc(it.get("message") or it.get("reason"))]
                for it in items)
        out.append(f"<h3>{esc(title)}</h3>" + _table(
            ["kind", "run", "parameters", "edge", "what"], rows, nowrap=(0, 1), wide=True))
    return "".join(out)


def _replays(x) -> str:
    confirmed = x.get("confirmed_witnesses") or []
    missed = x.get("feasible_not_simulated") or []
    if not confirmed and not missed:
        return ""
    rows = [[f"<code>{esc(' '.join(w['edges']))}</code>",
             esc(", ".join(f"{k} = {_num(v)}" for k, v in (w.get("parameters") or {}).items())),
             '<span class="st-feasible">confirmed</span>'] for w in confirmed]
    rows += [[f"<code>{esc(' '.join(w['edges']))}</code>",
              esc(", ".join(f"{k} = {_num(v)}" for k, v in (w.get("parameters") or {}).items())),
              f'<span class="st-unknown">not simulated</span>: {esc(w.get("reason"))}']
             for w in missed]
    return (f"<h3>Witnesses replayed in the simulator</h3><p>{len(confirmed)} of "
            f"{len(confirmed) + len(missed)} feasible sequences confirmed: the simulator, "
            "started from the witness, follows the sequence.</p>"
            + _table(["sequence", "witness parameters", "replay"], rows, wide=True))


def _simulated_sequences(x) -> str:
    seqs = x.get("simulated_sequences") or []
    if not seqs:
        return ""
    rows = ([" → ".join(esc(m) for m in q.get("modes") or ()),
             f"<code>{esc(' '.join(q.get('edges') or ()))}</code>", str(q.get("runs", "")),
             f'<span class="st-{esc(q.get("status"))}">{esc(q.get("status"))}</span>',
             esc(", ".join(f"{k} = {_num(v)}" for k, v in (q.get("example") or {}).items()))]
            for q in seqs)
    return ("<h3>Simulated sequences and their verdicts</h3>" + _table(
        ["modes", "edges", "runs", "reachability", "first run"], rows, numeric=(2,), wide=True))


def _condition_coverage(cov) -> str:
    if not cov:
        return ""
    pct = cov.get("percent") or {}
    head = ", ".join(f"{esc(k)} {_num(v, 4)} %" for k, v in pct.items())
    out = [f"<h3>Coverage of the cross-check's runs</h3><p>{head} (a condition is covered "
           "when it was both true and false at some jump of its edge's mode).</p>"]
    why = cov.get("explanations") or {}
    if why:
        rows = ([f"<code>{esc(e)}</code>", esc(v.get("kind")), esc(v.get("message"))]
                for e, v in why.items())
        out.append(f"<details><summary>why {len(why)} edges were never taken</summary>"
                   + _table(["edge", "verdict", "explanation"], rows, nowrap=(0, 1), wide=True)
                   + "</details>")
    conds = cov.get("conditions") or []
    if conds:
        rows = ([f"<code>{esc(c['edge'])}</code>", f'<code class="x">{esc(c["atom"])}</code>',
                 str(c["true"]), str(c["false"]), "yes" if c["covered"] else ""]
                for c in conds)
        out.append(f"<details><summary>{len(conds)} guard conditions</summary>" + _table(
            ["edge", "condition", "true", "false", "covered"], rows, numeric=(2, 3),
            wide=True) + "</details>")
    return "".join(out)


def _coverage_table(data: "ReportData") -> str:
    cov = data.coverage
    sources = cov["sources"]
    never = [e for e, cell in cov["edges"].items() if not any(cell.values())]
    rows = ([f"mode <code>{esc(m)}</code>"] + [str(cell[s]) for s in sources]
            for m, cell in cov["modes"].items())
    erows = ([f"edge <code>{esc(e)}</code>"] + [str(cell[s]) for s in sources]
             for e, cell in cov["edges"].items())
    header = ["", *[f"{s} ({cov['runs'][s]} runs)" for s in sources]]
    num = tuple(range(1, 1 + len(sources)))
    note = (f"<p>{len(never)} of {len(cov['edges'])} edges were taken by no run: "
            f"{esc(', '.join(never))}.</p>" if never else
            f"<p>Every one of the {len(cov['edges'])} edges was taken by some run.</p>")
    return note + (f"<details><summary>runs per mode and edge</summary>"
                   f"{_table(header, list(rows) + list(erows), numeric=num)}</details>")


# -- page -----------------------------------------------------------------------------------
def _footer(data: "ReportData") -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        v = version("hybrid-verify")
    except PackageNotFoundError:
        v = "unknown"
    settings = ", ".join(f"{k} = {esc('default' if v is None else v)}"
                         for k, v in data.options.to_dict().items())
    times = ", ".join(f"{esc(k)} {t:.1f} s" for k, t in data.timings.items())
    return (f"<footer>hybrid-verify {esc(v)} · hybrid report · settings: {settings}"
            + (f" · times: {times}" if times else "") + "</footer>")


def render(data: "ReportData", document: Mapping[str, Any],
           figures: Mapping[str, tuple[str, str]]) -> str:
    """The whole page.

    Parameters
    ----------
    data : ReportData
    document : mapping
        :func:`reports.report_json.document` of ``data``.
    figures : mapping
        :func:`reports.report.report_figures` of ``data``.
    """
    H = data.model
    name = H.name + (f":{H.variant}" if H.variant else "")
    nav = "".join(f'<a href="#{i}">{esc(t)}</a>' for i, t in (
        ("summary", "Summary"), ("model", "Model"), ("findings", "Findings"),
        ("reach", "Sequences"))
        + ((("reachsets", "Reachable set"),) if document.get("reachsets") else ())
        + (("default-run", "Default run"), ("analyses", "Analyses"),
           ("crosscheck", "Cross-check & coverage")))
    body = [f"<header><h1>{esc(name)}: verification report</h1>"
            f'<p class="lead">{esc(H.description)}</p><nav>{nav}</nav></header>',
            _summary(document), _model(data, figures), _findings(data),
            _reach(data, document), _reachsets(data, document, figures),
            _default_run(data, figures), _analyses(data, figures),
            _crosscheck(data, document, figures), _footer(data)]
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{esc(name)}: verification report</title><style>{CSS}</style></head>"
            f"<body>{''.join(body)}</body></html>\n")
