"""Printed sizes and population accommodation (docs/population.md).

A :class:`PrintedSize` fixes what is printed: the robot platform and base radii (rings centred on the
pivot), the platform slider range for the foot length and the rings' hole step. A patient *fits* a
size when :func:`designtool.design.build_design` with the size's options (``PrintedSize.options``)
passes every check: the robot is re-synthesized for the patient's own axes on the size's radii, its
anchor angles about the pivot are snapped to the ring holes, and the named checks run over the ROM
grid. :func:`accommodation` evaluates the same checks for many patients at once (numpy over patients
and poses); a test re-checks sampled verdicts with ``build_design`` both ways.

Sizes are scaled from a design stature ``H_s`` the way the published design is (Turmell-Bot section
2.3): robot platform radius ``0.8 * 1.2 * foot_width * H_s``, base ``1.3`` times that, slider centred
on ``foot_length * H_s`` with a stated travel. :func:`choose_sizes` picks the fewest design statures
whose union fits a target share by an exact dynamic programme over sorted candidates (exact when
each patient's fitting candidates are contiguous; the count of patients for whom that fails is
reported), checked against :func:`brute_force_sizes` in the tests.
"""
from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from ..core import inputs
from ..design import vectorized
from ..design.pipeline import ANCHOR_STEP_RANGE_DEG, ROBOT_RADIUS_RANGE_MM, DesignOptions, build_design
from ..mechanism import actuation as _actuation, collision, envelope as _envelope, loads as _loads, statics, synthesis
from ..patient import anthropometry
from ..patient.ankle import SENSOR_BASE_FACTOR, SENSOR_PLATFORM_FACTOR
from ..patient.population import Patients

LOAD_CHECKS = ("therapy_envelope", "cable_strength")

DEFAULT_SLIDER_TRAVEL_MM = synthesis.FOOT_TRAVEL_MM  # the sole plates' foot-length travel of a printed size (the parts' own figure)
POPULATION_GRID_N = vectorized.POPULATION_GRID_N
CHECK_NAMES = ("foot_length_in_slider", "force_closure", "equal_neutral_lengths", "no_singularity", "clearance",
               "coronal_arc_covers_rom", "stroke_within_limits")
# Hook for further checks (e.g. the therapy envelope): name -> function(patients, size, options, grid_n)
# returning (passed (n,) bool, value (n,) float). A name added here must also be a check of build_design.
EXTRA_CHECKS: dict = {}
POSE_BLOCK = 40_000  # patients x poses per block of the compiled checks (fewer numpy calls around the kernel; 10,000
# before it, to keep numpy's temporaries in cache: 7.2 -> 5.6 s CPU for 100,000 patients, 160,000 5.9 s)


