"""One handler per subcommand: options -> API call -> io / report. Each returns the exit status.

Heavy layers (CAD, MuJoCo, batch) are imported inside their handlers so that ``designtool --help``
and the light commands never load trimesh, manifold3d, mujoco or sympy.

Order in every handler (issue 14): output paths and input files are checked first, then options that
do not apply together, then the work; a file is written only when everything before it succeeded.
"""
from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np

from ..io import report
from ..core import inputs
from ..design import build_design
from ..io import files, jsonio, manifest
from ..patient.ankle import build_ankle_model
from . import options


def _emit(a, doc, text):
    sys.stdout.write(jsonio.dumps(doc) if a.json else text + "\n")


class ChecksFailed(Exception):
    """A design that fails its own checks, without ``--force`` (exit status 1)."""


def _record(a, also=()):
    """The design of a subcommand: ``--design FILE`` or the patient options (never both). A design that
    fails its checks is refused unless ``--force``, which is recorded in the document (``forced``)."""
    options.exclusive_with_design(a, also)
    if getattr(a, "design", None):
        rec = manifest.load_manifest(a.design, "design", allow_edited=getattr(a, "allow_edited", False))
        if rec.document.get("edited_from") and getattr(a, "allow_edited", False):
            sys.stderr.write(f"designtool: note: design: {a.design} was edited; accepted with --allow-edited as "
                             f"design_id {rec.design_id} (the file says {rec.document['edited_from']})\n")
    else:
        rec = manifest.record_of(build_design(options.patient_spec(a), options.design_options(a)))
    failed = [c for c in rec.checks if not c.passed]
    if failed:
        if not getattr(a, "force", False):
            g = lambda v: f"{v:.4g}" if math.isfinite(v) else "-"  # noqa: E731  (no value: no feasible pose)
            names = ", ".join(f"{c.name} ({g(c.value)}, limit {g(c.limit)})" for c in failed)
            hint = ""
            if not getattr(a, "design", None):  # a patient's heuristic design: does the optimiser find one?
                from ..batch import optimize_note

                try:
                    res = optimize_note(options.patient_spec(a), options.design_options(a))
                    p = res.optimum.actuation.envelope.required_peak_n
                    hint = (f"; the optimiser's search (design checks, parts not built: designtool design --optimize "
                            f"builds them) finds a design passing every check at {p:.1f} N"
                            if res.optimum.passed else "; the optimiser's search finds no design passing every check")
                except ValueError as e:  # the optimiser cannot run on this patient: say so, keep the verdict
                    hint = f"; the optimiser could not run ({str(e).splitlines()[0]})"
            raise ChecksFailed(f"design {rec.design_id} fails its checks: {names}{hint}; --force goes on anyway")
        rec = dataclasses.replace(rec, document=dict(rec.document, forced=[c.name for c in failed]))
    return rec


def cmd_ankle(a):
    from ..mechanism import synthesis

    m = build_ankle_model(options.patient_spec(a))
    synthesis.layout_for(m)  # the axes design refuses (normal to the base plane, no pivot in the ring) refused here too
    _emit(a, m.to_json(), report.ankle_text(m))
    return 0


def cmd_meter(a):
    from ..io import axes, documents
    from ..mechanism import sensing

    inputs.one_of("method", a.method, ("paper", "rigid"))
    if a.save_axes is not None:
        files.check_output_file("save_axes", a.save_axes)
    if a.recording is not None:
        return _meter_recording(a)
    if a.design is not None:
        raise ValueError("design: --design FILE goes with --recording FILE (the simulation takes the patient options)")
    model = build_ankle_model(options.patient_spec(a))
    try:
        meas = sensing.simulate_measurement(model, a.samples, a.noise_mm, a.seed, a.resolution_mm)
        ids = {m: sensing.identify(meas, m) for m in ("paper", "rigid")}
    except ValueError as e:
        if a.noise_mm > 0 and str(e).startswith(("lengths:", "markers:")):
            raise ValueError(f"noise_mm: {a.noise_mm:g} mm of wire noise (seed {a.seed}) gives impossible wire "
                             f"lengths ({e}); lower --noise-mm") from None
        raise
    errs = {m: sensing.errors(model, i) for m, i in ids.items()}
    settings = {"samples": a.samples, "noise_mm": a.noise_mm, "resolution_mm": a.resolution_mm, "seed": a.seed}
    if a.save_axes is not None:
        files.atomic_write_text(a.save_axes, jsonio.dumps(axes.identification_doc(ids[a.method],
                                                                                  {"patient": model.patient.to_json()})),
                                field="save_axes")
    _emit(a, documents.meter_doc(model, settings, ids, errs), report.meter_text(model, settings, ids, errs))
    return 0


