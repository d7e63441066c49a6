"""The compiled kernel of the population checks (``design.compiled.pose_checks`` behind
``vectorized.kinematic_checks``, issue 32) against independent truth, pose by pose: the rotations of
modern-robotics (``MatrixExp3``), the reciprocal products with numpy's cross product, force closure and the
therapy box's required peak by scipy's LP (HiGHS), and the segment distance against a dense sampling of both
segments. Real patients of the population (their axes and anchors, radial and twisted), and forged structures
that reach the kernel's special cases: a cable through the shank, parallel cables (flat zonotope normals), a
structure of rank one."""
import numpy as np
import modern_robotics as mr
import pytest
from scipy.optimize import linprog

from designtool.core import geometry
from designtool.design import vectorized
from designtool.design import DesignOptions
from designtool.mechanism import synthesis
from designtool.patient import anthropometry, population
from designtool.population import sizing

T_MIN = 10.0


def _lp_peak(A, b, t_min):
    """min t such that A T = -b, t_min <= T_i <= t (HiGHS), inf where infeasible."""
    n = A.shape[1]
    c = np.r_[np.zeros(n), 1.0]
    A_ub = np.c_[np.eye(n), -np.ones(n)]
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(n), A_eq=np.c_[A, np.zeros(2)], b_eq=-b,
                  bounds=[(t_min, None)] * n + [(None, None)], method="highs")
    return res.x[-1] if res.status == 0 else np.inf


def _lp_closure(A):
    """Force closure by LP: rank 2 and some T >= 1 with A T = 0."""
    if np.linalg.matrix_rank(A, tol=1e-9 * max(np.abs(A).max(), 1e-300)) < 2:
        return False
    n = A.shape[1]
    res = linprog(np.zeros(n), A_eq=A, b_eq=np.zeros(2), bounds=[(1.0, None)] * n, method="highs")
    return res.status == 0


def _sampled_distance(p0, p1, q0, q1, k=401):
    """Least distance of two segments by a dense sampling of both (an upper bound within the spacing)."""
    u = np.linspace(0.0, 1.0, k)
    P = p0 + u[:, None] * (p1 - p0)
    Q = q0 + u[:, None] * (q1 - q0)
    return np.sqrt(((P[:, None] - Q[None]) ** 2).sum(-1)).min()


def _patients(n, seed, twist_deg=0.0):
    p = population.load_population("us-adults").sample(n, seed)
    prop = anthropometry.load_proportions()
    w1, w2, q1, q2, zp = vectorized.patient_axes(p, prop)
    size = sizing.PrintedSize.published()
    P0, B = vectorized.anchors(w1, w2, q1, q2, zp, size.robot_platform_radius_mm, size.robot_base_radius_mm,
                               size.snap_step_deg)
    if twist_deg:  # each platform hole turned about the platform's pivot (twisted cables, +-d alternately)
        piv = P0.mean(1, keepdims=True)
        d = np.radians(twist_deg) * np.array([1, -1, 1, -1])[None, :]
        x, y = P0[..., 0] - piv[..., 0], P0[..., 1] - piv[..., 1]
        P0 = P0.copy()
        P0[..., 0] = piv[..., 0] + np.cos(d) * x - np.sin(d) * y
        P0[..., 1] = piv[..., 1] + np.sin(d) * x + np.cos(d) * y
    opts = DesignOptions()
    load = sizing.patient_loads(p, prop, zp, opts)
    return p, (w1, w2, q1, q2, P0, B, zp, p.foot_width_mm / 2.0), load


