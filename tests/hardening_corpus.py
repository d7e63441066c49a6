"""Bad-input corpus for issue 14 (hardening).

Pure data plus fixture builders; no import of designtool, so the same table runs against the old
tree (/work/scratch/old) and the new layout.  Each case:

    Case(id, set, argv, expect, field, stdout_has=None)

* ``argv``: list of strings for ``designtool``; placeholders ``{tmp}`` (the case's empty work dir),
  ``{valid}`` (a valid design manifest), ``{m:NAME}`` (the valid manifest with mutation NAME),
  ``{f:NAME}`` (a hostile fixture file from FIXTURES), ``{huge}`` (a 400-digit integer).
* ``field``: the text the error line must contain (``a|b``: either).
* ``expect``: ``2`` (bad input: exit 2, one stderr line containing ``field``), ``1`` (design fails its
  own checks: exit 1, one line naming the check ``field``), ``0`` (must succeed; output strict JSON /
  no NaN; ``stdout_has`` must appear), or ``"0|2"`` (either a correct success or exit 2 naming field).

Sets follow the issue's table: "cli" (CLI arguments), "files" (hostile files), "edges" (numeric edges).
Atomicity / concurrency and the Python API are scripted separately (atomicity.py, api_cases.py).
"""
from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
import stat

HUGE = "9" * 400


@dataclasses.dataclass(frozen=True)
class Case:
    id: str
    set: str
    argv: tuple
    expect: object
    field: str
    stdout_has: str | None = None


CASES: list[Case] = []


def case(id, set_, argv, expect, field, stdout_has=None):
    # "--opt -1" reads as two options to argparse; "--opt=-1" is what a careful user types
    out = []
    for a in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and a in ("-inf", "-nan", "-Infinity"):
            out[-1] = f"{out[-1]}={a}"
        else:
            out.append(a)
    CASES.append(Case(id, set_, tuple(out), expect, field, stdout_has))


# manifests made by ``designtool design ARGS --out FILE`` before the cases run: {d:NAME}
DESIGNS = {"h2500": ["--height-mm", "2500", "--max-stroke-mm", "100"], "rom90": ["--rom-tc", "-90", "90", "--rom-st", "-90", "90"],
           "h2300": ["--height-mm", "2300"],
           # issue 13: a measured foot and a fixed printed size enter the id (through inputs.foot_mm / .size)
           "sized": ["--foot-length-mm", "270", "--robot-platform-radius-mm", "95"]}


# ------------------------------------------------------------------------------------------------
# CLI arguments
# ------------------------------------------------------------------------------------------------
M = ["--samples", "12"]  # keep the meter cheap where the case is not about --samples
S = ["--samples", "3"]   # statics

for sub, opt, field, extra in (
        ("meter", "--samples", "samples", []),
        ("statics", "--samples", "samples", []),
        ("batch", "--jobs", "jobs", ["--out", "{tmp}/out", "--percentiles", "50"]),
        ("simulate", "--grid", "grid", ["--design", "{valid}"]),
        ("meter", "--seed", "seed", M),
):
    case(f"{sub}{opt}-huge", "cli", [sub, opt, "{huge}", *extra], 2, field)
    case(f"{sub}{opt}-neg-huge", "cli", [sub, opt, "-{huge}", *extra], 2, field)
    case(f"{sub}{opt}-float", "cli", [sub, opt, "2.5", *extra], 2, field)
    case(f"{sub}{opt}-text", "cli", [sub, opt, "abc", *extra], 2, field)
    case(f"{sub}{opt}-empty", "cli", [sub, opt, "", *extra], 2, field)

case("meter-seed-neg", "cli", ["meter", *M, "--seed", "-1"], 2, "seed")
case("meter-samples-0", "cli", ["meter", "--samples", "0"], 2, "samples")
case("meter-samples-neg", "cli", ["meter", "--samples", "-5"], 2, "samples")
case("meter-samples-1e9", "cli", ["meter", "--samples", "1000000000"], 2, "samples")
case("statics-samples-1", "cli", ["statics", "--samples", "1"], 2, "samples")
case("statics-samples-1e9", "cli", ["statics", "--samples", "1000000000"], 2, "samples")
case("simulate-grid-1", "cli", ["simulate", "--design", "{valid}", "--grid", "1"], 2, "grid")
case("simulate-grid-1e6", "cli", ["simulate", "--design", "{valid}", "--grid", "1000000"], 2, "grid")
case("batch-jobs-0", "cli", ["batch", "--jobs", "0", "--out", "{tmp}/out"], 2, "jobs")

for v in ("nan", "inf", "-inf", "1e400", "-1"):
    for opt, field in (("--mass-kg", "mass_kg"), ("--pulley-mm", "pulley_mm"), ("--t-min-n", "t_min"),
                       ("--t-max-n", "t_max"), ("--battery-mah", "battery_mah"), ("--battery-v", "battery_v")):
        case(f"statics{opt}-{v}", "cli", ["statics", *S, opt, v], 2, field)
for opt, field in (("--battery-mah", "battery_mah"), ("--battery-v", "battery_v"), ("--pulley-mm", "pulley_mm")):
    case(f"statics{opt}-0", "cli", ["statics", *S, opt, "0"], 2, field)
case("statics-mode-bogus", "cli", ["statics", *S, "--mode", "bogus"], 2, "mode")
case("statics-mode-design-on-cableankle", "cli", ["statics", *S, "--mode", "tc"], 2, "mode")
case("statics-mode-cableankle-on-design", "cli", ["statics", *S, "--mechanism", "{valid}", "--mode", "dfpf"], 2, "mode")
case("statics-objective-bogus", "cli", ["statics", *S, "--objective", "bogus"], 2, "objective")
case("statics-posture-bogus-cableankle", "cli", ["statics", *S, "--posture", "bogus"], 2, "posture")
case("statics-posture-bogus-design", "cli", ["statics", *S, "--mechanism", "{valid}", "--posture", "bogus"], 2, "posture")
case("statics-posture-sitting-cableankle", "cli", ["statics", *S, "--posture", "sitting"], 2, "posture")
case("statics-mechanism-empty", "cli", ["statics", *S, "--mechanism", ""], 2, "mechanism")
case("statics-mechanism-missing", "cli", ["statics", *S, "--mechanism", "{tmp}/nope.json"], 2, "mechanism")
case("statics-mechanism-dir", "cli", ["statics", *S, "--mechanism", "{tmp}"], 2, "mechanism")
case("statics-tmin-gt-tmax", "cli", ["statics", *S, "--t-min-n", "50", "--t-max-n", "10"], 2, "t_min")
case("statics-mass0-json", "cli", ["statics", *S, "--mass-kg", "0", "--json"], "0|2", "mass_kg")
case("statics-ok-json", "cli", ["statics", *S, "--json"], 0, "")

# patient options (ankle / design / meter share them)
for v in ("nan", "inf", "-inf", "1e400", "-1", "0", "999", "2501", "abc", ""):
    case(f"ankle-height-{v or 'empty'}", "cli", ["ankle", "--height-mm", v], 2, "height_mm")
