"""The digital assembly checked as a whole (docs/parts.md, "Assembly checks").

Every part instance and every hardware item of the joints (:mod:`designtool.cad.joints`) of one
configuration is a manifold3d solid in the shank frame at the neutral pose; the checks measure
them against each other, independently of how the parts were made:

- ``fastener_holes``: each screw's shank passes through material of no part (a hole in every part
  on its axis), a tube just outside its clearance hole finds material of every clamped part over
  its grip and of no other part along the screw;
- ``fastener_length``: the tip is one pitch past the nut's far face (full engagement) and, for a
  blind pocket, short of its end;
- ``fastener_seating``: the head (or its washer) and the nut (or its washer) bear on a flat face of
  the first and last clamped part over at least ``SEAT_SHARE`` of their annulus;
- ``splice_contact``: every splice bar lies on two segments of its ring;
- ``no_overlap``: no two solids (parts and hardware of different joints) share more than
  ``OVERLAP_MM3``;
- ``cut_clearance``: each split cut keeps ``MIN_WALL_MM`` plus the item's radius from every screw
  axis in or next to the ring's layer.

:func:`cable_paths` checks the straight cable segments over the ROM grid against every part and
hardware item except the cable's own anchor post and Bowden guide / eyelet (docs/parts.md).
"""
from __future__ import annotations

import dataclasses
import math

import manifold3d as m3
import numpy as np

from ..core.checks import Check
from . import hardware as hw
from . import joints as J
from . import probe
from .parts import translation
from .parts.common import CABLE_CLEARANCE_MM, CABLE_GRID_N, cable_ends  # noqa: F401  (their home: the meter's layout reads them too)

OVERLAP_MM3 = 0.1  # two solids may share less than this (coincident faces, round-off)
SEAT_SHARE = 0.40  # a head / washer / nut bears on at least this share of its annulus (a slot under it takes the rest)
SLAB_MM = 0.2  # thickness of the contact slabs
SPLICE_CONTACT_MM2 = 50.0  # a splice bar bears on each of its two segments over at least this area


CONFIGS = ("fixed", "reconfigurable")


@dataclasses.dataclass(frozen=True)
class Item:
    """One solid of the assembly, in the configurations that have it."""

    name: str  # instance name (parts: "platform_ring_seg1of2#1"; hardware: "<joint group> / <joint name> / <item>")
    part: str  # the part name (hardware: "")
    solid: object  # manifold3d.Manifold, shank frame
    bbox: tuple  # (lo, hi) as tuples of floats
    configs: frozenset
    joint: int | None = None  # index of the joint of a hardware item
    body: str = "platform"
    mesh: object = None  # trimesh.Trimesh in the shank frame (parts: for the point probes)
    cache: dict = dataclasses.field(default_factory=dict, compare=False, repr=False)  # its _Probe, made once


def _bbox(solid):
    b = solid.bounding_box()
    return (b[0], b[1], b[2]), (b[3], b[4], b[5])


def _overlap_bb(a, b, shrink=0.0):
    """True when two boxes meet (each made ``shrink`` smaller on every side first: boxes that only
    touch, a nut on a face, do not meet)."""
    (a0, a1), (b0, b1) = a, b
    e = 2 * shrink
    return not (a1[0] - e < b0[0] or a1[1] - e < b0[1] or a1[2] - e < b0[2] or b1[0] - e < a0[0] or b1[1] - e < a0[1]
                or b1[2] - e < a0[2])


def _boxes(items):
    """(lo, hi) (n, 3) arrays of the items' boxes, for :func:`_meeting`."""
    return (np.array([it.bbox[0] for it in items], float).reshape(-1, 3), np.array([it.bbox[1] for it in items], float).reshape(-1, 3))


def _meeting(box, boxes, shrink=0.0):
    """(n,) :func:`_overlap_bb` of one box against every box of ``boxes`` (:func:`_boxes`) at once (the same
    comparisons, in numpy)."""
    (a0, a1), (lo, hi) = box, boxes
    e = 2 * shrink
    return np.all(np.asarray(a1, float) - e >= lo, axis=1) & np.all(hi - e >= np.asarray(a0, float), axis=1)


TOUCH_MM = 0.02  # boxes closer than this count as touching, not meeting (overlap candidates)