@dataclasses.dataclass(frozen=True)
class PrintedSize:
    """One printed size: robot radii (mm), slider range for the foot length (mm), ring step (deg)."""

    label: str
    robot_platform_radius_mm: float
    robot_base_radius_mm: float
    foot_length_min_mm: float
    foot_length_max_mm: float
    anchor_step_deg: float = synthesis.RING_HOLE_STEP_DEG
    design_height_mm: float | None = None  # the stature it was scaled from, if any

    def checked(self):
        rp = inputs.in_range(f"size {self.label}: robot_platform_radius_mm", self.robot_platform_radius_mm,
                             *ROBOT_RADIUS_RANGE_MM, unit="mm")
        rb = inputs.in_range(f"size {self.label}: robot_base_radius_mm", self.robot_base_radius_mm,
                             *ROBOT_RADIUS_RANGE_MM, unit="mm")
        lo = inputs.in_range(f"size {self.label}: foot_length_min_mm", self.foot_length_min_mm, 0, 500, unit="mm")
        hi = inputs.in_range(f"size {self.label}: foot_length_max_mm", self.foot_length_max_mm, lo, 500, unit="mm")
        step = self.anchor_step_deg
        if isinstance(step, bool) or step != 0:  # 0: no snapping
            step = inputs.in_range(f"size {self.label}: anchor_step_deg (0: no snapping)", step,
                                   *ANCHOR_STEP_RANGE_DEG, unit="deg")
        return dataclasses.replace(self, robot_platform_radius_mm=rp, robot_base_radius_mm=rb,
                                   foot_length_min_mm=lo, foot_length_max_mm=hi, anchor_step_deg=step)

    @property
    def snap_step_deg(self):
        """The step anchors snap to: the ring step, doubled (or more) on a ring too small for holes at
        that pitch (:func:`designtool.mechanism.synthesis.snap_step_deg`, as
        :func:`designtool.design.snap_anchors`); 0: no snapping."""
        if not self.anchor_step_deg:
            return 0.0
        return synthesis.snap_step_deg(self.robot_platform_radius_mm, self.robot_base_radius_mm, self.anchor_step_deg)

    @property
    def sensor_platform_radius_mm(self):
        return self.robot_platform_radius_mm / synthesis.ROBOT_RADIUS_FACTOR

    @property
    def sensor_base_radius_mm(self):
        return self.robot_base_radius_mm / synthesis.ROBOT_RADIUS_FACTOR

    @classmethod
    def scaled(cls, height_mm, label=None, slider_travel_mm=DEFAULT_SLIDER_TRAVEL_MM,
               anchor_step_deg=synthesis.RING_HOLE_STEP_DEG):
        """The published scaling at design stature ``height_mm`` (Turmell-Bot section 2.3)."""
        H = inputs.in_range("design_height_mm", height_mm, 1000, 2500, unit="mm")
        travel = inputs.in_range("slider_travel_mm", slider_travel_mm, 0, 300, unit="mm")
        prop = anthropometry.load_proportions()
        rp = synthesis.ROBOT_RADIUS_FACTOR * SENSOR_PLATFORM_FACTOR * prop.foot_width * H
        foot = prop.foot_length * H
        return cls(label or f"H{H:.0f}", rp, SENSOR_BASE_FACTOR * rp, foot - travel / 2, foot + travel / 2,
                   anchor_step_deg, H).checked()

    @classmethod
    def published(cls, **kw):
        """The size of the published design (H = 1753 mm)."""
        from ..patient.ankle import DEFAULT_HEIGHT_MM

        return cls.scaled(DEFAULT_HEIGHT_MM, "published", **kw)

    def options(self, base: DesignOptions = DesignOptions(), grid_n=None) -> DesignOptions:
        """``base`` with this size's radii, ring step and slider range (and ``grid_n`` if given)."""
        kw = {} if grid_n is None else {"grid_n": grid_n}
        return dataclasses.replace(base, robot_platform_radius_mm=self.robot_platform_radius_mm,
                                   robot_base_radius_mm=self.robot_base_radius_mm,
                                   anchor_step_deg=self.anchor_step_deg,
                                   foot_length_range_mm=(self.foot_length_min_mm, self.foot_length_max_mm), **kw)

    def to_doc(self):
        return {"label": self.label, "design_height_mm": self.design_height_mm,
                "robot_platform_radius_mm": self.robot_platform_radius_mm,
                "robot_base_radius_mm": self.robot_base_radius_mm,
                "sensor_platform_radius_mm": self.sensor_platform_radius_mm,
                "sensor_base_radius_mm": self.sensor_base_radius_mm,
                "foot_length_min_mm": self.foot_length_min_mm, "foot_length_max_mm": self.foot_length_max_mm,
                "anchor_step_deg": self.anchor_step_deg}

    @classmethod
    def from_doc(cls, doc, field="size"):
        if not isinstance(doc, dict):
            raise ValueError(f"{field}: must be an object")
        need = ("label", "robot_platform_radius_mm", "robot_base_radius_mm", "foot_length_min_mm",
                "foot_length_max_mm", "anchor_step_deg")
        missing = [k for k in need if k not in doc]
        if missing:
            raise ValueError(f"{field}: missing key(s) {', '.join(missing)}")
        return cls(str(doc["label"]), doc["robot_platform_radius_mm"], doc["robot_base_radius_mm"],
                   doc["foot_length_min_mm"], doc["foot_length_max_mm"], doc["anchor_step_deg"],
                   doc.get("design_height_mm")).checked()


