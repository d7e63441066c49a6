"""The design pipeline: a patient spec and :class:`DesignOptions` -> :class:`Design` with its named checks.

:func:`build_design` runs the whole chain (Turmell-Bot sections 2.3-3): ankle model -> synthesis ->
ROM grid (lengths, strokes, moment arms) -> screw analysis (antagonism) -> collision (coronal arc,
3D clearance) -> checks. The manifest (JSON) of a design is written by :mod:`designtool.io.manifest`;
nothing here reads or writes files.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json

import numpy as np

from ..core import inputs
from ..core.checks import Check
from ..mechanism import actuation, collision, loads, statics, synthesis, turmell
from ..patient.ankle import AnkleModel, PatientSpec, build_ankle_model
from ..patient import anthropometry

DEFAULT_MAX_STROKE_MM = 150.0  # the stroke the printed drum and unit carry (docs/actuation.md "The stroke budget")
METHOD = "turmell-bot/1"
# input ranges of a fixed printed size: a robot ring radius below 10 mm cannot hold a foot (1e-320 mm was
# taken and then blamed on the axes), a ring hole step below 0.1 deg is no step (1e-320 overflowed the
# snapping to NaN anchors); step 0 means no snapping
ROBOT_RADIUS_RANGE_MM = (10.0, 500.0)
ANCHOR_STEP_RANGE_DEG = (0.1, 90.0)


@dataclasses.dataclass(frozen=True)
class DesignOptions:
    """What a user may set besides the patient: ROM (deg), extra poses for the setup sheet (deg),
    the clearance limit (mm), the stroke budget (mm), the load case (weight, posture, therapy
    envelope) and the actuator side (tension bounds, pulley, speed, friction, cable)."""

    rom_deg: dict = dataclasses.field(default_factory=lambda: dict(synthesis.DEFAULT_ROM_DEG))
    extra_poses_deg: tuple = ()
    clearance_mm: float = collision.DEFAULT_CLEARANCE_MM
    max_stroke_mm: float = DEFAULT_MAX_STROKE_MM
    load_case: loads.LoadCase = loads.LoadCase()
    actuation: actuation.ActuationOptions = actuation.ActuationOptions()
    # a printed size (docs/population.md): fixed robot radii (mm; unset: scaled from the patient), the ring
    # hole step the anchor angles about the pivot snap to (deg; unset or 0: none), the slider range for the
    # foot length (mm; unset: no slider check) and the ROM grid (n x n) of the checks
    robot_platform_radius_mm: float | None = None
    robot_base_radius_mm: float | None = None
    anchor_step_deg: float | None = None
    foot_length_range_mm: tuple | None = None
    grid_n: int = synthesis.GRID_N
    # hand edits of the geometry (designtool design --edit, issue 24): ((cable 1..4, "platform" | "base",
    # angle about the pivot in deg), ...), applied after synthesis and snapping; they enter the id
    anchor_edits: tuple = ()
    # chosen anchor holes (docs/optimize.md): ((4 platform), (4 base)) angles about the pivot (deg, this foot's
    # frame, from the anterior x axis) on the robot radii; unset: the synthesis' anchors (eqs. 44-49)
    anchor_angles_deg: tuple | None = None

    def _checked_base(self):
        """Options with every field checked (input checks; errors name the field and its range)."""
        rom = synthesis.check_rom(self.rom_deg)
        extra = []
        for i, (tc, st) in enumerate(self.extra_poses_deg):
            tc = inputs.in_range(f"pose[{i}].talocrural_deg", tc, *rom["talocrural"], unit="deg")
            st = inputs.in_range(f"pose[{i}].subtalar_deg", st, *rom["subtalar"], unit="deg")
            extra.append((tc, st))
        return DesignOptions(rom, tuple(extra), inputs.in_range("clearance_mm", self.clearance_mm, 0, 100, unit="mm"),
                             inputs.in_range("max_stroke_mm", self.max_stroke_mm, 0, 1000, lo_open=True, unit="mm"),
                             self.load_case.checked(), self.actuation.checked())

    def checked(self):
        """Options with every field checked, the printed-size fields included."""
        return dataclasses.replace(self._checked_base(), **self._checked_size(),
                                   anchor_edits=check_anchor_edits(self.anchor_edits))

    def _checked_size(self):
        radii = {name: None if r is None else inputs.in_range(name, r, *ROBOT_RADIUS_RANGE_MM, unit="mm")
                 for name, r in (("robot_platform_radius_mm", self.robot_platform_radius_mm),
                                 ("robot_base_radius_mm", self.robot_base_radius_mm))}
        step = self.anchor_step_deg
        if step is not None and (isinstance(step, bool) or step != 0):  # 0: no snapping
            step = inputs.in_range("anchor_step_deg (0: no snapping)", step, *ANCHOR_STEP_RANGE_DEG, unit="deg")
        foot = self.foot_length_range_mm
        if foot is not None:
            if len(foot) != 2:
                raise ValueError("foot_length_range_mm: needs two numbers LO HI (mm)")
            lo = inputs.in_range("foot_length_range_mm lo", foot[0], 0, 500, unit="mm")
            foot = (lo, inputs.in_range("foot_length_range_mm hi", foot[1], lo, 500, unit="mm"))
        return dict(radii, anchor_step_deg=step, foot_length_range_mm=foot,
                    grid_n=inputs.integer("grid_n", self.grid_n, 2, 101),
                    anchor_angles_deg=_checked_anchor_angles(self.anchor_angles_deg))

    @property
    def fixed_size(self):
        """True when a printed size's radii, ring step or slider are set."""
        return (self.robot_platform_radius_mm, self.robot_base_radius_mm, self.anchor_step_deg,
                self.foot_length_range_mm) != (None, None, None, None)


