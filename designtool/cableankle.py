"""CABLEankle (S-4SPS around a spherical ankle), Russo & Ceccarelli 2020, and motion-mode simulation.

Pose ``x = (alpha, beta, gamma)`` with ``R = Rz(alpha) Ry(beta) Rx(gamma)`` (eq. A2); cable lengths
``l_i = |R f_i - s_i|`` (eq. 3); velocity map ``l_dot_i = (R f_i x u_i) . omega`` (eq. 4 / A3) with
``u_i = (R f_i - s_i)/l_i`` and the angular velocity ``omega = E(x) x_dot``. Statics with the joint
reaction (eq. 9) and force closure (eq. 11) come from :mod:`designtool.statics`.

Geometry: the paper's Table 4 is garbled. ``RECONSTRUCTED`` is one reading of it (DESIGN.md):
s1..s4 = (20, 30, 50), (-20, 30, 50), (20, -30, 50), (-20, -30, 50); f1 = (80, 75, -40),
f2 = (0, 60, -40), f3 = (10, -60, -40); f4 is unreadable and taken as (80, -75, -40), the mirror
of f1 (our assumption). It does not reproduce the paper's 46 mm / 5 mm figures; everything built on
it is labelled "reconstructed". Any geometry may be passed instead.

Motion modes (section 3): dorsi/plantar flexion beta -50..20, inversion/eversion gamma -12..12,
abduction/adduction alpha -10..10 deg, each swept in 5.0 s. Motor power (eq. 12):
``P_i = tau_i omega_i`` with ``tau_i = T_i D/2`` and ``omega_i = l_dot_i / (D/2)``, so
``P_i = -T_i l_dot_i`` (positive while the motor reels in under tension); the paper writes
"tension times pulley diameter" for the torque, we use the radius (the physical lever arm) and note
that the power does not depend on it. Total power sums ``|P_i|`` (no regeneration).

Documented defaults (the paper does not give them): foot mass 1.00 kg (paper), foot centre of mass
(40, 0, -40) mm in the foot frame, gravity along -z of the shank (sitting, leg in the air), pulley
diameter 20 mm, battery 10,000 mAh (paper) at 3.7 V nominal (a Li-ion cell pack; with the paper's
20 W this is the paper's "about two hours").
"""
from __future__ import annotations

import dataclasses

import numpy as np

from . import screws, statics, validate

DEFAULT_MASS_KG = 1.00
DEFAULT_COM_MM = (40.0, 0.0, -40.0)
DEFAULT_PULLEY_MM = 20.0
DEFAULT_BATTERY_MAH = 10000.0
DEFAULT_BATTERY_V = 3.7
MODE_DURATION_S = 5.0
LENGTH_LIMITS_MM = (20.0, 200.0)
CABLEANKLE_MODES = {"dfpf": ("beta", (-50.0, 20.0)), "inev": ("gamma", (-12.0, 12.0)), "abad": ("alpha", (-10.0, 10.0))}
PAPER_FIGURES = {"max_length_change_mm": 46.0, "min_length_change_mm": 5.0, "max_tension_n": 90.0,
                 "max_ankle_load_n": 60.0, "max_total_power_w": 20.0, "battery_hours": 2.0}


@dataclasses.dataclass(frozen=True)
class Geometry:
    name: str
    shank_points: np.ndarray  # s_i (4, 3) in S
    foot_points: np.ndarray  # f_i (4, 3) in F
    reconstructed: bool

    def validated(self):
        s = validate.finite("geometry.shank_points", self.shank_points)
        f = validate.finite("geometry.foot_points", self.foot_points)
        if s.shape != f.shape or s.ndim != 2 or s.shape[1] != 3 or s.shape[0] < 2:
            raise ValueError(f"geometry: shank and foot points must both be (n, 3), got {s.shape} and {f.shape}")
        return self


RECONSTRUCTED = Geometry(
    "CABLEankle Table 4 (reconstructed)",
    np.array([[20.0, 30, 50], [-20, 30, 50], [20, -30, 50], [-20, -30, 50]]),
    np.array([[80.0, 75, -40], [0, 60, -40], [10, -60, -40], [80, -75, -40]]),
    True)


def rotation(alpha, beta, gamma):
    """``Rz(alpha) Ry(beta) Rx(gamma)`` (eq. A2), vectorized, radians."""
    a, b, g = (np.asarray(v, float) for v in (alpha, beta, gamma))
    ca, sa, cb, sb, cg, sg = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(g), np.sin(g)
    R = np.stack([
        np.stack([ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg], -1),
        np.stack([sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg], -1),
        np.stack([-sb, cb * sg, cb * cg], -1)], -2)
    return R