def _meter_recording(a):
    """``designtool meter --recording FILE``: the axes of a recording of the meter as built for the design."""
    from ..cad.parts import meter as M
    from ..io import axes, recordings
    from ..mechanism import meter_data

    files.check_input_file("recording", a.recording)
    data = recordings.read_recording(a.recording)
    rec = _record(a)
    if data.design_id is not None and data.design_id != rec.design_id:
        raise ValueError(f"recording: design_id {data.design_id} is not the design's ({rec.design_id}): the meter's "
                         "geometry would be another robot's")
    sensor = M.built_sensor(rec)
    ident = meter_data.identify_recording(data.lengths_mm, data.phase, sensor, M.EXIT_PLANE_Z, a.method)
    fsr = None if data.fsr_counts is None else meter_data.fsr_report(data.fsr_counts, data.phase)
    patient = {"side": rec.patient.side, "height_mm": rec.patient.height_mm}
    doc = {"schema": "designtool.meter-recording/1", "design_id": rec.design_id, "recording": str(a.recording),
           "samples": {p: int(data.samples(p).sum()) for p in recordings.PHASES},
           "identified": axes.identification_doc(ident, {"signature": ident.signature.to_json(), "patient": patient}),
           "fsr": fsr}
    if a.save_axes is not None:
        files.atomic_write_text(a.save_axes, jsonio.dumps(axes.identification_doc(ident, {"patient": patient})), field="save_axes")
    _emit(a, doc, report.meter_recording_text(doc))
    return 0


def cmd_design(a):
    from ..design import optimize

    if a.out is not None:
        files.check_output_file("out", a.out)
    if getattr(a, "printer", None) is not None and not getattr(a, "optimize", False):
        raise ValueError("printer: applies with --optimize only (the parts the optimiser must fit)")
    edit = options.edited_design(a)  # design --edit FILE --move-anchor ...: FILE's inputs and the edits
    spec, opts = (options.patient_spec(a), options.size_options(a, options.design_options(a))) if edit is None else edit[:2]
    if edit is not None:
        d = build_design(spec, opts)
        doc = dict(manifest.check_manifest(manifest.design_to_doc(d)), edited_from=edit[2])
        text = report.design_text(d)
    elif getattr(a, "optimize", False):
        from ..batch import optimize_buildable

        if a.printer is not None:
            from ..cad import printers
            printers.get_printer(a.printer)  # a bad printer refused before any work
        res = optimize_buildable(spec, opts, a.printer)  # the parts must build and assemble too
        d = res.optimum
        if not d.passed:  # why no buildable design passes, and the nearest option
            from ..batch.advice import advise

            sys.stderr.write(f"designtool: note: {advise(res, spec, opts, a.printer).text()}\n")
        doc = dict(manifest.check_manifest(manifest.design_to_doc(d)), optimize=optimize.result_doc(res))
        text = report.design_text(d) + "\n\n" + report.optimize_text(optimize.result_doc(res))
    else:
        d = build_design(spec, opts)
        doc = manifest.check_manifest(manifest.design_to_doc(d))
        text = report.design_text(d)
        if not d.passed:  # say whether the optimiser's search finds a passing design (cheap: parts not built)
            from ..batch import optimize_note

            try:
                note = optimize.heuristic_note(optimize_note(spec, opts))
            except ValueError as e:  # the optimiser cannot run on this patient: the design stands as it is
                note = f"the heuristic design fails {', '.join(d.failed_checks)}; the optimiser could not run ({e})"
            sys.stderr.write(f"designtool: note: {' '.join(note.split())}\n")
    if a.out is not None:
        files.atomic_write_text(a.out, jsonio.dumps(doc), field="out")
    _emit(a, doc, text)
    return 0


STATICS_MODES = ("dfpf", "inev", "abad", "tc", "st", "all")


