"""``hybrid report``: the files, their content, determinism, atomic writing, the CLI.

Also the mode-graph layout (every edge drawn once, on the box borders, self-loops visible)
and the analysis figures (what is drawn equals what the runs say).
"""
from __future__ import annotations

import json
import math
import re
import shutil
import textwrap

import pytest

from hybrid import load_model
from hybrid.errors import ModelNotFound, OptionError
from reports import report as report_module
from reports.analysis_figures import case_metric, case_values, coverage_counts, plot_analysis
from reports.cli import main
from reports.graph_layout import grouped_edges, layout_modes, mode_graph_svg
from reports.html import inline_svg
from reports.report import MARKER, render_report
from reports.report_json import canonical, dumps
from verify.check import check

TOY = textwrap.dedent('''
    """A bouncing ball with two declared analyses that share five points."""
    from hybrid import ModelBuilder

    def build(variant=None):
        b = ModelBuilder("toy_ball", description="ball <with> & analyses")
        h, v = b.variable("h", "m"), b.variable("v", "m/s")
        g = b.parameter("g", 9.81, "m/s^2", "gravity")
        e = b.parameter("e", 0.8, "1", "restitution")
        h0 = b.parameter("h0", 1.0, "m", "initial height")
        b.mode("fall", flow={h: v, v: -g}, invariant=h >= 0, label="falling <&>")
        b.edge("bounce", "fall", "fall", guard=(h <= 0) & (v <= 0), reset={v: -e * v},
               impulse=-(1 + e) * v)
        b.initial("fall", {h: h0, v: 0})
        b.metric("impacts", lambda tr: sum(1 for ev in tr.events if ev.edge == "bounce"))
        b.metric("speed", lambda tr: max((ev.impulse for ev in tr.events), default=None))
        b.metric("kind", lambda tr: "high" if tr.parameters["h0"] > 1.5 else "low")
        b.analysis("e_sweep", title="Restitution", grid={"e": "0.5:0.9:5"},
                   metrics=("speed", "impacts"), x="e", description="five e at h0 = 1")
        b.analysis("grid", title="Restitution and height", grid={"e": "0.5:0.9:5",
                   "h0": "1:2:2"}, metrics=("speed", "kind"), x="e", group="h0")
        return b.build()
''')


@pytest.fixture
def toy(tmp_path) -> str:
    path = tmp_path / "toy_ball.py"
    path.write_text(TOY)
    return str(path)


def _render(model, out, **kw):
    kw.setdefault("workers", 1)
    kw.setdefault("progress", False)
    kw.setdefault("t_end", 5.0)
    return render_report(model, out, **kw)


# -- the mode graph ---------------------------------------------------------------------
@pytest.mark.parametrize("engine", ["layered", "dot"])
def test_mode_graph_draws_every_edge_once_from_border_to_border(engine):
    if engine == "dot" and shutil.which("dot") is None:
        pytest.skip("Graphviz 'dot' is not installed")
    H = load_model("amt_synchronizer")
    lay = layout_modes(H, engine=engine)
    drawn = [i for e in lay.edges for i in e.ids]
    assert sorted(drawn) == sorted(e.id for e in H.edges)
    assert len(lay.edges) == len(grouped_edges(H))
    loops = {e.source for e in lay.edges if e.is_self_loop}
    assert loops == {e.source for e in H.edges if e.is_self_loop}
    for route in lay.edges:
        a, b = lay.node(route.source), lay.node(route.target)
        for box, (x, y) in ((a, route.points[0]), (b, route.points[-1])):
            on_x = math.isclose(abs(x - box.x), box.width / 2, abs_tol=1.0)
            on_y = math.isclose(abs(y - box.y), box.height / 2, abs_tol=1.0)
            inside = abs(x - box.x) <= box.width / 2 + 1 and abs(y - box.y) <= box.height / 2 + 1
            assert inside and (on_x or on_y), (route.ids, box.id, (x, y))
    assert lay.node("S1").rank == 0
    assert lay.node("S15").rank == max(n.rank for n in lay.nodes)


