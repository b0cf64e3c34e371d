"""Bounded reads and atomic writes of the user's files (hybrid.io), journals
(hybrid.journal): the hardening issue's items 6, 13-16 and 18."""
import json
import os
import stat

import pytest

from hybrid.errors import ModelError, OptionError
from hybrid.io import read_bounded, read_text, write_atomic
from hybrid.journal import Journal, read_journal


# -- reading: only regular files, never more than the limit (item 6) ----------------------
def test_a_link_to_dev_zero_is_refused_before_anything_is_read(tmp_path):
    link = tmp_path / "model.json"
    link.symlink_to("/dev/zero")
    with pytest.raises(ModelError, match=r"model.json: not a regular file \(a character "
                                         r"device\)"):
        read_bounded(link, max_bytes=10, what="model file")


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "model.json"
    os.mkfifo(fifo)
    with pytest.raises(ModelError, match=r"not a regular file \(a FIFO\)"):
        read_bounded(fifo, max_bytes=10, what="model file")


def test_the_limit_holds_whatever_size_the_file_has(tmp_path):
    path = tmp_path / "big.txt"
    path.write_bytes(b"x" * 101)
    with pytest.raises(ModelError, match="file larger than 100 bytes"):
        read_bounded(path, max_bytes=100)
    assert read_bounded(path, max_bytes=101) == b"x" * 101


def test_text_drops_a_byte_order_mark_and_refuses_binary(tmp_path):
    path = tmp_path / "t.toml"
    path.write_bytes(b"\xef\xbb\xbfa = 1\n")
    assert read_text(path, max_bytes=100) == "a = 1\n"
    path.write_bytes(b"\x00\x01\xff\xfe")
    with pytest.raises(ModelError, match=r"not UTF-8 text \(byte 3\)"):
        read_text(path, max_bytes=100, what="targets file")


# -- writing: the umask's permissions, links replaced, nothing left behind (item 18) --------
def test_an_atomic_write_gets_the_permissions_of_a_plain_write(tmp_path):
    old = os.umask(0o027)
    try:
        write_atomic(tmp_path / "a.json", "{}\n")
        with open(tmp_path / "plain.json", "w") as fh:
            fh.write("{}\n")
    finally:
        os.umask(old)
    mode = stat.S_IMODE((tmp_path / "a.json").stat().st_mode)
    assert mode == stat.S_IMODE((tmp_path / "plain.json").stat().st_mode) == 0o640


def test_an_atomic_write_over_a_link_replaces_the_link_and_leaves_nothing_else(tmp_path):
    target = tmp_path / "target.json"
    target.write_text("mine\n")
    link = tmp_path / "out.json"
    link.symlink_to(target)
    write_atomic(link, "new\n")
    assert not link.is_symlink() and link.read_text() == "new\n"
    assert target.read_text() == "mine\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json", "target.json"]


# -- journals: header, lock, no clobbering (items 13-16) -----------------------------------
SETTINGS = {"model": "m", "parameters": {"g": 9.81}, "engine": "exact", "t_end": 10.0}


def _journal(path, rows=()):
    with Journal.open(path, kind="sweep", settings=SETTINGS) as j:
        j.start()
        j.append(json.dumps(r) for r in rows)


def test_a_file_that_is_not_a_journal_is_refused_and_left_untouched(tmp_path):
    for text in ("my notes\nline two\n", "one line without newline", '{"a": 1}\n'):
        path = tmp_path / "notes.txt"
        path.write_text(text)
        with pytest.raises(OptionError, match="notes.txt: not a sweep journal|notes.txt: "
                                              "line 1 is not JSON|holds no complete line"):
            Journal.open(path, kind="sweep", settings=SETTINGS, resume=True)
        assert path.read_text() == text


