"""The robot controller (issue 29) through the unchanged dynamixel-sdk against the Protocol 2.0 servo bus
emulated on a pseudo-terminal: the packets against the SDK's own CRC and stuffing and the e-Manual's example,
scan, setup, homing against the emulated cable's pretension point, the goals streamed against the program,
every fault stopping the robot within 100 ms on the emulator's clock, refusals before any write, the CLI."""
import contextlib
import functools
import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from designtool.mechanism import program as P
from designtool.robot import emulator as E
from designtool.robot import homing, operate, safety, session
from designtool.robot import registers as R
from designtool.robot.bus import Bus, CommFault, ServoState
from designtool.sim import mujoco as S

STOP_LATENCY_S = 0.100  # the bound: torque off on every answering servo within 100 ms of a fault


def rerun_if_starved(test):
    """Run ``test`` once more when it failed while every core of the machine is busy (1-minute load average at
    least its CPUs, as in ``make test``'s two workers beside a slicer): the emulator and the controller are
    threads that must be scheduled within the SDK's 37 ms packet timeout and the 100 ms stop bound, which a
    machine with no free core does not always give (CI of 2026-12-25: one fault in the panel's run, none in 30
    reruns here at load 4). A failure on a machine with a free core stands, and so does the rerun's: a defect
    fails twice."""
    @functools.wraps(test)
    def wrapped(*args, **kwargs):
        try:
            return test(*args, **kwargs)
        except (AssertionError, CommFault, safety.Fault) as e:
            load = os.getloadavg()[0]
            if load < len(os.sched_getaffinity(0)):
                raise
            sys.stderr.write(f"rerun of {test.__name__} at load {load:.1f}: {str(e).splitlines()[0]}\n")
            return test(*args, **kwargs)
    return wrapped


@pytest.fixture(scope="module")
def hw(rec):
    return session.Hardware.of(rec)


@pytest.fixture(scope="module")
def prog_doc(rec, tmp_path_factory):
    """The program file ``designtool program`` writes, read back by the one reader (io.programs.load_program)."""
    return _program_file(rec, P.ProgramSpec("dorsiflexion", hold_s=0.3), tmp_path_factory)


def _program_file(rec, spec, tmp_path_factory):
    from designtool.io import files, jsonio, programs

    path = tmp_path_factory.mktemp("program") / "program.json"
    files.atomic_write_text(path, jsonio.dumps(programs.program_doc(rec, S.program_for(rec, spec))))
    return programs.load_program(path, rec)


@pytest.fixture(scope="module")
def long_doc(rec, tmp_path_factory):
    return _program_file(rec, P.ProgramSpec("dorsiflexion", hold_s=1.5, reps=2), tmp_path_factory)


@contextlib.contextmanager
def homed(rec, hw, seed=0, slack_mm=(1.0, 4.0)):
    """A started simulated robot, set up and homed with the pin in, the pin then taken out: (emu, bus, zero)."""
    emu = session.sim_emulator(rec, seed, slack_mm=slack_mm)
    with emu, Bus(emu.port_name) as bus:
        session.apply_setup(bus, session.register_plan(hw))
        zero = session.home_on(bus, hw)
        emu.release_pin()
        yield emu, bus, zero


# -- packets ----------------------------------------------------------------------------------------
def test_packets_match_the_emanual_example_and_the_sdk():
    from dynamixel_sdk import PacketHandler

    # ROBOTIS e-Manual, Protocol 2.0, PING example: ID 1 -> FF FF FD 00 01 03 00 01 19 4E
    assert E.packet(1, E.INST_PING) == bytes.fromhex("fffffd0001030001194e")
    ph = PacketHandler(2.0)
    rng = np.random.default_rng(1)
    for _ in range(50):
        data = list(rng.integers(0, 256, int(rng.integers(1, 40))))
        assert E.crc16(bytes(data)) == ph.updateCRC(0, data, len(data))
    # byte stuffing against the SDK's addStuffing on a packet whose data hold FF FF FD
    params = [0x74, 0x00, 0xFF, 0xFF, 0xFD, 0x01]
    raw = [0xFF, 0xFF, 0xFD, 0x00, 1, len(params) + 3, 0, E.INST_WRITE] + params + [0, 0]
    stuffed = ph.addStuffing(list(raw))
    ours = E.packet(1, E.INST_WRITE, bytes(params))
    assert bytes(stuffed[:-2]) == ours[:-2] and ours[7:-2].count(b"\xff\xff\xfd\xfd") == 1
    assert E.unstuff(E.stuff(bytes(params))) == bytes(params)


