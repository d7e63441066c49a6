"""Turmell-Meter: draw-wire sensing and patient-specific axis identification.

Turmell-Bot paper sections 2.2 and 4.2 (Suppl. S1.2-S1.7). Three modules on the sensor base, three
wires each; module m measures marker m (A, B, C). Chain simulated end to end:

1. :func:`trilaterate` - marker positions from wire lengths, closed form from
   ``designtool.symbolic.derive_trilateration`` (root below the base);
2. :func:`simulate_measurement` - one joint swept at a time, optional Gaussian noise on the wire
   lengths (seeded) and wire resolution (quantization);
3. identification, returning each axis as a screw with a point:
   :func:`identify_axis_paper` - least-squares plane per marker path (normal = direction), circle fit
   in that plane (centre on the axis), averaged over the three markers, ``nu = -omega x centre``;
   :func:`identify_axis_rigid` - our method: the rigid motion of all three markers from the neutral
   pose is fitted per sample (Kabsch/SVD), the axis direction is the principal direction of the
   stacked rotation vectors, and the axis point solves ``(I - R_k) c = t_k`` for all samples jointly
   in least squares. It uses every marker of every sample in one fit instead of averaging three
   separate circle fits, which lowers the error (see the accuracy table in notebook 02);
4. :func:`measured_rom_deg` - the angle of each sample from the trace of the relative rotation of the
   platform frame (eqs. 13-16), its sign from the side of the neutral pose, and the rotation vector
   from the skew-symmetric part;
5. :func:`axis_signature` - common perpendicular of the two axes, their angle and their
   inclinations to the sagittal, coronal and transverse planes.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..core import _kernels, inputs, screws
from ..core.geometry import kabsch, rotation_vector
from ..patient.ankle import AnkleModel, Axis, SensorGeometry
from .synthesis import DEFAULT_ROM_DEG

DEFAULT_SAMPLES = 50
DEFAULT_NOISE_MM = 0.1
MIN_SAMPLES = 5
# input range of the draw-wire encoder resolution (mm): below 1 nm is no encoder (1e-320 overflowed L / res)
RESOLUTION_RANGE_MM = (1e-6, 10.0)


# -- sensor model ------------------------------------------------------------------------------
def trilaterate(exits, lengths):
    """Markers (..., 3, 3) from wire lengths (..., 3 modules, 3 wires); exits in the plane z = 0.

    Raises ``ValueError`` naming the sample and module for non-finite or impossible lengths.
    """
    exits = np.asarray(exits, float)
    L = np.asarray(lengths, float)
    if L.shape[-2:] != (3, 3):
        raise ValueError(f"lengths: shape {L.shape} must end in (3 modules, 3 wires)")
    if exits.shape != (3, 3, 3) or np.any(np.abs(exits[..., 2]) > 1e-9):
        raise ValueError("exits: must be (3 modules, 3 wires, 3) in the plane z = 0")
    flat = L.reshape(-1, 3, 3)
    bad = ~np.isfinite(flat) | (flat <= 0)
    if bad.any():
        i, m = np.argwhere(bad)[0][:2]
        raise ValueError(f"lengths: sample {i}, module {'ABC'[m]}: wire lengths must be finite and > 0")
    out = np.empty_like(flat)
    for m in range(3):
        ex, ey = exits[m, :, 0], exits[m, :, 1]
        x, y, z2 = _kernels.trilateration_xy_z2(*ex, *ey, flat[:, m, 0], flat[:, m, 1], flat[:, m, 2])
        if np.any(z2 < 0):
            i = int(np.argmax(z2 < 0))
            raise ValueError(f"lengths: sample {i}, module {'ABC'[m]}: wire lengths admit no real position "
                             "(triangle conditions violated)")
        out[:, m, 0] = x
        out[:, m, 1] = y
        out[:, m, 2] = -np.sqrt(z2)
    return out.reshape(L.shape)


# -- measurement simulation --------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Sweep:
    joint: str  # "talocrural" or "subtalar"
    angles_deg: np.ndarray  # true angles (n,)
    lengths_mm: np.ndarray  # measured wire lengths (n, 3, 3)
    markers: np.ndarray  # trilaterated markers (n, 3, 3)


@dataclasses.dataclass(frozen=True)
class Measurement:
    neutral_lengths_mm: np.ndarray  # (3, 3)
    neutral_markers: np.ndarray  # (3, 3)
    sweeps: dict  # joint -> Sweep
    noise_mm: float
    resolution_mm: float | None
    seed: int | None


def simulate_measurement(model: AnkleModel, samples=DEFAULT_SAMPLES, noise_mm=0.0, seed=None, resolution_mm=None,
                         rom_deg=None):
    """Simulated Turmell-Meter session: TC over its range with ST = 0, then ST with TC = 0."""
    samples = int(inputs.in_range("samples", samples, MIN_SAMPLES, 100000))
    noise_mm = inputs.in_range("noise_mm", noise_mm, 0, 10, unit="mm")
    if resolution_mm is not None:
        resolution_mm = inputs.in_range("resolution_mm", resolution_mm, *RESOLUTION_RANGE_MM, unit="mm")
    rom = rom_deg or DEFAULT_ROM_DEG
    rng = np.random.default_rng(seed)
    exits = model.sensor.wire_exits

    def measure(markers):
        L = model.sensor.wire_lengths(markers)
        if noise_mm > 0:
            L = L + rng.normal(0.0, noise_mm, L.shape)
        if resolution_mm:
            L = np.round(L / resolution_mm) * resolution_mm
        return L

    L0 = measure(model.sensor.markers0)
    sweeps = {}
    for joint in ("talocrural", "subtalar"):
        ang = np.linspace(*rom[joint], samples)
        t = np.radians(ang)
        z = np.zeros_like(t)
        pts = model.fk_points(model.sensor.markers0, t, z) if joint == "talocrural" else model.fk_points(model.sensor.markers0, z, t)
        L = measure(pts)
        sweeps[joint] = Sweep(joint, ang, L, trilaterate(exits, L))
    return Measurement(L0, trilaterate(exits, L0), sweeps, noise_mm, resolution_mm, seed)


# -- identification ----------------------------------------------------------------------------
def _check_path(markers):
    P = np.asarray(markers, float)
    if P.ndim != 3 or P.shape[1:] != (3, 3):
        raise ValueError(f"markers: shape {P.shape} must be (samples, 3 markers, 3)")
    if P.shape[0] < MIN_SAMPLES:
        raise ValueError(f"markers: {P.shape[0]} samples; at least {MIN_SAMPLES} are needed")
    bad = ~np.isfinite(P)
    if bad.any():
        raise ValueError(f"markers: sample {int(np.argwhere(bad)[0][0])} is not finite")
    for m in range(3):
        s = np.linalg.svd(P[:, m] - P[:, m].mean(0), compute_uv=False)
        if s[1] < 1e-6 * max(1.0, s[0]) or s[0] < 1e-6:
            raise ValueError(f"markers: marker {'ABC'[m]} does not turn (collinear or constant path); no rotation to fit")
    return P


def _orient(omega, P):
    """Sign of omega so that the samples turn positively about it in sample order."""
    c = P.mean(0)
    turn = 0.0
    for m in range(3):
        d = P[:, m] - c[m]
        turn += np.sum(np.cross(d[:-1], d[1:]) @ omega)
    return omega if turn >= 0 else -omega


def _axis_near(omega, point, ref):
    """Axis through ``point`` along ``omega``, stored with the point nearest ``ref``."""
    p = point + ((ref - point) @ omega) * omega
    return Axis(omega, -np.cross(omega, p), p)


@dataclasses.dataclass(frozen=True)
class CircleFit:
    """A circle fitted to a 3D marker path: plane (``mean``, in-plane axes ``e1``, ``e2``, ``normal``),
    ``centre`` and ``radius_mm``; ``uv`` are the samples in plane coordinates, ``centre_uv`` the centre there."""

    mean: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    normal: np.ndarray
    uv: np.ndarray
    centre_uv: np.ndarray
    centre: np.ndarray
    radius_mm: float


def fit_circle(points):
    """Least-squares plane (SVD) of points (n, 3), then the algebraic circle fit (Kasa) in that plane:
    ``u^2 + v^2 = 2 a u + 2 b v + c``, radius ``sqrt(c + a^2 + b^2)`` (Turmell-Bot Suppl. S1.5)."""
    X = np.asarray(points, float)
    mu = X.mean(0)
    _, _, Vt = np.linalg.svd(X - mu)
    e1, e2, n = Vt[0], Vt[1], Vt[2]
    uv = np.stack([(X - mu) @ e1, (X - mu) @ e2], -1)
    A = np.column_stack([2 * uv, np.ones(len(uv))])
    a, b, c = np.linalg.lstsq(A, np.sum(uv ** 2, 1), rcond=None)[0]
    return CircleFit(mu, e1, e2, n, uv, np.array([a, b]), mu + a * e1 + b * e2, float(np.sqrt(c + a * a + b * b)))


def identify_axis_paper(markers, ref_point=None):
    """Paper method (Suppl. S1.5): per-marker plane + circle fit, averaged over the three markers."""
    P = _check_path(markers)
    normals, centres = [], []
    for m in range(3):
        c = fit_circle(P[:, m])
        normals.append(c.normal)
        centres.append(c.centre)
    n0 = normals[0]
    normals = [n if n @ n0 >= 0 else -n for n in normals]
    omega = np.mean(normals, 0)
    omega /= np.linalg.norm(omega)
    omega = _orient(omega, P)
    centre = np.mean(centres, 0)
    return _axis_near(omega, centre, P.mean((0, 1)) if ref_point is None else np.asarray(ref_point))


def identify_axis_rigid(markers, ref_markers=None, ref_point=None):
    """Our method: joint rigid-motion fit of all markers, then the screw axis (see module doc)."""
    P = _check_path(markers)
    Q = P[len(P) // 2] if ref_markers is None else np.asarray(ref_markers, float)
    R, t = kabsch(np.broadcast_to(Q, P.shape), P)
    phi = rotation_vector(R)
    _, _, Vt = np.linalg.svd(phi)
    omega = Vt[0]
    omega = _orient(omega, P)
    A = (np.eye(3) - R).reshape(-1, 3)
    c = np.linalg.lstsq(A, t.reshape(-1), rcond=None)[0]
    return _axis_near(omega, c, P.mean((0, 1)) if ref_point is None else np.asarray(ref_point))


def platform_frames(markers):
    """Frames (..., 4, 4) of the platform from A, B, C (Turmell-Bot eqs. 13-16), origin at PM."""
    M = np.asarray(markers, float)
    A, B, C = M[..., 0, :], M[..., 1, :], M[..., 2, :]
    s = B + C - 2 * A
    s /= np.linalg.norm(s, axis=-1, keepdims=True)
    n = np.cross(B - A, C - A)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    a = np.cross(s, n)
    T = np.zeros(M.shape[:-2] + (4, 4))
    T[..., :3, 0], T[..., :3, 1], T[..., :3, 2] = s, a, n
    T[..., :3, 3] = M.mean(-2)
    T[..., 3, 3] = 1
    return T


def measured_rom_deg(markers, neutral_markers, omega):
    """Signed angle (deg) of every sample relative to the neutral frame, and the rotation vectors.

    Angle from the trace ``arccos((tr R - 1) / 2)``; sign from the side of the neutral pose, i.e.
    the sign of the rotation vector (skew-symmetric part) along ``omega``.
    """
    F = platform_frames(markers)
    F0 = platform_frames(neutral_markers)
    R = F[..., :3, :3] @ F0[:3, :3].T
    ang = np.degrees(np.arccos(np.clip((np.trace(R, axis1=-2, axis2=-1) - 1) / 2, -1, 1)))
    vec = rotation_vector(R)
    sign = np.sign(vec @ np.asarray(omega))
    return ang * np.where(sign == 0, 1, sign), vec


# -- errors and signature ----------------------------------------------------------------------
def direction_error_deg(true: Axis, est: Axis):
    return float(np.degrees(np.arccos(np.clip(abs(true.omega @ est.omega), -1, 1))))


def line_error_mm(true: Axis, est: Axis, centre, half_length_mm):
    """Largest distance from points of the true axis within ``half_length_mm`` of ``centre``'s foot
    to the identified line (the error over the platform region)."""
    c = true.point + ((np.asarray(centre) - true.point) @ true.omega) * true.omega
    s = np.linspace(-half_length_mm, half_length_mm, 21)
    pts = c + s[:, None] * true.omega
    d = pts - est.point
    return float(np.max(np.linalg.norm(d - np.outer(d @ est.omega, est.omega), axis=1)))


@dataclasses.dataclass(frozen=True)
class AxisSignature:
    talocrural_foot: np.ndarray
    subtalar_foot: np.ndarray
    length_mm: float
    angle_between_deg: float
    inclination_deg: dict  # axis -> {sagittal, coronal, transverse}

    def to_json(self):
        return {"talocrural_foot": self.talocrural_foot.tolist(), "subtalar_foot": self.subtalar_foot.tolist(),
                "length_mm": self.length_mm, "angle_between_deg": self.angle_between_deg,
                "inclination_deg": self.inclination_deg}


def axis_signature(tc: Axis, st: Axis) -> AxisSignature:
    """Common perpendicular, angle between the axes and inclinations to the anatomical planes
    (sagittal normal y, coronal normal x, transverse normal z): ``arcsin |omega . n|``."""
    _, _, f1, f2 = screws.common_perpendicular(tc.point, tc.omega, st.point, st.omega)
    inc = {}
    for name, a in (("talocrural", tc), ("subtalar", st)):
        inc[name] = {plane: float(np.degrees(np.arcsin(min(1.0, abs(a.omega[k])))))
                     for plane, k in (("sagittal", 1), ("coronal", 0), ("transverse", 2))}
    ang = float(np.degrees(np.arccos(np.clip(tc.omega @ st.omega, -1, 1))))
    return AxisSignature(f1, f2, float(np.linalg.norm(f2 - f1)), ang, inc)


@dataclasses.dataclass(frozen=True)
class Identification:
    method: str
    talocrural: Axis
    subtalar: Axis
    rom_deg: dict  # joint -> (lo, hi)
    signature: AxisSignature


def identify(measurement: Measurement, method="rigid"):
    """Identify both axes and the measured ROM from a measurement; ``method`` "paper" or "rigid"."""
    inputs.one_of("method", method, ("paper", "rigid"))
    ref = measurement.neutral_markers.mean(0)
    axes, rom = {}, {}
    for joint, sw in measurement.sweeps.items():
        if method == "paper":
            axes[joint] = identify_axis_paper(sw.markers, ref_point=ref)
        else:
            axes[joint] = identify_axis_rigid(sw.markers, measurement.neutral_markers, ref_point=ref)
        ang, _ = measured_rom_deg(sw.markers, measurement.neutral_markers, axes[joint].omega)
        rom[joint] = (float(ang.min()), float(ang.max()))
    return Identification(method, axes["talocrural"], axes["subtalar"], rom,
                          axis_signature(axes["talocrural"], axes["subtalar"]))


def errors(model: AnkleModel, ident: Identification):
    out = {}
    centre = model.sensor.pm0
    for joint, true in (("talocrural", model.tc), ("subtalar", model.st)):
        est = getattr(ident, joint)
        out[joint] = {"direction_deg": direction_error_deg(true, est),
                      "line_mm": line_error_mm(true, est, centre, model.sensor.platform_radius_mm)}
    return out


def accuracy_table(model: AnkleModel, trials=200, noise_mm=DEFAULT_NOISE_MM, samples=DEFAULT_SAMPLES, seed=0,
                   quantile=95):
    """``quantile``-th percentile of direction (deg) and line (mm) errors over seeded noisy trials."""
    rows = {m: {j: {"direction_deg": [], "line_mm": []} for j in ("talocrural", "subtalar")} for m in ("paper", "rigid")}
    for k in range(trials):
        meas = simulate_measurement(model, samples, noise_mm, seed=seed + k)
        for method in ("paper", "rigid"):
            e = errors(model, identify(meas, method))
            for j in e:
                for q in e[j]:
                    rows[method][j][q].append(e[j][q])
    return {m: {j: {q: float(np.percentile(v, quantile)) for q, v in d.items()} for j, d in js.items()}
            for m, js in rows.items()}


# -- the meter's layout on the robot (issue 28; docs/meter.md): its home is mechanism/meter_layout.py --------
from .meter_layout import (CENTRE_MARGIN_MM, LAYOUT_STEP_DEG, MeterLayout, meter_layout,  # noqa: E402,F401
                           sensor_at)


# -- the bought sensors (anthropometry/sensors.csv; docs/meter.md) ------------------------------
MAX_WIRE_SENSOR_MASS_G = 150.0  # a draw-wire sensor the shank carries nine of (1.35 kg at most on the leg)
WIRE_RANGE_MARGIN_MM = 20.0  # a sensor's range covers the longest wire plus this (the wire inside the module)


@dataclasses.dataclass(frozen=True)
class SensorPart:
    """One row of ``sensors.csv``: a bought sensor or acquisition part, figures as the maker gives them
    (blank: not given by the cited source)."""

    name: str
    kind: str  # "draw-wire", "fsr", "adc", "acquisition"
    maker: str
    model: str
    range_mm: float | None
    resolution: str
    output: str
    channels: int
    mass_g: float | None
    mount: str
    price: float | None
    currency: str
    per_robot: int
    status: str  # "complete" or "incomplete"
    assumptions: str
    source: str

    def to_json(self):
        return dataclasses.asdict(self)


SENSOR_KINDS = ("draw-wire", "fsr", "adc", "acquisition")


def load_sensors(path=None):
    """``sensors.csv`` (or a file with the same columns) as {name: SensorPart}; a bad figure names its line."""
    from ..patient import anthropometry

    p = anthropometry._data_dir() / "sensors.csv" if path is None else path
    cols = ["name", "kind", "maker", "model", "range_mm", "resolution", "output", "channels", "mass_g", "mount", "price",
            "currency", "per_robot", "status", "assumptions", "source"]
    out = {}
    for r in anthropometry.read_rows(p, cols, "sensors"):
        def num(k, lo=0.0):
            v = r[k].strip()
            if not v:
                return None
            return float(inputs.number(f"sensors line {r.line}: {k}", v, lo))
        kind = r["kind"].strip()
        if kind not in SENSOR_KINDS:
            raise ValueError(f"sensors line {r.line}: kind {kind!r} must be one of {', '.join(SENSOR_KINDS)}")
        out[r["name"].strip()] = SensorPart(r["name"].strip(), kind, r["maker"].strip(), r["model"].strip(), num("range_mm"),
                                            r["resolution"].strip(), r["output"].strip(), int(num("channels", 1) or 1),
                                            num("mass_g"), r["mount"].strip(), num("price"), r["currency"].strip(),
                                            int(num("per_robot", 1) or 1), r["status"].strip(), r["assumptions"].strip(),
                                            r["source"].strip())
    return out


def choose_wire_sensor(longest_wire_mm, catalogue=None, max_mass_g=MAX_WIRE_SENSOR_MASS_G):
    """(the draw-wire sensor to buy, [why each other row was passed over]) for wires up to ``longest_wire_mm``:
    the lightest complete row whose range covers the wire plus WIRE_RANGE_MARGIN_MM and that weighs at most
    ``max_mass_g`` (of equal mass, the shortest range: the finest counts per mm); when none does, the first incomplete row (its figures to be confirmed, said in the reasons),
    else None."""
    cat = load_sensors() if catalogue is None else catalogue
    need = float(longest_wire_mm) + WIRE_RANGE_MARGIN_MM
    ok, why, open_rows = [], [], []
    for s in cat.values():
        if s.kind != "draw-wire":
            continue
        if s.status != "complete" or s.range_mm is None or s.mass_g is None:
            open_rows.append(s)
            why.append(f"{s.name}: figures not all given by its source (range, mass): to confirm on the maker's datasheet")
        elif s.range_mm < need:
            why.append(f"{s.name}: range {s.range_mm:g} mm < {need:.0f} mm needed")
        elif s.mass_g > max_mass_g:
            why.append(f"{s.name}: {s.mass_g:g} g > {max_mass_g:g} g (nine of them on the shank)")
        else:
            ok.append(s)
    if ok:
        return min(ok, key=lambda s: (s.mass_g, s.range_mm, s.name)), why
    return (open_rows[0] if open_rows else None), why


def wire_lengths_over(sensor: SensorGeometry, tc_twist, st_twist, rom_deg, n=9, offset=(0.0, 0.0, 0.0)):
    """(n*n, 3, 3) wire lengths over the ROM grid of a sensor geometry whose frame is the shank frame moved by
    ``offset`` (the wire exits' plane): the markers moved by the PoE of the ankle (Turmell-Bot eq. 7)."""
    from ..core import chain
    from .synthesis import rom_grid

    t1, t2 = rom_grid(rom_deg, n)
    off = np.asarray(offset, float)
    pts = chain.points_fast(tc_twist, st_twist, np.asarray(sensor.markers0) + off, t1, t2) - off
    return np.linalg.norm(pts[:, :, None, :] - np.asarray(sensor.wire_exits)[None], axis=-1)
