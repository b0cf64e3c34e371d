"""Journals: JSON-lines files that a long computation appends to and a later run resumes.

A sweep (:func:`hybrid.sweeps.sweep`) and a cell-by-cell proof (:mod:`verify.validated.cells`)
write one line per finished piece of work, flushed at once, so that a run that is killed
loses nothing and a resumed run skips what is done. A :class:`Journal` makes that safe:

* the first line is a header, ``{"journal": KIND, "version": 1, "settings": {...}}``,
  that pins everything the results depend on (the model's structure, every parameter
  value, the engine, the horizon, the tolerances, the points). Resuming with other
  settings is refused, naming the first setting that differs;
* the file is locked (``flock``) for as long as the run writes it: a second run on the
  same file is refused at once instead of interleaving its lines;
* nothing is written, truncated or created before the file is known to be this run's
  journal: a file of other content (notes, another sweep's journal, the model itself) is
  refused untouched, and a file that exists is overwritten only when asked (``force``);
* a truncated last line (the previous run was killed mid-write) is cut off when the new
  run starts writing.

Example
-------
>>> import os, tempfile
>>> path = os.path.join(tempfile.mkdtemp(), "runs.jsonl")
>>> with Journal.open(path, kind="demo", settings={"n": 3}) as j:
...     j.start()
...     j.append(['{"index": 0}'])
>>> with Journal.open(path, kind="demo", settings={"n": 3}, resume=True) as j:
...     [r["index"] for r in j.records]
[0]
>>> Journal.open(path, kind="demo", settings={"n": 4}, resume=True)
Traceback (most recent call last):
...
hybrid.errors.OptionError: ...runs.jsonl: written by another demo (n: 3 in the file, 4 now); use another file, or --force to start it afresh
"""
from __future__ import annotations

import json
import logging
import os
import stat
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from .errors import OptionError
from .io import file_kind, same_file

try:
    import fcntl
except ImportError:  # pragma: no cover - not on Windows: journals are not locked there
    fcntl = None

__all__ = ["Journal", "HEADER_KEY", "VERSION", "MAX_JOURNAL_BYTES", "read_journal",
           "read_journal_lines"]

log = logging.getLogger(__name__)

HEADER_KEY = "journal"
"""The key that marks a journal's header line."""
VERSION = 1
"""The journal format version this toolkit writes and reads."""
MAX_JOURNAL_BYTES = 8 << 30
"""Largest journal read back when resuming (8 GiB)."""


def _normal(value: Any) -> Any:
    """``value`` as it reads back from JSON (tuples become lists, keys strings)."""
    return json.loads(json.dumps(value, allow_nan=False))


def _difference(old: Any, new: Any, where: str = "") -> tuple[str, Any, Any] | None:
    """The first place where two JSON values differ: ``(path, old, new)``, or None."""
    if isinstance(old, dict) and isinstance(new, dict):
        for key in [*new, *(k for k in old if k not in new)]:  # the caller's order first
            sub = f"{where}.{key}" if where else str(key)
            if key not in old or key not in new:
                return sub, old.get(key, "(missing)"), new.get(key, "(missing)")
            found = _difference(old[key], new[key], sub)
            if found is not None:
                return found
        return None
    return None if old == new else (where or "settings", old, new)


def _short(value: Any, width: int = 60) -> str:
    text = json.dumps(value, ensure_ascii=False) if not isinstance(value, str) else value
    return text if len(text) <= width else text[:width - 3] + "..."


def _parse_line(raw: bytes, path: Path, number: int) -> dict:
    """One line as a JSON object (``number`` for the message)."""
    try:
        row = json.loads(raw)
    except ValueError:
        raise OptionError(f"{path}: line {number} is not JSON; not a journal of this "
                          "toolkit (nothing was changed)") from None
    if not isinstance(row, dict):
        raise OptionError(f"{path}: line {number} is not a JSON object; not a journal "
                          "of this toolkit (nothing was changed)")
    return row


