"""Task 7: lmifb-verify on every shipped example; start-up imports of lmifb --help / lmifb schema."""

from __future__ import annotations

import command_line as cl
import pytest
from conftest import save


def test_baselines(benchmark):
    save("cli", "baselines", benchmark.pedantic(cl.baselines, rounds=1, iterations=1))


@pytest.mark.parametrize("argv", [["--help"], ["schema"]], ids=lambda a: a[0])
def test_startup(benchmark, argv):
    save("cli", "startup " + argv[0], benchmark.pedantic(cl.imported_heavy, args=(argv,), rounds=3,
                                                          iterations=1))


@pytest.mark.parametrize("path", cl.examples(), ids=lambda p: p.stem)
def test_verify_example(benchmark, path):
    rec = cl.verify_example(path, repeats=2)
    benchmark.pedantic(lambda: None, rounds=1, iterations=1)
    save("cli", "verify " + path.name, rec)
