"""Options shared by several subcommands, the argparse value types, and the conversion of options
into API objects.

Every value is checked as it is parsed (issue 14): integers are bounded before conversion (a
400-digit ``--samples`` is a range error, not an ``OverflowError``), numbers must be finite, names
non-empty; ranges of physical quantities are checked by the API, whose errors name the field. Options
that do not apply together are an error, never ignored (:func:`exclusive_with_design`).
"""
from __future__ import annotations

import argparse
import dataclasses
import math

from ..cad import hardware as hw
from ..core import inputs
from ..design import DEFAULT_MAX_STROKE_MM, DesignOptions
from ..mechanism import actuation, collision, loads, statics, sweeps, synthesis
from ..patient.ankle import HEIGHT_RANGE_MM, AxisAngles, PatientSpec

DEFAULT_OUT_DIR = "cad_out"  # build folders go to ./cad_out/<design_id>/ unless --out says otherwise

_MAX_DIGITS = 18
# the foot's centre of mass lies within the foot: within half a metre of the ankle on each axis (as an ankle
# axis, io.axes.MAX_AXIS_OFFSET_MM); 1e12 mm was accepted (issue 24)
MAX_COM_MM = 500.0


def bounded_int(lo, hi):
    """An integer ``lo <= n <= hi`` written in decimal; no float, no 400-digit number converted first."""

    def parse(s):
        t = s.strip(inputs.JSON_SPACE)
        body = t[1:] if t[:1] == "-" else t
        if not inputs.INTEGER_RE.fullmatch(t):  # the JSON grammar (issue 24): ASCII digits, no "+", "_", "07"
            raise argparse.ArgumentTypeError(f"{s!r} is not an integer (allowed {lo}..{hi}; ASCII digits)")
        if len(body.lstrip("0")) > _MAX_DIGITS:
            raise argparse.ArgumentTypeError(f"{t[:12]}... ({len(body)} digits) is outside the allowed range {lo}..{hi}")
        n = int(t)
        if not lo <= n <= hi:
            raise argparse.ArgumentTypeError(f"{n} is outside the allowed range {lo}..{hi}")
        return n

    parse.__name__ = "integer"
    return parse


def finite_float(lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False, unit="", hint=None):
    """A finite float in the range (``nan``, ``inf``, ``1e400`` refused); the message is
    :func:`designtool.core.inputs.number`'s (the app's). ``hint`` = (lo, hi, unit): a range the API checks
    later, named in the message for a non-number (the value itself is checked by the API)."""

    def parse(s):
        if inputs.number_text(s) is None:  # the JSON number grammar (issue 24): no "1_753", fullwidth digits, "nan"
            if hint is not None:
                try:
                    inputs.number(None, s, hint[0], hint[1], unit=hint[2])
                except ValueError as e:
                    raise argparse.ArgumentTypeError(str(e)) from None
        try:
            return inputs.number(None, s, lo, hi, lo_open=lo_open, hi_open=hi_open, unit=unit)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None

    parse.__name__ = "number"
    return parse


def non_empty(s):
    if not s.strip():
        raise argparse.ArgumentTypeError("must not be empty")
    if "\x00" in s:
        raise argparse.ArgumentTypeError("contains a NUL byte")
    return s


def choice(*allowed):
    def parse(s):
        if s not in allowed:
            raise argparse.ArgumentTypeError(f"{s!r} is not one of {', '.join(allowed)}")
        return s

    parse.__name__ = "choice"
    return parse


FINITE = finite_float()
SEXES = ("male", "female")
SIDES = ("right", "left")
VARIANTS = ("published", "published+sd", "published-sd", "population-mean", "angles", "explicit")


