"""Exact proof of a dual (Farkas) certificate of infeasibility of the design LMIs (family ``infeasibility``).

Equation numbers refer to the paper in ``../shared/paper/``; the argument is in docs/proofs.md, section
"Proved infeasibility". The checker forms everything itself from the plain document (schema
``lmifb/infeasibility/v1``): the PLANT vertices, the feedback kind (it augments them with its own
:func:`~proofs_check.augment.augment`, Eqs. (19)-(20) / (37)-(38)), the objective and the region.

The homogeneous system is ``X > 0`` and, at the certificate's vertices, ``L_{k,i}(X, M) < 0`` for the
families ``k`` the design imposes: ``alpha`` (14), ``radius`` (15), ``theta`` (16) and ``stability``
(``He(A X - B M) < 0``: the (1,1) block of LMI (12), and implied by (14) with ``alpha >= 0`` and by
(16)). Every LMI is ``2 tr(Y W) + tr(P X)`` with ``W = A X - B M``, so ``sum <Z, L(X, M)>`` has the
coefficients

.. math::
    G_X = -Z_0 + \\sum (A_i^T Y^T + Y A_i + P), \\qquad G_M = -2 \\sum B_i^T Y^T

(``Y, P`` per family: ``Z, 0`` / ``Z, 2 alpha Z`` / ``Z_12^T, -r (Z_11 + Z_22)`` /
``Z_11 + Z_22 + t (Z_12^T - Z_12)`` for (16) divided by ``sin theta``, with ``t`` a dyadic number
``<= cot theta``: infeasibility with the wider sector ``t`` implies infeasibility with ``cot theta``,
because (16) is convex in ``t`` and symmetric under ``t -> -t``). If ``G_X = 0``, ``G_M = 0`` with all
``Z >= 0`` and not all zero, a feasible ``(X, M)`` would give ``0 = sum <Z, L> < 0``: contradiction.

Proof, in exact rational arithmetic on the stored floats (:mod:`proofs_check._rational`):

1. the blocks ``Z_{k,i}`` are projected onto the subspace ``G_M = 0`` (exact least-squares correction
   ``z - A^T (A A^T)^-1 A z``), and ``Z_0`` is set to ``sum (A_i^T Y^T + Y A_i + P)``, so that
   ``G_X = 0`` (``Z_0`` must then be PSD like the others);
2. ``G_X`` and ``G_M`` of the corrected ``Z``'s are recomputed from the vertices and must be exactly 0;
3. every corrected ``Z`` must be exactly PSD (``LDL^T`` with diagonal pivoting) and one must be non-zero.

Certificates of fragile infeasibility (an uncontrollable mode) lie on a face of the PSD cone, where a
correction of size ``1e-12`` already breaks semidefiniteness. Step 1 is then repeated inside the face
that the floating-point ``Z``'s span (``Z = U Y U^T``, ``U`` their numerical range with entries below
small multiples of the largest snapped to nearby simple rationals, :data:`FACE_ATTEMPTS`), and step 3
is applied to ``Y``. A certificate that passes neither
is refused (``fail``): it does not prove infeasibility. Certificates with more than
:data:`MAX_UNKNOWNS` unknowns, or whose attempts exceed :data:`TIME_BUDGET_S`, are ``inconclusive``.
"""

from __future__ import annotations

import math
import time
from fractions import Fraction
from typing import Any

import numpy as np

from ._check import Check, Status
from ._data import Vertex
from ._rational import project_onto_null_space, psd_exact
from .augment import augment

SCHEMA = "lmifb/infeasibility/v1"
MAX_UNKNOWNS = 2000
#: the slower correction that keeps ``Z_0`` an unknown is tried up to this many unknowns
MAX_UNKNOWNS_FULL = 64
#: seconds after which no further correction is attempted (the check is then inconclusive)
TIME_BUDGET_S = 20.0
#: (eigenvalue cut relative to the largest, snapping tolerance, largest denominator) of the face attempts
FACE_ATTEMPTS = ((1e-6, 1e-6, 1 << 20), (1e-6, 1e-4, 1 << 10), (1e-9, 1e-9, 1 << 20))


class _Malformed(ValueError):
    pass


