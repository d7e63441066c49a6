"""The foot platform above the ring: the bridge, the slider and the two sole plates (docs/parts.md)."""
from __future__ import annotations

import dataclasses
import functools
import math

import manifold3d as m3
import numpy as np

from .. import geometry as g
from .. import hardware as hw
from .. import joints as J
from .fairlead import post_footprint, post_hole_boss_r
from .common import (CONFIGS, DOWN, POST_BOSS_R, PartSpec, bridge_bolt_angles, bridge_height, bridge_width, cut_all, engraving_marks, platform_ring_t, post_angles, table_clamp_mm, stack, tick_mark, translation)
from .ring import (bridge_half_length)

BRIDGE_SLOT_HALF = hw.SLIDER_TRAVEL_MM + hw.SLIDER_BOLT_GAP / 2
SLIDER_W = 2 * (hw.SLIDER_BOLT_GAP / 2 + hw.M8.button_d / 2 + 2 * hw.FIT_MM + 4.0)


MIN_BRIDGE_CLAMP_MM = 8.0  # bridge material under the ring bolts' heads, at least (two M4 threads' worth of wall)
SOLE_BOLT_UNDER_R = max(hw.M8.washer_d2, hw.M8.nut_e) / 2  # washer and nut of a sole plate bolt under the slider


def slider_y_bolt(rec):
    """y of the sole plate's two M8 bolts: their washers and nuts under the slider clear the bridge
    over the whole y travel."""
    return bridge_width(rec) / 2 + slider_y_travel(rec) + SOLE_BOLT_UNDER_R + 1.5


SOLE_CB_D = hw.M8.button_d + 2 * hw.FIT_MM  # heel plate counterbores of the M8 button heads (under the foot)
SLIDER_KEY_ACCESS_D = 6.5  # the heel plate's slots over the slider-to-bridge M8 button heads: a 5 mm hex key (ISO 7380-1 M8
# socket s = 5 mm, e min 5.72 mm) turns in it
HINDFOOT_FSR_X = 30.0  # the hindfoot FSR's centre from the heel back (nearer on a short foot: clear of the key slot)


def slider_y_travel(rec):
    """y travel of the sole plate on the slider: SLIDER_Y_TRAVEL_MM, less on a narrow plate so that
    the counterbores keep their wall to the plate edge, and less where the anchor posts stand near the
    slider's ends (small patients)."""
    half_w = (rec.foot.foot_width_mm + 20.0) / 2
    room = half_w - hw.MIN_WALL_MM - SOLE_CB_D / 2 - bridge_width(rec) / 2 - SOLE_BOLT_UNDER_R - 1.5
    # and so that the slider's y slots (2 travels long, out to yb + travel) end clear of the anchor posts
    posts = (_slider_room_y(rec, SLIDER_W) - (bridge_width(rec) / 2 + SOLE_BOLT_UNDER_R + 1.5 + hw.M8.clearance_d / 2 + 4.0)) / 2
    return float(min(hw.SLIDER_Y_TRAVEL_MM, math.floor(room), math.floor(posts) if math.isfinite(posts) else math.inf))


def bridge_span_mm(rec):
    """Distance between the bridge's bolt pairs (the span of the beam in cad/strength.py)."""
    return 2 * rec.radii.robot_platform


