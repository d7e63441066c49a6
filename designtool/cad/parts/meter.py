"""The Turmell-Meter's printed parts, mounted on the robot (issue 28; docs/meter.md): the sensor base
bolted under the shank-side ring with M8 bolts and spacers ("we used spacers and 8 mm steel bolts to
fasten the two plates supporting the sensors", Turmell-Bot section 4.3), the three wire modules hung under
it, and three marker brackets bolted on the platform ring's top face, beside and behind the foot (nothing
under the sole). The layout (module and marker angles) is chosen from the cable geometry
(:func:`designtool.mechanism.sensing.meter_layout`): a module and its marker in three of the four gaps
between the cables, clear of the bridge ends, the anchor posts and the sole plates."""
from __future__ import annotations

import dataclasses
import functools
import math

import manifold3d as m3
import numpy as np

from .. import geometry as g
from .. import hardware as hw
from .. import joints as J
from .. import sensor_drawings as SD
from ...mechanism import sensing
from .fairlead import post_footprint
from .common import (ARC_T, CONFIGS, DOWN, POST_BOSS_R, PartSpec, RING_JOINT, SPLICE_KEEP_MM, cut_all,
                     gap_positions, per_record, platform_ring_t, polar_angle, post_angles, eyelet_footprint, ring_step_deg, stack, translation)
from . import meter_module as MM
from . import ring as _ring
from . import shank as _shank
from .meter_module import (COLUMN_R, COLUMN_SCREW_R, MODULE_DEPTH_MM, MODULE_FLOOR_MM, MODULE_TOP_CLEAR_MM,  # noqa: F401
                           POCKET_CLEAR_MM, POCKET_WALL_MM, SENSOR)

SENSOR_BASE_Z = -hw.PLATE_T - hw.SPLICE_BAR_T  # under the shank base and its splice bars
MODULE_HANG_MM = 2 * hw.PLATE_T  # modules hang below the sensor base's splice-bar layer and the tips of its M8 bolts
MODULE_SPACER_MM = hw.PLATE_T + MODULE_HANG_MM  # spacer between the sensor base and a module (past its own 6 mm splice bars)
# the sensor module (docs/meter.md, "The module"): a printed holder of three draw-wire sensors standing on its floor,
# made from the sensor's drawing (cad/sensor_drawings.py), hung on the sensor base by three M4 screws in a central column
# (its plan, the one home of its outline: cad/parts/meter_module.py)
LUG_T = 8.0  # the column's top above the nut windows (the screws' grip in the module)
WINDOW_H = 10.0  # a nut window under the lug: washer, nut and the screw's end, open to the column's side
NOZZLE_HOLE_D = 6.0  # the wire exit's hole in the floor (the boss's diameter is not given: assumption)
MODULE_TOP_Z = SENSOR_BASE_Z - MODULE_SPACER_MM  # the column's top against the spacers
EXIT_PLANE_Z = MODULE_TOP_Z - MODULE_DEPTH_MM  # the wire exits' mouths (the module floors' underside): z = 0 of the
# identification frame
MOUNT_R_OFFSET_MM = 9.0  # the meter's M8 mounts this far outside the robot base circle (clear of its M4 hole circle)
MOUNT_SPACER_MM = hw.SPLICE_BAR_T  # M8 spacer between the base ring and the sensor base (the splice-bar layer)
MOUNT_TAB_R = 11.0  # sensor base tab round an M8 mount
WIRE_MARGIN_MM = 10.0  # a marker's wire keeps this from the sole plates as set for the patient (the slider setting;
# the fore plate over its whole foot-length travel)
FOOT_ZONE_MM = 100.0  # ... and from the foot over them, this high


