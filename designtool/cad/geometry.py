"""Solid primitives (manifold3d), 2D cut features with their wall constraints, and the bed split."""
from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import math
import os

import manifold3d as m3
import numpy as np

from . import hardware as hw

PARALLEL_BOOLEANS_ENV = "DESIGNTOOL_PARALLEL_BOOLEANS"  # "1": leave manifold3d's thread pool at its default size


def _serial_booleans():
    """Size manifold3d's oneTBB pool to one thread, before its first boolean in this process.

    oneTBB sizes its pool, at its first use, from the CPU affinity mask of the process (on Linux: of its
    main thread, ``sched_getaffinity(getpid())``); that mask and the calling thread's (the first
    boolean may run on another thread: a Dask worker's task thread) are narrowed to one CPU for a tiny
    boolean and restored at once, so the process still runs on every CPU. Measured on the default build (docs/batch.md): the same wall time as the default pool, 20 %
    less CPU (the pool's threads spin), and a Dask worker with one thread then uses one core, as
    Dask's own defaults do for OpenMP / BLAS pools. Returns False (default pool) on a system without
    affinity masks or with ``DESIGNTOOL_PARALLEL_BOOLEANS=1``. No effect if manifold3d ran a boolean
    before this module was imported (the pool is sized then)."""
    if os.environ.get(PARALLEL_BOOLEANS_ENV) == "1" or not hasattr(os, "sched_setaffinity"):
        return False
    ids = (0, os.getpid())  # this thread, the main thread (the same when called on it)
    masks = [os.sched_getaffinity(i) for i in ids]
    try:
        for i in ids:
            os.sched_setaffinity(i, {min(masks[0])})
    except OSError:
        for i, m in zip(ids, masks):
            os.sched_setaffinity(i, m)
        return False
    try:
        (m3.Manifold.cube([1.0, 1.0, 1.0]) - m3.Manifold.cube([1.0, 1.0, 1.0]).translate([0.5, 0.5, 0.5])).num_tri()
    finally:
        for i, m in zip(ids, masks):
            os.sched_setaffinity(i, m)
    return True


SERIAL_BOOLEANS = _serial_booleans()


def cylinder(r, h, xy=(0.0, 0.0), z0=0.0, segments=hw.SEGMENTS_SMALL):
    return m3.Manifold.cylinder(h, r, r, segments).translate([float(xy[0]), float(xy[1]), float(z0)])


def stadium_2d(p0, p1, r, segments=hw.SEGMENTS_SMALL):
    a = m3.CrossSection.circle(r, segments).translate([float(p0[0]), float(p0[1])])
    if all(abs(float(u) - float(v)) <= 1e-8 + 1e-5 * abs(float(v)) for u, v in zip(p0, p1)):  # np.allclose, without its overhead
        return a
    b = m3.CrossSection.circle(r, segments).translate([float(p1[0]), float(p1[1])])
    return m3.CrossSection.batch_hull([a, b])


_NO_SOLIDS = contextvars.ContextVar("designtool_no_solids", default=False)


@contextlib.contextmanager
def no_solids():
    """Within: every :func:`prism` is the empty solid (``manifold3d.Manifold()``, no extrusion), so that the
    part builders run for their 2D features and checks only (``PartSpec.violations``, ``cuts``, ``profile``):
    the optimiser's parts screen (``batch.parts_screen``). The solids made within are not the parts."""
    token = _NO_SOLIDS.set(True)
    try:
        yield
    finally:
        _NO_SOLIDS.reset(token)


def solids_off():
    """True within :func:`no_solids`."""
    return _NO_SOLIDS.get()


def prism(cs, h, z0=0.0):
    if _NO_SOLIDS.get():
        return m3.Manifold()
    return m3.Manifold.extrude(cs, h).translate([0.0, 0.0, float(z0)])


def annulus_2d(centre, r_in, r_out):
    outer = m3.CrossSection.circle(r_out, hw.SEGMENTS_LARGE)
    inner = m3.CrossSection.circle(r_in, hw.SEGMENTS_LARGE)
    return (outer - inner).translate([float(centre[0]), float(centre[1])])


