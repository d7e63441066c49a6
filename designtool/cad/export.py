"""Outputs of a build: binary STL, deterministic 3MF files written directly (the assembly view and
the print plates), flat-shaded PNG renders (a numpy z-buffer rasteriser and Pillow: no GL, no
matplotlib), the bill of materials and the setup sheet (Markdown)."""
from __future__ import annotations

import functools
import io
import math
import zipfile

import numpy as np
import trimesh

from . import hardware as hw


def stl_bytes(mesh):
    return trimesh.exchange.stl.export_stl(mesh)


# -- 3MF -----------------------------------------------------------------------------------------
_3MF_TYPES = ('<?xml version="1.0" encoding="UTF-8"?>\n<Types xmlns="http://schemas.openxmlformats.org/package/2006/'
              'content-types"><Default Extension="rels" ContentType="application/vnd.openxmlformats-package.'
              'relationships+xml"/><Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-'
              '3dmodel+xml"/></Types>\n')
_3MF_RELS = ('<?xml version="1.0" encoding="UTF-8"?>\n<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/'
             'relationships"><Relationship Target="/3D/3dmodel.model" Id="rel0" Type="http://schemas.microsoft.com/'
             '3dmanufacturing/2013/01/3dmodel"/></Relationships>\n')


def _xml_attr(text):
    return text.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;").replace(">", "&gt;")


def threemf_model(objects, title=None, seen=None):
    """The 3MF core model XML (mm) of ``objects`` = [(name, vertices (n, 3), faces (m, 3))], one
    object and one build item each, coordinates to 0.1 um (3MF core specification 1.2, section 4);
    ``title`` goes into the model's ``Title`` and ``Description`` metadata (section 3.4.1); ``seen``: the
    triangle lists already formatted (:func:`_triangles_xml`)."""
    seen = {} if seen is None else seen
    out = ['<?xml version="1.0" encoding="UTF-8"?>\n<model unit="millimeter" xml:lang="en-US" '
           'xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">\n']
    if title:
        out.append(f'<metadata name="Title">{_xml_attr(title)}</metadata>\n'
                   f'<metadata name="Description">{_xml_attr(title)}</metadata>\n')
    out.append("<resources>\n")
    for i, (name, v, f) in enumerate(objects, 1):
        v = np.round(np.asarray(v, float), 4) + 0.0  # + 0.0: no "-0.0000"
        out.append(f'<object id="{i}" name="{_xml_attr(name)}" type="model"><mesh><vertices>')
        out.append(('<vertex x="%.4f" y="%.4f" z="%.4f"/>' * len(v)) % tuple(v.ravel().tolist()))
        out.append("</vertices><triangles>")
        out.append(_triangles_xml(f, seen))
        out.append("</triangles></mesh></object>\n")
    out.append("</resources>\n<build>\n")
    out += [f'<item objectid="{i}"/>\n' for i in range(1, len(objects) + 1)]
    out.append("</build>\n</model>\n")
    return "".join(out).encode("utf-8")


def _triangles_xml(f, seen):
    """The ``<triangle>`` elements of the faces ``f`` (m, 3), formatted once for each face list in ``seen``
    (a dict of one file or one build's plates: the copies of a part, the screws of one size, share theirs)."""
    key = np.ascontiguousarray(f, np.int64).tobytes()
    if key not in seen:
        seen[key] = ('<triangle v1="%d" v2="%d" v3="%d"/>' * len(f)) % tuple(np.asarray(f, np.int64).ravel().tolist())
    return seen[key]


