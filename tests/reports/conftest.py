"""Hand-built results documents (``docs/results-format.md``) for the report tests.

They are built with numpy/scipy only, never with ``lmifb``:

* ``pendulum_result`` -- the paper's inverted pendulum (Section V-A, Eq. (58)), position feedback,
  the paper's gain ``K_tp = [778.1146, 50.2633, 62.2170]`` (Eq. (59)), ``p = ny = 0``, and a
  certificate with passing checks and one failing check (verdict not-certified).
* ``mimo_result`` -- a two-mass, two-input plant with two interval parameters (4 vertices), velocity
  feedback, a gain from an LQR on the augmented system (Eqs. (37)-(41)), ``p = 1``, ``ny = 2``,
  and a certified certificate.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import scipy.linalg

PENDULUM_K = [778.1146, 50.2633, 62.2170]


def _check(id_, family, title, margin, tolerance=1e-9, evidence=None):
    status = "pass" if margin > tolerance else ("fail" if margin < -tolerance else "inconclusive")
    return {"id": id_, "family": family, "title": title, "status": status,
            "passed": status == "pass", "margin": margin, "tolerance": tolerance,
            "evidence": evidence or {}}


def _certificate(checks, scope):
    failed = [c["id"] for c in checks if c["status"] == "fail"]
    inconclusive = [c["id"] for c in checks if c["status"] == "inconclusive"]
    verdict = "not-certified" if failed else ("inconclusive" if inconclusive else "certified")
    return {"verdict": verdict, "checker": "proofs_check 0.1.0", "checks": checks,
            "failed": failed, "inconclusive": inconclusive, "scope": scope}


def _position_augmented(A, B, C, D, H, G):
    n, m = B.shape
    return {"A": np.block([[A, B], [np.zeros((m, n + m))]]).tolist(),
            "B": np.vstack([np.zeros((n, m)), np.eye(m)]).tolist(),
            "H": np.vstack([H, np.zeros((m, H.shape[1]))]).tolist(),
            "C": np.hstack([C, D]).tolist(), "D": np.zeros((C.shape[0], m)).tolist(),
            "G": G.tolist()}


def _pendulum_vertices():
    A = np.array([[0.0, 1.0], [-19.6, 0.0]])
    empty_h, empty_c = np.zeros((2, 0)), np.zeros((0, 2))
    out = []
    for b in (36.3636, 44.4444):
        B = np.array([[0.0], [b]])
        out.append((A, B, empty_c, np.zeros((0, 1)), empty_h, np.zeros((0, 0))))
    return out


def _pendulum_checks():
    eig = [-14.4278, 26.0102]
    return [
        _check("controllability.plant.v1", "controllability", "(A1, B1) controllable", 0.0275),
        _check("controllability.augmented.v2", "controllability", "(A_tp2, B_tp2) controllable", 0.031),
        _check("theorems.kinematic", "theorems", "d' = S v + E w at every vertex, S invertible", 1.0),
        _check("lmi.alpha.v1", "lmi", "LMI (14), alpha = 2, vertex 1", 3.1e-4, 2.2e-12),
        _check("lmi.radius.v2", "lmi", "LMI (15), r = 40, vertex 2", 1.7e-4, 2.9e-12),
        _check("poles.v1", "poles", "eigenvalues of A_cl,1 in S(2, 40, -)", 12.43, 1e-10,
               {"max_real": -14.4278, "eigenvalues": [eig, [eig[0], -eig[1]], [-33.3614, 0.0]]}),
        _check("poles-grid.simplex", "poles-grid", "eigenvalues on 201 simplex points", 3.97, 1e-10),
        _check("poles-box.mass", "poles-box", "eigenvalues on the box m in [0.09, 0.11] (41 points)",
               -0.07, 1e-10, {"worst_point": {"m": 0.11}, "max_abs": 40.07}),
        _check("equivalence.similarity", "equivalence", "position realization similar to design loop",
               1.0, 1e-9, {"T_condition": 3.2e3}),
    ]


@pytest.fixture
def pendulum_result():
    """The paper's inverted pendulum with position feedback (not certified: one box check fails)."""
    vertices = _pendulum_vertices()
    K1, K2, K3 = PENDULUM_K
    plant_vertices = [{"A": A.tolist(), "B": B.tolist(), "H": H.tolist(), "C": C.tolist(),
                       "D": D.tolist(), "G": G.tolist()} for A, B, C, D, H, G in vertices]
    return {
        "schema": "lmifb/result/v1", "name": "inverted-pendulum-position",
        "design": {"feedback": "position", "objective": "feasible",
                   "region": {"alpha": 2.0, "radius": 40.0, "theta_deg": None},
                   "limits": None, "mode": "synthesis"},
        "plant": {"n": 2, "q": 1, "m": 1, "p": 0, "ny": 0,
                  "names": {"states": ["phi", "phi_dot"], "inputs": ["tau"], "disturbances": [],
                            "outputs": []},
                  "vertices": plant_vertices, "S": [[1.0]], "E": [[]], "canonical": True,
                  "parametric": {"parameters": {"m": {"min": 0.09, "max": 0.11},
                                                "l": {"value": 0.5}, "g": {"value": 9.8}},
                                 "interval_parameters": ["m"],
                                 "vertex_parameters": [{"m": 0.11}, {"m": 0.09}],
                                 "expressions": {}, "affine": {"m": False}}},
        "augmented": {"kind": "position", "n": 3, "state_names": ["phi", "phi_dot", "tau"],
                      "vertices": [_position_augmented(*v) for v in vertices]},
        "gain": {"K": [PENDULUM_K], "K1": [[K1]], "K2": [[K2]], "K3": [[K3]], "source": "synthesized"},
        "lmi": {"X": [[0.0821, 0.0025, 0.0018], [0.0025, 0.0001, 0.0001], [0.0018, 0.0001, 0.0001]],
                "M": [[1.0, 2.0, 3.0]], "mu": None, "gamma": None, "epsilon": 1e-7,
                "families": ["alpha", "radius"], "scaling": {"state_scale": [1.0, 1.0, 1.0]}},
        "controller": {"kind": "position", "Ac": [[-K3]], "Bc": [[-K1 + K3 * K2]], "Cc": [[1.0]],
                       "Dc": [[-K2]], "nc": 1, "measurements": ["phi"],
                       "measurement_kind": ["position"], "state_names": ["z1"],
                       "initialization": {"rule": "z(0) = u(0) + K2 S^-1 d(0); paper's choice "
                                                  "u(0) = -K2 S^-1 d(0) gives z(0) = 0",
                                          "default": "z(0) = 0"}},
        "solver": {"name": "CLARABEL", "version": "0.11.1", "status": "optimal",
                   "solve_time_s": 0.011, "setup_time_s": 0.04, "total_time_s": 0.052,
                   "objective_value": 0.0},
        "certificate": _certificate(_pendulum_checks(), "Closed-loop eigenvalues in S(2, 40, -) for "
                                    "every plant in the convex hull of the 2 vertices (m in [0.09, 0.11])."),
        "simulations": None,
        "versions": {"lmifb": "0.1.0", "python": "3.11.7", "numpy": np.__version__},
    }