for v in ("nan", "0", "100", "-1", "inf", "101"):
    case(f"ankle-percentile-{v}", "cli", ["ankle", "--sex", "male", "--percentile", v], 2, "percentile")
case("ankle-percentile-no-sex", "cli", ["ankle", "--percentile", "50"], 2, "sex")
case("ankle-sex-bogus", "cli", ["ankle", "--sex", "bogus"], 2, "sex")
case("ankle-sex-empty", "cli", ["ankle", "--sex", ""], 2, "sex")
case("ankle-sex-female-alone", "cli", ["ankle", "--sex", "female"], 0, "", stdout_has="H = 1613.0 mm")
case("ankle-sex-male-alone", "cli", ["ankle", "--sex", "male"], 0, "", stdout_has="H = 1753.0 mm")
case("ankle-height-and-percentile", "cli", ["ankle", "--height-mm", "1700", "--sex", "male", "--percentile", "50"],
     2, "height_mm")
case("ankle-side-bogus", "cli", ["ankle", "--side", "sideways"], 2, "side")
case("ankle-side-empty", "cli", ["ankle", "--side", ""], 2, "side")
case("ankle-variant-empty", "cli", ["ankle", "--axes-variant", ""], 2, "axes_variant")
case("ankle-variant-bogus", "cli", ["ankle", "--axes-variant", "bogus"], 2, "axes_variant")
case("ankle-variant-explicit-nofile", "cli", ["ankle", "--axes-variant", "explicit"], 2, "axes")
case("ankle-variant-angles-noangles", "cli", ["ankle", "--axes-variant", "angles"], 2, "angles")
for v in ("nan", "inf", "1e400"):
    case(f"ankle-angles-{v}", "cli", ["ankle", "--angles", v, "0", "0", "0"], 2, "angles")
case("ankle-angles-with-published", "cli", ["ankle", "--angles", "10", "10", "40", "20", "--axes-variant", "published"],
     2, "angles")
case("ankle-axes-and-angles", "cli", ["ankle", "--axes", "{f:axes_ok}", "--angles", "10", "10", "40", "20"], 2, "axes")
case("ankle-axes-and-variant", "cli", ["ankle", "--axes", "{f:axes_ok}", "--axes-variant", "published"], 2, "axes")
case("ankle-axes-empty", "cli", ["ankle", "--axes", ""], 2, "axes")
case("ankle-population-missing-with-height", "cli", ["ankle", "--height-mm", "1700", "--population", "/nonexistent.csv"],
     2, "population")
case("ankle-population-missing-alone", "cli", ["ankle", "--population", "/nonexistent.csv"], 2, "population")
case("ankle-population-bad-with-height", "cli", ["ankle", "--height-mm", "1700", "--population", "{f:csv_abc}"],
     2, "population")
case("ankle-population-empty-path", "cli", ["ankle", "--population", ""], 2, "population")
case("ankle-population-sex-alone", "cli", ["ankle", "--sex", "female", "--population", "{f:csv_ok_female1700}"], 0, "",
     stdout_has="H = 1700.0 mm")
case("ankle-ok-json", "cli", ["ankle", "--json"], 0, "")

# design
for v in ("nan", "inf"):
    case(f"design-rom-tc-{v}", "cli", ["design", "--rom-tc", v, "20"], 2, "rom")
case("design-rom-tc-reversed", "cli", ["design", "--rom-tc", "20", "-20"], 2, "rom")
case("design-rom-tc-empty", "cli", ["design", "--rom-tc", "0", "0"], 2, "rom")
case("design-rom-st-reversed", "cli", ["design", "--rom-st", "15", "-15"], 2, "rom")
case("design-rom-tc-200", "cli", ["design", "--rom-tc", "-200", "20"], 2, "rom")
case("design-pose-nan", "cli", ["design", "--pose", "nan", "0"], 2, "pose")
case("design-pose-outside", "cli", ["design", "--pose", "100", "0"], 2, "pose")
for v in ("nan", "-1", "inf", "1e400"):
    case(f"design-clearance-{v}", "cli", ["design", "--clearance-mm", v], 2, "clearance_mm")
for v in ("nan", "0", "-5", "inf"):
    case(f"design-max-stroke-{v}", "cli", ["design", "--max-stroke-mm", v], 2, "max_stroke_mm")
case("design-out-empty", "cli", ["design", "--out", ""], 2, "out")
case("design-out-dir", "cli", ["design", "--out", "{tmp}"], 2, "out")
case("design-out-under-file", "cli", ["design", "--out", "{f:plain_file}/x.json"], 2, "out")
case("design-out-unwritable", "cli", ["design", "--out", "/proc/designtool-x.json"], 2, "out")
case("design-out-symlink", "cli", ["design", "--out", "{f:symlink_to_file}"], 2, "out")
case("design-out-device", "cli", ["design", "--out", "{f:device_full}"], 2, "out")
case("design-out-ok", "cli", ["design", "--out", "{tmp}/new/d.json"], 0, "")

# meter
for v in ("nan", "-1", "11", "inf"):
    case(f"meter-noise-{v}", "cli", ["meter", *M, "--noise-mm", v], 2, "noise_mm")
case("meter-noise10-seed1", "cli", ["meter", "--noise-mm", "10", "--seed", "1"], "0|2", "noise_mm")
for v in ("nan", "-1", "0", "inf"):
    case(f"meter-resolution-{v}", "cli", ["meter", *M, "--resolution-mm", v], 2, "resolution_mm")
case("meter-method-bogus", "cli", ["meter", *M, "--method", "bogus"], 2, "method")
case("meter-save-empty", "cli", ["meter", *M, "--save-axes", ""], 2, "save_axes")
case("meter-save-dir", "cli", ["meter", *M, "--save-axes", "{tmp}"], 2, "save_axes")
case("meter-save-under-file", "cli", ["meter", *M, "--save-axes", "{f:plain_file}/a.json"], 2, "save_axes")
case("meter-save-device", "cli", ["meter", *M, "--save-axes", "{f:device_full}"], 2, "save_axes")
case("meter-save-symlink", "cli", ["meter", *M, "--save-axes", "{f:symlink_to_file}"], 2, "save_axes")
case("meter-ok-json", "cli", ["meter", *M, "--seed", "3", "--json"], 0, "")

# simulate
case("simulate-posture-bogus", "cli", ["simulate", "--design", "{valid}", "--grid", "2", "--posture", "bogus"], 2, "posture")
case("simulate-mjcf-dir", "cli", ["simulate", "--design", "{valid}", "--grid", "2", "--mjcf-out", "{tmp}"], 2, "mjcf_out")
case("simulate-mjcf-empty", "cli", ["simulate", "--design", "{valid}", "--grid", "2", "--mjcf-out", ""], 2, "mjcf_out")
case("simulate-mjcf-under-file", "cli", ["simulate", "--design", "{valid}", "--grid", "2", "--mjcf-out",
                                          "{f:plain_file}/m.xml"], 2, "mjcf_out")
case("simulate-design-and-height", "cli", ["simulate", "--design", "{valid}", "--height-mm", "5"], 2, "design")
case("simulate-design-and-side", "cli", ["simulate", "--design", "{valid}", "--side", "left"], 2, "design")
case("simulate-design-missing", "cli", ["simulate", "--design", "{tmp}/nope.json"], 2, "design")
case("simulate-ok-json", "cli", ["simulate", "--design", "{valid}", "--grid", "2", "--json"], 0, "")

