"""Holding a therapy envelope: the smallest peak cable tension at every pose and box corner.

Problem (per pose and external load ``b``; ``A`` the (2, n) structure matrix of the Turmell-Bot,
``A_ji = xi_j o $_i``, equilibrium ``A T = -b``, :mod:`designtool.mechanism.statics`)::

    t*(b) = min t   subject to   A T = -b,   t_min <= T_i <= t   (i = 1..n)

``t*`` is the *required peak tension*: the load is held within ``[t_min, t_max]`` iff
``t*(b) <= t_max`` (infinite when no T >= t_min balances b).

Why the worst case of a box is at a corner: ``t*`` is the value of an LP whose right-hand side
depends linearly on the load, so ``t*`` is a convex function of ``b`` (for loads b1, b2 and
optimal (T1, t1), (T2, t2), the mixture ``s (T1, t1) + (1 - s) (T2, t2)`` is feasible for
``s b1 + (1 - s) b2``, so ``t*(s b1 + (1 - s) b2) <= s t1 + (1 - s) t2``). A convex function on a
box attains its maximum at a vertex, and the set where ``t* <= t_max`` is convex: if the four
corners ``b_g + (+-a, +-b)`` are held, every load in the box is.

Exact vectorized solver (n = 4 cables, m = 2 freedoms): write ``T = T_p + N lam`` with ``T_p`` the
minimum-norm solution and ``N`` (4, 2) an orthonormal null basis of A. The LP in (lam, t) has 3
unknowns; its feasible set is pointed (T >= t_min, T <= t), so an optimum sits at a vertex where
3 of the 8 inequality constraints (``T_i = t_min`` "low" or ``T_i = t`` "high") are active. The
solver enumerates the 28 choices of 3 cables with a low/high state each (at least one high; all
three low leaves t free), solves each 3 x 3 system by Cramer's rule (the cofactor vectors depend on the
pose only), keeps the candidates where ``t >= t_min`` and the fourth cable lies in ``[t_min, t]``,
and takes the smallest t. Every pose and corner is solved at once in numpy; the tests
check it against ``scipy.optimize.linprog`` to 1e-6 N.

Peak only, in closed form (:func:`required_peak_tensions`, m = 2, any n; the population path, where
the verdict needs ``t*`` but not the distribution): the torques reachable with ``T in [t_min, t]^n``
form the zonotope ``Z(t) = c0 + s Z0``, ``c0 = t_min A 1``, ``s = t - t_min``, ``Z0 = A [0, 1]^n``
(a 2-D zonotope with generators the columns ``a_i``). A 2-D zonotope's edges are parallel to its
generators, so ``x in s Z0`` iff ``u . x <= s h(u)`` for the ``2 n`` normals ``u = +-perp(a_i)``, with
the support ``h(u) = sum_j max(0, u . a_j)``. With ``x = -b - c0`` the load is held at ``t`` iff every
inequality holds, so

    t*(b) = t_min + max(0, max_u (u . x) / h(u))        (a normal with h(u) = 0 and u . x > 0: t* = inf),

the gauge of x in Z0: 2 n ratios per pose and load instead of 28 vertex systems (any normal gives a
valid bound ``s >= u . x / h(u)``, so extra or repeated normals change nothing; the edge normals attain
it). The holdability test is ``t* <= t_max`` (:func:`holds`). Degenerate cases: a zero column gives no
normal; parallel columns repeat one; ``h(u) = 0`` is a lost force closure (Z0 in a half-plane through 0,
loads beyond it not held at any t); rank < 2 gives inf as in :func:`min_peak_tensions` (the exact
solver's convention, kept so both verdicts agree). Over a whole therapy box the worst corner of each
normal is explicit (:func:`box_peak_tensions`), so a pose costs 2 n ratios for all four corners.

The distribution, from the same face (:func:`hold_envelope`, ``designtool design``): the load lies on the
face of ``s Z0`` whose normal ``w = +-u_i`` bounds the gauge; a point of that face has every cable j != i at
its extreme for ``w`` (``T_j = t*`` where ``w . a_j > 0``, ``t_min`` where ``< 0``) and cable i free, fixed by
``A T = -b``. So the min-peak distribution is unique unless a cable is parallel to a_i, and then the
least-squares tie-break (:func:`least_squares_min_peak`) picks one of the family; the vertex solver
(:func:`min_peak_tensions`) remains for the neutral pretension and as the last resort. The tests check the
peaks against ``linprog`` and the distributions against scipy's bounded least squares.
"""
from __future__ import annotations