@per_record
def mount_points(rec):
    """[(name, xy)] of the meter's four M8 mounts (shank frame): on the robot base circle + MOUNT_R_OFFSET_MM about
    the base pivot, one in each gap between the fixed ring's cables, at the angle farthest from the cables and
    the modules (their cups hang under the mount's nut), and clear of the shank base's centering guide (mid gap)
    and spacer bolt (a quarter gap after it)."""
    piv = np.asarray(rec.pivot_base[:2], float)
    ang = [polar_angle(np.asarray(a.base[:2]) - piv) for a in rec.anchors]
    lay = meter_layout(rec)
    mods = [a % 360.0 for a in lay.angles_deg]
    r = rec.radii.robot_base + MOUNT_R_OFFSET_MM
    dist = lambda a, b: abs((a - b + 180.0) % 360.0 - 180.0)  # noqa: E731
    # a mount's washer and nut keep 1 mm from a module's M4 spacers (the module itself hangs under the bolts' tips,
    # sensor_base checks it): the least angle between them about the shank axis (each module on its centre radius)
    need = COLUMN_SCREW_R + hw.SPACER_OD_MM / 2 + hw.M8.washer_d2 / 2 + 1.0
    d_mods = [math.degrees(math.acos(float(np.clip((r * r + rb * rb - need * need) / (2 * r * rb), -1.0, 1.0))))
              for rb in (lay.centre_radius_mm(k) for k in range(3))]
    # ... and from the cuts of the base rings' splits (the shank base's, the reconfigurable one's: made without the mounts): the spacer and nut, the
    # splice bolts either side of a cut (the farther 20 mm along the ring) and their walls
    lanes = _ring_lanes(rec)
    d_cut = math.degrees((max(hw.M8.washer_d2, hw.SPACERS["M8"][1]) / 2 + SPLICE_KEEP_MM + max(hw.SPLICE_GAPS_MM)
                          + hw.M4.clearance_d / 2) / r)
    # ... and from a cable: its base eyelet's bolts (one step or more either side, on the reconfigurable ring's hole
    # nearest the cable: half a step off at most) with their bosses, and the mount's washer
    rr = rec.radii.robot_base
    c0, b1, _ = eyelet_footprint(rr, 0.0)
    d_edge = max(8.0, math.degrees((float(np.linalg.norm(b1 - c0)) + POST_BOSS_R + hw.M8.washer_d2 / 2 + 1.0) / r)
                 + ring_step_deg(rr) / 2)
    out = []
    for k, (mid, gap) in enumerate(gap_positions(ang)):
        a = np.arange(mid - gap / 2, mid + gap / 2, 0.5)  # the candidates' scores at once (the same float operations)
        score = np.min([dist(a, mid - gap / 2) - d_edge, dist(a, mid + gap / 2) - d_edge, *(dist(a, m) - d_mod for m, d_mod in zip(mods, d_mods)),
                        3.0 * (dist(a, mid) - 6.0), 3.0 * (dist(a, mid + gap / 4) - 4.0), *(dist(a, c) - d_cut for c in lanes)], axis=0)
        best = None
        for i, v in enumerate(score.tolist()):  # the first best, a later one only when better by more than 1e-9
            if best is None or v > best[0] + 1e-9:
                best = (v, float(a[i]))
        p = piv + g.polar((0, 0), r, best[1])
        p.setflags(write=False)
        out.append((f"meter mount {k + 1}", p))
    return tuple(out)


@per_record
def _ring_lanes(rec):
    return MM.base_ring_cuts(rec, _shank.shank_base(rec)) + MM.base_ring_cuts(rec, _ring.reconfigurable_base_ring(rec))


def mount_keepouts(rec, frame_centre=(0.0, 0.0)):
    """The M8 spacers, washers and nuts of the mounts (2D, a frame centred on ``frame_centre``): the base
    rings' and the sensor base's splice bars keep clear of them."""
    c = np.asarray(frame_centre, float)
    r = max(hw.M8.washer_d2, hw.SPACERS["M8"][1]) / 2
    return [g.Cut(f"{n} spacer and nut", tuple(p - c), tuple(p - c), r, SPLICE_KEEP_MM) for n, p in mount_points(rec)]


@per_record
def _blocked(rec, centre_r=None):
    """(angle, half width) deg about the origin where a module may not stand: where its marker's wire (from the
    marker arc up to the module's exits) would pass through the sole plates or the foot over them (the module's
    centre on the sensor base radius, or on ``centre_r``)."""
    out = []
    # the wire (marker up to its module) must not pass through the sole plates over their travel
    from .foot import sole_geometry, sole_origin
    sg = sole_geometry(rec)
    ox, oy = (float(v) for v in sole_origin(rec))
    x0 = ox - WIRE_MARGIN_MM
    x1 = ox + sg.xf_lo + sg.travel + sg.Lf + WIRE_MARGIN_MM
    y0, y1 = oy - sg.W / 2 - WIRE_MARGIN_MM, oy + sg.W / 2 + WIRE_MARGIN_MM
    # the wire's points from the plates' underside to FOOT_ZONE_MM over them (marker up to the module's exits)
    st = stack(rec)
    zm, ze = st.ring_top - platform_ring_t(rec) - ARC_T, EXIT_PLANE_Z
    u = np.linspace(0.0, 1.0, 200)
    z = zm + u * (ze - zm)
    u = u[(z >= st.sole_bot - WIRE_MARGIN_MM) & (z <= st.pz + FOOT_ZONE_MM)]
    rp = min(arc_radius(rec, c) for c in CONFIGS) - ARC_HALF_W
    rc = rec.radii.sensor_base if centre_r is None else centre_r
    radii = np.concatenate([rp + u * (re - rp) for re in (rc - rec.radii.sensor_module, rc + rec.radii.sensor_module)])
    step = sensing.LAYOUT_STEP_DEG
    grid = np.arange(0.0, 360.0, step)
    c = np.array([math.cos(math.radians(a)) for a in grid])[:, None]  # every angle at once (math's cos and sin, as before)
    s_ = np.array([math.sin(math.radians(a)) for a in grid])[:, None]
    x, y = radii[None, :] * c, radii[None, :] * s_
    hit = np.any((x0 <= x) & (x <= x1) & (y0 <= y) & (y <= y1), axis=1)
    out += [(float(a), step * 0.75) for a in grid[hit]]
    return tuple(out)


