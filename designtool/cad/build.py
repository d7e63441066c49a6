"""Build the part set of a design into ``<out>/<design_id>/``.

Order of work: every part's constraints are checked first (a list of every violation, nothing
written); solids are built with manifold3d; each mesh is checked (:mod:`designtool.cad.mesh`) and
put in its print pose (lay flat, best turn on the bed less the printer's margin); a part that does
not fit is split into angular segments with two splice bolts on each side of every cut, each segment
posed and checked the same way. The bed fit is measured on the STL bytes that are written. Then the
folder is filled under a temporary name and swapped into place (:class:`designtool.io.files.FolderWriter`):
one binary STL per part (or segment), ``plates/plate_N.3mf`` (print plates, one per bed),
``assembly.3mf`` (one configuration in the shank frame at the neutral pose, not a print plate),
``manifest.json`` (the design manifest plus ``parts`` and ``build``), ``setup_sheet.md`` with PNG
renders (:mod:`designtool.cad.export`; ``renders=False`` leaves them out). With PrusaSlicer on PATH
every STL is sliced with a generated ``.ini`` of the printer profile (time, grams, off-bed check).
Files are byte-identical on a rerun.

Speed (docs/batch.md): the wall rays are cast on the manifold each mesh was read from
(:func:`designtool.cad.geometry.mesh_and_solid`); a split count whose sectors surely miss the bed is
skipped before any boolean (:func:`_sector_too_big`) and a count is dropped at its first failing
piece; splice bars are built once per process for each joint, radius and printer; 3MF files and
renders are written directly (no trimesh scene, no matplotlib).
"""
from __future__ import annotations

import copy
import dataclasses
import functools
import hashlib
import json
import math
import os
import pathlib
import sys

import numpy as np
import trimesh

from .. import __version__
from ..io import sheet
from ..io.files import FolderWriter, files_match, hash_files
from ..io.jsonio import dumps, read_json
from ..io.manifest import DesignRecord
from . import assembly as asm
from . import export
from . import geometry as g
from . import hardware as hw
from . import parts as P
from . import printers, slicer, strength
from . import unequal_split as US
from .mesh import MESH_CHECKS, bed_fit, check_mesh, footprint_fits, load_stl, plan_fits, pose_checks, print_pose, stl_bytes, wall_checks

ASSEMBLIES = P.CONFIGS
BUILD_HEIGHT_RANGE_MM = (1280.0, 2500.0)  # heights the part set is built for: below 1280 mm the WS31C modules, a bought
# sensor of fixed size, find no place on the meter base clear of the cables and the foot (the base eyelet keeps its 2 mm
# wall down there: its bolts step out to keep it from the Bowden socket, parts.common.eyelet_footprint); below 1200 the
# shank ring's strap slots and guides collide; tested at the ends), a narrower range than the design's input check
# (docs/parts.md "Heights")
DEFAULT_ASSEMBLY = "fixed"


@dataclasses.dataclass(frozen=True)
class BuiltPart:
    name: str
    description: str
    quantity: int
    segment: int | None
    segments: int
    stl: bytes  # the file as written (print pose on the bed)
    instances: tuple  # ((config, 4x4) ...) of this mesh in the assembly
    part_mesh: trimesh.Trimesh  # in the part frame (what the instances place)
    checks: dict
    bed_turn_deg: float
    joints: tuple = ()  # :class:`~designtool.cad.joints.Joint` this part's builder (or its split) places
    config: str = "both"  # "both", "fixed" or "reconfigurable"
    body: str = "platform"  # "platform" (moves with the foot), "shank" or "actuator"
    purchased: tuple = ()  # bought parts outside the joint model, per instance (PartSpec.purchased)
    read_back: trimesh.Trimesh | None = dataclasses.field(default=None, compare=False, repr=False)  # load_stl(stl), kept
    # the manifold ``part_mesh`` was read from (vertex for vertex, :func:`~designtool.cad.geometry.mesh_and_solid`),
    # kept so that the assembly checks place it instead of rebuilding a manifold from the mesh (issue 32)
    part_solid: object = dataclasses.field(default=None, compare=False, repr=False)

    def __getstate__(self):
        """Pickled (a process pool, a test's memo) without the manifold, which does not pickle: the assembly
        checks then make it from the mesh."""
        return {**self.__dict__, "part_solid": None}

    @property
    def file(self):
        return f"{self.name}.stl" if self.segment is None else f"{self.name}_seg{self.segment + 1}of{self.segments}.stl"

    @property
    def print_mesh(self):
        """The written STL as a slicer reads it (:func:`~designtool.cad.mesh.load_stl`); read once
        (by the bed fit) and kept: callers must not change it in place (copy first)."""
        if self.read_back is None:
            object.__setattr__(self, "read_back", load_stl(self.stl))
        return self.read_back


