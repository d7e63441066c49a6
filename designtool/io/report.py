"""Every human-readable table designtool prints: ankle model, design summary, Turmell-Meter,
statics, MuJoCo validation and build. Functions return text; only the CLI prints it."""
from __future__ import annotations

import numpy as np

# The checks table: id -> (plain-language name, unit, how the value must compare with the limit).
# Directions from designtool.design.build_design / load_checks. The app (ui/texts.py) and the CLI
# print these same words.
CHECK_TEXT = {
    "force_closure": ("cables can hold any joint moment", "share of ROM", ">="),
    "equal_neutral_lengths": ("four cables equally long at rest", "mm spread", "<"),
    "no_singularity": ("no pose where a joint goes slack", "poses", "<="),
    "clearance": ("cables clear of the leg", "mm", ">="),
    "coronal_arc_covers_rom": ("ankle can turn through the ROM", "deg", ">="),
    "stroke_within_limits": ("cable travel within the actuators' stroke", "mm", "<="),
    "therapy_envelope": ("cable tension for the therapy torques", "N", "<="),
    "cable_strength": ("cable strong enough", "N", ">="),
    "foot_length_in_slider": ("foot fits the platform slider", "mm", "<="),
    "motor_capacity": ("the chosen motor's peak torque", "N m", "<="),
}

# Motion program checks (designtool.mechanism.program._checks): id -> (in words, unit, direction)
PROGRAM_CHECK_TEXT = {
    "inside_rom": ("every pose inside the design's range of motion", "deg beyond the ROM", "<="),
    "motor_speed": ("motor fast enough", "rpm", "<="),
    "motor_torque": ("motor torque within its peak rating", "N m", "<="),
    "tension_bounds": ("cable tensions within the cable limit", "N", "<="),
    "joint_reaction": ("ankle joint reaction force", "N", "<="),
    "drum_capacity": ("cable length within the drum's range", "mm beyond the drum", "<="),
}


def check_line(c, table) -> str:
    """One check in words for the terminal: 'pass  therapy_envelope  cable tension for the therapy torques:
    147.6 N (must be <= 150)'; the id stays for grep and scripts."""
    plain, unit, direction = table.get(c.name, (c.name.replace("_", " "), "", ""))
    must = f"must be {direction} {c.limit:.4g}" if direction else f"limit {c.limit:.4g}"
    return f"{'pass' if c.passed else 'FAIL'}  {c.name}  {plain}: {c.value:.4g}{' ' + unit if unit else ''} ({must})"


def _fmt(v, nd=3):
    return "(" + ", ".join(f"{x:.{nd}f}" for x in np.asarray(v, float)) + ")"


def ankle_text(m):
    """The ankle model: axes, reference points and the Turmell-Meter at the neutral pose."""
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


def design_text(d):
    """Summary of a :class:`~designtool.design.Design`: pivot, radii, anchors, cables, collision, checks."""
    L, p = d.layout, d.model.patient
    pa, ba = L.anchor_angles_deg("origin")
    pp, _ = L.anchor_angles_deg("pivot")
    stroke = d.max_lengths_mm - d.min_lengths_mm
    lines = [f"Design {d.design_id}  H = {p.height_mm:.1f} mm  {p.side}  axes = {p.axes_source}",
             f"  pivot (base) = ({L.pivot_base[0]:.2f}, {L.pivot_base[1]:.2f}) mm, "
             f"common perpendicular {L.common_perpendicular_length_mm:.2f} mm, "
             f"gamma12 = {np.degrees(L.gamma12_rad):.2f} deg",
             f"  robot radii: platform {L.robot_platform_radius_mm:.2f} mm, base {L.robot_base_radius_mm:.2f} mm,"
             f" platform plane z = {L.platform_z_mm:.2f} mm",
             "  cable  platform angle  base angle  (about pivot)     neutral   min      max      stroke [mm]"]
    for i in range(4):
        lines.append(f"  {i + 1}      {pa[i]:8.2f}       {ba[i]:8.2f}    "
                     f"({pp[i]:8.2f})      {d.neutral_lengths_mm[i]:7.2f}  "
                     f"{d.min_lengths_mm[i]:7.2f}  {d.max_lengths_mm[i]:7.2f}  {stroke[i]:6.2f}")
    lines.append(f"  coronal arc {d.coronal.arc_deg:.1f} deg, min clearance {d.clearance.min_clearance_mm:.1f} mm")
    for c in d.checks:
        lines.append("  " + check_line(c, CHECK_TEXT))
    lines += ["", actuation_text(d.actuation)]
    return "\n".join(lines)