from .probe import SCREEN_MM, capsule_candidates, surely_apart  # noqa: E402,F401 (the screens)

_inside = probe.inside  # (n,) True where a point lies in one of the items (names kept: tests and notebooks)
contains = probe.contains
_Probe = probe.Probe


def _ring_points(j, r_in, r_out, s_values, n_ang=16, n_rad=3):
    """Points (shank frame) on annuli r_in..r_out about the joint's axis at the given s."""
    T = j.frame()
    a = np.linspace(0.0, 2 * math.pi, n_ang, endpoint=False)
    r = np.linspace(r_in, r_out, n_rad) if n_rad > 1 else np.array([r_in])
    R, A, S = np.meshgrid(r, a, np.atleast_1d(s_values), indexing="ij")
    local = np.stack([R * np.cos(A), R * np.sin(A), S, np.ones_like(R)], -1).reshape(-1, 4)
    return (local @ T.T)[:, :3]


def _configs(c):
    return frozenset(CONFIGS) if c == "both" else frozenset((c,))


def to_manifold(mesh):
    return m3.Manifold(m3.Mesh(np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces, np.uint32)))


def _part_manifold(p):
    """The manifold of a built part in its part frame: the one its mesh was read from when the build kept it,
    else one made from the mesh (a part set made before, or by hand)."""
    solid = getattr(p, "part_solid", None)
    return solid if solid is not None else to_manifold(p.part_mesh)


def part_manifolds(items):
    """{file: :func:`to_manifold` of its part mesh, in the part frame} of the part items (:func:`part_items`
    made each once: the splice and actuator checks take them from there)."""
    return {it.cache["placed"][0]: it.cache["base"] for it in items if "base" in it.cache}


def part_items(parts, configs=CONFIGS):
    """The part instances of the configurations as :class:`Item` (names as
    :func:`designtool.cad.build.assembly_meshes`): an instance placed alike in both is one item."""
    out = {}
    for p in parts:
        base = None
        count = {}
        for cfg, T in p.instances:
            if cfg not in configs:
                continue
            count[cfg] = count.get(cfg, 0) + 1
            key = (p.file, np.asarray(T, float).round(9).tobytes(), count[cfg])
            if key in out:
                out[key] = dataclasses.replace(out[key], configs=out[key].configs | {cfg})
                continue
            base = _part_manifold(p) if base is None else base
            sol = base.transform(J.affine(T))
            mesh = p.part_mesh.copy()
            mesh.apply_transform(T)
            out[key] = Item(f"{p.file[:-4]}#{count[cfg]}", p.name, sol, _bbox(sol), frozenset((cfg,)), None, p.body, mesh,
                            cache={"placed": (p.file, np.asarray(T, float)), "base": base})
    return list(out.values())


def config_joints(parts, config):
    return J.in_config([j for p in parts for j in p.joints], config)


def all_joints(parts, configs=CONFIGS):
    return [j for p in parts for j in p.joints if _configs(j.config) & set(configs)]


def hardware_items(joints):
    out = []
    for i, j in enumerate(joints):
        for n, sol in j.items():
            out.append(Item(f"{j.group} / {j.name} / {n}", "", sol, _bbox(sol), _configs(j.config), i, j.body,
                            cache={"frame": j.frame()}))
    return out


def check_doc(c: Check):
    """The JSON of an assembly check (the manifest's ``build.assembly_checks``)."""
    return {"name": c.name, "passed": bool(c.passed), "value": round(float(c.value), 4), "limit": c.limit, "detail": c.detail}


class _Found:
    """Problems of a check, each in the configurations it is found in, and a worst value per configuration."""

    def __init__(self, name, limit, ok_text, worst=max, start=0.0):
        self.name, self.limit, self.ok_text, self.worst, self.start = name, limit, ok_text, worst, start
        self.problems = []  # (configs, text)
        self.value = {c: start for c in CONFIGS}
        self.n = {c: 0 for c in CONFIGS}

    def add(self, configs, text):
        self.problems.append((configs, text))

    def measure(self, configs, v):
        for c in configs:
            self.value[c] = self.worst(self.value[c], v)

    def count(self, configs, k=1):
        for c in configs:
            self.n[c] += k

    def result(self, config):
        probs = list(dict.fromkeys(t for cs, t in self.problems if config in cs))
        detail = (f"{self.ok_text} ({self.n[config]} checked)" if not probs else
                  f"{len(probs)} of {self.n[config]}: " + "; ".join(probs[:4]) + ("; ..." if len(probs) > 4 else ""))
        v = self.value[config]
        return Check(self.name, not probs, v if math.isfinite(v) else 0.0, self.limit, detail)


