"""Point-in-solid probes of the assembly checks (:mod:`designtool.cad.assembly`): the parity of the faces a
ray toward +z crosses, on a closed mesh whose faces are bucketed on an xy grid (all in numpy: the
buckets are a sorted cell index, each query point finds its faces by ``searchsorted``).

:func:`inside_many` answers many queries (point sets, each against a list of solids) at once: every
solid is probed once with all the points any query asks of it (vectorised across the joints of an
assembly), and each query's answer is the OR over its solids, as :func:`inside` gives it alone.

The screens (:func:`surely_apart`, :func:`capsule_candidates`) tell, without a boolean, that a part and a
screw (or a cable capsule) share no volume: no face of the one crosses a cylinder holding the other, and
the cylinder's centre lies outside (issue 32, docs/batch.md).
"""
from __future__ import annotations

import numpy as np

_NUDGE = np.array([1.234567e-4, 7.654321e-5])  # probes moved off the mesh's grid of vertices and edges


class Probe:
    """A closed mesh prepared for point-in-solid queries (:meth:`contains`): its faces not seen
    edge-on from above, bucketed on an xy grid of ``cell_mm``."""

    def __init__(self, mesh, cell_mm=4.0):
        tri = np.asarray(getattr(mesh, "triangles", mesh), float)  # a mesh, or its (n, 3, 3) triangles
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        e1, e2 = b[:, :2] - a[:, :2], c[:, :2] - a[:, :2]
        den = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        k = np.abs(den) > 1e-12  # faces seen edge-on from above are never crossed
        self.a, self.e1, self.e2, self.den = a[k], e1[k], e2[k], den[k]
        self.dz1, self.dz2 = b[k, 2] - a[k, 2], c[k, 2] - a[k, 2]
        lo = np.minimum(np.minimum(self.a[:, :2], self.a[:, :2] + self.e1), self.a[:, :2] + self.e2)
        hi = np.maximum(np.maximum(self.a[:, :2], self.a[:, :2] + self.e1), self.a[:, :2] + self.e2)
        self.origin, self.cell = lo.min(0) if len(lo) else np.zeros(2), cell_mm
        i0 = np.floor((lo - self.origin) / cell_mm).astype(np.int64)
        i1 = np.floor((hi - self.origin) / cell_mm).astype(np.int64)
        self.ny = int(i1[:, 1].max()) + 2 if len(lo) else 1
        # every (cell, face) pair of the faces' boxes, sorted by cell: a CSR table of the buckets
        nx, ny = i1[:, 0] - i0[:, 0] + 1, i1[:, 1] - i0[:, 1] + 1
        cnt = nx * ny
        face = np.repeat(np.arange(len(lo)), cnt)
        r = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)  # rank of the pair within its face
        cx, cy = i0[face, 0] + r // ny[face], i0[face, 1] + r % ny[face]
        key = cx * self.ny + cy
        order = np.argsort(key, kind="stable")
        self.keys, self.faces = key[order], face[order]

    def contains(self, pts):
        """(n,) True for points inside: the parity of the faces crossed by a ray toward +z (the points
        nudged by a few 0.1 um so that no ray runs through a vertex or edge of a regular grid)."""
        pts = np.asarray(pts, float).reshape(-1, 3)
        q = pts[:, :2] + _NUDGE
        cells = np.floor((q - self.origin) / self.cell).astype(np.int64)
        ok = (cells[:, 0] >= 0) & (cells[:, 1] >= 0) & (cells[:, 1] < self.ny)
        key = np.where(ok, cells[:, 0] * self.ny + cells[:, 1], -1)
        start = np.searchsorted(self.keys, key, "left")
        n = np.where(ok, np.searchsorted(self.keys, key, "right") - start, 0)
        if not n.any():
            return np.zeros(len(pts), bool)
        ii = np.repeat(np.arange(len(pts)), n)
        ff = self.faces[np.repeat(start, n) + np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)]
        d = q[ii] - self.a[ff, :2]
        u = (d[:, 0] * self.e2[ff, 1] - d[:, 1] * self.e2[ff, 0]) / self.den[ff]
        v = (self.e1[ff, 0] * d[:, 1] - self.e1[ff, 1] * d[:, 0]) / self.den[ff]
        z = self.a[ff, 2] + u * self.dz1[ff] + v * self.dz2[ff]
        hit = (u >= 0) & (v >= 0) & (u + v <= 1) & (z > pts[ii, 2])
        return np.bincount(ii[hit], minlength=len(pts)) % 2 == 1


def contains(mesh, pts):
    """(n,) True for points inside a closed mesh (:class:`Probe`)."""
    return Probe(mesh).contains(pts)


