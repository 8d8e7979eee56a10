"""Fuzzing ``lmifb-verify`` with mutated shipped examples: whatever the file holds, the CLI ends with an
exit code in 0-4, never a traceback or an internal error, and a refused file (exit 2) writes nothing.

Equation numbers refer to the paper cited in README.md. Strategies (size caps): a mutation is 1-4
edits, each deleting a key, replacing a node by random JSON (nesting <= 3, <= 5 items per container,
text <= 20 characters), putting a random string (<= 30 characters) into a matrix entry, or changing a
number's type; a text case truncates the serialized file or overwrites up to 8 characters. Runs use
``--no-pdf --no-html --no-simulate --timeout 20`` into a fresh temporary folder. CI: the ``ci`` profile
(40 examples per property); ``slow``: 300 per property.
"""

from __future__ import annotations

import copy
import json
import tempfile
from pathlib import Path

import pytest
from _cli_helpers import FAST, example, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

BASES = ["pendulum_position", "pendulum_velocity", "quanser_suspension_velocity"]
DOCS = {name: example(name) for name in BASES}
ARGS = [*FAST, "--timeout", "20"]

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=8), inner, max_size=5),
    max_leaves=12)


def _paths(node, prefix=()):
    """Every path into ``node`` (dict keys and list indices), the root excluded."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, child in items:
        yield (*prefix, key)
        yield from _paths(child, (*prefix, key))


def _parent(doc, path):
    for key in path[:-1]:
        doc = doc[key]
    return doc


@st.composite
def edit(draw, doc):
    paths = list(_paths(doc))
    if not paths:
        return doc
    path = draw(st.sampled_from(paths))
    parent, key = _parent(doc, path), path[-1]
    kind = draw(st.sampled_from(["delete", "random-json", "matrix-string", "retype"]))
    if kind == "delete":
        del parent[key]
    elif kind == "random-json":
        parent[key] = draw(json_values)
    elif kind == "matrix-string":
        cells = [p for p in paths if isinstance(_parent(doc, p), list) and len(p) >= 3
                 and not isinstance(_parent(doc, p)[p[-1]], (list, dict))]
        if cells:
            cell = draw(st.sampled_from(cells))
            _parent(doc, cell)[cell[-1]] = draw(st.text(max_size=30))
    else:
        value = parent[key]
        parent[key] = draw(st.sampled_from([str(value), [value], {"value": value}, None, True, -1, 0]))
    return doc


@st.composite
def mutated_designs(draw):
    doc = copy.deepcopy(DOCS[draw(st.sampled_from(BASES))])
    for _ in range(draw(st.integers(1, 4))):
        doc = draw(edit(doc))
        if not isinstance(doc, dict):
            break
    return json.dumps(doc)


@st.composite
def mangled_texts(draw):
    text = json.dumps(DOCS[draw(st.sampled_from(BASES))], indent=1)
    if draw(st.booleans()):
        return text[: draw(st.integers(0, len(text)))]
    at = draw(st.integers(0, len(text) - 1))
    return text[:at] + draw(st.text(min_size=1, max_size=8)) + text[at + 8:]


def _check_cli_survives(text: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path, out = Path(tmp) / "design.json", Path(tmp) / "out"
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        res = run_cli([path, "--out", out, *ARGS])
        assert res.code in (0, 1, 2, 3, 4), res
        assert "Traceback" not in res.err and "internal error" not in res.err, res.err[-3000:]
        if res.code == 2:
            assert not out.exists(), "a refused design wrote outputs"
            assert res.err.strip(), "exit 2 without a message"
        assert sorted(p.name for p in Path(tmp).iterdir() if p.name.startswith(".")) == []


FUZZ = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                                    HealthCheck.function_scoped_fixture])


@settings(**FUZZ)
@given(mutated_designs())
def test_mutated_examples_never_crash_the_cli(text):
    _check_cli_survives(text)


@settings(**FUZZ)
@given(mangled_texts())
def test_mangled_text_never_crashes_the_cli(text):
    _check_cli_survives(text)


@pytest.mark.slow
@settings(max_examples=300, **FUZZ)
@given(mutated_designs())
def test_mutated_examples_never_crash_the_cli_thorough(text):
    _check_cli_survives(text)


@pytest.mark.slow
@settings(max_examples=300, **FUZZ)
@given(mangled_texts())
def test_mangled_text_never_crashes_the_cli_thorough(text):
    _check_cli_survives(text)