def platform_bridge(rec):
    """Bridge across the platform ring (x), bolted to it at both ends (two M4 each), carrying the x
    slot of the slider's two M8 bolts and an engraved scale (the slider setting at its +x edge)."""
    r = rec.radii.robot_platform
    piv = rec.pivot_platform
    s = stack(rec)
    bolts = [g.polar((0, 0), r, a) for a in bridge_bolt_angles(r)]
    half_len = bridge_half_length(max(abs(b[0]) for b in bolts))
    w, h = bridge_width(rec), bridge_height(rec)
    solid = g.box([-half_len, -w / 2, 0], [half_len, w / 2, h])
    cuts = [g.hole(f"ring bolt {i + 1}", b, hw.M4.clearance_d) for i, b in enumerate(bolts)]
    cuts.append(g.Cut("x slider slot", (-BRIDGE_SLOT_HALF, 0.0), (BRIDGE_SLOT_HALF, 0.0), hw.M8.clearance_d / 2))
    viol = g.pair_violations("platform_bridge", cuts)
    for c in cuts:
        if w / 2 - abs(c.p0[1]) - c.r < hw.MIN_WALL_MM:
            viol.append(f"platform_bridge: {c.name} leaves {w / 2 - abs(c.p0[1]) - c.r:.2f} mm to the edge (min 2 mm)")
    solid = cut_all(solid, cuts, -1, h + 2)
    # the ring bolts' counterbores: deep enough that the grip (bridge under the head + ring) takes an ISO 4762 M4
    # (40 mm at most; issue 27 item 9), the key reaching the head down the counterbore
    clamp = table_clamp_mm("M4", "socket", platform_ring_t(rec), h - hw.M4.head_h - hw.FIT_MM)
    if clamp < MIN_BRIDGE_CLAMP_MM:
        viol.append(f"platform_bridge: {clamp:.1f} mm under the ring bolts' counterbores (min {MIN_BRIDGE_CLAMP_MM:g} mm)")
    solid = solid - g.counterbores(bolts, hw.M4.counterbore_d, h - clamp, h)
    marks = []
    edge = SLIDER_W / 2
    for v in _scale_values(hw.SLIDER_TRAVEL_MM):
        x = edge + v
        ln = 4.0 if v % 10 == 0 else 2.0
        marks.append(tick_mark((x, hw.M8.clearance_d / 2 + 1.5), (x, hw.M8.clearance_d / 2 + 1.5 + ln)))
        if v % 10 == 0:
            marks.append(g.seven_segment(f"{v}", 3.5).translate([x, -(hw.M8.clearance_d / 2 + 4.0)]))
    engr = engraving_marks(marks, h)
    joints = []
    for config, ring in (("fixed", "platform_ring"), ("reconfigurable", "reconfigurable_platform_ring")):
        for a, b in zip(bridge_bolt_angles(r), bolts):
            joints.append(J.joint("bridge to the platform ring", f"bridge bolt {a:g} deg", "M4", "socket",
                                  (piv[0] + b[0], piv[1] + b[1], s.bridge_bot + clamp), DOWN, ("platform_bridge", ring),
                                  clamp + platform_ring_t(rec), washer_head=False, config=config, step=4,
                                  how="heads in the bridge counterbores, washer and nut under the ring"))
    return dataclasses.replace(PartSpec("platform_bridge", "bridge across the platform ring: x slot and scale of the slider",
                    solid, tuple(viol), (translation(piv[0], piv[1], s.bridge_bot),), joints=tuple(joints)), marks=engr)


def _scale_values(travel):
    """Tick values of a slider scale: multiples of SLIDER_SCALE_MM within +/- travel."""
    step = int(hw.SLIDER_SCALE_MM)
    lim = step * int(math.floor(travel / step))
    return range(-lim, lim + 1, step)


def slider_setting_mm(rec):
    """(x, y) settings of the slider and the sole plate, rounded to the engraved scale, and residuals."""
    piv = rec.pivot_platform
    raw = (-float(piv[0]), -float(piv[1]))
    step = hw.SLIDER_SCALE_MM
    rounded = tuple(step * round(v / step) for v in raw)
    return rounded, tuple(a - b for a, b in zip(raw, rounded))


def platform_slider(rec):
    """Centering slider: two M8 button-head bolts (counterbored) in the bridge's x slot and two y
    slots for the sole plate's two M8 bolts; no single-bolt pivot anywhere (yaw is located)."""
    piv = rec.pivot_platform
    s = stack(rec)
    viol = []
    ytr = slider_y_travel(rec)
    for k, v, tr in zip("xy", piv[:2], (hw.SLIDER_TRAVEL_MM, ytr)):
        if abs(v) > tr - 1.0:
            viol.append(f"platform_slider: pivot offset {k} = {v:.1f} mm exceeds the slider travel +/-{tr - 1:.0f} mm")
    fw = rec.foot.foot_width_mm
    yb = slider_y_bolt(rec)
    slot = (yb - ytr, yb + ytr)
    need_y = slot[1] + hw.M8.clearance_d / 2 + 4.0
    w = SLIDER_W
    room = _slider_room_y(rec, w)
    half_y = min(max((fw + 20.0) / 2 + ytr + 5.0, need_y), room)
    if half_y < need_y - 1e-9:
        viol.append(f"platform_slider: the anchor posts leave {room:.1f} mm for the y slots (need {need_y:.1f} mm)")
    t = hw.SLIDER_T
    solid = g.box([-w / 2, -half_y, 0], [w / 2, half_y, t])
    bolts = [(sx * hw.SLIDER_BOLT_GAP / 2, 0.0) for sx in (-1, 1)]
    cuts = [g.hole(f"bridge bolt {i + 1}", b, hw.M8.clearance_d) for i, b in enumerate(bolts)]
    cuts += [g.Cut(f"y slot {'+-'[i]}", (0.0, sy * slot[0]), (0.0, sy * slot[1]), hw.M8.clearance_d / 2)
             for i, sy in enumerate((1, -1))]
    viol += g.pair_violations("platform_slider", cuts)
    cb_d = hw.M8.button_d + 2 * hw.FIT_MM
    if w / 2 - hw.SLIDER_BOLT_GAP / 2 - cb_d / 2 < hw.MIN_WALL_MM:
        viol.append("platform_slider: button-head counterbore too close to the edge")
    solid = cut_all(solid, cuts, -1, t + 2)
    solid = solid - g.counterbores(bolts, cb_d, hw.M8.button_h + hw.FIT_MM, t)
    # y scale at the +y end: the sole plate's +y edge sits on the tick of its setting
    marks = []
    edge = (fw + 20.0) / 2
    for v in _scale_values(ytr):
        y = edge + v
        if y > half_y - 2.5:  # a tick the posts' notch took off the slider
            continue
        ln = 4.0 if v % 10 == 0 else 2.0
        marks.append(tick_mark((w / 2 - 2.0 - ln, y), (w / 2 - 2.0, y)))
        if v % 10 == 0:
            marks.append(g.seven_segment(f"{v}", 3.5).rotate(90.0).translate([-w / 2 + 5.0, y]))
    engr = engraving_marks(marks, t)
    (sx, _), _ = slider_setting_mm(rec)
    clamp = t - hw.M8.button_h - hw.FIT_MM
    joints = tuple(J.joint("slider to the bridge", f"slider bolt {i + 1}", "M8", "button",
                           (piv[0] + sx + b[0], piv[1] + b[1], s.slider_bot + clamp), DOWN, ("platform_slider", "platform_bridge"),
                           clamp + bridge_height(rec), washer_head=False, step=5,
                           how="button heads in the slider counterbores, through the bridge's x slot; washer and nut under the bridge")
                   for i, b in enumerate(bolts))
    return dataclasses.replace(PartSpec("platform_slider", "centering slider: x on the bridge (2 x M8), y slots for the sole plate (2 x M8), scale",
                    solid, tuple(viol), (translation(piv[0] + sx, piv[1], s.slider_bot),), joints=joints), marks=engr)


