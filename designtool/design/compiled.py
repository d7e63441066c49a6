"""The compiled body of :func:`designtool.design.vectorized.kinematic_checks` (numba, issue 32): the same
formulas, patient by patient and pose by pose in one pass, instead of some fifty numpy passes over
(point, patient, pose) arrays. Each formula is the scalar form of its home, named at its line:

- the platform's pose ``p -> q1 + R1 (q2 - q1 + R2 (p - q2))`` and the reciprocal products
  ``omega_j . ((p - q_j) x f)`` (``vectorized.kinematic_checks``; R1, R2 come from ``core.screws.rodrigues``);
- force closure of a planar structure: the columns' largest angular gap below pi
  (``mechanism.statics.force_closure_planar``: its verdict, decided by cross and dot products away from the
  tolerance and by its angles near it);
- the segment distance of Ericson 5.1.9 (``core.geometry.segment_distance_from``);
- the therapy box's required peak, the gauge of the load in the zonotope ``A [0, 1]^n`` with the box's
  corners folded into each normal's support, and the largest finite corner peak where some corner is not held
  (``mechanism.envelope.box_peak_tensions``, ``_zonotope``, ``_gauge``), and each corner's peak for the motor
  rule's mean squares (:func:`corner_mean_squares`, ``vectorized.motor_capacity``).

``tests/test_compiled_kernel.py`` holds every output to independent truth pose by pose (modern-robotics'
rotations, scipy's LPs, sampled distances) and the force closure to its home at the tolerance's edges. The
compiled code is cached on disk (``cache=True``: numba's own cache, next to this file or in the user's cache
directory), so a process pays the compilation once per machine; ``numba`` is imported only by the commands
that evaluate populations or search designs (``vectorized`` imports this module when it is first called).
Docs: docs/population.md, "The compiled kernel"."""
from __future__ import annotations

import math

import numba
import numpy as np

from ..mechanism import envelope as _envelope, statics, synthesis

