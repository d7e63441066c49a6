"""The actuator's assembly checks (issue 27; docs/actuation.md): the servo's output bearing, the fleet angle,
the maker's case against the printed parts, the horn screws' engagement. Each is a
:class:`designtool.core.checks.Check`; :func:`checks` is called by the assembly report for every part set
with an actuator unit.

* ``motor_radial_load``: the force and the moment the horn carries against the maker's radial load at its
  distance (``F_allowed``, ``F_allowed * d_allowed``). With the drum on its own axle and bearings and the
  servo coupled through an Oldham disc, the horn carries at most the tongues' friction
  ``F = sqrt(2) mu tau / r_c`` at the coupler's tongue (:func:`coupled_horn_load`); a drum screwed on
  the horn (the unit of issue 22) carries the cable's whole pull ``F = T`` at the groove
  (:func:`cantilever_horn_load`).
* ``fleet_angle``: ``atan(max |z_turn - z_exit| / L)`` over the working turns, ``L`` the distance from the
  drum's tangent point to the Bowden stop's mouth.
* ``motor_fit``: the maker's case box and horn disc (motor_geometry.csv) at every motor frame against every
  printed actuator part: no overlap; the horn screws engage 0 < e <= the horn's thread depth.
"""
from __future__ import annotations

import math

import numpy as np

from ..core.checks import Check

OVERLAP_MM3 = 1.0  # the assembly's tolerance for a touching contact (cad/assembly.py uses the same idea)


def horn_load_limits(mg):
    """(force N, moment N*mm) the maker allows on the output: the radial load and its distance from the horn."""
    return mg.radial_load_n, mg.radial_load_n * mg.radial_load_at_mm


def cantilever_horn_load(tension_n, z_mm):
    """Force and moment on the horn of a drum carried by the horn alone: the pull ``T`` at ``z`` from the horn."""
    return float(tension_n), float(tension_n * z_mm)


def coupled_horn_load(torque_nmm, r_contact_mm, z_contact_mm, mu):
    """Force and moment on the horn through an Oldham coupling: each tongue bears on its slot's flanks as a couple
    ``tau / (2 r_c)`` at ``+/- r_c`` and slides along the slot, so a misalignment leaves only the flanks' friction,
    ``mu tau / r_c`` per sliding direction, ``sqrt(2) mu tau / r_c`` when both slide (the worst case), at the
    coupler's contact height ``z_c``."""
    F = math.sqrt(2.0) * mu * torque_nmm / r_contact_mm
    return float(F), float(F * z_contact_mm)


def applied_pull_n(rec, motor, geo):
    """The hardest pull the servo can put on its drum: at its current limit (the design's ``t_max_n`` times the
    capstan factor) when it has one, else at stall; never less than the design's peak motor-side tension."""
    from ..mechanism import actuation
    from .parts import actuator as AC

    s = rec.document["actuation"]["settings"]
    peak = s["capstan_factor"] * max(AC.record_parts(rec)[3])
    lsb = actuation.current_limit_lsb(motor, s["capstan_factor"] * s["t_max_n"], geo.winding_r)
    lim = s["capstan_factor"] * s["t_max_n"] if lsb is not None else motor.stall_torque_nm * 1000.0 / geo.winding_r
    return max(peak, lim)


def _radial(rec):
    from .parts import actuator as AC

    motor, drum, cable_d, peaks = AC.record_parts(rec)
    mg, geo, st = AC._sizes(rec)
    T = applied_pull_n(rec, motor, geo)
    F, M = coupled_horn_load(T * geo.winding_r, AC.CONTACT_R_MM, AC.COUPLER_DISC_MM + AC.TONGUE_H_MM / 2,
                             AC.FRICTION_DOG)
    Fa, Ma = horn_load_limits(mg)
    v = max(F / Fa, M / Ma)
    return Check("motor_radial_load", v <= 1.0, v, 1.0,
                 f"horn: {F:.1f} N (allowed {Fa:g} N) and {M:.0f} N*mm (allowed {Ma:g} N*mm: {Fa:g} N at "
                 f"{mg.radial_load_at_mm:g} mm, {mg.family} maker's figure) at the most the servo can pull, {T:.0f} N; the drum runs "
                 "on its axle in two 608 bearings, the Oldham coupling passes torque (friction bound sqrt(2) mu tau / r_c)")