import dataclasses
import itertools

import numpy as np

_CANDIDATES = [(S, st) for S in itertools.combinations(range(4), 3)
               for st in itertools.product((0, 1), repeat=3) if any(st)]
_ROWS = np.array([S for S, _ in _CANDIDATES])  # (28, 3) cable indices
_HIGH = np.array([st for _, st in _CANDIDATES], float)  # (28, 3) 1 = T_i = t, 0 = T_i = t_min
_OTHER = np.array([next(i for i in range(4) if i not in S) for S, _ in _CANDIDATES])  # (28,) the free cable
DET_TOL = 1e-12
_PAIRS = np.array(list(itertools.combinations(range(8), 2)))  # (28, 2) the edge lines meeting at a vertex
FEAS_TOL = 1e-9


# the candidate tables in the layout of the solver (candidate-major, poses innermost): slot i of candidate c
# reads cable _ROWS[c, i]; its right-hand side is row _RHS[c, i] of (-T_p, t_min - T_p) stacked (8, ...)
_RHS = _ROWS + 4 * (1 - _HIGH.astype(int))  # (28, 3)
_NEG_HIGH = [(-_HIGH[:, i])[:, None] for i in range(3)]  # c2 of the Cramer systems, (28, 1) each
_VERTS = np.array([k for k, (i, j) in enumerate(_PAIRS) if j != i + 4])  # 24 vertex pairs; (i, i + 4) are
# parallel lines (G_{i+4} = -G_i: det = -(ab) + ab = 0 exactly, never a vertex) and are skipped


def _particular(A, bb):
    """The shared factorization of the structure (P, 2, n) and loads bb (P, K, 2): the rank test (P,), the
    orthonormal null basis N (P, n, 2) (SVD) and the minimum-norm solutions T_p (P, K, n) of ``A T = -b``."""
    _, s, Vt = np.linalg.svd(A)
    rank_ok = s[:, 1] > 1e-9 * np.maximum(s[:, 0], 1e-300)
    N = np.swapaxes(Vt[:, 2:, :], -1, -2)  # (P, 4, 2) orthonormal null basis
    AAt = np.where(rank_ok[:, None, None], A @ np.swapaxes(A, -1, -2), np.eye(2))
    y = np.linalg.solve(AAt[:, None], bb[..., None])[..., 0]  # (P, K, 2)
    Tp = -(y[..., 0, None] * A[:, None, 0, :] + y[..., 1, None] * A[:, None, 1, :])  # (P, K, 4) minimum-norm solutions
    return rank_ok, N, Tp


def _check_structure(A, b):
    A = np.asarray(A, float)
    b = np.asarray(b, float)
    if A.ndim != 3 or A.shape[1:] != (2, 4) or b.shape[0] != A.shape[0] or b.shape[-1] != 2 or b.ndim not in (2, 3):
        raise ValueError(f"structure: need A (P, 2, 4) and b (P, 2) or (P, K, 2), got {A.shape} and {b.shape}")
    return A, b


