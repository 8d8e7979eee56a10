"""The checker's own safe evaluator for the matrix-entry expressions of ``plant.parametric``.

Independent of ``lmifb`` on purpose (two implementations of the same small grammar catch each other's
bugs). Equation numbers refer to the paper in ``../shared/paper/``; the expressions describe the entries of
the plant matrices of Eq. (1)-(3) as functions of the physical parameters.

Grammar (docs/results-format.md): numbers, parameter names, ``+ - * / **``, unary ``+``/``-``,
parentheses, the functions ``sqrt sin cos exp`` and the constant ``pi``. The string is parsed with
:mod:`ast` and walked node by node; nothing is ever passed to ``eval``/``exec``. Evaluation is vectorized:
each name is bound to a numpy array of parameter values (one entry per grid point) and the result has the
broadcast shape.

Limits: at most :data:`MAX_LENGTH` characters, :data:`MAX_DEPTH` nested nodes and integer-valued
exponents of magnitude at most :data:`MAX_EXPONENT` when the exponent is a literal (non-literal exponents
are evaluated by numpy's ``power``; their size is bounded by the data).
"""

from __future__ import annotations

import ast
import math
from collections.abc import Mapping
from typing import cast

import numpy as np

MAX_LENGTH = 2000
MAX_DEPTH = 60
MAX_EXPONENT = 64

_FUNCTIONS = {"sqrt": np.sqrt, "sin": np.sin, "cos": np.cos, "exp": np.exp}
_CONSTANTS = {"pi": math.pi}
_BINARY = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide,
           ast.Pow: np.power}


class ExpressionError(ValueError):
    """An expression is not in the allowed grammar, too large, or names an unknown parameter."""


def parse_expression(text: str) -> ast.expr:
    """Parse ``text`` into an :mod:`ast` expression after checking its length and grammar.

    Raises
    ------
    ExpressionError
        If ``text`` is too long, not a single expression, or uses a construct outside the grammar.
    """
    if not isinstance(text, str):
        raise ExpressionError(f"expression must be a string, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_LENGTH} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(f"cannot parse {text!r}: {exc.msg}") from None
    _validate(tree.body, 0)
    return tree.body


def _validate(node: ast.AST, depth: int) -> None:
    if depth > MAX_DEPTH:
        raise ExpressionError(f"expression nested deeper than {MAX_DEPTH}")
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise ExpressionError(f"only numeric literals are allowed, got {node.value!r}")
    elif isinstance(node, ast.Name):
        pass
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
        _validate(node.operand, depth + 1)
    elif isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        if isinstance(node.op, ast.Pow) and isinstance(node.right, ast.Constant):
            if abs(float(cast(float, node.right.value))) > MAX_EXPONENT:
                raise ExpressionError(f"exponent {node.right.value!r} exceeds {MAX_EXPONENT}")
        _validate(node.left, depth + 1)
        _validate(node.right, depth + 1)
    elif isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in _FUNCTIONS:
            raise ExpressionError("only the functions sqrt, sin, cos, exp may be called")
        if len(node.args) != 1 or node.keywords:
            raise ExpressionError(f"{node.func.id} takes exactly one positional argument")
        _validate(node.args[0], depth + 1)
    else:
        raise ExpressionError(f"construct not allowed in expressions: {type(node).__name__}")


def _evaluate(node: ast.expr, names: Mapping[str, np.ndarray]) -> np.ndarray:
    if isinstance(node, ast.Constant):
        return np.asarray(float(cast(float, node.value)))   # numeric: checked by _validate
    if isinstance(node, ast.Name):
        if node.id in names:
            return np.asarray(names[node.id], dtype=float)
        if node.id in _CONSTANTS:
            return np.asarray(_CONSTANTS[node.id])
        raise ExpressionError(f"unknown name {node.id!r}")
    if isinstance(node, ast.UnaryOp):
        value = _evaluate(node.operand, names)
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.BinOp):
        left, right = _evaluate(node.left, names), _evaluate(node.right, names)
        return _BINARY[type(node.op)](left, right)
    assert isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
    return _FUNCTIONS[node.func.id](_evaluate(node.args[0], names))


def evaluate(text: str, names: Mapping[str, np.ndarray | float]) -> np.ndarray:
    """Evaluate one expression with every name bound to a scalar or an array of values.

    Parameters
    ----------
    text
        The expression string.
    names
        Parameter name -> value(s). Arrays broadcast against each other.

    Returns
    -------
    numpy.ndarray
        The value(s), float, with the broadcast shape of the inputs.

    Raises
    ------
    ExpressionError
        On a grammar violation, an unknown name, or a non-finite result.
    """
    arrays = {k: np.asarray(v, dtype=float) for k, v in names.items()}
    with np.errstate(all="ignore"):
        value = _evaluate(parse_expression(text), arrays)
    if not np.all(np.isfinite(value)):
        raise ExpressionError(f"expression {text!r} is not finite on the given parameter values")
    return np.asarray(value, dtype=float)


def evaluate_matrix(rows: list[list[str]], names: Mapping[str, np.ndarray], shape: tuple[int, int],
                    n_points: int) -> np.ndarray:
    """Evaluate a matrix of expression strings at ``n_points`` parameter points.

    Returns
    -------
    numpy.ndarray
        Array of shape ``(n_points, rows, cols)``.
    """
    out = np.zeros((n_points, *shape))
    if shape[0] == 0 or shape[1] == 0:
        return out
    if len(rows) != shape[0] or any(len(r) != shape[1] for r in rows):
        raise ExpressionError(f"expression matrix does not have shape {shape}")
    for i, row in enumerate(rows):
        for j, text in enumerate(row):
            out[:, i, j] = np.broadcast_to(evaluate(str(text), names), (n_points,))
    return out
