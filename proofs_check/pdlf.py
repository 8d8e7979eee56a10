"""Parameter-dependent (and common) Lyapunov certificates of a fixed gain (family ``pdlf``).

Equation numbers refer to the paper in ``../shared/paper/``; the conditions are stated and proved in
``docs/proofs.md``, section "Parameter-dependent certificates". The checker forms every LMI itself from
the plant vertices of the scope (:func:`proofs_check.scope.derive_scope`, never the stored ones), the
gain and the stored matrices of the certificate, once in floating point with rigorous error bounds
(:class:`proofs_check.lmi.Tracked`, started from the scope's vertex radii) and once in exact rational
arithmetic (:class:`proofs_check.exact.Dyadic`, shifted by the radii's bound).

A region family is the LMI region ``D = {s : L + s M + conj(s) M^T < 0}`` of size ``k``:
``alpha`` ``L = [2 alpha], M = [1]``; ``radius`` ``L = -r I_2, M = [[0, 1], [0, 0]]``; ``theta``
``L = 0, M = [[1, t], [-t, 1]]`` with ``t = cot(theta)`` (the sector LMI (16) divided by
``sin(theta) > 0``). With ``A`` the closed-loop matrix at a vertex (or its transpose, ``system:
"transposed"``) and ``I = I_k``:

* ``quadratic`` (one ``P``): ``L (x) P + He(M (x) P A) < 0``;
* ``parameter-dependent`` (``P_i`` per vertex, common ``F, G``):
  ``[[L (x) P_i + He(F (I (x) A_i)), M (x) P_i - F + (I (x) A_i)^T G^T], [*, -G - G^T]] < 0``;
* ``hinf`` (``param`` = mu, closed loop ``(A, B, C, D) = (A_cl, H_cl, C_cl, G)``), quadratic: the
  bounded real lemma ``[[He(P A), P B, C^T], [*, -mu I, D^T], [*, *, -I]] < 0``; parameter-dependent:
  ``[[He(F A), P_i - F + A^T G^T, F B + A^T J^T, C^T], [*, -G - G^T, G B - J^T, 0],
  [*, *, -mu I + He(J B), D^T], [*, *, *, -I]] < 0``;
* and every ``P_i > 0``.

Every block is affine in the vertex plant and in ``P_i`` with constant multipliers, so negative
definiteness at all vertices proves it at every convex combination (no products ``beta_i beta_j``
arise); the assignment of ``P_i`` to the checker's vertices is by nearest stored vertex, which the
argument does not depend on.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ._check import Check, Status
from ._data import ResultData, Vertex
from .augment import augment, augment_radius
from .exact import Dyadic, congruence, dyadic_block, prove_negative_definite
from .lmi import (
    Tracked,
    _power_of_two_scaling,
    add,
    block,
    matmul,
    negative_definite_check,
    scale,
    symmetric_part,
)

REGIONS = ("alpha", "radius", "theta")
KINDS = ("quadratic", "parameter-dependent")


def region_matrices(family: str, param: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(L, M)`` of the region of ``family``; theta gives the two ends of the ``cot`` interval."""
    if family == "alpha":
        return [(np.array([[2.0 * param]]), np.array([[1.0]]))]
    if family == "radius":
        return [(-param * np.eye(2), np.array([[0.0, 1.0], [0.0, 0.0]]))]
    if family == "theta":
        t = math.radians(param)
        cot = math.cos(t) / math.sin(t)
        width = 1e-12 * (1 + abs(cot) + 1 / math.sin(t) ** 2)
        return [(np.zeros((2, 2)), np.array([[1.0, c], [-c, 1.0]])) for c in (cot - width, cot + width)]
    raise ValueError(f"unknown region family {family!r}; expected alpha, radius or theta")


# -- the blocks over an abstract scalar field (Tracked floats or exact Dyadic) ----------------------


