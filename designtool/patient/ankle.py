"""Two-axis ankle model (talocrural + subtalar) from a patient, Turmell-Bot paper section 2.2.

Shank frame S (docs/conventions.md): origin PO at the centre of the base plane, x anterior, y to the
subject's left, z proximal; right foot by default. ``theta1`` turns about the TC axis, ``theta2``
about the ST axis; ``g = exp(xi1 theta1) exp(xi2 theta2) g(0)``.

Geometry for stature H (mm), proportions from Drillis & Contini (``anthropometry/``):

* ``d_s = (knee - ankle) H / 4``; ``r1 = (0, 0, -d_s)``; platform plane ``z_p = -(d_s + ankle H)``.
* TC direction ``w_TC = Rz(-a) Rx(-b) z``; ``M1 = r1 - W R w_TC``, ``M2 = r1 + W (1 - R) w_TC``
  with ``W = foot_width H`` and Isman & Inman's ``R``.
* ST direction ``w_ST = Ry(-c) Rz(-d) x``; ``r2 = r1 + Q (cos(90 - c), 0, -sin(90 - c))``;
  ``N1, N2 = r2 -/+ 0.5 foot_length H w_ST``.
* Turmell-Meter: ``r_p = 1.2 foot_width H``, markers A0, B0, C0 at 180, -60, 60 deg on the platform
  circle, base radius ``r_b = 1.3 r_p``, modules of radius ``r_m = 30`` mm above each marker.

Decision (wire exits): each module's three exits are the reference offsets turned with the module,
so that exit 1 faces the base centre for every module (for module A, at 180 deg, the offsets are
exactly those of docs/reference_method.md). Every marker then has the neutral lengths of Table 1's first row
(176.2, 184.9, 184.9 mm at H = 1753). The paper's rows B and C (311.1, 269.9, 293.9) are not
distances from a marker to its own module under any exit layout we found; they are not reproduced.

Left foot: built as the right foot and mirrored through the xz-plane (``M: y -> -y``) point by
point; axis directions as pseudo-vectors ``omega_left = -M omega_right`` (so ``nu_left = M nu_right``).
The same (theta1, theta2) then gives the exact mirror trajectory.
"""
from __future__ import annotations

import dataclasses
import functools

import numpy as np

from ..core import chain, inputs
from ..core.geometry import closest_point_to_line, rx, ry, rz
from ..core.screws import cross3
from . import anthropometry

SIDES = ("right", "left")
SEXES = anthropometry.SEXES
DEFAULT_HEIGHT_MM = 1753.0  # NHANES 2015-2018 men's mean; the Turmell-Bot published design
HEIGHT_RANGE_MM = (1000.0, 2500.0)
# input ranges of a measured foot and of Isman & Inman's Q (mm); virtual patients are held to them too
FOOT_LENGTH_RANGE_MM = (100.0, 400.0)
FOOT_WIDTH_RANGE_MM = (40.0, 200.0)
ST_OFFSET_RANGE_MM = (-50.0, 50.0)
AXIS_ANGLE_RANGE_DEG = (-180.0, 180.0)
MAX_PITCH_MM = 0.1
MODULE_RADIUS_MM = 30.0  # draw-wire exit circle of a sensor module (Turmell-Bot Fig. 10)
SENSOR_PLATFORM_FACTOR = 1.2  # r_p = 1.2 * foot width
SENSOR_BASE_FACTOR = 1.3  # r_b = 1.3 * r_p
MARKER_ANGLES_DEG = (180.0, -60.0, 60.0)  # A, B, C
ANKLE_DEPTH_FACTOR = 0.046  # ankle 0.046 H below the base plane: coronal section and calibration model
# (Turmell-Bot eqs. 18-26 and Fig. 9; docs/reference_method.md)
MIRROR = np.diag([1.0, -1.0, 1.0])


