"""A restricted parser and a matching printer for model expressions.

Model files carry expressions as text. :func:`parse_expr` turns such text into a sympy
expression without ever handing it to ``eval``, ``exec`` or ``sympify``: it is a small
recursive-descent parser over a fixed grammar, and every name must be one the model
declares or one of the whitelisted functions and constants.

Grammar (lowest precedence first)::

    expr       := or_expr
    or_expr    := and_expr (('or' | '|') and_expr)*
    and_expr   := not_expr (('and' | '&') not_expr)*
    not_expr   := ('not' | '~') not_expr | comparison
    comparison := sum (('==' | '!=' | '<' | '<=' | '>' | '>=') sum)*    # chains: a <= x < b
    sum        := product (('+' | '-') product)*
    product    := unary (('*' | '/') unary)*
    unary      := ('-' | '+') unary | power
    power      := atom (('**' | '^') unary)?
    atom       := NUMBER | NAME | FUNC '(' expr (',' expr)* ')' | '(' expr ')' | 'true' | 'false'

Functions: ``sin cos tan exp sqrt Abs Min Max Implies``; constant ``pi``. Decimal literals
become sympy Floats of double precision (53 bits), integer literals Integers, so ``1/3`` is
the exact Rational. Every constant must be a finite real number within the range of a
double: ``1/0``, ``sqrt(-1)``, ``tan(pi/2)`` and ``1e400`` are refused where they occur.

:func:`to_text` prints any expression the parser can produce back in this grammar, so
``parse_expr(to_text(e), names) == e``.

Example
-------
>>> import sympy as sp
>>> x, v = sp.symbols("x v", real=True)
>>> e = parse_expr("x <= 0 and v < -1/2", {"x": x, "v": v})
>>> e
(x <= 0) & (v < -1/2)
>>> to_text(e)
'x <= 0 and v < -1/2'
"""
from __future__ import annotations

import math
import re
from collections.abc import Mapping

import sympy as sp
from sympy.core.relational import Relational
from sympy.logic.boolalg import BooleanAtom, BooleanFalse, BooleanFunction, BooleanTrue

from .errors import ParseError

__all__ = ["parse_expr", "to_text", "is_condition", "expression_size", "check_size",
           "constant_value",
           "FUNCTIONS", "CONSTANTS", "KEYWORDS", "NAME_PATTERN", "MAX_TEXT", "MAX_DEPTH",
           "MAX_EXPONENT", "MAX_INT_BITS", "MAX_DEGREE", "MAX_TERMS", "MAX_NODES"]

MAX_TEXT = 20_000
"""Longest expression text accepted, in characters."""
MAX_DEPTH = 60
"""Deepest nesting of parentheses and operators accepted."""
MAX_EXPONENT = 64
"""Largest numeric exponent accepted (keeps ``2**10**9`` from exhausting memory)."""
MAX_INT_BITS = 1024
"""Largest integer or fraction (numerator, denominator) a computed constant may reach, in
bits: the range of a double (keeps ``((9**64)**64)**64`` from exhausting memory)."""
MAX_DEGREE = 64
"""Largest total degree of an expression, counting every symbol and irrational constant
as a variable: ``(((h+1)**64)**64)**64`` is ``(h+1)**262144`` once sympy combines the
powers, and is refused however short its text."""
MAX_TERMS = 10_000
"""Largest number of terms an expression may have once multiplied out (an upper bound:
``(a+b+c+d)**20`` has 1,771 and passes, ``(a+b+c+d+e+f+g+h)**20`` about 3.1 million and
does not)."""
DOUBLE_MAX = 1.7976931348623157e308
"""The largest finite double; constants beyond it are refused."""
_NON_FINITE = (sp.zoo, sp.nan, sp.oo, sp.S.NegativeInfinity)

