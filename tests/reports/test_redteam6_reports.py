"""Red team, sixth pass: what ``lmifb verify`` / ``lmifb report`` say about an output folder whose
simulation traces (``simulations.npz``, bound to results.json by sha256) show the input above u_max.

Equation numbers refer to the paper in ``../shared/paper/``. The folder is made by ``lmifb-verify`` on
the shipped pendulum with ``limits.u_max = [0.5]`` (no set: u_max is checked by the simulations only);
its own verdict is not certified (the simulations peak at 0.73 N m). The expectation is computed from
the npz with numpy alone. The two holes found (``lmifb verify`` / ``lmifb report`` re-verified without
the bound traces, so an edited ``metrics.peak_u`` hid them; the report called a refuted gamma a
bound) were strict xfails and are closed (``lmifb/cli/_run._with_bound_traces``,
``reports/_summary.gamma_words``).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pypdf
import pytest
from _cli_helpers import example, run_cli, write_design

U_MAX = 0.5


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("rt6-reports")
    design = example("pendulum_position")
    design["limits"] = {"u_max": [U_MAX]}
    res = run_cli([write_design(tmp, design), "--out", tmp / "out", "--no-pdf", "--no-html"])
    assert res.code == 1, res.out + res.err
    return tmp / "out"


def _copy(folder: Path, tmp: Path) -> Path:
    out = tmp / "copy"
    shutil.copytree(folder, out)
    return out


def _npz_peak(folder: Path) -> float:
    with np.load(folder / "simulations.npz", allow_pickle=False) as z:
        return max(float(np.abs(z[k]).max()) for k in z.files if k.endswith("/u"))


def _lowered_metrics(folder: Path) -> None:
    """results.json with every run's stored metric peak_u lowered below u_max; the npz untouched."""
    path = folder / "results.json"
    doc = json.loads(path.read_text())
    for run in doc["simulations"]:
        run["metrics"]["peak_u"] = [0.4]
        run["metrics"]["peak_u_within_limit"] = [True]
    doc.pop("certificate", None)
    path.write_text(json.dumps(doc))


def test_premise_the_traces_exceed_the_limit_and_are_bound_by_sha256(folder):
    import hashlib
    doc = json.loads((folder / "results.json").read_text())
    digest = hashlib.sha256((folder / "simulations.npz").read_bytes()).hexdigest()
    assert all(run["traces"]["sha256"] == digest for run in doc["simulations"])
    assert _npz_peak(folder) > U_MAX + 0.2                     # 0.73 N m


def test_premise_the_folder_as_written_is_not_certified(folder, tmp_path):
    res = run_cli(["verify", folder / "results.json"], verify=False)
    assert res.code == 1 and "NOT-CERTIFIED" in res.out
    assert "FAILED: limits.u1.simulations" in res.out


def test_the_report_of_a_not_certified_folder_says_so_and_names_the_failed_check(folder, tmp_path):
    out = _copy(folder, tmp_path)
    res = run_cli(["report", out / "results.json"], verify=False)
    assert res.code == 0, res.err
    html = (out / "report.html").read_text()
    pdf = "".join(p.extract_text() for p in pypdf.PdfReader(out / "report.pdf").pages)
    for text in (html, pdf):
        assert "NOT CERTIFIED" in text and "limits.u1.simulations" in text
        assert "PROVED for" not in text


def test_a_traces_file_that_is_not_the_recorded_one_is_refused_by_the_report(folder, tmp_path):
    out = _copy(folder, tmp_path)
    blob = bytearray((out / "simulations.npz").read_bytes())
    blob[-30] ^= 1
    (out / "simulations.npz").write_bytes(bytes(blob))
    res = run_cli(["report", out / "results.json", "--no-pdf"], verify=False)
    assert res.code == 2 and "sha256" in res.err
    assert not (out / "report.html").exists()


def test_a_lowered_peak_metric_does_not_hide_the_bound_traces(folder, tmp_path):
    out = _copy(folder, tmp_path)
    _lowered_metrics(out)
    assert _npz_peak(out) > U_MAX                              # the evidence the folder carries
    res = run_cli(["verify", out / "results.json"], verify=False)
    rep = run_cli(["report", out / "results.json", "--no-pdf"], verify=False)
    html = (out / "report.html").read_text() if rep.code == 0 else ""
    assert res.code != 0 and "CERTIFIED —" not in html.replace("NOT CERTIFIED —", ""), res.out


def test_a_certified_result_without_its_expressions_claims_only_the_stored_hull(tmp_path):
    """The suspension with an initial box, certified; results.json with plant.parametric.expressions
    removed: the console scope line and the report's scope name the hull of the 2 stored vertices,
    never the box Ms in [1.455, 2.45]."""
    import re

    design = example("quanser_suspension_position")
    design["limits"] = {"u_max": [39.2], "initial_state": [0.002, 0.002, 0, 0]}
    design.pop("simulations", None)
    out = tmp_path / "out"
    assert run_cli([write_design(tmp_path, design), "--out", out, "--no-pdf", "--no-html",
                    "--no-simulate"]).code == 0
    doc = json.loads((out / "results.json").read_text())
    del doc["plant"]["parametric"]["expressions"]
    doc.pop("certificate")
    (out / "results.json").write_text(json.dumps(doc))
    res = run_cli(["verify", out / "results.json"], verify=False)
    scope_line = next(ln for ln in res.out.splitlines() if ln.strip().startswith("scope:"))
    assert "convex hull of the 2 stored vertices" in scope_line and "Ms in" not in scope_line
    assert run_cli(["report", out / "results.json", "--no-pdf"], verify=False).code == 0
    text = " ".join(re.sub(r"<[^>]+>", " ", (out / "report.html").read_text()).split())
    assert "Proved for every plant in the convex hull of the 2 stored vertices" in text
    assert "Proved for every plant with Ms" not in text


