"""Translate sympy expressions of a model into z3, and ask z3 with a time-out.

The translator covers what the models use: rational and polynomial arithmetic, division
(each divisor gets the side condition ``divisor != 0``), integer powers, comparisons,
``And Or Not Implies Xor``, ``Abs Min Max Piecewise`` (as z3 ``If``). Numbers that are not
rational (``pi``, ``tan(1/3)``, a 64-bit float) become exact rationals rounded to
:data:`DIGITS` significant decimal digits (:func:`rationalize`: one rounding per constant,
trigonometric identities kept exact). A non-polynomial function of a state variable
(``sin(theta)``, ``sqrt(x)``) raises :class:`UnsupportedExpression` naming it: nothing is
dropped. Every solver call has a time-out; a time-out or z3 ``unknown`` is returned as
the status ``"unknown"``, never as a pass. Each :class:`Encoder` owns its z3 context, and a
fresh solver with a fixed seed answers each query, so answers are the same run to run.

Example
-------
>>> import sympy as sp
>>> x, v = sp.symbols("x v", real=True)
>>> enc = Encoder([x, v])
>>> term, side = enc.encode(1 / x > sp.pi)
>>> [str(c) for c in side]
['x != 0']
>>> r = solve(enc, [term, *side], timeout=2.0)
>>> r.status, r.model[x] > 0, r.model[x] < sp.Rational(1, 3)
('sat', True, True)
>>> rationalize(sp.pi, digits=5)
3927/1250
"""
from __future__ import annotations

import logging
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from types import MappingProxyType

import sympy as sp
import z3
from sympy.core.relational import Relational
from sympy.logic.boolalg import BooleanFalse, BooleanTrue

from hybrid.errors import ModelError

__all__ = ["DIGITS", "UnsupportedExpression", "rationalize", "Encoder", "SatResult",
           "solve", "budget", "out_of_budget", "budget_message", "RLIMIT_PER_SECOND",
           "WALL_FACTOR"]

log = logging.getLogger(__name__)

DIGITS = 30
"""Significant decimal digits kept when a non-rational constant becomes a Rational."""

SEED = 0
"""The z3 random seed of every query."""


class UnsupportedExpression(ModelError):
    """An expression the SMT encoding cannot represent exactly.

    Attributes
    ----------
    expr : sympy.Basic
        The offending sub-expression (``sin(theta)``).
    """

    def __init__(self, expr: sp.Basic, reason: str):
        self.expr = expr
        self.reason = reason
        super().__init__(f"unsupported expression {expr}: {reason}")


# -- numbers -----------------------------------------------------------------------------
_TRIG = (sp.sin, sp.cos, sp.tan, sp.cot, sp.sec, sp.csc)


def _rational_number(e: sp.Basic, digits: int) -> sp.Rational:
    """One constant rounded to ``digits`` significant digits (53-bit floats: their decimal)."""
    if isinstance(e, sp.Rational):
        return e
    if isinstance(e, sp.Float) and e._prec <= 53:
        return sp.Rational(repr(float(e)))
    value = sp.N(e, digits)
    if not (value.is_real and value.is_finite):
        raise UnsupportedExpression(e, "not a finite real number")
    return sp.Rational(str(value))


def _trig(e: sp.Basic, digits: int, cache: dict) -> sp.Rational:
    """sin, cos, tan... of a constant angle, from one rounded ``t = tan(angle/2)``.

    The rational point ``(cos, sin) = ((1 - t²), 2t) / (1 + t²)`` lies exactly on the unit
    circle, so ``sin² + cos² = 1`` and ``tan = sin/cos`` hold exactly, as the model's
    algebra (impact laws, contact constraints) assumes.
    """
    angle = e.args[0]
    if angle not in cache:
        t = _rational_number(sp.tan(angle / 2), digits)
        cache[angle] = ((1 - t**2) / (1 + t**2), 2 * t / (1 + t**2))
    c, s = cache[angle]
    if c == 0 and isinstance(e, (sp.tan, sp.sec)) or s == 0 and isinstance(e, (sp.cot, sp.csc)):
        raise UnsupportedExpression(e, "infinite at this angle")
    return {sp.sin: s, sp.cos: c}.get(e.func) if e.func in (sp.sin, sp.cos) else \
        {sp.tan: s / c if c else None, sp.cot: c / s if s else None,
         sp.sec: 1 / c if c else None, sp.csc: 1 / s if s else None}[e.func]