FUNCTIONS: Mapping[str, tuple[object, int | None]] = {
    "sin": (sp.sin, 1),
    "cos": (sp.cos, 1),
    "tan": (sp.tan, 1),
    "exp": (sp.exp, 1),
    "sqrt": (sp.sqrt, 1),
    "Abs": (sp.Abs, 1),
    "Min": (sp.Min, None),
    "Max": (sp.Max, None),
    "Implies": (sp.Implies, 2),
}
CONSTANTS: Mapping[str, sp.Basic] = {"pi": sp.pi}
KEYWORDS = {"and", "or", "not", "true", "false"}
NAME_PATTERN = r"[A-Za-z][A-Za-z0-9_]*"
"""What a name (variable, parameter, auxiliary) looks like in expression text."""

_TOKEN = re.compile(r"""
    (?P<ws>\s+)
  | (?P<number>(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?)
  | (?P<name>""" + NAME_PATTERN + r""")
  | (?P<op>\*\*|==|!=|<=|>=|[-+*/^()<>,&|~])
""", re.VERBOSE)


def is_condition(expr) -> bool:
    """True when ``expr`` is a condition (relation, Boolean connective or true/false).

    sympy Symbols count as Booleans to sympy's logic module; here they are numbers.

    Example
    -------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> is_condition(x > 1), is_condition(x)
    (True, False)
    """
    return isinstance(expr, (Relational, BooleanFunction, BooleanAtom))


