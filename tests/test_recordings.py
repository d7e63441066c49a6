"""Turmell-Meter recordings (issue 28; docs/meter.md): a round trip (wire lengths simulated on the built meter's
geometry with modern_robotics' PoE, quantized to the ADS1115's resolution with Gaussian noise, written with the
csv module in the documented format, read back by ``designtool meter --recording``) gives the patient's axes
within the stated tolerance for the sizes of the issue; raw counts with a calibration line read the same; the
FSRs report lost contact and load share; bad input is one error line naming the line and column (exit 2)."""
import csv
import io
import json
import math
import re

import modern_robotics as mr
import numpy as np
import pytest

from designtool.cad.parts import meter as M
from designtool.cli.main import main
from designtool.design import build_design
from designtool.io.jsonio import dumps
from designtool.io.manifest import design_to_doc, record_of
from designtool.patient.ankle import PatientSpec

SIZES = {"default": {}, "female_p5": dict(sex="female", percentile=5.0), "male_p95": dict(sex="male", percentile=95.0),
         "h2100_left": dict(height_mm=2100.0, side="left")}
RESOLUTION_MM = 500.0 / (5.0 / 187.5e-6)  # the longest range chosen, a 500 mm ASM WS31C potentiometer (its datasheet) on the
# ADS1115 at +-6.144 V (TI SBAS444D: 187.5 uV per count, 5 V = 26 667 counts): 0.01875 mm
NOISE_MM = 0.05
TOL_DEG, TOL_MM = 0.5, 2.0  # docs/meter.md: the stated tolerance of a recording's axes (this noise and resolution)
WIRES = [f"{m}{w}" for m in "ABC" for w in (1, 2, 3)]


@pytest.fixture(scope="module", params=sorted(SIZES))
def design(request, tmp_path_factory):
    d = build_design(PatientSpec(**SIZES[request.param]))
    path = tmp_path_factory.mktemp(request.param) / "design.json"
    path.write_text(dumps(design_to_doc(d)))
    return request.param, record_of(d), path


def _poe(rec, t1, t2):
    S1 = np.concatenate([rec.tc.omega, rec.tc.nu])
    S2 = np.concatenate([rec.st.omega, rec.st.nu])
    return mr.MatrixExp6(mr.VecTose3(S1 * t1)) @ mr.MatrixExp6(mr.VecTose3(S2 * t2))


def _session(rec, n=60, seed=0):
    """(t, phase, lengths (k, 9)) of a measuring session: still, then TC alone, then ST alone."""
    s = M.built_sensor(rec)
    z = np.array([0.0, 0.0, M.EXIT_PLANE_Z])
    poses = [(0.0, 0.0, "neutral")] * 20
    poses += [(math.radians(a), 0.0, "talocrural") for a in np.linspace(*rec.rom_deg["talocrural"], n)]
    poses += [(0.0, math.radians(a), "subtalar") for a in np.linspace(*rec.rom_deg["subtalar"], n)]
    rng = np.random.default_rng(seed)
    L = []
    for t1, t2, _ in poses:
        T = _poe(rec, t1, t2)
        m = (T[:3, :3] @ (s.markers0 + z).T).T + T[:3, 3] - z
        L.append(np.linalg.norm(m[:, None, :] - s.wire_exits, axis=-1).reshape(9))
    L = np.asarray(L) + rng.normal(0.0, NOISE_MM, (len(L), 9))
    L = np.round(L / RESOLUTION_MM) * RESOLUTION_MM
    return [0.02 * i for i in range(len(poses))], [p[2] for p in poses], L


def _write(path, t, ph, L, design_id=None, fsr=None, counts=None):
    buf = io.StringIO()
    buf.write("# designtool.recording/1\n")
    if design_id:
        buf.write(f"# design_id: {design_id}\n")
    cols = [f"{w}_mm" for w in WIRES]
    if counts:
        off, per = counts
        for w in WIRES:
            buf.write(f"# {w}_counts: offset_mm={off} mm_per_count={per}\n")
        cols = [f"{w}_counts" for w in WIRES]
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["t_s", "phase"] + cols + (["fsr_heel_counts", "fsr_meta1_counts", "fsr_meta5_counts"] if fsr is not None else []))
    for i in range(len(t)):
        vals = [f"{v:.4f}" for v in L[i]] if not counts else [str(int(round((v - counts[0]) / counts[1]))) for v in L[i]]
        w.writerow([f"{t[i]:.3f}", ph[i]] + vals + ([str(int(c)) for c in fsr[i]] if fsr is not None else []))
    path.write_text(buf.getvalue())
    return path


def _line_error(true, omega, point, centre, half=100.0):
    c = true.point + ((centre - true.point) @ true.omega) * true.omega
    pts = c + np.linspace(-half, half, 21)[:, None] * true.omega
    d = pts - point
    return float(np.max(np.linalg.norm(d - np.outer(d @ omega, omega), axis=1)))


def _check_axes(rec, doc):
    centre = np.array([0.0, 0.0, rec.platform_z_mm])
    for joint, true in (("talocrural", rec.tc), ("subtalar", rec.st)):
        ax = doc["identified"][joint]
        om, p = np.asarray(ax["omega"]), np.asarray(ax["point"])
        ang = math.degrees(math.acos(min(1.0, abs(float(om @ true.omega)))))
        assert ang < TOL_DEG, (joint, ang)
        assert _line_error(true, om, p, centre) < TOL_MM, joint