@dataclasses.dataclass(frozen=True)
class AxisAngles:
    """Isman & Inman axis angles (deg): TC transverse ``a``, TC-to-leg ``b``, ST inclination ``c``,
    ST medial deviation ``d`` (docs/reference_method.md)."""

    tc_transverse_deg: float
    tc_leg_deg: float
    st_inclination_deg: float
    st_medial_deviation_deg: float

    def validated(self):
        for f in dataclasses.fields(self):
            inputs.in_range(f"angles.{f.name}", getattr(self, f.name), *AXIS_ANGLE_RANGE_DEG, unit="deg")
        return self


# Presets of the Turmell-Bot paper (section 2.2 and its supplementary S2): published design,
# its +SD / -SD variants. "population-mean" is built from anthropometry/ankle_axes.csv.
PUBLISHED_ANGLES = {
    "published": AxisAngles(-6.0, 80.0, 41.0, -12.0),
    "published+sd": AxisAngles(1.0, 84.0, 50.0, -12.0),
    "published-sd": AxisAngles(-13.0, 76.0, 32.0, -34.0),
}
AXIS_VARIANTS = ("published", "published+sd", "published-sd", "population-mean", "angles", "explicit")


def axis_directions(angles: AxisAngles):
    """``(w_TC, w_ST)`` for the right foot: ``Rz(-a) Rx(-b) z`` and ``Ry(-c) Rz(-d) x`` (kept for the last
    angles asked, keyed by their exact bits: the presets recur design after design)."""
    deg = np.array([angles.tc_transverse_deg, angles.tc_leg_deg, angles.st_inclination_deg,
                    angles.st_medial_deviation_deg], float)
    key = deg.tobytes()
    got = _AXIS_DIRECTIONS.get(key)
    if got is None:
        a, b, c, d = np.radians(deg)
        got = (rz(-a) @ rx(-b) @ np.array([0.0, 0.0, 1.0]), ry(-c) @ rz(-d) @ np.array([1.0, 0.0, 0.0]))
        if len(_AXIS_DIRECTIONS) >= 64:  # bounded: emptied when full
            _AXIS_DIRECTIONS.clear()
        _AXIS_DIRECTIONS[key] = got
    return got[0].copy(), got[1].copy()


_AXIS_DIRECTIONS: dict = {}


@dataclasses.dataclass(frozen=True)
class Axis:
    """A revolute axis: unit ``omega``, moment ``nu = -omega x point`` (mm), ``point`` on it."""

    omega: np.ndarray
    nu: np.ndarray
    point: np.ndarray

    @property
    def twist(self):
        return np.concatenate([self.omega, self.nu])

    @classmethod
    def from_point_direction(cls, point, direction, field="axis"):
        w = inputs.unit_vector(f"{field}.direction", direction)
        p = inputs.vector3(f"{field}.point", point)
        return cls(w, -cross3(w, p), p)

    @classmethod
    def from_screw(cls, omega, nu, field="axis"):
        """Normalize a rounded screw: unit omega, nu scaled alike, pitch <= 0.1 mm projected out.

        The point stored is the foot of the axis nearest the origin, ``omega x nu``.
        """
        w_raw = inputs.vector3(f"{field}.omega", omega)
        m = float(np.abs(w_raw).max())  # scaled first: the norm of [1e300, 1, 0] must not overflow to inf
        n = m * float(np.linalg.norm(w_raw / m)) if m > 0 else 0.0
        if n < 1e-9:
            raise ValueError(f"{field}.omega: zero-length axis direction (norm must be > 0)")
        w = w_raw / m / (n / m)
        v = inputs.vector3(f"{field}.nu", nu) / m / (n / m)
        pitch = float(w @ v)
        if abs(pitch) > MAX_PITCH_MM:
            raise ValueError(f"{field}: pitch |omega_hat . nu| = {abs(pitch):.4g} mm exceeds {MAX_PITCH_MM} mm "
                             "(allowed range [0, 0.1] mm; not a pure rotation)")
        v = v - pitch * w
        return cls(w, v, cross3(w, v))

    def mirrored(self):
        """Left/right mirror: ``omega -> -M omega``, ``point -> M point``."""
        w = -MIRROR @ self.omega
        p = MIRROR @ self.point
        return Axis(w, -cross3(w, p), p)

    def to_json(self):
        return {"omega": self.omega.tolist(), "nu": self.nu.tolist(), "point": self.point.tolist()}


