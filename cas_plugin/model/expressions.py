"""Whitelisted parsing of expression strings into SymPy expressions.

Model files are user input, so their expressions are never given to ``eval``,
``sympify`` or ``parse_expr``.  Python's :mod:`ast` parses the text and only a
small set of node types is accepted: numbers, declared symbols, ``+ - * / **``
with non-negative integer exponents, ``sin``/``cos`` of declared angles,
``sqrt`` and parentheses.  The tree is then built into SymPy objects directly.
"""

from __future__ import annotations

import ast
import math
import unicodedata
import warnings
from fractions import Fraction
from typing import Mapping

import sympy

from cas_plugin.errors import ExpressionError

__all__ = ["MAX_DEGREE", "MAX_NUMBER_BITS", "MAX_TERMS", "expansion_size", "parse_expression"]

MAX_LENGTH = 20_000
MAX_EXPONENT = 64
MAX_DEPTH = 200
MAX_DECIMAL_EXPONENT = 400
MAX_DEGREE = 256
"""Largest total degree of an expression once definitions are substituted and powers expanded."""
MAX_TERMS = 20_000
"""Largest number of terms an expression may expand to (an upper bound, estimated before
expanding: ``(a1 + ... + ak)**n`` has at most ``C(n+k-1, k-1)`` terms)."""
MAX_NUMBER_BITS = 4096
"""Largest size in bits of a number computed from a power of constants (``9**64**...``)."""
_SATURATE = 1 << 62
_FUNCTIONS = ("sin", "cos", "sqrt")
_ALLOWED = (
    "numbers, declared symbols, + - * / ** (non-negative integer exponents), "
    "sin(angle), cos(angle), sqrt(number), parentheses"
)


def parse_expression(
    text,
    symbols: Mapping[str, sympy.Symbol],
    angles=(),
    definitions: Mapping[str, sympy.Expr] | None = None,
    *,
    path=None,
    field=None,
    rational: bool = False,
) -> sympy.Expr:
    """Parse ``text`` into a SymPy expression using a whitelist grammar.

    Parameters
    ----------
    text : str or sympy.Expr
        The expression, in Python syntax (a SymPy expression is printed and parsed the same
        way).
    symbols : mapping of str to sympy.Symbol
        Declared names (parameters and sensors).
    angles : iterable of str
        The names allowed inside ``sin``/``cos``.
    definitions : mapping of str to sympy.Expr, optional
        Named sub-expressions that may be used like symbols.
    path, field : optional
        Where the text came from, for error messages.
    rational : bool
        Allow division by non-constant expressions (rational functions).  Only for text the
        engine generated itself; model files are polynomial.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ExpressionError
        If the text uses anything outside the whitelist.

    Examples
    --------
    >>> import sympy
    >>> p, t = sympy.symbols("p theta")
    >>> parse_expression("p*cos(theta) + 1/2", {"p": p, "theta": t}, ["theta"])
    p*cos(theta) + 1/2
    """
    where = {"path": path, "field": field}
    if isinstance(text, sympy.Basic):
        # a SymPy expression from the Python API: printed, then held to the same whitelist
        # (never trusted as built: it could hold any function or an undeclared symbol)
        text = sympy.sstr(text)
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        raise ExpressionError(
            "an expression must be a string or a number", value=text,
            hint=f"allowed: {_ALLOWED}", **where)
    text = str(text)
    if not text.isascii():
        _refuse_non_ascii(text, where)
    if not text.strip():
        raise ExpressionError("empty expression", value=text,
                              hint="write an expression such as 'p1*x - p2'", **where)
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_LENGTH} characters",
                              value=text[:60] + "...", **where)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SyntaxWarning)  # e.g. "1x": we report our own error
            tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        column = f" at column {exc.offset}" if exc.offset else ""
        raise ExpressionError(f"syntax error{column}", value=text,
                              hint=f"allowed: {_ALLOWED}", **where) from None
    except (RecursionError, MemoryError):
        raise ExpressionError(f"expression nested deeper than {MAX_DEPTH} levels",
                              value=text[:60] + "...", **where) from None
    builder = _Builder(text, dict(symbols), frozenset(angles), dict(definitions or {}), where,
                       rational)
    try:
        expr = builder.build(tree.body, 0)
    except RecursionError:
        raise ExpressionError(f"expression nested deeper than {MAX_DEPTH} levels",
                              value=text[:60] + "...", **where) from None
    if not rational:  # engine-generated text (Singular's output) is not bounded
        _check_size(expr, text, where)
    return expr


