"""Package shape: thin ``__init__``, templates as package data, no dependency on lmifb/proofs_check."""

from __future__ import annotations

import importlib.resources
import pathlib
import subprocess
import sys

import pytest

import reports


def test_all_is_sorted_and_public():
    assert reports.__all__ == sorted(reports.__all__)
    assert set(reports.__all__) == {"build_figure_group", "draw_figure_group", "draw_figures",
                                    "import_renderers", "render_html", "render_pdf",
                                    "render_reports", "render_sweep_html",
                                    "structural_floor"}
    assert all(callable(getattr(reports, name)) for name in reports.__all__)


def test_templates_are_package_data():
    templates = importlib.resources.files("reports") / "templates"
    assert (templates / "report.html.j2").is_file() and (templates / "report.css").is_file()


def test_rendering_never_imports_lmifb_or_proofs_check():
    code = (
        "import sys, json; sys.path[:0] = [sys.argv[1], sys.argv[2]]\n"
        "import conftest, reports\n"
        "result = conftest.pendulum_result.__wrapped__()\n"
        "reports.render_html(result); reports.render_pdf(result)\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in ('lmifb', 'proofs_check'))))\n"
    )
    here = str(pathlib.Path(reports.__file__).resolve().parents[1])
    tests = str(pathlib.Path(__file__).resolve().parent)
    out = subprocess.run([sys.executable, "-c", code, here, tests], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def test_render_reports_draws_once_and_matches_the_single_renderers(pendulum_result, monkeypatch):
    import io

    import pypdf

    from reports import _gallery

    calls = []
    original = _gallery.report_figures
    monkeypatch.setattr(_gallery, "report_figures", lambda r: calls.append(1) or original(r))
    files = reports.render_reports(pendulum_result)
    assert len(calls) == 1 and set(files) == {"report.html", "report.pdf"}
    html = files["report.html"].decode()
    for check in pendulum_result["certificate"]["checks"]:
        assert check["id"] in html
    text = "".join(p.extract_text() for p in pypdf.PdfReader(io.BytesIO(files["report.pdf"])).pages)
    assert pendulum_result["certificate"]["verdict"].replace("-", " ").upper() in text.upper()
    assert set(reports.render_reports(pendulum_result, pdf=False)) == {"report.html"}


def test_only_early_groups_are_drawn_early(pendulum_result):
    from reports import _gallery

    with pytest.raises(ValueError, match="figure group 'sigma' cannot be drawn early"):
        _gallery.draw_group(pendulum_result, "sigma")


def test_an_early_pole_map_is_used_as_drawn(pendulum_result):
    from reports import _gallery

    early = {"pole_map": [{"caption": "drawn before", "png": b"", "image": None, "aspect": 1.0, "width_px": 1}]}
    found, _ = _gallery.rendered_figures(pendulum_result, early=early)
    assert found[0]["caption"] == "drawn before"
    assert [f["caption"] for f in found[1:]] == [f["caption"] for f in _gallery.rendered_figures(pendulum_result)[0][1:]]
