"""``drake-gov ARGS`` run inside the test's process, as ``python -m drake_gov.cli`` would run it.

A subprocess costs 1.5-2 s of interpreter start and Drake import per call, and the suite makes
dozens: here ``drake_gov.cli.main`` is called with the arguments, its standard streams captured,
an argparse exit taken as the exit code and an uncaught exception printed as Python prints it
(exit 1), so a test sees what a shell would. Python's ``logging`` warnings go to the captured
stderr as the interpreter's last-resort handler would print them. Tests that need a real process
(Ctrl-C, installed entry points, a live server) keep ``subprocess``.
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import subprocess
import traceback


def cli(*args, cwd=None, timeout=None) -> subprocess.CompletedProcess:
    """(returncode, stdout, stderr) of ``drake-gov *args`` run in this process (``timeout`` is
    accepted for the subprocess form's callers and not enforced: pytest-timeout is)."""
    from drake_gov.cli import main

    argv = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    handler = logging.StreamHandler(err)
    handler.setLevel(logging.WARNING)  # what logging's last-resort handler prints
    root = logging.getLogger()
    root.addHandler(handler)
    here = os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as stop:  # argparse's errors and --help/--version
                code = stop.code if isinstance(stop.code, int) else (0 if stop.code is None else 1)
                if isinstance(stop.code, str):
                    print(stop.code, file=err)
            except Exception:  # noqa: BLE001 (a bug: shown as the interpreter would show it)
                traceback.print_exc(file=err)
                code = 1
    finally:
        os.chdir(here)
        root.removeHandler(handler)
    return subprocess.CompletedProcess(["drake-gov", *argv], 0 if code is None else int(code),
                                       out.getvalue(), err.getvalue())
