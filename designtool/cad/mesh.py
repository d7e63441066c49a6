"""Mesh checks of a part as a slicer reads it, the print orientation and the bed fit.

The orientation is chosen once and applied to the mesh that is written: lay flat (the builders'
frames already put the flat face on z = 0; :func:`lay_flat` moves it to z = 0 and refuses a mesh
without a flat underside), then turn about z to the best fit on the bed less the margin, then
centre on the bed. :func:`bed_fit` measures the STL bytes as written, never a recomputed pose.
"""
from __future__ import annotations

import io
import math

import numpy as np
import trimesh

from . import hardware as hw

TURN_STEP_DEG = 0.5


def bed_size(bed):
    """A bed size (X, Y, Z) in mm, each 20..2000 (input check)."""
    from ..core import inputs

    if len(bed) != 3:
        raise ValueError("bed: needs three sizes X Y Z in mm (each 20..2000)")
    return tuple(inputs.in_range(f"bed.{k}", v, 20, 2000, unit="mm") for k, v in zip("XYZ", bed))


def _hull_xy(xy):
    xy = np.asarray(xy, float)
    if len(xy) > 64:
        from scipy.spatial import ConvexHull

        xy = xy[ConvexHull(xy).vertices]
    return xy


_TURNS_DEG = np.array([0.0, 90.0] + [d for d in np.arange(0.0, 180.0, TURN_STEP_DEG) if d not in (0.0, 90.0)])


def _turn_slack(xy, usable_xy):
    """Slack (mm) on the usable bed of the plan points ``xy`` at each turn of ``_TURNS_DEG``."""
    X, Y = usable_xy
    xy = _hull_xy(xy)
    t = np.radians(_TURNS_DEG)
    c, s = np.cos(t), np.sin(t)
    px = xy[:, :1] * c - xy[:, 1:] * s  # x of rz(t) @ v, (n, A)
    py = xy[:, :1] * s + xy[:, 1:] * c
    return np.minimum(X - np.ptp(px, 0), Y - np.ptp(py, 0))


def footprint_fits(xy, usable_xy):
    """True when the plan points ``xy`` (n, 2) fit the usable bed at some turn of :func:`best_turn_deg`
    (a subset of a part's points that does not fit proves the part does not fit)."""
    return bool(_turn_slack(xy, usable_xy).max() >= 0)


def plan_fits(xy, height_mm, printer):
    """True when a part of plan points ``xy`` (n, 2) and height ``height_mm`` fits the printer: not
    taller than the bed, and some turn of :func:`best_turn_deg` fits the bed less the margin (the test
    of :func:`print_pose`)."""
    return height_mm <= printer.bed_mm[2] + 1e-9 and footprint_fits(xy, printer.usable_mm)


def best_turn_deg(mesh, usable_xy):
    """Turn about +z (deg, right-handed, applied as ``rz(turn) @ v``) with the largest slack on the
    usable bed, 0 and 90 preferred on ties; None if no turn fits."""
    order = _TURNS_DEG
    slack = _turn_slack(mesh.vertices[:, :2], usable_xy)
    if slack.max() < 0:
        return None
    # prefer 0 / 90 if they fit with at least 1 mm: a square-on part is easier to check by eye
    for k in (0, 1):
        if slack[k] >= 1.0:
            return float(order[k])
    return float(order[int(np.argmax(slack))])


def lay_flat(mesh):
    """The mesh with its lowest face on z = 0; raises if less than 5 % of the area faces down there."""
    m = mesh.copy()
    m.apply_translation([0.0, 0.0, -m.bounds[0][2]])
    down = (m.face_normals[:, 2] < -0.999) & (np.abs(m.triangles_center[:, 2]) < 1e-6)
    if m.area_faces[down].sum() < 0.02 * m.area_faces.sum():
        raise ValueError("part has no flat underside on z = 0 (builders must put the print face there)")
    return m


def print_pose(mesh, printer):
    """(mesh on the bed, turn_deg) or (None, None) if it does not fit the bed less the margin."""
    m = lay_flat(mesh)
    if m.extents[2] > printer.bed_mm[2] + 1e-9:  # plan_fits' height test (the turn is wanted here, not only a yes)
        return None, None
    turn = best_turn_deg(m, printer.usable_mm)
    if turn is None:
        return None, None
    m.apply_transform(trimesh.transformations.rotation_matrix(math.radians(turn), [0, 0, 1]))
    lo, hi = m.bounds
    X, Y = printer.bed_mm[:2]
    m.apply_translation([X / 2 - (lo[0] + hi[0]) / 2, Y / 2 - (lo[1] + hi[1]) / 2, -lo[2]])
    return m, turn


def stl_bytes(mesh):
    return trimesh.exchange.stl.export_stl(mesh)


