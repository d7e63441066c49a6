"""The shank base (docs/parts.md)."""
from __future__ import annotations

import math

import numpy as np

from .. import geometry as g
from .. import hardware as hw
from .common import (PartSpec, RING_JOINT, SPLICE_NUT_KEEP_MM, gap_positions, polar_angle, translation)
from .ring import (base_ring_keepouts)

def shank_base(rec):
    """Shank base ring on the robot base radius, centred on the base pivot: four anchors with
    Bowden guides, strap slots, radial centering guides and M8 spacer/tube bolt holes (the Turmell-Meter's M8
    mounts are drilled by ``meter.shank_base``, as the meter is mounted on it)."""
    r = rec.radii.robot_base
    piv = rec.pivot_base
    t = hw.PLATE_T
    hwid = hw.BASE_RING_HALF_WIDTH
    r_in, r_out = r - hwid, r + hwid
    anchors = [np.asarray(a.base[:2]) - piv[:2] for a in rec.anchors]
    cuts = [g.hole(f"cable {a.cable} Bowden guide", p, hw.BOWDEN_HOLE_D, keep_mm=2 * hw.MIN_WALL_MM)
            for a, p in zip(rec.anchors, anchors)]
    ang = [polar_angle(p) for p in anchors]
    for k, (mid, gap) in enumerate(gap_positions(ang)):
        cuts.append(g.Cut(f"centering guide {k + 1}", tuple(g.polar((0, 0), r - 6.0, mid)), tuple(g.polar((0, 0), r + 6.0, mid)),
                          hw.M8.clearance_d / 2))
        cuts.append(g.hole(f"spacer bolt {k + 1}", g.polar((0, 0), r, mid + gap / 4), hw.M8.clearance_d))
        rs = r - 9.0
        half = math.degrees(hw.STRAP_SLOT_LEN / 2 / rs)
        rs = max(rs, (r_in + hw.MIN_WALL_MM + hw.STRAP_SLOT_W / 2 + 0.05) / math.cos(math.radians(half)))  # chord sag
        a0, a1 = mid - gap / 4 - half, mid - gap / 4 + half
        cuts.append(g.Cut(f"strap slot {k + 1}", tuple(g.polar((0, 0), rs, a0)), tuple(g.polar((0, 0), rs, a1)),
                          hw.STRAP_SLOT_W / 2))
    viol = g.annulus_violations("shank_base", cuts, (0, 0), r_in, r_out)
    boss_cuts = [g.hole(f"Bowden boss {i + 1}", p, hw.BOWDEN_BOSS_D, keep_mm=SPLICE_NUT_KEEP_MM) for i, p in enumerate(anchors)]
    # a stack of prisms: the plate, and the Bowden bosses standing on it (0.5 mm into it), every cut through both
    holes = g.cuts_2d(cuts)
    plate = (g.annulus_2d((0, 0), r_in, r_out) - holes, 0.0, float(t))
    bosses = (g.cuts_2d(boss_cuts) - holes, t - 0.5, hw.BOWDEN_BOSS_H + 0.5)
    solid = g.stack_solid((plate, bosses))
    return PartSpec("shank_base", "shank ring: 4 Bowden-guided anchors at the design angles, strap slots, centering guides, M8 bolts",
                    solid, tuple(viol), (translation(piv[0], piv[1], 0.0),), config="fixed", split_centre=(0.0, 0.0),
                    cuts=tuple(cuts + boss_cuts), ring=(r_in, r_out), joint=RING_JOINT(r, hwid), splice_bar="counterbore",
                    profile=plate, raised=(bosses,), body="shank", keepouts=tuple(base_ring_keepouts(rec, "fixed")))
