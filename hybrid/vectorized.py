"""Generated functions of one run turned into functions of many runs at once.

The batch engine (:mod:`hybrid.engines.batch`) evaluates a mode's generated functions
(:mod:`hybrid.compiled`) for thousands of runs in one call: every state variable and
every parameter that differs between the runs is a numpy array, the others stay floats.
The results must be *bit for bit* those of the scalar functions, so only what numpy
computes exactly as Python does is left to numpy: ``+ - * /``, unary minus and ``abs``
(IEEE operations, correctly rounded in both). Powers and ``math`` functions of an array
are applied element by element with Python's own ``**`` and ``math`` (a vectorised
``pow`` or ``sin`` may round differently); of floats they are called as they are.

For example numpy's ``x**2`` is ``x*x``, and Python's is ``pow(x, 2)`` from the C library:

>>> import numpy as np
>>> x = 0.3624182010806754
>>> x * x == x ** 2, bool((np.array([x]) ** 2)[0] == x ** 2)
(False, False)

A function whose code has comparisons, conditional expressions, ``min``/``max`` or other
calls cannot be evaluated for arrays this way: :func:`array_function` returns ``None``
and the batch engine runs those modes with the scalar engine.

Run the result under ``numpy.errstate(divide="raise", over="raise", invalid="raise")``
(underflow is the same in both): where the scalar code raises
(``ZeroDivisionError``, a domain error) or would behave differently at an infinity, the
array code raises ``FloatingPointError`` or ``ValueError`` and the caller falls back to the
scalar functions, which report the failure as a single run does.

Example
-------
>>> src = "def f(x, p):\\n    [a, b] = x\\n    [k] = p\\n    return [a**2 + k*b, sin(k)]\\n"
>>> from hybrid.code_cache import function_from_source
>>> g = array_function(function_from_source(src))
>>> g((np.array([1.0, 2.0]), np.array([3.0, 4.0])), (0.5,))
[array([2.5, 6. ]), 0.479425538604203]
"""
from __future__ import annotations

import ast
import contextlib
import math
import operator
import weakref
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from . import code_cache

__all__ = ["array_function", "columns"]

_MATH_NAMES = frozenset(n for n in dir(math) if not n.startswith("_"))


def _elementwise(fn: Callable, nargs: int) -> Callable:
    ufunc = np.frompyfunc(fn, nargs, 1)

    def apply(*args):
        if not any(isinstance(a, np.ndarray) for a in args):
            return fn(*args)
        return ufunc(*args).astype(float)
    apply.__name__ = getattr(fn, "__name__", "elementwise")
    return apply


_POW = _elementwise(operator.pow, 2)


class _ArrayMath:
    """``math.NAME`` for generated code: element by element on arrays."""

    def __getattr__(self, name: str) -> Callable:
        if name not in _MATH_NAMES:
            raise AttributeError(name)
        value = getattr(math, name)
        return _wrap(name, value)


_WRAPPED: dict[str, Any] = {}


def _wrap(name: str, value: Any) -> Any:
    if not callable(value):
        return value
    got = _WRAPPED.get(name)
    if got is None:
        nargs = 2 if name in ("pow", "atan2", "copysign", "fmod", "hypot", "ldexp",
                              "remainder", "nextafter") else 1
        got = _WRAPPED[name] = _elementwise(value, nargs)
    return got


class _Powers(ast.NodeTransformer):
    """``a ** b`` becomes ``__pow(a, b)`` (element by element for arrays)."""

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.op, ast.Pow):
            return ast.copy_location(ast.Call(ast.Name("__pow", ast.Load()),
                                              [node.left, node.right], []), node)
        return node


_NOT_ARRAY_SAFE = (ast.Compare, ast.IfExp, ast.BoolOp)


_MADE: "weakref.WeakKeyDictionary[Callable, Callable | None]" = weakref.WeakKeyDictionary()


def array_function(fn: Callable) -> Callable | None:
    """The array version of the generated function ``fn``, or ``None`` when it has no
    source or its code is not array-safe (see the module docstring); made once per
    function."""
    try:
        return _MADE[fn]
    except (KeyError, TypeError):
        pass
    made = _translate(fn)
    with contextlib.suppress(TypeError):
        _MADE[fn] = made
    return made


def _translate(fn: Callable) -> Callable | None:
    source = code_cache.function_source(fn)
    if source is None:
        return None
    try:
        tree = code_cache.check_generated(source)
    except ValueError:
        return None
    for node in ast.walk(tree):
        if isinstance(node, _NOT_ARRAY_SAFE):
            return None
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else f.id
            if name not in _MATH_NAMES and name != "abs":
                return None
    tree = ast.fix_missing_locations(_Powers().visit(tree))
    namespace: dict[str, Any] = {"__builtins__": {"abs": abs}, "math": _ArrayMath(),
                                 "__pow": _POW}
    namespace.update((n, _wrap(n, getattr(math, n))) for n in _MATH_NAMES)
    name = tree.body[0].name
    # only code check_generated accepted runs: one def over its arguments, math and abs
    exec(compile(tree, f"<hybrid array {name}>", "exec"), namespace)  # noqa: S102
    return namespace[name]


def columns(fn: Callable, x: Sequence, p: Sequence, n: int) -> np.ndarray:
    """``fn(x, p)`` as an ``(n, k)`` array: float results are broadcast to every run.

    >>> columns(lambda x, p: [x[0] * p[0], 1.0], (np.array([1.0, 2.0]),), (3.0,), 2)
    array([[3., 1.],
           [6., 1.]])
    """
    out = fn(x, p)
    result = np.empty((n, len(out)))
    for k, v in enumerate(out):
        result[:, k] = v
    return result