_DET = _envelope.DET_TOL
_FEAS = _envelope.FEAS_TOL
_SING = synthesis.SINGULAR_TOL_MM
_FC_TOL = 1e-9  # statics.force_closure_planar's default tol
_FC_CLEAR = 1e-6  # |sin| of an angle this close to pi or 0 leaves a pair of columns to the angles (_force_closure)
_GRAV = statics.GRAVITY_MM_S2


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _segment_distance_sq(p0x, p0y, p0z, d1x, d1y, d1z, a, q0x, q0y, q0z, d2x, d2y, d2z, e, rx, ry, rz, f):
    """The square of core.geometry.segment_distance_from for one pair of segments ``p0 + s d1``, ``q0 + t d2``
    (the same clamps, in the same order; the least distance is the root of the least square), with the terms of
    the second segment and of ``r = p0 - q0`` given: ``e = d2 . d2``, ``f = d2 . r`` (what a cable shares with
    other poses or cables is computed once)."""
    c = d1x * rx + d1y * ry + d1z * rz
    b = d1x * d2x + d1y * d2y + d1z * d2z
    ae = a * e
    den = ae - b * b
    eps = 1e-12
    seg = a > eps
    a1 = a if seg else 1.0
    s = min(max((b * f - c * e) / den, 0.0), 1.0) if (den > eps * max(ae, eps)) and seg else 0.0
    t = (b * s + f) / e if e > eps else 0.0
    if not e > eps or t < 0:  # q a point, or the closest point before q0: s from q0 (Ericson 5.1.9)
        s = min(max(-c / a1, 0.0), 1.0) if seg else 0.0
    elif t > 1:
        s = min(max((b - c) / a1, 0.0), 1.0) if seg else 0.0
    t = min(max(t, 0.0), 1.0)
    dx = p0x + s * d1x - (q0x + t * d2x)
    dy = p0y + s * d1y - (q0y + t * d2y)
    dz = p0z + s * d1z - (q0z + t * d2z)
    return dx * dx + dy * dy + dz * dz


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _force_closure(a0, a1, ang, nrm):
    """statics.force_closure_planar of one pose: every column nonzero, the largest angular gap < pi - tol
    (``ang``, ``nrm``: scratch of the columns' count; the squares of the norms, hypot only within a factor 2 of tol).

    Decided first without angles: the gap after column i is >= pi - tol iff no column lies in the open arc
    (0, pi - tol) counter-clockwise of it; a column j is in it for sure when ``a_i x a_j > 0`` and either
    ``a_i . a_j > 0`` or ``a_i x a_j > FC_CLEAR |a_i| |a_j|`` (at most pi - 1e-6 away), out of it for sure when
    ``a_i x a_j <= 0`` and not near-opposite. A near-opposite pair (``a_i . a_j <= 0`` and
    ``|a_i x a_j| <= FC_CLEAR |a_i| |a_j|``: within about 1e-6 rad of pi, where the tolerance decides) sends the
    pose to the angles, as the home computes them; the same verdict either way (tests/test_compiled_kernel.py)."""
    n = a0.size
    for i in range(n):
        nrm[i] = a0[i] * a0[i] + a1[i] * a1[i]  # |a_i|^2: hypot (the home's) only near the tolerance
        if not nrm[i] > 4.0 * _FC_TOL * _FC_TOL and not math.hypot(a0[i], a1[i]) > _FC_TOL:
            return False
    for i in range(n):
        ang[i] = 0.0  # 1 where some column lies in the arc after column i (the angles' scratch, reused below)
    near_opposite = False
    for i in range(n):
        for j in range(i + 1, n):
            cr = a0[i] * a1[j] - a1[i] * a0[j]  # a_i x a_j = -(a_j x a_i)
            dt = a0[i] * a0[j] + a1[i] * a1[j]
            far = cr * cr > _FC_CLEAR * _FC_CLEAR * nrm[i] * nrm[j]  # |a_i x a_j| > FC_CLEAR |a_i| |a_j|
            if dt <= 0.0 and not far:
                near_opposite = True
            elif cr > 0.0:
                ang[i] = 1.0
            elif cr < 0.0:
                ang[j] = 1.0
    if not near_opposite:
        for i in range(n):
            if ang[i] == 0.0:
                return False  # a gap of more than pi - tol after column i
        return True
    for i in range(n):
        v = math.atan2(a1[i], a0[i])
        j = i  # insertion sort (the same sorted angles as np.sort)
        while j > 0 and ang[j - 1] > v:
            ang[j] = ang[j - 1]
            j -= 1
        ang[j] = v
    gap = ang[0] + 2 * math.pi - ang[n - 1]
    for i in range(1, n):
        gap = max(gap, ang[i] - ang[i - 1])
    return gap < math.pi - _FC_TOL


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _zonotope(a0, a1, ih_pos, ih_neg, flat_pos, flat_neg, norm, hp, hn):
    """envelope._zonotope of one pose into the given arrays (hp, hn: scratch); returns (sum |a_j|, rank test,
    some flat normal)."""
    n = a0.size
    scale = 0.0
    for i in range(n):
        norm[i] = math.sqrt(a0[i] * a0[i] + a1[i] * a1[i])
        scale += norm[i]
        hp[i] = 0.0
        hn[i] = 0.0
    for i in range(n):
        for j in range(i + 1, n):
            c = a0[i] * a1[j] - a1[i] * a0[j]
            p = max(c, 0.0)
            q = p - c
            hp[i] += p
            hn[i] += q
            hp[j] += q
            hn[j] += p
    flat = False
    for i in range(n):
        size = _DET * norm[i] * scale
        flat_pos[i] = hp[i] <= size
        flat_neg[i] = hn[i] <= size
        ih_pos[i] = 0.0 if flat_pos[i] else 1.0 / hp[i]
        ih_neg[i] = 0.0 if flat_neg[i] else -1.0 / hn[i]
        flat = flat or flat_pos[i] or flat_neg[i]
    g00 = g11 = g01 = 0.0
    for i in range(n):
        g00 += a0[i] * a0[i]
        g11 += a1[i] * a1[i]
        g01 += a0[i] * a1[i]
    tr, det = g00 + g11, g00 * g11 - g01 * g01
    lam_max = 0.5 * tr + math.sqrt(max(0.25 * tr * tr - det, 0.0))
    lam_min = det / (lam_max if lam_max > 0 else 1.0)
    return scale, lam_min > 1e-18 * max(lam_max, 1e-300), flat


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _gauge(a0, a1, x0, x1, rho_tc, rho_st, t_min, ih_pos, ih_neg, flat_pos, flat_neg, norm, scale, rank_ok, flat):
    """The peak ``t_min + s`` of the load ``x = -b - t_min A 1`` over a box of half widths (rho_tc, rho_st)
    (0, 0: one load): envelope.box_peak_tensions / _gauge of one pose; inf where not held or rank < 2."""
    n = a0.size
    s = 0.0
    out = False
    for i in range(n):
        u0, u1 = -a1[i], a0[i]
        e = x0 * u0 + x1 * u1
        rho = rho_tc * abs(u0) + rho_st * abs(u1)
        hi, lo = e + rho, e - rho
        s = max(s, max(hi * ih_pos[i], lo * ih_neg[i]))
        if flat:
            tol = _FEAS * norm[i] * ((abs(x0) + abs(x1)) + abs(t_min) * scale + 1.0 + rho)
            out = out or (flat_pos[i] and hi > tol) or (flat_neg[i] and lo < -tol)
    if out or not rank_ok:
        return np.inf
    return t_min + s