def cmd_statics(a):
    from ..io import documents
    from ..mechanism import actuation, cableankle, loads, statics, sweeps, turmell

    inputs.one_of("mode", a.mode, STATICS_MODES)
    inputs.one_of("objective", a.objective, statics.OBJECTIVES)
    statics._check_bounds(a.t_min_n, a.t_max_n)
    extra = {}
    if a.mechanism == "cableankle":
        unused = [f"--{k.replace('_', '-')}" for k in ("posture", "body_mass_kg", "therapy_torque_nm")
                  if getattr(a, k, None) is not None]
        if unused:
            raise ValueError(f"{unused[0][2:].replace('-', '_')}: applies to a design only ({', '.join(unused)}; the "
                             "CABLEankle load is its mass, --com-mm and --gravity-dir)")
        mech = cableankle.CableAnkle(cableankle.PRESETS[inputs.one_of("preset", a.preset, tuple(cableankle.PRESETS))])
        load = cableankle.default_load(cableankle.DEFAULT_MASS_KG if a.mass_kg is None else a.mass_kg,
                                       a.com_mm or cableankle.DEFAULT_COM_MM, a.gravity_dir or cableankle.DEFAULT_GRAVITY_DIR)
        geometry = dict(documents.cableankle_geometry(mech.geom, load), preset=a.preset)
    else:
        rec = manifest.load_manifest(a.mechanism, "mechanism")
        mech = turmell.TurmellBot(rec.layout, rec.rom_deg)
        pl = loads.patient_load(options.load_case(a), rec.patient.height_mm, rec.patient.sex, rec.foot.foot_length_mm,
                                rec.foot.ankle_height_mm, rec.platform_z_mm)
        load = pl.foot if a.mass_kg is None else sweeps.FootLoad.make(a.mass_kg, pl.foot.com_mm, pl.foot.gravity_dir)
        geometry = documents.design_geometry(rec, load)
        opts = dataclasses.replace(options.actuation_options(a), t_min_n=a.t_min_n, t_max_n=a.t_max_n, pulley_mm=a.pulley_mm)
        extra["actuation"] = actuation.size_actuators(mech, turmell.pose_grid(rec.rom_deg, 21)[0],
                                                      dataclasses.replace(pl, foot=load), opts).to_json()
    modes = tuple(mech.modes) if a.mode == "all" else (a.mode,)
    inputs.one_of(f"mode (for {'the CABLEankle' if a.mechanism == 'cableankle' else 'a design'})", modes[0], tuple(mech.modes))
    speed = None if a.joint_speed_deg_s is None else inputs.in_range("joint_speed_deg_s", a.joint_speed_deg_s, 0, 1000,
                                                                     lo_open=True, unit="deg/s")
    dur = {m: sweeps.MODE_DURATION_S if speed is None else float(abs(np.subtract(*mech.modes[m][1]))) / speed for m in modes}
    common = dict(samples=a.samples, pulley_mm=a.pulley_mm, t_min=a.t_min_n, t_max=a.t_max_n, objective=a.objective)
    results = {m: sweeps.sweep(mech, m, load, duration_s=dur[m], **common) for m in modes}
    if a.mechanism == "cableankle":
        extra["comparison"] = cableankle.comparison(results)
    settings = {"mass_kg": load.mass_kg, "pulley_mm": a.pulley_mm, "t_min_n": a.t_min_n, "t_max_n": a.t_max_n,
                "objective": a.objective, "duration_s": dur}
    doc = dict(documents.statics_doc(a.mechanism, geometry, settings, list(results.values()), mech.pose_names,
                                     a.battery_mah, a.battery_v), **extra)
    _emit(a, doc, report.statics_text(doc))
    return 0