def _refuse_non_ascii(text: str, where) -> None:
    """Python's parser NFKC-folds identifiers (``ｘ`` reads as ``x``): expressions are ASCII."""
    index, char = next((i, c) for i, c in enumerate(text) if not c.isascii())
    folded = unicodedata.normalize("NFKC", char)
    name = unicodedata.name(char, "unnamed")
    reading = f", which Python would silently read as {folded!r}" if folded != char else ""
    raise ExpressionError(
        f"non-ASCII character {char!r} (U+{ord(char):04X} {name}) at column {index + 1}{reading}",
        value=text, hint="write expressions in ASCII (names of sensors, parameters and "
                         "functions are ASCII)", **where)


def expansion_size(expr, memo=None) -> tuple[int, int]:
    """``(degree, terms)``: upper bounds of the total degree and the number of terms of ``expr``
    expanded, computed on the unexpanded tree (sin/cos count as variables).

    >>> import sympy
    >>> x, y = sympy.symbols("x y")
    >>> expansion_size((x + y + 1)**3 * x)
    (4, 10)
    """
    memo = {} if memo is None else memo
    if expr in memo:
        return memo[expr]
    if expr.is_Number:
        size = (0, 1)
    elif expr.is_Symbol:
        size = (1, 1)
    elif expr.is_Add:
        parts = [expansion_size(a, memo) for a in expr.args]
        size = (max(d for d, _ in parts), min(_SATURATE, sum(t for _, t in parts)))
    elif expr.is_Mul:
        degree, terms = 0, 1
        for a in expr.args:
            d, t = expansion_size(a, memo)
            degree, terms = min(_SATURATE, degree + d), min(_SATURATE, terms * t)
        size = (degree, terms)
    elif expr.is_Pow and expr.exp.is_Integer:
        d, t = expansion_size(expr.base, memo)
        n = abs(int(expr.exp))
        if t == 1:
            terms = 1
        elif t > MAX_TERMS or n > 4 * MAX_DEGREE:
            terms = _SATURATE
        else:
            terms = min(_SATURATE, math.comb(n + t - 1, t - 1))
        size = (min(_SATURATE, d * n), terms)
    else:  # sin, cos (polynomial variables of the engine) or a power of a number
        size = (1, 1)
    memo[expr] = size
    return size


def _check_size(expr, text, where) -> None:
    degree, terms = expansion_size(expr)
    if degree > MAX_DEGREE:
        raise ExpressionError(
            f"the expression has degree {degree if degree < _SATURATE else 'beyond 2**62'} once "
            f"expanded, above the limit of {MAX_DEGREE}", value=text,
            hint="cas_plugin.model.expressions.MAX_DEGREE limits the degree (definitions are "
                 "substituted)", **where)
    if terms > MAX_TERMS:
        shown = f"up to {terms}" if terms < _SATURATE else "more than 2**62"
        raise ExpressionError(
            f"the expression expands to {shown} terms, above the limit of {MAX_TERMS}",
            value=text, hint="cas_plugin.model.expressions.MAX_TERMS limits the expanded size "
                             "(estimated before expanding; definitions are substituted)", **where)


