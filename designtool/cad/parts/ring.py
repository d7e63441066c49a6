"""The rings: the platform ring (fixed and reconfigurable), the reconfigurable base ring, the anchor posts and
the base eyelets, and their keep-outs (docs/parts.md)."""
from __future__ import annotations

import dataclasses
import math

import manifold3d as m3
import numpy as np

from .. import geometry as g
from .. import hardware as hw
from .. import joints as J
from . import fairlead as FL
from .fairlead import post_footprint, post_mouth_boss_r, post_mouth_d
from .common import (post_clamp_mm, CONFIGS, footprint, DOWN, POST_BOSS_R, PartSpec, RING_JOINT, SPLICE_KEEP_MM, SPLICE_NUT_KEEP_MM, bridge_bolt_angles, bridge_bolts, engraving_marks, plate_solid, platform_ring_t, post_angles, post_steps, EYELET_BOSS_R, EYELET_HOLE_D, eyelet_footprint, ring_step_deg, stack, tick_mark, translation)

def ring_anchor_cuts(rec, r, config, ring):
    """Ring holes under the posts (cable hole keeps 2 walls to any cut or splice bolt)."""
    cuts = []
    for a, ang in zip(rec.anchors, post_angles(rec, config, ring)):
        c, b1, b2 = footprint(r, ang, post_mouth_d(rec))
        cuts.append(g.hole(f"cable {a.cable} hole", c, hw.CABLE_HOLE_D if config == "fixed" else hw.M4.clearance_d,
                           keep_mm=2 * hw.MIN_WALL_MM))
        cuts += [g.hole(f"cable {a.cable} post bolt {i + 1}", b, hw.M4.clearance_d) for i, b in enumerate((b1, b2))]
    return cuts


def platform_ring(rec):
    """Patient-specific platform ring on the robot platform radius, centred on the platform pivot:
    per cable a cable hole at the design angle and the two bolts of its anchor post; four M4 holes
    for the bridge."""
    r = rec.radii.robot_platform
    piv = rec.pivot_platform
    s = stack(rec)
    t = platform_ring_t(rec)
    r_in, r_out = r - hw.RING_HALF_WIDTH, r + hw.RING_HALF_WIDTH
    cuts = ring_anchor_cuts(rec, r, "fixed", "platform") + bridge_bolts(r)
    viol = g.annulus_violations("platform_ring", cuts, (0, 0), r_in, r_out)
    solid, prof = plate_solid(g.annulus_2d((0, 0), r_in, r_out), cuts, t)
    return PartSpec("platform_ring", "foot-side ring: cable holes and anchor-post bolts at the design angles, bridge bolts",
                    solid, tuple(viol), (translation(piv[0], piv[1], s.ring_top - t),), config="fixed",
                    split_centre=(0.0, 0.0), cuts=tuple(cuts), ring=(r_in, r_out), joint=RING_JOINT(r, hw.RING_HALF_WIDTH),
                    profile=prof, keepouts=tuple(platform_ring_keepouts(rec, "fixed")))


def platform_ring_keepouts(rec, config):
    """What a split of a platform ring keeps clear of (ring frame): on its top face (where the splice
    screws' heads and washers stand) the feet of the anchor posts and the bridge's ends; under it
    (where the splice bars lie) the washers and nuts of the post and bridge bolts."""
    r = rec.radii.robot_platform
    under = hw.M4.washer_d2 / 2
    out = []
    for a, ang in zip(rec.anchors, post_angles(rec, config, "platform")):
        c, b1, b2 = post_footprint(rec, ang)
        out.append(g.Cut(f"cable {a.cable} anchor post", tuple(b1), tuple(b2), POST_BOSS_R, SPLICE_NUT_KEEP_MM))
        out.append(g.Cut(f"cable {a.cable} anchor post mouth", tuple(c), tuple(c), post_mouth_boss_r(rec), SPLICE_NUT_KEEP_MM))
        out += [g.Cut(f"cable {a.cable} post bolt {i + 1} nut", tuple(b), tuple(b), under, SPLICE_KEEP_MM) for i, b in enumerate((b1, b2))]
    r_in = r - hw.RING_HALF_WIDTH - 6.0
    end = bridge_half_length(r)
    for a in bridge_bolt_angles(r):
        c, s_ = math.cos(math.radians(a)), math.sin(math.radians(a))
        for y in (-10.5, -3.5, 3.5, 10.5):  # the bridge's end over the ring: four lines 7 mm apart, 3.5 mm thick
            p0 = (r_in * c - y * s_, r_in * s_ + y * c)
            p1 = ((end - 1.0) * c - y * s_, (end - 1.0) * s_ + y * c)
            out.append(g.Cut(f"bridge end {a:g}", p0, p1, 3.5, SPLICE_NUT_KEEP_MM))
        b = g.polar((0, 0), r, a)
        out.append(g.Cut(f"bridge bolt {a:g} nut", tuple(b), tuple(b), under, SPLICE_KEEP_MM))
    return out


