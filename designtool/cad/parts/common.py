"""What every part family shares (Turmell-Bot section 4.3): the part specification, placements, plates and
profiles, engravings, the platform stack and the ring hole geometry (docs/parts.md)."""
from __future__ import annotations

import dataclasses
import functools
import math
import weakref

import manifold3d as m3
import numpy as np

from .. import geometry as g
from .. import hardware as hw
from ...mechanism import synthesis

CONFIGS = ("fixed", "reconfigurable")

_PER_RECORD = {}


def per_record(fn):
    """Memoise ``fn(rec, *args)`` for the life of the record (a frozen ``DesignRecord``; ``args`` hashable): a
    builder's derived layout (the meter's, its mounts) is asked for by many parts of one build and by the
    optimiser's screen, and is the same each time. The result must not be mutated (tuples, frozen dataclasses).
    A result made within ``geometry.no_solids`` (the screen's builds) is kept apart: its solids are empty."""
    @functools.wraps(fn)
    def wrapper(rec, *args):
        key = (id(rec), fn.__qualname__, args, g.solids_off())
        if key not in _PER_RECORD:
            _PER_RECORD[key] = fn(rec, *args)
            weakref.finalize(rec, _PER_RECORD.pop, key, None)
        return _PER_RECORD[key]
    return wrapper


def translation(x, y, z, turn_deg=0.0):
    """4 x 4 transform: turn about z, then move to (x, y, z)."""
    c, s = math.cos(math.radians(turn_deg)), math.sin(math.radians(turn_deg))
    return np.array([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, z], [0, 0, 0, 1.0]])


FLIP_X = np.diag([1.0, -1.0, -1.0, 1.0])  # half turn about x: a part's top face turned down


DOWN = (0.0, 0.0, -1.0)
UP = (0.0, 0.0, 1.0)


@dataclasses.dataclass(frozen=True)
class PartSpec:
    name: str
    description: str
    solid: object  # manifold3d.Manifold, print face on z = 0
    violations: tuple  # constraint violations found before building
    placements: tuple  # 4 x 4 transforms of the instances in the shank frame (assembly)
    config: str = "both"  # "both", "fixed" or "reconfigurable"
    quantity: int = 1
    bodies: int = 1
    split_centre: tuple | None = None  # angular split about this point if too large
    cuts: tuple = ()  # every 2D feature, for choosing where a split may cut
    ring: tuple | None = None  # (r_in, r_out) of the ring a split cuts
    joint: tuple = ()  # splice bolts of a split: ((radius, distance from the cut), ...) per side
    through_ok: tuple = ()  # feature names a cut may pass through the centre of (unused holes of a row)
    start_candidates: tuple = tuple(x * 0.5 for x in range(720))
    unequal_split: bool = False  # when no equal-sector split fits, may cut unequal sectors (build._unequal_plans)
    joints: tuple = ()  # :class:`~designtool.cad.joints.Joint` of the screws this part's builder places (shank frame)
    body: str = "platform"  # "platform" (moves with the foot), "shank" or "actuator" (the unit beside the robot)
    splice: str = "under"  # splice bars of a split: "under" the part or "over" it
    splice_bar: str = "trap"  # splice screws: "trap" heads on the part, nuts pressed into the bar; "sunk": button heads
    # sunk flush in the part's last layer (``raised[-1]``, that deep), nuts in the bar; "counterbore": button heads sunk in
    # the bar, nuts on the part; "part-trap": heads on the bar, nuts pressed into traps in the part's first layer
    keepouts: tuple = ()  # 2D :class:`~designtool.cad.geometry.Cut` of other parts' features a split keeps clear of
    bar_t: float = hw.SPLICE_BAR_T  # splice bar thickness
    avoid_bars_of: tuple = ()
    purchased: tuple = ()  # ((item, count per instance, note), ...): bought parts outside the joint model (drum screws)  # names of parts whose splice bars (in the layer next to this part) a split keeps clear of
    marks: "Engraving | None" = None  # engraving grooves cut from ``solid`` when written
    profile: tuple | None = None  # (CrossSection, z0, h) when ``solid`` is exactly that prism: a split is then cut in 2D
    raised: tuple = ()  # ((CrossSection, z0, h), ...): prisms standing on ``profile``, ``solid`` their union with it
    instance_configs: tuple = ()  # configuration of each placement (default: ``config`` for all)

    @property
    def layers(self):
        """The prisms ``(CrossSection, z0, h)`` whose union is ``solid`` (``profile`` first, then
        ``raised``); () for a part without a profile."""
        return () if self.profile is None else (self.profile,) + tuple(self.raised)

    def instances(self, config):
        """Placements used by ``config``."""
        cfg = self.instance_configs or (self.config,) * len(self.placements)
        return tuple(T for T, c in zip(self.placements, cfg) if c in ("both", config))