def cmd_build(a):
    from ..cad import printers, strength
    from ..cad.build import build

    files.check_output_dir("out", a.out)
    if a.printer is not None and a.bed is not None:
        raise ValueError("bed: --printer gives the bed; --bed cannot be combined with it")
    printer = printers.get_printer(a.printer if a.printer is not None else options.bed_of(a))
    rec = _record(a, also=options.LOAD_OPTIONS)  # a manifest already holds its load case and actuation
    loads = strength.Loads.for_record(rec, a.cable_tension_n, a.foot_load_n)
    try:
        path = build(rec, a.out, printer, do_slice=False if a.no_slice else "auto", assembly=a.assembly, loads=loads,
                     quiet=a.quiet, renders=not a.no_renders)
    except ValueError as e:
        if str(e).startswith("parts: impossible geometry"):  # sizes follow the patient: name the stature
            raise ValueError(f"height_mm: the parts of a {rec.patient.height_mm:g} mm patient cannot be made ({e})") from None
        raise
    m = jsonio.read_json("build manifest", path / "manifest.json")
    print(report.build_text(path, m))
    if rec.document.get("forced"):
        print(f"built with --force although these checks fail: {', '.join(rec.document['forced'])}")
    return 0 if all(c["passed"] for c in m["build"].get("checks", [])) else 1


def cmd_simulate(a):
    from ..mechanism import turmell
    from ..sim import mujoco

    if getattr(a, "program", None) is not None:
        return cmd_simulate_program(a)
    grid = inputs.integer("grid", mujoco.DEFAULT_GRID if a.grid is None else a.grid, 2, 50)
    if a.mjcf_out is not None:
        files.check_output_file("mjcf_out", a.mjcf_out)
    case = options.load_case(a).checked()
    rec = _record(a)
    foot = mujoco.design_load(rec, case.posture, case).foot
    mjcf = mujoco.export_mjcf(rec, case.posture, load=foot) if a.mjcf_out is not None else None
    v = mujoco.check_statics(rec, grid, case.posture, therapy_torque_nm=a.therapy_torque_nm, load_case=case)
    if mjcf is not None:
        files.atomic_write_text(a.mjcf_out, mjcf, field="mjcf_out")
    _emit(a, v.to_json(), report.simulate_text(v))
    return 0 if v.passed else 1


BATCH_PERCENTILES = (5.0, 50.0, 95.0)  # the stature grid of batch without --patients or --percentiles


def cmd_batch(a):
    from .. import batch
    from ..cad.mesh import bed_size

    if a.population is not None:
        options.check_population(a.population)
    files.check_output_dir("out", a.out)
    bed = bed_size(options.bed_of(a))
    bad = []
    if a.patients is not None:
        if a.percentiles is not None:
            raise ValueError("percentiles: does not apply with --patients (the list gives the patients)")
        files.check_input_file("patients", a.patients)
        rows, bad = batch.read_patients(a.patients, a.population)
        if bad and not a.keep_going:
            raise ValueError(f"patients: {len(bad)} bad row(s), nothing built (--keep-going builds the others): "
                             + "; ".join(b.error for b in bad))
    else:
        if a.keep_going:
            raise ValueError("keep_going: applies to --patients only")
        pcts = tuple(dict.fromkeys(a.percentiles or BATCH_PERCENTILES))  # a repeated value once
        rows = batch.population_rows(a.population, pcts)
    if getattr(a, "optimize", False):
        rows = [dataclasses.replace(r, optimize=True) for r in rows]
    res = batch.run_batch(rows, a.out, bed, a.jobs, a.slice, a.validate, progress=not a.quiet, scheduler=a.scheduler,
                          retries=a.retries, renders=not a.no_renders, force=a.force,
                          on_start=lambda msg: print(msg, file=sys.stderr, flush=True))
    entries = batch.write_index(a.out, res, bad)
    print(report.batch_text(entries))
    return 1 if any("FAILED" in e["status"] or e["status"] == "invalid" for e in entries) else 0


def cmd_demo(a):
    """The main job on the default patient: ankle model, design summary, then its parts."""
    from ..cad.build import build
    from ..cad import hardware as hw

    d = build_design()
    print(report.ankle_text(d.model))
    print()
    print(report.design_text(d))
    print()
    path = build(manifest.record_of(d), options.DEFAULT_OUT_DIR, hw.DEFAULT_BED_MM)
    m = jsonio.read_json("build manifest", path / "manifest.json")
    print(report.build_text(path, m))
    return 0 if all(c["passed"] for c in m["build"].get("checks", [])) else 1


def cmd_kernels(a):
    """Regenerate the numeric kernels from :mod:`designtool.core.symbolic`."""
    from ..core import symbolic

    print(symbolic.write_kernels())
    return 0


# -- population accommodation and size sets (docs/population.md) --------------------------------
def _population_args(a):
    from ..patient import population

    return population.load_population(a.population, a.female_share)