def _fr(a) -> np.ndarray:
    arr = np.atleast_2d(np.asarray(a, dtype=float))
    if not np.all(np.isfinite(arr)):
        raise _Malformed("non-finite entries")
    out = np.empty(arr.shape, dtype=object)
    for idx, x in np.ndenumerate(arr):
        out[idx] = Fraction(float(x))
    return out


def _allowed_families(doc: dict[str, Any]) -> set[str]:
    region = doc.get("region") or {}
    out = {f for f, key in (("alpha", "alpha"), ("radius", "radius"), ("theta", "theta_deg"))
           if region.get(key) is not None}
    alpha = region.get("alpha")
    if doc.get("objective") == "hinf" or _surely_nonnegative(alpha) or "theta" in out:
        out.add("stability")
    return out


def _surely_nonnegative(alpha: Any) -> bool:
    """Every real the literal can name is >= 0, so the decay LMI implies stability (He W < 0): an
    integer >= 0, a positive float, or +0.0. A -0.0 may stand for a negative decimal (``-1e-400``),
    whose decay LMI ``He W + 2 alpha X < 0`` does not impose stability (sixth red team)."""
    if isinstance(alpha, bool) or alpha is None:
        return False
    if isinstance(alpha, int):
        return alpha >= 0
    if isinstance(alpha, float):
        return alpha > 0 or (alpha == 0 and math.copysign(1.0, alpha) > 0)
    return False


def _exact_or(value: Any, toward: float) -> Fraction:
    """``value`` exactly if it is an integer, else the next binary64 number ``toward`` +-inf from it
    (beyond every real the decimal text of ``value`` can name)."""
    if type(value) is int:
        return Fraction(value)
    x = float(value)
    if not math.isfinite(x):
        raise _Malformed(f"region parameter {value!r} is not finite")
    return Fraction(math.nextafter(x, toward))


def _parameters(doc: dict[str, Any]) -> dict[str, Fraction]:
    region = doc.get("region") or {}
    out = {}
    # A decimal alpha or radius is within half an ulp of its binary64 value, on either side. A larger
    # alpha and a smaller radius are harder, so infeasibility is proved at the binary64 neighbour
    # below the decimal alpha and above the decimal radius (an integer is exact): float(0.1) rounds up,
    # and a certificate for it says nothing of the decimal 0.1.
    if region.get("alpha") is not None:
        out["alpha"] = _exact_or(region["alpha"], -math.inf)
    if region.get("radius") is not None:
        out["radius"] = _exact_or(region["radius"], math.inf)
        if out["radius"] <= 0:
            raise _Malformed("radius must be positive")
    if region.get("theta_deg") is not None:
        theta = float(region["theta_deg"])
        if not 0.0 < theta < 90.0:
            raise _Malformed(f"theta_deg = {theta} is outside (0, 90): (16) divided by sin(theta) "
                             "is not the sector LMI there")
        t = math.radians(theta)
        cot = math.cos(t) / math.sin(t)
        # a dyadic t with 0 <= t <= cot(theta), below it by far more than the float error (module
        # docstring): infeasibility at t implies infeasibility at cot(theta)
        out["cot"] = Fraction(max(cot - 1e-12 * (1 + cot + 1 / math.sin(t) ** 2), 0.0))
    return out


def _parse(doc: dict[str, Any]) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray, list]:
    """Augmented ``A_i``, ``B_i`` (exact), ``Z0`` and ``[(family, vertex index, Z)]`` (floats)."""
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        raise _Malformed(f"schema must be {SCHEMA!r}")
    feedback = doc.get("feedback")
    cert = doc.get("certificate") or {}
    raw_vertices = (doc.get("plant") or {}).get("vertices") or []
    if feedback not in ("position", "velocity", "state") or not raw_vertices:
        raise _Malformed("feedback kind and plant vertices are required")
    A_list, B_list = [], []
    for v in raw_vertices:
        A = np.atleast_2d(np.asarray(v["A"], dtype=float))
        B = np.asarray(v["B"], dtype=float).reshape(A.shape[0], -1)
        empty = np.zeros((0, A.shape[0]))
        aug = augment(feedback, Vertex(A=A, B=B, H=np.zeros((A.shape[0], 0)), C=empty,
                                       D=np.zeros((0, B.shape[1])), G=np.zeros((0, 0))))
        A_list.append(_fr(aug.A))
        B_list.append(_fr(aug.B))
    n = A_list[0].shape[0]
    Z0 = np.asarray(cert.get("Z0"), dtype=float).reshape(n, n)
    if not np.all(np.isfinite(Z0)):
        raise _Malformed("non-finite entries in Z0")
    blocks = []
    for b in cert.get("blocks") or []:
        fam, i = b.get("family"), int(b.get("vertex"))
        size = 2 * n if fam in ("radius", "theta") else n
        if not 1 <= i <= len(A_list):
            raise _Malformed(f"block refers to vertex {i}, the plant has {len(A_list)}")
        Z = np.asarray(b.get("Z"), dtype=float).reshape(size, size)
        if not np.all(np.isfinite(Z)):
            raise _Malformed(f"non-finite entries in the {fam} block of vertex {i}")
        if fam == "theta":   # a certificate of (16) is one of (16) / sin(theta) times sin(theta)
            Z = Z * math.sin(math.radians(float((doc.get("region") or {})["theta_deg"])))
        blocks.append((fam, i - 1, Z))
    return A_list, B_list, Z0, blocks