def _slider_room_y(rec, w):
    """Half length in y the slider (width ``w`` in x, centred on its setting) may have without meeting
    an anchor post of either configuration (1 mm clear): small patients' posts stand near its ends."""
    piv = np.asarray(rec.pivot_platform[:2], float)
    (sx, _), _ = slider_setting_mm(rec)
    o = np.array([piv[0] + sx, piv[1]])
    feet = []
    for c in CONFIGS:
        for ang in post_angles(rec, c, "platform"):
            h, b1, b2 = post_footprint(rec, ang)
            feet.append(g.stadium_2d(piv + b1 - o, piv + b2 - o, POST_BOSS_R + 1.0))
            if post_hole_boss_r(rec) > POST_BOSS_R:  # a mouth wider than the bolts' bosses (a large turn)
                feet.append(g.stadium_2d(piv + h - o, piv + h - o, post_hole_boss_r(rec) + 1.0))
    near = m3.CrossSection.batch_boolean(feet, m3.OpType.Add) ^ m3.CrossSection.square([w, 2000.0]).translate([-w / 2, -1000.0])
    if near.is_empty():
        return math.inf
    return float(min(abs(p[1]) for poly in near.to_polygons() for p in poly))


def sole_origin(rec):
    """(x, y) of the heel plate frame in the shank frame: the slider bolts on the slider as set
    (:func:`slider_setting_mm`: the shank axis within the scale's residual)."""
    piv = rec.pivot_platform
    (sx, sy), _ = slider_setting_mm(rec)
    return -sole_geometry(rec).xc + float(piv[0]) + sx, float(piv[1]) + sy


@dataclasses.dataclass(frozen=True)
class SoleGeometry:
    """Sole plate sizes (plate frames: x from the heel back, y across, z up from the plate bottom)."""

    W: float  # plate width
    Lh: float  # heel plate length
    xc: float  # heel plate x of the slider bolts (on the shank axis)
    lap: float  # heel plate front step (half thickness)
    travel: float  # foot-length adjustment (fore plate rear edge travel)
    Lf: float  # fore plate length
    xf_lo: float  # fore plate rear edge, heel frame, at the shortest setting
    heel_bolts: tuple  # heel frame x of the two M4 bolts in the lap

    def foot_length_at(self, xf):
        """Foot length (heel cup inside to the fore plate tip) with the fore plate rear edge at ``xf``."""
        return xf + self.Lf - hw.HEEL_WALL_T

    @property
    def foot_range_mm(self):
        return self.foot_length_at(self.xf_lo), self.foot_length_at(self.xf_lo + self.travel)


