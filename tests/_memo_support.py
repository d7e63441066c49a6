"""A memo of pure results for the test session, shared by its processes: a CLI run that writes nothing
(tests/_cli_support.py), the part set of a patient on a printer (tests/helpers.py). The same input gives the
same output (designs and STL files are byte-identical on a rerun), so a second computation could only repeat
the first.

The folder is ``$DESIGNTOOL_TEST_MEMO``, made and removed by tests/conftest.py (the xdist workers inherit
it). The first process to need a result computes it under a lock (``fcntl.flock`` on a file of that folder)
and stores it there (pickle, written to a temporary name and renamed); a process that needs it meanwhile
waits for it instead of computing it again. Without the folder (a test file run with plain pytest from
another conftest) the memo is per process."""
import contextlib
import fcntl
import hashlib
import os
import pathlib
import pickle

MEMO_ENV = "DESIGNTOOL_TEST_MEMO"
_HERE = {}


def memo(key, compute):
    """``compute()``, once per session for ``key`` (a tuple of str/bytes/numbers); the result is a fresh
    unpickled copy in every process but the one that computed it, and the same object within a process."""
    if key in _HERE:
        return _HERE[key]
    folder = os.environ.get(MEMO_ENV)
    if not folder or not os.path.isdir(folder):
        _HERE[key] = compute()
        return _HERE[key]
    h = hashlib.sha256(repr(key).encode()).hexdigest()[:32]
    path = pathlib.Path(folder) / f"{h}.pickle"
    with open(pathlib.Path(folder) / f"{h}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # another process computing the same key: wait for its result
        try:
            with contextlib.suppress(FileNotFoundError):
                _HERE[key] = pickle.loads(path.read_bytes())
                return _HERE[key]
            value = compute()
            tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
            tmp.write_bytes(pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))
            os.replace(tmp, path)
            _HERE[key] = value
            return value
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
