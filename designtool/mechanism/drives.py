"""The bought parts of a drive as data (issue 27): the motors' outlines and output interfaces from the
makers' drawings (``motor_geometry.csv``), their current units (``motor_current.csv``) and the drum
bearing (``bearings.csv``); docs/actuation.md says what each figure is for.

A motor family whose drawing figures were not read (``printable`` = no) has no geometry: the printed
actuator refuses it (``MotorGeometry.printable``) rather than guess its horn or screw pattern.
"""
from __future__ import annotations

import dataclasses
import functools
import math
import pathlib

from ..patient import anthropometry

GEOMETRY_COLUMNS = ("family", "motors", "case_w_mm", "case_h_mm", "case_d_mm", "axis_from_end_mm", "horn_holes",
                    "horn_thread", "horn_thread_depth_mm", "horn_pcd_mm", "boss_d_mm", "boss_h_mm", "horn_d_mm",
                    "radial_load_n", "radial_load_at_mm", "axial_load_n", "printable", "assumptions", "source")


@dataclasses.dataclass(frozen=True)
class MotorGeometry:
    """One motor family's drawing figures (mm, N); ``None`` where the drawing was not read.

    The case is a box ``case_w x case_h x case_d``; the output axis runs along ``case_d``, centred in
    ``case_w``, ``axis_from_end_mm`` from one end of ``case_h``. The horn has ``horn_holes`` tapped
    ``horn_thread`` holes (``horn_thread_depth_mm`` deep at most) on ``horn_pcd_mm`` and a centre boss
    ``boss_d_mm`` x ``boss_h_mm``. ``radial_load_n`` is allowed ``radial_load_at_mm`` from the horn."""

    family: str
    motors: tuple
    case_w_mm: float | None
    case_h_mm: float | None
    case_d_mm: float | None
    axis_from_end_mm: float | None
    horn_holes: int | None
    horn_thread: str
    horn_thread_depth_mm: float | None
    horn_pcd_mm: float | None
    boss_d_mm: float | None
    boss_h_mm: float | None
    horn_d_mm: float | None
    radial_load_n: float | None
    radial_load_at_mm: float | None
    axial_load_n: float | None
    printable: bool
    assumptions: str
    source: str

    @property
    def horn_screw_d_mm(self):
        """Nominal diameter of the horn thread (``M2x0.4`` -> 2.0)."""
        return float(self.horn_thread[1:].split("x")[0])

    @property
    def allowed_moment_nmm(self):
        """The maker's radial load times its distance from the horn (N*mm): the moment the output bearing takes."""
        return self.radial_load_n * self.radial_load_at_mm

    def why_not(self):
        return (f"motor family {self.family}: no printed unit ({self.assumptions}; "
                "anthropometry/motor_geometry.csv)")


def _opt(r, k, where):
    return anthropometry.number(r, k, where) if r[k].strip() else None


def _geometry_from_row(r, where):
    printable = r["printable"].strip()
    if printable not in ("yes", "no"):
        raise ValueError(f"{where} line {r.line}: printable {printable!r} is not yes or no")
    vals = {k: _opt(r, k, where) for k in GEOMETRY_COLUMNS[2:16] if k != "horn_thread"}
    g = MotorGeometry(r["family"], tuple(m.strip() for m in r["motors"].split(";") if m.strip()),
                      **{k: (int(v) if k == "horn_holes" and v is not None else v) for k, v in vals.items()},
                      horn_thread=r["horn_thread"].strip(), printable=printable == "yes", assumptions=r["assumptions"],
                      source=r["source"])
    if g.printable and any(v is None for v in vals.values()):
        raise ValueError(f"{where} line {r.line}: family {g.family} printable but a figure is blank")
    return g


@functools.lru_cache(maxsize=None)
def load_motor_geometry(path=None):
    """``motor_geometry.csv`` as {motor name: MotorGeometry} (every motor of a family's ``motors`` list)."""
    p = anthropometry._data_dir() / "motor_geometry.csv" if path is None else pathlib.Path(path)
    out = {}
    for r in anthropometry.read_rows(p, GEOMETRY_COLUMNS, field="motor geometry"):
        g = _geometry_from_row(r, p.name)
        for m in g.motors:
            out[m] = g
    return out


def geometry_of(motor):
    """The drawing figures of a :class:`designtool.mechanism.actuation.Motor` (by its catalogue name);
    an unlisted motor (a user's file) gets a non-printable stand-in naming why."""
    return load_motor_geometry().get(motor.name) or MotorGeometry(
        "unknown", (motor.name,), *([None] * 5), "", *([None] * 8), False,
        f"{motor.name} is not in motor_geometry.csv", "none")


@dataclasses.dataclass(frozen=True)
class MotorCurrent:
    """A servo's current unit: ``unit_ma`` per count of its current limit register (None: no limit to set)."""

    name: str
    unit_ma: float | None
    limit_max_lsb: int | None
    source: str