def add_patient(p):
    g = p.add_argument_group("patient")
    g.add_argument("--height-mm", type=finite_float(hint=(*HEIGHT_RANGE_MM, "mm")), help="stature H in mm (1000..2500); default 1753")
    g.add_argument("--sex", type=choice(*SEXES),
                   help="male or female; alone: that sex's mean stature; with --percentile: that percentile")
    g.add_argument("--percentile", type=finite_float(0, 100, True, True), help="stature percentile in (0, 100), needs --sex")
    g.add_argument("--side", type=choice(*SIDES), default=None, help="right (default) or left")
    g.add_argument("--axes-variant", type=choice(*VARIANTS), default=None,
                   help="published (default), published+sd, published-sd, population-mean, angles")
    g.add_argument("--angles", type=finite_float(-180, 180, unit="deg"), nargs=4, metavar=("A", "B", "C", "D"),
                   help="axis angles in deg (TC transverse, TC to leg, ST inclination, ST medial deviation)")
    g.add_argument("--axes", type=non_empty, metavar="FILE", help="JSON file of explicit or identified screws")
    g.add_argument("--population", type=non_empty, metavar="FILE",
                   help="stature CSV with the columns of anthropometry/stature.csv (with --sex)")
    g.add_argument("--foot-length-mm", type=FINITE, help="measured foot length (100..400); default 0.152 H")
    g.add_argument("--foot-width-mm", type=FINITE, help="measured foot width (40..200); default 0.055 H")
    g.add_argument("--st-offset-mm", type=FINITE, help="Isman & Inman's Q, TC to ST reference point (-50..50); default 5")


def add_size(p):
    """A printed size on ``design`` (docs/population.md): fixed radii, ring step, slider, ROM grid."""
    g = p.add_argument_group("printed size")
    g.add_argument("--robot-platform-radius-mm", type=FINITE, help="fixed robot platform radius (default: from the patient)")
    g.add_argument("--robot-base-radius-mm", type=FINITE, help="fixed robot base radius (default: from the patient)")
    g.add_argument("--anchor-step-deg", type=FINITE, help="snap anchor angles about the pivot to this ring hole step")
    g.add_argument("--slider-range-mm", type=FINITE, nargs=2, metavar=("LO", "HI"),
                   help="platform slider range for the foot length (adds the foot_length_in_slider check)")
    g.add_argument("--grid-n", type=bounded_int(2, 101), default=None,
                   help=f"ROM grid n x n (2..101; default {synthesis.GRID_N})")


def add_population(p):
    """Options of ``sizes`` and ``accommodation`` (ranges checked by the API, which names the field)."""
    from ..patient.population import MAX_SAMPLES
    from ..mechanism.synthesis import RING_HOLE_STEP_DEG
    from ..population.sizing import DEFAULT_SLIDER_TRAVEL_MM, POPULATION_GRID_N

    g = p.add_argument_group("population")
    g.add_argument("--population", type=non_empty, default="us-adults", metavar="NAME|FILE",
                   help="bundled population (us-adults, us-men, us-women, turmell-published) or a CSV with the "
                        "columns of anthropometry/populations.csv (FILE:NAME picks one of several)")
    g.add_argument("--samples", type=bounded_int(1, MAX_SAMPLES), default=10_000,
                   help=f"virtual patients (1..{MAX_SAMPLES}; default %(default)s)")
    g.add_argument("--seed", type=bounded_int(0, 2 ** 63 - 1), default=0, help="random seed (default %(default)s)")
    g.add_argument("--spread-scale", type=FINITE, default=1.0, help="multiply every SD (0..10; default 1)")
    g.add_argument("--female-share", type=FINITE, default=None, help="override the population's share of women (0..1)")
    g.add_argument("--grid-n", type=bounded_int(2, 101), default=POPULATION_GRID_N,
                   help="ROM grid n x n of the checks (2..101; default %(default)s; design default 21)")
    g.add_argument("--anchor-step-deg", type=FINITE, default=RING_HOLE_STEP_DEG, help="ring hole step, deg")
    g.add_argument("--slider-travel-mm", type=FINITE, default=DEFAULT_SLIDER_TRAVEL_MM,
                   help="platform slider travel of a size, mm (default %(default)s: the printed sole plates' own; another "
                        "figure is a what-if of the model, refused with --out or --reconfigure)")


