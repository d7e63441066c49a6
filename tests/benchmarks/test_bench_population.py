"""Population speed (issue 13): 100,000 virtual patients sampled, and checked against one printed size.

Targets: sampling well under a second; 100,000 patients against one size in under 30 s of one core
(CPU time of this process, so that other load on the machine does not count) on the stated ROM grid,
with every check of the fit verdict, the therapy envelope and cable strength included.
Baselines, in the same process: the old envelope path (the exact vertex solver
``envelope.min_peak_tensions`` at every pose and corner) on a subsample, and ``build_design`` patient
by patient with the same size options and grid. Since the per-pose checks are compiled (``design.compiled``,
issue 32) the envelope's closed form runs inside the kernel: the old path's cost on the subsample is the fast
path's plus the vertex solver's on the very structures the kernel wrote (recorded as it runs), whose peaks must
equal the kernel's.
"""
import time

import numpy as np

from conftest import report, timeit
from designtool.population import sizing
from designtool.design import DesignOptions, build_design, compiled
from designtool.mechanism import envelope
from designtool.patient import population

N = 100_000
SUB = 2_000  # subsample for the old envelope path (about 5 ms a patient)


def _exact_box(A, bg, tc, st, t_min):
    """The old path: the vertex solver at every pose and corner, reduced as the sizing path needs."""
    pk, _ = envelope.min_peak_tensions(A, bg[:, None] + envelope.corners(tc, st)[None], t_min)
    return pk.max(-1), np.where(np.isfinite(pk), pk, -np.inf).max(-1)


def test_sample_and_accommodate_100k(monkeypatch):
    pop = population.load_population("us-adults")
    pop.sample(10, 0)
    t_sample = timeit(lambda: pop.sample(N, 1), repeat=3)
    p = pop.sample(N, 1)
    size = sizing.PrintedSize.published()
    grid = sizing.POPULATION_GRID_N
    sizing.accommodation(size, p.take(np.arange(200)), grid_n=grid)
    c0 = time.process_time()
    geo = sizing.accommodation(size, p, grid_n=grid, load_checks=False)  # the geometric design checks
    cpu_geo = time.process_time() - c0
    c0, w0 = time.process_time(), time.perf_counter()
    acc = sizing.accommodation(size, p, grid_n=grid)  # every check, the envelope included
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    # motor_capacity (issue 22) has no vectorized form yet: the population path lists it as not evaluated
    assert "therapy_envelope" in acc.check_names and set(acc.not_evaluated) <= {"motor_capacity"}
    sub = p.take(np.arange(SUB))
    c1 = time.process_time()
    sizing.accommodation(size, sub, grid_n=grid)
    cpu_fast_sub = time.process_time() - c1
    seen = []
    real = compiled.pose_checks

    def recording(*a):  # the structures, gravity moments and box peaks the kernel writes (its arguments 17..20)
        out = real(*a)
        seen.append((a[17].copy(), a[18].copy(), a[19].copy(), a[20].copy(), a[14], a[15], a[16]))
        return out
    with monkeypatch.context() as m:
        m.setattr(compiled, "pose_checks", recording)
        sizing.accommodation(size, sub, grid_n=grid)
    c1 = time.process_time()
    exact = [_exact_box(A.reshape(-1, 2, 4), bg.reshape(-1, 2), tc, st, t_min) for A, bg, _, _, tc, st, t_min in seen]
    cpu_old_sub = cpu_fast_sub + time.process_time() - c1
    assert seen and sum(A.shape[0] for A, *_ in seen) == SUB
    for (pk, fin), (_, _, peak, finite, *_) in zip(exact, seen):  # the same peaks, so the same verdicts
        held = np.isfinite(pk)
        assert np.array_equal(held, np.isfinite(peak.ravel())) and np.allclose(pk[held], peak.ravel()[held], rtol=1e-6)
        some = np.isfinite(fin)
        assert np.array_equal(some, np.isfinite(finite.ravel())) and np.allclose(fin[some], finite.ravel()[some], rtol=1e-6)
    opts = size.options(DesignOptions(), grid)
    k = 100
    c1 = time.process_time()
    for i in range(k):
        build_design(p.spec(i), opts)
    per_design = (time.process_time() - c1) / k
    report("population", sample_100k_s=t_sample, geometric_100k_cpu_s=cpu_geo, geometric_share=geo.share,
           all_checks_100k_cpu_s=cpu, all_checks_100k_wall_s=wall, grid_n=grid, share=acc.share,
           old_envelope_path_100k_cpu_s_from_sub=cpu_old_sub / SUB * N,
           speedup_vs_old_envelope_path=cpu_old_sub / cpu_fast_sub,
           build_design_loop_100k_cpu_s=per_design * N, speedup_vs_build_design_loop=per_design * N / cpu)
    assert t_sample < 1.0  # 0.03 s: no baseline, a bound 30 x over it
    # the 30 s target is the machine's of issue 13; asserted against build_design patient by patient in this process
    # (44.5 x on the idle machine, 2026-12-25; 17.1 s CPU there, 49 s with other jobs beside it)
    assert per_design * N / cpu >= 15.0
    # 8.5 x on the idle machine, 4.8 x with the test suite running beside it (2026-12-25; two CPU times of 0.6 and
    # 2.8 s in one process, the shared cores' caches between them): the guard holds under load
    assert cpu_old_sub / cpu_fast_sub > 3.0