def box(lo, hi):
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    return m3.Manifold.cube((hi - lo).tolist()).translate(lo.tolist())


def polar(centre, r, ang_deg):
    a = math.radians(ang_deg)
    return np.array([centre[0] + r * math.cos(a), centre[1] + r * math.sin(a)])


# seven-segment strokes for engraved scale numbers (no font dependency)
_SEG = {"0": "abcdef", "1": "bc", "2": "abged", "3": "abgcd", "4": "fgbc", "5": "afgcd", "6": "afgedc",
        "7": "abc", "8": "abcdefg", "9": "abcdfg", "-": "g"}


def seven_segment(text, height, stroke=hw.ENGRAVE_STROKE):
    """2D strokes of ``text`` in seven-segment style, centred at the origin, baseline along x (an engraving:
    empty within :func:`no_solids`)."""
    if _NO_SOLIDS.get():
        return m3.CrossSection()
    w = 0.6 * height
    gap = 0.45 * height
    pieces = []
    x0 = -(len(text) * (w + gap) - gap) / 2
    for k, ch in enumerate(text):
        ox = x0 + k * (w + gap)
        h2 = height / 2
        segs = {"a": ((0, height), (w, height)), "b": ((w, h2), (w, height)), "c": ((w, 0), (w, h2)),
                "d": ((0, 0), (w, 0)), "e": ((0, 0), (0, h2)), "f": ((0, h2), (0, height)), "g": ((0, h2), (w, h2))}
        for s in _SEG.get(ch, ""):
            (ax, ay), (bx, by) = segs[s]
            pieces.append(stadium_2d((ox + ax, ay - h2), (ox + bx, by - h2), stroke / 2, 8))
    return m3.CrossSection.batch_boolean(pieces, m3.OpType.Add) if pieces else None


@dataclasses.dataclass(frozen=True)
class Cut:
    """A through (or blind) 2D cut, a stadium from p0 to p1 of radius r; the unit of the wall checks.
    ``keep_mm`` is the wall a split or a splice bolt must leave to it (cable holes: 2 walls)."""

    name: str
    p0: tuple
    p1: tuple
    r: float
    keep_mm: float = hw.MIN_WALL_MM

    def solid(self, z0, h):
        return prism(stadium_2d(self.p0, self.p1, self.r), h, z0)


def cuts_2d(cuts):
    """Union of the 2D stadiums of ``cuts`` (Clipper2: the through holes of a plate in one shape)."""
    return m3.CrossSection.batch_boolean([stadium_2d(c.p0, c.p1, c.r) for c in cuts], m3.OpType.Add)


def hole(name, p, d, keep_mm=hw.MIN_WALL_MM):
    """A round through hole of diameter ``d`` at ``p`` as a :class:`Cut`."""
    p = (float(p[0]), float(p[1]))
    return Cut(name, p, p, d / 2, keep_mm)


def hex_prism(centre, s, h, z0=0.0, angle_deg=0.0):
    """Hexagonal pocket (nut trap) of width across flats ``s``."""
    r = s / math.sqrt(3.0)
    pts = [tuple(polar(centre, r, angle_deg + 30.0 + 60.0 * k)) for k in range(6)]
    return prism(m3.CrossSection([pts]), h, z0)


def nut_traps(points, fastener, depth, z0=-1.0, angle_deg=0.0):
    """Union of hex nut traps (ISO 4032 nut + fit) at ``points``, from ``z0`` up to ``depth``."""
    return m3.Manifold.batch_boolean([hex_prism(p, fastener.nut_trap_s, depth - z0, z0, angle_deg) for p in points],
                                     m3.OpType.Add)


def counterbores(points, d, depth, top_z):
    """Union of counterbores of diameter ``d``, ``depth`` deep below ``top_z``."""
    return m3.Manifold.batch_boolean([cylinder(d / 2, depth + 1.0, p, top_z - depth) for p in points], m3.OpType.Add)


