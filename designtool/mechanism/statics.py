"""Cable statics and force closure for cables in parallel with a rigid joint (one core for both papers).

Model (CABLEankle paper eqs. 5-11, written with screws): cable i pulls the moving body with tension
``T_i >= 0`` along the unit wrench ``$_i = (f_i, p_i x f_i)``, ``f_i`` from the platform point toward
the base point. The joint leaves the free twists ``xi_j`` (spherical: three rotations about the
centre; Turmell-Bot: the TC and ST twists at the pose). Reactions do no work on free twists, so
equilibrium with an external wrench ``W`` (force, moment about the origin) is

    A T = -b,   A_ji = xi_j o $_i,   b_j = xi_j o W

(for the spherical joint A is the CABLEankle paper's ``A^T``: moments about the centre). The joint
reaction is whatever is left: ``W_joint = -(sum_i T_i $_i + W)``.

Tension distribution (``solve_tensions``): an exact closed form for n = m + 1 cables
(one-parameter family ``T = T_p + lambda N`` with ``T_p`` the minimum-norm solution and ``N`` the
null vector), and a general solver for any count (HiGHS LP for the minimum-maximum objective, SLSQP
for the minimum norm), both followed by a projection that puts the equilibrium residual at machine
precision. Infeasible poses return ``feasible = False`` and no tensions.

Force closure (eq. 11): cables must balance every moment along the free twists. Three equivalent
conditions (the paper's list) and fast exact tests:
``force_closure_exact`` (m + 1 cables: the null vector has all components of one sign, vectorized
via cofactors), ``force_closure_planar`` (m = 2, any count: largest angular gap below pi),
``force_closure_lp`` (any count: rank m and some ``T >= 1`` with ``A T = 0``),
``force_closure_hull`` (origin strictly inside the convex hull of the columns) and
``force_closure_no_separator`` (no ``v != 0`` with ``v . a_i >= 0`` for all i).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..core import inputs, screws

GRAVITY_MM_S2 = 9810.0
DEFAULT_T_MIN_N = 1.0  # keep every cable taut
DEFAULT_T_MAX_N = 150.0  # documented default actuator limit
OBJECTIVES = ("min-norm", "min-max")


# -- mechanism ---------------------------------------------------------------------------------
def cable_wrenches(base_points, platform_points):
    """Unit wrenches (..., n, 6) ``(f, p x f)`` with ``f = (b - p)/|b - p|``; zero length is an error."""
    b = inputs.array("base_points", base_points, (3,))
    p = inputs.array("platform_points", platform_points, (3,))
    if b.shape != p.shape:
        raise ValueError(f"platform_points: shape {p.shape} differs from base_points {b.shape}")
    d = b - p
    L = screws.norm3(d)[..., None]
    if np.any(L < 1e-9):
        idx = np.argwhere(L[..., 0] < 1e-9)[0]
        raise ValueError(f"cables: cable {int(idx[-1]) + 1} has coincident anchors (zero-length cable)")
    f = d / L
    return np.concatenate([f, screws.cross3(p, f)], -1)


def structure_matrix(wrenches, twists):
    """(..., m, n) matrix of reciprocal products ``xi_j o $_i``."""
    W = inputs.array("wrenches", wrenches, (None, 6))
    X = inputs.array("twists", twists, (None, 6))
    return screws.reciprocal_product(X[..., :, None, :], W[..., None, :, :])


def spherical_twists(centre=(0.0, 0.0, 0.0)):
    """The three free twists of a spherical joint at ``centre``: rotations about x, y, z."""
    c = np.asarray(centre, float)
    return np.stack([screws.revolute_twist(e, c) for e in np.eye(3)])


def gravity_wrench(mass_kg, com, gravity_dir=(0.0, 0.0, -1.0)):
    """Weight wrench ``(F, c x F)`` (N, N*mm) of a body of ``mass_kg`` at ``com`` (mm)."""
    m = inputs.in_range("mass_kg", mass_kg, 0, 50, unit="kg")
    g = inputs.unit_vector("gravity_dir", gravity_dir)
    c = inputs.array("com", com, (3,))
    F = m * GRAVITY_MM_S2 / 1000.0 * g
    F = np.broadcast_to(F, c.shape)
    return np.concatenate([F, screws.cross3(c, F)], -1)


# -- tension distribution ----------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class TensionResult:
    feasible: np.ndarray  # (N,) bool
    tensions: np.ndarray  # (N, n), NaN where infeasible
    residual: np.ndarray  # (N,) relative equilibrium residual |A T + b| / (|A||T| + |b|)
    joint_wrench: np.ndarray | None = None  # (N, 6) reaction on the moving body
    reason: tuple = ()


def _check_bounds(t_min, t_max):
    t_min = inputs.in_range("t_min_n", t_min, 0, 1e6, unit="N")
    t_max = inputs.in_range("t_max_n", t_max, 0, 1e6, unit="N")
    if t_min > t_max:
        raise ValueError(f"t_min_n: {t_min:g} N exceeds t_max_n {t_max:g} N (need 0 <= T_min <= T_max)")
    return t_min, t_max


def full_rank(A):
    """True when the (m, n) structure matrix has rank m (relative tolerance 1e-9): the one rank test."""
    A = np.asarray(A, float)
    return np.linalg.matrix_rank(A, tol=1e-9 * max(1.0, float(np.abs(A).max(initial=0.0)))) == A.shape[-2]


def _det3(M):
    return (M[..., 0, 0] * (M[..., 1, 1] * M[..., 2, 2] - M[..., 1, 2] * M[..., 2, 1])
            - M[..., 0, 1] * (M[..., 1, 0] * M[..., 2, 2] - M[..., 1, 2] * M[..., 2, 0])
            + M[..., 0, 2] * (M[..., 1, 0] * M[..., 2, 1] - M[..., 1, 1] * M[..., 2, 0]))


def null_vector(A):
    """Null vector (..., m + 1) of A (..., m, m + 1) by signed cofactors (generalized cross product).

    ``N_i = (-1)^i det(A without column i)``; zero when A is rank deficient.
    """
    A = np.asarray(A, float)
    m, n = A.shape[-2:]
    if n != m + 1:
        raise ValueError(f"null_vector: needs m x (m + 1), got {m} x {n}")
    cols = [np.delete(A, i, axis=-1) for i in range(n)]
    if m == 1:
        dets = [c[..., 0, 0] for c in cols]
    elif m == 2:
        dets = [c[..., 0, 0] * c[..., 1, 1] - c[..., 0, 1] * c[..., 1, 0] for c in cols]
    elif m == 3:
        dets = [_det3(c) for c in cols]
    else:
        dets = [np.linalg.det(c) for c in cols]
    return np.stack([(-1) ** i * d for i, d in enumerate(dets)], -1)


def _residual(A, T, b):
    r = np.einsum("...ij,...j->...i", A, T) + b
    scale = np.linalg.norm(A, axis=(-2, -1)) * np.linalg.norm(T, axis=-1) + np.linalg.norm(b, axis=-1) + 1e-300
    return np.linalg.norm(r, axis=-1) / scale


def _project(A, T, b):
    """Move T onto ``A T = -b`` (minimum change): removes solver round-off."""
    r = np.einsum("...ij,...j->...i", A, T) + b
    AAt = A @ np.swapaxes(A, -1, -2)
    y = np.linalg.solve(AAt, r[..., None])[..., 0]
    return T - np.einsum("...ji,...j->...i", A, y)


def _prepare(A, b, t_min, t_max, objective):
    """Checked bounds and objective; A as (P, m, n), b as (P, m)."""
    t_min, t_max = _check_bounds(t_min, t_max)
    inputs.one_of("objective", objective, OBJECTIVES)
    A = np.asarray(A, float)
    b = np.asarray(b, float)
    if A.ndim == 2:
        A, b = A[None], b[None]
    return A, b, t_min, t_max


def tensions_closed_form(A, b, t_min=DEFAULT_T_MIN_N, t_max=DEFAULT_T_MAX_N, objective="min-norm"):
    """Exact tension distribution for n = m + 1 cables, vectorized over poses.

    ``T = T_p + lambda N``; the bounds give an interval for lambda; "min-norm" clips ``lambda = 0``
    (``T_p`` is orthogonal to N) into it, "min-max" takes the best breakpoint of ``max_i T_i``.
    """
    A, b, t_min, t_max = _prepare(A, b, t_min, t_max, objective)
    m, n = A.shape[-2:]
    N = null_vector(A)
    nn = np.linalg.norm(N, axis=-1, keepdims=True)
    rank_ok = nn[..., 0] > 1e-12 * np.maximum(np.linalg.norm(A, axis=(-2, -1)) ** m, 1e-300)
    N = N / np.where(nn > 0, nn, 1)
    AAt = A @ np.swapaxes(A, -1, -2)
    AAt = np.where(rank_ok[:, None, None], AAt, np.eye(m))
    Tp = -np.einsum("...ji,...j->...i", A, np.linalg.solve(AAt, b[..., None])[..., 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        lo_i = np.where(N > 0, (t_min - Tp) / N, np.where(N < 0, (t_max - Tp) / N, -np.inf))
        hi_i = np.where(N > 0, (t_max - Tp) / N, np.where(N < 0, (t_min - Tp) / N, np.inf))
        const_ok = np.all((N != 0) | ((Tp >= t_min - 1e-9) & (Tp <= t_max + 1e-9)), axis=-1)
    lam_lo = lo_i.max(-1)
    lam_hi = hi_i.min(-1)
    feasible = rank_ok & const_ok & (lam_lo <= lam_hi) & np.isfinite(lam_lo) & np.isfinite(lam_hi)
    if objective == "min-norm":
        lam = np.clip(0.0, lam_lo, lam_hi)
    else:
        cands = [lam_lo, lam_hi]
        for i in range(n):
            for j in range(i + 1, n):
                with np.errstate(divide="ignore", invalid="ignore"):
                    c = (Tp[:, j] - Tp[:, i]) / (N[:, i] - N[:, j])
                cands.append(np.where(np.isfinite(c), np.clip(c, lam_lo, lam_hi), lam_lo))
        C = np.stack(cands, -1)  # (P, k)
        vals = np.max(Tp[:, :, None] + N[:, :, None] * C[:, None, :], axis=1)
        lam = np.take_along_axis(C, np.argmin(np.where(np.isfinite(vals), vals, np.inf), -1)[:, None], -1)[:, 0]
    lam = np.where(feasible, lam, 0.0)
    T = Tp + lam[:, None] * N
    T = np.where(feasible[:, None], T, np.nan)
    res = np.where(feasible, _residual(A, np.nan_to_num(T), b), np.nan)
    return TensionResult(feasible, T, res)


def tensions_general(A, b, t_min=DEFAULT_T_MIN_N, t_max=DEFAULT_T_MAX_N, objective="min-norm"):
    """Tension distribution for any cable count, one pose at a time (HiGHS LP / SLSQP)."""
    from scipy.optimize import linprog, minimize

    A, b, t_min, t_max = _prepare(A, b, t_min, t_max, objective)
    P, m, n = A.shape
    T = np.full((P, n), np.nan)
    feas = np.zeros(P, bool)
    reasons = []
    for k in range(P):
        Ak, bk = A[k], b[k]
        if not full_rank(Ak):
            reasons.append("singular cable set (structure matrix rank < m)")
            continue
        # min-max LP: variables (T, t); minimize t; A T = -b; T_i - t <= 0
        c = np.r_[np.zeros(n), 1.0]
        Aeq = np.c_[Ak, np.zeros(m)]
        Aub = np.c_[np.eye(n), -np.ones(n)]
        res = linprog(c, A_ub=Aub, b_ub=np.zeros(n), A_eq=Aeq, b_eq=-bk,
                      bounds=[(t_min, t_max)] * n + [(None, None)], method="highs")
        if res.status != 0:
            reasons.append("infeasible within the tension bounds")
            continue
        x = res.x[:n]
        if objective == "min-norm":
            r = minimize(lambda t: 0.5 * t @ t, x, jac=lambda t: t, method="SLSQP", bounds=[(t_min, t_max)] * n,
                         constraints=[{"type": "eq", "fun": lambda t: Ak @ t + bk, "jac": lambda t: Ak}],
                         options={"ftol": 1e-12, "maxiter": 500})
            xr = _project(Ak, r.x, bk)
            if np.all(xr >= t_min - 1e-7) and np.all(xr <= t_max + 1e-7) and xr @ xr <= x @ x + 1e-9:
                x = xr
        x = _project(Ak, x, bk)
        if np.all(x >= t_min - 1e-7) and np.all(x <= t_max + 1e-7):
            T[k] = np.clip(x, t_min, t_max) if np.allclose(np.clip(x, t_min, t_max), x, atol=0) else x
            feas[k] = True
            reasons.append("")
        else:
            reasons.append("infeasible within the tension bounds")
    res = np.where(feas, _residual(A, np.nan_to_num(T), b), np.nan)
    return TensionResult(feas, T, res, reason=tuple(reasons))


def solve_tensions(A, b, t_min=DEFAULT_T_MIN_N, t_max=DEFAULT_T_MAX_N, objective="min-norm", solver="auto"):
    """Choose the closed form when n = m + 1 (``solver="auto"``), else the general solver."""
    inputs.one_of("solver", solver, ("auto", "closed-form", "general"))
    inputs.one_of("objective", objective, OBJECTIVES)
    _check_bounds(t_min, t_max)
    A = inputs.array("A", A, (None, None))
    m, n = A.shape[-2:]
    b = inputs.array("b", b, (m,))
    if A.ndim == 2 and not full_rank(A):
        raise ValueError(f"cables: singular cable set (structure matrix rank {np.linalg.matrix_rank(A)} < {m} freedoms)")
    if solver == "closed-form" or (solver == "auto" and n == m + 1):
        return tensions_closed_form(A, b, t_min, t_max, objective)
    return tensions_general(A, b, t_min, t_max, objective)


# -- force closure -----------------------------------------------------------------------------
def force_closure_exact(A, tol=1e-12):
    """Exact, vectorized test for m freedoms and m + 1 cables: the null vector has one strict sign."""
    N = null_vector(A)
    scale = np.max(np.abs(N), axis=-1, keepdims=True)
    Nn = N / np.where(scale > 0, scale, 1)
    ok = scale[..., 0] > tol * np.maximum(np.linalg.norm(A, axis=(-2, -1)), 1e-300) ** (A.shape[-2])
    return ok & (np.all(Nn > tol, -1) | np.all(Nn < -tol, -1))


def force_closure_planar(A, tol=1e-9):
    """Exact test for m = 2 and any cable count: the columns' largest angular gap is below pi."""
    A = inputs.array("A", A, (2, None))
    ang = np.arctan2(A[..., 1, :], A[..., 0, :])
    nonzero = np.all(np.hypot(A[..., 0, :], A[..., 1, :]) > tol, -1)
    if ang.shape[-1] == 4:  # four cables: a sorting network (the same sorted angles as np.sort, 5 compare-exchanges)
        s = [ang[..., i] for i in range(4)]
        for i, j in ((0, 1), (2, 3), (0, 2), (1, 3), (1, 2)):
            s[i], s[j] = np.minimum(s[i], s[j]), np.maximum(s[i], s[j])
        gap = np.maximum(np.maximum(s[1] - s[0], s[2] - s[1]), np.maximum(s[3] - s[2], (s[0] + 2 * np.pi) - s[3]))
        return nonzero & (gap < np.pi - tol)
    ang = np.sort(ang, axis=-1)
    gaps = np.diff(np.concatenate([ang, ang[..., :1] + 2 * np.pi], -1), axis=-1)
    return nonzero & (gaps.max(-1) < np.pi - tol)


