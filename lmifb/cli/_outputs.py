"""The one output writer: every file lmifb writes goes through here, atomically.

Equation numbers refer to the paper cited in README.md. An output folder is written all files or none,
never a mix (:func:`write_output_folder`); a single file (``lmifb report``, ``lmifb simulate``) is
replaced in one step (:func:`write_file_atomically`). Every file of a folder is written into a temporary
sibling folder, flushed and fsynced, a ``MANIFEST.json`` (names, sizes, SHA-256) is written last, and the
folder is swapped into place with ``os.replace``. A crash, Ctrl-C or SIGTERM leaves either the previous
complete set or the new complete set; a folder without a manifest is incomplete by definition.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import signal
import threading
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

MANIFEST = "MANIFEST.json"


def _write_file(path: Path, data: bytes) -> None:
    with open(path, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def write_output_folder(out: Path, files: Mapping[str, bytes]) -> Path:
    """Write ``files`` (name -> bytes) as the complete content of folder ``out``; returns ``out``.

    Raises ``OSError`` when the folder cannot be written; the previous content of ``out`` is intact.
    """
    out = Path(out).absolute()
    _refuse_foreign(out)
    parent = out.parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = parent / f".{out.name}.tmp-{os.getpid()}-{time.monotonic_ns()}"
    tmp.mkdir()
    try:
        manifest = {}
        for name, data in files.items():
            _write_file(tmp / name, data)
            manifest[name] = {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
        _write_file(tmp / MANIFEST, json.dumps({"files": manifest}, indent=2).encode())
        with _signals_deferred():
            _swap_into_place(tmp, out)
    except BaseException:
        with _signals_deferred():   # a second Ctrl-C must not interrupt the clean-up
            shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def _refuse_foreign(out: Path) -> None:
    """Only an lmifb output folder (it has a manifest) or an empty folder may be replaced: ``--out .``
    or ``--out ~/project`` must not swap the user's own folder away and delete it."""
    if not out.exists() and not out.is_symlink():
        return
    if not out.is_dir() or out.is_symlink():
        raise OSError(errno.EEXIST, f"{out} exists and is not a folder; refusing to replace it")
    if not (out / MANIFEST).is_file() and any(out.iterdir()):
        raise OSError(errno.ENOTEMPTY, f"{out} is a non-empty folder that is not an lmifb output folder "
                                       f"(no {MANIFEST}); refusing to replace it")


@contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold SIGINT/SIGTERM while the folder is swapped (they are delivered right after), so that an
    interruption cannot leave the ``.old-`` or ``.tmp-`` sibling behind."""
    blockable = threading.current_thread() is threading.main_thread() and hasattr(signal, "pthread_sigmask")
    if not blockable:
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _swap_into_place(tmp: Path, out: Path) -> None:
    if not out.exists():
        os.replace(tmp, out)
        return
    old = out.parent / f".{out.name}.old-{os.getpid()}-{time.monotonic_ns()}"
    os.replace(out, old)
    try:
        os.replace(tmp, out)
    except BaseException:
        os.replace(old, out)
        raise
    shutil.rmtree(old, ignore_errors=True)


def write_file_atomically(path: Path, data: bytes) -> None:
    """Replace ``path`` by ``data`` in one step: a reader sees the old file or the new one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        _write_file(tmp, data)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def is_complete(out: Path) -> bool:
    """True if ``out`` holds a manifest and every file it lists, with the recorded hashes."""
    try:
        manifest = json.loads((Path(out) / MANIFEST).read_text())["files"]
        return all(hashlib.sha256((Path(out) / n).read_bytes()).hexdigest() == e["sha256"]
                   for n, e in manifest.items())
    except (OSError, ValueError, KeyError, TypeError):
        return False
