"""Task 8 (issue 15): common-X vs parameter-dependent designs of the shipped examples, analysed."""

from __future__ import annotations

import pdlf_examples as pe
import pytest
from conftest import save


@pytest.mark.parametrize("name", pe.EXAMPLES)
def test_pdlf_example(benchmark, name):
    record = benchmark.pedantic(pe.run_example, args=(name, 32), rounds=1, iterations=1)
    save("pdlf", name, {**record, "starts": 32})
