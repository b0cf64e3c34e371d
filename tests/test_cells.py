"""Validated runs cell by cell with a journal: resuming, refusing another proof's file,
worker processes (verify.validated.cells)."""
import json

import pytest

from hybrid import load_model
from hybrid.errors import OptionError
from verify.validated import validated_runs

FREE = {"w": (0.6, 0.7)}


def _tank(**options):
    return validated_runs(load_model("water_tank"), free=FREE, t_end=4.0, **options)


def _summary(r):
    return (r.complete, sorted(r.fired), r.never_fired,
            sorted((tuple(b.box["w"]), b.runs) for b in r.boxes))


def test_cells_cover_the_initial_set_and_prove_what_the_whole_box_proves(tmp_path):
    whole = _tank()
    cells = _tank(cells=4, journal=tmp_path / "p.jsonl")
    assert cells.complete and cells.never_fired == whole.never_fired == ("to_tank1",)
    assert cells.volume(decided=True) == pytest.approx(1.0)
    header, *lines = (tmp_path / "p.jsonl").read_text().splitlines()
    assert json.loads(header)["journal"] == "proof"
    assert sorted(json.loads(line)["index"] for line in lines) == [0, 1, 2, 3]
    assert cells.settings["cells_total"] == 4 and cells.settings["cells_resumed"] == 0


def test_a_killed_proof_resumes_to_the_same_result(tmp_path):
    path = tmp_path / "p.jsonl"
    full = _tank(cells=4, journal=path)
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:3]) + lines[3][:17])      # killed while writing cell 3
    again = _tank(cells=4, journal=path, resume=True)
    assert again.settings["cells_resumed"] == 2
    assert _summary(again) == _summary(full)
    rows = [json.loads(line) for line in path.read_text().splitlines()[1:]]
    assert sorted(r["index"] for r in rows) == [0, 1, 2, 3]
    nothing = _tank(cells=4, journal=path, resume=True)     # all read back, none run
    assert nothing.settings["cells_resumed"] == 4 and _summary(nothing) == _summary(full)


def test_the_journal_of_another_proof_is_refused(tmp_path):
    path = tmp_path / "p.jsonl"
    _tank(cells=4, journal=path)
    before = path.read_bytes()
    with pytest.raises(OptionError, match="another proof"):
        validated_runs(load_model("water_tank"), free=FREE, t_end=5.0, cells=4,
                       journal=path, resume=True)
    with pytest.raises(OptionError, match="another proof"):
        _tank(cells=2, journal=path, resume=True)
    assert path.read_bytes() == before


def test_worker_processes_give_the_cells_of_one_process(tmp_path):
    one = _tank(cells=4, journal=tmp_path / "a.jsonl")
    two = _tank(cells=4, journal=tmp_path / "b.jsonl", workers=2)
    assert _summary(one) == _summary(two)


@pytest.mark.parametrize("options,message", [
    ({"cells": 0}, "cells must be an integer"),
    ({"resume": True}, "resume needs a journal"),
])
def test_bad_cell_options_are_refused(options, message):
    with pytest.raises(OptionError, match=message):
        _tank(**options)


@pytest.mark.slow
def test_cells_run_on_a_dask_cluster(tmp_path):
    pytest.importorskip("distributed")
    from hybrid.sweeps import dask_executor
    one = _tank(cells=4, journal=tmp_path / "a.jsonl")
    with dask_executor("local", workers=2) as executor:
        dask = _tank(cells=4, journal=tmp_path / "b.jsonl", executor=executor)
    assert _summary(one) == _summary(dask)


def test_crosscheck_cli_writes_and_resumes_the_journal(tmp_path, capsys):
    from reports.cli import main
    path = tmp_path / "p.jsonl"
    argv = ["crosscheck", "water_tank", "--grid", "w=0.6:0.7:2", "--t-end", "4",
            "--workers", "1", "--prove", "--journal", str(path), "--cells", "4", "--json"]
    assert main(argv) == 0
    first = json.loads(capsys.readouterr().out)["validated"]
    assert main(argv + ["--resume"]) == 0
    again = json.loads(capsys.readouterr().out)["validated"]
    assert first["settings"]["cells_resumed"] == 0 and again["settings"]["cells_resumed"] == 4
    assert again["never_fired"] == first["never_fired"] == ["to_tank1"]


def test_cells_left_undecided_run_again_on_resume(tmp_path):
    path = tmp_path / "p.jsonl"
    full = _tank(cells=4, journal=path)
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    rows[2]["boxes"][0][2] = False                      # as if its budget had run out
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    again = _tank(cells=4, journal=path, resume=True)
    assert again.settings["cells_resumed"] == 3 and _summary(again) == _summary(full)
    lines = path.read_text().splitlines()
    assert len(lines) == 6 and json.loads(lines[-1])["index"] == rows[2]["index"]


def test_a_journal_without_a_header_of_the_same_proof_still_resumes(tmp_path):
    path = tmp_path / "p.jsonl"
    full = _tank(cells=4, journal=path)
    path.write_text("".join(path.read_text().splitlines(keepends=True)[1:]))  # older format
    again = _tank(cells=4, journal=path, resume=True)
    assert again.settings["cells_resumed"] == 4 and _summary(again) == _summary(full)


def test_an_existing_journal_is_overwritten_only_with_force(tmp_path):
    path = tmp_path / "p.jsonl"
    path.write_text("my notes\n")
    with pytest.raises(OptionError, match="exists; use --resume"):
        _tank(cells=4, journal=path)
    with pytest.raises(OptionError, match="not a journal of this toolkit"):
        _tank(cells=4, journal=path, resume=True)
    assert path.read_text() == "my notes\n"
    assert _tank(cells=4, journal=path, force=True).complete
    assert json.loads(path.read_text().splitlines()[0])["journal"] == "proof"


def test_crosscheck_refuses_another_proofs_journal_before_any_run(tmp_path, capsys):
    from reports.cli import main
    path = tmp_path / "p.jsonl"
    _tank(cells=4, journal=path)                     # t_end 4: another proof than t_end 5
    before = path.read_bytes()
    argv = ["crosscheck", "water_tank", "--grid", "w=0.6:0.7:2", "--t-end", "5",
            "--workers", "1", "--prove", "--journal", str(path), "--cells", "4", "--resume"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "another proof" in err and len(err.strip().splitlines()) == 1
    assert path.read_bytes() == before


def test_python_m_verify_validated_cells_summarises_a_journal(tmp_path):
    """The summary the docs show (it was lost once in a clean-up: a regression test)."""
    import subprocess
    import sys
    from pathlib import Path
    path = tmp_path / "p.jsonl"
    _tank(cells=4, journal=path)
    root = Path(__file__).resolve().parents[1]
    proc = subprocess.run([sys.executable, "-m", "verify.validated.cells", str(path)], cwd=root,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert (summary["cells"], summary["decided"], summary["undecided"]) == (4, 4, 0)
    assert summary["fired"] == ["to_tank2"] and summary["reasons"] == []
