"""Tests of lmifb.cli._render_worker: the forked renderer gives the in-process bytes, or nothing.

Equation numbers refer to the paper cited in README.md (none are used here). The expectation is
:func:`reports.render_reports` called in this process on the same document, with the same frozen clocks
(the child is a fork, so it inherits them).
"""

from __future__ import annotations

import datetime as dt
import json
import os
import signal
import threading

import pytest
from _cli_helpers import EXAMPLES, run_cli

import reports
from lmifb.cli import _render_worker
from lmifb.cli._render_worker import RenderWorker
from reports.traces import attach_traces

_FIXED = dt.datetime(2026, 1, 2, 3, 4, 5, tzinfo=dt.UTC)


class _FrozenDatetime(dt.datetime):
    @classmethod
    def now(cls, tz: dt.tzinfo | None = None) -> _FrozenDatetime:  # type: ignore[override]
        return cls.fromtimestamp(_FIXED.timestamp(), tz)


@pytest.fixture
def frozen_clocks(monkeypatch: pytest.MonkeyPatch) -> None:
    import fpdf.fpdf

    from reports import _content

    monkeypatch.setattr(fpdf.fpdf, "datetime", _FrozenDatetime)
    monkeypatch.setattr(_content.datetime, "datetime", _FrozenDatetime)