def test_a_forged_stored_verdict_is_rendered_as_not_re_verified(folder, tmp_path):
    """Refuted: the not-certified folder with its stored certificate edited to "certified":
    ``lmifb report --stored`` never shows a bare CERTIFIED (title, banner, PDF metadata), and
    ``lmifb verify`` re-derives not-certified with exit 1."""
    import re

    out = _copy(folder, tmp_path)
    doc = json.loads((out / "results.json").read_text())
    doc["certificate"].update(verdict="certified", failed=[], inconclusive=[])
    (out / "results.json").write_text(json.dumps(doc))
    assert run_cli(["verify", out / "results.json"], verify=False).code == 1
    assert run_cli(["report", out / "results.json", "--stored"], verify=False).code == 0
    html = (out / "report.html").read_text()
    title = re.search(r"<title>([^<]*)</title>", html).group(1)
    reader = pypdf.PdfReader(out / "report.pdf")
    first = reader.pages[0].extract_text()
    for text in (title, str(reader.metadata.get("/Title")), first[:400]):
        assert "NOT RE-VERIFIED" in text, text


# --------------------------------------------------------------------------------------------------
# HOLE: the report prints "H-inf bound gamma = 0.05 (designed bound)" for a document whose gamma the
# checker refuted (lmi.hinf.*, hinf.v* failed); the console says "claimed (NOT proved)".

def _suspension_loop(K: np.ndarray, Ms: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The design loop of the Quanser suspension (position feedback, Eqs. (19)-(20)), w -> z = d1 + 0 u,
    written from the example's formulas."""
    Mus, ks, kus, bs, bus = 1.0, 900.0, 2500.0, 7.5, 5.0
    A = np.array([[0, 0, 1, -1], [0, 0, 0, 1], [-ks / Ms, 0, -bs / Ms, bs / Ms],
                  [ks / Mus, -kus / Mus, bs / Mus, -(bs + bus) / Mus]])
    B = np.array([[0.0], [0.0], [1 / Ms], [-1 / Mus]])
    H = np.array([[0.0], [-1.0], [0.0], [bus / Mus]])
    A_tp = np.block([[A, B], [np.zeros((1, 5))]])
    B_tp = np.vstack([np.zeros((4, 1)), [[1.0]]])
    C_tp = np.array([[1.0, 0, 0, 0, 0]])                    # [C, D] with D = 0
    return A_tp - B_tp @ K, np.vstack([H, [[0.0]]]), C_tp


def _sampled_norm(K: np.ndarray) -> float:
    """A lower bound of the worst H-inf norm over the two corners: max |T(jw)| on a frequency grid."""
    best = 0.0
    for Ms in (1.455, 2.45):
        Acl, H, C = _suspension_loop(K, Ms)
        assert np.linalg.eigvals(Acl).real.max() < 0
        for w in np.logspace(-2, 3, 800):
            T = C @ np.linalg.solve(1j * w * np.eye(5) - Acl, H)
            best = max(best, float(np.abs(T).max()))
    return best


@pytest.fixture(scope="module")
def low_gamma(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("rt6-gamma")
    design = example("quanser_suspension_position")
    design.pop("simulations", None)
    out = tmp / "out"
    assert run_cli([write_design(tmp, design), "--out", out, "--no-pdf", "--no-html", "--no-simulate"]).code == 0
    doc = json.loads((out / "results.json").read_text())
    doc["lmi"]["gamma"], doc["lmi"]["mu"] = 0.05, 0.0025
    doc.pop("certificate")
    (out / "results.json").write_text(json.dumps(doc))
    return out


def test_premise_the_forged_gamma_is_below_the_true_norm_and_refused(low_gamma):
    doc = json.loads((low_gamma / "results.json").read_text())
    assert _sampled_norm(np.array(doc["gain"]["K"], dtype=float)) > 0.07    # about 0.079 > 0.05
    res = run_cli(["verify", low_gamma / "results.json"], verify=False)
    assert res.code == 1 and "FAILED: hinf.v1" in res.out
    assert "claimed (NOT proved) H-inf cost gamma = 0.05" in res.out


def test_the_report_does_not_call_a_refuted_gamma_a_bound(low_gamma):
    import re

    assert run_cli(["report", low_gamma / "results.json"], verify=False).code == 0
    html = " ".join(re.sub(r"<[^>]+>", " ", (low_gamma / "report.html").read_text()).split())
    pdf = " ".join("".join(p.extract_text() for p in pypdf.PdfReader(low_gamma / "report.pdf").pages).split())
    lines = [m.group(0) for text in (html, pdf) for m in re.finditer(r"[^.|]{0,40}γ = 0\.05[^|]{0,80}", text)]
    assert lines and all("not proved" in ln.lower() or "claimed" in ln.lower() for ln in lines), lines