def actuation_text(act):
    """Loads, therapy envelope, per-cable actuator figures, cable choice and stiffness of a design."""
    return _actuation_doc_text(act.to_json())


def _actuation_doc_text(doc):
    ld, st, env = doc["load"], doc["settings"], doc["envelope"]
    w = env["where"]
    tq = ld["therapy_torque_nm"]
    lines = [f"Loads: body {ld['body_mass_kg']:.1f} kg ({ld['body_mass_source']}), foot {ld['foot_mass_kg']:.3f} kg at "
             f"{_fmt(ld['com_mm_neutral'], 1)} mm, posture {ld['posture']} (gravity {_fmt(ld['gravity_dir'], 2)}); "
             f"therapy envelope |tau_TC| <= {tq['talocrural']:g}, |tau_ST| <= {tq['subtalar']:g} N*m",
             f"  required peak tension {_num(env['required_peak_tension_n'], '.1f')} N (t_max {env['t_max_n']:g} N) at TC "
             f"{w['pose_deg']['talocrural']:.1f} / ST {w['pose_deg']['subtalar']:.1f} deg, corner "
             f"({w['corner_nm']['talocrural']:+g}, {w['corner_nm']['subtalar']:+g}) N*m, cable {w['cable'] or '-'}; "
             f"envelope held on {100 * env['held_share']:.1f} % of the ROM",
             f"Actuators: pulley {st['pulley_mm']:g} mm, joint speed {st['joint_speed_deg_s']:g} deg/s, sheath "
             f"mu {st['sheath_friction']:g} x wrap {st['sheath_wrap_deg']:g} deg (capstan x{st['capstan_factor']:.3f})",
             "  cable  peak T [N]  RMS T [N]  motor torque peak/RMS [N*m]  speed [rpm]  power [W]  stroke [mm]  drum turns"]
    for c in doc["cables"]:
        lines.append(f"  {c['cable']}      {_num(c['peak_tension_n'], '8.1f')}   {_num(c['rms_tension_n'], '8.1f')}   "
                     f"{_num(c['motor_torque_peak_nm'], '7.3f')} / {_num(c['motor_torque_rms_nm'], '6.3f')}"
                     f"            {c['motor_speed_peak_rpm']:7.1f}     {_num(c['power_peak_w'], '6.2f')}     "
                     f"{c['stroke_mm']:7.1f}      {c['drum_turns']:5.2f}")
    lines.append(f"  all motors together: peak {_num(doc['total_power_peak_w'], '.2f')} W")
    ch = doc["cable_choice"]
    cab = ch["cable"]
    name = (f"{cab['name']} ({cab['material']}, {cab['diameter_mm']:.2f} mm, breaking {cab['breaking_strength_n']:.0f} N)"
            if cab else "none of the table")
    lines.append(f"Cable: {name} "
                 f"against {ch['required_breaking_strength_n']:.0f} N needed (safety factor {st['safety_factor']:g}): "
                 f"{'pass' if ch['passed'] else 'FAIL'}")
    bend = doc.get("cable_bend")
    if bend:  # not a design check: an open limitation while it fails (docs/actuation.md section 4)
        lim = "no maker's figure" if bend["limit"] is None or bend["limit"] != bend["limit"] else f"the maker's {bend['limit']:g}"
        lines.append(f"Cable bend on the drum: D/d {bend['value']:.1f} against {lim}: "
                     f"{'pass' if bend['passed'] else 'FAIL (open limitation, not a design check)'}")
    lines += _motor_lines(doc.get("motor_choice"))
    k = doc["stiffness_neutral"]
    kt = np.asarray(k["total_nm_rad"], float)
    kg = np.asarray(k["geometric_nm_rad"], float)
    if np.all(np.isfinite(kt)):
        lines.append(f"Stiffness at neutral, pretension {k['pretension_n']:g} N: K_TC {kt[0, 0]:.1f}, K_ST {kt[1, 1]:.1f}, "
                     f"coupling {kt[0, 1]:.1f} N*m/rad (geometric part {kg[0, 0]:.2f} / {kg[1, 1]:.2f}: what pretension adds)")
    else:
        lines.append(f"Stiffness at neutral, pretension {k['pretension_n']:g} N: - (no cable chosen, or the weight "
                     "cannot be held at neutral)")
    return "\n".join(lines)