def test_layered_layout_puts_each_arrow_forward_except_the_returns():
    H = load_model("amt_synchronizer")
    lay = layout_modes(H, engine="layered")
    rank = {n.id: n.rank for n in lay.nodes}
    backward = sorted(i for e in lay.edges if not e.is_self_loop
                      and rank[e.target] < rank[e.source] for i in e.ids)
    # the returns of the paper's Fig. 10: back to S3/S4/S5 and the lifts back to S13; the
    # retreats of D19 to S1 and the slot walls of D21 back to S7/S8
    assert set(backward) <= {"g44", "g45", "g46", "lift_S11", "lift_S12", "g29", "g30", "g31",
                             "g32", "g33", "g35", "g36", "lift_l", "lift_u", "back_S3",
                             "back_S4", "back_S5", "back_S6", "back_S7", "back_S8",
                             "wall_S11", "wall_S12"}
    assert all(rank[e.target] != rank[e.source] for e in H.edges if not e.is_self_loop)


def test_mode_graph_svg_escapes_labels_and_lists_all_ids(tmp_path, toy):
    H = load_model(toy)
    svg = mode_graph_svg(H, engine="layered", edge_classes={"bounce": "unused"})
    assert "falling &lt;&amp;&gt;" in svg and "<&>" not in svg
    assert ">bounce</text>" in svg and 'stroke-dasharray="4 3"' in svg
    with pytest.raises(OptionError, match="unknown graph layout engine"):
        layout_modes(H, engine="neato")


def test_inline_svg_prefixes_every_id_and_reference():
    svg = ('<?xml version="1.0"?><svg height="5pt" width="9pt"><defs><path id="a"/></defs>'
           '<use xlink:href="#a"/><g clip-path="url(#a)"/></svg>')
    out = inline_svg(svg, "p-")
    assert out.startswith("<svg") and 'height="5pt"' not in out
    assert re.findall(r'id="([^"]+)"', out) == ["p-a"]
    assert 'href="#p-a"' in out and "url(#p-a)" in out


# -- analysis figures --------------------------------------------------------------------
def _row(i, x, metrics, status="terminal", point=None):
    return {"index": i, "point": point or {"x": x}, "status": status, "metrics": metrics,
            "modes": ["a"], "events": []}


def test_case_is_the_first_categorical_metric_else_the_status():
    rows = [_row(i, i / 10, {"t": i * 0.5, "case": 1 + i % 3, "src": "ab"[i % 2]})
            for i in range(9)]
    assert case_metric(rows, ["t", "case", "src"]) == "case"
    assert case_metric(rows, ["t", "src"]) == "src"
    assert case_metric(rows, ["t"]) == "status"
    assert case_values(rows + [_row(9, 1.0, {"case": None})], "case") == [1, 2, 3, None]


def test_fig14_colours_each_point_by_its_case():
    rows = [_row(i, i / 10, {"t": i * 0.5 if i != 4 else None, "case": 1 + i % 3})
            for i in range(9)]
    fig = plot_analysis(rows, x="x", metrics=["t", "case"])
    top, strip = fig.axes[:2]
    dots = top.collections[0]
    assert [tuple(p) for p in dots.get_offsets()] == \
        [(i / 10, i * 0.5) for i in range(9) if i != 4]
    colours = [tuple(c) for c in dots.get_facecolors()]
    same = {}
    for i, c in zip([i for i in range(9) if i != 4], colours):
        same.setdefault(1 + i % 3, set()).add(c)
    assert all(len(v) == 1 for v in same.values())
    assert len({next(iter(v)) for v in same.values()}) == 3
    assert "1 of 9 runs have no t" in top.get_title(loc="right")
    assert [tuple(p) for p in strip.collections[0].get_offsets()] == \
        [(i / 10, i % 3) for i in range(9)]


