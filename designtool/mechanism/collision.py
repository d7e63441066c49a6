"""Cable-body collision (Turmell-Bot eqs. 18-26) and a 3D clearance check over the ROM grid.

Coronal section (docs/reference_method.md): the body is the circle of radius ``rs = foot_width H / 2`` about the
ankle, y growing toward the foot; the base anchor sits at ``(0.8 r_b, -0.046 H)``; the platform anchor
starts at ``P1 = (0.4 r_p, 0.039 H)`` and moves on the circle about the ankle through P1. The cable
from the base anchor turns toward the body as the platform turns; when it becomes tangent to the
body circle (tangent point from the generated kernel ``coronal_tangents``, eqs. 18-23) its line cuts
the trajectory circle at P2 (eq. 24). The arc ``|atan2(P2) - atan2(P1)|`` (eq. 26) is how far the
platform can turn before the cable touches the body.

3D check: the body is two capsules of radius ``rs``: the shank/ankle, fixed, from the base centre
to the ankle reference point r1, and the hindfoot, moving with the foot, from r1 to the platform
centre PM0. The clearance of a pose is the smallest distance from any cable segment to a capsule
surface; a pose violates when it is below ``clearance_mm`` (default 5 mm).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..core import _kernels, chain
from ..core.geometry import segment_distance_from, segment_terms
from ..patient.ankle import ANKLE_DEPTH_FACTOR
from .synthesis import ROBOT_RADIUS_FACTOR

DEFAULT_CLEARANCE_MM = 5.0


@dataclasses.dataclass(frozen=True)
class CoronalSection:
    body_radius_mm: float
    base_anchor: np.ndarray  # (2,)
    platform_start: np.ndarray  # P1
    tangent_point: np.ndarray  # P_T
    platform_limit: np.ndarray  # P2
    arc_deg: float


def coronal_section(height_mm, sensor_platform_radius_mm, sensor_base_radius_mm, proportions):
    """Arc (deg) the platform turns before the cable touches the body circle (eqs. 18-26);
    ``proportions`` gives the foot width and ankle height as fractions of H."""
    H = float(height_mm)
    rs, b, p1, T, p2, arc = _coronal(np.asarray(H), np.asarray(proportions.foot_width * H / 2),
                                     sensor_platform_radius_mm, sensor_base_radius_mm, proportions.ankle_height)
    return CoronalSection(float(rs), b, p1, T, p2, float(arc))


def coronal_arcs_deg(height_mm, foot_width_mm, sensor_platform_radius_mm, sensor_base_radius_mm, ankle_height):
    """The coronal-section arc (deg) of :func:`coronal_section` for arrays of statures and foot widths;
    NaN where :func:`coronal_section` has no section (base anchor inside the body, or no cut)."""
    H = np.asarray(height_mm, float)
    with np.errstate(invalid="ignore"):
        return _coronal(H, np.asarray(foot_width_mm, float) / 2, sensor_platform_radius_mm, sensor_base_radius_mm,
                        ankle_height, strict=False)[-1]


def _coronal(H, rs, sensor_platform_radius_mm, sensor_base_radius_mm, ankle_height, strict=True):
    """Vectorized core of the coronal section: body radius, base anchor, P1, tangent point, P2, arc."""
    robot_factor = ROBOT_RADIUS_FACTOR
    x0 = np.broadcast_to(robot_factor * sensor_base_radius_mm, H.shape).astype(float)
    y0 = -ANKLE_DEPTH_FACTOR * H
    p1 = np.stack(np.broadcast_arrays(0.5 * robot_factor * sensor_platform_radius_mm, ankle_height * H), -1)
    r2 = np.linalg.norm(p1, axis=-1)
    inside = np.hypot(x0, y0) <= rs
    if strict and np.any(inside):
        raise ValueError("coronal section: the base anchor lies inside the body circle")
    xa, ya, xb, yb = _kernels.coronal_tangents(x0, y0, rs)
    b = np.stack([x0, y0], -1)
    cur = np.arctan2(p1[..., 1] - y0, p1[..., 0] - x0)
    turns = [np.abs((np.arctan2(ty - y0, tx - x0) - cur + np.pi) % (2 * np.pi) - np.pi) for tx, ty in ((xa, ya), (xb, yb))]
    T = np.where((turns[1] < turns[0])[..., None], np.stack([xb, yb], -1), np.stack([xa, ya], -1))
    d = T - b
    tm, tp, disc = _kernels.circle_cut(x0, y0, d[..., 0], d[..., 1], 0.0, 0.0, r2)
    if strict and not np.all(disc > 0):
        raise ValueError("coronal section: the tangent cable misses the platform trajectory")
    t = np.maximum(tm, tp)  # the cut beyond the tangent point, toward the foot
    p2 = b + t[..., None] * d
    arc = np.abs(np.degrees(np.arctan2(p2[..., 1], p2[..., 0]) - np.arctan2(p1[..., 1], p1[..., 0])))
    if not strict:
        arc = np.where(inside | ~(disc > 0), np.nan, arc)
    return rs, b, p1, T, p2, arc


@dataclasses.dataclass(frozen=True)
class Clearance:
    min_clearance_mm: float
    clearance_mm: float
    per_pose_mm: np.ndarray  # (n,)
    theta1_deg: np.ndarray
    theta2_deg: np.ndarray

    @property
    def violations(self):
        bad = self.per_pose_mm < self.clearance_mm
        return [{"talocrural_deg": float(a), "subtalar_deg": float(b), "clearance_mm": float(c)}
                for a, b, c in zip(self.theta1_deg[bad], self.theta2_deg[bad], self.per_pose_mm[bad])]


def clearance_3d(layout, r1, pm0, body_radius_mm, theta1_rad, theta2_rad, clearance_mm=DEFAULT_CLEARANCE_MM,
                 anchors=None):
    """Smallest cable-to-body distance per pose (capsules of radius ``body_radius_mm``); ``anchors``: the
    platform anchors at the poses (n, 4, 3), when the caller has them."""
    t1 = np.atleast_1d(theta1_rad)
    t2 = np.atleast_1d(theta2_rad)
    P = layout.platform_anchor_positions(t1, t2) if anchors is None else anchors  # (n, 4, 3)
    B = np.broadcast_to(layout.base_anchors, P.shape)
    pm = chain.points_fast(layout.tc.twist, layout.st.twist, np.asarray(pm0)[None], t1, t2)[:, 0]  # (n, 3)
    r1 = np.asarray(r1, float)
    # segment_distance of each capsule, the cables' own terms once (core.geometry.segment_terms)
    p0 = [B[..., i] for i in range(3)]
    cable = segment_terms(p0, [P[..., i] for i in range(3)])
    axis = [np.broadcast_to(v, P.shape[:2]) for v in r1]
    shank = segment_distance_from(p0, *cable, [np.zeros(P.shape[:2])] * 3, axis)
    hind = segment_distance_from(p0, *cable, axis, [np.broadcast_to(pm[:, None, i], P.shape[:2]) for i in range(3)])
    per = np.minimum(shank, hind).min(axis=1) - body_radius_mm
    return Clearance(float(per.min()), float(clearance_mm), per, np.degrees(t1), np.degrees(t2))