@dataclasses.dataclass(frozen=True)
class Accommodation:
    """Per-patient verdicts of one size: ``passed[i, j]`` is check ``check_names[j]`` for patient i."""

    size: PrintedSize
    grid_n: int
    check_names: tuple
    passed: np.ndarray  # (n, k) bool
    values: np.ndarray  # (n, k)
    not_evaluated: tuple = ()  # checks of build_design that this evaluation does not run (see accommodation)

    @property
    def fits(self):
        return self.passed.all(1)

    @property
    def share(self):
        return float(self.fits.mean()) if len(self.fits) else 0.0

    @property
    def share_error(self):
        """Monte Carlo standard error of the share, ``sqrt(p (1 - p) / n)``."""
        return mc_error(self.share, len(self.fits))

    def failure_shares(self):
        """Share of all patients failing each check (a patient may fail several)."""
        return {c: float((~self.passed[:, j]).mean()) for j, c in enumerate(self.check_names)}

    def failed_names(self, i):
        return tuple(c for j, c in enumerate(self.check_names) if not self.passed[i, j])


def mc_error(p, n):
    return float(np.sqrt(max(p * (1 - p), 0.0) / n)) if n else 0.0


def design_check_names(options: DesignOptions):
    """Names of the checks ``build_design`` runs with ``options`` (one design of the default patient)."""
    from ..patient.ankle import PatientSpec

    key = repr(options)
    if key not in _DESIGN_CHECKS:
        _DESIGN_CHECKS[key] = tuple(c.name for c in build_design(PatientSpec(), options).checks)
    return _DESIGN_CHECKS[key]


_DESIGN_CHECKS: dict = {}