class _Parser:
    def __init__(self, text: str, names: Mapping[str, sp.Basic]):
        self.text = text
        self.names = names
        self.tokens = self._tokenize(text)
        self.i = 0
        self.depth = 0
        self.sizes: dict = {}   # memo of expression_size over the parsed subexpressions
        self.floats: dict = {}  # memo of constant_value

    # -- tokens -----------------------------------------------------------------------
    def _tokenize(self, text: str) -> list[tuple[str, str, int]]:
        tokens, pos = [], 0
        while pos < len(text):
            m = _TOKEN.match(text, pos)
            if m is None:
                raise ParseError("unexpected character", text, pos)
            kind = m.lastgroup
            if kind != "ws":
                tokens.append((kind, m.group(), pos))
            pos = m.end()
        tokens.append(("end", "", len(text)))
        return tokens

    def peek(self) -> tuple[str, str, int]:
        return self.tokens[self.i]

    def take(self) -> tuple[str, str, int]:
        tok = self.tokens[self.i]
        self.i += 1
        return tok

    def accept(self, *values: str) -> str | None:
        kind, value, _ = self.peek()
        if kind in ("op", "name") and value in values:
            self.i += 1
            return value
        return None

    def expect(self, value: str) -> None:
        if self.accept(value) is None:
            kind, got, pos = self.peek()
            raise ParseError(f"expected {value!r}" if kind != "end"
                             else f"expected {value!r} before the end", self.text, pos)

    def fail(self, message: str, pos: int | None = None) -> None:
        raise ParseError(message, self.text, self.peek()[2] if pos is None else pos)

    def nested(self):
        parser = self

        class _Depth:
            def __enter__(self):
                parser.depth += 1
                if parser.depth > MAX_DEPTH:
                    parser.fail(f"expression nested deeper than {MAX_DEPTH} levels")

            def __exit__(self, *exc):
                parser.depth -= 1
        return _Depth()

    # -- grammar ----------------------------------------------------------------------
    def parse(self) -> sp.Basic:
        expr = self.or_expr()
        kind, value, pos = self.peek()
        if kind != "end":
            raise ParseError("unexpected text", self.text, pos)
        return expr

    def or_expr(self):
        with self.nested():
            start = self.peek()[2]
            args = [self.and_expr()]
            while self.accept("or", "|"):
                args.append(self.and_expr())
            return sp.Or(*[self._boolean(a, start) for a in args]) if len(args) > 1 else args[0]

    def and_expr(self):
        start = self.peek()[2]
        args = [self.not_expr()]
        while self.accept("and", "&"):
            args.append(self.not_expr())
        return sp.And(*[self._boolean(a, start) for a in args]) if len(args) > 1 else args[0]

    def not_expr(self):
        pos = self.peek()[2]
        if self.accept("not", "~"):
            with self.nested():
                return sp.Not(self._boolean(self.not_expr(), pos))
        return self.comparison()

    _RELATIONS = {"==": sp.Eq, "!=": sp.Ne, "<": sp.Lt, "<=": sp.Le, ">": sp.Gt, ">=": sp.Ge}

    def comparison(self):
        pos = self.peek()[2]
        left = self.sum()
        parts = []
        while (op := self.accept(*self._RELATIONS)) is not None:
            right = self.sum()
            for side in (left, right):
                self._arith(side, pos)
            try:
                parts.append(self._RELATIONS[op](left, right))
            except (TypeError, ValueError) as exc:  # sympy refuses e.g. non-real operands
                raise ParseError(f"invalid comparison ({exc})", self.text, pos) from None
            left = right
        if not parts:
            return left
        return sp.And(*parts) if len(parts) > 1 else parts[0]

    def sum(self):
        pos = self.peek()[2]
        expr = self.product()
        while (op := self.accept("+", "-")) is not None:
            rhs = self.product()
            self._arith(expr, pos), self._arith(rhs, pos)
            expr = self._checked(expr + rhs if op == "+" else expr - rhs, pos)
        return expr

    def product(self):
        pos = self.peek()[2]
        expr = self.unary()
        while True:
            op_pos = self.peek()[2]
            if (op := self.accept("*", "/")) is None:
                return expr
            rhs = self.unary()
            self._arith(expr, pos), self._arith(rhs, pos)
            if op == "/" and isinstance(rhs, sp.Number) and rhs.is_zero:
                raise ParseError("division by zero", self.text, op_pos)
            expr = self._checked(expr * rhs if op == "*" else expr / rhs, pos)

    def unary(self):
        pos = self.peek()[2]
        if (op := self.accept("-", "+")) is not None:
            with self.nested():
                operand = self._arith(self.unary(), pos)
            return self._checked(-operand, pos) if op == "-" else operand
        return self.power()

    def power(self):
        pos = self.peek()[2]
        base = self.atom()
        if self.accept("**", "^"):
            with self.nested():
                exponent = self.unary()
            base, exponent = self._arith(base, pos), self._arith(exponent, pos)
            if exponent.is_number and not (abs(exponent) <= MAX_EXPONENT):
                raise ParseError(f"exponent larger than {MAX_EXPONENT}", self.text, pos)
            if exponent.is_number and _bits(_coefficient(base)) * abs(exponent) > MAX_INT_BITS:
                raise ParseError(f"power larger than 2**{MAX_INT_BITS}", self.text, pos)
            return self._checked(sp.Pow(base, exponent), pos)
        return base

    def atom(self):
        kind, value, pos = self.take()
        if kind == "number":
            if re.fullmatch(r"\d+", value):
                if len(value) > 310 or int(value).bit_length() > MAX_INT_BITS:
                    raise ParseError(f"integer literal larger than 2**{MAX_INT_BITS}",
                                     self.text, pos)
                return sp.Integer(int(value))
            if len(value) > 40:
                raise ParseError("number literal too long", self.text, pos)
            number = float(value)
            mantissa = re.split("[eE]", value)[0]
            if (number != 0 and not 1e-300 < abs(number) < 1e300) or \
                    (number == 0 and mantissa.strip("0.") != ""):
                raise ParseError("number outside the range of a double", self.text, pos)
            return sp.Float(value, precision=53)  # a double, like the builder's floats
        if kind == "op" and value == "(":
            with self.nested():
                expr = self.or_expr()
            self.expect(")")
            return expr
        if kind == "name":
            if value == "true":
                return sp.true
            if value == "false":
                return sp.false
            if value in KEYWORDS:
                raise ParseError(f"misplaced keyword {value!r}", self.text, pos)
            if value in FUNCTIONS:
                return self.call(value, pos)
            if value in self.names:
                if self.peek()[1] == "(" and self.peek()[0] == "op":
                    raise ParseError(f"{value!r} is not a function", self.text, pos)
                return self.names[value]
            if value in CONSTANTS:
                return CONSTANTS[value]
            if self.peek()[1] == "(" and self.peek()[0] == "op":
                raise ParseError(f"unknown function {value!r} (allowed: "
                                 f"{', '.join(FUNCTIONS)})", self.text, pos)
            raise ParseError(f"undefined symbol {value!r}", self.text, pos)
        if kind == "end":
            raise ParseError("unexpected end of expression", self.text, pos)
        raise ParseError("unexpected text", self.text, pos)

    def call(self, name: str, pos: int):
        func, arity = FUNCTIONS[name]
        self.expect("(")
        args = []
        with self.nested():
            args.append(self.or_expr())
            while self.accept(","):
                args.append(self.or_expr())
        self.expect(")")
        if arity is not None and len(args) != arity:
            raise ParseError(f"{name} takes {arity} argument{'s' if arity > 1 else ''}, "
                             f"got {len(args)}", self.text, pos)
        if name == "Implies":
            return func(*[self._boolean(a, pos) for a in args])
        args = [self._arith(a, pos) for a in args]
        try:
            result = func(*args)
        except (TypeError, ValueError) as exc:  # e.g. Min of incomparable numbers
            raise ParseError(f"invalid arguments to {name} ({exc})", self.text, pos) from None
        return self._checked(result, pos)

    # -- type discipline --------------------------------------------------------------
    def _boolean(self, expr, pos):
        if not is_condition(expr):
            raise ParseError("expected a condition (comparison or true/false)", self.text, pos)
        return expr

    def _arith(self, expr, pos):
        if is_condition(expr):
            raise ParseError("a condition cannot be used as a number", self.text, pos)
        return expr

    def _checked(self, expr, pos):
        """Refuse a result that has no finite real value (``0**-1``, ``tan(pi/2)``,
        ``sqrt(-1)``, ``exp(1000)``), a computed constant outside the range of a double,
        or an expression beyond the size limits once sympy has combined it."""
        # each node is checked as it is built, so an infinity can only be here or one below
        if expr in _NON_FINITE or any(a in _NON_FINITE for a in expr.args):
            raise ParseError("no finite value (division by zero?)", self.text, pos)
        coeff = _coefficient(expr)
        if _bits(coeff) > MAX_INT_BITS or (isinstance(coeff, sp.Float) and not coeff.is_zero
                                           and not 1e-300 < abs(coeff) < 1e300):
            raise ParseError("number outside the range of a double", self.text, pos)
        problem = check_size(expr, self.sizes)
        if problem is not None:
            raise ParseError(f"expression too large: {problem}", self.text, pos)
        if expr.is_number:
            try:
                constant_value(expr, self.floats)
            except ValueError as exc:
                raise ParseError(f"no finite real value: {exc}", self.text, pos) from None
        return expr