def test_fig15_marks_the_maximum_at_each_value_and_the_case_shares():
    rows = [_row(k, None, {"I": fs * 0.01 + dt, "src": "ring" if dt > 0.5 else "clutch"},
                 point={"Fs": fs, "dt": dt})
            for k, (fs, dt) in enumerate((fs, dt) for fs in (100, 200) for dt in (0.1, 0.6, 0.9))]
    fig = plot_analysis(rows, x="Fs", metrics=["I", "src"], group="dt")
    band, shares = fig.axes[:2]
    (marks,) = [c for c in band.collections if len(c.get_offsets()) == 2]
    assert [tuple(p) for p in marks.get_offsets()] == [(100, 1.9), (200, 2.9)]
    heights = sorted(round(p.get_height(), 9) for p in shares.patches)
    assert heights == [round(1 / 3, 9)] * 2 + [round(2 / 3, 9)] * 2


def test_coverage_counts_runs_not_events():
    H = load_model("water_tank")
    rows = [{"modes": ["fill1", "fill2", "fill1"],
             "events": [{"edge": "to_tank2"}, {"edge": "to_tank1"}, {"edge": "to_tank2"}]},
            {"modes": ["fill1"], "events": []}]
    c = coverage_counts(H, {"a": rows, "b": rows[1:]})
    assert c["runs"] == {"a": 2, "b": 1}
    assert c["modes"] == {"fill1": {"a": 2, "b": 1}, "fill2": {"a": 1, "b": 0}}
    assert c["edges"] == {"to_tank2": {"a": 1, "b": 0}, "to_tank1": {"a": 1, "b": 0}}


# -- report.json --------------------------------------------------------------------------
def test_canonical_rounds_floats_and_dumps_sorts_keys():
    assert canonical({"x": 0.1 + 0.2, "y": [1e-30 * 3, float("inf")], "z": (True, 2)}) == \
        {"x": 0.3, "y": [3e-30, None], "z": [True, 2]}
    assert dumps({"b": 1, "a": {"d": 2, "c": 3}}).splitlines()[1:3] == [' "a": {', '  "c": 3,']


def test_report_json_is_byte_identical_across_runs(tmp_path, toy):
    _render(toy, tmp_path / "one")
    _render(toy, tmp_path / "two")
    one = (tmp_path / "one" / "report.json").read_bytes()
    assert one == (tmp_path / "two" / "report.json").read_bytes()
    assert (tmp_path / "one" / "sweep.jsonl").read_bytes() == \
        (tmp_path / "two" / "sweep.jsonl").read_bytes()
    assert str(tmp_path) not in one.decode()


def test_worker_processes_change_nothing_in_report_json(tmp_path, toy):
    _render(toy, tmp_path / "one", workers=1)
    _render(toy, tmp_path / "two", workers=2)  # checks and sweep in a forked process
    assert (tmp_path / "one" / "report.json").read_bytes() == \
        (tmp_path / "two" / "report.json").read_bytes()


