import io
import json
import os
import pathlib
import resource
import shutil
import subprocess
import sys
import tarfile
import time

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))


def timeit(fn, repeat=3):
    """Best CPU time of ``repeat`` calls (seconds of this process, ``time.process_time``): other
    load on the shared machine does not count, as it would in wall time."""
    best = float("inf")
    for _ in range(repeat):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def cpus():
    """CPUs this process may run on (its affinity mask, not the machine's count)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def free_cores():
    """CPUs not taken by other processes (:func:`cpus` less the 1-minute load average), for judging
    a scaling figure."""
    return cpus() - os.getloadavg()[0]


def machine_busy_s():
    """CPU seconds the whole machine has been busy (every process, and time the hypervisor stole), from
    /proc/stat; None where there is none. Less our own processes' CPU over a run, it is what other
    jobs took from it."""
    try:
        with open("/proc/stat") as fh:
            f = [int(x) for x in fh.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    user, nice, system, idle, iowait, irq, softirq, steal = (f + [0] * 8)[:8]
    return (user + nice + system + irq + softirq + steal) / os.sysconf("SC_CLK_TCK")


def report(name, **figures):
    fmt = lambda v: f"{v:.4g}" if isinstance(v, (int, float)) else repr(v)  # noqa: E731  (a number, or a text as it is)
    line = f"BENCH {name}: " + ", ".join(f"{k} = {fmt(v)}" for k, v in figures.items())
    print(line)
    with open(os.path.join(os.path.dirname(__file__), "results.txt"), "a") as fh:
        fh.write(line + "\n")


# -- the pinned baseline (issue 32): today's main beside the new code, each in its own process ---------------
BASELINE_COMMIT = "bee94b9"  # main before issue 32's speed work: the ratios' baseline
ROOT = pathlib.Path(__file__).resolve().parents[2]


# the user's BLAS setting as the session started: designtool sets OPENBLAS_NUM_THREADS=1 in a process that imports it
# before numpy (designtool/__init__.py), and a benchmark that imports designtool here would hand that to the old tree's
# children too; each tree runs under the user's environment and makes its own choice
_USER_BLAS_THREADS = os.environ.get("OPENBLAS_NUM_THREADS")


class Tree:
    """One source tree of designtool (``name``: "old" for the pinned commit, "new" for this tree) run in
    fresh Python processes with PYTHONPATH on it, so both sides pay the same interpreter and import costs."""

    def __init__(self, name, path):
        self.name, self.path = name, pathlib.Path(path)

    def env(self):
        env = dict(os.environ, PYTHONPATH=str(self.path), MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="")
        env.pop("PYTHONSTARTUP", None)
        env.pop("OPENBLAS_NUM_THREADS", None)
        if _USER_BLAS_THREADS is not None:
            env["OPENBLAS_NUM_THREADS"] = _USER_BLAS_THREADS
        return env

    def run(self, args, cwd=None, timeout=1800):
        """(child CPU s: user + system of the whole process, wall s, stdout) of ``python args``."""
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        p = subprocess.run([sys.executable, *args], env=self.env(), cwd=cwd or self.path, capture_output=True, text=True,
                           timeout=timeout)
        wall = time.perf_counter() - t
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        if p.returncode != 0:
            raise AssertionError(f"{self.name} tree: python {' '.join(args)[:200]} exit {p.returncode}:\n{p.stderr[-3000:]}")
        return (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), wall, p.stdout

    def script(self, code, *argv):
        """The JSON a script prints on its last line of stdout (it measures itself: ``time.process_time``)."""
        _, _, out = self.run(["-c", code, *map(str, argv)])
        return json.loads(out.strip().splitlines()[-1])


def _extract(commit, dest):
    if shutil.which("git") is None:
        pytest.skip("git not found: no baseline tree")
    p = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", commit], capture_output=True)
    if p.returncode != 0:
        pytest.skip(f"baseline commit {commit} not available here: {p.stderr.decode(errors='replace').strip()[:200]}")
    with tarfile.open(fileobj=io.BytesIO(p.stdout)) as tf:
        tf.extractall(dest, filter="data")
    return dest


@pytest.fixture(scope="session")
def trees(tmp_path_factory):
    """{"old": the pinned commit's tree (``git archive``, extracted once per session), "new": a copy of
    this tree as it is when the session starts (its package and data: an edit made while the benchmarks
    run does not reach half of the new side's runs)}."""
    old = _extract(BASELINE_COMMIT, tmp_path_factory.mktemp(f"baseline-{BASELINE_COMMIT}"))
    new = tmp_path_factory.mktemp("new") / "tree"
    new.mkdir(parents=True)
    shutil.copytree(ROOT / "designtool", new / "designtool", ignore=shutil.ignore_patterns("__pycache__"))
    for extra in ("anthropometry", "pyproject.toml"):
        src = ROOT / extra
        if src.is_dir():
            shutil.copytree(src, new / extra)
        elif src.exists():
            shutil.copy2(src, new / extra)
    return {"old": Tree("old", old), "new": Tree("new", new)}


def abba(measure, rounds=2):
    """{"old": [..], "new": [..]} of ``measure(name)`` in the order old, new, new, old (repeated ``rounds``
    times): a drift of this VM's speed linear in time cancels between the two sides."""
    out = {"old": [], "new": []}
    for _ in range(rounds):
        for name in ("old", "new", "new", "old"):
            out[name].append(measure(name))
    return out


def load_now():
    """Cores other jobs keep busy now (1-minute load average; our own children are not running)."""
    return os.getloadavg()[0]
