"""Progress of long work on stderr: a one-line spinner with the stage and the elapsed time.

Equation numbers refer to the paper cited in README.md (none are used here). Shown only when stderr is a
terminal and neither ``--quiet`` nor ``--json`` was given; a pipe, a log file or CI sees nothing (the
line is redrawn with ``\\r`` and erased when the stage ends, so it never reaches a captured stream).
No dependency: a daemon thread redraws the line every 0.1 s, after a short delay so that quick stages
do not flicker.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, TextIO

_FRAMES = "|/-\\"
_CLEAR = "\r\x1b[K"


class Progress:
    """``with progress.stage("certifying"):`` shows ``| certifying (3.1 s)`` while the block runs."""

    def __init__(self, stream: TextIO | None = None, enabled: bool = True, *, delay: float = 0.5,
                 interval: float = 0.1) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.delay, self.interval = delay, interval
        self._label = ""
        self._lock = threading.Lock()

    @classmethod
    def for_args(cls, args: Any, stream: TextIO | None = None) -> Progress:
        """Enabled iff ``stream`` (stderr) is a terminal and the command is neither quiet nor JSON."""
        stream = stream if stream is not None else sys.stderr
        quiet = bool(getattr(args, "quiet", False) or getattr(args, "json", False))
        return cls(stream, enabled=not quiet and _is_terminal(stream))

    def update(self, label: str) -> None:
        """Change the text of the running stage (``simulating 2/5: square-road``)."""
        with self._lock:
            self._label = label

    @contextmanager
    def stage(self, label: str) -> Iterator[Progress]:
        if not self.enabled:
            yield self
            return
        self.update(label)
        stop = threading.Event()
        thread = threading.Thread(target=self._spin, args=(stop, time.monotonic()), daemon=True)
        thread.start()
        try:
            yield self
        finally:
            stop.set()
            thread.join()

    def _spin(self, stop: threading.Event, start: float) -> None:
        if stop.wait(self.delay):
            return
        frame = 0
        while True:
            with self._lock:
                label = self._label
            self._write(f"{_CLEAR}{_FRAMES[frame % len(_FRAMES)]} {label} ({time.monotonic() - start:.1f} s)")
            frame += 1
            if stop.wait(self.interval):
                self._write(_CLEAR)
                return

    def _write(self, text: str) -> None:
        try:
            self.stream.write(text)
            self.stream.flush()
        except (OSError, ValueError):     # the terminal went away: progress is not worth an error
            self.enabled = False


def _is_terminal(stream: TextIO) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False
