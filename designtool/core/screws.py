"""Screw-theory core: hat maps, exponentials, products of exponentials, lines.

Conventions (docs/conventions.md): a twist is ``xi = (omega, nu)``; a revolute joint has unit
``omega`` and ``nu = -omega x r`` for a point ``r`` on its axis. Lines are Plücker pairs
``(u, p x u)``. The reciprocal product is ``(w_a, v_a) o (w_b, v_b) = w_a . v_b + w_b . v_a``.
Every function is vectorized over leading dimensions (``(..., 3)`` arrays), in the manner of
pytransform3d's batch functions. References: Lynch & Park, *Modern Robotics* (2017), ch. 3-4;
Turmell-Bot paper eqs. 1-17.

>>> import numpy as np

>>> T = exp_twist(np.array([0., 0., 1.]), np.array([0., 0., 0.]), np.pi / 2)
>>> np.round(T[:3, :3] @ [1., 0., 0.], 12).tolist()
[0.0, 1.0, 0.0]
"""
from __future__ import annotations

import numpy as np

from .inputs import array as _arr

__all__ = [
    "hat", "vee", "rodrigues", "exp_twist", "poe", "transform_points", "reciprocal_product",
    "plucker_line", "revolute_twist", "common_perpendicular", "projected_intersection",
    "line_distance", "cross3", "norm3",
]


def hat(w):
    """Skew-symmetric matrix ``[w]`` with ``[w] v = w x v`` (Modern Robotics eq. 3.30).

    >>> hat([1, 2, 3]).tolist()
    [[0.0, -3.0, 2.0], [3.0, 0.0, -1.0], [-2.0, 1.0, 0.0]]
    """
    w = _arr("w", w, (3,))
    z = np.zeros(w.shape[:-1])
    return np.stack([
        np.stack([z, -w[..., 2], w[..., 1]], -1),
        np.stack([w[..., 2], z, -w[..., 0]], -1),
        np.stack([-w[..., 1], w[..., 0], z], -1),
    ], -2)


def vee(W):
    """Inverse of :func:`hat`: the vector of the skew-symmetric part of ``W``.

    >>> vee(hat([1., 2., 3.])).tolist()
    [1.0, 2.0, 3.0]
    """
    W = _arr("W", W, (3, 3))
    return 0.5 * np.stack([W[..., 2, 1] - W[..., 1, 2], W[..., 0, 2] - W[..., 2, 0],
                           W[..., 1, 0] - W[..., 0, 1]], -1)


def rodrigues(omega, theta):
    """Rotation ``exp([omega] theta) = I + sin(theta)[w] + (1 - cos(theta))[w]^2`` (MR eq. 3.51).

    ``omega`` (..., 3) unit axis, ``theta`` (...) angle in radians; returns (..., 3, 3).
    """
    omega = _arr("omega", omega, (3,))
    theta = _arr("theta", theta)
    W = hat(omega)
    s = np.sin(theta)[..., None, None]
    c = np.cos(theta)[..., None, None]
    return np.eye(3) + s * W + (1.0 - c) * (W @ W)


