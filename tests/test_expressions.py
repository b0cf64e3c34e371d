"""The restricted expression parser and its printer (hybrid.expressions)."""
from __future__ import annotations

import builtins
import contextlib
import importlib
import operator
import re
from unittest import mock

import pytest
import sympy as sp
import sympy.parsing.sympy_parser
from hypothesis import given, settings
from hypothesis import strategies as st

from hybrid.errors import ParseError
from hybrid.expressions import (FUNCTIONS, MAX_DEPTH, MAX_TEXT, check_size, constant_value,
                                is_condition, parse_expr, to_text)

SYMPIFY_MODULE = importlib.import_module("sympy.core.sympify")  # the name is shadowed
X, Y, Z = sp.symbols("x y z", real=True)
K = sp.Symbol("k_1", real=True)
NAMES = {"x": X, "y": Y, "z": Z, "k_1": K}


# -- parsing: what the grammar accepts --------------------------------------------------
@pytest.mark.parametrize("text, expected", [
    ("x + 2*y", X + 2 * Y),
    ("-x**2/2 + 1", 1 - X**2 / 2),
    ("2^3", sp.Integer(8)),
    ("x**-1", 1 / X),
    ("1/3", sp.Rational(1, 3)),
    ("0.25", sp.Float(0.25)),
    ("1.5e3", sp.Float(1500.0)),
    ("sin(x) + cos(y) - tan(z)", sp.sin(X) + sp.cos(Y) - sp.tan(Z)),
    ("exp(x) * sqrt(y)", sp.exp(X) * sp.sqrt(Y)),
    ("Abs(x - pi)", sp.Abs(X - sp.pi)),
    ("Min(x, y, 2) + Max(x, 1)", sp.Min(X, Y, 2) + sp.Max(X, 1)),
    ("k_1 * (x + y)", K * (X + Y)),
])
def test_parse_expr_builds_the_arithmetic_expression(text, expected):
    assert parse_expr(text, NAMES) == expected


@pytest.mark.parametrize("text, expected", [
    ("x <= 0 and y < -1/2", (X <= 0) & (Y < sp.Rational(-1, 2))),
    ("x > 1 or not y >= 2", (X > 1) | (Y < 2)),
    ("x == y", sp.Eq(X, Y)),
    ("x != y", sp.Ne(X, Y)),
    ("(x > 1) & (y < 1) | (z == 0)", ((X > 1) & (Y < 1)) | sp.Eq(Z, 0)),
    ("~(x > 1)", X <= 1),
    ("0 <= x < 1", sp.Le(0, X) & (X < 1)),
    ("true", sp.true),
    ("false or x > 0", X > 0),
    ("Implies(x > 0, y > 0)", sp.Implies(X > 0, Y > 0)),
])
def test_parse_expr_builds_the_condition(text, expected):
    assert parse_expr(text, NAMES) == expected


def test_and_binds_tighter_than_or():
    assert parse_expr("x > 1 or y > 1 and z > 1", NAMES) == (X > 1) | ((Y > 1) & (Z > 1))


def test_unary_minus_binds_looser_than_power():
    assert parse_expr("-x**2", NAMES) == -(X**2)
    assert parse_expr("(-x)**2", NAMES) == X**2


def test_power_is_right_associative():
    assert parse_expr("x**y**z", NAMES) == X**(Y**Z)


def test_decimal_literal_is_the_nearest_double():
    # regression: a 17-digit literal used to become a 60-bit Float that equals no double
    value = 0.1 + 0.2
    assert parse_expr(repr(value), {}) == sp.Float(value)
    assert float(parse_expr(repr(value), {})) == value


@pytest.mark.parametrize("boolean, text", [(True, "x + 1"), (False, "x > 1")])
def test_boolean_flag_requires_the_kind_of_expression(boolean, text):
    with pytest.raises(ParseError, match="expected a"):
        parse_expr(text, NAMES, boolean=boolean)


