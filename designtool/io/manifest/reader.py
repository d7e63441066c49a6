"""The strict reader of a design document: schema (``design.schema.json``), types, meaning and id
(:func:`check_manifest`); every fault names its field."""
from __future__ import annotations

import functools
import math
import pathlib
import re
import sys

import numpy as np

from ...core import inputs
from ..jsonio import read_json, to_plain


SCHEMA_NAME = "designtool.design/1"
SCHEMA_PATH = pathlib.Path(__file__).resolve().parent.parent / "design.schema.json"

ID_RE = re.compile(r"[0-9a-f]{12}")
UNIT_TOL = 1e-6  # |omega| within 1e-6 of 1
PITCH_TOL_MM = 1e-6  # |omega . nu| (a revolute axis has pitch 0)
POINT_TOL_MM = 1e-6  # nu = -omega x point
CIRCLE_TOL_REL = 1e-6  # anchors on their circle: | |a - pivot| - r | <= 1e-6 r + 1e-6 mm
MIN_AXIS_ANGLE_DEG = 1.0  # TC and ST closer to parallel than this have no meaningful common perpendicular


def schema():
    return read_json("schema", SCHEMA_PATH)


# jsonschema's optional string-format checkers (jsonschema/_format.py, each behind ``except ImportError``):
# the schema checks no formats, so they are kept from loading while jsonschema imports (issue 32: ~0.2-0.4 s
# CPU of a build process, isoduration with arrow and dateutil, rfc3986_validator, ...), then let be (``idna``
# and the others import normally afterwards, for whoever else uses them)
FORMAT_PACKAGES = ("fqdn", "idna", "rfc3987", "rfc3986_validator", "rfc3339_validator", "webcolors", "jsonpointer",
                   "uri_template", "isoduration")


@functools.lru_cache(maxsize=1)
def _validator():
    """The schema's validator, made once per process. The schema checks no string formats, so
    jsonschema's optional IRI grammar package (``rfc3987_syntax``, whose lark grammars take ~1.5 s to
    compile at import when some other tool installed it) is kept from loading, and the other format
    checkers' packages (:data:`FORMAT_PACKAGES`) while jsonschema imports."""
    sys.modules.setdefault("rfc3987_syntax", None)  # None in sys.modules: "import rfc3987_syntax" fails fast
    held = [m for m in FORMAT_PACKAGES if m not in sys.modules] if "jsonschema" not in sys.modules else []
    sys.modules.update(dict.fromkeys(held))
    try:
        import jsonschema
    finally:
        for m in held:
            if sys.modules.get(m, 0) is None:
                del sys.modules[m]

    cls = jsonschema.validators.validator_for(schema())
    cls.check_schema(schema())
    return cls(schema())


def check_schema(doc):
    """Raise ``ValueError`` naming the first schema violation of a manifest document (the schema check)."""
    validator = _validator()
    from jsonschema.exceptions import best_match

    e = best_match(validator.iter_errors(doc))  # as jsonschema.validate, schema checked once
    if e is not None:
        where = "/".join(str(p) for p in e.absolute_path) or "(root)"
        raise ValueError(f"design manifest: {where}: {e.message}")
    return doc


def field_path(*parts):
    s = ""
    for p in parts:
        s += f"[{p}]" if isinstance(p, int) else (f".{p}" if s else str(p))
    return s


def _finite_walk(doc):
    stack = [(doc, ())]
    while stack:
        o, ps = stack.pop()
        if isinstance(o, bool):
            continue
        if isinstance(o, float) and not math.isfinite(o):
            raise ValueError(f"design manifest: {field_path(*ps)}: {o} is not a finite number")
        if isinstance(o, float) and abs(o) > inputs.MAX_MAGNITUDE:  # 1e300: its square overflows to inf
            raise ValueError(f"design manifest: {field_path(*ps)}: {o:g} is larger than {inputs.MAX_MAGNITUDE:g} in size")
        if isinstance(o, dict):
            stack.extend((v, (*ps, k)) for k, v in o.items())
        elif isinstance(o, list):
            stack.extend((v, (*ps, i)) for i, v in enumerate(o))


