"""Checks a cranetwin FMU with fmpy, an independent FMI importer.

usage: check_fmu.py FMU OUTDIR

1. fmpy.validate_fmu: no problems.
2. fmpy.simulate_fmu: 60 s of the thesis' ramp on the main valve at a 10 ms
   communication step; every output written to OUTDIR/fmu.csv (the caller
   compares it with `cranetwin run --replay` of the same commands).
3. Two instances in one process, stepped interleaved, give the outputs of one
   instance alone, bit for bit.
4. fmi2GetFMUstate / fmi2SetFMUstate: stepping from a restored state repeats
   the outputs bit for bit.
5. A communication step that is not a whole number of mechanics steps is an
   error (fmi2Error), not a crash, and the instance goes on afterwards.
6. A fixed parameter set after fmi2ExitInitializationMode: fmi2Error, the
   value unchanged, and the instance goes on.
Prints one line per check; exits 1 on the first failure.
"""
import sys

import numpy as np
import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

fmu, outdir = sys.argv[1], sys.argv[2]


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


problems = validate_fmu(fmu)
if problems:
    fail("validate_fmu: " + "; ".join(problems))
print("validate_fmu: no problems")

md = read_model_description(fmu)
outputs = [v.name for v in md.modelVariables if v.causality == "output"]
vr = {v.name: v.valueReference for v in md.modelVariables}
kinds = {v.name: v.type for v in md.modelVariables}
# flags are Boolean outputs (payload_contact), measures Real
flags = [n for n in outputs if kinds[n] == "Boolean"]
if "payload_contact" in outputs and flags != ["payload_contact"]:
    fail(f"payload_contact is {kinds['payload_contact']}; Boolean outputs: {flags}")
reals = [n for n in outputs if kinds[n] == "Real"]
if len(reals) + len(flags) != len(outputs):
    fail("an output is neither Real nor Boolean")

# the thesis' ramp (listing B.15): 0 until 5 s, 0.6 from 15 s, -0.5 from 65 s
ramp = np.array(
    [(0.0, 0.0), (5.0, 0.0), (15.0, 0.6), (55.0, 0.6), (65.0, -0.5)],
    dtype=[("time", np.float64), ("main_command", np.float64)],
)
result = fmpy.simulate_fmu(
    fmu,
    stop_time=60.0,
    step_size=0.01,
    output_interval=0.01,
    input=ramp,
    output=outputs,
)
with open(f"{outdir}/fmu.csv", "w") as f:
    names = result.dtype.names
    f.write(",".join(names) + "\n")
    for row in result:
        f.write(",".join(repr(float(x)) for x in row) + "\n")
print(f"simulate_fmu: {len(result)} rows to t = {result['time'][-1]} s")

unzipdir = extract(fmu)


def instance(name):
    s = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    return s


H = 0.01
out_vrs = [vr[n] for n in reals]
flag_vrs = [vr[n] for n in flags]


def u(t):
    return float(np.interp(t, ramp["time"], ramp["main_command"]))


def step(s, k, record):
    t = k * H
    s.setReal([vr["main_command"]], [u(t)])
    record.append(s.getReal(out_vrs) + [float(b) for b in s.getBoolean(flag_vrs)])
    s.doStep(currentCommunicationPoint=t, communicationStepSize=H)


N = 200  # steps compared after T0 (2 s)
T0 = 400  # 4 s first, so the ramp (from 5 s) is under way in the compared steps
a, b = instance("a"), instance("b")
ya, yb = [], []
for k in range(T0 + N):
    step(a, k, ya)
    step(b, k, yb)
a.terminate(); a.freeInstance()
b.terminate(); b.freeInstance()
c = instance("c")
yc = []
for k in range(T0 + N):
    step(c, k, yc)
if not (ya == yc and yb == yc):
    fail("two interleaved instances differ from one alone")
moved = max(abs(r[reals.index("main_x")] - yc[0][reals.index("main_x")]) for r in yc)
if moved < 1e-3:
    fail(f"the main cylinder did not move ({moved} m): the comparison tests nothing")
print(f"two instances: equal to one alone over {T0 + N} steps (main moved {moved * 1000:.1f} mm)")

# state round trip: c is at t = 6 s
state = c.getFMUstate()
first = []
for k in range(T0 + N, T0 + 2 * N):
    step(c, k, first)
c.setFMUstate(state)
again = []
for k in range(T0 + N, T0 + 2 * N):
    step(c, k, again)
if first != again:
    fail("stepping from a restored state does not repeat the outputs")
c.freeFMUstate(state)
print(f"get/set state: {N} steps repeated bit for bit")

# a step that is not a whole number of mechanics steps
t = (T0 + 2 * N) * H
try:
    c.doStep(currentCommunicationPoint=t, communicationStepSize=0.0015)
    fail("a 1.5 ms step was accepted")
except Exception as e:  # fmpy raises FMICallException for fmi2Error
    if "3" not in str(e) and "Error" not in str(e) and "error" not in str(e):
        fail(f"unexpected exception {e!r}")
c.doStep(currentCommunicationPoint=t, communicationStepSize=H)
print("bad step: refused with fmi2Error, the instance goes on")

# a fixed parameter set after initialisation: refused, the instance goes on
t += H
try:
    c.setReal([vr["payload_mass_kg"]], [9000.0])
    fail("a fixed parameter was set after fmi2ExitInitializationMode")
except Exception as e:
    if "Error" not in str(e) and "error" not in str(e) and "3" not in str(e):
        fail(f"unexpected exception {e!r}")
before = c.getReal([vr["main_x"]])
c.doStep(currentCommunicationPoint=t, communicationStepSize=H)
if c.getReal([vr["payload_mass_kg"]]) == [9000.0] or not np.isfinite(before[0]):
    fail("the refused parameter reached the model")
print("fixed parameter after initialisation: refused with fmi2Error, the instance goes on")
c.terminate()
c.freeInstance()
print("all FMU checks passed")