def probe_of(item, triangles=None):
    """The :class:`Probe` of an assembly item's mesh (or of ``triangles`` when it has none: hardware),
    made once (kept in ``item.cache``)."""
    if "probe" not in item.cache:
        item.cache["probe"] = Probe(item.mesh if item.mesh is not None else triangles)
    return item.cache["probe"]


def inside(items, pts):
    """(n,) True where a point lies in the material of one of the items (the points outside an item's
    box skipped)."""
    return inside_many([(items, pts)])[0]


def inside_many(queries):
    """[(n_q,) bool] of each query (items, points): True where a point lies in one of its items. Each
    item is probed once with the points of every query that names it (those in its box; a point array that
    several queries share, as the two configurations do, once)."""
    pts = [np.asarray(p, float).reshape(-1, 3) for _, p in queries]
    out = [np.zeros(len(p), bool) for p in pts]
    asked = {}  # id(item) -> (item, {id of the query's points: [query index]})
    for q, (items, p) in enumerate(queries):
        for it in items:  # queries that ask one item with the same point array (one per configuration): probed once
            asked.setdefault(id(it), (it, {}))[1].setdefault(id(p), []).append(q)
    for it, same in asked.values():
        lo, hi = np.asarray(it.bbox[0]), np.asarray(it.bbox[1])
        sel = [(qs, np.nonzero(np.all((pts[qs[0]] >= lo) & (pts[qs[0]] <= hi), axis=1))[0]) for qs in same.values()]
        sel = [(qs, i) for qs, i in sel if len(i)]
        if not sel:
            continue
        hit = probe_of(it).contains(np.concatenate([pts[qs[0]][i] for qs, i in sel]))
        k = 0
        for qs, i in sel:
            for q in qs:
                out[q][i] |= hit[k:k + len(i)]
            k += len(i)
    return out


def _plan_distance(t):
    """(n,) distance in plan from the z axis to each triangle of ``t`` (n, 3, 2); 0 where the axis
    passes through its plan."""
    a, b, c = t[:, 0], t[:, 1], t[:, 2]

    def side(p, q):
        return (q[:, 0] - p[:, 0]) * -p[:, 1] - (q[:, 1] - p[:, 1]) * -p[:, 0]

    def seg(p, q):
        d = q - p
        L2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
        u = np.clip(-np.einsum("ij,ij->i", p, d) / L2, 0.0, 1.0)
        return np.hypot(p[:, 0] + u * d[:, 0], p[:, 1] + u * d[:, 1])

    s1, s2, s3 = side(a, b), side(b, c), side(c, a)
    through = ((s1 >= 0) & (s2 >= 0) & (s3 >= 0)) | ((s1 <= 0) & (s2 <= 0) & (s3 <= 0))
    return np.where(through, 0.0, np.minimum(np.minimum(seg(a, b), seg(b, c)), seg(c, a)))


def _boxes_meet(lo, hi, box_lo, box_hi):
    """(i, k) of every box ``i`` of (lo, hi) (n, 3) that meets box ``k`` of (box_lo, box_hi) (c, 3), in row-major
    order: the n x c table on x and y (four 2D comparisons, not six on an n x c x 3 array), z on its pairs."""
    m = (lo[:, 0, None] <= box_hi[None, :, 0]) & (hi[:, 0, None] >= box_lo[None, :, 0])
    m &= lo[:, 1, None] <= box_hi[None, :, 1]
    m &= hi[:, 1, None] >= box_lo[None, :, 1]
    i, k = np.nonzero(m)
    z = (lo[i, 2] <= box_hi[k, 2]) & (hi[i, 2] >= box_lo[k, 2])
    return i[z], k[z]


def cylinders_clear(tri, lo, hi, frames, r, s_lo, s_hi, box_lo, box_hi):
    """(c,) True for each cylinder that no triangle crosses: cylinder k has the axis z of the frame
    ``frames[k]`` (4 x 4, cylinder -> world), radius ``r`` (or ``r[k]``), z in [s_lo[k], s_hi[k]] and the world box
    (box_lo[k], box_hi[k]); ``tri`` (n, 3, 3) the triangles with their boxes ``lo``, ``hi``. Only the
    (triangle, cylinder) pairs whose boxes meet are measured."""
    fi, ci = _boxes_meet(lo, hi, box_lo, box_hi)
    clear = np.ones(len(frames), bool)
    if not len(fi):
        return clear
    inv = np.linalg.inv(frames)
    local = np.einsum("pij,pkj->pki", inv[ci, :3, :3], tri[fi]) + inv[ci, None, :3, 3]
    z = local[:, :, 2]
    k = (z.max(1) > s_lo[ci]) & (z.min(1) < s_hi[ci])
    crossed = np.zeros(len(fi), bool)
    crossed[k] = _plan_distance(local[k, :, :2]) < np.broadcast_to(r, len(frames))[ci[k]]
    clear[np.unique(ci[crossed])] = False
    return clear