def load_stl(data):
    """The mesh a slicer reads from binary STL bytes: float32 vertices, merged (what
    ``trimesh.load(..., file_type="stl", force="mesh")`` gives, array for array, without its scene
    machinery; normals recomputed from the vertices, not taken from the file)."""
    from trimesh.exchange.stl import load_stl_binary

    k = load_stl_binary(io.BytesIO(data))
    if "vertices" not in k:  # no triangles
        return trimesh.Trimesh()
    return trimesh.Trimesh(k["vertices"], k["faces"], process=True)


def bed_fit(stl, printer):
    """Bed fit measured on the STL bytes as written: every vertex inside the bed less the margin."""
    m = load_stl(stl) if isinstance(stl, (bytes, bytearray)) else stl
    lo, hi = m.bounds
    X, Y, Z = printer.bed_mm
    g = printer.margin_mm
    slack = min(lo[0] - g, lo[1] - g, X - g - hi[0], Y - g - hi[1], Z - hi[2])
    return {"fits_bed": bool(slack >= -1e-6 and lo[2] >= -1e-6), "bed_slack_mm": round(float(slack), 3),
            "extents_mm": [round(float(v), 3) for v in m.extents]}


WALL_FACING_COS = 0.5  # a ray's exit face counts as the far side of a wall if it faces within 60 deg of the ray


def min_wall_mm(mesh, samples=128, seed=0, solid=None):
    """Smallest local thickness at sampled faces: a ray from each face centroid along the inward
    normal to the next surface (manifold3d ``ray_cast`` on the mesh as written; it also refuses a
    mesh that is not a manifold). The exit counts as a wall when its face is turned towards the ray
    (outward normal within 60 deg of the ray, :data:`WALL_FACING_COS`): between two faces that meet
    at an angle alpha of material, that holds for alpha <= 60 deg (a sliver, a knife edge: measured),
    not at a 90 deg corner, where a ray from a facet of a hole cut in half by a split grazes along the
    cut face and leaves through it (a false 1.5 mm "wall" that made splits of more pieces).
    ``solid``: the manifold the mesh was read from, in the mesh's own frame
    (:func:`designtool.cad.geometry.mesh_and_solid`), cast on directly instead of rebuilt from the mesh
    (the same vertices before float32 rounding: walls agree to 1e-4 mm)."""
    import manifold3d as m3

    if solid is None:
        solid = m3.Manifold(m3.Mesh(np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces, np.uint32)))
    if solid.status() != m3.Error.NoError:
        return float("nan")
    rng = np.random.default_rng(seed)
    n = len(mesh.faces)
    idx = np.sort(rng.choice(n, min(samples, n), replace=False))
    span = float(np.linalg.norm(mesh.extents)) + 1.0
    best = float("inf")
    eps = 0.01
    p, d = mesh.triangles_center[idx], mesh.face_normals[idx]
    length = span + eps  # of every ray; a hit's distance is its fraction of it
    for a, b, (nx, ny, nz) in zip((p + eps * d).tolist(), (p - span * d).tolist(), d.tolist()):  # rays' ends at once
        hits = solid.ray_cast(a, b)
        if len(hits) >= 2:
            d0 = hits[0].distance * length
            if abs(d0 - eps) < 1e-3:
                ex, ey, ez = hits[1].normal
                if -(ex * nx + ey * ny + ez * nz) >= WALL_FACING_COS:  # the ray runs along -n
                    best = min(best, hits[1].distance * length - d0)
    return best if np.isfinite(best) else float("nan")


MESH_CHECKS = ("watertight", "winding_consistent", "one_body", "volume_positive", "min_wall_ok")


def wall_checks(mesh, solid=None):
    """``min_wall_mm`` (None if not measured) and ``min_wall_ok`` of a mesh (:func:`min_wall_mm`)."""
    return _wall_entries(min_wall_mm(mesh, solid=solid))


def _wall_entries(w):
    return {"min_wall_mm": round(w, 4) if np.isfinite(w) else None, "min_wall_ok": bool(w >= hw.MIN_WALL_MM - 1e-3)}


def check_mesh(mesh, bodies=1, wall=True, solid=None):
    """Printability checks of one mesh (the bed fit is :func:`bed_fit` on the written bytes);
    ``solid`` see :func:`min_wall_mm`."""
    w = min_wall_mm(mesh, solid=solid) if wall else float("inf")
    checks = {
        "watertight": bool(mesh.is_watertight),
        "winding_consistent": bool(mesh.is_winding_consistent),
        "bodies": int(mesh.body_count),
        "one_body": int(mesh.body_count) == bodies,
        "volume_positive": bool(mesh.volume > 0),
        **_wall_entries(w),
    }
    checks["passed"] = all(checks[k] for k in MESH_CHECKS)
    return checks
