"""Fixed hardware sizes (mm), in one place. Change them here only.

Fastener dimensions (sources in docs/parts.md, "Fasteners"):

- ISO 4762 socket head cap screw: head diameter ``dk`` and head height ``k`` (nominal = max).
- ISO 7380-1 button head screw (low head for the faces that carry the foot).
- ISO 4032 hex nut, style 1: width across flats ``s``, across corners ``e`` (min) and height ``m`` (max).
- ISO 273 clearance holes, "medium" series: M3 3.4, M4 4.5, M8 9.0 mm.
- ISO 7089 plain washer, normal series: inner ``d1``, outer ``d2``, thickness ``h``.
- ISO 261 / 262 coarse thread pitch ``P`` (the least protrusion past a nut: one pitch).

The joints that use them (which parts a fastener clamps, where its head and nut sit) are in
:mod:`designtool.cad.joints`.
"""
from __future__ import annotations

import dataclasses
import functools

from ..mechanism import synthesis


@dataclasses.dataclass(frozen=True)
class Fastener:
    """One metric size: ISO 273 medium clearance, ISO 4762 head, ISO 7380 button head, ISO 4032 nut."""

    name: str
    d: float
    clearance_d: float  # ISO 273 medium
    head_d: float  # ISO 4762 dk
    head_h: float  # ISO 4762 k
    button_d: float  # ISO 7380-1 dk
    button_h: float  # ISO 7380-1 k
    nut_s: float  # ISO 4032 s (across flats)
    nut_e: float  # ISO 4032 e min (across corners)
    nut_m: float  # ISO 4032 m max (height)
    washer_d1: float  # ISO 7089 d1 min (inner)
    washer_d2: float  # ISO 7089 d2 max (outer)
    washer_h: float  # ISO 7089 h (nominal)
    pitch: float  # ISO 262 coarse pitch

    @property
    def counterbore_d(self):
        """Counterbore for the socket head: dk + 2 x FIT (printed holes shrink)."""
        return self.head_d + 2 * FIT_MM

    @property
    def nut_trap_s(self):
        """Hex nut trap across flats: s + 2 x FIT (a press fit that still takes the nut)."""
        return self.nut_s + 2 * FIT_MM


FIT_MM = 0.2  # printing allowance per side on pockets (counterbores, nut traps)
FASTENERS = {
    "M3": Fastener("M3", 3.0, 3.4, 5.5, 3.0, 5.7, 1.65, 5.5, 6.01, 2.4, 3.2, 7.0, 0.5, 0.5),
    "M4": Fastener("M4", 4.0, 4.5, 7.0, 4.0, 7.6, 2.2, 7.0, 7.66, 3.2, 4.3, 9.0, 0.8, 0.7),
    "M8": Fastener("M8", 8.0, 9.0, 13.0, 8.0, 14.0, 4.4, 13.0, 14.38, 6.8, 8.4, 16.0, 1.6, 1.25),
}
M3, M4, M8 = FASTENERS["M3"], FASTENERS["M4"], FASTENERS["M8"]

MIN_WALL_MM = 2.0
DEFAULT_BED_MM = (250.0, 210.0, 210.0)  # Original Prusa i3 MK3S (cad/printers.py has the profiles)
PLA_DENSITY_G_CM3 = 1.24
M8_CLEARANCE_D = M8.clearance_d  # spacer / tube bolts, slot joints (Turmell-Bot section 4.3: 8 mm bolts)
M4_CLEARANCE_D = M4.clearance_d  # fittings, module mounts and split joints
CABLE_HOLE_D = 3.0  # 1.5 mm cable through an eyelet
CABLE_D_MM = 1.5
BOWDEN_HOLE_D = 5.2  # 5 mm Bowden housing
BOWDEN_BOSS_D = 12.0
BOWDEN_BOSS_H = 10.0

PLATE_T = 6.0  # rings; the Turmell-Meter's splice bars
SPLICE_BAR_T = 8.0  # splice bars of the load-carrying rings (cad/strength.py: the bar's bending and tension at a cut)
PLATFORM_RING_T = 20.0  # platform rings: out-of-plane bending between the bridge bolts (cad/strength.py)
SOLE_T = 10.0  # sole plates: room for the nut traps under the foot
SLIDER_T = 10.0  # slider: counterbored button heads on its top face
BRIDGE_H = 36.0  # bridge depth (z): the bending section under the foot (see cad/strength.py)
BRIDGE_W = 28.0
RING_HALF_WIDTH = 14.0  # platform ring: radial half width about the anchor circle
BASE_RING_HALF_WIDTH = 16.0  # shank base ring
SENSOR_RING_HALF_WIDTH = 12.0
MODULE_PAD_R_EXTRA = 12.0  # sensor base pad radius = module radius + this
STRAP_SLOT_LEN = 40.0  # 38 mm strap
STRAP_SLOT_W = 5.0
SLIDER_TRAVEL_MM = 20.0  # x slider on the bridge: +/- 20 mm of travel
SLIDER_Y_TRAVEL_MM = 12.0  # sole plate on the slider: +/- 12 mm
SLIDER_SCALE_MM = 2.0  # engraved scale pitch on the bridge and slider (0.8 mm grooves, 1.2 mm between)
SLIDER_BOLT_GAP = 28.0  # two M8 bolts per slot joint, this far apart (no yaw)