def min_peak_tensions(A, b, t_min):
    """Exact ``min max_i T_i`` s.t. ``A T = -b``, ``T >= t_min`` for A (P, 2, 4) and b (P, 2), or
    several loads per pose b (P, K, 2) (one factorization of A per pose).

    Returns ``(peak, T)`` shaped (P,) and (P, 4) (or (P, K), (P, K, 4)); ``peak = inf`` and
    ``T = nan`` where no T >= t_min exists or A has rank < 2. See the module doc for the method.
    """
    A, b = _check_structure(A, b)
    single = b.ndim == 2
    bb = b[:, None, :] if single else b  # (P, K, 2)
    rank_ok, N, Tp = _particular(A, bb)
    peak, best, _ = _vertex_solve(rank_ok, N, Tp, t_min)
    return (peak[:, 0], best[:, 0]) if single else (peak, best)


def _vertex_solve(rank_ok, N, Tp, t_min):
    """The vertex enumeration of the module doc on a factorization (:func:`_particular`): peak (P, K), the
    distribution (P, K, 4) and ``T_p`` cable-major (4, K, P). Arrays are candidate-major with the poses
    innermost, so that every product is one contiguous pass (the arithmetic, term by term, is that of the
    candidate systems written out: M (lam0, lam1, t) = r with M's columns c0, c1 (null basis rows of the
    3 cables) and c2 = -high; Cramer: lam0 = r . (c1 x c2) / D, lam1 = r . (c2 x c0) / D, t = r . (c0 x c1) / D)."""
    n0, n1 = np.ascontiguousarray(N[:, :, 0].T), np.ascontiguousarray(N[:, :, 1].T)  # (4, P)
    c0 = [n0[_ROWS[:, i]] for i in range(3)]  # (28, P) each
    c1 = [n1[_ROWS[:, i]] for i in range(3)]
    c2 = _NEG_HIGH
    u0 = (c1[1] * c2[2] - c1[2] * c2[1], c1[2] * c2[0] - c1[0] * c2[2], c1[0] * c2[1] - c1[1] * c2[0])  # c1 x c2
    u1 = (c2[1] * c0[2] - c2[2] * c0[1], c2[2] * c0[0] - c2[0] * c0[2], c2[0] * c0[1] - c2[1] * c0[0])  # c2 x c0
    u2 = (c0[1] * c1[2] - c0[2] * c1[1], c0[2] * c1[0] - c0[0] * c1[2], c0[0] * c1[1] - c0[1] * c1[0])  # c0 x c1
    D = c0[0] * u0[0] + c0[1] * u0[1] + c0[2] * u0[2]
    ok = (np.abs(D) > DET_TOL) & rank_ok
    Ds = np.where(ok, D, 1.0)
    TpT = np.ascontiguousarray(Tp.transpose(2, 1, 0))  # (4, K, P)
    w = [[(u[i] / Ds) for i in range(3)] for u in (u0, u1, u2)]  # (28, P) each: (c1 x c2) / D, ...
    No0, No1 = n0[_OTHER], n1[_OTHER]
    peak = np.empty(TpT.shape[1:])
    lam0, lam1 = np.empty_like(peak), np.empty_like(peak)
    cols = np.arange(peak.shape[1])
    for kk in range(TpT.shape[1]):  # a corner at a time: the working set stays in cache
        tp = TpT[:, kk]  # (4, P)
        R8 = np.concatenate([-tp, t_min - tp])  # (8, P): the right-hand side of a cable at t (high) or t_min (low)
        r = [R8[_RHS[:, i]] for i in range(3)]  # (28, P) each
        l0, l1, t = ((r[0] * wu[0] + r[1] * wu[1]) + r[2] * wu[2] for wu in w)
        # the three chosen cables sit at t_min or t by construction; check t >= t_min and the fourth cable
        To = (tp[_OTHER] + No0 * l0) + No1 * l1
        tol = FEAS_TOL * (np.abs(tp).max(0) + abs(t_min) + 1.0)  # (P,)
        lo = t_min - tol
        feas = (t >= lo) & (To >= lo) & (To <= t + tol)
        feas &= ok
        tt = np.where(feas, t, np.inf)
        k = np.argmin(tt, 0)
        peak[kk], lam0[kk], lam1[kk] = tt[k, cols], l0[k, cols], l1[k, cols]
    lam0, lam1 = lam0.T, lam1.T  # (P, K)
    best = Tp + (lam0[..., None] * N[:, None, :, 0] + lam1[..., None] * N[:, None, :, 1])
    peak = peak.T
    best = np.where(np.isfinite(peak)[..., None], best, np.nan)
    return peak, best, TpT


