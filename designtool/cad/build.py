"""Build the part set of a design into ``cad_out/<design_id>/``.

Order of work: every part's constraints are checked first (a list of every violation, nothing
written); solids are built with manifold3d; each mesh is checked (watertight, consistent winding,
body count, positive volume, minimum wall by inward rays, fits the bed after the best turn about
z); a part larger than the bed is split into angular segments with bolted lap joints, each checked
the same way; then the folder is written in a temporary directory and renamed into place:
one binary STL per part (or segment) laid on the bed, ``assembly.3mf`` (parts at their assembly
positions, shank frame, mm), ``manifest.json`` (the design manifest plus the ``parts`` list),
``setup_sheet.md`` with PNG renders. Files are byte-identical on a rerun. Slicing with PrusaSlicer
(when on PATH) records its print time and filament per part.
"""
from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import math
import os
import pathlib
import shutil
import tempfile
import zipfile

import numpy as np
import trimesh

from .. import __version__, validate
from . import geometry as g
from . import hardware as hw
from . import parts as P
from . import slicer

DEFAULT_OUT = pathlib.Path(__file__).resolve().parents[2] / "cad_out"


@dataclasses.dataclass(frozen=True)
class BuiltPart:
    name: str
    description: str
    quantity: int
    segment: int | None
    segments: int
    print_mesh: trimesh.Trimesh  # laid on the bed
    assembly_mesh: trimesh.Trimesh | None  # whole part at its assembly position (first segment only)
    checks: dict
    bed_turn_deg: float

    @property
    def file(self):
        return f"{self.name}.stl" if self.segment is None else f"{self.name}_seg{self.segment + 1}of{self.segments}.stl"


def validate_bed(bed):
    if len(bed) != 3:
        raise ValueError("bed: needs three sizes X Y Z in mm")
    return tuple(validate.in_range(f"bed.{k}", v, 20, 2000, unit="mm") for k, v in zip("XYZ", bed))


def _fit_turn(mesh, bed):
    """Smallest turn about z (deg, 1 deg steps, 0 and 90 first) that puts the footprint on the bed, or None."""
    X, Y, Z = bed
    if mesh.extents[2] > Z + 1e-9:
        return None
    xy = mesh.vertices[:, :2]
    if len(xy) > 64:
        from scipy.spatial import ConvexHull

        xy = xy[ConvexHull(xy).vertices]
    order = np.array([0, 90] + [d for d in range(1, 180) if d != 90], float)
    t = np.radians(order)
    u = np.stack([np.cos(t), np.sin(t)], -1)  # (A, 2)
    v = np.stack([-np.sin(t), np.cos(t)], -1)
    px, py = xy @ u.T, xy @ v.T  # (n, A)
    fits = (np.ptp(px, 0) <= X + 1e-9) & (np.ptp(py, 0) <= Y + 1e-9)
    return float(order[np.argmax(fits)]) if fits.any() else None


def _lay_on_bed(mesh, turn_deg, bed):
    m = mesh.copy()
    R = trimesh.transformations.rotation_matrix(math.radians(turn_deg), [0, 0, 1])
    m.apply_transform(R)
    lo, hi = m.bounds
    m.apply_translation([bed[0] / 2 - (lo[0] + hi[0]) / 2, bed[1] / 2 - (lo[1] + hi[1]) / 2, -lo[2]])
    return m


def min_wall_mm(mesh, samples=128, seed=0):
    """Smallest local thickness at sampled faces: a ray from each face centroid along the inward
    normal to the next surface (manifold3d ``ray_cast`` on the mesh as written; it also refuses a
    mesh that is not a manifold)."""
    import manifold3d as m3

    solid = m3.Manifold(m3.Mesh(np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces, np.uint32)))
    if solid.status() != m3.Error.NoError:
        return float("nan")
    rng = np.random.default_rng(seed)
    n = len(mesh.faces)
    idx = np.sort(rng.choice(n, min(samples, n), replace=False))
    span = float(np.linalg.norm(mesh.extents)) + 1.0
    best = float("inf")
    eps = 0.01
    for p, d in zip(mesh.triangles_center[idx], mesh.face_normals[idx]):
        # start just outside the face: the first hit enters through it, the second leaves the wall
        hits = solid.ray_cast((p + eps * d).tolist(), (p - span * d).tolist())  # distance is a fraction of the segment
        if len(hits) >= 2 and abs(hits[0].distance * (span + eps) - eps) < 1e-3:
            best = min(best, float(np.linalg.norm(np.asarray(hits[1].position) - np.asarray(hits[0].position))))
    return best if np.isfinite(best) else float("nan")