FSR_POCKET_D = 20.0  # Interlink FSR 402 (18 mm active area)
FSR_POCKET_DEPTH = 1.0
FSR_TAIL_W = 8.0  # FSR 402 tail (7.6 mm wide) channel to the plate edge
FSR_TAIL_DEPTH = 1.0
HEEL_WALL_H = 25.0
HEEL_WALL_T = 4.0
RULER_TICK_MM = 5.0
RULER_LABEL_EVERY = 2  # a number every 2 ticks (10 mm)
ENGRAVE_DEPTH = 0.6
ENGRAVE_STROKE = 0.8
FOOT_TRAVEL_MM = synthesis.FOOT_TRAVEL_MM  # foot-length adjustment of the fore plate (+/- 20 mm about the patient)
LAP_LEN = FOOT_TRAVEL_MM + 26.0  # heel plate front step (half thickness) the fore plate tongue rides on: the tongue's head
#   recess (travel + the 12 mm between the two M4 lap bolts + 2 x 4.0 mm head radius) with 3 mm of wall behind it and 5 mm before
#   the step (the 24 mm travel's lap of 50 mm had the same walls)
HEEL_TO_AXIS = 0.275  # heel back to the shank axis, share of the foot length (the slider bolts sit there)


# the screws' standards by head, and the lengths each is made in: anthropometry/fastener_lengths.csv (sourced rows,
# docs/parts.md "Fasteners": the standard's table and range per thread)
HEAD_STANDARDS = {"socket": ("ISO 4762:2004", "socket head cap screw"), "button": ("ISO 7380-1:2011", "button head screw"),
                  "set": ("ISO 4026:2003", "hexagon socket set screw with flat point")}


@functools.lru_cache(maxsize=4)
def fastener_lengths(path=None):
    """``{(standard, thread): (lengths_mm, source)}`` of ``fastener_lengths.csv``: the nominal lengths a
    screw of that standard and thread is made in (the standard's l series within its range for the thread)."""
    from ..patient import anthropometry

    p = anthropometry._data_dir() / "fastener_lengths.csv" if path is None else path
    header, records = anthropometry.read_csv(p, "fastener_lengths")
    need = ("standard", "thread", "length_min_mm", "length_max_mm", "lengths_mm", "source")
    missing = [c for c in need if c not in header]
    if missing:
        raise ValueError(f"fastener_lengths: {p}: missing column {', '.join(missing)}")
    out = {}
    for line, values in records:
        if not values:
            continue
        row = dict(zip(header, values))
        where = f"fastener_lengths: line {line}"
        try:
            lengths = tuple(float(v) for v in row["lengths_mm"].split())
            lo, hi = float(row["length_min_mm"]), float(row["length_max_mm"])
        except ValueError:
            raise ValueError(f"{where}: lengths_mm, length_min_mm and length_max_mm must be numbers (mm)") from None
        if not lengths or sorted(set(lengths)) != list(lengths) or lengths[0] != lo or lengths[-1] != hi:
            raise ValueError(f"{where}: lengths_mm must rise strictly from length_min_mm to length_max_mm")
        if not row["source"].strip():
            raise ValueError(f"{where}: source is empty")
        out[(row["standard"].strip(), row["thread"].strip())] = (tuple(int(v) if v == int(v) else v for v in lengths), row["source"])
    return out


def screw_lengths(head, thread):
    """The nominal lengths (mm) of a ``head`` ("socket", "button", "set") screw of ``thread`` in its
    standard's table; ``ValueError`` naming both when the table has no row for them."""
    std = HEAD_STANDARDS[head][0]
    row = fastener_lengths().get((std, thread))
    if row is None:
        raise ValueError(f"fastener_lengths: no {std} {thread} row (anthropometry/fastener_lengths.csv)")
    return row[0]


def screw_item(head, thread, length_mm):
    """The BOM name of a screw: its standard (the edition of the length table) and kind, thread x length."""
    std, kind = HEAD_STANDARDS[head]
    return f"{std.split(':')[0]} {kind} {thread} x {length_mm:g}"
SPACER_OD_MM = 8.0  # M4 round spacer (nylon or aluminium), plain bore 4.3 mm: a catalogue part, any length
SPACER_ID_MM = 4.3
SPACERS = {"M4": (SPACER_ID_MM, SPACER_OD_MM),  # (bore, outside) of the round spacers by screw size
           "M8": (8.4, 14.0)}  # M8 round spacer, 8.4 mm bore (ISO 273 fine clearance), 14 mm OD (steel or aluminium
# tube spacers sold by length, e.g. 14 x 8.4 mm; docs/meter.md): the Turmell-Meter's mounts

SPLICE_GAPS_MM = (8.0, 20.0)  # two bolts per side of a butt joint, at these distances from the cut
SEGMENTS_SMALL = 24  # circle segments for holes
SEGMENTS_LARGE = 128  # circle segments for rings
