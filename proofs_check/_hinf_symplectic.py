"""Part of :mod:`proofs_check.hinf`: the eigenvalues of a Hamiltonian matrix by SLICOT ``MB03XD``.

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").

``MB03XD`` (Benner--Mehrmann--Xu 1998: symplectic URV and periodic Schur decompositions) is backward
stable and keeps the pairing :math:`(\\lambda, -\\lambda)` in floating point, at about a third of the
work of the unstructured QR algorithm on the :math:`2n \\times 2n` matrix. The compiled routine ships
inside slycot's extension module (slycot wraps AB13DD, which calls it, but not MB03XD itself); it is
called here through ``ctypes`` with the gfortran calling convention, without importing slycot. When
slycot is not installed, or the routine reports a failure, :func:`hamiltonian_eigenvalues` returns
``None`` and the caller uses the dense eigenvalues (numpy) instead.
"""

from __future__ import annotations

import ctypes
import glob
import importlib.util
import os
from typing import Any

import numpy as np

_ROUTINE: list[Any] = []          # [] not looked up yet, [None] unavailable, [function] loaded
_WORKSPACE: dict[int, int] = {}   # LDWORK by order (a fresh DWORK per call: the call releases the GIL)


def _load() -> Any:
    """``mb03xd_`` from slycot's extension module, or ``None``."""
    if not _ROUTINE:
        routine = None
        try:
            spec = importlib.util.find_spec("slycot")
            folder = os.path.dirname(spec.origin) if spec and spec.origin else ""
            for path in sorted(glob.glob(os.path.join(folder, "_wrapper*.so"))):
                routine = getattr(ctypes.CDLL(path), "mb03xd_", None)
                if routine is not None:
                    routine.restype = None
                    break
        except (ImportError, OSError, ValueError):
            routine = None
        _ROUTINE.append(routine)
    return _ROUTINE[0]


def available() -> bool:
    """Whether ``MB03XD`` can be called."""
    return _load() is not None


def _workspace(n: int) -> np.ndarray:
    """A fresh ``DWORK`` of the blocked optimum (the size from one workspace query per order), so
    that concurrent calls from threads never share one."""
    if n not in _WORKSPACE:
        _WORKSPACE[n] = max(2, 7 * n + n * n, _optimal_workspace(n))
    return np.zeros(_WORKSPACE[n])


def _optimal_workspace(n: int) -> int:
    query = np.zeros(2)
    _call(np.zeros((n, n), order="F"), np.zeros((n, n + 1), order="F"), np.zeros(n), np.zeros(n),
          query, -1)
    return int(query[0])


def _call(a, qg, wr, wi, dwork, ldwork: int) -> int:
    n = a.shape[0]
    t = np.empty((max(n, 1), max(n, 1)), order="F")
    dummy, scale = np.zeros(1), np.zeros(max(n, 1))
    ilo, info = ctypes.c_int(0), ctypes.c_int(0)
    ld = ctypes.byref(ctypes.c_int(max(n, 1)))
    one = ctypes.byref(ctypes.c_int(1))
    ptr = [ctypes.c_void_p(x.ctypes.data) for x in (a, qg, t, dummy, wr, wi, scale, dwork)]
    length = ctypes.c_size_t(1)     # gfortran passes the length of each CHARACTER argument last
    _load()(b"N", b"E", b"N", b"N", ctypes.byref(ctypes.c_int(n)), ptr[0], ld, ptr[1], ld, ptr[2], ld,
            ptr[3], one, ptr[3], one, ptr[3], one, ptr[3], one, ptr[4], ptr[5], ctypes.byref(ilo),
            ptr[6], ptr[7], ctypes.byref(ctypes.c_int(ldwork)), ctypes.byref(info),
            length, length, length, length)
    return info.value


def hamiltonian_eigenvalues(A, G, Q) -> tuple[np.ndarray, float] | None:
    r"""Eigenvalues of :math:`\begin{bmatrix} A & G \\ Q & -A^T \end{bmatrix}` (``G``, ``Q``
    symmetric) with nonnegative imaginary part (real ones: the positive of each pair) and the matrix's
    1-norm, or ``None`` (routine unavailable or failed). Every eigenvalue of the matrix is one of
    :math:`\pm\lambda, \pm\bar\lambda` for a returned :math:`\lambda`."""
    if not available():
        return None
    n = A.shape[0]
    a = np.array(A, dtype=float, order="F")
    qg = np.zeros((n, n + 1), order="F")
    qg[:, :n] = np.tril(Q)
    qg[:, 1:] += np.triu(G)
    wr, wi = np.zeros(n), np.zeros(n)
    dwork = _workspace(n)
    if _call(a, qg, wr, wi, dwork, dwork.size) != 0 or not (np.isfinite(wr).all()
                                                             and np.isfinite(wi).all()):
        return None
    return wr + 1j * wi, float(dwork[1])