def _motor_lines(mc):
    """The motor choice of the actuation document (docs/actuation.md); nothing for a document without one."""
    if not mc:
        return []
    r = mc["required"]
    need = f"RMS {r['torque_rms_nm']:.3f} N*m, peak {r['torque_peak_nm']:.3f} N*m, {r['speed_peak_rpm']:.1f} rpm"
    if not mc["passed"]:
        return [f"Motor: none of the catalogue fits {need}"]
    m, g, s = mc["motor"], mc["margins"], mc["supply"]
    return [f"Motor: 4 x {m['model']} ({m['maker']}, {m['mass_g']:g} g) for {need}: rated / RMS x{g['rated_over_rms']:.2f}, "
            f"peak limit ({g['peak_limit']}) / peak x{g['peak_limit_over_peak']:.2f}, {g['speed_at_peak_rpm']:.1f} rpm at "
            "the peak torque",
            f"  driver: {mc['driver']}; supply {s['voltage_v']:g} V, electrical peak {s['electrical_peak_w']:.1f} W, "
            f"rated >= {s['rated_w']:.0f} W (x{s['margin']:g})"]


def meter_text(model, settings, ids, errs):
    """Turmell-Meter simulation: true and identified axes with their errors and measured ROM."""
    f = lambda v: "(" + ", ".join(f"{x:9.4f}" for x in v) + ")"  # noqa: E731
    lines = [f"Turmell-Meter simulation  H = {model.patient.height_mm:.1f} mm  {model.patient.side}  "
             f"samples = {settings['samples']}  noise = {settings['noise_mm']} mm  seed = {settings['seed']}"]
    for joint in ("talocrural", "subtalar"):
        t = model.tc if joint == "talocrural" else model.st
        lines.append(f"\n{joint}\n  true        omega {f(t.omega)}  nu {f(t.nu)}")
        for m, i in ids.items():
            ax = getattr(i, joint)
            e = errs[m][joint]
            lo, hi = i.rom_deg[joint]
            lines.append(f"  {m:10s}  omega {f(ax.omega)}  nu {f(ax.nu)}  err {e['direction_deg']:.4f} deg, "
                         f"{e['line_mm']:.3f} mm  ROM [{lo:.2f}, {hi:.2f}] deg")
    sig = ids["rigid"].signature
    lines.append(f"\nsignature (rigid): common perpendicular {sig.length_mm:.2f} mm, angle between axes "
                 f"{sig.angle_between_deg:.2f} deg")
    return "\n".join(lines)


def meter_recording_text(doc):
    """The axes of a meter recording (``designtool meter --recording``), its samples and the FSR report."""
    f = lambda v: "(" + ", ".join(f"{x:9.4f}" for x in v) + ")"  # noqa: E731
    ident = doc["identified"]
    lines = [f"Turmell-Meter recording {doc['recording']}  design {doc['design_id']}  method {ident['method']}  samples "
             + ", ".join(f"{k} {v}" for k, v in doc["samples"].items())]
    for joint in ("talocrural", "subtalar"):
        ax = ident[joint]
        lo, hi = ident["rom_deg"][joint]
        lines.append(f"{joint:11s} omega {f(ax['omega'])}  point {f(ax['point'])} mm  ROM [{lo:.2f}, {hi:.2f}] deg")
    sig = ident["signature"]
    lines.append(f"signature: common perpendicular {sig['length_mm']:.2f} mm, angle between axes {sig['angle_between_deg']:.2f} deg")
    if doc.get("fsr"):
        for phase, d in doc["fsr"].items():
            lines.append(f"FSR {phase}: " + "; ".join(f"{k} share {v['load_share_mean'] * 100:.0f} %, contact lost "
                                                     f"{v['contact_lost_samples']} of {v['samples']}" for k, v in d.items()))
    return "\n".join(lines)