# build
case("build-design-and-height", "cli", ["build", "--design", "{valid}", "--height-mm", "1700", "--out", "{tmp}/o"], 2, "design")
case("build-design-and-side", "cli", ["build", "--design", "{valid}", "--side", "sideways", "--out", "{tmp}/o"], 2, "design")
case("build-design-and-axes", "cli", ["build", "--design", "{valid}", "--axes", "{f:axes_nan}", "--out", "{tmp}/o"], 2, "design")
case("build-design-and-sex", "cli", ["build", "--design", "{valid}", "--sex", "female", "--out", "{tmp}/o"], 2, "design")
case("build-out-file", "cli", ["build", "--design", "{valid}", "--out", "{f:plain_file}", "--no-slice"], 2, "out")
case("build-out-empty", "cli", ["build", "--design", "{valid}", "--out", "", "--no-slice"], 2, "out")
case("build-out-under-file", "cli", ["build", "--design", "{valid}", "--out", "{f:plain_file}/o", "--no-slice"], 2, "out")
for v in (["nan", "250", "250"], ["0", "250", "250"], ["-1", "250", "250"], ["inf", "250", "250"]):
    case(f"build-bed-{v[0]}", "cli", ["build", "--design", "{valid}", "--bed", *v, "--out", "{tmp}/o"], 2, "bed")
# a design failing its checks: 2500 mm under the earlier 100 mm stroke budget (the 150 mm default carries it)
case("build-height-2500-fails-checks", "cli", ["build", "--height-mm", "2500", "--max-stroke-mm", "100", "--out", "{tmp}/o",
                                                "--no-slice"], 1, "stroke_within_limits")
case("build-rom90-fails-checks", "cli", ["build", "--design", "{d:rom90}", "--out", "{tmp}/o", "--no-slice"], 1,
     "clearance")
case("build-h2500-design-fails-checks", "cli", ["build", "--design", "{d:h2500}", "--out", "{tmp}/o", "--no-slice"], 1,
     "stroke_within_limits")
case("simulate-rom90-fails-checks", "cli", ["simulate", "--design", "{d:rom90}", "--grid", "2"], 1, "clearance")
case("build-h2500-forced", "cli", ["build", "--design", "{d:h2500}", "--force", "--out", "{tmp}/o", "--no-slice"], 0,
     "", stdout_has="force")
case("simulate-height-2500-fails-checks", "cli", ["simulate", "--height-mm", "2500", "--max-stroke-mm", "100", "--grid", "2"],
     1, "stroke_within_limits")

# build: issue 11's printer, assembly and strength-load options
case("build-printer-empty", "cli", ["build", "--design", "{valid}", "--printer", "", "--out", "{tmp}/o"], 2, "printer")
case("build-printer-bogus", "cli", ["build", "--design", "{valid}", "--printer", "bogus", "--out", "{tmp}/o"], 2,
     "printer")
case("build-printer-dir", "cli", ["build", "--design", "{valid}", "--printer", "{tmp}", "--out", "{tmp}/o"], 2, "printer")
case("build-printer-nan-json", "files", ["build", "--design", "{valid}", "--printer", "{f:printer_nan}", "--out",
                                         "{tmp}/o"], 2, "printer")
case("build-printer-bed-text", "files", ["build", "--design", "{valid}", "--printer", "{f:printer_bed_text}", "--out",
                                         "{tmp}/o"], 2, "printer.bed_mm")
case("build-printer-perimeters-float", "files", ["build", "--design", "{valid}", "--printer", "{f:printer_perim}",
                                                 "--out", "{tmp}/o"], 2, "printer.perimeters")
case("build-printer-and-bed", "cli", ["build", "--design", "{valid}", "--printer", "prusa-mk4", "--bed", "200", "200",
                                      "200", "--out", "{tmp}/o"], 2, "bed")
case("build-assembly-bogus", "cli", ["build", "--design", "{valid}", "--assembly", "bogus", "--out", "{tmp}/o"], 2,
     "assembly")
for v in ("nan", "inf", "abc"):
    case(f"build-cable-tension-{v}", "cli", ["build", "--design", "{valid}", "--cable-tension-n", v, "1", "1", "1",
                                             "--out", "{tmp}/o"], 2, "cable_tension_n")
    case(f"build-foot-load-{v}", "cli", ["build", "--design", "{valid}", "--foot-load-n", v, "--out", "{tmp}/o"], 2,
         "foot_load_n")

# batch
for v in ("nan", "0", "100", "-1"):
    case(f"batch-percentile-{v}", "cli", ["batch", "--percentiles", v, "--out", "{tmp}/o"], 2, "percentile")
case("batch-population-missing", "cli", ["batch", "--population", "{tmp}/nope.csv", "--out", "{tmp}/o"], 2, "population")
case("batch-out-file", "cli", ["batch", "--out", "{f:plain_file}", "--percentiles", "50"], 2, "out")
for v in (["nan", "250", "250"], ["0", "250", "250"]):
    case(f"batch-bed-{v[0]}", "cli", ["batch", "--bed", *v, "--out", "{tmp}/o"], 2, "bed")

# issue 13 options (design: measured foot, printed size; sizes; accommodation) and issue 15's batch options
for opt, field in (("--foot-length-mm", "foot_length_mm"), ("--foot-width-mm", "foot_width_mm"),
                   ("--st-offset-mm", "st_offset_mm"), ("--robot-platform-radius-mm", "robot_platform_radius_mm"),
                   ("--robot-base-radius-mm", "robot_base_radius_mm"), ("--anchor-step-deg", "anchor_step_deg")):
    for v in ("nan", "1e400", "abc"):
        case(f"design{opt}-{v}", "cli", ["design", opt, v], 2, field)
for opt, v, field in (("--foot-length-mm", "50", "foot_length"), ("--foot-width-mm", "500", "foot_width"),
                      ("--st-offset-mm", "99", "st_offset"), ("--robot-platform-radius-mm", "-1", "robot_platform_radius"),
                      ("--anchor-step-deg", "100", "anchor_step_deg")):
    case(f"design{opt}-range-{v}", "cli", ["design", f"{opt}={v}"], 2, field)
for v in ("1", "102", "{huge}", "2.5"):
    case(f"design-grid-n-{v[:4]}", "cli", ["design", "--grid-n", v], 2, "grid_n")
case("design-slider-reversed", "cli", ["design", "--slider-range-mm", "300", "200"], 2, "--slider-range-mm")
case("design-slider-nan", "cli", ["design", "--slider-range-mm", "nan", "300"], 2, "slider_range_mm")
case("build-design-and-foot", "cli", ["build", "--design", "{valid}", "--foot-length-mm", "250", "--out", "{tmp}/o"], 2,
     "design")