def threemf_bytes(objects, title=None, level=1, seen=None):
    """A 3MF package (zip with fixed timestamps: the same objects give the same bytes). Deflate level 1:
    a quarter larger than level 6 and a quarter of its CPU (0.04 against 0.14 s per default build)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name, body in (("[Content_Types].xml", _3MF_TYPES.encode()), ("_rels/.rels", _3MF_RELS.encode()),
                           ("3D/3dmodel.model", threemf_model(objects, title, seen))):
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            z.writestr(info, body, compresslevel=level)
    return buf.getvalue()


def _named_3mf(named_meshes, title=None, seen=None):
    return threemf_bytes([(name, m.vertices, m.faces) for name, m in named_meshes], title, seen=seen)


def assembly_3mf(named_meshes, title="assembly view (shank frame, neutral pose): NOT a print plate, print plates/plate_N.3mf"):
    """The assembly view (one configuration, shank frame, neutral pose): not a print plate."""
    return _named_3mf(named_meshes, title)


PLATE_GAP_MM = 6.0


def plate_layout(parts, printer):
    """Shelf packing of every printed piece (quantity x segments) in its print pose onto beds less
    the margin: a list of plates, each a list of (name, mesh on the bed)."""
    X, Y = printer.usable_mm
    g0 = printer.margin_mm
    pieces = []
    for p in parts:
        m = p.print_mesh
        for q in range(p.quantity):
            pieces.append((f"{p.file[:-4]}#{q + 1}", m))
    pieces.sort(key=lambda t: (-t[1].extents[1], -t[1].extents[0], t[0]))
    plates, cur, x, y, row_h = [], [], 0.0, 0.0, 0.0
    for name, m in pieces:
        w, h = m.extents[0], m.extents[1]
        if x + w > X + 1e-9:
            x, y, row_h = 0.0, y + row_h + PLATE_GAP_MM, 0.0
        if y + h > Y + 1e-9:
            plates.append(cur)
            cur, x, y, row_h = [], 0.0, 0.0, 0.0
        mm = m.copy()
        lo = mm.bounds[0]
        mm.apply_translation([g0 + x - lo[0], g0 + y - lo[1], -lo[2]])
        cur.append((name, mm))
        x += w + PLATE_GAP_MM
        row_h = max(row_h, h)
    if cur:
        plates.append(cur)
    return plates


def plates(parts, printer):
    """3MF bytes of each print plate (:func:`plate_layout`)."""
    layout, seen = plate_layout(parts, printer), {}
    return [_named_3mf(pl, f"print plate {i + 1} of {len(layout)} ({printer.name})", seen) for i, pl in enumerate(layout)]



# -- renders --------------------------------------------------------------------------------------
# matplotlib's tab10 colours (the colours of the earlier matplotlib renders), one per mesh
TAB10 = np.array([[31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40], [148, 103, 189], [140, 86, 75],
                  [227, 119, 194], [127, 127, 127], [188, 189, 34], [23, 190, 207]], float) / 255.0
RENDER_SIZE_PX = (560, 440)  # the assembly
PART_RENDER_SIZE_PX = (400, 320)  # one part
PALETTE_MAX = 256  # a render with at most this many colours is a palette PNG (else RGB): the same pixels


def view_frame(elev_deg, azim_deg):
    """Unit vectors (view toward the camera, right, up, light) of an orthographic view."""
    e, a = math.radians(elev_deg), math.radians(azim_deg)
    view = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    right = np.cross([0, 0, 1.0], view)
    right /= np.linalg.norm(right)
    up = np.cross(view, right)
    light = view * 0.6 + up * 0.5 + right * 0.3
    return view, right, up, light / np.linalg.norm(light)


def rasterise(tri2, depth, size):
    """Index of the nearest triangle at every pixel centre (-1: background) and its depth.

    ``tri2`` (T, 3, 2) pixel coordinates, ``depth`` (T, 3) larger = nearer. Scanline spans of all
    triangles at once: each (triangle, pixel row) pair gives the x span of the row inside the
    triangle, each pixel of a span is a candidate with the depth of the triangle's plane, and the
    nearest candidate wins (z-buffer; ties go to the higher triangle index)."""
    W, H = size
    a, b, c = tri2[:, 0], tri2[:, 1], tri2[:, 2]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    ok = np.abs(area) > 1e-9
    ids = np.flatnonzero(ok)
    tri2, depth, area = tri2[ok], depth[ok], area[ok]
    a, b, c = tri2[:, 0], tri2[:, 1], tri2[:, 2]
    dz1, dz2 = depth[:, 1] - depth[:, 0], depth[:, 2] - depth[:, 0]
    gx = (dz1 * (c[:, 1] - a[:, 1]) - dz2 * (b[:, 1] - a[:, 1])) / area
    gy = (dz2 * (b[:, 0] - a[:, 0]) - dz1 * (c[:, 0] - a[:, 0])) / area
    y0 = np.maximum(np.ceil(tri2[:, :, 1].min(1) - 0.5), 0).astype(np.int64)
    y1 = np.minimum(np.floor(tri2[:, :, 1].max(1) - 0.5), H - 1).astype(np.int64)
    nrow = np.maximum(y1 - y0 + 1, 0)
    t = np.repeat(np.arange(len(tri2)), nrow)
    py = y0[t] + np.arange(nrow.sum()) - np.repeat(np.cumsum(nrow) - nrow, nrow)
    y = py + 0.5
    xl = np.full(len(t), np.inf)
    xr = np.full(len(t), -np.inf)
    vx = [np.ascontiguousarray(tri2[:, i, 0]) for i in range(3)]  # 1-D per corner: cheaper gathers
    vy = [np.ascontiguousarray(tri2[:, i, 1]) for i in range(3)]
    for i, j in ((0, 1), (1, 2), (2, 0)):
        pxi, pyi, qxi, qyi = vx[i][t], vy[i][t], vx[j][t], vy[j][t]
        dy = qyi - pyi
        ry = y - pyi
        hit = (ry * (y - qyi) <= 0) & (dy != 0)
        x = pxi + ry * (qxi - pxi) / np.where(dy == 0, 1.0, dy)
        xl = np.where(hit, np.minimum(xl, x), xl)
        xr = np.where(hit, np.maximum(xr, x), xr)
    x0 = np.maximum(np.ceil(xl - 0.5), 0)
    x1 = np.minimum(np.floor(xr - 0.5), W - 1)
    good = np.isfinite(x0) & np.isfinite(x1) & (x1 >= x0)
    t, py, x0 = t[good], py[good], x0[good].astype(np.int64)
    ncol = x1[good].astype(np.int64) - x0 + 1
    s = np.repeat(np.arange(len(t)), ncol)
    px = x0[s] + np.arange(ncol.sum()) - np.repeat(np.cumsum(ncol) - ncol, ncol)
    py, t = py[s], t[s]
    z = np.ascontiguousarray(depth[:, 0])[t] + gx[t] * (px + 0.5 - vx[0][t]) + gy[t] * (py + 0.5 - vy[0][t])
    pix = py * W + px
    zbuf = np.full(W * H, -np.inf)
    np.maximum.at(zbuf, pix, z)
    win = z >= zbuf[pix]
    fid = np.full(W * H, -1, np.int64)
    np.maximum.at(fid, pix[win], ids[t[win]])
    return fid.reshape(H, W), zbuf.reshape(H, W)


@functools.lru_cache(maxsize=1)
def _title_font():
    """Pillow's default font at 14 px, loaded once per process."""
    from PIL import ImageFont

    return ImageFont.load_default(14)