def doc_vector(doc, *path, n=3):
    o = doc
    for p in path:
        o = o[p]
    if not isinstance(o, list) or len(o) != n or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                         for x in o):
        raise ValueError(f"design manifest: {field_path(*path)}: must be a list of {n} numbers")
    return np.array(o, float)


def _mnum(doc, *path):
    o = doc
    for p in path:
        o = o[p]
    if not isinstance(o, (int, float)) or isinstance(o, bool):
        raise ValueError(f"design manifest: {field_path(*path)}: must be a number")
    return float(o)


def _get(doc, path):
    o = doc
    for p in path:
        try:
            o = o[p]
        except (KeyError, IndexError, TypeError):
            raise ValueError(f"design manifest: {field_path(*path)}: missing") from None
    return o


def _numbers(doc, path, shape):
    """The value at ``path`` is a nested list of numbers of ``shape`` (``None``: any length >= 1)."""
    def walk(o, dims, where):
        if not dims:
            if not isinstance(o, (int, float)) or isinstance(o, bool):
                raise ValueError(f"design manifest: {field_path(*where)}: must be a number, got {type(o).__name__}")
            return
        if not isinstance(o, list) or (dims[0] is not None and len(o) != dims[0]) or not o:
            n = "n" if dims[0] is None else dims[0]
            raise ValueError(f"design manifest: {field_path(*where)}: must be a list of {n} items")
        for i, x in enumerate(o):
            walk(x, dims[1:], (*where, i))
    value = _get(doc, path)
    walk(value, tuple(shape), tuple(path))
    level = [value]
    for _ in shape[:-1]:  # a rectangular array: the lists of one level all have one length
        level = [x for o in level for x in o]
        if len({len(o) for o in level}) > 1:
            raise ValueError(f"design manifest: {field_path(*path)}: rows must all have the same length")


def _strings(doc, *paths, nullable=()):
    for path in paths:
        v = _get(doc, path)
        if not (isinstance(v, str) or v is None and path in nullable):
            raise ValueError(f"design manifest: {field_path(*path)}: must be a string")


def check_types(doc):
    """Every field the typed view reads has its type and shape (the schema leaves some open)."""
    _strings(doc, ("patient", "side"), ("patient", "sex"), ("patient", "axes_variant"), ("patient", "axis_source"))
    pc = _get(doc, ("patient",)).get("percentile")
    if pc is not None:
        _numbers(doc, ("patient", "percentile"), ())
    _numbers(doc, ("patient", "height_mm"), ())
    for k in ("talocrural_foot", "subtalar_foot"):
        _numbers(doc, ("common_perpendicular", k), (3,))
    for k in ("base", "platform"):
        _numbers(doc, ("pivot", k), (3,))
    ha = doc.get("half_angles_deg")
    if ha is not None:
        if not isinstance(ha, dict):
            raise ValueError("design manifest: half_angles_deg: must be an object {gamma12, gamma21} in deg")
        for k in ("gamma12", "gamma21"):
            if k in ha:
                _numbers(doc, ("half_angles_deg", k), ())
    for i, a in enumerate(_get(doc, ("anchors",))):
        if not isinstance(a, dict):
            raise ValueError(f"design manifest: anchors[{i}]: must be an object")
        for k in ("platform", "base"):
            _numbers(doc, ("anchors", i, k), (3,))
        for k in ("platform_angle_deg", "base_angle_deg", "platform_angle_about_pivot_deg", "base_angle_about_pivot_deg"):
            _numbers(doc, ("anchors", i, k), ())
        c = a.get("cable")
        if not isinstance(c, int) or isinstance(c, bool):
            raise ValueError(f"design manifest: anchors[{i}].cable: must be an integer 1..4")
    for i, _ in enumerate(_get(doc, ("poses",))):
        for k in ("talocrural_deg", "subtalar_deg"):
            _numbers(doc, ("poses", i, k), ())
        _numbers(doc, ("poses", i, "cable_length_mm"), (4,))
    _numbers(doc, ("sensors", "module_centers"), (None, 3))
    _numbers(doc, ("sensors", "markers0"), (None, 3))
    if "wire_exits" in _get(doc, ("sensors",)):
        _numbers(doc, ("sensors", "wire_exits"), (None, None, 3))
    _numbers(doc, ("collision", "clearance_limit_mm"), ())
    for i, c in enumerate(_get(doc, ("checks",))):
        if not isinstance(c, dict):
            raise ValueError(f"design manifest: checks[{i}]: must be an object")
        _strings(doc, ("checks", i, "name"), ("checks", i, "detail"))
        if not isinstance(c.get("passed"), bool):
            raise ValueError(f"design manifest: checks[{i}].passed: must be true or false")
        for k in ("value", "limit"):  # null: a value that does not exist (e.g. no feasible pose)
            if c.get(k) is not None:
                _numbers(doc, ("checks", i, k), ())
    for j in ("talocrural", "subtalar"):
        for k in ("omega", "nu"):
            _numbers(doc, ("axes", j, k), (3,))


