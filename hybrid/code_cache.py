"""A disk cache of the code :mod:`hybrid.compiled` generates, shared by every process.

Compiling an automaton (Lie jets, closed forms, ``lambdify`` with common-subexpression
elimination) costs seconds for the synchronizer and is the same in every process: the
command line, each worker of a process pool, each Dask worker. This module keeps the
generated Python source of each compiled mode and edge on disk, so that the next process
only reads and checks it.

Where
    ``$HYBRID_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/hybrid-verify``, else
    ``~/.cache/hybrid-verify``; one folder per automaton structure, one JSON file per
    compiled mode or edge. Deleting the folder is always safe.
Off
    ``HYBRID_NO_CACHE=1`` in the environment, or ``--no-cache`` on the command line (which
    sets it, so that the worker processes it starts inherit it).
Key
    A SHA-256 of the automaton's structure (:func:`hybrid.compiled.compile_key`, printed
    with ``sympy.srepr`` so that assumptions count), the jet order, the versions of Python,
    sympy and numpy, and the source of the compiler's own modules: a changed compiler
    never reads an entry of the old one.
Safety
    An entry is used only if the file belongs to the current user and nobody else may
    write it, parses, names the expected key, its payload matches the SHA-256 stored with
    it, and every function in it passes :func:`check_generated`: a single ``def`` of
    arithmetic, comparisons, conditional expressions and calls of ``math`` functions and
    of ``abs``, ``min``, ``max``, ``float`` — the shapes ``lambdify`` writes, and nothing
    else (no imports, no attribute but ``math.NAME``, no dunder names). Anything else is
    a miss: the entry is compiled again and overwritten. Entries are written to a
    temporary file and renamed into place, so two processes writing the same entry, or a
    killed one, never leave a partial file.

Example
-------
>>> src = "def f(x, y):\\n    return (math.sin(x) + abs(y),)\\n"
>>> function_from_source(src)(0.0, -2.0)
(2.0,)
>>> check_generated("def f(x):\\n    return __import__('os')\\n")
Traceback (most recent call last):
...
ValueError: name '__import__' is not allowed in generated code
"""
from __future__ import annotations

import ast
import contextlib
import hashlib
import json
import logging
import math
import os
import sys
import tempfile
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

__all__ = ["cache_dir", "enabled", "CodeCache", "generated", "check_generated",
           "function_from_source",
           "function_source", "fingerprint", "payload_digest", "CACHE_ENV", "NO_CACHE_ENV",
           "FORMAT"]

log = logging.getLogger(__name__)

CACHE_ENV = "HYBRID_CACHE_DIR"
"""Environment variable naming the cache folder."""
NO_CACHE_ENV = "HYBRID_NO_CACHE"
"""Environment variable that turns the cache off when set to anything but '' or '0'."""
FORMAT = 1
"""Version of the entry layout."""

_COMPILER_MODULES = ("compiled.py", "guards.py", "closed_form.py", "semantics.py",
                     "code_cache.py")
_MATH_NAMES = frozenset(n for n in dir(math) if not n.startswith("_"))
_BUILTINS = {"abs": abs, "min": min, "max": max, "float": float, "int": int, "pow": pow,
             "True": True, "False": False, "None": None}
_GLOBALS = frozenset(_BUILTINS) | _MATH_NAMES | {"math"}
_NODES = frozenset({ast.FunctionDef, ast.arguments, ast.arg, ast.Assign, ast.Return,
                    ast.Tuple, ast.List, ast.Name, ast.Load, ast.Store, ast.Constant,
                    ast.BinOp, ast.UnaryOp, ast.BoolOp, ast.Compare, ast.IfExp, ast.Call,
                    ast.Attribute, ast.Expr})
_OPERATORS = (ast.operator, ast.unaryop, ast.boolop, ast.cmpop, ast.expr_context)
_CONSTANTS = frozenset({int, float, str, bool, type(None)})


def enabled() -> bool:
    """Whether the disk cache is on (``HYBRID_NO_CACHE`` unset, empty or ``0``)."""
    return os.environ.get(NO_CACHE_ENV, "") in ("", "0")


def cache_dir() -> Path:
    """The cache folder (see the module docstring); not created here."""
    given = os.environ.get(CACHE_ENV)
    if given:
        return Path(given)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "hybrid-verify"


@lru_cache(maxsize=1)
def _compilerpayload_digest() -> str:
    here = Path(__file__).parent
    h = hashlib.sha256()
    for name in _COMPILER_MODULES:
        h.update(name.encode())
        h.update((here / name).read_bytes())
    return h.hexdigest()