@per_record
def meter_layout(rec):
    """The :class:`~designtool.mechanism.sensing.MeterLayout` of a design's Turmell-Meter on its robot: the
    module angles from the fixed ring's cable angles, the markers on the brackets' tops (their z in the
    identification frame, whose z = 0 is the wire exits' plane ``EXIT_PLANE_Z``)."""
    cab = [polar_angle(a.base[:2]) for a in rec.anchors]
    marker_z = stack(rec).ring_top - platform_ring_t(rec) - hw.PLATE_T - EXIT_PLANE_Z
    # the modules' clearance from the cables themselves, for the plan of either wire exit of the drawing (the
    # sensor's range is chosen from the wires this layout gives): the angle and turn of each module from it
    plans = tuple(MM.ModulePlan(rec.radii.sensor_module, u) for u in sorted(set(SENSOR.exit_u_mm.values())))
    layers = module_cable_layers(rec)
    rb = rec.radii.sensor_base

    def search(retry):
        return sensing.meter_layout(arc_radius(rec, "fixed"), rb, rec.radii.sensor_module, marker_z, cab,
                                    lambda r: _blocked(rec) if r == rb else _blocked(rec, r),
                                    platform_centre=tuple(float(v) for v in rec.pivot_platform[:2]),
                                    clearance=lambda a, t, r: MM.clearances_fast(plans, layers, r, a, t, best_only=True),
                                    turns_deg=MM.TURNS_DEG, min_clearance_mm=0.0, centre_radii_mm=MM.centre_radii(rec), retry=retry)

    def measured(lay):  # the chosen modules' clearance, exact (the cable segments against the plans' polygons)
        return [np.min([MM.clearances(p, layers, lay.centre_radius_mm(k), [a], [t])[0, 0] for p in plans], axis=0)
                for k, (a, t) in enumerate(zip(lay.angles_deg, lay.turns_deg))]
    lay = search(False)
    exact = measured(lay)
    if min(float(c.min()) for c in exact) < 0 and lay.centre_radii_mm is None:  # the base radius fails exactly: the radii
        exact2 = measured(lay2 := search(True))
        if min(float(c.min()) for c in exact2) >= 0:
            lay, exact = lay2, exact2
    why = []
    for k, (n, a, t, c) in enumerate(zip("ABC", lay.angles_deg, lay.turns_deg, exact)):
        what = [f"cable {i + 1} ({c[i]:+.1f} mm)" for i in range(4) if c[i] < 0]
        what += ["the sole plates' zone (the foot over them)"] if c[SOLE_INDEX - 1] < 0 else []
        rc = lay.centre_radius_mm(k)
        at = f" on radius {rc:.1f} mm" if rc != rb else ""
        if what:
            why.append(f"module {n} at {a:.1f} deg{at}, turned {t:g} deg, meets " + ", ".join(what) + " at its best place")
    return dataclasses.replace(lay, clearance_mm=float(min(c[:4].min() for c in exact)),
                               problems=tuple(p for p in lay.problems if "mm from cable" not in p) + tuple(why))


@per_record
def module_cable_layers(rec, n=None, rad=None):
    """:class:`~designtool.cad.parts.meter_module.CableLayers` of the design's cables in the modules' layers
    (both ring configurations, the n x n ROM grid of the build's cable check; ``rad`` the cable's radius + the
    build's clearance unless given)."""
    return MM.design_cable_layers(rec, n, rad, EXIT_PLANE_Z, (sole_zone(rec),))


SOLE_INDEX = 5  # the sole plates' zone in the modules' clearance tables (after cables 1..4)


def sole_zone(rec):
    """(index, outline (4, 2), z_lo, z_hi, need) of the zone no module may enter (``meter_off_sole``, as it measures):
    the sole plates' footprint (the fore plate at the patient's setting), from their underside to
    ``meter_checks.HEEL_ZONE_MM`` over the heel cup's top."""
    from ..meter_checks import HEEL_ZONE_MM
    from .foot import sole_geometry, sole_origin
    sg = sole_geometry(rec)
    ox, oy = (float(v) for v in sole_origin(rec))
    x1 = ox + sg.xf_lo + sg.travel / 2 + sg.Lf
    poly = np.array([[ox, oy - sg.W / 2], [x1, oy - sg.W / 2], [x1, oy + sg.W / 2], [ox, oy + sg.W / 2]])
    st = stack(rec)
    return SOLE_INDEX, poly, st.sole_bot, st.pz + hw.HEEL_WALL_H + HEEL_ZONE_MM, 2.0


def module_plan(rec):
    """The :class:`~designtool.cad.parts.meter_module.ModulePlan` of the design's modules (the chosen sensor's exit)."""
    return MM.ModulePlan(rec.radii.sensor_module, exit_u_mm(rec))


def module_placements(rec):
    """[(centre (2,), frame turn deg)] of the three modules (shank frame): the layout's angles and turns."""
    lay = meter_layout(rec)
    return [MM.placement_2d(lay.centre_radius_mm(k), a, t) for k, (a, t) in enumerate(zip(lay.angles_deg, lay.turns_deg))]