def test_resuming_with_other_settings_names_the_first_that_differs(tmp_path):
    path = tmp_path / "s.jsonl"
    _journal(path, [{"index": 0}])
    before = path.read_bytes()
    for change, message in ((("engine", "numeric"), r"engine: exact in the file, numeric"),
                            (("t_end", 20.0), r"t_end: 10.0 in the file, 20.0 now"),
                            (("parameters", {"g": 1.62}), r"parameters.g: 9.81 in the file")):
        with pytest.raises(OptionError, match=message):
            Journal.open(path, kind="sweep", settings=dict(SETTINGS, **dict([change])),
                         resume=True)
    assert path.read_bytes() == before
    with Journal.open(path, kind="sweep", settings=SETTINGS, resume=True) as j:
        assert j.records == [{"index": 0}]


def test_a_second_writer_is_refused_while_the_first_holds_the_file(tmp_path):
    path = tmp_path / "s.jsonl"
    with Journal.open(path, kind="sweep", settings=SETTINGS) as first:
        first.start()
        with pytest.raises(OptionError, match="s.jsonl: in use by another run"):
            Journal.open(path, kind="sweep", settings=SETTINGS, resume=True)
        first.append(['{"index": 0}'])
    assert read_journal(path)[1] == [{"index": 0}]


def test_an_existing_file_is_overwritten_only_with_force_and_never_an_input(tmp_path):
    path = tmp_path / "s.jsonl"
    path.write_text("results of last week\n")
    with pytest.raises(OptionError, match="exists; use --resume to continue it, or --force"):
        Journal.open(path, kind="sweep", settings=SETTINGS)
    assert path.read_text() == "results of last week\n"
    model = tmp_path / "m.json"
    model.write_text("{}")
    with pytest.raises(OptionError, match="is an input of this run"):
        Journal.open(model, kind="sweep", settings=SETTINGS, force=True, protect=[model])
    assert model.read_text() == "{}"
    with Journal.open(path, kind="sweep", settings=SETTINGS, force=True) as j:
        j.start()
    assert read_journal(path) == (json.loads(json.dumps(SETTINGS)), [])


def test_a_refused_new_journal_leaves_no_file(tmp_path):
    path = tmp_path / "new.jsonl"
    with pytest.raises(RuntimeError):
        with Journal.open(path, kind="sweep", settings=SETTINGS):
            raise RuntimeError("the caller refused the records")
    assert not path.exists()


def test_a_truncated_last_line_is_cut_only_when_the_run_starts_writing(tmp_path):
    path = tmp_path / "s.jsonl"
    _journal(path, [{"index": 0}, {"index": 1}])
    killed = path.read_bytes()[:-5]
    path.write_bytes(killed)
    with Journal.open(path, kind="sweep", settings=SETTINGS, resume=True) as j:
        assert [r["index"] for r in j.records] == [0]
        assert path.read_bytes() == killed   # nothing changed yet
        j.start()
        j.append(['{"index": 1}'])
    assert [r["index"] for r in read_journal(path)[1]] == [0, 1]


def test_a_second_sweep_on_the_same_out_exits_2_naming_the_file(tmp_path, capsys):
    """Two sweeps writing one --out (item 15): the second is refused while the first runs."""
    from reports.cli import main
    out = tmp_path / "s.jsonl"
    argv = ["sweep", "bouncing_ball", "--grid", "e=0.5:0.6:2", "--out", str(out),
            "--workers", "1"]
    assert main(argv) == 0
    before = out.read_bytes()
    with Journal.open(out, kind="sweep", settings={}, force=True):   # a sweep running
        assert main(argv + ["--resume"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "s.jsonl: in use by another run (locked)" in err
    assert out.read_bytes() == before


def test_exported_files_get_the_permissions_of_the_umask(tmp_path, capsys):
    """``hybrid export`` wrote 0600 files (item 18)."""
    from reports.cli import main
    old = os.umask(0o022)
    try:
        assert main(["export", "bouncing_ball", "--format", "spaceex", "-o",
                     str(tmp_path / "ball.xml")]) == 0
    finally:
        os.umask(old)
    for name in ("ball.xml", "ball.cfg"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644
