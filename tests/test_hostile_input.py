"""Hostile and careless input on the real command line (the hardening issue, #14).

Every case runs ``hybrid`` in a child process under an address-space limit of 3 GB and a
60 s limit, as a user's shell would. Input the toolkit cannot use must end with exit
status 2 and one line on stderr, no traceback, and every file of the user's byte-identical
afterwards; input it can use must work. The files are written here, by the test.
"""
from __future__ import annotations

import concurrent.futures
import hashlib
import json
import os
import resource
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
MEMORY = 3 << 30
SECONDS = 60


def _model(name="ball", *, flow_h="v", flow_v="-g", guard="h <= 0 and v < 0",
           variables=("h", "v"), auxiliaries=(), state=None, description="a ball",
           units=("m", "m/s"), analyses=None):
    h, v = variables
    data = {
        "format": "hybrid-automaton", "name": name, "description": description,
        "variables": [{"name": h, "unit": units[0]}, {"name": v, "unit": units[1]}],
        "parameters": [{"name": "g", "value": 9.81}, {"name": "e", "value": 0.8}],
        "auxiliaries": list(auxiliaries),
        "modes": [{"id": "fall", "flow": {h: flow_h, v: flow_v}, "invariant": f"{h} >= 0"}],
        "edges": [{"id": "bounce", "source": "fall", "target": "fall", "guard": guard,
                   "reset": {v: f"-e*{v}"}}],
        "initial": {"mode": "fall", "state": state or {h: "10", v: "0"}}}
    if analyses is not None:
        data["analyses"] = analyses
    return data


def _chain(n, step):
    return [{"name": "a0", "expr": "h"}] + [{"name": f"a{i}", "expr": step.format(p=i - 1)}
                                            for i in range(1, n + 1)]


def _big(n):
    data = _model("big")
    data["modes"] = [{"id": f"m{i}", "flow": {"h": "v", "v": "-g"}, "invariant": "h >= 0"}
                     for i in range(n)]
    data["edges"] = [{"id": f"e{i}", "source": f"m{i}", "target": f"m{(i + 1) % n}",
                      "guard": "h <= 0 and v < 0", "reset": {"v": "-e*v"}} for i in range(n)]
    data["initial"]["mode"] = "m0"
    return data


TARGETS = ('[fit.h0]\nlow = 1.0\nhigh = 20.0\nstart = 2.0\n\n'
           '[[target]]\nname = "first bounce"\nedges = ["bounce"]\nquantity = "t"\n'
           'value = 1.0\nscale = 0.001\n')