def _versions() -> str:
    import numpy
    import sympy
    return f"python {sys.version_info[:3]} sympy {sympy.__version__} numpy {numpy.__version__}"


def check_generated(source: str) -> ast.Module:
    """The parsed ``source`` if it is one function definition with only the shapes
    generated code has (module docstring); raises ``ValueError`` naming the first thing
    that is not."""
    try:
        tree = ast.parse(source)
    except SyntaxError as exc:
        raise ValueError(f"generated code does not parse: {exc.msg}") from None
    if len(tree.body) != 1 or not isinstance(tree.body[0], ast.FunctionDef):
        raise ValueError("generated code must be one function definition")
    fn = tree.body[0]
    a = fn.args
    if fn.decorator_list or a.vararg or a.kwarg or a.kwonlyargs or a.defaults \
            or a.kw_defaults or a.posonlyargs or fn.returns:
        raise ValueError("generated code has a decorator, defaults or annotations")
    allowed = {arg.arg for arg in a.args} | _GLOBALS
    for stmt in fn.body:  # lambdify assigns at the top level of the function only
        if isinstance(stmt, ast.Assign):
            allowed.update(n.id for t in stmt.targets for n in ast.walk(t)
                           if isinstance(n, ast.Name))
    for node in ast.walk(fn):
        kind = type(node)
        if kind is ast.Name:
            if node.id not in allowed or node.id.startswith("__"):
                raise ValueError(f"name {node.id!r} is not allowed in generated code")
        elif kind not in _NODES and not isinstance(node, _OPERATORS):
            raise ValueError(f"{kind.__name__} is not allowed in generated code")
        elif kind is ast.Attribute:
            if not (type(node.value) is ast.Name and node.value.id == "math"
                    and node.attr in _MATH_NAMES):
                raise ValueError("only math.NAME attributes are allowed in generated code")
        elif kind is ast.Call:
            if node.keywords or type(node.func) not in (ast.Name, ast.Attribute):
                raise ValueError("only plain calls of named functions are allowed")
        elif kind is ast.Expr:
            if not (type(node.value) is ast.Constant and type(node.value.value) is str):
                raise ValueError("only a docstring may stand alone in generated code")
        elif kind is ast.Constant and type(node.value) not in _CONSTANTS:
            raise ValueError("only number, string and boolean constants are allowed")
    return tree


def function_from_source(source: str) -> Callable:
    """The function that ``source`` defines, after :func:`check_generated`, with only
    ``math`` and a few builtins in its namespace."""
    tree = check_generated(source)
    name = tree.body[0].name
    namespace: dict[str, Any] = {"__builtins__": dict(_BUILTINS), "math": math}
    namespace.update((n, getattr(math, n)) for n in _MATH_NAMES)
    # only code check_generated accepted runs: one def over its arguments, math and abs
    exec(compile(tree, f"<hybrid generated {name}>", "exec"), namespace)  # noqa: S102
    fn = namespace[name]
    fn.generated_source = source
    return fn


def function_source(fn: Callable) -> str | None:
    """The source of a function ``lambdify`` generated, or read back by
    :func:`function_from_source` (``None`` if it has none)."""
    source = getattr(fn, "generated_source", None)
    if isinstance(source, str):
        return source
    import inspect
    try:
        return inspect.getsource(fn)
    except (OSError, TypeError):
        return None


def fingerprint(obj: Any) -> str:
    """A SHA-256 of nested tuples of strings, numbers and sympy expressions that tells
    apart what ``sympy.srepr`` tells apart (the expression tree, symbol names and their
    assumptions, exact numbers), in a tenth of its time; stable across processes.

    >>> import sympy as sp
    >>> x, y = sp.Symbol("x", real=True), sp.Symbol("x")
    >>> fingerprint((x + 1, "a")) == fingerprint((x + 1, "a")) != fingerprint((y + 1, "a"))
    True
    """
    import sympy
    h = hashlib.sha256()
    memo: dict[Any, str] = {}

    def walk(o: Any) -> str:
        if isinstance(o, sympy.Basic):
            got = memo.get(o)
            if got is not None:
                return got
            if isinstance(o, sympy.Symbol):
                flags = ",".join(k for k, v in sorted(o.assumptions0.items()) if v)
                text = f"{type(o).__name__}({o.name!r};{flags};" \
                       f"{getattr(o, 'dummy_index', '')})"
            elif isinstance(o, sympy.Float):
                text = f"Float({o._mpf_!r})"
            elif isinstance(o, sympy.Number):
                text = f"{type(o).__name__}({o!r})"
            else:
                text = f"{type(o).__name__}({','.join(walk(a) for a in o.args)})"
            digest = hashlib.sha256(text.encode()).hexdigest()[:32]
            memo[o] = digest
            return digest
        if isinstance(o, (tuple, list)):
            return "(" + ",".join(walk(a) for a in o) + ")"
        if isinstance(o, (str, int, float, bool, type(None))):
            return f"{type(o).__name__}:{o!r}"
        raise TypeError(f"cannot fingerprint a {type(o).__name__}")

    h.update(walk(obj).encode())
    return h.hexdigest()