@numba.njit(cache=True, nogil=True, error_model="numpy")
def pose_checks(R1, R2, w1, w2, q1, q2, P0, B, zp, rs, load, mass, com, gdir, tc, st, t_min,
                A, bg, pose_peak, pose_finite, pose_arm, fc_all, fc_share, n_bad, stroke, lmin, clear):
    """The body of vectorized.kinematic_checks: patients (m,), R1 (m, g1, 3, 3), R2 (m, g2, 3, 3), P0 and B
    (m, n, 3); writes per pose A (m, G, 2, n), its largest |entry| (m, G), bg (m, G, 2), the box's peak and largest
    finite corner peak (m, G) where ``load`` (the corners' half widths tc, st N*mm), and per patient the checks' values.
    Returns False at the first moment that is not finite (a cable of no length, a NaN input: the home's
    ``force_closure_planar`` refuses such a structure), True otherwise."""
    m, g1, g2, n = R1.shape[0], R1.shape[1], R2.shape[1], P0.shape[1]
    G = g1 * g2
    pts = np.empty((n + 2, 3))
    v2 = np.empty((g2, n + 2, 3))
    X = np.empty((n + 2, 3))
    L = np.empty((n, G))
    a0 = np.empty(n)
    a1 = np.empty(n)
    ih_pos, ih_neg, norm, hp, hn, ang = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    w2r, q2r, nrm = np.empty(3), np.empty(3), np.empty(n)
    r_hf, f_sh = np.empty((n, 3)), np.empty(n)
    flat_pos, flat_neg = np.empty(n, np.bool_), np.empty(n, np.bool_)
    rtc, rst = abs(tc), abs(st)
    for k in range(m):
        npt = n + 2 if load else n + 1
        F0 = F1 = F2 = 0.0
        for i in range(n):
            for c in range(3):
                pts[i, c] = P0[k, i, c] - q2[k, c]
        pts[n, 0], pts[n, 1], pts[n, 2] = -q2[k, 0], -q2[k, 1], zp[k] - q2[k, 2]
        if load:
            for c in range(3):
                pts[n + 1, c] = com[k, c] - q2[k, c]
            fk = mass[k] * _GRAV / 1000.0  # N per unit direction, as kinematic_checks
            F0, F1, F2 = fk * gdir[k, 0], fk * gdir[k, 1], fk * gdir[k, 2]
        for i2 in range(g2):  # the subtalar turn of every point, q2 - q1 + R2 (p - q2): once per turn
            for p in range(npt):
                for i in range(3):
                    v2[i2, p, i] = (R2[k, i2, i, 0] * pts[p, 0] + R2[k, i2, i, 1] * pts[p, 1]
                                    + R2[k, i2, i, 2] * pts[p, 2]) + (q2[k, i] - q1[k, i])
        e_sh = q1[k, 0] * q1[k, 0] + q1[k, 1] * q1[k, 1] + q1[k, 2] * q1[k, 2]
        for i in range(n):  # r = p0 - q0 of both capsules: the shank's starts at the origin (r is the base anchor)
            for c in range(3):
                r_hf[i, c] = B[k, i, c] - q1[k, c]
            f_sh[i] = q1[k, 0] * B[k, i, 0] + q1[k, 1] * B[k, i, 1] + q1[k, 2] * B[k, i, 2]
        n_fc = 0
        bad = 0
        near = np.inf
        for i1 in range(g1):
            # the moved subtalar axis: R1 w2, through q1 + R1 (q2 - q1)
            for i in range(3):
                w2r[i] = R1[k, i1, i, 0] * w2[k, 0] + R1[k, i1, i, 1] * w2[k, 1] + R1[k, i1, i, 2] * w2[k, 2]
                q2r[i] = (R1[k, i1, i, 0] * (q2[k, 0] - q1[k, 0]) + R1[k, i1, i, 1] * (q2[k, 1] - q1[k, 1])
                          + R1[k, i1, i, 2] * (q2[k, 2] - q1[k, 2])) + q1[k, i]
            for i2 in range(g2):
                gp = i1 * g2 + i2
                for p in range(npt):
                    for i in range(3):
                        X[p, i] = (R1[k, i1, i, 0] * v2[i2, p, 0] + R1[k, i1, i, 1] * v2[i2, p, 1]
                                   + R1[k, i1, i, 2] * v2[i2, p, 2]) + q1[k, i]
                pos1 = neg1 = pos2 = neg2 = False
                arm = 0.0
                hx, hy, hz = X[n, 0] - q1[k, 0], X[n, 1] - q1[k, 1], X[n, 2] - q1[k, 2]
                e_hf = hx * hx + hy * hy + hz * hz
                for i in range(n):
                    fx, fy, fz = B[k, i, 0] - X[i, 0], B[k, i, 1] - X[i, 1], B[k, i, 2] - X[i, 2]
                    li = math.sqrt(fx * fx + fy * fy + fz * fz)
                    L[i, gp] = li
                    fx, fy, fz = fx / li, fy / li, fz / li
                    ax, ay, az = X[i, 0] - q1[k, 0], X[i, 1] - q1[k, 1], X[i, 2] - q1[k, 2]
                    m1 = (w1[k, 0] * (ay * fz - az * fy) + w1[k, 1] * (az * fx - ax * fz)
                          + w1[k, 2] * (ax * fy - ay * fx))
                    ax, ay, az = X[i, 0] - q2r[0], X[i, 1] - q2r[1], X[i, 2] - q2r[2]
                    m2 = w2r[0] * (ay * fz - az * fy) + w2r[1] * (az * fx - ax * fz) + w2r[2] * (ax * fy - ay * fx)
                    a0[i], a1[i] = m1, m2
                    if not (math.isfinite(m1) and math.isfinite(m2)):  # a cable of no length, a NaN input
                        return False
                    A[k, gp, 0, i], A[k, gp, 1, i] = m1, m2
                    arm = max(arm, max(abs(m1), abs(m2)))
                    pos1 = pos1 or m1 >= _SING
                    neg1 = neg1 or m1 <= -_SING
                    pos2 = pos2 or m2 >= _SING
                    neg2 = neg2 or m2 <= -_SING
                    # the cable against the shank capsule (origin - q1) and the hindfoot's (q1 - moved pivot)
                    dx, dy, dz = X[i, 0] - B[k, i, 0], X[i, 1] - B[k, i, 1], X[i, 2] - B[k, i, 2]
                    aa = dx * dx + dy * dy + dz * dz
                    # the shank's terms (the origin to q1) are the patient's, the hindfoot's (q1 to the moved pivot) the pose's
                    near = min(near, _segment_distance_sq(B[k, i, 0], B[k, i, 1], B[k, i, 2], dx, dy, dz, aa,
                                                          0.0, 0.0, 0.0, q1[k, 0], q1[k, 1], q1[k, 2], e_sh,
                                                          B[k, i, 0], B[k, i, 1], B[k, i, 2], f_sh[i]))
                    rx, ry, rz = r_hf[i, 0], r_hf[i, 1], r_hf[i, 2]
                    near = min(near, _segment_distance_sq(B[k, i, 0], B[k, i, 1], B[k, i, 2], dx, dy, dz, aa,
                                                          q1[k, 0], q1[k, 1], q1[k, 2], hx, hy, hz, e_hf,
                                                          rx, ry, rz, hx * rx + hy * ry + hz * rz))
                bad += (not (pos1 and neg1)) + (not (pos2 and neg2))
                pose_arm[k, gp] = arm
                if _force_closure(a0, a1, ang, nrm):
                    n_fc += 1
                if load:
                    # gravity xi_j o (F, c x F) = omega_j . ((c - q_j) x F) of the moved CoM
                    cx, cy, cz = X[n + 1, 0] - q1[k, 0], X[n + 1, 1] - q1[k, 1], X[n + 1, 2] - q1[k, 2]
                    b0 = w1[k, 0] * (cy * F2 - cz * F1) + w1[k, 1] * (cz * F0 - cx * F2) + w1[k, 2] * (cx * F1 - cy * F0)
                    cx, cy, cz = X[n + 1, 0] - q2r[0], X[n + 1, 1] - q2r[1], X[n + 1, 2] - q2r[2]
                    b1 = w2r[0] * (cy * F2 - cz * F1) + w2r[1] * (cz * F0 - cx * F2) + w2r[2] * (cx * F1 - cy * F0)
                    bg[k, gp, 0], bg[k, gp, 1] = b0, b1
                    scale, rank_ok, flat = _zonotope(a0, a1, ih_pos, ih_neg, flat_pos, flat_neg, norm, hp, hn)
                    s0 = s1 = 0.0
                    for i in range(n):
                        s0 += a0[i]
                        s1 += a1[i]
                    x0, x1 = -b0 - t_min * s0, -b1 - t_min * s1
                    pk = _gauge(a0, a1, x0, x1, rtc, rst, t_min, ih_pos, ih_neg, flat_pos, flat_neg, norm, scale,
                                rank_ok, flat)
                    pose_peak[k, gp] = pk
                    fin = pk
                    if not math.isfinite(pk):  # some corner not held: the largest finite corner peak
                        fin = -np.inf
                        for sa in (1.0, -1.0):
                            for sb in (1.0, -1.0):
                                pc = _gauge(a0, a1, -(b0 + sa * tc) - t_min * s0, -(b1 + sb * st) - t_min * s1,
                                            0.0, 0.0, t_min, ih_pos, ih_neg, flat_pos, flat_neg, norm, scale,
                                            rank_ok, flat)
                                if math.isfinite(pc):
                                    fin = max(fin, pc)
                    pose_finite[k, gp] = fin
        fc_all[k] = n_fc == G
        fc_share[k] = n_fc / G
        n_bad[k] = bad
        clear[k] = math.sqrt(near) - rs[k]
        st_k = 0.0
        lo_k = np.inf
        for i in range(n):
            hi_i, lo_i = -np.inf, np.inf
            for gp in range(G):
                hi_i = max(hi_i, L[i, gp])
                lo_i = min(lo_i, L[i, gp])
            st_k = max(st_k, hi_i - lo_i)
            lo_k = min(lo_k, lo_i)
        stroke[k] = st_k
        lmin[k] = lo_k

    return True

