"""Robot synthesis of the Turmell-Bot from two ankle axes (Turmell-Bot paper eqs. 33-51).

Steps (docs/reference_method.md, "Robot synthesis"), for a right foot:

1. common perpendicular of TC and ST: feet ``r1i`` (TC) and ``r2i`` (ST);
2. pivot ``P_ip``: intersection of the axes projected on z = 0 (eqs. 33-38), generated kernel
   ``projected_intersection_xy``; base pivot ``(x_p, y_p, 0)``, platform pivot ``(x_p, y_p, z_p)``;
3. normals ``n_i = omega_i x z`` (eq. 40), half angles ``gamma12``, ``gamma21`` (eqs. 41-42, kernel
   ``half_angles``), cable-plane directions ``d1 = Rz(-gamma12) n1``, ``d2 = Rz(-gamma21) n2`` (eq. 43);
4. anchors: cuts of the lines through the pivot along d1, d2 with the robot circles (eqs. 44-48,
   kernel ``circle_cut``), robot radii 0.8 of the sensor radii; cables 1, 2 on d1 and 3, 4 on d2, the
   odd cable takes the cut with the larger y; angles by atan2 about the frame origin (eq. 49) and
   about the pivot;
5. neutral lengths are equal by construction; lengths at any pose from the PoE (eqs. 50-51).

A left foot is mirrored into a right-foot frame, synthesized there and mirrored back (the half-angle
turn has a handedness); cable i of a left design is the mirror of cable i of its right twin.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..core import _kernels, chain, inputs, screws
from ..core.geometry import rz
from ..patient import anthropometry
from ..patient.ankle import (ANKLE_DEPTH_FACTOR, MIRROR, SENSOR_BASE_FACTOR, SENSOR_PLATFORM_FACTOR, AnkleModel,
                             Axis)
from .statics import cable_wrenches

ROBOT_RADIUS_FACTOR = 0.8  # robot radii = 0.8 x sensor radii (Turmell-Bot section 2.3)
GRID_N = 21  # the ROM grid (n x n) of the design checks, strokes and workspace maps
RING_HOLE_STEP_DEG = 5.0  # angle between the anchor holes of the reconfigurable rings (printed parts, sizes)
FOOT_TRAVEL_MM = 40.0  # foot-length adjustment of the sole plates (the fore plate slides +/- 20 mm about the design's foot):
#   the printed parts (cad.parts.foot.sole_geometry) and a printed size's foot-length range (population.sizing); a design
#   figure (docs/parts.md "Sole plates"), one home so that the share a size reports is the range its plates have
# the smallest centre distance of two neighbouring ring holes: M4 clearance 4.5 mm (ISO 273 medium) + the
# 2.0 mm minimum printed wall (cad/hardware.py M4, MIN_WALL_MM; tests/test_population.py keeps them equal)
RING_HOLE_PITCH_MIN_MM = 6.5
SINGULAR_TOL_MM = 1.0  # a cable whose moment arm about an axis is below this is "coplanar"


def ring_step_deg(radius_mm, step_deg=RING_HOLE_STEP_DEG, min_pitch_mm=RING_HOLE_PITCH_MIN_MM):
    """Hole step of a ring of radius r: the smallest n * step (n = 1..8; dividing 360 deg when step does)
    whose chord 2 r sin(n step / 2) >= min_pitch_mm, so neighbouring holes keep the minimum wall (small
    rings get every second hole). Anchors snap to this step: what a size fits is what its rings print."""
    for n in range(1, 9):
        step = n * step_deg
        if (360.0 % step_deg == 0 and 360.0 % step != 0) or step > 180.0:
            continue
        if 2.0 * radius_mm * math.sin(math.radians(step) / 2.0) >= min_pitch_mm:
            return step
    raise ValueError(f"ring radius {radius_mm:.1f} mm is too small for a hole row "
                     f"(holes {min_pitch_mm:g} mm apart at a multiple of {step_deg:g} deg)")


def snap_step_deg(platform_radius_mm, base_radius_mm, step_deg=RING_HOLE_STEP_DEG):
    """The one step both rings' anchors snap to (a cable's two anchors share their angle about the
    pivot, so the neutral lengths stay equal): the larger of the two rings' :func:`ring_step_deg`."""
    return max(ring_step_deg(r, step_deg) for r in (platform_radius_mm, base_radius_mm))