def test_report_holds_every_result_and_the_summary_adds_up(tmp_path, toy):
    result = _render(toy, tmp_path / "r")
    doc = json.loads((tmp_path / "r" / "report.json").read_text())
    H = load_model(toy)
    expected = check(H).to_dict()
    assert doc["check"]["findings"] == json.loads(dumps(expected))["findings"]
    s = doc["summary"]
    assert (s["checks"]["error"], s["checks"]["warning"], s["checks"]["info"]) == \
        tuple(expected["counts"][k] for k in ("error", "warning", "info"))
    assert result.summary == s
    lines = (tmp_path / "r" / "sweep.jsonl").read_text().splitlines()
    assert len(lines) == 10  # 5 + 10 grid points, 5 of them shared
    runs = [json.loads(x) for x in lines]
    assert [r["index"] for r in runs] == list(range(10))
    by_name = {a["name"]: a for a in doc["analyses"]}
    assert len(by_name["e_sweep"]["runs"]) == 5 and len(by_name["grid"]["runs"]) == 10
    assert set(by_name["e_sweep"]["runs"]) < set(by_name["grid"]["runs"])
    for i in by_name["e_sweep"]["runs"]:
        assert runs[i]["point"]["h0"] == 1.0
    assert by_name["grid"]["case"] == "kind" and by_name["e_sweep"]["case"] == "impacts"
    impacts = sum(r["metrics"]["impacts"] > 0 for r in runs)
    assert doc["coverage"]["edges"]["bounce"]["grid"] == impacts
    assert doc["default_run"]["status"] == s["default_run"]["status"]
    assert s["analyses"] == [
        {"name": "e_sweep", "title": "Restitution", "runs": 5,
         "statuses": {st: sum(1 for i in by_name["e_sweep"]["runs"] if runs[i]["status"] == st)
                      for st in {runs[i]["status"] for i in by_name["e_sweep"]["runs"]}}},
        {"name": "grid", "title": "Restitution and height", "runs": 10,
         "statuses": {st: sum(1 for r in runs if r["status"] == st)
                      for st in {r["status"] for r in runs}}}]


def test_index_html_is_self_contained_escaped_and_has_every_section(tmp_path, toy):
    _render(toy, tmp_path / "r")
    page = (tmp_path / "r" / "index.html").read_text()
    for section in ("summary", "model", "findings", "reach", "default-run", "analyses",
                    "crosscheck"):
        assert f'<section id="{section}">' in page
    assert "<script" not in page and "<metadata" not in page and "@import" not in page
    assert re.findall(r'(?:src|href)\s*=\s*"(?!#|data:)[^"]*"', page) == []
    assert "ball &lt;with&gt; &amp; analyses" in page and "<with>" not in page
    for fig in ("mode_graph", "trajectory", "analysis-e_sweep", "analysis-grid", "coverage"):
        assert f'<figure id="fig-{fig}">' in page
    ids = re.findall(r'\bid="([^"]+)"', page)
    assert len(ids) == len(set(ids)), "inline SVG ids must not clash"
    md = (tmp_path / "r" / "report.md").read_text()
    for fig in ("mode_graph", "trajectory", "analysis-e_sweep", "analysis-grid", "coverage"):
        assert f"(figures/{fig}.svg)" in md
        assert (tmp_path / "r" / "figures" / f"{fig}.svg").read_text().startswith(("<svg", "<?xml"))


def test_a_model_without_analyses_says_so(tmp_path):
    _render("bouncing_ball", tmp_path / "b")
    page = (tmp_path / "b" / "index.html").read_text()
    assert "declares no analyses" in page
    assert (tmp_path / "b" / "sweep.jsonl").read_text() == ""
    assert json.loads((tmp_path / "b" / "report.json").read_text())["analyses"] == []


def test_a_model_with_a_specification_gets_its_reachable_set(tmp_path):
    _render("gearbox", tmp_path / "g")
    doc = json.loads((tmp_path / "g" / "report.json").read_text())
    assert doc["summary"]["reachsets"]["verdict"] == "safe"
    sets = doc["reachsets"]
    assert sets["verdict"] == "safe" and "seconds" not in sets
    assert sets["modes"]["meshed"]["bounds"]["I"][1] < 20
    page = (tmp_path / "g" / "index.html").read_text()
    assert 'id="reachsets"' in page and 'id="fig-reachset"' in page
    assert "## Reachable set" in (tmp_path / "g" / "report.md").read_text()
    assert (tmp_path / "g" / "figures" / "reachset.svg").exists()


def test_a_reachable_forbidden_set_fails_the_report(tmp_path):
    _render("gearbox:GRBX01-I16", tmp_path / "u")
    summary = json.loads((tmp_path / "u" / "report.json").read_text())["summary"]
    assert summary["verdict"] == "fail"
    assert any("forbidden set is reachable" in r for r in summary["reasons"])
    assert "Counterexample" in (tmp_path / "u" / "report.md").read_text()


