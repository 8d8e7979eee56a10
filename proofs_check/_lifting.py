"""Exact multi-affinity analysis of the plant expressions and the lifting of what is not multi-affine.

The checker's own implementation (lmifb has another one; the two are written independently on purpose).
An entry of the plant matrices is *multi-affine* in the interval parameters iff it is a polynomial of
degree at most 1 in each parameter separately (products of distinct parameters are allowed). The
decision is made on the expression tree, never by sampling. Walking each tree bottom-up:

* a sub-expression that uses no interval parameter is a constant (enclosed by interval arithmetic);
* ``+``, ``-`` and unary signs keep multi-affinity; a product is multi-affine when no coordinate's
  degrees in the two factors add up to more than 1, otherwise the whole product is *lifted*;
* ``a / b`` with ``b`` constant is ``a`` times a constant; with ``b`` depending on parameters, ``1/(b)``
  is lifted and the node is ``a * (1/(b))`` (again subject to the product rule);
* ``a ** k`` with ``a`` depending on parameters is ``a`` for the literal ``k = 1``, ``1`` for ``k = 0``
  and lifted otherwise (so is ``c ** b`` with a parameter-dependent exponent); ``sqrt sin cos exp`` of a
  parameter-dependent argument are lifted.

A lifted sub-expression (an *atom*) becomes a new polytope coordinate whose range is a rigorous
interval enclosure (:mod:`proofs_check._interval`) of its values over the box; atoms are shared by
their canonical form (``ast.dump`` and the exact decimal each float literal spells, so that two
decimals with one binary64 value are two atoms), so ``ks/Ms``, ``bs/Ms`` and ``1/Ms`` all use the one
coordinate ``1/(Ms)``. The transformed entries are multi-affine in the coordinates, so for every parameter point
the plant is the multilinear interpolation of its values at the corners of the coordinate box: every
physical plant lies in the convex hull of those corner plants.
"""

from __future__ import annotations

import ast
from collections.abc import Mapping
from dataclasses import dataclass, field
from decimal import Decimal, InvalidOperation

from . import _interval as iv
from ._expr import ExpressionError, parse_expression
from ._interval import Interval, IntervalError

# A transformed tree: ("const", Interval) | ("coord", name) | ("add"|"sub"|"mul", a, b) | ("neg", a)
Tree = tuple


@dataclass
class Atom:
    """A lifted sub-expression: its coordinate name, readable text and enclosure over the box."""

    name: str
    text: str
    enclosure: Interval


def _literal(node: ast.Constant) -> float:
    """A numeric literal (the grammar admits only int and float constants)."""
    if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
        raise ExpressionError(f"only numeric literals are allowed, got {node.value!r}")
    try:
        return float(node.value)
    except OverflowError:
        raise IntervalError(f"the literal {str(node.value)[:20]}... is too large for binary64") from None


def _decimal_key(text: str) -> str:
    """The exact decimal a float literal spells, as ``digits e exponent`` with no leading or trailing
    zeros (``0.10`` and ``1e-1`` give one key; no rounding, and no power of ten is ever formed, so
    ``1e-999999999`` costs nothing)."""
    try:
        sign, digits, exponent = Decimal(text).as_tuple()
    except (InvalidOperation, ValueError):
        return "text:" + text
    if not isinstance(exponent, int):            # NaN / Infinity: not a Python literal
        return "text:" + text
    ds = "".join(map(str, digits)).lstrip("0")
    if not ds:
        return "0"
    stripped = ds.rstrip("0")
    return f"{'-' if sign else ''}{stripped}e{exponent + len(ds) - len(stripped)}"