def _checked_anchor_angles(angles):
    """``((4 platform), (4 base))`` angles in deg within [-360, 360], as a tuple of tuples (or None)."""
    if angles is None:
        return None
    if not isinstance(angles, (list, tuple)) or len(angles) != 2 \
            or any(not isinstance(r, (list, tuple, np.ndarray)) or len(r) != 4 for r in angles):
        raise ValueError("anchor_angles_deg: needs two rows of four angles (platform, base), deg about the pivot")
    return tuple(tuple(inputs.in_range(f"anchor_angles_deg.{ring}[{i + 1}]", v, -360, 360, unit="deg")
                       for i, v in enumerate(row)) for ring, row in zip(("platform", "base"), angles))


@dataclasses.dataclass(frozen=True)
class Design:
    model: AnkleModel
    layout: synthesis.Layout
    options: DesignOptions
    poses_deg: tuple
    neutral_lengths_mm: np.ndarray
    min_lengths_mm: np.ndarray
    max_lengths_mm: np.ndarray
    coronal: collision.CoronalSection
    clearance: collision.Clearance
    moments_neutral: np.ndarray  # (4, 2) N*mm per N
    checks: tuple
    design_id: str
    actuation: actuation.Actuation  # loads, therapy envelope, motors, pulleys, cable, stiffness

    @property
    def rom_deg(self):
        return self.options.rom_deg

    @property
    def passed(self):
        return all(c.passed for c in self.checks)

    @property
    def failed_checks(self):
        return tuple(c.name for c in self.checks if not c.passed)


def design_id(height_mm, side, sex, tc_twist, st_twist, rom_deg, poses_deg, clearance_mm, max_stroke_mm,
              load_case_doc=None, actuation_options_doc=None, foot_mm=None, size=None, anchor_edits=None, anchors_deg=None):
    """The 12-hex id of a design: sha256 of its inputs (also recomputed from a manifest by
    :func:`designtool.io.manifest.recompute_id`, so an edited manifest is recognised). The load case and
    actuation options enter as their documents (``to_json``), which the manifest keeps under ``inputs``."""
    norm = {
        "method": METHOD, "height_mm": round(float(height_mm), 6), "side": side, "sex": sex,
        "axes": [np.round(np.asarray(tc_twist, float), 9).tolist(), np.round(np.asarray(st_twist, float), 9).tolist()],
        "rom": {k: [float(x) for x in v] for k, v in rom_deg.items()},
        "poses": [[float(x) for x in p] for p in poses_deg],
        "clearance_mm": float(clearance_mm), "max_stroke_mm": float(max_stroke_mm),
    }
    if load_case_doc is not None:
        norm["load_case"] = load_case_doc
        norm["actuation"] = actuation_options_doc
    blob = json.dumps(norm, sort_keys=True, separators=(",", ":")).encode()
    did = hashlib.sha256(blob).hexdigest()[:12]
    extra = _id_extra_norm(foot_mm, size, anchors_deg)  # a measured foot / a printed size / holes (id_extras)
    if anchor_edits:  # hand edits (design --edit)
        extra["anchor_edits"] = [[int(c), str(e), round(float(a), 6)] for c, e, a in anchor_edits]
    if not extra:
        return did
    blob = json.dumps({"id": did, **extra}, sort_keys=True, separators=(",", ":")).encode()
    return hashlib.sha256(blob).hexdigest()[:12]