@functools.lru_cache(maxsize=None)
def load_motor_current(path=None):
    p = anthropometry._data_dir() / "motor_current.csv" if path is None else pathlib.Path(path)
    out = {}
    for r in anthropometry.read_rows(p, ("name", "current_unit_ma", "current_limit_max_lsb", "source"), field="motor current"):
        u, n = _opt(r, "current_unit_ma", p.name), _opt(r, "current_limit_max_lsb", p.name)
        out[r["name"]] = MotorCurrent(r["name"], u, None if n is None else int(n), r["source"])
    return out


@dataclasses.dataclass(frozen=True)
class Bearing:
    """A deep-groove ball bearing: bore, outer diameter, width (mm), basic dynamic and static load ratings (N)."""

    name: str
    bore_mm: float
    outer_d_mm: float
    width_mm: float
    dynamic_load_n: float
    static_load_n: float
    source: str


def _sourced_table(cls, filename, path, cols, field):
    """A sourced CSV as {key: cls(key, numbers..., source)}: ``cols`` the key, the numeric columns, then ``source``."""
    p = anthropometry._data_dir() / filename if path is None else pathlib.Path(path)
    return {r[cols[0]]: cls(r[cols[0]], *(anthropometry.number(r, k, p.name) for k in cols[1:-1]), r["source"])
            for r in anthropometry.read_rows(p, cols, field=field)}


@functools.lru_cache(maxsize=None)
def load_bearings(path=None):
    return _sourced_table(Bearing, "bearings.csv", path, ("name", "bore_mm", "outer_d_mm", "width_mm", "dynamic_load_n",
                                                           "static_load_n", "source"), "bearings")


DRUM_BEARING = "608-2RS"  # two per drum on the M8 axle (docs/actuation.md)


# -- the makers' measured torque-speed curves (motor_curves.csv) -------------------------------------------
@dataclasses.dataclass(frozen=True)
class MotorCurve:
    """A motor's measured torque-speed (N-T) curve: ``points`` (torque N*m, speed rpm) in increasing torque from
    0, the speed never rising; ``sources`` one per point."""

    motor: str
    points: tuple
    sources: tuple


def _curve(motor, rows, where):
    pts = [(anthropometry.number(r, "torque_nm", where), anthropometry.number(r, "speed_rpm", where)) for r in rows]
    t = [p[0] for p in pts]
    n = [p[1] for p in pts]
    if len(pts) < 2 or t[0] != 0.0 or any(b <= a for a, b in zip(t, t[1:])) or any(b > a for a, b in zip(n, n[1:])) \
            or min(n) < 0:
        raise ValueError(f"{where}: motor {motor}: the points must start at torque 0, rise in torque and never rise in "
                         f"speed (speed >= 0), at least two (got {pts})")
    return MotorCurve(motor, tuple(pts), tuple(r["source"] for r in rows))


@functools.lru_cache(maxsize=None)
def load_motor_curves(path=None):
    """``motor_curves.csv`` as {motor name: MotorCurve} (the rows of a motor in file order)."""
    p = anthropometry._data_dir() / "motor_curves.csv" if path is None else pathlib.Path(path)
    rows = anthropometry.read_rows(p, ("motor", "torque_nm", "speed_rpm", "point", "source"), field="motor curves")
    by = {}
    for r in rows:
        by.setdefault(r["motor"], []).append(r)
    return {m: _curve(m, rs, p.name) for m, rs in by.items()}


# -- the cable maker's minimum pulley diameter (cable_bend.csv) ---------------------------------------------
@dataclasses.dataclass(frozen=True)
class CableBend:
    """A cable maker's minimum pulley tread diameter over the cable's, ``D / d``, for a construction."""

    construction: str
    desirable_min_ratio: float
    critical_min_ratio: float
    source: str


@functools.lru_cache(maxsize=None)
def load_cable_bend(path=None):
    """``cable_bend.csv`` as {construction: CableBend}."""
    return _sourced_table(CableBend, "cable_bend.csv", path, ("construction", "desirable_min_ratio", "critical_min_ratio",
                                                               "source"), "cable bend")


def tread_ratio(winding_diameter_mm, cable_d_mm):
    """``D / d`` of a cable on a drum: ``D`` the tread (groove root) diameter, the winding diameter (the seated
    cable's centre, ``2 r_w``) less one cable diameter; ``d`` the cable's."""
    return (winding_diameter_mm - cable_d_mm) / cable_d_mm


def min_winding_diameter_mm(cable, which="critical"):
    """The smallest winding diameter (seated cable centre) the cable maker allows: ``(D/d_min + 1) d``, the
    critical (or ``"desirable"``) minimum of ``cable_bend.csv``; None when no figure is typed for the construction."""
    b = load_cable_bend().get(cable.construction)
    if b is None:
        return None
    ratio = b.critical_min_ratio if which == "critical" else b.desirable_min_ratio
    return (ratio + 1.0) * cable.diameter_mm


BEND_DRUM_STEP_MM = 0.1  # the bend-rule drum is rounded up to this step (a drum diameter a user can type)