def sole_geometry(rec):
    """Plate sizes: the slider bolts at HEEL_TO_AXIS x foot length from the heel back (on the shank
    axis); the heel plate's step (LAP_LEN) starts in front of the nut traps; heel and fore plate
    lengths balanced (the shorter the longest plate, the smaller the bed it needs)."""
    fw, fl = rec.foot.foot_width_mm, rec.foot.foot_length_mm
    W = fw + 20.0
    xc = hw.HEEL_TO_AXIS * fl
    lap, travel = hw.LAP_LEN, hw.FOOT_TRAVEL_MM
    total = fl + hw.HEEL_WALL_T + lap - travel / 2  # heel plate + fore plate lengths at the patient's setting
    Lh = max(total / 2, xc + hw.M8.nut_e / 2 + hw.FIT_MM + hw.MIN_WALL_MM + 1.0 + lap, W / 2 + lap,
             xc + hw.SLIDER_BOLT_GAP / 2 + SLIDER_KEY_ACCESS_D / 2 + lap)  # the key slots behind the step (slider_key_access)
    xf_lo = Lh - lap
    Lf = fl + hw.HEEL_WALL_T - (xf_lo + travel / 2)
    return SoleGeometry(W, Lh, xc, lap, travel, Lf, xf_lo, (Lh - 19.0, Lh - 7.0))


def foot_length_setting(rec):
    """(foot length rounded to the 5 mm ruler, residual)."""
    fl = rec.foot.foot_length_mm
    v = hw.RULER_TICK_MM * round(fl / hw.RULER_TICK_MM)
    return v, fl - v


def _post_notches(rec, origin_xy, stretch_x=0.0, name="post notch", plate_len=None):
    """Clearance around every anchor post (both configurations) in a plate frame whose origin is at
    ``origin_xy`` (shank frame): a stadium from each post point (bolts and cable hole, at both ends
    of the plate's travel ``stretch_x``) straight out through the nearest side edge, and through a
    plate end when it comes near it (no slivers)."""
    piv = rec.pivot_platform[:2]
    rr = POST_BOSS_R + 2.0
    rr_hole = post_hole_boss_r(rec) + 2.0  # about the cable hole: the mouth's boss when it is the wider (a large turn)
    out = []
    angs = {c: post_angles(rec, c, "platform") for c in CONFIGS}
    for i, a in enumerate(rec.anchors):
        pts = [(np.asarray(p) + piv - origin_xy, rr_hole if j == 0 else rr) for c in CONFIGS
               for j, p in enumerate(post_footprint(rec, angs[c][i]))]
        shifts = (0.0,) if stretch_x == 0 else (-stretch_x, -stretch_x / 2, 0.0, stretch_x / 2, stretch_x)
        k = 0
        for c in CONFIGS:  # the post's whole foot (the hull of its bolt bosses), where the chord runs steep
            _, b1, b2 = (np.asarray(p) + piv - origin_xy for p in post_footprint(rec, angs[c][i]))
            for dx in shifts:
                k += 1
                out.append(g.Cut(f"{name} {a.cable}.{k}", (float(b1[0] + dx), float(b1[1])), (float(b2[0] + dx), float(b2[1])), rr))
        for p, rr_p in pts:
            for dx in shifts:
                x, y = float(p[0] + dx), float(p[1])
                edge = math.copysign(rec.foot.foot_width_mm / 2 + 10.0 + rr_p + 12.0, y)
                k += 1
                out.append(g.Cut(f"{name} {a.cable}.{k}", (x, y), (x, edge), rr_p))
                if plate_len is not None and x - rr_p < 3 * hw.MIN_WALL_MM:
                    out.append(g.Cut(f"{name} {a.cable}.{k} end", (x, y), (-rr_p - 1.0, y), rr_p))
                if plate_len is not None and x + rr_p > plate_len - 3 * hw.MIN_WALL_MM:
                    out.append(g.Cut(f"{name} {a.cable}.{k} end", (x, y), (plate_len + rr_p + 1.0, y), rr_p))
    return out


FOREFOOT_FSR_BACK_MM = 35.0  # a forefoot FSR's nominal centre behind the plate's front end, at +-W/4 (under the
# first and fifth metatarsal heads)
FSR_SHIFT_MAX_MM = 15.0  # the most a forefoot FSR moves from its nominal place to clear a post notch (decision:
# docs/parts.md "Forefoot FSRs clear of the post notches")
FSR_SHIFT_STEP_MM = 2.5


@functools.lru_cache(maxsize=8)
def _fsr_shifts(max_mm, step_mm):
    """The (dx, dy) offsets a forefoot FSR may take (mm), nearest first (ties: along the foot first, then by value)."""
    n = int(round(max_mm / step_mm))
    ks = [(i * step_mm, j * step_mm) for i in range(-n, n + 1) for j in range(-n, n + 1)]
    ks = [k for k in ks if math.hypot(*k) <= max_mm + 1e-9]
    return np.array(sorted(ks, key=lambda k: (math.hypot(*k), abs(k[1]), k[0], k[1])))


