"""The order in which ``make test`` hands test files to its two pytest-xdist workers (``--dist loadfile``:
a whole file to one worker), and a model of the resulting wall time.

xdist's own order is by the number of tests in a file, most first, so a file with few but long tests (the
JupyterLab run of every notebook, the exhaustive manifest sweep) started last and ran alone while the
other worker idled. Here the files go longest first (the "longest processing time first" rule of list
scheduling, within 4/3 of the best schedule), from the measured seconds per file in
``tests/durations.json``; a file not in the table counts ``DEFAULT_S_PER_TEST`` per test. The table is only
an order: a stale one makes the run slower, never different.

``DESIGNTOOL_TEST_DURATIONS=FILE`` makes a run write its seconds per file (setup + call + teardown of
every test, summed) to FILE; ``python tests/_schedule_support.py [FILE [WORKERS]]`` prints the modelled
wall time of that table for the schedule above.
"""
import json
import os
import pathlib
import sys

TABLE = pathlib.Path(__file__).with_name("durations.json")
DEFAULT_S_PER_TEST = 1.0


def file_of(nodeid):
    return nodeid.split("::", 1)[0]


def load_table(path=TABLE):
    try:
        return {k: float(v) for k, v in json.loads(pathlib.Path(path).read_text())["seconds_per_file"].items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return {}


def order_items(items, table):
    """Reorder ``items`` in place: whole files, longest first; the tests of a file keep their order."""
    counts = {}
    for it in items:
        counts[file_of(it.nodeid)] = counts.get(file_of(it.nodeid), 0) + 1
    first = {}
    for i, it in enumerate(items):
        first.setdefault(file_of(it.nodeid), i)

    def cost(f):
        return table.get(f, DEFAULT_S_PER_TEST * counts[f])

    files = sorted(counts, key=lambda f: (-cost(f), first[f]))
    rank = {f: r for r, f in enumerate(files)}
    items[:] = sorted(items, key=lambda it: rank[file_of(it.nodeid)])  # stable: a file keeps its test order


class Recorder:
    """Seconds per file of this run (every phase of every test), written at the end if asked."""

    def __init__(self, path):
        self.path, self.seconds = pathlib.Path(path), {}

    def pytest_runtest_logreport(self, report):
        f = file_of(report.nodeid)
        self.seconds[f] = self.seconds.get(f, 0.0) + float(report.duration)

    def pytest_sessionfinish(self, session):
        rows = dict(sorted(self.seconds.items(), key=lambda kv: -kv[1]))
        doc = {"about": "seconds per test file (setup + call + teardown), written by a run with "
                        "DESIGNTOOL_TEST_DURATIONS; the order of make test (tests/_schedule_support.py)",
               "loadavg_1min_at_end": round(os.getloadavg()[0], 2),
               "seconds_per_file": {k: round(v, 2) for k, v in rows.items()}}
        tmp = self.path.with_name(self.path.name + ".tmp")
        tmp.write_text(json.dumps(doc, indent=1) + "\n")
        os.replace(tmp, self.path)


def model(seconds, workers=2, order=None):
    """Wall time of greedy list scheduling: each file, in ``order``, to the worker that is free first."""
    free = [0.0] * workers
    for f in order or sorted(seconds, key=lambda f: -seconds[f]):
        i = free.index(min(free))
        free[i] += seconds[f]
    return max(free)


if __name__ == "__main__":
    secs = load_table(sys.argv[1] if len(sys.argv) > 1 else TABLE)
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    total = sum(secs.values())
    big = max(secs, key=secs.get)
    print(f"{len(secs)} files, {total:.0f} s in all; largest {big} {secs[big]:.0f} s; total/{n} {total / n:.0f} s")
    print(f"modelled wall, longest first: {model(secs, n):.0f} s")