def _mimo_vertices(k2_values=(80.0, 120.0), m1_values=(1.0, 1.5)):
    """Two masses, spring k1 to ground and k2 between, one force on each mass, one disturbance."""
    out = []
    for m1 in m1_values:
        for k2 in k2_values:
            k1, m2 = 50.0, 0.8
            stiffness = np.array([[-(k1 + k2) / m1, k2 / m1], [k2 / m2, -k2 / m2]])
            A = np.block([[np.zeros((2, 2)), np.eye(2)], [stiffness, -0.2 * np.eye(2)]])
            B = np.vstack([np.zeros((2, 2)), np.diag([1 / m1, 1 / m2])])
            H = np.array([[0.0], [0.0], [1.0 / m1], [0.0]])
            C = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])
            out.append({"A": A, "B": B, "H": H, "C": C, "D": np.zeros((2, 2)), "G": np.zeros((2, 1))})
    return out


def _velocity_augmented(v):
    n, m = v["B"].shape
    return {"A": np.block([[v["A"], np.zeros((n, m))], [np.zeros((m, n + m))]]),
            "B": np.vstack([v["B"], -np.eye(m)]), "H": np.vstack([v["H"], np.zeros((m, 1))]),
            "C": np.hstack([v["C"], np.zeros((2, m))]), "D": v["D"], "G": v["G"]}