def check_meaning(doc):
    """Raise ``ValueError`` for the first fault of meaning in a schema-valid manifest ``doc``: finite
    numbers, unit zero-pitch axes, radii > 0, platform below the base plane, anchors on their circles,
    cables 1..4 once each, ROM lo < hi, poses inside the ROM, a ``design_id`` of exactly 12 hex digits."""
    _finite_walk(doc)
    did = doc["design_id"]
    if not isinstance(did, str) or not ID_RE.fullmatch(did):
        raise ValueError(f"design manifest: design_id: {did!r} must be 12 lowercase hex digits, nothing else")
    for k in ("sensor_platform", "sensor_base", "robot_platform", "robot_base", "sensor_module"):
        r = _mnum(doc, "radii_mm", k)
        if not r > 0:
            raise ValueError(f"design manifest: radii_mm.{k}: {r:g} mm must be > 0")
    zp = _mnum(doc, "platform_z_mm")
    if not zp < 0:
        raise ValueError(f"design manifest: platform_z_mm: {zp:g} mm must be < 0 (platform below the base plane z = 0)")
    for k in ("foot_width_mm", "foot_length_mm", "ankle_height_mm"):
        v = _mnum(doc, "proportions", k)
        if not v > 0:
            raise ValueError(f"design manifest: proportions.{k}: {v:g} mm must be > 0")
    w = {}
    for j in ("talocrural", "subtalar"):
        om = doc_vector(doc, "axes", j, "omega")
        nu = doc_vector(doc, "axes", j, "nu")
        n = float(np.linalg.norm(om))
        if abs(n - 1.0) > UNIT_TOL:
            raise ValueError(f"design manifest: axes.{j}.omega: |omega| = {n:.9g} must be 1 (unit direction)")
        pitch = float(om @ nu)
        if abs(pitch) > PITCH_TOL_MM:
            raise ValueError(f"design manifest: axes.{j}: pitch omega . nu = {pitch:.3g} mm must be 0 (revolute axis)")
        if "point" in doc["axes"][j]:
            p = doc_vector(doc, "axes", j, "point")
            err = float(np.linalg.norm(nu + np.cross(om, p)))
            if err > POINT_TOL_MM * max(1.0, float(np.linalg.norm(p))):
                raise ValueError(f"design manifest: axes.{j}.point: not on the axis (|nu + omega x point| = {err:.3g} mm)")
        w[j] = om
    ang = math.degrees(math.asin(min(1.0, float(np.linalg.norm(np.cross(w["talocrural"], w["subtalar"]))))))
    if ang < MIN_AXIS_ANGLE_DEG:
        raise ValueError(f"design manifest: axes: talocrural and subtalar are {ang:.3g} deg from parallel "
                         f"(at least {MIN_AXIS_ANGLE_DEG:g} deg)")
    pb = doc_vector(doc, "pivot", "base")
    pp = doc_vector(doc, "pivot", "platform")
    if abs(pb[2]) > POINT_TOL_MM or abs(pp[2] - zp) > POINT_TOL_MM or np.linalg.norm(pb[:2] - pp[:2]) > POINT_TOL_MM:
        raise ValueError("design manifest: pivot: base pivot must be on z = 0 and the platform pivot right below it "
                         "on z = platform_z_mm")
    anchors = doc["anchors"]
    if not isinstance(anchors, list) or len(anchors) != 4:
        raise ValueError("design manifest: anchors: must list 4 cables")
    cables = [a.get("cable") if isinstance(a, dict) else None for a in anchors]
    if sorted(c for c in cables if isinstance(c, int) and not isinstance(c, bool)) != [1, 2, 3, 4]:
        raise ValueError(f"design manifest: anchors[*].cable: {cables} must number the cables 1..4, once each")
    rp, rb = _mnum(doc, "radii_mm", "robot_platform"), _mnum(doc, "radii_mm", "robot_base")
    for i, _ in enumerate(anchors):
        for end, centre, r, z in (("platform", pp, rp, zp), ("base", pb, rb, 0.0)):
            a = doc_vector(doc, "anchors", i, end)
            if abs(a[2] - z) > POINT_TOL_MM:
                raise ValueError(f"design manifest: anchors[{i}].{end}: z = {a[2]:g} mm must be {z:g} mm "
                                 f"(the {end} plane)")
            d = float(np.linalg.norm(a[:2] - centre[:2]))
            if abs(d - r) > CIRCLE_TOL_REL * r + 1e-6:
                raise ValueError(f"design manifest: anchors[{i}].{end}: {d:.6g} mm from the pivot, must be on the "
                                 f"robot {end} circle r = {r:.6g} mm")
    rom = doc["rom_deg"]
    for j in ("talocrural", "subtalar"):
        v = rom.get(j) if isinstance(rom, dict) else None
        if not isinstance(v, list) or len(v) != 2:
            raise ValueError(f"design manifest: rom_deg.{j}: must be [lo, hi] in deg")
        lo, hi = _mnum(doc, "rom_deg", j, 0), _mnum(doc, "rom_deg", j, 1)
        if not (-90 <= lo < hi <= 90):
            raise ValueError(f"design manifest: rom_deg.{j}: [{lo:g}, {hi:g}] must satisfy -90 <= lo < hi <= 90 deg")
    for i, q in enumerate(doc["poses"]):
        for j, key in (("talocrural", "talocrural_deg"), ("subtalar", "subtalar_deg")):
            v = _mnum(doc, "poses", i, key)
            lo, hi = rom[j]
            if not lo - 1e-9 <= v <= hi + 1e-9:
                raise ValueError(f"design manifest: poses[{i}].{key}: {v:g} deg is outside rom_deg.{j} [{lo:g}, {hi:g}]")
        L = doc_vector(doc, "poses", i, "cable_length_mm", n=4)
        if not np.all(L > 0):
            raise ValueError(f"design manifest: poses[{i}].cable_length_mm: lengths must be > 0")
    return doc


