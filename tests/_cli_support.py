"""``designtool ARGS`` in a fresh process, as the tests' truth (the browser and app tests, the assembly of
an optimised design). A run that writes no file gives the same output for the same input (designs are
byte-identical on a rerun), so it is made once per test session and reused in every test process
(tests/_memo_support.py); a run that may write is always made."""
import os
import pathlib
import subprocess
import sys

from _memo_support import memo

WRITES = ("--out", "--save-axes", "--mjcf-out", "--patients-out")  # options that name a file or folder to write


def _run(args, cwd=None):
    return subprocess.run([sys.executable, "-m", "designtool.cli", *args], capture_output=True, text=True, cwd=cwd)


def cli(*args, cwd=None):
    """``designtool ARGS`` (a ``CompletedProcess``); a run that writes nothing is made once per session, keyed on
    the arguments and the bytes of every file they name."""
    if cwd is not None or any(str(a).split("=", 1)[0] in WRITES for a in args):
        return _run(args, cwd)
    key = ("cli",) + tuple((str(a), pathlib.Path(a).read_bytes() if os.path.isfile(str(a)) else None) for a in args)
    return memo(key, lambda: _run(args))