def id_extras(model, options):
    """The id inputs a measured foot and a printed size add (empty without them, so such ids are unchanged):
    ``foot_mm`` = [foot length, foot width] when the foot is not the standard proportion, ``size`` =
    [robot platform radius, robot base radius, anchor step, foot-length range, grid n] when a size is fixed
    or the grid is not the default. The manifest keeps them under ``inputs``."""
    extra = {}
    std = anthropometry.load_proportions()
    if (model.proportions.foot_length, model.proportions.foot_width) != (std.foot_length, std.foot_width):
        extra["foot_mm"] = [model.foot_length_mm, model.foot_width_mm]
    if options.fixed_size or options.grid_n != synthesis.GRID_N:
        extra["size"] = [options.robot_platform_radius_mm, options.robot_base_radius_mm, options.anchor_step_deg,
                         None if options.foot_length_range_mm is None else list(options.foot_length_range_mm),
                         options.grid_n]
    if options.anchor_edits:
        extra["anchor_edits"] = [list(e) for e in options.anchor_edits]
    if options.anchor_angles_deg is not None:
        extra["anchors_deg"] = [list(r) for r in options.anchor_angles_deg]
    return extra


def _id_extra_norm(foot_mm, size, anchors_deg=None):
    """``foot_mm`` and ``size`` as they enter the id (floats rounded, the grid an int): the same after a
    JSON round trip."""
    def num(x):
        return None if x is None else round(float(x), 6)

    extra = {}
    if foot_mm is not None:
        extra["foot_mm"] = [num(x) for x in foot_mm]
    if size is not None:
        rp, rb, step, foot, n = size
        extra["size"] = [num(rp), num(rb), num(step), None if foot is None else [num(x) for x in foot], int(n)]
    if anchors_deg is not None:
        extra["anchors_deg"] = [[round(float(x), 6) for x in r] for r in anchors_deg]
    return extra


def _design_id(model, rom, poses, clearance_mm, max_stroke_mm, options):
    return design_id(model.patient.height_mm, model.patient.side, model.patient.sex, model.tc.twist, model.st.twist,
                     rom, poses, clearance_mm, max_stroke_mm, options.load_case.to_json(), options.actuation.to_json(),
                     **id_extras(model, options))