def _posed(mesh, printer, bodies=1, wall=True, plain=None, wall_solid=None, pose=None):
    """(checks, stl bytes, turn, the bytes read back) of a mesh in its print pose; bytes None if it does not fit. The
    wall check runs on ``plain`` (the mesh without engraving) when given, its rays cast on
    ``wall_solid`` (the manifold that mesh was read from) when given; ``pose``: the
    :func:`~designtool.cad.mesh.print_pose` of ``mesh`` when it is already known."""
    checks = check_mesh(mesh, bodies, wall=False)
    if wall:
        checks.update(wall_checks(plain if plain is not None else mesh, solid=wall_solid))
    posed, turn = print_pose(mesh, printer) if pose is None else pose
    if posed is None:
        checks.update(fits_bed=False, bed_slack_mm=None)
        checks["passed"] = False
        return checks, None, None, None
    data = stl_bytes(posed)
    back = load_stl(data)
    checks.update(bed_fit(back, printer))
    checks.update(pose_checks(posed, printer))  # overhang check of the pose (supports: printed with them)
    checks["passed"] = all(checks[k] for k in MESH_CHECKS + ("fits_bed",))
    return checks, data, turn, back


def _sector_too_big(xy, centre, k, start_deg, joints, printer, r_in, r_out):
    """True when some sector of a k-split surely misses the bed less the margin: the part's own
    vertices strictly inside a sector (less those in the splice bolt holes drilled before the cut)
    and the ring's edges where the two cuts cross them (polygon radii) belong to that piece, so if
    even their footprint fits no turn, the piece does not fit (a cheap rejection before any boolean;
    the pieces that are built are checked in full)."""
    c = np.asarray(centre, float)
    ang = np.degrees(np.arctan2(xy[:, 1] - c[1], xy[:, 0] - c[0]))
    keep = np.ones(len(xy), bool)
    for h in joints:
        keep &= np.linalg.norm(xy - np.asarray(h.p0, float), axis=1) > h.r + 0.05
    if isinstance(start_deg, (tuple, list)):
        return any(US.sector_misses(xy, ang, keep, c, a0, a1 - a0, printer, r_in, r_out) for a0, a1 in g.sector_bounds(k, start_deg))
    return any(US.sector_misses(xy, ang, keep, c, start_deg + 360.0 * i / k, 360.0 / k, printer, r_in, r_out) for i in range(k))


@functools.lru_cache(maxsize=64)
def _splice_bar_cached(joint, centre_r, printer, style, t):
    bar, solid = g.mesh_and_solid(g.splice_bar(joint, centre_r, style, t))
    bc, bdata, bt, bback = _posed(bar, printer, wall_solid=solid)
    return bar, bc, bdata, bt, bback, solid


def splice_bar_checked(joint, centre_r, printer, style="trap", t=hw.PLATE_T):
    """(mesh, checks, stl bytes, turn, stl read back, manifold) of the splice bar of a joint: built and checked once per
    process for each (joint, radius, printer, style), keyed on the exact floats (a rounded key would hand
    one patient's bar to another whose numbers differ in the last digits: not byte-identical);
    copies are handed out (the read-back mesh is shared: never changed in place)."""
    joint = tuple((float(r), float(d)) for r, d in joint)
    bar, bc, bdata, bt, bback, solid = _splice_bar_cached(joint, float(centre_r), printer, style, float(t))
    return bar.copy(), copy.deepcopy(bc), bdata, bt, bback, solid