def _zonotope(A):
    """Per pose of A (P, 2, n), cable-major (n, P): the normals ``u_i = perp(a_i)`` (unnormalized: the
    ratios are scale-free), ``1 / h(+u_i)`` and ``-1 / h(-u_i)`` (0 where the support is flat), the flat
    masks, ``|a_i|``, ``sum_j |a_j|`` (P,) and the rank test of :func:`min_peak_tensions` (P,)."""
    a0, a1 = np.ascontiguousarray(A[:, 0, :].T), np.ascontiguousarray(A[:, 1, :].T)  # (n, P)
    n = a0.shape[0]
    norm = np.sqrt(a0 * a0 + a1 * a1)
    scale = norm.sum(0)  # (P,)
    h_pos, h_neg = np.zeros_like(a0), np.zeros_like(a0)  # supports of +u_i and -u_i
    for i, j in itertools.combinations(range(n), 2):  # u_i . a_j = a_i x a_j = -(u_j . a_i)
        c = a0[i] * a1[j] - a1[i] * a0[j]
        p = np.maximum(c, 0.0)
        q = p - c  # max(-c, 0)
        h_pos[i] += p
        h_neg[i] += q
        h_pos[j] += q
        h_neg[j] += p
    size = DET_TOL * norm * scale  # (n, P)
    flat_pos, flat_neg = h_pos <= size, h_neg <= size  # also a zero column (u_i = 0)
    ih_pos = np.where(flat_pos, 0.0, 1.0 / np.where(flat_pos, 1.0, h_pos))
    ih_neg = np.where(flat_neg, 0.0, -1.0 / np.where(flat_neg, 1.0, h_neg))
    g00, g11, g01 = (a0 * a0).sum(0), (a1 * a1).sum(0), (a0 * a1).sum(0)
    tr, det = g00 + g11, g00 * g11 - g01 * g01
    lam_max = 0.5 * tr + np.sqrt(np.maximum(0.25 * tr * tr - det, 0.0))  # squared singular values
    lam_min = det / np.where(lam_max > 0, lam_max, 1.0)
    rank_ok = lam_min > 1e-18 * np.maximum(lam_max, 1e-300)  # s_2 > 1e-9 s_1, as the exact solver
    return -a1, a0, ih_pos, ih_neg, flat_pos, flat_neg, norm, scale, rank_ok


def required_peak_tensions(A, b, t_min):
    """``t*(b)`` of :func:`min_peak_tensions` (the peak, not the distribution) in closed form: the gauge
    of ``-b - t_min A 1`` in the zonotope ``A [0, 1]^n`` (module doc). A (P, 2, n), b (P, 2) or (P, K, 2);
    returns (P,) or (P, K), ``inf`` where no T >= t_min holds the load or A has rank < 2."""
    A = np.asarray(A, float)
    b = np.asarray(b, float)
    single = b.ndim == 2
    if A.ndim != 3 or A.shape[1] != 2 or b.shape[0] != A.shape[0] or b.shape[-1] != 2 or b.ndim not in (2, 3):
        raise ValueError(f"structure: need A (P, 2, n) and b (P, 2) or (P, K, 2), got {A.shape} and {b.shape}")
    peak = _gauge(A, b[:, None, :] if single else b, t_min)[0]
    return peak[:, 0] if single else peak