def _num(v, spec):
    """``v`` formatted, or "-" (padded to the width of ``spec``) for a value that does not exist."""
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        w = spec.split(".")[0]
        return "-".rjust(int(w) if w.isdigit() else 1)
    return format(v, spec)


def statics_text(doc):
    """Motion modes of a statics document: length changes, peak tension, joint force, power, force
    closure and feasible samples; the CABLEankle comparison with the paper; a design's actuation."""
    g = doc["geometry"]
    lines = [f"Statics of {doc['mechanism']}" + (f" (reconstructed geometry, preset {g.get('preset')})"
                                                 if g.get("reconstructed") else ""),
             "mode   length change [mm]                 max T [N]  max joint force [N]  max power [W]  "
             "held/samples  force-closed (neutral)"]
    for m in doc["modes"]:
        x = m["maxima"]
        n = x["feasible_samples"] + x["infeasible_samples"]
        fc = x.get("force_closed_share")
        lines.append(f"{m['mode']:6s} " + " ".join(f"{v:7.2f}" for v in x["length_change_mm"])
                     + f"   {_num(x['max_tension_n'], '8.2f')}  {_num(x['max_joint_force_n'], '14.2f')}  "
                     f"{_num(x['max_total_power_w'], '13.4f')}  {x['feasible_samples']:5d}/{n:<5d}  "
                     f"{_num(None if fc is None else 100 * fc, '5.1f')} % ({'yes' if x.get('force_closed_at_neutral') else 'no'})")
    lines.append("maxima over the samples where a tension distribution exists; '-' where none does "
                 f"({doc.get('infeasible_samples', 0)} infeasible samples)")
    p = doc["power"]
    lines.append(f"battery: {_num(p['battery_hours_at_mean'], '.1f')} h at the mean power, "
                 f"{_num(p['battery_hours_at_peak'], '.1f')} h at the peak")
    c = doc.get("comparison")
    if c:
        ours, paper = c["this_geometry"], c["paper"]
        lines += ["", f"CABLEankle paper vs this geometry ({c['note']})",
                  f"  {'quantity':28s} {'paper':>8s} {'here':>8s}"]
        for k, label in (("max_length_change_mm", "largest length change [mm]"),
                         ("min_length_change_mm", "inversion length change [mm]"),
                         ("max_tension_n", "max tension [N]"), ("max_ankle_load_n", "max ankle load [N]"),
                         ("max_total_power_w", "max total power [W]")):
            lines.append(f"  {label:28s} {paper[k]:8.1f} {_num(ours.get(k), '8.1f')}")
    if doc.get("actuation"):
        lines += ["", _actuation_doc_text(doc["actuation"])]
    return "\n".join(lines)


def simulate_text(v):
    """MuJoCo static validation, pose by pose (and corner by corner under a therapy envelope)."""
    load = "" if v.therapy_torque_nm is None else (f", therapy envelope |tau_TC| <= {v.therapy_torque_nm[0]:g}, "
                                                   f"|tau_ST| <= {v.therapy_torque_nm[1]:g} N*m at every corner")
    lines = [f"MuJoCo static validation of design {v.design_id} ({v.posture}, {v.grid} x {v.grid} poses, foot "
             f"{v.foot_mass_kg:.3f} kg{load})",
             "  TC [deg]  ST [deg]  corner [N*m]   settled TC   settled ST   error [deg]  tendon forces [N]"
             "         planned [N]               settle [s]"]
    for p in v.poses:
        lines.append(f"  {p.target_deg[0]:8.2f}  {p.target_deg[1]:8.2f}  {p.corner_nm[0]:+5.1f} {p.corner_nm[1]:+5.1f}  "
                     f"{p.settled_deg[0]:10.3f}   {p.settled_deg[1]:10.3f}   {p.error_deg:11.4f}  "
                     + " ".join(f"{f:5.1f}" for f in p.tendon_force_n) + "   "
                     + " ".join(f"{f:5.1f}" for f in p.planned_tension_n) + f"   {p.settle_time_s:8.3f}")
    lines.append("PASS" if v.passed else f"FAIL: {v.reason}")
    return "\n".join(lines)


