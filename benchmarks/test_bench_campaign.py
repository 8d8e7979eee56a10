"""Issue 11: synthesis that does not give up (random plants, Riccati optimum); writes
``results/riccati_campaign.json`` for ``make_report.py`` section 10 (about 20 minutes here)."""

from __future__ import annotations

import riccati_campaign as rc


def test_riccati_campaign(benchmark):
    code = benchmark.pedantic(rc.main, args=(["--plants", "30"],), rounds=1, iterations=1)
    assert code == 0