def _pieces(s, k, start, joints):
    """[(engraved piece, plain piece)] of a k-split: cut in 2D when the part is a prism
    (:func:`~designtool.cad.geometry.split_profile`; the grooves clipped to each sector, 1 deg wider
    so that a groove the cut crosses is cut through), else the 3D sectors of the solid and of the
    engraved solid."""
    if s.layers:
        plain = g.split_profile(s.layers, s.split_centre, k, start, joints, P.splice_sinks(s))
        if s.marks is None:
            return [(p, p) for p in plain]
        clips = g.sector_wedges(s.split_centre, k, start, widen_deg=1.0)
        return [(p - s.marks.solid(w), p) for p, w in zip(plain, clips)]
    plain = g.split_sectors(s.solid, s.split_centre, k, start, joints)
    if s.marks is None:
        return [(p, p) for p in plain]
    return list(zip(g.split_sectors(s.solid - s.marks.solid(), s.split_centre, k, start, joints), plain))


def _layers_miss_bed(layers, xy, printer):
    """True when a stack of prisms (``PartSpec.layers``, plan points ``xy``) surely needs a split:
    the test :func:`~designtool.cad.mesh.print_pose` makes on the whole mesh
    (:func:`~designtool.cad.mesh.plan_fits`), made on the layers."""
    height = max(z0 + h for _, z0, h in layers) - min(z0 for _, z0, _ in layers)
    return not plan_fits(xy, height, printer)


def _layers_xy(layers):
    """The vertices (n, 2) of every layer of a stack of prisms: the plan points of its solid."""
    return np.vstack([np.asarray(p, float) for cs, _, _ in layers for p in cs.to_polygons()])


def _split(s, printer, xy=None, keepouts=()):
    """Smallest k in 2..8 whose sectors (and the splice bar) pass every check, or None; ``xy``
    (the plan points of the whole part) lets a k whose sectors cannot fit be skipped before building
    them, and a k is dropped at its first piece that fails. The cuts and splice bolts keep clear of
    the part's features and of ``s.keepouts`` and ``keepouts`` (other parts' feet, nuts, heads and
    splice bars on its faces, part frame)."""
    r_in, r_out = s.ring
    for k, start, joints in _split_plans(s, printer, xy, keepouts):
        built = []
        for piece, pl in _pieces(s, k, start, joints):
            pm, solid = g.mesh_and_solid(piece)
            pl_mesh, pl_solid = (None, solid) if s.marks is None else g.mesh_and_solid(pl)
            c, data, t, back = _posed(pm, printer, plain=pl_mesh, wall_solid=pl_solid)
            c["split_start_deg"] = start
            if isinstance(start, tuple):  # an unequal split: its cut angles (the first is its start)
                c["split_start_deg"], c["split_cuts_deg"] = start[0], list(start)
            built.append((pm, c, data, t, back, solid))
            if not c["passed"]:  # this k is out: no need to build and check its other pieces
                break
        if all(b[1]["passed"] for b in built):
            bar = splice_bar_checked(s.joint, (r_in + r_out) / 2, printer, P.bar_style(s), s.bar_t)
            if bar[1]["passed"]:
                return k, start, built, bar
    return None


def _split_plans(s, printer, xy=None, keepouts=()):
    """(k, start, joint holes) of each k in 2..8 with a split plan whose sectors may fit the bed (the
    cheap tests of :func:`_split`, before any piece is built)."""
    r_in, r_out = s.ring
    away = list(s.keepouts) + list(keepouts)
    for k in range(2, 9):
        plan = g.split_plan(s.split_centre, k, list(s.cuts), s.joint, r_in, r_out, s.start_candidates, s.through_ok,
                            keepouts=away, joint_d=P.splice_pocket_d(s))
        if plan is None:
            continue
        start, joints = plan
        if xy is not None and _sector_too_big(xy, s.split_centre, k, start, joints, printer, r_in, r_out):
            continue
        yield k, start, joints
    if s.unequal_split and xy is not None:  # no equal-sector plan: cuts where the part leaves room (docs/meter.md)
        yield from US.unequal_plans(s, printer, xy, away)


def max_platform_radius_mm(printer=None, lo=60.0, hi=180.0):
    """The largest platform ring radius whose bridge (one piece across the ring, 2 r + its ends long,
    not split) fits the printer's bed less the margin at some turn (to 0.5 mm; ``lo`` when none does):
    the optimiser's bound on the platform radius (docs/optimize.md)."""
    printer = printers.get_printer(printer)

    def fits(r):
        L, W = P.bridge_half_length(r), P.bridge_width(None) / 2
        return footprint_fits(np.array([[-L, -W], [L, -W], [L, W], [-L, W]]), printer.usable_mm)

    if fits(hi):
        return float(hi)
    a, b = lo, hi
    while b - a > 0.5:
        m = (a + b) / 2
        a, b = (m, b) if fits(m) else (a, m)
    return float(a)