def build_text(path, manifest):
    """The files of a build folder with their mass, checks and slicer figures."""
    lines = [f"design {manifest['design_id']}: {len(manifest['parts'])} files in {path}"]
    for q in manifest["parts"]:
        s = q["slicer"] or {}
        sl = f"  {s.get('print_time', '')}, {s.get('filament_g', 0):.0f} g" if s.get("ok") else ""
        lines.append(f"  {q['file']:44s} x{q['quantity']}  {q['mass_g']:7.1f} g  "
                     f"{'ok' if q['checks']['passed'] else 'FAIL'}{sl}")
    b = manifest.get("build", {})
    t = b.get("totals") or {}
    if t.get("sliced"):
        s = int(t["print_time_s"])
        lines.append(f"print totals: {s // 3600} h {s % 3600 // 60:02d} min, {t['filament_g']:.0f} g, "
                     f"{t['cost']:.2f} {t['currency']} at {t['price_per_kg']:g} {t['currency']}/kg ({b['plates']} plates)")
    for c in b.get("checks", []):
        lines.append(f"{c['name']}: {c['value']:.2f} (limit {c['limit']:g}) {'ok' if c['passed'] else 'FAIL'} - {c['detail']}")
    for cfg, a in (b.get("assembly_checks") or {}).items():
        ok = [c for c in a["checks"] if c["passed"]]
        bad = [c for c in a["checks"] if not c["passed"]]
        lines.append(f"assembly ({cfg} rings): {len(ok)} of {len(a['checks'])} checks pass"
                     + "".join(f"; FAIL {c['name']}: {c['detail']}" for c in bad))
        m = a["with_turmell_meter"]
        lines.append(f"  with the Turmell-Meter mounted: {'clear' if m['passed'] else m['detail']}")
    return "\n".join(lines)


def batch_text(results):
    """One line per batch row (patient, design, status, checks, PLA mass, peak tension) and the totals."""
    lines = [f"{'patient':24s} {'design':13s} {'checks':7s} {'PLA [g]':>8s} {'peak T [N]':>10s}  status"]
    for r in results:
        n_ok = r.get("checks_passed")
        n_bad = len([c for c in (r.get("checks_failed") or "").split(";") if c])
        checks = "" if n_ok is None else f"{n_ok}/{n_ok + n_bad}"
        mass = "" if r.get("pla_mass_g") is None else f"{r['pla_mass_g']:.1f}"
        peak = "" if r.get("peak_tension_n") is None else f"{r['peak_tension_n']:.2f}"
        lines.append(f"{r['patient_id']:24s} {r['design_id'] or '-':13s} {checks:7s} {mass:>8s} {peak:>10s}  {r['status']}"
                     + (f"  ({r['error']})" if r["error"] else ""))
    failed = [r for r in results if "FAILED" in r["status"] or r["status"] == "invalid"]
    lines.append(f"{len(results) - len(failed)} ok, {len(failed)} failed")
    return "\n".join(lines)


def _shares_line(d, key="fitted_share"):
    return ", ".join(f"{k} {v[key]:.3f} (n {v['n']})" for k, v in d.items() if v[key] is not None)