class _Builder:
    def __init__(self, text, symbols, angles, definitions, where, rational=False):
        self.rational = rational
        self.text = text
        self.symbols = symbols
        self.angles = angles
        self.definitions = definitions
        self.where = where

    def fail(self, message, node=None, hint=f"allowed: {_ALLOWED}"):
        fragment = self.text
        if node is not None:
            fragment = ast.get_source_segment(self.text.strip(), node) or self.text
        raise ExpressionError(message, value=fragment, hint=hint, **self.where)

    def build(self, node, depth):
        if depth > MAX_DEPTH:
            self.fail(f"expression nested deeper than {MAX_DEPTH} levels", node)
        method = getattr(self, "visit_" + type(node).__name__, None)
        if method is None:
            self.fail(f"{type(node).__name__} is not allowed in an expression", node)
        return method(node, depth + 1)

    def visit_Constant(self, node, depth):
        value = node.value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(f"constant of type {type(value).__name__} is not allowed", node)
        if isinstance(value, float):
            # exact decimal value of the literal as written, never the binary float
            literal = ast.get_source_segment(self.text.strip(), node) or repr(value)
            mantissa, _, exponent = literal.lower().partition("e")
            if exponent and abs(int(exponent)) > MAX_DECIMAL_EXPONENT:
                self.fail("number too large", node,
                          hint=f"decimal exponents are limited to +-{MAX_DECIMAL_EXPONENT}")
            frac = Fraction(literal)
            return sympy.Rational(frac.numerator, frac.denominator)
        return sympy.Integer(value)

    def visit_Name(self, node, depth):
        name = node.id
        if name in self.definitions:
            return self.definitions[name]
        if name in self.symbols:
            return self.symbols[name]
        if name in _FUNCTIONS:
            self.fail(f"function {name} used without an argument", node)
        declared = ", ".join(sorted(self.symbols)) or "none"
        self.fail(f"unknown symbol {name!r}", node,
                  hint=f"declare it under 'parameters' or 'sensors' (declared: {declared})")

    def visit_UnaryOp(self, node, depth):
        operand = self.build(node.operand, depth)
        if isinstance(node.op, ast.USub):
            return -operand
        if isinstance(node.op, ast.UAdd):
            return operand
        self.fail(f"operator {type(node.op).__name__} is not allowed", node)

    def visit_BinOp(self, node, depth):
        op = node.op
        if isinstance(op, ast.Pow):
            return self._power(node, depth)
        left = self.build(node.left, depth)
        right = self.build(node.right, depth)
        if isinstance(op, ast.Add):
            return left + right
        if isinstance(op, ast.Sub):
            return left - right
        if isinstance(op, ast.Mult):
            return left * right
        if isinstance(op, ast.Div):
            if not right.is_number and not self.rational:
                self.fail("division by a non-constant expression makes the model non-polynomial",
                          node, hint="multiply the equation through by the denominator")
            if right == 0:
                self.fail("division by zero", node)
            return left / right
        self.fail(f"operator {type(op).__name__} is not allowed", node)

    def _power(self, node, depth):
        exponent = node.right
        if isinstance(exponent, ast.UnaryOp) and isinstance(exponent.op, ast.USub):
            self.fail("negative exponents make the model non-polynomial", node,
                      hint="use a non-negative integer exponent")
        if not isinstance(exponent, ast.Constant) or isinstance(exponent.value, bool):
            self.fail("the exponent must be an integer literal", node,
                      hint="use a non-negative integer exponent such as x**2")
        if isinstance(exponent.value, float):
            self.fail("float exponents are not allowed", node,
                      hint="use a non-negative integer exponent such as x**2")
        if not isinstance(exponent.value, int) or exponent.value < 0:
            self.fail("the exponent must be a non-negative integer", node)
        if exponent.value > MAX_EXPONENT:
            self.fail(f"exponent larger than {MAX_EXPONENT}", node)
        base = self.build(node.left, depth)
        if base.is_Rational:
            bits = max(abs(base.p).bit_length(), base.q.bit_length()) * exponent.value
            if bits > MAX_NUMBER_BITS:
                self.fail(f"the power is a number of about {bits} bits, above the limit of "
                          f"{MAX_NUMBER_BITS}", node,
                          hint="cas_plugin.model.expressions.MAX_NUMBER_BITS limits constants")
        return base ** exponent.value

    def visit_Call(self, node, depth):
        func = node.func
        if not isinstance(func, ast.Name) or func.id not in _FUNCTIONS:
            name = func.id if isinstance(func, ast.Name) else ast.get_source_segment(
                self.text.strip(), func)
            self.fail(f"function {name!s} is not allowed", node,
                      hint="the only functions are sin(angle), cos(angle) and sqrt(number)")
        if node.keywords or len(node.args) != 1:
            self.fail(f"{func.id}() takes exactly one positional argument", node)
        (arg,) = node.args
        if func.id == "sqrt":
            return self._sqrt(node, arg, depth)
        if not isinstance(arg, ast.Name) or arg.id not in self.angles:
            shown = ast.get_source_segment(self.text.strip(), arg)
            angles = ", ".join(sorted(self.angles)) or "none"
            self.fail(f"{func.id}() of {shown!s}, which is not a declared angle", node,
                      hint=f"{func.id}() takes a sensor listed under 'angles' (declared angles: {angles})")
        angle = self.symbols[arg.id]
        return sympy.sin(angle) if func.id == "sin" else sympy.cos(angle)

    def _sqrt(self, node, arg, depth):
        value = self.build(arg, depth)
        if not value.is_Rational:
            self.fail("sqrt() takes a number", node,
                      hint="write sqrt of a rational constant; for a square root of an "
                           "expression add a parameter r with the constraint r**2 - (...)")
        if value < 0:
            self.fail("sqrt() of a negative number", node)
        root = sympy.sqrt(value)
        if not root.is_Rational:
            self.fail("sqrt() of a number that is not a rational square", node,
                      hint="the engine computes over the rationals; declare a parameter r "
                           "with the constraint r**2 - value and list it under 'known'")
        return root