def unsplittable_parts(rec: DesignRecord, printer=None, specs=None):
    """The ring parts of a design that no split can bring onto the bed (no plan whose sectors may fit:
    the cheap first tests of the build, no meshing, no solids: the 2D layers only); [] when each has a
    candidate. A fast screen for the optimiser (batch.parts_buildable) before it builds a design's parts
    in full. ``specs``: the builders' parts of ``rec`` (``P.BUILDERS`` in order) when the caller has them."""
    printer = printers.get_printer(printer)
    if specs is None:
        with g.no_solids():
            specs = [b(rec) for b in P.BUILDERS]
    first = {n for s in specs for n in s.avoid_bars_of}
    bars, out = {}, []
    for s in sorted(specs, key=lambda s: s.name not in first):
        if not s.layers or s.split_centre is None:
            continue
        xy = _layers_xy(s.layers)
        if not _layers_miss_bed(s.layers, xy, printer):
            continue
        avoid = _to_part_frame([c for n in s.avoid_bars_of for c in bars.get(n, ())], s.placements[0])
        plan = next(_split_plans(s, printer, xy, avoid), None)
        if plan is None:
            out.append(s.name)
            continue
        k, start, _ = plan
        for _cfg, T in _instances(s):
            bars.setdefault(s.name, []).extend(P.bar_keepouts(s, T, k, start))
    return out


def _instances(s, config_list=ASSEMBLIES):
    return tuple((c, T) for c in config_list for T in s.instances(c))


def _progress(items, quiet, desc):
    if quiet:
        return items
    from tqdm import tqdm

    return tqdm(items, desc=desc, unit="part", file=sys.stderr, leave=False)


def build_part_set(rec: DesignRecord, printer=None, quiet=True):
    """All parts of a design, checked and posed; raises ``ValueError`` listing every violated constraint."""
    from ..core import inputs

    printer = printers.get_printer(printer)
    inputs.in_range("height_mm (printed parts)", rec.patient.height_mm, *BUILD_HEIGHT_RANGE_MM, unit="mm")
    specs = [b(rec) for b in P.BUILDERS] + list(_actuator_specs(rec))
    violations = [v for s in specs for v in s.violations]
    if violations:
        raise ValueError(f"parts: impossible geometry ({len(violations)}): " + "; ".join(violations[:6])
                         + ("; ..." if len(violations) > 6 else ""))
    out, problems = {}, []
    bars = {}  # part name -> splice-bar keep-outs (shank frame) of its split
    first = {n for s in specs for n in s.avoid_bars_of}
    for s in _progress(sorted(specs, key=lambda s: s.name not in first), quiet, "parts"):  # a part whose bars another avoids first
        inst = _instances(s)
        avoid = _to_part_frame([c for n in s.avoid_bars_of for c in bars.get(n, ())], s.placements[0])
        xy = _layers_xy(s.layers) if s.layers and s.split_centre is not None and s.bodies == 1 else None
        if xy is not None and _layers_miss_bed(s.layers, xy, printer):
            # a prism that misses the bed is split in 2D without meshing it whole; its pieces are checked in full
            out[s.name] = _add_split(s, _split(s, printer, xy, avoid), inst, problems, bars, printer)
            continue
        # the plain solid is evaluated first, then the engraved solid from it (the order of evaluation
        # is part of the bytes: manifold3d may fold an unevaluated tree differently). The grooves lie
        # inside the plain footprint, so a part whose plain mesh misses the bed is split without
        # building its whole engraved mesh.
        plain, plain_solid = g.mesh_and_solid(s.solid)
        pose = print_pose(plain, printer)
        if pose[0] is not None or s.split_centre is None:
            mesh, mesh_solid = plain, plain_solid
            if s.marks is not None:
                mesh, mesh_solid = g.mesh_and_solid(s.solid - s.marks.solid())
                pose = print_pose(mesh, printer)
            checks, data, turn, back = _posed(mesh, printer, s.bodies, plain=plain, wall_solid=plain_solid, pose=pose)
            if checks["passed"]:
                out[s.name] = [BuiltPart(s.name, s.description, s.quantity, None, 1, data, inst, mesh, checks, turn, s.joints,
                                         s.config, s.body, purchased=s.purchased, read_back=back, part_solid=mesh_solid)]
                continue
            failed = [k for k in MESH_CHECKS + ("fits_bed",) if not checks[k]]
            problems.append(f"{s.name}: failed {', '.join(failed)} (min wall {checks['min_wall_mm']} mm)")
            continue
        checks = check_mesh(plain, s.bodies, wall=False)
        if not all(checks[k] for k in MESH_CHECKS):
            problems.append(f"{s.name}: failed {', '.join(k for k in MESH_CHECKS if not checks[k])}")
            continue
        out[s.name] = _add_split(s, _split(s, printer, np.asarray(plain.vertices[:, :2], float), avoid), inst, problems, bars, printer)
    if problems:
        raise ValueError("parts: " + "; ".join(problems))
    return [p for s in specs for p in out.get(s.name, ())]


