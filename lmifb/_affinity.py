"""Exact multi-affinity analysis of a parametric plant and its lifting to a polytope that holds the box.

Equation numbers refer to the paper in ``../shared/paper/``; the polytope is Eq. (3). This module's one
job: decide on the expression trees (no sampling) where the entries of ``A, B, H, C, D, G`` stop being
multi-affine in the interval parameters, replace each such sub-expression by a *lifted coordinate* whose
range is a rigorous enclosure over the parameter box (:mod:`lmifb._interval`), and give every entry as a
multi-affine function of the coordinates. The corners of the coordinate box are then vertices whose
convex hull contains every physical plant of the box (issue 10). ``proofs_check`` implements the same
rule independently.

The rule, bottom-up over each tree (matrices A, B, H, C, D, G, row-major):

1. a node that uses no interval parameter is a constant (evaluated, never lifted);
2. ``a + b``, ``a - b``, ``+a``, ``-a`` keep multi-affinity;
3. ``a * b`` is lifted whole when some coordinate has degree 1 in both factors;
4. ``a / b``: ``b`` constant -> ``a`` times ``1/b``; otherwise ``1/(b)`` is a lifted atom (key
   ``"recip:"`` and the key of ``b``) and the node is the product ``a * atom`` (rule 3);
5. ``a ** 1`` is ``a``, ``a ** 0`` is 1 (integer literal exponents); any other power that uses an interval
   parameter is lifted whole;
6. ``sqrt sin cos exp`` of a non-constant argument are lifted whole.

Atoms are keyed by ``ast.dump`` of their sub-tree and the exact decimal each of its float literals
spells (two decimals with one double are two atoms), so ``ks/Ms``, ``bs/Ms`` and ``1/Ms`` share the atom
``1/(Ms)``. A lifted sub-tree is taken whole: atoms do not nest. Coordinates are the interval parameters
that still occur outside atoms (declaration order), then the atoms that occur in the transformed entries,
in the order they were created by the bottom-up walk (an atom created inside a product that was later
lifted whole, and used nowhere else, is not a coordinate).
"""

from __future__ import annotations

import ast
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation

from . import _interval
from ._expr import MAX_MAGNITUDE, Expression, ExpressionError, evaluate_node, names_in
from ._interval import Interval
from .errors import DesignFileError
from .model import MATRICES, Coordinate, Entry

Function = Callable[[Mapping[str, float]], float]


@dataclass(frozen=True)
class Atom:
    """A lifted sub-expression: ``node`` itself, or ``1/node`` when ``reciprocal``."""

    key: str
    node: ast.AST
    reciprocal: bool
    expression: str
    where: str            # JSON path of the entry where it first appeared


@dataclass(frozen=True)
class _Form:
    """A multi-affine function of the coordinates (degree 1 in each of ``variables``, 0 in the others)."""

    variables: frozenset[str]
    fn: Function


@dataclass(frozen=True)
class Lifting:
    """Every entry as a multi-affine function of the coordinates, and the coordinates (without ranges)."""

    entries: dict[str, list[list[Entry]]]
    parameters: tuple[str, ...]
    atoms: tuple[Atom, ...]

    @property
    def multi_affine(self) -> bool:
        """No entry needed a lifted coordinate: the box maps into the polytope exactly."""
        return not self.atoms


def _constant(value: float) -> _Form:
    return _Form(frozenset(), lambda env: value)


def _variable(key: str) -> _Form:
    return _Form(frozenset({key}), lambda env: env[key])


class _Names:
    """``names_in`` memoized per node (each sub-tree is asked once per ancestor otherwise)."""

    def __init__(self) -> None:
        self._cache: dict[int, frozenset[str]] = {}

    def __call__(self, node: ast.AST) -> frozenset[str]:
        found = self._cache.get(id(node))
        if found is None:
            found = (names_in(node) if isinstance(node, ast.Name)
                     else frozenset().union(*map(self, ast.iter_child_nodes(node))))
            self._cache[id(node)] = found
        return found


def _literal(node: ast.AST, value: int) -> bool:
    """An integer literal equal to ``value``: ``1.0000000000000001`` is the double 1.0 but another
    exponent (proofs_check reads only integer exponents as exact)."""
    return isinstance(node, ast.Constant) and type(node.value) is int and node.value == value


