"""Progress on stderr (``lmifb/cli/_progress.py``): a spinner on a terminal, nothing otherwise.

Equation numbers refer to the paper cited in README.md (none are used here).
"""

from __future__ import annotations

import io
import threading
import time
from argparse import Namespace

from _cli_helpers import EXAMPLES, FAST, run_cli

from lmifb.cli._progress import Progress


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def _args(**kw):
    return Namespace(**{"quiet": False, "json": False, **kw})


def test_a_terminal_sees_the_stage_and_the_elapsed_time_then_a_clean_line():
    term = Terminal()
    progress = Progress.for_args(_args(), term)
    assert progress.enabled
    progress.delay, progress.interval = 0.01, 0.01
    threads = threading.active_count()
    with progress.stage("certifying"):
        time.sleep(0.1)
        progress.update("simulating 2/3: square-road")
        time.sleep(0.1)
    text = term.getvalue()
    assert "| certifying (" in text or "/ certifying (" in text or "- certifying (" in text
    assert "simulating 2/3: square-road" in text and " s)" in text
    assert text.endswith("\r\x1b[K")                  # the line is erased when the stage ends
    assert threading.active_count() == threads         # the spinner thread has ended


def test_quick_stages_print_nothing():
    term = Terminal()
    with Progress(term, delay=0.5).stage("designing"):
        pass
    assert term.getvalue() == ""


def test_quiet_json_and_a_pipe_print_nothing():
    for args, stream in ((_args(quiet=True), Terminal()), (_args(json=True), Terminal()), (_args(), io.StringIO())):
        progress = Progress.for_args(args, stream)
        assert not progress.enabled
        progress.delay = 0.0
        with progress.stage("designing"):
            time.sleep(0.05)
        assert stream.getvalue() == ""


def test_a_run_into_a_captured_stderr_has_no_progress_line(tmp_path):
    res = run_cli([EXAMPLES / "pendulum_position.json", "--out", tmp_path / "out", *FAST])
    assert res.code == 0, res.err
    assert "\r" not in res.err and "designing" not in res.err