# -- the screens of the assembly checks (designtool.cad.assembly): no boolean where none can meet -------------
SCREEN_MM = 1e-6  # the overlap screen's cylinder made this much smaller: it misses at most ~1e-3 mm3 (< OVERLAP_MM3)


def faces_of(item):
    """(n, 3, 3) triangles of an item's solid as manifold3d holds it (double precision), and their boxes; made once."""
    if "faces" not in item.cache:
        m = item.solid.to_mesh64()
        tri = np.asarray(m.vert_properties, float)[:, :3][np.asarray(m.tri_verts, np.int64)]
        item.cache["faces"] = tri, tri.min(1), tri.max(1)
    return item.cache["faces"]


def slab_stack(item):
    """(4 x 4 shank -> joint frame, [(radius, s_lo, s_hi)]): a hardware item (a stepped solid of
    revolution or prism about its joint's axis, :func:`designtool.cad.joints._local_items`) as a stack
    of cylinders holding it, from its own vertices: between two consecutive levels of vertices the
    smaller of the two levels' largest radii; made once."""
    if "slabs" not in item.cache:
        Ti = np.linalg.inv(item.cache["frame"])
        v = np.asarray(item.solid.to_mesh64().vert_properties, float)[:, :3] @ Ti[:3, :3].T + Ti[:3, 3]
        r, z = np.hypot(v[:, 0], v[:, 1]), v[:, 2].round(6)
        levels = np.unique(z)
        rmax = np.array([r[z == L].max() for L in levels])
        item.cache["slabs"] = Ti, [(min(rmax[k], rmax[k + 1]), levels[k], levels[k + 1]) for k in range(len(levels) - 1)]
    return item.cache["slabs"]


def surely_apart(part, hardware):
    """[bool] of each hardware item: True when it and the part's solid surely share no volume, so that
    no boolean is needed (the overlap screen): no face of the part whose box meets the item's crosses
    any cylinder of the item's stack (:func:`slab_stack`, :func:`cylinders_clear`; each made
    ``SCREEN_MM`` smaller), and each cylinder's centre lies outside the part's material (no surface
    crosses the cylinder: it is wholly in or wholly out). One pass over the part's faces for all items."""
    if not hardware:
        return []
    tri, lo, hi = faces_of(part)
    cyl = []  # (item index, frame, r, s0, s1, box lo, box hi) of every cylinder of every item's stack
    for k, h in enumerate(hardware):
        T = h.cache["frame"]
        cyl += [(k, T, r, s0, s1, h.bbox[0], h.bbox[1]) for r, s0, s1 in slab_stack(h)[1]]
    k_of, T, r, s0, s1, blo, bhi = (np.array(x) for x in zip(*cyl))
    e = SCREEN_MM
    clear = cylinders_clear(tri, lo, hi, T, r - e, s0 + e, s1 - e, blo, bhi)
    mids = np.einsum("kij,kj->ki", T[:, :3, :3], np.stack([0 * s0, 0 * s0, (s0 + s1) / 2], 1)) + T[:, :3, 3]
    ok = np.ones(len(hardware), bool)
    np.logical_and.at(ok, k_of, clear)  # an item is clear when every cylinder of its stack is
    c = ok[k_of]
    inside = np.zeros(len(k_of), bool)
    if c.any():
        inside[c] = probe_of(part).contains(mids[c])
    np.logical_and.at(ok, k_of, ~inside)
    return ok.tolist()


def capsule_candidates(item, caps, boxes, rad):
    """Indices of the capsules (poses) that may meet an item: the others are screened out without a
    boolean, as :func:`surely_apart` does for hardware (no face of the item crosses the capsule's
    cylinder, made ``SCREEN_MM`` thinner and shorter, and its centre lies outside the item)."""
    tri, lo, hi = faces_of(item)
    frames = np.array([c[0] for c in caps])
    s_lo = np.array([c[1] for c in caps]) + SCREEN_MM
    s_hi = np.array([c[2] for c in caps]) - SCREEN_MM
    clear = cylinders_clear(tri, lo, hi, frames, rad - SCREEN_MM, s_lo, s_hi, boxes[0], boxes[1])
    mids = np.einsum("kij,kj->ki", frames[:, :3, :3], np.stack([np.zeros_like(s_lo), np.zeros_like(s_lo), (s_lo + s_hi) / 2], 1))
    mids += frames[:, :3, 3]
    if clear.any():
        inside = probe_of(item, tri).contains(mids[clear])
        clear[np.flatnonzero(clear)[inside]] = False
    return np.flatnonzero(~clear)
