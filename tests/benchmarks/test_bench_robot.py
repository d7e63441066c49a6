"""The robot's control loop at 100 Hz over a 60 s program on the pty bus (dynamixel-sdk against the emulated
servos with the MuJoCo plant): median cycle period and its worst jitter, against the nominal period, and the
bare bus round trip (one SYNC WRITE + one SYNC READ of four servos, no wait) measured in the same process."""
import time

import numpy as np
from conftest import free_cores, report

from designtool.design import build_design
from designtool.io.manifest import design_to_doc, record_from_doc
from designtool.mechanism import program as P
from designtool.robot import safety, session
from designtool.robot.bus import Bus, CommFault
from designtool.sim import mujoco as S


def test_cycle_time_at_100_hz_over_60_s(tmp_path):
    from designtool.io import files, jsonio, programs

    rec = record_from_doc(design_to_doc(build_design()))
    hw = session.Hardware.of(rec)
    prog = S.program_for(rec, P.ProgramSpec("dorsiflexion", hold_s=1.0, reps=28))
    path = tmp_path / "program.json"  # the program file as `designtool program` writes it, read by its strict reader
    files.atomic_write_text(path, jsonio.dumps(programs.program_doc(rec, prog)))
    stream = session.verify_program(rec, programs.load_program(path, rec))
    emu = session.sim_emulator(rec, 1)
    with emu, Bus(emu.port_name) as bus:
        session.apply_setup(bus, session.register_plan(hw))
        zero = session.home_on(bus, hw)
        emu.release_pin()
        bus.attach(session.SERVOS)  # baseline: the bare round trip, the plant running
        rt, missed = [], 0
        for _ in range(300):
            t = time.perf_counter()
            bus.write_goals(zero.zero_counts)
            try:
                bus.read_states()
            except CommFault:  # a late answer on a loaded machine: counted, not timed
                missed += 1
                continue
            rt.append(time.perf_counter() - t)
        res = session.run(bus, stream, zero, hw, safety.StopRequest())
    period = np.diff(res.cycle_start_s)
    nominal = 1.0 / stream.rate_hz
    jitter = np.abs(period - nominal)
    report("robot", program_s=float(stream.time_s[-1]), cycles=res.cycles, completed=float(res.status == "done"),
           median_period_ms=1000 * float(np.median(period)), median_over_nominal=float(np.median(period)) / nominal,
           worst_jitter_ms=1000 * float(jitter.max()), p99_jitter_ms=1000 * float(np.percentile(jitter, 99)),
           late_over_1ms_share=float(np.mean(jitter > 0.001)), round_trip_median_ms=1000 * float(np.median(rt)),
           round_trip_over_period=float(np.median(rt)) / nominal, round_trips_missed=missed, plant_overruns=emu.overruns, free_cores=free_cores())
    print(f"BENCH robot: run {res.status}: {res.message}")
    assert res.cycles > 100, res.message