def _gauge(A, bb, t_min):
    """:func:`required_peak_tensions` of A (P, 2, n) and bb (P, K, 2): the peak (P, K) and what
    :func:`_face_distribution` reads: x (P, K, 2), the ratios of the normals +u_i and -u_i (2 n, P, K),
    the poses with a flat normal (P,)."""
    u0, u1, ih_pos, ih_neg, flat_pos, flat_neg, norm, scale, rank_ok = _zonotope(A)
    x = -bb - (t_min * A.sum(-1))[:, None, :]  # (P, K, 2) = -b - c0
    e = x[None, ..., 0] * u0[..., None]
    e += x[None, ..., 1] * u1[..., None]  # (n, P, K) u_i . x
    ratios = np.concatenate([e * ih_pos[..., None], e * ih_neg[..., None]])  # (2 n, P, K): +u_i, then -u_i
    s = np.maximum(ratios.max(0), 0.0)  # (P, K)
    flat = (flat_pos | flat_neg).any(0)
    bad = np.flatnonzero(flat)
    if bad.size:  # a flat normal bounds nothing as s grows: held at every s (u . x <= 0) or at none
        tol = FEAS_TOL * norm[:, bad, None] * (np.abs(x[bad]).sum(-1) + abs(t_min) * scale[bad, None] + 1.0)
        eb = e[:, bad]
        out = (flat_pos[:, bad, None] & (eb > tol)) | (flat_neg[:, bad, None] & (eb < -tol))
        s[bad] = np.where(out.any(0), np.inf, s[bad])
    peak = np.where(rank_ok[:, None], t_min + s, np.inf)
    return peak, x, ratios, flat


@np.errstate(invalid="ignore")  # inf - inf at loads not held (masked at the end)
def _face_distribution(A, x, ratios, flat, peak, t_min):
    """The min-peak distribution (P, K, n) where it is unique, read off the zonotope's face that bounds the
    gauge (module doc): the load ``x = A (T - t_min)`` lies on the face of ``s Z0`` with the largest ratio's
    normal ``w = +-u_i``, whose points are ``s sum_j [w . a_j > 0] a_j + y_i a_i`` (``y_i`` in [0, s]); so
    every cable but i sits at ``t*`` (``w . a_j > 0``) or ``t_min`` (``< 0``) and ``y_i = (x - s sum_j ...) . a_i
    / |a_i|^2``. The distribution is the only one with that peak (hence the least-squares one) unless a cable
    is parallel to a_i (``w . a_j = 0``: a family of them). Returns (T, where it holds): not where some
    ``|a_i x a_j| <= 1e-9 |a_i| |a_j|`` (j != i), a normal is flat, the peak is not finite or a_i = 0."""
    n = A.shape[2]
    a0, a1 = A[:, 0, :].T[:, :, None], A[:, 1, :].T[:, :, None]  # (n, P, 1)
    k = ratios.argmax(0)  # (P, K)
    i, sig = k % n, np.where(k < n, 1.0, -1.0)
    ai0 = np.take_along_axis(np.broadcast_to(a0, (n,) + k.shape), i[None], 0)[0]  # (P, K)
    ai1 = np.take_along_axis(np.broadcast_to(a1, (n,) + k.shape), i[None], 0)[0]
    cross = ai0[None] * a1 - ai1[None] * a0  # (n, P, K) a_i x a_j = u_i . a_j
    s = peak - t_min
    y = np.where(sig[None] * cross > 0, s[None], 0.0)  # (n, P, K) T_j - t_min of the pinned cables
    mine = np.arange(n)[:, None, None] == i[None]
    y = np.where(mine, 0.0, y)
    r0 = x[..., 0] - (y * a0).sum(0)
    r1 = x[..., 1] - (y * a1).sum(0)
    ai2 = ai0 * ai0 + ai1 * ai1
    yi = (r0 * ai0 + r1 * ai1) / np.where(ai2 > 0, ai2, 1.0)
    y = np.where(mine, yi[None], y)
    size = np.sqrt(ai2)[None] * np.sqrt(a0 * a0 + a1 * a1)
    parallel = ((np.abs(cross) <= 1e-9 * size) & ~mine).any(0)
    ok = np.isfinite(peak) & ~parallel & ~flat[:, None] & (ai2 > 0)
    T = np.moveaxis(t_min + y, 0, -1)  # (P, K, n)
    return np.where(ok[..., None], T, np.nan), ok