def render_png(meshes, title, elev=35.0, azim=-60.0, size=RENDER_SIZE_PX, margin_px=12):
    """PNG bytes of a flat-shaded orthographic view of ``meshes`` (front faces, z-buffer, dark
    outlines where the part or the depth changes), drawn with numpy and Pillow (no GL, no matplotlib)."""
    from PIL import Image, ImageDraw

    view, right, up, light = view_frame(elev, azim)
    tris, cols, part = [], [], []
    for k, m in enumerate(meshes):
        tri = np.asarray(m.triangles, float)
        n = np.asarray(m.face_normals, float)
        front = n @ view > 0
        tris.append(tri[front])
        cols.append(np.clip(0.35 + 0.65 * np.abs(n[front] @ light), 0, 1)[:, None] * TAB10[k % 10])
        part.append(np.full(int(front.sum()), k))
    W, H = size
    title_h = 22
    idx, lut = np.zeros((H - title_h, W), np.int64), np.array([[255, 255, 255]], np.uint8)  # background only
    if tris and sum(len(t) for t in tris):
        tri, col = np.concatenate(tris), np.concatenate(cols)
        P = np.stack([tri @ right, tri @ up], -1)  # (T, 3, 2) mm
        lo, hi = P.reshape(-1, 2).min(0), P.reshape(-1, 2).max(0)
        Hs = H - title_h
        scale = min((W - 2 * margin_px) / max(hi[0] - lo[0], 1e-9), (Hs - 2 * margin_px) / max(hi[1] - lo[1], 1e-9))
        ctr = (lo + hi) / 2
        pix = np.stack([W / 2 + (P[..., 0] - ctr[0]) * scale, Hs / 2 - (P[..., 1] - ctr[1]) * scale], -1)
        fid, zb = rasterise(pix, tri @ view, (W, Hs))
        hit = fid >= 0
        idx = fid + 1  # row 0 of the colour table: background
        lut = np.vstack([[255, 255, 255], np.round(col * 255)]).astype(np.uint8)
        lut = np.vstack([lut, (lut * 0.45).astype(np.uint8)])  # then the same colours darkened (outlines)
        jump = np.float32(3.0 / scale)  # depth step (mm) seen as an edge: 3 px
        pid = np.concatenate([[-1], np.concatenate(part)]).astype(np.int32)[idx]
        zb = np.where(hit, zb, zb[hit].min() - 10 * jump if hit.any() else 0.0).astype(np.float32)
        edge = np.zeros(hit.shape, bool)
        edge[:, 1:] = (pid[:, 1:] != pid[:, :-1]) | (np.abs(zb[:, 1:] - zb[:, :-1]) > jump)
        edge[1:] |= (pid[1:] != pid[:-1]) | (np.abs(zb[1:] - zb[:-1]) > jump)
        edge &= hit
        idx[edge] += len(lut) // 2
    # the title, anti-aliased in grey, over the white strip above the view
    strip = Image.new("L", (W, title_h), 255)
    ImageDraw.Draw(strip).text((W / 2, 4), title, fill=0, anchor="ma", font=_title_font())
    grey = np.asarray(strip).astype(np.int64)
    rgb = lut.astype(np.int64)
    keys = np.concatenate([(rgb[:, 0] << 16) | (rgb[:, 1] << 8) | rgb[:, 2], np.arange(256) * 0x010101])
    uniq, code = np.unique(keys, return_inverse=True)  # the distinct colours of the view's table and of the greys
    colours = np.stack([uniq >> 16, (uniq >> 8) & 255, uniq & 255], -1).astype(np.uint8)
    view = code[idx]
    title = code[len(lut) + grey]
    used = np.flatnonzero(np.bincount(view.ravel(), minlength=len(colours)) + np.bincount(title.ravel(), minlength=len(colours)))
    if len(used) <= PALETTE_MAX:  # one byte a pixel (PNG palette of the colours shown): the same pixels, a third of the bytes
        remap = np.zeros(len(colours), np.int64)
        remap[used] = np.arange(len(used))
        img = Image.fromarray(np.vstack([remap[title], remap[view]]).astype(np.uint8), "P")
        img.putpalette(colours[used].tobytes())
    else:
        img = Image.fromarray(colours[np.vstack([title, view])], "RGB")
    buf = io.BytesIO()
    img.save(buf, format="PNG", compress_level=1)
    return buf.getvalue()