def _spelled(text: str) -> str:
    """The decimal a float literal spells, normalized exactly (digits without leading or trailing
    zeros, and the exponent): ``0.10`` and ``1e-1`` agree, ``1e17`` and ``1.00000000000000001e17``
    (one double) do not. No power of ten is formed, so a huge exponent costs nothing."""
    try:
        sign, digits, exponent = Decimal(text).as_tuple()
    except (InvalidOperation, ValueError):
        return text
    if not isinstance(exponent, int):
        return text
    body = "".join(str(d) for d in digits).lstrip("0")
    if not body:
        return "0"
    trimmed = body.rstrip("0")
    return ("-" if sign else "") + trimmed + "e" + str(exponent + len(body) - len(trimmed))


class _Analysis:
    """The bottom-up walk over one plant; ``atoms`` holds every atom created, in creation order."""

    def __init__(self, interval: Sequence[str], fixed: Mapping[str, float]) -> None:
        self.interval = frozenset(interval)
        self.fixed = dict(fixed)
        self.atoms: dict[str, Atom] = {}
        self.where = "$"
        self.source = ""           # the stripped text of the entry being walked (ast positions)
        self.names = _Names()      # the trees outlive the walk, so node ids are not reused

    def key(self, node: ast.AST) -> str:
        """An atom's key: ``ast.dump`` of its sub-tree (which holds a float literal only as its double)
        and the exact decimal of each float literal in it, in walk order."""
        spelled = [_spelled(ast.get_source_segment(self.source, sub) or repr(sub.value))
                   for sub in ast.walk(node)
                   if isinstance(sub, ast.Constant) and type(sub.value) is float]
        return ast.dump(node) + ("|" + ",".join(spelled) if spelled else "")

    def depends(self, node: ast.AST) -> bool:
        return bool(self.names(node) & self.interval)

    def form(self, node: ast.AST) -> _Form:
        """The multi-affine form of ``node`` (rules 1-6 of the module docstring)."""
        if not self.depends(node):
            return _constant(evaluate_node(node, self.fixed))                       # rule 1
        if isinstance(node, ast.Name):
            return _variable(node.id)
        if isinstance(node, ast.UnaryOp):                                            # rule 2
            inner = self.form(node.operand)
            if isinstance(node.op, ast.USub):
                return _Form(inner.variables, lambda env: -inner.fn(env))
            return inner
        if isinstance(node, ast.BinOp):
            return self._binary(node)
        return self._lift(node)                                                      # rule 6

    def _binary(self, node: ast.BinOp) -> _Form:
        if isinstance(node.op, (ast.Add, ast.Sub)):                                  # rule 2
            a, b = self.form(node.left), self.form(node.right)
            sign = 1.0 if isinstance(node.op, ast.Add) else -1.0
            return _Form(a.variables | b.variables, lambda env: a.fn(env) + sign * b.fn(env))
        if isinstance(node.op, ast.Mult):                                            # rule 3
            return self._product(node, self.form(node.left), self.form(node.right))
        if isinstance(node.op, ast.Div):                                             # rule 4
            return self._quotient(node)
        return self._power(node)                                                     # rule 5

    def _product(self, node: ast.AST, a: _Form, b: _Form) -> _Form:
        if a.variables & b.variables:
            return self._lift(node)
        return _Form(a.variables | b.variables, lambda env: a.fn(env) * b.fn(env))

    def _quotient(self, node: ast.BinOp) -> _Form:
        a = self.form(node.left)
        if not self.depends(node.right):
            c = evaluate_node(node.right, self.fixed)
            if c == 0.0:
                raise ExpressionError(f"division by zero: {ast.unparse(node.right)} = 0")
            return _Form(a.variables, lambda env: a.fn(env) / c)
        key = "recip:" + self.key(node.right)
        if key not in self.atoms:
            self.atoms[key] = Atom(key, node.right, True, f"1/({ast.unparse(node.right)})", self.where)
        return self._product(node, a, _variable(key))

    def _power(self, node: ast.BinOp) -> _Form:
        if self.depends(node.left) and _literal(node.right, 1):
            return self.form(node.left)
        if self.depends(node.left) and _literal(node.right, 0):
            return _constant(1.0)
        return self._lift(node)

    def _lift(self, node: ast.AST) -> _Form:
        key = self.key(node)
        if key not in self.atoms:
            self.atoms[key] = Atom(key, node, False, ast.unparse(node), self.where)
        return _variable(key)


def _entry_path(key: str, i: int, j: int) -> str:
    return f"$.plant.{key}[{i}][{j}]" if key in "ABH" else f"$.output.{key}[{i}][{j}]"