def _rat(e: sp.Basic, digits: int, cache: dict) -> sp.Basic:
    if isinstance(e, (sp.Rational, sp.Symbol, BooleanTrue, BooleanFalse)) or not e.args and \
            not (isinstance(e, sp.Expr) and e.is_number):
        return e
    if isinstance(e, sp.Expr) and e.is_number:
        if isinstance(e, (sp.Float, sp.NumberSymbol)) or e is sp.E:
            if e not in cache:
                cache[e] = _rational_number(e, digits)
            return cache[e]
        if isinstance(e, _TRIG):
            return _trig(e, digits, cache)
        if isinstance(e, (sp.Add, sp.Mul)) or (isinstance(e, sp.Pow) and e.exp.is_Integer):
            return e.func(*[_rat(a, digits, cache) for a in e.args])
        if e not in cache:  # sqrt(2), exp(1/3), ...: one rounding per constant
            cache[e] = _rational_number(e, digits)
        return cache[e]
    args = tuple(_rat(a, digits, cache) if isinstance(a, sp.Basic) else a for a in e.args)
    if all(a is b for a, b in zip(args, e.args)):
        return e
    return e.func(*args)


def rationalize(expr: sp.Basic, *, digits: int = DIGITS, cache: dict | None = None
                ) -> sp.Basic:
    """Replace every irrational constant by a Rational, consistently.

    Each constant *atom* is rounded once to ``digits`` significant decimal digits (``pi``
    is one Rational everywhere, so ``2*(pi/18) == pi/9`` still holds); trigonometric
    functions of one constant angle come from one rounded ``tan(angle/2)``, which keeps
    ``sin² + cos² = 1`` and ``tan = sin/cos`` exact; 53-bit floats become the decimal they
    print as. Arithmetic on the rounded atoms is exact. Pass the same ``cache`` dict to
    several calls to share the roundings between the expressions of one model.

    Example
    -------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> rationalize(x * sp.tan(sp.Rational(1, 10)) + sp.Float(0.1), digits=4)
    62550000*x/623434999 + 1/10
    >>> a = sp.Rational(9, 10)
    >>> c = {}
    >>> rationalize(sp.sin(a), cache=c)**2 + rationalize(sp.cos(a), cache=c)**2
    1
    """
    return _rat(expr, digits, {} if cache is None else cache)


def _real(value: sp.Rational, ctx: z3.Context) -> z3.ArithRef:
    return z3.RealVal(Fraction(int(value.p), int(value.q)), ctx)