def _actuator_specs(rec):
    """The cable drums and the actuator unit (:mod:`designtool.cad.parts.actuator`) of a design whose
    manifest names a motor; () for a manifest without a motor choice (made before there was one)."""
    from .parts import actuator

    if not isinstance((rec.document.get("actuation") or {}).get("motor_choice"), dict) or \
            not rec.document["actuation"]["motor_choice"].get("motor"):
        return ()
    return actuator.actuator_parts(rec)


def _to_part_frame(cuts, T):
    """2D cuts (shank frame xy) in the frame of a part placed by ``T`` (a turn about z and a move)."""
    Ti = np.linalg.inv(T)
    f = lambda p: tuple((Ti @ np.array([p[0], p[1], 0.0, 1.0]))[:2])
    return [dataclasses.replace(c, p0=f(c.p0), p1=f(c.p1)) for c in cuts]


def _add_split(s, res, inst, problems, bars, printer):
    """The pieces and the splice bar of a split (:func:`_split`'s result), their joints on the first
    piece, or [] and the reason there is none in ``problems``; the bars' footprint goes into ``bars``."""
    if res is None:
        X, Y = printer.usable_mm
        problems.append(f"{s.name}: no split into 2..8 segments fits the bed less the margin ({X:g} x {Y:g} mm) "
                        "with walls of at least 2 mm, clear of the parts and screws on its faces")
        return []
    k, start, built, (bar, bc, bdata, bt, bback, bsolid) = res
    joints = list(s.joints)
    bar_inst = []
    for cfg, T in inst:
        joints += P.splice_joints(s, T, k, start, cfg)
        bars.setdefault(s.name, []).extend(P.bar_keepouts(s, T, k, start))
        for j in range(k):
            bar_inst.append((cfg, P.splice_bar_placement(s, T, g.cut_angles(k, start)[j])))
    out = [BuiltPart(s.name, s.description, s.quantity, i, k, data, inst, pm, c, t, tuple(joints) if i == 0 else (), s.config,
                     s.body, purchased=s.purchased if i == 0 else (), read_back=back, part_solid=solid)
           for i, (pm, c, data, t, back, solid) in enumerate(built)]
    style = {"trap": "nut traps", "counterbore": "button-head counterbores", "plain": "plain holes"}[P.bar_style(s)]
    out.append(BuiltPart(f"{s.name}_splice", f"splice bar for the {k} butt joints of {s.name}: 2 x M4 each side, {style}",
                         k * s.quantity, None, 1, bdata, tuple(bar_inst), bar, bc, bt, (), s.config, s.body, read_back=bback,
                         part_solid=bsolid))
    return out


def assembly_meshes(parts, config=DEFAULT_ASSEMBLY):
    """(instance name, mesh in the shank frame) of every printed part in one configuration."""
    out = []
    for p in parts:
        n = 0
        for cfg, T in p.instances:
            if cfg != config:
                continue
            m = p.part_mesh.copy()
            m.apply_transform(T)
            n += 1
            out.append((f"{p.file[:-4]}#{n}", m))
    return out