def _point_seg_range(c, p0, p1):
    """(min, max) distance from point c to the segment p0-p1."""
    c, p0, p1 = (np.asarray(v, float) for v in (c, p0, p1))
    d = p1 - p0
    t = 0.0 if d @ d == 0 else float(np.clip((c - p0) @ d / (d @ d), 0, 1))
    return float(np.linalg.norm(p0 + t * d - c)), float(max(np.linalg.norm(p0 - c), np.linalg.norm(p1 - c)))


def annulus_violations(part, cuts, centre, r_in, r_out, min_wall=hw.MIN_WALL_MM):
    """Every wall under ``min_wall``: between cuts, and from a cut to the ring's edges."""
    out = []
    for c in cuts:
        dmin, dmax = _point_seg_range(centre, c.p0, c.p1)
        if dmin - c.r - r_in < min_wall - 1e-9:
            out.append(f"{part}: {c.name} leaves {dmin - c.r - r_in:.2f} mm to the inner edge (min {min_wall} mm)")
        if r_out - (dmax + c.r) < min_wall - 1e-9:
            out.append(f"{part}: {c.name} leaves {r_out - dmax - c.r:.2f} mm to the outer edge (min {min_wall} mm)")
    out += pair_violations(part, cuts, min_wall)
    return out


def _walls(a_cuts, b_cuts):
    """(len(a), len(b)) walls between two lists of cuts (vectorized segment distances)."""
    from ..core.geometry import segment_distance

    if not a_cuts or not b_cuts:
        return np.zeros((len(a_cuts), len(b_cuts)))
    P = lambda cs, k: np.array([[getattr(c, k)[0], getattr(c, k)[1], 0.0] for c in cs])  # noqa: E731
    d = segment_distance(P(a_cuts, "p0")[:, None], P(a_cuts, "p1")[:, None], P(b_cuts, "p0")[None], P(b_cuts, "p1")[None])
    return d - np.array([c.r for c in a_cuts])[:, None] - np.array([c.r for c in b_cuts])[None]


def pair_violations(part, cuts, min_wall=hw.MIN_WALL_MM):
    out = []
    W = _walls(cuts, cuts)
    for i, j in zip(*np.nonzero(np.triu(W < min_wall - 1e-9, 1))):
        a, b, wall = cuts[i], cuts[j], W[i, j]
        what = "overlap" if wall < 0 else f"leave a {wall:.2f} mm wall"
        out.append(f"{part}: {a.name} and {b.name} {what} (min wall {min_wall} mm)")
    return out


# -- bed split -------------------------------------------------------------------------------
def _wedge(centre, a0, a1, big):
    """2D sector from angle a0 to a1 (deg, a1 > a0) about centre, radius ``big``."""
    n = max(2, int(math.ceil((a1 - a0) / 5.0)))
    pts = [tuple(centre)] + [tuple(polar(centre, big, a0 + (a1 - a0) * k / n)) for k in range(n + 1)]
    return m3.CrossSection([pts])


def splice_holes(centre, angle_deg, joint, name="splice"):
    """Bolt holes of one butt joint at ``angle_deg``: ``joint`` is a tuple of (radius, distance
    from the cut) pairs, each used on both sides of the cut (so two pairs = two bolts per side)."""
    return [hole(f"{name} bolt at {angle_deg:.1f}{'+' if sgn > 0 else '-'}{gap:g}@r{rj:.0f}",
                 polar(centre, rj, angle_deg + sgn * dd), hw.M4.clearance_d) for rj, gap, sgn, dd in _splice_bolts(joint)]


def _splice_bolts(joint):
    """[(radius, gap, side -1 / +1, angle from the cut in deg)] of one butt joint's bolts, in :func:`splice_holes`'
    order: the one home of their places (the split plans' vectorized wall test reads it too)."""
    return [(rj, gap, sgn, math.degrees(gap / rj)) for rj, gap in joint for sgn in (-1, 1)]


