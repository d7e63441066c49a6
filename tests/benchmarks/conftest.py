import os
import sys
import time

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
    line = f"BENCH {name}: " + ", ".join(f"{k} = {v:.4g}" for k, v in figures.items())
    print(line)
    with open(os.path.join(os.path.dirname(__file__), "results.txt"), "a") as fh:
        fh.write(line + "\n")