def _lqr(A, B):
    P = scipy.linalg.solve_continuous_are(A, B, np.eye(A.shape[0]) * 10.0, np.eye(B.shape[1]))
    return B.T @ P


def _listify(d):
    return {k: np.asarray(v).tolist() for k, v in d.items()}


@pytest.fixture
def mimo_result():
    """Two-mass, two-input plant, 4 vertices, velocity feedback, H-infinity objective, certified."""
    plant_v = _mimo_vertices()
    aug_v = [_velocity_augmented(v) for v in plant_v]
    K = _lqr(aug_v[0]["A"], aug_v[0]["B"])
    K3 = -K[:, 4:]
    K1, K2 = np.linalg.solve(K3, K[:, :2]), np.linalg.solve(K3, K[:, 2:4])
    checks = [_check(f"lmi.hinf.v{i}", "lmi", f"LMI (12) at vertex {i}", 1.2e-3 * i, 3.4e-12)
              for i in range(1, 5)]
    checks += [_check(f"hinf.v{i}", "hinf", f"||T_wy||_inf < gamma at vertex {i}", 0.01, 1e-8)
               for i in range(1, 5)]
    states = ["x1", "x2", "x1_dot", "x2_dot"]
    return {
        "schema": "lmifb/result/v1", "name": "two-mass-velocity",
        "design": {"feedback": "velocity", "objective": "hinf",
                   "region": {"alpha": 1.0, "radius": 20.0, "theta_deg": 86.0},
                   "limits": {"u_max": [40.0, 25.0]}, "mode": "synthesis"},
        "plant": {"n": 4, "q": 2, "m": 2, "p": 1, "ny": 2,
                  "names": {"states": states, "inputs": ["F1", "F2"], "disturbances": ["w"],
                            "outputs": ["y1", "y2"]},
                  "vertices": [_listify(v) for v in plant_v], "S": np.eye(2).tolist(),
                  "E": [[0.0], [0.0]], "canonical": True,
                  "parametric": {"parameters": {"m1": {"min": 1.0, "max": 1.5}, "k2": {"min": 80.0, "max": 120.0}},
                                 "interval_parameters": ["m1", "k2"],
                                 "vertex_parameters": [{"m1": a, "k2": b} for a in (1.0, 1.5) for b in (80.0, 120.0)],
                                 "expressions": {}, "affine": {"m1": False, "k2": True}}},
        "augmented": {"kind": "velocity", "n": 6, "state_names": [*states, "z1", "z2"],
                      "vertices": [_listify(v) for v in aug_v]},
        "gain": {"K": K.tolist(), "K1": K1.tolist(), "K2": K2.tolist(), "K3": K3.tolist(),
                 "source": "synthesized"},
        "lmi": {"X": np.eye(6).tolist(), "M": K.tolist(), "mu": 0.0204, "gamma": 0.1428, "epsilon": 1e-7,
                "families": ["hinf", "alpha", "theta"], "scaling": {"state_scale": [1.0] * 6}},
        "controller": {"kind": "velocity", "Ac": (-K3).tolist(), "Bc": (K3 @ K2 - K1).tolist(),
                       "Cc": K3.tolist(), "Dc": (-K3 @ K2).tolist(), "nc": 2,
                       "measurements": ["x1_dot", "x2_dot"], "measurement_kind": ["velocity", "velocity"],
                       "state_names": ["g1", "g2"],
                       "initialization": {"rule": "g(0) = z(0) - K1 d(0)", "default": "z(0) = 0"}},
        "solver": {"name": "CLARABEL", "version": "0.11.1", "status": "optimal", "solve_time_s": 0.02,
                   "setup_time_s": 0.05, "total_time_s": 0.08, "objective_value": 0.0204},
        "certificate": _certificate(checks, "H-infinity norm below gamma = 0.1428 and eigenvalues in "
                                    "S(1, 20, 86 deg) on the convex hull of the 4 vertices."),
        "simulations": None,
        "versions": {"lmifb": "0.1.0", "python": "3.11.7"},
    }


@pytest.fixture
def audit_result(pendulum_result):
    """The pendulum in audit mode: no X, no solver."""
    result = copy.deepcopy(pendulum_result)
    result["design"]["mode"] = "audit"
    result["lmi"], result["solver"] = None, None
    result["gain"]["source"] = "audit"
    return result