def _hits(solid, items, names=None):
    """[(item, volume)] of the items (optionally of these part names) that the solid meets in more than OVERLAP_MM3."""
    bb = _bbox(solid)
    out = []
    for it in items:
        if names is not None and it.part not in names:
            continue
        if not _overlap_bb(bb, it.bbox):
            continue
        v = (solid ^ it.solid).volume()
        if v > OVERLAP_MM3:
            out.append((it, v))
    return out


def _by_part(parts):
    out = {}
    for it in parts:
        out.setdefault(it.part, []).append(it)
    return out


def check_fastener_holes(joints, parts):
    """Probes on a circle just outside each screw's clearance hole: over its grip they find material
    of every clamped part, along the whole screw none of another part (the screw itself meeting a
    part is ``no_overlap``'s). Every probe of every joint is asked at once (:func:`probe.inside_many`)."""
    f_ = _Found("fastener_holes", 0, "every screw through holes in the parts it clamps only")
    by_part, pboxes = _by_part(parts), _boxes(parts)
    queries, verdicts = [], []  # (items, points); (configs, text, True: a problem when no point is inside)
    for j in joints:
        f = j.fastener
        cs = _configs(j.config)
        f_.count(cs)
        r0 = f.clearance_d / 2 + 0.6
        grip = np.linspace(0.1, j.grip_mm - 0.1, max(3, int(j.grip_mm / 1.0)))
        around = _ring_points(j, r0, r0, grip, n_ang=12, n_rad=1)
        for name in dict.fromkeys(j.clamped):
            for c in cs:
                queries.append(([it for it in by_part.get(name, []) if c in it.configs], around))
                verdicts.append(({c}, f"{j.group} / {j.name}: no material of {name} around the screw over its grip", True))
        s_top = -j.washer_h_head - j.head_dims[1]
        along = _ring_points(j, r0, r0, np.linspace(s_top + 0.1, j.tip_s - 0.1, max(3, int((j.tip_s - s_top) / 1.0))),
                             n_ang=8, n_rad=1)
        box = (tuple(along.min(0)), tuple(along.max(0)))
        for k in np.flatnonzero(_meeting(box, pboxes)):  # no probe in the others' boxes
            it = parts[k]
            if it.part in j.clamped or not (it.configs & cs):
                continue
            queries.append(([it], along))
            verdicts.append((it.configs & cs, f"{j.group} / {j.name}: passes through {it.name}, which it does not clamp", False))
    for (cs, text, missing), hit in zip(verdicts, probe.inside_many(queries)):
        if hit.any() != missing:
            f_.add(cs, text)
    return f_


def check_fastener_length(joints):
    f_ = _Found("fastener_length", 0.0, "full nut engagement, no blind pocket overrun, a length the standard's table makes",
                worst=min, start=math.inf)
    for j in joints:
        f = j.fastener
        cs = _configs(j.config)
        f_.count(cs)
        past = j.tip_s - j.nut_span[1]
        f_.measure(cs, past - f.pitch)
        if past < f.pitch - 1e-9:
            f_.add(cs, f"{j.group} / {j.name}: {j.bom_item} ends {past:.2f} mm past the nut (needs {f.pitch:g})")
        if not j.in_table:  # a length its standard does not make (anthropometry/fastener_lengths.csv)
            f_.add(cs, f"{j.group} / {j.name}: {j.bom_item} is not a length of {hw.HEAD_STANDARDS[j.head][0]} for {j.size} "
                       f"({', '.join(f'{v:g}' for v in hw.screw_lengths(j.head, j.size))} mm)")
        if j.max_reach_mm is not None and j.tip_s > j.max_reach_mm + 1e-9:
            f_.add(cs, f"{j.group} / {j.name}: {j.bom_item} reaches {j.tip_s - j.max_reach_mm:.2f} mm beyond its pocket")
    return f_