# -- translation -------------------------------------------------------------------------
class Encoder:
    """Translates sympy expressions over a fixed set of state symbols into z3 terms.

    Parameters
    ----------
    symbols : sequence of sympy.Symbol
        The state variables; each becomes a z3 ``Real`` of the same name.
    digits : int
        Digits of rationalised constants (:data:`DIGITS`).

    Notes
    -----
    Translations are cached, so encoding the same guard for many queries is cheap. The
    z3 context is the encoder's own (no global state).
    """

    def __init__(self, symbols: Sequence[sp.Symbol], *, digits: int = DIGITS):
        self.ctx = z3.Context()
        self.digits = digits
        self.symbols = tuple(symbols)
        self.vars: Mapping[sp.Symbol, z3.ArithRef] = MappingProxyType(
            {s: z3.Real(s.name, self.ctx) for s in self.symbols})
        self._cache: dict[sp.Basic, tuple[z3.ExprRef, tuple[z3.BoolRef, ...]]] = {}
        self._constants: dict = {}

    def encode(self, expr: sp.Basic) -> tuple[z3.ExprRef, tuple[z3.BoolRef, ...]]:
        """``(term, side_conditions)``: the z3 term and the conditions under which it is defined.

        Raises
        ------
        UnsupportedExpression
            For a non-polynomial function of the state, naming the sub-expression.
        ModelError
            For a symbol that is not a state variable.
        """
        if isinstance(expr, bool):
            expr = sp.true if expr else sp.false
        hit = self._cache.get(expr)
        if hit is None:
            side: list[z3.BoolRef] = []
            term = self._enc(expr, side)
            hit = (term, tuple(dict.fromkeys(side)))
            self._cache[expr] = hit
        return hit

    def constraint(self, expr: sp.Basic) -> list[z3.BoolRef]:
        """The condition ``expr`` and its side conditions, as a list of z3 constraints."""
        term, side = self.encode(expr)
        return [term, *side]

    # one case per kind of node
    def _enc(self, e: sp.Basic, side: list) -> z3.ExprRef:  # noqa: C901
        ctx = self.ctx
        if isinstance(e, BooleanTrue):
            return z3.BoolVal(True, ctx)
        if isinstance(e, BooleanFalse):
            return z3.BoolVal(False, ctx)
        if isinstance(e, sp.Symbol):
            if e not in self.vars:
                raise ModelError(f"symbol '{e}' is not a state variable (known: "
                                 f"{', '.join(s.name for s in self.symbols)})")
            return self.vars[e]
        if isinstance(e, sp.Expr) and e.is_number:
            if e in (sp.oo, -sp.oo, sp.zoo, sp.nan):
                raise UnsupportedExpression(e, "not a finite number")
            value = rationalize(e, digits=self.digits, cache=self._constants)
            if not isinstance(value, sp.Rational):
                raise UnsupportedExpression(e, "not a finite real number")
            return _real(value, ctx)
        if isinstance(e, Relational):
            return self._relation(e, side)
        if isinstance(e, (sp.And, sp.Or, sp.Not, sp.Implies, sp.Xor, sp.Equivalent,
                          sp.ITE)):
            return self._logic(e, side)
        if isinstance(e, sp.Add):
            return z3.Sum([self._enc(a, side) for a in e.args])
        if isinstance(e, sp.Mul):
            return z3.Product([self._enc(a, side) for a in e.args])
        if isinstance(e, sp.Pow):
            return self._power(e, side)
        if isinstance(e, sp.Abs):
            a = self._enc(e.args[0], side)
            return z3.If(a >= 0, a, -a)
        if isinstance(e, (sp.Min, sp.Max)):
            args = [self._enc(a, side) for a in e.args]
            out = args[0]
            for a in args[1:]:
                out = z3.If(a < out, a, out) if isinstance(e, sp.Min) else \
                    z3.If(a > out, a, out)
            return out
        if isinstance(e, sp.Piecewise):
            return self._piecewise(e, side)
        raise UnsupportedExpression(e, "a non-polynomial function of the state")

    def _relation(self, e: Relational, side: list) -> z3.BoolRef:
        a, b = self._enc(e.lhs, side), self._enc(e.rhs, side)
        op = e.rel_op
        if op == "==":
            return a == b
        if op == "!=":
            return a != b
        if op == "<":
            return a < b
        if op == "<=":
            return a <= b
        if op == ">":
            return a > b
        if op == ">=":
            return a >= b
        raise UnsupportedExpression(e, f"relation {op}")

    def _logic(self, e: sp.Basic, side: list) -> z3.BoolRef:
        args = [self._enc(a, side) for a in e.args]
        if isinstance(e, sp.And):
            return z3.And(args)
        if isinstance(e, sp.Or):
            return z3.Or(args)
        if isinstance(e, sp.Not):
            return z3.Not(args[0])
        if isinstance(e, sp.Implies):
            return z3.Implies(args[0], args[1])
        if isinstance(e, sp.Equivalent):
            return z3.And([a == args[0] for a in args[1:]])
        if isinstance(e, sp.ITE):
            return z3.If(*args)
        out = args[0]  # Xor
        for a in args[1:]:
            out = z3.Xor(out, a)
        return out

    def _power(self, e: sp.Pow, side: list) -> z3.ArithRef:
        base, exp = e.args
        if not (isinstance(exp, sp.Integer)):
            raise UnsupportedExpression(e, "a non-integer power of the state")
        b = self._enc(base, side)
        n = int(exp)
        if n == 0:
            return z3.RealVal(1, self.ctx)
        power = b if abs(n) == 1 else z3.Product([b] * abs(n))
        if n > 0:
            return power
        side.append(b != 0)
        return 1 / power

    def _piecewise(self, e: sp.Piecewise, side: list) -> z3.ArithRef:
        pieces = [(self._enc(x, side), self._enc(c, side)) for x, c in e.args]
        if not isinstance(e.args[-1][1], BooleanTrue):
            side.append(z3.Or([c for _, c in pieces]))
        out = pieces[-1][0]
        for x, c in reversed(pieces[:-1]):
            out = z3.If(c, x, out)
        return out


