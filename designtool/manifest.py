"""The design manifest: one JSON document per design, schema ``designtool.design/1``.

:func:`build_design` runs the whole chain for a patient (ankle model -> synthesis -> workspace ->
screw analysis -> collision) and returns an immutable :class:`Design`; :meth:`Design.to_json` is
the manifest (mm and degrees), described by ``designtool/design.schema.json``. Later floors (CAD,
simulation, statics) read the manifest, never the kinematics.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import pathlib
import tempfile

import numpy as np

from . import __version__, collision, statics, synthesis, validate
from .ankle import AnkleModel, PatientSpec, build_ankle_model

SCHEMA_NAME = "designtool.design/1"
SCHEMA_PATH = pathlib.Path(__file__).with_name("design.schema.json")
DEFAULT_MAX_STROKE_MM = 100.0  # documented default actuator stroke budget per cable
GRID_N = 21  # ROM grid for strokes, antagonism and clearance


@dataclasses.dataclass(frozen=True)
class Check:
    name: str
    passed: bool
    value: float
    limit: float
    detail: str

    def to_json(self):
        return {"name": self.name, "passed": bool(self.passed), "value": float(self.value),
                "limit": float(self.limit), "detail": self.detail}


@dataclasses.dataclass(frozen=True)
class Design:
    model: AnkleModel
    layout: synthesis.Layout
    rom_deg: dict
    poses_deg: tuple
    neutral_lengths_mm: np.ndarray
    min_lengths_mm: np.ndarray
    max_lengths_mm: np.ndarray
    coronal: collision.CoronalSection
    clearance: collision.Clearance
    moments_neutral: np.ndarray  # (4, 2) N*mm per N
    checks: tuple
    design_id: str

    @property
    def passed(self):
        return all(c.passed for c in self.checks)

    def to_json(self):
        m, L = self.model, self.layout
        pa, ba = L.anchor_angles_deg("origin")
        pp, bp = L.anchor_angles_deg("pivot")
        poses = []
        for tc, st in self.poses_deg:
            lengths = L.cable_lengths(np.radians([tc]), np.radians([st]))[0]
            poses.append({"talocrural_deg": float(tc), "subtalar_deg": float(st), "cable_length_mm": lengths.tolist()})
        s = m.sensor
        return {
            "schema": SCHEMA_NAME,
            "designtool_version": __version__,
            "design_id": self.design_id,
            "patient": {"height_mm": m.patient.height_mm, "side": m.patient.side, "sex": m.patient.sex,
                        "percentile": m.patient.percentile, "axes_variant": m.patient.axes_variant,
                        "axis_source": m.patient.axes_source},
            "proportions": {"foot_width_mm": m.foot_width_mm, "foot_length_mm": m.foot_length_mm,
                            "ankle_height_mm": m.ankle_height_mm},
            "radii_mm": {"sensor_platform": s.platform_radius_mm, "sensor_base": s.base_radius_mm,
                         "robot_platform": L.robot_platform_radius_mm, "robot_base": L.robot_base_radius_mm,
                         "sensor_module": s.module_radius_mm},
            "platform_z_mm": s.platform_z_mm,
            "axes": {"talocrural": m.tc.to_json(), "subtalar": m.st.to_json()},
            "reference_points_mm": {k: getattr(m, k).tolist() for k in ("r1", "r2", "M1", "M2", "N1", "N2")},
            "common_perpendicular": {"talocrural_foot": L.perpendicular_tc_foot.tolist(),
                                     "subtalar_foot": L.perpendicular_st_foot.tolist(),
                                     "length_mm": L.common_perpendicular_length_mm},
            "pivot": {"base": L.pivot_base.tolist(), "platform": L.pivot_platform.tolist()},
            "half_angles_deg": {"gamma12": float(np.degrees(L.gamma12_rad)), "gamma21": float(np.degrees(L.gamma21_rad))},
            "anchors": [{"cable": i + 1, "platform": L.platform_anchors[i].tolist(), "base": L.base_anchors[i].tolist(),
                         "platform_angle_deg": float(pa[i]), "base_angle_deg": float(ba[i]),
                         "platform_angle_about_pivot_deg": float(pp[i]), "base_angle_about_pivot_deg": float(bp[i])}
                        for i in range(4)],
            "cables": {"neutral_length_mm": self.neutral_lengths_mm.tolist(), "min_length_mm": self.min_lengths_mm.tolist(),
                       "max_length_mm": self.max_lengths_mm.tolist(),
                       "stroke_mm": (self.max_lengths_mm - self.min_lengths_mm).tolist(),
                       "moment_arm_neutral_mm": {"talocrural": self.moments_neutral[:, 0].tolist(),
                                                 "subtalar": self.moments_neutral[:, 1].tolist()}},
            "rom_deg": {k: list(v) for k, v in self.rom_deg.items()},
            "poses": poses,
            "sensors": {"module_centers": s.module_centers.tolist(), "wire_exits": s.wire_exits.tolist(),
                        "markers0": s.markers0.tolist(),
                        "neutral_lengths_mm": s.wire_lengths(s.markers0).tolist()},
            "collision": {"coronal_arc_deg": self.coronal.arc_deg, "min_clearance_mm": self.clearance.min_clearance_mm,
                          "clearance_limit_mm": self.clearance.clearance_mm, "body_radius_mm": self.coronal.body_radius_mm,
                          "violations": self.clearance.violations},
            "checks": [c.to_json() for c in self.checks],
        }


def _design_id(model, rom, poses, clearance_mm, max_stroke_mm):
    norm = {
        "method": "turmell-bot/1", "height_mm": round(model.patient.height_mm, 6), "side": model.patient.side,
        "sex": model.patient.sex, "axes": [np.round(model.tc.twist, 9).tolist(), np.round(model.st.twist, 9).tolist()],
        "rom": {k: list(v) for k, v in rom.items()}, "poses": [list(p) for p in poses],
        "clearance_mm": clearance_mm, "max_stroke_mm": max_stroke_mm,
    }
    blob = json.dumps(norm, sort_keys=True, separators=(",", ":")).encode()
    return hashlib.sha256(blob).hexdigest()[:12]


def build_design(spec: PatientSpec = PatientSpec(), rom_deg=None, extra_poses_deg=(),
                 clearance_mm=collision.DEFAULT_CLEARANCE_MM, max_stroke_mm=DEFAULT_MAX_STROKE_MM) -> Design:
    """Synthesize and check a design (Turmell-Bot sections 2.3-3)."""
    rom = synthesis.validate_rom(rom_deg or synthesis.DEFAULT_ROM_DEG)
    extra = []
    for i, (tc, st) in enumerate(extra_poses_deg):
        tc = validate.in_range(f"pose[{i}].talocrural_deg", tc, *rom["talocrural"], unit="deg")
        st = validate.in_range(f"pose[{i}].subtalar_deg", st, *rom["subtalar"], unit="deg")
        extra.append((tc, st))
    clearance_mm = validate.in_range("clearance_mm", clearance_mm, 0, 100, unit="mm")
    max_stroke_mm = validate.in_range("max_stroke_mm", max_stroke_mm, 0, 1000, lo_open=True, unit="mm")
    model = build_ankle_model(spec)
    layout = synthesis.layout_for(model)
    (a, b), (c, d) = rom["talocrural"], rom["subtalar"]
    poses = ((0.0, 0.0), (a, c), (a, d), (b, c), (b, d), *extra)
    t1, t2 = synthesis.rom_grid(rom, GRID_N)
    lengths = layout.cable_lengths(t1, t2)
    neutral = layout.cable_lengths(0.0, 0.0)[0]
    moments = layout.moment_arms(t1, t2)
    ant = synthesis.antagonism(moments)
    s = model.sensor
    coronal = collision.coronal_section(model.patient.height_mm, s.platform_radius_mm, s.base_radius_mm,
                                        model.proportions.foot_width, model.proportions.ankle_height)
    clear = collision.clearance_3d(layout, model.r1, s.pm0, coronal.body_radius_mm, t1, t2, clearance_mm)
    stroke = lengths.max(0) - lengths.min(0)
    rom_max = max(abs(a), abs(b))
    n_bad = int(np.sum(~ant["antagonistic"]))
    min_arm = float(np.abs(moments).min())
    fc = statics.force_closure_planar(np.swapaxes(moments, -1, -2))
    checks = (
        Check("force_closure", bool(fc.all()), float(fc.mean()), 1.0,
              f"share of the {GRID_N} x {GRID_N} ROM grid where the cables balance any TC/ST moment"),
        Check("equal_neutral_lengths", float(np.ptp(neutral)) < 1e-6, float(np.ptp(neutral)), 1e-6,
              "spread of the four neutral cable lengths (mm)"),
        Check("no_singularity", n_bad == 0, float(n_bad), 0.0,
              f"poses x joints without a cable turning each way by more than {synthesis.SINGULAR_TOL_MM} mm "
              f"(grid {GRID_N} x {GRID_N}); smallest |moment arm| {min_arm:.2f} mm"),
        Check("clearance", clear.min_clearance_mm >= clearance_mm, clear.min_clearance_mm, clearance_mm,
              "smallest cable-to-body distance over the ROM grid (mm)"),
        Check("coronal_arc_covers_rom", coronal.arc_deg >= rom_max, coronal.arc_deg, rom_max,
              "coronal-section arc before contact (deg) against the largest TC excursion"),
        Check("stroke_within_limits", float(stroke.max()) <= max_stroke_mm and float(lengths.min()) > 0,
              float(stroke.max()), max_stroke_mm, "largest cable stroke over the ROM (mm)"),
    )
    did = _design_id(model, rom, poses, clearance_mm, max_stroke_mm)
    return Design(model, layout, rom, poses, neutral, lengths.min(0), lengths.max(0), coronal, clear,
                  layout.moment_arms(0.0, 0.0)[0], checks, did)


def summary_text(d: Design):
    j = d.to_json()
    p = j["patient"]
    lines = [f"Design {j['design_id']}  H = {p['height_mm']:.1f} mm  {p['side']}  axes = {p['axis_source']}",
             f"  pivot (base) = ({j['pivot']['base'][0]:.2f}, {j['pivot']['base'][1]:.2f}) mm, "
             f"common perpendicular {j['common_perpendicular']['length_mm']:.2f} mm, "
             f"gamma12 = {j['half_angles_deg']['gamma12']:.2f} deg",
             f"  robot radii: platform {j['radii_mm']['robot_platform']:.2f} mm, base {j['radii_mm']['robot_base']:.2f} mm,"
             f" platform plane z = {j['platform_z_mm']:.2f} mm",
             "  cable  platform angle  base angle  (about pivot)     neutral   min      max      stroke [mm]"]
    for i, a in enumerate(j["anchors"]):
        c = j["cables"]
        lines.append(f"  {i + 1}      {a['platform_angle_deg']:8.2f}       {a['base_angle_deg']:8.2f}    "
                     f"({a['platform_angle_about_pivot_deg']:8.2f})      {c['neutral_length_mm'][i]:7.2f}  "
                     f"{c['min_length_mm'][i]:7.2f}  {c['max_length_mm'][i]:7.2f}  {c['stroke_mm'][i]:6.2f}")
    lines.append(f"  coronal arc {j['collision']['coronal_arc_deg']:.1f} deg, min clearance "
                 f"{j['collision']['min_clearance_mm']:.1f} mm")
    for c in j["checks"]:
        lines.append(f"  [{'pass' if c['passed'] else 'FAIL'}] {c['name']}: {c['value']:.4g} (limit {c['limit']:.4g})")
    return "\n".join(lines)


def atomic_write_text(path, text):
    """Write ``text`` to ``path`` through a temporary file in the same folder and a rename."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def schema():
    return json.loads(SCHEMA_PATH.read_text())