MESH_CHECKS = ("watertight", "winding_consistent", "one_body", "volume_positive", "min_wall_ok")


def check_mesh(mesh, bed, bodies=1, wall=True):
    """Printability checks of one mesh; ``wall=False`` skips the ray wall check (a part that will
    be split is checked segment by segment instead)."""
    turn = _fit_turn(mesh, bed)
    wall = min_wall_mm(mesh) if wall else float("inf")
    checks = {
        "watertight": bool(mesh.is_watertight),
        "winding_consistent": bool(mesh.is_winding_consistent),
        "bodies": int(mesh.body_count),
        "one_body": int(mesh.body_count) == bodies,
        "volume_positive": bool(mesh.volume > 0),
        "min_wall_mm": round(wall, 4) if np.isfinite(wall) else None,
        "min_wall_ok": bool(wall >= hw.MIN_WALL_MM - 1e-3),
        "fits_bed": turn is not None,
    }
    checks["passed"] = all(checks[k] for k in MESH_CHECKS + ("fits_bed",))
    return checks, turn


def _split(s, bed):
    """Smallest k in 2..8 whose sectors (and the splice bars) pass every check, or None."""
    r_in, r_out, joint_r = s.ring
    for k in range(2, 9):
        plan = g.split_plan(s.split_centre, k, list(s.cuts), joint_r, r_in, r_out, s.start_candidates, s.through_ok)
        if plan is None:
            continue
        start, joints = plan
        if joint_r is None:  # hole rows: the splice bolts use the neighbouring positions
            half_gap = (r_in + r_out) / 2 * math.sin(math.radians(hw.RECONFIG_STEP_DEG))
        else:
            half_gap = 10.0
        pieces = g.split_sectors(s.solid, s.split_centre, k, start, joints)
        built = []
        for piece in pieces:
            pm = g.to_trimesh(piece)
            c, t = check_mesh(pm, bed, 1)
            c["split_start_deg"] = start
            built.append((pm, c, t))
        if all(c["passed"] for _, c, _ in built):
            bar = g.to_trimesh(g.splice_bar(half_gap))
            bc, bt = check_mesh(bar, bed, 1)
            if bc["passed"]:
                return k, built, (bar, bc, bt)
    return None


def build_part_set(doc, bed=hw.DEFAULT_BED_MM):
    """All parts of a design, checked; raises ``ValueError`` listing every violated constraint."""
    bed = validate_bed(bed)
    specs = [b(doc) for b in P.BUILDERS]
    violations = [v for s in specs for v in s.violations]
    if violations:
        raise ValueError("parts: impossible geometry: " + "; ".join(violations))
    out, problems = [], []
    for s in specs:
        mesh = g.to_trimesh(s.solid)
        assembly = mesh.copy()
        assembly.apply_translation(s.placement)
        checks, turn = check_mesh(mesh, bed, s.bodies, wall=s.split_centre is None or _fit_turn(mesh, bed) is not None)
        if checks["passed"]:
            out.append(BuiltPart(s.name, s.description, s.quantity, None, 1, _lay_on_bed(mesh, turn, bed), assembly, checks, turn))
            continue
        if not checks["fits_bed"] and s.split_centre is not None and all(checks[k] for k in MESH_CHECKS):
            res = _split(s, bed)
            if res is not None:
                k, built, (bar, bc, bt) = res
                for i, (pm, c, t) in enumerate(built):
                    out.append(BuiltPart(s.name, s.description, s.quantity, i, k, _lay_on_bed(pm, t, bed),
                                         assembly if i == 0 else None, c, t))
                out.append(BuiltPart(f"{s.name}_splice", f"splice bar for the {k} butt joints of {s.name} (M4 bolts)",
                                     k * s.quantity, None, 1, _lay_on_bed(bar, bt, bed), None, bc, bt))
                continue
            problems.append(f"{s.name}: no split into 2..8 segments fits the bed {bed[0]:g} x {bed[1]:g} x {bed[2]:g} mm "
                            "with walls of at least 2 mm")
            continue
        failed = [k for k in MESH_CHECKS + ("fits_bed",) if not checks[k]]
        problems.append(f"{s.name}: failed {', '.join(failed)} (min wall {checks['min_wall_mm']} mm)")
    if problems:
        raise ValueError("parts: " + "; ".join(problems))
    return out


