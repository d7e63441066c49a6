"""Actuator and cable sizing of a Turmell-Bot design under its load case (docs/loads.md).

Per cable, from the min-peak tension distributions at every pose of the ROM grid and every corner
of the therapy box (:mod:`designtool.mechanism.envelope`; pose-corners weighted equally):

* sheath friction by the capstan equation ``T_motor = T_cable * exp(mu * wrap)``;
* motor torque ``tau = T_motor * D / 2`` (peak, RMS), D the pulley diameter;
* cable speed at the exercise joint speed ``omega`` about TC or about ST, ``v_ij = |dL_i/dtheta_j| omega``;
  motor speed ``v / (D / 2)`` (rpm); mechanical power ``T_motor * v`` (W);
* stroke ``max L - min L`` over the ROM grid, drum turns ``stroke / (pi D)``;
* cable choice: breaking strength >= safety factor x peak motor-side tension (thinnest that passes,
  or the named one checked).

Antagonistic stiffness about (TC, ST), cables as springs ``T_i = T0_i + k_i (L_i - L0_i)`` with
``k_i = EA / L_i``::

    K = A diag(k) A^T + sum_i T_i d2L_i/dtheta2      (A = -dL/dtheta, N*mm per N)

the elastic part (independent of the pretension while every cable is taut) and the geometric part
(proportional to the tensions), at the neutral pose with the tensions of the pretension (the
min-peak distribution of the weight with ``t_min = pretension``). The weight's own pose dependence
is not included.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import os
import pathlib
import warnings

import numpy as np

from ..core import inputs, screws
from ..patient import anthropometry
from . import drives, envelope, loads, statics, sweeps

from .cables import LBF_N, Cable, choose_cable, load_cables  # noqa: F401  (their home: cables; names kept here)


# -- motors ------------------------------------------------------------------------------------
DEFAULT_PEAK_DERATING = 0.5  # stated assumption, for a motor without a measured curve: half the stall torque (docs/actuation.md)
SUPPLY_MARGIN = 1.5  # stated assumption: supply rated 1.5 x the summed electrical peak
_TO_NM = {"N*m": 1.0, "kgf*cm": 0.0980665, "oz*in": 0.00706155}
MOTOR_COLUMNS = ("name", "maker", "model", "kind", "interface", "driver", "voltage_v", "stall_torque", "rated_torque",
                 "torque_unit", "stall_current_a", "no_load_speed_rpm", "mass_g", "gear_ratio", "counts_per_rev",
                 "mount", "price_usd", "assumptions", "source")


@dataclasses.dataclass(frozen=True)
class Motor:
    """One row of ``motors.csv`` in N*m, rpm, A, V, g; ``counts_per_rev`` are the position units per output
    revolution (the motor's own units of position)."""

    name: str
    maker: str
    model: str
    kind: str
    interface: str
    driver: str
    voltage_v: float
    stall_torque_nm: float
    rated_torque_nm: float
    stall_current_a: float
    no_load_speed_rpm: float
    mass_g: float
    gear_ratio: float
    counts_per_rev: int
    mount: str
    price_usd: float | None
    assumptions: str
    source: str
    curve: tuple = ()  # the maker's measured N-T curve, ((torque N*m, speed rpm), ...) from 0 (motor_curves.csv)
    curve_source: str = ""

    def __post_init__(self):
        object.__setattr__(self, "curve", tuple((float(t), float(n)) for t, n in self.curve))  # JSON lists too
        # the curve as arrays (torque, speed), made once: speed_at_rpm reads them at every sizing
        object.__setattr__(self, "_curve_arrays", np.array(self.curve).T if self.curve else None)

    def speed_at_rpm(self, torque_nm):
        """Speed at a torque: on the maker's measured curve, interpolated between its points, NaN (not held)
        beyond its last one; without a curve the line of a DC motor ``n0 (1 - tau / tau_stall)`` (0 beyond stall)."""
        tau = np.asarray(torque_nm, float)
        if not self.curve:
            return self.no_load_speed_rpm * np.maximum(0.0, 1.0 - tau / self.stall_torque_nm)
        t, n = self._curve_arrays
        with np.errstate(invalid="ignore"):
            return np.where(tau <= t[-1], np.interp(tau, t, n), np.nan)

    def peak_limit_nm(self, derating=None):
        """The most torque the sizing lets a peak use: the last point of the maker's measured curve (ROBOTIS: the
        N-T graph, not the stall torque, is the operating envelope); without a curve ``derating x stall``."""
        if self.curve:
            return self.curve[-1][0]
        return (DEFAULT_PEAK_DERATING if derating is None else derating) * self.stall_torque_nm

    def peak_limit_text(self, derating=None):
        if self.curve:
            return f"the maker's measured N-T curve, to {self.curve[-1][0]:.2f} N*m"
        return f"{DEFAULT_PEAK_DERATING if derating is None else derating:g} x stall (no measured curve typed)"

    def current_at_a(self, torque_nm):
        """Current at a torque, linear to the stall current (no-load current neglected)."""
        return self.stall_current_a * np.asarray(torque_nm, float) / self.stall_torque_nm

    def to_json(self):
        return dataclasses.asdict(self)


MAX_COUNTS_PER_REV = 2 ** 31 - 1  # position units per revolution: an int32 of the servo's registers
MAX_MOTOR_NAME = 100  # characters of a motor name (a catalogue key, shown in reports and sheets)


def _motor_from_row(r, path):
    """One motor row, read strictly: every number in the one number grammar of the package (JSON's,
    :data:`designtool.core.inputs.NUMBER_RE`: no ``+10.6``, ``1_0.6``, fullwidth digits, ``nan``), positive;
    ``counts_per_rev`` an integer; ``price_usd`` empty or a number >= 0; the name one line of text."""
    name = r["name"]
    try:
        inputs.name_text("name", name, MAX_MOTOR_NAME)
        if name != name.strip():
            raise ValueError(f"name: {name!r} has leading or trailing spaces")
        unit = r["torque_unit"]
        if unit not in _TO_NM:
            raise ValueError(f"torque_unit {unit!r} not one of {', '.join(_TO_NM)}")
        num = lambda k, lo=0.0: inputs.in_range(k, inputs.parse_number(k, r[k]), lo, 1e6, lo_open=True)  # noqa: E731
        counts = r["counts_per_rev"].strip(inputs.JSON_SPACE)
        if not inputs.INTEGER_RE.fullmatch(counts):
            raise ValueError(f"counts_per_rev: {r['counts_per_rev']!r} is not an integer (position units per revolution)")
        counts = inputs.integer("counts_per_rev", int(counts), 1, MAX_COUNTS_PER_REV)
        price = None
        if r["price_usd"].strip():
            price = inputs.in_range("price_usd", inputs.parse_number("price_usd", r["price_usd"]), 0, 1e6, unit="USD")
        m = Motor(name, r["maker"], r["model"], r["kind"], r["interface"], r["driver"], num("voltage_v"),
                  num("stall_torque") * _TO_NM[unit], num("rated_torque") * _TO_NM[unit], num("stall_current_a"),
                  num("no_load_speed_rpm"), num("mass_g"), num("gear_ratio"), counts, r["mount"],
                  price, r["assumptions"], r["source"])
        if m.rated_torque_nm > m.stall_torque_nm:
            raise ValueError(f"rated_torque {m.rated_torque_nm:g} N*m exceeds stall_torque {m.stall_torque_nm:g} N*m")
        if not m.source.strip():
            raise ValueError("source: empty (every motor row names its datasheet)")
    except (KeyError, ValueError) as e:
        shown = name if len(name) <= 40 else name[:37] + "..."
        raise ValueError(f"{pathlib.Path(path).name} line {r.line}: motor {shown!r}: {e}") from None
    return m


def _motor_rows(p):
    rows = anthropometry.read_rows(p, MOTOR_COLUMNS, field="motor")
    out = {}
    for r in rows:
        m = _motor_from_row(r, p)
        if m.name in out:
            raise ValueError(f"motor: {pathlib.Path(p).name} line {r.line}: motor {m.name!r} is named twice (one row "
                             "per motor)")
        out[m.name] = m
    return out


@functools.lru_cache(maxsize=None)
def _catalogue():
    """motors.csv with each motor's measured curve (motor_curves.csv) where one is typed."""
    curves = drives.load_motor_curves()
    return {k: (dataclasses.replace(m, curve=curves[k].points, curve_source="; ".join(curves[k].sources))
                if k in curves else m) for k, m in _motor_rows(anthropometry._data_dir() / "motors.csv").items()}


@functools.lru_cache(maxsize=64)
def _motor_file(path, sha256):  # cached by content: an edited file is read again
    return _motor_rows(path)


def motor_file_sha256(path):
    """SHA-256 (hex) of a motors CSV file's bytes: part of the design's inputs, so of its id."""
    try:
        return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()
    except OSError as e:
        raise ValueError(f"motor: {path} cannot be read ({e.strerror})") from None


def load_motors(path=None):
    """``motors.csv`` (or a user file with the same columns) as {name: Motor}."""
    if path is None:
        return _catalogue()
    return _motor_file(str(path), motor_file_sha256(path))


def _shown_motor(motor):
    return repr(motor) if len(motor) <= 60 else repr(motor[:57] + "...")


def _check_motor(motor, sha256=None):
    """``(motor, sha256)``: None, a catalogue name, or an existing motors CSV file with the SHA-256 of its
    bytes (input check; ``sha256`` given: the file must still have it)."""
    if motor is None:
        if sha256 is not None:
            raise ValueError("motor_sha256: applies to a motors CSV file (--motor FILE) only")
        return None, None
    if not isinstance(motor, str) or not motor.strip():
        raise ValueError(f"motor: must be a name of motors.csv ({', '.join(load_motors())}) or a motors CSV file")
    if motor in load_motors():
        if sha256 is not None:
            raise ValueError("motor_sha256: applies to a motors CSV file (--motor FILE) only")
        return motor, None
    if len(motor) <= 4096 and os.path.isfile(motor):  # os.path: False, not OSError, for a name too long
        digest = motor_file_sha256(motor)
        if sha256 is not None and sha256 != digest:
            raise ValueError(f"motor: {motor} has changed since the design was made (SHA-256 {digest[:12]}..., the "
                             f"design's {str(sha256)[:12]}...); design again with --motor {motor}")
        load_motors(motor)  # a bad file fails here, naming the row
        return motor, digest
    raise ValueError(f"motor: {_shown_motor(motor)} is not one of {', '.join(load_motors())} nor a motors CSV file")


def motor_candidates(motor=None):
    """The motors a choice runs over: the catalogue (``None``), the one named, or every row of a file."""
    if motor is None:
        return tuple(load_motors().values())
    if motor in load_motors():
        return (load_motors()[motor],)
    return tuple(load_motors(motor).values())


def printed_motor_candidates(motor=None):
    """The motors of :func:`motor_candidates` a printed actuator unit holds (their family's drawing figures
    typed: ``motor_geometry.csv`` ``printable``, :func:`drives.geometry_of`): the optimiser's motor rule
    (docs/optimize.md, "the printed motor carries it"). A forced motor (a name or a file) stays what it is:
    the user's choice; the parts refuse it if it has no unit."""
    c = motor_candidates(motor)
    return c if motor is not None else tuple(m for m in c if drives.geometry_of(m).printable)


def has_printed_unit(choice):
    """True when a :class:`MotorChoice` chose a motor the printed actuator unit holds (``motor_geometry.csv``
    ``printable``): the further constraint of ``design --optimize`` beside the parts (docs/optimize.md)."""
    return choice is not None and choice.motor is not None and drives.geometry_of(choice.motor).printable


def motor_fits(motor, rms_nm, peak_nm, speed_rpm, derating=None, pose_torque_nm=None, pose_speed_rpm=None):
    """The sizing rule (docs/actuation.md section 1), elementwise: (rms_ok, peak_ok, speed_ok, speed at the peak):
    rated (ROBOTIS: continuous, about 1/5 of stall) >= RMS; :meth:`Motor.peak_limit_nm` >= peak; at every pose
    the speed on the motor's curve at that pose's torque >= the speed that pose needs (a torque beyond the curve:
    not held, fails). ``pose_torque_nm`` / ``pose_speed_rpm`` (..., P): the largest torque and speed of each pose
    (a pose without a distribution counts at the peak torque); without them the one pair (peak torque, peak
    speed), the bound that pairs the largest of each wherever they occur."""
    n_at = motor.speed_at_rpm(peak_nm)
    if pose_torque_nm is None:
        tau, need = np.asarray(peak_nm, float)[..., None], np.asarray(speed_rpm, float)[..., None]
    else:
        tau = np.asarray(pose_torque_nm, float)
        tau = np.where(np.isfinite(tau), tau, np.asarray(peak_nm, float)[..., None])
        need = np.asarray(pose_speed_rpm, float)
    with np.errstate(invalid="ignore"):
        speed_ok = np.all(motor.speed_at_rpm(tau) >= need, -1)  # NaN (beyond the curve) fails, as -inf did (need >= 0)
        return (motor.rated_torque_nm >= np.asarray(rms_nm), motor.peak_limit_nm(derating) >= np.asarray(peak_nm),
                speed_ok, n_at)


@dataclasses.dataclass(frozen=True)
class MotorVerdict:
    """One motor against the demand (:func:`motor_fits`)."""

    motor: Motor
    rms_ok: bool
    peak_ok: bool
    speed_ok: bool
    speed_at_peak_rpm: float
    derating: float | None = None

    @property
    def passed(self):
        return self.rms_ok and self.peak_ok and self.speed_ok

    def why(self):
        out = []
        if not self.rms_ok:
            out.append("rated torque below the RMS")
        if not self.peak_ok:
            out.append(f"peak beyond {self.motor.peak_limit_text(self.derating)}")
        if not self.speed_ok:
            out.append(f"below the speed needed (a pose's speed above the curve at that pose's torque; "
                       f"{self.speed_at_peak_rpm:.1f} rpm at the peak torque)"
                       if np.isfinite(self.speed_at_peak_rpm) else "the peak torque is beyond the measured curve (not held)")
        return "; ".join(out)


@dataclasses.dataclass(frozen=True)
class MotorChoice:
    """The demand of the four motors (largest over cables) and the motor chosen (None: none fits)."""

    torque_rms_nm: float
    torque_peak_nm: float
    speed_peak_rpm: float
    peak_derating: float
    verdicts: tuple  # MotorVerdict per candidate, catalogue order
    motor: Motor | None
    electrical_peak_w: float  # supply voltage x the summed currents at each motor's peak torque
    supply_w: float  # SUPPLY_MARGIN x electrical_peak_w

    @property
    def passed(self):
        return self.motor is not None

    @property
    def verdict(self):
        return next((v for v in self.verdicts if self.motor is not None and v.motor.name == self.motor.name), None)

    def to_json(self):
        v = self.verdict
        m = self.motor
        return {"required": {"torque_rms_nm": self.torque_rms_nm, "torque_peak_nm": self.torque_peak_nm,
                             "speed_peak_rpm": self.speed_peak_rpm, "peak_derating": self.peak_derating},
                "passed": self.passed, "motor": None if m is None else m.to_json(),
                "margins": None if m is None else {
                    "rated_over_rms": m.rated_torque_nm / self.torque_rms_nm,
                    "peak_limit_nm": m.peak_limit_nm(self.peak_derating),
                    "peak_limit_over_peak": m.peak_limit_nm(self.peak_derating) / self.torque_peak_nm,
                    "peak_limit": m.peak_limit_text(self.peak_derating),
                    "speed_at_peak_rpm": v.speed_at_peak_rpm,
                    "speed_at_peak_over_needed": v.speed_at_peak_rpm / self.speed_peak_rpm},
                "supply": None if m is None else {"voltage_v": m.voltage_v, "electrical_peak_w": self.electrical_peak_w,
                                                  "rated_w": self.supply_w, "margin": SUPPLY_MARGIN},
                "driver": None if m is None else m.driver,
                "rejected": [{"motor": x.motor.name, "why": x.why()} for x in self.verdicts if not x.passed]}


def choose_motor(torque_rms_nm, torque_peak_nm, speed_peak_rpm, candidates, peak_derating=DEFAULT_PEAK_DERATING,
                 pose_torque_nm=None, pose_speed_rpm=None):
    """The lightest (then cheapest, then first) motor that fits the demand by :func:`motor_fits`;
    ``torque_*`` and ``speed_*`` per cable (arrays of 4: the largest is the demand); ``pose_*`` (P,) the largest
    torque and speed of each pose (the speed rule pose by pose)."""
    rms, peak, speed = (float(np.nanmax(np.asarray(v, float))) for v in (torque_rms_nm, torque_peak_nm, speed_peak_rpm))
    verdicts = []
    for m in candidates:
        r_ok, p_ok, s_ok, n_at = motor_fits(m, rms, peak, speed, peak_derating, pose_torque_nm, pose_speed_rpm)
        verdicts.append(MotorVerdict(m, bool(r_ok), bool(p_ok), bool(s_ok), float(n_at), float(peak_derating)))
    ok = [v for v in verdicts if v.passed]
    best = min(ok, key=lambda v: (v.motor.mass_g, np.inf if v.motor.price_usd is None else v.motor.price_usd)).motor \
        if ok and all(np.isfinite((rms, peak, speed))) else None
    elec = float(best.voltage_v * np.nansum(best.current_at_a(np.asarray(torque_peak_nm, float)))) if best else float("nan")
    return MotorChoice(rms, peak, speed, float(peak_derating), tuple(verdicts), best, elec, SUPPLY_MARGIN * elec)


def current_limit_a(motor, tension_limit_n, radius_mm):
    """The current at which ``motor`` pulls ``tension_limit_n`` (motor side) on a drum of winding radius
    ``radius_mm``: ``I = I_stall (T r) / tau_stall`` (torque proportional to current to stall, the line of
    :meth:`Motor.current_at_a`); the servo's current limit is set here so it cannot pull harder (docs/actuation.md)."""
    return float(motor.current_at_a(tension_limit_n * radius_mm / 1000.0))


def current_limit_lsb(motor, tension_limit_n, radius_mm):
    """The servo's Current Limit register for :func:`current_limit_a` (counts of its sourced current unit,
    ``motor_current.csv``, rounded down, at most the register's maximum); None when the motor has none."""
    c = drives.load_motor_current().get(motor.name)
    if c is None or c.unit_ma is None:
        return None
    return int(min(c.limit_max_lsb, np.floor(current_limit_a(motor, tension_limit_n, radius_mm) * 1000.0 / c.unit_ma)))


@dataclasses.dataclass(frozen=True)
class ActuationOptions:
    """Actuator side of the load case; ``None`` takes the documented default (``therapy.csv``)."""

    t_min_n: float = statics.DEFAULT_T_MIN_N
    t_max_n: float = statics.DEFAULT_T_MAX_N
    pulley_mm: float = sweeps.DEFAULT_PULLEY_MM  # pulley (drum) diameter
    joint_speed_deg_s: float | None = None
    sheath_friction: float | None = None
    sheath_wrap_deg: float | None = None
    safety_factor: float | None = None
    pretension_n: float | None = None
    cable: str | None = None  # None: the thinnest cable of the table that passes
    motor: str | None = None  # a name of motors.csv or a motors CSV file; None: the lightest that passes
    motor_peak_derating: float = None  # peak share of stall for a motor without a measured curve; None: DEFAULT_PEAK_DERATING
    motor_sha256: str | None = None  # a motors CSV file's content (checked() fills it; given: the file must match)

    def checked(self):
        d = loads.default
        t_min, t_max = statics._check_bounds(self.t_min_n, self.t_max_n)
        v = lambda x, q: d(q) if x is None else x  # noqa: E731
        motor, sha = _check_motor(self.motor, self.motor_sha256)
        out = ActuationOptions(
            t_min, t_max, inputs.in_range("pulley_mm", self.pulley_mm, *sweeps.PULLEY_RANGE_MM, unit="mm"),
            inputs.in_range("joint_speed_deg_s", v(self.joint_speed_deg_s, "joint_speed"), 0, 1000, unit="deg/s"),
            inputs.in_range("sheath_friction", v(self.sheath_friction, "sheath_friction"), 0, 2),
            inputs.in_range("sheath_wrap_deg", v(self.sheath_wrap_deg, "sheath_wrap"), 0, 3600, unit="deg"),
            inputs.in_range("safety_factor", v(self.safety_factor, "safety_factor"), 1, 100),
            inputs.in_range("pretension_n", v(self.pretension_n, "pretension"), 0, 1e4, unit="N"),
            None if self.cable is None else inputs.one_of("cable", self.cable, tuple(load_cables())),
            motor,
            inputs.in_range("motor_peak_derating", DEFAULT_PEAK_DERATING if self.motor_peak_derating is None
                            else self.motor_peak_derating, 0, 1, lo_open=True), sha)
        return out

    def to_json(self):
        """The options document; the motor fields only when they differ from the defaults (so the ids of
        designs made before the motor choice existed are unchanged)."""
        d = dataclasses.asdict(self)
        if d["motor"] is None:
            del d["motor"]
        if d["motor_peak_derating"] in (None, DEFAULT_PEAK_DERATING):
            del d["motor_peak_derating"]
        if d["motor_sha256"] is None:
            del d["motor_sha256"]
        return d

    @property
    def capstan_factor(self):
        """``exp(mu * wrap)`` (capstan equation)."""
        return float(np.exp(self.sheath_friction * np.radians(self.sheath_wrap_deg)))


def length_hessian(layout, t1, t2, kin=None):
    """(n, 4, 2, 2) ``d2 L_i / dtheta_j dtheta_k`` of the cable lengths (mm/rad^2).

    With ``p(theta)`` a platform anchor moved by the PoE, ``dp/dtheta_j = w_j x p + v_j`` (spatial
    twists at the pose) and ``d2p/dtheta_j dtheta_k = w_a x (w_b x p + v_b)``, ``a = min(j, k)``,
    ``b = max(j, k)``; for ``L = |p - b|``, ``u = (p - b)/L``:
    ``d2L = (dp_j . dp_k - (u . dp_j)(u . dp_k)) / L + u . d2p_jk``.
    """
    t1, t2 = np.atleast_1d(t1), np.atleast_1d(t2)
    kin = layout.kinematics(t1, t2) if kin is None else kin  # ``kin``: the layout's kinematics at these poses
    P, X = kin.anchors, kin.twists
    w, v = X[..., :3], X[..., 3:]
    dp = screws.cross3(w[:, None, :, :], P[:, :, None, :]) + v[:, None, :, :]  # (n, 4, 2, 3)
    d = P - layout.base_anchors
    Ln = np.linalg.norm(d, axis=-1)
    u = d / Ln[..., None]
    ddp = np.empty(P.shape[:2] + (2, 2, 3))
    for j in range(2):
        for k in range(2):
            a, b = min(j, k), max(j, k)
            ddp[:, :, j, k] = screws.cross3(w[:, None, a], dp[:, :, b])
    udp = np.einsum("nci,ncji->ncj", u, dp)
    return ((np.einsum("ncji,ncki->ncjk", dp, dp) - udp[..., :, None] * udp[..., None, :]) / Ln[..., None, None]
            + np.einsum("nci,ncjki->ncjk", u, ddp))


def stiffness_nm_rad(layout, t1, t2, tensions_n, ea_n, kin=None):
    """(elastic, geometric) stiffness matrices (2, 2) about (TC, ST) in N*m/rad at one pose (module doc);
    ``kin``: the layout's kinematics at that pose, if already computed."""
    kin = layout.kinematics(t1, t2) if kin is None else kin
    A = np.swapaxes(kin.moments, -1, -2)[0]  # (2, 4) mm
    k = ea_n / kin.lengths[0]  # N/mm
    H = length_hessian(layout, t1, t2, kin)[0]  # (4, 2, 2) mm/rad^2
    elastic = A @ np.diag(k) @ A.T / 1000.0
    geometric = np.einsum("i,ijk->jk", np.asarray(tensions_n, float), H) / 1000.0
    return elastic, geometric


@dataclasses.dataclass(frozen=True)
class Actuation:
    """Sizing figures of one design and load case (per cable arrays of length 4; units in names)."""

    options: ActuationOptions
    load: loads.PatientLoad
    envelope: envelope.EnvelopeResult
    poses_deg: np.ndarray  # (P, 2) the ROM grid
    peak_tension_n: np.ndarray
    rms_tension_n: np.ndarray
    capstan_factor: float
    motor_torque_peak_nm: np.ndarray
    motor_torque_rms_nm: np.ndarray
    cable_speed_peak_mm_s: np.ndarray
    motor_speed_peak_rpm: np.ndarray
    power_peak_w: np.ndarray
    total_power_peak_w: float
    stroke_mm: np.ndarray
    drum_turns: np.ndarray
    required_breaking_n: float
    cable: Cable | None
    cable_ok: bool
    neutral_tensions_n: np.ndarray  # tensions of the pretension at neutral (the stiffness state)
    stiffness_elastic_nm_rad: np.ndarray  # (2, 2)
    stiffness_geometric_nm_rad: np.ndarray
    motor_choice: MotorChoice | None = None  # the motor of the four drums (docs/actuation.md)

    @property
    def stiffness_nm_rad(self):
        return self.stiffness_elastic_nm_rad + self.stiffness_geometric_nm_rad

    def where(self):
        """Where the required peak tension occurs: pose (deg), corner (N*m), cable (1-based or None)."""
        p, c, cable = self.envelope.worst()
        return {"pose_deg": {"talocrural": float(self.poses_deg[p, 0]), "subtalar": float(self.poses_deg[p, 1])},
                "corner_nm": {"talocrural": float(self.envelope.corners_nmm[c, 0] / 1000.0),
                              "subtalar": float(self.envelope.corners_nmm[c, 1] / 1000.0)},
                "cable": None if cable is None else cable + 1}

    def to_json(self):
        e = self.envelope
        o = self.options
        per = lambda a: [float(v) for v in a]  # noqa: E731
        return {
            "load": self.load.to_json(),
            "settings": {"t_min_n": o.t_min_n, "t_max_n": o.t_max_n, "pulley_mm": o.pulley_mm,
                         "pulley_radius_mm": o.pulley_mm / 2.0,
                         "joint_speed_deg_s": o.joint_speed_deg_s, "sheath_friction": o.sheath_friction,
                         "sheath_wrap_deg": o.sheath_wrap_deg, "capstan_factor": self.capstan_factor,
                         "safety_factor": o.safety_factor, "pretension_n": o.pretension_n,
                         "grid": int(round(np.sqrt(len(self.poses_deg))))},
            "envelope": {"required_peak_tension_n": e.required_peak_n, "t_max_n": e.t_max_n,
                         "held": bool(np.all(e.pose_held)), "held_share": e.held_share,
                         "pose_corners_not_held": int(np.sum(~e.held)), "where": self.where()},
            "cables": [{"cable": i + 1, "peak_tension_n": float(self.peak_tension_n[i]),
                        "rms_tension_n": float(self.rms_tension_n[i]),
                        "motor_torque_peak_nm": float(self.motor_torque_peak_nm[i]),
                        "motor_torque_rms_nm": float(self.motor_torque_rms_nm[i]),
                        "cable_speed_peak_mm_s": float(self.cable_speed_peak_mm_s[i]),
                        "motor_speed_peak_rpm": float(self.motor_speed_peak_rpm[i]),
                        "power_peak_w": float(self.power_peak_w[i]), "stroke_mm": float(self.stroke_mm[i]),
                        "drum_turns": float(self.drum_turns[i])} for i in range(len(self.peak_tension_n))],
            "total_power_peak_w": self.total_power_peak_w,
            "cable_choice": {"required_breaking_strength_n": self.required_breaking_n, "passed": self.cable_ok,
                             "cable": None if self.cable is None else self.cable.to_json(),
                             "safety_margin": (None if self.cable is None else
                                               self.cable.breaking_strength_n / max(self.required_breaking_n / o.safety_factor,
                                                                                    1e-300))},
            "stiffness_neutral": {"pretension_n": o.pretension_n, "tensions_n": per(self.neutral_tensions_n),
                                  "elastic_nm_rad": self.stiffness_elastic_nm_rad.tolist(),
                                  "geometric_nm_rad": self.stiffness_geometric_nm_rad.tolist(),
                                  "total_nm_rad": self.stiffness_nm_rad.tolist()},
            "cable_bend": None if self.cable is None else drives.cable_bend_check(self.cable, o.pulley_mm).to_json(),
            **({} if self.motor_choice is None else {"motor_choice": self.motor_choice.to_json()}),
        }


def _cable_max(pw):
    """``np.nanmax(pw, axis=(0, 1, 3))`` (the largest power of each cable) on a cable-major copy, one contiguous
    pass per cable (a max does not depend on the order; the powers are >= 0, so no zero's sign is at stake)."""
    return np.fmax.reduce(np.ascontiguousarray(np.moveaxis(pw, 2, 0)).reshape(pw.shape[2], -1), axis=1)


def _cable_sum(pw):
    """``np.nansum(pw, axis=2)`` (the summed power of each pose, corner and mode) written out in numpy's order
    (((0 + x0) + x1) + x2) + x3 with NaN as 0: the same bits without the reduction over a short middle axis."""
    z = np.where(np.isnan(pw), 0.0, pw)
    out = 0.0 + z[:, :, 0]
    for i in range(1, z.shape[2]):
        out += z[:, :, i]
    return out


def size_actuators(mech, grid_rad, load: loads.PatientLoad, options: ActuationOptions = ActuationOptions(),
                   kin=None, kin0=None) -> Actuation:
    """Envelope, actuator and cable figures of a Turmell-Bot ``mech`` over the poses ``grid_rad`` (P, 2).
    ``kin``, ``kin0``: the layout's kinematics (``Layout.kinematics``) at those poses and at the neutral pose,
    when the caller has them (a design computes them once for all its checks)."""
    o = options.checked()
    x = np.asarray(grid_rad, float)
    kin = mech.layout.kinematics(x[:, 0], x[:, 1]) if kin is None else kin
    kin0 = mech.layout.kinematics(0.0, 0.0) if kin0 is None else kin0
    A, X = kin.structure, kin.twists  # = sweeps.structure(mech, x)
    bg = screws.reciprocal_product(X, sweeps.external_wrench(mech, x, load.foot)[:, None, :])
    env = envelope.hold_envelope(A, bg, *load.therapy_torque_nmm, o.t_min_n, o.t_max_n)
    T = np.where(np.isfinite(env.peak_n)[..., None], env.tensions_n, np.nan)  # (P, 4 corners, n)
    has = np.isfinite(T).any()
    peak = np.nanmax(T, axis=(0, 1)) if has else np.full(4, np.nan)
    rms = np.sqrt(np.nanmean(T ** 2, axis=(0, 1))) if has else np.full(4, np.nan)
    c = o.capstan_factor
    r_m = o.pulley_mm / 2000.0
    omega = np.radians(o.joint_speed_deg_s)
    J = np.abs(kin.moments)  # (P, 4, 2) mm/rad: |length_jacobian| = |-moment arms|
    v = J * omega  # (P, n, 2) mm/s, moving about TC or about ST
    Tm = c * T
    pw = Tm[:, :, :, None] * v[:, None, :, :] / 1000.0  # (P, corner, n, mode) W
    has_pw = np.isfinite(pw).any()
    L = kin.lengths
    stroke = L.max(0) - L.min(0)
    cables = load_cables()
    required = o.safety_factor * c * float(np.nanmax(peak)) if has else float("inf")
    cable = choose_cable(required, cables, o.cable) if np.isfinite(required) else (cables[o.cable] if o.cable else None)
    ok = cable is not None and np.isfinite(required) and cable.breaking_strength_n >= required
    zero = np.zeros((1, 2))
    A0, X0 = kin0.structure, kin0.twists
    b0 = screws.reciprocal_product(X0, sweeps.external_wrench(mech, zero, load.foot)[:, None, :])
    p0, T0 = envelope.min_peak_tensions(A0, b0, o.pretension_n)
    T0 = T0[0]
    if cable is not None and np.all(np.isfinite(T0)):
        el, geo = stiffness_nm_rad(mech.layout, 0.0, 0.0, T0, cable.axial_stiffness_n, kin0)
    else:
        el = geo = np.full((2, 2), np.nan)
    speed_rpm = v.max(axis=(0, 2)) / (o.pulley_mm / 2.0) * 60.0 / (2 * np.pi)
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a pose without a distribution: NaN (the peak stands for it)
        pose_tq = c * np.nanmax(T, axis=(1, 2)) * r_m  # (P,) the largest motor torque of each pose
    pose_rpm = v.max(axis=(1, 2)) / (o.pulley_mm / 2.0) * 60.0 / (2 * np.pi)  # (P,) its largest speed
    choice = choose_motor(c * rms * r_m, c * peak * r_m, speed_rpm, motor_candidates(o.motor), o.motor_peak_derating,
                          pose_tq, pose_rpm)
    return Actuation(o, load, env, np.degrees(x), peak, rms, c, c * peak * r_m, c * rms * r_m, v.max(axis=(0, 2)),
                     speed_rpm,
                     _cable_max(pw) if has_pw else np.full(4, np.nan),
                     float(np.nanmax(_cable_sum(pw))) if has_pw else float("nan"),
                     stroke, stroke / (np.pi * o.pulley_mm), required, cable, bool(ok), T0, el, geo, choice)