@dataclasses.dataclass(frozen=True)
class PatientSpec:
    """What a user says about a patient. Unset fields take documented defaults.

    Height: ``height_mm``, or ``sex`` + ``percentile`` from the stature data, or the default
    1753 mm. Axes: ``axes_variant`` names a preset, or ``"angles"`` with ``angles``, or
    ``"explicit"`` with ``axes = (tc, st)`` given as :class:`Axis` in this foot's own frame.
    """

    height_mm: float | None = None
    sex: str | None = None
    percentile: float | None = None
    side: str = "right"
    axes_variant: str = "published"
    angles: AxisAngles | None = None
    axes: tuple | None = None
    axes_source: str | None = None
    population: str | None = None
    foot_length_mm: float | None = None  # measured foot, instead of the stature fraction
    foot_width_mm: float | None = None
    st_offset_mm: float | None = None  # Isman & Inman's Q (TC to ST reference point), instead of the mean


@dataclasses.dataclass(frozen=True)
class ResolvedPatient:
    height_mm: float
    side: str
    sex: str
    percentile: float | None
    axes_variant: str
    axes_source: str

    def to_json(self):
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class SensorGeometry:
    """Turmell-Meter geometry (mm): platform markers, base modules and their wire exits."""

    platform_radius_mm: float
    base_radius_mm: float
    module_radius_mm: float
    platform_z_mm: float
    markers0: np.ndarray  # (3, 3): A0, B0, C0
    pm0: np.ndarray  # centroid of the markers
    module_centers: np.ndarray  # (3, 3)
    wire_exits: np.ndarray  # (3 modules, 3 wires, 3)

    def wire_lengths(self, markers):
        """Lengths (..., 3 modules, 3 wires) from each marker (..., 3, 3) to its module's exits."""
        m = np.asarray(markers, float)
        return np.linalg.norm(m[..., :, None, :] - self.wire_exits, axis=-1)

    def with_base_radius(self, base_radius_mm):
        """The same meter with its modules on a base circle of ``base_radius_mm`` (each module centre moved
        along its own radius, its wire exits with it; a mirrored meter stays mirrored)."""
        r = inputs.in_range("sensor base_radius_mm", base_radius_mm, 0, 5000, lo_open=True, unit="mm")
        centres = self.module_centers * (r / self.base_radius_mm)
        exits = self.wire_exits + (centres - self.module_centers)[:, None, :]
        for a in (centres, exits):
            a.setflags(write=False)
        return dataclasses.replace(self, base_radius_mm=float(r), module_centers=centres, wire_exits=exits)

    def to_json(self):
        return {
            "platform_radius_mm": self.platform_radius_mm, "base_radius_mm": self.base_radius_mm,
            "module_radius_mm": self.module_radius_mm, "platform_z_mm": self.platform_z_mm,
            "markers0": {k: v.tolist() for k, v in zip("ABC", self.markers0)}, "pm0": self.pm0.tolist(),
            "module_centers": self.module_centers.tolist(), "wire_exits": self.wire_exits.tolist(),
            "neutral_lengths_mm": self.wire_lengths(self.markers0).tolist(),
        }


@dataclasses.dataclass(frozen=True)
class AnkleModel:
    """The patient's ankle: axes, reference points, Turmell-Meter geometry, forward kinematics."""

    patient: ResolvedPatient
    tc: Axis
    st: Axis
    r1: np.ndarray
    r2: np.ndarray
    M1: np.ndarray
    M2: np.ndarray
    N1: np.ndarray
    N2: np.ndarray
    sensor: SensorGeometry
    proportions: anthropometry.Proportions

    @property
    def foot_width_mm(self):
        return self.proportions.foot_width * self.patient.height_mm

    @property
    def foot_length_mm(self):
        return self.proportions.foot_length * self.patient.height_mm

    @property
    def ankle_height_mm(self):
        return self.proportions.ankle_height * self.patient.height_mm

    def fk_points(self, points, theta1_rad, theta2_rad):
        """Positions (n, k, 3) of platform points (k, 3) at angle arrays (n,), radians."""
        return chain.points_fast(self.tc.twist, self.st.twist, points, theta1_rad, theta2_rad)

    def fk_transforms(self, theta1_rad, theta2_rad):
        return chain.transforms(self.tc.twist, self.st.twist, theta1_rad, theta2_rad)

    def marker_points(self):
        """(4, 3): A0, B0, C0, PM0."""
        return np.vstack([self.sensor.markers0, self.sensor.pm0])

    def to_json(self):
        return {
            "schema": "designtool.ankle/1",
            "patient": self.patient.to_json(),
            "axes": {"talocrural": self.tc.to_json(), "subtalar": self.st.to_json()},
            "points_mm": {k: getattr(self, k).tolist() for k in ("r1", "r2", "M1", "M2", "N1", "N2")},
            "sensor": self.sensor.to_json(),
        }


