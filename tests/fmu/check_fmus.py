"""Checks powershift's two FMUs with FMPy, a real external FMI client.

Usage: check_fmus.py CLOSED.fmu CONTROLLER.fmu TRACE.csv REPLAY.csv

1. `fmpy.validate` must find no problem in either FMU.
2. The closed-loop FMU, simulated by `fmpy.simulate_fmu` over the upshift scenario's inputs,
   must give the native `powershift run` trace (TRACE.csv) at every sample, to 1e-9 relative.
3. The controller-only FMU, stepped by FMPy (FMU2Slave) on the measurements and demands the
   native run's controller read (REPLAY.csv, pre-roll included), must give the commands and
   phases it gave, to 1e-9 relative. This replays the native loop rather than closing it
   around a Python plant, which would be a second plant to keep in sync with the Rust one.
4. The FMI boundary: an out-of-range parameter is refused in fmi2EnterInitializationMode with
   a logged message naming it; calls in the wrong state and a NaN demand are refused with
   fmi2Error and change nothing; outputs can be read in initialization mode; a NaN measured
   speed reaches the controller, which latches a motor speed sensor fault and says so.
Exit status 0 when everything holds.
"""
import csv
import math
import sys

import numpy as np
from ctypes import byref
from fmpy import read_model_description, extract, simulate_fmu
from fmpy import calloc, free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE)
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

REL = 1e-9
failures = []


def close(a, b):
    return a == b or abs(a - b) <= REL * max(abs(a), abs(b))


def check(cond, msg):
    if not cond:
        failures.append(msg)


