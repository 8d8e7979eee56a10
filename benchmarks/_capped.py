"""Run one design in a forked child with a hard wall-clock cap (the solver's own time limit covers only
its iterations, and lmifb may solve twice plus a fallback, so only a separate process bounds a design).

Equation numbers refer to the paper cited in README.md (none are used here).
"""

from __future__ import annotations

import multiprocessing as mp
import time
import traceback
from collections.abc import Callable
from typing import Any


def _child(conn: Any, fn: Callable[..., dict[str, Any]], args: tuple[Any, ...]) -> None:
    try:
        conn.send(fn(*args))
    except BaseException as exc:  # noqa: BLE001 - everything is reported to the parent
        conn.send({"status": f"crash: {type(exc).__name__}: {exc}",
                   "traceback": traceback.format_exc()[-800:]})
    finally:
        conn.close()


def run_capped(fn: Callable[..., dict[str, Any]], args: tuple[Any, ...], cap_s: float) -> dict[str, Any]:
    """``fn(*args)`` in a forked process; ``{"status": "over-budget", ...}`` if it runs past ``cap_s``."""
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    t0 = time.perf_counter()
    proc = ctx.Process(target=_child, args=(child, fn, args), daemon=True)
    proc.start()
    child.close()
    out: dict[str, Any] | None = None
    if parent.poll(cap_s):
        try:
            out = parent.recv()
        except EOFError:
            out = None
    wall = time.perf_counter() - t0
    if proc.is_alive():
        proc.terminate()
    proc.join(5)
    if proc.is_alive():
        proc.kill()
        proc.join()
    if out is None:
        out = {"status": "over-budget" if wall >= cap_s else f"died (exit code {proc.exitcode})"}
    out["wall_s"] = wall
    return out