def _size_from_args(a):
    from ..population import sizing

    if a.design is not None and a.size is not None:
        raise ValueError("--design / --size: give at most one (a design manifest FILE, or a sizes FILE:LABEL)")
    if a.design is None and a.size is None:
        return sizing.PrintedSize.published(slider_travel_mm=a.slider_travel_mm, anchor_step_deg=a.anchor_step_deg), \
            "published design size"
    if a.design is not None:
        rec = manifest.load_manifest(a.design)
        foot = rec.foot.foot_length_mm
        half = a.slider_travel_mm / 2
        return sizing.PrintedSize(rec.design_id, rec.radii.robot_platform, rec.radii.robot_base, foot - half,
                                  foot + half, a.anchor_step_deg, rec.patient.height_mm).checked(), f"design:{a.design}"
    from ..io.sizes import read_size_settings

    size, settings, twists = read_size_settings(a.size)
    if settings is None:
        return size, f"size:{a.size}"
    from ..population import reconfigure

    return reconfigure.ReconfigurableSize(size, settings, twists), f"size:{a.size}"


def cmd_accommodation(a):
    from ..population import sizing
    from ..patient import population

    if a.patients_out is not None:
        files.check_output_file("patients_out", a.patients_out)
    pop = _population_args(a)
    size, source = _size_from_args(a)
    opts = options.design_options(a)
    patients = pop.sample(a.samples, a.seed, a.spread_scale)
    if isinstance(size, sizing.PrintedSize):
        acc = sizing.accommodation(size, patients, opts, a.grid_n, per_patient=a.per_patient_checks)
    else:  # a reconfigurable size: every patient with the size's hole settings
        from ..population import reconfigure

        if a.per_patient_checks:
            raise ValueError("per_patient_checks: does not apply to a reconfigurable size (every check is vectorized)")
        acc = reconfigure.accommodation(size, patients, opts, a.grid_n)
    doc = sizing.accommodation_doc(acc, patients, source, pop, a.samples, a.seed, a.spread_scale, opts.checked())
    if a.patients_out:
        from ..io.csvtext import csv_text

        files.atomic_write_text(a.patients_out, csv_text(*population.patients_table(patients, sizing.verdict_columns(acc, patients))),
                                field="patients_out")
    _emit(a, doc, report.accommodation_text(doc))
    return 0


def cmd_sizes(a):
    from ..population import sizing

    if a.out is not None:
        files.check_output_dir("out", a.out)
    options.check_slider_travel(a)
    pop = _population_args(a)
    if getattr(a, "hole_search_rounds", None) is not None and not getattr(a, "reconfigure", False):
        raise ValueError("hole_search_rounds: --hole-search-rounds applies with --reconfigure only")
    if getattr(a, "max_twist_deg", None) is not None and not getattr(a, "reconfigure", False):
        raise ValueError("max_twist_deg: --max-twist-deg applies with --reconfigure only")
    if getattr(a, "reconfigure", False):
        from ..population import reconfigure

        if a.per_patient_checks:
            raise ValueError("per_patient_checks: does not apply with --reconfigure (every check is vectorized)")
        from ..cad import build as cad_build

        res = reconfigure.size_set(pop, a.target, a.max_sizes, a.samples, a.seed, a.spread_scale,
                                   options.design_options(a), a.grid_n,
                                   40.0 if a.candidate_step_mm is None else a.candidate_step_mm,
                                   a.slider_travel_mm, a.anchor_step_deg, search_rounds=a.hole_search_rounds or 0,
                                   platform_radius_max_mm=cad_build.max_platform_radius_mm(a.printer),
                                   setting_blame=options.setting_check(a.printer, full=None),
                                   setting_builds=options.setting_check(a.printer),
                                   max_twist_deg=a.max_twist_deg)
        if a.out:  # the size set, reached or not; a reconfigurable size's parts are built per patient
            import pathlib
            files.atomic_write_text(pathlib.Path(a.out) / "sizes.json", jsonio.dumps(res.doc), field="out")
        _emit(a, res.doc, report.sizes_text(res.doc) + "\n" + report.reconfigure_text(res.doc))
    else:
        if a.printer is not None:
            raise ValueError("printer: applies with --reconfigure only (a scaled size's parts take --bed in build)")
        res = sizing.size_set(pop, a.target, a.max_sizes, a.samples, a.seed, a.spread_scale, options.design_options(a),
                              a.grid_n, 20.0 if a.candidate_step_mm is None else a.candidate_step_mm,
                              a.slider_travel_mm, a.anchor_step_deg, a.per_patient_checks)
        if a.out and res.reached:
            _build_sizes(a, res)
        elif a.out:  # the target missed: the best set's sizes.json all the same (exit 1 below), no parts
            import pathlib
            files.atomic_write_text(pathlib.Path(a.out) / "sizes.json", jsonio.dumps(res.doc), field="out")
        _emit(a, res.doc, report.sizes_text(res.doc))
    if not res.reached:
        sys.stderr.write(f"designtool: target {a.target:g} not reached with {a.max_sizes} size(s): best share "
                         f"{res.share:.4f}; see 'outside' for why the rest fail"
                         + (f"; {a.out}/sizes.json holds the best set (no parts built)" if a.out else "") + "\n")
        return 1
    return 0


