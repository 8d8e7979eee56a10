"""The outputs of an infeasible design: results.json (schema ``lmifb/infeasible/v1``) and its report.

Equation numbers refer to the paper cited in README.md. When synthesis stops with an
:class:`~lmifb.errors.InfeasibleError`, or a :class:`~lmifb.errors.SolverError` whose status is an
infeasibility, the CLI still writes the output folder (through :mod:`lmifb.cli._outputs`): the design
and plant as usual, the dual certificate if any, the diagnosis of :mod:`lmifb.diagnosis`, and the
verdict of ``proofs_check.infeasible_result`` (``not-certified``, exit 1, when the certificate is proved;
``inconclusive``, exit 3, otherwise). ``lmifb verify`` and ``lmifb report`` read it back here.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from ._infeasible_doc import certify_infeasible, infeasible_document
from ._outcomes import Outcome, exit_code, infeasible_message
from ._outputs import write_output_folder
from ._progress import Progress


def infeasible_files(doc: dict[str, Any], html: bool, pdf: bool) -> dict[str, bytes]:
    files = {"results.json": (json.dumps(doc, indent=1, allow_nan=False) + "\n").encode()}
    if html or pdf:
        from reports.infeasible import render_infeasible_reports

        files.update(render_infeasible_reports(doc, html=html, pdf=pdf))
    return files


def summary(doc: dict[str, Any], out: Path | None) -> str:
    from reports.infeasible import advice, headline

    word, sentence = headline(doc)
    lines = [f"{doc.get('name', '?')}: {word}", f"  {sentence}"]
    lines += [f"  {line}" for line in advice(doc)]
    if out is not None:
        names = ", ".join(n for n in ("results.json", "report.html", "report.pdf") if (out / n).is_file())
        lines.append(f"  outputs: {out}/ ({names})")
    return "\n".join(lines)


def write_infeasible(args: Any, exc: BaseException, spec: Any, out: Path, reports: bool,
                     progress: Progress | None = None, design: Any = None, source: str | None = None) -> int:
    """Diagnose, certify (bound to the parsed ``design`` file, when given), render and write the
    folder of an infeasible design; the exit code. With ``source``, the verdict's line goes to stderr
    (proved only when proofs_check proved it for the design)."""
    from lmifb.diagnosis import BUDGET_S, diagnose_infeasibility

    timeout = getattr(args, "timeout", None)
    budget = min(BUDGET_S, float(timeout)) if timeout else BUDGET_S
    progress = progress or Progress(enabled=False)
    with progress.stage("diagnosing the infeasibility (each LMI family and vertex alone, bisection)"):
        diagnosis = diagnose_infeasibility(spec, solver=getattr(args, "solver", None), budget_s=budget)
    with progress.stage("proving the certificates with proofs_check"):
        doc = certify_infeasible(infeasible_document(spec, exc, diagnosis), design)
    if source is not None:
        print(infeasible_message(exc, source, doc["certificate"]), file=sys.stderr)
    code = exit_code(doc["certificate"]["verdict"])
    written: Path | None = out
    try:
        write_output_folder(out, infeasible_files(doc, reports and not args.no_html,
                                                  reports and not args.no_pdf))
    except OSError as exc_w:
        print(f"{out}: cannot write outputs: {exc_w.strerror or exc_w}", file=sys.stderr)
        written, code = None, exit_code(Outcome.WRITE_FAILED)
    emit(args, doc, code, written)
    return code


def emit(args: Any, doc: dict[str, Any], code: int, out: Path | None) -> None:
    """The verdict on stdout: ``--json``, ``--quiet`` or the summary."""
    cert = doc["certificate"]
    if getattr(args, "json", False):
        sys.stdout.write(json.dumps({"verdict": cert["verdict"], "exit_code": code, "name": doc.get("name"),
                                     "kind": "infeasible", "status": doc.get("status"),
                                     "error": (doc.get("infeasibility") or {}).get("message"),
                                     "out": None if out is None else str(out), "checks": cert["checks"],
                                     "failed": cert["failed"], "inconclusive": cert["inconclusive"]},
                                    allow_nan=False) + "\n")
    elif getattr(args, "quiet", False):
        print(f"{doc.get('name', '?')}: {cert['verdict']}")
    else:
        print(summary(doc, out))


def reverify(args: Any, doc: dict[str, Any], design: Any = None) -> int:
    """``lmifb verify results.json [--design design.json]`` on an infeasible document: the certificate
    proved again (and the document bound to the design file)."""
    doc = certify_infeasible(doc, design)
    code = exit_code(doc["certificate"]["verdict"])
    emit(args, doc, code, None)
    return code


def report(args: Any, doc: dict[str, Any]) -> dict[str, bytes]:
    """``lmifb report results.json`` on an infeasible document: the rendered files (re-verified unless
    ``--stored``, then marked as not re-verified)."""
    from reports.infeasible import render_infeasible_reports

    if getattr(args, "stored", False) and doc.get("certificate") is not None:
        doc = dict(doc, certificate=dict(doc["certificate"], reverified=False))
    else:
        doc = certify_infeasible(doc)
    return render_infeasible_reports(doc, html=not args.no_html, pdf=not args.no_pdf)
