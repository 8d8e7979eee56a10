"""controller.mat: the gain and the realized controller for MATLAB/Simulink.

Equation numbers refer to the paper cited in README.md: the gain ``K`` with its parts ``K1 K2 K3``
(Eq. (21) for position feedback, Eq. (41) for velocity feedback) and the realized controller
``xi' = Ac xi + Bc y_m``, ``u = Cc xi + Dc y_m``, all read from the plain results document.
"""

from __future__ import annotations

import io
from typing import Any

import numpy as np


def controller_mat(doc: dict[str, Any]) -> bytes:
    """controller.mat (MATLAB 5 format) of the results document: 2-D float arrays ``K K1 K2 K3 Ac Bc Cc Dc``."""
    import scipy.io

    g, c = doc["gain"], doc["controller"]
    arrays = {k: g.get(k) for k in ("K", "K1", "K2", "K3")}
    arrays.update({k: c.get(k) for k in ("Ac", "Bc", "Cc", "Dc")})
    out = {k: np.atleast_2d(np.array(v if v is not None else np.zeros((0, 0)), dtype=float))
           for k, v in arrays.items()}
    buf = io.BytesIO()
    scipy.io.savemat(buf, out)
    return buf.getvalue()