def names_used(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


def enclose(node: ast.AST, env: Mapping[str, Interval]) -> Interval:
    """Interval enclosure of an expression tree with every name bound to an interval."""
    if isinstance(node, ast.Constant):
        _literal(node)                       # refuses what is not a number
        return Interval.decimal(node.value)  # type: ignore[arg-type]  # int or float, checked above
    if isinstance(node, ast.Name):
        if node.id in env:
            return env[node.id]
        if node.id == "pi":
            return iv.PI
        raise IntervalError(f"unknown name {node.id!r}")
    if isinstance(node, ast.UnaryOp):
        x = enclose(node.operand, env)
        return -x if isinstance(node.op, ast.USub) else x
    if isinstance(node, ast.BinOp):
        a, b = enclose(node.left, env), enclose(node.right, env)
        if isinstance(node.op, ast.Add):
            return a + b
        if isinstance(node.op, ast.Sub):
            return a - b
        if isinstance(node.op, ast.Mult):
            return a * b
        if isinstance(node.op, ast.Div):
            return a / b
        return iv.power(a, b)
    assert isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
    return iv.FUNCTIONS[node.func.id](enclose(node.args[0], env))


@dataclass
class Lifter:
    """Transforms expression trees into multi-affine trees over parameters and lifted atoms."""

    interval_names: tuple[str, ...]
    box: dict[str, Interval]          # every parameter (fixed ones as decimal points)
    atoms: dict[str, Atom] = field(default_factory=dict)   # canonical key -> atom

    _source: str = field(default="", init=False, repr=False)   # the text being transformed

    def transform(self, text: str) -> tuple[Tree, dict[str, int]]:
        self._source = text.strip()       # parse_expression parses the stripped text
        return self._walk(parse_expression(text))

    def _key(self, node: ast.expr) -> str:
        """The canonical form an atom is shared by: ``ast.dump``, which holds a float literal only as
        its binary64 value, plus the exact decimal each float literal spells. ``1e17`` and
        ``1.00000000000000001e17`` are one double but two reals; one coordinate for both would make
        ``sin(1e17 p) - sin(1.00000000000000001e17 p)`` identically zero."""
        spelled = []
        for sub in ast.walk(node):
            if isinstance(sub, ast.Constant) and type(sub.value) is float:
                text = ast.get_source_segment(self._source, sub)
                if text is None:
                    raise ExpressionError("a float literal without its source text")
                spelled.append(_decimal_key(text))
        return ast.dump(node) + "|" + ",".join(spelled)

    def _walk(self, node: ast.expr) -> tuple[Tree, dict[str, int]]:
        if not names_used(node) & set(self.interval_names):
            return ("const", enclose(node, self.box)), {}
        if isinstance(node, ast.Name):
            return ("coord", node.id), {node.id: 1}
        if isinstance(node, ast.UnaryOp):
            t, d = self._walk(node.operand)
            return (("neg", t) if isinstance(node.op, ast.USub) else t), d
        if isinstance(node, ast.BinOp):
            return self._binary(node)
        return self._lift(node, self._key(node), ast.unparse(node))

    def _binary(self, node: ast.BinOp) -> tuple[Tree, dict[str, int]]:
        op = node.op
        if isinstance(op, (ast.Add, ast.Sub)):
            (a, da), (b, db) = self._walk(node.left), self._walk(node.right)
            deg = {k: max(da.get(k, 0), db.get(k, 0)) for k in da.keys() | db.keys()}
            return ("add" if isinstance(op, ast.Add) else "sub", a, b), deg
        if isinstance(op, ast.Mult):
            return self._product(node, self._walk(node.left), self._walk(node.right))
        if isinstance(op, ast.Div):
            if not names_used(node.right) & set(self.interval_names):
                a, da = self._walk(node.left)
                return ("mul", a, ("const", Interval.point(1.0) / enclose(node.right, self.box))), da
            left = self._walk(node.left)       # left to right: the numerator's atoms come first
            recip = self._lift(node.right, "recip:" + self._key(node.right),
                               f"1/({ast.unparse(node.right)})", reciprocal=True)
            return self._product(node, left, recip)
        if isinstance(node.right, ast.Constant) and names_used(node.left) & set(self.interval_names):
            # only an integer literal is exact: 1.0000000000000001 is binary64 1.0 but names another
            # exponent (docs/proofs.md), so a float exponent is enclosed as the decimal it spells
            exact = type(node.right.value) is int
            if exact and _literal(node.right) == 1.0:
                return self._walk(node.left)
            if exact and _literal(node.right) == 0.0:
                return ("const", Interval.point(1.0)), {}
        return self._lift(node, self._key(node), ast.unparse(node))

    def _product(self, node: ast.expr, left: tuple[Tree, dict[str, int]],
                 right: tuple[Tree, dict[str, int]]) -> tuple[Tree, dict[str, int]]:
        (a, da), (b, db) = left, right
        deg = {k: da.get(k, 0) + db.get(k, 0) for k in da.keys() | db.keys()}
        if any(v > 1 for v in deg.values()):
            return self._lift(node, self._key(node), ast.unparse(node))
        return ("mul", a, b), deg

    def _lift(self, node: ast.expr, key: str, text: str, reciprocal: bool = False
              ) -> tuple[Tree, dict[str, int]]:
        if key not in self.atoms:
            value = enclose(node, self.box)
            if reciprocal:
                value = Interval.point(1.0) / value
            self.atoms[key] = Atom(name=f"@{len(self.atoms)}", text=text, enclosure=value)
        atom = self.atoms[key]
        return ("coord", atom.name), {atom.name: 1}


def coordinates_used(tree: Tree, out: set[str]) -> set[str]:
    """The coordinate names a transformed tree refers to."""
    if tree[0] == "coord":
        out.add(tree[1])
    elif tree[0] != "const":
        for child in tree[1:]:
            coordinates_used(child, out)
    return out


def evaluate_tree(tree: Tree, values: Mapping[str, Interval]) -> Interval:
    """Interval value of a transformed tree at given coordinate values."""
    kind = tree[0]
    if kind == "const":
        return tree[1]
    if kind == "coord":
        return values[tree[1]]
    if kind == "neg":
        return -evaluate_tree(tree[1], values)
    a, b = evaluate_tree(tree[1], values), evaluate_tree(tree[2], values)
    return a + b if kind == "add" else (a - b if kind == "sub" else a * b)


__all__ = ["Atom", "Lifter", "coordinates_used", "enclose", "evaluate_tree", "names_used"]