def test_a_corrupted_instruction_is_answered_with_a_crc_error(rec):
    from dynamixel_sdk import COMM_SUCCESS

    emu = session.sim_emulator(rec, 0)
    with emu, Bus(emu.port_name) as bus:
        bad = bytearray(E.packet(2, E.INST_READ, bytes([132, 0, 4, 0])))
        bad[-1] ^= 0xFF
        bus.port.writePort(bytes(bad))
        bus.port.setPacketTimeout(15)
        rx, result = bus.ph.rxPacket(bus.port, False)
        assert result == COMM_SUCCESS and rx[4] == 2 and rx[8] == 3  # ID 2, error 3: CRC error
        assert "CRC" in bus.ph.getRxPacketError(rx[8])


def test_the_plant_passive_moment_is_the_programs(rec, hw):
    emu = session.sim_emulator(rec, 0)
    try:
        emu.plant.release()
        for a in (-10.0, 0.0, 7.5):
            assert emu.plant.passive_moment_nm(a) == pytest.approx(float(P.passive_moment_nm(a, P.DEFAULT_KNEE_DEG)))
    finally:
        emu.stop()


def test_current_limit_from_the_tension_limit(hw):
    # XM430-W350 (e-Manual): 2.69 mA per unit; catalogue: 4.1 N*m / 2.3 A at 12 V
    i = hw.t_max_n * hw.radius_mm / 1000 * hw.capstan_factor / (4.1 / 2.3)
    assert hw.current_units(hw.t_max_n) == int(np.ceil(i / 0.00269))
    plan = session.register_plan(hw)
    assert dict(plan[1])["current_limit"] == hw.current_units(hw.t_max_n) <= 1193
    assert dict(plan[1])["operating_mode"] == 5  # current-based position


# -- scan and setup ---------------------------------------------------------------------------------
def test_scan_names_a_wrong_model_and_a_missing_id(rec, hw):
    ok = operate.scan(None, 1_000_000, rec, sim=True)
    assert not ok.problems and sorted(ok.found) == [1, 2, 3, 4] and {m for m, _ in ok.found.values()} == {1020}
    emu = session.sim_emulator(rec, 0, models={3: R.MODELS[1080]}, ids=(1, 2, 3))
    with emu, Bus(emu.port_name) as bus:
        found = bus.scan()
    probs = session.scan_problems(found, hw)
    assert any(p.startswith("servo 3") and "wrong model 1080 (XC430-W240)" in p for p in probs)
    assert any(p.startswith("servo 4") and "missing" in p for p in probs) and len(probs) == 2


@rerun_if_starved
def test_setup_reads_back_and_writes_eeprom_only_with_torque_off(rec, hw):
    emu = session.sim_emulator(rec, 0)
    with emu, Bus(emu.port_name) as bus:
        bus.write(2, "torque_enable", 1)  # a servo left on: setup must turn it off before the EEPROM
        rows = session.apply_setup(bus, session.register_plan(hw, reverse=(2, 4)))
        assert rows and all(r.ok for r in rows)
        assert {r.servo: r.read_back for r in rows if r.register == "drive_mode"} == {1: 4, 2: 5, 3: 4, 4: 5}
        session.check_setup(bus, session.register_plan(hw))  # a run accepts the mirrored drums
        bus.write(3, "torque_enable", 0)
        bus.write(3, "operating_mode", 4)
        with pytest.raises(ValueError, match="servo 3: operating_mode is 4, setup writes 5"):
            session.check_setup(bus, session.register_plan(hw))
        bus.write(3, "operating_mode", 5)
        eeprom = emu.events("eeprom")
        assert len(eeprom) >= 16 and all(torque == 0 for _, torque in (e.value for e in eeprom))
        # the emulator enforces the rule (access error), so the check above could fail
        bus.write(1, "torque_enable", 1)
        with pytest.raises(CommFault, match="access error"):
            bus.write(1, "current_limit", 100)
        assert bus.read(1, "current_limit") == hw.current_units(hw.t_max_n)


# -- homing -----------------------------------------------------------------------------------------
@rerun_if_starved
def test_homing_finds_each_pretension_point_within_one_count(rec, hw, tmp_path):
    emu = session.sim_emulator(rec, 11, slack_mm=(0.5, 6.0))
    with emu, Bus(emu.port_name) as bus:
        session.apply_setup(bus, session.register_plan(hw))
        zero = session.home_on(bus, hw)
        truth = emu.plant.pretension_counts(hw.pretension_n)  # the emulated cables' own pretension points
    assert len(set(np.round(truth - truth.min()))) == 4  # 4 different random slacks
    assert np.all(np.abs(np.asarray(zero.zero_counts) - truth) <= 1.0), (zero.zero_counts, truth)
    path = tmp_path / "zero.json"
    homing.save_zero(zero, path)
    assert homing.load_zero(path, rec.design_id) == zero
    other = json.loads(path.read_text()) | {"design_id": "000000000000"}
    path.write_text(json.dumps(other))
    with pytest.raises(ValueError, match="zero of design 000000000000"):
        homing.load_zero(path, rec.design_id)