def _hms(s):
    if s is None:
        return "-"
    s = int(round(s))
    return f"{s // 3600}h {s % 3600 // 60:02d}m"


def bom(rec, parts):
    """Bill of materials: the hardware of the joints (:func:`designtool.cad.joints.bom_rows`: screws,
    nuts, washers, spacers), cable by length, Bowden housing, FSRs, straps (rows of (item, quantity,
    unit, note))."""
    from . import joints as J

    rows = J.bom_rows([j for p in parts for j in p.joints])
    bought = {}
    for p in parts:
        for item, n, note in p.purchased:
            q, notes = bought.get(item, (0, set()))
            bought[item] = (q + n * p.quantity, notes | {note})
    for r in rows:  # a bought item the joints also use is one line (issue 27: the actuator's M4 screws and nuts)
        if r["item"] in bought and r.get("unit", "pcs") == "pcs":
            q, ns = bought.pop(r["item"])
            r["quantity"] += q
            r["note"] = "; ".join([r["note"]] + sorted(ns)) if r.get("note") else "; ".join(sorted(ns))
    rows += [{"item": k, "quantity": q, "unit": "pcs", "note": "; ".join(sorted(ns))} for k, (q, ns) in sorted(bought.items())]
    longest = max(max(q.cable_length_mm) for q in rec.poses)
    cable_m = 4 * (longest + 1500.0) / 1000.0
    act = rec.actuation
    chosen = "" if act is None or act.cable_name is None else (
        f"; actuation section: {act.cable_name} ({act.cable_diameter_mm:.2f} mm) meets the breaking strength")
    cable_d = hw.CABLE_D_MM if act is None or act.cable_diameter_mm is None else act.cable_diameter_mm
    rows.append({"item": f"steel cable {cable_d:.2f} mm", "quantity": round(cable_m, 2), "unit": "m",
                 "note": f"4 x (longest cable {longest:.0f} mm + 1.5 m to the actuator){chosen}"})
    rows.append({"item": "Bowden housing 5 mm", "quantity": 4 * 1.5, "unit": "m", "note": "4 x 1.5 m, base ring to the actuators"})
    from . import meter_bom  # the Turmell-Meter's sensors and electronics, sourced (issue 28)

    rows += meter_bom.bom_rows(rec)
    rows.append({"item": "hook-and-loop strap 38 mm", "quantity": 2, "unit": "pcs", "note": "shank base strap slots"})
    if act is None or not all(math.isfinite(v) for v in act.motor_torque_peak_nm + act.motor_speed_peak_rpm):
        note = "one per cable (no actuation figures in the manifest: size them with docs/loads.md)"
    else:
        note = (f"one per cable, at least {max(act.motor_torque_peak_nm):.2f} N m peak and "
                f"{max(act.motor_speed_peak_rpm):.0f} rpm (actuation section, docs/loads.md)")
    choice = (rec.document.get("actuation") or {}).get("motor_choice")
    m = choice.get("motor") if isinstance(choice, dict) else None
    if not m:
        rows.append({"item": "motors", "quantity": 4, "unit": "pcs", "note": note})
        return rows
    rows.append({"item": f"motor {m['maker']} {m['model']}", "quantity": 4, "unit": "pcs",
                 "note": f"{note}; {m['kind']}, {m['interface']}, {m['voltage_v']:g} V; source: {m['source']}"})
    if choice.get("driver"):
        rows.append({"item": f"motor driver: {choice['driver']}", "quantity": 1, "unit": "pcs", "note": f"for the {m['interface']}"})
    from . import actuator_sheet  # supply at the current limit, fuse, wiring, cable ends (issue 27)

    act_rows = actuator_sheet.bom_rows(rec, parts)
    rows += act_rows
    sup = choice.get("supply") or {}
    if sup.get("voltage_v") and not any(r["item"].startswith("power supply") for r in act_rows):
        rows.append({"item": f"power supply {sup['voltage_v']:g} V, at least {math.ceil(sup['rated_w']):d} W", "quantity": 1,
                     "unit": "pcs", "note": f"summed peak electrical power {sup['electrical_peak_w']:.0f} W x {sup['margin']:g}"})
    return rows


