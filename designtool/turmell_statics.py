"""Turmell-Bot as a cable + TC/ST hinge mechanism for :mod:`designtool.statics`.

The free twists at a pose are ``xi1`` and ``Ad_{exp(xi1 t1)} xi2``; the structure matrix is the
2 x 4 matrix of reciprocal products of the cable wrenches with them (Turmell-Bot eq. 31), i.e. the
moments (N*mm per N) each cable exerts about TC and ST. Force closure for m = 2 is exact
(:func:`statics.force_closure_planar`). Motion modes: TC over its range with ST = 0 and ST with
TC = 0, each in 5.0 s.

Documented defaults: foot mass 1.00 kg (as the CABLEankle paper), centre of mass at the platform
centre PM0 raised by half the ankle height (on the foot, between the sole and the ankle), posture
"lying" (the Turmell-Bot is designed for the lying position: gravity along -x of the shank frame,
toes up); "sitting" puts gravity along -z.
"""
from __future__ import annotations

import numpy as np

from . import cableankle, chain, screws, statics, synthesis, validate

POSTURES = {"lying": (-1.0, 0.0, 0.0), "sitting": (0.0, 0.0, -1.0)}
TURMELL_MODES = ("tc", "st")


def default_com(doc):
    """Foot + platform centre of mass (mm): the platform centre PM0 (on the shank axis, in the
    platform plane) raised by half the ankle height."""
    return np.array([0.0, 0.0, doc["platform_z_mm"] + 0.5 * doc["proportions"]["ankle_height_mm"]])


def structure(layout, t1, t2):
    """(n, 2, 4) structure matrix and (n, 4, 6) wrenches, (n, 2, 6) twists at the poses."""
    W = layout.cable_wrenches(t1, t2)
    X = layout.spatial_twists(t1, t2)
    return statics.structure_matrix(W, X), W, X


def simulate_mode(doc, mode, samples=101, mass_kg=cableankle.DEFAULT_MASS_KG, com_mm=None, posture="lying",
                  pulley_mm=cableankle.DEFAULT_PULLEY_MM, t_min=statics.DEFAULT_T_MIN_N, t_max=statics.DEFAULT_T_MAX_N,
                  objective="min-norm", duration_s=cableankle.MODE_DURATION_S):
    validate.one_of("mode", mode, TURMELL_MODES)
    validate.one_of("posture", posture, tuple(POSTURES))
    samples = int(validate.in_range("samples", samples, 2, 100000))
    layout = synthesis.layout_from_manifest(doc)
    joint = "talocrural" if mode == "tc" else "subtalar"
    lo, hi = doc["rom_deg"][joint]
    ang = np.radians(np.linspace(lo, hi, samples))
    zero = np.zeros(samples)
    t1, t2 = (ang, zero) if mode == "tc" else (zero, ang)
    rate = np.zeros(2)
    rate[0 if mode == "tc" else 1] = np.radians(hi - lo) / duration_s
    L = layout.cable_lengths(t1, t2)
    Ldot = layout.length_jacobian(t1, t2) @ rate
    A, W, X = structure(layout, t1, t2)
    com0 = default_com(doc) if com_mm is None else validate.vector3("com_mm", com_mm)
    com = chain.points_fast(layout.tc.twist, layout.st.twist, com0[None], t1, t2)[:, 0]
    wext = statics.gravity_wrench(mass_kg, com, POSTURES[posture])
    pose = np.degrees(np.stack([t1, t2], -1))
    return cableankle.finish_sweep(mode, np.linspace(0, duration_s, samples), pose, L, Ldot, A, W, wext, X, t_min, t_max,
                              objective, pulley_mm)


def workspace(doc, n=21, t_min=statics.DEFAULT_T_MIN_N, t_max=statics.DEFAULT_T_MAX_N, mass_kg=cableankle.DEFAULT_MASS_KG,
              posture="lying"):
    """Force closure, tension extremes under the foot's weight, and capacity margin (N*mm) over an
    n x n grid of the design's ROM."""
    layout = synthesis.layout_from_manifest(doc)
    rom = {k: tuple(v) for k, v in doc["rom_deg"].items()}
    t1, t2 = synthesis.rom_grid(rom, n)
    A, _, X = structure(layout, t1, t2)
    com = chain.points_fast(layout.tc.twist, layout.st.twist, default_com(doc)[None], t1, t2)[:, 0]
    w = statics.gravity_wrench(mass_kg, com, POSTURES[posture])
    r = statics.solve_tensions(A, screws.reciprocal_product(X, w[:, None, :]), t_min, t_max, "min-norm")
    T = np.where(r.feasible[:, None], r.tensions, np.nan)
    return {"talocrural_deg": np.degrees(t1).reshape(n, n), "subtalar_deg": np.degrees(t2).reshape(n, n),
            "force_closure": statics.force_closure_planar(A).reshape(n, n),
            "feasible": r.feasible.reshape(n, n),
            "max_tension_n": np.nanmax(T, -1).reshape(n, n), "min_tension_n": np.nanmin(T, -1).reshape(n, n),
            "capacity_margin_nmm": statics.capacity_margin(A, t_min, t_max).reshape(n, n)}