class _FloatOps:
    """Tracked floating-point operations (entries of the constants are exact floats)."""

    @staticmethod
    def const(a: np.ndarray) -> Tracked:
        return Tracked.exact(np.atleast_2d(np.asarray(a, dtype=float)))

    @staticmethod
    def kron(c: np.ndarray, X: Tracked) -> Tracked:
        return block([[scale(float(v), X) for v in row] for row in c])

    mul, add = staticmethod(matmul), staticmethod(lambda a, b: add(a, b))
    sub, block = staticmethod(lambda a, b: add(a, b, -1.0)), staticmethod(block)
    T = staticmethod(lambda a: a.T)


class _ExactOps:
    """Exact dyadic operations."""

    @staticmethod
    def const(a: np.ndarray) -> Dyadic:
        a = np.atleast_2d(np.asarray(a, dtype=float))
        if a.size == 0:
            return Dyadic(np.zeros(a.shape, dtype=object), 0)
        return Dyadic.from_float(a)

    @staticmethod
    def kron(c: np.ndarray, X: Dyadic) -> Dyadic:
        return dyadic_block([[X.times(float(v)) for v in row] for row in c])

    mul = staticmethod(lambda a, b: a @ b)
    add, sub = staticmethod(lambda a, b: a + b), staticmethod(lambda a, b: a - b)
    block, T = staticmethod(dyadic_block), staticmethod(lambda a: a.T)


def _eye_kron(ops, k: int, A):
    Z = ops.const(np.zeros(np.shape(_value(A))))
    return ops.block([[A if i == j else Z for j in range(k)] for i in range(k)])


def _value(X) -> np.ndarray:
    return X.value if isinstance(X, Tracked) else X.N


def region_block(ops, L, M, A, P, F=None, G=None):
    """The (extended) LMI-region block; ``F = G = None`` is the quadratic form."""
    IA = _eye_kron(ops, L.shape[0], A)
    LP, MP = ops.kron(L, P), ops.kron(M, P)
    if F is None:
        MPA = ops.mul(MP, IA)
        return ops.add(LP, ops.add(MPA, ops.T(MPA)))
    FA = ops.mul(F, IA)
    top = ops.add(LP, ops.add(FA, ops.T(FA)))
    off = ops.add(ops.sub(MP, F), ops.mul(ops.T(IA), ops.T(G)))
    return ops.block([[top, off], [ops.T(off), ops.sub(ops.const(np.zeros(np.shape(_value(G)))),
                                                       ops.add(G, ops.T(G)))]])


def hinf_block(ops, mu: float, A, B, C, D, P, F=None, G=None, J=None):
    """The (extended) bounded-real block at level ``mu``; ``F = None`` is the quadratic form."""
    n, p, ny = np.shape(_value(A))[0], np.shape(_value(B))[1], np.shape(_value(C))[0]
    z = lambda r, c: ops.const(np.zeros((r, c)))  # noqa: E731
    muI, mI = ops.const(-mu * np.eye(p)), ops.const(-np.eye(ny))
    if F is None:
        PA, PB = ops.mul(P, A), ops.mul(P, B)
        return ops.block([[ops.add(PA, ops.T(PA)), PB, ops.T(C)], [ops.T(PB), muI, ops.T(D)],
                          [C, D, mI]])
    FA, JB = ops.mul(F, A), ops.mul(J, B)
    r12 = ops.add(ops.sub(P, F), ops.mul(ops.T(A), ops.T(G)))
    r13 = ops.add(ops.mul(F, B), ops.mul(ops.T(A), ops.T(J)))
    r23 = ops.sub(ops.mul(G, B), ops.T(J))
    r22 = ops.sub(z(n, n), ops.add(G, ops.T(G)))
    r33 = ops.add(muI, ops.add(JB, ops.T(JB)))
    return ops.block([[ops.add(FA, ops.T(FA)), r12, r13, ops.T(C)],
                      [ops.T(r12), r22, r23, z(n, ny)],
                      [ops.T(r13), ops.T(r23), r33, ops.T(D)],
                      [C, z(ny, n), D, mI]])


# -- closed loops at the scope's vertices -----------------------------------------------------------