def force_closure(A):
    """Exact force closure per pose (..., m, n): the angular-gap test for m = 2, the null-vector sign
    test for n = m + 1, the LP otherwise."""
    A = np.asarray(A, float)
    m, n = A.shape[-2:]
    if m == 2:
        return force_closure_planar(A)
    if n == m + 1:
        return force_closure_exact(A)
    return force_closure_lp(A.reshape(-1, m, n)).reshape(A.shape[:-2])


def force_closure_lp(A):
    """General test (condition 1, positive span) by LP: rank m and some T >= 1 with A T = 0."""
    from scipy.optimize import linprog

    A = np.asarray(A, float)
    single = A.ndim == 2
    A = A[None] if single else A
    out = np.zeros(A.shape[0], bool)
    for k, Ak in enumerate(A):
        m, n = Ak.shape
        if not full_rank(Ak):
            continue
        res = linprog(np.zeros(n), A_eq=Ak, b_eq=np.zeros(m), bounds=[(1.0, None)] * n, method="highs")
        out[k] = res.status == 0
    return out[0] if single else out


def force_closure_hull(A):
    """Condition 2: the convex hull of the columns contains a neighbourhood of the origin (LP:
    maximize the margin s with ``A lam = 0``, ``sum lam = 1``, ``lam_i >= s`` and full rank)."""
    from scipy.optimize import linprog

    A = np.asarray(A, float)
    m, n = A.shape
    if not full_rank(A):
        return False
    c = np.r_[np.zeros(n), -1.0]
    Aeq = np.vstack([np.c_[A, np.zeros(m)], np.r_[np.ones(n), 0.0]])
    beq = np.r_[np.zeros(m), 1.0]
    Aub = np.c_[-np.eye(n), np.ones(n)]
    res = linprog(c, A_ub=Aub, b_ub=np.zeros(n), A_eq=Aeq, b_eq=beq, bounds=[(0, None)] * n + [(None, None)], method="highs")
    return bool(res.status == 0 and -res.fun > 1e-9)