def check_fastener_seating(joints, parts):
    """Probes 0.1 mm into the first (head side) and last (nut side) clamped part under the head (or
    washer) and the nut (or washer) annulus: the share of them in material is the share that bears."""
    f_ = _Found("fastener_seating", SEAT_SHARE, "heads and nuts on flat faces of the clamped parts", worst=min, start=1.0)
    by_part = _by_part(parts)
    queries, asked = [], []
    for j in joints:
        f = j.fastener
        r_in = f.clearance_d / 2 + 0.1
        for head_side in (True, False):
            if head_side:
                r_out, sv, name, what = j.head_bearing_r() - 0.1, 0.1, j.clamped[0], "head"
            else:
                r_out, sv, name, what = j.nut_bearing_r() - 0.1, j.grip_mm - 0.1, j.clamped[-1], "nut"
            pts = _ring_points(j, r_in, r_out, sv, n_ang=24, n_rad=4)
            w = np.repeat(np.linspace(r_in, r_out, 4), 24)  # area weights r dr dtheta (points ordered radius-major)
            for c in _configs(j.config):
                queries.append(([it for it in by_part.get(name, []) if c in it.configs], pts))
                asked.append((c, w, f"{j.group} / {j.name}: {what} bears on ", f" % of its annulus on {name}"))
    for (c, w, head, tail), hit in zip(asked, probe.inside_many(queries)):
        f_.count({c})
        share = float(w @ hit / w.sum())
        f_.measure({c}, share)
        if share < SEAT_SHARE:
            f_.add({c}, f"{head}{share * 100:.0f}{tail}")
    return f_


def check_splice_contact(parts_built, items):
    f_ = _Found("splice_contact", 0, "every splice bar on the two segments it joins")
    by_part, made = _by_part(items), part_manifolds(items)
    for p in parts_built:
        if not p.name.endswith("_splice"):
            continue
        ring = p.name[: -len("_splice")]
        bar = made[p.file] if p.file in made else _part_manifold(p)
        seen = {}
        for cfg, T in p.instances:
            key = np.asarray(T, float).round(9).tobytes()
            seen.setdefault(key, (T, set()))[1].add(cfg)
        for n, (T, cfgs) in enumerate(seen.values()):
            cs = frozenset(cfgs)
            f_.count(cs)
            pushed = bar.transform(J.affine(T @ translation(0.0, 0.0, SLAB_MM)))  # the bar moved 0.2 mm toward the ring
            segs = [it for it in by_part.get(ring, []) if it.configs & cs]
            areas = sorted((v / SLAB_MM for _, v in _hits(pushed, segs)), reverse=True)
            if len(areas) < 2 or areas[1] < SPLICE_CONTACT_MM2:
                f_.add(cs, f"{p.name} #{n + 1}: bears on {len(areas)} segment(s) of {ring}"
                       + (f" ({', '.join(f'{a:.0f}' for a in areas)} mm2)" if areas else ""))
    return f_


def _relative_pose(A, B):
    """(file of A, file of B, B's placement in A's frame to 1e-9) of two part items, or None: two pairs with the same
    key are the same two meshes in the same relative pose (the four actuators' drum, bridge and unit), so
    their shared volume is one figure (measured once; the placements differ by a turn: rounding, 1e-14 mm3)."""
    pa, pb = A.cache.get("placed"), B.cache.get("placed")
    if pa is None or pb is None:
        return None
    return pa[0], pb[0], ((np.linalg.inv(pa[1]) @ pb[1]).round(9) + 0.0).tobytes()  # + 0.0: no -0.0