case("simulate-sized-ok", "cli", ["simulate", "--design", "{d:sized}", "--grid", "2", "--json"], 0, "")
case("simulate-sized-edited", "files", ["simulate", "--design", "{m:sized_edited}", "--grid", "2"], 2, "design_id")
for sub in ("sizes", "accommodation"):
    for opt, v, field in (("--samples", "{huge}", "samples"), ("--samples", "0", "samples"), ("--seed", "-1", "seed"),
                          ("--seed", "abc", "seed"), ("--spread-scale", "nan", "spread_scale"),
                          ("--female-share", "inf", "female_share"), ("--grid-n", "1", "grid_n"),
                          ("--anchor-step-deg", "nan", "anchor_step_deg"), ("--slider-travel-mm", "1e400", "slider_travel"),
                          ("--population", "", "population"), ("--population", "{tmp}/nope.csv", "population")):
        case(f"{sub}{opt}-{v[:5]}", "cli", [sub, f"{opt}={v}"], 2, field)
for v in ("0", "1.5", "nan"):
    case(f"sizes-target-{v}", "cli", ["sizes", "--target", v], 2, "target")
for v in ("0", "21", "{huge}"):
    case(f"sizes-max-sizes-{v[:4]}", "cli", ["sizes", "--max-sizes", v], 2, "max_sizes")
case("sizes-out-file", "cli", ["sizes", "--samples", "5", "--out", "{f:plain_file}"], 2, "out")
case("sizes-out-empty", "cli", ["sizes", "--out", ""], 2, "out")
case("accommodation-design-and-size", "cli", ["accommodation", "--samples", "5", "--design", "{valid}", "--size", "x:A"],
     2, "design")
case("accommodation-design-missing", "cli", ["accommodation", "--samples", "5", "--design", "{tmp}/nope.json"], 2,
     "design")
case("accommodation-design-edited", "files", ["accommodation", "--samples", "5", "--design", "{m:sized_edited}"], 2,
     "design_id")
case("accommodation-patients-out-dir", "cli", ["accommodation", "--samples", "5", "--patients-out", "{tmp}"], 2,
     "patients_out")
case("accommodation-sized-ok", "cli", ["accommodation", "--samples", "5", "--design", "{d:sized}", "--json"], 0, "")
case("batch-patients-empty", "cli", ["batch", "--patients", "", "--out", "{tmp}/o"], 2, "patients")
case("batch-patients-missing", "cli", ["batch", "--patients", "{tmp}/nope.csv", "--out", "{tmp}/o"], 2, "patients")
case("batch-patients-dir", "cli", ["batch", "--patients", "{tmp}", "--out", "{tmp}/o"], 2, "patients")
case("batch-patients-latin1", "files", ["batch", "--patients", "{f:latin1}", "--out", "{tmp}/o"], 2, "patients")
case("batch-patients-and-percentiles", "cli", ["batch", "--patients", "{f:patients_ok}", "--percentiles", "50",
                                               "--out", "{tmp}/o"], 2, "percentiles")
case("batch-keep-going-alone", "cli", ["batch", "--keep-going", "--out", "{tmp}/o"], 2, "keep_going")
case("batch-scheduler-empty", "cli", ["batch", "--scheduler", "", "--out", "{tmp}/o"], 2, "scheduler")
for v in ("-1", "11", "{huge}", "abc"):
    case(f"batch-retries-{v[:4]}", "cli", ["batch", "--retries", v, "--out", "{tmp}/o"], 2, "retries")
case("batch-jobs-257", "cli", ["batch", "--jobs", "257", "--out", "{tmp}/o"], 2, "jobs")

# ------------------------------------------------------------------------------------------------
# hostile files: axes files, population CSVs, manifests
# ------------------------------------------------------------------------------------------------
AXES_OK = {"side": "right", "talocrural": {"point": [0.0, 0.0, -100.0], "direction": [-0.1, 0.98, 0.17]},
           "subtalar": {"point": [5.0, 0.0, -110.0], "direction": [0.74, 0.21, 0.64]}}


def _axes(mut):
    d = copy.deepcopy(AXES_OK)
    mut(d)
    return d


def _nest(depth):
    return "[" * depth + "]" * depth


STATURE_HEADER = "population,sex,statistic,value,unit,source\n"
STATURE_OK = (STATURE_HEADER + "t,female,mean,1700,mm,test\n" + "t,female,p95,1800,mm,test\n"
              + "t,male,mean,1800,mm,test\n" + "t,male,p95,1900,mm,test\n")