def box_peak_tensions(A, b_gravity, tc_nmm, st_nmm, t_min):
    """Required peak over the whole therapy box at every pose (the largest ``t*`` of its four
    :func:`corners`) and the largest *finite* corner peak (``-inf`` where none), without solving the
    corners one by one: over the corners ``b = b_g + (+-a, +-c)`` the largest ``u . x`` is
    ``u . x_g + a |u_0| + c |u_1|`` (``x_g = -b_g - c0``), so each normal's worst ratio is one expression.
    Poses where some corner is not held (peak inf) are re-solved per corner for the finite largest."""
    A = np.asarray(A, float)
    bg = np.asarray(b_gravity, float)
    if A.ndim != 3 or A.shape[1] != 2 or bg.shape != (A.shape[0], 2):
        raise ValueError(f"structure: need A (P, 2, n) and b_gravity (P, 2), got {A.shape} and {bg.shape}")
    u0, u1, ih_pos, ih_neg, flat_pos, flat_neg, norm, scale, rank_ok = _zonotope(A)
    x = -bg - t_min * A.sum(-1)  # (P, 2)
    e = x[:, 0] * u0 + x[:, 1] * u1  # (n, P)
    rho = abs(float(tc_nmm)) * np.abs(u0) + abs(float(st_nmm)) * np.abs(u1)
    hi, lo = e + rho, e - rho  # largest and smallest u . x over the corners
    s = np.maximum(np.maximum(hi * ih_pos, lo * ih_neg).max(0), 0.0)
    bad = np.flatnonzero((flat_pos | flat_neg).any(0))
    if bad.size:
        tol = FEAS_TOL * norm[:, bad] * (np.abs(x[bad]).sum(-1) + abs(t_min) * scale[bad] + 1.0 + rho[:, bad])
        out = (flat_pos[:, bad] & (hi[:, bad] > tol)) | (flat_neg[:, bad] & (lo[:, bad] < -tol))
        s[bad] = np.where(out.any(0), np.inf, s[bad])
    peak = np.where(rank_ok, t_min + s, np.inf)
    finite = peak.copy()
    some = np.flatnonzero(~np.isfinite(peak))
    if some.size:
        pc = required_peak_tensions(A[some], bg[some, None, :] + corners(tc_nmm, st_nmm)[None], t_min)
        finite[some] = np.where(np.isfinite(pc), pc, -np.inf).max(-1)
    return peak, finite


def holds(A, b, t_min, t_max):
    """Holdability test: the load is held with ``t_min <= T_i <= t_max`` (``t* <= t_max``, closed form)."""
    return required_peak_tensions(A, b, t_min) <= t_max


def corners(tc_nmm, st_nmm):
    """The four corners (4, 2) of the box ``|tau_TC| <= a, |tau_ST| <= b`` (N*mm), in the order
    (+a, +b), (+a, -b), (-a, +b), (-a, -b)."""
    a, c = float(tc_nmm), float(st_nmm)
    return np.array([[a, c], [a, -c], [-a, c], [-a, -c]])


@dataclasses.dataclass(frozen=True)
class EnvelopeResult:
    """Per pose (P) and corner (4): required peak tension and the tension distribution."""

    peak_n: np.ndarray  # (P, 4) required peak tension, inf where no T >= t_min holds the load
    tensions_n: np.ndarray  # (P, 4, n) the min-peak distribution, nan where none
    corners_nmm: np.ndarray  # (4, 2) therapy moments about TC, ST
    t_min_n: float
    t_max_n: float

    @property
    def held(self):
        """(P, 4) the load is held within [t_min, t_max]."""
        return self.peak_n <= self.t_max_n * (1 + 1e-12)

    @property
    def pose_held(self):
        """(P,) every corner held at the pose (so, by convexity, the whole box)."""
        return np.all(self.held, -1)

    @property
    def held_share(self):
        return float(np.mean(self.pose_held))

    @property
    def required_peak_n(self):
        return float(np.max(self.peak_n))

    def worst(self):
        """(pose index, corner index, cable index) of the required peak (cable None if not held by any T)."""
        p, c = np.unravel_index(int(np.argmax(self.peak_n)), self.peak_n.shape)
        T = self.tensions_n[p, c]
        cable = int(np.nanargmax(T)) if np.all(np.isfinite(T)) else None
        return int(p), int(c), cable


