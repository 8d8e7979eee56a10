"""Number formatting of the report."""

from __future__ import annotations

import pytest

from reports import _format


@pytest.mark.parametrize(("value", "text"), [
    (778.1146, "778.11"), (0.0021338, "0.0021338"), (-19.6, "−19.6"), (0.0, "0"),
    (1.23456789e-9, "1.2346e−9"), (None, "—"), ("inf", "∞"), ("-inf", "−∞"), (3, "3"),
])
def test_number(value, text):
    assert _format.number(value) == text


@pytest.mark.parametrize(("value", "text"), [
    (1.2e-3, "1.20e−3"), (-0.07, "−7.00e−2"), (3.4e-12, "3.40e−12"), (12.43, "1.24e1"),
    (None, "—"), ("inf", "∞"),
])
def test_scientific_has_three_significant_digits(value, text):
    assert _format.scientific(value) == text


def test_matrix_table_handles_empty_and_labels():
    empty = _format.matrix_table("E", [[], []], ["a", "b"], [])
    assert empty["empty"] and empty["shape"] == "2 × 0"
    table = _format.matrix_table("K", [[1.0, 2.0]], ["u"], ["x", "y", "z"])
    assert table["cells"] == [["1", "2"]] and table["row_names"] == ["u"]
    assert table["col_names"] is None  # wrong length: not used


def test_ascii_fallback_spells_symbols():
    assert _format.ascii_text("γ ≤ μ → ∞") == "gamma <= mu -> inf"