# name -> bytes | callable(path) creating the fixture
FIXTURES = {
    "axes_ok": json.dumps(AXES_OK).encode(),
    "axes_nan": b'{"talocrural": {"point": [0, 0, -100], "direction": [NaN, 1, 0]},'
                b' "subtalar": {"point": [5, 0, -110], "direction": [0.74, 0.21, 0.64]}}',
    "axes_inf": b'{"talocrural": {"point": [0, 0, Infinity], "direction": [0, 1, 0]},'
                b' "subtalar": {"point": [5, 0, -110], "direction": [0.74, 0.21, 0.64]}}',
    "axes_neginf": b'{"talocrural": {"point": [0, 0, -Infinity], "direction": [0, 1, 0]},'
                   b' "subtalar": {"point": [5, 0, -110], "direction": [0.74, 0.21, 0.64]}}',
    "axes_1e400": b'{"talocrural": {"point": [0, 0, 1e400], "direction": [0, 1, 0]},'
                  b' "subtalar": {"point": [5, 0, -110], "direction": [0.74, 0.21, 0.64]}}',
    "axes_hugeint": ('{"talocrural": {"point": [0, 0, %s], "direction": [0, 1, 0]},'
                     ' "subtalar": {"point": [5, 0, -110], "direction": [0.74, 0.21, 0.64]}}' % HUGE).encode(),
    "axes_deep": ('{"talocrural": ' + _nest(100000) + "}").encode(),
    "axes_deep_obj": ('{"a":' * 50000 + "1" + "}" * 50000).encode(),
    "axes_latin1": '{"talocrural": {"point": [0,0,-100], "direction": [0,1,0], "note": "\u00e9"}}'.encode("latin-1"),
    "axes_bom": b"\xef\xbb\xbf" + json.dumps(AXES_OK).encode(),
    "axes_empty": b"",
    "axes_whitespace": b"   \n",
    "axes_list": b"[1, 2, 3]",
    "axes_number": b"42",
    "axes_truncated": json.dumps(AXES_OK).encode()[:40],
    "axes_dupkey": b'{"talocrural": {"point": [0,0,-100], "direction": [0,1,0]}, "talocrural": 1,'
                   b' "subtalar": {"point": [5,0,-110], "direction": [0.74,0.21,0.64]}}',
    "axes_missing_st": json.dumps({"talocrural": AXES_OK["talocrural"]}).encode(),
    "axes_zero_dir": json.dumps(_axes(lambda d: d["talocrural"].update(direction=[0, 0, 0]))).encode(),
    "axes_short_dir": json.dumps(_axes(lambda d: d["talocrural"].update(direction=[0, 1]))).encode(),
    "axes_string_dir": json.dumps(_axes(lambda d: d["talocrural"].update(direction="up"))).encode(),
    "axes_bool_dir": json.dumps(_axes(lambda d: d["talocrural"].update(direction=[True, False, False]))).encode(),
    "axes_nested_dir": json.dumps(_axes(lambda d: d["talocrural"].update(direction=[[0, 1, 0]]))).encode(),
    "axes_null_dir": json.dumps(_axes(lambda d: d["talocrural"].update(direction=None))).encode(),
    "axes_parallel": json.dumps(_axes(lambda d: d["subtalar"].update(direction=d["talocrural"]["direction"]))).encode(),
    "axes_near_parallel": json.dumps(_axes(lambda d: d["subtalar"].update(
        direction=[-0.1, 0.98, 0.17 + 1e-3]))).encode(),
    "axes_pitched": json.dumps({"talocrural": {"omega": [0, 1, 0], "nu": [0, 5, 0]},
                                "subtalar": AXES_OK["subtalar"]}).encode(),
    "axes_far_point": json.dumps(_axes(lambda d: d["talocrural"].update(point=[0, 0, 1e7]))).encode(),
    "axes_big": b'{"talocrural": ' + b" " * (65 * 1024 * 1024) + b"1}",
    "csv_abc": (STATURE_HEADER + "t,male,mean,abc,mm,test\nt,male,p95,1900,mm,test\n").encode(),
    "csv_empty_value": (STATURE_HEADER + "t,male,mean,,mm,test\nt,male,p95,1900,mm,test\n").encode(),
    "csv_nan": (STATURE_HEADER + "t,male,mean,nan,mm,test\nt,male,p95,1900,mm,test\n").encode(),
    "csv_inf": (STATURE_HEADER + "t,male,mean,inf,mm,test\nt,male,p95,1900,mm,test\n").encode(),
    "csv_huge": (STATURE_HEADER + f"t,male,mean,{HUGE},mm,test\nt,male,p95,1900,mm,test\n").encode(),
    "csv_latin1": (STATURE_HEADER + "t\u00e9,male,mean,1800,mm,t\u00e9st\nt,male,p95,1900,mm,test\n").encode("latin-1"),
    "csv_empty": b"",
    "csv_header_only": STATURE_HEADER.encode(),
    "csv_missing_col": b"population,sex,statistic,value,source\nt,male,mean,1800,test\n",
    "csv_bad_unit": (STATURE_HEADER + "t,male,mean,1800,furlong,test\n").encode(),
    "csv_bad_stat": (STATURE_HEADER + "t,male,median,1800,mm,test\n").encode(),
    "csv_no_sd": (STATURE_HEADER + "t,male,mean,1800,mm,test\n").encode(),
    "csv_nul": (STATURE_HEADER + "t,male,mean,18\x0000,mm,test\n").encode(),
    "csv_short_row": (STATURE_HEADER + "t,male,mean\nt,male,p95,1900,mm,test\n").encode(),
    "csv_ok_female1700": STATURE_OK.encode(),
    "plain_file": b"not a directory\n",
    "printer_nan": b'{"margin_mm": NaN}',
    "printer_bed_text": b'{"bed_mm": ["abc", 200, 200]}',
    "printer_perim": b'{"perimeters": 2.5}',
    "patients_ok": b"patient_id,side,height_mm\np1,right,1700\n",
    "latin1": "patient_id,side,height_mm\np\u00e9,right,1700\n".encode("latin-1"),
}
SPECIAL_FIXTURES = ("symlink_to_file", "symlink_loop", "device_full", "dir", "fifo")

for name in [k for k in FIXTURES if k.startswith("axes_") and k != "axes_ok"] + ["symlink_loop", "dir"]:
    field = "axes"
    expect = 2
    if name in ("axes_parallel", "axes_near_parallel", "axes_far_point"):
        case(f"design-axes-{name}", "files", ["design", "--axes", f"{{f:{name}}}"], "1|2", "axes")
        continue
    case(f"ankle-axes-{name}", "files", ["ankle", "--axes", f"{{f:{name}}}"], "0|2" if name == "axes_bom" else 2,
         field)
case("ankle-axes-ok", "files", ["ankle", "--axes", "{f:axes_ok}", "--json"], 0, "")

for name in [k for k in FIXTURES if k.startswith("csv_") and k != "csv_ok_female1700"] + ["symlink_loop", "dir", "fifo"]:
    case(f"ankle-population-{name}", "files", ["ankle", "--sex", "male", "--percentile", "50", "--population",
                                              f"{{f:{name}}}"], 2, "population")
case("batch-population-csv_abc", "files", ["batch", "--population", "{f:csv_abc}", "--out", "{tmp}/o"], 2, "population")

# ------------------------------------------------------------------------------------------------
# session 3 boundary sweep (every document the CLI reads; /work/scratch/s3hard/sweep_*.py): one case per fault
# class found. CSV files of all three kinds share one reader (anthropometry.read_csv).
# ------------------------------------------------------------------------------------------------
LONG = "x" * 300  # one path component over NAME_MAX: Path.is_file() raised OSError (a traceback)
POP_HEADER = "population,quantity,sex,mean,sd,unit,source\n"
POP_OK = (POP_HEADER + "c,female_share,all,0.5,,ratio,s\nc,right_side_share,all,0.5,,ratio,s\n"
          "c,foot_length_fraction,all,,0.005,ratio,s\nc,foot_width_fraction,all,,0.002,ratio,s\n")
PATIENTS_HEADER = "patient_id,side,height_mm,axes_file\n"


def _csv_faults(header, body):
    """The structural faults of a valid CSV (``header`` line, ``body`` lines), by name: each is the one fault."""
    row, rest = body.split("\n", 1)
    extra = "".join(f"{r},x\n" for r in body.splitlines())
    return {"dup_header": f"{header.rstrip()},{header.rstrip().split(',')[-1]}\n{extra}",
            "blank_header": f"{header.rstrip()},\n{extra}",
            "open_quote": f'{header}{body}"{row}\n',
            "huge_field": f"{header}{row.replace(',', ',' + 'y' * 200_000, 1)}\n{rest}",
            "nul": f"{header}{row[:1]}\x00{row[1:]}\n{rest}",
            "ragged": f"{header}{row.rsplit(',', 1)[0]}\n{rest}"}


def _unit(v):
    n = math.sqrt(sum(x * x for x in v))
    return [x / n for x in v]


def _screw(point, direction):
    """``omega``, ``nu = -omega x point`` and ``point`` of a line (what ``meter --save-axes`` writes)."""
    w = _unit(direction)
    p = point
    nu = [-(w[1] * p[2] - w[2] * p[1]), -(w[2] * p[0] - w[0] * p[2]), -(w[0] * p[1] - w[1] * p[0])]
    return {"omega": w, "nu": nu, "point": p}


AXES_SCREW = {"side": "right", **{j: _screw(a["point"], a["direction"]) for j, a in AXES_OK.items() if j != "side"}}
for kind, header, body in (("stature", STATURE_HEADER, STATURE_OK[len(STATURE_HEADER):]),
                           ("popdef", POP_HEADER, POP_OK[len(POP_HEADER):]),
                           ("patients", PATIENTS_HEADER, "p1,right,1700,\n")):
    for fault, text in _csv_faults(header, body).items():
        FIXTURES[f"{kind}_{fault}"] = text.encode()
