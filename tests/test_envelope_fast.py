"""Closed-form required peak tension (zonotope gauge, issue 13) against independent truth: scipy's LP
written here (HiGHS, tight tolerances) and the exact vertex solver ``envelope.min_peak_tensions``, on
random, near-boundary and degenerate geometry; and the population fit verdicts with the envelope, fast
path against the old path (the exact solver at every pose and corner)."""
import dataclasses

import numpy as np
import pytest
from scipy.optimize import linprog

from designtool.population import sizing
from designtool.design import DesignOptions
from designtool.mechanism import actuation, envelope, loads
from designtool.patient import population


def lp_peak(A, b, t_min):
    """min t s.t. A T = -b, t_min <= T_i <= t, by HiGHS (inf when infeasible)."""
    n = A.shape[1]
    r = linprog(np.r_[np.zeros(n), 1.0], A_ub=np.c_[np.eye(n), -np.ones(n)], b_ub=np.zeros(n),
                A_eq=np.c_[A, np.zeros(A.shape[0])], b_eq=-b, bounds=[(t_min, None)] * n + [(None, None)],
                method="highs", options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10})
    assert r.status in (0, 2), r.message  # solved or infeasible, nothing else
    return r.fun if r.status == 0 else np.inf


def _close(a, b, rel=1e-7):
    """Same finiteness, and finite values within ``rel`` (relative above 1 N)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    fin = np.isfinite(a) & np.isfinite(b)
    return bool(np.array_equal(np.isfinite(a), np.isfinite(b))
                and np.all(np.abs(a[fin] - b[fin]) <= rel * np.maximum(1.0, np.abs(b[fin]))))


def test_closed_form_matches_linprog_and_the_vertex_solver_on_random_cases():
    rng = np.random.default_rng(11)
    A = rng.normal(size=(300, 2, 4)) * 60
    b = rng.normal(size=(300, 2)) * 3000
    fast = envelope.required_peak_tensions(A, b, 2.0)
    ref = np.array([lp_peak(A[k], b[k], 2.0) for k in range(len(A))])
    exact, _ = envelope.min_peak_tensions(A, b, 2.0)
    assert 50 < np.isfinite(ref).sum() < 280  # held and not held (lost force closure) both exercised
    assert _close(fast, ref)
    assert _close(fast, exact)
    # several loads per pose, and other cable counts (the zonotope argument holds for any n)
    bk = rng.normal(size=(300, 3, 2)) * 3000
    assert _close(envelope.required_peak_tensions(A, bk, 2.0), envelope.min_peak_tensions(A, bk, 2.0)[0])
    for n in (3, 5):
        An = rng.normal(size=(40, 2, n)) * 60
        ref = np.array([lp_peak(An[k], b[k], 1.0) for k in range(40)])
        assert _close(envelope.required_peak_tensions(An, b[:40], 1.0), ref)


@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_holds_decides_loads_within_1e6_n_of_t_max_on_both_sides(side):
    """The peak is homogeneous in x = -b - t_min A 1 (the gauge), so scaling a load puts its exact peak
    at t_max +- 1e-6 N; the LP confirms the side."""
    rng = np.random.default_rng(5)
    t_min, t_max = 1.0, 150.0
    A = rng.normal(size=(200, 2, 4)) * 60
    b0 = rng.normal(size=(200, 2)) * 3000
    s0 = np.array([lp_peak(A[k], b0[k], t_min) for k in range(len(A))]) - t_min
    keep = np.isfinite(s0) & (s0 > 1.0)
    A, b0, s0 = A[keep], b0[keep], s0[keep]
    assert len(A) > 50
    c0 = t_min * A.sum(-1)
    x = (-b0 - c0) * ((t_max + side * 1e-6 - t_min) / s0)[:, None]
    b = -x - c0
    lp = np.array([lp_peak(A[k], b[k], t_min) for k in range(len(A))])
    assert np.all((lp <= t_max) == (side < 0))  # the LP agrees on the side
    assert np.all(envelope.holds(A, b, t_min, t_max) == (side < 0))
    exact, _ = envelope.min_peak_tensions(A, b, t_min)
    assert np.all((exact <= t_max) == (side < 0))
    box, finite = envelope.box_peak_tensions(A, b, 0.0, 0.0, t_min)  # a box of one corner
    assert np.all((box <= t_max) == (side < 0)) and np.array_equal(box, finite)


def _degenerate_cases():
    rng = np.random.default_rng(8)
    cases = []
    for _ in range(30):
        a = rng.normal(size=(2, 4)) * 50
        z = a.copy()
        z[:, rng.integers(4)] = 0.0  # a zero column
        par = a.copy()
        par[:, 1] = 2.5 * par[:, 0]  # two parallel columns, same sense
        anti = a.copy()
        anti[:, 2] = -0.7 * anti[:, 3]  # antiparallel columns
        half = np.abs(a) * [[1.0], [1.0]] * np.sign(rng.normal(size=(1, 4)))  # columns in a half-plane: no closure
        half[0] = np.abs(half[0])
        cases += [z, par, anti, half]
    return np.array(cases)


def test_degenerate_geometry_against_linprog():
    A = _degenerate_cases()
    rng = np.random.default_rng(9)
    b = rng.normal(size=(len(A), 2)) * 3000
    fast = envelope.required_peak_tensions(A, b, 2.0)
    ref = np.array([lp_peak(A[k], b[k], 2.0) for k in range(len(A))])
    assert np.isfinite(ref).sum() > 20 and (~np.isfinite(ref)).sum() > 10
    assert _close(fast, ref)
    assert _close(fast, envelope.min_peak_tensions(A, b, 2.0)[0])


def _qp_distribution(A, b, t_min, t, weight=1e4):
    """min |T|^2 s.t. A T = -b, t_min <= T <= t (the least-squares min-peak distribution) by scipy's bounded
    least squares (BVLS, an exact active-set method) on |T|^2 + weight^2 |A T + b|^2: the equality as a
    penalty, met to ~|T| / weight^2 (SLSQP stalls on the flat families of parallel cables)."""
    from scipy.optimize import lsq_linear

    n = A.shape[1]
    r = lsq_linear(np.vstack([np.eye(n), weight * A]), np.r_[np.zeros(n), -weight * b], bounds=(t_min, t + 1e-9),
                   method="bvls", tol=1e-14)
    return r.x


def test_envelope_distribution_is_the_least_squares_min_peak_one_on_random_and_parallel_cables():
    """hold_envelope's distribution (read off the zonotope's face where it is unique, the least-squares solve
    where cables are parallel) against the LP's peak and BVLS's min |T|^2 with A T = -b, t_min <= T <= t*:
    random structures (a unique distribution) and structures with two parallel cables (a family: the tie-break
    decides); every distribution balances its load and peaks at t*."""
    rng = np.random.default_rng(21)
    A = rng.normal(size=(40, 2, 4)) * 60
    par = rng.normal(size=(20, 2, 4)) * 60
    par[:, :, 1] = par[:, :, 0] * rng.uniform(0.3, 2.0, size=(20, 1))  # cable 2 parallel to cable 1
    A = np.concatenate([A, par])
    bg = rng.normal(size=(len(A), 2)) * 1500
    r = envelope.hold_envelope(A, bg, 1500.0, 1000.0, 2.0, 150.0)
    held, worst, parallel_seen = 0, 0.0, 0
    for p in range(len(A)):
        for k, c in enumerate(r.corners_nmm):
            b = bg[p] + c
            t = lp_peak(A[p], b, 2.0)
            assert np.isfinite(t) == np.isfinite(r.peak_n[p, k]), (p, k)
            if not np.isfinite(t):
                assert np.all(np.isnan(r.tensions_n[p, k]))
                continue
            held += 1
            parallel_seen += p >= 40
            T = r.tensions_n[p, k]
            assert abs(r.peak_n[p, k] - t) <= 1e-6 * max(1.0, t)
            assert np.abs(A[p] @ T + b).max() <= 1e-6 * max(1.0, np.abs(b).max())
            assert T.min() >= 2.0 - 1e-7 and abs(T.max() - t) <= 1e-6 * max(1.0, t)
            worst = max(worst, float(np.abs(T - _qp_distribution(A[p], b, 2.0, t)).max()))
    assert held > 60 and parallel_seen > 20  # both kinds exercised
    assert worst < 1e-4, worst  # N, on peaks of 10-230 N


def test_rank_one_follows_the_vertex_solver_convention():
    """All columns parallel: the LP holds only loads on one line; both solvers answer inf (stated)."""
    d = np.array([3.0, -4.0])
    A = np.stack([np.outer(d, [1.0, 2.0, -1.0, 0.5]), np.outer(d, [1.0, 1.0, 1.0, 1.0])])
    b = np.array([[1.0, 2.0], d * 10.0])
    assert np.all(np.isinf(envelope.required_peak_tensions(A, b, 1.0)))
    assert np.all(np.isinf(envelope.min_peak_tensions(A, b, 1.0)[0]))
    assert np.all(np.isinf(envelope.box_peak_tensions(A, b, 10.0, 10.0, 1.0)[0]))


def test_box_peak_is_the_worst_corner_and_the_largest_finite_corner():
    rng = np.random.default_rng(4)
    A = np.concatenate([rng.normal(size=(150, 2, 4)) * 60, _degenerate_cases()[3::4][:20]])
    bg = rng.normal(size=(len(A), 2)) * 1000
    tc, st = 5000.0, 3000.0
    C = envelope.corners(tc, st)
    per = np.array([[lp_peak(A[k], bg[k] + c, 1.0) for c in C] for k in range(len(A))])
    peak, finite = envelope.box_peak_tensions(A, bg, tc, st, 1.0)
    assert np.isinf(per).any(1).sum() > 10 and np.isfinite(per).any(1).sum() > 100
    assert np.isinf(per).any(1).sum() > np.isinf(per).all(1).sum()  # some poses hold only some corners
    assert _close(peak, per.max(1))
    want = np.where(np.isfinite(per), per, -np.inf).max(1)
    assert np.array_equal(np.isneginf(finite), np.isneginf(want))
    assert _close(np.where(np.isneginf(want), 0, finite), np.where(np.isneginf(want), 0, want))


def test_bad_shapes_name_the_structure():
    with pytest.raises(ValueError, match="structure"):
        envelope.required_peak_tensions(np.zeros((3, 2, 4)), np.zeros((2, 2)), 1.0)
    with pytest.raises(ValueError, match="structure"):
        envelope.box_peak_tensions(np.zeros((3, 2, 4)), np.zeros((3, 3)), 1.0, 1.0, 1.0)


def test_vectorized_foot_loads_equal_patient_load_per_patient():
    case = loads.LoadCase().checked()
    H = np.array([1500.0, 1753.0, 1900.0, 1620.0])
    sex = np.array(["female", "male", "male", "female"], object)
    L, ha, zp = 0.152 * H, 0.039 * H, -(0.2 * H)
    mb, fm, com, g = loads.foot_loads(case, H, sex, L, ha, zp)
    for i in range(len(H)):
        one = loads.patient_load(case, H[i], sex[i], L[i], ha[i], zp[i])
        assert abs(one.body_mass_kg - mb[i]) < 1e-12 and abs(one.foot.mass_kg - fm[i]) < 1e-12
        assert np.allclose(one.foot.com_mm, com[i], atol=1e-12) and np.allclose(one.foot.gravity_dir, g)
    with pytest.raises(ValueError, match="height_mm"):
        loads.foot_loads(case, [900.0], ["male"], [100.0], [40.0], [-300.0])


def _exact_box(A, bg, tc, st, t_min):
    """The old path: the vertex solver at every pose and corner."""
    pk, _ = envelope.min_peak_tensions(A, bg[:, None] + envelope.corners(tc, st)[None], t_min)
    return pk.max(-1), np.where(np.isfinite(pk), pk, -np.inf).max(-1)


def test_population_verdicts_with_the_envelope_unchanged_against_the_exact_solver(monkeypatch):
    p = population.load_population("us-adults").sample(300, 21)
    size = sizing.PrintedSize.published()
    fast = sizing.accommodation(size, p, grid_n=7)
    assert "therapy_envelope" in fast.check_names
    j = fast.check_names.index("therapy_envelope")
    assert 0 < (~fast.passed[:, j]).sum() < 300  # the envelope decides some patients
    with monkeypatch.context() as m:
        m.setattr(envelope, "box_peak_tensions", _exact_box)
        slow = sizing.accommodation(size, p, grid_n=7)
    assert np.array_equal(fast.passed, slow.passed)
    assert _close(fast.values, slow.values, 1e-9)


def test_population_verdict_flips_within_1e6_n_of_t_max(monkeypatch):
    """t_max set 1e-6 N either side of a patient's exact required peak: the fast verdict follows."""
    p = population.load_population("us-adults").sample(60, 3)
    size = sizing.PrintedSize.published()
    with monkeypatch.context() as m:
        m.setattr(envelope, "box_peak_tensions", _exact_box)
        slow = sizing.accommodation(size, p, grid_n=5)
    j = slow.check_names.index("therapy_envelope")
    peaks = slow.values[:, j]
    rows = np.flatnonzero(np.isfinite(peaks) & (peaks > 20.0))[:3]
    assert rows.size == 3
    for i in rows:
        for side in (-1.0, 1.0):
            act = dataclasses.replace(actuation.ActuationOptions(), t_max_n=float(peaks[i]) + side * 1e-6)
            acc = sizing.accommodation(size, p.take(np.array([i])), DesignOptions(actuation=act), grid_n=5)
            assert acc.passed[0, j] == (side > 0), (i, side, peaks[i])
