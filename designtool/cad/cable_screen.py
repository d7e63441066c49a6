"""The cheap screen of the cables against the Turmell-Meter for the optimiser (``batch.parts_screen``): the
part of ``cable_clearance_with_meter`` (:mod:`designtool.cad.meter_checks`) that needs no mesh -- the meter's
base (``parts.meter.SensorBaseShape``) and its three sensor modules (``parts.meter_module.ModulePlan``, the
outline the part is made from, placed as the layout places them)."""
from __future__ import annotations

import numpy as np

from . import assembly
from . import hardware as hw
from ..core import chain
from ..mechanism import synthesis
from .parts import meter
from .parts import meter_module as MM


def cable_screen(rec, n=None, clearance_mm=None):
    """The cables (1..4) whose path over the n x n ROM grid (either configuration) comes within the cable
    radius + ``clearance_mm`` of the Turmell-Meter: of its base's plan (``parts.meter.SensorBaseShape``:
    band, module pads, mount tabs) in the layers it and its splice bars fill (one plate over and one under
    ``SENSOR_BASE_Z``), or of a sensor module's plan in its layers (floor, pockets' walls and column:
    :func:`module_screen`). No meshing; slightly conservative (the base's splice-bar layer, the column's
    circumscribed polygon, a tilted cable's elliptic section)."""
    return tuple(sorted(set(base_screen(rec, n, clearance_mm)) | set(module_screen(rec, n, clearance_mm))))


def _radius(rec, clearance_mm):
    clearance_mm = assembly.CABLE_CLEARANCE_MM if clearance_mm is None else clearance_mm
    act = rec.actuation
    return (hw.CABLE_D_MM if act is None or act.cable_diameter_mm is None else act.cable_diameter_mm) / 2 + clearance_mm


def module_screen(rec, n=None, clearance_mm=None):
    """The cables (1..4) that come within the cable radius + ``clearance_mm`` of a sensor module (the exact
    plan distance of each cable segment in a module's layer from its polygons)."""
    lay = meter.meter_layout(rec)
    if n is None and clearance_mm is None:  # the layout's own cables: its exact clearance (the least over both wire
        if lay.clearance_mm is not None and lay.clearance_mm >= 0.0:  # exits' plans, the chosen one among them) says
            return ()
        layers = meter.module_cable_layers(rec)
    else:
        layers = meter.module_cable_layers(rec, assembly.CABLE_GRID_N if n is None else n, _radius(rec, clearance_mm))
    plan = meter.module_plan(rec)
    hit = set()
    for k, (a, t) in enumerate(zip(lay.angles_deg, lay.turns_deg)):
        c = MM.clearances(plan, layers, lay.centre_radius_mm(k), [a], [t])[0, 0, :4]  # the cables (the sole zone after them is the layout's)
        hit |= {int(i) + 1 for i in np.flatnonzero(c < 0.0)}
    return tuple(sorted(hit))


def base_screen(rec, n=None, clearance_mm=None):
    """The cables (1..4) that come within the cable radius + ``clearance_mm`` of the meter base's plan."""
    n = assembly.CABLE_GRID_N if n is None else n
    rad = _radius(rec, clearance_mm)
    shape = meter.sensor_base_shape(rec)
    z_lo, z_hi = meter.SENSOR_BASE_Z - hw.PLATE_T - rad, meter.SENSOR_BASE_Z + hw.PLATE_T + rad
    t1, t2 = synthesis.rom_grid(rec.rom_deg, n)
    Ts = chain.transforms(rec.tc.twist, rec.st.twist, t1, t2).reshape(-1, 4, 4)
    hit = set()
    for config in assembly.CONFIGS:
        base, plat = assembly.cable_ends(rec, config)
        for i in range(4):
            tip = np.einsum("kij,j->ki", Ts[:, :3, :3], plat[i]) + Ts[:, :3, 3]  # (poses, 3) the platform end
            dz = tip[:, 2] - base[i][2]
            ok = np.abs(dz) > 1e-9
            if not ok.all():
                hit.add(i + 1)  # a level cable: not a case of this robot, blamed rather than guessed
                continue
            zs = np.linspace(z_lo, z_hi, 9)
            u = (zs[None, :] - base[i][2]) / dz[:, None]  # (poses, levels) along the cable
            inside = (u >= 0.0) & (u <= 1.0)
            if not inside.any():
                continue
            xy = base[i][:2] + u[..., None] * (tip[:, None, :2] - base[i][:2])
            if (shape.distance(xy[inside]) < rad).any():
                hit.add(i + 1)
    return tuple(sorted(hit))