FIXTURES.update({
    "stature_repeated": (STATURE_OK + "t,male,mean,1700,mm,again\n").encode(),  # which mean counts was unsaid
    "stature_p0": (STATURE_OK + "t,male,p0,1500,mm,test\n").encode(),  # z = -inf: the SD came out NaN
    "stature_p100": (STATURE_OK + "t,male,p100,2000,mm,test\n").encode(),
    "stature_bom_crlf": b"\xef\xbb\xbf" + STATURE_OK.replace("\n", "\r\n").encode(),
    "popdef_latin1": (POP_OK + "c,st_offset,all,5,1,mm,caf\u00e9\n").encode("latin-1"),  # was the codec's own text
    "popdef_neg_foot": (POP_HEADER + "c,female_share,all,0.5,,ratio,s\nc,right_side_share,all,0.5,,ratio,s\n"
                        "c,foot_length_fraction,all,-0.15,0.005,ratio,s\nc,foot_width_fraction,all,,0.002,ratio,s\n"
                        ).encode(),  # sampled feet of -260 mm went on to the sizing
    "popdef_wide_angle": (POP_OK + "c,tc_leg_angle,all,80,1e6,deg,s\n").encode(),
    "popdef_bom_crlf": b"\xef\xbb\xbf" + POP_OK.replace("\n", "\r\n").encode(),
    "patients_long_axes_file": (PATIENTS_HEADER + f"p1,right,1700,{LONG}\n").encode(),
    "axes_screw_ok": json.dumps(AXES_SCREW).encode(),
    # a second form of the axis that disagrees with the first was ignored
    "axes_point_off_line": json.dumps({**AXES_SCREW, "talocrural": {
        **AXES_SCREW["talocrural"], "point": [5.0, 0.0, -100.0]}}).encode(),
    "axes_direction_off_omega": json.dumps({**AXES_OK, "talocrural": {
        **AXES_OK["talocrural"], "omega": [0.0, 1.0, 0.0]}}).encode(),
    # the norm of [-1e300, ...] overflowed to inf and the axis became [-0, 0, 0], accepted
    "axes_omega_1e300": json.dumps({**AXES_SCREW, "talocrural": {
        **AXES_SCREW["talocrural"], "omega": [-1e300, 0.98, 0.17]}}).encode(),
    "axes_point_1e300": json.dumps(_axes(lambda d: d["talocrural"].update(point=[-1e300, 0.0, 0.0]))).encode(),
    "printer_bool_nozzle": b'{"nozzle_mm": true}',  # true was 1 mm
    "printer_bool_perimeters": b'{"perimeters": true}',
    "printer_name_list": b'{"name": []}',  # a list as the name made the part cache unhashable (TypeError)
    "printer_currency_number": b'{"material": {"currency": 5}}',
})
for fault in _csv_faults(STATURE_HEADER, "x\n"):  # the names only
    case(f"ankle-population-stature_{fault}", "files", ["ankle", "--sex", "male", "--population",
                                                       f"{{f:stature_{fault}}}"], 2, "population")
    case(f"accommodation-population-popdef_{fault}", "files", ["accommodation", "--samples", "5", "--population",
                                                              f"{{f:popdef_{fault}}}"], 2, "population")
    case(f"batch-patients-{fault}", "files", ["batch", "--patients", f"{{f:patients_{fault}}}", "--out", "{tmp}/o"], 2,
         "patients")
for name, field in (("repeated", "repeats"), ("p0", "statistic"), ("p100", "statistic")):
    case(f"ankle-population-stature_{name}", "files", ["ankle", "--sex", "male", "--population",
                                                      f"{{f:stature_{name}}}"], 2, f"population|{field}")
case("ankle-population-stature_bom_crlf", "files", ["ankle", "--sex", "male", "--population", "{f:stature_bom_crlf}"], 0,
     "", stdout_has="H = 1800.0 mm")
for name, field in (("latin1", "not UTF-8"), ("neg_foot", "foot_length_mm"), ("wide_angle", "tc_leg_deg")):
    case(f"accommodation-population-popdef_{name}", "files", ["accommodation", "--samples", "5", "--population",
                                                             f"{{f:popdef_{name}}}"], 2, field)
case("accommodation-population-popdef_bom_crlf", "files", ["accommodation", "--samples", "5", "--population",
                                                           "{f:popdef_bom_crlf}", "--json"], 0, "")
case("batch-patients-long-axes-file", "files", ["batch", "--patients", "{f:patients_long_axes_file}", "--out", "{tmp}/o"],
     2, "axes_file")
for sub in ("sizes", "accommodation"):
    case(f"{sub}-population-long-name", "cli", [sub, "--population", LONG], 2, "population")
case("batch-scheduler-long-name", "cli", ["batch", "--scheduler", LONG, "--percentiles", "50", "--out", "{tmp}/o"], 2,
     "scheduler")
case("ankle-axes-axes_screw_ok", "files", ["ankle", "--axes", "{f:axes_screw_ok}", "--json"], 0, "")
for name, field in (("point_off_line", "talocrural.point"), ("direction_off_omega", "talocrural.direction"),
                    ("omega_1e300", "talocrural"), ("point_1e300", "talocrural.point")):
    case(f"ankle-axes-axes_{name}", "files", ["ankle", "--axes", f"{{f:axes_{name}}}"], 2, field)
# a subnormal printed size: the radius was blamed on the axes, the step overflowed the snapping (NaN anchors)
for opt, field in (("--robot-platform-radius-mm", "robot_platform_radius_mm"),
                   ("--robot-base-radius-mm", "robot_base_radius_mm"), ("--anchor-step-deg", "anchor_step_deg")):
    case(f"design{opt}-subnormal", "edges", ["design", f"{opt}=1e-320"], 2, field)
case("design-anchor-step-0-no-snapping", "edges", ["design", "--anchor-step-deg", "0", "--json"], 0, "")
case("meter-resolution-subnormal", "edges", ["meter", *M, "--resolution-mm", "1e-320"], 2, "resolution_mm")
for name, field in (("bool_nozzle", "printer.nozzle_mm"), ("bool_perimeters", "printer.perimeters"),
                    ("name_list", "printer.name"), ("currency_number", "printer.material.currency")):
    case(f"build-printer-{name}", "files", ["build", "--design", "{valid}", "--printer", f"{{f:printer_{name}}}",
                                                  "--out", "{tmp}/o"], 2, field)

# manifest mutations: (name, function(doc) -> doc or raw bytes, field)
MUTATIONS = []


def mutation(name, field):
    def deco(fn):
        MUTATIONS.append((name, fn, field))
        return fn
    return deco


REQUIRED = ("schema", "design_id", "patient", "proportions", "radii_mm", "platform_z_mm", "axes", "pivot", "anchors",
            "rom_deg", "poses", "checks", "cables", "sensors", "collision")
for key in REQUIRED:
    mutation(f"drop-{key}", key)(lambda d, key=key: (d.pop(key), d)[1])


def _set(path, value):
    def fn(d):
        obj = d
        for p in path[:-1]:
            obj = obj[p]
        obj[path[-1]] = value(obj[path[-1]]) if callable(value) else value
        return d
    return fn