# -- solving -----------------------------------------------------------------------------
@dataclass(frozen=True)
class SatResult:
    """The answer to one satisfiability query.

    ``status`` is ``"sat"``, ``"unsat"`` or ``"unknown"``; ``model`` maps every state symbol
    to an exact Rational when sat; ``exact`` is False when some value is only a rational
    approximation of an irrational algebraic number; ``reason`` explains an unknown.
    """

    status: str
    model: Mapping[sp.Symbol, sp.Rational] | None = None
    exact: bool = True
    reason: str = ""


RLIMIT_PER_SECOND = 500_000
"""z3 resource units that one second of a ``timeout`` buys. A query's budget is counted in
z3's resource units (``rlimit``) as well as on the wall clock, and ends with whichever runs
out first. The units cap the work, so that a faster machine does not prove more than a
slower one; the clock (:data:`WALL_FACTOR`) bounds the time of a query z3 makes no
progress on. Chosen on this project's 2-core machine (docs/checks.md): the hardest query
the synchronizer's reachability decides takes 557,000 units (0.88 s), inside the 1,000,000
of the 2 s default; on the queries it cannot decide z3 spends 30,000 to 270,000 units a
second, so those end by the clock."""
WALL_FACTOR = 1.5
"""The wall-clock limit of a query: ``WALL_FACTOR`` times its ``timeout``. A query decided
within its units ends the same way unless the machine runs it more than
``WALL_FACTOR * timeout / (its seconds here)`` times slower than this one (3.4 times for
the 0.88 s query above; 2.3 times with a wall-clock limit of ``timeout`` alone)."""


def budget(solver, timeout: float) -> int:
    """Give ``solver`` the budget of ``timeout`` seconds: :data:`RLIMIT_PER_SECOND` z3
    resource units a second (``rlimit``, counted per check) and :data:`WALL_FACTOR` times
    ``timeout`` on the wall clock; the number of units.

    >>> x = z3.Real("x")
    >>> s = z3.Solver()
    >>> budget(s, 2.0)
    1000000
    >>> s.add(x * x == 2, x > 0); s.check()
    sat
    """
    units = max(1, int(round(timeout * RLIMIT_PER_SECOND)))
    solver.set("rlimit", units)
    solver.set("timeout", max(1, int(round(timeout * WALL_FACTOR * 1000))))
    return units


def out_of_budget(reason: str) -> bool:
    """Whether z3's ``reason_unknown`` says the budget ran out (resource limit, time-out,
    cancellation) rather than that the problem is beyond its methods."""
    return any(word in reason for word in ("resource limit", "timeout", "canceled", "cancel"))


def budget_message(timeout: float) -> str:
    """What a finding or verdict says when a query's budget ran out."""
    return (f"solver time-out: the budget of {timeout:g} s "
            f"({max(1, int(round(timeout * RLIMIT_PER_SECOND))):,} z3 resource units) ran out")


def _spent(solver) -> int:
    stats = solver.statistics()
    return int(stats.get_key_value("rlimit count")) if "rlimit count" in stats.keys() else 0


def _check(enc: Encoder, constraints: Iterable[z3.BoolRef], timeout: float):
    """``(status, model, reason, units spent)`` of one query."""
    solver = z3.Solver(ctx=enc.ctx)
    budget(solver, timeout)
    solver.set("random_seed", SEED)
    solver.add(*constraints)
    status = solver.check()
    if status == z3.sat:
        return "sat", solver.model(), "", _spent(solver)
    if status == z3.unsat:
        return "unsat", None, "", _spent(solver)
    return "unknown", None, solver.reason_unknown() or "unknown", _spent(solver)