def _coefficient(expr) -> sp.Basic:
    """The numeric factor of a product, or the number itself."""
    return expr.as_coeff_Mul()[0] if isinstance(expr, sp.Mul) else expr


def _bits(number) -> int:
    """Bits of the larger of numerator and denominator of a Rational; 0 otherwise."""
    if isinstance(number, sp.Rational):
        return max(abs(number.p).bit_length(), number.q.bit_length())
    return 0


MAX_NODES = 100_000
"""Largest expression tree accepted, in operations counted with repetition (an auxiliary
used twice counts twice): twenty auxiliaries ``a_i = sin(a_(i-1)) + cos(a_(i-1))`` make
a 2 KB file whose expansion has a million operations."""

_BIG = 10**18  # counts are capped here: only the comparison with the limits matters


def expression_size(expr: sp.Basic, memo: dict | None = None) -> tuple[int, int, int]:
    """Upper bounds ``(degree, terms, nodes)`` of an expression multiplied out.

    ``degree`` is the total degree, counting every symbol, irrational constant (``pi``,
    ``sqrt(2)``) and function application (``sin(x)``) as one variable; ``terms`` bounds
    the number of terms of the expanded polynomial; ``nodes`` is the size of the
    expression tree with shared subexpressions counted at each use. Pass one ``memo``
    dict to several calls to share the work (sizes are computed once per subexpression,
    so a deeply shared expression costs time linear in its distinct parts).

    Example
    -------
    >>> import sympy as sp
    >>> h = sp.Symbol("h")
    >>> expression_size((h + 1)**3)
    (3, 4, 5)
    >>> expression_size(((h + 1)**64)**64)[0]
    4096
    """
    return _size_of(expr, {} if memo is None else memo)