def _adjoint(A_list, B_list, params, Z0, blocks) -> tuple[np.ndarray, np.ndarray]:
    """Exact ``G_X``, ``G_M`` (object arrays of Fractions) of the given exact ``Z``'s."""
    n = Z0.shape[0]
    GX = -Z0
    GM = np.zeros(B_list[0].T.shape, dtype=object) * Fraction(0)
    for fam, i, Z in blocks:
        if not any(x != 0 for x in Z.ravel()):      # (the basis columns of the correction)
            continue
        A, B = A_list[i], B_list[i]
        if fam in ("stability", "alpha"):
            Y, P = Z, (Z * (2 * params["alpha"]) if fam == "alpha" else None)
        elif fam == "radius":
            Y, P = Z[:n, n:].T, -(Z[:n, :n] + Z[n:, n:]) * params["radius"]
        elif fam == "theta":
            Y, P = Z[:n, :n] + Z[n:, n:] + (Z[:n, n:].T - Z[:n, n:]) * params["cot"], None
        else:
            raise _Malformed(f"unknown LMI family {fam!r}")
        GX = GX + A.T.dot(Y.T) + Y.dot(A) + (P if P is not None else 0)
        GM = GM - 2 * B.T.dot(Y.T)
    return GX, GM


def _sym_basis(size: int) -> list[tuple[int, int]]:
    return [(a, b) for a in range(size) for b in range(a, size)]


def _to_matrix(values, size: int) -> np.ndarray:
    Z = np.empty((size, size), dtype=object)
    for (a, b), x in zip(_sym_basis(size), values, strict=True):
        Z[a, b] = Z[b, a] = x
    return Z


def _project(A_list, B_list, params, shapes, basis_maps, start, eliminate: bool) -> list[Fraction] | None:
    """Exact least-squares correction of the block unknowns onto ``G_M = 0``; ``G_X = 0`` is then
    met by *defining* ``Z_0 = sum (A^T Y^T + Y A + P)`` (:func:`_attempt`), whose semidefiniteness is
    checked like the others. (``m n`` equations instead of ``n (n+1)/2 + m n``: exact solves of the
    full system cost minutes for ``n = 8``.)

    With ``eliminate=False`` the correction enforces ``G_X = 0`` too, keeping ``Z_0`` an unknown (in
    its face): slower, but it also removes noise directions of the blocks that would make the
    defined ``Z_0`` indefinite. ``basis_maps(values) -> (Z0, blocks)`` builds the exact Z's from the
    unknowns (linear)."""
    N = len(start)
    columns = []
    for j in range(N):
        e = [Fraction(0)] * N
        e[j] = Fraction(1)
        GX, GM = _adjoint(A_list, B_list, params, *basis_maps(e))
        columns.append(list(GM.ravel()) if eliminate else
                       [GX[a, b] for a, b in _sym_basis(GX.shape[0])] + list(GM.ravel()))
    rows = [list(r) for r in zip(*columns, strict=True)]          # equations x unknowns
    return project_onto_null_space(rows, start)


