"""A second process that imports the renderers while ``lmifb-verify`` designs, then renders the reports.

Equation numbers refer to the paper cited in README.md (none are used here). Importing matplotlib's
Agg backend, fpdf2 and :mod:`reports` costs about half a second of one core, and the design, the
simulations and proofs_check need none of it. :meth:`RenderWorker.start` forks, before the design
step imports cvxpy, a child that imports the renderers and waits; :meth:`RenderWorker.render` sends it
the finished document as it is written (results.json's text and simulations.npz's bytes) and receives
the files :func:`reports.render_reports` made of it, the same function on the same document in a copy of
the same interpreter, so the bytes are those an in-process rendering gives. Nothing is pickled: the
messages are a JSON header and raw byte parts, and the child reads the traces back with
:func:`reports.traces.attach_traces` (an npz read without pickles). Whatever goes wrong on that side
(no ``os.fork``, the child died, an exception, a reply that does not arrive) makes
:meth:`~RenderWorker.render` return None, and the caller renders in its own process: the worker only
ever saves time. The child's output streams go to ``/dev/null`` (the in-process fallback shows any
error), it ends when the parent closes the pipe or goes away, and ``LMIFB_RENDER_WORKER=0`` turns it
off.
"""

from __future__ import annotations

import contextlib
import json
import os
import queue
import select
import signal
import struct
import threading
import time
from collections.abc import Callable
from typing import Any

_HEADER = struct.Struct("!Q")
_POLL_S = 1.0           # how often a waiting side checks that the other one is still there
REPLY_TIMEOUT_S = 300.0  # a child that has not answered by then is killed (the parent renders itself)


def _pack(header: dict[str, Any], parts: list[bytes]) -> bytes:
    """One message: the length of a JSON header, the header (with the lengths of the parts), the parts."""
    head = json.dumps({**header, "parts": [len(p) for p in parts]}, allow_nan=False).encode()
    return _HEADER.pack(len(head)) + head + b"".join(parts)


def _send_packed(fd: int, blob: bytes) -> None:
    view = memoryview(blob)
    while view:
        view = view[os.write(fd, view):]


def _receive(fd: int, keep_waiting: Callable[[], bool]) -> tuple[dict[str, Any], list[bytes]]:
    """One message from ``fd`` as ``(header, parts)``; EOFError when the writer closed it, or when
    ``keep_waiting()``, asked every ``_POLL_S`` seconds without data, says no; ValueError when it is
    not a message of this module."""
    def exactly(count: int) -> bytes:
        chunks, left = [], count
        while left:
            ready, _, _ = select.select([fd], [], [], _POLL_S)
            if not ready:
                if not keep_waiting():
                    raise EOFError
                continue
            chunk = os.read(fd, min(left, 1 << 20))
            if not chunk:
                raise EOFError
            chunks.append(chunk)
            left -= len(chunk)
        return b"".join(chunks)

    (size,) = _HEADER.unpack(exactly(_HEADER.size))
    header = json.loads(exactly(size))
    if not isinstance(header, dict) or not isinstance(header.get("parts"), list):
        raise ValueError("not a render-worker message")
    return header, [exactly(int(n)) for n in header["parts"]]


def _document_parts(doc: dict[str, Any]) -> list[bytes]:
    """``doc`` as written: results.json's text without the traces, and simulations.npz (or b"")."""
    from ._traces import split_traces

    slim, traces = split_traces(doc, compress=False)
    return [json.dumps(slim, allow_nan=False).encode(), traces or b""]


def _document(parts: list[bytes]) -> dict[str, Any]:
    """The inverse of :func:`_document_parts` (the traces back in place, checked by their sha256)."""
    from reports.traces import attach_traces

    doc = json.loads(parts[0])
    return attach_traces(doc, blob=parts[1]) if parts[1] else doc


def as_written(doc: dict[str, Any]) -> dict[str, Any]:
    """``doc`` as results.json and simulations.npz give it back: what the worker renders, and what the
    in-process rendering renders too, so that the reports never depend on which of them made them."""
    return _document(_document_parts(doc))