def _loop(ops, data: ResultData, v: Vertex, r: Vertex | None, transposed: bool):
    """``(A, B, C, D)`` of the design closed loop (Eq. (6)) with the gain exact, optionally transposed;
    in floating point the plant matrices carry the scope's radii ``r``."""
    a = augment(data.feedback, v)
    ra = augment_radius(data.feedback, r) if r is not None else None

    def plant(name: str):
        x = ops.const(getattr(a, name))
        if ra is not None and isinstance(x, Tracked):
            x = Tracked(x.value, np.asarray(getattr(ra, name), dtype=float))
        return x

    K = ops.const(data.K)
    A = ops.sub(plant("A"), ops.mul(plant("B"), K))
    C = ops.sub(plant("C"), ops.mul(plant("D"), K))
    B, D = plant("H"), plant("G")
    if transposed:
        return ops.T(A), ops.T(C), ops.T(B), ops.T(D)
    return A, B, C, D


def _nearest(stored: tuple[Vertex, ...], v: Vertex) -> int:
    def flat(w: Vertex) -> np.ndarray:
        return np.concatenate([getattr(w, k).ravel() for k in ("A", "B", "H", "C", "D", "G")])
    return int(np.argmin([np.max(np.abs(flat(s) - flat(v)), initial=0.0) for s in stored]))


def _matrix(cert: dict[str, Any], key: str, shape: tuple[int, int]) -> np.ndarray | None:
    value = cert.get(key)
    if value is None:
        return None
    arr = np.array(value, dtype=float).reshape(shape)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"certificate matrix {key} has non-finite entries")
    return arr


def _parsed(cert: dict[str, Any], n: int, p: int, count: int) -> dict[str, Any]:
    """Validate one certificate entry (shapes, kind, family) and convert its matrices."""
    family, kind = cert.get("family"), cert.get("kind")
    if family not in REGIONS + ("hinf",) or kind not in KINDS:
        raise ValueError(f"certificate family {family!r} / kind {kind!r} not understood")
    Ps = [np.array(P, dtype=float).reshape(n, n) for P in cert.get("P") or []]
    if len(Ps) not in ((1,) if kind == "quadratic" else (1, count)) or not all(
            np.all(np.isfinite(P)) for P in Ps):
        raise ValueError(f"certificate has {len(Ps)} matrices P for {count} vertices")
    k = 1 if family == "alpha" else 2
    size = n if family == "hinf" else k * n
    out = {"family": family, "kind": kind, "param": float(cert["param"]), "P": Ps,
           "transposed": cert.get("system", "closed-loop") == "transposed"}
    for key in ("F", "G"):
        out[key] = _matrix(cert, key, (size, size)) if kind != "quadratic" else None
    out["J"] = _matrix(cert, "J", (p, n)) if kind != "quadratic" and family == "hinf" else None
    if kind != "quadratic" and (out["F"] is None or out["G"] is None
                                or (family == "hinf" and out["J"] is None)):
        raise ValueError("a parameter-dependent certificate needs its multipliers F, G (and J for hinf)")
    return out


def _sym(ops, P: np.ndarray):
    if ops is _FloatOps:
        return symmetric_part(P)
    D = Dyadic.from_float(P)
    return Dyadic(D.N + D.N.T, D.shift + 1)


def blocks(ops, data: ResultData, cert: dict[str, Any], v: Vertex, r: Vertex | None, P: np.ndarray
           ) -> list:
    """Every block of the certificate entry ``cert`` at the vertex ``v`` (each must be < 0)."""
    A, B, C, D = _loop(ops, data, v, r, cert["transposed"])
    Ps = _sym(ops, P)
    F = None if cert["F"] is None else ops.const(cert["F"])
    G = None if cert["G"] is None else ops.const(cert["G"])
    if cert["family"] == "hinf":
        J = None if cert["J"] is None else ops.const(cert["J"])
        return [hinf_block(ops, cert["param"], A, B, C, D, Ps, F, G, J)]
    return [region_block(ops, L, M, A, Ps, F, G) for L, M in region_matrices(cert["family"], cert["param"])]