def _default_rom():
    rom = anthropometry.load_range_of_motion()
    return {k: (rom[k].lo_deg, rom[k].hi_deg) for k in ("talocrural", "subtalar")}


DEFAULT_ROM_DEG = _default_rom()  # anthropometry/range_of_motion.csv (Turmell-Bot section 3)


@dataclasses.dataclass(frozen=True)
class Layout:
    """Geometry that fixes the cable robot (all mm, shank frame)."""

    tc: Axis
    st: Axis
    platform_z_mm: float
    robot_platform_radius_mm: float
    robot_base_radius_mm: float
    perpendicular_tc_foot: np.ndarray
    perpendicular_st_foot: np.ndarray
    pivot_base: np.ndarray
    pivot_platform: np.ndarray
    gamma12_rad: float
    gamma21_rad: float
    cable_directions: np.ndarray  # (2, 3): d1, d2
    platform_anchors: np.ndarray  # (4, 3)
    base_anchors: np.ndarray  # (4, 3)

    @property
    def common_perpendicular_length_mm(self):
        return float(np.linalg.norm(self.perpendicular_st_foot - self.perpendicular_tc_foot))

    def anchor_angles_deg(self, about="origin"):
        """(platform, base) anchor angles, atan2 about the frame origin (eq. 49) or the pivot."""
        cp = self.pivot_platform[:2] if about == "pivot" else np.zeros(2)
        cb = self.pivot_base[:2] if about == "pivot" else np.zeros(2)
        p = self.platform_anchors[:, :2] - cp
        b = self.base_anchors[:, :2] - cb
        return np.degrees(np.arctan2(p[:, 1], p[:, 0])), np.degrees(np.arctan2(b[:, 1], b[:, 0]))

    def mirrored(self):
        M = MIRROR
        return dataclasses.replace(
            self, tc=self.tc.mirrored(), st=self.st.mirrored(),
            perpendicular_tc_foot=M @ self.perpendicular_tc_foot, perpendicular_st_foot=M @ self.perpendicular_st_foot,
            pivot_base=M @ self.pivot_base, pivot_platform=M @ self.pivot_platform,
            cable_directions=self.cable_directions @ M, platform_anchors=self.platform_anchors @ M,
            base_anchors=self.base_anchors @ M)

    # -- kinematics (eqs. 50-51) --------------------------------------------------------------
    def platform_anchor_positions(self, theta1_rad, theta2_rad):
        """(n, 4, 3) platform anchors moved by the PoE."""
        return chain.points_fast(self.tc.twist, self.st.twist, self.platform_anchors, theta1_rad, theta2_rad)

    def cable_lengths(self, theta1_rad, theta2_rad):
        """(n, 4) cable lengths ``|g(theta) ap_i - ab_i|`` (eq. 51)."""
        t1 = np.atleast_1d(np.asarray(theta1_rad, float))
        t2 = np.atleast_1d(np.asarray(theta2_rad, float))
        P = self.platform_anchor_positions(t1, t2)
        return screws.norm3(P - self.base_anchors)

    def spatial_twists(self, theta1_rad, theta2_rad):
        """(n, 2, 6) spatial twists of TC and ST at the pose: ``xi1`` and ``Ad_{exp(xi1 t1)} xi2``."""
        t1 = np.atleast_1d(np.asarray(theta1_rad, float))
        T1 = screws.exp_twist(self.tc.omega, self.tc.nu, t1)
        xi2 = screws.adjoint(T1, self.st.twist)
        xi1 = np.broadcast_to(self.tc.twist, xi2.shape)
        return np.stack([xi1, xi2], 1)

    def cable_wrenches(self, theta1_rad, theta2_rad):
        """(n, 4, 6) unit wrenches ``(f, p x f)`` of the cables on the platform, f toward the base
        (:func:`designtool.mechanism.statics.cable_wrenches`)."""
        P = self.platform_anchor_positions(np.atleast_1d(theta1_rad), np.atleast_1d(theta2_rad))
        return cable_wrenches(np.broadcast_to(self.base_anchors, P.shape), P)

    def moment_arms(self, theta1_rad, theta2_rad):
        """(n, 4, 2) reciprocal products ``$_cable o xi_joint``: the moment (N*mm per N of tension)
        each cable exerts about TC and ST. Equals ``-dL/dtheta`` (see :meth:`length_jacobian`)."""
        W = self.cable_wrenches(theta1_rad, theta2_rad)
        X = self.spatial_twists(theta1_rad, theta2_rad)
        return screws.reciprocal_product(W[:, :, None, :], X[:, None, :, :])

    def length_jacobian(self, theta1_rad, theta2_rad):
        """(n, 4, 2) cable velocity map ``dL_i/dtheta_j`` (mm/rad) = ``-(moment arm)``."""
        return -self.moment_arms(theta1_rad, theta2_rad)

    def kinematics(self, theta1_rad, theta2_rad) -> PoseKinematics:
        """The chain at n poses with each quantity computed once (the arithmetic of the methods above, so the
        same numbers): a design reads its lengths, moment arms, structure matrices and clearance from one."""
        t1 = np.atleast_1d(np.asarray(theta1_rad, float))
        t2 = np.atleast_1d(np.asarray(theta2_rad, float))
        P = self.platform_anchor_positions(t1, t2)
        W = cable_wrenches(np.broadcast_to(self.base_anchors, P.shape), P)
        X = self.spatial_twists(t1, t2)
        return PoseKinematics(t1, t2, P, W, X, screws.reciprocal_product(W[:, :, None, :], X[:, None, :, :]),
                              screws.norm3(P - self.base_anchors))


