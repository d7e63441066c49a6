"""The anchor post's fairlead: the radiused mouth where the cable turns out of the post's hole toward its base
eyelet (issue 27; docs/actuation.md section 4, docs/parts.md "Anchor post"). The mouth is the cable maker's bend
rule (``mechanism.drives.fairlead``: tread radius ``D / 2 = critical x d / 2``, Loos & Co.) revolved about the
hole: a torus tangent to the hole's wall, swept through the largest turn the cable makes over the ROM (every
cable, both configurations, the posts being one part) and a margin, so that the cable leaves it tangent to the
radiused surface at every pose, never over an edge. The post is sized per design from this mouth (its boss and its
bolts' steps: ``common.post_mouth_d``, ``post_steps``): a small turn keeps a narrow post, a large one gets the mouth
that serves it with the 2 mm wall kept (docs/parts.md "Anchor post")."""
from __future__ import annotations

import dataclasses
import math

import manifold3d as m3
import numpy as np

from .. import geometry as g
from .. import hardware as hw
from ...core import chain
from ...mechanism import cables as _cables
from ...mechanism import drives, synthesis
from .common import CONFIGS, POST_BOSS_R, REF_CABLE, cable_ends, footprint, per_record, post_angles

FAIRLEAD_GRID_N = 21  # ROM grid (n x n poses) over which the cable's exit directions are taken
FAIRLEAD_MARGIN_DEG = 2.0  # the mouth sweeps this much past the largest exit turn on that grid (a pose between nodes)
MAX_SWEEP_DEG = 35.0  # the mouth's sweep is capped here (decision, lead: docs/parts.md "Turns past the old bound"): a
# cable turning further leaves over the rim by the excess (``Mouth.over_rim_deg``, named in the post's description).
# Measured (10,000 us-adults, seed 1, four reconfigurable sizes): 35 deg 0.937, 50 deg 0.925, 90 deg (a quarter torus,
# every turn served) 0.904; the man P5 optimum 96.0 N at 35 deg, 118.4 N at 90 deg
ARC_STEP_DEG = 1.0  # the mouth's profile: a vertex every degree of the torus (0.29 mm facets at the 16.7 mm tread)
MOUTH_SEGMENTS = 64  # circular segments of the revolved mouth and hole


@dataclasses.dataclass(frozen=True)
class Mouth:
    """The post's cable hole (radius ``throat_r_mm``) and its radiused mouth: a torus of tread radius
    ``tread_r_mm`` tangent to the hole's wall ``length_mm`` below the post's top, swept through ``sweep_deg``
    (the largest exit turn ``turn_deg`` plus the margin), opening to ``top_r_mm`` at the top."""

    cable: str
    tread_r_mm: float
    turn_deg: float
    sweep_deg: float
    throat_r_mm: float = hw.CABLE_HOLE_D / 2

    @property
    def length_mm(self):
        return drives.flare(self.tread_r_mm, self.sweep_deg)[0]

    @property
    def over_rim_deg(self):
        """How far the cable's largest turn passes the mouth's sweep (0 when it always leaves on the curved surface)."""
        return max(0.0, self.turn_deg - self.sweep_deg)

    @property
    def top_r_mm(self):
        return self.throat_r_mm + drives.flare(self.tread_r_mm, self.sweep_deg)[1]

    def profile(self, top_z, bottom_z=-1.0):
        """(radius, z) of the hole's wall from ``bottom_z`` up to the top: the throat, then the torus a vertex
        every :data:`ARC_STEP_DEG` (every vertex on the tread circle), ending at the top."""
        n = max(2, math.ceil(self.sweep_deg / ARC_STEP_DEG))
        t = np.radians(np.linspace(0.0, self.sweep_deg, n + 1))
        z0 = top_z - self.length_mm
        arc = [(self.throat_r_mm + self.tread_r_mm * (1.0 - math.cos(a)), z0 + self.tread_r_mm * math.sin(a)) for a in t]
        arc[-1] = (arc[-1][0], float(top_z))
        return [(self.throat_r_mm, float(bottom_z))] + arc


def _mouth_cable(rec):
    """The cable the mouth is sized for: the design's when its construction has a bend figure, else REF_CABLE."""
    cat = _cables.load_cables()
    act = rec.actuation
    name = act.cable_name if act is not None else None
    c = cat.get(name) if name else None
    return c if c is not None and drives.fairlead(c) is not None else cat[REF_CABLE]