def forefoot_fsr_centres(sg, notches, head):
    """The two forefoot FSR pockets' centres (plate frame): each at its nominal place (``FOREFOOT_FSR_BACK_MM``
    behind the front end, y = +-W/4) unless a post notch, the tongue's head recess or the other pocket leaves it
    under a wall there; then the nearest offset within ``FSR_SHIFT_MAX_MM`` that keeps every wall (the plate's
    side edges too). None fits: the nominal place (the part's check names the clash)."""
    W, Lf = sg.W, sg.Lf
    r = hw.FSR_POCKET_D / 2
    shifts = _fsr_shifts(FSR_SHIFT_MAX_MM, FSR_SHIFT_STEP_MM)
    fixed = [head] + list(notches)
    out = []
    for sy in (1, -1):
        x0, y0 = Lf - FOREFOOT_FSR_BACK_MM, sy * W / 4
        others = fixed + _pockets(out)
        walls = g.walls([g.hole("probe", (x0, y0), hw.FSR_POCKET_D)], others)[0]
        if W / 2 - abs(y0) - r >= hw.MIN_WALL_MM and walls.min(initial=np.inf) >= hw.MIN_WALL_MM - 1e-9:
            out.append((x0, y0))  # the usual case: one wall test
            continue
        near = [c for c, w in zip(others, walls) if w < FSR_SHIFT_MAX_MM + hw.MIN_WALL_MM]  # the others are clear of every candidate
        cands = [g.hole("probe", (x0 + dx, y0 + dy), hw.FSR_POCKET_D) for dx, dy in shifts]
        ok = (W / 2 - np.abs(y0 + shifts[:, 1]) - r >= hw.MIN_WALL_MM) & (Lf - (x0 + shifts[:, 0]) - r >= hw.MIN_WALL_MM)
        ok &= g.min_walls(cands, near) >= hw.MIN_WALL_MM - 1e-9  # all candidates in one distance matrix
        k = int(np.argmax(ok)) if ok.any() else None
        out.append((x0, y0) if k is None else (x0 + float(shifts[k, 0]), y0 + float(shifts[k, 1])))
    return out


def _pockets(centres):
    return [g.hole("probe", q, hw.FSR_POCKET_D) for q in centres]


def _fsr(name, p, end):
    """FSR pocket at ``p`` and its tail channel (top face) straight to ``end``, beyond a plate edge
    that it meets square (no sliver)."""
    pocket = g.hole(f"{name} pocket", p, hw.FSR_POCKET_D)
    tail = g.Cut(f"{name} tail channel", (p[0], p[1]), (float(end[0]), float(end[1])), hw.FSR_TAIL_W / 2)
    return pocket, tail


def _sole_outline(sg, heel):
    W, rr = sg.W, sg.W / 2
    if heel:
        return m3.CrossSection.square([sg.Lh - rr, W]).translate([rr, -W / 2]) + m3.CrossSection.circle(
            rr, hw.SEGMENTS_LARGE).translate([rr, 0])
    return m3.CrossSection.square([sg.Lf, W]).translate([0, -W / 2])


CHIP_MM3 = 500.0  # a body this small that the post notches cut off a plate's corner is a chip, not the plate


def _without_chips(solid):
    """The plate less the chips its post notches cut off (a side notch and an end notch meeting at a
    corner leave the corner between them loose: bodies under ``CHIP_MM3``, about 0.1 % of a sole plate);
    a larger second body stays, and the part's ``one_body`` check fails on it."""
    bodies = solid.decompose()
    if len(bodies) < 2:
        return solid
    keep = [b for b in bodies if b.volume() >= CHIP_MM3]
    return m3.Manifold.compose(keep) if keep else solid


def _lap_cusps(notches, x_step, side, z0, z1):
    """Disks of a wall's radius (z0 .. z1) about each point where a post notch's outline crosses a plate's lap
    step at a sharp angle: the half-thickness layer ends at ``x = x_step`` and its material lies on ``side``
    (+1: x >= x_step, -1: x <= x_step); where a notch's outline meets the step's face with less than 90 deg of
    material between them, that material runs out in a knife edge the printer drops and the mesh's wall check
    measures (0.07 mm in a woman P5 optimum). The disk, centred on the step's line, leaves 90 deg corners on the
    step and about 90 deg on the notch (two circles through each other's centre ... within a wall of it). The
    empty solid within ``geometry.no_solids``."""
    if g.solids_off():
        return m3.Manifold()
    w = hw.MIN_WALL_MM
    disks = []
    for n in notches:
        for c, out in _step_crossings(n, x_step):
            if side * out[0] >= 0.0:  # 90 deg of material or more between the step and the notch
                continue
            if any(o is not n and _stadium_distance(o, c) < o.r - 1e-6 for o in notches):
                continue  # inside another notch: no material there
            disks.append(m3.CrossSection.circle(w, hw.SEGMENTS_SMALL).translate([float(c[0]), float(c[1])]))
    if not disks:
        return m3.Manifold()
    return g.prism(m3.CrossSection.batch_boolean(disks, m3.OpType.Add), z1 - z0, z0)