def resolve_height(spec: PatientSpec):
    """Height (mm), sex and percentile from a spec; errors name the field and its range."""
    sex = spec.sex
    if sex is not None:
        inputs.one_of("sex", sex, SEXES)
    if spec.height_mm is not None and spec.percentile is not None:
        raise ValueError("height_mm: give either a height or a sex + percentile, not both")
    if spec.percentile is not None:
        if sex is None:
            raise ValueError("sex: a percentile needs a sex (one of male, female)")
        p = inputs.in_range("percentile", spec.percentile, 0, 100, lo_open=True, hi_open=True)
        h = anthropometry.stature_model(sex, spec.population).height_mm(p)
        inputs.in_range("height_mm (from percentile)", h, *HEIGHT_RANGE_MM, unit="mm")
        return h, sex, p
    if spec.height_mm is None and sex is not None:  # a sex alone: that sex's mean stature
        h = anthropometry.stature_model(sex, spec.population).mean_mm
        return inputs.in_range("height_mm (mean of sex)", h, *HEIGHT_RANGE_MM, unit="mm"), sex, None
    h = DEFAULT_HEIGHT_MM if spec.height_mm is None else spec.height_mm
    h = inputs.in_range("height_mm", h, *HEIGHT_RANGE_MM, unit="mm")
    return h, (sex or "unspecified"), None


def sensor_geometry(height_mm, proportions, platform_z_mm):
    r_p = SENSOR_PLATFORM_FACTOR * proportions.foot_width * height_mm
    r_b = SENSOR_BASE_FACTOR * r_p
    ang = np.radians(MARKER_ANGLES_DEG)
    ring = np.stack([np.cos(ang), np.sin(ang), np.zeros(3)], -1)
    markers = r_p * ring + np.array([0.0, 0.0, platform_z_mm])
    centers = r_b * ring
    exits = np.stack([centers[i] + q for i, q in enumerate(_module_exits())])
    return SensorGeometry(r_p, r_b, MODULE_RADIUS_MM, platform_z_mm, markers, markers.mean(0), centers, exits)


@functools.lru_cache(maxsize=None)
def _module_exits():
    """The wire exits of the three modules about their centres (3 of (3, 3)): constants of the marker angles."""
    ang = np.radians(MARKER_ANGLES_DEG)
    c60, s60 = np.cos(np.pi / 3), np.sin(np.pi / 3)
    local = MODULE_RADIUS_MM * np.array([[1.0, 0.0, 0.0], [-c60, s60, 0.0], [-c60, -s60, 0.0]])
    return tuple(local @ rz(ang[i] - np.pi).T for i in range(3))


def _mirror_model(m: AnkleModel):
    M = MIRROR
    s = m.sensor
    sensor = SensorGeometry(s.platform_radius_mm, s.base_radius_mm, s.module_radius_mm, s.platform_z_mm,
                            s.markers0 @ M, s.pm0 @ M, s.module_centers @ M, s.wire_exits @ M)
    return dataclasses.replace(
        m, tc=m.tc.mirrored(), st=m.st.mirrored(), r1=M @ m.r1, r2=M @ m.r2, M1=M @ m.M1, M2=M @ m.M2,
        N1=M @ m.N1, N2=M @ m.N2, sensor=sensor)