STEP_PLAIN = {  # steps without screws, by the step number they come before
    8: "Strap the shank base ring on the shank and centre it with the radial guides; fit the Bowden housings.",
    10: "Run each cable from its Bowden guide down to its anchor post; set the lengths of the neutral pose above.",
}
ACTUATOR_STEPS = ()  # the actuator's steps come from its parts: cad/actuator_sheet.py (issue 27)


METER_OFF = ("Measure the axes with the Turmell-Meter; then take it off (modules, base and platform) before the cables go in: "
             "mounted, it stands in a cable's path (manifest: build.assembly_checks, cable_clearance_with_meter).")


TAPE = ("; the traps face down (a slip fit): lay a strip of masking tape over each nut in its trap, so that it cannot "
        "drop out while the screws go in, and peel it off once they have caught")


def trap_faces_down(joints):
    """A joint's nut trap opens away from its head; facing down (world z), its nut drops out before the screw is in."""
    return any(j.nut == "trap" and j.axis[2] < -0.5 for j in joints)


def step_items(joints):
    """A step's hardware, the BOM's names and counts (:func:`designtool.cad.joints.bom_rows` of its joints): "n x item"
    joined by " + " (an item name may hold a comma)."""
    from . import joints as J

    return " + ".join(f"{r['quantity']:g} x {r['item']}" for r in J.bom_rows(joints))