def _value(model, var) -> tuple[sp.Rational, bool]:
    """A variable's value in a z3 model as a Rational, and whether it is exact."""
    v = model.eval(var, model_completion=True)
    if z3.is_algebraic_value(v):
        v = v.approx(DIGITS)
        return sp.Rational(v.numerator_as_long(), v.denominator_as_long()), False
    return sp.Rational(v.numerator_as_long(), v.denominator_as_long()), True


MAX_DECADE = 12
"""Largest power of ten a canonical witness value is searched up to (10**12)."""
MAX_DIGITS = 15
"""Most significant decimal digits a canonical witness value is searched with."""
SHRINK_BUDGET = 10
"""Queries of the shrinking of one witness that may run out of their budget before it
gives up (each spends a whole budget; counted, not timed, so that the witness is the same
under any load)."""


class _Shrink:
    """The canonical witness of a satisfiable query (see :func:`solve`)."""

    def __init__(self, enc: Encoder, constraints: list, model, timeout: float):
        self.enc, self.model, self.first = enc, model, model
        self.constraints = list(constraints)
        self.pinned = list(constraints)   # the constraints with the pins substituted
        self.pins: list[tuple] = []
        self.timeout = timeout
        self.unknowns = 0
        self.exact = True
        self.canonical = True
        self.queries = 0

    def feasible(self, extra: list) -> bool:
        """Whether the pins so far and ``extra`` can hold together; keeps the model."""
        if self.unknowns >= SHRINK_BUDGET:
            self.canonical = False
            return False
        self.queries += 1
        status, model, _, _ = _check(self.enc, self.pinned + extra, self.timeout)
        if status == "sat":
            self.model = model
            return True
        if status == "unknown":
            self.canonical = False
            self.unknowns += 1
        return False

    def holds(self, extra: list) -> bool:
        """Whether the current model (one of the pins so far) already satisfies ``extra``,
        so that no query is needed."""
        if self.model is None:
            return False
        return all(z3.is_true(self.model.eval(c, model_completion=True)) for c in extra)

    def possible(self, extra: list) -> bool:
        return self.holds(extra) or self.feasible(extra)

    def run(self) -> dict[sp.Symbol, sp.Rational]:
        out: dict[sp.Symbol, sp.Rational] = {}
        symbols = list(self.enc.symbols)
        for k, s in enumerate(symbols):
            var = self.enc.vars[s]
            if k == 0 or out[symbols[k - 1]] != 0:
                rest = [self.enc.vars[r] == 0 for r in symbols[k:]]
                if self.possible(rest):   # every later variable can be 0 at once
                    out.update({r: sp.Integer(0) for r in symbols[k:]})
                    return out
            value = self.simplest(var)
            out[s] = value
            if not self.exact:  # an irrational value cannot be pinned: z3's for the rest
                out.update({r: _value(self.model, self.enc.vars[r])[0] for r in symbols[k:]})
                return out
            self.pin(var, value)
        return out

    def pin(self, var, value: sp.Rational) -> None:
        """Fix ``var``: substituted into the constraints, which z3 then simplifies."""
        if not self.holds([var == _real(value, self.enc.ctx)]):
            self.model = None  # the last model was of another side: it is no model now
        self.pins.append((var, _real(value, self.enc.ctx)))
        self.pinned = [z3.simplify(z3.substitute(c, *self.pins)) for c in self.constraints]
        self.pinned.append(var == self.pins[-1][1])  # the model keeps its value

    def simplest(self, var) -> sp.Rational:
        """The simplest value ``var`` can take with the pins so far (see :func:`solve`)."""
        ctx = self.enc.ctx
        if self.possible([var == 0]):
            return sp.Integer(0)
        if self.model is None and not self.feasible([]):
            return self.give_up(var)
        current, exact = _value(self.model, var)
        if exact and not self.feasible([var != _real(current, ctx)]):
            if self.holds([var == _real(current, ctx)]) or self.possible(
                    [var == _real(current, ctx)]):
                return current  # the only value it can take
        found = []
        for sign in (1, -1):
            side = var if sign > 0 else -var
            if self.possible([side > 0]):
                hit = self.decimal(side)
                if hit is not None:
                    found.append((hit[1], abs(hit[0]), -sign, sign * hit[0]))
        if found:
            return min(found)[3]
        return self.give_up(var)

    def give_up(self, var) -> sp.Rational:
        """z3's value for ``var`` (the shrinking could not decide a simpler one)."""
        self.canonical = False
        if self.model is None:
            self.feasible([])
        if self.model is None:  # even the pins so far timed out: keep the first model
            self.model = self.first
        current, exact = _value(self.model, var)
        self.exact = self.exact and exact
        return current

    def decimal(self, u) -> tuple[sp.Rational, int] | None:
        """The first short decimal ``u`` can take going up from 0 (``u > 0`` is possible):
        the smallest ``10**k`` with a value in ``(0, 10**k]``, then digit by digit the
        first cell ``(lo, lo + j*step]`` that holds a value, until its upper end is one."""
        ctx = self.enc.ctx
        for k in range(MAX_DECADE + 1):
            if self.possible([u > 0, u <= _real(sp.Integer(10) ** k, ctx)]):
                break
        else:
            return None
        lo, step = sp.Integer(0), sp.Integer(10) ** k
        hi = step
        for digits in range(MAX_DIGITS + 1):
            if self.possible([u == _real(hi, ctx)]):
                return hi, max(0, digits - k)
            step = step / 10
            a, b = 0, 10     # (lo, lo + a*step] holds no value, (lo, lo + b*step] does
            seen = self.model.eval(u, model_completion=True)
            if z3.is_rational_value(seen):  # the model's value bounds the search (a
                known = sp.Rational(seen.numerator_as_long(), seen.denominator_as_long())
                if lo < known <= hi:        # shortcut: the result is the same)
                    b = min(b, int(sp.ceiling((known - lo) / step)))
            while b - a > 1:
                j = (a + b) // 2
                if self.possible([u > _real(lo, ctx), u <= _real(lo + j * step, ctx)]):
                    b = j
                else:
                    a = j
            lo, hi = lo + a * step, lo + b * step
        return None