def hold_envelope(A, b_gravity, tc_nmm, st_nmm, t_min, t_max):
    """Required peak tension at every pose (A (P, 2, 4), gravity load b (P, 2)) and every corner of
    the therapy box; loads ``b = b_gravity + corner``. The peak is the closed form
    (:func:`required_peak_tensions`, the zonotope gauge: 2 n ratios per load); the distribution is the
    min-peak one read off the gauge's face (:func:`_face_distribution`: unique there, so it is the
    least-squares one), and at the poses where cables are parallel (a family) the least-squares tie-break
    (:func:`least_squares_min_peak`), or the vertex solver's (:func:`min_peak_tensions`) where rounding
    leaves its polygon empty; so per-cable figures (RMS) are defined."""
    bg = np.asarray(b_gravity, float)
    C = corners(tc_nmm, st_nmm)
    A, b = _check_structure(A, bg[:, None, :] + C[None])
    peak, x, ratios, flat = _gauge(A, b, t_min)
    T, unique = _face_distribution(A, x, ratios, flat, peak, t_min)
    rest = np.flatnonzero((np.isfinite(peak) & ~unique).any(1))  # parallel cables or a flat normal: a family
    if rest.size:
        T[rest] = _least_squares_or_vertex(A[rest], b[rest], t_min, peak[rest], np.where(unique[rest][..., None], T[rest], np.nan))
    return EnvelopeResult(peak, T, C, float(t_min), float(t_max))


def _least_squares_or_vertex(A, b, t_min, peak, T):
    """Where ``T`` (P, K, n) is NaN at a held load, the least-squares min-peak distribution; where rounding leaves
    its polygon empty, the vertex solver's."""
    rank_ok, N, Tp = _particular(A, b)
    T, found = _least_squares(rank_ok, N, Tp, np.ascontiguousarray(Tp.transpose(2, 1, 0)), t_min, peak, T)
    found |= ~np.isnan(T).any(-1)
    miss = np.flatnonzero((np.isfinite(peak) & ~found).any(1))
    if miss.size:
        _, Tv, _ = _vertex_solve(rank_ok[miss], N[miss], Tp[miss], t_min)
        T[miss] = np.where(found[miss][..., None], T[miss], Tv)
    return T


def least_squares_min_peak(A, b, t_min, peak, T_fallback):
    """Tie-break among the min-peak distributions: the one of least ``sum T_i^2`` with ``A T = -b`` and
    ``t_min <= T_i <= t*`` (unique: a strictly convex objective on a convex set). With ``T = T_p + N lam``
    (``T_p`` the minimum-norm solution, orthogonal to the null basis N) ``|T|^2 = |T_p|^2 + |lam|^2``, so it
    is the point of the polygon ``t_min <= T_p + N lam <= t*`` nearest the origin: the origin itself, the
    foot of the perpendicular on one of the 8 edge lines, or a vertex (two lines), whichever is feasible
    and nearest. A (P, 2, 4), b (P, K, 2), peak (P, K); where none is found within rounding (or the load
    is not held) ``T_fallback`` (the vertex solver's) is kept."""
    A, b = _check_structure(A, b)
    rank_ok, N, Tp = _particular(A, b)
    return _least_squares(rank_ok, N, Tp, np.ascontiguousarray(Tp.transpose(2, 1, 0)), t_min, peak, T_fallback)[0]