def _size_of(e: sp.Basic, memo: dict) -> tuple[int, int, int]:
    hit = memo.get(e)
    if hit is not None:
        return hit
    args = e.args
    if not args:
        out = (1, 1, 1) if isinstance(e, (sp.Symbol, sp.NumberSymbol)) else (0, 1, 1)
    else:
        sizes = [_size_of(a, memo) for a in args]
        nodes = min(_BIG, 1 + sum(n for _, _, n in sizes))
        if isinstance(e, sp.Add):
            out = (max(d for d, _, _ in sizes), min(_BIG, sum(t for _, t, _ in sizes)), nodes)
        elif isinstance(e, sp.Mul):
            terms = 1
            for _, t, _ in sizes:
                terms = min(_BIG, terms * t)
            out = (min(_BIG, sum(d for d, _, _ in sizes)), terms, nodes)
        elif isinstance(e, sp.Pow) and isinstance(args[1], sp.Integer):
            (d, t, _), n = sizes[0], abs(int(args[1]))
            degree = min(_BIG, d * n)
            if d == 0:
                out = (0, 1, nodes)
            else:
                # at most every monomial of that degree in the base's variables
                v = _variable_count(args[0])
                bound = _monomials(degree, v)
                power = _BIG if t > 1 and n * math.log2(t) > 60 else t ** n
                out = (degree, min(bound, power), nodes)
        elif isinstance(e, (Relational, BooleanFunction)):
            out = (max(d for d, _, _ in sizes), min(_BIG, sum(t for _, t, _ in sizes)), nodes)
        else:  # a function application or a non-integer power: one new variable
            out = (1, 1, nodes)
    memo[e] = out
    return out


def _variable_count(e: sp.Basic) -> int:
    """Distinct symbols and irrational atoms of ``e`` (what a multiplied-out form uses)."""
    atoms = e.atoms(sp.Symbol, sp.NumberSymbol, sp.Function)
    powers = {a for a in e.atoms(sp.Pow) if not isinstance(a.exp, sp.Integer)}
    return max(1, len(atoms) + len(powers))


def _monomials(degree: int, variables: int) -> int:
    """Monomials of total degree at most ``degree`` in ``variables`` variables (capped)."""
    if degree >= _BIG:
        return _BIG
    out = 1
    for k in range(1, variables + 1):  # comb(degree + v, v), built up with early capping
        out = out * (degree + k) // k
        if out >= _BIG:
            return _BIG
    return out


def check_size(expr: sp.Basic, memo: dict | None = None, *,
               degree: int = MAX_DEGREE, terms: int = MAX_TERMS,
               nodes: int = MAX_NODES) -> str | None:
    """Why ``expr`` exceeds the size limits, or None when it does not.

    Example
    -------
    >>> import sympy as sp
    >>> h = sp.Symbol("h")
    >>> check_size((h + 1)**4096)
    'total degree 4096 above 64'
    """
    d, t, n = expression_size(expr, memo)
    if d > degree:
        return f"total degree {d if d < _BIG else 'beyond 10**18'} above {degree}"
    if t > terms:
        count = f"{t:,}" if t < _BIG else "more than 10**18"
        return f"{count} terms once multiplied out (at most {terms:,})"
    if n > nodes:
        count = f"{n:,}" if n < _BIG else "more than 10**18"
        return f"{count} operations once auxiliaries are expanded (at most {nodes:,})"
    return None