def build_design(spec: PatientSpec = PatientSpec(), options: DesignOptions = DesignOptions()) -> Design:
    """Synthesize and check a design (Turmell-Bot sections 2.3-3)."""
    if not isinstance(spec, PatientSpec):
        raise ValueError(f"spec: must be a PatientSpec, got {type(spec).__name__}")
    if not isinstance(options, DesignOptions):
        raise ValueError(f"options: must be a DesignOptions, got {type(options).__name__}")
    options = options.checked()
    rom, extra = options.rom_deg, options.extra_poses_deg
    clearance_mm, max_stroke_mm = options.clearance_mm, options.max_stroke_mm
    model = build_ankle_model(spec)
    layout = synthesis.layout_for(model)
    layout, sensor_radii = _size_layout(model, layout, options)
    if options.robot_base_radius_mm is not None:
        model = _meter_outside_base_ring(model, sensor_radii[1])
    (a, b), (c, d) = rom["talocrural"], rom["subtalar"]
    poses = ((0.0, 0.0), (a, c), (a, d), (b, c), (b, d), *extra)
    t1, t2 = synthesis.rom_grid(rom, options.grid_n)
    kin, kin0 = layout.kinematics(t1, t2), layout.kinematics(0.0, 0.0)  # the chain on the grid and at neutral, once
    lengths, neutral, moments = kin.lengths, kin0.lengths[0], kin.moments
    ant = synthesis.antagonism(moments)
    load = loads.patient_load(options.load_case, model.patient.height_mm, model.patient.sex, model.foot_length_mm,
                              model.ankle_height_mm, layout.platform_z_mm)
    act = actuation.size_actuators(turmell.TurmellBot(layout, rom), np.stack([t1, t2], -1), load, options.actuation,
                                   kin, kin0)
    s = model.sensor
    coronal = collision.coronal_section(model.patient.height_mm, *sensor_radii, model.proportions)
    clear = collision.clearance_3d(layout, model.r1, s.pm0, coronal.body_radius_mm, t1, t2, clearance_mm, kin.anchors)
    stroke = lengths.max(0) - lengths.min(0)
    rom_max = max(abs(a), abs(b))
    n_bad = int(np.sum(~ant["antagonistic"]))
    min_arm = float(np.abs(moments).min())
    fc = statics.force_closure_planar(np.swapaxes(moments, -1, -2))
    n = options.grid_n
    checks = _slider_checks(model, options)
    checks += (
        Check("force_closure", bool(fc.all()), float(fc.mean()), 1.0,
              f"share of the {n} x {n} ROM grid where the cables balance any TC/ST moment"),
        Check("equal_neutral_lengths", float(np.ptp(neutral)) < 1e-6, float(np.ptp(neutral)), 1e-6,
              "spread of the four neutral cable lengths (mm): equal by construction when both anchors of a cable "
              "share their angle about the pivot; holes at different angles on the two rings fail it"),
        Check("no_singularity", n_bad == 0, float(n_bad), 0.0,
              f"poses x joints without a cable turning each way by more than {synthesis.SINGULAR_TOL_MM} mm "
              f"(grid {n} x {n}); smallest |moment arm| {min_arm:.2f} mm"),
        Check("clearance", clear.min_clearance_mm >= clearance_mm, clear.min_clearance_mm, clearance_mm,
              "smallest cable-to-body distance over the ROM grid (mm)"),
        Check("coronal_arc_covers_rom", coronal.arc_deg >= rom_max, coronal.arc_deg, rom_max,
              "coronal-section arc before contact (deg) against the largest TC excursion"),
        Check("stroke_within_limits", float(stroke.max()) <= max_stroke_mm and float(lengths.min()) > 0,
              float(stroke.max()), max_stroke_mm, "largest cable stroke over the ROM (mm)"),
        *load_checks(act),
    )
    did = _design_id(model, rom, poses, clearance_mm, max_stroke_mm, options)
    return Design(model, layout, options, poses, neutral, lengths.min(0), lengths.max(0), coronal, clear,
                  kin0.moments[0], checks, did, act)


def load_checks(act: actuation.Actuation):
    """``therapy_envelope`` (required peak tension against t_max, with where it occurs and the share
    of the ROM held) and ``cable_strength`` (breaking strength against safety factor x peak
    motor-side tension)."""
    e = act.envelope
    w = act.where()
    p, c = w["pose_deg"], w["corner_nm"]
    peak = e.required_peak_n
    where = (f"at TC {p['talocrural']:.1f} / ST {p['subtalar']:.1f} deg, corner ({c['talocrural']:+g}, "
             f"{c['subtalar']:+g}) N*m, " + (f"cable {w['cable']}" if w["cable"] else "no tension distribution exists"))
    n = int(round(np.sqrt(len(act.poses_deg))))
    env = Check("therapy_envelope", bool(np.isfinite(peak) and peak <= e.t_max_n), peak, e.t_max_n,
                f"required peak tension (N) to hold the weight plus every corner of the therapy box "
                f"|tau_TC| <= {act.load.therapy_torque_nm[0]:g}, |tau_ST| <= {act.load.therapy_torque_nm[1]:g} N*m "
                f"with T >= {e.t_min_n:g} N over the {n} x {n} ROM grid; peak {where}; "
                f"envelope held on {100 * e.held_share:.1f} % of the ROM")
    cab = act.cable
    name = "no cable of the table" if cab is None else f"{cab.name} (breaking {cab.breaking_strength_n:.0f} N)"
    strength = Check("cable_strength", act.cable_ok, float("nan") if cab is None else cab.breaking_strength_n,
                     act.required_breaking_n,
                     f"{name} against safety factor {act.options.safety_factor:g} x peak motor-side tension (N), "
                     f"capstan factor {act.capstan_factor:.3f}")
    return (env, strength) + ((motor_check(act),) if act.motor_choice is not None else ())