def force_closure_no_separator(A):
    """Condition 3: no v != 0 with ``v . a_i >= 0`` for every column (LP over the box |v| <= 1)."""
    from scipy.optimize import linprog

    A = np.asarray(A, float)
    m, n = A.shape
    if not full_rank(A):
        return False
    # maximize sum_i v . a_i subject to v . a_i >= 0; FC iff the only solution is v = 0
    res = linprog(-A.sum(1), A_ub=-A.T, b_ub=np.zeros(n), bounds=[(-1, 1)] * m, method="highs")
    return bool(res.status == 0 and -res.fun < 1e-9)


def wrench_feasible(A, wrenches, t_min=DEFAULT_T_MIN_N, t_max=DEFAULT_T_MAX_N):
    """True when every wrench of the set (k, m) (e.g. the vertices of a polytope) is balanced
    within the bounds. The feasible set is convex, so vertices suffice for a polytope set."""
    W = np.atleast_2d(np.asarray(wrenches, float))
    A = np.asarray(A, float)
    r = solve_tensions(np.broadcast_to(A, (len(W),) + A.shape), W, t_min, t_max, "min-max")
    return bool(np.all(r.feasible))


def capacity_margin(A, t_min=DEFAULT_T_MIN_N, t_max=DEFAULT_T_MAX_N):
    """Largest r such that every wrench along the free twists with norm <= r is balanced within the
    bounds: the distance from the origin to the nearest facet of the zonotope ``{A T}`` (hyperplane
    shifting; negative when the origin is outside). Vectorized for m = 2 and m = 3 (N*mm)."""
    t_min, t_max = _check_bounds(t_min, t_max)
    A = inputs.array("A", A, (None, None))
    m, n = A.shape[-2:]
    normals = []
    if m == 2:
        for k in range(n):
            a = A[..., :, k]
            normals.append(np.stack([-a[..., 1], a[..., 0]], -1))
    elif m == 3:
        for j in range(n):
            for k in range(j + 1, n):
                normals.append(np.cross(A[..., :, j], A[..., :, k]))
    else:
        raise ValueError("capacity_margin: m must be 2 or 3")
    best = None
    for nv in normals:
        nn = np.linalg.norm(nv, axis=-1, keepdims=True)
        valid = nn[..., 0] > 1e-12
        nv = nv / np.where(nn > 0, nn, 1)
        for s in (1.0, -1.0):
            proj = np.einsum("...i,...ij->...j", s * nv, A)
            h = np.sum(np.maximum(proj * t_min, proj * t_max), -1)
            h = np.where(valid, h, np.inf)
            best = h if best is None else np.minimum(best, h)
    return best
