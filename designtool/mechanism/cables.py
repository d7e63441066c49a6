"""The cable catalogue (``cables.csv``: makers' rows in their units, read to mm and N) and the cable choice
of the actuator sizing (:func:`designtool.mechanism.actuation.size_actuators`)."""
from __future__ import annotations

import dataclasses
import functools
import pathlib

from ..core import inputs
from . import drives
from ..patient import anthropometry

_TO_MM = {"mm": 1.0, "in": 25.4}
_TO_N = {"N": 1.0, "lbf": 4.4482216152605, "kgf": 9.80665}
LBF_N = _TO_N["lbf"]


@dataclasses.dataclass(frozen=True)
class Cable:
    """One row of ``cables.csv`` in mm and N; ``axial_stiffness_n`` is EA."""

    name: str
    material: str
    construction: str
    diameter_mm: float
    breaking_strength_n: float
    axial_stiffness_n: float
    source: str

    def to_json(self):
        return dataclasses.asdict(self)


def _cable_from_row(r, path):
    name = r["name"]
    try:
        d_unit, s_unit = r["diameter_unit"], r["strength_unit"]
        if d_unit not in _TO_MM or s_unit not in _TO_N:
            raise ValueError(f"{path.name}: cable {name}: unit {d_unit!r} or {s_unit!r} not one of "
                             f"{', '.join(_TO_MM)} / {', '.join(_TO_N)}")
        num = lambda k: inputs.in_range(k, inputs.parse_number(k, r[k]), 0, 1e6, lo_open=True)  # noqa: E731
        d_mm = num("diameter") * _TO_MM[d_unit]
        brk = num("breaking_strength") * _TO_N[s_unit]
        if r["stretch_g_factor"].strip():
            # Loos & Co.: elastic stretch in % = W G / D^2 (W lbf, D in)  =>  EA = 100 D^2 / G lbf
            ea = 100.0 * (d_mm / 25.4) ** 2 / num("stretch_g_factor") * LBF_N
        else:
            ea = brk / num("elongation_at_break")
    except (KeyError, ValueError) as e:
        raise ValueError(f"{path.name}: cable {name}: {e}") from None
    return Cable(name, r["material"], r["construction"], d_mm, brk, ea, r["source"])


@functools.lru_cache(maxsize=None)
def load_cables(path=None):
    """``cables.csv`` (or a user file with the same columns) as {name: Cable}."""
    p = anthropometry._data_dir() / "cables.csv" if path is None else path
    cols = ("name", "material", "construction", "diameter", "diameter_unit", "breaking_strength", "strength_unit",
            "stretch_g_factor", "elongation_at_break", "source")
    rows = anthropometry.read_rows(p, cols)
    return {r["name"]: _cable_from_row(r, pathlib.Path(p)) for r in rows}


def choose_cable(required_n, cables, name=None, winding_diameter_mm=None):
    """The named cable, or the thinnest (then weakest) one with ``breaking >= required_n`` (None if none). Given a
    drum (``winding_diameter_mm``, the seated cable's centre), only cables that also pass the cable maker's bend
    rule on it (:func:`designtool.mechanism.drives.bends_on`, ``cable_bend.csv``) are taken."""
    if name is not None:
        return cables[name]
    ok = [c for c in cables.values() if c.breaking_strength_n >= required_n
          and (winding_diameter_mm is None or drives.bends_on(c, winding_diameter_mm))]
    return min(ok, key=lambda c: (c.diameter_mm, c.breaking_strength_n)) if ok else None


def bend_rule_drum(required_n, cables):
    """(cable, drum mm): of the cables strong enough (``breaking >= required_n``) with a typed bend rule, the one
    whose smallest passing drum (:func:`designtool.mechanism.drives.bend_drum_mm`) is smallest (then the thinner);
    (None, None) when none. The drum that sets the motor's torque ``T r`` for a cable that bends within the
    maker's figure (docs/actuation.md section 4)."""
    ok = [(drives.bend_drum_mm(c), c.diameter_mm, c.name) for c in cables.values()
          if c.breaking_strength_n >= required_n and drives.bend_drum_mm(c) is not None]
    if not ok:
        return None, None
    drum, _, name = min(ok)
    return cables[name], drum