_FLOAT_FUNCTIONS = {sp.sin: math.sin, sp.cos: math.cos, sp.tan: math.tan,
                    sp.exp: math.exp, sp.Abs: abs}


def constant_value(expr: sp.Basic, memo: dict | None = None) -> float:
    """The value of a constant expression as a double, computed in floating point.

    Every subexpression must be a finite real double: ``exp(1000)``, ``(-8)**(1/3)`` and
    ``sqrt(-1)`` raise ``ValueError``. The value is computed from the leaves up in double
    arithmetic (never by sympy's arbitrary precision), so a nest like
    ``exp(exp(exp(10)))`` is refused at once instead of computing ``10**9565`` digits.

    Example
    -------
    >>> import sympy as sp
    >>> constant_value(sp.sqrt(2) * sp.pi)
    4.442882938158366
    >>> constant_value(sp.exp(sp.Integer(1000)))
    Traceback (most recent call last):
    ...
    ValueError: exp(1000) overflows a double
    """
    return _float_of(expr, {} if memo is None else memo)


def _float_of(e: sp.Basic, memo: dict) -> float:  # noqa: C901 - one case per node type
    hit = memo.get(e)
    if hit is not None:
        return hit
    try:
        if isinstance(e, sp.Integer):
            value = float(int(e))
        elif isinstance(e, sp.Rational):
            value = int(e.p) / int(e.q)
        elif isinstance(e, sp.Float):
            value = float(e)
        elif e is sp.pi:
            value = math.pi
        elif e is sp.E:
            value = math.e
        elif isinstance(e, sp.Add):
            value = math.fsum(_float_of(a, memo) for a in e.args)
        elif isinstance(e, sp.Mul):
            value = 1.0
            for a in e.args:
                value *= _float_of(a, memo)
        elif isinstance(e, sp.Pow):
            base, exponent = (_float_of(a, memo) for a in e.args)
            if base < 0 and not isinstance(e.exp, sp.Integer):
                raise ValueError(f"{e} is not a real number (a root of a negative number)")
            if base == 0 and exponent < 0:
                raise ValueError(f"{e} divides by zero")
            value = math.pow(base, exponent)
        elif type(e) in _FLOAT_FUNCTIONS:
            value = _FLOAT_FUNCTIONS[type(e)](_float_of(e.args[0], memo))
        elif isinstance(e, (sp.Min, sp.Max)):
            values = [_float_of(a, memo) for a in e.args]
            value = min(values) if isinstance(e, sp.Min) else max(values)
        else:
            raise ValueError(f"{e} is not a real number")
    except OverflowError:
        raise ValueError(f"{e} overflows a double") from None
    if not (math.isfinite(value) and abs(value) <= DOUBLE_MAX):
        raise ValueError(f"{e} overflows a double")
    memo[e] = value
    return value


