"""``designtool ARGS`` in a fresh process, as the tests' truth (the browser and app tests, the assembly of
an optimised design). A run that writes no file gives the same output for the same input (designs are
byte-identical on a rerun), so it is made once per test session and reused, in every test process: the
first process to need it runs it under a lock (``fcntl.flock`` on a file of the session's memo folder,
``$DESIGNTOOL_TEST_CLI_MEMO``, made and removed by tests/conftest.py; the xdist workers inherit it) and
stores its exit code and output there; a process that needs it meanwhile waits for that run instead of
repeating it. Without the folder (a test file run by itself with plain pytest) the memo is per process.
"""
import contextlib
import hashlib
import json
import os
import pathlib
import subprocess
import sys

MEMO_ENV = "DESIGNTOOL_TEST_CLI_MEMO"
WRITES = ("--out", "--save-axes", "--mjcf-out", "--patients-out")  # options that name a file or folder to write
_CLI_RUNS = {}


def _key(args):
    """None for a run that may write (it is always run), else the arguments with the bytes of every file they name."""
    if any(str(a).split("=", 1)[0] in WRITES for a in args):
        return None
    return tuple((str(a), pathlib.Path(a).read_bytes() if os.path.isfile(str(a)) else None) for a in args)


def _run(args, cwd=None, env=None):
    return subprocess.run([sys.executable, "-m", "designtool.cli", *args], capture_output=True, text=True, cwd=cwd, env=env)


def cli(*args, cwd=None):
    """``designtool ARGS`` (a ``CompletedProcess``); a run that writes nothing is made once per session."""
    key = _key(args) if cwd is None else None
    if key is None:
        return _run(args, cwd)
    if key in _CLI_RUNS:
        return _CLI_RUNS[key]
    memo = os.environ.get(MEMO_ENV)
    if not memo or not os.path.isdir(memo):
        r = _CLI_RUNS[key] = _run(args)
        return r
    import fcntl

    h = hashlib.sha256(repr(key).encode()).hexdigest()[:32]
    path = pathlib.Path(memo) / f"{h}.json"
    with open(pathlib.Path(memo) / f"{h}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # another process running the same arguments: wait for its result
        try:
            with contextlib.suppress(FileNotFoundError):
                d = json.loads(path.read_text())
                r = subprocess.CompletedProcess(d["args"], d["returncode"], d["stdout"], d["stderr"])
                _CLI_RUNS[key] = r
                return r
            r = _run(args)
            tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
            tmp.write_text(json.dumps({"args": r.args, "returncode": r.returncode, "stdout": r.stdout, "stderr": r.stderr}))
            os.replace(tmp, path)
            _CLI_RUNS[key] = r
            return r
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