def euler_rate_map(alpha, beta, gamma):
    """E (..., 3, 3) with ``omega = E [alpha_dot, beta_dot, gamma_dot]`` for Rz Ry Rx."""
    a, b = np.asarray(alpha, float), np.asarray(beta, float)
    z = np.broadcast_to(np.array([0.0, 0.0, 1.0]), a.shape + (3,))
    y = np.stack([-np.sin(a), np.cos(a), np.zeros_like(a)], -1)
    x = np.stack([np.cos(a) * np.cos(b), np.sin(a) * np.cos(b), -np.sin(b)], -1)
    return np.stack([z, y, x], -1)


def _pose(x_rad):
    x = validate.finite("pose", x_rad)
    if x.shape[-1] != 3:
        raise ValueError(f"pose: must end in (alpha, beta, gamma), got shape {x.shape}")
    return x.reshape(-1, 3)


def foot_points_at(geom, x_rad):
    x = _pose(x_rad)
    R = rotation(x[:, 0], x[:, 1], x[:, 2])
    return np.einsum("nij,kj->nki", R, geom.foot_points)


def lengths(geom, x_rad):
    """Cable lengths (n, 4) (eq. 3)."""
    return np.linalg.norm(foot_points_at(geom, x_rad) - geom.shank_points, axis=-1)


def velocity_map(geom, x_rad, euler_rates=True):
    """(n, 4, 3) map from Euler-angle rates (or the angular velocity) to cable speeds (eq. 4)."""
    x = _pose(x_rad)
    P = foot_points_at(geom, x)
    d = P - geom.shank_points
    u = d / np.linalg.norm(d, axis=-1, keepdims=True)
    J = np.cross(P, u)  # rows (R f_i x u_i)^T
    if euler_rates:
        J = J @ euler_rate_map(x[:, 0], x[:, 1], x[:, 2])
    return J


def structure(geom, x_rad, centre=(0.0, 0.0, 0.0)):
    """(n, 3, 4) structure matrix about the spherical joint: the paper's A^T (moments of unit tensions)."""
    P = foot_points_at(geom, x_rad)
    W = statics.cable_wrenches(np.broadcast_to(geom.shank_points, P.shape), P)
    return statics.structure_matrix(W, statics.spherical_twists(centre)), W


@dataclasses.dataclass(frozen=True)
class ModeResult:
    """One motion-mode sweep: arrays over samples, units in the names."""

    mode: str
    time_s: np.ndarray
    pose_deg: np.ndarray  # (n, k) joint coordinates
    lengths_mm: np.ndarray  # (n, 4)
    speeds_mm_s: np.ndarray
    tensions_n: np.ndarray
    feasible: np.ndarray
    joint_force_n: np.ndarray  # (n, 3) reaction force on the foot
    joint_moment_nmm: np.ndarray  # (n, 3) reaction moment about the origin
    motor_torque_nm: np.ndarray
    motor_speed_rad_s: np.ndarray
    power_w: np.ndarray  # (n, 4) signed, positive = motor works
    total_power_w: np.ndarray
    residual: np.ndarray

    def maxima(self):
        return {"length_change_mm": (self.lengths_mm.max(0) - self.lengths_mm.min(0)).tolist(),
                "max_tension_n": float(np.nanmax(self.tensions_n)), "min_tension_n": float(np.nanmin(self.tensions_n)),
                "max_joint_force_n": float(np.nanmax(np.linalg.norm(self.joint_force_n, axis=-1))),
                "max_total_power_w": float(np.nanmax(self.total_power_w)),
                "mean_total_power_w": float(np.nanmean(self.total_power_w)),
                "max_residual": float(np.nanmax(self.residual)), "all_feasible": bool(self.feasible.all())}

    def to_json(self, pose_names):
        samples = []
        for k in range(len(self.time_s)):
            samples.append({"time_s": float(self.time_s[k]), "pose_deg": dict(zip(pose_names, self.pose_deg[k].tolist())),
                            "cable_length_mm": self.lengths_mm[k].tolist(), "cable_speed_mm_s": self.speeds_mm_s[k].tolist(),
                            "tension_n": None if not self.feasible[k] else self.tensions_n[k].tolist(),
                            "feasible": bool(self.feasible[k]),
                            "joint_force_n": self.joint_force_n[k].tolist(), "joint_moment_nmm": self.joint_moment_nmm[k].tolist(),
                            "motor_torque_nm": self.motor_torque_nm[k].tolist(), "power_w": self.power_w[k].tolist(),
                            "total_power_w": float(self.total_power_w[k])})
        return {"mode": self.mode, "maxima": self.maxima(), "samples": samples}


def battery_hours(mean_power_w, capacity_mah=DEFAULT_BATTERY_MAH, voltage_v=DEFAULT_BATTERY_V):
    cap = validate.in_range("battery_mah", capacity_mah, 0, 1e7, lo_open=True)
    v = validate.in_range("battery_v", voltage_v, 0, 1000, lo_open=True)
    return cap / 1000.0 * v / mean_power_w if mean_power_w > 0 else float("inf")