FILES = {
    "abs_flow.json": _model(flow_h="Abs(v)"),
    "min_flow.json": _model(flow_v="Min(v, 0) - g"),
    "max_flow.json": _model(flow_h="Max(v, -1) + 0*h"),
    "var_abs.json": _model(variables=("abs", "v"), guard="abs <= 0 and v < 0"),
    "var_min.json": _model(variables=("min", "v"), guard="min <= 0 and v < 0"),
    "var_max.json": _model(variables=("h", "max"), flow_h="max", flow_v="-g",
                           guard="h <= 0 and max < 0"),
    "cbrt.json": _model(flow_v="(-g)**(1/3)"),
    "nest_flow.json": _model(flow_h="(((h+1)**64)**64)**64"),
    "nest_guard.json": _model(guard="(((h+1)**64)**64)**64 <= 0"),
    "nest10.json": _model(flow_h="(" * 10 + "h+1" + ")**64" * 10),
    "nest_const.json": _model(flow_v="((((1+sqrt(2))**64)**64)**64)**64"),
    "aux_trig.json": _model(flow_v="-g + 1e-9*a20",
                            auxiliaries=_chain(20, "sin(a{p}) + cos(a{p})")),
    "aux_square.json": _model(flow_v="-g + 1e-9*a60", auxiliaries=_chain(60, "a{p}*a{p}")),
    "exp1000.json": _model(state={"h": "exp(1000)", "v": "0"}),
    "nul_analysis.json": _model(analyses=[{"name": "a\u0000b", "title": "t",
                                           "grid": {"e": "0.5:0.6:2"}, "metrics": [],
                                           "x": "e"}]),
    "slash_analysis.json": _model(analyses=[{"name": "../../etc/x", "title": "t",
                                             "grid": {"e": "0.5:0.6:2"}, "metrics": [],
                                             "x": "e"}]),
    "big10000.json": _big(10_000),
    "with:colon.json": _model("colon"),
    "tank.json": {"format": "hybrid-automaton", "name": "tank",
                  "variables": [{"name": "h"}, {"name": "q"}],
                  "parameters": [{"name": "k", "value": 1.0}],
                  "modes": [{"id": "drain", "flow": {"h": "-k*sqrt(h)", "q": "0"}}],
                  "initial": {"mode": "drain", "state": {"h": "1", "q": "0"}}},
    "ball.json": _model(),
    "xss.json": _model(description="<script>alert(1)</script> <img src=x onerror=alert(2)>",
                       units=("<b>m</b>", "m/s")),
}
TEXTS = {
    "binary.toml": b"\x00\x01\x02\xff\xfe",
    "calibration5.toml": b"calibration = 5\n",
    "fixed5.toml": b"fixed = 5\n",
    "fixed_abc.toml": ('fixed = {g = "abc"}\n' + TARGETS).encode(),
    "t_end_abc.toml": ('[calibration]\nt_end = "abc"\n' + TARGETS).encode(),
    "scale0.toml": TARGETS.replace("scale = 0.001", "scale = 0").encode(),
    "scale_nan.toml": TARGETS.replace("scale = 0.001", "scale = nan").encode(),
    "value_inf.toml": TARGETS.replace("value = 1.0", "value = inf").encode(),
    "low_inf.toml": TARGETS.replace("low = 1.0", "low = -inf").encode(),
    "occurrence-3.toml": (TARGETS + "occurrence = -3\n").encode(),
    "occurrence0.toml": (TARGETS + "occurrence = 0\n").encode(),
    "edges_string.toml": TARGETS.replace('edges = ["bounce"]', 'edges = "bounce"').encode(),
    "bom.toml": b"\xef\xbb\xbf" + TARGETS.encode(),
    "bom.json": b"\xef\xbb\xbf" + json.dumps(_model("bom")).encode(),
    "notes.txt": b"my notes, not a sweep\nsecond line\n",
    "oneline.txt": b"one line without newline",
}


@dataclass
class Case:
    item: str
    argv: list[str]
    status: int = 2
    stderr: str = ""                 # a fragment of the one error line (status 2)
    stdout: str = ""                 # a fragment of the output (other statuses)
    keep: tuple[str, ...] = ()       # user files that must be byte-identical afterwards
    setup: list[str] = field(default_factory=list)   # a command to run first (status 0)


