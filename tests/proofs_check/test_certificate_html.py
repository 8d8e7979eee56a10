"""``Certificate._repr_html_``: the verdict and every check as an escaped HTML table (Jupyter).

Equation numbers refer to the paper cited in README.md (none are used here).
"""

from __future__ import annotations

import math
from html.parser import HTMLParser

from proofs_check import Certificate, Check


class _Cells(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.tags: list[str] = []
        self.text: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)

    def handle_data(self, data):
        self.text.append(data)


def _certificate() -> Certificate:
    checks = [Check.from_margin("lmi.hinf.v1", "lmi", "LMI (12) at vertex 1", 0.5, 1e-9),
              Check.from_margin("poles.v2", "poles", "<script>alert('x')</script> & poles", -0.07, 1e-9),
              Check.from_margin("hinf.v1", "hinf", "exact norm", math.nan, 0.0)]
    return Certificate.from_checks(checks, scope="every plant with Ms in [1.455, 2.45] <b>")


def test_the_html_table_lists_every_check_with_status_and_margin():
    html = _certificate()._repr_html_()
    parser = _Cells()
    parser.feed(html)
    text = "".join(parser.text)
    assert "NOT-CERTIFIED" in text and parser.tags.count("tr") == 1 + 3
    for expected in ("lmi.hinf.v1", "poles.v2", "fail", "pass", "inconclusive", "-0.07", "0.5", "nan"):
        assert expected in text, expected


def test_the_html_escapes_titles_and_scope():
    html = _certificate()._repr_html_()
    assert "<script>" not in html and "&lt;script&gt;" in html
    assert "[1.455, 2.45] &lt;b&gt;" in html and "&amp; poles" in html