def motor_check(act: actuation.Actuation):
    """``motor_capacity``: a motor of the catalogue (or the one forced) that fits the demand by
    ``actuation.motor_fits`` (rated >= RMS, the peak within the maker's measured N-T curve, the speed on that
    curve at the peak torque >= the peak speed; docs/actuation.md); value = the peak torque demand (N*m),
    limit = the chosen motor's peak limit (NaN when none fits)."""
    ch = act.motor_choice
    m = ch.motor
    need = f"RMS {ch.torque_rms_nm:.2f} N*m, peak {ch.torque_peak_nm:.2f} N*m, {ch.speed_peak_rpm:.1f} rpm"
    if m is None:
        rej = "; ".join(f"{v.motor.name}: {v.why()}" for v in ch.verdicts)
        return Check("motor_capacity", False, ch.torque_peak_nm, float("nan"), f"no motor fits {need}: {rej}")
    v = ch.verdict
    return Check("motor_capacity", True, ch.torque_peak_nm, m.peak_limit_nm(ch.peak_derating),
                 f"{m.name} ({m.model}): rated {m.rated_torque_nm:.2f} N*m, peak within "
                 f"{m.peak_limit_text(ch.peak_derating)}, {v.speed_at_peak_rpm:.1f} rpm at the peak torque, against {need}")


def _size_layout(model, layout, options):
    """The layout on a printed size's fixed robot radii (sensor radii = robot radii / robot factor), its
    anchors snapped to the ring holes; returns it with the sensor radii the coronal section uses."""
    s = model.sensor
    radii = (s.platform_radius_mm, s.base_radius_mm)
    if options.robot_platform_radius_mm is not None or options.robot_base_radius_mm is not None:
        f = synthesis.ROBOT_RADIUS_FACTOR
        radii = (radii[0] if options.robot_platform_radius_mm is None else options.robot_platform_radius_mm / f,
                 radii[1] if options.robot_base_radius_mm is None else options.robot_base_radius_mm / f)
        layout = synthesis.synthesize_layout(model.tc, model.st, s.platform_z_mm, *radii, model.patient.side)
    if options.anchor_angles_deg is not None:
        layout = place_anchors(layout, *options.anchor_angles_deg)
    if options.anchor_step_deg:
        layout = snap_anchors(layout, options.anchor_step_deg)
    if options.anchor_edits:
        layout = move_anchors(layout, options.anchor_edits)
    return layout, radii


def _meter_outside_base_ring(model, size_sensor_base_mm):
    """The Turmell-Meter's module circle never inside the published ratio to the robot's base ring (Turmell-Bot
    section 2.3: robot radii = 0.8 x the meter's, the modules outside the cables): on a size or an optimised
    design whose base ring has grown past 0.8 x the patient's meter base, the modules move out to
    ``robot base radius / 0.8``; elsewhere the patient's meter as it is (docs/meter.md, "The meter on an
    enlarged base ring")."""
    s = model.sensor
    if s.base_radius_mm >= size_sensor_base_mm - 1e-9:
        return model
    return dataclasses.replace(model, sensor=s.with_base_radius(size_sensor_base_mm))


def _slider_checks(model, options):
    """``foot_length_in_slider`` when the options carry a slider range, else nothing."""
    if options.foot_length_range_mm is None:
        return ()
    lo, hi = options.foot_length_range_mm
    foot = model.foot_length_mm
    return (Check("foot_length_in_slider", lo <= foot <= hi, float(foot), float(hi),
                  f"foot length (mm) within the platform slider range {lo:.1f}..{hi:.1f} mm"),)


