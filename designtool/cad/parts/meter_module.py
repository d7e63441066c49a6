"""The Turmell-Meter's sensor module in plan (issue 28; docs/meter.md, "The module" and "The layout"): the one
home of its outline, made from the bought sensor's drawing (:mod:`designtool.cad.sensor_drawings`). The same
figures build the printed part (``parts.meter.sensor_module``), choose the meter's layout from the cable
geometry (``parts.meter.meter_layout``: the module angles and turns that keep the cables farthest from it) and
feed the optimiser's cable screen (``cad.cable_screen``).

Module frame: the module centre at the origin, exit k on the module radius at 120 k deg, z = 0 the floor's
underside (the wire exits' plane). A module at angle ``a`` about the shank axis with turn ``s`` stands with its
centre at the sensor base radius on that angle, its frame turned by a + 180 + s (exit 1 toward the shank axis at
s = 0)."""
from __future__ import annotations

import dataclasses
import functools
import math

import manifold3d as m3
import numpy as np

from .. import geometry as g
from .. import hardware as hw
from .. import sensor_drawings as SD

SENSOR = SD.WS31C
POCKET_CLEAR_MM = 0.5  # clearance round the housing's outline, per side
POCKET_WALL_MM = 2.0  # the pockets' walls
MODULE_FLOOR_MM = SENSOR.nozzle_mm  # the floor the sensors stand on: the wire exit's boss runs through it
MODULE_TOP_CLEAR_MM = 1.0  # over the housings' tops
MODULE_DEPTH_MM = MODULE_FLOOR_MM + SENSOR.height_mm + MODULE_TOP_CLEAR_MM  # floor underside to the column's top
COLUMN_SCREW_R = 7.0  # the three M4 screws about the module centre
COLUMN_R = 12.0  # the central column that carries them (clear of the pockets: their inner faces at the module
# radius - the exit's depth from the back face)
TURNS_DEG = tuple(float(s) for s in np.arange(0.0, 120.0, 5.0))  # the module turns the layout tries (3-fold: 0..120)


@dataclasses.dataclass(frozen=True)
class ModulePlan:
    """A sensor module's plan (module frame) for a module radius and the chosen sensor's wire exit ``exit_u_mm``
    (the drawing's "Dimension X" of its range)."""

    module_radius_mm: float
    exit_u_mm: float

    def seat(self, k):
        """(origin, e_u, e_v) of sensor ``k`` (origin the housing's corner u = v = 0): its wire exit on exit ``k``,
        its width along the tangent there (the housings in a pinwheel round the column), its back face inward."""
        th = math.radians(120.0 * k)
        e = self.module_radius_mm * np.array([math.cos(th), math.sin(th)])
        eu, ev = np.array([-math.sin(th), math.cos(th)]), np.array([math.cos(th), math.sin(th)])
        return e - self.exit_u_mm * eu - SENSOR.exit_v_mm * ev, eu, ev

    def seat_point(self, k, u, v):
        o, eu, ev = self.seat(k)
        return o + u * eu + v * ev

    def rect(self, k, grow):
        """(4, 2) corners (counter-clockwise) of sensor ``k``'s housing outline grown by ``grow`` per side."""
        o, eu, ev = self.seat(k)
        W, D = SENSOR.width_mm, SENSOR.depth_mm
        pts = np.array([o + a * eu + b * ev for a, b in ((-grow, -grow), (W + grow, -grow), (W + grow, D + grow), (-grow, D + grow))])
        return pts if _area(pts) > 0 else pts[::-1]

    def pockets(self):
        return [_cs(self.rect(k, POCKET_CLEAR_MM)) for k in range(3)]

    def outer(self):
        return [_cs(self.rect(k, POCKET_CLEAR_MM + POCKET_WALL_MM)) for k in range(3)]

    def column(self):
        return m3.CrossSection.circle(COLUMN_R, hw.SEGMENTS_LARGE)

    def floor(self):
        """The floor's outline: the hull of the pockets' walls and the column."""
        return m3.CrossSection.batch_hull(self.outer() + [self.column()])

    @functools.cached_property
    def layers(self):
        """((z0, z1, (polygon, ...)), ...) of the module's solid in plan, each polygon convex (n, 2): the floor
        (its hull) from z = 0 to the floor's top, then the pockets' walls (each pocket's outer outline: the
        housing fills the pocket) and the column to the module's top: the part's own outlines (the column's
        circumscribed)."""
        floor = tuple(np.asarray(p, float) for p in self.floor().to_polygons())
        walls = tuple(self.rect(k, POCKET_CLEAR_MM + POCKET_WALL_MM) for k in range(3))
        n = 16  # the column (the part's 128-gon) as the 16-gon round it: never closer to a cable than the part
        a = np.radians(np.arange(n) * 360.0 / n)
        column = (COLUMN_R / math.cos(math.pi / n) * np.stack([np.cos(a), np.sin(a)], -1),)
        return ((0.0, MODULE_FLOOR_MM, floor), (MODULE_FLOOR_MM, MODULE_DEPTH_MM, walls + column))

    def plan_radius(self):
        """The module's farthest point from its centre in plan (its pockets' walls)."""
        return max(float(np.linalg.norm(p, axis=1).max()) for _, _, polys in self.layers for p in polys)


