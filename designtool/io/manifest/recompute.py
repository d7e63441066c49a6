"""Derived fields recomputed on read (issue 24): the design is rebuilt from the document's inputs and every
derived field must agree within round-off (:func:`verified_doc`)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ... import __version__
from ...patient.ankle import Axis
from ..jsonio import to_plain
from .reader import check_manifest, doc_vector, field_path, id_extra_inputs
from .writer import design_to_doc


# -- derived fields recomputed on read (issue 24) ------------------------------------------------
# A design document is the contract between design and parts: on reading it, the design is rebuilt
# from its inputs (patient, options, size, recorded edits) with the pipeline (design.build_design +
# design_to_doc) and every derived field must agree within round-off.
DERIVED_ABS_TOL = 1e-9  # in the field's unit (mm, deg, N, ...): round-off of a double pipeline
DERIVED_REL_TOL = 1e-7  # relative: a linear programme's tolerance across machines, far below any print tolerance
NOT_DERIVED = ("schema", "designtool_version", "design_id")  # checked elsewhere (schema, id) or informational
NOT_DERIVED_PATIENT = ("percentile",)  # the height is the input; the percentile only says where it came from
# One of several equal optima of a tension linear programme (the neutral pretension distribution and the
# RMS over the grid): the solver's choice among them moves with round-off of the inputs (measured: 29 % on
# a neutral tension of an angles-variant left foot rebuilt from its recovered angles). Compared by type only.
# Every field the parts read (peak tensions, motor peaks, cable) is compared by value.
LP_CHOSEN = (("actuation", "stiffness_neutral", "tensions_n"), ("actuation", "stiffness_neutral", "geometric_nm_rad"),
             ("actuation", "stiffness_neutral", "total_nm_rad"), ("actuation", "cables", None, "rms_tension_n"),
             ("actuation", "cables", None, "motor_torque_rms_nm"))


def lp_chosen(path):
    return any(len(path) >= len(p) and all(q is None or q == x for q, x in zip(p, path)) for p in LP_CHOSEN)


def _fields(cls, d, where):
    names = {f.name for f in dataclasses.fields(cls)}
    extra = sorted(set(d) - names)
    if extra:
        raise ValueError(f"design manifest: {where}.{extra[0]}: not an input of this designtool "
                         f"(allowed: {', '.join(sorted(names))})")
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


def _right_frame(v, side, pseudo=False):
    """A left foot's point (or, ``pseudo``, axis direction) in the right foot's frame (ankle.MIRROR)."""
    from ...patient.ankle import MIRROR

    v = np.asarray(v, float)
    if side != "left":
        return v
    return -(MIRROR @ v) if pseudo else MIRROR @ v


def _neighbours(x, k=3):
    """``x`` as typed (:func:`_typed_value`), ``x``, then the doubles up to ``k`` ulps either side of it."""
    out, lo, hi = [_typed_value(x), x], x, x
    for _ in range(k):
        lo, hi = math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)
        out += [lo, hi]
    return list(dict.fromkeys(out))


def _flip(x):
    """``x`` +- 180 deg, kept within [-180, 180]."""
    return x - 180.0 if x > 0 else x + 180.0


def _all_exact(candidates, target, fn):
    """Every candidate whose ``fn`` reproduces ``target`` bit for bit (in order)."""
    return [c for c in candidates if np.array_equal(fn(c), target)]


def _exact(candidates, target, fn):
    """The first candidate whose ``fn`` reproduces ``target`` bit for bit, else the first candidate: the
    rebuild then starts from the very doubles the design was made from (round-off in the inputs moves the
    choices of degenerate tension LPs and argmax ties, measured: a 1-ulp Q moved the peak's cable)."""
    for c in candidates:
        if np.array_equal(fn(c), target):
            return c
    return candidates[0]


def _recovered_angles(doc, side):
    """The four axis angles (deg) of a manifest's axes (the inverse of ``ankle.axis_directions``):
    ``w_TC = (sin b sin a, sin b cos a, cos b)``, ``w_ST = (cos d cos c, -sin d, cos d sin c)``; of the two
    angle pairs of one direction and their neighbouring doubles, the one ``axis_directions`` maps to the
    written direction exactly."""
    from ...patient.ankle import AxisAngles, axis_directions

    wt = _right_frame(doc_vector(doc, "axes", "talocrural", "omega"), side, True)
    ws = _right_frame(doc_vector(doc, "axes", "subtalar", "omega"), side, True)
    ut, us = wt / np.linalg.norm(wt), ws / np.linalg.norm(ws)
    b = math.degrees(math.acos(max(-1.0, min(1.0, float(ut[2])))))
    a = math.degrees(math.atan2(float(ut[0]), float(ut[1])))
    c = math.degrees(math.atan2(float(us[2]), float(us[0])))
    d = math.degrees(math.atan2(float(-us[1]), math.hypot(float(us[0]), float(us[2]))))
    ab = [(x, y) for a0, b0 in ((a, b), (_flip(a), -b)) for x in _neighbours(a0, 4) for y in _neighbours(b0, 4)]
    cd = [(x, y) for c0, d0 in ((c, d), (_flip(c), 180.0 - d if d > 0 else -180.0 - d))
          for x in _neighbours(c0, 4) for y in _neighbours(d0, 4)]
    a, b = _exact(ab, wt, lambda t: axis_directions(AxisAngles(t[0], t[1], 0.0, 0.0))[0])
    # (c, d) and (c +- 180, 180 - d) give one ST direction but opposite r2 directions: the pair (and Q) that
    # gives the written r2 exactly is the one it was made from
    matches = _all_exact(cd, ws, lambda t: axis_directions(AxisAngles(0.0, 0.0, t[0], t[1]))[1]) or cd[:1]
    for c, d in matches:
        q, exact = _st_offset_exact(doc, side, c)
        if exact:
            return AxisAngles(a, b, c, d), q
    c, d = matches[0]
    return AxisAngles(a, b, c, d), _st_offset_exact(doc, side, c)[0]


def _st_offset(doc, side, st_inclination_deg):
    return _st_offset_exact(doc, side, st_inclination_deg)[0]


def _st_offset_exact(doc, side, st_inclination_deg):
    """Isman & Inman's Q of a manifest: ``r2 = r1 + Q (sin c, 0, -cos c)`` (patient.ankle), read from its
    reference points (None when it has none, or when it is the mean: the default); of Q and its
    neighbouring doubles, the one that gives the written ``r2`` exactly."""
    refs = doc.get("reference_points_mm")
    if not isinstance(refs, dict) or "r1" not in refs or "r2" not in refs:
        return None, False
    r1 = _right_frame(doc_vector(doc, "reference_points_mm", "r1"), side)
    r2 = _right_frame(doc_vector(doc, "reference_points_mm", "r2"), side)
    phi = np.radians(90.0 - st_inclination_deg)  # as patient.ankle.build_ankle_model
    direction = np.array([np.cos(phi), 0.0, -np.sin(phi)])
    q = float((r2 - r1) @ direction)
    from ...patient import anthropometry

    mean = anthropometry.load_ankle_measures()["Q"].mean
    if np.array_equal(r1 + mean * direction, r2):
        return None, True  # the mean (not given): rebuilt exactly as it was made
    # per coordinate (r1 is on the z axis: r2_x / dir_x is Q within an ulp or two; the z difference cancels)
    cands = [_typed_value(q)] + [x for i in (0, 2) if abs(direction[i]) > 1e-3
                                 for x in _neighbours(float((r2[i] - r1[i]) / direction[i]), 4)] + _neighbours(q)
    fn = lambda x: r1 + x * direction  # noqa: E731
    hit = _all_exact(list(dict.fromkeys(cands)), r2, fn)
    if hit:
        return hit[0], True
    return (None if abs(q - mean) < 1e-9 else cands[0]), False


def _typed_value(x, digits=9):
    """A recovered input as it was most likely typed (rounded to ``digits`` decimals), so that the design is
    rebuilt from the same double as far as possible (round-off is amplified by degenerate tension LPs)."""
    r = round(x, digits)
    return r if abs(r - x) < 10.0 ** -digits else x


def design_inputs(doc):
    """The :class:`~designtool.patient.ankle.PatientSpec` and :class:`~designtool.design.DesignOptions` a
    checked manifest was made from (the reverse of what :func:`design_to_doc` records): height, sex, side
    and axes of ``patient`` (a preset variant with its Q read from ``r2``; ``angles`` recovered from the
    axis directions; ``explicit`` axes as written), the ROM, the extra poses (``poses[5:]``), the clearance
    and stroke limits, ``inputs`` (load case, actuation options, measured foot, printed size) and the
    recorded anchor edits."""
    from ...design import DesignOptions
    from ...mechanism import actuation, loads
    from ...patient.ankle import PUBLISHED_ANGLES, PatientSpec

    p = doc["patient"]
    side, variant = p["side"], p["axes_variant"]
    inp = doc.get("inputs")
    if not isinstance(inp, dict):
        raise ValueError("design manifest: inputs: missing (a manifest of an older designtool: design it again "
                         "from the patient)")
    extra = id_extra_inputs(doc)
    foot = extra.get("foot_mm") or (None, None)
    kw = dict(height_mm=p["height_mm"], sex=None if p["sex"] == "unspecified" else p["sex"], side=side,
              axes_variant=variant, axes_source=p["axis_source"], foot_length_mm=foot[0], foot_width_mm=foot[1])
    if variant == "explicit":
        ax = doc["axes"]
        kw["axes"] = tuple(Axis.from_screw(ax[j]["omega"], ax[j]["nu"], field=f"axes.{j}") if "point" not in ax[j]
                           else Axis(doc_vector(doc, "axes", j, "omega"), doc_vector(doc, "axes", j, "nu"),
                                     doc_vector(doc, "axes", j, "point"))  # as written: the same doubles
                           for j in ("talocrural", "subtalar"))
    elif variant == "angles":
        kw["angles"], kw["st_offset_mm"] = _recovered_angles(doc, side)
    elif variant in PUBLISHED_ANGLES:
        kw["st_offset_mm"] = _st_offset(doc, side, PUBLISHED_ANGLES[variant].st_inclination_deg)
    elif variant == "population-mean":
        from ...patient import anthropometry

        kw["st_offset_mm"] = _st_offset(doc, side, anthropometry.load_ankle_measures()["st_inclination"].mean)
    else:
        raise ValueError(f"design manifest: patient.axes_variant: {variant!r} is not a variant of this designtool")
    spec = PatientSpec(**kw)
    stroke = next(c["limit"] for c in doc["checks"] if c["name"] == "stroke_within_limits")
    size = extra.get("size")
    opts = DesignOptions(
        {k: tuple(v) for k, v in doc["rom_deg"].items()},
        tuple((q["talocrural_deg"], q["subtalar_deg"]) for q in doc["poses"][5:]),
        doc["collision"]["clearance_limit_mm"], stroke,
        _fields(loads.LoadCase, inp["load_case"], "inputs.load_case"),
        _fields(actuation.ActuationOptions, inp["actuation_options"], "inputs.actuation_options"))
    if size is not None:
        opts = dataclasses.replace(opts, robot_platform_radius_mm=size[0], robot_base_radius_mm=size[1],
                                   anchor_step_deg=size[2], foot_length_range_mm=None if size[3] is None
                                   else tuple(size[3]), grid_n=size[4])
    if extra.get("anchors_deg") is not None:  # the holes an optimiser chose (docs/optimize.md)
        opts = dataclasses.replace(opts, anchor_angles_deg=tuple(tuple(float(x) for x in r) for r in extra["anchors_deg"]))
    opts = _with_edits(opts, inp)
    return spec, opts


def _with_edits(opts, inp):
    """``opts`` with the anchor edits recorded under ``inputs.anchor_edits`` (``design --edit``)."""
    if "anchor_edits" not in inp:
        return opts
    from ...design import check_anchor_edits

    return dataclasses.replace(opts, anchor_edits=check_anchor_edits(inp["anchor_edits"],
                                                                     field="design manifest: inputs.anchor_edits"))


def _key(spec, opts):
    """A hashable key of a spec and options (their plain JSON)."""
    import json

    def plain(o):
        if dataclasses.is_dataclass(o):
            return {f.name: plain(getattr(o, f.name)) for f in dataclasses.fields(o)}
        if isinstance(o, dict):
            return {str(k): plain(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [plain(v) for v in o]
        if isinstance(o, np.ndarray):
            return o.tolist()
        return o

    return json.dumps([plain(spec), plain(opts)], sort_keys=True, allow_nan=True)


_REBUILT: dict = {}  # key -> rebuilt document (a sweep over mutations of one manifest rebuilds it once)


def rebuilt_doc(doc):
    """The document of the design rebuilt from ``doc``'s inputs (:func:`design_inputs`), as it reads back
    from a file; a ``ValueError`` when the inputs make no design."""
    from ...design import build_design

    try:
        spec, opts = design_inputs(doc)
    except (TypeError, KeyError, IndexError, AttributeError) as e:  # a shape the checks above did not foresee
        raise ValueError(f"design manifest: inputs: malformed ({type(e).__name__}: {e})") from None
    key = _key(spec, opts)
    if key not in _REBUILT:
        try:
            _REBUILT[key] = to_plain(design_to_doc(build_design(spec, opts)))
        except ValueError as e:
            raise ValueError(f"design manifest: its inputs make no design ({str(e).splitlines()[0]})") from None
        except (TypeError, KeyError, IndexError, AttributeError) as e:  # e.g. a load-case field of another shape
            raise ValueError(f"design manifest: its inputs make no design ({type(e).__name__}: "
                             f"{str(e).splitlines()[0] if str(e) else ''})") from None
        if len(_REBUILT) > 64:
            _REBUILT.pop(next(iter(_REBUILT)))
    return _REBUILT[key]


def _short(v):
    import json

    s = json.dumps(v, allow_nan=True) if not isinstance(v, str) else repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


def _is_num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def first_difference(have, want, path=()):
    """``(path, have, want)`` of the first field of ``want`` (in document order) that ``have`` lacks, holds
    beyond round-off (:data:`DERIVED_ABS_TOL`, :data:`DERIVED_REL_TOL`) or of another type; a key of ``have``
    that ``want`` has not is a difference too. ``None`` when they agree."""
    stack = [(have, want, path)]
    while stack:
        h, w, ps = stack.pop()
        if isinstance(w, dict):
            if not isinstance(h, dict):
                return ps, h, w
            for k in w:
                if k not in h:
                    return (*ps, k), "(missing)", w[k]
            for k in h:
                if k not in w:
                    return (*ps, k), h[k], "(not a field of this design)"
            stack.extend((h[k], w[k], (*ps, k)) for k in reversed(list(w)))
        elif isinstance(w, list):
            if not isinstance(h, list) or len(h) != len(w):
                return ps, h if not isinstance(h, list) else f"{len(h)} items", \
                    w if not isinstance(h, list) else f"{len(w)} items"
            stack.extend((h[i], w[i], (*ps, i)) for i in reversed(range(len(w))))
        elif _is_num(w) and _is_num(h):
            if lp_chosen(ps):
                continue
            if abs(h - w) > DERIVED_ABS_TOL + DERIVED_REL_TOL * max(abs(h), abs(w)):
                return ps, h, w
        elif h != w or type(h) is not type(w) and not (_is_num(h) and _is_num(w)):
            return ps, h, w
    return None


def check_derived(doc):
    """Refuse a checked manifest whose derived fields disagree with the design rebuilt from its inputs,
    naming the first differing field (module doc). Returns ``doc``."""
    want = rebuilt_doc(doc)
    for key in want:
        if key in NOT_DERIVED:
            continue
        h, w = doc.get(key, "(missing)"), want[key]
        if key == "patient" and isinstance(h, dict):
            h = {k: v for k, v in h.items() if k not in NOT_DERIVED_PATIENT}
            w = {k: v for k, v in w.items() if k not in NOT_DERIVED_PATIENT}
        diff = first_difference(h, w, (key,))
        if diff is not None:
            where, have, got = diff
            ver = doc.get("designtool_version")
            note = f"; written by designtool {ver}, this is {__version__}" if ver != __version__ else ""
            raise ValueError(f"design manifest: {field_path(*where)}: {_short(have)} in the file, {_short(got)} recomputed "
                             f"from its inputs (a derived field was edited{note}; 'designtool design --edit FILE' "
                             "makes a deliberate edit)")
    if "optimize" in doc:
        check_optimize(doc)
    return doc


def optimize_section(doc):
    """The ``optimize`` section (``design --optimize``, docs/optimize.md) recomputed from the manifest's
    inputs and the section's own search record: the optimum is the design the inputs make, the heuristic the
    design of the same inputs without the optimiser's holes and free radii (``fixed_radii`` says which radii the
    user fixed); ``improved`` their ranking; the search settings, evaluation count, hole step and the further
    constraint's counts (the search itself is not re-run) are checked for type and range."""
    from ...design import build_design
    from ...design import optimize

    sec = doc["optimize"]
    if not isinstance(sec, dict):
        raise ValueError("design manifest: optimize: must be an object (the section design --optimize writes)")
    fixed = sec.get("fixed_radii")
    if not (isinstance(fixed, dict) and set(fixed) == {"platform", "base"} and all(isinstance(v, bool) for v in fixed.values())):
        raise ValueError("design manifest: optimize.fixed_radii: must be {platform: true|false, base: true|false}")
    settings = sec.get("settings")
    if not isinstance(settings, dict):
        raise ValueError("design manifest: optimize.settings: must be an object of the optimiser's settings")
    try:
        opt = _fields(optimize.OptimizeOptions, settings, "optimize.settings").checked()
    except (TypeError, ValueError) as e:
        raise ValueError(f"design manifest: optimize.settings: {str(e).splitlines()[0]}") from None
    evals, step, acc = sec.get("evaluations"), sec.get("hole_step_deg"), sec.get("further_constraint")
    if not isinstance(evals, int) or isinstance(evals, bool) or evals < 0:
        raise ValueError(f"design manifest: optimize.evaluations: must be a count (an integer >= 0), got {_short(evals)}")
    if not _is_num(step) or not 0 < step <= 360:
        raise ValueError(f"design manifest: optimize.hole_step_deg: must be a number in (0, 360] deg, got {_short(step)}")
    if acc is not None and not (isinstance(acc, dict) and set(acc) in ({"offered", "rejected"}, {"offered", "rejected", "screened"})
                                and all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in acc.values())
                                and acc["rejected"] <= acc["offered"]):
        raise ValueError("design manifest: optimize.further_constraint: must be null or {offered, rejected[, screened]} counts")
    spec, opts = design_inputs(doc)
    best = build_design(spec, opts)
    plain = dataclasses.replace(opts, anchor_angles_deg=None,
                                robot_platform_radius_mm=opts.robot_platform_radius_mm if fixed["platform"] else None,
                                robot_base_radius_mm=opts.robot_base_radius_mm if fixed["base"] else None)
    heuristic = best if plain == opts else build_design(spec, plain)
    res = optimize.OptimizeResult(heuristic, best, opt, evals, float(step), (fixed["platform"], fixed["base"]), acc)
    return to_plain(optimize.result_doc(res))


def check_optimize(doc):
    """Refuse a manifest whose ``optimize`` section differs from :func:`optimize_section`, naming the field."""
    want = optimize_section(doc)
    diff = first_difference(doc["optimize"], want, ("optimize",))
    if diff is not None:
        where, have, got = diff
        raise ValueError(f"design manifest: {field_path(*where)}: {_short(have)} in the file, {_short(got)} recomputed "
                         "from its inputs (the optimize section was edited; design --optimize writes it)")


def verified_doc(doc, allow_edited=False):
    """Schema, meaning, id and derived fields of a manifest read from a file. With ``allow_edited``, a
    document whose inputs were edited (the id does not match) is rebuilt from those inputs: every derived
    field and check recomputed, the new id, ``edited_from`` the old one."""
    given = doc.get("design_id") if isinstance(doc, dict) else None
    doc = check_manifest(doc, allow_edited)
    if doc["design_id"] != given:  # --allow-edited and the inputs were edited
        new = rebuilt_doc(doc)  # its own id: the edited ROM, say, also moves the corner poses
        keep = {k: v for k, v in doc.items() if k not in new and k not in ("build", "parts")}
        return {**new, **keep, "edited_from": given}
    return check_derived(doc)