# -- outputs -----------------------------------------------------------------------------------
def _stl_bytes(mesh):
    return trimesh.exchange.stl.export_stl(mesh)


def _deterministic_zip(data):
    """Rewrite a zip (3MF) with fixed timestamps and the random UUIDs trimesh writes replaced by
    name-based ones, so that the same assembly gives the same bytes."""
    import re
    import uuid

    src = zipfile.ZipFile(io.BytesIO(data))
    counter = iter(range(10 ** 9))

    def fix(m):
        return f'UUID="{uuid.uuid5(uuid.NAMESPACE_URL, f"designtool/3mf/{next(counter)}")}"'

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as dst:
        for name in sorted(src.namelist()):
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            body = src.read(name)
            if name.endswith(".model"):
                body = re.sub(rb'UUID="[0-9a-fA-F-]{36}"', lambda m: fix(m).encode(), body)
            dst.writestr(info, body)
    return buf.getvalue()


def _assembly_3mf(parts):
    scene = trimesh.Scene()
    for p in parts:
        if p.assembly_mesh is not None:
            scene.add_geometry(p.assembly_mesh, node_name=p.name, geom_name=p.name)
    return _deterministic_zip(trimesh.exchange.threemf.export_3MF(scene))


def render_png(meshes, path, title, elev=35.0, azim=-60.0):
    """Flat-shaded isometric render with matplotlib (no GL needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    e, a = math.radians(elev), math.radians(azim)
    view = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    right = np.cross([0, 0, 1.0], view)
    right /= np.linalg.norm(right)
    up = np.cross(view, right)
    light = view * 0.6 + up * 0.5 + right * 0.3
    light /= np.linalg.norm(light)
    polys, shades, depth = [], [], []
    for k, m in enumerate(meshes):
        tri = m.triangles
        n = m.face_normals
        keep = n @ view > 0
        tri, n = tri[keep], n[keep]
        polys.append(np.stack([tri @ right, tri @ up], -1))
        base = np.array(matplotlib.colormaps["tab10"](k % 10)[:3])
        shades.append(np.clip(0.35 + 0.65 * np.abs(n @ light), 0, 1)[:, None] * base)
        depth.append(tri.mean(1) @ view)
    if not polys:
        return
    P2 = np.concatenate(polys)
    C = np.concatenate(shades)
    order = np.argsort(np.concatenate(depth), kind="stable")
    fig, ax = plt.subplots(figsize=(6, 5), dpi=100)
    ax.add_collection(PolyCollection(P2[order], facecolors=C[order], edgecolors=C[order], linewidths=0.3))
    lo, hi = P2.reshape(-1, 2).min(0), P2.reshape(-1, 2).max(0)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(title, fontsize=10)
    fig.savefig(path, metadata={"Software": None}, bbox_inches="tight")
    plt.close(fig)


def inputs_hash(doc, bed):
    blob = json.dumps({"design": doc, "bed": list(bed), "version": __version__,
                       "hardware": {k: v for k, v in vars(hw).items() if k.isupper()}}, sort_keys=True).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def nearest_position(angle_deg, step=hw.RECONFIG_STEP_DEG):
    k = int(round((angle_deg % 360.0) / step)) % int(round(360 / step))
    return k * step, ((angle_deg - k * step + 180.0) % 360.0) - 180.0


def setup_sheet(doc, parts_json):
    pid = doc["design_id"]
    p = doc["patient"]
    pp, pb = doc["pivot"]["platform"], doc["pivot"]["base"]
    lines = [f"# Setup sheet - design {pid}", "",
             f"Patient: H = {p['height_mm']:.1f} mm, {p['side']} foot, sex {p['sex']}, axes from {p['axis_source']}.",
             "Lengths in mm, angles in degrees, shank frame (x anterior, y to the patient's left, z toward the knee).", "",
             "## Anchors", "",
             "Angles about the pivot of each ring (what a technician sets on a ring centred there). The reconfigurable "
             f"rings have a hole every {hw.RECONFIG_STEP_DEG:g} deg; the table gives the hole to use and the residual.", "",
             "| cable | platform angle | platform hole | residual [deg / mm] | base angle | base hole | residual [deg / mm] |",
             "|---|---|---|---|---|---|---|"]
    rp, rb = doc["radii_mm"]["robot_platform"], doc["radii_mm"]["robot_base"]
    for a in doc["anchors"]:
        ap, ab = a["platform_angle_about_pivot_deg"], a["base_angle_about_pivot_deg"]
        hp, ep = nearest_position(ap)
        hb, eb = nearest_position(ab)
        lines.append(f"| {a['cable']} | {ap:.2f} | {hp:g} | {ep:+.2f} / {math.radians(abs(ep)) * rp:.1f} | {ab:.2f} | {hb:g} | "
                     f"{eb:+.2f} / {math.radians(abs(eb)) * rb:.1f} |")
    lines += ["", "## Cable lengths", "", "| TC [deg] | ST [deg] | cable 1 | cable 2 | cable 3 | cable 4 |", "|---|---|---|---|---|---|"]
    for q in doc["poses"]:
        lines.append(f"| {q['talocrural_deg']:g} | {q['subtalar_deg']:g} | " + " | ".join(f"{v:.1f}" for v in q["cable_length_mm"]) + " |")
    lines += ["", "## Slider and guide offsets", "",
              f"- Platform: the pivot is at ({pp[0]:.1f}, {pp[1]:.1f}) mm from the plate centre. Set the x slider to "
              f"{-pp[0]:+.1f} mm and the y slider to {-pp[1]:+.1f} mm so that the sole plate centre sits under the ankle "
              "and the ring is centred on the pivot.",
              f"- Base: centre the shank ring on the base pivot, ({pb[0]:.1f}, {pb[1]:.1f}) mm from the tube axis, with the "
              "radial centering guides.",
              f"- Foot length: about {doc['proportions']['foot_length_mm']:.0f} mm; set the forefoot plate on the ruler slot.", "",
              "## Parts", "", "| part | file | qty | mass [g] | print time | checks |", "|---|---|---|---|---|---|"]
    for q in parts_json:
        s = q.get("slicer") or {}
        lines.append(f"| {q['name']} | {q['file']} | {q['quantity']} | {q['mass_g']:.1f} | {s.get('print_time', '-')} | "
                     f"{'pass' if q['checks']['passed'] else 'FAIL'} |")
    lines += ["", "## Renders", "", "![assembly](render_assembly.png)", ""]
    for name in sorted({q["name"] for q in parts_json}):
        lines.append(f"![{name}](render_{name}.png)")
    return "\n".join(lines) + "\n"


def write_build(doc, parts, out_root=DEFAULT_OUT, bed=hw.DEFAULT_BED_MM, do_slice="auto"):
    """Write the folder atomically; returns its path."""
    out_root = pathlib.Path(out_root)
    out_root.mkdir(parents=True, exist_ok=True)
    dest = out_root / doc["design_id"]
    tmp = pathlib.Path(tempfile.mkdtemp(prefix=f".{doc['design_id']}.", dir=out_root))
    try:
        parts_json = []
        use_slicer = (do_slice == "auto" and slicer.find() is not None) or do_slice is True
        for p in parts:
            (tmp / p.file).write_bytes(_stl_bytes(p.print_mesh))
            m = p.print_mesh
            entry = {"name": p.name, "file": p.file, "description": p.description, "quantity": p.quantity,
                     "segment": None if p.segment is None else p.segment + 1, "segments": p.segments,
                     "volume_mm3": round(float(m.volume), 3),
                     "mass_g": round(float(m.volume) / 1000.0 * hw.PLA_DENSITY_G_CM3, 3),
                     "bbox_mm": [round(float(v), 3) for v in m.extents], "bed_turn_deg": p.bed_turn_deg,
                     "checks": p.checks, "slicer": None}
            if use_slicer:
                gcode = tmp / (p.file[:-4] + ".gcode")
                res = slicer.slice_stl(tmp / p.file, gcode, bed)
                if gcode.exists():
                    gcode.unlink()
                entry["slicer"] = res
                if res.get("ok") is False:
                    raise ValueError(f"parts: {p.file} does not slice: {res.get('error')}")
            parts_json.append(entry)
        (tmp / "assembly.3mf").write_bytes(_assembly_3mf(parts))
        render_png([p.assembly_mesh for p in parts if p.assembly_mesh is not None], tmp / "render_assembly.png",
                   f"assembly {doc['design_id']}")
        for name in sorted({p.name for p in parts}):
            render_png([p.print_mesh for p in parts if p.name == name][:1], tmp / f"render_{name}.png", name)
        full = dict(doc)
        full["parts"] = parts_json
        full["build"] = {"bed_mm": list(bed), "pla_density_g_cm3": hw.PLA_DENSITY_G_CM3, "min_wall_mm": hw.MIN_WALL_MM,
                         "inputs_hash": inputs_hash(doc, bed), "complete": True}
        (tmp / "setup_sheet.md").write_text(setup_sheet(doc, parts_json))
        (tmp / "manifest.json").write_text(json.dumps(full, indent=2) + "\n")
        old = None
        if dest.exists():
            old = out_root / f".{doc['design_id']}.old.{os.getpid()}"
            dest.rename(old)
        tmp.rename(dest)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return dest
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def is_up_to_date(doc, out_root, bed):
    f = pathlib.Path(out_root) / doc["design_id"] / "manifest.json"
    if not f.exists():
        return False
    try:
        m = json.loads(f.read_text())
    except json.JSONDecodeError:
        return False
    b = m.get("build", {})
    return b.get("complete") is True and b.get("inputs_hash") == inputs_hash(doc, bed) and all(
        (f.parent / q["file"]).exists() for q in m.get("parts", []))


def build(doc, out_root=DEFAULT_OUT, bed=hw.DEFAULT_BED_MM, do_slice="auto"):
    from ..manifest import validate_manifest

    validate_manifest(doc)
    bed = validate_bed(bed)
    parts = build_part_set(doc, bed)
    return write_build(doc, parts, out_root, bed, do_slice)


# -- CLI ---------------------------------------------------------------------------------------
def add_build_cli(sub, name):
    from ..cli import add_patient_options

    q = sub.add_parser(name, help="write the printable parts of a design into cad_out/<design_id>/")
    add_patient_options(q)
    q.add_argument("--design", metavar="FILE", help="a design manifest (designtool design --out FILE)")
    q.add_argument("--out", metavar="DIR", default=str(DEFAULT_OUT))
    q.add_argument("--bed", type=float, nargs=3, metavar=("X", "Y", "Z"), default=list(hw.DEFAULT_BED_MM))
    q.add_argument("--no-slice", action="store_true", help="skip PrusaSlicer even when it is on PATH")
    q.set_defaults(func=cmd_build)


def cmd_build(a):
    from ..manifest import design_from_args, load_manifest

    bed = validate_bed(a.bed)
    doc = load_manifest(a.design) if a.design else design_from_args(a).to_json()
    path = build(doc, a.out, bed, do_slice=False if a.no_slice else "auto")
    m = json.loads((path / "manifest.json").read_text())
    print(f"design {m['design_id']}: {len(m['parts'])} files in {path}")
    for q in m["parts"]:
        s = q["slicer"] or {}
        sl = f"  {s.get('print_time', '')}, {s.get('filament_g', 0):.0f} g" if s.get("ok") else ""
        print(f"  {q['file']:44s} x{q['quantity']}  {q['mass_g']:7.1f} g  {'ok' if q['checks']['passed'] else 'FAIL'}{sl}")
    return 0


def demo():
    """``make demo``: the default patient's design summary, then its parts."""
    from ..cli import ankle_text
    from ..manifest import build_design, summary_text

    d = build_design()
    print(ankle_text(d.model))
    print()
    print(summary_text(d))
    print()
    import argparse

    return cmd_build(argparse.Namespace(design=None, out=str(DEFAULT_OUT), bed=list(hw.DEFAULT_BED_MM), no_slice=False,
                                        height_mm=None, sex=None, percentile=None, side="right", axes_variant=None,
                                        angles=None, axes=None, population=None, rom_tc=None, rom_st=None, pose=[]))
