"""Tests of proofs_check._expr (the checker's own safe evaluator of plant.parametric expressions)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from proofs_check._expr import ExpressionError, evaluate, evaluate_matrix


def test_grammar_and_vectorization():
    ms = np.array([1.0, 2.0, 4.0])
    got = evaluate("-9/Ms + sqrt(Ms)**2 * cos(0) - 2*pi + exp(0) + sin(pi/2) + +1", {"Ms": ms})
    assert np.allclose(got, -9 / ms + ms - 2 * math.pi + 3)
    assert evaluate("2**-1", {}) == 0.5


@pytest.mark.parametrize("text, message", [
    ("__import__('os')", "functions"), ("Ms.real", "Attribute"), ("[1]", "List"),
    ("1 if Ms else 2", "IfExp"), ("2**1000", "exponent"), ("x", "unknown name"),
    ("1/0", "not finite"), ("'a'", "numeric literal"), ("sqrt(1, 2)", "exactly one"),
    ("-" * 70 + "1", "deeper"), ("1+" * 1500 + "1", "longer"), ("1 +", "cannot parse"),
])
def test_rejections(text, message):
    with pytest.raises(ExpressionError, match=message):
        evaluate(text, {"Ms": 1.0})


def test_matrix_shape_checked():
    assert evaluate_matrix([["1", "Ms"]], {"Ms": np.array([2.0, 3.0])}, (1, 2), 2)[1, 0, 1] == 3.0
    with pytest.raises(ExpressionError, match="shape"):
        evaluate_matrix([["1"]], {}, (1, 2), 1)
