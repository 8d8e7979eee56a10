"""``Design._repr_html_`` (lmifb/_notebook.py): the design as an escaped HTML table in Jupyter.

Equation numbers refer to the paper cited in README.md: the pendulum of Eqs. (55)-(58), gain Eq. (21).
"""

from __future__ import annotations

import json
from html.parser import HTMLParser
from pathlib import Path

import numpy as np

import lmifb

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


class _Text(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.text: list[str] = []
        self.tags: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)

    def handle_data(self, data):
        self.text.append(data)


def test_design_renders_as_an_escaped_html_table():
    doc = json.loads((EXAMPLES / "pendulum_position.json").read_text())
    doc["name"] = "<script>alert(1)</script>"
    doc["plant"]["names"]["states"] = ["phi & co", "dphi"]
    design = lmifb.design(lmifb.load_design(doc))
    html = design._repr_html_()
    assert "<script>" not in html and "&lt;script&gt;" in html and "phi &amp; co" in html
    parser = _Text()
    parser.feed(html)
    text = " ".join(parser.text)
    assert "position" in text and "synthesis" in text and "table" in parser.tags
    for k in np.ravel(design.K):          # every gain entry is shown (6 significant digits)
        assert f"{k:.6g}" in text