def meter_clearance_ok(rec):
    """(ok, reasons) of the paper's sizing rule for a design ("the cables must be smaller than the base and
    platform used by the draw-wire sensors"), as this house keeps it: a meter layout exists whose modules and
    wires stand clear of the cables and of the sole plates and the foot (the optimiser's constraint;
    the build's cable check with the meter mounted is the proof on the solids)."""
    lay = meter_layout(rec)
    return (not lay.problems), lay.problems


SensorBaseShape = MM.SensorBaseShape  # the base's plan (its home: meter_module, beside the modules' plan)


@per_record
def sensor_base_shape(rec):
    """:class:`SensorBaseShape` of a design (the layout's module centres, :func:`mount_points`)."""
    rb = rec.radii.sensor_base
    mounts8 = mount_points(rec)
    centres = np.array(meter_layout(rec).sensor.module_centers, float)[:, :2]
    centres.setflags(write=False)
    return SensorBaseShape((rb - hw.SENSOR_RING_HALF_WIDTH, rb + hw.SENSOR_RING_HALF_WIDTH),
                           centres, rec.radii.sensor_module + hw.MODULE_PAD_R_EXTRA,
                           mounts8, tuple(g.polar((0, 0), rb, polar_angle(p)) for _, p in mounts8), MOUNT_TAB_R)


def sensor_base(rec):
    """Turmell-Meter base on the sensor base radius: three module pads (at the layout's angles) with the modules'
    M4 mounts, four tabs with the M8 mounts to the shank-side ring."""
    rb = rec.radii.sensor_base
    t = hw.PLATE_T
    shape = sensor_base_shape(rec)
    centres, pad_r, mounts8 = shape.pad_centres, shape.pad_r, shape.mounts
    r_in, r_out = shape.band
    outline = shape.outline()
    cuts, viol = [], []
    mounts = module_mount_points(rec)
    for m, c in enumerate(centres):  # the wires leave the modules' floors under it (no wire through the base)
        mod = [g.hole(f"{name}", p, hw.M4.clearance_d) for name, p in mounts[3 * m:3 * m + 3]]
        for x in mod:
            d = np.linalg.norm(np.asarray(x.p0) - c)
            if pad_r - d - x.r < hw.MIN_WALL_MM:
                viol.append(f"sensor_base: {x.name} leaves {pad_r - d - x.r:.2f} mm to the pad edge")
        cuts += mod
    m8 = [g.hole(n, p, hw.M8.clearance_d, keep_mm=2 * hw.MIN_WALL_MM) for n, p in mounts8]
    for x in m8:
        if MOUNT_TAB_R - x.r < hw.MIN_WALL_MM:
            viol.append(f"sensor_base: {x.name} leaves {MOUNT_TAB_R - x.r:.2f} mm to the tab edge")
    cuts += m8
    viol += g.pair_violations("sensor_base", cuts)
    viol += [f"sensor_base: no Turmell-Meter layout keeps the cables clear ({why}); the robot's cables stand where the meter's "
             "modules and markers must go (a larger sensor base or another cable layout is needed)" for why in meter_layout(rec).problems]
    # the module screws' button heads are sunk flush in the top face (the base rings' splice bars lie on it):
    # a stack of two prisms, the plate under the counterbores and the layer they are cut from
    holes = g.cuts_2d(cuts)
    cb = hw.M4.button_h + hw.FIT_MM
    sinks = g.cuts_2d([g.hole(n, p, hw.M4.button_d + 2 * hw.FIT_MM) for n, p in mounts])
    plate = (outline - holes, 0.0, float(t - cb))
    top = (outline - holes - sinks, float(t - cb), float(cb))
    solid = g.stack_solid((plate, top))
    pads = [g.hole(f"module pad {'ABC'[m]}", c, 2 * pad_r) for m, c in enumerate(centres)]
    grip = t - cb + MODULE_SPACER_MM + LUG_T
    joints = tuple(J.joint("sensor modules to the Turmell-Meter base", name, "M4", "button", (p[0], p[1], SENSOR_BASE_Z + t - cb), DOWN,
                           ("sensor_base", "sensor_module"), grip, washer_head=False, body="shank",
                           spacers=((t - cb, t - cb + MODULE_SPACER_MM),), step=9,
                           how=f"button heads sunk flush in the base's counterbores, through a {MODULE_SPACER_MM:g} mm spacer and the "
                               "module column's top; washer and nut in the column's window")
                   for name, p in mounts)
    joints += tuple(mount_joints(rec))
    for j in joints:
        if j.size == "M8" and hw.PLATE_T + hw.M8.washer_h - j.length_mm < MODULE_TOP_Z + 1.0:
            viol.append(f"sensor_base: {j.name}'s M8 x {j.length_mm} reaches within 1 mm of the modules' tops (z {MODULE_TOP_Z:g})")
            break
    return PartSpec("sensor_base", "Turmell-Meter base: 3 module pads with their mounts, 4 M8 mount tabs", solid, tuple(viol),
                    (translation(0.0, 0.0, SENSOR_BASE_Z),), split_centre=(0.0, 0.0), cuts=tuple(cuts + pads),
                    ring=(r_in, r_out), joint=RING_JOINT(rb, hw.SENSOR_RING_HALF_WIDTH, True), profile=plate, raised=(top,), splice_bar="sunk", bar_t=hw.PLATE_T,
                    joints=joints, body="shank", keepouts=tuple(mount_keepouts(rec)),
                    unequal_split=True)  # its pads and tabs stand unevenly (the cables' gaps): a small bed may need unequal sectors