def parse_expr(text: str, names: Mapping[str, sp.Basic], *,
               boolean: bool | None = None) -> sp.Basic:
    """Parse expression text with the restricted grammar.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"x_slv >= x1 and Abs(omega_slv - omega_gr) <= eps_omega"``.
    names : mapping of str to sympy objects
        The names the expression may use (state variables, parameters, auxiliaries).
    boolean : bool, optional
        ``True`` to require a condition, ``False`` to require an arithmetic expression.

    Returns
    -------
    sympy.Basic

    Raises
    ------
    ParseError
        On any text outside the grammar, an undefined name, or a wrong kind of
        expression; the message gives the column of the offending text.

    Example
    -------
    >>> import sympy as sp
    >>> h = sp.Symbol("h", real=True)
    >>> parse_expr("-h**2/2 + 1", {"h": h})
    1 - h**2/2
    """
    if not isinstance(text, str):
        raise ParseError(f"expected expression text, got {type(text).__name__}")
    if len(text) > MAX_TEXT:
        raise ParseError(f"expression longer than {MAX_TEXT} characters")
    if not text.strip():
        raise ParseError("empty expression")
    expr = _Parser(text, names).parse()
    if boolean is True and not is_condition(expr):
        raise ParseError("expected a condition (comparison or true/false), got a number",
                         text, 0)
    if boolean is False and is_condition(expr):
        raise ParseError("expected a number, got a condition", text, 0)
    return expr


# -- printing ----------------------------------------------------------------------------
_PREC_OR, _PREC_AND, _PREC_NOT, _PREC_REL, _PREC_ADD, _PREC_MUL, _PREC_NEG, _PREC_POW, \
    _PREC_ATOM = range(9)
_REL_OPS = {"==": "==", "!=": "!=", "<": "<", "<=": "<=", ">": ">", ">=": ">="}
_FUNC_NAMES = {sp.sin: "sin", sp.cos: "cos", sp.tan: "tan", sp.exp: "exp", sp.Abs: "Abs",
               sp.Min: "Min", sp.Max: "Max"}


def to_text(expr: sp.Basic) -> str:
    """Print an expression in the grammar :func:`parse_expr` reads.

    Example
    -------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> to_text(sp.Eq(x, 2*sp.pi) | (x > sp.Rational(1, 3)))
    'x == 2*pi or x > 1/3'
    """
    if isinstance(expr, bool):
        expr = sp.true if expr else sp.false
    elif isinstance(expr, int):
        expr = sp.Integer(expr)
    elif isinstance(expr, float):
        expr = sp.Float(expr)
    return _print(expr)[0]


def _wrap(text_prec: tuple[str, int], min_prec: int) -> str:
    text, prec = text_prec
    return f"({text})" if prec < min_prec else text


def _sorted_args(expr):
    return sorted(expr.args, key=sp.default_sort_key)


def _leading_group(text: str) -> bool:
    """True when ``text`` starts with a parenthesised group that is not a power's base."""
    if not text.startswith("("):
        return False
    depth = 0
    for i, ch in enumerate(text):
        depth += {"(": 1, ")": -1}.get(ch, 0)
        if depth == 0:
            return not text.startswith("**", i + 1)
    return True


def _print_product(coeff, rest) -> str:
    """Print ``coeff * rest`` (``coeff`` a positive number, ``rest`` free of numbers).

    sympy distributes a number over a sum it multiplies alone, so "2*(1 + pi)/pi" and
    "(1 + pi)/2/pi" would parse into other trees than the one printed: the number is
    applied to the whole rest instead ("2*((1 + pi)/pi)", "(1 + pi)/pi/2").
    """
    num, den = [], []
    for f in (rest.as_ordered_factors() if isinstance(rest, sp.Mul) else [rest]):
        if isinstance(f, sp.Pow) and f.exp.is_Rational and f.exp.is_negative:
            den.append(sp.Pow(f.base, -f.exp))
        elif f != 1:
            num.append(f)
    p, q = (sp.Integer(coeff.p), coeff.q) if isinstance(coeff, sp.Rational) else (coeff, 1)
    num_text = "*".join(_wrap(_print(f), _PREC_POW) for f in num)
    den_text = "*".join(_wrap(_print(f), _PREC_POW) for f in den)
    if len(den) > 1:
        den_text = f"({den_text})"
    p_text = _print(p)[0]
    if not num:
        text = f"{p_text}/{den_text}" if den else p_text
    else:
        text = f"{num_text}/{den_text}" if den else num_text
        if p != 1:
            text = f"{p_text}*({text})" if isinstance(num[0], sp.Add) else f"{p_text}*{text}"
    return text + (f"/{q}" if q != 1 else "")


