"""The float layer certifies the implemented gain, not only ``M X^-1`` (``lmi.gain.*``, exact=False).

Equation numbers refer to the paper in ``../shared/paper/`` (the decay-rate LMI (14) of Theorem 2).
``consistency.gain`` ties the stored K to ``M X^-1`` only within 1e-8 of ``||K|| ||X||``: a K inside
that tolerance can break an LMI that ``(X, M)`` satisfies with a thin margin, and then the polytope
claim of Theorem 2 is not proved for the gain that is implemented (at one vertex the pole checks
still prove it there; over a polytope nothing else does). The exact layer catches that with
``lmi-exact.gain``; without it (``verify(..., exact=False)``, Python API only) such a document was
certified, and the float layer now repeats every LMI with ``M' = K X``. The expectations below are
numpy eigenvalues of the LMI blocks, with margins far above their rounding.
"""

from __future__ import annotations

import copy

import numpy as np

from proofs_check import verify
from proofs_check._check import Status

from ._fixtures import controller, make_result


def _plant() -> dict:
    return {"A": np.array([[0.0, 1.0], [-2.0, -0.5]]), "B": np.array([[0.0], [1.0]]),
            "H": np.array([[0.0], [1.0]]), "C": np.array([[1.0, 0.0]]), "D": np.array([[0.1]]),
            "G": np.array([[0.0]]), "S": np.array([[1.0]]), "E": np.array([[0.0]])}


def _decay_lmi_max(A, B, X, M, alpha) -> float:
    L = A @ X - B @ M
    return float(np.linalg.eigvalsh(L + L.T + 2 * alpha * X).max())


def _thin_margin_document():
    """A one-vertex state-feedback design at the edge of its decay LMI, and two gains: ``M X^-1``
    itself, and ``(1 +- 5e-9) M X^-1`` in the direction that breaks the LMI. At the largest alpha
    ``(X, M)`` certify, the LMI has a null vector ``v``; scaling K by ``1 + s eta`` moves the LMI's top
    eigenvalue by about ``-s eta v' He(B M) v``; alpha is set below that limit by a quarter of the move,
    so that ``(X, M)`` still certify it and the scaled K does not."""
    v = _plant()
    doc = make_result([v], "state", alpha=0.5)
    X, M = np.array(doc["lmi"]["X"]), np.array(doc["lmi"]["M"])
    A, B = v["A"], v["B"]
    L = A @ X - B @ M
    Ri = np.linalg.inv(np.linalg.cholesky(X))
    w, U = np.linalg.eigh(Ri @ (L + L.T) @ Ri.T)
    alpha_star = -float(w[-1]) / 2
    null = Ri.T @ U[:, -1]                       # L_M(alpha*) null = 0
    BM = B @ M
    push = float(null @ (BM + BM.T) @ null)
    eta, sign = 5e-9, -np.sign(push)
    move = eta * abs(push)
    alpha = alpha_star - move / (8 * float(null @ X @ null))
    K0 = np.linalg.solve(X.T, M.T).T
    K = K0 * (1 + sign * eta)
    assert _decay_lmi_max(A, B, X, M, alpha) < 0 < _decay_lmi_max(A, B, X, K @ X, alpha)
    base = copy.deepcopy(doc)
    base["design"]["region"]["alpha"] = float(alpha)
    return _with_gain(base, K0, v), _with_gain(base, K, v)


def _with_gain(doc: dict, K: np.ndarray, v: dict) -> dict:
    """``doc`` implementing ``K`` everywhere it appears (gain, blocks, realized controller)."""
    out = copy.deepcopy(doc)
    n = K.shape[1]
    ctrl, blocks = controller("state", K, v["S"], v["E"], n // 2, n)
    out["gain"].update({"K": K.tolist(), **{k: None if b is None else np.asarray(b).tolist()
                                             for k, b in blocks.items()}})
    out["controller"].update({k: np.asarray(ctrl[k]).tolist() for k in ("Ac", "Bc", "Cc", "Dc")})
    return out


def test_the_float_layer_certifies_the_implemented_gain():
    base, forged = _thin_margin_document()
    cert = verify(base, exact=False)
    ids = {c.id: c for c in cert.checks}
    assert "lmi.gain.alpha.v1" in ids and ids["lmi.gain.alpha.v1"].status is Status.PASS
    bad = verify(forged, exact=False)
    checks = {c.id: c for c in bad.checks}
    assert checks["consistency.gain"].status is Status.PASS      # within its 1e-8 tolerance
    assert checks["lmi.alpha.v1"].status is Status.PASS          # (X, M) still certify alpha
    assert checks["lmi.gain.alpha.v1"].status is not Status.PASS  # ... but not the stored K
    assert bad.verdict.value != "certified"


def test_the_exact_layer_refuses_it_too():
    _, forged = _thin_margin_document()
    checks = {c.id: c for c in verify(forged).checks}
    assert checks["lmi-exact.gain"].status is not Status.PASS
    assert "lmi.gain.alpha.v1" not in checks            # the float repeat only runs without it