def _build_sizes(a, res):
    """``sizes --out DIR``: DIR/sizes.json and each size's parts in DIR/<label>/<design_id>/, built through the
    usual build for the size's reference patient (design stature, population-mean axes) on the size's
    options; the size table goes into that folder's manifest (key ``size_set``) and setup sheet."""
    import dataclasses
    import pathlib

    from ..cad.build import build
    from ..patient.ankle import PatientSpec

    root = pathlib.Path(a.out)
    files.atomic_write_text(root / "sizes.json", jsonio.dumps(res.doc), field="out")
    table = report.size_table_text(res.doc)
    for s in res.sizes:
        spec = PatientSpec(height_mm=s.design_height_mm, axes_variant="population-mean",
                           axes_source=f"size {s.label} reference patient")
        rec = manifest.record_of(build_design(spec, s.options(options.design_options(a), a.grid_n)))
        doc = {**rec.document, "size_set": {"size": s.label, "sizes": res.doc["sizes"], "share": res.share}}
        path = build(dataclasses.replace(rec, document=doc), root / s.label, do_slice=False)
        sheet = path / "setup_sheet.md"
        files.atomic_write_text(sheet, sheet.read_text() + f"\n## Printed size {s.label} of the size set\n\n{table}\n")


def _program_spec(a):
    from ..mechanism import program
    from ..patient import anthropometry

    path = None
    if a.path is not None:
        files.check_input_file("path", a.path)
        rows = anthropometry.read_rows(a.path, ("talocrural_deg", "subtalar_deg"), field="path")
        path = tuple((anthropometry.number(r, "talocrural_deg", "path"), anthropometry.number(r, "subtalar_deg", "path"))
                     for r in rows)
    return program.ProgramSpec(a.exercise, a.rom_share, a.speed_deg_s, a.hold_s, a.reps, a.rate_hz, path, a.knee_deg,
                               a.ff_pretension_n, a.reaction_limit_n).checked()


def cmd_program(a):
    from ..io import programs

    if a.out is not None:
        files.check_output_dir("out", a.out)
    spec = _program_spec(a)
    case = options.load_case(a).checked()
    rec = _record(a, also=options.LOAD_OPTIONS)
    prog = programs.program_for(rec, spec, case.posture, case)
    failed = prog.failed
    if failed and not a.force:
        g = lambda v: f"{v:.4g}" if math.isfinite(v) else "-"  # noqa: E731
        raise ValueError("program: refused by its checks: " + "; ".join(
            f"{c.name} ({g(c.value)}, limit {g(c.limit)}): {c.detail}" for c in failed) + " (--force writes it anyway)")
    doc = programs.program_doc(rec, prog)
    if a.out is not None:
        from ..io.csvtext import csv_text

        with files.output_folder("out", a.out) as out:  # no empty folder left when a write fails
            files.atomic_write_text(out / "program.csv", csv_text(*prog.csv_rows()), field="out")
            files.atomic_write_text(out / "program.json", jsonio.dumps(doc), field="out")
    if a.json:
        sys.stdout.write(jsonio.dumps(doc))
    else:
        text = report.program_text(prog, rec.design_id)
        print(text + (f"\nwrote {a.out}/program.csv and program.json" if a.out is not None else ""))
    return 0