def polar_angle(v):
    return math.degrees(math.atan2(v[1], v[0]))


def gap_positions(angles):
    """(mid angle, gap) for each gap between consecutive sorted angles (deg)."""
    a = sorted(x % 360.0 for x in angles)
    out = []
    for i, x in enumerate(a):
        y = a[(i + 1) % len(a)] + (360.0 if i == len(a) - 1 else 0.0)
        out.append(((x + y) / 2.0, y - x))
    return out


def cut_all(solid, cuts, z0, h):
    if not cuts or g.solids_off():  # the screen's builds (geometry.no_solids): no cut solids to make
        return solid
    return solid - m3.Manifold.batch_boolean([c.solid(z0, h) for c in cuts], m3.OpType.Add)


def plate_solid(outline, cuts, t):
    """A plate of thickness ``t`` with through ``cuts`` (:class:`~designtool.cad.geometry.Cut`):
    ``(solid, profile)`` for :class:`PartSpec`, the 2D profile (Clipper2) and the solid as the outline's
    prism less the cuts' prism (a boolean manifold3d evaluates only if the solid is used: a split
    works on the profile)."""
    if not cuts:
        return g.prism(outline, t), (outline, 0.0, float(t))
    holes = g.cuts_2d(cuts)
    return g.prism(outline, t) - g.prism(holes, t + 2.0, -1.0), (outline - holes, 0.0, float(t))


@dataclasses.dataclass(frozen=True)
class Engraving:
    """Engraving grooves: a 2D shape cut ENGRAVE_DEPTH deep below ``top_z``. Kept apart from the
    part solid: the wall check runs on the solid without them (grooves 0.6 mm deep are not walls);
    the written STL has them cut."""

    shape: object  # manifold3d.CrossSection, the strokes united in 2D
    top_z: float

    def solid(self, clip=None):
        """The grooves as one prism (up to 1 mm above ``top_z``), only within the 2D ``clip`` if given."""
        shape = self.shape if clip is None else self.shape ^ clip
        return g.prism(shape, 1.0 + hw.ENGRAVE_DEPTH, self.top_z - hw.ENGRAVE_DEPTH)


def engraving_marks(shapes, top_z):
    """The :class:`Engraving` of 2D strokes (united in 2D) ENGRAVE_DEPTH deep below ``top_z``; None without strokes."""
    shapes = [s for s in shapes if s is not None]
    if not shapes or g.solids_off():  # the screen's builds (geometry.no_solids) engrave nothing
        return None
    return Engraving(m3.CrossSection.batch_boolean(shapes, m3.OpType.Add), float(top_z))


def tick_mark(p0, p1):
    if g.solids_off():  # an engraving only (engraving_marks): none in the screen's builds
        return m3.CrossSection()
    return g.stadium_2d(p0, p1, hw.ENGRAVE_STROKE / 2, 8)


# -- the stack -------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Stack:
    """z levels of the platform stack (shank frame) and the patient's plate geometry."""

    pz: float
    sole_bot: float
    slider_bot: float
    bridge_bot: float
    ring_top: float
    post_h: float


REF_PLATFORM_R_MM = 92.5584  # platform radius of the default patient (H = 1753 mm), for which BRIDGE_H and
# PLATFORM_RING_T are sized


def bridge_height(rec):
    """Bridge depth: BRIDGE_H scaled with sqrt(span) so that the bending stress P L / 4 c / I (I ~ h^3,
    c ~ h) stays at the default patient's level for larger patients (cad/strength.py), whole mm."""
    return max(hw.BRIDGE_H, math.ceil(hw.BRIDGE_H * math.sqrt(rec.radii.robot_platform / REF_PLATFORM_R_MM)))