def exp_twist(omega, nu, theta):
    """Exponential of a twist in SE(3) (MR eq. 3.88), for any pitch.

    ``omega`` unit (or zero for a pure translation with unit ``nu``); returns (..., 4, 4).
    Translation: ``(I theta + (1 - cos) [w] + (theta - sin) [w]^2) nu``.
    """
    omega = _arr("omega", omega, (3,))
    nu = _arr("nu", nu, (3,))
    theta = _arr("theta", theta)
    shape = np.broadcast_shapes(omega.shape[:-1], nu.shape[:-1], theta.shape)
    W = hat(omega)
    s = np.sin(theta)[..., None, None]
    c = np.cos(theta)[..., None, None]
    t = theta[..., None, None]
    R = np.eye(3) + s * W + (1.0 - c) * (W @ W)
    G = np.eye(3) * t + (1.0 - c) * W + (t - s) * (W @ W)
    T = np.zeros(shape + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = (G @ nu[..., None])[..., 0]
    T[..., 3, 3] = 1.0
    return T


def poe(twists, thetas, g0=None):
    """Space-frame product of exponentials ``exp(xi_1 t_1) ... exp(xi_n t_n) g0`` (MR eq. 4.14).

    ``twists`` (n, 6) rows ``(omega, nu)``; ``thetas`` (..., n) in radians; returns (..., 4, 4).
    """
    twists = _arr("twists", twists, (None, 6))
    if twists.ndim != 2:
        raise ValueError(f"twists: shape {twists.shape}, expected (n, 6)")
    thetas = _arr("thetas", thetas, (twists.shape[0],))
    if g0 is not None:
        g0 = _arr("g0", g0, (4, 4))
    T = np.broadcast_to(np.eye(4), thetas.shape[:-1] + (4, 4)).copy()
    for i in range(twists.shape[0]):
        T = T @ exp_twist(twists[i, :3], twists[i, 3:], thetas[..., i])
    if g0 is not None:
        T = T @ g0
    return T


def transform_points(T, p):
    """Apply transforms ``T`` (..., 4, 4) to points ``p`` (..., 3) or (k, 3) for every pose.

    With ``T`` of shape (n, 4, 4) and ``p`` of shape (k, 3) the result is (n, k, 3).
    """
    T = _arr("T", T, (4, 4))
    p = _arr("p", p, (3,))
    if p.ndim == 2 and T.ndim == 3:
        return np.einsum("nij,kj->nki", T[:, :3, :3], p) + T[:, None, :3, 3]
    return (T[..., :3, :3] @ p[..., None])[..., 0] + T[..., :3, 3]


def cross3(a, b):
    """``np.cross`` of float arrays (..., 3) broadcast against each other, with its arithmetic term by term
    (``a1 b2 - a2 b1``, ...) and without its axis handling: the hot paths' cross product."""
    cp = np.empty(np.broadcast_shapes(a.shape[:-1], b.shape[:-1]) + (3,))
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    for k, (x, y, u, v) in enumerate(((a1, b2, a2, b1), (a2, b0, a0, b2), (a0, b1, a1, b0))):
        c = cp[..., k]
        np.multiply(x, y, out=c)
        c -= u * v
    return cp


def norm3(x):
    """Length of vectors (..., 3): ``np.linalg.norm(x, axis=-1)``'s arithmetic (sqrt((x0^2 + x1^2) + x2^2))
    without its dispatch."""
    x0, x1, x2 = x[..., 0], x[..., 1], x[..., 2]
    return np.sqrt((x0 * x0 + x1 * x1) + x2 * x2)


def reciprocal_product(a, b):
    """Reciprocal product ``w_a . v_b + w_b . v_a`` of screws (..., 6) (Turmell-Bot eq. 29)."""
    a = _arr("a", a, (6,))
    b = _arr("b", b, (6,))
    # the two sums written out (a sum over a last axis of three is slow): numpy's ``sum`` adds
    # ((0 + x0) + x1) + x2, which differs from (x0 + x1) + x2 only in an all -0 sum (+0 there), so the
    # terms in that order and one final ``+ 0.0`` give the same bits as the two ``np.sum``
    wv = (a[..., 0] * b[..., 3] + a[..., 1] * b[..., 4]) + a[..., 2] * b[..., 5]
    vw = (b[..., 0] * a[..., 3] + b[..., 1] * a[..., 4]) + b[..., 2] * a[..., 5]
    return (wv + vw) + 0.0


def plucker_line(p, q):
    """Plücker coordinates ``(u, p x u)`` of the line from ``p`` to ``q``, ``u`` unit.

    Raises ``ValueError`` for coincident points.
    """
    p = _arr("p", p, (3,))
    q = _arr("q", q, (3,))
    d = q - p
    n = np.linalg.norm(d, axis=-1, keepdims=True)
    if np.any(n < 1e-12):
        raise ValueError("plucker_line: the two points coincide (zero-length line)")
    u = d / n
    return np.concatenate([u, np.cross(p, u)], -1)


def revolute_twist(omega, point):
    """Zero-pitch twist ``(omega, -omega x r)`` of the axis along unit ``omega`` through ``r``."""
    omega = _arr("omega", omega, (3,))
    return np.concatenate([omega, -np.cross(omega, _arr("point", point, (3,)))], -1)


def line_distance(p1, u1, p2, u2):
    """Shortest distance between two lines (point, unit direction); parallel lines allowed."""
    p1, u1, p2, u2 = (_arr(n, a, (3,)) for n, a in (("p1", p1), ("u1", u1), ("p2", p2), ("u2", u2)))
    n = np.cross(u1, u2)
    nn = np.linalg.norm(n, axis=-1)
    d = p2 - p1
    par = np.linalg.norm(np.cross(d, u1), axis=-1)
    skew = np.abs(np.sum(d * n, -1)) / np.where(nn > 1e-12, nn, 1.0)
    return np.where(nn > 1e-12, skew, par)


def _lines(p1, u1, p2, u2):
    """Two lines (point, direction), each a finite 3-vector; directions non-zero."""
    out = []
    for n, a in (("p1", p1), ("u1", u1), ("p2", p2), ("u2", u2)):
        v = _arr(n, a, (3,))
        if v.ndim != 1:
            raise ValueError(f"{n}: shape {v.shape}, expected (3,)")
        if n[0] == "u" and not np.linalg.norm(v) > 1e-12:
            raise ValueError(f"{n}: zero-length direction")
        out.append(v)
    return out


def common_perpendicular(p1, u1, p2, u2):
    """Common perpendicular of two skew lines (Turmell-Bot Suppl. S1.7).

    Lines through ``p1`` along ``u1`` and ``p2`` along ``u2``. Returns ``(direction, moment,
    foot1, foot2)``: the unit direction ``n = u1 x u2 / |u1 x u2|`` (oriented from line 1 to line
    2 when they are apart), its Plücker moment ``foot1 x n``, and the feet on each line.
    Raises ``ValueError`` for parallel lines, which have no unique common perpendicular.
    """
    p1, u1, p2, u2 = _lines(p1, u1, p2, u2)
    u1 = u1 / np.linalg.norm(u1)
    u2 = u2 / np.linalg.norm(u2)
    c = u1 @ u2
    den = 1.0 - c * c
    if den < 1e-12:
        raise ValueError("common_perpendicular: the lines are parallel")
    d = p2 - p1
    t1 = (d @ u1 - c * (d @ u2)) / den
    t2 = (c * (d @ u1) - d @ u2) / den
    f1 = p1 + t1 * u1
    f2 = p2 + t2 * u2
    n = cross3(u1, u2)
    n = n / np.linalg.norm(n)
    if (f2 - f1) @ n < 0:
        n = -n
    return n, cross3(f1, n), f1, f2


def projected_intersection(p1, u1, p2, u2, plane_z=0.0):
    """Intersection of two lines after projecting them on the plane ``z = plane_z``.

    Turmell-Bot eqs. 33-38: the projections are the lines through ``(p_x, p_y)`` along
    ``(u_x, u_y)``. Returns the 3-vector ``(x, y, plane_z)``. Raises ``ValueError`` if the
    projections are parallel (no pivot) or a projection degenerates to a point.
    """
    p1, u1, p2, u2 = _lines(p1, u1, p2, u2)
    plane_z = float(_arr("plane_z", plane_z))
    a = u1[:2]
    b = u2[:2]
    if np.linalg.norm(a) < 1e-9 or np.linalg.norm(b) < 1e-9:
        raise ValueError("projected_intersection: an axis is normal to the plane (projects to a point)")
    den = a[0] * b[1] - a[1] * b[0]
    if abs(den) < 1e-9 * np.linalg.norm(a) * np.linalg.norm(b):
        raise ValueError("projected_intersection: the projected axes are parallel (no pivot)")
    d = p2[:2] - p1[:2]
    s = (d[0] * b[1] - d[1] * b[0]) / den
    xy = p1[:2] + s * a
    return np.array([xy[0], xy[1], plane_z])


def adjoint(T, xi):
    """Twist ``xi`` (..., 6) mapped by ``Ad_T``: ``(R w, t x R w + R v)`` (MR eq. 3.83)."""
    T = _arr("T", T, (4, 4))
    xi = _arr("xi", xi, (6,))
    R = T[..., :3, :3]
    t = T[..., :3, 3]
    w = (R @ xi[..., :3, None])[..., 0]
    v = (R @ xi[..., 3:, None])[..., 0] + cross3(t, w)
    return np.concatenate([w, v], -1)