def accommodation(size: PrintedSize, patients: Patients, options: DesignOptions = DesignOptions(),
                  grid_n=POPULATION_GRID_N, only=None, per_patient=False, load_checks=True) -> Accommodation:
    """Verdicts of ``size`` for every patient, the checks of ``build_design(spec, size.options(options,
    grid_n))``. ``only`` (bool mask) restricts the expensive checks to some patients; the others get
    the cheap slider check only and count as failing every other check (used by the size chooser).

    A check of ``build_design`` that is neither vectorized here nor registered in :data:`EXTRA_CHECKS`
    (for example a new load check) is listed in ``not_evaluated``; with ``per_patient=True`` it is run
    by ``build_design`` itself, patient by patient, for the patients who pass every other check (slow:
    for small samples and re-checks). The load checks (therapy envelope, cable strength) are vectorized
    where the package has them (the envelope by the closed-form required peak,
    :func:`envelope.box_peak_tensions`, which equals the exact solver's); ``load_checks=False`` leaves
    them out (listed in ``not_evaluated``)."""
    size = size.checked()
    opts = size.options(options, grid_n).checked()
    n = len(patients)
    names = CHECK_NAMES + tuple(EXTRA_CHECKS)
    design_names = design_check_names(opts)
    loaded = load_checks and all(c in design_names for c in LOAD_CHECKS)
    if loaded:
        names += LOAD_CHECKS
    motor = loaded and "motor_capacity" in design_names  # the design's tenth check, vectorized (issue 31 point 16)
    if motor:
        names += ("motor_capacity",)
    mspec = vectorized.motor_spec(opts) if motor else None
    missing = tuple(c for c in design_names if c not in names)
    passed = np.zeros((n, len(names)), bool)
    values = np.full((n, len(names)), np.nan)
    L = patients.foot_length_mm
    passed[:, 0] = (L >= size.foot_length_min_mm) & (L <= size.foot_length_max_mm)
    values[:, 0] = L
    idx = np.arange(n) if only is None else np.flatnonzero(only)
    if idx.size:
        prop = anthropometry.load_proportions()
        sub = patients.take(idx)
        w1, w2, r1, r2, zp = vectorized.patient_axes(sub, prop)
        rp, rb = size.robot_platform_radius_mm, size.robot_base_radius_mm
        P0, B = vectorized.anchors(w1, w2, r1, r2, zp, rp, rb, size.snap_step_deg)
        t1 = np.radians(np.linspace(*opts.rom_deg["talocrural"], opts.grid_n))
        t2 = np.radians(np.linspace(*opts.rom_deg["subtalar"], opts.grid_n))
        block = max(1, POSE_BLOCK // (t1.size * t2.size))
        rs = sub.foot_width_mm / 2.0

        def run(rows, with_load):
            res = [np.empty(rows.size) for _ in range((10 if mspec is not None else 8) if with_load else 6)]
            load = patient_loads(sub.take(rows), prop, zp[rows], opts) if with_load else None
            for s0 in range(0, rows.size, block):
                r_ = rows[s0:s0 + block]
                ld = None if load is None else (load[0][s0:s0 + block], load[1][s0:s0 + block],
                                                load[2][s0:s0 + block], *load[3:])
                for r, v in zip(res, vectorized.kinematic_checks(w1[r_], w2[r_], r1[r_], r2[r_], P0[r_], B[r_], zp[r_], rs[r_],
                                                        t1, t2, ld, mspec if with_load else None)):
                    r[s0:s0 + block] = v
            return res

        res = run(np.arange(idx.size), loaded)
        fc_all, fc_share, n_bad, stroke, lmin, clear = res[:6]
        # neutral lengths: platform and base anchors share their angle about the pivot (snapped alike)
        neutral = np.sqrt(((B - P0) ** 2).sum(-1))
        spread = neutral.max(1) - neutral.min(1)
        arc = collision.coronal_arcs_deg(sub.height_mm, sub.foot_width_mm, size.sensor_platform_radius_mm,
                                         size.sensor_base_radius_mm, prop.ankle_height)
        rom_max = max(abs(v) for v in opts.rom_deg["talocrural"])
        cols = {
            "force_closure": (fc_all.astype(bool), fc_share),
            "equal_neutral_lengths": (spread < 1e-6, spread),
            "no_singularity": (n_bad == 0, n_bad),
            "clearance": (clear >= opts.clearance_mm, clear),
            "coronal_arc_covers_rom": (arc >= rom_max, arc),
            "stroke_within_limits": ((stroke <= opts.max_stroke_mm) & (lmin > 0), stroke),
        }
        for name, fn in EXTRA_CHECKS.items():
            cols[name] = fn(sub, size, opts, opts.grid_n)
        if loaded:
            cols.update(population_load_checks(res[6], res[7], opts))
        if motor:
            cols["motor_capacity"] = (res[8].astype(bool), res[9])
        for j, name in enumerate(names[1:], 1):
            ok, val = cols[name]
            passed[idx, j] = ok
            values[idx, j] = val
    if missing and per_patient:
        names += missing
        passed = np.concatenate([passed, np.ones((n, len(missing)), bool)], 1)
        values = np.concatenate([values, np.full((n, len(missing)), np.nan)], 1)
        for i in np.flatnonzero(passed.all(1)):
            got = {c.name: c for c in build_design(patients.spec(int(i)), opts).checks}
            for j, c in enumerate(missing, len(names) - len(missing)):
                passed[i, j], values[i, j] = got[c].passed, got[c].value
        missing = ()
    return Accommodation(size, opts.grid_n, names, passed, values, missing)


def patient_loads(patients, prop, zp, opts):
    """Foot mass, CoM at neutral and gravity direction of every patient (:func:`loads.foot_loads`, the
    vectorized :func:`loads.patient_load` of the design's load case), the therapy box corners (N*mm)
    and t_min."""
    case = opts.load_case.checked()
    n = len(patients)
    H = patients.height_mm
    _, mass, com, gdir = _loads.foot_loads(case, H, patients.sex, patients.foot_length_mm, prop.ankle_height * H, zp)
    g = np.broadcast_to(gdir, (n, 3))
    tc, st = (1000.0 * v for v in case.therapy_torque_nm)
    return mass, com, g, _envelope.corners(tc, st), opts.actuation.checked().t_min_n


def population_load_checks(required_peak, largest_finite, opts):
    """``therapy_envelope`` and ``cable_strength`` of :func:`designtool.design.load_checks` per patient."""
    o = opts.actuation.checked()
    therapy = np.isfinite(required_peak) & (required_peak <= o.t_max_n)
    cables = _actuation.load_cables()
    need = o.safety_factor * o.capstan_factor * largest_finite  # NaN where no pose is held at all
    fin = np.isfinite(need)
    strength = np.full(need.size, np.nan)
    if o.cable is not None:  # the named cable for every patient (choose_cable's rule)
        strength[:] = cables[o.cable].breaking_strength_n
    else:  # choose_cable per patient: the first of the cables by (diameter, strength) (min's order) strong enough
        todo = fin.copy()
        for c in sorted(cables.values(), key=lambda c: (c.diameter_mm, c.breaking_strength_n)):
            hit = todo & (c.breaking_strength_n >= np.where(fin, need, np.inf))
            strength[hit] = c.breaking_strength_n
            todo &= ~hit
    with np.errstate(invalid="ignore"):
        ok = fin & (strength >= need)
    return {"therapy_envelope": (therapy, required_peak), "cable_strength": (ok, strength)}


# -- size sets ---------------------------------------------------------------------------------
def candidate_heights(patients: Patients, step_mm=20.0):
    """Design statures every ``step_mm`` over the sampled stature range (0.5 to 99.5 percentile)."""
    step = inputs.in_range("candidate_step_mm", step_mm, 1, 500, unit="mm")
    lo, hi = np.percentile(patients.height_mm, [0.5, 99.5])
    start = np.floor(lo / step) * step
    h = np.arange(start, hi + step, step)
    return h[(h >= 1000.0) & (h <= 2500.0)]  # the stature range a design accepts


def fit_matrix(sizes, patients, options=DesignOptions(), grid_n=POPULATION_GRID_N, per_patient=False):
    """(candidates, patients) bool: fits. The expensive checks run only where the slider fits."""
    rows = []
    for s in sizes:
        s = s.checked()
        L = patients.foot_length_mm
        in_slider = (L >= s.foot_length_min_mm) & (L <= s.foot_length_max_mm)
        rows.append(accommodation(s, patients, options, grid_n, only=in_slider, per_patient=per_patient).fits)
    return np.array(rows, bool).reshape(len(sizes), len(patients))


def choose_sizes(fit, k, weights=None):
    """Best patient counts covered by 1..``k`` candidates (rows of ``fit``, in design-stature order) and
    the chosen indices, by a dynamic programme. A patient counts at the first chosen candidate inside
    its run ``[lo, hi]`` of fitting candidates: ``gain(j, c) = #{p : j < lo_p <= c <= hi_p}`` and
    ``best_t(c) = max_{j < c} best_{t-1}(j) + gain(j, c)``. Exact when every patient's fitting candidates
    are contiguous (otherwise only the first run counts, a lower bound); returns the number of patients
    for whom that fails. Ties go to the lower indices. ``weights`` (per patient) counts weighted
    patients instead (e.g. to re-weight the sex mix without resampling)."""
    fit = np.asarray(fit, bool)
    C, N = fit.shape
    k = inputs.integer("max_sizes", k, 1, 1000)
    k = min(k, C)
    any_fit = fit.any(0)
    lo = np.argmax(fit, 0)
    hi = lo.copy()  # end of the first run of fitting candidates
    alive = any_fit.copy()
    while alive.any():
        nxt = hi + 1
        alive &= nxt < C
        alive[alive] = fit[nxt[alive], np.flatnonzero(alive)]
        hi = np.where(alive, nxt, hi)
    w = np.ones(N, np.int64) if weights is None else np.asarray(weights, float)
    cnt = np.zeros((C, C), w.dtype)
    np.add.at(cnt, (lo[any_fit], hi[any_fit]), w[any_fit])
    A = np.cumsum(cnt[:, ::-1], 1)[:, ::-1]  # A[l, c] = #{lo = l, hi >= c}
    Pre = np.vstack([np.zeros((1, C), w.dtype), np.cumsum(A, 0)])  # Pre[l, c] = sum_{l' < l} A[l', c]
    cols = np.arange(C)
    gain = Pre[cols + 1, cols][None, :] - Pre  # gain[j + 1, c] for j = -1 .. c - 1
    best = np.full((k + 1, C), -1, w.dtype)
    arg = np.full((k + 1, C), -1, int)
    best[1] = gain[0]
    for t in range(2, k + 1):
        for c in range(1, C):
            prev = best[t - 1, :c]
            tot = np.where(prev >= 0, prev + gain[1:c + 1, c], -1)
            j = int(np.argmax(tot))
            best[t, c], arg[t, c] = tot[j], j
    results = []
    for t in range(1, k + 1):
        c = int(np.argmax(best[t]))
        if best[t, c] < 0:
            results.append(results[-1])
            continue
        chosen, tt = [c], t
        while tt > 1:
            c = int(arg[tt, c])
            chosen.append(c)
            tt -= 1
        v = best[t].max()
        results.append((int(v) if weights is None else float(v), tuple(sorted(chosen))))
    broken = int((fit[:, any_fit].sum(0) != (hi - lo + 1)[any_fit]).sum())
    return results, broken


def brute_force_sizes(fit, k):
    """Best count covered by any ``k`` candidates, by trying every combination (small cases only)."""
    fit = np.asarray(fit, bool)
    best = (-1, ())
    for combo in itertools.combinations(range(fit.shape[0]), k):
        v = int(fit[list(combo)].any(0).sum())
        if v > best[0]:
            best = (v, combo)
    return best


# -- summaries ---------------------------------------------------------------------------------
STATURE_BAND_MM = 100.0


def breakdown(patients: Patients, fitted, reasons=None):
    """Fitted share per sex and per 100 mm stature band; ``reasons`` (n, k) bool of failed checks
    (only rows of patients not fitted are read) gives the share of the population failing each check."""
    fitted = np.asarray(fitted, bool)
    n = len(patients)
    by_sex = {}
    for sex in anthropometry.SEXES:
        m = patients.sex == sex
        by_sex[sex] = {"n": int(m.sum()), "fitted_share": float(fitted[m].mean()) if m.any() else None}
    bands = []
    H = patients.height_mm
    if n:
        lo = np.floor(H.min() / STATURE_BAND_MM) * STATURE_BAND_MM
        while lo <= H.max():
            m = (H >= lo) & (H < lo + STATURE_BAND_MM)
            if m.any():
                bands.append({"lo_mm": float(lo), "hi_mm": float(lo + STATURE_BAND_MM), "n": int(m.sum()),
                              "fitted_share": float(fitted[m].mean())})
            lo += STATURE_BAND_MM
    out = {"by_sex": by_sex, "by_stature_band": bands}
    if reasons is not None:
        names, bad = reasons
        out["outside_by_check"] = {c: float((bad[:, j] & ~fitted).mean()) if n else 0.0 for j, c in enumerate(names)}
    return out


def load_doc(options):
    """The population-wide load case of a run (therapy box and tension bound), for its JSON."""
    o = options.checked()
    return {"therapy_torque_nm": list(o.load_case.therapy_torque_nm), "t_max_n": o.actuation.t_max_n}


def accommodation_doc(acc: Accommodation, patients: Patients, source, population, samples, seed, spread_scale,
                      options, list_n=20):
    """Strict-JSON-ready summary of one size's accommodation with the first ``list_n`` patients' verdicts."""
    rows = []
    for i in range(min(list_n, len(patients))):
        r = patients.row(i)
        r["fits"] = bool(acc.fits[i])
        r["failed_checks"] = list(acc.failed_names(i))
        rows.append(r)
    return {
        "schema": "designtool.accommodation/1",
        "source": source,
        "size": acc.size.to_doc(),
        "population": population.to_doc(),
        "samples": int(samples), "seed": int(seed), "spread_scale": float(spread_scale),
        "grid": {"n": acc.grid_n, "rom_deg": {k: list(v) for k, v in options.rom_deg.items()}},
        "load_case": load_doc(options),
        "share": acc.share, "share_error": acc.share_error,
        "checks": list(acc.check_names), "design_checks_not_evaluated": list(acc.not_evaluated),
        "failure_shares": acc.failure_shares(),
        **breakdown(patients, acc.fits, (acc.check_names, ~acc.passed)),
        "patients": rows,
    }


def verdict_columns(acc: Accommodation, patients: Patients = None):
    """Extra CSV columns of a patients table: verdict and failed check names (``;``-separated) and, with
    ``patients``, the recipe: the ``designtool design`` command that re-checks the row on the size (the sex
    included: without it the men's body-mass and foot figures would be used)."""
    cols = {"fits": ["yes" if f else "no" for f in acc.fits],
            "failed_checks": [";".join(acc.failed_names(i)) for i in range(len(acc.fits))]}
    if patients is not None:
        cols["recipe"] = [patient_recipe(patients, i, acc.size, acc.grid_n) for i in range(len(acc.fits))]
    return cols


def patient_recipe(patients: Patients, i, size: PrintedSize, grid_n):
    """The ``designtool design`` command of patient ``i`` on ``size`` (one line, shell words; it starts with the
    command, not an option, so that no spreadsheet reads the cell as a formula and the CSV writer leaves it as it
    is, issue 31, 12)."""
    r = patients.row(i)
    s = size
    return " ".join(["designtool", "design", "--height-mm", repr(r["height_mm"]), "--sex", r["sex"], "--side", r["side"], "--angles",
                     repr(r["tc_transverse_deg"]), repr(r["tc_leg_deg"]), repr(r["st_inclination_deg"]),
                     repr(r["st_medial_deviation_deg"]), "--st-offset-mm", repr(r["st_offset_mm"]),
                     "--foot-length-mm", repr(r["foot_length_mm"]), "--foot-width-mm", repr(r["foot_width_mm"]),
                     "--robot-platform-radius-mm", repr(s.robot_platform_radius_mm),
                     "--robot-base-radius-mm", repr(s.robot_base_radius_mm), "--anchor-step-deg", repr(s.anchor_step_deg),
                     "--slider-range-mm", repr(s.foot_length_min_mm), repr(s.foot_length_max_mm),
                     "--grid-n", str(int(grid_n))])


@dataclasses.dataclass(frozen=True)
class SizeSet:
    """The chosen sizes and how they accommodate the sampled population."""

    target: float
    reached: bool
    sizes: tuple  # PrintedSize, in design-stature order
    size_shares: tuple  # share each size fits on its own
    share: float  # share fitted by at least one size
    best_by_count: tuple  # (k, share, design heights) for k = 1..max_sizes
    candidates_mm: tuple
    non_contiguous: int
    doc: dict
    patients: Patients = None  # the sample
    fit: np.ndarray = None  # (candidates, patients) bool, for re-weighting (notebook 07)


def size_set(population, target=0.95, max_sizes=4, samples=10_000, seed=0, spread_scale=1.0,
             options: DesignOptions = DesignOptions(), grid_n=POPULATION_GRID_N, candidate_step_mm=20.0,
             slider_travel_mm=DEFAULT_SLIDER_TRAVEL_MM, anchor_step_deg=synthesis.RING_HOLE_STEP_DEG,
             per_patient=False) -> SizeSet:
    """Fewest scaled sizes whose union fits at least ``target`` of a sampled population (module doc)."""
    target = inputs.in_range("target", target, 0, 1, lo_open=True)
    max_sizes = inputs.integer("max_sizes", max_sizes, 1, 20)
    grid_n = inputs.integer("grid_n", grid_n, 2, 101)
    patients = population.sample(samples, seed, spread_scale)
    n = len(patients)
    heights = candidate_heights(patients, candidate_step_mm)
    cands = [PrintedSize.scaled(h, f"H{h:.0f}", slider_travel_mm, anchor_step_deg) for h in heights]
    F = fit_matrix(cands, patients, options, grid_n, per_patient)
    results, broken = choose_sizes(F, max_sizes)
    need = int(np.ceil(target * n - 1e-9))
    union = [int(F[list(ix)].any(0).sum()) for _, ix in results]  # the programme's count is a lower bound
    k_star = next((i + 1 for i, v in enumerate(union) if v >= need), None)
    reached = k_star is not None
    count, idx = results[(k_star or len(results)) - 1]
    chosen = [dataclasses.replace(cands[j], label=f"S{i + 1}") for i, j in enumerate(idx)]
    fitted = F[list(idx)].any(0)
    # why the others fail: full checks on the chosen size whose slider centre is nearest their foot
    centres = np.array([(s.foot_length_min_mm + s.foot_length_max_mm) / 2 for s in chosen])
    nearest = np.abs(patients.foot_length_mm[:, None] - centres[None, :]).argmin(1)
    names = CHECK_NAMES + tuple(EXTRA_CHECKS)
    bad = np.zeros((n, len(names)), bool)
    for s_i, s in enumerate(chosen):
        m = (~fitted) & (nearest == s_i)
        if m.any():
            acc = accommodation(s, patients.take(m), options, grid_n, per_patient=per_patient)
            bad[m] = ~acc.passed[:, :len(names)]
            if acc.passed.shape[1] > len(names):  # checks run per patient: count them as the others
                extra = acc.check_names[len(names):]
                names += extra
                bad = np.concatenate([bad, np.zeros((n, len(extra)), bool)], 1)
                bad[m, -len(extra):] = ~acc.passed[:, -len(extra):]
    shares = tuple(float(F[j].mean()) for j in idx)
    # the share of each best set is its union's: the programme counts a patient in its first run of fitting
    # candidates only, a lower bound where a patient's runs are not contiguous (non_contiguous_patients)
    best = tuple((i + 1, float(F[list(ix)].any(0).mean()), tuple(float(heights[j]) for j in ix))
                 for i, (v, ix) in enumerate(results))
    share = float(fitted.mean())
    checked_opts = chosen[0].options(options, grid_n).checked()
    doc = {
        "schema": "designtool.sizes/1",
        "population": population.to_doc(), "samples": n, "seed": int(seed), "spread_scale": float(spread_scale),
        "grid": {"n": grid_n, "rom_deg": {k: list(v) for k, v in options.checked().rom_deg.items()}},
        "load_case": load_doc(options),
        "target": target, "max_sizes": max_sizes, "reached": reached, "checks": list(names),
        "design_checks_not_evaluated": [c for c in design_check_names(checked_opts) if c not in names],
        "method": {"scaling": "published (robot platform 0.8 x 1.2 x foot_width x H_s, base 1.3 x platform, "
                              "slider centred on foot_length x H_s)",
                   "chooser": "dynamic programme over design statures (exact for contiguous fit runs)",
                   "candidates_mm": [float(h) for h in heights], "candidate_step_mm": float(candidate_step_mm),
                   "slider_travel_mm": float(slider_travel_mm), "anchor_step_deg": float(anchor_step_deg),
                   "non_contiguous_patients": broken},
        "share": share, "share_error": mc_error(share, n),
        "sizes": [{**s.to_doc(), "share": sh, "share_error": mc_error(sh, n)} for s, sh in zip(chosen, shares)],
        "best_by_count": [{"sizes": k, "share": v, "design_heights_mm": list(h)} for k, v, h in best],
        "outside": {"share": 1.0 - share, **breakdown(patients, fitted, (names, bad))},
    }
    return SizeSet(target, reached, tuple(chosen), shares, share, best, tuple(float(h) for h in heights), broken, doc,
                   patients, F)