def recompute_id(doc):
    """The id of a manifest's inputs (patient, axes, ROM, poses, limits): what ``design_id`` must be."""
    from ...design import design_id

    p, ax = doc["patient"], doc["axes"]
    limits = {c.get("name"): c.get("limit") for c in doc["checks"] if isinstance(c, dict)}
    if "stroke_within_limits" not in limits:
        raise ValueError("design manifest: checks: no stroke_within_limits check (needed to recompute design_id)")
    stroke = limits["stroke_within_limits"]
    if isinstance(stroke, bool) or not isinstance(stroke, (int, float)) or not math.isfinite(stroke):
        raise ValueError("design manifest: checks[stroke_within_limits].limit: must be a finite number in mm "
                         "(the stroke limit; needed to recompute design_id)")
    return design_id(p["height_mm"], p["side"], p["sex"], [*ax["talocrural"]["omega"], *ax["talocrural"]["nu"]],
                     [*ax["subtalar"]["omega"], *ax["subtalar"]["nu"]], doc["rom_deg"],
                     [(q["talocrural_deg"], q["subtalar_deg"]) for q in doc["poses"]],
                     doc["collision"]["clearance_limit_mm"], limits["stroke_within_limits"],
                     *_id_inputs(doc), **id_extra_inputs(doc))