def other_config_steps(parts, config, other, meter_clear=True):
    """The steps of the ``other`` ring set that its ``config`` steps do not already say word for word (numbered as in
    the other set's own sequence): its own parts, and the screws of a group that differ (the BOM counts both sets)."""
    strip = lambda t: t.split(". ", 1)[1]  # noqa: E731
    mine = {strip(t) for t in assembly_steps(parts, config, meter_clear)}
    return [t for t in assembly_steps(parts, other, meter_clear) if strip(t) not in mine]


def assembly_steps(parts, config, meter_clear=True):
    """The numbered assembly steps of one configuration, from the joints (:mod:`designtool.cad.joints`):
    each step names its screws' count, ISO item and where head, washers and nut go (``meter_clear``
    False: the Turmell-Meter comes off before the cables)."""
    from . import joints as J

    joints = J.in_config([j for p in parts for j in p.joints], config)
    groups = {}
    for j in joints:
        groups.setdefault((j.step, j.group), []).append(j)
    traps = sorted({j.size for j in joints if j.nut == "trap"})
    out = ["Print the plates" + (f"; the {', '.join(traps)} nuts go into the splice traps as the steps say (a slip fit, "
                                     f"{hw.FIT_MM:g} mm per side, not pressed: each is held by its screw once it has caught)."
                                     if traps else ".")]
    plain = dict(STEP_PLAIN)
    if not meter_clear:
        plain[10] = METER_OFF + " " + plain[10]
    for (step, group), js in sorted(groups.items()):
        for k in sorted(k for k in plain if k <= step):
            out.append(plain.pop(k))
        out.append(f"{group[0].upper()}{group[1:]}: {step_items(js)}; {js[0].how}{TAPE if trap_faces_down(js) else ''}.")
    out += [plain[k] for k in sorted(plain)]
    if any(p.name == "actuator_unit" for p in parts):
        from . import actuator_sheet

        out += actuator_sheet.steps(parts)
    return [f"{i + 1}. {t}" for i, t in enumerate(out)]


def sheet_date() -> str:
    """The date a setup sheet states: ``SOURCE_DATE_EPOCH`` (seconds, UTC) when set, as reproducible builds
    set it, else today (UTC). The only date in a build folder: the STL and 3MF files never hold one
    (docs/frontend.md, "Dates and same output")."""
    import datetime
    import os

    epoch = os.environ.get("SOURCE_DATE_EPOCH", "").strip()
    t = (datetime.datetime.fromtimestamp(int(epoch), datetime.timezone.utc) if epoch.isdigit()
         else datetime.datetime.now(datetime.timezone.utc))
    return t.strftime("%Y-%m-%d")


