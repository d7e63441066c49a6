"""Vectorized synthesis and design checks over many patients and poses at once (the batch variant of
:func:`designtool.design.pipeline.build_design`'s kinematic checks; used by population sizing and the
optimiser; a test re-checks sampled verdicts with ``build_design``)."""
from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from ..core import _kernels, screws
from ..mechanism import actuation as _actuation, envelope as _envelope
from ..patient.population import Patients

_EXACT_POSES = 4096  # poses per batch of motor_capacity's exact tension distributions (memory: ~40 MB)
POPULATION_GRID_N = 11  # default ROM grid (n x n) of population runs; the design default is synthesis.GRID_N


def patient_axes(patients: Patients, prop):
    """Right-foot-frame axes of every patient (a left foot is evaluated as its right twin: the
    design of a left foot is the mirror of its twin's, snapping included, so every check agrees)."""
    a, b, c, d = (np.radians(x) for x in (patients.tc_transverse_deg, patients.tc_leg_deg,
                                          patients.st_inclination_deg, patients.st_medial_deviation_deg))
    # w_TC = Rz(-a) Rx(-b) z, w_ST = Ry(-c) Rz(-d) x (patient.ankle.axis_directions), in closed form
    w1 = np.stack([np.sin(a) * np.sin(b), np.cos(a) * np.sin(b), np.cos(b)], -1)
    w2 = np.stack([np.cos(c) * np.cos(d), -np.sin(d), np.sin(c) * np.cos(d)], -1)
    H = patients.height_mm
    ds = (prop.knee_height - prop.ankle_height) * H / 4.0
    zero = np.zeros_like(H)
    r1 = np.stack([zero, zero, -ds], -1)
    phi = np.radians(90.0 - patients.st_inclination_deg)
    r2 = r1 + patients.st_offset_mm[:, None] * np.stack([np.cos(phi), zero, -np.sin(phi)], -1)
    zp = -(ds + prop.ankle_height * H)
    return w1, w2, r1, r2, zp


def anchors(w1, w2, r1, r2, zp, rp, rb, step_deg):
    """Pivot and snapped anchors (eqs. 33-49 with the generated kernels, vectorized over patients)."""
    n = w1.shape[0]
    # common perpendicular feet (core.screws.common_perpendicular, vectorized)
    cc = np.einsum("ij,ij->i", w1, w2)
    den = 1.0 - cc * cc
    if np.any(den < 1e-12):
        raise ValueError("axes: a virtual patient has parallel talocrural and subtalar axes")
    dd = r2 - r1
    du1, du2 = np.einsum("ij,ij->i", dd, w1), np.einsum("ij,ij->i", dd, w2)
    f1 = r1 + ((du1 - cc * du2) / den)[:, None] * w1
    f2 = r2 + ((cc * du1 - du2) / den)[:, None] * w2
    xp, yp = _kernels.projected_intersection_xy(f1[:, 0], f1[:, 1], w1[:, 0], w1[:, 1],
                                                f2[:, 0], f2[:, 1], w2[:, 0], w2[:, 1])
    g12, g21 = _kernels.half_angles(w1[:, 0], w1[:, 1], w1[:, 2], w2[:, 0], w2[:, 1], w2[:, 2])
    angles = []
    for w, g in ((w1, g12), (w2, g21)):
        nx, ny = w[:, 1], -w[:, 0]  # n = omega x z
        dx = np.cos(-g) * nx - np.sin(-g) * ny
        dy = np.sin(-g) * nx + np.cos(-g) * ny
        up = np.arctan2(dy, dx)
        down = np.arctan2(-dy, -dx)
        first = dy >= 0  # the odd cable takes the cut with the larger y
        angles += [np.where(first, up, down), np.where(first, down, up)]
    ang = np.stack(angles, -1)  # (n, 4) anchor angles about the pivot
    if step_deg:
        s = np.radians(step_deg)
        ang = s * np.round(ang / s)
    cu, su = np.cos(ang), np.sin(ang)
    P0 = np.stack([xp[:, None] + rp * cu, yp[:, None] + rp * su, np.broadcast_to(zp[:, None], (n, 4))], -1)
    B = np.stack([xp[:, None] + rb * cu, yp[:, None] + rb * su, np.zeros((n, 4))], -1)
    return P0, B