def check_overlaps(parts, hardware):
    """Part x part (pairs whose boxes meet), hardware x part (pairs whose boxes meet and that the
    screen :func:`surely_apart` does not put apart), hardware x hardware of different joints (pairs whose boxes meet); in a configuration both are in."""
    f_ = _Found("no_overlap", OVERLAP_MM3, "no two solids overlap")

    def bad(cs, a, b, v):
        f_.count(cs)
        if v > OVERLAP_MM3:
            f_.measure(cs, v)
            f_.add(cs, f"{a} x {b}: {v:.2f} mm3")

    pboxes, hboxes = _boxes(parts), _boxes(hardware)
    seen = {}  # (file, file, relative pose to 1e-9): the volume of a pair of parts met before in the same relative pose
    for a in range(len(parts)):
        A = parts[a]
        for b in np.flatnonzero(_meeting(A.bbox, (pboxes[0][a + 1:], pboxes[1][a + 1:]), TOUCH_MM)) + a + 1:
            B = parts[b]
            cs = A.configs & B.configs
            if cs:
                key = _relative_pose(A, B)
                if key is None or key not in seen:
                    v = (A.solid ^ B.solid).volume()
                    if key is not None:
                        seen[key] = v
                bad(cs, A.name, B.name, v if key is None else seen[key])
    for it in parts:  # each screw, nut or washer whose box meets the part's, less those the screen puts apart
        near = [hardware[k] for k in np.flatnonzero(_meeting(it.bbox, hboxes, TOUCH_MM)) if it.configs & hardware[k].configs]
        for h, apart in zip(near, surely_apart(it, near)):
            v = 0.0 if apart else (h.solid ^ it.solid).volume()
            if v > 1e-9:
                bad(it.configs & h.configs, it.name, h.name, v)
    if hardware:  # pairs of different joints whose boxes meet (TOUCH_MM smaller), found on all boxes at once
        lo = np.array([h.bbox[0] for h in hardware]) + TOUCH_MM / 2  # looser than _overlap_bb: it decides
        hi = np.array([h.bbox[1] for h in hardware]) - TOUCH_MM / 2
        meet = np.all(hi[:, None] >= lo[None], axis=2) & np.all(hi[None] >= lo[:, None], axis=2)
        for a, b in zip(*np.nonzero(np.triu(meet, 1))):
            A, B = hardware[a], hardware[b]
            cs = A.configs & B.configs
            if A.joint != B.joint and cs and _overlap_bb(A.bbox, B.bbox, TOUCH_MM):
                bad(cs, A.name, B.name, (A.solid ^ B.solid).volume())
    return f_


def check_cut_clearance(parts_built, joints):
    """Each split cut (a ray segment across the ring) against every screw axis in the ring's layer
    (the part and its splice screws): distance >= the item's radius + MIN_WALL_MM."""
    f_ = _Found("cut_clearance", 0.0, "every cut clear of every screw on its ring", worst=min, start=math.inf)
    for p in parts_built:
        if p.segment != 0 or p.segments < 2:
            continue
        cuts = p.checks.get("split_cuts_deg") or [p.checks.get("split_start_deg") + 360.0 * k / p.segments for k in range(p.segments)]
        for cfg, T in p.instances:
            Ti = np.linalg.inv(T)
            lo, hi = p.part_mesh.bounds.copy()
            mine = [j for j in joints if j.config in ("both", cfg)]
            # each screw's two ends (head top, tip or nut's far face) in the part frame, all at once
            ends = np.array([[j.point(sv) for sv in (-j.washer_h_head - j.head_dims[1], max(j.nut_span[1], j.tip_s))]
                             for j in mine]).reshape(-1, 3) @ Ti[:3, :3].T + Ti[:3, 3]
            ends = ends.reshape(-1, 2, 3)
            for j, e in zip(mine, ends):  # the ring's layer: the part and its splice screws (bars, heads, nuts)
                if j.group == f"splice bars of {p.name}":
                    lo[2], hi[2] = min(lo[2], e[:, 2].min()), max(hi[2], e[:, 2].max())
            r = np.linalg.norm(p.part_mesh.vertices[:, :2], axis=1)
            r_in, r_out = float(r.min()), float(r.max())
            for k in range(p.segments):
                a = math.radians(cuts[k])
                u = np.array([math.cos(a), math.sin(a)])
                for j, e in zip(mine, ends):
                    zlo, zhi = float(e[:, 2].min()), float(e[:, 2].max())
                    if zhi < lo[2] or zlo > hi[2]:
                        continue
                    q = e[0, :2]
                    t = float(np.clip(q @ u, r_in, r_out))
                    d = float(np.linalg.norm(q - t * u))
                    if d > 60.0:
                        continue
                    f_.count({cfg})
                    need = max(j.head_bearing_r(), j.nut_bearing_r()) + hw.MIN_WALL_MM
                    f_.measure({cfg}, d - need)
                    if d < need - 1e-6:
                        f_.add({cfg}, f"{p.name} cut at {math.degrees(a) % 360:.1f} deg: {d:.1f} mm from {j.group} / {j.name} "
                                      f"(needs {need:.1f})")
    return f_