@dataclasses.dataclass(frozen=True)
class SensorBaseShape:
    """The Turmell-Meter base's plan (shank frame, about the shank axis): the ring band, the three module
    pads and the four M8 mount tabs (stadiums from the mount out to the band): the one home of its outline,
    for the part (``meter.sensor_base``) and the optimiser's cable screen (``cad.cable_screen.cable_screen``)."""

    band: tuple  # (r_in, r_out) mm
    pad_centres: np.ndarray  # (3, 2)
    pad_r: float
    mounts: tuple  # ((name, xy), ...) the M8 mounts
    tab_ends: tuple  # (xy on the band, ...) the other end of each mount's tab
    tab_r: float

    def outline(self):
        return m3.CrossSection.batch_boolean([g.annulus_2d((0, 0), *self.band)] + [
            m3.CrossSection.circle(self.pad_r, hw.SEGMENTS_LARGE).translate([float(c[0]), float(c[1])]) for c in self.pad_centres] + [
            g.stadium_2d(p, q, self.tab_r, hw.SEGMENTS_LARGE) for (_, p), q in zip(self.mounts, self.tab_ends)], m3.OpType.Add)

    def distance(self, xy):
        """(n,) distance (mm) of points ``xy`` (n, 2) outside the outline (<= 0 inside): the band, pads and tabs
        as the exact primitives the outline unites (its polygons approximate the circles from inside)."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        r = np.hypot(xy[:, 0], xy[:, 1])
        d = np.maximum(self.band[0] - r, r - self.band[1])
        for c in self.pad_centres:
            d = np.minimum(d, np.hypot(*(xy - c).T) - self.pad_r)
        for (_, p), q in zip(self.mounts, self.tab_ends):
            p, q = np.asarray(p, float), np.asarray(q, float)
            u = np.clip(((xy - p) @ (q - p)) / max(float((q - p) @ (q - p)), 1e-12), 0.0, 1.0)
            d = np.minimum(d, np.hypot(*(xy - p - u[:, None] * (q - p)).T) - self.tab_r)
        return d


def sensor_screw(rec=None):
    """(length, engagement) of the ISO 4762 M2.5 screws from under the floor into the spacer nuts' threads."""
    return SD.engaged_screw(MODULE_FLOOR_MM, SENSOR.thread_depth_mm)


def sensor_screws_bought(rec):
    """The sensors' own bought screws of one module (``PartSpec.purchased``: outside the joint model, as the drums'):
    four ISO 4762 M2.5 per sensor (the drawing's 4 spacer-nut threads), three sensors a module; none when no stock
    length engages (the module's violation says so)."""
    L, e = sensor_screw(rec)
    if L is None:
        return ()
    return ((f"ISO 4762 socket head cap screw {SD.M2_5.name} x {L}", 3 * len(SENSOR.holes_uv_mm),
             f"{len(SENSOR.holes_uv_mm)} per draw-wire sensor, from under the module's {MODULE_FLOOR_MM:g} mm floor into its "
             f"spacer nuts ({SENSOR.thread} x {SENSOR.thread_depth_mm:g} deep: {e:g} mm engaged); ISO 4762 M2.5: dk "
             f"{SD.M2_5.head_d:g} mm, k {SD.M2_5.head_h:g} mm (cad/sensor_drawings.py)"),)