@rerun_if_starved
def test_a_stop_while_homing_turns_every_servo_off(rec, hw):
    emu = session.sim_emulator(rec, 6, slack_mm=(6.0, 8.0))
    stop = safety.StopRequest()
    with emu, Bus(emu.port_name) as bus:
        session.apply_setup(bus, session.register_plan(hw))
        t = threading.Timer(0.2, stop.set, ("stop button",))
        t.start()
        with pytest.raises(safety.Fault, match="stop requested: stop button"):
            session.home_on(bus, hw, stop)
        t.join()
        assert emu.events("torque") and not [i for i, s in emu.servos.items() if s.get("torque_enable")]


def test_a_servo_without_current_sensing_is_refused_by_name(hw):
    import dataclasses

    with pytest.raises(ValueError, match="XC430-W240 has no current sensor"):
        session.register_plan(dataclasses.replace(hw, model=R.MODELS[1080]))


# -- the run ----------------------------------------------------------------------------------------
@rerun_if_starved
def test_goals_are_the_program_counts_plus_the_zero_and_the_foot_follows(rec, hw, prog_doc):
    stream = session.verify_program(rec, prog_doc)
    poses = []
    with homed(rec, hw, seed=2) as (emu, bus, zero):
        t_run = emu.now()
        res = session.run(bus, stream, zero, hw, safety.StopRequest(),
                          lambda k, n, left, T: poses.append(emu.plant.pose_deg))
        torque = {i: s.get("torque_enable") for i, s in emu.servos.items()}
    assert res.status == "done", res.message
    want = stream.counts + np.asarray(zero.zero_counts)
    for j, i in enumerate(session.SERVOS):
        got = [e.value for e in emu.events("goal", i) if e.t_s >= t_run]
        assert got == want[:, j].tolist()  # every sample, in order
        lo, hi = hw.travel_counts
        assert zero.zero_counts[j] + lo <= min(got) and max(got) <= zero.zero_counts[j] + hi
    assert torque == {1: 0, 2: 0, 3: 0, 4: 0}
    # the MuJoCo foot follows the program's pose (one cycle behind)
    err = np.abs(np.asarray(poses[1:]) - stream.pose_deg[:len(poses) - 1])
    assert err.max() < 1.0 and np.ptp(stream.pose_deg[:, 0]) > 3.0
    head = res.log_csv().splitlines()
    assert len(head) == len(stream.counts) + 1 and head[0].startswith("time_s,goal1_counts,present1_counts")


FAULTS = [("silent", 2, {}, "no answer"), ("overload", 3, {}, "hardware error: overload error"),
          ("over_current", 1, {"tension_n": 200.0}, "over-current"), ("corrupt", 4, {}, "corrupted status packet"),
          ("jam", 2, {}, "following error"), ("snap", 3, {}, "cable slack")]


@pytest.mark.parametrize("fault,servo,kw,named", FAULTS, ids=[f[0] for f in FAULTS])
@rerun_if_starved
def test_each_fault_stops_the_robot_within_100_ms(rec, hw, long_doc, fault, servo, kw, named):
    stream = session.verify_program(rec, long_doc)
    with homed(rec, hw, seed=3) as (emu, bus, zero):
        timer = threading.Timer(0.25 if fault == "jam" else 0.8, emu.inject, (servo, fault), kw)  # jam: while moving
        timer.start()
        res = session.run(bus, stream, zero, hw, safety.StopRequest())
        timer.join()
        t_fault = emu.events("fault", servo)[0].t_s
        offs = {e.id: e.t_s for e in emu.events("torque") if e.value == 0 and e.t_s >= t_fault}
        left_on = [i for i, s in emu.servos.items() if s.get("torque_enable")]
    if fault == "jam":  # a blocked drum: its following error, or first what it does to the other cables
        assert res.status == "fault" and (res.message.startswith(f"servo {servo} (cable {servo}): following error")
                                          or ": over-current:" in res.message or ": cable slack:" in res.message), \
            res.message
    else:
        assert res.status == "fault" and res.message.startswith(f"servo {servo}") and named in res.message, res.message
    answering = [i for i in session.SERVOS if not (fault == "silent" and i == servo)]  # a disconnected servo hears nothing
    assert set(answering) <= set(offs) and set(left_on) <= set(session.SERVOS) - set(answering)
    assert max(offs[i] for i in answering) - t_fault <= STOP_LATENCY_S, (offs, t_fault)
    assert res.unconfirmed == ([servo] if fault in ("silent", "corrupt") else [])
    assert len(res.line().splitlines()) == 1