def _draw_in_two(found: list[tuple[str, Any]]) -> list[dict[str, Any]]:
    """``reports.draw_figures(found)``, the second half drawn by a fork of this process on the other
    core (the parent is idle while the last figures are drawn); if that fork fails or its answer is
    not complete, this process draws those figures too. Same figures, same pixels, same order."""
    import reports

    half = len(found) // 2
    if half == 0 or not hasattr(os, "fork"):
        return reports.draw_figures(found)
    read, write = os.pipe()
    try:
        pid = os.fork()
    except OSError:
        os.close(read)
        os.close(write)
        return reports.draw_figures(found)
    if pid == 0:                                    # the helper: draws the second half, sends it
        code = 0
        try:
            os.close(read)
            _send_packed(write, _pack_figures(reports.draw_figures(found[half:])))
        except BaseException:  # noqa: BLE001 -- the worker draws them itself
            code = 1
        os._exit(code)
    os.close(write)
    try:
        mine = reports.draw_figures(found[:half])
        # the helper's exit closes its end of the pipe (EOF); the deadline only bounds a helper that
        # hangs. It is not reaped before the end, so the kill below can never reach a reused pid.
        deadline = time.monotonic() + REPLY_TIMEOUT_S
        try:
            header, parts = _receive(read, lambda: time.monotonic() < deadline)
            theirs = _unpack_figures(header, parts)
        except (OSError, EOFError, TypeError, ValueError, KeyError, struct.error):
            theirs = None
        if theirs is None or len(theirs) != len(found) - half:
            theirs = reports.draw_figures(found[half:])
        else:
            from reports import figures

            for _, fig in found[half:]:       # this process's copies, never drawn
                figures.close(fig)
    finally:
        os.close(read)
        with contextlib.suppress(ChildProcessError, OSError):
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
    return mine + theirs


def _pack_figures(drawn: list[dict[str, Any]]) -> bytes:
    """Drawn figures as one message: caption, aspect, width and the image's mode and size in the
    header, the PNG and the raw RGB pixels as parts."""
    meta, parts = [], []
    for d in drawn:
        image = d["image"]
        meta.append({"caption": d["caption"], "aspect": d["aspect"], "width_px": d["width_px"],
                     "mode": image.mode, "size": list(image.size)})
        parts += [d["png"], image.tobytes()]
    return _pack({"figures": meta}, parts)


def _unpack_figures(header: dict[str, Any], parts: list[bytes]) -> list[dict[str, Any]]:
    from PIL import Image

    meta = header["figures"]
    if len(parts) != 2 * len(meta):
        raise ValueError("figure parts do not match their descriptions")
    out = []
    for k, m in enumerate(meta):
        image = Image.frombytes(str(m["mode"]), (int(m["size"][0]), int(m["size"][1])),
                                parts[2 * k + 1])
        out.append({"caption": str(m["caption"]), "png": parts[2 * k], "image": image,
                    "aspect": float(m["aspect"]), "width_px": int(m["width_px"])})
    return out


def _serve(requests: int, replies: int, parent: int) -> None:
    """The child: warm up; draw each early figure group sent (``{"op": "early", "group": ...}``);
    render the request ``{"op": "render", "html": ..., "pdf": ...}`` and send the files (or the
    error's name) back."""
    devnull = os.open(os.devnull, os.O_RDWR)
    for fd in (1, 2):      # not flushed: what the parent had buffered is the parent's to write
        os.dup2(devnull, fd)
    import reports

    reports.import_renderers()

    early: dict[str, Any] = {}
    while True:
        header, parts = _receive(requests, lambda: os.getppid() == parent)
        if header.get("op") == "early":
            group = str(header.get("group"))
            try:
                early[group] = _draw_in_two(reports.build_figure_group(_document(parts), group))
            except Exception:  # noqa: BLE001 -- the final rendering draws the group itself
                early.pop(group, None)
            continue
        names: list[str] = []
        blobs: list[bytes] = []
        error = None
        try:
            files = reports.render_reports(_document(parts), html=bool(header.get("html")),
                                           pdf=bool(header.get("pdf")), early=early)
            names, blobs = list(files), list(files.values())
        except Exception as exc:  # noqa: BLE001 -- reported to the parent, which renders in-process
            error = f"{type(exc).__name__}: {exc}"
        _send_packed(replies, _pack({"files": names, "error": error}, blobs))
        return