def _reference(w1, w2, q1, q2, P0, B, zp, rs, T1, T2, load):
    """Per patient the kernel's outputs, pose by pose with modern-robotics and the LPs."""
    mass, com, gdir, corners, t_min = load
    out = []
    for k in range(w1.shape[0]):
        L, fc, bad, near, peaks, finite, As, bgs = [], [], 0, np.inf, [], [], [], []
        for t1 in T1:
            R1 = mr.MatrixExp3(mr.VecToso3(w1[k] * t1))
            for t2 in T2:
                R2 = mr.MatrixExp3(mr.VecToso3(w2[k] * t2))
                move = lambda p: q1[k] + R1 @ (q2[k] - q1[k] + R2 @ (p - q2[k]))  # noqa: E731
                X = np.array([move(p) for p in P0[k]])
                pm = move(np.array([0.0, 0.0, zp[k]]))
                w2m, q2m = R1 @ w2[k], move(q2[k])
                f = B[k] - X
                L.append(np.linalg.norm(f, axis=1))
                fu = f / L[-1][:, None]
                A = np.array([[w1[k] @ np.cross(x - q1[k], u) for x, u in zip(X, fu)],
                              [w2m @ np.cross(x - q2m, u) for x, u in zip(X, fu)]])
                fc.append(_lp_closure(A))
                tol = synthesis.SINGULAR_TOL_MM
                bad += sum(not ((row >= tol).any() and (row <= -tol).any()) for row in A)
                for i in range(4):
                    near = min(near, geometry.segment_distance(B[k, i], X[i], np.zeros(3), q1[k]),
                               geometry.segment_distance(B[k, i], X[i], q1[k], pm))
                F = mass[k] * 9.81 * gdir[k]
                c = move(com[k])
                bg = np.array([w1[k] @ np.cross(c - q1[k], F), w2m @ np.cross(c - q2m, F)])
                As.append(A)
                bgs.append(bg)
                pc = [_lp_peak(A, bg + corner, t_min) for corner in corners]
                peaks.append(max(pc))
                fin = [v for v in pc if np.isfinite(v)]
                finite.append(max(fin) if fin else -np.inf)
        L = np.array(L)
        out.append(dict(fc_all=all(fc), fc_share=np.mean(fc), n_bad=bad, stroke=(L.max(0) - L.min(0)).max(),
                        lmin=L.min(), clear=near - rs[k], peak=max(peaks), finite=max(finite),
                        A=np.array(As), bg=np.array(bgs), pose_peak=np.array(peaks), pose_finite=np.array(finite)))
    return out


@pytest.mark.parametrize("twist_deg", [0.0, 12.0])
def test_kernel_equals_modern_robotics_and_the_lps_on_real_patients(twist_deg):
    p, geo, load = _patients(6, 3, twist_deg)
    T1 = np.radians(np.linspace(-30.0, 20.0, 3))
    T2 = np.radians(np.linspace(-20.0, 20.0, 3))
    got = vectorized.kinematic_checks(*geo, T1, T2, load)
    ref = _reference(*geo, T1, T2, load)
    names = ("fc_all", "fc_share", "n_bad", "stroke", "lmin", "clear", "peak", "finite")
    for k, r in enumerate(ref):
        for j, name in enumerate(names):
            v, want = float(got[j][k]), float(r[name])
            if name == "finite" and not np.isfinite(want):
                assert np.isnan(v), (k, name)
            elif np.isinf(want):
                assert v == want, (k, name, v)
            else:
                assert v == pytest.approx(want, rel=1e-6, abs=1e-6), (k, name, v, want)


def test_kernel_special_cases_cable_through_the_shank_parallel_cables_rank_one():
    p, (w1, w2, q1, q2, P0, B, zp, rs), load = _patients(3, 5)
    T1 = T2 = np.zeros(1)
    P0, B = P0.copy(), B.copy()
    # patient 0: cable 1's base anchor moved onto the shank axis above the ankle (the cable runs through it)
    B[0, 0] = 0.5 * q1[0] + np.array([0.0, 0.0, 20.0])
    # patient 1: cable 3 on cable 1 (equal columns of A: flat normals of the zonotope)
    P0[1, 2], B[1, 2] = P0[1, 0], B[1, 0]
    # patient 2: the four cables on one line (A of rank one: nothing is held)
    P0[2, :], B[2, :] = P0[2, 0], B[2, 0]
    geo = (w1, w2, q1, q2, P0, B, zp, rs)
    got = vectorized.kinematic_checks(*geo, T1, T2, load)
    ref = _reference(*geo, T1, T2, load)
    # the cable through the shank: distance 0 (the sampled bound agrees), so the clearance is -rs
    d = _sampled_distance(B[0, 0], P0[0, 0], np.zeros(3), q1[0])
    assert d < 0.5 and got[5][0] == pytest.approx(-rs[0], abs=1e-9)
    names = ("fc_all", "fc_share", "n_bad", "stroke", "lmin", "clear", "peak", "finite")
    for k, r in enumerate(ref):
        for j, name in enumerate(names):
            v, want = float(got[j][k]), float(r[name])
            if name == "finite" and not np.isfinite(want):
                assert np.isnan(v), (k, name, v)  # no corner held at any pose (the rank-one patient)
            elif np.isinf(want):
                assert v == want, (k, name, v)
            else:
                assert v == pytest.approx(want, rel=1e-6, abs=1e-6), (k, name, v, want)
    assert not np.isfinite(ref[2]["finite"])  # the rank-one structure holds nothing


