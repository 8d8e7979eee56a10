"""The console scripts end with :func:`lmifb.cli._commands.exit_now` (``os._exit`` after the work):
nothing the process printed or registered may be lost, and a live thread gets the normal exit.

Equation numbers refer to the paper cited in README.md (none are used here). Each case runs in its own
interpreter, since ``exit_now`` ends the process that calls it.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

from _cli_helpers import BIN, ROOT


def _run(body: str) -> subprocess.CompletedProcess[str]:
    code = "from lmifb.cli._commands import exit_now\n" + textwrap.dedent(body)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_the_code_buffered_output_and_exit_handlers_survive():
    res = _run("""
        import atexit, sys
        atexit.register(lambda: print("handler ran"))
        sys.stdout.write("x" * 300000)          # more than any pipe buffer, still buffered
        sys.stderr.write("to stderr")
        exit_now(3)
        print("never")
    """)
    assert res.returncode == 3
    assert res.stdout == "x" * 300000 + "handler ran\n"
    assert res.stderr == "to stderr"


def test_a_live_thread_gets_the_normal_exit():
    res = _run("""
        import threading, time
        def late():
            time.sleep(0.3)
            print("thread finished", flush=True)
        threading.Thread(target=late).start()
        exit_now(5)
    """)
    assert res.returncode == 5 and res.stdout == "thread finished\n"


def test_the_console_scripts_end_by_it():
    """The installed scripts call the entry points that end with exit_now (not main/verify_main)."""
    for script, entry in (("lmifb", "main_entry"), ("lmifb-verify", "verify_entry")):
        text = (BIN / script).read_text()
        assert f"import {entry}" in text, (script, text)
    res = subprocess.run([sys.executable, str(BIN / "lmifb"), "schema"], capture_output=True,
                         text=True, timeout=120, cwd=ROOT)
    assert res.returncode == 0 and res.stdout.rstrip().endswith("}")


def test_the_console_scripts_run_under_the_cli_thresholds():
    """A verify run's process uses the CLI's collection thresholds (and only the console scripts do:
    a library caller of main() keeps its own)."""
    import gc

    from lmifb.cli import _commands

    before = gc.get_threshold()
    assert _commands.main(["schema"]) == 0             # in-process: thresholds untouched
    assert gc.get_threshold() == before
    code = ("import gc, lmifb.cli._commands as c\n"
            "c.main = lambda: print(gc.get_threshold()) or 0\n"
            "c.main_entry()\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and res.stdout.strip() == str(_commands.CLI_GC_THRESHOLDS)