def build_ankle_model(spec: PatientSpec = PatientSpec()) -> AnkleModel:
    """Ankle model for a patient spec (Turmell-Bot section 2.2; docs/reference_method.md)."""
    inputs.one_of("side", spec.side, SIDES)
    inputs.one_of("axes_variant", spec.axes_variant, AXIS_VARIANTS)
    height, sex, pct = resolve_height(spec)
    prop = anthropometry.load_proportions()
    meas = anthropometry.load_ankle_measures()
    if spec.foot_length_mm is not None:  # a measured foot replaces the stature fraction
        foot = inputs.in_range("foot_length_mm", spec.foot_length_mm, *FOOT_LENGTH_RANGE_MM, unit="mm")
        prop = dataclasses.replace(prop, foot_length=foot / height)
    if spec.foot_width_mm is not None:
        foot = inputs.in_range("foot_width_mm", spec.foot_width_mm, *FOOT_WIDTH_RANGE_MM, unit="mm")
        prop = dataclasses.replace(prop, foot_width=foot / height)
    Q = meas["Q"].mean if spec.st_offset_mm is None else inputs.in_range("st_offset_mm", spec.st_offset_mm,
                                                                           *ST_OFFSET_RANGE_MM, unit="mm")
    R = meas["R"].mean
    d_s = (prop.knee_height - prop.ankle_height) * height / 4.0
    z_p = -(d_s + prop.ankle_height * height)
    W = prop.foot_width * height
    Lf = prop.foot_length * height
    sensor = sensor_geometry(height, prop, z_p)
    variant = spec.axes_variant
    source = spec.axes_source or variant

    if variant == "explicit":
        if spec.axes is None or len(spec.axes) != 2:
            raise ValueError("axes: the 'explicit' variant needs two axes (talocrural, subtalar)")
        tc_in, st_in = spec.axes
        zaxis = (np.zeros(3), np.array([0.0, 0.0, 1.0]))
        r1 = closest_point_to_line(tc_in.point, tc_in.omega, *zaxis)
        if abs(tc_in.omega @ st_in.omega) > 1 - 1e-9:
            raise ValueError("axes: the talocrural and subtalar axes are parallel")
        r2 = closest_point_to_line(st_in.point, st_in.omega, r1, tc_in.omega)
        tc = Axis(tc_in.omega, -cross3(tc_in.omega, r1), r1)
        st = Axis(st_in.omega, -cross3(st_in.omega, r2), r2)
        w_tc, w_st = tc.omega, st.omega
        side_build = spec.side  # explicit axes are already in this foot's frame
    else:
        if variant == "angles":
            if spec.angles is None:
                raise ValueError("angles: the 'angles' variant needs four axis angles a, b, c, d (deg)")
            angles = spec.angles.validated()
        elif variant == "population-mean":
            angles = AxisAngles(meas["tc_transverse_angle"].mean, meas["tc_leg_angle"].mean,
                                meas["st_inclination"].mean, meas["st_medial_deviation"].mean)
        else:
            angles = PUBLISHED_ANGLES[variant]
        w_tc, w_st = axis_directions(angles)
        r1 = np.array([0.0, 0.0, -d_s])
        phi = np.radians(90.0 - angles.st_inclination_deg)
        r2 = r1 + Q * np.array([np.cos(phi), 0.0, -np.sin(phi)])
        tc = Axis(w_tc, -cross3(w_tc, r1), r1)
        st = Axis(w_st, -cross3(w_st, r2), r2)
        side_build = "right"

    model = AnkleModel(
        patient=ResolvedPatient(height, spec.side, sex, pct, variant, source),
        tc=tc, st=st, r1=r1, r2=r2,
        M1=r1 - W * R * w_tc, M2=r1 + W * (1 - R) * w_tc,
        N1=r2 - 0.5 * Lf * w_st, N2=r2 + 0.5 * Lf * w_st,
        sensor=sensor, proportions=prop)
    if spec.side == "left" and side_build == "right":
        model = _mirror_model(model)
    elif spec.side == "left":
        # explicit axes are given for the left foot; the sensor still mirrors
        ms = _mirror_model(model)
        model = dataclasses.replace(model, sensor=ms.sensor)
    return model