def _fleet(rec):
    from .parts import actuator as AC

    mg, geo, st = AC._sizes(rec)
    L = st.stop_y - AC.STOP_W_MM / 2
    z = st.drum_z + geo.z_groove0 + np.linspace(0.0, geo.working_span_mm, 33)
    f = float(np.degrees(np.arctan(np.max(np.abs(z - st.exit_z)) / L)))
    return Check("fleet_angle", f <= AC.FLEET_LIMIT_DEG, f, AC.FLEET_LIMIT_DEG,
                 f"cable from the drum's working turns ({geo.working_span_mm:.1f} mm span) to the Bowden stop {L:.0f} mm "
                 f"away: {f:.2f} deg (grooved drum: at most {AC.FLEET_LIMIT_DEG:g} deg)")


def case_solids(mg, T):
    """The maker's case box and horn disc of ``mg`` at the motor frame ``T`` (manifold3d, shank frame)."""
    import manifold3d as m3
    from . import joints as J
    from .parts import actuator as AC

    a, H, W, D = mg.axis_from_end_mm, mg.case_h_mm, mg.case_w_mm, mg.case_d_mm
    case = m3.Manifold.cube([W, H, D]).translate([-W / 2, a - H, AC.PLATE_T_MM])
    horn = m3.Manifold.cylinder(AC.HORN_T_MM, mg.horn_d_mm / 2, mg.horn_d_mm / 2, 48).translate(
        [0.0, 0.0, AC.PLATE_T_MM + D])
    return case.transform(J.affine(T)), horn.transform(J.affine(T))


def _box(solid):
    b = np.asarray(solid.bounding_box(), float)
    return b[:3], b[3:]


def _fit(rec, parts_built, made=None):
    import manifold3d as m3
    from . import joints as J
    from .parts import actuator as AC

    mg, geo, st = AC._sizes(rec)
    placed = []
    for p in parts_built:
        if p.body != "actuator":
            continue
        base = made.get(p.file) if made else None  # the assembly's own manifold of this part (assembly.part_manifolds), or made here alike
        if base is None:
            base = m3.Manifold(m3.Mesh(np.asarray(p.part_mesh.vertices, np.float32), np.asarray(p.part_mesh.faces, np.uint32)))
        frames = {np.asarray(T, float).round(9).tobytes(): T for _, T in p.instances}  # both configurations: once
        placed += [(p.name, s, _box(s)) for s in (base.transform(J.affine(T)) for T in frames.values())]
    worst, where = 0.0, []
    for k, T in enumerate(AC.motor_frames(rec)):
        for what, sol in zip(("case", "horn"), case_solids(mg, T)):
            lo, hi = _box(sol)
            for name, s, (slo, shi) in placed:
                if np.any(hi < slo) or np.any(shi < lo):  # boxes apart: the intersection is empty (volume 0), no boolean
                    continue
                v = (sol ^ s).volume()
                if v > OVERLAP_MM3:
                    where.append(f"motor {k + 1} {what} in {name} ({v:.0f} mm3)")
                worst = max(worst, v)
    e = st.horn_engage_mm
    ok_screw = 0.0 < e <= mg.horn_thread_depth_mm + 1e-9
    if not ok_screw:
        where.append(f"horn screws engage {e:.1f} mm (the horn's thread: {mg.horn_thread_depth_mm:g} mm)")
    return Check("motor_fit", not where, worst, OVERLAP_MM3,
                 "; ".join(where[:4]) if where else
                 f"the {mg.family} case ({mg.case_w_mm:g} x {mg.case_h_mm:g} x {mg.case_d_mm:g} mm) and horn clear every "
                 f"printed actuator part; horn screws M2 x {st.horn_screw_mm} engage {e:.1f} of {mg.horn_thread_depth_mm:g} mm")


def checks(rec, parts_built, made=None):
    """The actuator checks of a part set (() without an actuator unit); ``made``: {file: manifold of the part
    mesh} already made (:func:`designtool.cad.assembly.part_manifolds`)."""
    if not any(p.name == "actuator_unit" for p in parts_built):
        return ()
    return (_radial(rec), _fleet(rec), _fit(rec, parts_built, made))