def _full_space(n, blocks):
    sizes = [n] + [Z.shape[0] for _, _, Z in blocks]

    def build(values):
        out, pos = [], 0
        for s in sizes:
            k = s * (s + 1) // 2
            out.append(_to_matrix(values[pos:pos + k], s))
            pos += k
        return out[0], [(f, i, Z) for (f, i, _), Z in zip(blocks, out[1:], strict=True)]
    return sizes, build


def _snapped(U: np.ndarray, tol: float, denominator: int) -> np.ndarray:
    """Exact basis close to ``U``: each column scaled to a largest entry 1, entries within ``tol`` of
    a rational with a denominator ``<= denominator`` (or of 0) replaced by it. A face spanned by
    rational vectors (a structurally uncontrollable mode) is then recovered exactly although interior
    point methods only reach it to about the square root of their tolerance; soundness does not
    depend on this choice, only on the exact verification that follows."""
    out = np.empty(U.shape, dtype=object)
    for j in range(U.shape[1]):
        col = U[:, j] / U[np.argmax(np.abs(U[:, j])), j]
        for i, x in enumerate(col):
            near = Fraction(float(x)).limit_denominator(denominator)
            out[i, j] = near if abs(float(near) - x) <= tol else Fraction(float(x))
    return out


def _face_space(n, Z0f, blocks, cut: float, tol: float, denominator: int):
    """``Z = U Y U^T`` with ``U`` the (snapped, exact) numerical range of each float ``Z``."""
    floats = [Z0f] + [Z for _, _, Z in blocks]
    top = max(float(np.max(np.abs(np.linalg.eigvalsh(0.5 * (Z + Z.T))))) for Z in floats)
    bases = []
    for Z in floats:
        lam, V = np.linalg.eigh(0.5 * (Z + Z.T))
        U = V[:, lam > cut * top]
        bases.append(_snapped(U, tol, denominator) if U.size else None)
    sizes = [0 if U is None else U.shape[1] for U in bases]

    def build(values):
        out, pos = [], 0
        for U, s, Zf in zip(bases, sizes, floats, strict=True):
            k = s * (s + 1) // 2
            if U is None:
                out.append(np.full(Zf.shape, Fraction(0), dtype=object))
            else:
                out.append(U.dot(_to_matrix(values[pos:pos + k], s)).dot(U.T))
            pos += k
        return out[0], [(f, i, Z) for (f, i, _), Z in zip(blocks, out[1:], strict=True)]

    def start():
        vals = []
        for U, s, Zf in zip(bases, sizes, floats, strict=True):
            if U is None:
                continue
            Uf = np.array(U, dtype=float)
            Y = np.linalg.pinv(Uf) @ (0.5 * (Zf + Zf.T)) @ np.linalg.pinv(Uf).T
            vals += [Fraction(float(Y[a, b])) for a, b in _sym_basis(s)]
        return vals
    return sizes, build, bases, start


def _verify(A_list, B_list, params, Z0, blocks, psd_parts) -> tuple[bool, str, float]:
    """Exactly: adjoint zero, every ``psd_parts`` matrix PSD (the ``Z``'s, or the ``Y``'s of
    ``Z = U Y U^T``), and one of the actual ``Z``'s non-zero (checked on the ``Z``'s themselves: a
    non-zero ``Y`` can give ``U Y U^T = 0``)."""
    GX, GM = _adjoint(A_list, B_list, params, Z0, blocks)
    if any(x != 0 for x in GX.ravel()) or any(x != 0 for x in GM.ravel()):
        return False, "the adjoint of the corrected certificate is not exactly zero", math.nan
    smallest = math.inf
    for P in psd_parts:
        if P.shape[0] == 0:
            continue
        ok, piv = psd_exact([list(r) for r in P])
        if not ok:
            return False, "a corrected Z is not positive semidefinite (exact LDL^T)", math.nan
        if piv is not None:
            smallest = min(smallest, float(piv))
    if not any(x != 0 for Z in [Z0] + [Z for _, _, Z in blocks] for x in Z.ravel()):
        return False, "every corrected Z is zero", math.nan
    return True, "", smallest


