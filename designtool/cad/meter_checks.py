"""The Turmell-Meter's assembly checks (issue 28; docs/meter.md), enforced with the others
(:func:`designtool.cad.assembly.assembly_report`):

- ``meter_fastened``: every instance of a meter part (sensor base, modules, marker brackets) is
  clamped by at least one screw of the configuration (a joint naming the part whose grip runs
  through the instance's box): no loose part;
- ``cable_clearance_with_meter``: the cable paths (:func:`designtool.cad.assembly.cable_paths`) with
  the meter mounted, in therapy: no contact with any meter part or screw either;
- ``meter_off_sole``: no meter solid stands on or over the sole plates' footprint at or above their
  underside (nothing under the foot).
"""
from __future__ import annotations

import numpy as np

from ..core.checks import Check

METER_PARTS = ("sensor_base", "sensor_platform", "sensor_module", "reconfigurable_sensor_platform")  # part name prefixes


def is_meter(part):
    return part.startswith(METER_PARTS)
METER_NAMES = METER_PARTS + ("Turmell-Meter base to", "sensor modules to")  # its parts and its screws' groups (prefixes)
HULL_EPS_MM = 1e-9  # a point this close to the hull's edge counts as on it (inside)
HEEL_ZONE_MM = 60.0  # the zone over the sole plates' top (the heel cup and the foot) a meter part must not enter


BOX_PAD_MM = 0.05  # a screw's grip point holds a part when it lies in the part's box grown by this


def fastened(joints, parts, config):
    """Check ``meter_fastened`` of one configuration (``parts``: :class:`~designtool.cad.assembly.Item`)."""
    loose, n = [], 0
    mine = [j for j in joints if j.config in ("both", config)]
    grips = {}  # id(joint) -> its 9 points over the grip (Joint.point of each s, all at once)
    for it in parts:
        if config not in it.configs or not is_meter(it.part):
            continue
        n += 1
        hold = 0
        lo, hi = np.asarray(it.bbox[0]) - BOX_PAD_MM, np.asarray(it.bbox[1]) + BOX_PAD_MM
        for j in mine:
            if it.part not in j.clamped:
                continue
            if id(j) not in grips:
                s = np.linspace(0.05, j.grip_mm - 0.05, 9)
                grips[id(j)] = np.asarray(j.face, float) + s[:, None] * np.asarray(j.axis, float)
            if np.all((grips[id(j)] >= lo) & (grips[id(j)] <= hi), axis=1).any():
                hold += 1
        if hold == 0:
            loose.append(it.name)
    detail = (f"every meter part held by a screw ({n} checked)" if not loose else
              f"{len(loose)} of {n} meter parts held by no screw: " + ", ".join(loose[:4]))
    return Check("meter_fastened", not loose, float(len(loose)), 0, detail)


def off_sole(parts, config):
    """Check ``meter_off_sole``: the meter's part meshes against the sole plates' footprint (their xy
    convex hulls) from the plates' underside to ``HEEL_ZONE_MM`` over their top (the sole, the heel cup, the foot)."""
    from scipy.spatial import ConvexHull

    soles = [it for it in parts if config in it.configs and it.part.startswith("sole_plate")]
    if not soles:
        return Check("meter_off_sole", True, 0.0, 0, "no sole plates")
    z0 = min(it.bbox[0][2] for it in soles)
    z1 = max(it.bbox[1][2] for it in soles) + HEEL_ZONE_MM
    xy = np.unique(np.vstack([np.asarray(it.mesh.vertices)[:, :2] for it in soles]), axis=0)
    eq = ConvexHull(xy).equations  # the hull's edges: outward unit normal n and offset d, n . p + d <= 0 inside
    bad, n = [], 0
    for it in parts:
        if config not in it.configs or not is_meter(it.part):
            continue
        n += 1
        v = np.asarray(it.mesh.vertices)
        v = v[(v[:, 2] >= z0 - 1e-6) & (v[:, 2] <= z1)]
        if len(v) and (np.max(v[:, :2] @ eq[:, :2].T + eq[:, 2], axis=1) <= HULL_EPS_MM).any():
            bad.append(it.name)
    detail = (f"no meter part on or over the sole plates ({n} checked)" if not bad else
              f"{len(bad)} meter parts under the foot: " + ", ".join(bad[:4]))
    return Check("meter_off_sole", not bad, float(len(bad)), 0, detail)


def meter_checks(rec, solids, paths, config):
    """The enforced meter checks of one configuration: (meter_fastened, meter_off_sole, cable_clearance_with_meter)."""
    joints, parts, _ = solids
    return (fastened(joints, parts, config), off_sole(parts, config), paths.check(meter=True))