@pytest.mark.parametrize("sig,name", [(signal.SIGTERM, "SIGTERM"), (signal.SIGINT, "Ctrl-C (SIGINT)")],
                         ids=["SIGTERM", "SIGINT"])
@rerun_if_starved
def test_sigterm_and_ctrl_c_stop_within_100_ms(rec, hw, long_doc, sig, name):
    stream = session.verify_program(rec, long_doc)
    with homed(rec, hw, seed=4) as (emu, bus, zero):
        with safety.StopRequest() as stop:
            marks = []
            t = threading.Timer(0.5, lambda: (marks.append(emu.now()), os.kill(os.getpid(), sig)))
            t.start()
            try:
                res = session.run(bus, stream, zero, hw, stop)
            finally:
                t.cancel()  # never a SIGTERM after the handler is gone (it would end pytest)
                t.join()
        # the run must still be going when the signal comes (a fault first, e.g. a starved thread, ends it before:
        # an AssertionError naming it, which rerun_if_starved may rerun, not an IndexError)
        assert marks, f"the run ended before the {name} at 0.5 s: {res.status}: {res.message}"
        offs = [e.t_s for e in emu.events("torque") if e.value == 0 and e.t_s >= marks[0]]
    assert res.status == "stopped" and res.message == f"robot: stop requested: {name}"
    assert len(offs) == 4 and max(offs) - marks[0] <= STOP_LATENCY_S


def test_each_check_of_the_monitor_can_fail(hw):
    lim = hw.limits((0, 0, 0, 0))
    ok = [ServoState(0, 30, 0, 0)] * 4
    mon = safety.Monitor(session.SERVOS, lim)
    mon.check(ok, [0, 0, 0, 0], (0.0, 0.0))
    cases = [([ServoState(0, 30, 0, 0)] * 3 + [ServoState(1 << 2, 30, 0, 0)], [0] * 4, (0, 0),
              "servo 4 (cable 4): hardware error: overheating error"),
             ([ServoState(0, lim.current_units, 0, 0)] + ok[1:], [0] * 4, (0, 0), "servo 1 (cable 1): over-current"),
             (ok, [0, lim.following_counts + 1, 0, 0], (0, 0), "servo 2 (cable 2): following error"),
             (ok, [0] * 4, (0.0, hw.rom_deg["subtalar"][0] - 0.1), "robot: pose outside the ROM")]
    for states, goals, pose, named in cases:
        with pytest.raises(safety.Fault, match=named.replace("(", r"\(").replace(")", r"\)")):
            safety.Monitor(session.SERVOS, lim).check(states, goals, pose)
    slack = [ServoState(0, 30, 0, 0)] * 2 + [ServoState(0, 0, 0, 0)] + ok[3:]
    mon = safety.Monitor(session.SERVOS, lim)
    for _ in range(safety.SLACK_CYCLES - 1):
        mon.check(slack, [0] * 4, (0, 0))  # not yet: a transient
    with pytest.raises(safety.Fault, match="servo 3 .cable 3.: cable slack"):
        mon.check(slack, [0] * 4, (0, 0))


def test_refused_before_any_write(rec, hw, prog_doc, tmp_path):
    import dataclasses

    from designtool.io import programs

    other = dataclasses.replace(prog_doc, design_id="0123456789ab")
    with pytest.raises(ValueError, match="made for design 0123456789ab"):
        session.verify_program(rec, other)
    # an edited count never reaches the controller: the one reader refuses the file (the recomputed program differs)
    doc = json.loads(open(prog_doc.path).read())
    doc["samples"]["motor_counts"][40][1] += 500
    (tmp_path / "edited.json").write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=r"samples\.motor_counts\[40\]\[1\]"):
        programs.load_program(tmp_path / "edited.json", rec)
    forced = dataclasses.replace(prog_doc, forced=("joint_reaction",))
    with pytest.raises(ValueError, match="fails its checks"):
        session.verify_program(rec, forced)
    with pytest.raises(ValueError, match="must be a ProgramRecord"):
        session.verify_program(rec, doc)
    # a pose outside the ROM or a goal beyond the drum's travel: refused before the first goal is written
    stream = session.verify_program(rec, prog_doc)
    emu = session.sim_emulator(rec, 0)
    with emu, Bus(emu.port_name) as bus:
        z = homing.Zero(rec.design_id, session.SERVOS, (0, 0, 0, 0), hw.pretension_n, 23)
        pose = stream.pose_deg.copy()
        pose[10, 0] = rec.rom_deg["talocrural"][1] + 0.5
        with pytest.raises(ValueError, match="pose outside the ROM"):
            session.run(bus, session.Stream(stream.time_s, pose, stream.counts, 100.0, stream.peak_tension_n), z, hw,
                        safety.StopRequest())
        far = stream.counts.copy()
        far[20, 2] = hw.travel_counts[1] + 1
        with pytest.raises(ValueError, match="beyond the drum's travel"):
            session.run(bus, session.Stream(stream.time_s, stream.pose_deg, far, 100.0, stream.peak_tension_n), z, hw,
                        safety.StopRequest())
        assert not emu.events("goal") and not emu.events("torque")