def hardware_meshes(parts, config=DEFAULT_ASSEMBLY, body=None):
    """(item name, mesh in the shank frame) of every screw, washer, nut and spacer of one
    configuration (:mod:`designtool.cad.joints`), for the assembly view; ``body`` "platform" or
    "shank": only the hardware of the parts on that body."""
    out = []
    for j in asm.config_joints(parts, config):
        if body is not None and j.body != body:
            continue
        for n, s in j.items():
            out.append((f"{j.group} / {j.name} / {n}", g.to_trimesh(s, 0.0)))
    return out


def build_loads(rec: DesignRecord, loads=None):
    """The loads of a build's strength check: ``loads`` as given, else the design's own
    (:meth:`designtool.cad.strength.Loads.for_record`: the actuation section's peak tensions)."""
    return strength.Loads.for_record(rec) if loads is None else loads


def inputs_hash(rec: DesignRecord, printer, assembly=DEFAULT_ASSEMBLY, loads=None, renders=True):
    """Hash of everything a build depends on: manifest, printer, assembly, loads, version, hardware
    (and ``renders`` when they are left out)."""
    inp = {"design": rec.document, "printer": printer.to_json(), "assembly": assembly,
           "loads": dataclasses.asdict(build_loads(rec, loads)), "version": __version__,
           "hardware": {k: repr(v) for k, v in vars(hw).items() if k.isupper()}}
    if not renders:
        inp["renders"] = False
    blob = json.dumps(inp, sort_keys=True).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def _totals(parts_json, printer, config=None):
    """Print totals of every part (``config`` None) or of the parts one configuration needs."""
    if config is not None:
        parts_json = [q for q in parts_json if q["config"] in ("both", config)]
    sliced = [q for q in parts_json if q.get("slicer") and q["slicer"].get("ok")]
    complete = len(sliced) == len(parts_json)
    t = sum(q["slicer"]["print_time_s"] * q["quantity"] for q in sliced)
    grams = sum(q["slicer"]["filament_g"] * q["quantity"] for q in sliced)
    solid = sum(q["mass_g"] * q["quantity"] for q in parts_json)
    price = printer.material.price_per_kg
    return {"sliced": complete, "print_time_s": t if complete else None, "filament_g": round(grams, 2) if complete else None,
            "cost": round(grams / 1000.0 * price, 2) if complete else None, "price_per_kg": price,
            "currency": printer.material.currency, "solid_mass_g": round(solid, 2), "files": len(parts_json),
            "pieces": sum(q["quantity"] for q in parts_json)}


def _umask_mode():
    um = os.umask(0)
    os.umask(um)
    return 0o777 & ~um