def split_plan(centre, k, cuts, joint, r_in, r_out, start_candidates, through_ok=(), min_wall=hw.MIN_WALL_MM, keepouts=(),
               joint_d=None):
    """First start angle whose k radial cuts clear every feature by its ``keep_mm`` (or pass through
    the centre of a hole listed in ``through_ok``) and whose splice bolts (:func:`splice_holes`)
    keep the walls (``keep_mm`` of each feature, so cable holes stay 2 walls away). ``keepouts``:
    other parts' features on the ring's faces, kept clear the same way by the cuts where they cross
    the ring (``r_in`` - 1 .. ``r_out`` + 1) and by the splice bolts (their walls measured at
    ``joint_d`` when given: the widest pocket at a splice hole). Returns ``(start, joint_cuts)``
    or None. The ray-feature distances are evaluated for a chunk of candidates at a time
    (vectorized), in order, so the first good start is the same as over all."""
    from ..core.geometry import segment_distance

    feats = list(cuts) + list(keepouts)
    c = np.array([centre[0], centre[1], 0.0])
    q0 = np.array([[x.p0[0], x.p0[1], 0.0] for x in feats])
    q1 = np.array([[x.p1[0], x.p1[1], 0.0] for x in feats])
    rad = np.array([x.r for x in feats])
    keep = np.array([max(x.keep_mm, min_wall) for x in feats])
    thr = np.array([x.name in through_ok for x in cuts] + [False] * len(keepouts))
    # a part's own features are kept from the whole ray, the keep-outs from where it crosses the ring
    r0 = np.array([0.0] * len(cuts) + [max(r_in - 1.0, 0.0)] * len(keepouts))
    r1 = np.array([2000.0] * len(cuts) + [r_out + 1.0] * len(keepouts))
    cand = np.asarray(start_candidates, float)
    for lo in range(0, len(cand), _PLAN_CHUNK):  # in order, a chunk at a time: the first good start is usually early
        starts = cand[lo:lo + _PLAN_CHUNK]
        ang = np.radians(starts[:, None] + 360.0 * np.arange(k)[None, :] / k)  # (S, k)
        u = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], -1)[:, :, None, :]  # (S, k, 1, 3)
        d = segment_distance(c + r0[None, None, :, None] * u, c + r1[None, None, :, None] * u, q0[None, None], q1[None, None])
        ok = np.all(((d - rad) >= keep - 1e-9) | (thr & (d < 1e-6)), axis=(1, 2))
        idx = np.flatnonzero(ok)
        if idx.size > 1:  # the splice bolts' walls of every such start at once: a prefilter, 1e-6 looser than the
            idx = idx[_splice_walls_ok(centre, starts[idx], k, joint, joint_d, q0, q1, rad, keep - 1e-6)]  # check below
        for i in idx:
            start = float(starts[i])
            joints = [h for j in range(k) for h in splice_holes(centre, start + 360.0 * j / k, joint)]
            wide = joints if joint_d is None else [dataclasses.replace(h, r=joint_d / 2) for h in joints]
            # the vectorized wall check first: it is the one that fails (the others are loops over the holes)
            if np.any(_walls(wide, feats) < keep[None, :] - 1e-9):
                continue
            if annulus_violations("split", wide, centre, r_in, r_out, min_wall) or pair_violations("split", wide, min_wall):
                continue
            return start, joints
    return None


_PLAN_CHUNK = 48  # start candidates whose ray distances are evaluated in one vectorized call


def _splice_walls_ok(centre, starts, k, joint, joint_d, q0, q1, rad, keep):
    """(S,) for each start, every splice bolt of :func:`splice_holes` (its k cuts; radius ``joint_d`` / 2 when
    given, else the M4 clearance hole's) keeps ``keep`` from every feature (segments ``q0``-``q1`` of radius
    ``rad``): the wall test of :func:`split_plan` for all starts in one vectorized call."""
    from ..core.geometry import segment_distance

    r_h = (hw.M4.clearance_d if joint_d is None else joint_d) / 2
    pts = []
    for j in range(k):
        for rj, _, sgn, dd in _splice_bolts(joint):
            a = np.radians(starts + 360.0 * j / k + sgn * dd)
            pts.append(np.stack([centre[0] + rj * np.cos(a), centre[1] + rj * np.sin(a), np.zeros_like(a)], -1))
    P = np.stack(pts, 1)[:, :, None, :]  # (S, H, 1, 3)
    d = segment_distance(P, P, q0[None, None], q1[None, None]) - r_h - rad
    return np.all(d >= keep, axis=(1, 2))