def lift_plant(compiled: Mapping[str, list[list[Expression | float]]], interval: Sequence[str],
               fixed: Mapping[str, float]) -> Lifting:
    """Analyse every entry (A, B, H, C, D, G, row-major) and return the :class:`Lifting`.

    Raises
    ------
    DesignFileError
        for every entry whose constant part cannot be evaluated (e.g. a division by a constant 0).
    """
    walk = _Analysis(interval, fixed)
    entries: dict[str, list[list[Entry]]] = {}
    used: set[str] = set()
    problems: list[tuple[str, str]] = []
    for key in (k for k in MATRICES if k in compiled):
        entries[key] = []
        for i, row in enumerate(compiled[key]):
            entries[key].append([])
            for j, entry in enumerate(row):
                walk.where = _entry_path(key, i, j)
                walk.source = "" if isinstance(entry, float) else entry.source.strip()
                try:
                    form = _constant(entry) if isinstance(entry, float) else walk.form(entry.tree)
                except ExpressionError as exc:
                    problems.append((walk.where, str(exc)))
                    form = _constant(0.0)
                used |= form.variables
                entries[key][-1].append(form.fn)
    if problems:
        raise DesignFileError(problems)
    return Lifting(entries=entries, parameters=tuple(n for n in interval if n in used),
                   atoms=tuple(a for a in walk.atoms.values() if a.key in used))


_OPERATIONS = {ast.Add: Interval.__add__, ast.Sub: Interval.__sub__, ast.Mult: Interval.__mul__,
               ast.Div: Interval.__truediv__}


def enclose(node: ast.AST, box: Mapping[str, tuple[float, float]], fixed: Mapping[str, float],
            names: Callable[[ast.AST], frozenset[str]] = names_in) -> Interval:
    """A rigorous enclosure of ``node`` over the box (interval parameters ``box``, the others ``fixed``);
    a sub-tree that uses no interval parameter is a constant (a point interval)."""
    again = lambda child: enclose(child, box, fixed, names)  # noqa: E731
    if not (names(node) & box.keys()):
        return Interval.point(evaluate_node(node, fixed))
    if isinstance(node, ast.Name):
        return Interval(*box[node.id])
    if isinstance(node, ast.UnaryOp):
        return -again(node.operand) if isinstance(node.op, ast.USub) else again(node.operand)
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
        if not (names(node.right) & box.keys()):
            return _interval.power(again(node.left), evaluate_node(node.right, fixed))
        return _interval.power_interval(again(node.left), again(node.right))
    if isinstance(node, ast.BinOp):
        return _OPERATIONS[type(node.op)](again(node.left), again(node.right))
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        return _interval.FUNCTIONS[node.func.id](again(node.args[0]))
    raise ExpressionError(f"cannot enclose {ast.unparse(node)!r}")   # pragma: no cover - grammar forbids it


def atom_range(atom: Atom, box: Mapping[str, tuple[float, float]], fixed: Mapping[str, float],
               names: Callable[[ast.AST], frozenset[str]] = names_in) -> Interval:
    """The enclosure of one atom over the box; refuses a range that is not finite or not representable."""
    inner = enclose(atom.node, box, fixed, names)
    value = Interval.point(1.0) / inner if atom.reciprocal else inner
    if max(abs(value.lo), abs(value.hi)) > MAX_MAGNITUDE:
        raise ExpressionError(f"the range {value} is too large (|value| <= {MAX_MAGNITUDE:g})")
    return value


def coordinates(lifting: Lifting, parameters: Mapping[str, tuple[float, float]]) -> tuple[Coordinate, ...]:
    """The polytope's coordinates with their ranges: parameters, then atoms with rigorous enclosures.

    Raises
    ------
    DesignFileError
        naming the entry where an atom first appeared and why it has no enclosure (a division by an
        interval containing 0, ``sqrt`` below 0, overflow).
    """
    box = {k: v for k, v in parameters.items() if v[1] > v[0]}
    fixed = {k: lo for k, (lo, hi) in parameters.items() if lo == hi}
    out = [Coordinate(n, "parameter", n, *parameters[n], key=n) for n in lifting.parameters]
    problems, names, memo = [], set(lifting.parameters), _Names()
    for atom in lifting.atoms:
        try:
            rng = atom_range(atom, box, fixed, memo)
        except ExpressionError as exc:
            problems.append((atom.where, f"lifting {atom.expression} over the parameter box: {exc}"))
            continue
        name = atom.expression
        while name in names:         # two different trees with the same text (not seen in practice)
            name += "'"
        names.add(name)
        out.append(Coordinate(name, "lifted", atom.expression, rng.lo, rng.hi, key=atom.key))
    if problems:
        raise DesignFileError(problems)
    return tuple(out)