def mount_joints(rec):
    """The four M8 bolts of the meter (Turmell-Bot section 4.3: "spacers and 8 mm steel bolts"): socket head and
    washer on the base ring's top, through the ring, an 8 mm spacer (the splice-bar layer) and the sensor base's
    tab, washer and nut under it; one set per ring configuration (the shank base, the reconfigurable base ring)."""
    grip = hw.PLATE_T + MOUNT_SPACER_MM + hw.PLATE_T
    out = []
    for config, ring in (("fixed", "shank_base"), ("reconfigurable", "reconfigurable_base_ring")):
        for n, p in mount_points(rec):
            out.append(J.joint("Turmell-Meter base to the base ring", n, "M8", "socket", (p[0], p[1], hw.PLATE_T), DOWN,
                               (ring, "sensor_base"), grip, washer_head=True, config=config, body="shank",
                               spacers=((hw.PLATE_T, hw.PLATE_T + MOUNT_SPACER_MM),), step=9,
                               how=f"socket head and washer on the ring's top, an {MOUNT_SPACER_MM:g} mm M8 spacer between the ring and "
                                   "the meter base's tab, washer and nut under the tab"))
    return out


def ring_mount_cuts(rec, frame_centre):
    """The M8 holes a base ring (centred on ``frame_centre``) gives the meter's mounts."""
    c = np.asarray(frame_centre[:2], float)
    return [g.hole(n, p - c, hw.M8.clearance_d, keep_mm=2 * hw.MIN_WALL_MM) for n, p in mount_points(rec)]


def _wire_exit_points(rec, m):
    """The three wire exits of module ``m`` (shank frame xy), of the meter's layout."""
    return [e[:2] for e in np.asarray(meter_layout(rec).sensor.wire_exits)[m]]


def module_mount_points(rec):
    """[(name, xy)] of the three M4 mounts of each sensor module on the Turmell-Meter base (shank
    frame): on COLUMN_SCREW_R about the module centre (its column), 60 deg from each wire exit."""
    out = []
    for m, c in enumerate(np.asarray(meter_layout(rec).sensor.module_centers)[:, :2]):
        for w, p in enumerate(_wire_exit_points(rec, m)):
            out.append((f"module {'ABC'[m]} mount {w + 1}", g.polar(c, COLUMN_SCREW_R, polar_angle(np.asarray(p) - c) + 60.0)))
    return out


ARC_HALF_W = 6.0  # marker arc half width
ARC_END_R = hw.M4.washer_d2 / 2  # the arc's end boss round the post bolt it hangs on: the post nut's washer bears on all of it


def _ring_out(rec, config):
    half = hw.RING_HALF_WIDTH + (6.0 if config == "reconfigurable" else 0.0)  # ring.py: the reconfigurable ring is 6 mm wider
    return rec.radii.robot_platform + half


def arc_radius(rec, config):
    """Centre radius of the marker arcs: the sensor platform radius, or just outside the ring when that is larger."""
    return max(rec.radii.sensor_platform, _ring_out(rec, config) + 2.0 + ARC_HALF_W)


def arcs(rec, config):
    """[(marker, ((cable, bolt), (cable, bolt)), (angle 1, angle 2), marker angle)] of the three marker arcs of one
    ring configuration (angles about the platform pivot): each spans the gap between two posts that holds a module
    of the layout, its ends hung on the two posts' bolts that face the gap (under the ring, where their nuts were),
    its marker eyelet in the middle."""
    posts = sorted(((a % 360.0), x.cable) for a, x in zip(post_angles(rec, config, "platform"), rec.anchors))
    step_d = abs(((polar_angle(post_footprint(rec, 0.0)[2]) + 180) % 360) - 180)
    out = []
    for k, m in enumerate(meter_layout(rec).angles_deg):
        m = m % 360.0
        for i in range(len(posts)):
            (lo, c_lo), (hi, c_hi) = posts[i], posts[(i + 1) % len(posts)]
            hi += 360.0 if i == len(posts) - 1 else 0.0
            if (m - lo) % 360.0 < hi - lo:
                a1, a2 = lo + step_d, hi - step_d
                out.append(("ABC"[k], ((c_lo, 2), (c_hi, 1)), (a1, a2), (a1 + a2) / 2))
                break
    return out


def arc_part_name(config, marker):
    return ("sensor_platform" if config == "fixed" else "reconfigurable_sensor_platform") + f"_{marker.lower()}"