def test_kernel_pose_by_pose_outputs():
    """What the motor rule reads pose by pose (``compiled.pose_checks`` called as ``kinematic_checks`` calls it):
    the structure matrix, the gravity moments, the largest |moment arm| and the box's peak and largest finite
    corner peak of every pose, against modern-robotics and the LPs."""
    from designtool.core import screws
    from designtool.design import compiled

    p, geo, load = _patients(5, 13, 8.0)
    w1, w2, q1, q2, P0, B, zp, rs = geo
    mass, com, gdir, corners, t_min = load
    T1 = np.radians(np.linspace(-30.0, 20.0, 3))
    T2 = np.radians(np.linspace(-20.0, 20.0, 2))
    m, G = 5, 6
    f = lambda a: np.require(a, float, ("C", "W"))  # noqa: E731
    R1, R2 = screws.rodrigues(w1[:, None, :], T1[None, :]), screws.rodrigues(w2[:, None, :], T2[None, :])
    A, bg, pk, fin, arm = np.empty((m, G, 2, 4)), np.empty((m, G, 2)), np.empty((m, G)), np.empty((m, G)), np.empty((m, G))
    outs = [np.empty(m, t) for t in (bool, float, np.int64, float, float, float)]
    assert compiled.pose_checks(f(R1), f(R2), f(w1), f(w2), f(q1), f(q2), f(P0), f(B), f(zp), f(rs), True, f(mass), f(com),
                                f(np.broadcast_to(gdir, (m, 3))), float(corners[0][0]), float(corners[0][1]), float(t_min),
                                A, bg, pk, fin, arm, *outs)
    for k, r in enumerate(_reference(*geo, T1, T2, load)):
        assert np.allclose(A[k], r["A"], rtol=1e-9, atol=1e-9) and np.allclose(bg[k], r["bg"], rtol=1e-9, atol=1e-9)
        assert np.allclose(arm[k], np.abs(r["A"]).max(axis=(1, 2)), rtol=1e-9)
        for got_, want_ in ((pk[k], r["pose_peak"]), (fin[k], r["pose_finite"])):
            inf = ~np.isfinite(want_)
            assert np.array_equal(got_[inf], want_[inf]) and np.allclose(got_[~inf], want_[~inf], rtol=1e-6)


def test_kernel_refuses_a_cable_of_no_length():
    """A base anchor on its platform anchor (no cable direction) or a NaN input: refused naming the structure, as
    the home ``statics.force_closure_planar`` refuses a structure that is not finite, not a value without it."""
    p, (w1, w2, q1, q2, P0, B, zp, rs), load = _patients(2, 5)
    T1 = T2 = np.zeros(1)
    B = B.copy()
    B[0, 1] = P0[0, 1]
    with pytest.raises(ValueError, match="A: must be finite"):
        vectorized.kinematic_checks(w1, w2, q1, q2, P0, B, zp, rs, T1, T2, load)
    B[0, 1, 0] = np.nan
    with pytest.raises(ValueError, match="A: must be finite"):
        vectorized.kinematic_checks(w1, w2, q1, q2, P0, B, zp, rs, T1, T2)


def test_kernel_segment_distance_against_dense_sampling():
    """The capsule distance the clearance is made of, on random segments (crossing the capsules, beyond their
    ends): equal to the numpy home (``core.geometry.segment_distance``) and within the spacing of a dense
    sampling of both segments, never above it."""
    rng = np.random.default_rng(7)
    p, (w1, w2, q1, q2, P0, B, zp, rs), load = _patients(60, 11)
    T1 = T2 = np.zeros(1)
    B = B + rng.normal(0.0, 60.0, B.shape)  # scattered round the shank and the hindfoot: cables cross the
    P0 = P0 + rng.normal(0.0, 60.0, P0.shape)  # capsules and pass beyond their ends
    got = vectorized.kinematic_checks(w1, w2, q1, q2, P0, B, zp, rs, T1, T2)[5] + rs
    for k in range(60):
        pm = np.array([0.0, 0.0, zp[k]])
        home = min(min(geometry.segment_distance(B[k, i], P0[k, i], np.zeros(3), q1[k]),
                       geometry.segment_distance(B[k, i], P0[k, i], q1[k], pm)) for i in range(4))
        want = min(min(_sampled_distance(B[k, i], P0[k, i], np.zeros(3), q1[k]),
                       _sampled_distance(B[k, i], P0[k, i], q1[k], pm)) for i in range(4))
        assert got[k] == pytest.approx(float(home), rel=1e-12, abs=1e-9), (k, got[k], home)
        assert want - 1.0 <= got[k] <= want + 1e-9, (k, got[k], want)  # within the samples' spacing