@dataclasses.dataclass(frozen=True)
class MotorSpec:
    """What :func:`kinematic_checks` needs for ``motor_capacity`` (``pipeline.motor_check``): the candidate motors,
    the peak derating (a motor without a measured curve), the factor tension -> drum torque (capstan x pulley
    radius, N*m per N), |moment arm| -> drum speed (rpm per mm) and t_max (N)."""

    motors: tuple
    derating: float
    torque_per_n: float
    rpm_per_mm: float
    t_max_n: float


def motor_spec(options, printed=False):
    """The :class:`MotorSpec` of a design's options; ``printed``: only the motors a printed actuator unit holds
    (``actuation.printed_motor_candidates``: the optimiser's rule)."""
    o = options.actuation.checked()
    pick = _actuation.printed_motor_candidates if printed else _actuation.motor_candidates
    return MotorSpec(tuple(pick(o.motor)), float(o.motor_peak_derating),
                     o.capstan_factor * o.pulley_mm / 2000.0,
                     np.radians(o.joint_speed_deg_s) / (o.pulley_mm / 2.0) * 60.0 / (2 * np.pi), float(o.t_max_n))


def motor_verdicts(spec, rms_n, peak_n, arm_mm, pose_peak_n=None, pose_arm_mm=None):
    """``motor_capacity`` per patient from the largest per-cable RMS and peak tension (N) and the largest
    |moment arm| (mm), and per pose (m, G) its largest tension and |moment arm| (the speed rule pose by pose):
    some motor fits by ``actuation.motor_fits`` (the one rule of ``choose_motor``); (passed, peak torque demand N*m)."""
    tq, tr, sp = spec.torque_per_n * peak_n, spec.torque_per_n * rms_n, spec.rpm_per_mm * arm_mm
    ptq = None if pose_peak_n is None else spec.torque_per_n * np.asarray(pose_peak_n, float)
    psp = None if pose_arm_mm is None else spec.rpm_per_mm * np.asarray(pose_arm_mm, float)
    ok = np.zeros(np.shape(tq), bool)
    for m in spec.motors:
        r_ok, p_ok, s_ok, _ = _actuation.motor_fits(m, tr, tq, sp, spec.derating, ptq, psp)
        ok |= r_ok & p_ok & s_ok
    fin = np.isfinite(tq) & np.isfinite(tr) & np.isfinite(sp)
    return ok & fin, tq


def motor_rated_cap(spec, peak_n, arm_mm, pose_peak_n, pose_arm_mm):
    """The RMS side of :func:`motor_verdicts` factored out: per patient the largest rated torque (N*m) among the
    motors whose peak and pose-by-pose speed rules (``actuation.motor_fits``) pass, -inf where none, and
    whether the peak torque and speed are finite. Some motor fits iff ``torque_per_n x rms <= cap`` (the same
    comparisons as ``motor_verdicts``: rated >= RMS for one of those motors), so the verdicts of several RMS
    bounds cost one pass over the motors, each on the patients no stronger-rated motor passed. Patients (m,),
    poses (m, G)."""
    tq, sp = spec.torque_per_n * np.asarray(peak_n, float), spec.rpm_per_mm * np.asarray(arm_mm, float)
    ptq, psp = spec.torque_per_n * np.asarray(pose_peak_n, float), spec.rpm_per_mm * np.asarray(pose_arm_mm, float)
    cap = np.full(tq.shape, -np.inf)
    todo = np.arange(tq.size)  # (m,) patients, poses (m, G); the strongest rated first: its pass is the largest
    for m in sorted(spec.motors, key=lambda m: -m.rated_torque_nm):
        if not todo.size:
            break
        _, p_ok, s_ok, _ = _actuation.motor_fits(m, 0.0, tq[todo], sp[todo], spec.derating, ptq[todo], psp[todo])
        hit = p_ok & s_ok
        cap[todo[hit]] = m.rated_torque_nm
        todo = todo[~hit]
    return cap, tq, np.isfinite(tq) & np.isfinite(sp)