def _print(e) -> tuple[str, int]:  # noqa: C901 - one case per node type
    if isinstance(e, BooleanTrue):
        return "true", _PREC_ATOM
    if isinstance(e, BooleanFalse):
        return "false", _PREC_ATOM
    if isinstance(e, sp.Symbol):
        return e.name, _PREC_ATOM
    if e is sp.pi:
        return "pi", _PREC_ATOM
    if isinstance(e, sp.Integer):
        return (str(e.p), _PREC_ATOM) if e.p >= 0 else (str(e.p), _PREC_NEG)
    if isinstance(e, sp.Rational):
        text = f"{abs(e.p)}/{e.q}"
        return (f"-{text}", _PREC_NEG) if e.p < 0 else (text, _PREC_MUL)
    if isinstance(e, sp.Float):
        text = repr(float(e))
        if "inf" in text or "nan" in text:
            raise ValueError(f"cannot print non-finite number {e}")
        return (text, _PREC_NEG) if text.startswith("-") else (text, _PREC_ATOM)
    if isinstance(e, sp.Or):
        return " or ".join(_wrap(_print(a), _PREC_AND) for a in _sorted_args(e)), _PREC_OR
    if isinstance(e, sp.And):
        return " and ".join(_wrap(_print(a), _PREC_NOT) for a in _sorted_args(e)), _PREC_AND
    if isinstance(e, sp.Not):
        return f"not {_wrap(_print(e.args[0]), _PREC_NOT)}", _PREC_NOT
    if isinstance(e, sp.Implies):
        a, b = e.args
        return f"Implies({_print(a)[0]}, {_print(b)[0]})", _PREC_ATOM
    if isinstance(e, sp.core.relational.Relational):
        op = _REL_OPS[e.rel_op]
        return (f"{_wrap(_print(e.lhs), _PREC_ADD)} {op} {_wrap(_print(e.rhs), _PREC_ADD)}",
                _PREC_REL)
    if isinstance(e, sp.Add):
        terms = list(e.as_ordered_terms())
        out = _wrap(_print(terms[0]), _PREC_ADD)
        for term in terms[1:]:
            coeff, rest = term.as_coeff_Mul()
            if coeff.is_number and coeff.is_negative:
                out += f" - {_wrap(_print(-term), _PREC_MUL)}"
            else:
                out += f" + {_wrap(_print(term), _PREC_MUL)}"
        return out, _PREC_ADD
    if isinstance(e, sp.Mul):
        coeff, rest = e.as_coeff_Mul()
        if coeff.is_number and coeff.is_negative:
            text = _wrap(_print(-e), _PREC_MUL)
            # "-(1 + pi)*x" would negate the sum alone, which sympy then distributes
            return (f"-({text})" if _leading_group(text) else f"-{text}"), _PREC_NEG
        return _print_product(coeff, rest), _PREC_MUL
    if isinstance(e, sp.Pow):
        if e.exp == sp.Rational(1, 2):
            return f"sqrt({_print(e.base)[0]})", _PREC_ATOM
        if e.exp.is_Rational and e.exp.is_negative:
            return f"1/{_wrap(_print(sp.Pow(e.base, -e.exp)), _PREC_POW)}", _PREC_MUL
        return (f"{_wrap(_print(e.base), _PREC_ATOM)}**{_wrap(_print(e.exp), _PREC_ATOM)}",
                _PREC_POW)
    if type(e) in _FUNC_NAMES:
        args = e.args if not isinstance(e, (sp.Min, sp.Max)) else _sorted_args(e)
        return f"{_FUNC_NAMES[type(e)]}({', '.join(_print(a)[0] for a in args)})", _PREC_ATOM
    if e is sp.E:
        return "exp(1)", _PREC_ATOM
    raise ValueError(f"cannot print {type(e).__name__} expression {e} in the model grammar")