def solve(enc: Encoder, constraints: Sequence[z3.BoolRef], *,
          timeout: float, canonical: bool = True,
          hint: Sequence[z3.BoolRef] = ()) -> SatResult:
    """Check the conjunction of ``constraints`` with a budget of ``timeout`` seconds
    (counted in z3's resource units: :func:`budget`).

    A satisfiable query's model is made *canonical*: it depends on the constraints alone,
    not on which model z3 (of whichever version, with whichever seed) found first. The
    variables are fixed one after the other in their declared order, each to the
    simplest value it can take given those before it:

    1. ``0`` (and every later variable ``0`` too, when that is possible at once);
    2. else the only value it can take, when it is forced;
    3. else the first short decimal going away from 0 on either side: the fewest digits
       after the decimal point, then the smallest magnitude, then the positive one. It
       is found by interval queries (``0 < x <= 10**k``, then digit by digit), each a
       question about the constraints, never about a model.

    ``hint`` are constraints the first query adds when they can hold (they steer z3 to
    another first model): a canonical result does not depend on them.

    Every value is an exact rational and the final state satisfies all constraints.
    Where a query times out, or a variable can only take irrational values, the value is
    z3's (or its 30-digit approximation, ``exact`` then False) and the result may differ
    between solver versions.

    Raises
    ------
    ModelError
        If ``timeout`` is not positive.
    """
    if not timeout > 0:
        raise ModelError(f"timeout must be positive, got {timeout!r}")
    constraints = list(constraints)
    status = "unknown"
    if hint:
        status, model, reason, _ = _check(enc, constraints + list(hint), timeout)
    if status != "sat":
        status, model, reason, _ = _check(enc, constraints, timeout)
    if status != "sat":
        log.debug("query %s (%s)", status, reason)
        return SatResult(status, reason=reason)
    if not canonical:
        values = {s: _value(model, v) for s, v in enc.vars.items()}
        return SatResult("sat", MappingProxyType({s: v for s, (v, _) in values.items()}),
                         exact=all(e for _, e in values.values()))
    shrink = _Shrink(enc, constraints, model, timeout)
    values = shrink.run()
    if not shrink.canonical:
        log.info("witness not canonical (a query timed out or a value is irrational)")
    return SatResult("sat", MappingProxyType(values), exact=shrink.exact)