CASES = [
    Case("01 Abs in a flow simulates", ["simulate", "abs_flow.json", "--t-end", "3"], 0,
         stdout="t_end at t = 3"),
    Case("01 Abs in a flow, numeric engine", ["simulate", "abs_flow.json", "--t-end", "3",
                                              "--engine", "numeric"], 0, stdout="t_end"),
    Case("01 Min in a flow simulates", ["simulate", "min_flow.json", "--t-end", "3"], 0,
         stdout="bounce"),
    Case("01 Max in a flow simulates", ["simulate", "max_flow.json", "--t-end", "3"], 0,
         stdout="fall"),
    Case("01 Abs in a flow is checked", ["check", "abs_flow.json"], 0, stdout="dead-edge"),
    Case("02 a variable named abs", ["simulate", "var_abs.json", "--t-end", "3"], 0,
         stdout="bounce"),
    Case("02 a variable named min", ["simulate", "var_min.json", "--t-end", "3"], 0,
         stdout="bounce"),
    Case("02 a variable named max, numeric", ["simulate", "var_max.json", "--t-end", "3",
                                              "--engine", "numeric"], 0, stdout="bounce"),
    Case("03 (-g)**(1/3) is a run error", ["simulate", "cbrt.json"], 1,
         stdout="mode 'fall' at t=0: the model's functions give no real value"),
    Case("04 nested powers in a flow: check", ["check", "nest_flow.json"],
         stderr="total degree 4096 above 64"),
    Case("04 nested powers in a flow: simulate", ["simulate", "nest_flow.json"],
         stderr="mode 'fall'.flow.h: expression too large"),
    Case("04 nested powers in a guard", ["check", "nest_guard.json"],
         stderr="edge 'bounce'.guard: expression too large"),
    Case("04 nested powers: show", ["show", "nest_flow.json"], stderr="expression too large"),
    Case("04 ten levels of powers", ["simulate", "nest10.json"], stderr="too large"),
    Case("04 a nested constant", ["simulate", "nest_const.json"], stderr="too large"),
    Case("05 twenty trigonometric auxiliaries", ["simulate", "aux_trig.json"],
         stderr="auxiliary 'a15': its expansion is too large"),
    Case("05 sixty squaring auxiliaries", ["simulate", "aux_square.json"],
         stderr="auxiliary 'a7': its expansion is too large: total degree 128"),
    Case("06 a JSON link to /dev/zero", ["show", "zero.json"],
         stderr="zero.json: not a regular file (a character device)"),
    Case("06 an XML link to /dev/zero", ["show", "zero.xml"], stderr="not a regular file"),
    Case("06 a targets link to /dev/zero", ["calibrate", "bouncing_ball", "--targets",
                                            "zero.toml"], stderr="not a regular file"),
    Case("06 a FIFO", ["show", "fifo.json"], stderr="not a regular file (a FIFO)"),
    Case("07 a grid of 1e9 points", ["sweep", "bouncing_ball", "--grid", "e=0:1:1000000000"],
         stderr="COUNT above the maximum of 100,000 grid points"),
    Case("07 a grid of 1e10 points", ["sweep", "bouncing_ball", "--grid", "e=0:1:100000",
                                      "--grid", "g=1:10:100000"],
         stderr="the grid has 10,000,000,000 points"),
    Case("07 a count of 5000 digits", ["sweep", "bouncing_ball", "--grid", "e=0:1:" + "9" * 5000],
         stderr="COUNT above the maximum"),
    Case("08 exp(exp(exp(10)))", ["simulate", "bouncing_ball", "--set", "g=exp(exp(exp(10)))"],
         stderr="exp(exp(10)) overflows a double"),
    Case("08 exp four times", ["simulate", "bouncing_ball", "--set",
                               "g=exp(exp(exp(exp(10))))"], stderr="overflows a double"),
    Case("08 an initial exp(1000)", ["simulate", "exp1000.json"],
         stderr="initial.state.h: no finite real value: exp(1000) overflows a double"),
    Case("08 a SpaceEx --init exp(1000)", ["simulate", "ball.xml", "--init",
                                           "loc(bouncing_ball)==fall & h == exp(1000) & "
                                           "v == 0"],
         stderr="overflows a double"),
]
for name, fragment in [("binary.toml", "not UTF-8 text"),
                       ("calibration5.toml", "calibration: expected a table, got the number 5"),
                       ("fixed5.toml", "fixed: expected a table"),
                       ("fixed_abc.toml", "fixed.g: expected a number, got the string 'abc'"),
                       ("t_end_abc.toml", "calibration.t_end: expected a number"),
                       ("scale0.toml", "target[0].scale: must be positive, got 0"),
                       ("scale_nan.toml", "target[0].scale: expected a finite number"),
                       ("value_inf.toml", "target[0].value: expected a finite number"),
                       ("low_inf.toml", "fit.h0.low: expected a finite number"),
                       ("occurrence-3.toml", "target[0].occurrence: must be at least 1"),
                       ("occurrence0.toml", "target[0].occurrence: must be at least 1"),
                       ("edges_string.toml", "target[0].edges: expected a non-empty list")]:
    CASES.append(Case(f"09 targets {name}", ["calibrate", "bouncing_ball", "--targets", name],
                      stderr=fragment, keep=(name,)))