def add_design(p):
    g = p.add_argument_group("design")
    g.add_argument("--rom-tc", type=FINITE, nargs=2, metavar=("LO", "HI"), help="talocrural range, deg (default -20 20)")
    g.add_argument("--rom-st", type=FINITE, nargs=2, metavar=("LO", "HI"), help="subtalar range, deg (default -15 15)")
    g.add_argument("--pose", type=FINITE, nargs=2, action="append", default=None, metavar=("TC", "ST"),
                   help="extra pose in deg (repeatable)")
    g.add_argument("--clearance-mm", type=FINITE, default=None,
                   help=f"clearance limit, mm (default {collision.DEFAULT_CLEARANCE_MM:g})")
    g.add_argument("--max-stroke-mm", type=FINITE, default=None, help=f"stroke budget, mm (default {DEFAULT_MAX_STROKE_MM:g})")


def add_load(p):
    """The load case: therapy envelope, body mass, posture / gravity, centre of mass."""
    g = p.add_argument_group("load case (docs/loads.md)")
    g.add_argument("--therapy-torque-nm", type=FINITE, nargs=2, metavar=("A", "B"),
                   help=f"therapy envelope |tau_TC| <= A, |tau_ST| <= B in N*m (default {loads.default('therapy_torque_tc'):g} "
                        f"{loads.default('therapy_torque_st'):g}, anthropometry/therapy.csv)")
    g.add_argument("--body-mass-kg", type=FINITE, help="patient body mass (default: mean BMI x stature^2)")
    g.add_argument("--posture", type=choice("lying", "sitting"), default=None,
                   help="lying (default, gravity -x of the shank frame) or sitting (-z)")
    g.add_argument("--gravity-dir", type=FINITE, nargs=3, metavar=("X", "Y", "Z"), help="gravity direction (overrides --posture)")
    g.add_argument("--com-mm", type=finite_float(-MAX_COM_MM, MAX_COM_MM, unit="mm"), nargs=3, metavar=("X", "Y", "Z"),
                   help="foot centre of mass at the neutral pose, shank frame, mm (default from de Leva 1996)")


def add_population_load(p):
    """The population-wide part of the load case: the therapy envelope and the tension bound (the body
    mass, centre of mass and gravity are each patient's own, from the population's statistics)."""
    g = p.add_argument_group("load case (docs/loads.md)")
    g.add_argument("--therapy-torque-nm", type=FINITE, nargs=2, metavar=("A", "B"),
                   help=f"therapy envelope |tau_TC| <= A, |tau_ST| <= B in N*m (default {loads.default('therapy_torque_tc'):g} "
                        f"{loads.default('therapy_torque_st'):g}, anthropometry/therapy.csv)")
    g.add_argument("--t-max-n", type=FINITE, default=None,
                   help=f"highest cable tension, N (default {statics.DEFAULT_T_MAX_N:g})")


