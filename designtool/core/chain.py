"""Forward kinematics of the two-joint (TC + ST) chain, from the generated kernels.

``g(t1, t2) = exp(xi1 t1) exp(xi2 t2) g(0)`` (Turmell-Bot eq. 17). Three paths that must agree
(tests): :func:`transforms` evaluates the symbolic PoE entries (``_kernels.ankle_poe_entries``),
:func:`points_fast` uses the bilinear form ``sum C_ij a_i(t1) b_j(t2)`` (``_kernels.ankle_poe_bilinear``;
one (n, 9) x (9, 3k) product for k points), and :func:`transforms_numpy` is the plain numpy
path through :func:`designtool.screws.poe`.
"""
from __future__ import annotations

import numpy as np

from . import _kernels, screws
from .inputs import array as _arr


def _twists(twist1, twist2):
    """Both twists as finite (6,) arrays (input check)."""
    out = []
    for n, t in (("twist1", twist1), ("twist2", twist2)):
        a = _arr(n, t, (6,))
        if a.ndim != 1:
            raise ValueError(f"{n}: shape {a.shape}, expected (6,)")
        out.append(a)
    return out


def _angles(theta1, theta2):
    """``theta1``, ``theta2`` finite, non-empty and broadcastable (radians)."""
    t1, t2 = _arr("theta1", theta1), _arr("theta2", theta2)
    try:
        return np.broadcast_arrays(t1, t2)
    except ValueError:
        raise ValueError(f"theta1, theta2: shapes {t1.shape} and {t2.shape} do not broadcast") from None


def _args(twist1, twist2):
    return [float(v) for v in (*np.concatenate(_twists(twist1, twist2)),)]


def transforms(twist1, twist2, theta1, theta2):
    """(n, 4, 4) transforms from the generated symbolic PoE entries; angles in radians."""
    t1, t2 = _angles(theta1, theta2)
    entries = _kernels.ankle_poe_entries(*_args(twist1, twist2), t1, t2)
    out = np.zeros(t1.shape + (4, 4))
    for idx, e in enumerate(entries):
        out[..., idx // 4, idx % 4] = e
    out[..., 3, 3] = 1.0
    return out


def transforms_numpy(twist1, twist2, theta1, theta2):
    """Plain numpy path: :func:`screws.poe` on the stacked twists."""
    t1, t2 = _angles(theta1, theta2)
    return screws.poe(np.stack(_twists(twist1, twist2)), np.stack([t1, t2], -1))


def bilinear_coefficients(twist1, twist2):
    """(3, 4, 9) coefficients of the PoE in the basis ``(1, c1, s1) x (1, c2, s2)``."""
    return np.array(_kernels.ankle_poe_bilinear(*_args(twist1, twist2)), float).reshape(3, 4, 9)


def point_coefficients(twist1, twist2, points):
    """(9, 3k) matrix mapping the basis to the coordinates of ``points`` (k, 3) at g(0) = I (read-only: a pure
    function of its inputs, kept for the last few inputs, keyed by their exact bits: a design moves the same
    anchors and points with the same twists several times)."""
    t = np.concatenate(_twists(twist1, twist2))
    P = _arr("points", points, (3,)).reshape(-1, 3)
    key = (t.tobytes(), P.tobytes())
    K = _POINT_COEFFICIENTS.get(key)
    if K is None:
        C = np.array(_kernels.ankle_poe_bilinear(*(float(v) for v in t)), float).reshape(3, 4, 9)
        K = (np.einsum("rkm,pk->mpr", C[:, :3, :], P) + C[:, 3, :].T[:, None, :]).reshape(9, -1)
        K.setflags(write=False)
        if len(_POINT_COEFFICIENTS) >= 64:  # a bounded memo: emptied when full (one atomic step for threads)
            _POINT_COEFFICIENTS.clear()
        _POINT_COEFFICIENTS[key] = K
    return K


_POINT_COEFFICIENTS: dict = {}  # (twists bytes, points bytes) -> K (point_coefficients)


def basis(theta1, theta2):
    """(n, 9) basis ``a_i b_j`` with ``a = (1, cos t1, sin t1)``, ``b = (1, cos t2, sin t2)``."""
    t1 = np.asarray(theta1, float).ravel()
    t2 = np.asarray(theta2, float).ravel()
    a = np.empty((t1.size, 3))
    b = np.empty((t2.size, 3))
    a[:, 0] = 1.0
    b[:, 0] = 1.0
    np.cos(t1, out=a[:, 1])
    np.sin(t1, out=a[:, 2])
    np.cos(t2, out=b[:, 1])
    np.sin(t2, out=b[:, 2])
    return (a[:, :, None] * b[:, None, :]).reshape(-1, 9)


def points_fast(twist1, twist2, points, theta1, theta2):
    """Positions (n, k, 3) of ``points`` (k, 3) for n pairs of angles (radians)."""
    t1, t2 = _angles(theta1, theta2)
    K = point_coefficients(twist1, twist2, points)
    out = basis(t1, t2) @ K
    return out.reshape(t1.shape + (-1, 3))
