"""Verified enclosure of the eigenvalues of every real matrix in an entrywise interval ``[A - F, A + F]``.

Equation numbers in this package refer to the paper in ``../shared/paper/``; this module implements no
equation of the paper, only the eigenvalue inclusion the pole families (Eq. (13)) decide with.

Theorem (Gershgorin on a verified similarity; Rump, "Verification methods: rigorous results using
floating-point arithmetic", Acta Numerica 19 (2010), and Wilkinson, *The Algebraic Eigenvalue
Problem*, 1965, Ch. 2). Let ``V`` be the computed eigenvector matrix of ``A`` with computed eigenvalues
``lam``, ``Y`` a computed approximate inverse of ``V`` and ``E = I - Y V``. If ``||E||_inf < 1`` then
``V`` is invertible, ``V^{-1} = (I - E)^{-1} Y`` and, for every ``Delta`` with ``|Delta| <= F``,

.. math::

    V^{-1} (A + \\Delta) V = \\Lambda + (I - E)^{-1} Y (R + \\Delta V), \\qquad R = A V - V \\Lambda,

so :math:`|V^{-1}(A + \\Delta)V - \\Lambda| \\le P := (I - \\bar E)^{-1} G` with ``Ebar >= |E|`` and
``G >= |Y (R + Delta V)|`` rigorous bounds of the floating products (:math:`|fl(XZ) - XZ| \\le \\gamma
|X||Z|`; ``G = |fl(Y R)| + gamma |Y||R| + |Y| (err_R + F |V|)`` keeps the cancellation in ``Y R``).
Gershgorin's theorem on ``D^{-1} (...) D`` for any positive diagonal ``D`` puts every eigenvalue of
every such matrix in the union of the discs ``|z - lam_i| <= rho_i = P_ii + sum_{j != i} P_ij d_j /
d_i``, and a connected union of ``k`` discs disjoint from the others holds exactly ``k`` of them (the
discs contain the true Gershgorin discs, and the counting argument deforms the off-diagonal part).

``D`` is the Perron vector of ``diag(w)^{-1} P_off`` for target widths ``w`` (Collatz--Wielandt: it
minimises ``max_i rho_i / w_i``), so eigenvalues spread over many decades each get a radius in their
own scale; the unscaled discs are kept when they are better. A loop whose discs are still wide for
its widths is refined (:func:`_refined`): three Newton corrections of the eigenpairs, the
eigenvectors kept as an unevaluated pair ``V + W`` and the residual ``R`` formed in about twice the
working precision (error-free splitting of the matrix products, Ozaki, Ogita, Oishi, Rump 2012, and
compensated sums, Ogita, Rump, Oishi 2005), then verified again; the better discs are kept. When ``V`` cannot be verified invertible (``||E||_inf >= 1``: a defective matrix,
Jordan blocks, rigid-body modes) the enclosure falls back to Gershgorin's discs of ``A`` itself with
the interval, which is sound and usually wide: the decision it feeds is then inconclusive rather
than wrong. A Jordan block that ``eig`` resolves into a verified similarity gets discs that are tiny
without an interval (its eigenvalue is exact) and wide with one (``|Y| F |V|`` is large).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

EPS = float(np.finfo(float).eps)
_TINY = 2.0 ** -960     # absolute slack per bound entry: underflow in the products (<= n 2^-1074 each)
_PERRON_STEPS = 12
_NEWTON_STEPS = 3     # corrections of the eigenpairs before the refined verification
_REFINE_ABOVE = 1e-9   # radius / width above which a loop is refined (:func:`_refined`)


@dataclass(frozen=True)
class Enclosure:
    """Discs ``|z - centers[k, i]| <= radii[k, i]`` whose union holds every eigenvalue of every matrix of
    the interval around loop ``k``; a connected component of ``c`` discs holds exactly ``c`` of them.
    ``eigenvalues`` are the computed ones; ``verified[k]`` is false where the fallback was used (the
    centers are then the diagonal of the loop). Non-finite loops have NaN centers and infinite radii."""

    eigenvalues: np.ndarray
    centers: np.ndarray
    radii: np.ndarray
    verified: np.ndarray

    def components_within(self, mask: np.ndarray) -> np.ndarray:
        """``(k, n)``: the connected component of disc ``i`` lies within ``mask`` (touching discs are
        joined, with a relative slack so that rounding in the distances can only join, never
        separate; an infinite radius touches everything). Transitive closure by repeated squaring."""
        c, r = self.centers, self.radii
        n = c.shape[-1]
        with np.errstate(invalid="ignore"):
            touch = (np.abs(c[:, :, None] - c[:, None, :])
                     <= (r[:, :, None] + r[:, None, :]) * (1 + 8 * EPS) + _TINY)
        touch |= ~np.isfinite(r[:, :, None] + r[:, None, :])
        reach = (touch | np.eye(n, dtype=bool)).astype(float)
        for _ in range(max(1, int(np.ceil(np.log2(max(n, 2)))))):
            reach = np.minimum(reach @ reach, 1.0)
        return mask & ~np.any((reach > 0) & ~mask[:, None, :], axis=2)


def _gamma(n: int) -> float:
    """Bound factor of a length-``n`` complex dot product and of the rounding of the bound itself:
    ``4 (n + 2) eps = 8 (n + 2) u``, above ``2 sqrt(2) gamma_{n+2}`` (Higham, *Accuracy and Stability*,
    Lemma 3.5 and Eq. (3.13)) for every summation order."""
    return 4.0 * (n + 2) * EPS


def _up(x: np.ndarray, n: int) -> np.ndarray:
    """A floating bound computed from nonnegative data, pushed up past its own rounding."""
    return x * (1.0 + _gamma(n)) + _TINY


def _complex(re: np.ndarray, im: np.ndarray) -> np.ndarray:
    out = np.empty(np.broadcast_shapes(re.shape, im.shape), dtype=complex)
    out.real, out.imag = re, im
    return out


def _mm(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """``X @ Y`` through real BLAS products (numpy's stacked complex matmul does not call ``zgemm`` and
    is ~40 times slower); the error stays below ``sqrt(2) gamma_{n+1} |X| |Y| <= _gamma(n) |X| |Y|``."""
    xc, yc = np.iscomplexobj(X), np.iscomplexobj(Y)
    if not (xc or yc):
        return X @ Y
    if not xc:
        return _complex(X @ Y.real, X @ Y.imag)
    if not yc:
        return _complex(X.real @ Y, X.imag @ Y)
    return _complex(X.real @ Y.real - X.imag @ Y.imag, X.real @ Y.imag + X.imag @ Y.real)


def _inverse(V: np.ndarray) -> np.ndarray:
    """Approximate inverses of a stack; NaN where LAPACK finds a matrix singular (it need not be
    accurate: ``E = I - Y V`` is bounded rigorously)."""
    try:
        return np.linalg.inv(V)
    except np.linalg.LinAlgError:
        out = np.full_like(V, np.nan)
        for k in range(V.shape[0]):
            try:
                out[k] = np.linalg.inv(V[k])
            except np.linalg.LinAlgError:
                pass
        return out


def _yr_bound(Y: np.ndarray, R: np.ndarray, err: np.ndarray) -> np.ndarray:
    """``G >= |Y R_true|`` for ``|R_true - R| <= err``: the computed product keeps its cancellation,
    ``|fl(Y R)| + gamma |Y| |R| + |Y| err``."""
    n = R.shape[-1]
    absY = np.abs(Y)
    return _up(np.abs(_mm(Y, R)) + _gamma(n) * (absY @ np.abs(R)) + absY @ err, n)


def _neumann(Ebar: np.ndarray, G: np.ndarray) -> np.ndarray:
    """``P >= (I - Ebar)^{-1} G`` from row sums ``e`` of ``Ebar``: ``(I - Ebar)^{-1} G = G +
    Ebar (I - Ebar)^{-1} G`` and ``||((I - Ebar)^{-1} G)_{:, j}||_inf <= max_i G_ij / (1 - alpha)``,
    ``alpha = ||Ebar||_inf``; ``inf`` where ``alpha < 1`` fails."""
    n = G.shape[-1]
    with np.errstate(all="ignore"):
        e = _up(Ebar.sum(axis=2), n)
        alpha = e.max(axis=1)
        c = G.max(axis=1) / ((1.0 - alpha) * (1.0 - 4 * EPS))[:, None]
        P = _up(G + e[:, :, None] * c[:, None, :], n)
    bad = ~(alpha < 1.0) | ~np.all(np.isfinite(P), axis=(1, 2))
    P[bad] = np.inf
    return P


def _similarity_bound(A: np.ndarray, F: np.ndarray, lam: np.ndarray, V: np.ndarray,
                      Y: np.ndarray) -> np.ndarray:
    """Entrywise bound ``P >= |V^{-1} (A + Delta) V - Lambda|`` for all ``|Delta| <= F`` (module
    docstring), ``E = I - Y V`` and ``R = A V - V Lambda`` formed in floating point."""
    n = A.shape[-1]
    g = _gamma(n)
    absV, absY = np.abs(V), np.abs(Y)
    with np.errstate(all="ignore"):
        Ebar = _up(np.abs(np.eye(n) - _mm(Y, V)) + g * (absY @ absV), n)
        R = _mm(A, V) - V * lam[:, None, :]
        err = _up(EPS * np.abs(R) + g * (np.abs(A) @ absV + absV * np.abs(lam)[:, None, :])
                  + F @ absV, n)
        return _neumann(Ebar, _yr_bound(Y, R, err))


_SPLIT = 134217729.0   # 2^27 + 1, Veltkamp's splitting constant


def _two_product(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``a b = x + y`` exactly (Dekker), barring overflow and underflow."""
    x = a * b
    c = _SPLIT * a
    ah = c - (c - a)
    al = a - ah
    c = _SPLIT * b
    bh = c - (c - b)
    bl = b - bh
    return x, al * bl - (((x - ah * bh) - al * bh) - ah * bl)