@rerun_if_starved
def test_sim_run_api_for_a_panel(rec, long_doc):
    run = session.SimRun(rec, long_doc, seed=5).start()
    t_end = time.monotonic() + 20
    while run.poll()["state"] not in ("running", "fault") and time.monotonic() < t_end:
        time.sleep(0.05)
    time.sleep(0.3)
    p = run.poll()
    assert p["state"] == "running" and p["cycle"] > 0 and max(p["tensions_n"]) > 0, p
    run.stop()
    res = run.join(10)
    assert res.status == "stopped" and "stop button" in res.message and run.poll()["state"] == "stopped"


# -- the command line -------------------------------------------------------------------------------
def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "designtool.cli", "robot", *args], capture_output=True, text=True,
                          **kw)


@pytest.fixture(scope="module")
def files_(tmp_path_factory, doc, prog_doc):
    d = tmp_path_factory.mktemp("robot")
    (d / "design.json").write_text(json.dumps(doc))
    (d / "program.json").write_bytes(open(prog_doc.path, "rb").read())
    return d


@rerun_if_starved
def test_cli_run_sim_logs_every_cycle_and_refuses_another_design(files_, prog_doc):
    d = files_
    r = _cli("run", "--sim", "--program", str(d / "program.json"), "--log", str(d / "log.csv"))  # the default design
    assert r.returncode == 0, r.stdout + r.stderr
    assert "program done" in r.stdout and "peak tension" in r.stderr and "cycle " in r.stderr
    rows = (d / "log.csv").read_text().splitlines()
    assert len(rows) == len(prog_doc.program.time_s) + 1
    (d / "other.json").write_text(json.dumps(json.loads(open(prog_doc.path).read()) | {"design_id": "0123456789ab"}))
    r = _cli("run", "--sim", "--design", str(d / "design.json"), "--program", str(d / "other.json"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "made for design" in r.stderr and "0123456789ab" in r.stderr
    r = _cli("run", "--port", "/dev/null/none", "--design", str(d / "design.json"), "--program", str(d / "program.json"))
    assert r.returncode == 2 and "zero" in r.stderr and r.stderr.count("\n") == 1


@rerun_if_starved
def test_cli_sigterm_stops_with_one_line(files_, long_doc):
    d = files_
    (d / "long.json").write_bytes(open(long_doc.path, "rb").read())
    p = subprocess.Popen([sys.executable, "-m", "designtool.cli", "robot", "run", "--sim", "--design",
                          str(d / "design.json"), "--program", str(d / "long.json"), "--log", str(d / "stop.csv")],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    buf = ""
    while "cycle 11/" not in buf:  # running (the progress line)
        ch = p.stderr.read(1)
        assert ch, "no progress line: " + buf + p.stdout.read()
        buf += ch
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 1 and out.strip().startswith("stopped: robot: stop requested: SIGTERM"), (out, err)
    assert len(out.strip().splitlines()) == 1
    rows = (d / "stop.csv").read_text().splitlines()
    assert 11 < len(rows) < len(long_doc.program.time_s)


@rerun_if_starved
def test_cli_home_and_scan(files_):
    d = files_
    r = _cli("home", "--sim", "--design", str(d / "design.json"), "--out", str(d / "zero.json"), "--json")
    assert r.returncode == 0, r.stderr
    z = json.loads(r.stdout)
    assert z["design_id"] == json.loads((d / "design.json").read_text())["design_id"] and len(z["zero_counts"]) == 4
    assert json.loads((d / "zero.json").read_text()) == z
    r = _cli("scan", "--sim", "--design", str(d / "design.json"), "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["passed"], r.stderr
    r = _cli("setup", "--sim")
    assert r.returncode == 2 and "design" in r.stderr
