"""The disk cache of generated code: identical runs, verified entries, no foreign code."""
from __future__ import annotations

import json
import multiprocessing
import os
import subprocess
import sys

import pytest

from hybrid import code_cache
from hybrid.code_cache import CodeCache, check_generated, function_from_source
from hybrid.compiled import clear_compiled, compile_automaton
from hybrid.registry import load_model
from hybrid.simulation import simulate


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh cache folder, and no compilation left in this process."""
    monkeypatch.setenv("HYBRID_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("HYBRID_NO_CACHE", raising=False)
    clear_compiled()
    yield tmp_path
    clear_compiled()


def _fresh(name: str):
    """The model compiled anew in this process (the disk cache may serve it)."""
    clear_compiled()
    H = load_model(name)
    return H, compile_automaton(H)


def _run(H) -> str:
    return json.dumps(simulate(H, t_end=5.0).to_json(), sort_keys=True)


@pytest.mark.parametrize("name", ["bouncing_ball", "thermostat", "amt_synchronizer"])
def test_a_run_from_the_cache_is_identical_to_a_compiled_one(cache, name):
    H, C = _fresh(name)
    compiled = _run(H)
    assert C.disk.hits == 0 and any(cache.rglob("mode-*.json"))
    H, C = _fresh(name)
    cached = _run(H)
    assert C.disk.hits > 0 and C.disk.misses == 0
    assert cached == compiled


def _entry(cache, part="mode-0"):
    (path,) = cache.rglob(f"{part}.json")
    return path, json.loads(path.read_text())


def _rewrite(path, entry):
    entry["sha256"] = code_cache.payload_digest(entry["payload"])  # a consistent forgery
    path.write_text(json.dumps(entry))


def test_a_forged_entry_is_not_executed_and_the_mode_is_compiled_again(cache, tmp_path):
    H, _ = _fresh("bouncing_ball")
    expected = _run(H)
    path, entry = _entry(cache)
    marker = tmp_path / "pwned"
    entry["payload"]["sources"]["flow"] = (
        f"def f(x, p):\n    return __import__('pathlib').Path({str(marker)!r}).touch()\n")
    _rewrite(path, entry)
    H, _ = _fresh("bouncing_ball")
    assert _run(H) == expected
    assert not marker.exists()
    # the mode was compiled again and its entry rewritten with generated code
    assert "__import__" not in path.read_text()


@pytest.mark.parametrize("damage", ["checksum", "truncated", "key", "group-writable"])
def test_an_entry_that_cannot_be_verified_is_a_miss(cache, damage):
    H, _ = _fresh("bouncing_ball")
    expected = _run(H)
    path, entry = _entry(cache)
    if damage == "checksum":
        entry["payload"]["degree"] = 99
        path.write_text(json.dumps(entry))
    elif damage == "truncated":
        path.write_text(path.read_text()[:100])
    elif damage == "key":
        entry["key"] = "0" * 64
        _rewrite(path, entry)
    else:
        os.chmod(path, 0o664)
    H, C = _fresh("bouncing_ball")
    assert _run(H) == expected
    assert C.disk.misses >= 1


@pytest.mark.parametrize("source, reason", [
    ("import os\n", "one function definition"),
    ("def f(x):\n    import os\n    return x\n", "Import"),
    ("def f(x):\n    return x.__class__\n", "math.NAME"),
    ("def f(x):\n    return math.__loader__\n", "math.NAME"),
    ("def f(x):\n    return open('/etc/passwd')\n", "'open'"),
    ("def f(x):\n    return lambda: 1\n", "Lambda"),
    ("def f(x):\n    return x[0]\n", "Subscript"),
    ("def f(x):\n    return max(x, key=abs)\n", "plain calls"),
    ("def f(x=__import__('os')):\n    return x\n", "defaults"),
    ("@math.sin\ndef f(x):\n    return x\n", "decorator"),
    ("def f(x):\n    f(x)\n    return x\n", "docstring"),
    ("def f(x):\n    return (x for y in x)\n", "GeneratorExp"),
])
def test_only_the_shapes_of_generated_code_pass(source, reason):
    with pytest.raises(ValueError, match=reason):
        check_generated(source)


def test_generated_code_runs_with_math_and_a_few_builtins_only():
    fn = function_from_source("def f(x, y):\n    x0 = math.cos(y)\n"
                              "    return (min(x, x0), sqrt(abs(y)), (1 if x > y else 0))\n")
    assert fn(0.5, -4.0) == (min(0.5, __import__("math").cos(-4.0)), 2.0, 1)
    assert set(fn.__globals__["__builtins__"]) <= {"abs", "min", "max", "float", "int",
                                                    "pow", "True", "False", "None"}


def _hammer(folder: str, part: str, rounds: int) -> int:
    disk = CodeCache(("same structure",), root=__import__("pathlib").Path(folder))
    payload = {"sources": {"fn": "def f(x):\n    return (x,)\n"}, "n": list(range(2000))}
    complete = 0
    for _ in range(rounds):
        disk.store(part, payload)
        got = disk.load(part)
        assert got is None or got == payload
        complete += got == payload
    return complete


def test_two_processes_writing_one_entry_never_leave_a_partial_file(tmp_path):
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(2) as pool:
        counts = pool.starmap(_hammer, [(str(tmp_path), "mode-0", 60)] * 2)
    assert counts == [60, 60]
    assert not list(tmp_path.rglob("*.tmp"))


def test_no_cache_on_the_command_line_writes_nothing(tmp_path):
    env = {**os.environ, "HYBRID_CACHE_DIR": str(tmp_path / "c")}
    out = subprocess.run([sys.executable, "-m", "reports.cli", "simulate", "bouncing_ball",
                          "--no-cache", "--json"], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert not (tmp_path / "c").exists()
    out = subprocess.run([sys.executable, "-m", "reports.cli", "simulate", "bouncing_ball",
                          "--json"], env=env, capture_output=True, text=True)
    assert out.returncode == 0 and any((tmp_path / "c").rglob("mode-*.json"))


def test_the_key_changes_with_the_structure_not_with_parameter_values(cache):
    H = load_model("bouncing_ball")
    a = compile_automaton(H).disk.key
    b = compile_automaton(H.with_parameters(e=0.5)).disk.key
    assert a == b
    assert CodeCache(("other",)).key != a


def test_a_forged_reset_is_not_executed_either(cache, tmp_path):
    H, _ = _fresh("bouncing_ball")
    expected = _run(H)
    path, entry = _entry(cache, "reset-0")
    marker = tmp_path / "pwned"
    entry["payload"]["sources"]["fn"] = (
        f"def f(x, p):\n    return open({str(marker)!r}, 'w')\n")
    _rewrite(path, entry)
    H, _ = _fresh("bouncing_ball")
    assert _run(H) == expected and not marker.exists()


def _condition_values(H):
    """Every guard's atoms and zero bands at the model's initial state, from a new
    evaluator, and that evaluator's disk cache."""
    from verify.coverage import FloatConditions
    conditions = FloatConditions(H)
    state = list(compile_automaton(H).initial_state([p.value for p in H.parameters]))
    params = [float(p.value) for p in H.parameters]
    values = [list(conditions.compiled(e.guard, e.source)[2](state, params))
              for e in H.edges]
    return values, conditions._disk


def test_the_coverage_conditions_come_back_from_the_cache_equal(cache, tmp_path):
    H = load_model("amt_synchronizer")
    compiled, disk = _condition_values(H)
    assert disk.hits == 0 and disk.misses == len(H.edges)
    cached, disk = _condition_values(H)
    assert disk.hits == len(H.edges) and disk.misses == 0
    assert cached == compiled
    # a forged entry is not executed: the condition is generated again
    (path, *_) = sorted(cache.rglob("conditions-*.json"))
    entry = json.loads(path.read_text())
    marker = tmp_path / "pwned"
    entry["payload"]["sources"]["fn"] = (
        f"def f(x, p):\n    return __import__('pathlib').Path({str(marker)!r}).touch()\n")
    _rewrite(path, entry)
    again, _ = _condition_values(H)
    assert again == compiled and not marker.exists()
    assert "__import__" not in path.read_text()   # generated again and stored
