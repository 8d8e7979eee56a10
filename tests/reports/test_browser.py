"""Headless Chromium renders the HTML report to a non-blank screenshot."""

from __future__ import annotations

import os
import subprocess

import numpy as np
import pytest

import reports

CHROMIUM = "/usr/bin/chromium"


@pytest.mark.browser
@pytest.mark.skipif(not os.path.exists(CHROMIUM), reason=f"chromium is not installed at {CHROMIUM}")
def test_screenshot_is_not_blank(mimo_result, tmp_path):
    import matplotlib.image

    page, shot = tmp_path / "report.html", tmp_path / "report.png"
    page.write_text(reports.render_html(mimo_result), encoding="utf-8")
    subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                    "--disable-background-networking", "--disable-component-update",
                    "--disable-sync", "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}",
                    f"--screenshot={shot}", "--window-size=1200,2000", page.as_uri()],
                   check=True, capture_output=True, timeout=120)
    assert shot.exists()
    pixels = matplotlib.image.imread(shot)
    assert pixels.shape[0] == 2000 and pixels.shape[1] == 1200
    assert float(np.var(pixels[..., :3])) > 1e-3