NUMERIC_PATHS = {
    "platform_z_mm": ("platform_z_mm",),
    "height_mm": ("patient", "height_mm"),
    "radius_robot_platform": ("radii_mm", "robot_platform"),
    "radius_robot_base": ("radii_mm", "robot_base"),
    "radius_sensor_module": ("radii_mm", "sensor_module"),
    "foot_length": ("proportions", "foot_length_mm"),
    "anchor1_platform_x": ("anchors", 0, "platform", 0),
    "anchor2_base_y": ("anchors", 1, "base", 1),
    "tc_omega_x": ("axes", "talocrural", "omega", 0),
    "pivot_platform_x": ("pivot", "platform", 0),
    "rom_tc_lo": ("rom_deg", "talocrural", 0),
    "pose0_length": ("poses", 0, "cable_length_mm", 0),
}
FIELD_OF = {"platform_z_mm": "platform_z_mm", "height_mm": "height_mm", "radius_robot_platform": "robot_platform",
            "radius_robot_base": "robot_base", "radius_sensor_module": "sensor_module", "foot_length": "foot_length_mm",
            "anchor1_platform_x": "anchors", "anchor2_base_y": "anchors", "tc_omega_x": "talocrural",
            "pivot_platform_x": "pivot", "rom_tc_lo": "rom_deg", "pose0_length": "poses"}
BAD_VALUES = {"nan": "NaN", "inf": "Infinity", "neginf": "-Infinity", "huge": HUGE, "str": '"12"', "null": "null",
              "list": "[1]", "e300": "-1e300"}  # e300: finite, but its square overflows (a warning line, once)
# raw JSON text tokens need a textual substitution: mark the slot with a sentinel, dump, then replace
SENTINEL = "__designtool_corpus_slot__"
for pname, path in NUMERIC_PATHS.items():
    for vname, token in BAD_VALUES.items():
        mutation(f"{pname}={vname}", FIELD_OF[pname])(
            lambda d, path=path, token=token: (_set(path, SENTINEL)(d), token))

mutation("radius_robot_platform=0", "robot_platform")(_set(("radii_mm", "robot_platform"), 0.0))
mutation("radius_robot_platform=-5", "robot_platform")(_set(("radii_mm", "robot_platform"), -5.0))
mutation("radius_robot_base=0", "robot_base")(_set(("radii_mm", "robot_base"), 0.0))
mutation("radius_sensor_module=0", "sensor_module")(_set(("radii_mm", "sensor_module"), 0.0))
mutation("platform_z=0", "platform_z_mm")(_set(("platform_z_mm",), 0.0))
mutation("platform_z=+50", "platform_z_mm")(_set(("platform_z_mm",), 50.0))
mutation("height=-1", "height_mm")(_set(("patient", "height_mm"), -1.0))
mutation("tc_omega=0", "talocrural")(_set(("axes", "talocrural", "omega"), [0.0, 0.0, 0.0]))
mutation("tc_omega_not_unit", "talocrural")(_set(("axes", "talocrural", "omega"), lambda w: [2 * x for x in w]))
mutation("tc_pitched", "talocrural")(_set(("axes", "talocrural", "nu"), lambda v: [v[0] + 5, v[1] + 5, v[2] + 5]))
mutation("axes_parallel", "axes")(lambda d: (d["axes"].__setitem__("subtalar", copy.deepcopy(d["axes"]["talocrural"])), d)[1])
mutation("tc_omega_short", "talocrural")(_set(("axes", "talocrural", "omega"), [0.0, 1.0]))
mutation("cables_all_1", "cable")(lambda d: ([a.__setitem__("cable", 1) for a in d["anchors"]], d)[1])
mutation("cable_5", "cable")(_set(("anchors", 3, "cable"), 5))
mutation("cable_0", "cable")(_set(("anchors", 0, "cable"), 0))
mutation("cable_true", "cable")(_set(("anchors", 0, "cable"), True))
mutation("anchors_3", "anchors")(lambda d: (d["anchors"].pop(), d)[1])
mutation("anchors_5", "anchors")(lambda d: (d["anchors"].append(copy.deepcopy(d["anchors"][0])), d)[1])
mutation("anchors_empty", "anchors")(_set(("anchors",), []))
mutation("base_anchors_in_platform_plane", "anchors")(
    lambda d: ([a["base"].__setitem__(2, d["platform_z_mm"]) for a in d["anchors"]], d)[1])
mutation("anchor_off_circle", "anchors")(_set(("anchors", 0, "platform", 0), lambda x: x + 20.0))
mutation("anchor_base_off_circle", "anchors")(_set(("anchors", 2, "base", 1), lambda x: x - 15.0))
mutation("anchor_short", "anchors")(_set(("anchors", 0, "platform"), [1.0, 2.0]))
mutation("rom_reversed", "rom_deg")(_set(("rom_deg", "talocrural"), [20.0, -20.0]))
mutation("rom_empty", "rom_deg")(_set(("rom_deg", "talocrural"), [5.0, 5.0]))
mutation("rom_200", "rom_deg")(_set(("rom_deg", "subtalar"), [-200.0, 15.0]))
mutation("rom_one", "rom_deg")(_set(("rom_deg", "subtalar"), [15.0]))
mutation("id_newline", "design_id")(lambda d: (d.__setitem__("design_id", d["design_id"] + "\n"), d)[1])
mutation("id_space", "design_id")(lambda d: (d.__setitem__("design_id", d["design_id"] + " "), d)[1])
mutation("id_upper", "design_id")(lambda d: (d.__setitem__("design_id", d["design_id"].upper()), d)[1])
mutation("id_path", "design_id")(_set(("design_id",), "../../etc/x"))
mutation("id_empty", "design_id")(_set(("design_id",), ""))
mutation("id_other", "design_id")(_set(("design_id",), "0123456789ab"))
mutation("edited_height", "design_id")(_set(("patient", "height_mm"), 1700.0))
mutation("edited_rom", "design_id")(_set(("rom_deg", "talocrural"), [-20.0, 21.0]))
mutation("schema_other", "schema")(_set(("schema",), "designtool.design/99"))
mutation("side_bogus", "side")(_set(("patient", "side"), "sideways"))
mutation("top_list", "manifest")(lambda d: [d])
mutation("patient_list", "patient")(_set(("patient",), [1, 2]))
mutation("deep", "manifest")(lambda d: b'{"schema": ' + b"[" * 100000 + b"]" * 100000 + b"}")
mutation("deep_value", "manifest")(lambda d: (_set(("platform_z_mm",), SENTINEL)(d), "[" * 5000 + "]" * 5000))
# a measured foot written into a manifest whose id was made without it (issue 13's id inputs)
mutation("sized_edited", "design_id")(lambda d: (d["inputs"].update(foot_mm=[270.0, 96.4]), d)[1])
mutation("latin1", "manifest")(lambda d: json.dumps(d).replace('"right"', '"r\u00e9ight"').encode("latin-1"))
mutation("bom", "manifest")(lambda d: b"\xef\xbb\xbf" + json.dumps(d).encode())
mutation("truncated", "manifest")(lambda d: json.dumps(d).encode()[:200])
mutation("empty", "manifest")(lambda d: b"")
mutation("nul_bytes", "manifest")(lambda d: b"\x00" * 64)
# a check flipped to failed: a forged derived field (issue 24: refused, exit 2; real failing designs: {d:rom90})
mutation("checks_failing", "checks[5].passed")(
    lambda d: ([c.update(passed=False) for c in d["checks"] if c["name"] == "stroke_within_limits"], d)[1])