def _vertex_tasks(data: ResultData, cert: dict[str, Any], stored: tuple[Vertex, ...]):
    radii = data.radii or (None,) * len(data.vertices)
    for j, (v, r) in enumerate(zip(data.vertices, radii, strict=True), start=1):
        P = cert["P"][0] if len(cert["P"]) == 1 else cert["P"][_nearest(stored, v)]
        yield j, v, r, P


def _float_checks(data: ResultData, cert: dict[str, Any], stored, prefix: str) -> list[Check]:
    title = f"{cert['kind']} {cert['family']} certificate"
    checks = [negative_definite_check(f"{prefix}.P{i + 1}", "pdlf", f"{title}: P_{i + 1} > 0",
                                      scale(-1.0, _sym(_FloatOps, P))) for i, P in enumerate(cert["P"])]
    for j, v, r, P in _vertex_tasks(data, cert, stored):
        for b, L in enumerate(blocks(_FloatOps, data, cert, v, r, P)):
            suffix = f".end{b + 1}" if cert["family"] == "theta" else ""
            checks.append(negative_definite_check(f"{prefix}.v{j}{suffix}", "pdlf",
                                                  f"{title} at vertex {j}", L))
    return checks


def _exact_check(data: ResultData, cert: dict[str, Any], stored, prefix: str) -> Check:
    """All blocks exactly. With vertex radii, as in :mod:`proofs_check.exact`: ``D L D + tau I < 0``
    proves the block for every plant within the radii (``D`` the power-of-two Jacobi scaling, ``tau =
    2 ||D E D||_F`` of the radii-started float bound ``E``), and FAIL needs ``D L D - tau I`` not < 0."""
    prove = [-_sym(_ExactOps, P) for P in cert["P"]]
    refute = list(prove)
    for _, v, r, P in _vertex_tasks(data, cert, stored):
        exact = blocks(_ExactOps, data, cert, v, None, P)
        if r is None:
            prove += exact
            refute += exact
            continue
        for e, tracked in zip(exact, blocks(_FloatOps, data, cert, v, r, P), strict=True):
            d = _power_of_two_scaling(tracked.value)
            tau = _shift(tracked.error * d[:, None] * d[None, :])
            scaled, eye = congruence(e, d), _ExactOps.const(np.eye(e.N.shape[0]) * tau)
            prove.append(scaled + eye)
            refute.append(scaled - eye)
    status, evidence = prove_negative_definite(prove)
    if status is Status.FAIL:
        status2, evidence2 = prove_negative_definite(refute)
        status, evidence = ((Status.INCONCLUSIVE, {**evidence, "reason": "not decided within the vertex "
                                                   "radii (D L D + tau I not < 0, D L D - tau I < 0)"})
                            if status2 is Status.PASS else (status2, evidence2))
    margin = {Status.PASS: evidence.get("min_ldl_pivot", math.inf), Status.FAIL: -math.inf,
              Status.INCONCLUSIVE: math.nan}[status]
    return Check(id=f"{prefix}.exact", family="pdlf-exact",
                 title=f"{cert['kind']} {cert['family']} certificate at every vertex (exact)",
                 status=status, margin=float(margin), tolerance=0.0, evidence=evidence)


def _shift(error: np.ndarray) -> float:
    """``2 ||E||_F`` rounded up: bounds ``||L(plant) - L(vertex)||_2`` over the radii box."""
    return 2.0 * float(np.linalg.norm(error, "fro")) * (1 + 1e-9) + 1e-300