def _parse_lines(data: bytes, path: Path) -> tuple[list[dict], int]:
    """Complete lines as JSON objects, and the length of the complete part."""
    end = data.rfind(b"\n") + 1
    rows = [_parse_line(raw, path, number)
            for number, raw in enumerate(data[:end].splitlines(), 1)]
    return rows, end


def read_journal(path: str | os.PathLike, *, kind: str | None = None
                 ) -> tuple[dict[str, Any] | None, list[dict[str, Any]]]:
    """The header's settings and the complete records of a journal, read only.

    ``(None, rows)`` for a file without a header (written before journals had one).

    Raises
    ------
    OptionError
        A line that is not a JSON object, or a header of another ``kind``.
    """
    path = Path(path)
    with open(path, "rb") as fh:
        data = fh.read(MAX_JOURNAL_BYTES + 1)
    if len(data) > MAX_JOURNAL_BYTES:
        raise OptionError(f"{path}: larger than {MAX_JOURNAL_BYTES >> 30} GiB")
    rows, _ = _parse_lines(data, path)
    if rows and HEADER_KEY in rows[0]:
        header = rows[0]
        if kind is not None and header.get(HEADER_KEY) != kind:
            raise OptionError(f"{path}: a {header.get(HEADER_KEY)!r} journal, not a {kind}")
        return header.get("settings"), rows[1:]
    return None, rows


def read_journal_lines(path: str | os.PathLike, *, kind: str
                       ) -> Iterator[tuple[int, dict[str, Any]]]:
    """``(line number, record)`` of each complete record of a ``kind`` journal, read line
    by line (memory does not grow with the file); a truncated last line is skipped.

    Raises
    ------
    OptionError
        No header of ``kind``, or a line that is not a JSON object.
    """
    path = Path(path)
    with open(path, "rb") as fh:
        first = fh.readline()
        if not first.endswith(b"\n"):
            raise OptionError(f"{path}: holds no complete line; not a {kind} journal")
        header = _parse_line(first, path, 1)
        if header.get(HEADER_KEY) != kind:
            raise OptionError(f"{path}: not a {kind} journal of this toolkit (its first line "
                              "is no journal header)")
        for number, raw in enumerate(fh, 2):
            if not raw.endswith(b"\n"):
                return  # a truncated last line: the run is not complete
            yield number, _parse_line(raw, path, number)