def post_bolt_arcs(rec, config):
    """{(cable, post bolt 1 or 2): arc part} of the post bolts that also hold a marker arc (ring.anchor_post's joints)."""
    return {cb: arc_part_name(config, name) for name, ends, _, _ in arcs(rec, config) for cb in ends}


def _arc_points(rec, config, a1, a2):
    r = rec.radii.robot_platform
    return g.polar((0, 0), r, a1), g.polar((0, 0), r, a2)


def _legs(rec, config, a1, a2):
    """((bolt, leg end on the arc's centre radius), ...) of an arc's two legs: each leans toward its post's cable
    hole (half the bolt step), under the post's own keep-out, away from the gap a split may cut in."""
    d = abs(((polar_angle(post_footprint(rec, 0.0)[2]) + 180) % 360) - 180)
    rm = arc_radius(rec, config)
    p1, p2 = _arc_points(rec, config, a1, a2)
    return ((p1, g.polar((0, 0), rm, a1 - d / 2)), (p2, g.polar((0, 0), rm, a2 + d / 2)))


def ring_arc_keepouts(rec, config):
    """The arcs' ends under a platform ring, round the post bolts they hang on (ring frame), and their legs out of it."""
    out = []
    ro = _ring_out(rec, config) + 1.0
    for name, _, (a1, a2), _ in arcs(rec, config):
        for i, (p, q) in enumerate(_legs(rec, config, a1, a2)):
            p, q = np.asarray(p), np.asarray(q)
            rp_, rq = np.linalg.norm(p), np.linalg.norm(q)
            e = p + (q - p) * min(1.0, (ro - rp_) / max(rq - rp_, 1e-9))  # where the leg leaves the ring
            out.append(g.Cut(f"marker {name} arc end {i + 1}", tuple(p), tuple(e), ARC_END_R, SPLICE_KEEP_MM))
    return out


def _arc_outline(rec, config, a1, a2, am):
    rm = arc_radius(rec, config)
    legs = _legs(rec, config, a1, a2)
    a1, a2 = polar_angle(legs[0][1]), polar_angle(legs[1][1])
    a2 = a1 + (a2 - a1) % 360.0
    n = max(8, int(abs(a2 - a1) / 2))
    pts_out = [g.polar((0, 0), rm + ARC_HALF_W, a1 + (a2 - a1) * t) for t in np.linspace(0, 1, n)]
    pts_in = [g.polar((0, 0), rm - ARC_HALF_W, a2 + (a1 - a2) * t) for t in np.linspace(0, 1, n)]
    band = m3.CrossSection([[tuple(map(float, q)) for q in pts_out + pts_in]])
    if band.area() < 0:
        band = m3.CrossSection([[tuple(map(float, q)) for q in (pts_out + pts_in)[::-1]]])
    legs = [g.stadium_2d(p, q, ARC_END_R, hw.SEGMENTS_LARGE) for p, q in legs]
    return m3.CrossSection.batch_boolean([band] + legs, m3.OpType.Add), g.polar((0, 0), rm, am)


def _arc_spec(rec, config, k):
    """One marker arc (ring frame: centred on the platform pivot; the part's own frame is that frame)."""
    name, _, (a1, a2), am = arcs(rec, config)[k]
    part = arc_part_name(config, name)
    outline, mk = _arc_outline(rec, config, a1, a2, am)
    p1, p2 = _arc_points(rec, config, a1, a2)
    cuts = [g.hole(f"marker {name} eyelet", mk, hw.CABLE_HOLE_D, keep_mm=2 * hw.MIN_WALL_MM),
            g.hole("bolt 1", p1, hw.M4.clearance_d), g.hole("bolt 2", p2, hw.M4.clearance_d)]
    viol = g.pair_violations(part, cuts)
    solid, prof = _plate(outline, cuts, ARC_T)
    z = stack(rec).ring_top - platform_ring_t(rec) - ARC_T  # under the ring
    piv = rec.pivot_platform
    T = translation(float(piv[0]), float(piv[1]), z)
    return PartSpec(part, f"Turmell-Meter marker arc {name} ({config} rings): under the platform ring between two posts, "
                          "its eyelet outside the ring; hung on two post bolts", solid, tuple(viol), (T,), config=config,
                    cuts=tuple(cuts), profile=prof)


def marker_arc_builders():
    """The six marker-arc builders (A, B, C on each ring configuration), for :data:`designtool.cad.parts.BUILDERS`."""
    out = []
    for config in CONFIGS:
        for k in range(3):
            out.append(functools.partial(_arc_spec, config=config, k=k))
    return tuple(out)


def marker_points(rec, config):
    """(3, 3) marker eyelets A, B, C of one configuration, shank frame at the neutral pose (the arcs' bottoms)."""
    piv = rec.pivot_platform
    z = stack(rec).ring_top - platform_ring_t(rec) - ARC_T
    return np.array([[float(piv[0]) + arc_radius(rec, config) * math.cos(math.radians(am)),
                      float(piv[1]) + arc_radius(rec, config) * math.sin(math.radians(am)), z] for _, _, _, am in arcs(rec, config)])


