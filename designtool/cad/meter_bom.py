"""The Turmell-Meter's bought parts and setup steps (issue 28; docs/meter.md): the draw-wire sensors chosen
for the design's wire travel (:func:`designtool.mechanism.sensing.choose_wire_sensor`), the FSRs, the
acquisition hardware and the wiring, from ``anthropometry/sensors.csv`` (every row sourced)."""
from __future__ import annotations

import numpy as np

from ..mechanism import sensing
from .parts import meter as M

WIRING_SLACK_M = 1.0  # sensor leads: the longest run to the board beside the robot plus this


wire_travel = M.wire_travel  # its home is the module's (the module is made for the sensor chosen from it)


def _row(part, n, note):
    price = "; price: not in the cited source (ask the maker)" if part.price is None else f"; {part.price:g} {part.currency} each"
    return {"item": f"{part.maker} {part.model}", "quantity": n, "unit": "pcs",
            "note": f"{note}{price}; source: {part.source}" + ("" if part.status == "complete" else f"; {part.assumptions}")}


def bom_rows(rec):
    """BOM rows of the meter's sensors and electronics (item, quantity, unit, note with the source)."""
    cat = sensing.load_sensors()
    wire, why, (lo, hi) = M.wire_sensor(rec)
    rows = []
    need = hi + sensing.WIRE_RANGE_MARGIN_MM
    if wire is None:
        rows.append({"item": "draw-wire sensor (potentiometer output)", "quantity": 9, "unit": "pcs",
                     "note": f"range >= {need:.0f} mm (wires {lo:.0f}-{hi:.0f} mm over the ROM); no catalogue row fits: " + "; ".join(why)})
    else:
        rows.append(_row(wire, 9, f"3 per module (Turmell-Meter), range >= {need:.0f} mm (wires {lo:.0f}-{hi:.0f} mm over the ROM)"
                                  + ("; passed over: " + "; ".join(why) if why else "")))
    # the sensors' M2.5 screws are the module's bought parts (parts.meter.sensor_screws_bought: PartSpec.purchased)
    rows.append(_row(cat["fsr-402"], 3, "hindfoot and first / fifth metatarsal heads, in the sole plates' pockets"))
    rows.append({"item": "resistor 10 kOhm 0.25 W", "quantity": 3, "unit": "pcs", "note": "FSR voltage dividers (FSR 402 data sheet, Figure 2)"})
    rows.append(_row(cat["adc-ads1115"], 3, "9 wire potentiometers, single-ended, I2C addresses 0x48 0x49 0x4A"))
    rows.append(_row(cat["mcu-arduino-mega-2560"], 1, "acquisition: the ADS1115s on I2C, the FSRs on A0-A2, one CSV line per sample "
                                                      "over USB serial to the PC (docs/meter.md)"))
    rows.append({"item": "USB cable A to B, 2 m", "quantity": 1, "unit": "pcs", "note": "Arduino Mega to the PC"})
    run = (abs(rec.platform_z_mm) + 2 * rec.radii.sensor_base) / 1000.0 + WIRING_SLACK_M
    rows.append({"item": "shielded cable 3 x 0.14 mm2", "quantity": round(9 * run, 2), "unit": "m",
                 "note": f"9 x {run:.2f} m, each wire sensor's potentiometer (+5 V, wiper, 0 V) to its ADS1115"})
    rows.append({"item": "cable 2 x 0.14 mm2", "quantity": round(3 * run, 2), "unit": "m",
                 "note": f"3 x {run:.2f} m, each FSR to its divider on the board"})
    return rows


def setup_steps(rec):
    """The setup sheet's meter section (markdown lines): mounting, wiring, measuring, therapy with the meter on."""
    lay = M.meter_layout(rec)
    lo, hi = wire_travel(rec)
    ang = ", ".join(f"{n} {a:.1f}" for n, a in zip("ABC", lay.angles_deg))
    return [
        "## Turmell-Meter (docs/meter.md)",
        "",
        f"1. **Mount the meter base** under the base ring: four M8 socket-head bolts with washers from the ring's top, an "
        f"{M.MOUNT_SPACER_MM:g} mm M8 spacer between the ring and each of the base's tabs, washer and nut under the tab. "
        f"Modules at {ang} deg (shank frame, about the shank axis), each hung by its central column on three M4 bolts and "
        f"{M.MODULE_SPACER_MM:g} mm spacers (washer and nut in the column's windows).",
        "2. **Hang the marker arcs** under the platform ring on the posts' bolts that face each gap (the longer bolts of the "
        "BOM): the arc's end between the ring and the post bolt's washer and nut. Nothing of the meter stands on the sole "
        "plates; the foot lies on the plates as in therapy.",
        f"3. **Fit the draw-wire sensors** ({M.SENSOR.model}) three to a module, after the module is hung: each stands in its "
        "pocket on its wire face, the wire's exit boss in the floor's exit hole, four ISO 4762 M2.5 x "
        f"{M.sensor_screw(rec)[0]} screws from under the floor into its spacer nuts (finger tight plus a quarter turn: "
        "the threads are in a plastic housing); lead the sensor's cable out over the pocket's wall. Hook each wire to its "
        f"marker eyelet (A, B, C: the marker of the module above it). The wires run {lo:.0f}-{hi:.0f} mm over the ROM: check "
        "that no wire touches a cable, a post or the foot at the ends of the range.",
        "4. **Wire the electronics**: each sensor's potentiometer to +5 V, 0 V and one ADS1115 input (A1-A3 on 0x48, B1-B3 "
        "on 0x49, C1-C3 on 0x4A); the three FSRs (heel, first and fifth metatarsal heads) through 10 kOhm dividers to A0-A2 "
        "of the Arduino Mega; the Mega to the PC by USB. The board streams the CSV of docs/meter.md.",
        "5. **Calibrate each wire** once: its counts at two known lengths (gauge blocks or a rule on the wire, near the "
        "shortest and the longest wire) give the recording's `offset_mm` and `mm_per_count` line (the sensors' linearity, "
        "+-0.35 % of the range, is larger than a count).",
        "6. **Measure** (about 3 minutes): 5 s still at the neutral pose (the foot strapped, the motors off or slack), then "
        "the talocrural motion alone over the patient's range, slowly (about 10 s a way, three times), back to neutral, "
        "then the subtalar motion alone the same way. The clinician checks: the heel FSR reads contact throughout, the "
        "wires stay taut and clear, the other joint stays still (the identification takes each sweep as one axis).",
        "7. **Identify**: `designtool meter --recording FILE --design manifest.json` reads the recording, gives the axes "
        "(and the FSR contact and load share) and `--save-axes` writes them for `designtool design --axes`.",
        "8. **Therapy with the meter on**: the meter stays mounted; the cables are checked clear of every meter part over "
        "the ROM (`cable_clearance_with_meter`, enforced by the build). Unhook the wires from the markers if the "
        "session does not record.",
        "",
    ]