class RenderWorker:
    """Handle on the forked renderer (module docstring); one :meth:`render` per worker."""

    def __init__(self, pid: int, requests: int, replies: int) -> None:
        self.pid, self._requests, self._replies = pid, requests, replies
        self._answered = False
        # messages are written by one thread, so that the caller never waits for a busy child
        self._outbox: queue.SimpleQueue[bytes | None] = queue.SimpleQueue()
        self._sender = threading.Thread(target=self._send_all, name="lmifb-render-sender", daemon=True)
        self._sender.start()

    def _send_all(self) -> None:
        while (blob := self._outbox.get()) is not None:
            try:
                _send_packed(self._requests, blob)
            except OSError:
                return           # the child is gone: render() gets EOF and returns None

    def draw_early(self, group: str, doc: dict[str, Any]) -> None:
        """Have the worker draw one figure group of ``doc`` (``reports.draw_figure_group``) now; returns
        at once. ``doc`` is serialized at once, so the caller may go on changing it; a document that
        JSON cannot carry is not sent (the final rendering draws the group itself)."""
        if self._requests < 0:
            return
        try:
            self._outbox.put(_pack({"op": "early", "group": group}, _document_parts(doc)))
        except (TypeError, ValueError):
            return

    @classmethod
    def start(cls) -> RenderWorker | None:
        """Fork the worker, or None where that is not possible: no ``os.fork``, turned off, or other
        threads running (a lock one of them holds would stay locked forever in the child)."""
        if (not hasattr(os, "fork") or os.environ.get("LMIFB_RENDER_WORKER", "1") == "0"
                or threading.active_count() > 1):
            return None
        req_r, req_w = os.pipe()
        rep_r, rep_w = os.pipe()
        parent = os.getpid()
        try:
            pid = os.fork()
        except OSError:
            for fd in (req_r, req_w, rep_r, rep_w):
                os.close(fd)
            return None
        if pid == 0:                                 # the child never returns into the caller
            code = 0
            try:
                os.close(req_w)
                os.close(rep_r)
                _serve(req_r, rep_w, parent)
            except BaseException:  # noqa: BLE001 -- EOF, interrupt, anything: the parent falls back
                code = 1
            os._exit(code)
        os.close(req_r)
        os.close(rep_w)
        return cls(pid, req_w, rep_r)

    def render(self, doc: dict[str, Any], html: bool, pdf: bool) -> dict[str, bytes] | None:
        """``reports.render_reports(doc, html=html, pdf=pdf)`` done by the worker, or None if it failed."""
        deadline = time.monotonic() + REPLY_TIMEOUT_S
        files = None
        try:
            self._outbox.put(_pack({"op": "render", "html": html, "pdf": pdf}, _document_parts(doc)))
            header, blobs = _receive(self._replies, lambda: time.monotonic() < deadline)
            names = header.get("files")
            if header.get("error") is None and isinstance(names, list) and len(names) == len(blobs):
                files = dict(zip((str(n) for n in names), blobs, strict=True))
                self._answered = True
        except (OSError, EOFError, TypeError, ValueError, struct.error):
            files = None
        finally:
            self.close()
        return files

    def close(self) -> None:
        """Close the pipes and reap the child: one that answered exits by itself; any other (never
        asked, failed, or silent) is killed, it has nothing to finish and writes no file."""
        if self._requests < 0:
            return
        self._outbox.put(None)
        if not self._answered:      # first, so that a write blocked on its pipe fails at once
            with contextlib.suppress(OSError):
                os.kill(self.pid, signal.SIGKILL)
        self._sender.join(timeout=REPLY_TIMEOUT_S)     # ends at the None, or at the broken pipe
        for fd in (self._requests, self._replies):
            with contextlib.suppress(OSError):
                os.close(fd)
        self._requests = self._replies = -1
        with contextlib.suppress(ChildProcessError, OSError):
            os.waitpid(self.pid, 0)