def accommodation_text(doc):
    """One size against a sampled population (``designtool accommodation``)."""
    s = doc["size"]
    g = doc["grid"]
    lines = [f"Size {s['label']}: robot radii {s['robot_platform_radius_mm']:.1f} / {s['robot_base_radius_mm']:.1f} mm, "
             f"slider {s['foot_length_min_mm']:.1f}..{s['foot_length_max_mm']:.1f} mm, ring step {s['anchor_step_deg']:g} deg",
             f"  population {doc['population']['name']}: {doc['samples']} patients, seed {doc['seed']}, "
             f"ROM grid {g['n']} x {g['n']}",
             f"  fits {doc['share']:.4f} +/- {doc['share_error']:.4f} (Monte Carlo standard error)",
             "  failing each check (share of all patients):"]
    lines += [f"    {k:<24} {v:.4f}" for k, v in doc["failure_shares"].items()]
    lines.append(f"  by sex: {_shares_line(doc['by_sex'])}")
    lines.append("  by stature band: " + ", ".join(f"{b['lo_mm']:.0f}-{b['hi_mm']:.0f} {b['fitted_share']:.2f} (n {b['n']})"
                                                for b in doc["by_stature_band"]))
    return "\n".join(lines)


def sizes_text(doc):
    """The chosen size set (``designtool sizes``)."""
    g = doc["grid"]
    head = "reached" if doc["reached"] else "NOT reached"
    lines = [f"Sizes for {doc['population']['name']}: target {doc['target']:g} {head}; fitted {doc['share']:.4f} "
             f"+/- {doc['share_error']:.4f} with {len(doc['sizes'])} size(s) ({doc['samples']} patients, seed "
             f"{doc['seed']}, ROM grid {g['n']} x {g['n']})",
             "  size  H_s [mm]  robot platform / base [mm]  slider [mm]        alone fits"]
    for s in doc["sizes"]:
        lines.append(f"  {s['label']:<5} {s['design_height_mm']:8.0f}  {s['robot_platform_radius_mm']:8.1f} / "
                     f"{s['robot_base_radius_mm']:6.1f}          {s['foot_length_min_mm']:6.1f}..{s['foot_length_max_mm']:6.1f}"
                     f"   {s['share']:.4f}")
    lines.append("  best share by number of sizes: " + ", ".join(f"{b['sizes']}: {b['share']:.4f}"
                                                             for b in doc["best_by_count"]))
    o = doc["outside"]
    lines.append(f"  outside {o['share']:.4f}; by check (nearest size): "
                 + ", ".join(f"{k} {v:.4f}" for k, v in o["outside_by_check"].items() if v > 0))
    lines.append(f"  fitted by sex: {_shares_line(o['by_sex'])}")
    lines.append("  fitted by stature band: " + ", ".join(f"{b['lo_mm']:.0f}-{b['hi_mm']:.0f} {b['fitted_share']:.2f}"
                                                       for b in o["by_stature_band"]))
    return "\n".join(lines)


def size_table_text(doc):
    """The size table of a size set as Markdown (setup sheets of ``sizes --out``)."""
    lines = ["| size | H_s [mm] | robot platform [mm] | robot base [mm] | slider [mm] | ring step [deg] | fits alone |",
             "|---|---|---|---|---|---|---|"]
    for s in doc["sizes"]:
        lines.append(f"| {s['label']} | {s['design_height_mm']:.0f} | {s['robot_platform_radius_mm']:.1f} | "
                     f"{s['robot_base_radius_mm']:.1f} | {s['foot_length_min_mm']:.1f}..{s['foot_length_max_mm']:.1f} | "
                     f"{s['anchor_step_deg']:g} | {s['share']:.3f} |")
    lines.append(f"\nTogether: {doc['share']:.3f} of {doc['population']['name']} ({doc['samples']} virtual patients, "
                 f"seed {doc['seed']}, ROM grid {doc['grid']['n']} x {doc['grid']['n']}).")
    return "\n".join(lines)


def program_text(prog, design_id):
    """A motion program: its length, motor and named checks (docs/actuation.md)."""
    s, spec = prog.summary(), prog.spec
    lines = [f"program {spec.exercise} x {spec.reps} on design {design_id} ({prog.motor_name}): "
             f"{s['duration_s']:.2f} s, {s['samples']} samples at {spec.rate_hz:g} Hz"]
    lines += ["  " + check_line(c, PROGRAM_CHECK_TEXT) for c in prog.checks]
    return "\n".join(lines)


