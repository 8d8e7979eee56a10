"""Floating-point re-check of the LMIs of Theorems 1 and 2 with rigorous rounding-error bounds.

Equation numbers refer to the paper in ``../shared/paper/``. From the stored ``X``, ``M``, ``mu`` and the
plant vertices (augmented by :func:`proofs_check.augment.augment`, never taken from the file) every LMI
block is rebuilt at every vertex ``i``, with ``W_i = A_i X - B_i M``:

* ``hinf``, LMI (12): ``[[He(W_i), H_i, X C_i^T - M^T D_i^T], [*, -mu I, G_i^T], [*, *, -I]] < 0``;
* ``alpha``, LMI (14): ``He(W_i) + 2 alpha X < 0``;
* ``radius``, LMI (15): ``[[-r X, W_i], [*, -r X]] < 0``;
* ``theta``, LMI (16): ``[[sin(t) He(W_i), cos(t)(W_i - W_i^T)], [*, sin(t) He(W_i)]] < 0``;
* and ``X > 0``.

The LMIs are affine in beta, so feasibility at the N vertices proves it on the whole polytope (the
Lyapunov matrix X is common).

Each block is formed in floating point while an entrywise bound on the forming error is propagated
(:class:`Tracked`; a product of inner dimension ``k`` contributes ``gamma_k |A||B|`` with
``gamma_k = k u / (1 - k u)``, a sum ``u |a + b|``). The check's margin is ``-lambda_max`` of the computed
block and its tolerance is ``||error||_F + 4 n eps ||L||_2``: the first term bounds the distance of the
computed block to the exact one (Weyl), the second the backward error of the symmetric eigensolver.
``margin > tolerance`` therefore proves the exact LMI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._check import Check
from ._data import ResultData, Vertex
from .augment import augment, augment_radius

U = np.finfo(float).eps / 2
EIG_CONSTANT = 4.0


@dataclass(frozen=True)
class Tracked:
    """A floating-point matrix and an entrywise bound on its distance to the exact value."""

    value: np.ndarray
    error: np.ndarray

    @classmethod
    def exact(cls, value: np.ndarray) -> Tracked:
        value = np.asarray(value, dtype=float)
        return cls(value, np.zeros_like(value))

    @property
    def T(self) -> Tracked:
        return Tracked(self.value.T, self.error.T)


def _gamma(k: int) -> float:
    return k * U / (1 - k * U)


def matmul(a: Tracked, b: Tracked) -> Tracked:
    """Product with error ``gamma_k |a||b| + e_a |b| + (|a| + e_a) e_b``."""
    value = a.value @ b.value
    abs_a, abs_b = np.abs(a.value), np.abs(b.value)
    error = _gamma(max(a.value.shape[1], 1) + 1) * (abs_a @ abs_b)
    error = error + a.error @ abs_b + (abs_a + a.error) @ b.error
    return Tracked(value, error)


def add(a: Tracked, b: Tracked, sign: float = 1.0) -> Tracked:
    """``a + sign * b`` (sign = +-1, exact) with the rounding of the sum."""
    value = a.value + sign * b.value
    return Tracked(value, a.error + b.error + _gamma(1) * np.abs(value))


def scale(c: float, a: Tracked, c_error: float = 0.0) -> Tracked:
    """``c * a`` where the float ``c`` is within ``c_error`` of the exact scalar."""
    value = c * a.value
    error = abs(c) * a.error + c_error * (np.abs(a.value) + a.error) + _gamma(1) * np.abs(value)
    return Tracked(value, error)


def block(rows: list[list[Tracked]]) -> Tracked:
    """Assemble a block matrix of tracked blocks (placement is exact)."""
    return Tracked(np.block([[t.value for t in r] for r in rows]),
                   np.block([[t.error for t in r] for r in rows]))


def symmetric_part(X: np.ndarray) -> Tracked:
    """``(X + X^T) / 2`` as used by the LMIs (exact if ``X`` is stored symmetric)."""
    X = np.asarray(X, dtype=float)
    return scale(0.5, add(Tracked.exact(X), Tracked.exact(X.T)))


def _zeros(r: int, c: int) -> Tracked:
    return Tracked.exact(np.zeros((r, c)))


def _eye(k: int, c: float = 1.0) -> Tracked:
    return Tracked.exact(c * np.eye(k))


def _sincos(theta_deg: float) -> tuple[float, float, float, float]:
    """sin and cos of theta with error bounds (3u for the degree conversion, 2u for libm)."""
    t = theta_deg * math.pi / 180.0
    s, c = math.sin(t), math.cos(t)
    return s, 2 * (3 * U * t + 2 * U * abs(s)), c, 2 * (3 * U * t + 2 * U * abs(c))


def _plant(value: np.ndarray, radius: np.ndarray | None) -> Tracked:
    """A plant matrix whose entries are known to within ``radius`` (the scope's enclosure)."""
    value = np.asarray(value, dtype=float)
    return Tracked(value, np.zeros_like(value) if radius is None else np.asarray(radius, dtype=float))


def lmi_block(name: str, param: float | None, v: Vertex, X: Tracked, M: Tracked,
              r: Vertex | None = None) -> Tracked:
    """The LMI matrix of family ``name`` at the augmented vertex ``v`` (must be negative definite).

    ``r`` bounds the distance of the true plant matrices to ``v`` entrywise; the returned error bound
    then covers every plant in that box (the block is affine in the plant matrices)."""
    def of(f: str) -> Tracked:
        return _plant(getattr(v, f), None if r is None else getattr(r, f))
    if param is None and name != "alpha":
        raise ValueError(f"LMI family {name!r} needs its parameter")
    A, B = of("A"), of("B")
    W = add(matmul(A, X), matmul(B, M), -1.0)
    He = add(W, W.T)
    if name == "hinf":  # LMI (12)
        p, ny = v.H.shape[1], v.C.shape[0]
        Z = add(matmul(of("C"), X), matmul(of("D"), M), -1.0)
        H, G = of("H"), of("G")
        return block([[He, H, Z.T], [H.T, _eye(p, -float(param or 0.0)), G.T], [Z, G, _eye(ny, -1.0)]])
    if name == "alpha":  # LMI (14)
        return add(He, scale(2.0 * float(param or 0.0), X))
    if name == "radius":  # LMI (15)
        rX = scale(-float(param or 0.0), X)
        return block([[rX, W], [W.T, rX]])
    if name == "theta":  # LMI (16)
        s, ds, c, dc = _sincos(float(param or 0.0))
        Gamma, Off = scale(s, He, ds), scale(c, add(W, W.T, -1.0), dc)
        return block([[Gamma, Off], [Off.T, Gamma]])
    raise ValueError(f"unknown LMI family {name!r}; expected hinf, alpha, radius or theta")


def _power_of_two_scaling(L: np.ndarray) -> np.ndarray:
    """``d_i = 2^k`` closest to ``|L_ii|^{-1/2}`` (1 where the diagonal is 0)."""
    diag = np.sqrt(np.abs(np.diag(L)))
    return np.exp2(np.round(-np.log2(np.where(diag > 0, diag, 1.0))))


def _eig_test(value: np.ndarray, error: np.ndarray) -> tuple[float, float, dict[str, Any]]:
    k = value.shape[0]
    lam = np.linalg.eigvalsh(value)
    norm = float(np.max(np.abs(lam)))
    forming = float(np.linalg.norm(error, "fro"))
    solver = EIG_CONSTANT * k * np.finfo(float).eps * norm
    tol = (forming + solver) * (1 + 1e-6)
    margin = -float(lam[-1])
    return margin, tol, {"lambda_max": float(lam[-1]), "norm_L": norm, "forming_error_bound": forming,
                         "eigensolver_bound": solver, "bound": tol, "size": k,
                         "relative_margin": margin / norm if norm > 0 else 0.0}


def negative_definite_check(id: str, family: str, title: str, L: Tracked) -> Check:
    """Check ``L < 0`` from ``-lambda_max`` and the rigorous floating-point tolerance.

    The test is made on ``L`` and, if that is inconclusive, on ``D L D`` with ``D`` a diagonal of
    powers of two (Jacobi scaling). ``D L D`` is a congruence, so definiteness is unchanged;
    multiplying by powers of two is exact in floating point, so the forming-error bound scales to
    ``D |E| D`` exactly. Both tests are rigorous, so they cannot disagree; the scaled one resolves LMIs
    whose states mix units (a suspension LMI mixes metres and newtons: ``||L|| ~ 1e9``).
    """
    k = L.value.shape[0]
    if k == 0:
        return Check.from_margin(id, family, title, math.inf, 0.0, {"size": 0})
    margin, tol, evidence = _eig_test(L.value, L.error)
    if -tol <= margin <= tol:
        d = _power_of_two_scaling(L.value)
        m2, t2, ev2 = _eig_test(L.value * d[:, None] * d[None, :], L.error * d[:, None] * d[None, :])
        if not -t2 <= m2 <= t2:
            ev2.update({"scaling": "D L D, D = diag(2^k) ~ |L_ii|^(-1/2) (exact congruence)",
                        "unscaled_margin": margin, "unscaled_bound": tol})
            margin, tol, evidence = m2, t2, ev2
    return Check.from_margin(id, family, title, margin, tol, evidence)


def region_families(data: ResultData) -> list[tuple[str, float | None]]:
    """LMI families implied by ``design.region`` / ``objective``, plus those listed in ``lmi.families``.

    ``alpha`` null is treated as 0; when no listed family implies Hurwitz stability (hinf, alpha,
    theta), the alpha LMI with alpha = 0 is added so that stability itself is always proved.
    """
    lmi = data.raw.get("lmi") or {}
    listed = set(lmi.get("families") or [])
    reg = data.region
    wanted = set(listed)
    if reg.alpha is not None:
        wanted.add("alpha")
    if reg.radius is not None:
        wanted.add("radius")
    if reg.theta_deg is not None:
        wanted.add("theta")
    if data.objective == "hinf" or hinf_level(data) is not None:
        wanted.add("hinf")   # a stored gamma / mu is a claim: LMI (12) must back it
    if not wanted & {"hinf", "alpha", "theta"}:
        wanted.add("alpha")
    stated = (data.raw.get("design") or {}).get("region") or {}
    params = {"hinf": hinf_level(data), "alpha": _harder(stated.get("alpha"), reg.alpha, math.inf),
              "radius": _harder(stated.get("radius"), reg.radius, 0.0), "theta": reg.theta_deg}
    return [(f, params[f]) for f in ("hinf", "alpha", "radius", "theta") if f in wanted]


def _harder(literal: object, value: float | None, toward: float) -> float | None:
    """The region parameter the LMIs are proved at: ``value`` itself when its literal is an integer
    that binary64 holds exactly (9007199254740993 = 2^53 + 1 reads as 2^53), else the next binary64
    number ``toward`` the harder side -- a larger alpha, a smaller radius -- beyond every real the
    literal can name (a decimal, or an integer above 2^53, is within half an ulp of its binary64
    value on either side: float(0.3) is below 0.3, and an LMI proved at it would prove the weaker
    claim). ``None`` (no such constraint) stays None; alpha ``None`` is 0, exact."""
    if value is None:
        return 0.0 if toward == math.inf else None
    if type(literal) is int and float(value) == literal:   # exact comparison of an int and a float
        return float(value)
    return math.nextafter(float(value), toward)


def hinf_level(data: ResultData) -> float | None:
    """The mu for which LMI (12) is checked: the stored mu, or a value not above gamma^2 so that a
    proof with it proves ``||T||_inf < gamma`` for the printed gamma itself."""
    levels = []
    if data.mu is not None:
        levels.append(data.mu)
    if data.gamma is not None:
        levels.append(math.nextafter(data.gamma * data.gamma * (1 - 4 * U), 0.0))
    return min(levels) if levels else None


_TITLES = {"hinf": "H-infinity LMI (12) of Theorem 1", "alpha": "decay-rate LMI (14) of Theorem 2",
           "radius": "disk LMI (15) of Theorem 2", "theta": "sector LMI (16) of Theorem 2"}


def lmi_checks(data: ResultData, X: Tracked, M: Tracked, prefix: str = "lmi", family: str = "lmi",
               families: list[tuple[str, float | None]] | None = None) -> list[Check]:
    """All LMIs of Theorems 1-2 at every vertex plus ``X > 0`` for the given (tracked) X and M.

    ``families`` defaults to :func:`region_families`; ``M = K X`` (tracked) gives the analysis LMIs.
    """
    checks = [negative_definite_check(f"{prefix}.X", family, "Lyapunov matrix X is positive definite",
                                      scale(-1.0, X))]
    aug = [augment(data.feedback, v) for v in data.vertices]
    radii = augmented_radii(data)
    for name, param in (region_families(data) if families is None else families):
        for i, (v, r) in enumerate(zip(aug, radii, strict=True), start=1):
            cid, title = f"{prefix}.{name}.v{i}", f"{_TITLES[name]} at vertex {i}"
            if param is None:
                checks.append(Check.from_margin(cid, family, title, -math.inf, 0.0,
                                                {"reason": f"parameter of family {name} is missing"}))
                continue
            checks.append(negative_definite_check(cid, family, title,
                                                  lmi_block(name, param, v, X, M, r)))
    return checks


def augmented_radii(data: ResultData) -> list[Vertex | None]:
    """Entrywise enclosure radii of the augmented vertices (``None`` where the vertices are exact)."""
    if data.radii is None:
        return [None] * len(data.vertices)
    return [augment_radius(data.feedback, r) for r in data.radii]


def tracked_X(data: ResultData) -> Tracked:
    """The Lyapunov matrix of the float layer: ``(X + X^T) / 2`` of the stored ``X``, or, for a stored
    factor ``lmi.X_factor``, the computed ``V V^T`` with its forming error (the same matrix as the exact
    layer's, :func:`proofs_check.exact.exact_X`)."""
    if data.X_factor is not None:
        V = Tracked.exact(data.X_factor)
        P = matmul(V, V.T)
        value = 0.5 * (P.value + P.value.T)
        return Tracked(value, 0.5 * (P.error + P.error.T) + U * np.abs(value))
    assert data.X is not None
    return symmetric_part(data.X)


def check_lmis(data: ResultData) -> list[Check]:
    """Family ``lmi``: the stored ``X, M, mu`` satisfy every LMI at every vertex (synthesis mode)."""
    if data.X is None or data.M is None:
        return []
    X = tracked_X(data)
    # with a factor ``V`` the certificate is ``(V V^T, K V V^T)``: the stored M is only its rounding,
    # too far from it for an ill-conditioned X, and no proof uses it
    M = matmul(Tracked.exact(data.K), X) if data.X_factor is not None else Tracked.exact(data.M)
    return lmi_checks(data, X, M)


def check_gain_lmis(data: ResultData) -> list[Check]:
    """Family ``lmi``, ids ``lmi.gain.*``: every LMI once more with ``M' = K X`` (tracked), so that the
    float layer certifies the gain that is implemented and not only ``M X^-1``, which
    ``consistency.gain`` ties to K only within 1e-8 of ``||K|| ||X||``. Run when the exact layer (whose
    ``lmi-exact.gain`` does this exactly) is not; factored certificates already use ``K V V^T``."""
    if data.X is None or data.M is None or data.X_factor is not None:
        return []
    X = tracked_X(data)
    return lmi_checks(data, X, matmul(Tracked.exact(data.K), X), prefix="lmi.gain")


def _relative_gap(check_id: str, title: str, gap: float, scale_: float, threshold: float,
                  evidence: dict) -> Check:
    rel = gap / scale_ if scale_ > 0 else gap
    return Check.from_margin(check_id, "consistency", title, threshold - rel, 0.0,
                             {**evidence, "relative_difference": rel, "threshold": threshold})


def check_consistency(data: ResultData) -> list[Check]:
    """Family ``consistency``: stored ``augmented.vertices``, ``gain.K`` vs ``M X^-1``, symmetric X,
    ``gamma = sqrt(mu)``."""
    checks = []
    stored = (data.raw.get("augmented") or {}).get("vertices")
    if stored is not None:
        worst, where = 0.0, ""
        for i, v in enumerate(data.vertices):
            mine = augment(data.feedback, v)
            for f in ("A", "B", "H", "C", "D", "G"):
                ref = getattr(mine, f)
                try:
                    got = np.array(stored[i][f], dtype=float).reshape(ref.shape)
                except (IndexError, KeyError, TypeError, ValueError):
                    got = np.full(ref.shape, np.inf)
                gap = 0.0 if np.array_equal(got, ref) else float(np.nan_to_num(
                    np.max(np.abs(got - ref), initial=0.0), nan=np.inf)) or np.inf
                if gap > worst or not where:
                    worst, where = gap, f"vertex {i + 1}, {f}"
        if len(stored) != len(data.vertices):
            worst, where = math.inf, "number of vertices"
        # the augmentation only places plant blocks next to 0, I and -I: the stored matrices must be
        # those copies exactly (a tolerance would admit an unstable stored A_aug - B_aug K)
        checks.append(Check.from_margin(
            "consistency.augmented", "consistency", "stored augmented system equals the rebuild "
            "exactly", math.inf if worst == 0 else -math.inf, 0.0,
            {"worst": where, "largest_difference": worst, "threshold": 0.0}))
    if data.X is not None and data.M is not None:
        residual = float(np.linalg.norm(data.K @ data.X - data.M, 2))
        size = float(np.linalg.norm(data.K, 2) * np.linalg.norm(data.X, 2) + np.linalg.norm(data.M, 2))
        checks.append(_relative_gap("consistency.gain", "stored K equals M X^-1 (residual K X - M)",
                                    residual, size, 1e-8, {"residual": residual}))
        asym = float(np.max(np.abs(data.X - data.X.T)))
        checks.append(_relative_gap("consistency.X-symmetric", "stored X is symmetric", asym,
                                    float(np.max(np.abs(data.X))), 1e-12, {}))
    if data.X is not None and data.X_factor is not None:
        VVt = data.X_factor @ data.X_factor.T
        gap = float(np.max(np.abs(data.X - VVt), initial=0.0))
        checks.append(_relative_gap("consistency.X-factor", "stored X is the rounding of V V^T (its stored "
                                    "factor, which the LMI checks use)", gap,
                                    float(np.max(np.abs(VVt), initial=0.0)), 1e-12, {}))
    if data.mu is not None and data.gamma is not None:
        checks.append(_relative_gap("consistency.gamma", "stored gamma equals sqrt(mu) (Theorem 1)",
                                    abs(data.gamma ** 2 - data.mu), abs(data.mu), 1e-9,
                                    {"gamma": data.gamma, "mu": data.mu}))
    return checks