def test_a_recording_gives_the_patients_axes(design, tmp_path, capsys):
    name, rec, path = design
    t, ph, L = _session(rec)
    f = _write(tmp_path / "rec.csv", t, ph, L, rec.design_id)
    assert main(["meter", "--recording", str(f), "--design", str(path), "--force", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["design_id"] == rec.design_id and doc["samples"] == {"neutral": 20, "talocrural": 60, "subtalar": 60}
    _check_axes(rec, doc)
    lo, hi = doc["identified"]["rom_deg"]["talocrural"]
    assert abs(lo - rec.rom_deg["talocrural"][0]) < 0.5 and abs(hi - rec.rom_deg["talocrural"][1]) < 0.5


def test_counts_with_a_calibration_read_the_same(design, tmp_path, capsys):
    name, rec, path = design
    if name != "default":
        pytest.skip("one size is enough for the counts variant")
    t, ph, L = _session(rec, seed=3)
    f = _write(tmp_path / "rec.csv", t, ph, L, counts=(50.0, RESOLUTION_MM))
    assert main(["meter", "--recording", str(f), "--design", str(path), "--force", "--json"]) == 0
    _check_axes(rec, json.loads(capsys.readouterr().out))


def test_fsr_contact_and_load_share(design, tmp_path, capsys):
    name, rec, path = design
    if name != "default":
        pytest.skip("one size is enough for the FSRs")
    t, ph, L = _session(rec, seed=4)
    # dividers of 10 kOhm: 20 kOhm heel, 40 kOhm and 80 kOhm forefoot -> counts 1023 R / (R + R_fsr)
    fsr = np.array([[1023 * 10 / (10 + r) for r in (20.0, 40.0, 80.0)]] * len(t))
    fsr[-7:, 0] = 1023 * 10 / (10 + 1000.0)  # the heel lifts (1 MOhm) at the end of the subtalar sweep
    f = _write(tmp_path / "rec.csv", t, ph, L, fsr=np.round(fsr))
    assert main(["meter", "--recording", str(f), "--design", str(path), "--force", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)["fsr"]
    share = rep["neutral"]
    g = np.array([1 / 20, 1 / 40, 1 / 80])
    for k, nm in enumerate(("heel", "first metatarsal head", "fifth metatarsal head")):
        assert abs(share[nm]["load_share_mean"] - g[k] / g.sum()) < 0.02
        assert share[nm]["contact_lost_samples"] == 0
    assert rep["subtalar"]["heel"]["contact_lost_samples"] == 7


BAD = [
    ("nan", lambda s: re.sub(r"\n0\.020,neutral,[0-9.]+,", "\n0.020,neutral,NaN,", s, count=1), "column A1_mm"),
    ("fullwidth", lambda s: re.sub(r"\n0\.040,neutral,([0-9])", lambda m: "\n0.040,neutral," + chr(0xFF10 + int(m.group(1))), s, count=1),
     "column A1_mm"),
    ("negative", lambda s: re.sub(r"\n0\.060,neutral,[0-9.]+,", "\n0.060,neutral,-5.0,", s, count=1), "column A1_mm"),
    ("column", lambda s: s.replace(",C3_mm", ",C9_mm", 1), "C3"),
    ("time", lambda s: s.replace("\n0.040,", "\n0.010,", 1), "t_s"),
    ("phase", lambda s: s.replace("\n0.060,neutral,", "\n0.060,walking,", 1), "phase"),
    ("schema", lambda s: s.replace("# designtool.recording/1", "# something else", 1), "line 1"),
    ("counts", lambda s: s.replace(",A1_mm", ",A1_counts", 1), "calibration"),
]


@pytest.mark.parametrize("case,edit,word", BAD, ids=[b[0] for b in BAD])
def test_bad_input_is_one_error_naming_the_field(case, edit, word, tmp_path, capsys):
    rec = record_of(build_design())
    path = tmp_path / "design.json"
    path.write_text(dumps(design_to_doc(build_design())))
    t, ph, L = _session(rec, n=10)
    f = _write(tmp_path / "rec.csv", t, ph, L)
    text = f.read_text()
    bad = edit(text)
    assert bad != text, case
    f.write_text(bad)
    try:
        code = main(["meter", "--recording", str(f), "--design", str(path), "--force", "--json"])
    except SystemExit as e:
        code = e.code
    cap = capsys.readouterr()
    assert code == 2 and cap.out == "", (case, code, cap.out[:200])
    err = cap.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("designtool: error: recording") and word in err[0], (case, err)


def test_a_recording_of_another_design_is_refused(tmp_path, capsys):
    rec = record_of(build_design())
    path = tmp_path / "design.json"
    path.write_text(dumps(design_to_doc(build_design())))
    t, ph, L = _session(rec, n=10)
    f = _write(tmp_path / "rec.csv", t, ph, L, design_id="0123456789ab")
    assert main(["meter", "--recording", str(f), "--design", str(path)]) == 2
    assert "design_id" in capsys.readouterr().err
