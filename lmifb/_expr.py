"""Safe arithmetic expressions for design.json matrix entries and nonlinear plant models.

Equation numbers refer to the paper in ``../shared/paper/``. Expressions are parsed with :mod:`ast` and
only this grammar is accepted: numbers, names (parameters, or ``x1..xn``/``u1..um``/``w1..wp`` in
simulation models), ``+ - * / **``, unary ``+``/``-``, parentheses, calls of ``sqrt sin cos exp`` with one
argument, and the constant ``pi``. There is no ``eval``: the tree is compiled into nested Python closures.
Limits guard against hostile input: expression length, tree depth and exponent size.
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

MAX_LENGTH = 2000
MAX_DEPTH = 50
MAX_EXPONENT = 64.0
MAX_MAGNITUDE = 1e300

_FUNCTIONS: dict[str, Callable[[Any], Any]] = {
    "sqrt": np.sqrt, "sin": np.sin, "cos": np.cos, "exp": np.exp,
}
_CONSTANTS = {"pi": math.pi}
_BINARY = {
    ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b, ast.Div: lambda a, b: a / b,
}


class ExpressionError(ValueError):
    """An expression is outside the grammar or cannot be evaluated; the message says why."""


def _depth(node: ast.AST) -> int:
    stack = [(node, 1)]
    deepest = 0
    while stack:
        cur, d = stack.pop()
        deepest = max(deepest, d)
        if d > MAX_DEPTH:
            return d
        stack.extend((child, d + 1) for child in ast.iter_child_nodes(cur))
    return deepest


def _power(a: Any, b: Any) -> Any:
    if np.any(np.abs(b) > MAX_EXPONENT):
        raise ExpressionError(f"exponent {b} is too large (|exponent| <= {MAX_EXPONENT:g})")
    return a ** b


def _by_name(ident: str) -> Callable[[Any], Any]:
    return lambda env: env[ident]


def _compile(node: ast.AST, names: frozenset[str] | Mapping[str, int],
             lookup: Callable[[str], Callable[[Any], Any]] = _by_name) -> Callable[[Any], Any]:
    """Nested closures for ``node``; a name is read from the environment by ``lookup(name)`` (by
    key from a mapping, or by position from a sequence: :func:`compile_vector`)."""
    if isinstance(node, ast.Expression):
        return _compile(node.body, names, lookup)
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise ExpressionError(f"only numbers are allowed, not {node.value!r}")
        try:
            value = float(node.value)
        except OverflowError:
            raise ExpressionError(f"the number {str(node.value)[:20]}... is too large") from None
        if not math.isfinite(value):
            raise ExpressionError("number is not finite")
        return lambda env: value
    if isinstance(node, ast.Name):
        ident = node.id
        if ident in _CONSTANTS:
            const = _CONSTANTS[ident]
            return lambda env: const
        if ident not in names:
            raise ExpressionError(f"unknown name '{ident}'")
        return lookup(ident)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        inner = _compile(node.operand, names, lookup)
        if isinstance(node.op, ast.USub):
            return lambda env: -inner(env)
        return inner
    if isinstance(node, ast.BinOp) and (type(node.op) in _BINARY or isinstance(node.op, ast.Pow)):
        left, right = _compile(node.left, names, lookup), _compile(node.right, names, lookup)
        if isinstance(node.op, ast.Pow):
            return lambda env: _power(left(env), right(env))
        op = _BINARY[type(node.op)]
        return lambda env: op(left(env), right(env))
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in _FUNCTIONS:
            shown = node.func.id if isinstance(node.func, ast.Name) else "that expression"
            raise ExpressionError(f"calling {shown!r} is not allowed (allowed: sqrt, sin, cos, exp)")
        if len(node.args) != 1 or node.keywords:
            raise ExpressionError(f"{node.func.id}() takes exactly one argument")
        fn, arg = _FUNCTIONS[node.func.id], _compile(node.args[0], names, lookup)
        return lambda env: fn(arg(env))
    if isinstance(node, ast.Attribute):
        raise ExpressionError("attribute access is not allowed")
    raise ExpressionError(f"'{type(node).__name__}' is not allowed in an expression")


class Expression:
    """A parsed, validated expression; call :meth:`evaluate` with a mapping of names to values."""

    __slots__ = ("source", "tree", "_fn", "names_used")

    def __init__(self, source: str, names: frozenset[str] | set[str]) -> None:
        if not isinstance(source, str):
            raise ExpressionError("expression must be a string")
        if len(source) > MAX_LENGTH:
            raise ExpressionError(f"expression is longer than {MAX_LENGTH} characters")
        if source.count("(") > MAX_DEPTH:
            raise ExpressionError(f"expression is nested deeper than {MAX_DEPTH} levels")
        try:
            tree = ast.parse(source.strip(), mode="eval")
        except (SyntaxError, ValueError, RecursionError, MemoryError):
            raise ExpressionError(f"cannot parse {source[:60]!r}") from None
        if _depth(tree) > MAX_DEPTH:
            raise ExpressionError(f"expression is nested deeper than {MAX_DEPTH} levels")
        self.source = source
        self.tree: ast.AST = tree.body   # for the affinity analysis (lmifb._affinity)
        self._fn = _compile(tree, frozenset(names))
        self.names_used = names_in(tree)

    def evaluate(self, env: Mapping[str, Any]) -> Any:
        """Value for ``env`` (floats or numpy arrays, broadcast); raises ExpressionError if not finite."""
        return _checked(self._fn, env, self.source)


def _checked(fn: Callable[[Mapping[str, Any]], Any], env: Mapping[str, Any], source: str) -> Any:
    try:
        with np.errstate(all="raise"):
            value = fn(env)
    except (FloatingPointError, ZeroDivisionError, OverflowError):
        raise ExpressionError(f"{source!r} cannot be evaluated (division by zero or overflow)") from None
    except ExpressionError as exc:   # name the entry: "exponent ... is too large" alone does not
        raise ExpressionError(f"{source!r}: {exc}") from None
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)) or np.any(np.abs(arr) > MAX_MAGNITUDE):
        raise ExpressionError(f"{source!r} does not evaluate to a finite number")
    return value


def names_in(node: ast.AST) -> frozenset[str]:
    """The names a (sub)tree uses, without the constant ``pi`` and the function names."""
    return frozenset(n.id for n in ast.walk(node)
                     if isinstance(n, ast.Name) and n.id not in _CONSTANTS and n.id not in _FUNCTIONS)


def compile_vector(expressions: Sequence[Expression], order: Sequence[str]
                   ) -> Callable[[Sequence[Any]], list[float]]:
    """One function for several expressions whose names are read by position, ``order[i]`` from
    ``values[i]`` (a later duplicate in ``order`` wins, as in a ``dict`` built from it).

    The closures are those of :meth:`Expression.evaluate` with a list in place of a mapping, so every
    value is the same double; the floating-point checks run once per call instead of once per
    expression. When any value fails them, or anything raises, the expressions are evaluated again one
    by one with :meth:`Expression.evaluate`, which raises exactly its own error.
    """
    index = {name: i for i, name in enumerate(order)}
    fns = [_compile(e.tree, index, lambda ident: operator.itemgetter(index[ident])) for e in expressions]

    def evaluate(values: Sequence[Any]) -> list[float]:
        try:
            with np.errstate(all="raise"):
                out = [float(fn(values)) for fn in fns]
            if all(math.isfinite(v) and abs(v) <= MAX_MAGNITUDE for v in out):
                return out
        except Exception:       # noqa: BLE001 -- re-raised below by the one-by-one evaluation
            pass
        env = dict(zip(order, values, strict=True))
        return [float(e.evaluate(env)) for e in expressions]

    return evaluate


def evaluate_node(node: ast.AST, env: Mapping[str, float]) -> float:
    """Float value of a sub-tree of a parsed :class:`Expression` (names from ``env``), with the same
    checks as :meth:`Expression.evaluate`; the message shows the sub-expression."""
    return float(_checked(_compile(node, frozenset(env)), env, ast.unparse(node)))


def parse_entry(value: Any, names: frozenset[str] | set[str]) -> Expression | float:
    """A matrix entry: a finite number stays a float; a string is parsed as an :class:`Expression`."""
    if isinstance(value, bool):
        raise ExpressionError("true/false is not a number")
    if isinstance(value, (int, float)):
        x = float(value)
        if not math.isfinite(x):
            raise ExpressionError("number is not finite")
        return x
    if isinstance(value, str):
        return Expression(value, names)
    raise ExpressionError(f"expected a number or an expression string, got {type(value).__name__}")