def _stadium_distance(n, p):
    """Distance from point ``p`` to the segment of notch ``n``."""
    return float(np.linalg.norm(np.asarray(p, float) - _closest_on_segment(n, p)))


def _closest_on_segment(n, p):
    """The point of notch ``n``'s segment nearest ``p``."""
    a, b, p = np.asarray(n.p0, float), np.asarray(n.p1, float), np.asarray(p, float)
    d = b - a
    t = 0.0 if not d @ d > 0 else float(np.clip((p - a) @ d / (d @ d), 0.0, 1.0))
    return a + t * d


def _step_crossings(n, x_step):
    """[(point, outward unit normal of the notch there)] where notch ``n``'s outline (the stadium of radius r
    about its segment) crosses the line ``x = x_step``."""
    a, b = np.asarray(n.p0, float), np.asarray(n.p1, float)
    d = b - a
    L = float(np.hypot(*d))
    out = []
    for cx, cy in (a, b):  # the round ends
        dx = x_step - cx
        if abs(dx) <= n.r:
            h = math.sqrt(max(n.r * n.r - dx * dx, 0.0))
            out += [np.array([x_step, cy + s * h]) for s in (-1.0, 1.0)]
    if L > 0:  # the straight sides: the segment's lines offset by +-r
        u = d / L
        perp = np.array([-u[1], u[0]])
        for s in (-1.0, 1.0):
            q = a + s * n.r * perp
            if abs(u[0]) > 1e-12:
                t = (x_step - q[0]) / u[0]
                if 0.0 <= t <= L:
                    out.append(q + t * u)
    res = []
    for c in out:  # on the outline (a round end's point inside the stadium's body is not)
        e = _closest_on_segment(n, c)
        dist = float(np.linalg.norm(c - e))
        if abs(dist - n.r) <= 1e-6 * max(1.0, n.r) and not any(np.allclose(c, c2) for c2, _ in res):
            res.append((c, (c - e) / dist))
    return res


def _notch_solid(notches, h):
    """The notch cuts, and the convex hull of every pair of notches closer than a wall (the material
    between them would be a sliver no printer makes, so it goes too), as one prism through the plate
    (z -1 .. h + 1). Every notch has the same z range, so they are united in 2D (Clipper2, then one
    extrusion): the same solid as the 3D union of the ~500 prisms (volume to 1e-10), at 1/50 of the
    cost (docs/batch.md). The empty solid within ``geometry.no_solids`` (the optimiser's parts screen)."""
    if g.solids_off():
        return m3.Manifold()
    out = [g.stadium_2d(n.p0, n.p1, n.r) for n in notches]
    W = g._walls(list(notches), list(notches))
    for i, j in zip(*np.nonzero(np.triu((W > 0) & (W < hw.MIN_WALL_MM), 1))):
        a, b = notches[i], notches[j]
        out.append(m3.CrossSection.batch_hull([g.stadium_2d(a.p0, a.p1, a.r), g.stadium_2d(b.p0, b.p1, b.r)]))
    return g.prism(m3.CrossSection.batch_boolean(out, m3.OpType.Add), h + 2.0, -1.0)




def slider_key_access(rec):
    """Slots through the heel plate (plate frame) over the two slider-to-bridge bolts, as long as the plate's y
    travel on the slider: a hex key reaches their button heads with the sole plates on, so the slider is set
    for a patient without taking the plates off (issue 27 item 9). The heads stay in the slider (the slot is
    narrower than a head): loosen, slide, tighten."""
    sg = sole_geometry(rec)
    ytr = slider_y_travel(rec)
    return [g.Cut(f"slider bolt {i + 1} key access", (sg.xc + sx * hw.SLIDER_BOLT_GAP / 2, -ytr),
                  (sg.xc + sx * hw.SLIDER_BOLT_GAP / 2, ytr), SLIDER_KEY_ACCESS_D / 2) for i, sx in enumerate((-1, 1))]


def _key_slot_to_step(rec):
    """The front key slot opened into the step's riser when less than a wall would stand between them (a short
    foot): a box from the slot's axis to the riser over the slot's y length, through the plate's upper half."""
    sg = sole_geometry(rec)
    c = slider_key_access(rec)[1]
    riser = sg.Lh - sg.lap
    if riser - (c.p0[0] + c.r) >= hw.MIN_WALL_MM:
        return None
    return g.box([c.p0[0], c.p0[1] - c.r, -1.0], [riser + 0.01, c.p1[1] + c.r, hw.SOLE_T + 1.0])