@dataclasses.dataclass(frozen=True)
class PoseKinematics:
    """A layout at n poses (:meth:`Layout.kinematics`), radians and mm."""

    theta1_rad: np.ndarray  # (n,)
    theta2_rad: np.ndarray
    anchors: np.ndarray  # (n, 4, 3) platform anchors moved by the PoE
    wrenches: np.ndarray  # (n, 4, 6) unit cable wrenches
    twists: np.ndarray  # (n, 2, 6) spatial twists of TC and ST
    moments: np.ndarray  # (n, 4, 2) moment arms (N*mm per N), :meth:`Layout.moment_arms`
    lengths: np.ndarray  # (n, 4) cable lengths, :meth:`Layout.cable_lengths`

    @property
    def structure(self):
        """(n, 2, 4) structure matrix ``xi_j o $_i`` (:func:`designtool.mechanism.sweeps.structure`: the same
        reciprocal products, so the same numbers), C-contiguous."""
        return np.ascontiguousarray(np.swapaxes(self.moments, -1, -2))


def synthesize_layout(tc: Axis, st: Axis, platform_z_mm, sensor_platform_radius_mm, sensor_base_radius_mm,
                      side="right") -> Layout:
    """Cable layout from any two axes given in the frame of a ``side`` foot (eqs. 33-49).

    Input checks: ``tc``, ``st`` are :class:`Axis`; ``platform_z_mm`` < 0 (the platform is below the
    base plane z = 0); radii > 0; the projected axes must meet inside the robot platform ring (nearly
    parallel axes put the pivot metres away)."""
    inputs.one_of("side", side, ("right", "left"))
    for name, ax in (("tc", tc), ("st", st)):
        if not isinstance(ax, Axis):
            raise ValueError(f"{name}: must be an Axis, got {type(ax).__name__}")
    platform_z_mm = inputs.in_range("platform_z_mm", platform_z_mm, -5000, 0, hi_open=True, unit="mm")
    sensor_platform_radius_mm = inputs.in_range("sensor_platform_radius_mm", sensor_platform_radius_mm, 0, 5000,
                                                lo_open=True, unit="mm")
    sensor_base_radius_mm = inputs.in_range("sensor_base_radius_mm", sensor_base_radius_mm, 0, 5000, lo_open=True,
                                            unit="mm")
    if side == "left":
        return synthesize_layout(tc.mirrored(), st.mirrored(), platform_z_mm, sensor_platform_radius_mm,
                                 sensor_base_radius_mm, "right").mirrored()
    _, _, f1, f2 = screws.common_perpendicular(tc.point, tc.omega, st.point, st.omega)
    w1, w2 = tc.omega, st.omega
    for name, w in (("talocrural", w1), ("subtalar", w2)):
        if np.hypot(w[0], w[1]) < 1e-6:
            raise ValueError(f"axes.{name}: the axis is normal to the base plane; its projection is a point (no pivot)")
    cross = w1[0] * w2[1] - w1[1] * w2[0]
    if abs(cross) < 1e-6 * np.hypot(*w1[:2]) * np.hypot(*w2[:2]):
        raise ValueError("axes: the projected talocrural and subtalar axes are parallel (no pivot)")
    xp, yp = _kernels.projected_intersection_xy(f1[0], f1[1], w1[0], w1[1], f2[0], f2[1], w2[0], w2[1])
    if not np.hypot(xp, yp) < ROBOT_RADIUS_FACTOR * sensor_platform_radius_mm:
        raise ValueError(f"axes: the projected talocrural and subtalar axes meet {np.hypot(xp, yp):.4g} mm from the "
                         f"shank axis, outside the robot platform ring (r = "
                         f"{ROBOT_RADIUS_FACTOR * sensor_platform_radius_mm:.4g} mm): axes nearly parallel?")
    pivot_b = np.array([xp, yp, 0.0])
    pivot_p = np.array([xp, yp, platform_z_mm])
    z = np.array([0.0, 0.0, 1.0])
    n1, n2 = screws.cross3(w1, z), screws.cross3(w2, z)
    g12, g21 = (float(v) for v in _kernels.half_angles(*w1, *w2))
    d1 = rz(-g12) @ n1
    d2 = rz(-g21) @ n2
    rp = ROBOT_RADIUS_FACTOR * sensor_platform_radius_mm
    rb = ROBOT_RADIUS_FACTOR * sensor_base_radius_mm
    plat, base = [], []
    for d in (d1, d2):
        for centre, r, out in ((pivot_p, rp, plat), (pivot_b, rb, base)):
            tm, tp, disc = _kernels.circle_cut(centre[0], centre[1], d[0], d[1], centre[0], centre[1], r)
            if not disc > 0:
                raise ValueError("anchors: a cable-plane line misses its circle (no anchor)")
            pts = [centre + t * np.array([d[0], d[1], 0.0]) for t in (tm, tp)]
            pts.sort(key=lambda q: -q[1])  # the odd cable takes the cut with the larger y
            out.extend(pts)
    return Layout(tc, st, float(platform_z_mm), rp, rb, f1, f2, pivot_b, pivot_p, g12, g21,
                  np.stack([d1, d2]), np.array(plat), np.array(base))