def bridge_half_length(r):
    """Half length of the bridge: its bolts on the ring radius, the counterbores and 3 mm of wall beyond."""
    return r + hw.M4.counterbore_d / 2 + 3.0


RECONF_SPLICE_R_MM = 12.0  # splice bolts of a reconfigurable ring this far outside the hole circle: their washers clear
# the bridge's ends (bridge_half_length) and the holes' walls


def _reconfigurable_ring(rec, name, r, z, ring):
    """Ring with a hole every :func:`ring_step_deg`; holes used by the posts / eyelets (and the bridge) of this
    design keep 2 walls to a split; the others a split may pass through."""
    t = platform_ring_t(rec) if ring == "platform" else hw.PLATE_T
    half = hw.RING_HALF_WIDTH + 6.0
    r_in, r_out = r - half, r + half
    step = ring_step_deg(r)
    n_pos = int(round(360.0 / step))
    ps = post_steps(r, step, post_mouth_d(rec) if ring == "platform" else EYELET_HOLE_D)
    used = {}
    for a, ang in zip(rec.anchors, post_angles(rec, "reconfigurable", ring)):
        k = int(round(ang / step)) % n_pos
        used[k] = f"cable {a.cable} hole"
        for i, dk in enumerate((-ps, ps)):
            used.setdefault((k + dk) % n_pos, f"cable {a.cable} {'post' if ring == 'platform' else 'eyelet'} bolt {i + 1}")
    if ring == "platform":
        for a in bridge_bolt_angles(r):
            used.setdefault(int(round((a % 360) / step)) % n_pos, f"bridge bolt {a:g}")
    cuts = []
    for k in range(n_pos):
        nm = used.get(k, f"position {k * step:g} deg")
        keep = 2 * hw.MIN_WALL_MM if nm.endswith("hole") else hw.MIN_WALL_MM
        cuts.append(g.hole(nm, g.polar((0, 0), r, k * step), hw.M4.clearance_d, keep_mm=keep))
    viol = g.annulus_violations(name, cuts[:2] + cuts[-1:], (0, 0), r_in, r_out)
    solid, prof = plate_solid(g.annulus_2d((0, 0), r_in, r_out), cuts, t)
    marks = []
    for k in range(n_pos):
        a = k * step
        ln = 7.0 if (k * step) % 30 == 0 else 4.0
        marks.append(tick_mark(g.polar((0, 0), r + 5.0, a), g.polar((0, 0), r + 5.0 + ln, a)))
        if (k * step) % 30 == 0:
            cs = g.seven_segment(f"{int(a)}", 8.0)
            marks.append(cs.rotate(a - 90.0).translate(g.polar((0, 0), r - 10.0, a).tolist()))
    engr = engraving_marks(marks, t)
    starts = tuple(float(a) for a in np.arange(0.0, 360.0, step))
    joint = ((r + RECONF_SPLICE_R_MM, hw.SPLICE_GAPS_MM[0]), (r + RECONF_SPLICE_R_MM, hw.SPLICE_GAPS_MM[1]))  # outer band (numbers: inner band)
    return dataclasses.replace(PartSpec(name, f"reconfigurable ring: a hole every {step:g} deg about the pivot, engraved degree scale",
                    solid, tuple(viol), (translation(0, 0, z),), config="reconfigurable", split_centre=(0.0, 0.0),
                    cuts=tuple(cuts), ring=(r_in, r_out), joint=joint,
                    through_ok=tuple(c.name for c in cuts if c.name.startswith("position")), start_candidates=starts,
                    profile=prof), marks=engr)


def reconfigurable_platform_ring(rec):
    p = rec.pivot_platform
    s = stack(rec)
    spec = _reconfigurable_ring(rec, "reconfigurable_platform_ring", rec.radii.robot_platform, 0.0, "platform")
    return dataclasses.replace(spec, placements=(translation(p[0], p[1], s.ring_top - platform_ring_t(rec)),),
                               keepouts=tuple(platform_ring_keepouts(rec, "reconfigurable")))


def reconfigurable_base_ring(rec):
    p = rec.pivot_base
    spec = _reconfigurable_ring(rec, "reconfigurable_base_ring", rec.radii.robot_base, 0.0, "base")
    return dataclasses.replace(spec, placements=(translation(p[0], p[1], 0.0),), body="shank", splice_bar="counterbore",
                               keepouts=tuple(base_ring_keepouts(rec, "reconfigurable")))