def check_certificates(data: ResultData, certificates: list[dict[str, Any]],
                       stored: tuple[Vertex, ...] | None = None, exact: bool = True) -> list[Check]:
    """Families ``pdlf`` and ``pdlf-exact``: every certificate entry at every vertex of the scope.

    Parameters
    ----------
    data
        The results document, its ``vertices`` and ``radii`` those of the derived scope.
    certificates
        Entries ``{"family", "kind", "param", "system", "P": [...], "F", "G", "J"}`` (plain JSON).
    stored
        The vertices the ``P_i`` belong to (the document's own; default ``data.vertices``).
    exact
        Also prove the blocks in exact rational arithmetic.

    Returns
    -------
    list of Check
        One check per ``P_i > 0`` and per vertex block (floating point), and one exact check per entry.
    """
    stored = data.vertices if stored is None else stored
    checks: list[Check] = []
    for c, raw in enumerate(certificates, start=1):
        prefix = f"pdlf.{raw.get('family')}.{c}"
        p_sys = data.ny if raw.get("system") == "transposed" else data.p
        try:
            cert = _parsed(raw, data.n_aug, p_sys, len(stored))
        except (KeyError, TypeError, ValueError) as exc:
            checks.append(Check.from_margin(f"{prefix}.format", "pdlf", "certificate is well formed",
                                            -math.inf, 0.0, {"reason": str(exc)[:300]}))
            continue
        checks.extend(_float_checks(data, cert, stored, prefix))
        if exact:
            checks.append(_exact_check(data, cert, stored, prefix))
    return checks


def verify_certificates(result: dict[str, Any], certificates: list[dict[str, Any]],
                        design: dict[str, Any] | None = None, exact: bool = True) -> list[Check]:
    """:func:`check_certificates` on a plain results document, with the scope derived by the checker.

    Returns the scope's own checks followed by the certificate checks; every one must pass for the
    bounds of the certificates to be proved on the scope.
    """
    import dataclasses

    from ._data import parse_result
    from .scope import derive_scope

    stored = parse_result(result)
    scope = derive_scope(stored, design)
    data = dataclasses.replace(stored, vertices=scope.vertices, radii=scope.radii)
    return list(scope.checks) + check_certificates(data, certificates, stored.vertices, exact)


def _coverage(data: ResultData, entries: list[dict[str, Any]]) -> Check:
    """The entries of a parameter-dependent design prove its claims: stability, every region family of
    ``design.region`` at least at its level, and the H-inf claim: an ``hinf`` entry with mu <= gamma^2
    and mu <= the stored mu (exact comparisons), whichever of gamma and mu is stored."""
    from fractions import Fraction

    def covered(family: str, ok) -> bool:
        return any(e.get("family") == family and ok(float(e.get("param", math.nan))) for e in entries)

    reg, missing = data.region, []
    if not covered("alpha", lambda a: a >= (reg.alpha or 0.0)):
        missing.append(f"alpha >= {reg.alpha or 0.0}")
    if reg.radius is not None and not covered("radius", lambda r: r <= reg.radius):
        missing.append(f"radius <= {reg.radius}")
    if reg.theta_deg is not None and not covered("theta", lambda t: t <= reg.theta_deg):
        missing.append(f"theta <= {reg.theta_deg}")
    # the H-inf claim is ||T||_inf < gamma for a stored gamma and < sqrt(mu) for a stored mu (what
    # hinf.v* and the report state when gamma is null): an entry must prove the smaller of the two
    levels = ([Fraction(data.gamma) ** 2] if data.gamma is not None else []) + \
        ([Fraction(data.mu)] if data.mu is not None else [])
    if levels and not covered("hinf", lambda mu: math.isfinite(mu) and Fraction(mu) <= min(levels)):
        missing.append(f"hinf mu <= {float(min(levels))!r} (the stated gamma^2 or mu, the smaller)")
    return Check.from_margin("pdlf.coverage", "pdlf", "the certificates cover every claim of the design",
                             math.inf if not missing else -math.inf, 0.0, {"missing": missing})


def check_document(data: ResultData, exact: bool = True) -> list[Check]:
    """Family ``pdlf`` of a ``"certificate": "parameter-dependent"`` results document: the coverage of
    the claims and every entry of ``lmi.parameter_dependent.entries`` at every vertex of the scope."""
    from ._data import parse_result

    lmi = data.raw.get("lmi") or {}
    entries = list((lmi.get("parameter_dependent") or {}).get("entries") or [])
    stored = parse_result(data.raw).vertices
    return [_coverage(data, entries)] + check_certificates(data, entries, stored, exact)