# -- parsing: what the grammar refuses, and where -----------------------------------------
@pytest.mark.parametrize("text, message, column", [
    ("x + w", "undefined symbol 'w'", 5),
    ("log(x)", "unknown function 'log'", 1),
    ("x(2)", "'x' is not a function", 1),
    ("x + $", "unexpected character", 5),
    ("__import__('os')", "unexpected character", 1),
    ("x.real", "unexpected character", 2),
    ("x + ", "unexpected end of expression", 5),
    ("(x + 1", "expected ')' before the end", 7),
    ("x y", "unexpected text", 3),
    ("sin(x, y)", "sin takes 1 argument, got 2", 1),
    ("x > 1 + (y < 2)", "a condition cannot be used as a number", 5),
    ("not x", "expected a condition", 1),
    ("x + and", "misplaced keyword 'and'", 5),
    ("x and", "unexpected end of expression", 6),
    ("x**100", "exponent larger than 64", 1),
    ("x/0", "division by zero", 2),
    ("x < 1/(y - y)", "division by zero", 6),
    ("0**-1", "no finite value", 1),
    ("tan(pi/2)", "no finite value", 1),
    ("sqrt(-1)", "not a real number", 1),
    ("x > (-8)**(1/3)", "not a real number", 5),
    ("1e400", "outside the range of a double", 1),
    ("1e-400", "outside the range of a double", 1),
    ("exp(800.0)", "outside the range of a double", 1),
    ("((9**64)**64)**64", "power larger than", 2),
    ("x + 1." + "1" * 40, "number literal too long", 5),
    ("1" * 400, "integer literal larger than 2**1024", 1),
    (str(2**1024), "integer literal larger than 2**1024", 1),
])
def test_parse_error_names_the_problem_and_its_column(text, message, column):
    with pytest.raises(ParseError, match=re.escape(message)) as info:
        parse_expr(text, NAMES)
    assert info.value.position == column - 1
    assert info.value.text == text


def test_non_real_operands_of_a_comparison_are_a_parse_error_not_a_type_error():
    # regression: sympy raised TypeError "Invalid comparison of non-real zoo"
    for text in ("x < 1/0", "x > sqrt(-1)", "Max(x, 1/0) > 0", "x == 1/0"):
        with pytest.raises(ParseError):
            parse_expr(text, NAMES)