def payload_digest(payload: Any) -> str:
    """The SHA-256 an entry stores of its payload (canonical JSON)."""
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


class CodeCache:
    """The entries of one automaton structure: ``load(part)`` and ``store(part, payload)``.

    ``structure`` is any value whose :func:`fingerprint` identifies what was compiled;
    the folder is ``cache_dir() / KEY`` with ``KEY`` the SHA-256 of it and of the versions.
    """

    def __init__(self, structure: Any, root: Path | None = None):
        h = hashlib.sha256()
        for text in (f"format {FORMAT}", _versions(), _compilerpayload_digest()):
            h.update(text.encode())
            h.update(b"\0")
        h.update(fingerprint(structure).encode())
        self.key = h.hexdigest()
        self.folder = (root or cache_dir()) / self.key[:40]
        self.hits = self.misses = 0

    def _path(self, part: str) -> Path:
        return self.folder / f"{part}.json"

    def load(self, part: str) -> dict | None:
        """The payload stored for ``part``, or ``None`` if absent or not verifiable."""
        path = self._path(part)
        try:
            st = path.stat()
            if not path.is_file() or (hasattr(os, "getuid") and st.st_uid != os.getuid()) \
                    or st.st_mode & 0o022:
                raise ValueError("not a private file of this user")
            entry = json.loads(path.read_text(encoding="utf-8"))
            if not isinstance(entry, dict) or entry.get("format") != FORMAT \
                    or entry.get("key") != self.key or entry.get("part") != part:
                raise ValueError("written for another key or format")
            payload = entry.get("payload")
            if entry.get("sha256") != payload_digest(payload):
                raise ValueError("checksum does not match")
            _sources(payload)  # each is checked by function_from_source when it is used
        except FileNotFoundError:
            self.misses += 1
            return None
        except (OSError, ValueError, TypeError, RecursionError) as exc:
            log.debug("code cache: ignoring %s: %s", path, exc)
            self.misses += 1
            return None
        self.hits += 1
        return payload

    def store(self, part: str, payload: dict) -> None:
        """Write ``payload`` for ``part`` atomically; failures (read-only disk, no space)
        only cost the next process a compilation."""
        try:
            for source in _sources(payload):
                check_generated(source)
            entry = {"format": FORMAT, "key": self.key, "part": part,
                     "sha256": payload_digest(payload), "payload": payload}
            text = json.dumps(entry, sort_keys=True, allow_nan=False)
            self.folder.mkdir(parents=True, exist_ok=True, mode=0o700)
            fd, tmp = tempfile.mkstemp(dir=self.folder, prefix=f".{part}.", suffix=".tmp")
            try:
                with os.fdopen(fd, "w", encoding="utf-8") as f:
                    f.write(text)
                os.replace(tmp, self._path(part))
            except BaseException:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
                raise
        except (OSError, ValueError, TypeError) as exc:
            log.debug("code cache: not storing %s: %s", part, exc)


def generated(cache: CodeCache | None, part: str, make: Callable[[], Callable]) -> Callable:
    """One generated function: read back from ``cache`` when it holds a usable ``part``,
    else made by ``make()`` and stored there (``cache`` None: the cache is off, only made).

    >>> calls = []
    >>> fn = generated(None, "f", lambda: calls.append(1) or (lambda x: x))
    >>> fn(2.0), calls
    (2.0, [1])
    """
    if cache is not None:
        hit = cache.load(part)
        if hit is not None:
            try:
                return function_from_source(hit["sources"]["fn"])
            except (KeyError, ValueError) as exc:   # a miss: made again below
                log.debug("code cache: %s entry unusable: %s", part, exc)
    fn = make()
    if cache is not None:
        source = function_source(fn)
        if source is not None:
            cache.store(part, {"sources": {"fn": source}})
    return fn


def _sources(payload: Any) -> list[str]:
    """Every generated source of a payload (its ``sources`` mapping, values may be None)."""
    if not isinstance(payload, dict) or not isinstance(payload.get("sources", {}), dict):
        raise ValueError("payload has no sources mapping")
    out = []
    for value in payload.get("sources", {}).values():
        if value is None:
            continue
        if not isinstance(value, str):
            raise ValueError("a source is not a string")
        out.append(value)
    return out