def sole_plate_heel(rec):
    """Heel plate: heel cup, hindfoot FSR pocket with its tail channel, two M8 nut traps for the
    slider (underside), the front step the fore plate rides on with two M4 bolts and the engraved
    foot-length ruler (numbered, read at the fore plate's rear edge), notches around the posts."""
    sg = sole_geometry(rec)
    s = stack(rec)
    t = hw.SOLE_T
    W, Lh = sg.W, sg.Lh
    solid = g.prism(_sole_outline(sg, True), t)
    solid = solid - g.box([Lh - sg.lap, -W, t / 2], [Lh + 1, W, t + 1])
    rr = W / 2
    heel = (m3.CrossSection.circle(rr, hw.SEGMENTS_LARGE) - m3.CrossSection.circle(rr - hw.HEEL_WALL_T, hw.SEGMENTS_LARGE)).translate([rr, 0])
    heel = heel ^ m3.CrossSection.square([rr, W + 2]).translate([0, -W / 2 - 1])
    solid = solid + g.prism(heel, hw.HEEL_WALL_H + 0.5, t - 0.5)
    traps = [(sg.xc, sy * slider_y_bolt(rec)) for sy in (1, -1)]
    trap_cuts = [g.hole(f"slider bolt counterbore {i + 1}", p, SOLE_CB_D) for i, p in enumerate(traps)]
    lap_bolts = [g.hole(f"fore plate bolt {i + 1}", (x, 0.0), hw.M4.clearance_d) for i, x in enumerate(sg.heel_bolts)]
    fsr_x = min(HINDFOOT_FSR_X, sg.xc - hw.SLIDER_BOLT_GAP / 2 - SLIDER_KEY_ACCESS_D / 2 - hw.MIN_WALL_MM - hw.FSR_POCKET_D / 2)
    fsr, tail = _fsr("hindfoot FSR", (fsr_x, 0.0), (-1.0, 0.0))  # tail out under the heel cup, at the back
    notches = _post_notches(rec, np.array(sole_origin(rec)), plate_len=Lh)
    access = slider_key_access(rec)
    feats = trap_cuts + lap_bolts + [fsr] + access
    viol = g.pair_violations("sole_plate_heel", feats) + g.cross_violations("sole_plate_heel", feats, notches)
    if any(c.p0[0] + c.r > Lh - sg.lap + 1e-9 for c in access):
        viol.append("sole_plate_heel: a slider bolt's key access runs under the fore plate's step")
    if sg.travel < 15.0:
        viol.append(f"sole_plate_heel: foot-length travel {sg.travel:.1f} mm is below 15 mm (foot too short)")
    for c in trap_cuts:
        if W / 2 - abs(c.p0[1]) - c.r < hw.MIN_WALL_MM:
            viol.append(f"sole_plate_heel: {c.name} too close to the edge")
    solid = cut_all(solid, [g.hole(f"slider bolt {i + 1}", p, hw.M8.clearance_d) for i, p in enumerate(traps)] + lap_bolts + access,
                    -1, t + 2)
    solid = solid - g.counterbores(traps, SOLE_CB_D, hw.M8.button_h + hw.FIT_MM, t)
    opening = _key_slot_to_step(rec)
    if opening is not None:
        solid = solid - opening
    solid = solid - fsr.solid(t - hw.FSR_POCKET_DEPTH, 1.0 + hw.FSR_POCKET_DEPTH) - tail.solid(t - hw.FSR_TAIL_DEPTH, 1.0 + hw.FSR_TAIL_DEPTH)
    solid = _without_chips(solid - _notch_solid(notches, t + hw.HEEL_WALL_H) - _lap_cusps(notches, Lh - sg.lap, -1, t / 2, t + hw.HEEL_WALL_H + 1.0))
    # foot-length ruler on the step face: a tick where the fore plate's rear edge sits for each length
    marks = []
    lo, hi = sg.foot_range_mm
    v = hw.RULER_TICK_MM * math.ceil(lo / hw.RULER_TICK_MM)
    k = 0
    while v <= hi + 1e-9:
        x = v - sg.Lf + hw.HEEL_WALL_T
        major = int(round(v / hw.RULER_TICK_MM)) % hw.RULER_LABEL_EVERY == 0
        if x - sg.xf_lo >= hw.ENGRAVE_STROKE + 0.5:  # grooves stay clear of the step's edge
            marks.append(tick_mark((x, 8.0), (x, 8.0 + (6.0 if major else 3.0))))
        if major and x - sg.xf_lo >= 3.0:
            marks.append(g.seven_segment(f"{int(round(v))}", 4.0).rotate(90.0).translate([x, 22.0]))
        v += hw.RULER_TICK_MM
        k += 1
    engr = engraving_marks(marks, t / 2)
    ox, oy = sole_origin(rec)
    clamp = t - hw.M8.button_h - hw.FIT_MM
    joints = [J.joint("heel plate to the slider", f"sole plate bolt {i + 1}", "M8", "button", (ox + p[0], oy + p[1], s.pz - t + clamp),
                      DOWN, ("sole_plate_heel", "platform_slider"), clamp + hw.SLIDER_T, washer_head=False, step=6,
                      how="button heads in the heel plate's counterbores (flush under the foot), through the slider's y slots; "
                          "washer and nut under the slider")
              for i, p in enumerate(traps)]
    return dataclasses.replace(PartSpec("sole_plate_heel", "heel plate: heel cup, hindfoot FSR + tail channel, 2 x M8 counterbored bolts, numbered foot ruler",
                    solid, tuple(viol), (translation(ox, oy, s.sole_bot),), joints=tuple(joints)), marks=engr)