def _columns_with_gap(rng, n, gap):
    """n unit-ish columns whose largest angular gap is ``gap`` (rad), at a random turn and random lengths."""
    rest = np.sort(rng.uniform(0.0, 2 * np.pi - gap, n - 2))
    ang = np.r_[0.0, rest, 2 * np.pi - gap] + rng.uniform(0, 2 * np.pi)
    r = rng.uniform(0.5, 80.0, n)
    return np.array([r * np.cos(ang), r * np.sin(ang)])


def test_kernel_force_closure_verdict_is_the_homes_at_its_edges():
    """The compiled force closure (decided by cross and dot products away from the tolerance, by the angles
    near it) gives ``statics.force_closure_planar``'s verdict on random structures and at its edges: largest
    gaps within 1e-12..1e-5 rad of pi - 1e-9 either side, exactly opposite and parallel columns, zero columns and
    columns at the tolerance's length."""
    from designtool.design import compiled
    from designtool.mechanism import statics

    rng = np.random.default_rng(3)
    cases = []
    for n in (3, 4, 5, 6):
        cases += [rng.normal(0, 30, (2, n)) for _ in range(400)]
        for d in (1e-12, 1e-10, 3e-9, 1e-7, 1e-6, 2e-6, 1e-5, 1e-3):
            for sign in (-1, 1):
                cases += [_columns_with_gap(rng, n, np.pi - 1e-9 + sign * d) for _ in range(20)]
        for _ in range(50):
            A = rng.normal(0, 30, (2, n))
            A[:, 1] = -A[:, 0] * rng.uniform(0.1, 3)  # exactly opposite
            cases.append(A.copy())
            A[:, 2 % n] = A[:, 0] * 2.0  # parallel
            cases.append(A.copy())
            B = A.copy()
            B[:, 0] = 0.0  # a zero column
            cases.append(B)
            B = A.copy()
            B[:, 0] = B[:, 0] / np.hypot(*B[:, 0]) * rng.choice([0.5e-9, 1e-9, 1.5e-9, 2e-9, 2.5e-9])
            cases.append(B)
    for A in cases:
        n = A.shape[1]
        want = bool(statics.force_closure_planar(A[None])[0])
        got = compiled._force_closure(np.ascontiguousarray(A[0]), np.ascontiguousarray(A[1]), np.empty(n), np.empty(n))
        assert got == want, A
    # both verdicts occur at the edges (the cases reach the tolerance from either side)
    edge = [bool(statics.force_closure_planar(_columns_with_gap(np.random.default_rng(k), 4, np.pi - 1e-9 + s * 1e-12)[None])[0])
            for k, s in enumerate((-1, 1) * 10)]
    assert any(edge) and not all(edge)


def test_corner_mean_squares_against_the_lps():
    """The motor rule's q^2 (``compiled.corner_mean_squares``): the mean over the box's corners and the poses of
    each corner's LP peak squared, 0 where the corner is not held, on real patients' structures."""
    from designtool.design import compiled
    from designtool.mechanism import envelope

    p, geo, load = _patients(4, 9)
    T1 = np.radians(np.linspace(-30.0, 20.0, 3))
    T2 = np.radians(np.linspace(-20.0, 20.0, 3))
    mass, com, gdir, corners, t_min = load
    m, G = 4, 9
    ref = _reference(*geo, T1, T2, load)  # the structures and gravity moments pose by pose with modern-robotics
    A = np.ascontiguousarray([r["A"] for r in ref])
    bg = np.ascontiguousarray([r["bg"] for r in ref])
    got = np.empty(m)
    compiled.corner_mean_squares(A, bg, np.ascontiguousarray(corners, float), float(t_min), got)
    for k in range(m):
        pk = np.array([[_lp_peak(A[k, gp], bg[k, gp] + corner, t_min) for corner in corners] for gp in range(G)])
        want = np.mean(np.where(np.isfinite(pk), pk, 0.0) ** 2)
        assert got[k] == pytest.approx(want, rel=1e-6), (k, got[k], want)
    assert np.isfinite(envelope.required_peak_tensions(A.reshape(-1, 2, 4), bg.reshape(-1, 2), t_min)).any()