MANIFEST_COMMANDS = {
    "build": lambda m: ["build", "--design", m, "--out", "{tmp}/o", "--no-slice"],
    "simulate": lambda m: ["simulate", "--design", m, "--grid", "2", "--mjcf-out", "{tmp}/m.xml"],
    "statics": lambda m: ["statics", "--mechanism", m, "--samples", "3", "--json"],
}
# every mutation through build; the ones that reach analysis code also through simulate and statics
SIM_STATICS_SUBSET = ("drop-proportions", "drop-anchors", "platform_z_mm=nan", "anchor1_platform_x=nan",
                      "radius_robot_platform=inf", "radius_robot_platform=0", "tc_omega=0", "axes_parallel",
                      "cables_all_1", "rom_reversed", "rom_empty", "id_newline", "edited_height", "deep",
                      "height_mm=huge", "latin1", "base_anchors_in_platform_plane", "platform_z=+50",
                      "tc_omega_x=nan", "pose0_length=inf")
OPTION_OF = {"build": "design", "simulate": "design", "statics": "mechanism"}
for name, fn, field in MUTATIONS:
    exp = "0|2" if name == "bom" else 2
    for cmd in ("build", "simulate", "statics"):
        if cmd == "build" or name in SIM_STATICS_SUBSET:
            # a fault of the whole file (encoding, depth, syntax) names the option that gave the file
            f = OPTION_OF[cmd] if field == "manifest" else field
            case(f"{cmd}-m-{name}", "files", MANIFEST_COMMANDS[cmd](f"{{m:{name}}}"), exp, f)
case("build-m-edited-allowed", "files", ["build", "--design", "{m:edited_rom}", "--allow-edited", "--out", "{tmp}/o",
                                         "--no-slice"], 0, "")
case("build-m-checks-failing-forced", "files", ["build", "--design", "{m:checks_failing}", "--force", "--out", "{tmp}/o",
                                                "--no-slice"], 2, "checks[5].passed")  # --force forces a real failure only
case("build-valid", "files", ["build", "--design", "{valid}", "--out", "{tmp}/o", "--no-slice"], 0, "")

# ------------------------------------------------------------------------------------------------
# numeric edges
# ------------------------------------------------------------------------------------------------
for h in (1000, 1100, 1200, 1300, 1390, 1400, 1500):
    # built, or refused naming the stature (parts cannot be made) or the design check it fails
    case(f"edge-build-height-{h}", "edges", ["build", "--height-mm", str(h), "--out", "{tmp}/o", "--no-slice"], "0|1|2",
         "height_mm|fails its checks")
for h in (2300, 2400):  # built since the 150 mm stroke budget (a full build: DESIGNTOOL_SLOW_TESTS=1); refused under 100 mm
    case(f"edge-build-height-{h}", "edges", ["build", "--height-mm", str(h), "--out", "{tmp}/o", "--no-slice"], 0, "")
    case(f"edge-build-height-{h}-stroke-100", "edges", ["build", "--height-mm", str(h), "--max-stroke-mm", "100", "--out",
                                                        "{tmp}/o", "--no-slice"], 1, "stroke_within_limits")
for d in (0.1, 0.03, 0.01, 3e-3, 1e-3):
    case(f"edge-design-near-parallel-{d:g}", "edges", ["design", "--axes", f"{{f:near_parallel_{d:g}}}", "--json"],
         "1|2", "axes")
    FIXTURES[f"near_parallel_{d:g}"] = json.dumps({
        "side": "right", "talocrural": {"point": [0.0, 0.0, -108.0], "direction": [0.0, 1.0, 0.0]},
        "subtalar": {"point": [3.0, 0.0, -111.0], "direction": [0.0, math.cos(d), math.sin(d)]}}).encode()
for v in ("5e-324", "1e-300", "1e300"):
    case(f"edge-statics-mass-{v}", "edges", ["statics", *S, "--mass-kg", v, "--json"], "0|2", "mass_kg")
    case(f"edge-statics-pulley-{v}", "edges", ["statics", *S, "--pulley-mm", v, "--json"], "0|2", "pulley_mm")
case("edge-statics-tmin-eq-tmax", "edges", ["statics", *S, "--t-min-n", "10", "--t-max-n", "10", "--json"], "0|2", "t_m")
case("edge-statics-tmin-0", "edges", ["statics", *S, "--t-min-n", "0", "--json"], "0|2", "t_min")
for n in ("0", "1e-12", "9.999"):
    case(f"edge-meter-noise-{n}", "edges", ["meter", "--noise-mm", n, "--seed", "2", "--json"], "0|2", "noise_mm")
case("edge-meter-samples-min", "edges", ["meter", "--samples", "3", "--json"], "0|2", "samples")
for p in ("1e-9", "99.9999999"):
    case(f"edge-ankle-percentile-{p}", "edges", ["ankle", "--sex", "male", "--percentile", p, "--json"], "0|2",
         "percentile")
for a in (["0", "0", "0", "0"], ["90", "90", "90", "90"], ["-90", "0", "0", "0"], ["1e-9", "0", "45", "0"]):
    # a design that fails its checks is still a design (exit 0); impossible axes are bad input (exit 2)
    case(f"edge-design-angles-{'_'.join(a)}", "edges", ["design", "--angles", *a, "--json"], "0|2", "axes")
case("edge-design-pose-at-rom-edge", "edges", ["design", "--pose", "20", "15", "--json"], 0, "")
case("edge-design-clearance-100", "edges", ["design", "--clearance-mm", "100", "--json"], "0|1|2", "clearance")
case("edge-simulate-grid-50", "edges", ["simulate", "--design", "{valid}", "--grid", "3", "--json"], 0, "")


# ------------------------------------------------------------------------------------------------
# fixture builders
# ------------------------------------------------------------------------------------------------
def make_special(name, path):
    if name == "symlink_to_file":
        target = path + ".target"
        with open(target, "w") as fh:
            fh.write("precious\n")
        os.symlink(os.path.basename(target), path)
    elif name == "symlink_loop":
        os.symlink(os.path.basename(path), path)
    elif name == "device_full":
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 7))
    elif name == "dir":
        os.mkdir(path)
    elif name == "fifo":
        os.mkfifo(path)
    else:
        raise KeyError(name)


def mutate_manifest(doc, name):
    """Bytes of the valid manifest ``doc`` with mutation ``name``."""
    for n, fn, _ in MUTATIONS:
        if n == name:
            out = fn(copy.deepcopy(doc))
            if isinstance(out, bytes):
                return out
            if isinstance(out, tuple):
                d, token = out
                return json.dumps(d, indent=1).replace(f'"{SENTINEL}"', token).encode()
            return json.dumps(out, indent=1).encode()
    raise KeyError(name)