def base_ring_keepouts(rec, config):
    """What a split of a shank-side ring keeps clear of (ring frame, centred on the base pivot): the
    base eyelets' feet on its top face (where the splice nuts and washers stand) and their bolts'
    nuts under it (where the splice bars lie). The Turmell-Meter base's screws under the bars are sunk
    flush, and its own splices keep clear of these bars."""
    out = []
    if config == "reconfigurable":
        r = rec.radii.robot_base
        for a, ang in zip(rec.anchors, post_angles(rec, config, "base")):
            _, b1, b2 = eyelet_footprint(r, ang)
            out.append(g.Cut(f"cable {a.cable} base eyelet", tuple(b1), tuple(b2), POST_BOSS_R, SPLICE_NUT_KEEP_MM))
            out += [g.Cut(f"cable {a.cable} eyelet bolt {i + 1} nut", tuple(b), tuple(b), hw.M4.washer_d2 / 2, SPLICE_KEEP_MM)
                    for i, b in enumerate((b1, b2))]
    return out


def post_plan(rec, a_deg):
    """The plan of the anchor post whose cable hole is at angle a on its platform ring (ring frame): the hull of its
    mouth's boss and its two bolts' bosses (:func:`post_footprint`)."""
    c, b1, b2 = post_footprint(rec, a_deg)
    bosses = [m3.CrossSection.circle(POST_BOSS_R, 32).translate(list(p)) for p in (b1, b2)]
    return m3.CrossSection.batch_hull(bosses + [m3.CrossSection.circle(post_mouth_boss_r(rec), 64).translate(list(c))])


def posts_meeting(rec):
    """The cables whose anchor posts overlap another's on a platform ring (either configuration): plans (the posts
    stand on the same ring top, the same height) sharing more than 0.01 mm2. The assembly's ``no_overlap``
    finds it on the solids; the optimiser's parts screen asks it first (batch.parts_check)."""
    out = set()
    for config in CONFIGS:
        plans = [(a.cable, post_plan(rec, ang)) for a, ang in zip(rec.anchors, post_angles(rec, config, "platform"))]
        for i, (ca, pa) in enumerate(plans):
            for cb, pb in plans[i + 1:]:
                if (pa ^ pb).area() > 0.01:
                    out |= {ca, cb}
    return out


def anchor_post(rec):
    """Anchor post (print 4): stands on the platform ring, two counterbored M4 bolts the fewest hole steps
    either side of its cable hole that keep 2 mm to its mouth (no turn about a single bolt); the cable runs
    up its vertical hole and leaves it at the design's anchor point on the sole plane through the radiused
    mouth of the cable maker's bend rule (:mod:`.fairlead`), swept through the design's own largest turn: the
    post's boss and bolt steps are sized for that mouth. The same post serves both rings (the fixed ring
    drills the same three holes)."""
    r = rec.radii.robot_platform
    s = stack(rec)
    c, b1, b2 = post_footprint(rec, 0.0)
    h = s.post_h
    mouth = FL.post_mouth(rec)
    solid = g.prism(post_plan(rec, 0.0), h)
    solid = solid - FL.cavity(mouth, c, h)
    solid = solid - m3.Manifold.batch_boolean([g.cylinder(hw.M4.clearance_d / 2, h + 2, b, -1.0) for b in (b1, b2)], m3.OpType.Add)
    clamp = post_clamp_mm(rec)
    solid = solid - g.counterbores((b1, b2), hw.M4.counterbore_d, h - clamp, h)
    solid = solid.translate([-c[0], 0.0, 0.0])  # part frame: cable hole on the z axis
    viol = []
    wall = float(np.linalg.norm(np.asarray(c) - b1)) - hw.M4.counterbore_d / 2 - mouth.top_r_mm
    if wall < hw.MIN_WALL_MM:
        viol.append(f"anchor_post: the cable's fairlead mouth ({mouth.cable}, tread radius {mouth.tread_r_mm:.1f} mm over "
                    f"{mouth.sweep_deg:.1f} deg, top radius {mouth.top_r_mm:.2f} mm) and a counterbore leave {wall:.2f} mm "
                    f"(min {hw.MIN_WALL_MM} mm)")
    out_wall = post_mouth_boss_r(rec) - mouth.top_r_mm
    if out_wall < hw.MIN_WALL_MM:
        viol.append(f"anchor_post: the cable's fairlead mouth (top radius {mouth.top_r_mm:.2f} mm) leaves {out_wall:.2f} mm to "
                    f"the post's side (min {hw.MIN_WALL_MM} mm)")
    if mouth.length_mm > h - hw.MIN_WALL_MM:
        viol.append(f"anchor_post: the cable's fairlead mouth is {mouth.length_mm:.1f} mm deep over {mouth.sweep_deg:.1f} deg, "
                    f"the post {h:.1f} mm tall (its throat needs {hw.MIN_WALL_MM} mm under it)")
    placements = {}
    for config in CONFIGS:
        ring_p = rec.pivot_platform
        placements[config] = tuple(translation(*(np.asarray(g.polar(ring_p[:2], r, ang))), s.ring_top, ang)
                                   for ang in post_angles(rec, config, "platform"))
    t = platform_ring_t(rec)
    joints = []
    for config, ring in (("fixed", "platform_ring"), ("reconfigurable", "reconfigurable_platform_ring")):
        for a, ang in zip(rec.anchors, post_angles(rec, config, "platform")):
            _, b1, b2 = post_footprint(rec, ang)
            for i, b in enumerate((b1, b2)):
                xy = np.asarray(rec.pivot_platform[:2]) + b
                joints.append(J.joint("anchor posts to the platform ring", f"cable {a.cable} post bolt {i + 1}", "M4", "socket",
                                      (xy[0], xy[1], s.ring_top + clamp), DOWN, ("anchor_post", ring), clamp + t,
                                      washer_head=False, config=config, step=3,
                                      how="heads in the post counterbores, washer and nut under the ring"))
    what = "anchor post: puts the cable exit at the design's anchor point, two M4 bolts (print 4)"
    if mouth.over_rim_deg > 0.0:  # past a quarter torus (fairlead.MAX_SWEEP_DEG): said where the technician reads the part
        what += (f"; the cable turns up to {mouth.turn_deg:.1f} deg, {mouth.over_rim_deg:.1f} deg past the fairlead mouth's "
                 f"{mouth.sweep_deg:g} deg (over its rim at the widest poses: an open limitation, docs/parts.md)")
    return PartSpec("anchor_post", what,
                    solid, tuple(viol), placements["fixed"] + placements["reconfigurable"], quantity=4,
                    instance_configs=("fixed",) * 4 + ("reconfigurable",) * 4, joints=tuple(joints))


