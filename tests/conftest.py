"""Test-suite configuration: hypothesis profiles and ``from strategies import ...``.

Profiles (select with the environment variable ``HYPOTHESIS_PROFILE``; default ``ci``):

* ``ci``: 40 examples, 2 s deadline, derandomized (reproducible), ``too_slow`` suppressed;
* ``thorough``: 500 examples, same deadline and health-check settings, random.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from hypothesis import HealthCheck, settings

# the ``pytester`` fixture of tests/lmifb/test_pytest_plugin.py (a plugin must be named in the top conftest)
pytest_plugins = ["pytester"]

_TESTS = Path(__file__).resolve().parent
# Test modules are imported with --import-mode=importlib (test files in different folders may share a
# basename), so the folders that hold shared helpers (strategies.py, _fixtures.py) go on sys.path here.
for _folder in [_TESTS, *sorted(p for p in _TESTS.rglob("*") if p.is_dir()
                                 and not any(part.startswith((".", "_")) for part in p.relative_to(_TESTS).parts))]:
    if str(_folder) not in sys.path:
        sys.path.insert(0, str(_folder))

settings.register_profile("ci", max_examples=40, deadline=2000, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("thorough", max_examples=500, deadline=2000,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
