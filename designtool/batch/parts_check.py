"""The printed parts as the optimiser's constraint (docs/optimize.md, issues 21, 30): the cheap screen of a
design's parts (:func:`parts_screen`: the builders without meshing or solids, ``cad.geometry.no_solids``), the
full verdict (:func:`parts_buildable`: built, split to the bed, assembled), and the optimiser run under them
(:func:`optimize_buildable`: ``design --optimize``, ``batch --optimize``, the app's Optimise) or without them
(:func:`optimize_note`: the cheap note of a failing design). Within one optimisation a design's record and
screen parts are made once (:func:`shared_screens`)."""
from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import re


def parts_violations(design, rec=None, specs=None):
    """The impossible-geometry list of a design's printed parts (``cad.parts`` builders, no meshing, no solids:
    ``cad.geometry.no_solids``; the violations are found on the 2D features): empty when the parts can be
    built. The optimiser's further constraint (docs/optimize.md). ``rec``: the design's record when the
    caller has it (the builders' per-record layouts are then reused); ``specs``: its builders' parts too."""
    if specs is None:
        specs = _screen_specs(record_of_design(design) if rec is None else rec)
    return [v for s in specs for v in s.violations]


def _screen_specs(rec):
    """The parts of ``rec`` as the builders make them without solids (``cad.geometry.no_solids``): every 2D
    feature, check and layer of the full build's parts, for the screens."""
    from ..cad import geometry, parts

    with geometry.no_solids():
        return tuple(b(rec) for b in parts.BUILDERS)


def record_of_design(design):
    """``io.manifest.record_of(design)``, once per design within :func:`shared_screens`."""
    from ..io.manifest import record_of

    cache = _SHARED.get()
    if cache is None:
        return record_of(design)
    hit = cache.get(id(design))
    if hit is None or hit[0] is not design:
        hit = cache[id(design)] = [design, record_of(design), None]
    return hit[1]


def _specs_of(design, rec):
    cache = _SHARED.get()
    hit = None if cache is None else cache.get(id(design))
    if hit is None or hit[0] is not design or hit[1] is not rec:
        return _screen_specs(rec)
    if hit[2] is None:
        hit[2] = _screen_specs(rec)
    return hit[2]


_SHARED = contextvars.ContextVar("designtool_shared_screens", default=None)


@contextlib.contextmanager
def shared_screens():
    """Within: a design's record and its screen parts (no solids) are made once and shared by
    :func:`parts_screen` and :func:`parts_buildable` (the optimiser screens a design, then builds the
    best in full); the full build's solids are always made afresh. Dropped on exit."""
    token = _SHARED.set({})
    try:
        yield
    finally:
        _SHARED.reset(token)


def buildable_settings(printer=None):
    """The optimiser's settings of :func:`optimize_buildable`: the defaults, the platform radius bounded by what
    the one-piece bridge lets fit the printer's bed (``cad.build.max_platform_radius_mm``)."""
    from ..cad import build
    from ..design.optimize import OptimizeOptions

    base = OptimizeOptions()
    lo, hi = base.platform_radius_range_mm
    return dataclasses.replace(base, platform_radius_range_mm=(lo, min(hi, build.max_platform_radius_mm(printer, lo, hi))))


def optimize_buildable(spec, options=None, printer=None):
    """:func:`designtool.optimize.optimize_design` under the build's constraint (:func:`parts_buildable`),
    its platform radius bounded by what the one-piece bridge lets fit the bed
    (``cad.build.max_platform_radius_mm``): the optimum of ``design --optimize``, ``batch --optimize`` and
    the app's Optimise."""
    from ..design import DesignOptions
    from ..design.optimize import optimize_design
    from ..mechanism import actuation

    opt = buildable_settings(printer)
    # a printed actuator unit for the chosen motor (a motor the user forces stands: the parts refuse it if it has none)
    unit = lambda d: d.options.actuation.motor is not None or actuation.has_printed_unit(d.actuation.motor_choice)  # noqa: E731
    with shared_screens():  # the record and screen parts of the design built in full are the screen's
        return optimize_design(spec, DesignOptions() if options is None else options, opt,
                               accept=lambda d: unit(d) and parts_buildable(d, printer),
                               screen=lambda d: parts_screen(d) if unit(d) else ((0, ""),), free_screen=parts_screen)