def split_sectors(solid, centre, k, start_deg, joint_cuts=()):
    """Split ``solid`` into ``k`` angular sectors about ``centre`` by radial cuts (butt joints);
    ``joint_cuts`` are drilled first (splice-bar bolt holes beside each cut). In 3D: for a part
    without a 2D profile (every shipped ring has one: :func:`split_profile`), and the reference the
    tests and the benchmark's earlier paths compare the 2D split with."""
    bb = solid.bounding_box()
    z0, h = bb[2] - 1.0, bb[5] - bb[2] + 2.0
    if joint_cuts:
        solid = solid - m3.Manifold.batch_boolean([c.solid(z0, h) for c in joint_cuts], m3.OpType.Add)
    return [solid ^ prism(w, h, z0) for w in sector_wedges(centre, k, start_deg)]


def cut_angles(k, start_deg):
    """The k cut angles (deg) of a split: ``start_deg`` + 360 j / k (equal sectors), or ``start_deg`` itself
    when it is a tuple of k increasing angles less than 360 deg apart (unequal sectors: :func:`split_plan_unequal`)."""
    if isinstance(start_deg, (tuple, list)):
        return [float(a) for a in start_deg]
    return [start_deg + 360.0 * j / k for j in range(k)]


def sector_bounds(k, start_deg):
    """[(a0, a1)] deg of the k sectors of a split (a1 > a0; the last ends at the first cut + 360)."""
    a = cut_angles(k, start_deg)
    if isinstance(start_deg, (tuple, list)):
        return [(a[i], a[i + 1] if i + 1 < k else a[0] + 360.0) for i in range(k)]
    return [(start_deg + 360.0 * i / k, start_deg + 360.0 * (i + 1) / k) for i in range(k)]


def sector_wedges(centre, k, start_deg, widen_deg=0.0):
    """The 2D wedges (radius 2 m) of the ``k`` sectors of a split (``widen_deg`` more on each side)."""
    return [_wedge(centre, a0 - widen_deg, a1 + widen_deg, 2000.0) for a0, a1 in sector_bounds(k, start_deg)]


def stack_solid(layers):
    """The union of a stack of prisms ``layers = ((CrossSection, z0, h), ...)``: the first (the base)
    extruded, each further non-empty layer's extrusion united with it."""
    (cs, z0, h), *up = layers
    solid = prism(cs, h, z0)
    for cs, z0, h in up:
        if not cs.is_empty():
            solid = solid + prism(cs, h, z0)
    return solid


def sink_shape(kind, size, p, centre):
    """2D pocket at a joint hole ``p``: a circle of diameter ``size`` ("circle", a counterbore) or a
    hexagon ``size`` across flats ("hex", a nut trap) with a corner at the hole's polar angle about
    ``centre`` + 30 deg."""
    if kind == "circle":
        return stadium_2d(p, p, size / 2)
    a = math.degrees(math.atan2(p[1] - centre[1], p[0] - centre[0]))
    r = size / math.sqrt(3.0)
    return m3.CrossSection([[tuple(polar(p, r, a + 30.0 + 60.0 * k)) for k in range(6)]])