def test_a_model_without_a_specification_has_no_reachable_set_section(tmp_path):
    _render("bouncing_ball", tmp_path / "b")
    doc = json.loads((tmp_path / "b" / "report.json").read_text())
    assert doc["reachsets"] is None and doc["summary"]["reachsets"] is None
    assert 'id="reachsets"' not in (tmp_path / "b" / "index.html").read_text()


# -- atomic writing -----------------------------------------------------------------------
def test_a_failed_run_leaves_nothing_and_keeps_the_earlier_report(tmp_path, monkeypatch):
    out = tmp_path / "r"
    _render("thermostat", out)
    before = (out / "report.json").read_bytes()

    def broken(data, directory):
        (directory / "index.html").write_text("partial")
        raise RuntimeError("disk full")
    monkeypatch.setattr(report_module, "write_files", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        _render("thermostat", out)
    assert (out / "report.json").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_refuses_a_foreign_directory_and_a_missing_parent(tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.tex").write_text("x")
    with pytest.raises(OptionError, match="not a report directory"):
        _render("thermostat", tmp_path / "mine")
    assert [p.name for p in (tmp_path / "mine").iterdir()] == ["thesis.tex"]
    with pytest.raises(OptionError, match="does not exist"):
        _render("thermostat", tmp_path / "no" / "such")
    with pytest.raises(ModelNotFound):
        _render("no_such_model", tmp_path / "x")
    with pytest.raises(OptionError, match="workers"):
        _render("thermostat", tmp_path / "x", workers=0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]


def test_only_an_empty_or_marked_directory_is_replaced(tmp_path):
    """A user's own index.html is never replaced (hardening issue, item 12); a directory
    an earlier report wrote (it holds the marker) is."""
    mine = tmp_path / "mine"
    mine.mkdir()
    for name in ("index.html", "report.md"):
        (mine / name).write_text(f"my own {name}\n")
    (mine / "figures").mkdir()
    (mine / "figures" / "plot.svg").write_text("<svg/>")
    with pytest.raises(OptionError, match="not empty and not a report directory"):
        _render("thermostat", mine)
    assert (mine / "index.html").read_text() == "my own index.html\n"
    assert (mine / "figures" / "plot.svg").read_text() == "<svg/>"
    out = tmp_path / "r"
    _render("thermostat", out)
    assert (out / MARKER).is_file()
    (out / "index.html").write_text("stale")
    _render("thermostat", out)
    assert "stale" not in (out / "index.html").read_text()


def test_a_report_through_a_link_fills_its_target_and_leaves_no_stray_file(tmp_path):
    """``-o`` at a symbolic link (item 18): the report goes where it points."""
    target = tmp_path / "target"
    target.mkdir()
    link = tmp_path / "link"
    link.symlink_to(target)
    _render("thermostat", link)
    _render("thermostat", link)                      # and again, replacing itself
    assert link.is_symlink() and (target / "index.html").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "target"]


# -- the command line ---------------------------------------------------------------------
def test_cli_writes_the_report_and_prints_the_summary(tmp_path, capsys):
    assert main(["report", "water_tank", "-o", str(tmp_path / "w"), "--workers", "1",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["summary"]["default_run"]["status"] == "zeno"
    assert out["files"] == ["figures", "index.html", "report.json", "report.md", "sweep.jsonl"]
    assert (tmp_path / "w" / MARKER).is_file()


@pytest.mark.parametrize("argv, message", [
    (["report", "nope", "-o", "X"], "unknown model 'nope'"),
    (["report", "thermostat", "-o", "X", "--workers", "0"], "--workers must be at least 1"),
    (["report", "thermostat", "-o", "no/such/dir"], "does not exist"),
    (["report", "thermostat", "-o", "X", "--vars", "x,y"], "unknown variable 'y'"),
    (["report", "thermostat", "-o", "X", "--compare", "some"], "--compare must be"),
])
def test_cli_bad_input_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


# -- the synchronizer: the main job ---------------------------------------------------------
@pytest.fixture
def sync_report(synchronizer_report):
    return synchronizer_report


@pytest.mark.slow
def test_synchronizer_report_simulates_each_shared_grid_point_once(sync_report):
    out, _ = sync_report
    doc = json.loads((out / "report.json").read_text())
    runs = [json.loads(x) for x in (out / "sweep.jsonl").read_text().splitlines()]
    assert len(runs) == 2100  # force_sweep's 21 x 100 points; dtheta_sweep's 100 among them
    keys = [(r["point"]["Fs"], r["point"]["dtheta0"]) for r in runs]
    assert len(set(keys)) == 2100
    by_name = {a["name"]: a for a in doc["analyses"]}
    d, f = by_name["dtheta_sweep"]["runs"], by_name["force_sweep"]["runs"]
    assert len(d) == 100 and sorted(f) == list(range(2100)) and set(d) <= set(f)
    assert {runs[i]["point"]["Fs"] for i in d} == {100}
    H = load_model("amt_synchronizer")
    N = H.parameter("N").value
    assert [runs[i]["point"]["dtheta0"] for i in d] == \
        pytest.approx([-math.pi / N + k * 2 * math.pi / N / 99 for k in range(100)])
    assert by_name["dtheta_sweep"]["case"] == "clutch_case"
    assert by_name["force_sweep"]["case"] == "I_max_source"


@pytest.mark.slow
def test_synchronizer_report_shows_every_section_and_the_default_run(sync_report):
    out, result = sync_report
    page = (out / "index.html").read_text()
    for fig in ("mode_graph", "trajectory", "analysis-dtheta_sweep", "analysis-force_sweep",
                "coverage"):
        assert f'<figure id="fig-{fig}">' in page
    H = load_model("amt_synchronizer")
    tr = __import__("hybrid").simulate(H)
    assert result.summary["default_run"]["metrics"] == canonical(tr.metrics)
    assert result.summary["default_run"]["events"] == len(tr.events)
    for e in tr.events:  # the event table lists every event with its impulse
        assert f"<code>{e.edge}</code>" in page


@pytest.mark.slow
def test_synchronizer_sweep_and_crosscheck_agree_on_the_simulated_sequences(sync_report):
    out, result = sync_report
    doc = json.loads((out / "report.json").read_text())
    ours = {k: v["force_sweep"] for k, v in doc["simulated_sequences"].items()
            if "force_sweep" in v}
    theirs = {" ".join(q["edges"]): q["runs"] for q in doc["crosscheck"]["simulated_sequences"]}
    assert ours == theirs and sum(ours.values()) == 2100  # the cross-check has the same runs
    assert doc["crosscheck"]["contradictions"] == []
    feasible = {" ".join(q["edges"]) for q in doc["reach"]["sequences"]
                if q["status"] == "feasible"}
    # the sequences within the enumeration's 12 transitions are proved feasible; the runs
    # that retreat behind the ring once (D19) take 13 and more
    assert {q for q in ours if len(q.split()) <= 12} <= feasible
    assert all("back_S7" in q for q in ours if len(q.split()) > 12)
    every = [json.loads(x) for x in (out / "reach-sequences.jsonl").read_text().splitlines()]
    assert result.summary["reach"]["graph_paths"] == len(every) == \
        doc["reach"]["sequences_total"]
    # report.json keeps the feasible sequences, the file has them all, in the same order
    assert doc["reach"]["sequences"] == [q for q in every if q["status"] == "feasible"]
    assert doc["reach"]["sequences_file"] == "reach-sequences.jsonl"


@pytest.mark.slow
def test_synchronizer_report_json_is_byte_identical_across_runs(sync_report, tmp_path):
    out, _ = sync_report
    render_report("amt_synchronizer", tmp_path / "again", progress=False)
    assert (tmp_path / "again" / "report.json").read_bytes() == \
        (out / "report.json").read_bytes()


LIFT = textwrap.dedent('''
    """A lift that rises to a height a, comes back down and stops: one terminal sequence."""
    from hybrid import ModelBuilder

    def build(variant=None):
        b = ModelBuilder("lift")
        x = b.variable("x", "m")
        a = b.parameter("a", 1.0, "m", "top")
        b.mode("up", flow={x: 1}, invariant=x <= a)
        b.mode("down", flow={x: -2}, invariant=x >= 0)
        b.mode("stop", flow={x: 0}, terminal=True)
        b.edge("turn", "up", "down", guard=x >= a)
        b.edge("land", "down", "stop", guard=x <= 0)
        b.initial("up", {x: 0})
        b.metric("t_stop", lambda tr: tr.t_end)
        b.analysis("tops", title="Tops", grid={"a": "1:2:3"}, metrics=("t_stop",), x="a")
        return b.build()
''')


def test_reach_and_crosscheck_sections_show_the_sequences_and_their_runs(tmp_path):
    path = tmp_path / "lift.py"
    path.write_text(LIFT)
    _render(str(path), tmp_path / "r")
    doc = json.loads((tmp_path / "r" / "report.json").read_text())
    seqs = doc["reach"]["sequences"]
    assert [(s["edges"], s["status"]) for s in seqs] == [(["turn", "land"], "feasible")]
    assert doc["simulated_sequences"] == {"turn land": {"default run": 1, "tops": 3}}
    runs = [json.loads(x) for x in (tmp_path / "r" / "sweep.jsonl").read_text().splitlines()]
    assert [r["metrics"]["t_stop"] for r in runs] == pytest.approx([1.5, 2.25, 3.0])
    x = doc["crosscheck"]
    assert x["runs"] == 3 and x["contradictions"] == [] and x["engine_disagreements"] == []
    assert [w["edges"] for w in x["confirmed_witnesses"]] == [["turn", "land"]]
    s = doc["summary"]
    assert s["reach"]["feasible"] == 1 and s["crosscheck"]["confirmed_witnesses"] == 1
    page = (tmp_path / "r" / "index.html").read_text()
    section = page[page.index('<section id="reach">'):page.index('<section id="default-run">')]
    assert "up → down → stop" in section and "<code>turn land</code>" in section
    row = section[section.index("<code>turn land</code>"):]
    assert re.findall(r'<td class="num">(\d*)</td>', row)[:2] == ["1", "3"]
    assert "1 of 1 feasible sequences confirmed" in page


def test_a_failing_crosscheck_is_the_reports_finding_not_a_crash(tmp_path, monkeypatch):
    import reports.pipeline

    def broken(*args, **kwargs):
        raise ArithmeticError("a polynomial that is not one")
    monkeypatch.setattr(reports.pipeline, "crosscheck", broken)
    result = _render("thermostat", tmp_path / "t")
    assert result.summary["verdict"] == "fail"
    assert result.summary["failed"] == ["crosscheck"]
    assert any("crosscheck failed" in r for r in result.summary["reasons"])
    page = (tmp_path / "t" / "index.html").read_text()
    assert "ArithmeticError: a polynomial that is not one" in page


def test_a_model_without_terminal_modes_says_why_it_has_no_sequences(tmp_path):
    """A SpaceEx model with a forbidden set and no terminal mode: the sequences section
    says there is nothing to enumerate and where the forbidden set is decided; the
    reachable-set section gives verify's one-line reason (its rates are unbounded)."""
    out = tmp_path / "rep"
    assert main(["report", "tests/data/spaceex/flow_true.xml", "-o", str(out)]) == 0
    md = (out / "report.md").read_text()
    assert "has no terminal mode: no sequence ends" in md
    assert "its forbidden set is decided under *Reachable set*" in md
    assert "flowpipes need bounded inputs; bound it with --init" in md