CASES += [
    Case("10 a report into the current directory", ["report", "water_tank", "-o", ".",
                                                    "--workers", "1"], 0, stdout="index.html",
         setup=["mkdir", "-p", "here"]),
    Case("10 an analysis name with a NUL byte", ["report", "nul_analysis.json", "-o", "r"],
         stderr="analysis 'a\\x00b': name must be"),
    Case("10 an analysis name with slashes", ["show", "slash_analysis.json"],
         stderr="analysis '../../etc/x': name must be"),
    Case("11 10,000 modes: show", ["show", "big10000.json"], 0, stdout="m9999"),
    Case("11 10,000 modes: simulate", ["simulate", "big10000.json", "--t-end", "5"], 0,
         stdout="e1"),
    Case("11 10,000 modes: check", ["check", "big10000.json"], 0, stdout="ok"),
    Case("12 a report over the user's own index.html", ["report", "water_tank", "-o", "mine"],
         stderr="not empty and not a report directory", keep=("mine/index.html",)),
    Case("13 --resume of a file of notes", ["sweep", "bouncing_ball", "--grid", "e=0.5:0.6:2",
                                            "--out", "notes.txt", "--resume"],
         stderr="notes.txt: line 1 is not JSON", keep=("notes.txt",)),
    Case("13 --resume of one line without newline",
         ["sweep", "bouncing_ball", "--grid", "e=0.5:0.6:2", "--out", "oneline.txt",
          "--resume"], stderr="oneline.txt: holds no complete line", keep=("oneline.txt",)),
    Case("14 --resume with another model", ["sweep", "ball.json", "--grid", "e=0.5:0.6:2",
                                            "--out", "sweep.jsonl", "--resume"],
         stderr="written by another sweep", keep=("sweep.jsonl",)),
    Case("14 --resume with other --set values",
         ["sweep", "bouncing_ball", "--grid", "e=0.5:0.6:2", "--set", "g=1.62", "--out",
          "sweep.jsonl", "--resume"], stderr="parameters.g: 9.81 in the file, 1.62 now",
         keep=("sweep.jsonl",)),
    Case("14 --resume with another engine",
         ["sweep", "bouncing_ball", "--grid", "e=0.5:0.6:2", "--engine", "numeric", "--out",
          "sweep.jsonl", "--resume"], stderr="engine: exact in the file, numeric now",
         keep=("sweep.jsonl",)),
    Case("14 --resume with another horizon",
         ["sweep", "bouncing_ball", "--grid", "e=0.5:0.6:2", "--t-end", "5", "--out",
          "sweep.jsonl", "--resume"], stderr="t_end: 100.0 in the file, 5.0 now",
         keep=("sweep.jsonl",)),
    Case("16 --out over the input model", ["sweep", "ball.json", "--grid", "e=0.5:0.6:2",
                                           "--out", "ball.json", "--force"],
         stderr="ball.json: is an input of this run", keep=("ball.json",)),
    Case("16 --out over an existing file", ["sweep", "bouncing_ball", "--grid", "e=0.5:0.6:2",
                                            "--out", "sweep.jsonl"],
         stderr="sweep.jsonl: exists; use --resume", keep=("sweep.jsonl",)),
    Case("19 a file name with a colon", ["show", "with:colon.json"], 0, stdout="colon"),
    Case("20 a JSON file with a byte-order mark", ["show", "bom.json"], 0, stdout="bom"),
    Case("20 a targets file with a byte-order mark", ["calibrate", "bouncing_ball",
                                                      "--targets", "bom.toml", "--json"], 0,
         stdout='"values"'),
    Case("20 --max-events 0", ["simulate", "bouncing_ball", "--max-events", "0"],
         stderr="max_events must be an integer >= 1, got 0"),
    Case("20 a missing argument", ["simulate"],
         stderr="the following arguments are required: model (see hybrid simulate --help)"),
    Case("22 a tank that drains below zero", ["simulate", "tank.json", "--engine", "numeric",
                                              "--t-end", "5"], 1,
         stdout="the flow of mode 'drain' has no real value"),
]


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def _hybrid(argv, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT), COLUMNS="100")
    return subprocess.run([sys.executable, "-m", "reports.cli", *argv], capture_output=True,
                          text=True, cwd=cwd, env=env, timeout=SECONDS, preexec_fn=_limits,
                          errors="replace")


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Every case run once, two at a time, each in a directory of its own that holds hard
    links to one shared copy of the input files."""
    from hybrid.registry import load_model
    from hybrid.spaceex import to_spaceex_files
    base = tmp_path_factory.mktemp("hostile")
    shared = base / "inputs"
    shared.mkdir()
    for name, data in FILES.items():
        (shared / name).write_text(json.dumps(data), encoding="utf-8")
    for name, data in TEXTS.items():
        (shared / name).write_bytes(data)
    files = to_spaceex_files(load_model("bouncing_ball"))
    (shared / "ball.xml").write_text(files.xml)
    (shared / "ball.cfg").write_text(files.cfg)
    journal = _hybrid(["sweep", "bouncing_ball", "--grid", "e=0.5:0.6:2", "--out",
                       "sweep.jsonl", "--workers", "1"], shared)
    assert journal.returncode == 0, journal.stderr

    def prepare(k: int) -> Path:
        d = base / f"case{k:02d}"
        d.mkdir()
        for path in shared.iterdir():
            os.link(path, d / path.name)
        for name in ("zero.json", "zero.xml", "zero.toml"):
            (d / name).symlink_to("/dev/zero")
        os.mkfifo(d / "fifo.json")
        (d / "mine").mkdir()
        (d / "mine" / "index.html").write_text("<h1>my own page</h1>\n")
        return d

    def run(k_case):
        k, case = k_case
        d = prepare(k)
        if case.setup:
            subprocess.run(case.setup, cwd=d, check=True)
        cwd = d / "here" if case.setup else d
        before = {name: _digest(d / name) for name in case.keep}
        try:
            proc = _hybrid(case.argv, cwd)
        except subprocess.TimeoutExpired:
            proc = None
        after = {name: _digest(d / name) for name in case.keep}
        return case, proc, before, after, cwd

    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        return {case.item: out for case, *out in pool.map(run, enumerate(CASES))}


@pytest.mark.parametrize("item", [c.item for c in CASES])
def test_hostile_input(results, item):
    case = next(c for c in CASES if c.item == item)
    proc, before, after, cwd = results[item]
    assert proc is not None, f"{item}: still running after {SECONDS} s"
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode == case.status, proc.stdout + proc.stderr
    if case.status == 2:
        assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("hybrid "), proc.stderr
        assert case.stderr in proc.stderr, proc.stderr
    else:
        assert case.stdout in proc.stdout, proc.stdout + proc.stderr
    assert before == after, f"{item}: a user file changed"


def test_a_report_into_the_current_directory_keeps_the_directory(results):
    proc, _, _, cwd = results["10 a report into the current directory"]
    assert proc is not None and proc.returncode == 0
    names = sorted(p.name for p in cwd.iterdir())
    assert names == [".hybrid-report", "figures", "index.html", "report.json", "report.md",
                     "sweep.jsonl"], names


def test_report_markdown_and_show_never_pass_markup_or_escapes_through(tmp_path):
    model = tmp_path / "xss.json"
    model.write_text(json.dumps(FILES["xss.json"]))
    report = _hybrid(["report", str(model), "-o", str(tmp_path / "r"), "--workers", "1"],
                     tmp_path)
    assert report.returncode == 0, report.stderr
    markdown = (tmp_path / "r" / "report.md").read_text()
    assert "<script>" not in markdown and "<img" not in markdown and "<b>" not in markdown
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in markdown
    ansi = tmp_path / "ansi.json"
    ansi.write_text(json.dumps(_model("ansi", description="\x1b[2J\x1b[31mred\x1b]0;t\x07\x9b")))
    shown = _hybrid(["show", str(ansi)], tmp_path)
    assert shown.returncode == 0 and "\x1b" not in shown.stdout and "\x9b" not in shown.stdout
    assert "\\x1b[2J\\x1b[31mred\\x1b]0;t\\x07\\x9b" in shown.stdout