def scene(parts_built, configs=CONFIGS):
    """(joints, part items, hardware items) of the configurations: the solids every check measures."""
    joints = all_joints(parts_built, configs)
    return joints, part_items(parts_built, configs), hardware_items(joints)


def check_assembly(parts_built, configs=CONFIGS, solids=None):
    """The named assembly checks, {config: [Check, ...]}: each check is made once over the
    configurations (a part or screw both have is measured once); ``solids``: the :func:`scene`
    when it is already made."""
    joints, parts, hardware = scene(parts_built, configs) if solids is None else solids
    found = [check_fastener_holes(joints, parts), check_fastener_length(joints), check_fastener_seating(joints, parts),
             check_splice_contact(parts_built, parts), check_overlaps(parts, hardware), check_cut_clearance(parts_built, joints)]
    return {c: [f.result(c) for f in found] for c in configs}


# -- cable paths -------------------------------------------------------------------------------
from .meter_checks import METER_NAMES as METER_PARTS, meter_checks  # the Turmell-Meter's parts and screws (issue 28)


def _own(item, cable, config):
    """True for the solids a cable is allowed to touch: its own anchor post, its Bowden guide (the
    shank base) or eyelet and the ring under the eyelet, and their screws."""
    own_post = f"anchor_post#{cable}"
    if item.name == own_post or item.name.startswith(own_post + " "):
        return True
    if config == "fixed":
        return item.part in ("shank_base", "shank_base_splice") or item.name.startswith("splice bars of shank_base")
    return (item.name == f"base_eyelet#{cable}" or item.part in ("reconfigurable_base_ring",)
            or f"cable {cable} eyelet bolt" in item.name)


@dataclasses.dataclass(frozen=True)
class CablePaths:
    """Result of :func:`cable_paths` for one configuration."""

    config: str
    poses: int
    clearance_mm: float
    hits: tuple  # (cable, TC deg, ST deg, solid name)

    def check(self, meter=True):
        bad = [h for h in self.hits if meter or not any(h[3].startswith(m) for m in METER_PARTS + ("splice bars of sensor",))]
        what = "with the Turmell-Meter mounted" if meter else "in therapy (Turmell-Meter off)"
        detail = (f"every cable {self.clearance_mm:g} mm clear of every part and screw over {self.poses} poses, {what}" if not bad else
                  f"{len(bad)} contacts {what}: " + "; ".join(f"cable {c} at TC {a:+.0f} / ST {b:+.0f} deg: {n}" for c, a, b, n in bad[:4])
                  + ("; ..." if len(bad) > 4 else ""))
        return Check("cable_clearance_with_meter" if meter else "cable_clearance", not bad, float(len(bad)), 0, detail)


def cable_paths(rec, parts_built, config, n=CABLE_GRID_N, clearance_mm=CABLE_CLEARANCE_MM, solids=None):
    """The straight cable segments (radius: the design's cable, plus ``clearance_mm``) over the n x n
    ROM grid against every part and hardware item of one configuration but the cable's own (post,
    guide or eyelet). The platform side moves with the foot (the PoE of the ankle model): its solids
    are met by the cable swept in the platform frame, the shank side's in the shank frame; a solid
    is tested pose by pose only where the hull of the swept cable meets it."""
    from ..core import chain
    from ..mechanism import synthesis

    t1, t2 = synthesis.rom_grid(rec.rom_deg, n)
    Ts = chain.transforms(rec.tc.twist, rec.st.twist, t1, t2)
    act = rec.actuation
    cable_r = (hw.CABLE_D_MM if act is None or act.cable_diameter_mm is None else act.cable_diameter_mm) / 2
    rad = cable_r + clearance_mm
    _, parts, hardware = scene(parts_built, (config,)) if solids is None else solids
    items = [it for it in parts + hardware if config in it.configs]
    base, plat = cable_ends(rec, config)
    Tis = np.linalg.inv(Ts)
    hits = []
    for i in range(4):
        ends = {"shank": [(base[i], T[:3, :3] @ plat[i] + T[:3, 3]) for T in Ts],
                "platform": [(Ti[:3, :3] @ base[i] + Ti[:3, 3], plat[i]) for Ti in Tis]}
        caps = {b: [_capsule(a, c, rad) for a, c in v] for b, v in ends.items()}  # (frame, s0, s1, box): no solid yet
        boxes = {b: (np.array([c[3][0] for c in v]), np.array([c[3][1] for c in v])) for b, v in caps.items()}
        hbox = {b: (tuple(lo.min(0)), tuple(hi.max(0))) for b, (lo, hi) in boxes.items()}  # the swept cable's box
        for it in items:
            if it.body not in hbox or _own(it, i + 1, config) or not _overlap_bb(it.bbox, hbox[it.body]):  # the unit: housings
                continue
            lo, hi = boxes[it.body]
            for k in capsule_candidates(it, caps[it.body], boxes[it.body], rad):
                if _overlap_bb((lo[k], hi[k]), it.bbox) and (_capsule_solid(*caps[it.body][k][:3], rad) ^ it.solid).volume() > OVERLAP_MM3:
                    hits.append((i + 1, math.degrees(t1[k]), math.degrees(t2[k]), it.name))
    return CablePaths(config, len(Ts), clearance_mm, tuple(hits))