def _plate(outline, cuts, t):
    from .common import plate_solid
    return plate_solid(outline, cuts, t)


def wire_travel(rec, config="fixed"):
    """(shortest, longest) wire length, mm, over the design's ROM (9 x 9 grid) with the meter as built."""
    s = built_sensor(rec, config)
    L = sensing.wire_lengths_over(s, rec.tc.twist, rec.st.twist, rec.rom_deg, 9, offset=(0.0, 0.0, EXIT_PLANE_Z))
    return float(L.min()), float(L.max())


@per_record
def wire_sensor(rec):
    """(the draw-wire sensor row chosen for the design's wires, reasons the others were passed over, (shortest,
    longest) wire over the ROM of either ring set): :func:`designtool.mechanism.sensing.choose_wire_sensor`."""
    lo = min(wire_travel(rec, c)[0] for c in CONFIGS)
    hi = max(wire_travel(rec, c)[1] for c in CONFIGS)
    part, why = sensing.choose_wire_sensor(hi)
    return part, tuple(why), (lo, hi)


def exit_u_mm(rec):
    """The chosen sensor's wire exit from its housing's side (the drawing's "Dimension X" of its range)."""
    part = wire_sensor(rec)[0]
    rng = None if part is None or part.range_mm is None else int(round(part.range_mm))
    return SENSOR.exit_u_mm.get(rng, max(SENSOR.exit_u_mm.values()))


def module_screws(rec):
    """[(k, hole k, xy)] of the sensors' M2.5 screws in a module (module frame)."""
    plan = module_plan(rec)
    return [(k, i, plan.seat_point(k, u, v)) for k in range(3) for i, (u, v) in enumerate(SENSOR.holes_uv_mm)]


sensor_screw, sensor_screws_bought = MM.sensor_screw, MM.sensor_screws_bought


def sensor_module(rec):
    """Draw-wire sensor module (print 3), made from the sensor's drawing (:data:`SENSOR`): three pockets round
    the housings' outlines (clearance ``POCKET_CLEAR_MM``) on a floor, each sensor standing on its wire face with
    its wire out through the floor's exit hole (the module's wire exit, on the module radius) and held by four
    ISO 4762 M2.5 screws from under the floor into its spacer nuts; a central column hung on the sensor base by
    three M4 screws (nut windows under the column's top). Part frame: z = 0 the floor's underside."""
    rm = rec.radii.sensor_module
    plan = module_plan(rec)
    viol = []
    if wire_sensor(rec)[0] is None or not wire_sensor(rec)[0].model.startswith(SENSOR.model.split("ASM ")[-1]):
        viol.append(f"sensor_module: made for the {SENSOR.model} drawing, the chosen sensor is another")
    pockets, outer = plan.pockets(), plan.outer()
    for k in range(3):
        if (outer[k] ^ pockets[(k + 1) % 3]).area() > 1e-6 or (outer[(k + 1) % 3] ^ pockets[k]).area() > 1e-6:
            viol.append(f"sensor_module: pockets {k + 1} and {(k + 1) % 3 + 1} closer than a wall (module radius {rm:g} mm too small)")
        if (pockets[k] ^ plan.column()).area() > 1e-6:
            viol.append(f"sensor_module: pocket {k + 1} reaches the column")
    column = plan.column()
    walls = m3.CrossSection.batch_boolean(outer, m3.OpType.Add) - m3.CrossSection.batch_boolean(pockets, m3.OpType.Add)
    floor = plan.floor()
    H = MODULE_DEPTH_MM
    solid = g.prism(floor, MODULE_FLOOR_MM) + g.prism(walls, H - MODULE_FLOOR_MM, MODULE_FLOOR_MM)
    win_r = hw.M4.washer_d2 / 2 + hw.FIT_MM
    z_win = H - LUG_T - WINDOW_H
    windows = [g.stadium_2d(g.polar((0, 0), COLUMN_SCREW_R, 120.0 * w + 60.0), g.polar((0, 0), COLUMN_R + win_r + 1.0, 120.0 * w + 60.0),
                            win_r) for w in range(3)]
    # the column, its nut windows cut from it alone (they open between the pockets, the walls stay whole)
    solid = solid + (g.prism(column, H - MODULE_FLOOR_MM, MODULE_FLOOR_MM)
                     - g.prism(m3.CrossSection.batch_boolean(windows, m3.OpType.Add), WINDOW_H, z_win))
    screw = SD.M2_5
    cuts = [g.hole(f"wire exit {k + 1}", g.polar((0, 0), rm, 120.0 * k), NOZZLE_HOLE_D) for k in range(3)]
    cuts += [g.hole(f"sensor {k + 1} screw {i + 1}", p, screw.clearance_d, keep_mm=1.0) for k, i, p in module_screws(rec)]
    mounts = [g.hole(f"mount {w + 1}", g.polar((0, 0), COLUMN_SCREW_R, 120.0 * w + 60.0), hw.M4.clearance_d) for w in range(3)]
    viol += g.pair_violations("sensor_module", cuts + mounts, min_wall=1.0)
    L, e = sensor_screw(rec)
    if L is None:
        viol.append(f"sensor_module: no stock M2.5 screw engages 1.5 d to {SENSOR.thread_depth_mm:g} mm through a "
                    f"{MODULE_FLOOR_MM:g} mm floor")
    solid = cut_all(solid, cuts, -1.0, MODULE_FLOOR_MM + 2.0)
    solid = cut_all(solid, mounts, -1.0, H + 2.0)
    pl = tuple(translation(float(c[0]), float(c[1]), EXIT_PLANE_Z, turn) for c, turn in module_placements(rec))
    return PartSpec("sensor_module", f"draw-wire sensor module: three {SENSOR.model} in pockets on its floor, wires out through "
                                     "the floor, hung from the Turmell-Meter base by a central column (print 3)", solid,
                    tuple(viol), pl, quantity=3, body="shank", purchased=sensor_screws_bought(rec))