def _capped(spec, cap, fin, rms_n):
    """:func:`motor_verdicts` from :func:`motor_rated_cap` at one RMS (N)."""
    tr = spec.torque_per_n * rms_n
    with np.errstate(invalid="ignore"):
        return (cap >= tr) & fin & np.isfinite(tr)


def motor_capacity(spec, A, bg, pose_peak, pose_finite, corners, t_min, geometric_ok=None, pose_arm=None):
    """(passed, peak torque N*m) per patient; A (m, G, 2, 4), bg (m, G, 2), pose_peak / pose_finite (m, G) over
    the box (required and largest finite). Where every pose is held, the largest per-cable RMS lies between
    max(t_min, q / 2) and q, q^2 the mean over poses and corners of each corner's peak t*^2 (a tension is at
    most its corner's peak; the largest of four mean squares is at least their mean, and |T| >= t*); where a
    pose is not held, between t_min and the largest tension. A verdict those bounds leave open is computed
    exactly with the tension distribution of ``build_design`` (``envelope.hold_envelope``) where the fit depends
    on it (every pose held within t_max, force closure and no singularity); elsewhere the patient fails another
    check and the lower bound's verdict stands (docs/population.md)."""
    m, G = pose_peak.shape
    held = np.isfinite(pose_peak).all(1)
    fmax = pose_finite.max(1)
    pk = np.where(np.isfinite(fmax), fmax, np.nan)  # the largest tension of any held pose and corner
    pose_arm = np.abs(A).max(axis=(2, 3)) if pose_arm is None else pose_arm  # (m, G) the largest |moment arm|
    arm = pose_arm.max(1)
    pose_t = np.where(np.isfinite(pose_finite), pose_finite, np.nan)  # a pose held at no corner: the peak stands for it
    q = np.sqrt(np.mean(np.where(held[:, None], pose_peak, 0.0) ** 2, 1))  # the poses' peaks: a looser upper end
    cap, tq, fin = motor_rated_cap(spec, pk, arm, pose_t, pose_arm)  # the peak and speed rules, once
    first = _capped(spec, cap, fin, np.where(held, q, pk))
    # each corner's own peak only where the looser end does not decide and some motor could still fit (its peak and
    # speed rules pass and its rated torque covers t_min, the least RMS): elsewhere every bound's verdict is False
    rest = np.flatnonzero(held & ~first & _capped(spec, cap, fin, np.full(m, float(t_min))))
    from . import compiled

    # each corner's closed-form peak (the load shifted to the corner), the four on one zonotope per pose (called
    # with no patient too: the kernel is then compiled, or read from numba's cache, with the first block)
    q2 = np.empty(rest.size)
    compiled.corner_mean_squares(A[rest], bg[rest], np.require(corners, float, ("C", "W")), float(t_min), q2)
    q[rest] = np.sqrt(q2)
    q_hi = np.where(held, q, pk)  # a pose not held: its held corners' tensions are at most the largest
    hi = _capped(spec, cap, fin, q_hi)
    lo = _capped(spec, cap, fin, np.where(held, np.maximum(q / 2.0, t_min), t_min))
    ok = hi.copy()
    open_ = lo & ~hi
    # resolved exactly where the fit depends on it (every pose held within t_max, the geometry's checks
    # passing); elsewhere the patient fails another check and the lower bound's verdict stands
    need = open_ & held & (pk <= spec.t_max_n) & (True if geometric_ok is None else geometric_ok)
    ok[open_ & ~need] = lo[open_ & ~need]
    exact = np.flatnonzero(need)
    tc, st = corners[0]
    per = max(1, _EXACT_POSES // G)  # patients per batch of the exact distributions (memory bound)
    for s0 in range(0, exact.size, per):
        idx = exact[s0:s0 + per]  # every pose of these patients at once (hold_envelope is pose by pose)
        env = _envelope.hold_envelope(A[idx].reshape(-1, 2, 4), bg[idx].reshape(-1, 2), tc, st, t_min, spec.t_max_n)
        T = np.where(np.isfinite(env.peak_n)[..., None], env.tensions_n, np.nan).reshape(idx.size, G, -1, 4)
        some = np.isfinite(T).any(axis=(1, 2, 3))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a pose held at no corner (or no pose at all): NaN
            p_ = np.nanmax(T, axis=(1, 2, 3))
            r_ = np.nanmax(np.sqrt(np.nanmean(T ** 2, axis=(1, 2))), axis=1)  # per cable over poses x corners
            pt = np.nanmax(T, axis=(2, 3))
        v, t = motor_verdicts(spec, r_, p_, arm[idx], pt, pose_arm[idx])
        ok[idx], tq[idx] = np.where(some, v, False), np.where(some, t, np.nan)
    return ok, tq


def kinematic_checks(w1, w2, q1, q2, P0, B, zp, rs, T1, T2, load=None, motor=None):
    """Per patient over the grid T1 x T2: force-closure share, non-antagonistic count, strokes,
    smallest length and clearance. Platform points move by ``g = exp(xi1 t1) exp(xi2 t2)``:
    ``p -> q1 + R1 (q2 - q1 + R2 (p - q2))``; the moment of a cable about joint j is the reciprocal
    product ``$ o xi_j = omega_j . ((p - q_j) x f)`` (``f`` the unit cable direction). The body is the
    compiled :func:`designtool.design.compiled.pose_checks` (patient by patient, pose by pose). ``motor``
    (:func:`motor_spec`, with ``load``) adds ``motor_capacity`` (passed, peak torque demand N*m;
    :func:`motor_capacity`). ``load`` = (foot mass kg (m,), CoM at neutral (m, 3), gravity directions (m, 3),
    therapy corners (4, 2) N*mm, t_min N) adds the therapy envelope on the same structure matrix, gravity load
    ``xi_j o (F, c x F)`` of the moved CoM: the required peak tension over poses and corners and the largest
    finite one, as :func:`envelope.box_peak_tensions` gives them (the closed form of the peak of
    :func:`envelope.min_peak_tensions`; the kernel's scalar form of it)."""
    from . import compiled  # numba: imported by the commands that use it only

    m, n, G = w1.shape[0], P0.shape[1], T1.size * T2.size
    R1 = screws.rodrigues(w1[:, None, :], T1[None, :])  # (m, g1, 3, 3)
    R2 = screws.rodrigues(w2[:, None, :], T2[None, :])
    f = lambda a: np.require(a, float, ("C", "W"))  # noqa: E731  (one signature of the kernel: contiguous, writable)
    A, bg = np.empty((m, G, 2, n)), np.zeros((m, G, 2))
    pose_peak, pose_finite, pose_arm = np.empty((m, G)), np.empty((m, G)), np.empty((m, G))
    fc_all, fc_share, n_bad, stroke, lmin, clear = (np.empty(m, t) for t in (bool, float, np.int64, float, float, float))
    if load is None:
        mass, com, gdir, tc, st, t_min = np.zeros(m), np.zeros((m, 3)), np.zeros((m, 3)), 0.0, 0.0, 0.0
    else:
        mass, com, gdir, corners, t_min = load
        tc, st = (float(v) for v in corners[0])
    ok = compiled.pose_checks(f(R1), f(R2), f(w1), f(w2), f(q1), f(q2), f(P0), f(B), f(zp), f(rs), load is not None,
                          f(mass), f(com), f(np.broadcast_to(gdir, (m, 3))), tc, st, float(t_min),
                          A, bg, pose_peak, pose_finite, pose_arm, fc_all, fc_share, n_bad, stroke, lmin, clear)
    if not ok:  # as the structure's home, statics.force_closure_planar, refuses it
        raise ValueError("A: must be finite (contains NaN or infinity): a cable of no length or a NaN input")
    out = (fc_all, fc_share, n_bad, stroke, lmin, clear)
    if load is None:
        return out
    finite = pose_finite.max(1)
    out = out + (pose_peak.max(1), np.where(np.isfinite(finite), finite, np.nan))
    if motor is None:
        return out
    return out + motor_capacity(motor, A, bg, pose_peak, pose_finite, corners, t_min, fc_all & (n_bad == 0), pose_arm)