def test_overlong_text_and_deep_nesting_are_refused():
    with pytest.raises(ParseError, match="longer than"):
        parse_expr("x+" * (MAX_TEXT // 2) + "x", NAMES)
    with pytest.raises(ParseError, match="nested deeper"):
        parse_expr("(" * (MAX_DEPTH + 5) + "x" + ")" * (MAX_DEPTH + 5), NAMES)
    with pytest.raises(ParseError, match="nested deeper"):
        parse_expr("-" * (MAX_DEPTH + 5) + "x", NAMES)


@pytest.mark.parametrize("value", ["", "   ", None, 3, b"x"])
def test_empty_or_non_text_input_is_refused(value):
    with pytest.raises(ParseError):
        parse_expr(value, NAMES)


def test_parse_error_is_a_value_error():
    with pytest.raises(ValueError):
        parse_expr("x +", NAMES)


# -- printing ----------------------------------------------------------------------------
@pytest.mark.parametrize("expr, text", [
    (X + 2 * Y, "x + 2*y"),
    (X - Y / 3, "x - y/3"),
    (-X**2, "-x**2"),
    ((-X)**3, "-x**3"),
    (X**Y**Z, "x**(y**z)"),
    (1 / (X * Y), "1/(x*y)"),
    (sp.sqrt(X + 1), "sqrt(x + 1)"),
    (sp.Rational(-1, 3), "-1/3"),
    (sp.Float(2.5) * X, "2.5*x"),
    ((X <= 0) & (Y < sp.Rational(-1, 2)), "x <= 0 and y < -1/2"),
    (sp.Not((X > 1) & (Y > 1)), "not (x > 1 and y > 1)"),
    (sp.Eq(X, 2 * sp.pi), "x == 2*pi"),
    (sp.true, "true"),
    (sp.E, "exp(1)"),
])
def test_to_text_prints_in_the_model_grammar(expr, text):
    assert to_text(expr) == text
    assert parse_expr(text, NAMES) == expr


@pytest.mark.parametrize("expr", [
    sp.Rational(1, 2) * (1 / (1 + sp.pi)),     # printed "1/(2*(1 + pi))": 1/(2 + 2*pi)
    2 * ((1 + sp.pi) / sp.pi),                # printed "2*(1 + pi)/pi": (2 + 2*pi)/pi
    ((1 + sp.pi) / sp.pi) / 2,                # printed "(1 + pi)/2/pi": (1/2 + pi/2)/pi
    -((1 + X) * Y),                           # "-(1 + x)*y" negates the sum alone
    -((1 + X) * (1 + Y)) / 2,
    3 * ((X + 1) * (Y + 1)) / 4,
], ids=["half-over-sum", "two-sum-over-pi", "sum-over-two-pi", "minus-sum-times-y",
        "minus-half-product", "three-quarter-product"])
def test_to_text_keeps_numbers_off_sums(expr):
    # regression: sympy distributes a number over a sum it multiplies alone, so these
    # printed as text that parsed into a different tree
    assert parse_expr(to_text(expr), NAMES) == expr, to_text(expr)


def test_to_text_does_not_bracket_a_plain_negative_product():
    assert to_text(-K * X) == "-k_1*x"
    assert to_text(-(X + 1)**2) == "-(x + 1)**2"


def test_to_text_accepts_python_numbers():
    assert [to_text(v) for v in (True, 3, 0.5)] == ["true", "3", "0.5"]


def test_to_text_refuses_what_the_grammar_cannot_say():
    with pytest.raises(ValueError, match="cannot print"):
        to_text(sp.log(X))


def test_is_condition_separates_conditions_from_numbers():
    assert [is_condition(e) for e in (X > 1, sp.true, (X > 1) & (Y > 1), X, X + 1)] == \
        [True, True, True, False, False]


# -- property: well-formed expressions survive to_text -> parse_expr ------------------------
_NON_FINITE = (sp.zoo, sp.nan, sp.oo, sp.S.NegativeInfinity)


def _well_formed(e: sp.Basic) -> bool:
    """Finite, real, and every constant within the range of a double."""
    if e.has(*_NON_FINITE, sp.I):
        return False
    for node in sp.preorder_traversal(e):
        if isinstance(node, sp.Rational) and max(abs(node.p), node.q) > 2**1000:
            return False
        if isinstance(node, sp.Float) and not node.is_zero and not 1e-300 < abs(node) < 1e300:
            return False
        if node.is_number and not is_condition(node) and node.is_extended_real is False:
            return False
        if node.is_number and not is_condition(node):
            try:
                constant_value(node)       # e.g. exp(pi**6) overflows a double
            except ValueError:
                return False
    return check_size(e) is None


def _apply(func, *args):
    """``func(*args)`` when it is well formed, else nan (filtered out later).

    Checking every node, not only the root, keeps complex intermediates out: the parser
    refuses ``sqrt(-1)`` where it occurs, so ``cos(sqrt(-1))`` (= cosh(1)) is no test case.
    """
    try:
        result = func(*args)
    except (ZeroDivisionError, TypeError, ValueError):
        return sp.nan
    return result if _well_formed(result) and _rebuilt(result) == result else sp.nan


def _rebuilt(e: sp.Basic) -> sp.Basic:
    """``e`` built again bottom-up; differs from ``e`` where sympy left a node unevaluated
    (``Min(x, Max(0, Min(1, x)))`` gives ``Min(x, Max(0, 1))``), which no text produces."""
    if not e.args or isinstance(e, (sp.Number, sp.Symbol)):
        return e
    return e.func(*[_rebuilt(a) for a in e.args])


_numbers = st.one_of(
    st.integers(-50, 50).map(sp.Integer),
    st.fractions(min_value=-20, max_value=20, max_denominator=12).map(sp.Rational),
    st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False).map(sp.Float),
    st.just(sp.pi),
)
_symbols = st.sampled_from([X, Y, Z, K])
_leaves = st.one_of(_numbers, _symbols)
_BINARY = [operator.add, operator.sub, operator.mul, operator.truediv, sp.Min, sp.Max]
_UNARY = [sp.sin, sp.cos, sp.tan, sp.exp, sp.sqrt, sp.Abs, operator.neg]


def _arith_of(depth: int):
    """Arithmetic trees of exactly ``depth`` operator levels above the leaves (an explicit
    depth: st.recursive gave single leaves three times in four)."""
    if depth == 0:
        return _leaves
    sub = st.one_of(_arith_of(depth - 1), _symbols, _leaves)
    return st.one_of(
        # a symbol on one side keeps sympy from folding the node into a single number
        st.builds(_apply, st.sampled_from(_BINARY), st.one_of(_arith_of(depth - 1), _symbols),
                  sub),
        st.builds(_apply, st.just(operator.pow), _arith_of(depth - 1), st.integers(-3, 4)),
        st.builds(_apply, st.sampled_from(_UNARY), _arith_of(depth - 1)),
    )


_arith = st.integers(1, 3).flatmap(_arith_of)
_relation = st.builds(_apply, st.sampled_from([sp.Eq, sp.Ne, sp.Lt, sp.Le, sp.Gt, sp.Ge]),
                      st.integers(0, 2).flatmap(_arith_of), st.integers(0, 2).flatmap(_arith_of))


def _condition_of(depth: int):
    if depth == 0:
        return st.one_of(_relation, st.sampled_from([sp.true, sp.false]))
    return st.one_of(
        st.builds(_apply, st.sampled_from([sp.And, sp.Or]), _condition_of(depth - 1),
                  _condition_of(depth - 1)),
        st.builds(_apply, st.just(sp.Not), _condition_of(depth - 1)))


_condition = st.integers(0, 2).flatmap(_condition_of)
_expressions = st.one_of(_arith, _condition).filter(_well_formed)


@settings(max_examples=300)
@given(_expressions)
def test_well_formed_expressions_survive_the_text_round_trip(expr):
    text = to_text(expr)
    assert parse_expr(text, NAMES) == expr, text


# -- property: no text reaches code execution ---------------------------------------------
_DANGEROUS_MODULES = {"os", "subprocess", "sys", "shutil", "socket", "builtins", "ctypes",
                      "importlib", "pty", "posix", "pickle", "code", "runpy"}


class CodeExecution(AssertionError):
    """Raised by the patched entry points: reaching one is the failure under test."""


def _refuse(name):
    def refuse(*args, **kwargs):
        raise CodeExecution(f"{name} was called with {args[:1]!r}")
    return refuse


@contextlib.contextmanager
def _code_execution_forbidden():
    """Within the block, eval/exec/compile, string sympify and dangerous imports raise.

    sympy imports its own modules lazily while it builds expressions, so imports are
    refused only for modules that could run commands.
    """
    real_import = builtins.__import__
    real_sympify = SYMPIFY_MODULE.sympify

    def guarded_import(name, *args, **kwargs):
        if name.partition(".")[0] in _DANGEROUS_MODULES:
            raise CodeExecution(f"import of {name!r}")
        return real_import(name, *args, **kwargs)

    def guarded_sympify(a, *args, **kwargs):
        if isinstance(a, str):
            raise CodeExecution(f"sympify of text {a!r}")
        return real_sympify(a, *args, **kwargs)

    with contextlib.ExitStack() as stack:
        for target, name in ((builtins, "eval"), (builtins, "exec"), (builtins, "compile"),
                             (sympy.parsing.sympy_parser, "parse_expr"),
                             (sympy.parsing.sympy_parser, "eval_expr")):
            stack.enter_context(mock.patch.object(target, name, _refuse(name)))
        stack.enter_context(mock.patch.object(builtins, "__import__", guarded_import))
        for target in (sympy, SYMPIFY_MODULE):
            stack.enter_context(mock.patch.object(target, "sympify", guarded_sympify))
        yield


def _parse_guarded(text: str):
    with _code_execution_forbidden():
        try:
            return parse_expr(text, NAMES)
        except ParseError:
            return None


def test_guard_catches_code_execution():
    # the guard must itself work, or the properties below prove nothing
    with pytest.raises(CodeExecution):
        with _code_execution_forbidden():
            eval("1")  # noqa: S307 - the point of the test
    with pytest.raises(CodeExecution):
        with _code_execution_forbidden():
            sp.sympify("x + 1")
    with pytest.raises(CodeExecution):
        with _code_execution_forbidden():
            __import__("os")


_TOKENS = ["x", "y", "k_1", "1", "2.5", "1e3", "+", "-", "*", "/", "**", "^", "(", ")", ",",
           "<", "<=", "==", "!=", ">", ">=", "and", "or", "not", "&", "|", "~", "true",
           "false", "pi", *FUNCTIONS,
           # Python syntax and names an attacker would try
           "__import__", "'os'", '"os"', ".", "[", "]", "{", "}", ";", ":", "lambda",
           "import", "system", "eval", "exec", "getattr", "__class__", "__globals__",
           "__builtins__", "=", "@", "#", "\\", "`", "'", '"', "\n", "Symbol", "sympify",
           "Function", "Integer", "os", "open", "self", "E", "I", "oo", "zoo", "nan",
           "log"]


@settings(max_examples=400)
@given(st.lists(st.sampled_from(_TOKENS), max_size=25).map(" ".join))
def test_token_soup_returns_an_expression_or_a_parse_error(text):
    result = _parse_guarded(text)
    assert result is None or isinstance(result, sp.Basic)


@settings(max_examples=400)
@given(st.text(max_size=60))
def test_arbitrary_text_returns_an_expression_or_a_parse_error(text):
    result = _parse_guarded(text)
    assert result is None or isinstance(result, sp.Basic)


@pytest.mark.parametrize("text", [
    "__import__('os').system('true')",
    "x.__class__.__mro__",
    "lambda: 0",
    "eval('1')",
    "(lambda: __import__('os'))()",
    "[x for x in ()]",
    "x; import os",
    "Symbol('x')",
    "sympify('x')",
    "getattr(x, 'func')",
])
def test_python_payloads_are_refused(text):
    with _code_execution_forbidden():
        with pytest.raises(ParseError):
            parse_expr(text, NAMES)
