"""``report.json``: every result of a report, byte-identical across runs with the same input.

The document has the command-line contract's keys for each part (``check``: ``ok``,
``findings``; ``reach``: ``sequences``; ``crosscheck``: ``runs``, ``contradictions``, ...;
``default_run``: ``status``, ``t_end``, ``modes``, ``events``, ``metrics``) plus the
``summary`` the pages show first, the model itself (the JSON model format), the
analyses with the metrics of each run, the sequences' counts among the simulated runs
and the coverage. Keys are sorted, floats are rounded to 12 significant digits (so that
no last-bit noise of a summation order can change the bytes), and nothing that varies
between runs is included: no timings, no dates, no absolute paths.

Example
-------
>>> canonical({"a": (1, float("nan")), "b": 0.1 + 0.2})
{'a': [1, None], 'b': 0.3}
>>> dumps({"b": 1, "a": [0.5]})
'{\\n "a": [\\n  0.5\\n ],\\n "b": 1\\n}\\n'
"""
from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from hybrid.model_json import to_dict
from hybrid.trace import json_value

if TYPE_CHECKING:  # pragma: no cover
    from .data import ReportData

__all__ = ["canonical", "dumps", "line", "document", "summary", "sequence_counts",
           "run_path", "split_sequences", "FORMAT", "VERSION", "DIGITS", "SEQUENCES_FILE"]

FORMAT = "hybrid-report"
VERSION = 1
DIGITS = 12
"""Significant digits of the floats in ``report.json``."""


