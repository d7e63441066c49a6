import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))


def timeit(fn, repeat=3):
    """Best wall time of ``repeat`` calls (seconds)."""
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def report(name, **figures):
    line = f"BENCH {name}: " + ", ".join(f"{k} = {v:.4g}" for k, v in figures.items())
    print(line)
    with open(os.path.join(os.path.dirname(__file__), "results.txt"), "a") as fh:
        fh.write(line + "\n")