def add_actuation(p, bounds=True, pulley=True):
    """The actuator side: tension bounds, pulley, exercise speed, sheath friction, cable, pretension."""
    g = p.add_argument_group("actuation (docs/loads.md)")
    if bounds:
        g.add_argument("--t-min-n", type=FINITE, default=None,
                       help=f"lowest cable tension, N (default {statics.DEFAULT_T_MIN_N:g})")
        g.add_argument("--t-max-n", type=FINITE, default=None,
                       help=f"highest cable tension, N (default {statics.DEFAULT_T_MAX_N:g})")
    if pulley:
        g.add_argument("--pulley-mm", type=FINITE, default=None,
                       help=f"pulley (drum) diameter, mm (default {sweeps.DEFAULT_PULLEY_MM:g})")
    g.add_argument("--joint-speed-deg-s", type=FINITE, help="exercise joint speed, deg/s (default 14)")
    g.add_argument("--cable", type=non_empty, help="cable of anthropometry/cables.csv to check (default: the thinnest that passes)")
    g.add_argument("--pretension-n", type=FINITE, help="pretension for the stiffness report, N (default 10)")
    g.add_argument("--sheath-friction", type=FINITE, help="Bowden sheath friction coefficient (default 0.04)")
    g.add_argument("--sheath-wrap-deg", type=FINITE, help="total sheath wrap angle, deg (default 90)")
    g.add_argument("--safety-factor", type=FINITE, help="cable breaking strength / peak tension (default 5)")
    g.add_argument("--motor", type=non_empty, metavar="NAME|FILE",
                   help="motor of anthropometry/motors.csv, or a motors CSV file to choose from (default: the lightest "
                        "of the catalogue that passes motor_capacity; docs/actuation.md)")


def load_case(a) -> loads.LoadCase:
    t = getattr(a, "therapy_torque_nm", None)
    g = getattr(a, "gravity_dir", None)
    c = getattr(a, "com_mm", None)
    return loads.LoadCase(None if t is None else tuple(t), getattr(a, "body_mass_kg", None),
                          getattr(a, "posture", None) or loads.DEFAULT_POSTURE, None if g is None else tuple(g),
                          None if c is None else tuple(c))


def _given(a, name, default):
    v = getattr(a, name, None)
    return default if v is None else v


def actuation_options(a) -> actuation.ActuationOptions:
    return actuation.ActuationOptions(
        _given(a, "t_min_n", statics.DEFAULT_T_MIN_N), _given(a, "t_max_n", statics.DEFAULT_T_MAX_N),
        _given(a, "pulley_mm", sweeps.DEFAULT_PULLEY_MM), getattr(a, "joint_speed_deg_s", None),
        getattr(a, "sheath_friction", None), getattr(a, "sheath_wrap_deg", None), getattr(a, "safety_factor", None),
        getattr(a, "pretension_n", None), getattr(a, "cable", None), getattr(a, "motor", None))


def add_bed(p):
    p.add_argument("--bed", type=FINITE, nargs=3, metavar=("X", "Y", "Z"), default=None,
                   help=f"printer bed in mm (default {' '.join(f'{v:g}' for v in hw.DEFAULT_BED_MM)})")


def bed_of(a):
    """``--bed`` X Y Z, or the default bed."""
    return tuple(hw.DEFAULT_BED_MM) if a.bed is None else tuple(a.bed)


def add_out_dir(p):
    p.add_argument("--out", type=non_empty, metavar="DIR", default=DEFAULT_OUT_DIR, help="output folder (default ./cad_out)")


def add_checked_design(p):
    """``--design FILE`` with ``--allow-edited`` and ``--force`` (build, simulate)."""
    p.add_argument("--design", type=non_empty, metavar="FILE", help="a design manifest (designtool design --out FILE)")
    p.add_argument("--allow-edited", action="store_true",
                   help="accept a manifest whose design_id does not match its content (the id is recomputed)")
    p.add_argument("--force", action="store_true",
                   help="go on with a design that fails its own checks (recorded in the manifest and setup sheet)")


PATIENT_OPTIONS = ("height_mm", "sex", "percentile", "side", "axes_variant", "angles", "axes", "population",
                   "foot_length_mm", "foot_width_mm", "st_offset_mm")
DESIGN_OPTIONS = ("rom_tc", "rom_st", "pose", "clearance_mm", "max_stroke_mm")
ACTUATION_OPTIONS = ("t_min_n", "t_max_n", "pulley_mm", "joint_speed_deg_s", "cable", "pretension_n", "sheath_friction",
                     "sheath_wrap_deg", "safety_factor", "motor")
LOAD_OPTIONS = ("therapy_torque_nm", "body_mass_kg", "posture", "gravity_dir", "com_mm")


