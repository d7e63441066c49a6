"""The bought draw-wire sensor's drawing (issue 28; docs/meter.md, "The draw-wire sensor"), in one place: the
figures the Turmell-Meter's printed module is made from (its pockets, screw holes and wire exits), and the
M2.5 screws that hold the sensors (ISO 4762; kept here rather than in ``hardware.FASTENERS``, which other work
edits at the same time: the lead may move them at merge).

Source: ASM POSIWIRE WS31C Analog Output, outline drawing and "Mounting with spacer nuts" (CAT-WS-E-09 /
CAT-WS-US-09, "Dimensions in mm [inch]; dimensions informative only"; dtsheet.com/doc/1393546, scribd 382772136).
How each figure was read, and which are assumptions, is in docs/meter.md.
"""
from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class WireSensorDrawing:
    """A draw-wire sensor's housing as a box standing on its wire face (mm). Sensor frame: u along the width
    (0 at the side nearer the wire exit), v along the depth (0 at the back face), the wire leaving the bottom
    face (the 56 x 31 face) downward; the spacer nuts' threads in that face."""

    model: str
    width_mm: float  # u
    height_mm: float  # from the wire face up
    depth_mm: float  # v
    exit_u_mm: dict  # {range_mm: u of the wire exit axis} (drawing's "Dimension X" by range)
    exit_v_mm: float
    nozzle_mm: float  # the wire exit's boss below the wire face
    holes_uv_mm: tuple  # ((u, v), ...) the spacer nuts' threads
    thread: str
    thread_depth_mm: float


WS31C = WireSensorDrawing(
    model="ASM POSIWIRE WS31C",
    width_mm=56.0,  # outline drawing: 56 [2.205], the overall width
    height_mm=59.5,  # 59,5 [2.343], the overall height (the wire face to the top)
    depth_mm=31.0,  # 31 [1.220], the housing's depth (side view)
    exit_u_mm={250: 6.7, 500: 6.7, 750: 3.2},  # table "Range / Dimension X": 250, 500 -> 6.7; 750 -> 3.2
    exit_v_mm=16.0,  # 16 [0.630], the wire from the back face (side view; about mid-depth)
    nozzle_mm=4.0,  # 4 [0.157] (assumption: the exit boss under the wire face)
    holes_uv_mm=((4.5, 3.8), (51.5, 3.8), (4.5, 27.2), (51.5, 27.2)),  # 4x M2,5 - 5 deep: 47 [1.850] apart, 4,5 [0.177]
    # from the sides (4.5 + 47 + 4.5 = 56), 23,4 [0.921] apart across the depth, centred ((31 - 23.4) / 2 = 3.8)
    thread="M2.5",
    thread_depth_mm=5.0,  # "M2,5 - 5 tief / deep"
)


@dataclasses.dataclass(frozen=True)
class SmallScrew:
    """ISO 4762 socket head cap screw figures of a size the fasteners table does not carry."""

    name: str
    d: float
    clearance_d: float  # ISO 273 medium
    head_d: float  # ISO 4762 dk max
    head_h: float  # ISO 4762 k max
    pitch: float  # ISO 261 coarse
    lengths_mm: tuple  # ISO 4762 preferred lengths of this size


M2_5 = SmallScrew("M2.5", 2.5, 2.9, 4.5, 2.5, 0.45, (4, 5, 6, 8, 10, 12, 16, 20, 25))  # ISO 4762 table 1 (M2.5: dk 4.5,
# k 2.5, l 4..25), ISO 273 medium series 2.9, ISO 261 pitch 0.45


def engaged_screw(grip_mm, thread_depth_mm, screw=M2_5):
    """(length, engagement) of the shortest stock screw through ``grip_mm`` of material whose thread engagement
    into a blind thread is at least 1.5 d and within ``thread_depth_mm``; (None, None) when no length does."""
    for L in screw.lengths_mm:
        e = L - grip_mm
        if 1.5 * screw.d <= e <= thread_depth_mm:
            return L, e
    return None, None
