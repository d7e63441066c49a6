"""Why no buildable design passes, and the nearest option (issue 30: "where no design fits a patient, the
reason and the nearest option"). Read after ``optimize_buildable`` returns an optimum that fails: the search
without parts (:func:`~designtool.batch.parts_check.optimize_note`) says whether the model alone finds a
passing design; its parts' violations say what stops it being built; the levers are named with the figure
each would need. The CLI (``design --optimize``) and the app (Optimise) print the same text."""
from __future__ import annotations

import dataclasses
import math
import re

from .parts_check import optimize_note, parts_violations

MAX_REASONS = 3  # kinds of parts' faults named (the most frequent first)


@dataclasses.dataclass(frozen=True)
class Advice:
    """The failing optimum's verdict, what the search without parts finds, the parts' faults that stop it
    (one example per kind, with its count) and the levers, each with its figure."""

    failed: tuple  # names of the optimum's failing checks
    peak_n: float  # the optimum's required peak tension
    model_peak_n: float | None  # the search without parts: its optimum's peak, when it passes every check
    model_radii_mm: tuple | None  # its (platform, base) radii
    reasons: tuple  # ((example violation, count), ...)
    levers: tuple  # sentences

    def text(self, option="--optimize") -> str:
        g = lambda v: f"{v:.1f} N" if math.isfinite(v) else "not held"  # noqa: E731
        out = [f"{option} finds no buildable design passing every check (best {g(self.peak_n)}, failing "
               f"{', '.join(self.failed)})"]
        if self.model_peak_n is not None:
            rp, rb = self.model_radii_mm
            why = "; ".join(f"{v} ({n} such)" if n > 1 else v for v, n in self.reasons) or "no fault named"
            out.append(f"the search without parts finds {g(self.model_peak_n)} (radii {rp:.1f} / {rb:.1f} mm), "
                       f"but its parts fail: {why}")
        else:
            out.append("the search without parts finds no design passing every check either")
        if self.levers:
            out.append("nearest options: " + "; ".join(self.levers))
        return "; ".join(out) + "."


def _kinds(violations):
    """Violations grouped by their text with every number taken out: ((first example, count), ...), the most
    frequent kind first."""
    seen = {}
    for v in violations:
        k = re.sub(r"-?\d+(\.\d+)*", "#", v)
        first, n = seen.get(k, (v, 0))
        seen[k] = (first, n + 1)
    return tuple(sorted(seen.values(), key=lambda e: -e[1]))


def advise(result, spec, options=None, printer=None) -> Advice | None:
    """The advice for ``result`` (an ``OptimizeResult`` of ``optimize_buildable``), None when its optimum
    passes. ``spec``, ``options``, ``printer``: those of the optimisation."""
    from ..cad import build

    o = result.optimum
    if o.passed:
        return None
    peak = float(o.actuation.envelope.required_peak_n)
    note = optimize_note(spec, options, printer)
    m = note.optimum
    model_peak = model_radii = None
    reasons = ()
    if m.passed:
        model_peak = float(m.actuation.envelope.required_peak_n)
        model_radii = (float(m.layout.robot_platform_radius_mm), float(m.layout.robot_base_radius_mm))
        reasons = _kinds(parts_violations(m))[:MAX_REASONS]
    levers = []
    t_max = next((float(c.limit) for c in o.checks if c.name == "therapy_envelope"), None)
    if set(o.failed_checks) == {"therapy_envelope"} and math.isfinite(peak) and t_max is not None:
        levers.append(f"a cable tension limit of at least {math.ceil(peak)} N (--t-max-n; now {t_max:g} N) passes "
                      "this buildable design, the cable's strength and the motor still checked")
    bound = build.max_platform_radius_mm(printer)
    if model_radii is not None and model_radii[0] >= bound - 0.5:
        levers.append(f"a larger bed (--printer): the one-piece bridge bounds the platform ring at {bound:.1f} mm, "
                      "where the search without parts stops")
    if model_peak is not None:
        levers.append("a reconfigurable size whose hole settings fit the patient (designtool sizes --reconfigure, "
                      "then accommodation --size FILE:LABEL)")
    return Advice(tuple(o.failed_checks), peak, model_peak, model_radii, reasons, tuple(levers))