def exclusive_with_design(a, also=()):
    """``--design FILE`` fixes the patient and the design (and its actuation): any of those options with it
    is an error; ``also`` names more option groups that do not apply to the command with a design file."""
    if getattr(a, "design", None) is None:
        return
    names = PATIENT_OPTIONS + DESIGN_OPTIONS + ACTUATION_OPTIONS + tuple(also)
    given = [f"--{k.replace('_', '-')}" for k in names if getattr(a, k, None) is not None]
    if given:
        raise ValueError(f"design: --design FILE fixes the patient and the design; {', '.join(given)} cannot be "
                         "combined with it")


def check_population(path):
    """A stature CSV given by ``--population``: readable, UTF-8, every row valid, a normal model per sex
    it has; every fault is one error naming ``population``."""
    from ..io.files import check_input_file
    from ..patient import anthropometry

    check_input_file("population", path)
    try:
        stats = anthropometry.load_stature(path)
        for sex in sorted({r.sex for r in stats}):
            anthropometry.stature_model(sex, path)
    except ValueError as e:
        raise ValueError(f"population: {e}") from None


def patient_spec(a) -> PatientSpec:
    """The patient of the options (reads an ``--axes`` file)."""
    from ..io.axes import load_axes

    variant = a.axes_variant or "published"
    angles = axes = source = None
    if a.angles is not None:
        if a.axes_variant not in (None, "angles"):
            raise ValueError("--angles: only with --axes-variant angles (or no variant)")
        variant, angles = "angles", AxisAngles(*a.angles)
    if a.axes is not None:
        if a.axes_variant not in (None, "explicit") or a.angles is not None:
            raise ValueError("--axes: cannot be combined with --axes-variant or --angles")
        variant, axes, source = "explicit", load_axes(a.axes, side=a.side or "right"), f"file:{a.axes}"
    if a.population is not None:
        check_population(a.population)
        if a.height_mm is not None:
            raise ValueError("population: does not apply with --height-mm (the height is given); "
                             "use --sex [--percentile] with --population")
        if a.sex is None:
            raise ValueError("population: needs --sex (the population gives the stature of a sex)")
    return PatientSpec(height_mm=a.height_mm, sex=a.sex, percentile=a.percentile, side=a.side or "right",
                       axes_variant=variant, angles=angles, axes=axes, axes_source=source,
                       population=a.population, foot_length_mm=getattr(a, "foot_length_mm", None),
                       foot_width_mm=getattr(a, "foot_width_mm", None), st_offset_mm=getattr(a, "st_offset_mm", None))


def size_options(a, base: DesignOptions) -> DesignOptions:
    """``base`` with the printed-size options of ``design`` (:func:`add_size`)."""
    slider = a.slider_range_mm
    return dataclasses.replace(base, robot_platform_radius_mm=a.robot_platform_radius_mm,
                               robot_base_radius_mm=a.robot_base_radius_mm, anchor_step_deg=a.anchor_step_deg,
                               foot_length_range_mm=None if slider is None else tuple(slider),
                               grid_n=synthesis.GRID_N if a.grid_n is None else a.grid_n)


def design_options(a) -> DesignOptions:
    rom = dict(synthesis.DEFAULT_ROM_DEG)
    if getattr(a, "rom_tc", None):
        rom["talocrural"] = tuple(a.rom_tc)
    if getattr(a, "rom_st", None):
        rom["subtalar"] = tuple(a.rom_st)
    clearance, stroke = getattr(a, "clearance_mm", None), getattr(a, "max_stroke_mm", None)
    return DesignOptions(rom, tuple(tuple(p) for p in getattr(a, "pose", None) or []),
                         collision.DEFAULT_CLEARANCE_MM if clearance is None else clearance,
                         DEFAULT_MAX_STROKE_MM if stroke is None else stroke, load_case(a), actuation_options(a))