def canonical(value: Any) -> Any:
    """A JSON-ready copy with floats rounded to :data:`DIGITS` digits and tuples as lists."""
    if value is None or isinstance(value, (str, bool)):
        return value
    if isinstance(value, Mapping):
        return {str(k): canonical(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [canonical(v) for v in value]
    value = json_value(value)  # numpy scalars and arrays to Python
    if isinstance(value, float):
        return float(f"{value:.{DIGITS}g}") if math.isfinite(value) else None
    return canonical(value) if isinstance(value, list) else value


def dumps(document: Mapping[str, Any]) -> str:
    """The canonical text of a document: sorted keys, one-space indent, final newline."""
    return json.dumps(canonical(document), sort_keys=True, indent=1, ensure_ascii=False,
                      allow_nan=False) + "\n"


def line(row: Mapping[str, Any]) -> str:
    """One sweep result as a JSONL line (as the sweep wrote it, newline-terminated)."""
    return json.dumps(row, ensure_ascii=False, allow_nan=False, separators=(",", ":")) + "\n"


def run_path(H, row: Mapping[str, Any]) -> tuple[str, ...] | None:
    """The path of transitions of a run (self-loops left out), ``None`` if not a walk."""
    from verify.paths import split_self_loops, walk_error
    edges = [ev["edge"] for ev in row.get("events") or ()]
    if walk_error(H.graph, row.get("initial_mode") or H.initial_mode, edges) is not None:
        return None
    return split_self_loops(H.graph, edges)[0]


def sequence_counts(data: "ReportData") -> dict[str, dict[str, int]]:
    """For each path of transitions simulated: how many runs of each source took it.

    Keys are the edge ids joined by spaces (``""`` for a run without transitions);
    sources are ``default run`` and the analyses' names.
    """
    out: dict[str, dict[str, int]] = {}
    sources = [("default run", [data.default_run.to_json()])]
    sources += [(item.analysis.name, data.analysis_rows(item)) for item in data.analyses]
    for name, rows in sources:
        for row in rows:
            path = run_path(data.model, row)
            key = "?" if path is None else " ".join(path)
            counts = out.setdefault(key, {})
            counts[name] = counts.get(name, 0) + 1
    return out


def _count(items: Sequence[Mapping[str, Any]], key: str, value: str) -> int:
    return sum(1 for item in items if item.get(key) == value)


def _reach_counts(reach: Mapping[str, Any] | None) -> dict[str, int] | None:
    if reach is None:
        return None
    seqs = reach.get("sequences") or []
    counts = dict(reach.get("counts") or {})
    for status in ("feasible", "infeasible", "unknown"):
        counts.setdefault(status, _count(seqs, "status", status))
    counts.setdefault("graph_paths", len(seqs))
    return counts


def _length(value: Any) -> int:
    if isinstance(value, (list, tuple, dict)):
        return len(value)
    return int(value or 0)


def _cross_counts(cross: Mapping[str, Any] | None) -> dict[str, int] | None:
    if cross is None:
        return None
    return {k: _length(cross.get(k)) for k in ("runs", "contradictions", "engine_disagreements",
                                               "engines_compared", "simulated_sequences",
                                               "confirmed_witnesses", "feasible_not_simulated")}


def _safety_summary(safety) -> dict[str, Any] | None:
    if safety is None:
        return None
    return {"verdict": safety.verdict, "sets": safety.pipe.pieces, "up_to": list(safety.up_to),
            "horizon": safety.horizon, "methods": list(safety.methods)}


def _verdict(checks, reach, cross, trace, failed=(), safety=None) -> tuple[str, list[str]]:
    reasons, level = [], 0
    for part in failed:
        reasons.append(f"the {part} failed with an error (see its section)")
        level = 2
    counts = checks.get("counts") or {}
    if counts.get("error"):
        reasons.append(f"{counts['error']} check error(s)")
        level = 2
    if cross and cross["contradictions"]:
        reasons.append(f"{cross['contradictions']} contradiction(s) between simulation and "
                       "reachability")
        level = 2
    if cross and cross["engine_disagreements"]:
        reasons.append(f"{cross['engine_disagreements']} engine disagreement(s)")
        level = 2
    if trace.status in ("error", "nondeterministic", "blocked"):
        reasons.append(f"the default run ended {trace.status}")
        level = 2
    if counts.get("warning"):
        reasons.append(f"{counts['warning']} check warning(s)")
        level = max(level, 1)
    if reach and reach.get("unknown"):
        reasons.append(f"{reach['unknown']} sequence(s) of unknown feasibility")
        level = max(level, 1)
    if safety and safety["verdict"] == "unsafe":
        reasons.append("the forbidden set is reachable: a run from the initial set enters it "
                       "(replayed by both engines)")
        level = 2
    elif safety and safety["verdict"] == "unknown":
        reasons.append("whether the forbidden set is reachable is unknown")
        level = max(level, 1)
    return ("pass", "warn", "fail")[level], reasons


def summary(data: "ReportData") -> dict[str, Any]:
    """The verdict and the headline numbers of each section."""
    counts = data.checks.get("counts") or {}
    reach, cross = _reach_counts(data.reach), _cross_counts(data.crosscheck)
    safety = _safety_summary(data.safety)
    verdict, reasons = _verdict(data.checks, reach, cross, data.default_run, data.failed,
                                safety)
    tr = data.default_run
    return {
        "verdict": verdict, "reasons": reasons,
        "checks": {"ok": bool(data.checks.get("ok")), **{s: counts.get(s, 0) for s in
                                                         ("error", "warning", "info")},
                   "checks": len(data.checks.get("checks") or ()),
                   "queries": data.checks.get("queries", 0)},
        "reach": reach, "crosscheck": cross, "reachsets": safety,
        "default_run": {"status": tr.status, "message": tr.message, "t_end": tr.t_end,
                        "events": len(tr.events), "metrics": dict(tr.metrics)},
        "analyses": [{"name": it.analysis.name, "title": it.analysis.title,
                      "runs": len(it.indices), "statuses": _statuses(data.analysis_rows(it))}
                     for it in data.analyses],
        "unavailable": dict(data.unavailable), "failed": list(data.failed),
    }


def _statuses(rows: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    out: dict[str, int] = {}
    for r in rows:
        out[r["status"]] = out.get(r["status"], 0) + 1
    return out


def _analysis(data: "ReportData", item) -> dict[str, Any]:
    a = item.analysis
    return {"name": a.name, "title": a.title, "description": a.description,
            "grid": dict(a.grid), "metrics": list(a.metrics), "x": a.x, "group": a.group,
            "case": item.case, "runs": list(item.indices),
            "statuses": _statuses(data.analysis_rows(item))}


SEQUENCES_FILE = "reach-sequences.jsonl"
"""Every enumerated sequence of the reachability part, one JSON line each, beside
``report.json`` (which keeps the decided ones only)."""


def split_sequences(doc: Mapping[str, Any]) -> tuple[dict[str, Any], list[Any]]:
    """``report.json``'s document and the lines of :data:`SEQUENCES_FILE`: the document
    keeps the feasible sequences under ``reach.sequences`` (the infeasible ones are
    summarised by ``reach.refuted_prefixes``, all of them by ``reach.counts``), says how
    many there are in all (``sequences_total``) and where they are (``sequences_file``);
    the file holds every sequence, in the order of the reachability part.

    >>> doc = {"reach": {"sequences": [{"status": "feasible"}, {"status": "unknown"},
    ...                                {"status": "infeasible"}]}}
    >>> slim, rest = split_sequences(doc)
    >>> slim["reach"]["sequences"], slim["reach"]["sequences_total"], len(rest)
    ([{'status': 'feasible'}], 3, 3)
    """
    out = dict(doc)
    reach = doc.get("reach")
    if not reach or "sequences" not in reach:
        return out, []
    every = list(reach["sequences"] or [])
    out["reach"] = {**reach, "sequences": [q for q in every if q.get("status") == "feasible"],
                    "sequences_total": len(every), "sequences_file": SEQUENCES_FILE}
    return out, every


def _safety_document(safety) -> dict[str, Any] | None:
    """``hybrid verify``'s JSON, without its time (the report's files do not depend on
    the machine's speed)."""
    if safety is None:
        return None
    out = safety.to_json()
    out.pop("seconds")
    return out


def document(data: "ReportData") -> dict[str, Any]:
    """The whole ``report.json`` document (before :func:`canonical`)."""
    reach = None if data.reach is None else dict(data.reach)
    return {
        "format": FORMAT, "version": VERSION,
        "summary": summary(data),
        "model": to_dict(data.model),
        "settings": data.options.to_dict(),
        "check": data.checks,
        "reach": reach,
        "simulated_sequences": sequence_counts(data),
        "default_run": data.default_run.to_json(),
        "analyses": [_analysis(data, it) for it in data.analyses],
        "sweep": {"file": "sweep.jsonl", "runs": [
            {"index": r["index"], "point": r["point"], "status": r["status"],
             "t_end": r.get("t_end"), "metrics": r.get("metrics")} for r in data.runs]},
        "crosscheck": data.crosscheck,
        "reachsets": _safety_document(data.safety),
        "coverage": data.coverage,
        "unavailable": dict(data.unavailable),
    }