def snap_anchors(layout: synthesis.Layout, step_deg) -> synthesis.Layout:
    """Anchors moved to the nearest ring hole: each anchor's angle about its pivot is rounded to a
    multiple of ``step_deg`` (measured from the x axis) on the same ring radius. A cable's platform and
    base anchors share their angle about the pivot, so they snap alike and the neutral lengths stay
    equal. Rounding is symmetric in the angle, so a left design snaps as the mirror of its right twin."""
    step_deg = inputs.in_range("anchor_step_deg", step_deg, *ANCHOR_STEP_RANGE_DEG, unit="deg")
    step = np.radians(synthesis.snap_step_deg(layout.robot_platform_radius_mm, layout.robot_base_radius_mm, step_deg))
    out = {}
    for key, centre, r in (("platform_anchors", layout.pivot_platform, layout.robot_platform_radius_mm),
                           ("base_anchors", layout.pivot_base, layout.robot_base_radius_mm)):
        v = getattr(layout, key)[:, :2] - centre[:2]
        ang = step * np.round(np.arctan2(v[:, 1], v[:, 0]) / step)
        out[key] = centre + r * np.stack([np.cos(ang), np.sin(ang), np.zeros(4)], -1)
    return dataclasses.replace(layout, **out)


ANCHOR_ENDS = ("platform", "base")


def check_anchor_edits(edits, field="anchor_edits"):
    """Hand edits of anchors as ``((cable, end, angle_deg), ...)``: cable 1..4, end ``platform`` or
    ``base``, the angle about the pivot in [-180, 180] deg; one edit per cable end; returned sorted by
    cable and end (the order enters the id)."""
    if not isinstance(edits, (list, tuple)):
        raise ValueError(f"{field}: must be a list of [cable, end, angle_deg]")
    out = {}
    for i, e in enumerate(edits):
        if not isinstance(e, (list, tuple)) or len(e) != 3:
            raise ValueError(f"{field}[{i}]: must be [cable 1..4, platform|base, angle about the pivot in deg]")
        c = inputs.integer(f"{field}[{i}] cable", e[0], 1, 4)
        end = inputs.one_of(f"{field}[{i}] end", e[1], ANCHOR_ENDS)
        a = inputs.in_range(f"{field}[{i}] angle_deg", e[2], -180.0, 180.0, unit="deg")
        if (c, end) in out:
            raise ValueError(f"{field}[{i}]: cable {c} {end} is edited twice")
        out[(c, end)] = a
    return tuple((c, end, out[(c, end)]) for c, end in sorted(out, key=lambda k: (k[0], ANCHOR_ENDS.index(k[1]))))


def move_anchors(layout: synthesis.Layout, edits) -> synthesis.Layout:
    """Anchors moved by hand (``DesignOptions.anchor_edits``): the anchor of ``cable`` at ``end`` put at
    ``angle_deg`` about its pivot on the same ring radius (the angle of the manifest's
    ``*_angle_about_pivot_deg``). Every design check then runs on the moved geometry."""
    out = {"platform": layout.platform_anchors.copy(), "base": layout.base_anchors.copy()}
    for cable, end, angle in check_anchor_edits(edits):
        centre = layout.pivot_platform if end == "platform" else layout.pivot_base
        r = layout.robot_platform_radius_mm if end == "platform" else layout.robot_base_radius_mm
        t = np.radians(angle)
        out[end][cable - 1] = centre + r * np.array([np.cos(t), np.sin(t), 0.0])
    return dataclasses.replace(layout, platform_anchors=out["platform"], base_anchors=out["base"])

def place_anchors(layout: synthesis.Layout, platform_deg, base_deg) -> synthesis.Layout:
    """Anchors on the layout's robot rings (centred on the pivot) at the given angles about the pivot (deg,
    from the x axis): the holes chosen by the optimiser (docs/optimize.md) or a technician."""
    out = {}
    for key, centre, r, ang in (("platform_anchors", layout.pivot_platform, layout.robot_platform_radius_mm, platform_deg),
                                ("base_anchors", layout.pivot_base, layout.robot_base_radius_mm, base_deg)):
        a = np.radians(np.asarray(ang, float))
        out[key] = centre + r * np.stack([np.cos(a), np.sin(a), np.zeros(4)], -1)
    return dataclasses.replace(layout, **out)
