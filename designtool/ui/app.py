"""The design app (``notebooks/app.ipynb``, served by Voilà; the notebook only calls ``DesignApp().show()``).

Patient (height, or sex + percentile; side; an axes file from ``designtool meter --save-axes``) and
the therapy envelope -> *Design* (or Enter in a field): the checks table (values and limits as
``designtool design --json``, with plain names, units and the direction of each limit), the 3D view
with joint sliders and a legend, the cable-length map over the ROM -> *Build parts*: the part set
built as ``designtool build`` builds it, with a progress bar, offered as one zip (STL, 3MF, setup
sheet, manifest, renders) and the printable setup sheet (HTML, PDF).

No silent default: an empty required field is refused like a bad one; an optional field shows the
value an empty field stands for. Every message is the CLI's (``designtool.core.inputs.number``), next
to its field. After an error or a change of the form the shown results, the build's progress and the
motion program are greyed out under a banner naming the design and patient they belong to, and their
downloads withdrawn; nothing is built from a form that does not design. A design that fails its checks
is refused by *Build parts* and *Make program* as ``designtool build`` / ``program`` refuse it without
``--force``, unless *build anyway* is ticked (the sheets then name the failed checks). The form lives in
:mod:`.form`, the HTML in :mod:`.texts`, the text fields in :mod:`.fields`.
"""
from __future__ import annotations

import base64
import dataclasses
import html
import json
import math
import os
import pathlib
import tempfile

from ..core import inputs
from ..design import build_design
from ..io import files, manifest, sheet
from ..mechanism import loads, synthesis
from .fields import enter_text
from .form import (ENVELOPE_FIELDS, HEIGHT, LOAD_DEFAULT_KEY, PERCENTILE, ROM, NumberField, body_mass_estimate,  # noqa: F401
                   design_options, field_of, has_load_case, load_defaults_text, patient_spec)
from .texts import (CHECK_TEXT, CSS, PROGRAM_EXERCISES, ZIP_DATE, cable_length_map_png, checks_html,  # noqa: F401
                    compare_html, download_link, human, patient_text, plain_check, program_html, zip_bytes)
from .view3d import DesignView, legend_html, pose_sliders

OUT_ENV = "DESIGNTOOL_APP_OUT"  # build folder root; a fresh temporary folder when unset
FORCE_LABEL = "build anyway although the checks fail (designtool build --force)"


def refusal_text(rec, note=None) -> str:
    """What *Build parts* / *Make program* say for a design failing its checks, as ``designtool build``
    refuses it without ``--force`` (cli.commands._record): each failed check with its value and limit."""
    g = lambda v: f"{v:.4g}" if math.isfinite(v) else "-"  # noqa: E731
    names = ", ".join(f"{plain_check(c.name)} ({c.name}: {g(c.value)}, limit {g(c.limit)})" for c in rec.checks
                      if not c.passed)
    return (f"Not built: design {rec.design_id} fails its checks: {names}"
            + (f"; {note}" if note else "") + f". Tick \"{FORCE_LABEL}\" to go on anyway; the setup sheet then says so.")


def optimise_note(res) -> str:
    """The CLI's note after a failing design (``designtool design`` prints it: optimize.heuristic_note), with
    the app's button for the CLI's option."""
    from ..design import optimize

    return optimize.heuristic_note(res).replace("--optimize", "Optimise")


def motor_of(design) -> str:
    """The model of the motor a design chooses (actuation.MotorChoice), or ''."""
    mc = getattr(getattr(design, "actuation", None), "motor_choice", None)
    return "" if mc is None or mc.motor is None else mc.motor.model