def optimize_note(spec, options=None, printer=None):
    """The optimiser's search without building parts (about 1-2 s: design checks only, the platform radius
    bounded by the one-piece bridge on the bed): the cheap note of a failing design (``design`` without
    ``--optimize``, issue 30)."""
    from ..cad import build
    from ..design import DesignOptions
    from ..design.optimize import OptimizeOptions, optimize_design

    base = OptimizeOptions()
    lo, hi = base.platform_radius_range_mm
    opt = dataclasses.replace(base, platform_radius_range_mm=(lo, min(hi, build.max_platform_radius_mm(printer, lo, hi))))
    return optimize_design(spec, DesignOptions() if options is None else options, opt)


def size_setting_builds(size, setting_deg, printer=None, full=True):
    """Whether a reconfigurable size's parts build at one hole setting (right foot, the size's design stature,
    its slider centre): ``full`` the parts built and assembled (:func:`parts_buildable`), else the cheap
    screen (:func:`parts_screen`); the design checks aside (a setting serves the patients it fits)."""
    from ..design import DesignOptions, build_design
    from ..patient.ankle import PatientSpec

    spec = PatientSpec(height_mm=size.design_height_mm)
    row = tuple(float(v) for v in setting_deg)
    d = build_design(spec, dataclasses.replace(size.options(DesignOptions()), anchor_angles_deg=(row, row)))
    return parts_buildable(d, printer) if full else not parts_screen(d)


def parts_screen(design):
    """The cheap part of the build's constraint, inside the optimiser's search (no meshing, no solids): the
    holes the ``cad.parts`` builders blame, as (cable, "platform" | "base") (a fault of the platform side --
    ring, posts, sole plates -- or of the base ring); ``((0, ""),)`` for a fault naming no cable; empty when
    none."""
    from ..cad import geometry
    from ..cad.cable_screen import cable_screen
    from ..cad.parts import common as pc
    from ..cad.parts import fairlead as fl
    from ..cad.parts import ring

    with geometry.no_solids():  # the builders' and the meter's layouts without solids (cad.parts.common.per_record)
        try:
            rec = record_of_design(design)
            viol = parts_violations(design, rec, _specs_of(design, rec))
        except ValueError:
            return ((0, ""),)
        out = set()
        boss = (fl.post_hole_boss_r(rec), pc.POST_BOSS_R, pc.POST_BOSS_R)  # about the cable hole (its mouth), the bolts
        for a in rec.anchors:  # an anchor post's bosses clear the one-piece bridge across the ring at 0 / 180 deg
            pts = fl.post_footprint(rec, a.platform_angle_about_pivot_deg)  # (the assembly's no_overlap check)
            if min(abs(float(q[1])) - b for q, b in zip(pts, boss)) < pc.bridge_width(rec) / 2 + 0.5:
                out.add((a.cable, "platform"))
        # no two anchor posts overlap (the assembly's no_overlap: both their platform holes are blamed)
        out |= {(c, "platform") for c in ring.posts_meeting(rec)}
        # the cables clear the Turmell-Meter's base (under the base ring: the base hole is blamed)
        out |= {(c, "base") for c in cable_screen(rec)}
    for v in viol:
        part = v.split(":", 1)[0]
        ring = "base" if part.startswith(("base", "shank")) else "platform"
        cables = {int(m) for m in re.findall(r"(?:cable |notch )(\d)", v)}
        out |= {(c, ring) for c in cables} or {(0, "")}
    return tuple(sorted(out))


def parts_buildable(design, printer=None):
    """True when the printed parts of ``design`` can be built and assembled as ``designtool build``
    builds them: no impossible geometry (cheap, first), every part split to fit the bed
    (``cad.build.unsplittable_parts`` first, then ``cad.build.build_part_set``) and every assembly check
    passing (``cad.assembly``): the optimiser's
    further constraint (docs/optimize.md); a builder refusing the design counts as not."""
    from ..cad import assembly, build

    try:
        rec = record_of_design(design)
        specs = _specs_of(design, rec)
        if parts_violations(design, rec, specs):
            return False
        if build.unsplittable_parts(rec, printer, specs):  # a ring no split brings onto the bed: no need to mesh
            return False
        parts = build.build_part_set(rec, printer)
        return not assembly.assembly_report(rec, parts).failed
    except ValueError:
        return False