class Journal:
    """An open, locked journal (see the module docstring). Use :meth:`open`."""

    def __init__(self, path: Path, fd: int, created: bool, kind: str,
                 settings: Mapping[str, Any], records: list[dict], keep: int, fresh: bool):
        self.path, self._fd, self._created = path, fd, created
        self.kind, self.settings = kind, settings
        self.records = records
        self._keep, self._fresh = keep, fresh
        self._fh = None

    # -- opening -------------------------------------------------------------------------
    @classmethod
    def open(cls, path: str | os.PathLike, *, kind: str, settings: Mapping[str, Any],
             resume: bool = False, force: bool = False,
             protect: Sequence[str | os.PathLike] = (),
             legacy: Callable[[list[dict]], bool] | None = None,
             on_record: Callable[[dict], None] | None = None) -> "Journal":
        """Open ``path`` as the ``kind`` journal of a run with ``settings``.

        Parameters
        ----------
        resume : bool
            Read back the records of a journal with the same settings (a missing or
            empty file starts a new one).
        force : bool
            Start afresh over an existing file (without ``resume``).
        protect : paths
            Files the journal must never be (the run's inputs, such as the model file).
        legacy : callable, optional
            Accepts the records of a file without a header (an older version's journal)
            when it returns True; such files are refused otherwise.
        on_record : callable, optional
            Called with each record read back, in file order, instead of keeping them in
            :attr:`records` (which stays empty): the file is read line by line, so memory
            does not grow with its size. Headerless files are refused then.

        Raises
        ------
        OptionError
            One line naming the file: in another directory that does not exist, one of
            ``protect``, not a regular file, existing without ``resume`` or ``force``,
            locked by another run, not a journal, or a journal of other settings. The
            file is left exactly as it was.
        """
        path = Path(path)
        settings = _normal(dict(settings))
        if not path.parent.is_dir():
            raise OptionError(f"{path}: directory {path.parent} does not exist")
        for other in protect:
            if other is not None and (same_file(path, other) or
                                      Path(path).absolute() == Path(other).absolute()):
                raise OptionError(f"{path}: is an input of this run ({other}); writing the "
                                  "journal there would destroy it")
        exists = path.exists() or path.is_symlink()
        if exists and not path.is_file():
            try:
                kind_text = file_kind(os.stat(path).st_mode)
            except OSError:
                kind_text = "a dangling symbolic link"
            raise OptionError(f"{path}: not a regular file ({kind_text})")
        if exists and not resume and not force:
            raise OptionError(f"{path}: exists; use --resume to continue it, or --force to "
                              "overwrite it")
        fd, created = _open_fd(path)
        _OPEN.add(fd)
        try:
            _lock(fd, path)
            records, keep, fresh = cls._read(fd, path, kind, settings, resume, legacy,
                                             on_record)
        except BaseException:
            _OPEN.discard(fd)
            os.close(fd)
            if created:
                path.unlink(missing_ok=True)
            raise
        return cls(path, fd, created, kind, settings, records, keep, fresh)

    @staticmethod
    def _read(fd: int, path: Path, kind: str, settings: dict, resume: bool,
              legacy, on_record=None) -> tuple[list[dict], int, bool]:
        """The records to keep, the bytes to keep, and whether to start afresh."""
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise OptionError(f"{path}: not a regular file ({file_kind(mode)})")
        if not resume:
            return [], 0, True
        if on_record is not None:
            return Journal._stream(fd, path, kind, settings, on_record)
        chunks, size = [], 0
        while size <= MAX_JOURNAL_BYTES:
            chunk = os.read(fd, 1 << 22)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > MAX_JOURNAL_BYTES:
            raise OptionError(f"{path}: larger than {MAX_JOURNAL_BYTES >> 30} GiB")
        data = b"".join(chunks)
        if not data.strip():
            return [], 0, True
        rows, end = _parse_lines(data, path)
        if not rows:
            raise OptionError(f"{path}: holds no complete line; not a journal of this "
                              "toolkit (nothing was changed)")
        header = rows[0]
        if HEADER_KEY not in header:
            if legacy is not None and legacy(rows):
                log.info("%s: a journal without a header (an older version's); resuming",
                         path)
                return rows, end, False
            raise OptionError(f"{path}: not a {kind} journal of this toolkit (its first line "
                              "is no journal header; nothing was changed)")
        Journal._check_header(header, path, kind, settings)
        return rows[1:], end, False

    @staticmethod
    def _stream(fd: int, path: Path, kind: str, settings: dict,
                on_record: Callable[[dict], None]) -> tuple[list[dict], int, bool]:
        """:meth:`_read` line by line, each record passed to ``on_record``."""
        end = number = 0
        pending = b""
        header = None
        while True:
            chunk = os.read(fd, 1 << 20)
            if not chunk:
                break
            pending += chunk
            *lines, pending = pending.split(b"\n")
            for raw in lines:
                number += 1
                end += len(raw) + 1
                if end > MAX_JOURNAL_BYTES:
                    raise OptionError(f"{path}: larger than {MAX_JOURNAL_BYTES >> 30} GiB")
                if header is None and not raw.strip():
                    continue  # a file of blank lines is an empty journal
                row = _parse_line(raw, path, number)
                if header is None:
                    header = row
                    Journal._check_header(header, path, kind, settings)
                else:
                    on_record(row)
        if header is None:
            if not pending.strip():
                return [], 0, True
            raise OptionError(f"{path}: holds no complete line; not a journal of this "
                              "toolkit (nothing was changed)")
        return [], end, False

    @staticmethod
    def _check_header(header: dict, path: Path, kind: str, settings: dict) -> None:
        if HEADER_KEY not in header:
            raise OptionError(f"{path}: not a {kind} journal of this toolkit (its first line "
                              "is no journal header; nothing was changed)")
        if header.get(HEADER_KEY) != kind:
            raise OptionError(f"{path}: a {header.get(HEADER_KEY)!r} journal, not a {kind} "
                              "journal")
        if header.get("version") != VERSION:
            raise OptionError(f"{path}: journal version {header.get('version')!r}; this "
                              f"toolkit reads version {VERSION}")
        found = _difference(header.get("settings"), settings)
        if found is not None:
            where, old, new = found
            raise OptionError(f"{path}: written by another {kind} ({where}: {_short(old)} in "
                              f"the file, {_short(new)} now); use another file, or --force "
                              "to start it afresh")

    # -- writing -------------------------------------------------------------------------
    def start(self) -> None:
        """Begin writing: cut a truncated last line, or write the header of a new journal.

        Call it once the caller has accepted :attr:`records`; nothing was written before.
        """
        if self._fresh:
            os.ftruncate(self._fd, 0)
            os.lseek(self._fd, 0, os.SEEK_SET)
            header = {HEADER_KEY: self.kind, "version": VERSION, "settings": self.settings}
            _write_all(self._fd, (json.dumps(header, ensure_ascii=False, allow_nan=False,
                                             separators=(",", ":")) + "\n").encode("utf-8"))
        else:
            size = os.fstat(self._fd).st_size
            if size > self._keep:
                log.info("%s: cutting off a truncated last line (%d bytes)", self.path,
                         size - self._keep)
                os.ftruncate(self._fd, self._keep)
            os.lseek(self._fd, self._keep, os.SEEK_SET)
        self._created = False  # the file is ours now, whatever happens next

    def append(self, lines: Iterable[str]) -> None:
        """Append complete lines (without their newlines) and flush them to the file."""
        data = "".join(line + "\n" for line in lines).encode("utf-8")
        if data:
            _write_all(self._fd, data)

    def close(self) -> None:
        """Release the lock and close the file (a file created but never started is removed)."""
        if self._fd is None:
            return
        _OPEN.discard(self._fd)
        os.close(self._fd)
        self._fd = None
        if self._created:
            self.path.unlink(missing_ok=True)

    def __enter__(self) -> "Journal":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


_OPEN: set[int] = set()
"""Descriptors of the journals open in this process."""


def _close_inherited() -> None:
    """In a forked child (a worker process): close the journals' descriptors, so that the
    lock is the parent's alone and ends when the parent closes the journal or dies."""
    for fd in list(_OPEN):
        try:
            os.close(fd)
        except OSError:
            pass
    _OPEN.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_close_inherited)


def _open_fd(path: Path) -> tuple[int, bool]:
    flags = os.O_RDWR | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_NOFOLLOW", 0)
    try:
        return os.open(path, flags | os.O_CREAT | os.O_EXCL, 0o666), True
    except FileExistsError:
        pass
    try:
        return os.open(path, flags | os.O_NONBLOCK), False
    except OSError as exc:
        if path.is_symlink():  # O_NOFOLLOW: a link is followed to a regular file only
            target = path.resolve()
            if target.is_file():
                return _open_fd(target)
        raise OptionError(f"{path}: cannot be opened ({exc.strerror or exc})") from None


def _lock(fd: int, path: Path) -> None:
    if fcntl is None:  # pragma: no cover
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise OptionError(f"{path}: in use by another run (locked); wait for it to finish or "
                          "use another file") from None


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        written = os.write(fd, view)
        view = view[written:]