def _area(pts):
    x, y = pts[:, 0], pts[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _cs(pts):
    return m3.CrossSection([[tuple(map(float, q)) for q in pts]])


CENTRE_STEP_MM = 5.0  # the module centre radii the layout tries beyond the sensor base radius (docs/meter.md)


def centre_radii(rec):
    """The module centre radii the layout may choose (mm about the shank axis): the sensor base radius first, then
    outward by ``CENTRE_STEP_MM`` while the module's pad still spans the sensor base's band (its centre at most the
    pad radius less the band's half width outside the band's centre line; outward only: the leg and the foot are
    inside)."""
    rb = rec.radii.sensor_base
    reach = rec.radii.sensor_module + hw.MODULE_PAD_R_EXTRA - hw.SENSOR_RING_HALF_WIDTH
    return (rb,) + tuple(rb + CENTRE_STEP_MM * k for k in range(1, int(reach // CENTRE_STEP_MM) + 1))


def placement_2d(base_radius_mm, angle_deg, turn_deg):
    """(centre (2,), frame turn deg) of a module at ``angle_deg`` about the shank axis with turn ``turn_deg``."""
    a = math.radians(angle_deg)
    return np.array([base_radius_mm * math.cos(a), base_radius_mm * math.sin(a)]), angle_deg + 180.0 + turn_deg


def to_module_frame(xy, centre, turn_deg):
    """Points ``xy`` (..., 2) of the shank frame in a module's frame (centre, turn of :func:`placement_2d`)."""
    c, s = math.cos(math.radians(turn_deg)), math.sin(math.radians(turn_deg))
    d = np.asarray(xy, float) - centre
    return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], -1)


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _point_segment(X, A, B):
    d = B - A
    t = np.clip(np.sum((X - A) * d, -1) / np.maximum(np.sum(d * d, -1), 1e-12), 0.0, 1.0)
    return np.linalg.norm(X - A - t[..., None] * d, axis=-1)


def segment_distance(P, Q, V):
    """(...) distance (mm) in plan from the segments P-Q (..., 2) to the convex polygon V (m, 2); 0 where they
    meet (a segment end inside, or a crossing of an edge)."""
    E0, E1 = V, np.roll(V, -1, 0)
    Pe, Qe = np.asarray(P, float)[..., None, :], np.asarray(Q, float)[..., None, :]
    d = np.minimum(_point_segment(Pe, E0, E1).min(-1), _point_segment(Qe, E0, E1).min(-1))
    d = np.minimum(d, _point_segment(V, Pe, Qe).min(-1))
    c = _cross(E1 - E0, Pe - E0)
    inside = (c >= 0).all(-1) | (c <= 0).all(-1)
    o1, o2 = _cross(Qe - Pe, E0 - Pe), _cross(Qe - Pe, E1 - Pe)
    o3, o4 = c, _cross(E1 - E0, Qe - E0)
    crossing = ((o1 * o2 <= 0) & (o3 * o4 <= 0)).any(-1)
    return np.where(inside | crossing, 0.0, d)


def point_distance(X, V):
    """(...) distance (mm) in plan from points X (..., 2) to the convex polygon V (m, 2); 0 inside."""
    X = np.asarray(X, float)
    x, y = X[..., 0], X[..., 1]
    d = np.full(x.shape, np.inf)
    pos, neg = np.ones(x.shape, bool), np.ones(x.shape, bool)
    for (ax, ay), (bx, by) in zip(V, np.roll(V, -1, 0)):  # edge by edge: the points' arrays stay small
        ex, ey = bx - ax, by - ay
        px, py = x - ax, y - ay
        c = ex * py - ey * px
        pos &= c >= 0
        neg &= c <= 0
        t = np.clip((px * ex + py * ey) / max(ex * ex + ey * ey, 1e-12), 0.0, 1.0)
        d = np.minimum(d, np.hypot(px - t * ex, py - t * ey))
    return np.where(pos | neg, 0.0, d)


def cable_bands(base, tips, z_lo, z_hi):
    """(P, Q, inside) of the straight cables from ``base`` (3,) to ``tips`` (..., 3) between the heights ``z_lo``
    and ``z_hi``: the plan (..., 2) of each cable's part in that layer, and whether it reaches the layer."""
    base, tips = np.asarray(base, float), np.asarray(tips, float)
    dz = tips[..., 2] - base[2]
    dz = np.where(np.abs(dz) < 1e-9, 1e-9, dz)
    ua, ub = ((z - base[2]) / dz for z in (z_lo, z_hi))
    u0, u1 = np.minimum(ua, ub), np.maximum(ua, ub)
    inside = (u1 >= 0.0) & (u0 <= 1.0)
    u0, u1 = np.clip(u0, 0.0, 1.0), np.clip(u1, 0.0, 1.0)
    return base[:2] + u0[..., None] * (tips[..., :2] - base[:2]), base[:2] + u1[..., None] * (tips[..., :2] - base[:2]), inside


@dataclasses.dataclass(frozen=True)
class CableLayers:
    """The cables over a ROM grid (both ring configurations) cut by the module's layers (shank frame, plan):
    per layer the segments (P, Q), each one's cable (1..4) and the plan distance it needs from the module
    (the cable's radius + clearance over the cosine of its tilt: a tilted tube's section is an ellipse); and
    for the layout's search, the boundary of each cable's swept region in the layer (the hull of its
    segments) sampled every ``SAMPLE_MM`` at most, with the largest need of that cable."""

    segments: tuple  # ((P (N, 2), Q (N, 2), cable (N,), need_mm (N,)), ...) one per ModulePlan layer
    samples: tuple  # ((points (M, 2), cable (M,), need_mm (M,)), ...) one per layer

    @functools.cached_property
    def coarse(self):
        """Per layer (CableLayers of every ``COARSE_EVERY``-th sample, h): ``h`` the farthest any sample lies from the
        nearest coarse sample of its cable (mm): the bound of :func:`clearances_fast` ``best_only``."""
        from scipy.spatial import cKDTree

        sub, hs = [], []
        for X, cab, need in self.samples:
            keep = np.arange(0, len(X), COARSE_EVERY)
            if not len(X):
                sub.append((X, cab, need)), hs.append(0.0)
                continue
            off = np.stack([1e5 * cab, np.zeros(len(cab))], -1)  # the cables apart: the nearest is of the same cable
            h = float(cKDTree(X[keep] + off[keep]).query(X + off)[0].max())
            sub.append((X[keep], cab[keep], need[keep])), hs.append(h)
        return CableLayers((), tuple(sub)), tuple(hs)


SAMPLE_MM = 1.0
COARSE_EVERY = 4  # the coarse samples of the layout's bound (every 4th along the sweeps' boundaries)
FIELD_LIPSCHITZ = math.sqrt(2.0)  # the bilinear polar field's slope bound (mm/mm): 1 along rho, 1 across (chord <= arc)


def design_cable_layers(rec, n, rad, exit_z, obstacles=()):
    """:func:`cable_layers` of a design's cables (the anchors of both ring configurations, ``cad.assembly``'s
    cable ends) over the n x n ROM grid (default: the build's cable check's), reach ``rad`` (default: the
    cable's radius + the build's clearance), the wire exits' plane at ``exit_z``."""
    from ...core import chain
    from ...mechanism import synthesis
    from .common import CABLE_CLEARANCE_MM, CABLE_GRID_N, CONFIGS, cable_ends

    n = CABLE_GRID_N if n is None else n
    if rad is None:
        act = rec.actuation
        rad = (hw.CABLE_D_MM if act is None or act.cable_diameter_mm is None else act.cable_diameter_mm) / 2 + CABLE_CLEARANCE_MM
    t1, t2 = synthesis.rom_grid(rec.rom_deg, n)
    Ts = chain.transforms(rec.tc.twist, rec.st.twist, t1, t2).reshape(-1, 4, 4)
    ends, tips = [], []
    for config in CONFIGS:
        base, plat = cable_ends(rec, config)
        for i in range(len(base)):
            ends.append((i + 1, base[i]))
            tips.append(np.einsum("kij,j->ki", Ts[:, :3, :3], plat[i]) + Ts[:, :3, 3])
    return cable_layers(ModulePlan(rec.radii.sensor_module, 0.0), ends, tips, exit_z, rad, obstacles)


def cable_layers(plan, base_ends, tips, exit_z, rad, obstacles=()):
    """:class:`CableLayers` of ``plan``'s layers with the wire exits' plane at ``exit_z`` (shank frame):
    ``base_ends`` [(cable, (3,))], ``tips`` [(poses, 3)] the cables' platform ends over the grid; a layer
    reaches ``rad`` past its faces (the tube's end caps). ``obstacles`` [(index, polygon (m, 2), z_lo, z_hi,
    need_mm)]: other keep-outs (the sole plates' zone), their outline's edges counted as segments of the
    layers they reach, under their own index (after the cables')."""
    from scipy.spatial import ConvexHull, QhullError

    segs, samples = [], []
    for z0, z1, _ in plan.layers:
        P, Q, C, N, S, SC, SN = [], [], [], [], [], [], []
        for (cable, b), t in zip(base_ends, tips):
            p, q, ok = cable_bands(b, t, exit_z + z0 - rad, exit_z + z1 + rad)
            if not ok.any():
                continue
            d = t - np.asarray(b, float)
            cos = np.abs(d[:, 2]) / np.maximum(np.linalg.norm(d, axis=1), 1e-12)
            need = rad / np.maximum(cos[ok], 0.2)
            P.append(p[ok]), Q.append(q[ok]), C.append(np.full(int(ok.sum()), cable)), N.append(need)
            pts = np.vstack([p[ok], q[ok]])
            try:
                ring = pts[ConvexHull(pts).vertices]
            except (QhullError, ValueError):  # a flat sweep: its segments themselves
                ring = pts
            a, b_ = ring, np.roll(ring, -1, 0)
            for u, v in zip(a, b_):
                k = max(1, int(math.ceil(float(np.linalg.norm(v - u)) / SAMPLE_MM)))
                S.append(u + np.linspace(0.0, 1.0, k, endpoint=False)[:, None] * (v - u))
                SC.append(np.full(k, cable)), SN.append(np.full(k, float(need.max())))
        for idx, poly, zl, zh, need in obstacles:
            if zh < exit_z + z0 or zl > exit_z + z1:
                continue
            poly = np.asarray(poly, float)
            P.append(poly), Q.append(np.roll(poly, -1, 0)), C.append(np.full(len(poly), idx)), N.append(np.full(len(poly), need))
            for u, v in zip(poly, np.roll(poly, -1, 0)):
                k = max(1, int(math.ceil(float(np.linalg.norm(v - u)) / SAMPLE_MM)))
                S.append(u + np.linspace(0.0, 1.0, k, endpoint=False)[:, None] * (v - u))
                SC.append(np.full(k, idx)), SN.append(np.full(k, need))
        empty = np.zeros((0, 2))
        segs.append((np.vstack(P) if P else empty, np.vstack(Q) if Q else empty, np.concatenate(C) if C else np.zeros(0, int),
                     np.concatenate(N) if N else np.zeros(0)))
        samples.append((np.vstack(S) if S else empty, np.concatenate(SC) if SC else np.zeros(0, int),
                        np.concatenate(SN) if SN else np.zeros(0)))
    return CableLayers(tuple(segs), tuple(samples))


CLEARANCE_CAP_MM = 20.0  # the layout's clearance is counted up to this (farther is as good)


def clearances(plan, layers, base_radius_mm, angles_deg, turns_deg, cables=5):
    """(turns, angles, cables) least plan clearance (mm, capped at ``CLEARANCE_CAP_MM``; < 0: the cable meets
    the module) of each cable from a module at each angle and turn: the exact distance from each cable
    segment to the layer's convex polygons less the distance it needs."""
    angles, turns = np.asarray(angles_deg, float), np.asarray(turns_deg, float)
    out = np.full((len(turns), len(angles), cables), CLEARANCE_CAP_MM)
    reach = plan.plan_radius() + CLEARANCE_CAP_MM
    C = base_radius_mm * np.stack([np.cos(np.radians(angles)), np.sin(np.radians(angles))], -1)
    for (_, _, polys), (P, Q, cab, need) in zip(plan.layers, layers.segments):
        if not len(P):
            continue
        near = _point_segment(C[:, None], P[None], Q[None]) < reach + need[None]  # (angles, N)
        ai, si = np.nonzero(near)
        if not len(ai):
            continue
        th = np.radians(angles[ai][None] + 180.0 + turns[:, None])  # (turns, K)
        c, s = np.cos(th)[..., None], np.sin(th)[..., None]

        def frame(X):
            d = X[si][None] - C[ai][None]
            return np.concatenate([c * d[..., :1] + s * d[..., 1:], -s * d[..., :1] + c * d[..., 1:]], -1)
        Pm, Qm = frame(P), frame(Q)
        d = np.min([segment_distance(Pm, Qm, V) for V in polys], axis=0) - need[si][None]  # (turns, K)
        for t in range(len(turns)):
            np.minimum.at(out[t], (ai, cab[si] - 1), d[t])
    return out


FIELD_RHO_MM, FIELD_PSI_DEG = 0.5, 0.5  # the polar distance field's cells


@functools.lru_cache(maxsize=8)
def polar_field(plans):
    """((n_rho, n_psi + 1) per layer): the least distance (mm, 0 inside) of the point at polar (rho, psi)
    of the module frame from any of ``plans``' polygons of that layer, on cells of ``FIELD_RHO_MM`` x
    ``FIELD_PSI_DEG`` out to the plan radius + ``CLEARANCE_CAP_MM`` (the last column repeats the first)."""
    rmax = max(p.plan_radius() for p in plans) + CLEARANCE_CAP_MM
    rho = np.arange(0.0, rmax + FIELD_RHO_MM, FIELD_RHO_MM)
    psi = np.radians(np.arange(0.0, 360.0 + FIELD_PSI_DEG / 2, FIELD_PSI_DEG))
    X = np.stack([rho[:, None] * np.cos(psi)[None], rho[:, None] * np.sin(psi)[None]], -1).reshape(-1, 2)
    out = []
    for k in range(len(plans[0].layers)):
        f = np.full(len(X), np.inf)
        for p in plans:
            for V in p.layers[k][2]:
                # only the points this polygon may be nearer to than the field so far: its distance is at least the
                # distance to its bounding circle (1e-6 mm spare), so the others keep f (the same field, a third of the work)
                V = np.asarray(V, float)
                c = V.mean(0)
                near = np.flatnonzero(np.hypot(X[:, 0] - c[0], X[:, 1] - c[1]) - np.hypot(*(V - c).T).max() - 1e-6 < f)
                f[near] = np.minimum(f[near], point_distance(X[near], V))
        out.append(f.reshape(len(rho), len(psi)))
    return tuple(out)


def clearances_fast(plans, layers, base_radius_mm, angles_deg, turns_deg, cables=5, best_only=False):
    """:func:`clearances` for the layout's search, over every plan of ``plans`` (a tuple): the sampled
    boundaries of the cables' sweeps looked up (bilinear) in :func:`polar_field`. Within about 1 mm of
    the exact (the field's cells, the samples' spacing): the chosen layout is checked with the exact.
    Every (angle, sample) pair within the field's reach is looked up at all turns at once and reduced per
    (angle, cable) by one sort (the values of :func:`clearances_fast_reference`, the per-turn lookup).

    ``best_only`` (the layout's search, which takes the placement of the largest least clearance): first the
    coarse samples (``CableLayers.coarse``), whose table is an upper bound and, less the field's slope times
    ``h`` (and at most the cap less ``h`` and the need), a lower bound; only the angles with a placement whose
    upper bound reaches the best lower bound are then looked up with every sample. The best placement, its
    value and its nearest cable are those of the full table; the others hold their upper bound, below it."""
    if best_only:
        return _clearances_best(plans, layers, base_radius_mm, angles_deg, turns_deg, cables)
    angles, turns = np.asarray(angles_deg, float), np.asarray(turns_deg, float)
    out = np.full((len(turns), len(angles), cables), CLEARANCE_CAP_MM)
    fields = polar_field(tuple(plans))
    a = np.radians(angles)
    C = base_radius_mm * np.stack([np.cos(a), np.sin(a)], -1)
    for field, (X, cab, need) in zip(fields, layers.samples):
        if not len(X) or not len(angles):
            continue
        n_rho, n_psi = field.shape
        rmax = (n_rho - 1) * FIELD_RHO_MM
        # only the samples within the field's reach of the circle the module centres stand on (a cheap bound), in
        # order of cable: the (angle, sample) pairs then come grouped by (angle, cable)
        rs = np.hypot(X[:, 0], X[:, 1])
        keep = np.flatnonzero(np.abs(rs - base_radius_mm) < rmax)
        if not len(keep):
            continue
        keep = keep[np.argsort(cab[keep], kind="stable")]
        Xk, ck, nk = X[keep], cab[keep], need[keep]
        dx, dy = Xk[None, :, 0] - C[:, None, 0], Xk[None, :, 1] - C[:, None, 1]  # (angles, M)
        rho = np.hypot(dx, dy)
        near = rho < rmax
        ai, si = np.nonzero(near)
        if not len(ai):
            continue
        g = ai * cables + (ck[si] - 1)  # (angle, cable) group of each pair: non-decreasing
        starts = np.flatnonzero(np.r_[True, g[1:] != g[:-1]])
        psi0 = np.degrees(np.arctan2(dy[near], dx[near])) - angles[ai] - 180.0  # module frame before the turn
        r = rho[near] / FIELD_RHO_MM  # (K,) in cells (map_coordinates' bilinear, mode "nearest")
        i0 = np.clip(np.floor(r).astype(int), 0, n_rho - 1)
        i1 = np.minimum(i0 + 1, n_rho - 1)
        fr = (r - i0)[:, None]
        q = ((psi0[:, None] - turns[None, :]) % 360.0) / FIELD_PSI_DEG  # (K, turns)
        j0 = np.clip(np.floor(q).astype(int), 0, n_psi - 1)
        j1 = np.minimum(j0 + 1, n_psi - 1)
        fq = q - j0
        flat = field.ravel()
        r0, r1 = (i0 * n_psi)[:, None], (i1 * n_psi)[:, None]
        v = ((1.0 - fr) * ((1.0 - fq) * flat[r0 + j0] + fq * flat[r0 + j1])
             + fr * ((1.0 - fq) * flat[r1 + j0] + fq * flat[r1 + j1])) - nk[si][:, None]
        m = np.minimum.reduceat(v, starts, axis=0)  # (groups, turns)
        ga, gc = g[starts] // cables, g[starts] % cables
        out[:, ga, gc] = np.minimum(out[:, ga, gc], m.T)
    return out


def _clearances_best(plans, layers, base_radius_mm, angles_deg, turns_deg, cables):
    angles, turns = np.asarray(angles_deg, float), np.asarray(turns_deg, float)
    sub, hs = layers.coarse
    ub = np.full((len(turns), len(angles), cables), CLEARANCE_CAP_MM)  # (turns, angles, cables), capped
    lb = ub.copy()
    empty = (np.zeros((0, 2)), np.zeros(0, int), np.zeros(0))
    for k, ((X, cab, need), h) in enumerate(zip(layers.samples, hs)):
        if not len(X):
            continue
        only = CableLayers((), tuple(sub.samples[k] if j == k else empty for j in range(len(sub.samples))))
        raw = clearances_fast(plans, only, base_radius_mm, angles, turns, cables)
        ub = np.minimum(ub, raw)
        for c in np.unique(cab):  # a sample within h of a coarse one of its cable; if that is out of reach, the cap's bound
            m = float(need[cab == c].max())
            lb[..., c - 1] = np.minimum(lb[..., c - 1], np.minimum(raw[..., c - 1] - FIELD_LIPSCHITZ * h, CLEARANCE_CAP_MM - h - m))
    least_ub, least_lb = ub.min(-1), lb.min(-1)
    cand = np.flatnonzero((least_ub >= least_lb.max() - 1e-9).any(0))  # angles that may hold the best
    out = ub
    if len(cand):
        out[:, cand] = clearances_fast(plans, layers, base_radius_mm, angles[cand], turns, cables)
    return out


def clearances_fast_reference(plans, layers, base_radius_mm, angles_deg, turns_deg, cables=5):
    """:func:`clearances_fast` turn by turn through ``scipy.ndimage.map_coordinates`` (its first form: the
    tests compare the two)."""
    from scipy.ndimage import map_coordinates

    angles, turns = np.asarray(angles_deg, float), np.asarray(turns_deg, float)
    out = np.full((len(turns), len(angles), cables), CLEARANCE_CAP_MM)
    fields = polar_field(tuple(plans))
    for field, (X, cab, need) in zip(fields, layers.samples):
        if not len(X):
            continue
        rmax = (field.shape[0] - 1) * FIELD_RHO_MM
        a = np.radians(angles)
        C = base_radius_mm * np.stack([np.cos(a), np.sin(a)], -1)
        d = X[None] - C[:, None]  # (angles, M, 2)
        rho = np.hypot(d[..., 0], d[..., 1])
        ai, si = np.nonzero(rho < rmax)
        if not len(ai):
            continue
        psi0 = np.degrees(np.arctan2(d[ai, si, 1], d[ai, si, 0])) - angles[ai] - 180.0
        for t, turn in enumerate(turns):
            psi = (psi0 - turn) % 360.0
            v = map_coordinates(field, [rho[ai, si] / FIELD_RHO_MM, psi / FIELD_PSI_DEG], order=1, mode="nearest") - need[si]
            np.minimum.at(out[t], (ai, cab[si] - 1), v)
    return out


def base_ring_cuts(rec, spec):
    """The cut angles (about the base pivot) of a base ring's first split plan (``geometry.split_plan``; ``spec``: the
    ring as ``ring`` / ``shank`` make it, without the meter) of the fewest segments whose sector's box fits the
    default printer's bed; () for none. Memoised on everything the plan reads (the ring, its features, keep-outs,
    joint and the bed): the optimiser's moves of the platform side leave a base ring as it was."""
    from .. import printers
    from .splices import splice_pocket_d
    (X, Y), (r_in, r_out) = printers.get_printer(None).usable_mm, spec.ring

    def cut_key(c):
        return (c.name, float(c.p0[0]), float(c.p0[1]), float(c.p1[0]), float(c.p1[1]), float(c.r), float(c.keep_mm))
    key = (float(X), float(Y), float(r_in), float(r_out), tuple(float(v) for v in spec.split_centre),
           tuple(cut_key(c) for c in spec.cuts), tuple(cut_key(c) for c in spec.keepouts), repr(spec.joint),
           tuple(spec.through_ok), tuple(float(v) for v in spec.start_candidates), splice_pocket_d(spec))
    hit = _RING_CUTS.get(key)
    if hit is None:
        if len(_RING_CUTS) > 512:
            _RING_CUTS.clear()
        hit = _RING_CUTS[key] = _base_ring_cuts(spec, X, Y, r_in, r_out)
    return hit


_RING_CUTS = {}


def _base_ring_cuts(spec, X, Y, r_in, r_out):
    from .splices import splice_pocket_d
    for k in range(2, 9):
        w, h = 2 * r_out * math.sin(math.pi / k), r_out - r_in * math.cos(math.pi / k)
        if not ((w <= X and h <= Y) or (w <= Y and h <= X)):
            continue
        plan = g.split_plan(spec.split_centre, k, list(spec.cuts), spec.joint, *spec.ring, spec.start_candidates, spec.through_ok,
                            keepouts=list(spec.keepouts), joint_d=splice_pocket_d(spec))
        if plan is not None:
            return tuple(plan[0] + 360.0 * j / k for j in range(k))
    return ()
