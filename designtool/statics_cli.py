"""``designtool statics``: motion-mode statics of the CABLEankle or of a Turmell-Bot design."""
from __future__ import annotations

import numpy as np

from . import cableankle, statics, turmell_statics, validate

MODES = ("dfpf", "inev", "abad", "tc", "st", "all")


def add_cli(sub, name):
    q = sub.add_parser(name, help="cable tensions, joint reaction and motor power over the motion modes")
    q.add_argument("--mechanism", default="cableankle", help="cableankle (reconstructed geometry) or a design manifest FILE")
    q.add_argument("--mode", default="all", help="dfpf, inev, abad (CABLEankle); tc, st (design); all")
    q.add_argument("--mass-kg", type=float, default=cableankle.DEFAULT_MASS_KG)
    q.add_argument("--pulley-mm", type=float, default=cableankle.DEFAULT_PULLEY_MM)
    q.add_argument("--samples", type=int, default=51)
    q.add_argument("--t-min-n", type=float, default=statics.DEFAULT_T_MIN_N)
    q.add_argument("--t-max-n", type=float, default=statics.DEFAULT_T_MAX_N)
    q.add_argument("--objective", default="min-norm", help="min-norm or min-max")
    q.add_argument("--posture", default="lying", help="design only: lying (default) or sitting")
    q.add_argument("--battery-mah", type=float, default=cableankle.DEFAULT_BATTERY_MAH)
    q.add_argument("--battery-v", type=float, default=cableankle.DEFAULT_BATTERY_V)
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=cmd_statics)


def run(a):
    """Validate everything first, then compute; returns the JSON document."""
    validate.one_of("mode", a.mode, MODES)
    validate.one_of("objective", a.objective, statics.OBJECTIVES)
    statics._check_bounds(a.t_min_n, a.t_max_n)
    validate.in_range("mass_kg", a.mass_kg, 0, 50, unit="kg")
    validate.in_range("pulley_mm", a.pulley_mm, 0, 1000, lo_open=True, unit="mm")
    common = dict(samples=a.samples, mass_kg=a.mass_kg, pulley_mm=a.pulley_mm, t_min=a.t_min_n, t_max=a.t_max_n,
                  objective=a.objective)
    if a.mechanism == "cableankle":
        allowed = tuple(cableankle.CABLEANKLE_MODES)
        modes = allowed if a.mode == "all" else (a.mode,)
        validate.one_of("mode (for the CABLEankle)", modes[0], allowed)
        g = cableankle.RECONSTRUCTED
        results = [cableankle.simulate_mode(m, g, **common) for m in modes]
        names = ("alpha_deg", "beta_deg", "gamma_deg")
        geometry = {"name": g.name, "reconstructed": g.reconstructed, "shank_points_mm": g.shank_points.tolist(),
                    "foot_points_mm": g.foot_points.tolist(), "joint": "spherical at the origin",
                    "rotation": "R = Rz(alpha) Ry(beta) Rx(gamma)", "com_mm_foot_frame": list(cableankle.DEFAULT_COM_MM),
                    "gravity_dir": [0.0, 0.0, -1.0]}
    else:
        from .manifest import load_manifest

        doc = load_manifest(a.mechanism)
        modes = turmell_statics.TURMELL_MODES if a.mode == "all" else (a.mode,)
        validate.one_of("mode (for a design)", modes[0], turmell_statics.TURMELL_MODES)
        validate.one_of("posture", a.posture, tuple(turmell_statics.POSTURES))
        results = [turmell_statics.simulate_mode(doc, m, posture=a.posture, **common) for m in modes]
        names = ("talocrural_deg", "subtalar_deg")
        geometry = {"design_id": doc["design_id"], "axes": doc["axes"], "anchors": doc["anchors"],
                    "joint": "TC hinge then ST hinge (PoE)", "com_mm_neutral": turmell_statics.default_com(doc).tolist(),
                    "gravity_dir": list(turmell_statics.POSTURES[a.posture])}
    modes_json = [r.to_json(names) for r in results]
    peak = max(m["maxima"]["max_total_power_w"] for m in modes_json)
    mean = float(np.mean([m["maxima"]["mean_total_power_w"] for m in modes_json]))
    out = {"schema": "designtool.statics/1", "mechanism": a.mechanism, "geometry": geometry,
           "settings": {"mass_kg": a.mass_kg, "pulley_mm": a.pulley_mm, "t_min_n": a.t_min_n, "t_max_n": a.t_max_n,
                        "objective": a.objective, "duration_s": cableankle.MODE_DURATION_S, "gravity_mm_s2": statics.GRAVITY_MM_S2},
           "modes": modes_json,
           "power": {"peak_total_w": peak, "mean_total_w": mean,
                     "battery_hours_at_mean": cableankle.battery_hours(mean, a.battery_mah, a.battery_v),
                     "battery_hours_at_peak": cableankle.battery_hours(peak, a.battery_mah, a.battery_v)}}
    return out


def cmd_statics(a):
    from .cli import dumps

    out = run(a)
    if a.json:
        print(dumps(out))
        return 0
    print(f"Statics of {out['mechanism']}" + (" (reconstructed geometry)" if out["geometry"].get("reconstructed") else ""))
    print("mode   length change [mm]                 max T [N]  max joint force [N]  max power [W]  feasible")
    for m in out["modes"]:
        x = m["maxima"]
        print(f"{m['mode']:6s} " + " ".join(f"{v:7.2f}" for v in x["length_change_mm"])
              + f"   {x['max_tension_n']:8.2f}  {x['max_joint_force_n']:14.2f}  {x['max_total_power_w']:13.4f}  {x['all_feasible']}")
    p = out["power"]
    print(f"battery: {p['battery_hours_at_mean']:.1f} h at the mean power, {p['battery_hours_at_peak']:.1f} h at the peak")
    return 0