def layout_for(model: AnkleModel) -> Layout:
    s = model.sensor
    return synthesize_layout(model.tc, model.st, s.platform_z_mm, s.platform_radius_mm, s.base_radius_mm,
                             model.patient.side)


def rom_grid(rom_deg, n=GRID_N):
    """Flattened (theta1, theta2) grid in radians over the range of motion (deg)."""
    rom_deg = check_rom(rom_deg)
    n = inputs.integer("n", n, 2, 1001)
    t1 = np.radians(np.linspace(*rom_deg["talocrural"], n))
    t2 = np.radians(np.linspace(*rom_deg["subtalar"], n))
    T1, T2 = np.meshgrid(t1, t2, indexing="ij")
    return T1.ravel(), T2.ravel()


def check_rom(rom_deg):
    """Range of motion (deg) as ``{joint: (lo, hi)}`` with -90 <= lo < hi <= 90 (input check)."""
    if not hasattr(rom_deg, "get"):
        raise ValueError(f"rom_deg: must map talocrural and subtalar to (lo, hi) in deg, got {type(rom_deg).__name__}")
    out = {}
    for k in ("talocrural", "subtalar"):
        v = rom_deg.get(k)
        if not isinstance(v, (list, tuple, np.ndarray)) or len(v) != 2:
            raise ValueError(f"rom_deg.{k}: must be (lo, hi) in deg, got {v!r}")
        lo, hi = v
        lo = inputs.in_range(f"rom_deg.{k} lo", lo, -90, 90, unit="deg")
        hi = inputs.in_range(f"rom_deg.{k} hi", hi, -90, 90, unit="deg")
        if not lo < hi:
            raise ValueError(f"rom_deg.{k}: lo ({lo:g}) must be below hi ({hi:g}); allowed -90 <= lo < hi <= 90 deg")
        out[k] = (lo, hi)
    return out


