"""Command line: ``designtool ankle | meter | design | statics | build | batch | simulate | demo``.

Bad input (a ``ValueError`` from any floor) prints one line ``designtool: error: <field>: ...``
on stderr and exits with status 2; no file is written. Heavy floors are imported lazily so that
``designtool --help`` stays fast.
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from . import __version__


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        sys.stderr.write(f"designtool: error: {message}\n")
        raise SystemExit(2)


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    raise TypeError(type(o))


def dumps(obj):
    return json.dumps(obj, indent=2, default=_json_default, sort_keys=False)


def add_patient_options(p):
    g = p.add_argument_group("patient")
    g.add_argument("--height-mm", type=float, help="stature H in mm (1000..2500); default 1753")
    g.add_argument("--sex", help="male or female (with --percentile)")
    g.add_argument("--percentile", type=float, help="stature percentile in (0, 100), needs --sex")
    g.add_argument("--side", default="right", help="right (default) or left")
    g.add_argument("--axes-variant", default=None,
                   help="published (default), published+sd, published-sd, population-mean, angles")
    g.add_argument("--angles", type=float, nargs=4, metavar=("A", "B", "C", "D"),
                   help="axis angles in deg (TC transverse, TC to leg, ST inclination, ST medial deviation)")
    g.add_argument("--axes", metavar="FILE", help="JSON file of explicit or identified screws")
    g.add_argument("--population", metavar="FILE", help="stature CSV with the columns of anthropometry/stature.csv")


def spec_from_args(a):
    from .ankle import PatientSpec, AxisAngles, load_axes_file

    variant = a.axes_variant or "published"
    angles = axes = source = None
    if a.angles is not None:
        if a.axes_variant not in (None, "angles"):
            raise ValueError("--angles: only with --axes-variant angles (or no variant)")
        variant, angles = "angles", AxisAngles(*a.angles)
    if a.axes is not None:
        if a.axes_variant not in (None, "explicit") or a.angles is not None:
            raise ValueError("--axes: cannot be combined with --axes-variant or --angles")
        variant, axes, source = "explicit", load_axes_file(a.axes), f"file:{a.axes}"
    return PatientSpec(height_mm=a.height_mm, sex=a.sex, percentile=a.percentile, side=a.side,
                       axes_variant=variant, angles=angles, axes=axes, axes_source=source,
                       population=a.population)


def _fmt(v, nd=3):
    return "(" + ", ".join(f"{x:.{nd}f}" for x in np.asarray(v, float)) + ")"


def ankle_text(m):
    s = m.sensor
    p = m.patient
    lines = [
        f"Ankle model  H = {p.height_mm:.1f} mm  side = {p.side}  sex = {p.sex}  axes = {p.axes_variant}"
        + (f"  (percentile {p.percentile:g})" if p.percentile is not None else ""),
        "",
        "axis         omega                         nu [mm]                        point [mm]",
        f"talocrural   {_fmt(m.tc.omega, 5):28s}  {_fmt(m.tc.nu, 3):29s}  {_fmt(m.tc.point, 3)}",
        f"subtalar     {_fmt(m.st.omega, 5):28s}  {_fmt(m.st.nu, 3):29s}  {_fmt(m.st.point, 3)}",
        "",
    ]
    for k in ("r1", "r2", "M1", "M2", "N1", "N2"):
        lines.append(f"{k:3s} = {_fmt(getattr(m, k), 3)} mm")
    lines += [
        "",
        "Turmell-Meter (neutral pose)",
        f"  sensor platform radius r_p = {s.platform_radius_mm:.2f} mm, base radius r_b = {s.base_radius_mm:.2f} mm, "
        f"module radius r_m = {s.module_radius_mm:.1f} mm",
        f"  platform plane z_p = {s.platform_z_mm:.2f} mm",
    ]
    L = s.wire_lengths(s.markers0)
    for i, k in enumerate("ABC"):
        lines.append(f"  {k}0 = {_fmt(s.markers0[i], 3)}  wires l1..l3 = " + ", ".join(f"{x:.1f}" for x in L[i]) + " mm")
    lines.append(f"  PM0 = {_fmt(s.pm0, 3)}")
    return "\n".join(lines)


def cmd_ankle(a):
    from .ankle import build_ankle_model

    m = build_ankle_model(spec_from_args(a))
    print(dumps(m.to_json()) if a.json else ankle_text(m))
    return 0


def cmd_demo(a):
    """The main job on the embedded default patient: ankle model, design summary, parts."""
    from .cad.build import demo

    return demo()


def build_parser():
    p = _Parser(prog="designtool", description="Design patient-specific cable-driven ankle rehabilitation robots.")
    p.add_argument("--version", action="version", version=f"designtool {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)

    q = sub.add_parser("ankle", help="print the ankle model of a patient")
    add_patient_options(q)
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=cmd_ankle)

    q = sub.add_parser("demo", help="run the main job on the embedded default patient")
    q.set_defaults(func=cmd_demo)

    for name, module, adder in (("meter", "sensing", "add_cli"), ("design", "manifest", "add_cli"),
                                ("statics", "statics_cli", "add_cli"), ("build", "cad.build", "add_build_cli"),
                                ("batch", "cad.batch", "add_cli"), ("simulate", "simulation", "add_cli")):
        try:
            import importlib

            mod = importlib.import_module(f"designtool.{module}")
        except ImportError:
            continue
        getattr(mod, adder)(sub, name)
    return p


def main(argv=None):
    parser = build_parser()
    a = parser.parse_args(argv)
    if not getattr(a, "func", None):
        parser.print_help()
        return 0
    try:
        return a.func(a) or 0
    except ValueError as e:
        sys.stderr.write(f"designtool: error: {str(e).splitlines()[0]}\n")
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