def dynamic_text(doc, program_file):
    """The dynamic MuJoCo run of a program (``DynamicRun.to_json``)."""
    e, p = doc["tracking_error_deg"], doc["peak_tension_n"]
    return (f"dynamic run of {program_file} on design {doc['design_id']} ({doc['motor']}): {doc['duration_s']:.2f} s\n"
            f"  tracking error RMS {e['rms']:.4f} deg, max {e['max']:.4f} deg\n"
            f"  peak tension simulated {', '.join(f'{v:.1f}' for v in p['simulated'])} N against static "
            f"{', '.join(f'{v:.1f}' for v in p['static'])} N\n"
            f"  motors {'SATURATE' if doc['saturated'] else 'do not saturate'} (limit {doc['force_limit_n']:.0f} N per cable)"
            + "".join(f"\n  UNSTABLE: MuJoCo: {w}" for w in doc.get("mujoco_warnings", ())))


def optimize_text(doc):
    """The heuristic design and the optimum side by side (the ``optimize`` section, docs/optimize.md)."""
    h, o = doc["heuristic"], doc["optimum"]
    num = lambda v, f: "-" if v is None else format(v, f)  # noqa: E731
    rows = [("verdict", "passes" if h["passed"] else "fails " + ", ".join(h["failed_checks"]),
             "passes" if o["passed"] else "fails " + ", ".join(o["failed_checks"])),
            ("required peak tension [N]", num(h["required_peak_tension_n"], ".1f"), num(o["required_peak_tension_n"], ".1f")),
            (f"margin to t_max {h['t_max_n']:g} N [N]", num(h["margin_n"], ".1f"), num(o["margin_n"], ".1f")),
            ("envelope held on ROM [%]", f"{100 * h['held_share']:.1f}", f"{100 * o['held_share']:.1f}"),
            (f"min clearance (limit {h['clearance_limit_mm']:g}) [mm]", f"{h['min_clearance_mm']:.1f}",
             f"{o['min_clearance_mm']:.1f}"),
            (f"max stroke (limit {h['stroke_limit_mm']:g}) [mm]", f"{h['max_stroke_mm']:.1f}", f"{o['max_stroke_mm']:.1f}"),
            ("coronal arc [deg]", f"{h['coronal_arc_deg']:.1f}", f"{o['coronal_arc_deg']:.1f}"),
            ("robot platform / base radius [mm]", f"{h['robot_platform_radius_mm']:.1f} / {h['robot_base_radius_mm']:.1f}",
             f"{o['robot_platform_radius_mm']:.1f} / {o['robot_base_radius_mm']:.1f}"),
            ("hole angles about the pivot [deg]", " ".join(f"{v:.1f}" for v in h["platform_angle_about_pivot_deg"]),
             " ".join(f"{v:.1f}" for v in o["platform_angle_about_pivot_deg"]))]
    w = max(len(r[0]) for r in rows)
    lines = [f"Optimal synthesis ({doc['method']}; {doc['evaluations']} designs evaluated, holes every "
             f"{doc['hole_step_deg']:g} deg)", "", f"{'':{w}s}  {'heuristic':>22s}  {'optimum':>22s}"]
    lines += [f"{a:{w}s}  {b:>22s}  {c:>22s}" for a, b, c in rows]
    return "\n".join(lines)


def reconfigure_text(doc):
    """The hole library of each reconfigurable size and how many fitted patients use each setting."""
    lines = ["  hole settings per size (angles about the pivot, deg, right foot; a left foot uses the mirror; "
             "setting 0: the heuristic's own holes; twist: each platform hole's offset from its base hole):"]
    for s in doc["sizes"]:
        use = s["setting_use"]
        tw = s.get("hole_twist_deg") or [[0.0] * 4] * len(s["hole_settings_deg"])
        twist = lambda t: (" twist " + " ".join(f"{v:+g}" for v in t)) if any(t) else ""  # noqa: E731
        lines.append(f"  {s['label']}: " + "; ".join(f"{k + 1}: " + " ".join(f"{v:g}" for v in st) + twist(tw[k])
                                                    + f" ({use[k + 1]})" for k, st in enumerate(s["hole_settings_deg"]))
                     + f"; 0: heuristic ({use[0]})" + (f"; own holes by search ({use[-1]})" if use[-1] else ""))
    return "\n".join(lines)