@numba.njit(cache=True, nogil=True, error_model="numpy")
def corner_mean_squares(A, bg, corners, t_min, out):
    """``q^2`` of vectorized.motor_capacity per patient (A (m, G, 2, n), bg (m, G, 2), corners (K, 2) N*mm): the
    mean over the corners of the mean over the poses of each corner's required peak squared, 0 where a corner is
    not held (envelope.required_peak_tensions of ``bg + corner``, the corners on one zonotope per pose)."""
    m, G, n, K = A.shape[0], A.shape[1], A.shape[3], corners.shape[0]
    a0, a1 = np.empty(n), np.empty(n)
    ih_pos, ih_neg, norm, hp, hn = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    flat_pos, flat_neg = np.empty(n, np.bool_), np.empty(n, np.bool_)
    acc = np.empty(K)
    for k in range(m):
        acc[:] = 0.0
        for gp in range(G):
            s0 = s1 = 0.0
            for i in range(n):
                a0[i], a1[i] = A[k, gp, 0, i], A[k, gp, 1, i]
                s0 += a0[i]
                s1 += a1[i]
            scale, rank_ok, flat = _zonotope(a0, a1, ih_pos, ih_neg, flat_pos, flat_neg, norm, hp, hn)
            for c in range(K):
                pc = _gauge(a0, a1, -(bg[k, gp, 0] + corners[c, 0]) - t_min * s0,
                            -(bg[k, gp, 1] + corners[c, 1]) - t_min * s1, 0.0, 0.0, t_min, ih_pos, ih_neg,
                            flat_pos, flat_neg, norm, scale, rank_ok, flat)
                if math.isfinite(pc):
                    acc[c] += pc * pc
        q2 = 0.0
        for c in range(K):
            q2 += acc[c] / G / K
        out[k] = q2