def _id_inputs(doc):
    """The load case and actuation options a design id was made from, and the optional ``foot_mm`` (a
    measured foot) and ``size`` (a printed size) of :func:`designtool.design.id_extras` (``inputs``; absent
    in manifests written before the load case existed)."""
    inp = doc.get("inputs")
    if inp is None:
        return None, None
    if not isinstance(inp, dict) or not isinstance(inp.get("load_case"), dict) \
            or not isinstance(inp.get("actuation_options"), dict):
        raise ValueError("design manifest: inputs: must hold the objects load_case and actuation_options")
    return inp["load_case"], inp["actuation_options"]


def id_extra_inputs(doc):
    """``inputs.foot_mm`` [length, width] and ``inputs.size`` [robot platform r, robot base r, anchor step,
    [foot lo, hi] or null, grid n], checked for type (each may be absent)."""
    inp = doc.get("inputs")
    if not isinstance(inp, dict):
        return {}
    out = {}

    def num(v, where, opt=False):
        if v is None and opt:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise ValueError(f"design manifest: inputs.{where}: must be a finite number >= 0"
                             + (" or null" if opt else ""))
        return v

    if "foot_mm" in inp:
        f = inp["foot_mm"]
        if not isinstance(f, list) or len(f) != 2:
            raise ValueError("design manifest: inputs.foot_mm: must be [foot_length_mm, foot_width_mm]")
        out["foot_mm"] = [num(x, f"foot_mm[{i}]") for i, x in enumerate(f)]
    if "size" in inp:
        z = inp["size"]
        if not isinstance(z, list) or len(z) != 5:
            raise ValueError("design manifest: inputs.size: must be [robot_platform_radius_mm, robot_base_radius_mm, "
                             "anchor_step_deg, foot_length_range_mm or null, grid_n]")
        rng = z[3]
        if rng is not None and (not isinstance(rng, list) or len(rng) != 2):
            raise ValueError("design manifest: inputs.size[3]: foot_length_range_mm must be [lo, hi] or null")
        n = z[4]
        if isinstance(n, bool) or not isinstance(n, int) or not 2 <= n <= 101:
            raise ValueError("design manifest: inputs.size[4]: grid_n must be an integer in [2, 101]")
        out["size"] = [num(z[0], "size[0]", True), num(z[1], "size[1]", True), num(z[2], "size[2]", True),
                       None if rng is None else [num(x, f"size[3][{i}]") for i, x in enumerate(rng)], n]
    if "anchor_edits" in inp:  # hand edits (design --edit, issue 24)
        from ...design import check_anchor_edits

        out["anchor_edits"] = check_anchor_edits(inp["anchor_edits"], field="design manifest: inputs.anchor_edits")
    if "anchors_deg" in inp:  # the chosen holes (designtool.design.DesignOptions.anchor_angles_deg)
        z = inp["anchors_deg"]
        if not isinstance(z, list) or len(z) != 2 or any(not isinstance(r, list) or len(r) != 4 for r in z) \
                or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) for r in z for x in r):
            raise ValueError("design manifest: inputs.anchors_deg: must be [[4 platform angles], [4 base angles]] in deg")
        out["anchors_deg"] = z
    return out


def check_manifest(doc, allow_edited=False):
    """Schema, meaning and id of a manifest document; returns the document (with a recomputed id and
    ``"edited_from": <old id>`` when ``allow_edited`` and the id did not match)."""
    if not isinstance(doc, dict):
        raise ValueError(f"design manifest: must be a JSON object, got {type(doc).__name__}")
    doc = to_plain(doc)  # as it reads back from its file: a value that does not exist (NaN) is null
    check_schema(doc)
    check_types(doc)
    check_meaning(doc)
    want = recompute_id(doc)
    if doc["design_id"] != want:
        if not allow_edited:
            raise ValueError(f"design manifest: design_id: {doc['design_id']} does not match the content "
                             f"(recomputed {want}): the manifest was edited; --allow-edited rebuilds the design from its edited "
                             "inputs (new id)")
        doc = dict(doc, design_id=want, edited_from=doc["design_id"])
    return doc