def built_sensor(rec, config="fixed"):
    """The :class:`~designtool.patient.ankle.SensorGeometry` of the meter as built (identification frame: the
    shank frame moved to the wire exits' plane, ``EXIT_PLANE_Z``): the layout's modules and exits, the markers on
    the arcs of ``config`` (what a recording of this robot is read with)."""
    lay = meter_layout(rec).sensor
    mk = marker_points(rec, config) - np.array([0.0, 0.0, EXIT_PLANE_Z])
    return sensing.SensorGeometry(arc_radius(rec, config), lay.base_radius_mm, lay.module_radius_mm, float(mk[0, 2]), mk,
                                  mk.mean(0), lay.module_centers, lay.wire_exits)


# -- the robot's parts as the meter is mounted on them (ring.py knows nothing of the meter) ----------
def _with_holes(spec, holes):
    """A prism part (``profile``, ``raised``) with more through holes (:class:`~designtool.cad.geometry.Cut`)."""
    if not holes:
        return spec
    cs = g.cuts_2d(holes)
    layers = [(c - cs, z0, h) for c, z0, h in spec.layers]
    lo = min(z0 for _, z0, _ in layers) - 1.0
    hi = max(z0 + h for _, z0, h in layers) + 1.0
    return dataclasses.replace(spec, solid=spec.solid - g.prism(cs, hi - lo, lo), profile=layers[0], raised=tuple(layers[1:]),
                               cuts=tuple(spec.cuts) + tuple(holes))


def anchor_post(rec):
    """:func:`designtool.cad.parts.ring.anchor_post` with the post bolts that hold a marker arc lengthened by the
    arc's thickness (the arc's end between the ring and the washer and nut)."""
    spec = _ring.anchor_post(rec)
    joints = []
    for j in spec.joints:
        ring = j.clamped[-1]
        config = "fixed" if ring == "platform_ring" else "reconfigurable"
        cable, bolt = int(j.name.split()[1]), int(j.name.split()[-1])
        arc = post_bolt_arcs(rec, config).get((cable, bolt))
        if arc:
            j = J.joint("anchor post bolts holding the Turmell-Meter's marker arcs", j.name, j.size, j.head, j.face, j.axis, j.clamped + (arc,), j.grip_mm + ARC_T,
                        washer_head=j.washer_head, washer_nut=j.washer_nut, nut=j.nut, config=j.config, body=j.body, step=j.step,
                        how="heads in the post counterbores, through the ring and the end of the marker arc under it (the "
                            "post's bolts facing a gap that holds a module); washer and nut under the arc")
        joints.append(j)
    return dataclasses.replace(spec, joints=tuple(joints))


def platform_ring(rec):
    """The fixed platform ring, its splits clear of the marker arcs' ends under it."""
    spec = _ring.platform_ring(rec)
    return dataclasses.replace(spec, keepouts=tuple(spec.keepouts) + tuple(ring_arc_keepouts(rec, "fixed")))


def reconfigurable_platform_ring(rec):
    spec = _ring.reconfigurable_platform_ring(rec)
    return dataclasses.replace(spec, keepouts=tuple(spec.keepouts) + tuple(ring_arc_keepouts(rec, "reconfigurable")))


def shank_base(rec):
    """The shank base with the meter's four M8 holes, its splits clear of their spacers and nuts."""
    holes = ring_mount_cuts(rec, rec.pivot_base)
    spec = _with_holes(_shank.shank_base(rec), holes)
    return dataclasses.replace(spec, keepouts=tuple(spec.keepouts) + tuple(mount_keepouts(rec, rec.pivot_base[:2])),
                               violations=tuple(spec.violations) + tuple(g.annulus_violations("shank_base", holes, (0, 0), *spec.ring)))


def reconfigurable_base_ring(rec):
    """The reconfigurable base ring with the meter's four M8 holes, its splits clear of their spacers and nuts."""
    spec = _with_holes(_ring.reconfigurable_base_ring(rec), ring_mount_cuts(rec, rec.pivot_base))
    return dataclasses.replace(spec, keepouts=tuple(spec.keepouts) + tuple(mount_keepouts(rec, rec.pivot_base[:2])))