def platform_ring_t(rec):
    """Platform ring thickness: PLATFORM_RING_T scaled the same way (moment ~ arc length ~ r)."""
    return max(hw.PLATFORM_RING_T, math.ceil(hw.PLATFORM_RING_T * math.sqrt(rec.radii.robot_platform / REF_PLATFORM_R_MM)))


def stack(rec):
    pz = rec.platform_z_mm
    sole_bot = pz - hw.SOLE_T
    slider_bot = sole_bot - hw.SLIDER_T
    bridge_bot = slider_bot - bridge_height(rec)
    return Stack(pz, sole_bot, slider_bot, bridge_bot, bridge_bot, pz - bridge_bot)


POST_WALL_MM = 3.5  # wall round the post's counterbores: the post is bent across its layers (cad/strength.py, interlayer)
POST_BOSS_R = hw.M4.counterbore_d / 2 + POST_WALL_MM
POST_CLAMP_MM = 10.0  # post material under the counterbores (clamped by the bolts), at most
ARC_T = hw.PLATE_T  # the Turmell-Meter's marker arc thickness: an arc's end hangs on a post bolt under the ring


def table_clamp_mm(size, head, under_mm, most_mm):
    """Part material under a counterbored head (mm, whole half millimetres): ``most_mm`` or less, so that the
    grip (it + ``under_mm`` of other parts) stays within the longest screw of the head's standard
    (joints.max_grip_mm: washer and hex nut; issue 27 item 9: no M4 x 45 / 60 ISO 4762 screw exists)."""
    from .. import joints as J

    return min(most_mm, math.floor(2.0 * (J.max_grip_mm(size, head) - under_mm)) / 2.0)


def post_clamp_mm(rec):
    """The anchor post's material under its counterbores: POST_CLAMP_MM, less where the post bolts that also
    hold a marker arc (ring + arc under the post) would need an M4 longer than ISO 4762 makes (40 mm)."""
    return table_clamp_mm("M4", "socket", platform_ring_t(rec) + ARC_T, POST_CLAMP_MM)


def chord(r, ang_deg):
    return 2.0 * r * math.sin(math.radians(ang_deg) / 2.0)


def ring_step_deg(r):
    """Hole step of a reconfigurable ring of radius r (:func:`designtool.mechanism.synthesis.ring_step_deg`
    with this house's M4 clearance hole and minimum wall)."""
    return synthesis.ring_step_deg(r, synthesis.RING_HOLE_STEP_DEG, hw.M4.clearance_d + hw.MIN_WALL_MM)


REF_CABLE = "steel-7x7-3/64"  # the cable an anchor post's mouth is sized for when the design's has no bend figure (or no
# actuation): the default choice (cables.csv), and the largest tread radius of the 3/64 in rows (parts.fairlead)


def post_steps(r, step, hole_d):
    """Hole steps from a post's (or eyelet's) cable hole to each of its two bolts: the fewest that
    keep the walls (part: counterbore to its widest hole about the cable, ``hole_d``: the anchor post's
    mouth, ``fairlead.post_mouth_d``, or the eyelet's Bowden socket; ring: M4 hole to M4 hole)."""
    need = max(hw.M4.counterbore_d / 2 + hole_d / 2, hw.M4.clearance_d) + hw.MIN_WALL_MM
    for n in range(1, 9):
        if chord(r, n * step) >= need:
            return n
    raise ValueError(f"ring radius {r:.1f} mm is too small for an anchor post (its widest hole {hole_d:.1f} mm)")


def nearest_position(angle_deg, step=synthesis.RING_HOLE_STEP_DEG):
    """(hole angle, residual) on a reconfigurable ring's scale of ``step`` deg."""
    n = int(round(360.0 / step))
    k = int(round((angle_deg % 360.0) / step)) % n
    return k * step, ((angle_deg - k * step + 180.0) % 360.0) - 180.0


def ring_radius(rec, ring):
    return rec.radii.robot_platform if ring == "platform" else rec.radii.robot_base


def post_angles(rec, config, ring="platform"):
    """Angles (about the pivot) of the four cable holes of the posts / eyelets in a configuration."""
    key = "platform_angle_about_pivot_deg" if ring == "platform" else "base_angle_about_pivot_deg"
    a = [getattr(x, key) for x in rec.anchors]
    step = ring_step_deg(ring_radius(rec, ring))
    return [nearest_position(v, step)[0] for v in a] if config == "reconfigurable" else a