def _capsule(a, b, r, trim_mm=0.5):
    """(4 x 4 frame, s0, s1, box): a cylinder of radius r from a to b along the frame's z from s0 to s1
    (trimmed ``trim_mm`` at each end: the anchor exits); the box holds the round cylinder (so the
    12-sided solid of :func:`_capsule_solid`)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    L = float(np.linalg.norm(b - a))
    z = (b - a) / L
    x = np.cross([0.0, 0.0, 1.0], z) if abs(z[2]) < 0.9 else np.cross([1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(z, x), z, a
    p, q = a + trim_mm * z, a + (L - trim_mm) * z
    grow = r * np.sqrt(np.maximum(1.0 - z * z, 0.0)) + 1e-9
    return T, trim_mm, L - trim_mm, (tuple(np.minimum(p, q) - grow), tuple(np.maximum(p, q) + grow))


def _capsule_solid(T, s0, s1, r):
    """The capsule of :func:`_capsule` as a 12-sided manifold3d cylinder (shank or platform frame)."""
    return m3.Manifold.cylinder(s1 - s0, r, r, 12).translate([0.0, 0.0, s0]).transform(J.affine(T))


@dataclasses.dataclass(frozen=True)
class AssemblyReport:
    """Every assembly check of a part set: per configuration the named checks and the cable paths
    (enforced with and without the Turmell-Meter; ``meter`` repeats the former: docs/meter.md)."""

    checks: dict  # config -> tuple of Check (enforced)
    meter: dict  # config -> Check of the cables with the Turmell-Meter mounted (reported)

    @property
    def failed(self):
        return [(cfg, c) for cfg, cs in self.checks.items() for c in cs if not c.passed]

    def to_json(self):
        return {cfg: {"checks": [check_doc(c) for c in cs], "with_turmell_meter": check_doc(self.meter[cfg])}
                for cfg, cs in self.checks.items()}


_REPORTS = {}  # (design id, ids of the part objects) -> (the parts, kept alive, and their report): the checks of a part set once


def assembly_report(rec, parts_built, configs=CONFIGS):
    """Every assembly check and the cable paths of a part set (:class:`AssemblyReport`); made once per
    process for the same part objects (they are frozen), so writing a part set twice checks it once."""
    key = (rec.design_id, tuple(map(id, parts_built)), tuple(configs))
    if key in _REPORTS:
        return _REPORTS[key][1]
    report = _assembly_report(rec, parts_built, configs)
    if len(_REPORTS) >= 8:
        _REPORTS.pop(next(iter(_REPORTS)))
    _REPORTS[key] = (tuple(parts_built), report)
    return report


def _assembly_report(rec, parts_built, configs):
    solids = scene(parts_built, configs)  # made once: the checks and the cable paths of both configurations
    checks = check_assembly(parts_built, configs, solids)
    from . import actuator_checks  # the servo's load, fleet angle and fit (issue 27)

    act = actuator_checks.checks(rec, parts_built, part_manifolds(solids[1]))
    meter = {}
    for cfg in configs:
        paths = cable_paths(rec, parts_built, cfg, solids=solids)
        checks[cfg] = tuple(checks[cfg]) + (paths.check(meter=False),) + act + meter_checks(rec, solids, paths, cfg)
        meter[cfg] = paths.check(meter=True)
    return AssemblyReport(checks, meter)