def cmd_simulate_program(a):
    from ..io import programs
    from ..sim import mujoco

    if a.mjcf_out is not None:
        files.check_output_file("mjcf_out", a.mjcf_out)
    files.check_input_file("program", a.program)
    if a.grid is not None:
        raise ValueError("grid: --grid does not apply with --program (the program gives the poses)")
    case = options.load_case(a).checked()
    rec = _record(a)
    # the file's spec, recomputed on the design and compared field by field; what runs is the recomputed program
    pr = programs.load_program(a.program, rec, case.posture, case).program
    if not np.isfinite(pr.tensions_n).all():
        raise ValueError("program: samples without a tension distribution cannot be run (tension_bounds failed)")
    run = mujoco.run_program(rec, pr.time_s, pr.pose_deg, pr.lengths_mm, pr.tensions_n, knee_deg=pr.spec.knee_deg,
                             posture=case.posture, load_case=case)
    if a.mjcf_out is not None:
        files.atomic_write_text(a.mjcf_out, mujoco.export_mjcf(rec, case.posture, mujoco.DYNAMIC_KP_N_M,
                                                              load=mujoco.design_load(rec, case.posture, case).foot),
                                field="mjcf_out")
    j = run.to_json()
    if a.json:
        sys.stdout.write(jsonio.dumps(j))
    else:
        print(report.dynamic_text(j, a.program))
    return 0 if run.finite and not run.saturated else 1


def cmd_robot(a):
    """``designtool robot scan|setup|home|run`` (docs/robot.md): the work is in designtool.robot.operate; a
    fault (a servo not answering, a hardware error, a safety stop) is one line and exit 1."""
    from ..robot import safety
    from ..robot.bus import CommFault

    if a.robot_command is None:
        raise ValueError("robot: name an operation: scan, setup, home or run (designtool robot --help)")
    for field in ("out", "log"):
        if getattr(a, field, None) is not None:
            files.check_output_file(field, getattr(a, field))
    rec = manifest.load_manifest(a.design, "design") if a.design else None
    if rec is None and a.robot_command == "run":  # the default patient's design, as designtool program makes it
        rec = manifest.record_of(build_design())
    where = (getattr(a, "port", None), int(a.baud), rec, a.sim)
    try:
        with safety.StopRequest() as stop:
            return globals()[f"_robot_{a.robot_command}"](a, rec, where, stop)
    except (safety.Fault, CommFault) as e:
        sys.stderr.write(f"designtool: stopped: {e}\n")
        return 1


def _robot_scan(a, rec, where, stop):
    from ..robot import operate

    res = operate.scan(*where)
    _emit(a, res.to_json(), res.text())
    return 1 if res.problems else 0


def _robot_setup(a, rec, where, stop):
    from ..robot import operate

    rows = operate.setup(*where, reverse=a.reverse)
    _emit(a, operate.setup_json(rec, rows), operate.setup_text(rows))
    return 0 if all(r.ok for r in rows) else 1


def _robot_home(a, rec, where, stop):
    from ..robot import homing, operate

    zero = operate.home(*where, stop=stop)
    homing.save_zero(zero, a.out)
    _emit(a, zero.to_json(), f"homed: zero counts {list(zero.zero_counts)} at {zero.pretension_n:g} N pretension; "
                             f"wrote {a.out}")
    return 0


def _robot_run(a, rec, where, stop):
    from ..io import programs
    from ..robot import operate

    prog = programs.load_program(a.program, rec)  # the one reader: every field recomputed and compared (exit 2 before the bus)
    tick = None if (a.quiet or a.json) else _progress_line
    res = operate.run(*where, program=prog, zero_path=a.zero, stop=stop, on_cycle=tick)
    if tick is not None:
        sys.stderr.write("\n")
    if a.log is not None:
        operate.write_log(res, a.log)
    _emit(a, res.to_json(), res.line())
    return 0 if res.status == "done" else 1


def _progress_line(k, n, left_s, tensions):
    if k % 10 == 0 or k == n - 1:
        sys.stderr.write(f"\rcycle {k + 1}/{n}  {left_s:.1f} s left  peak tension {max(tensions):.1f} N   ")
        sys.stderr.flush()