class DesignApp:
    """The widgets and callbacks of the app. ``design()``, ``optimise()``, ``build()`` and ``program()`` are
    what the buttons call."""

    def __init__(self, out_root=None):
        import ipywidgets as w

        self.w = w
        self.out_root = pathlib.Path(out_root or os.environ.get(OUT_ENV) or tempfile.mkdtemp(prefix="designtool-app-"))
        self.record = None
        self.view = None
        self.folder = None
        self._optimised = {}  # (spec, options) JSON -> OptimizeResult: the note after a failure, then Optimise
        self._program = None  # (program, design id) of the program shown

        def lay(width="360px"):  # one Layout per widget: hiding one field must not hide the others
            return w.Layout(width=width)

        sty = {"description_width": "150px"}
        self.mode = w.ToggleButtons(options=[("height", "height"), ("sex + percentile", "percentile")],
                                    value="height", description="patient by", style=sty,
                                    tooltips=["the patient's standing height", "sex and stature percentile"])
        self.height = enter_text(HEIGHT.label, placeholder=f"required: {HEIGHT.lo:g} to {HEIGHT.hi:g}", css_class="dt-height")
        self.sex = w.Dropdown(options=["female", "male"], value="female", description="sex", layout=lay(), style=sty)
        self.percentile = enter_text(PERCENTILE.label, placeholder="required: above 0, below 100", css_class="dt-percentile")
        self.side = w.Dropdown(options=["right", "left"], value="right", description="side", layout=lay(), style=sty)
        self.axes = w.FileUpload(accept=".json", multiple=False, description="axes file (JSON)",
                                 tooltip="optional: a file from designtool meter --save-axes",
                                 layout=w.Layout(width="210px"))
        self.clear_axes = w.Button(description="published axes", tooltip="forget the uploaded axes file")
        self.axes_hint = w.HTML("")
        for name in ("sex", "side", "axes"):
            getattr(self, name).add_class(f"dt-{name}")
        self.rom = {}
        for key, (lo, hi) in synthesis.DEFAULT_ROM_DEG.items():
            for end, v in (("lo", lo), ("hi", hi)):
                self.rom[f"rom_{key}_{end}"] = enter_text(ROM[key, end].label, value=f"{v:g}", placeholder="required",
                                                          css_class=f"dt-rom_{key}_{end}", label_width="100px",
                                                          width="200px")
        self.envelope = {}
        d = loads.load_defaults()
        for k, f in ENVELOPE_FIELDS.items():
            ph = f"{d[LOAD_DEFAULT_KEY[k]][0]:g} if empty" if k in LOAD_DEFAULT_KEY else ""
            self.envelope[k] = enter_text(f.label, placeholder=ph, css_class=f"dt-{k.replace('.', '-')}")
        self.mass_hint = w.HTML("")
        self.load_hint = w.HTML(f"<span class='dt-hint dt-load-defaults'>{load_defaults_text()}</span>"
                                if ENVELOPE_FIELDS else "")
        self.errors = {k: w.HTML("", layout=w.Layout(width="520px")) for k in
                       ("height_mm", "sex", "percentile", "side", "axes", "rom", "other",
                        *{field_of(k) for k in self.envelope})}
        self.errors["axes"].layout = w.Layout(width="auto", max_width="1100px")
        for k, e in self.errors.items():
            e.add_class("dt-error")
            e.add_class(f"dt-error-{k}")
        self._rows = {"height": w.HBox([self.height, self.errors["height_mm"]]),
                      "sex": w.HBox([self.sex, self.errors["sex"]]),
                      "percentile": w.HBox([self.percentile, self.errors["percentile"]])}
        self.design_button = w.Button(description="Design", button_style="primary",
                                      tooltip="design the robot for this patient (Enter in a field does the same)")
        self.optimise_button = w.Button(description="Optimise",  # dark cyan: 7.3:1 with white (axe color-contrast)
                                        style={"button_color": "#006064", "text_color": "white"},
                                        tooltip="search the robot radii and ring holes for the lowest cable tension with "
                                                "every check passing; the published design is shown beside it")
        self.optimise_button.add_class("dt-optimise-button")
        self.compare = w.HTML("")  # heuristic vs optimum, after Optimise
        # motion programs (issue 22, designtool program): an exercise on the design shown
        self.exercise = w.Dropdown(options=[e for e in PROGRAM_EXERCISES], value="dorsiflexion", description="exercise",
                                   style=sty, layout=lay())
        self.rom_share = enter_text("share of the ROM", value="0.25", placeholder="above 0, at most 2",
                                    css_class="dt-rom_share")
        self.reps = enter_text("repetitions", value="1", placeholder="1 to 1000", css_class="dt-reps")  # the CLI's --reps
        self.program_button = w.Button(description="Make program", disabled=True,
                                       tooltip="the exercise on the design shown at 100 Hz: joint angles, cable lengths, "
                                               "motor positions and tensions, with its checks (as designtool program)")
        self.program_out = w.HTML("")
        from .run_panel import RunPanel

        self.run_panel = RunPanel(w)  # the program on the simulated robot (issue 29)
        self.program_out.add_class("dt-program")
        self.compare.add_class("dt-compare-box")
        self.build_button = w.Button(description="Build parts", disabled=True,  # dark green: AA contrast (axe)
                                     style={"button_color": "#2e7d32", "text_color": "white"},
                                     tooltip="build the printable parts of the design shown")
        self.force = w.Checkbox(value=False, description=FORCE_LABEL, indent=False, layout=w.Layout(width="auto"))
        self.force.add_class("dt-force")
        self.force.layout.display = "none"  # shown with a design that fails its checks
        self.warning = w.HTML("")
        self.warning.add_class("dt-warning-box")
        self.status = w.HTML("")
        self.status.add_class("dt-status")
        self.banner = w.HTML("")
        self.banner.add_class("dt-banner-box")
        self.checks = w.HTML("")
        self.checks.add_class("dt-checks-box")
        self.view_box = w.VBox([])
        self.view_box.add_class("dt-view")
        self.pose_readout = w.HTML("")
        self.pose_readout.add_class("dt-pose")
        self.hover = w.HTML("<span class='dt-hint'>Hover a printed part (after Build parts) to see its name.</span>")
        self.hover.add_class("dt-hover")
        self.length_map = w.HTML("")  # an <img> with alt text (ipywidgets' Image has none)
        self.length_title = w.HTML("")
        self.progress = w.IntProgress(value=0, min=0, max=4, description="build", layout=w.Layout(width="260px"),
                                      style={"description_width": "50px"})
        self.progress.add_class("dt-progress")
        self.progress_label = w.HTML("")
        self.progress_label.add_class("dt-progress-label")
        self.download = w.HTML("")
        self.download.add_class("dt-download")
        self.results_body = w.VBox([self.compare, self.checks, self.view_box, self.length_title, self.length_map])
        self.results_body.add_class("dt-results-body")
        self.results = w.VBox([self.banner, self.results_body])
        self.results.add_class("dt-results")
        self.design_button.on_click(lambda _b: self.design())
        self.optimise_button.on_click(lambda _b: self.optimise())
        self.program_button.on_click(lambda _b: self.program())
        self.build_button.on_click(lambda _b: self.build())
        self.clear_axes.on_click(lambda _b: self._clear_axes())
        self.mode.observe(lambda _c: self._show_mode(), "value")
        self.axes.observe(lambda _c: self._show_axes_file(), "value")
        for t in (self.height, self.percentile, *self.rom.values(), *self.envelope.values()):
            t.on_submit(lambda _t: self.design())
        for wd in (self.mode, self.height, self.sex, self.percentile, self.side, self.axes, *self.rom.values(),
                   *self.envelope.values()):
            wd.observe(lambda _c: self._form_changed(), "value")
        for wd in (self.exercise, self.rom_share, self.reps):
            wd.observe(lambda _c: self._program_changed(), "value")
        self._show_mode()
        self._show_axes_file()
        self._update_estimates()

    # -- form ----------------------------------------------------------------------------------
    def form(self) -> dict:
        d = {"mode": self.mode.value, "height_mm": self.height.value, "sex": self.sex.value,
             "percentile": self.percentile.value, "side": self.side.value}
        d.update({k: t.value for k, t in self.rom.items()})
        d.update({k: t.value for k, t in self.envelope.items()})
        return d

    def axes_file(self):
        v = self.axes.value
        if not v:
            return None
        f = v[0] if isinstance(v, (list, tuple)) else next(iter(v.values()))
        return f["name"], f["content"]

    def _clear_axes(self):
        self.axes.value = ()

    def _show_axes_file(self):
        """The uploaded file by its name (the upload button itself only counts files)."""
        f = self.axes_file()
        self.axes_hint.value = ("<span class='dt-hint'>Optional. Without a file: the published ankle axes.</span>"
                                if f is None else
                                f"<span class='dt-hint dt-axes-name'>Axes from the file <b>{html.escape(f[0])}</b> "
                                "(<i>published axes</i> forgets it).</span>")

    def _show_mode(self):
        """Show the fields of the mode; an error of a field now hidden goes with it (the status must not point
        to a red field that cannot be seen)."""
        by_height = self.mode.value == "height"
        self._rows["height"].layout.display = None if by_height else "none"
        self._rows["sex"].layout.display = "none" if by_height else None
        self._rows["percentile"].layout.display = "none" if by_height else None
        hidden = ("percentile", "sex") if by_height else ("height_mm",)
        if any(self.errors[k].value for k in hidden):
            for k in hidden:
                self.errors[k].value = ""
            if not any(e.value for e in self.errors.values()):
                self.status.value = "<span class='dt-hint'>Not designed yet for this patient: press Design.</span>"

    def _update_estimates(self):
        """The body mass an empty field stands for, from the patient now in the form."""
        if "body_mass_kg" not in self.envelope:
            return
        m = body_mass_estimate(self.form())
        self.envelope["body_mass_kg"].placeholder = "estimate after a height" if m is None else f"{m:.1f} if empty"
        self.mass_hint.value = ("<span class='dt-hint dt-mass-estimate'>Empty body mass: "
                                + ("estimated from the patient's height once it is valid" if m is None else
                                   f"{m:.1f} kg, estimated as mean BMI x height^2 (US adults, NHANES 2015-2016)")
                                + ".</span>")

    def _form_changed(self):
        self._update_estimates()
        if self.record is not None and not self.stale:
            self._stale("the form has changed since this design: press Design to update it")

    def _program_changed(self):
        if self._program is not None:
            self._withdraw_program("the program settings have changed: press Make program again")

    @property
    def stale(self):
        return "dt-stale" in self.results._dom_classes

    def _stale(self, why):
        """Grey out the shown results, the build's progress and the program under a banner naming the design
        and patient they belong to; withdraw every download."""
        rec = self.record
        if rec is None:
            self.banner.value = ""
            return
        self.results.add_class("dt-stale")
        for wd in (self.progress, self.progress_label, self.program_out, self.warning, self.force):
            wd.add_class("dt-stale-part")
        self.force.disabled = True
        self.banner.value = (f"<div class='dt-banner' role='status'><b>Not current:</b> {html.escape(why)}. Greyed out below: "
                             f"design {rec.design_id} for the earlier patient ({html.escape(patient_text(rec.patient))}).</div>")
        self.download.value = ""
        self._withdraw_program(f"for design {rec.design_id}, no longer the form's: press Make program again")

    def _withdraw_program(self, why):
        """The program shown stays readable but greyed, its CSV download withdrawn."""
        if self._program is None:
            return
        prog, design_id = self._program
        self.program_out.value = program_html(prog, design_id, f"<p class='dt-hint dt-program-withdrawn'>Not current: "
                                                               f"{html.escape(why)}.</p>")
        self.program_out.add_class("dt-stale-part")
        self._program = None
        self.run_panel.offer(None, None)

    def _fresh(self):
        self.results.remove_class("dt-stale")
        for wd in (self.progress, self.progress_label, self.program_out, self.warning, self.force):
            wd.remove_class("dt-stale-part")
        self.force.disabled = False
        self.banner.value = ""

    def _clear_errors(self):
        for e in self.errors.values():
            e.value = ""

    def _error(self, message):
        key = field_of(message)
        target = self.errors.get(key, self.errors["other"])
        target.value = f"<span class='dt-error-text' role='alert'>{html.escape(message)}</span>"
        self.status.value = "<span class='dt-error-text'>Not designed: fix the field marked in red.</span>"
        self._stale("the form does not design (see the message in red)")
        return key

    # -- actions -------------------------------------------------------------------------------
    def _design_from_form(self):
        """The record of the form's design, or None after showing the error next to its field."""
        self._clear_errors()
        try:
            d = build_design(patient_spec(self.form(), self.axes_file()), design_options(self.form()))
        except ValueError as e:
            self._error(str(e))
            return None
        return d

    def _optimised_for(self, spec, options):
        """``batch.optimize_buildable`` of the form's patient, once per patient and options."""
        from ..batch import optimize_buildable

        key = repr((spec, options))  # frozen dataclasses: their repr names every field
        if key not in self._optimised:
            self._optimised[key] = optimize_buildable(spec, options)
        return self._optimised[key]

    def _failure_note(self):
        """The CLI's note for a failing heuristic design (``batch.optimize_note``: the optimiser's search without
        building parts, as ``designtool design`` prints it): does Optimise find a passing one, at what peak."""
        from ..batch import optimize_note

        try:
            key = repr(("note", patient_spec(self.form(), self.axes_file()), design_options(self.form())))
            if key not in self._optimised:
                self._optimised[key] = optimize_note(patient_spec(self.form(), self.axes_file()),
                                                     design_options(self.form()))
            return optimise_note(self._optimised[key])
        except ValueError as e:  # the optimiser cannot run on this patient: say so, as the CLI does
            return f"the optimiser could not run ({str(e).splitlines()[0]})"

    def design(self, design=None, optimised=False):
        """Design from the form (or show ``design``, the optimiser's); on bad input show the message next
        to its field and return None."""
        if design is None:
            self.compare.value = ""
            design = self._design_from_form()
        if design is None:  # the warning and "build anyway" of the last design stay, greyed with it
            self.build_button.disabled = self.program_button.disabled = True
            return None
        rec = manifest.record_of(design)
        self.record = rec
        self.folder = None
        failed = [plain_check(c.name) for c in rec.checks if not c.passed]
        verdict = ("<span class='dt-fail'>FAILED: " + html.escape(", ".join(failed)) + "</span>" if failed
                   else "<span class='dt-pass'>all checks pass</span>")
        which = " (the optimum of Optimise)" if optimised else ""
        status = f"<b>Design {rec.design_id}</b>{which} for {html.escape(patient_text(rec.patient))}: {verdict}"
        self.force.value = False
        self.force.layout.display = None if failed else "none"
        if failed:
            note = "" if optimised else f"<br><span class='dt-note'>Note: {html.escape(self._failure_note())}.</span>"
            self.warning.value = (f"<div class='dt-warning' role='alert'><b>This design fails its checks</b> "
                                  f"({html.escape(', '.join(failed))}): <i>Build parts</i> and <i>Make program</i> refuse it, "
                                  f"as <code>designtool build</code> and <code>program</code> do without <code>--force</code>, "
                                  f"unless <i>build anyway</i> is ticked.{note}</div>")
        else:
            self.warning.value = ""
        self.checks.value = checks_html(rec.checks)
        self.view = DesignView(rec, height_px=460)
        self.view.on_hover.append(self._show_hover)
        sliders = pose_sliders(self.view)
        for s in sliders.children:
            s.observe(lambda _c: self._show_pose(), "value")
        w = self.w
        self.view.plot.layout = w.Layout(width="760px", max_width="100%")
        legend = w.HTML(legend_html(), layout=w.Layout(width="360px"))
        self.view_box.children = (w.HTML("<div class='dt-section-title'>3D view at the pose of the sliders</div>"),
                                  sliders, self.pose_readout, w.HBox([self.view.plot, w.VBox([legend, self.hover])],
                                                                     layout=w.Layout(flex_flow="row wrap")))
        self._show_pose()
        self.length_title.value = "<div class='dt-section-title'>Cable lengths over the range of motion</div>"
        png = base64.b64encode(cable_length_map_png(rec)).decode("ascii")
        self.length_map.value = (f"<img class='dt-length-map' style='max-width:100%' src='data:image/png;base64,{png}' "
                                 "alt='Contour maps of the lengths of cables 1 to 4 (mm) over the range of motion, "
                                 "TC across, ST up'>")
        self.build_button.disabled = False
        self.program_button.disabled = False
        self._program = None
        self.program_out.value = ""
        self.run_panel.offer(None, None)
        self.download.value = ""
        self.progress.value = 0
        self.progress_label.value = ""
        self._fresh()
        self.status.value = status  # last: once it names the design, everything shown is of that design
        return rec

    def _current_record(self):
        """The design shown if the form has not changed since, else the form's design (shown first); None
        after bad input."""
        if self.record is not None and not self.stale:
            return self.record
        d = self._design_from_form()
        return None if d is None else self.design(d)

    def _forced(self, rec):
        """``rec`` as ``designtool build`` / ``program`` take it: a design failing its checks only with
        *build anyway* (``--force``), then recorded in the document (``forced``); None and the refusal shown
        otherwise."""
        failed = [c.name for c in rec.checks if not c.passed]
        if not failed:
            return rec
        if not self.force.value:
            self.warning.value = (f"<div class='dt-warning dt-refused' role='alert'>"
                                  f"{html.escape(refusal_text(rec, self._failure_note()))}</div>")
            return None
        return dataclasses.replace(rec, document=dict(rec.document, forced=failed))

    def program(self):
        """The motion program of the chosen exercise on the design shown (``designtool program``: the
        same :func:`designtool.sim.mujoco.program_for`), its checks and a CSV download; None after an error
        or for a design failing its checks without *build anyway*."""
        from ..mechanism import program as prog_mod
        from ..sim import mujoco

        if self.record is None:
            return None
        rec = self._current_record()
        if rec is None or (rec := self._forced(rec)) is None:
            return None
        self._clear_errors()
        try:
            spec = prog_mod.ProgramSpec(self.exercise.value, inputs.number("rom_share", self.rom_share.value, 0, 2, lo_open=True),
                                        reps=int(inputs.number("reps", self.reps.value, 1, 1000))).checked()
            case = design_options(self.form()).load_case.checked()
            prog = mujoco.program_for(rec, spec, case.posture, case)
        except ValueError as e:
            self._error(str(e))
            return None
        s = prog.summary()
        data = prog.to_csv_text().encode()
        link = download_link("dt-program-csv dt-secondary", f"program_{rec.design_id}_{spec.exercise}.csv", "text/csv",
                             data, f"Download the program (CSV, {s['samples']} samples)")
        self.program_out.remove_class("dt-stale-part")
        self.program_out.value = program_html(prog, rec.design_id, link)
        self._program = (prog, rec.design_id)
        from ..io import programs

        runnable = not prog.failed and not rec.document.get("forced")  # the controller refuses the others
        self.run_panel.offer(rec, programs.ProgramRecord("", rec.design_id, prog.spec, prog, ()) if runnable else None)
        return prog

    def optimise(self):
        """The optimal synthesis for the form's patient (designtool.optimize, docs/optimize.md; the parts
        must build): the optimum becomes the design shown, and Build parts builds it; the published
        heuristic design is shown beside it. Returns the result or None after an error."""
        from ..design import optimize

        self._clear_errors()
        try:
            res = self._optimised_for(patient_spec(self.form(), self.axes_file()), design_options(self.form()))
        except ValueError as e:
            self._error(str(e))
            self.build_button.disabled = True
            return None
        if self.design(res.optimum, optimised=True) is None:
            return None
        self.compare.value = compare_html(optimize.result_doc(res), (motor_of(res.heuristic), motor_of(res.optimum)))
        if not res.optimum.passed:  # the CLI's note: why no buildable design passes, and the nearest option
            from ..batch.advice import advise

            text = advise(res, patient_spec(self.form(), self.axes_file()), design_options(self.form())).text("Optimise")
            self.compare.value += f"<p class='dt-hint dt-optimise-advice'>{html.escape(text)}</p>"
        return res

    def _show_hover(self, name):
        self.hover.value = f"<span class='dt-hover-name'>part: <b>{html.escape(name)}</b></span>"

    def _show_pose(self):
        s = self.view.state()
        lengths = ", ".join(f"{i + 1}: {v:.1f}" for i, v in enumerate(s["cable_length_mm"]))
        self.pose_readout.value = (f"<span class='dt-pose-text' data-state='{html.escape(json.dumps(s))}'>"
                                   f"TC {s['pose_deg'][0]:+.1f} deg, ST {s['pose_deg'][1]:+.1f} deg; "
                                   f"cable lengths {lengths} mm</span>")

    def build(self):
        """Build the design shown (after a change of the form: design again from it, so that bad input
        builds nothing; a design failing its checks only with *build anyway*, as ``designtool build
        --force``), build the parts into ``out_root/<design_id>``, zip them and offer the zip and the setup
        sheet; returns the folder or None."""
        from ..cad.build import build_part_set, write_build

        self.download.value = ""
        steps = ("design", "parts: solids and mesh checks", "files: STL, 3MF, renders, setup sheet", "zip")
        self._step(0, steps[0])
        rec = self._current_record()
        if rec is not None:
            rec = self._forced(rec)
        if rec is None:
            self.progress.value = 0
            self.progress_label.value = ""
            return None
        self.build_button.disabled = True
        try:
            self._step(1, steps[1])
            parts = build_part_set(rec)
            self._step(2, steps[2])
            folder = write_build(rec, parts, self.out_root, do_slice=False)
            if not (folder / sheet.HTML_NAME).exists():  # until cad.build writes the printable sheet itself
                sheet.write_sheets(folder)
            self.view.add_parts(parts)
            self._show_pose()
            self._step(3, steps[3])
            data = zip_bytes(folder)
            files.atomic_write_bytes(self.out_root / f"{rec.design_id}.zip", data)
        except ValueError as e:
            self._error(str(e))
            return None
        finally:
            self.build_button.disabled = False
        self.folder = folder
        self.progress.value = 4
        forced = " although its checks fail (build anyway)" if rec.document.get("forced") else ""
        self.progress_label.value = f"built {len(parts)} parts of design {rec.design_id}{forced}"
        links = [download_link("dt-zip", f"{rec.design_id}.zip", "application/zip", data,
                               f"Download all files ({len(data) / 1e6:.1f} MB zip: STL, 3MF, setup sheet)")]
        links.append(download_link("dt-sheet dt-secondary", f"setup_sheet_{rec.design_id}.html", "text/html",
                                   (folder / sheet.HTML_NAME).read_bytes(), "Setup sheet to print (HTML)"))
        if (folder / sheet.PDF_NAME).exists():
            links.append(download_link("dt-sheet-pdf dt-secondary", f"setup_sheet_{rec.design_id}.pdf", "application/pdf",
                                       (folder / sheet.PDF_NAME).read_bytes(), "Setup sheet (PDF)"))
        self.download.value = "".join(links)
        return folder

    def _step(self, i, text):
        self.progress.value = i
        self.progress_label.value = f"{i + 1}/4 {html.escape(text)}"

    # -- layout --------------------------------------------------------------------------------
    def widget(self):
        w = self.w
        e = self.errors
        patient = w.VBox([
            w.HTML("<div class='dt-section-title'>1. Patient</div>"),
            self.mode, self._rows["height"], self._rows["sex"], self._rows["percentile"],
            w.HBox([self.side, e["side"]]),
            w.HBox([self.axes, self.clear_axes, self.axes_hint]), e["axes"],
        ])
        envelope = w.VBox([w.HTML("<div class='dt-section-title'>2. Therapy envelope</div>"
                                  "<span class='dt-hint'>Range of motion (deg); filled in with the usual range.</span>"),
                           w.HBox([self.rom["rom_talocrural_lo"], self.rom["rom_talocrural_hi"]]),
                           w.HBox([self.rom["rom_subtalar_lo"], self.rom["rom_subtalar_hi"]]), e["rom"],
                           *[w.HBox([t, e[field_of(k)]]) if field_of(k) != "therapy_torque_nm" or k.endswith(".st")
                             else t for k, t in self.envelope.items()],
                           self.load_hint, self.mass_hint])
        actions = w.VBox([w.HBox([self.design_button, self.optimise_button, self.build_button, self.progress,
                                  self.progress_label], layout=w.Layout(flex_flow="row wrap")),
                          self.status, self.warning, self.force, e["other"], self.download])
        actions.add_class("dt-actions")
        header = w.HTML(CSS + "<h1>Ankle rehabilitation robot for one patient</h1>"
                        "<p>Enter the patient and press <b>Design</b> (or Enter). Read the checks and look at the robot "
                        "in 3D. Then <b>Build parts</b> and download the files for the printer and the setup sheet "
                        "for the technician.</p>")
        # the actions right under the form: after Design, Build parts and the downloads are where Design was
        programs = w.VBox([w.HTML("<div class='dt-section-title'>3. Motion program (after Design)</div>"),
                           w.HBox([self.exercise, self.rom_share, self.reps, self.program_button],
                                  layout=w.Layout(flex_flow="row wrap")),
                           self.program_out])
        app = w.VBox([header, patient, envelope, actions, self.results, programs, self.run_panel.widget()])
        app.add_class("dt-app")
        return app

    def show(self):
        from IPython.display import display

        display(self.widget())