def write_build(rec: DesignRecord, parts, out_root, printer=None, do_slice="auto", assembly=DEFAULT_ASSEMBLY, loads=None,
                quiet=True, renders=True):
    """Write the folder ``out_root/<design_id>`` atomically (``renders=False``: no PNGs); returns its path."""
    printer = printers.get_printer(printer)
    loads = build_loads(rec, loads)
    results = strength.evaluate(rec, printer, loads, splits=strength.splits_of(parts))
    if any(p.name == "actuator_unit" for p in parts):
        from .parts import actuator

        results = list(results) + list(actuator.strength(rec, printer))
    check = strength.strength_check(results)
    report = asm.assembly_report(rec, parts)
    if report.failed:
        raise ValueError("parts: the assembly fails " + "; ".join(f"{c.name} ({cfg} rings): {c.detail}" for cfg, c in report.failed[:3]))
    with FolderWriter(out_root, rec.design_id) as out:
        os.chmod(out.tmp, _umask_mode())
        parts_json = []
        use_slicer = (do_slice == "auto" and slicer.find() is not None) or do_slice is True
        for p in _progress(parts, quiet, "write + slice" if use_slicer else "write"):
            stl = out.write_bytes(p.file, p.stl)
            m = p.print_mesh
            entry = {"name": p.name, "file": p.file, "description": p.description, "quantity": p.quantity,
                     "segment": None if p.segment is None else p.segment + 1, "segments": p.segments,
                     "volume_mm3": round(float(m.volume), 3),
                     "mass_g": round(float(m.volume) / 1000.0 * printer.material.density_g_cm3, 3),
                     "bbox_mm": [round(float(v), 3) for v in m.extents], "bed_turn_deg": p.bed_turn_deg,
                     "config": p.config, "checks": p.checks, "slicer": None}
            if use_slicer:
                res = slicer.slice_stl(stl, printer, supports=bool(p.checks.get("supports", False)))
                entry["slicer"] = res
                if res.get("ok") is False:
                    raise ValueError(f"parts: {p.file} does not slice on {printer.name}: {res.get('error')}")
            parts_json.append(entry)
        plates = export.plates(parts, printer)
        for i, data in enumerate(plates):
            _write_nested(out, f"plates/plate_{i + 1}.3mf", data)
        meshes = assembly_meshes(parts, assembly)
        out.write_bytes("assembly.3mf", export.assembly_3mf(meshes + hardware_meshes(parts, assembly)))
        if renders:
            out.write_bytes("render_assembly.png", export.render_png([m for _, m in meshes],
                                                                     f"assembly {rec.design_id} ({assembly} rings)"))
            for name in sorted({p.name for p in parts}):
                out.write_bytes(f"render_{name}.png", export.render_png([p.print_mesh for p in parts if p.name == name][:1],
                                                                        name, size=export.PART_RENDER_SIZE_PX))
        totals = _totals(parts_json, printer)
        totals["by_assembly"] = {c: _totals(parts_json, printer, c) for c in ASSEMBLIES}
        full = dict(rec.document)
        full["parts"] = parts_json
        full["build"] = {"printer": printer.to_json(), "assembly": assembly, "min_wall_mm": hw.MIN_WALL_MM,
                         "plates": len(plates), "totals": totals,
                         "loads": {"cable_tension_n": list(loads.cable_tension_n), "foot_load_n": loads.foot_load_n,
                                   "source": loads.source},
                         "strength": [r.to_json() for r in results], "checks": [check],
                         "assembly_checks": report.to_json(),
                         "bom": export.bom(rec, parts), "inputs_hash": inputs_hash(rec, printer, assembly, loads, renders),
                         "complete": True}
        if not renders:
            full["build"]["renders"] = False
        sheet_md = export.setup_sheet(rec, parts, parts_json, full["build"], printer, renders)
        out.write_text("setup_sheet.md", sheet_md)
        out.write_text(sheet.HTML_NAME, sheet.sheet_html(sheet_md, out.tmp))  # printable, the renders embedded
        out.write_bytes(sheet.PDF_NAME, sheet.sheet_pdf(sheet_md, out.tmp))
        full["build"]["files"] = hash_files(out.tmp)  # every file but manifest.json, plates/ included (sha256)
        out.write_text("manifest.json", dumps(full))
        return out.commit()


def _write_nested(out, name, data):
    """``name`` (``sub/file``) written through the folder writer, its subfolder made with the user's umask."""
    sub = out.path(name).parent
    if not sub.exists():
        sub.mkdir(parents=True)
        os.chmod(sub, _umask_mode())
    return out.write_bytes(name, data)


def is_up_to_date(rec: DesignRecord, out_root, printer=None, assembly=DEFAULT_ASSEMBLY, loads=None, renders=True):
    """True when ``out_root/<design_id>`` was built complete from the same inputs (printer, assembly,
    loads, ``renders`` among them) and holds exactly the files its manifest lists, with their sha256
    (plates/ included; a build without renders is not taken for one with them, nor the reverse). A
    missing, corrupt or foreign manifest means "rebuild"."""
    printer = printers.get_printer(printer)
    folder = pathlib.Path(out_root) / rec.design_id
    try:
        m = read_json("build manifest", folder / "manifest.json")
    except ValueError:
        return False
    b = m.get("build") if isinstance(m, dict) else None
    if not isinstance(b, dict):
        return False
    return (b.get("complete") is True and b.get("inputs_hash") == inputs_hash(rec, printer, assembly, loads, renders)
            and files_match(folder, b.get("files")))


def build(rec: DesignRecord, out_root, printer=None, do_slice="auto", assembly=DEFAULT_ASSEMBLY, loads=None, quiet=True,
          renders=True):
    """Parts of a design, checked and written into ``out_root/<design_id>``; returns the folder.
    ``printer``: a profile, its name or file, or a bare bed size (X, Y, Z) on the default profile;
    ``loads`` None: the design's own (:func:`build_loads`)."""
    from ..core import inputs

    printer = printers.get_printer(printer)
    assembly = inputs.one_of("assembly", assembly, ASSEMBLIES)
    parts = build_part_set(rec, printer, quiet)
    return write_build(rec, parts, out_root, printer, do_slice, assembly, loads, quiet, renders)
