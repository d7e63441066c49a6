"""Plain geometry shared by every layer: elementary rotations, closest points, segment distance,
rigid fits (Kabsch) and the rotation log map.

>>> import numpy as np
>>> np.round(rz(np.pi / 2) @ [1.0, 0.0, 0.0], 12).tolist()
[0.0, 1.0, 0.0]
"""
from __future__ import annotations

import numpy as np

from .screws import rodrigues, vee

_X, _Y, _Z = np.eye(3)


def rx(theta):
    """Rotation about x by ``theta`` (rad): ``exp([x] theta)`` (Rodrigues)."""
    return rodrigues(_X, theta)


def ry(theta):
    """Rotation about y by ``theta`` (rad)."""
    return rodrigues(_Y, theta)


def rz(theta):
    """Rotation about z by ``theta`` (rad)."""
    return rodrigues(_Z, theta)


def closest_point_to_line(point, omega, p0, u0):
    """Point of the line ``point + t omega`` nearest the line through ``p0`` along ``u0`` (or
    nearest ``p0`` when the lines are parallel); ``omega``, ``u0`` unit."""
    w = np.asarray(omega, float)
    u0 = np.asarray(u0, float)
    c = w @ u0
    d = np.asarray(p0, float) - point
    den = 1.0 - c * c
    t = d @ w if den < 1e-12 else (d @ w - c * (d @ u0)) / den
    return point + t * w


def segment_distance(p0, p1, q0, q1):
    """Shortest distance between segments ``p0-p1`` and ``q0-q1`` (..., 3), vectorized
    (:func:`segment_distance_xyz` on the components)."""
    p0, p1, q0, q1 = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (p0, p1, q0, q1)))
    return segment_distance_xyz(*([v[..., i] for i in range(3)] for v in (p0, p1, q0, q1)))


def segment_distance_xyz(p0, p1, q0, q1):
    """Shortest distance between segments ``p0-p1`` and ``q0-q1`` given as component triples
    ``(x, y, z)`` of broadcastable arrays (structure of arrays: no reductions over a short last axis).

    Closest points by clamped parameters (Ericson, *Real-Time Collision Detection*, 5.1.9).
    """
    return segment_distance_from(p0, *segment_terms(p0, p1), q0, q1)


def segment_terms(p0, p1):
    """The terms of :func:`segment_distance_xyz` that depend on the first segment only, ``(d1, |d1|^2)``:
    computed once when one segment meets several (:func:`segment_distance_from`)."""
    d1 = [b - a for a, b in zip(p0, p1)]
    return d1, d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]


def segment_distance_from(p0, d1, a, q0, q1):
    """:func:`segment_distance_xyz` of ``p0-p1`` given as ``p0`` and its :func:`segment_terms`."""
    d2 = [b - a for a, b in zip(q0, q1)]
    r = [a - b for a, b in zip(p0, q0)]
    e = d2[0] * d2[0] + d2[1] * d2[1] + d2[2] * d2[2]
    f = d2[0] * r[0] + d2[1] * r[1] + d2[2] * r[2]
    c = d1[0] * r[0] + d1[1] * r[1] + d1[2] * r[2]
    b = d1[0] * d2[0] + d1[1] * d2[1] + d1[2] * d2[2]
    ae = a * e
    den = ae - b * b
    eps = 1e-12
    seg = a > eps  # p is a segment, not a point
    a1 = np.where(seg, a, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where((den > eps * np.maximum(ae, eps)) & seg, np.clip((b * f - c * e) / den, 0, 1), 0.0)
        t = np.where(e > eps, (b * s + f) / np.where(e > eps, e, 1.0), 0.0)
        s_t0 = np.where(seg, np.clip(-c / a1, 0, 1), 0.0)
        s_t1 = np.where(seg, np.clip((b - c) / a1, 0, 1), 0.0)
    s = np.where(e > eps, s, s_t0)  # q is a point: the closest point of p to it (Ericson 5.1.9, e <= eps)
    s = np.where(t < 0, s_t0, np.where(t > 1, s_t1, s))
    t = np.clip(t, 0, 1)
    dx, dy, dz = (p0[i] + s * d1[i] - (q0[i] + t * d2[i]) for i in range(3))
    return np.sqrt(dx * dx + dy * dy + dz * dz)


def kabsch(Q, P):
    """Rigid (R, t) minimizing ``sum |R q_i + t - p_i|^2`` for point sets (..., k, 3)."""
    qc = Q.mean(-2, keepdims=True)
    pc = P.mean(-2, keepdims=True)
    H = np.swapaxes(Q - qc, -1, -2) @ (P - pc)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.swapaxes(Vt, -1, -2) @ np.swapaxes(U, -1, -2)))
    D = np.zeros(H.shape)
    D[..., 0, 0] = 1
    D[..., 1, 1] = 1
    D[..., 2, 2] = d
    R = np.swapaxes(Vt, -1, -2) @ D @ np.swapaxes(U, -1, -2)
    t = pc[..., 0, :] - (R @ qc[..., 0, :, None])[..., 0]
    return R, t


def rotation_vector(R):
    """Rotation vector ``theta * omega`` of rotations (..., 3, 3) (log map, MR eq. 3.58)."""
    R = np.asarray(R, float)
    c = np.clip((np.trace(R, axis1=-2, axis2=-1) - 1) / 2, -1, 1)
    th = np.arccos(c)
    s = np.sin(th)
    v = vee(R)  # = sin(theta) omega
    scale = np.where(s > 1e-9, th / np.where(s > 1e-9, s, 1), 1.0)
    return v * scale[..., None]