def base_eyelet(rec):
    """Bowden eyelet for the reconfigurable base ring (print 4): Bowden housing over the cable hole,
    two M4 bolts one hole step either side."""
    r = rec.radii.robot_base
    c, b1, b2 = eyelet_footprint(r, 0.0)
    h = hw.BOWDEN_BOSS_H
    solid = g.prism(m3.CrossSection.batch_hull([m3.CrossSection.circle(EYELET_BOSS_R, 32).translate(list(p)) for p in (b1, b2)]), h)
    solid = solid - g.cylinder(hw.BOWDEN_HOLE_D / 2, h + 2, c, 2.5) - g.cylinder(hw.CABLE_HOLE_D / 2, h + 2, c, -1.0)
    solid = solid - m3.Manifold.batch_boolean([g.cylinder(hw.M4.clearance_d / 2, h + 2, b, -1.0) for b in (b1, b2)], m3.OpType.Add)
    solid = solid - g.counterbores((b1, b2), hw.M4.counterbore_d, h - EYELET_CLAMP_MM, h)
    solid = solid.translate([-c[0], 0.0, 0.0])
    p = rec.pivot_base
    angs = post_angles(rec, "reconfigurable", "base")
    pl = tuple(translation(*(np.asarray(g.polar(p[:2], r, ang))), hw.PLATE_T, ang) for ang in angs)
    joints = []
    for a, ang in zip(rec.anchors, angs):
        _, e1, e2 = eyelet_footprint(r, ang)
        for i, b in enumerate((e1, e2)):
            xy = np.asarray(p[:2]) + b
            joints.append(J.joint("base eyelets to the base ring", f"cable {a.cable} eyelet bolt {i + 1}", "M4", "socket",
                                  (xy[0], xy[1], hw.PLATE_T + EYELET_CLAMP_MM), DOWN, ("base_eyelet", "reconfigurable_base_ring"),
                                  EYELET_CLAMP_MM + hw.PLATE_T, washer_head=False, config="reconfigurable", body="shank",
                                  max_reach_mm=EYELET_CLAMP_MM + hw.PLATE_T + hw.SPLICE_BAR_T - 0.5, step=8,
                                  how="heads in the eyelet counterbores, washer and nut under the ring (tips stay above the Turmell-Meter base)"))
    return PartSpec("base_eyelet", "Bowden eyelet on the reconfigurable base ring, two M4 bolts in counterbores (print 4)", solid, (), pl,
                    config="reconfigurable", quantity=4, body="shank", joints=tuple(joints))


# eyelet material under its counterbores: an M4 x 16 with washer, nut and a pitch then ends 4.7 mm under
# the base ring, short of the Turmell-Meter base 6 mm below (joints.Joint.need_mm)
EYELET_CLAMP_MM = 16 - (hw.M4.washer_h + hw.M4.nut_m + hw.M4.pitch) - hw.PLATE_T


# -- bridge, slider, sole plates -------------------------------------------------------------