def main(closed, controller, trace_csv, replay_csv):
    for fmu in (closed, controller):
        problems = validate_fmu(fmu)
        check(not problems, f"fmpy validate {fmu}: {problems}")
        print(f"validate {fmu}: {len(problems)} problems")

    # 2. Closed loop against the native trace.
    rows = list(csv.DictReader(open(trace_csv)))
    md = read_model_description(closed)
    names = {v.name: v for v in md.modelVariables}
    period = float(md.defaultExperiment.stepSize)
    stop = float(rows[-1]["t_s"])
    demand = float(rows[0]["drive_torque_demand_nm"])
    grade = names["grade_percent"].start
    # The scenario requests gear 2 at 0.5 s: the input reads 2 from the sample at 0.5 s on
    # (the change sits half a period before it, so FMPy's rounding of time cannot move it).
    dt = [("time", np.float64), ("drive_torque_demand_nm", np.float64),
          ("target_gear", np.int32), ("grade_percent", np.float64)]
    t_switch = 0.5 - period / 2
    signals = np.array([(0.0, demand, 0, float(grade)), (t_switch, demand, 0, float(grade)),
                        (t_switch, demand, 2, float(grade)), (stop, demand, 2, float(grade))],
                       dtype=dt)
    res = simulate_fmu(closed, start_time=0.0, stop_time=stop, step_size=period,
                       output_interval=period, input=signals)
    # FMPy records an extra row where an input steps; compare at the shared sample times
    # (the last row at each time).
    at = {}
    for j, t in enumerate(res["time"]):
        at[round(float(t) / period)] = j
    check(len(at) == len(rows), f"closed loop: {len(at)} sample times, native {len(rows)}")
    phases = {}
    desc = names["phase"].description.split(": ", 1)[1]
    for pair in desc.split(", "):
        code, name = pair.split("=")
        phases[int(code)] = name
    worst = (0.0, "")
    compared = 0
    for k, row in enumerate(rows):
        i = at.get(k)
        if i is None:
            failures.append(f"no FMPy sample at t = {row['t_s']}")
            continue
        check(close(res["time"][i], float(row["t_s"])), f"time {res['time'][i]} vs {row['t_s']}")
        for col, text in row.items():
            if col in ("t_s", "reason"):
                continue
            if col == "phase":
                got = phases.get(int(res["phase"][i]))
                check(got == text, f"t={row['t_s']}: phase {got} vs native {text}")
                continue
            key = col if col in res.dtype.names else None
            if col == "drive_torque_demand_nm":
                key = None  # the input itself
            if key is None:
                continue
            a, b = float(res[key][i]), float(text)
            compared += 1
            if not close(a, b):
                failures.append(f"t={row['t_s']}: {col} = {a!r}, native {b!r}")
            elif a != b:
                worst = max(worst, (abs(a - b) / max(abs(a), abs(b)), col))
    print(f"closed loop: {len(at)} samples, {compared} values compared, "
          f"largest relative difference {worst[0]:.3g} {worst[1]}")

    # 3. Controller only, replaying the native run's controller inputs.
    rep = list(csv.DictReader(open(replay_csv)))
    md2 = read_model_description(controller)
    vr = {v.name: v.valueReference for v in md2.modelVariables}
    names_c = {v.name: v for v in md2.modelVariables}
    unzipped = extract(controller)
    fmu = FMU2Slave(guid=md2.guid, unzipDirectory=unzipped,
                    modelIdentifier=md2.coSimulation.modelIdentifier, instanceName="replay")
    fmu.instantiate()
    t0 = float(rep[0]["t_s"])
    fmu.setupExperiment(startTime=t0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    reals_in = [vr["omega_m_rad_s"], vr["omega_v_rad_s"], vr["drive_torque_demand_nm"]]
    reals_out = [vr["motor_torque_cmd_nm"], vr["clutch1_capacity_cmd_nm"],
                 vr["clutch2_capacity_cmd_nm"]]
    mismatched = 0
    for r in rep:
        t = float(r["t_s"])
        fmu.setReal(reals_in, [float(r["omega_m_rad_s"]), float(r["omega_v_rad_s"]),
                               float(r["demand_nm"])])
        fmu.setInteger([vr["target_gear"]], [int(r["target_gear"])])
        out = fmu.getReal(reals_out)
        phase = fmu.getInteger([vr["phase"]])[0]
        want = [float(r["motor_torque_cmd_nm"]), float(r["clutch1_capacity_cmd_nm"]),
                float(r["clutch2_capacity_cmd_nm"])]
        ok = all(close(a, b) for a, b in zip(out, want)) and phase == int(r["phase"])
        if not ok:
            mismatched += 1
            if mismatched <= 5:
                failures.append(f"controller t={t}: {out} phase {phase}, native {want} "
                                f"phase {r['phase']}")
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=period)
    fmu.terminate()
    fmu.freeInstance()
    print(f"controller only: {len(rep)} samples replayed (from t = {t0}), {mismatched} differ")

    # 4. The FMI boundary.
    logged = []

    def logger(env, name, status, category, message):
        logged.append(message.decode())

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(callbacks))
    fmu = FMU2Slave(guid=md2.guid, unzipDirectory=unzipped,
                    modelIdentifier=md2.coSimulation.modelIdentifier, instanceName="bounds")
    fmu.instantiate(loggingOn=True, callbacks=callbacks)
    try:
        fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=period)
        failures.append("fmi2DoStep before initialisation was accepted")
    except FMICallException:
        pass
    fmu.setReal([vr["controller.gamma_22"]], [5.0])
    try:
        fmu.enterInitializationMode()
        failures.append("controller.gamma_22 = 5 was accepted")
    except FMICallException:
        pass
    check(any("gamma_22" in m and "5" in m for m in logged),
          f"no logged message names controller.gamma_22 = 5: {logged}")
    fmu.setReal([vr["controller.gamma_22"]], [-10.0])
    fmu.enterInitializationMode()
    init_out = fmu.getReal(reals_out)
    check(all(math.isfinite(v) for v in init_out), f"outputs in initialization mode: {init_out}")
    fmu.exitInitializationMode()
    try:
        fmu.setReal([vr["drive_torque_demand_nm"]], [math.nan])
        failures.append("a NaN demand was accepted")
    except FMICallException:
        pass
    # Outputs may be read before the first step (they are InitialUnknowns).
    check(all(math.isfinite(v) for v in fmu.getReal(reals_out)), "initial outputs")
    # A NaN measured speed reaches the controller, which reacts as documented: it latches a
    # motor speed sensor fault (reason fault-motor-speed-sensor) and its commands stay finite.
    reasons = {}
    for pair in names_c["reason"].description.split(": ", 1)[1].split(", "):
        code, name = pair.split("=", 1)
        reasons[name] = int(code)
    fmu.setReal([vr["omega_m_rad_s"]], [math.nan])
    reason = fmu.getInteger([vr["reason"]])[0]
    want = reasons["fault-motor-speed-sensor"]
    check(reason == want, f"reason {reason} on a NaN motor speed, not {want} (fault-motor-speed-sensor)")
    check(all(math.isfinite(v) for v in fmu.getReal(reals_out)), "commands on a NaN speed")
    fmu.setReal([vr["omega_m_rad_s"]], [150.0])
    try:
        fmu.setReal([vr["controller.gamma_21"]], [30.0])
        failures.append("a fixed parameter was set after initialisation")
    except FMICallException:
        pass
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=period)
    out = fmu.getReal(reals_out)
    check(all(math.isfinite(v) for v in out), f"outputs after refusals: {out}")
    fmu.terminate()
    fmu.freeInstance()
    print("logged: " + " | ".join(logged))
    print("boundary: wrong-state call, out-of-range parameter, NaN demand and late parameter "
          "refused; outputs read in initialization mode; a NaN speed met the controller's "
          "fault-motor-speed-sensor reaction")

    if failures:
        print(f"{len(failures)} failures:")
        for f in failures[:40]:
            print("  " + f)
        sys.exit(1)
    print("all FMU checks passed")


if __name__ == "__main__":
    main(*sys.argv[1:5])
