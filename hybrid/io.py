"""Reading and writing the user's files safely: bounded reads, atomic writes.

Every file the toolkit reads on a user's behalf (a model, a SpaceEx configuration, a
targets file, a journal) goes through :func:`read_bounded`: it refuses anything that is
not a regular file (a FIFO would block forever, ``/dev/zero`` never ends), and reads at
most the stated number of bytes, whatever the file system reports as its size. Every file
it writes goes through :func:`write_atomic`: a temporary file beside the target, then a
rename, so that a reader never sees half a file and a failure leaves the old one intact.

Example
-------
>>> import pathlib, tempfile
>>> path = pathlib.Path(tempfile.mkdtemp()) / "note.txt"
>>> write_atomic(path, "hello\\n")
>>> read_text(path, max_bytes=100, what="note")
'hello\\n'
>>> read_bounded("/dev/zero", max_bytes=100, what="note")
Traceback (most recent call last):
...
hybrid.errors.ModelError: /dev/zero: not a regular file (a character device); a note must be a file
"""
from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from .errors import ModelError, OptionError

__all__ = ["read_bounded", "read_text", "write_atomic", "file_kind", "same_file",
           "current_umask"]

_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"))


def file_kind(mode: int) -> str:
    """What a file of ``st_mode`` ``mode`` is, in words (``"a FIFO"``, ``"a regular file"``)."""
    for test, name in _KINDS:
        if test(mode):
            return name
    return "a regular file" if stat.S_ISREG(mode) else "not a regular file"


def read_bounded(path: str | os.PathLike, *, max_bytes: int, what: str = "file",
                 error: type[Exception] = ModelError) -> bytes:
    """The bytes of a regular file of at most ``max_bytes`` bytes.

    The file is opened without blocking and checked on the open descriptor, so a FIFO,
    a device or a symbolic link to one is refused before anything is read, and the read
    stops one byte past the limit however large the file claims (or turns out) to be.

    Raises
    ------
    ModelError (or ``error``)
        One line naming the file: missing, not a regular file, unreadable, or too large.
    """
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise error(f"{path}: no such file") from None
    except IsADirectoryError:
        raise error(f"{path}: is a directory; a {what} must be a file") from None
    except OSError as exc:
        raise error(f"{path}: cannot be read ({exc.strerror or exc})") from None
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise error(f"{path}: is a directory; a {what} must be a file")
        if not stat.S_ISREG(mode):
            raise error(f"{path}: not a regular file ({file_kind(mode)}); a {what} must be "
                        "a file")
        chunks, size = [], 0
        while size <= max_bytes:
            chunk = os.read(fd, min(1 << 20, max_bytes + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise error(f"{path}: cannot be read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    if size > max_bytes:
        raise error(f"{path}: file larger than {_size_text(max_bytes)} (the limit for a {what})")
    return b"".join(chunks)


def read_text(path: str | os.PathLike, *, max_bytes: int, what: str = "file",
              error: type[Exception] = ModelError) -> str:
    """:func:`read_bounded` decoded as UTF-8; a leading byte-order mark is dropped.

    Raises
    ------
    ModelError (or ``error``)
        As :func:`read_bounded`, and for bytes that are not UTF-8 (binary files).
    """
    data = read_bounded(path, max_bytes=max_bytes, what=what, error=error)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not UTF-8 text (byte {exc.start + 1}); a {what} must be "
                    "text") from None


def _size_text(n: int) -> str:
    if n % (1 << 20) == 0:
        return f"{n >> 20} MiB"
    if n % (1 << 10) == 0:
        return f"{n >> 10} KiB"
    return f"{n} bytes"


def current_umask() -> int:
    """The process's umask, read without changing it where the system allows."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0)  # not thread-safe, hence the attempt above
    os.umask(mask)
    return mask


def write_atomic(path: str | os.PathLike, content: str | bytes, *,
                 error: type[Exception] = OptionError) -> None:
    """Write ``content`` to ``path`` in one step: a temporary file beside it, then a rename.

    The file gets the permissions a plain ``open(path, "w")`` would give it (0666 less the
    umask), not the 0600 of a temporary file. A symbolic link at ``path`` is replaced by
    the file, never followed, and nothing but the new file is left behind.

    Raises
    ------
    OptionError (or ``error``)
        When the directory does not exist or ``path`` is a directory.
    """
    path = Path(path)
    parent = path.parent
    if not parent.is_dir():
        raise error(f"{path}: directory {parent} does not exist")
    if path.is_dir() and not path.is_symlink():
        raise error(f"{path}: is a directory")
    data = content.encode("utf-8") if isinstance(content, str) else content
    fd, tmp = tempfile.mkstemp(dir=parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fchmod(fh.fileno(), 0o666 & ~current_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    """True when both paths exist and name the same file (links and ``..`` resolved)."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False