def setup_sheet(rec, parts, parts_json, build, printer, renders=True):
    """The technician's sheet: settings on the engraved scales, anchor holes, cable lengths,
    bill of materials, print totals, parts and the assembly steps (and the renders unless
    ``renders=False``)."""
    from ..io.sheet import md_text as md  # every text field escaped: data, never Markdown (issue 31, 13)
    from . import parts as P

    pid = rec.design_id
    p = rec.patient
    pb = rec.pivot_base
    (sx, sy), (ex, ey) = P.slider_setting_mm(rec)
    fl, efl = P.foot_length_setting(rec)
    sg = P.sole_geometry(rec)
    lo, hi = sg.foot_range_mm
    tot = build["totals"]
    pct = f"{p.percentile:g}" if p.percentile is not None else ""
    nth = {"1": "st", "2": "nd", "3": "rd"}.get(pct[-1:], "th") if pct.isdigit() and not 11 <= int(pct) % 100 <= 13 else "th"
    who = f"{p.sex} {pct}{nth} percentile" if pct else f"sex {p.sex}"
    failed = [c for c in rec.checks if not c.passed]
    g = lambda v: f"{v:.4g}" if math.isfinite(v) else "-"  # noqa: E731
    verdict = ("all design checks pass" if not failed else "**FAILS its design checks: "
               + "; ".join(f"{c.name} ({g(c.value)}, limit {g(c.limit)})" for c in failed) + "**")
    optimised = "anchors_deg" in rec.document.get("inputs", {})
    lines = [f"# Setup sheet - design {pid}", "",
             f"Date: {sheet_date()} (UTC).", "",
             f"Patient: H = {p.height_mm:.1f} mm, {md(p.side)} foot, {md(who)}, axes from {md(p.axes_source)}.", "",
             f"Verdict: {verdict}.", "",
             "Design: " + ("**optimised** (robot radii and anchor holes chosen by the optimiser: designtool design "
                           "--optimize, the app's Optimise; docs/optimize.md)." if optimised else
                           "the published synthesis (Turmell-Bot heuristic), not optimised."), "",
             "Lengths in mm, angles in degrees, shank frame (x anterior, y to the patient's left, z toward the knee).",
             f"Printer: {md(printer.name)}, bed {printer.bed_mm[0]:g} x {printer.bed_mm[1]:g} mm less {printer.margin_mm:g} mm margin, "
             f"{md(printer.material.name)}, {printer.perimeters} perimeters, {printer.infill * 100:g} % infill.", "",
             *([f"**Built with --force although these design checks fail: {md(', '.join(rec.document['forced']))}.**", ""]
               if rec.document.get("forced") else []),
             "## Settings (on the engraved scales)", "",
             f"- x slider: **{sx:+.0f}** on the bridge scale (the slider's +x edge on that tick; residual {ex:+.1f} mm).",
             f"- y: **{sy:+.0f}** on the slider scale (the sole plate's +y edge on that tick; residual {ey:+.1f} mm).",
             f"- Foot length: **{fl:.0f}** on the heel plate ruler (read at the fore plate's rear edge; ruler {lo:.0f}-{hi:.0f} mm, "
             f"patient {rec.foot.foot_length_mm:.0f} mm).",
             f"- Base: centre the shank ring on the base pivot, ({pb[0]:.1f}, {pb[1]:.1f}) mm from the tube axis, with the "
             "radial centering guides.", "",
             "## Anchors", "",
             f"Angles about each ring's pivot. Reconfigurable rings: a hole every {P.ring_step_deg(rec.radii.robot_platform):g} deg "
             f"(platform) and {P.ring_step_deg(rec.radii.robot_base):g} deg (base), numbers every 30 deg; "
             "the post / eyelet cable hole goes on the hole given, its bolts in the holes either side.", "",
             "| cable | platform angle | platform hole | residual [deg / mm] | base angle | base hole | residual [deg / mm] |",
             "|---|---|---|---|---|---|---|"]
    rp, rb = rec.radii.robot_platform, rec.radii.robot_base
    for a in rec.anchors:
        ap, ab = a.platform_angle_about_pivot_deg, a.base_angle_about_pivot_deg
        hp, ep = P.nearest_position(ap, P.ring_step_deg(rp))
        hb, eb = P.nearest_position(ab, P.ring_step_deg(rb))
        lines.append(f"| {a.cable} | {ap:.1f} | {hp:g} | {ep:+.1f} / {math.radians(abs(ep)) * rp:.1f} | {ab:.1f} | {hb:g} | "
                     f"{eb:+.1f} / {math.radians(abs(eb)) * rb:.1f} |")
    lines += ["", "## Cable lengths", "", "| TC [deg] | ST [deg] | cable 1 | cable 2 | cable 3 | cable 4 |", "|---|---|---|---|---|---|"]
    for q in rec.poses:
        lines.append(f"| {q.talocrural_deg:g} | {q.subtalar_deg:g} | " + " | ".join(f"{v:.0f}" for v in q.cable_length_mm) + " |")
    lines += ["", "## Bill of materials", "", "| item | quantity | unit | note |", "|---|---|---|---|"]
    for r in build["bom"]:
        lines.append(f"| {md(r['item'])} | {r['quantity']:g} | {md(r['unit'])} | {md(r['note'])} |")
    from . import actuator_sheet

    lines += actuator_sheet.sheet_section(rec, parts)
    lines += ["", "## Print totals", ""]
    if tot["sliced"]:
        lines.append(f"- Everything: {tot['pieces']} pieces from {tot['files']} files on {build['plates']} plates (plates/plate_N.3mf).")
        lines.append(f"- Print time {_hms(tot['print_time_s'])}, filament {tot['filament_g']:.0f} g, cost "
                     f"{tot['cost']:.2f} {md(tot['currency'])} at {tot['price_per_kg']:g} {md(tot['currency'])}/kg (PrusaSlicer estimates).")
        for c, t in tot.get("by_assembly", {}).items():
            lines.append(f"- Only the {c}-ring set: {t['pieces']} pieces, {_hms(t['print_time_s'])}, {t['filament_g']:.0f} g, "
                         f"{t['cost']:.2f} {md(t['currency'])}.")
    else:
        lines.append(f"- Not sliced (PrusaSlicer not found or --no-slice); solid mass {tot['solid_mass_g']:.0f} g is not filament use.")
    chk = build["checks"][0]
    lines.append(f"- Strength: smallest safety factor {chk['value']:.2f} (limit {chk['limit']:g}): {chk['detail']}.")
    lines += ["", "## Parts", "", "| part | file | qty | print time | filament [g] | checks |", "|---|---|---|---|---|---|"]
    for q in parts_json:
        s = q.get("slicer") or {}
        lines.append(f"| {md(q['name'])} | {md(q['file'])} | {q['quantity']} | {_hms(s.get('print_time_s'))} | "
                     f"{s.get('filament_g') if s.get('filament_g') is not None else '-'} | {'pass' if q['checks']['passed'] else 'FAIL'} |")
    meter = build.get("assembly_checks", {}).get(build["assembly"], {}).get("with_turmell_meter", {})
    from . import meter_bom

    lines += [""] + meter_bom.setup_steps(rec)
    lines += ["", "## Assembly steps", ""] + assembly_steps(parts, build["assembly"], meter.get("passed", True)) + [
              "", f"`assembly.3mf` shows the {build['assembly']}-ring configuration in place (a view, not a print plate); "
              "print from `plates/plate_N.3mf` or the STL files."]
    for other in [c for c in ("fixed", "reconfigurable") if c != build["assembly"]]:  # the BOM counts both ring sets
        ring = other_config_steps(parts, build["assembly"], other, meter.get("passed", True))
        if ring:
            lines += ["", f"### The {other}-ring set instead (its steps that differ; the BOM counts both sets)", ""] + ring
    if renders:
        lines += ["", "## Renders", "", "![assembly](render_assembly.png)", ""]
        for name in sorted({q["name"] for q in parts_json}):
            lines.append(f"![{name}](render_{name}.png)")
    return "\n".join(lines) + "\n"