# -- hand edits of a design (designtool design --edit FILE, issue 24) ------------------------------
SIZE_OPTIONS = ("robot_platform_radius_mm", "robot_base_radius_mm", "anchor_step_deg", "slider_range_mm", "grid_n")


def add_edit(p):
    g = p.add_argument_group("hand edit of a design (docs/hardening.md)")
    g.add_argument("--edit", type=non_empty, metavar="FILE",
                   help="a design manifest to edit: its inputs are kept, the edits below added, every check re-run; "
                        "the edit is recorded (inputs.anchor_edits, edited_from) and the design gets a new id")
    g.add_argument("--move-anchor", nargs=3, action="append", default=None, metavar=("CABLE", "END", "DEG"),
                   help="with --edit: put the anchor of CABLE (1..4) at END (platform or base) at DEG about its pivot "
                        "(-180..180, the manifest's *_angle_about_pivot_deg), same ring radius; repeatable")


_CABLE = bounded_int(1, 4)
_ANGLE = finite_float(-180, 180, unit="deg")


def anchor_moves(a):
    """The ``--move-anchor CABLE END DEG`` triples, parsed (errors name the option)."""
    out = []
    for cable, end, deg in a.move_anchor or ():
        try:
            out.append((_CABLE(cable), choice("platform", "base")(end), _ANGLE(deg)))
        except argparse.ArgumentTypeError as e:
            raise ValueError(f"move_anchor: {e} (--move-anchor CABLE platform|base DEG)") from None
    return out


def edited_design(a):
    """``(spec, options, old id)`` of ``design --edit FILE``: the verified manifest's inputs with the
    ``--move-anchor`` edits added (a later edit of the same cable end replaces an earlier one)."""
    from ..design import check_anchor_edits
    from ..io import manifest

    moves = anchor_moves(a)
    if a.edit is None:
        if moves:
            raise ValueError("move_anchor: applies with --edit FILE only (--move-anchor)")
        return None
    names = PATIENT_OPTIONS + DESIGN_OPTIONS + ACTUATION_OPTIONS + LOAD_OPTIONS + SIZE_OPTIONS
    given = [f"--{k.replace('_', '-')}" for k in names if getattr(a, k, None) is not None]
    if given:
        raise ValueError(f"edit: --edit FILE keeps the patient and the design of FILE; {', '.join(given)} cannot be "
                         "combined with it (design it again from the patient instead)")
    if getattr(a, "optimize", False):
        raise ValueError("optimize: --optimize does not apply with --edit FILE (the edit keeps FILE's radii and holes; "
                         "optimise the patient's design instead)")
    if not moves:
        raise ValueError("edit: nothing to edit (give --move-anchor CABLE platform|base DEG)")
    doc = manifest.load_manifest(a.edit, "edit").document
    spec, opts = manifest.design_inputs(doc)
    edits = {(c, e): v for c, e, v in opts.anchor_edits}
    edits.update({(c, e): v for c, e, v in moves})
    opts = dataclasses.replace(opts, anchor_edits=check_anchor_edits([(c, e, v) for (c, e), v in edits.items()]))
    return spec, opts, doc["design_id"]

def add_printer(p, what):
    """``--printer``: the printer whose bed bounds the parts (the one-piece bridge, the splits)."""
    p.add_argument("--printer", type=non_empty, metavar="NAME|FILE", default=None,
                   help=f"printer profile whose bed {what}: prusa-mk3s (default), prusa-mk4, bed-220, bed-180, or a "
                        "JSON profile file")


def add_optimize(p, what="the robot radii and anchor holes for the patient (docs/optimize.md)"):
    """``--optimize``: the optimal synthesis (designtool.optimize) instead of the published heuristic."""
    p.add_argument("--optimize", action="store_true",
                   help=f"choose {what}: the lowest required peak tension with every check passing; the heuristic "
                        "design is reported beside it")