def _attempt(A_list, B_list, params, n, Z0f, blocks, face, eliminate=True) -> tuple[bool, str, float]:
    if face:
        sizes, build, bases, start_fn = _face_space(n, Z0f, blocks, *face)
        start = start_fn()
    else:
        sizes, build = _full_space(n, blocks)
        start = [Fraction(float(Z[a, b])) for Z in [0.5 * (Z0f + Z0f.T)] +
                 [0.5 * (Z + Z.T) for _, _, Z in blocks] for a, b in _sym_basis(Z.shape[0])]
    unknowns = sum(s * (s + 1) // 2 for s in sizes)
    cap, name = (MAX_UNKNOWNS, "MAX_UNKNOWNS") if eliminate else (MAX_UNKNOWNS_FULL, "MAX_UNKNOWNS_FULL")
    if unknowns > cap:
        return False, f"{unknowns} unknowns, more than {name} = {cap}", math.nan
    corrected = _project(A_list, B_list, params, sizes, build, start, eliminate)
    if corrected is None:
        return False, "the correction system is inconsistent", math.nan
    Z0, zblocks = build(corrected)
    if eliminate:
        zero = np.full((n, n), Fraction(0), dtype=object)
        Z0 = _adjoint(A_list, B_list, params, zero, zblocks)[0]      # G_X = 0 by construction
    if face:
        parts, pos = [], 0
        for s in sizes:
            k = s * (s + 1) // 2
            parts.append(_to_matrix(corrected[pos:pos + k], s) if s else np.zeros((0, 0), dtype=object))
            pos += k
        if eliminate:
            parts[0] = Z0                            # Z0 is defined, not a face coordinate
    else:
        parts = [Z0] + [Z for _, _, Z in zblocks]
    return _verify(A_list, B_list, params, Z0, zblocks, parts)


def check_infeasibility(doc: dict[str, Any]) -> list[Check]:
    """Checks ``infeasibility.scope`` and ``infeasibility.certificate`` of a certificate document."""
    title = "the dual (Farkas) certificate proves the design LMIs infeasible (exact)"
    try:
        A_list, B_list, Z0f, blocks = _parse(doc)
        params = _parameters(doc)
    except (_Malformed, KeyError, TypeError, ValueError, OverflowError, AttributeError) as exc:
        return [Check(id="infeasibility.certificate", family="infeasibility", title=title,
                      status=Status.FAIL, margin=-math.inf, tolerance=0.0,
                      evidence={"reason": f"malformed certificate: {exc}"})]
    allowed = _allowed_families(doc)
    used = sorted({f for f, _, _ in blocks})
    extra = sorted(set(used) - allowed)
    scope = Check(id="infeasibility.scope", family="infeasibility",
                  title="the certificate uses only LMIs the design imposes",
                  status=Status.FAIL if extra else Status.PASS, margin=-math.inf if extra else 1.0,
                  tolerance=0.0, evidence={"families": used, "allowed": sorted(allowed),
                                           "not_imposed": extra,
                                           "vertices": sorted({i + 1 for _, i, _ in blocks})})
    if extra:
        return [scope]
    n = A_list[0].shape[0]
    reasons = {}
    started = time.perf_counter()
    for face, eliminate in [(f, e) for f in (None, *FACE_ATTEMPTS) for e in (True, False)]:
        if time.perf_counter() - started > TIME_BUDGET_S:
            reasons["time"] = f"stopped after TIME_BUDGET_S = {TIME_BUDGET_S:g} s (MAX_UNKNOWNS too)"
            break
        try:
            ok, reason, pivot = _attempt(A_list, B_list, params, n, Z0f, blocks, face, eliminate)
        except (_Malformed, np.linalg.LinAlgError, ArithmeticError) as exc:
            ok, reason, pivot = False, str(exc), math.nan
        key = (f"face {face[:2]}" if face else "full") + ("" if eliminate else ", Z0 kept")
        if ok:
            return [scope, Check(id="infeasibility.certificate", family="infeasibility", title=title,
                                 status=Status.PASS, margin=pivot, tolerance=0.0,
                                 evidence={"method": key, "min_ldl_pivot": pivot})]
        reasons[key] = reason
    too_big = all("MAX_UNKNOWNS" in r for r in reasons.values()) or "time" in reasons
    return [scope, Check(id="infeasibility.certificate", family="infeasibility", title=title,
                         status=Status.INCONCLUSIVE if too_big else Status.FAIL,
                         margin=math.nan if too_big else -math.inf, tolerance=0.0,
                         evidence={"reasons": reasons})]


__all__ = ["MAX_UNKNOWNS", "SCHEMA", "check_infeasibility"]