def validate_manifest(doc):
    """Raise ``ValueError`` naming the first schema violation of a manifest document."""
    import jsonschema

    try:
        jsonschema.validate(doc, schema())
    except jsonschema.ValidationError as e:
        where = "/".join(str(p) for p in e.absolute_path) or "(root)"
        raise ValueError(f"design manifest: {where}: {e.message}") from None
    return doc


def load_manifest(path):
    return validate_manifest(validate.read_json("design file", path))


def dumps(doc):
    return json.dumps(doc, indent=2, sort_keys=False) + "\n"


# -- CLI -------------------------------------------------------------------------------------
def add_cli(sub, name):
    from .cli import add_patient_options

    q = sub.add_parser(name, help="synthesize the cable robot and write its manifest")
    add_patient_options(q)
    q.add_argument("--rom-tc", type=float, nargs=2, metavar=("LO", "HI"), help="talocrural range, deg (default -20 20)")
    q.add_argument("--rom-st", type=float, nargs=2, metavar=("LO", "HI"), help="subtalar range, deg (default -15 15)")
    q.add_argument("--pose", type=float, nargs=2, action="append", default=[], metavar=("TC", "ST"),
                   help="extra pose in deg (repeatable)")
    q.add_argument("--clearance-mm", type=float, default=collision.DEFAULT_CLEARANCE_MM)
    q.add_argument("--max-stroke-mm", type=float, default=DEFAULT_MAX_STROKE_MM)
    q.add_argument("--json", action="store_true", help="print the manifest as JSON")
    q.add_argument("--out", metavar="FILE", help="also write the manifest to FILE")
    q.set_defaults(func=cmd_design)


def design_from_args(a):
    from .cli import spec_from_args

    rom = dict(synthesis.DEFAULT_ROM_DEG)
    if getattr(a, "rom_tc", None):
        rom["talocrural"] = tuple(a.rom_tc)
    if getattr(a, "rom_st", None):
        rom["subtalar"] = tuple(a.rom_st)
    return build_design(spec_from_args(a), rom, [tuple(p) for p in getattr(a, "pose", [])],
                        getattr(a, "clearance_mm", collision.DEFAULT_CLEARANCE_MM),
                        getattr(a, "max_stroke_mm", DEFAULT_MAX_STROKE_MM))


def cmd_design(a):
    d = design_from_args(a)
    doc = validate_manifest(d.to_json())
    if a.out:
        atomic_write_text(a.out, dumps(doc))
    print(dumps(doc) if a.json else summary_text(d), end="" if a.json else "\n")
    return 0