def _servo_ids(text):
    """``--reverse 2,4``: servo IDs 1..4, comma separated."""
    out = []
    for part in str(text).split(","):
        v = bounded_int(1, 4)(part.strip())
        out.append(v)
    return tuple(sorted(set(out)))


def add_robot(p, command):
    """The options of ``designtool robot <command>`` (docs/robot.md)."""
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--port", type=non_empty, metavar="PORT", help="the serial port of the U2D2 (/dev/ttyUSB0)")
    where.add_argument("--sim", action="store_true", help="the simulated robot: a Protocol 2.0 servo bus on a "
                       "pseudo-terminal in this process, spoken to through dynamixel-sdk")
    p.add_argument("--baud", type=choice(*("57600", "115200", "1000000", "2000000", "3000000", "4000000")),
                   default="1000000", help="bus speed, bps (default 1000000)")
    p.add_argument("--design", type=non_empty, metavar="FILE", required=command in ("setup", "home"),
                   help="the design manifest (its motor, drum, cable and limits)" + {
                       "scan": " (with --sim: required)",
                       "run": " (default: the default patient's design, as designtool program makes it)"}.get(command, ""))
    if command == "setup":
        p.add_argument("--reverse", type=_servo_ids, default=(), metavar="IDS",
                       help="servos whose drum is mounted mirrored (Drive Mode reverse), e.g. 2,4")
    if command == "home":
        p.add_argument("--out", type=non_empty, metavar="FILE", default="zero.json",
                       help="the zero file to write (default zero.json)")
    if command == "run":
        p.add_argument("--program", type=non_empty, metavar="FILE", required=True,
                       help="program.json of designtool program --out")
        p.add_argument("--zero", type=non_empty, metavar="FILE",
                       help="the zero file of designtool robot home (required on a real bus; with --sim the "
                            "simulated robot is homed first and a given zero file is checked against it)")
        p.add_argument("--log", type=non_empty, metavar="FILE", help="write the per-cycle log CSV")
        p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--json", action="store_true", help="print strict JSON")


def setting_check(printer, full=True):
    """``(size, holes_deg, twist_deg) -> bool``: whether a reconfigurable size's parts build at one hole setting
    (``batch.size_setting_builds``; a twisted setting: the same design with its platform row, base + twist);
    ``full`` None: the parts screen's blamed holes instead (``batch.parts_screen``, empty when it passes)."""
    import dataclasses

    from ..batch import parts_buildable, parts_screen, size_setting_builds
    from ..design import DesignOptions, build_design
    from ..patient.ankle import PatientSpec

    def check(size, holes_deg, twist_deg):
        if not any(twist_deg) and full is not None:
            return size_setting_builds(size, holes_deg, printer, full=full)
        base = tuple(float(v) for v in holes_deg)
        plat = tuple(float(b + t) for b, t in zip(base, twist_deg))
        d = build_design(PatientSpec(height_mm=size.design_height_mm),
                         dataclasses.replace(size.options(DesignOptions()), anchor_angles_deg=(plat, base)))
        if full is None:  # the screen's blame: the (cable, ring) holes it faults, empty when it passes
            return parts_screen(d)
        return parts_buildable(d, printer) if full else not parts_screen(d)

    return check


def check_slider_travel(a):
    """``sizes``: where parts are built (``--out``, or every setting of ``--reconfigure``) the share must count the
    sole plates' own foot-length travel; another figure is a what-if of the model only."""
    from ..mechanism import synthesis

    if (a.out is not None or getattr(a, "reconfigure", False)) and a.slider_travel_mm != synthesis.FOOT_TRAVEL_MM:
        raise ValueError(f"slider_travel_mm: the printed sole plates take {synthesis.FOOT_TRAVEL_MM:g} mm of foot length "
                         f"(docs/parts.md); {a.slider_travel_mm:g} mm is a what-if of the model only, without "
                         "--out and --reconfigure")