def exit_directions(rec, n=FAIRLEAD_GRID_N):
    """(k, 3) unit directions of the cables leaving their posts toward the base eyelets over the n x n ROM grid,
    in the post's frame (x radial out from the platform pivot, y along the ring, z up the hole), every cable and
    both configurations."""
    t1, t2 = synthesis.rom_grid(rec.rom_deg, n)
    Ts = chain.transforms(rec.tc.twist, rec.st.twist, t1, t2).reshape(-1, 4, 4)
    Rs = Ts[:, :3, :3]
    out = []
    for config in CONFIGS:
        base, plat = cable_ends(rec, config)
        for i, ang in enumerate(post_angles(rec, config, "platform")):
            tip = np.einsum("kij,j->ki", Rs, plat[i]) + Ts[:, :3, 3]
            d = np.einsum("kji,kj->ki", Rs, base[i] - tip)  # in the platform's frame (the post turns with it)
            a = math.radians(ang)
            c, s = math.cos(a), math.sin(a)
            out.append(np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]], axis=1))
    v = np.concatenate(out)
    return v / np.linalg.norm(v, axis=1)[:, None]


def exit_turn_deg(rec, n=FAIRLEAD_GRID_N):
    """The largest angle between the post's hole (its z axis) and the cable leaving it, over the ROM grid."""
    u = exit_directions(rec, n)
    return float(np.degrees(np.arccos(np.clip(u[:, 2], -1.0, 1.0))).max())


@per_record
def post_mouth(rec):
    """The anchor post's :class:`Mouth` for the design: the bend rule of its cable, swept through its largest exit
    turn over the ROM plus :data:`FAIRLEAD_MARGIN_DEG`."""
    cable = _mouth_cable(rec)
    f = drives.fairlead(cable)
    turn = exit_turn_deg(rec)
    # the post is sized for this mouth (common.post_mouth_d: its boss and bolt steps keep 2 mm of wall), so the sweep
    # follows the design's own turn; only past a quarter torus would the cable leave over the rim (``over_rim_deg``)
    return Mouth(cable.name, f.tread_r_mm, turn, min(turn + FAIRLEAD_MARGIN_DEG, MAX_SWEEP_DEG))


def cavity(mouth, xy, top_z):
    """The hole and its mouth as one revolved solid about ``xy``, from under the post to above its top (empty within
    ``geometry.no_solids``)."""
    if g.solids_off():
        return m3.Manifold()
    prof = mouth.profile(top_z)
    r_top = prof[-1][0]
    pts = [(0.0, -1.0)] + [(r, z) for r, z in prof] + [(r_top, top_z + 1.0), (0.0, top_z + 1.0)]
    cs = m3.CrossSection([pts])
    return m3.Manifold.revolve(cs, MOUTH_SEGMENTS).translate([float(xy[0]), float(xy[1]), 0.0])


# -- the post sized for its design's mouth (docs/parts.md "Anchor post") -------------------------------------------
def post_mouth_d(rec):
    """Diameter at the top of the design's anchor-post mouth (:func:`post_mouth`: the cable's bend rule swept
    through the design's largest exit turn plus the margin, ``drives.flare``): what the post's boss and its bolts'
    steps are sized for (8.16 mm for the default patient's 30.3 deg; 9.03 mm at 35 deg)."""
    return 2.0 * post_mouth(rec).top_r_mm


def post_mouth_boss_r(rec):
    """Radius of the post's boss about its cable hole: the design's mouth (:func:`post_mouth_d`), 2 mm of wall and a
    half millimetre for the facets (the post's plan: the hull of it and the bolts' bosses)."""
    return post_mouth_d(rec) / 2 + hw.MIN_WALL_MM + 0.5


def post_hole_boss_r(rec):
    """The post's plan about its cable hole, for the keep-outs of the parts round it (sole plates' notches, the
    bridge, the slider): the larger of the mouth's boss and a bolt's boss."""
    return max(POST_BOSS_R, post_mouth_boss_r(rec))


def post_footprint(rec, a_deg):
    """:func:`footprint` of the design's anchor post at angle a on its platform ring: its bolts the fewest hole steps
    out that keep 2 mm to the design's own mouth (:func:`post_mouth_d`)."""
    return footprint(rec.radii.robot_platform, a_deg, post_mouth_d(rec))