def bend_drum_mm(cable, step_mm=BEND_DRUM_STEP_MM):
    """The smallest drum (winding diameter, a multiple of ``step_mm``) whose tread passes the maker's critical
    ``D/d`` for ``cable`` (:func:`min_winding_diameter_mm` rounded up); None without a typed figure."""
    need = min_winding_diameter_mm(cable)
    if need is None:
        return None
    k = math.ceil(need / step_mm - 1e-9)
    return round(k * step_mm, 6)


def bends_on(cable, winding_diameter_mm):
    """True when the cable's construction has a typed figure and the drum's tread passes its critical minimum."""
    b = load_cable_bend().get(cable.construction)
    return b is not None and tread_ratio(winding_diameter_mm, cable.diameter_mm) >= b.critical_min_ratio


# -- a radiused exit (fairlead) where the cable turns over an edge ------------------------------------------
EXIT_TURN_DEG = 30.0  # the platform-end hole: the cable turns out of it by up to about 30 deg over the default ROM (the post's
# mouth is swept through the design's own largest turn: cad.parts.fairlead)


@dataclasses.dataclass(frozen=True)
class Fairlead:
    """A hole's radiused mouth sized by the cable maker's bend rule: the cable bears on a torus of tread radius
    ``tread_r_mm`` (``D/2`` of the rule, ``D = ratio x d``) tangent to the hole's wall, swept through the largest
    turn ``turn_deg``; it flares the hole's radius by ``flare_mm = R (1 - cos a)`` over ``length_mm = R sin a``."""

    cable: str
    ratio: float
    tread_r_mm: float
    turn_deg: float
    length_mm: float
    flare_mm: float


def fairlead(cable, turn_deg=EXIT_TURN_DEG):
    """The radiused exit of the bend rule for ``cable`` turning by ``turn_deg`` (None without a typed figure)."""
    b = load_cable_bend().get(cable.construction)
    if b is None:
        return None
    R = b.critical_min_ratio * cable.diameter_mm / 2.0
    return Fairlead(cable.name, b.critical_min_ratio, R, float(turn_deg), *flare(R, turn_deg))


def flare(tread_r_mm, turn_deg):
    """(length, flare) in mm of a radiused mouth of tread radius R swept through a: ``R sin a`` along the hole,
    ``R (1 - cos a)`` outward from its wall."""
    a = math.radians(turn_deg)
    return tread_r_mm * math.sin(a), tread_r_mm * (1.0 - math.cos(a))


def cable_bend_check(cable, winding_diameter_mm):
    """``cable_bend_radius``: the drum's tread over the cable, ``D / d`` (:func:`tread_ratio`), against the cable
    maker's critical minimum for its construction (``cable_bend.csv``; the desirable minimum in the detail), with
    the smallest drum that passes (:func:`bend_drum_mm`). The drum's exit is straight into the Bowden stop (fleet
    angle <= 2 deg); the platform-end hole has the radiused mouth of :func:`fairlead`, cut in the anchor post and
    swept through the design's largest exit turn (``cad.parts.fairlead``; docs/actuation.md section 4). Reported in the manifest's
    ``actuation.cable_bend``; not a design check while every design on the default drum would fail it (same
    section)."""
    from ..core.checks import Check

    b = load_cable_bend().get(cable.construction)
    d = cable.diameter_mm
    ratio = tread_ratio(winding_diameter_mm, d)
    where = (f"{cable.name} ({cable.construction}, {d:.2f} mm) on the {winding_diameter_mm:g} mm winding diameter: "
             f"tread {winding_diameter_mm - d:.1f} mm, D/d {ratio:.1f}")
    if b is None:
        return Check("cable_bend_radius", False, ratio, float("nan"),
                     f"{where}: no cable maker's minimum pulley diameter for {cable.construction} in cable_bend.csv; "
                     "exits: straight into the Bowden stop; the anchor post's mouth is radiused for the 7x7 3/64 in "
                     "cable's figure (cad.parts.fairlead.REF_CABLE), not this cable's")
    f = fairlead(cable)
    exits = (f"; exits: straight into the Bowden stop (fleet angle <= 2 deg); the platform-end hole has a "
             f"radiused mouth of tread radius {f.tread_r_mm:.1f} mm (over a {f.turn_deg:g} deg turn: flare "
             f"{f.flare_mm:.1f} mm over {f.length_mm:.1f} mm), cut in the anchor post and swept through the design's "
             f"largest exit turn over the ROM")
    ok = ratio >= b.critical_min_ratio
    return Check("cable_bend_radius", bool(ok), ratio, b.critical_min_ratio,
                 f"{where} against the maker's critical minimum {b.critical_min_ratio:g}:1 (desirable "
                 f"{b.desirable_min_ratio:g}:1; Loos & Co.)" + ("" if ok else
                 f": FAILS, the drum is too small for this cable (critical minimum needs a winding diameter of "
                 f"{min_winding_diameter_mm(cable):.1f} mm, the drum {bend_drum_mm(cable):g} mm; desirable "
                 f"{min_winding_diameter_mm(cable, 'desirable'):.1f} mm)") + exits)