def antagonism(moments, tol_mm=SINGULAR_TOL_MM):
    """Sign pattern per pose and joint: (pushers, pullers, singular cables).

    ``moments`` (n, 4, 2). A joint is antagonistic at a pose when some cable turns it each way with a
    moment arm above ``tol_mm``; a cable whose |arm| is below ``tol_mm`` is flagged coplanar.
    Returns dict of boolean arrays ``antagonistic`` (n, 2) and ``singular`` (n, 4, 2).
    """
    m = np.asarray(moments)
    singular = np.abs(m) < tol_mm
    pos = np.any(m >= tol_mm, axis=1)
    neg = np.any(m <= -tol_mm, axis=1)
    return {"antagonistic": pos & neg, "singular": singular, "sign": np.sign(np.where(singular, 0, m)).astype(int)}


def calibration_model(height_mm=1753.0, turn_deg=45.0, Q=5.0):
    """Perpendicular-axes calibration model (Turmell-Bot Fig. 9; docs/reference_method.md).

    TC along y through (0, 0, -0.046H), ST along x through (0, 0, -(0.046H + Q)), platform plane
    z = -(0.046H + ankle_height H), anchors at 0, 90, 180, 270 deg on the robot radii (robot factor x
    sensor radii from the foot width), turned by ``turn_deg``.
    """
    H = height_mm
    prop = anthropometry.load_proportions()
    zt = -ANKLE_DEPTH_FACTOR * H
    tc = Axis.from_point_direction([0, 0, zt], [0, 1.0, 0])
    st = Axis.from_point_direction([0, 0, zt - Q], [1.0, 0, 0])
    rp = ROBOT_RADIUS_FACTOR * SENSOR_PLATFORM_FACTOR * prop.foot_width * H
    rb = SENSOR_BASE_FACTOR * rp
    zp = -(ANKLE_DEPTH_FACTOR + prop.ankle_height) * H
    ang = np.radians(np.array([0.0, 180.0, 90.0, 270.0]) + turn_deg)
    ring = np.stack([np.cos(ang), np.sin(ang), np.zeros(4)], -1)
    plat = rp * ring + [0, 0, zp]
    base = rb * ring
    z0 = np.zeros(3)
    return Layout(tc, st, zp, rp, rb, np.array([0, 0, zt]), np.array([0, 0, zt - Q]), z0, np.array([0, 0, zp]),
                  np.pi / 4, np.pi / 4, np.zeros((2, 3)), plat, base)