def _sum2(arrays: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Compensated sum, elementwise (cascaded TwoSum; Ogita, Rump, Oishi, "Accurate sum and dot
    product", SIAM J. Sci. Comput. 26 (2005), Alg. 4.4 and Prop. 4.5): ``|res - sum a| <= u |sum a| +
    gamma_{L-1}^2 sum |a|`` for ``L`` arrays. Returns ``res`` and the bound, rounded up."""
    p, s, size = arrays[0], np.zeros_like(arrays[0]), np.abs(arrays[0])
    for a in arrays[1:]:
        t = p + a                          # TwoSum (Knuth), error-free in any order
        z = t - p
        s = s + ((p - (t - z)) + (a - z))
        p = t
        size = size + np.abs(a)
    res = p + s
    L = len(arrays)
    g = L * EPS / 2 / (1 - L * EPS / 2)
    return res, _up(EPS * np.abs(res) + 2 * g * g * size, L)


def _split(X: np.ndarray, axis: int, bits: int) -> tuple[np.ndarray, np.ndarray]:
    """``X = X1 + X2`` exactly, ``X1`` on the grid ``2^(e - bits)`` of its row (``axis=-1``) or column
    (``axis=-2``) with ``max |X| < 2^e``, ``|X2| <= 2^(e - bits)`` (Rump, Ogita, Oishi, "Accurate
    floating-point summation I", SIAM J. Sci. Comput. 31 (2008), ExtractScalar, Lemma 3.3)."""
    e = np.frexp(np.max(np.abs(X), axis=axis, keepdims=True))[1]
    sigma = np.ldexp(1.0, e + 53 - bits)
    X1 = (X + sigma) - sigma
    return X1, X - X1


def _product(A: np.ndarray, X: np.ndarray) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """``A X = sum(exact) + P2 + delta`` for real stacks: with ``A = A1 + A21 + A22`` (rows) and ``X =
    X1 + X21 + X22`` (columns) split twice by :func:`_split`, ``A1 X1``, ``A1 X21``, ``A21 X1`` are
    exact (every product and partial sum is an integer below ``2^53`` times the unit of its row and
    column, whatever the order or FMA of the BLAS), ``P2 = fl(A1 X22 + A21 X2 + A22 X)`` is of relative
    size ``2^(-2 bits)`` and ``|delta| <= err`` (Ozaki, Ogita, Oishi, Rump, "Error-free transformations
    of matrix multiplication", Numer. Algorithms 59 (2012))."""
    n = A.shape[-1]
    bits = (53 - int(np.ceil(np.log2(n + 1)))) // 2 - 1      # n (2^bits + 1)^2 < 2^53
    A1, A2 = _split(A, -1, bits)
    A21, A22 = _split(A2, -1, bits)
    X1, X2 = _split(X, -2, bits)
    X21, X22 = _split(X2, -2, bits)
    t = [A1 @ X22, A21 @ X2, A22 @ X]
    bound = np.abs(A1) @ np.abs(X22) + np.abs(A21) @ np.abs(X2) + np.abs(A22) @ np.abs(X)
    err = _up(_gamma(n) * bound + EPS * (np.abs(t[0]) + np.abs(t[1]) + np.abs(t[2])), n)
    return [A1 @ X1, A1 @ X21, A21 @ X1], t[0] + t[1] + t[2], err


def _pair_residual(A: np.ndarray, V: np.ndarray, W: np.ndarray | None, c: np.ndarray):
    """``R = A (V + W) - (V + W) diag(c)`` for the unevaluated pair ``V + W`` (``W`` small or absent)
    in about twice the working precision (:func:`_product`, :func:`_two_product`, :func:`_sum2`),
    real and imaginary parts, with a rigorous bound ``err >= |R_true - R|``."""
    n = A.shape[-1]
    cr, ci = c.real[:, None, :], c.imag[:, None, :]

    def part(real: bool) -> tuple[np.ndarray, np.ndarray]:
        exact: list[np.ndarray] = []
        rounded: list[np.ndarray] = []
        err = np.zeros(A.shape[:1] + V.shape[1:])
        for X in (V,) if W is None else (V, W):
            Xr, Xi = X.real, X.imag
            P1, P2, e = _product(A, Xr if real else Xi)
            exact.extend(P1)
            rounded.append(P2)
            err = err + e
            pairs = [(-Xr, cr), (Xi, ci)] if real else [(-Xr, ci), (-Xi, cr)]
            for x, y in pairs:
                exact.extend(_two_product(x, y))
        res, bound = _sum2(exact + rounded)
        return res, bound + err
    re, err_re = part(True)
    im, err_im = part(False)
    return re + 1j * im, _up(err_re + err_im, n)


def _refined(A: np.ndarray, F: np.ndarray, lam: np.ndarray, V: np.ndarray, Y: np.ndarray):
    """Centers and similarity bound after ``_NEWTON_STEPS`` first-order corrections of the eigenpairs,
    with the residuals in about twice the working precision (:func:`_pair_residual`).

    With ``T = Y R``: centers ``c + diag(T)`` and eigenvectors ``(V + W)(I + C)``, ``C_ij = T_ij /
    (c_j - c_i)`` (skipped within clusters), kept as the unevaluated pair ``V + W`` so that the
    residual stays accurate beyond double precision. Nothing in the correction needs to be exact:
    the final pairs are verified afresh with ``Y`` as approximate inverse."""
    n = A.shape[-1]
    g = _gamma(n)
    idx = np.arange(n)
    W = np.zeros_like(V)
    c = lam
    with np.errstate(all="ignore"):
        R = _pair_residual(A, V, None, c)[0]
        for _ in range(_NEWTON_STEPS):
            T = _mm(Y, R)
            gap = c[:, None, :] - c[:, :, None]
            C = np.where(np.abs(T) < 1e-3 * np.abs(gap), T / gap, 0.0)
            C[:, idx, idx] = 0.0
            c = c + np.diagonal(T, axis1=1, axis2=2)
            W = W + (_mm(V, C) + _mm(W, C))
            R, err = _pair_residual(A, V, W, c)
        absVW, absY = np.abs(V) + np.abs(W), np.abs(Y)
        Ebar = _up(np.abs(np.eye(n) - _mm(Y, V) - _mm(Y, W)) + g * (absY @ absVW), n)
        return c, _neumann(Ebar, _yr_bound(Y, R, err + _up(F @ absVW, n)))


def _radii(P: np.ndarray, d: np.ndarray) -> np.ndarray:
    """``rho_i = P_ii + sum_{j != i} P_ij d_j / d_i`` (rounded up), Gershgorin on ``D^{-1} M D``."""
    n = P.shape[-1]
    with np.errstate(all="ignore"):
        Q = P * (d[:, None, :] / d[:, :, None])
        idx = np.arange(n)
        Q[:, idx, idx] = P[:, idx, idx]
        rho = _up(Q.sum(axis=2), n)
    return np.where(np.isnan(rho), np.inf, rho)


def _perron_weights(P: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """Approximate Perron vector of ``diag(widths)^{-1} P_off`` (any positive vector is sound)."""
    n = P.shape[-1]
    with np.errstate(all="ignore"):
        W = P / widths[:, :, None]
    W[:, np.arange(n), np.arange(n)] = 0.0
    W = np.where(np.isfinite(W), W, 0.0)
    d = np.ones(widths.shape)
    for _ in range(_PERRON_STEPS):
        d = np.einsum("kij,kj->ki", W, d)
        top = d.max(axis=1, keepdims=True)
        top = np.where(top > 0, top, 1.0)
        d = np.maximum(d / top, 1e-150)
    return d


def _gershgorin(P: np.ndarray, widths: np.ndarray | None) -> np.ndarray:
    """Radii: unscaled discs, or the Perron-scaled ones where their worst ``rho_i / w_i`` is smaller."""
    rho = _radii(P, np.ones(P.shape[:2]))
    if widths is None or P.shape[-1] < 2:
        return rho
    scaled = _radii(P, _perron_weights(P, widths))
    with np.errstate(all="ignore"):
        better = np.max(scaled / widths, axis=1) < np.max(rho / widths, axis=1)
    return np.where(better[:, None], scaled, rho)


def enclose_eigenvalues(A: np.ndarray, F: np.ndarray | None = None,
                        widths: Callable[[np.ndarray], np.ndarray] | None = None) -> Enclosure:
    """Verified discs around the computed eigenvalues of a stack ``A`` of shape ``(k, n, n)``.

    ``F`` (same shape, nonnegative) is the entrywise radius of the interval around each loop.
    ``widths(centers) -> (k, n)`` gives the positive scale each disc is measured in (for instance the
    distance of the eigenvalue to the boundary of a region); the disc weights are balanced against it,
    and the loops whose worst ``radius / width`` exceeds ``_REFINE_ABOVE`` are refined and verified
    again (:func:`_refined`), keeping the better discs.
    """
    A = np.asarray(A, dtype=float)
    k, n, _ = A.shape
    F = np.zeros_like(A) if F is None else np.asarray(F, dtype=float)
    finite = np.all(np.isfinite(A), axis=(1, 2)) & np.all(np.isfinite(F), axis=(1, 2))
    A0 = np.where(finite[:, None, None], A, 0.0)
    F0 = np.where(finite[:, None, None], F, 0.0)
    lam, V = np.linalg.eig(A0)
    lam, V = lam.astype(complex), V.astype(complex)
    Y = _inverse(V)
    P = _similarity_bound(A0, F0, lam, V, Y)
    verified = np.all(np.isfinite(P), axis=(1, 2)) & finite
    centers = lam.copy()
    _fallback(A0, F0, ~verified, centers, P)
    scale = None if widths is None else (lambda c: _positive(widths(c), c))
    radii = _gershgorin(P, None if scale is None else scale(centers))
    worst = _worst(radii, centers, scale)
    redo = np.flatnonzero(finite & (worst > _REFINE_ABOVE))
    if redo.size:
        c2, P2 = _refined(A0[redo], F0[redo], lam[redo], V[redo], Y[redo])
        r2 = _gershgorin(P2, None if scale is None else scale(c2))
        better = _worst(r2, c2, scale) < worst[redo]
        pick = redo[better]
        centers[pick], radii[pick] = c2[better], r2[better]
        verified[pick] = True
    centers[~finite] = np.nan
    radii[~finite] = np.inf
    return Enclosure(eigenvalues=np.where(finite[:, None], lam, np.nan), centers=centers,
                     radii=radii, verified=verified)


def _fallback(A: np.ndarray, F: np.ndarray, mask: np.ndarray, centers: np.ndarray, P: np.ndarray) -> None:
    """Gershgorin on the loop itself where the similarity is not verified: centers ``a_ii``,
    ``P = |A - diag(A)| + F`` (in place)."""
    if not mask.any():
        return
    n = A.shape[-1]
    idx = np.arange(n)
    centers[mask] = np.diagonal(A[mask], axis1=1, axis2=2)
    Pf = np.abs(A[mask]) + F[mask]
    Pf[:, idx, idx] = F[mask][:, idx, idx]
    P[mask] = _up(Pf, n)


def _worst(radii: np.ndarray, centers: np.ndarray, scale) -> np.ndarray:
    """Worst ``radius / width`` of each loop (``width`` = 1 + |center| without a scale)."""
    w = 1.0 + np.abs(centers) if scale is None else scale(centers)
    with np.errstate(all="ignore"):
        out = np.max(radii / w, axis=1)
    return np.where(np.isnan(out), np.inf, out)


def _positive(w: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """Widths floored away from 0 (an eigenvalue on the boundary still gets a finite weight)."""
    scale = np.max(np.abs(centers), axis=1, keepdims=True)
    return np.maximum(np.abs(w), np.maximum(EPS * scale, 1e-300))