def split_profile(layers, centre, k, start_deg, joint_cuts=(), sinks=()):
    """:func:`split_sectors` of a stack of prisms (:func:`stack_solid`) done in 2D: the joint holes
    are cut from every layer and each sector is the stack of layer ^ wedge (Clipper2; the union with
    the raised layers is the only 3D boolean). The same solids as splitting the stack in 3D.
    ``sinks``: ((layer index, kind, size), ...) pockets at the joint holes cut from that layer
    (:func:`sink_shape`: sunk heads, nut traps)."""
    if joint_cuts:
        holes = cuts_2d(joint_cuts)
        layers = [(cs - holes, z0, h) for cs, z0, h in layers]
        for li, kind, size in sinks:
            cs, z0, h = layers[li]
            pockets = m3.CrossSection.batch_boolean([sink_shape(kind, size, c.p0, centre) for c in joint_cuts], m3.OpType.Add)
            layers[li] = (cs - pockets, z0, h)
    return [stack_solid([(cs ^ w, z0, h) for cs, z0, h in layers]) for w in sector_wedges(centre, k, start_deg)]


def splice_bar(joint, centre_r, style="trap", t=hw.PLATE_T):
    """Splice bar of one butt joint (the cut along +x at angle 0 about the origin, bar frame =
    ring frame), ``t`` thick: the hull of the bolt bosses and M4 clearance holes, with ISO 4032 nut traps from
    its free face z = 0 (``style`` "trap": the heads sit on the ring), ISO 7380 button-head
    counterbores there ("counterbore": the nuts sit on the ring) or nothing ("plain": heads on the
    bar, nuts in the ring)."""
    pts = [h.p0 for h in splice_holes((0.0, 0.0), 0.0, joint)]
    r_end = hw.M4.nut_s / 2 + 4.0
    bar = prism(m3.CrossSection.batch_hull([m3.CrossSection.circle(r_end, 32).translate(list(p)) for p in pts]), t)
    holes = m3.Manifold.batch_boolean([cylinder(hw.M4.clearance_d / 2, t + 2, p, -1.0) for p in pts], m3.OpType.Add)
    if style == "plain":
        return bar - holes
    if style == "counterbore":
        cb = m3.Manifold.batch_boolean([cylinder(hw.M4.button_d / 2 + hw.FIT_MM, hw.M4.button_h + hw.FIT_MM + 1.0, p, -1.0) for p in pts],
                                       m3.OpType.Add)
        return bar - holes - cb
    return bar - holes - nut_traps(pts, hw.M4, hw.M4.nut_m + hw.FIT_MM)


def to_trimesh(solid, simplify_mm=1e-3):
    """Mesh of a solid as a slicer will read its STL: edges shorter than ``simplify_mm`` collapsed
    by manifold3d (keeps it manifold), then vertices merged by trimesh (as an STL loader does)."""
    return mesh_and_solid(solid, simplify_mm)[0]


def mesh_and_solid(solid, simplify_mm=1e-3):
    """:func:`to_trimesh` and the simplified manifold it was read from (vertex for vertex), so that
    ray casts need not rebuild a manifold from the mesh."""
    import trimesh

    simple = solid.simplify(simplify_mm)
    mesh = simple.to_mesh()
    tm = trimesh.Trimesh(np.asarray(mesh.vert_properties[:, :3], float), np.asarray(mesh.tri_verts, np.int64), process=True)
    return tm, simple


def walls(a_cuts, b_cuts):
    """The (len(a), len(b)) walls between two lists of cuts (mm; negative where they overlap)."""
    return _walls(list(a_cuts), list(b_cuts))


def min_walls(a_cuts, b_cuts):
    """The thinnest wall from each cut of ``a_cuts`` to any of ``b_cuts`` (mm; inf when ``b_cuts`` is empty)."""
    return walls(a_cuts, b_cuts).min(1, initial=np.inf)


def cross_violations(part, a_cuts, b_cuts, min_wall=hw.MIN_WALL_MM):
    """Walls under ``min_wall`` between each cut of ``a_cuts`` and each of ``b_cuts`` (not within a list)."""
    W = _walls(list(a_cuts), list(b_cuts))
    return [f"{part}: {a_cuts[i].name} and {b_cuts[j].name} {'overlap' if W[i, j] < 0 else f'leave a {W[i, j]:.2f} mm wall'} "
            f"(min wall {min_wall} mm)" for i, j in zip(*np.nonzero(W < min_wall - 1e-9))]
