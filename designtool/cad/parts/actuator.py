"""Printed actuator parts (issues 22, 27): per motor a cable drum on its own axle and bearings, a horn
coupler that gives the drum the servo's torque only, a bridge that carries the axle's bearings, and the
actuator unit that holds the motors and the Bowden stops (docs/actuation.md).

Everything that mates with a bought part is generated from the maker's figures: the motor's case
envelope, output axis and horn pattern from ``motor_geometry.csv`` (:mod:`designtool.mechanism.drives`),
the 608 bearings from ``bearings.csv``, screws, nuts and washers from :mod:`designtool.cad.hardware`.
A motor family whose drawing was not read has no printed unit (:func:`refusal`).

Cell frame (one motor): x across the case, y along its long side, z up from the bottom of the unit's
plate; the output axis is the z axis through the origin. Heights (:class:`Stack`): the plate, the case
standing on its back face, the horn face (``HORN_T_MM`` above the case: an assumption the coupling's
axial play absorbs), the coupler, the drum, the axle's nut and shim, the bridge's beam with its two
bearings. Radii: the groove's root is ``r_w - cable_d / 2`` so the seated cable's centre runs at the
winding radius ``r_w = pulley_mm / 2`` that the kinematics, counts and torques use.

Load path: the cable's pull goes drum -> threaded axle -> two 608 bearings in the bridge's beam -> bridge
-> plate; the servo turns the drum through an Oldham coupling (the coupler's tongue in the Oldham disc's slot, its
tongue in the drum's slot, at right angles): each slides in its slot, so the horn sees the torque and at most the
flanks' friction (``actuator_checks``).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .. import geometry as g
from .. import hardware as hw
from .common import PartSpec
from ..strength import StrengthResult, skin_section

# -- the groove (issue 27 item 4: a real groove, its root at r_w - cable_d / 2) -----------------------
GROOVE_GAP_MM = hw.MIN_WALL_MM  # ridge between neighbouring wraps: the printable minimum wall
GROOVE_FIT_MM = 0.3  # groove radius over the cable radius (assumption)
GROOVE_DEPTH_CABLES = 0.75  # core surface this many cable diameters above the root (the cable sits 3/4 sunk)
GROOVE_MARGIN_MM = 1.0  # core band above and below the groove
GROOVE_STEP_DEG = 2.0  # sweep step of the groove (the helix is a polyline of this angle)
FLANGE_MM = 4.0  # top flange radius over the winding radius
FLANGE_T_MM = 7.0  # room for the radial M3 clamp screw with 2 mm walls
SET_SCREW_PILOT_D = 2.5  # M3 set screw, thread-forming in the print

# -- the motor side ------------------------------------------------------------------------------------
CASE_FIT_MM = 0.3  # clearance per side between the case and the cradle (printing allowance + the case tolerance)
CRADLE_WALL_MM = 3.0
CRADLE_H_MM = 12.0
WIRE_GAP_MM = 16.0  # opening in the cradle's far wall for the servo's cables (connector position not read)
HORN_T_MM = 3.0  # horn face above the case (assumption: the drawing's horn height was not read; the slots' axial
# play SLOT_PLAY_MM and the gaps GAP_MM take +/- 1 mm of it)
HORN_CLEAR_MM = 2.0  # around the horn disc
# Oldham coupling: the coupler (on the horn) has a tongue along x, the Oldham disc a slot along x under and a tongue
# along y over, the drum a slot along y: each slides in its slot, so the horn gets the torque and the slots' friction
COUPLER_CLAMP_MM = 2.8  # coupler material under the horn screws' heads (above the boss's bore)
COUPLER_DISC_MM = COUPLER_CLAMP_MM + 2.0 + 0.5  # the coupler's disc: clamp, the M2 head (k 2.0), 0.5 mm
TONGUE_H_MM = 4.5  # tongues' height
SLOT_PLAY_MM = 1.0  # axial play above each tongue in its slot (and the horn height assumption)
GAP_MM = 1.0  # between the coupler, the Oldham disc and the drum
TONGUE_W_MM = 6.0
TONGUE_FIT_MM = 0.15  # per side: the cables only pull, the torque keeps one flank of each slot loaded
TONGUE_R_MM = 24.0  # half length of the tongues; the slots run out through the rims (free radial travel)
DISC_R_MM = 12.5  # the coupler's clamp disc (the horn screws' counterbores inside it, 2 mm walls)
OLDHAM_T_MM = TONGUE_H_MM + 3.0  # the Oldham disc's plate: the coupler's slot under it, 3 mm over the slot
OLDHAM_R_MM = TONGUE_R_MM + 1.5
FRICTION_DOG = 0.3  # static friction of a printed tongue in a printed slot (PLA on PLA, assumption: no datasheet)
CONTACT_R_MM = TONGUE_R_MM - 3.0  # the flanks' contact radius (a tongue turned in its slot bears near its ends)
DRUM_SLOT_MM = TONGUE_H_MM + SLOT_PLAY_MM  # the drum's slot depth; the axle nut's passage and trap above it
NUT_PASS_R_MM = 7.6  # the M8 nut (e 14.38 mm) passes into its trap through this
HUB_WALL_MM = 3.5
HUB_R_MM = TONGUE_R_MM + 2.0

# -- the axle and the bridge ---------------------------------------------------------------------------
M2_CLEAR_D = 2.4  # ISO 273 medium clearance for M2
M2_HEAD_D, M2_HEAD_K = 3.8, 2.0  # ISO 4762 M2: dk max, k max
AXLE = hw.M8  # DIN 976-1 M8 threaded rod, nuts ISO 4032, shims DIN 988 8 x 14 x 0.5
SHIM_T_MM = 0.5
BEAM_T_MM = 20.0  # the bridge's beam: two 608s at its faces
POST_T_MM = 8.0
BRIDGE_W_MM = 34.0  # along y: 6 mm walls beside the bearing pockets
FOOT_L_MM, FOOT_T_MM = 12.0, 10.0
FOOT_BOLT = hw.M4
BEARING_FIT_MM = 0.05  # per side on the bearing's outer diameter: a light press (printing shrinks holes)

# -- the Bowden stop (pretension adjuster) ---------------------------------------------------------------
M6_CLEAR_D, M6_NUT_S, M6_NUT_M = 6.4, 10.0, 5.2  # ISO 273 medium clearance; ISO 4032 s and m max of M6
STOP_W_MM = 24.0  # Bowden stop column section (x and y): safety factor >= 2 at 150 N (cad/strength.py style)
PLATE_T_MM = 6.0
CELL_GAP_MM = 4.0
FLEET_DESIGN_DEG = 1.9  # the stop is placed for this fleet angle (the check's limit: FLEET_LIMIT_DEG)
FLEET_LIMIT_DEG = 2.0  # grooved drums: about 2 deg at most, else the cable climbs the ridge (issue 27 item 5)

def iso4762_length(size, need_mm, limit_mm=None):
    """The shortest ISO 4762 length of ``size`` >= ``need_mm`` (and <= ``limit_mm``), None if none: ISO 4762:2004
    Table 1 as anthropometry/fastener_lengths.csv has it (:func:`designtool.cad.hardware.screw_lengths`)."""
    fits = [L for L in hw.screw_lengths("socket", size) if L >= need_mm - 1e-9 and (limit_mm is None or L <= limit_mm + 1e-9)]
    return min(fits) if fits else None


@dataclasses.dataclass(frozen=True)
class DrumGeometry:
    """Sizes of one drum (mm): winding radius (the seated cable's centre), groove root, pitch, turns, heights."""

    winding_r: float
    cable_d: float
    pitch: float
    groove_r: float
    turns: float  # working + safety
    working_turns: float
    safety_wraps: float
    groove_h: float
    outer_r: float
    height: float  # hub + groove band + top flange

    @property
    def root_r(self):
        """Groove root: the seated cable's centre lies one cable radius outside it, on the winding radius."""
        return self.winding_r - self.cable_d / 2.0

    @property
    def centre_r(self):
        return self.root_r + self.groove_r

    @property
    def core_r(self):
        return self.root_r + GROOVE_DEPTH_CABLES * self.cable_d

    @property
    def z_groove0(self):
        """Height (drum frame) of the groove's first turn (the bottom: the working turns, then the safety wraps)."""
        return HUB_T_MM + GROOVE_MARGIN_MM + 1.5 * self.groove_r

    @property
    def working_span_mm(self):
        """Axial span of the working turns: the cable's tangent point runs over it (the fleet)."""
        return self.working_turns * self.pitch

    @property
    def groove_length_mm(self):
        """Cable the groove holds: ``2 pi r`` per turn (the helix pitch adds a negligible ``sqrt(1 + (p / 2 pi r)^2)``)."""
        return 2 * math.pi * self.winding_r * self.turns * math.sqrt(1 + (self.pitch / (2 * math.pi * self.winding_r)) ** 2)


HUB_T_MM = DRUM_SLOT_MM + AXLE.nut_m + 0.2 + HUB_WALL_MM  # the Oldham disc's slot, the axle nut trap, a wall


def groove_width_mm(groove_r, depth_mm):
    """Axial width of the groove (:func:`groove_profile`) where it meets the core, ``depth_mm`` above its root."""
    u = -groove_r + depth_mm
    lo = -math.sqrt(max(groove_r ** 2 - u ** 2, 0.0))
    hi = math.sqrt(groove_r ** 2 - u ** 2) if u <= -groove_r / math.sqrt(2.0) else groove_r * math.sqrt(2.0) + u
    return hi - lo


def drum_geometry(drum, cable_d_mm):
    """:class:`DrumGeometry` of a program drum (:class:`designtool.mechanism.program.Drum`) and a cable."""
    r = drum.diameter_mm / 2.0
    groove_r = cable_d_mm / 2.0 + GROOVE_FIT_MM
    pitch = groove_width_mm(groove_r, GROOVE_DEPTH_CABLES * cable_d_mm) + GROOVE_GAP_MM
    turns = drum.total_turns
    groove_h = turns * pitch + 3.0 * groove_r + 2 * GROOVE_MARGIN_MM
    if r - cable_d_mm / 2 - AXLE.clearance_d / 2 < 3.0:
        raise ValueError(f"pulley_mm: a {drum.diameter_mm:g} mm drum leaves under 3 mm of core around the M8 axle")
    return DrumGeometry(r, cable_d_mm, pitch, groove_r, turns, drum.working_turns, drum.safety_wraps, groove_h,
                        r + FLANGE_MM, HUB_T_MM + groove_h + FLANGE_T_MM)


def groove_profile(geo):
    """The groove's section in the meridian plane, (u, v) = (r - centre_r, z - helix z), counter-clockwise:
    the seat (a circle of the groove radius from 135 to 270 deg), its 45 deg roof (printable upright without
    support) and the open side beyond the core."""
    gr = geo.groove_r
    pts = [(gr * math.cos(math.radians(a)), gr * math.sin(math.radians(a))) for a in np.linspace(135.0, 270.0, 10)]
    # the roof runs at 45 deg out past the core (a cable thicker than 1.2 mm puts the core beyond the seat's centre:
    # a flat ceiling there would be an overhang inside the material; groove_width_mm assumes this roof)
    core_u = geo.core_r - geo.centre_r
    uc = core_u + 0.05 if core_u > 0 else 0.0
    out = max(gr + 1.0, uc + 0.5)
    return pts + [(out, -gr), (out, gr * math.sqrt(2.0) + uc), (uc, gr * math.sqrt(2.0) + uc)]


def groove_solid(geo):
    """The helical groove: :func:`groove_profile` swept along the helix ``z = z0 + p phi / 2 pi`` (a mesh
    of rings every ``GROOVE_STEP_DEG``, capped at both ends)."""
    import manifold3d as m3

    prof = np.array(groove_profile(geo))
    n_steps = int(math.ceil(360.0 * geo.turns / GROOVE_STEP_DEG))
    phi = np.linspace(0.0, 2 * math.pi * geo.turns, n_steps + 1)
    zc = geo.z_groove0 + geo.pitch * phi / (2 * math.pi)
    r = geo.centre_r + prof[:, 0]
    M = len(prof)
    verts = np.empty((n_steps + 1, M, 3))
    verts[..., 0] = r[None, :] * np.cos(phi)[:, None]
    verts[..., 1] = r[None, :] * np.sin(phi)[:, None]
    verts[..., 2] = zc[:, None] + prof[None, :, 1]
    tris = []
    for k in range(n_steps):
        a, b = k * M, (k + 1) * M
        for j in range(M):
            j1 = (j + 1) % M
            tris += [(a + j, b + j, b + j1), (a + j, b + j1, a + j1)]
    last = n_steps * M
    tris += [(0, j, j + 1) for j in range(1, M - 1)] + [(last, last + j + 1, last + j) for j in range(1, M - 1)]
    mesh = m3.Mesh(vert_properties=verts.reshape(-1, 3).astype(np.float32), tri_verts=np.array(tris, np.uint32))
    solid = m3.Manifold(mesh)
    if solid.volume() <= 0:  # the winding order of the rings: flip to outward normals
        mesh = m3.Mesh(vert_properties=verts.reshape(-1, 3).astype(np.float32),
                       tri_verts=np.array(tris, np.uint32)[:, ::-1].copy())
        solid = m3.Manifold(mesh)
    return solid


def _bar_2d(r, w, along_x=True):
    """A bar of half length ``r`` and width ``w`` through the centre, along x or y (a cross-section)."""
    import manifold3d as m3

    sq = m3.CrossSection.square([2 * r, w]).translate([-r, -w / 2])
    return sq if along_x else sq.rotate(90.0)


def drum_solid(geo: DrumGeometry):
    """The drum (print face z = 0: the hub face over the coupler): hub with the Oldham disc's slot and the axle's
    nut trap, the cored groove band, the top flange with the cable's entry and its M3 set screw."""
    import manifold3d as m3

    seg = hw.SEGMENTS_LARGE
    solid = g.cylinder(HUB_R_MM, HUB_T_MM, segments=seg) + g.cylinder(geo.core_r, geo.groove_h + 0.02, z0=HUB_T_MM - 0.01,
                                                                   segments=seg)
    solid += g.cylinder(geo.outer_r, FLANGE_T_MM, z0=HUB_T_MM + geo.groove_h, segments=seg)
    solid -= groove_solid(geo)
    # the Oldham disc's tongue runs in a slot along y (out through the rim), the axle nut passes into its trap above
    import manifold3d as m3

    seat = _bar_2d(HUB_R_MM + 2.0, TONGUE_W_MM + 2 * TONGUE_FIT_MM, along_x=False) + m3.CrossSection.circle(
        NUT_PASS_R_MM, hw.SEGMENTS_SMALL * 2)
    solid -= g.prism(seat, DRUM_SLOT_MM + 1.0, -1.0)
    solid -= g.hex_prism((0.0, 0.0), AXLE.nut_trap_s, AXLE.nut_m + 0.2 + 0.01, DRUM_SLOT_MM - 0.01)
    solid -= g.cylinder(AXLE.clearance_d / 2 - 0.3, geo.height + 2, z0=-1.0)  # the rod: a close fit (8.7 mm)
    # cable entry: axial hole through the top flange at the groove's end, clamped by a radial M3 set screw
    a_end = 2 * math.pi * geo.turns
    p = (geo.winding_r * math.cos(a_end), geo.winding_r * math.sin(a_end))
    z_top = HUB_T_MM + geo.groove_h
    z_end = geo.z_groove0 + geo.turns * geo.pitch
    solid -= g.cylinder(geo.cable_d / 2 + 0.3, z_top + FLANGE_T_MM + 1 - z_end, p, z_end - 0.5 * geo.groove_r)
    screw = m3.Manifold.cylinder(geo.outer_r + 1.0, SET_SCREW_PILOT_D / 2, SET_SCREW_PILOT_D / 2, hw.SEGMENTS_SMALL)
    screw = screw.rotate([0.0, 90.0, 0.0]).rotate([0.0, 0.0, math.degrees(a_end)]).translate([0, 0, z_top + FLANGE_T_MM / 2])
    return solid - screw


@dataclasses.dataclass(frozen=True)
class Stack:
    """Heights in the cell frame (mm, z up from the plate's bottom) and the screws' lengths of one motor."""

    case_top: float
    horn_face: float
    drum_z: float  # drum frame origin (its hub face)
    drum_top: float
    beam_z: float  # the beam's underside
    beam_top: float
    rod_mm: int  # DIN 976-1 M8 rod length
    horn_screw_mm: int  # ISO 4762 M2 length
    horn_engage_mm: float  # thread engaged in the horn
    exit_z: float  # the Bowden hole's axis (mid working span)
    stop_y: float  # the stop column's centre (y)
    fleet_deg: float


def stack(mg, geo):
    """The :class:`Stack` of a motor's drawing figures ``mg`` and a drum."""
    case_top = PLATE_T_MM + mg.case_d_mm
    horn_face = case_top + HORN_T_MM
    drum_z = horn_face + COUPLER_DISC_MM + GAP_MM + OLDHAM_T_MM + GAP_MM
    drum_top = drum_z + geo.height
    beam_z = drum_top + AXLE.nut_m + SHIM_T_MM
    beam_top = beam_z + BEAM_T_MM
    rod_end = beam_top + SHIM_T_MM + AXLE.nut_m + 2 * AXLE.pitch
    rod_mm = int(math.ceil(rod_end - (drum_z + DRUM_SLOT_MM)))
    L = iso4762_length(mg.horn_thread.split("x")[0], COUPLER_CLAMP_MM + 1.0, COUPLER_CLAMP_MM + mg.horn_thread_depth_mm)
    if L is None:
        raise ValueError(f"motor family {mg.family}: no ISO 4762 {mg.horn_thread} length engages 1..{mg.horn_thread_depth_mm} mm")
    z_mid = drum_z + geo.z_groove0 + geo.working_span_mm / 2
    lf = max(geo.working_span_mm / 2 / math.tan(math.radians(FLEET_DESIGN_DEG)), HUB_R_MM + 6.0, BRIDGE_W_MM / 2 + 4.0)
    lf = float(math.ceil(lf))
    return Stack(case_top, horn_face, drum_z, drum_top, beam_z, beam_top, rod_mm, L, L - COUPLER_CLAMP_MM, z_mid,
                 lf + STOP_W_MM / 2, math.degrees(math.atan(geo.working_span_mm / 2 / lf)))


def record_parts(rec):
    """(motor, program drum, cable diameter, peak tension per cable) of a design record."""
    from ...sim import mujoco as S

    motor = S.motor_of(rec)
    drum = S.drum_of(rec)
    act = rec.actuation
    cable_d = act.cable_diameter_mm if act is not None and act.cable_diameter_mm else hw.CABLE_D_MM
    peaks = tuple(float(t) if math.isfinite(t) else float(act.t_max_n) for t in act.peak_tension_n)
    return motor, drum, cable_d, peaks


def motor_geometry(rec):
    """The drawing figures (:class:`designtool.mechanism.drives.MotorGeometry`) of the record's motor."""
    from ...mechanism import drives

    motor, _, _, _ = record_parts(rec)
    return drives.geometry_of(motor)


def refusal(rec):
    """Why the record's motor gets no printed unit (its drawing figures are not in motor_geometry.csv), or None."""
    mg = motor_geometry(rec)
    return None if mg.printable else mg.why_not()


def _cell_w(mg):
    return 2 * (_post_x(mg) + POST_T_MM + FOOT_L_MM)


def _post_x(mg):
    """Inner face of the bridge's posts: clear of the cradle wall and of the drum's hub."""
    return max(mg.case_w_mm / 2 + CASE_FIT_MM + CRADLE_WALL_MM + 1.0, HUB_R_MM + 2.0)


def _cell_y(mg, st):
    """(y_min, y_max) of a cell's plate: behind the case's cradle to past the stop."""
    return (mg.axis_from_end_mm - mg.case_h_mm - CASE_FIT_MM - CRADLE_WALL_MM, st.stop_y + STOP_W_MM / 2)


def _cells(mg, st):
    """Cell origins (x, y) in the unit frame: two half-units (rows) of two motors."""
    lo, hi = _cell_y(mg, st)
    pitch_x = _cell_w(mg) + CELL_GAP_MM
    return [((i - 0.5) * pitch_x, j * (hi - lo + 10.0)) for j in range(2) for i in range(2)]


def _unit_origin(rec):
    return np.array([0.0, rec.radii.robot_base + 120.0, 0.0])  # beside the robot, +y of the shank base


def _at(rec, xy, z, R=None):
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = _unit_origin(rec) + [xy[0], xy[1], z]
    return T


def motor_frames(rec):
    """Per motor the 4 x 4 frame of its output axis (origin on the unit's plate bottom, z the axis, x across
    the case): where the case of the drawing stands (the checks place the maker's envelope there)."""
    mg, geo, st = _sizes(rec)
    return tuple(_at(rec, c, 0.0) for c in _cells(mg, st))


def _sizes(rec):
    motor, drum, cable_d, _ = record_parts(rec)
    from ...mechanism import drives

    mg = drives.geometry_of(motor)
    if not mg.printable:
        raise ValueError(mg.why_not())
    geo = drum_geometry(drum, cable_d)
    return mg, geo, stack(mg, geo)


def drum_part(rec):
    """The drum PartSpec (quantity 4, one per motor)."""
    motor, drum, cable_d, _ = record_parts(rec)
    mg, geo, st = _sizes(rec)
    return PartSpec("cable_drum", f"cable drum for {motor.model}: winding diameter {2 * geo.winding_r:g} mm (groove root "
                    f"{geo.root_r:.3f} mm + the {cable_d:.2f} mm cable's radius), {geo.working_turns:g} + {geo.safety_wraps:g} "
                    f"turns of {geo.pitch:g} mm pitch, on an M8 axle, M3 set-screw clamp",
                    drum_solid(geo), (), tuple(_at(rec, c, st.drum_z) for c in _cells(mg, st)), quantity=4, body="actuator",
                    purchased=(("ISO 4026 set screw M3 x 6", 1, "cable clamp on the drum"),
                               (f"DIN 976-1 threaded rod M8, cut to {st.rod_mm} mm", 1, "drum axle"),
                               ("ISO 4032 hex nut M8", 3, "axle: one in the drum's trap, one on its top, one on the bridge"),
                               ("DIN 988 shim ring 8 x 14 x 0.5", 2, "axle: under and over the bridge's bearings"),
                               ("608-2RS ball bearing (8 x 22 x 7)", 2, "drum axle bearings, pressed into the bridge")))


def horn_holes(mg):
    """Indices and (x, y) of the horn's tapped holes the coupler uses: those whose screw heads clear its tongue."""
    out = []
    for k in range(mg.horn_holes):
        a = 2 * math.pi * (k + 0.5) / mg.horn_holes
        xy = (mg.horn_pcd_mm / 2 * math.cos(a), mg.horn_pcd_mm / 2 * math.sin(a))
        if abs(xy[1]) - (M2_HEAD_D / 2 + hw.FIT_MM) >= TONGUE_W_MM / 2 + 0.5:
            out.append((k, xy))
    return out


def coupler_solid(mg):
    """The horn coupler (print face z = 0 on the horn): a clamp disc over the horn's screw circle (clearance holes,
    counterbores for the heads) and a tongue along x; a bore over the horn's boss."""
    import manifold3d as m3

    solid = g.prism(m3.CrossSection.circle(DISC_R_MM, hw.SEGMENTS_SMALL * 2), COUPLER_DISC_MM)
    solid += g.prism(_bar_2d(TONGUE_R_MM, TONGUE_W_MM), COUPLER_DISC_MM + TONGUE_H_MM)
    solid -= g.cylinder(mg.boss_d_mm / 2 + 0.5, mg.boss_h_mm + 0.5 + 1.0, z0=-1.0)  # over the boss only
    for _, xy in horn_holes(mg):
        solid -= g.cylinder(M2_CLEAR_D / 2, COUPLER_DISC_MM + 2, xy, -1.0)
        solid -= g.cylinder(M2_HEAD_D / 2 + hw.FIT_MM, COUPLER_DISC_MM, xy, COUPLER_CLAMP_MM)
    return solid


def oldham_solid():
    """The Oldham disc (print face z = 0: its slotted side): a slot along x for the coupler's tongue, out through
    the rim, and a tongue along y on top into the drum's slot."""
    import manifold3d as m3

    solid = g.prism(m3.CrossSection.circle(OLDHAM_R_MM, hw.SEGMENTS_LARGE), OLDHAM_T_MM)
    solid -= g.prism(_bar_2d(OLDHAM_R_MM + 2.0, TONGUE_W_MM + 2 * TONGUE_FIT_MM), TONGUE_H_MM + SLOT_PLAY_MM + 1.0, -1.0)
    return solid + g.prism(_bar_2d(TONGUE_R_MM, TONGUE_W_MM, along_x=False), TONGUE_H_MM, OLDHAM_T_MM)


def coupler_part(rec):
    motor, _, _, _ = record_parts(rec)
    mg, geo, st = _sizes(rec)
    n = len(horn_holes(mg))
    return PartSpec("horn_coupler", f"horn coupler for {motor.model}: {n} of the horn's {mg.horn_holes} {mg.horn_thread} holes "
                    f"on {mg.horn_pcd_mm:g} mm PCD, a tongue into the Oldham disc (torque only)", coupler_solid(mg), (),
                    tuple(_at(rec, c, st.horn_face) for c in _cells(mg, st)), quantity=4, body="actuator",
                    purchased=((f"ISO 4762 socket head cap screw M2 x {st.horn_screw_mm}", n,
                                f"coupler to the horn ({st.horn_engage_mm:.1f} mm into the horn's {mg.horn_thread_depth_mm:g} mm "
                                "thread; ISO 4762 Table 1)"),))


def oldham_part(rec):
    mg, geo, st = _sizes(rec)
    return PartSpec("oldham_disc", "Oldham disc between the horn coupler and the drum: slot along x under, tongue along y "
                    "over (the drum's axle and the servo's may be out of line; only torque passes)", oldham_solid(), (),
                    tuple(_at(rec, c, st.horn_face + COUPLER_DISC_MM + GAP_MM) for c in _cells(mg, st)), quantity=4,
                    body="actuator")


_BRIDGE_R = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # print (X, Y, Z) -> cell (x, -z.., y)


def bridge_solid(mg, st):
    """The bridge (print frame: its U profile in X-Y, X across, Y up from the plate, extruded BRIDGE_W_MM along Z):
    two posts with feet, the beam with the axle's two bearing pockets."""
    import manifold3d as m3

    xi = _post_x(mg)
    xo = xi + POST_T_MM
    top = st.beam_top - PLATE_T_MM
    bz = st.beam_z - PLATE_T_MM
    prof = (m3.CrossSection.square([2 * xo, BEAM_T_MM]).translate([-xo, bz])
            + m3.CrossSection.square([POST_T_MM, top]).translate([xi, 0.0])
            + m3.CrossSection.square([POST_T_MM, top]).translate([-xo, 0.0])
            + m3.CrossSection.square([2 * (xo + FOOT_L_MM), FOOT_T_MM]).translate([-xo - FOOT_L_MM, 0.0])
            - m3.CrossSection.square([2 * xi, FOOT_T_MM + 1.0]).translate([-xi, -1.0]))
    solid = g.prism(prof, BRIDGE_W_MM)
    along_y = lambda r, y0, h, x=0.0, z=BRIDGE_W_MM / 2: m3.Manifold.cylinder(h, r, r, hw.SEGMENTS_LARGE // 2).rotate(  # noqa: E731
        [-90.0, 0.0, 0.0]).translate([x, y0, z])
    d_b = 22.0 + 2 * BEARING_FIT_MM
    solid -= along_y(d_b / 2, bz - 1.0, 7.0 + 1.0)
    solid -= along_y(d_b / 2, top - 7.0, 8.0)
    solid -= along_y(6.0, bz, BEAM_T_MM + 1.0)
    for x in (-(xo + FOOT_L_MM / 2), xo + FOOT_L_MM / 2):
        for z in (6.0, BRIDGE_W_MM - 6.0):
            solid -= along_y(FOOT_BOLT.clearance_d / 2, -1.0, FOOT_T_MM + 2.0, x, z)
    return solid


def bridge_part(rec):
    mg, geo, st = _sizes(rec)
    L = iso4762_length("M4", FOOT_T_MM + PLATE_T_MM)
    return PartSpec("drum_bridge", "drum bridge: two 608 bearings carry the drum's axle (the cable's pull goes to the plate, "
                    "not the servo); print on its side", bridge_solid(mg, st), (),
                    tuple(_at(rec, (c[0], c[1] + BRIDGE_W_MM / 2), PLATE_T_MM, _BRIDGE_R) for c in _cells(mg, st)),
                    quantity=4, body="actuator",
                    purchased=((f"ISO 4762 socket head cap screw M4 x {L}", 4, "bridge feet to the plate (ISO 4762 Table 1)"),
                               ("ISO 4032 hex nut M4", 4, "bridge feet: pressed into the plate's traps from below")))


def unit_part(rec):
    """The actuator base PartSpec (one per motor): base plate, the motor's cradle (the case's envelope + CASE_FIT_MM), strap slots,
    nut traps for the bridges' feet, two a Bowden stop with the M6 barrel-adjuster hole and nut trap (print face z = 0)."""
    import manifold3d as m3

    motor, drum, cable_d, _ = record_parts(rec)
    mg, geo, st = _sizes(rec)
    W, H, a = mg.case_w_mm, mg.case_h_mm, mg.axis_from_end_mm
    lo_y, hi_y = _cell_y(mg, st)
    cells = [(0.0, 0.0)]  # one motor per base (fits the 180 mm bed; print 4)
    cw = _cell_w(mg)
    solid = g.box([-cw / 2, lo_y, 0.0], [cw / 2, hi_y, PLATE_T_MM])
    xo = _post_x(mg) + POST_T_MM
    for cx, cy in cells:
        y0, y1 = cy + a - H - CASE_FIT_MM, cy + a + CASE_FIT_MM
        x0, x1 = cx - W / 2 - CASE_FIT_MM, cx + W / 2 + CASE_FIT_MM
        ring = g.box([x0 - CRADLE_WALL_MM, y0 - CRADLE_WALL_MM, PLATE_T_MM], [x1 + CRADLE_WALL_MM, y1 + CRADLE_WALL_MM,
                                                                               PLATE_T_MM + CRADLE_H_MM])
        ring -= g.box([x0, y0, PLATE_T_MM - 1], [x1, y1, PLATE_T_MM + CRADLE_H_MM + 1])
        ring -= g.box([cx - WIRE_GAP_MM / 2, y0 - CRADLE_WALL_MM - 1, PLATE_T_MM - 1],
                      [cx + WIRE_GAP_MM / 2, y0 + 1, PLATE_T_MM + CRADLE_H_MM + 1])
        solid += ring
        # strap slots beside the cradle (hook-and-loop tie over the case, clear of the coupler's sweep)
        ys = cy + a - H + 3.0
        for sx in (x0 - CRADLE_WALL_MM - 3.0, x1 + CRADLE_WALL_MM):
            solid -= g.box([sx, ys, -1.0], [sx + 3.0, ys + 14.0, PLATE_T_MM + 1.0])
        # the bridge's feet: M4 nut traps from below
        for x in (cx - xo - FOOT_L_MM / 2, cx + xo + FOOT_L_MM / 2):
            for y in (cy - BRIDGE_W_MM / 2 + 6.0, cy + BRIDGE_W_MM / 2 - 6.0):
                solid -= g.cylinder(FOOT_BOLT.clearance_d / 2, PLATE_T_MM + 2, (x, y), -1.0)
                solid -= g.hex_prism((x, y), FOOT_BOLT.nut_s - 0.1, FOOT_BOLT.nut_m, -0.01, 90.0)
        # Bowden stop on the cable's line (x = winding radius), placed for the fleet angle
        sx, sy = cx + geo.winding_r, cy + st.stop_y
        col = g.box([sx - STOP_W_MM / 2, sy - STOP_W_MM / 2, 0.0], [sx + STOP_W_MM / 2, sy + STOP_W_MM / 2,
                                                                     st.exit_z + STOP_W_MM / 2])
        hole = m3.Manifold.cylinder(STOP_W_MM + 2, M6_CLEAR_D / 2, M6_CLEAR_D / 2, hw.SEGMENTS_SMALL)
        hole = hole.rotate([-90.0, 0.0, 0.0]).translate([sx, sy - STOP_W_MM / 2 - 1, st.exit_z])
        nut = g.hex_prism((0.0, 0.0), M6_NUT_S - 0.1, M6_NUT_M + 0.4).rotate([-90.0, 0.0, 0.0]).translate(
            [sx, sy - STOP_W_MM / 2 + 2.0, st.exit_z])
        solid += col
        solid -= hole + nut
    return PartSpec("actuator_unit", f"actuator base: one {motor.model} in its cradle ({CASE_FIT_MM:g} mm clearance on "
                    f"the maker's {W:g} x {H:g} mm case), Bowden stops {st.stop_y - STOP_W_MM / 2:.0f} mm from the drums "
                    f"(fleet {st.fleet_deg:.2f} deg) with an M6 barrel adjuster (print 4)", solid, (),
                    tuple(_at(rec, c, 0.0) for c in _cells(mg, st)), quantity=4, body="actuator",
                    purchased=(("hook-and-loop tie 12 mm x 200 mm", 1, "holds each servo in its cradle"),
                               ("M6 barrel adjuster, 25 mm", 1, "Bowden housing seat and coarse pretension"),
                               ("ISO 4032 hex nut M6", 1, "adjuster lock nuts, pressed into the stops' traps (0.1 mm "
                                "under the nut's width across flats)")))


def actuator_parts(rec):
    """(drum, coupler, Oldham disc, bridge, unit) PartSpecs of a design record; () when the motor's drawing figures are not
    in motor_geometry.csv (:func:`refusal`: the build says so on the BOM)."""
    if refusal(rec) is not None:
        return ()
    return drum_part(rec), coupler_part(rec), oldham_part(rec), bridge_part(rec), unit_part(rec)


def strength(rec, printer):
    """Closed-form estimates (cad/strength.py style) under the largest peak motor-side tension T:

    * coupler: horn screws bearing on the clamp disc ``F = tau / (n R_pcd)``, ``sigma = F / (d t)``;
      Oldham tongues bearing on their flanks ``tau / (2 r_c)`` over the tongue's height and 2 mm;
    * drum core as a cantilever from the hub, ``M = T h``, ``sigma = M r_o / I`` of the cored tube;
    * bridge beam (simply supported between the posts): ``M = T L / 4``, ``sigma = M c / I``;
    * Bowden stop column as a cantilever from the plate: ``sigma = (T z) c / I_eff``.
    """
    if refusal(rec) is not None:
        return []
    motor, drum, cable_d, peaks = record_parts(rec)
    mg, geo, st = _sizes(rec)
    cap = rec.document["actuation"]["settings"]["capstan_factor"]
    T = cap * max(peaks)
    tau_nmm = T * geo.winding_r
    Y = printer.material.yield_mpa
    n = len(horn_holes(mg))
    F = tau_nmm / (n * mg.horn_pcd_mm / 2)
    out = [StrengthResult("horn_coupler", f"horn screw bearing, {F:.0f} N per {mg.horn_thread} screw",
                          F / (mg.horn_screw_d_mm * COUPLER_CLAMP_MM), Y, "sigma = (tau / (n R_pcd)) / (d t)")]
    f_t = tau_nmm / (2 * CONTACT_R_MM)
    out.append(StrengthResult("oldham_disc", f"tongue bearing on its flank, {f_t:.0f} N",
                              f_t / (TONGUE_H_MM * 2.0), Y, "sigma = (tau / (2 r_c)) / (h x 2 mm contact)"))
    rc, ri = geo.root_r, AXLE.clearance_d / 2 - 0.3
    h = HUB_T_MM + geo.groove_h
    out.append(StrengthResult("cable_drum", f"core bending at the hub, {T:.0f} N at {h:.0f} mm",
                              T * h * rc / (math.pi * (rc ** 4 - ri ** 4) / 4), Y, "sigma = (T h) r_o / (pi (r_o^4 - r_i^4) / 4)"))
    # the cable pulls along y: the posts bend as cantilevers from their feet (each half the pull at the beam)
    h_post = st.beam_z + BEAM_T_MM / 2 - PLATE_T_MM
    I = POST_T_MM * BRIDGE_W_MM ** 3 / 12.0
    out.append(StrengthResult("drum_bridge", f"post bending, {T / 2:.0f} N at {h_post:.0f} mm per post",
                              T / 2 * h_post * (BRIDGE_W_MM / 2) / I, Y, "sigma = (T / 2 h) c / I"))
    I, c = skin_section(STOP_W_MM, STOP_W_MM, printer)
    out.append(StrengthResult("actuator_unit", f"Bowden stop bending at the plate, {T:.0f} N at {st.exit_z:.0f} mm",
                              T * st.exit_z * c / I, Y, "sigma = (T z) c / I_eff"))
    return out