@pytest.fixture(scope="module")
def document(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """The pendulum position example designed, simulated and certified (no reports written)."""
    out = tmp_path_factory.mktemp("simulated")
    outcome = run_cli([EXAMPLES / "pendulum_position.json", "--out", out, "--quiet", "--no-html", "--no-pdf"])
    assert outcome.code == 0, outcome.err
    doc = json.loads((out / "results.json").read_text())
    return attach_traces(doc, out)


def _worker() -> RenderWorker:
    """A worker, also when an earlier test of the session left an idle daemon thread behind (the
    production check refuses to fork then; these tests fork while that thread sleeps, and
    ``test_no_worker_while_other_threads_run`` covers the refusal itself)."""
    if not hasattr(os, "fork"):
        pytest.skip("no os.fork here")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(_render_worker.threading, "active_count", lambda: 1)
        worker = RenderWorker.start()
    assert worker is not None
    return worker


def test_worker_gives_the_in_process_bytes(frozen_clocks: None, document: dict) -> None:
    worker = _worker()
    files = worker.render(document, True, True)
    assert files is not None
    assert files == reports.render_reports(document, html=True, pdf=True)
    with pytest.raises(ChildProcessError):     # reaped
        os.waitpid(worker.pid, os.WNOHANG)


def test_worker_renders_only_what_is_asked(document: dict) -> None:
    files = _worker().render(document, False, True)
    assert files is not None and list(files) == ["report.pdf"]


def test_a_failing_rendering_gives_none() -> None:
    assert _worker().render({"not": "a results document"}, True, True) is None


def test_a_dead_worker_gives_none(document: dict) -> None:
    worker = _worker()
    os.kill(worker.pid, signal.SIGKILL)
    assert worker.render(document, True, True) is None


def test_a_silent_worker_is_killed_after_the_timeout(monkeypatch: pytest.MonkeyPatch, document: dict) -> None:
    monkeypatch.setattr(_render_worker, "REPLY_TIMEOUT_S", 0.0)
    monkeypatch.setattr(_render_worker, "_POLL_S", 0.01)
    worker = _worker()
    os.kill(worker.pid, signal.SIGSTOP)         # alive, never answers
    assert worker.render(document, True, True) is None
    with pytest.raises(ChildProcessError):
        os.waitpid(worker.pid, os.WNOHANG)


def test_an_unused_worker_is_reaped_on_close() -> None:
    worker = _worker()
    worker.close()
    worker.close()                              # twice is harmless
    with pytest.raises(ChildProcessError):
        os.waitpid(worker.pid, os.WNOHANG)


def test_the_worker_can_be_turned_off(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("LMIFB_RENDER_WORKER", "0")
    assert RenderWorker.start() is None


def test_no_worker_while_other_threads_run(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_render_worker.threading, "active_count", lambda: 2)
    assert RenderWorker.start() is None


def _without(doc: dict, *keys: str) -> dict:
    return {k: v for k, v in doc.items() if k not in keys}


def test_early_groups_are_the_figures_of_the_finished_document(document: dict) -> None:
    """The pole map drawn before the simulations and the checker ran, and the simulation figures
    drawn before the checker ran, are pixel for pixel those of the finished document."""
    from reports import _gallery

    assert document["simulations"] and document["certificate"]
    early = {"pole_map": _gallery.draw_group(_without(document, "simulations", "certificate"), "pole_map"),
             "simulations": _gallery.draw_group(_without(document, "certificate"), "simulations")}
    reused, notes = _gallery.rendered_figures(document, early=early)
    fresh, fresh_notes = _gallery.rendered_figures(document)
    assert notes == fresh_notes
    assert [(f["caption"], f["png"]) for f in reused] == [(f["caption"], f["png"]) for f in fresh]


def test_worker_with_early_groups_gives_the_in_process_bytes(frozen_clocks: None, document: dict) -> None:
    worker = _worker()
    worker.draw_early("pole_map", _without(document, "simulations", "certificate"))
    worker.draw_early("simulations", _without(document, "certificate"))
    worker.draw_early("sigma", document)       # not an early group: ignored, drawn at the end
    assert worker.render(document, True, True) == reports.render_reports(document, html=True, pdf=True)


def test_messages_are_json_and_bytes_never_pickles(document: dict) -> None:
    """The wire format: a JSON header and raw parts (results.json's text, simulations.npz); the child
    rebuilds the document exactly as a reader of the output folder would."""
    parts = _render_worker._document_parts(document)
    assert json.loads(parts[0])["name"] == document["name"]
    assert parts[1][:2] == b"PK"                      # simulations.npz, a zip of plain arrays
    blob = _render_worker._pack({"op": "render", "html": True, "pdf": False}, parts)
    assert b"pickle" not in blob and not blob[8:9] == b"\x80"   # no pickle protocol header
    assert _render_worker._document(parts) == _render_worker.as_written(document)
    r, w = os.pipe()
    writer = threading.Thread(target=_render_worker._send_packed, args=(w, blob))
    writer.start()             # the message is larger than a pipe's buffer
    try:
        header, got = _render_worker._receive(r, lambda: writer.is_alive())
    finally:
        writer.join()
        os.close(r)
        os.close(w)
    assert header["op"] == "render" and got == parts


def test_a_garbled_message_is_refused() -> None:
    r, w = os.pipe()
    try:
        head = b'["not", "a", "header"]'
        os.write(w, _render_worker._HEADER.pack(len(head)) + head)
        with pytest.raises(ValueError):
            _render_worker._receive(r, lambda: False)
    finally:
        os.close(r)
        os.close(w)


def test_a_group_drawn_by_two_processes_is_the_group_drawn_by_one(document: dict) -> None:
    """The helper's half comes back with the same captions, PNG bytes and pixels, in order."""
    one = reports.draw_figure_group(document, "simulations")
    two = _render_worker._draw_in_two(reports.build_figure_group(document, "simulations"))
    assert len(one) == len(two) >= 2
    for a, b in zip(one, two, strict=True):
        assert (a["caption"], a["png"], a["aspect"], a["width_px"]) == (
            b["caption"], b["png"], b["aspect"], b["width_px"])
        assert a["image"].tobytes() == b["image"].tobytes() and a["image"].mode == b["image"].mode


def test_a_failing_helper_leaves_the_drawing_to_the_worker(document: dict, monkeypatch) -> None:
    """A helper that dies without answering: the worker draws its half itself (nothing lost)."""
    monkeypatch.setattr(_render_worker, "_pack_figures", lambda drawn: os._exit(3))
    one = reports.draw_figure_group(document, "simulations")
    two = _render_worker._draw_in_two(reports.build_figure_group(document, "simulations"))
    assert [d["png"] for d in one] == [d["png"] for d in two]