def footprint(r, a_deg, hole_d):
    """Cable hole and the two bolt centres of a post or eyelet whose cable hole is at angle a on radius r (``hole_d``:
    the part's widest hole about the cable, which its counterbores keep the wall to: :func:`post_steps`)."""
    step = ring_step_deg(r)
    d = post_steps(r, step, hole_d) * step
    return g.polar((0, 0), r, a_deg), g.polar((0, 0), r, a_deg - d), g.polar((0, 0), r, a_deg + d)


EYELET_WALL_MM = hw.MIN_WALL_MM + 0.5  # wall round a base eyelet's counterbores: it carries the Bowden housing's thrust into the
# ring (compression, not the post's bending), so the printable minimum and a half millimetre for the facets; kept slim so
# that a meter mount's M8 washer clears an eyelet stepped out to 2 hole steps (at 1280 mm: 0.7 mm)
EYELET_BOSS_R = hw.M4.counterbore_d / 2 + EYELET_WALL_MM
EYELET_HOLE_D = hw.BOWDEN_HOLE_D  # a base eyelet's widest hole about the cable: the Bowden socket, beside its counterbores


def eyelet_footprint(r, a_deg):
    """Cable hole and the two bolt centres of a base eyelet (:func:`footprint` keeping the wall from its
    counterbores to its Bowden socket, :data:`EYELET_HOLE_D`: 2 hole steps below about 1390 mm of stature)."""
    return footprint(r, a_deg, EYELET_HOLE_D)


def bridge_bolt_angles(r):
    """Ring holes used by the bridge: 0 and 180 deg (one M4 at each end, 2 r apart: no pivot)."""
    return (0.0, 180.0)


def bridge_width(rec):
    """Bridge width (the beam of cad/strength.py)."""
    return hw.BRIDGE_W


def bridge_bolts(r):
    return [g.hole(f"bridge bolt {a:g}", g.polar((0, 0), r, a), hw.M4.clearance_d) for a in bridge_bolt_angles(r)]


SPLICE_BAR_END_R = hw.M4.nut_s / 2 + 4.0  # splice bar boss radius about each of its screws
SPLICE_KEEP_MM = SPLICE_BAR_END_R + 1.5 - hw.M4.clearance_d / 2  # splice hole to another part's feature: the bar (a hull of
# its bosses, whose straight sides dip inside a curved ring) clears it
SPLICE_NUT_KEEP_MM = hw.M4.washer_d2 / 2 + 0.5 - hw.M4.clearance_d / 2  # splice hole to a boss its washer and nut must clear


def RING_JOINT(r, half_width, pocket=False):
    """Two splice bolts per side of a cut, one on each side of the ring's centre line (radial pair);
    ``pocket``: the bolts have pockets in the ring (sunk heads, nut traps), put midway between the
    walls they need to the edges and to each other."""
    d = (half_width - 1.0) / 2 if pocket else half_width / 2
    return ((r - d, hw.SPLICE_GAPS_MM[0]), (r + d, hw.SPLICE_GAPS_MM[0]))


CABLE_CLEARANCE_MM = 2.0  # a cable keeps this far from every part and screw but its own post and guide
CABLE_GRID_N = 5  # ROM grid of the cable-path check (n x n poses; cad.assembly.cable_paths)


def cable_ends(rec, config):
    """(4, 3) base and platform anchor points (shank frame, neutral pose) of one configuration: the
    design's, or on a reconfigurable ring the holes the posts and eyelets stand on."""
    base = np.array([a.base for a in rec.anchors], float)
    plat = np.array([a.platform for a in rec.anchors], float)
    if config == "reconfigurable":
        for ring, pts, r, piv in (("platform", plat, rec.radii.robot_platform, rec.pivot_platform),
                                  ("base", base, rec.radii.robot_base, rec.pivot_base)):
            for i, ang in enumerate(post_angles(rec, config, ring)):
                pts[i, :2] = np.asarray(piv[:2], float) + [r * math.cos(math.radians(ang)), r * math.sin(math.radians(ang))]
    return base, plat