def _fore_features(rec):
    """The fore plate's cuts in its frame: the sole geometry, the tongue's slot and head recess, the post notches
    (stretched over the foot-length travel) and the plate's origin (shank frame)."""
    sg = sole_geometry(rec)
    xf_nom = sg.xf_lo + sg.travel / 2
    u_lo = sg.heel_bolts[0] - (sg.xf_lo + sg.travel)
    u_hi = sg.heel_bolts[1] - sg.xf_lo
    slot = g.Cut("tongue slot", (u_lo, 0.0), (u_hi, 0.0), hw.M4.clearance_d / 2)
    head = g.Cut("tongue slot head recess", (u_lo, 0.0), (u_hi, 0.0), hw.M4.button_d / 2 + hw.FIT_MM)
    ox, oy = sole_origin(rec)
    notches = _post_notches(rec, np.array([ox + xf_nom, oy]), stretch_x=sg.travel / 2, plate_len=sg.Lf)
    return sg, xf_nom, slot, head, notches, (ox, oy)


def forefoot_fsr_places(rec):
    """The forefoot FSR pockets' centres in the fore plate's frame (mm): :func:`forefoot_fsr_centres`."""
    sg, _, _, head, notches, _ = _fore_features(rec)
    return forefoot_fsr_centres(sg, notches, head)


def sole_plate_fore(rec):
    """Forefoot plate: two FSR pockets (first and fifth metatarsal heads) with tail channels, and a
    tongue (upper half) with a slot over the heel plate's two M4 bolts (foot-length adjustment)."""
    sg, xf_nom, slot, head, notches, (ox, oy) = _fore_features(rec)
    s = stack(rec)
    t = hw.SOLE_T
    W, Lf = sg.W, sg.Lf
    u_lo, u_hi = slot.p0[0], slot.p1[0]
    solid = g.prism(_sole_outline(sg, False), t)
    solid = solid - g.box([-1, -W, -1], [sg.lap, W, t / 2])
    fsr = [_fsr(f"forefoot FSR {i + 1}", p, (Lf + 1.0, p[1])) for i, p in enumerate(forefoot_fsr_centres(sg, notches, head))]
    feats = [head] + [p for p, _ in fsr]
    viol = g.pair_violations("sole_plate_fore", feats) + g.cross_violations("sole_plate_fore", feats, notches)
    if u_lo - slot.r < hw.MIN_WALL_MM or u_hi + slot.r > sg.lap - hw.MIN_WALL_MM:
        viol.append(f"sole_plate_fore: tongue slot {u_lo:.1f}..{u_hi:.1f} mm leaves the tongue (0..{sg.lap:.1f} mm)")
    for p, _ in fsr:
        if W / 2 - abs(p.p0[1]) - p.r < hw.MIN_WALL_MM:
            viol.append(f"sole_plate_fore: {p.name} too close to the edge")
    solid = cut_all(solid, [slot], -1, t + 2)
    solid = solid - head.solid(t - hw.M4.button_h - hw.FIT_MM, 2.0 + hw.M4.button_h)
    for p, tail in fsr:
        solid = solid - p.solid(t - hw.FSR_POCKET_DEPTH, 1.0 + hw.FSR_POCKET_DEPTH) - tail.solid(t - hw.FSR_TAIL_DEPTH, 1.0 + hw.FSR_TAIL_DEPTH)
    solid = _without_chips(solid - _notch_solid(notches, t) - _lap_cusps(notches, sg.lap, +1, -1.0, t / 2))
    clamp = t - hw.M4.button_h - hw.FIT_MM
    joints = tuple(J.joint("fore plate to the heel plate", f"tongue bolt {i + 1}", "M4", "button", (ox + x, oy, s.sole_bot + clamp), DOWN,
                           ("sole_plate_fore", "sole_plate_heel"), clamp, washer_head=False, step=7,
                           how="button heads in the tongue's slot recess, washer and nut under the heel plate's step")
                   for i, x in enumerate(sg.heel_bolts))
    return PartSpec("sole_plate_fore", "forefoot plate: two FSR pockets + tail channels, tongue slot for the foot length",
                    solid, tuple(viol), (translation(ox + xf_nom, oy, s.sole_bot),), joints=joints)


# -- base and sensor rings -------------------------------------------------------------------