def simulate_mode(mode, geom=RECONSTRUCTED, samples=101, mass_kg=DEFAULT_MASS_KG, com_mm=DEFAULT_COM_MM,
                  gravity_dir=(0.0, 0.0, -1.0), pulley_mm=DEFAULT_PULLEY_MM, t_min=statics.DEFAULT_T_MIN_N,
                  t_max=statics.DEFAULT_T_MAX_N, objective="min-norm", duration_s=MODE_DURATION_S):
    """Sweep one CABLEankle motion mode in ``duration_s`` (section 3)."""
    validate.one_of("mode", mode, tuple(CABLEANKLE_MODES))
    geom.validated()
    samples = int(validate.in_range("samples", samples, 2, 100000))
    coord, (lo, hi) = CABLEANKLE_MODES[mode]
    k = ("alpha", "beta", "gamma").index(coord)
    time_s = np.linspace(0, duration_s, samples)
    rate = np.radians(hi - lo) / duration_s
    x = np.zeros((samples, 3))
    x[:, k] = np.radians(np.linspace(lo, hi, samples))
    xdot = np.zeros(3)
    xdot[k] = rate
    L = lengths(geom, x)
    Ldot = velocity_map(geom, x) @ xdot
    A, W = structure(geom, x)
    com = foot_points_at(Geometry("com", np.zeros((1, 3)), np.asarray(com_mm, float)[None], False), x)[:, 0]
    wext = statics.gravity_wrench(mass_kg, com, gravity_dir)
    return finish_sweep(mode, time_s, np.degrees(x), L, Ldot, A, W, wext, statics.spherical_twists(), t_min, t_max,
                   objective, pulley_mm)


def finish_sweep(mode, time_s, pose_deg, L, Ldot, A, W, wext, twists, t_min, t_max, objective, pulley_mm):
    """Shared tail of a sweep (both mechanisms): tensions (eq. 9), joint reaction, motor torque,
    speed and power (eq. 12) from the lengths, speeds, structure matrices and external wrenches."""
    pulley_mm = validate.in_range("pulley_mm", pulley_mm, 0, 1000, lo_open=True, unit="mm")
    X = np.broadcast_to(twists, (len(time_s),) + np.shape(twists)[-2:])
    b = screws.reciprocal_product(X, wext[:, None, :])
    r = statics.solve_tensions(A, b, t_min, t_max, objective)
    T = r.tensions
    Tz = np.nan_to_num(T)
    joint = -(np.einsum("ni,nij->nj", Tz, W) + wext)
    radius_m = pulley_mm / 2000.0
    torque = T * radius_m
    speed = Ldot / (pulley_mm / 2.0)
    power = -T * Ldot / 1000.0  # N * mm/s -> W
    total = np.nansum(np.abs(power), -1)
    return ModeResult(mode, time_s, pose_deg, L, Ldot, T, r.feasible, joint[:, :3], joint[:, 3:], torque, speed,
                      power, total, r.residual)


def workspace(geom=RECONSTRUCTED, alpha_deg=(0.0,), beta_deg=np.linspace(-50, 20, 36), gamma_deg=np.linspace(-12, 12, 25),
              mass_kg=DEFAULT_MASS_KG, com_mm=DEFAULT_COM_MM, gravity_dir=(0.0, 0.0, -1.0),
              t_min=statics.DEFAULT_T_MIN_N, t_max=statics.DEFAULT_T_MAX_N):
    """Force closure, tension extremes under the foot's weight and capacity margin (N*mm) over a
    grid of poses (deg), arrays shaped (len(alpha), len(beta), len(gamma))."""
    geom.validated()
    a, b, g = np.meshgrid(np.radians(alpha_deg), np.radians(beta_deg), np.radians(gamma_deg), indexing="ij")
    x = np.stack([a.ravel(), b.ravel(), g.ravel()], -1)
    A, W = structure(geom, x)
    com = foot_points_at(Geometry("com", np.zeros((1, 3)), np.asarray(com_mm, float)[None], False), x)[:, 0]
    w = statics.gravity_wrench(mass_kg, com, gravity_dir)
    bvec = screws.reciprocal_product(statics.spherical_twists()[None], w[:, None, :])
    r = statics.solve_tensions(A, bvec, t_min, t_max, "min-norm")
    shape = a.shape
    return {"force_closure": statics.force_closure_exact(A).reshape(shape),
            "max_tension_n": np.nanmax(r.tensions, -1).reshape(shape) if r.feasible.any() else np.full(shape, np.nan),
            "min_tension_n": np.nanmin(np.where(r.feasible[:, None], r.tensions, np.nan), -1).reshape(shape),
            "feasible": r.feasible.reshape(shape),
            "capacity_margin_nmm": statics.capacity_margin(A, t_min, t_max).reshape(shape)}