def _least_squares(rank_ok, N, Tp, TpT, t_min, peak, T_fallback):
    """:func:`least_squares_min_peak` on a factorization (``TpT`` = T_p cable-major (4, K, P)). Candidates
    (origin, 8 feet, the 24 vertices of non-parallel line pairs) are candidate-major with the poses
    innermost; the lines ``G lam <= h`` (within ``tol``) are tested in place, line by line, over all candidates.
    Returns the distribution (P, K, n) and where it was found (P, K) (elsewhere ``T_fallback``)."""
    n0, n1 = np.ascontiguousarray(N[:, :, 0].T), np.ascontiguousarray(N[:, :, 1].T)  # (4, P)
    pk = np.where(np.isfinite(peak), peak, 0.0).T  # (K, P)
    G0, G1 = np.concatenate([n0, -n0]), np.concatenate([n1, -n1])  # (8, P): G lam <= h
    h = np.concatenate([pk - TpT, TpT - t_min])  # (8, K, P)
    C, (K, P) = 1 + 8 + len(_VERTS), pk.shape
    L0, L1 = np.empty((C, K, P)), np.empty((C, K, P))  # origin, feet, vertices
    L0[0] = L1[0] = 0.0
    g2 = G0 * G0 + G1 * G1
    g2 = np.where(g2 > 1e-300, g2, 1.0)
    q = h / g2[:, None]
    np.multiply(q, G0[:, None], out=L0[1:9])  # the feet of the perpendiculars
    np.multiply(q, G1[:, None], out=L1[1:9])
    j, k = _PAIRS[_VERTS, 0], _PAIRS[_VERTS, 1]
    Gj0, Gj1, Gk0, Gk1 = G0[j], G1[j], G0[k], G1[k]  # (24, P): the vertices' two lines
    det = Gj0 * Gk1 - Gj1 * Gk0
    ok = np.abs(det) > 1e-12
    d = np.where(ok, det, 1.0)[:, None]
    hj, hk = h[j], h[k]  # (24, K, P)
    np.divide(Gk1[:, None] * hj - Gj1[:, None] * hk, d, out=L0[9:])
    np.divide((-Gk0)[:, None] * hj + Gj0[:, None] * hk, d, out=L1[9:])
    if not ok.all():
        np.copyto(L0[9:], np.nan, where=~ok[:, None])
        np.copyto(L1[9:], np.nan, where=~ok[:, None])
    tol = 1e-9 * (np.abs(TpT).max(0) + abs(t_min) + np.abs(pk) + 1.0)  # (K, P)
    feas = np.isfinite(L0)
    feas &= np.isfinite(L1)
    g, w = np.empty_like(L0), np.empty_like(L0)
    ok = np.empty(L0.shape, bool)
    mtol = -tol
    for c in range(4):  # lines c (T_c <= t*) and c + 4 (T_c >= t_min): G_{c+4} = -G_c
        np.multiply(L0, n0[c], out=g)
        np.multiply(L1, n1[c], out=w)
        g += w  # G_c . lam
        np.subtract(g, h[c], out=w)
        feas &= np.less_equal(w, tol, out=ok)
        # line c + 4: (-G_c) . lam - h = -(G_c . lam + h) exactly (negation is exact; only the sign of a zero
        # result may differ, and both zeros pass the test against tol > 0)
        np.add(g, h[c + 4], out=w)
        feas &= np.greater_equal(w, mtol, out=ok)
    norm = np.where(feas, L0 * L0 + L1 * L1, np.inf).reshape(C, -1)
    m = np.argmin(norm, 0)
    cols = np.arange(K * P)
    lam0, lam1 = L0.reshape(C, -1)[m, cols].reshape(K, P).T, L1.reshape(C, -1)[m, cols].reshape(K, P).T  # (P, K)
    T = Tp + (lam0[..., None] * N[:, None, :, 0] + lam1[..., None] * N[:, None, :, 1])
    use = np.isfinite(peak) & rank_ok[:, None] & np.isfinite(norm[m, cols].reshape(K, P).T)
    return np.where(use[..., None], T, T_fallback), use
