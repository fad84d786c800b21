"""A Python "PLC" for the twin's ADS link, served by pyads' ADS test server
(pyads.testserver.AdsTestServer with an AdvancedHandler holding the default
GVL_Twin symbols as PLCVariables): an ADS implementation nobody here wrote
answers the twin's symbol lookups, sum-up reads and sum-up writes.

usage: ads_plc.py TWIN SCENE OUTDIR TOOL_SCENE

1. Lockstep: the PLC program holds the boom at 2 degrees above where it starts
   (a P loop on aJointDeg[0] writing aValveCmd[0]), one PLC cycle per 10 ms;
   the boom is raised, and every sensor value the PLC read equals the twin's
   CSV row at that simulated time, bit for bit.
2. The same PLC program again: the same signals, byte for byte.
3. Watchdog: the heartbeat stops after 100 cycles; the twin trips after
   --watchdog-ms, says so, and the valves are neutral from then on.
4. A missing symbol, and one of another type: refused before the run, named.
5. Tool point (TOOL_SCENE, a scene with [control]): the PLC declares the tool-point
   symbols too and asks the twin's controller to hold the tool point 1.5 m out and
   1 m up from where it starts (nToolMode 1, vessel frame); the tool point gets there,
   the aToolPoint it reads is the CSV's, and a request that does not fit the scene
   (compensate in the vessel frame) is refused and counted while the valid one holds.
Prints one line per check and "all ADS checks passed"; exits 1 on a failure.
"""
import csv
import struct
import subprocess
import sys
import time

from pyads.testserver import AdsTestServer, AdvancedHandler, PLCVariable

from gvl import SYMBOLS, TOOL_SYMBOLS

from plc_checks import check_tool_points

TWIN, SCENE, OUT, TOOL_SCENE = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
CYCLE_S = 0.01
CYCLES = 300



def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def plc(leave_out=(), retype=None, tool_points=False):
    """The test server on a free port with the symbols; returns it, its port
    and the variables by name."""
    handler = AdvancedHandler()
    variables = {}
    for name, ads_type, plc_type, size in SYMBOLS + (TOOL_SYMBOLS if tool_points else []):
        if name in leave_out:
            continue
        if retype and name == retype[0]:
            plc_type, size = retype[1], retype[2]
        v = PLCVariable(name, bytes(size), ads_type, plc_type)
        handler.add_variable(v)
        variables[name] = v
    # the twin has not written yet: a time it never writes
    variables["GVL_Twin.fSimTime"].write(struct.pack("<d", -1.0))
    server = AdsTestServer(handler=handler, ip_address="127.0.0.1", port=0, logging=False)
    port = server.server.getsockname()[1]
    server.start()
    return server, port, variables


def twin(port, csv_path, *extra, scene=None, cycles=CYCLES):
    return subprocess.Popen(
        [TWIN, "run", scene or SCENE, "--control", "ads",
         "--ads-route", f"127.0.0.1:{port}/127.0.0.1.1.1:851",
         "--ads-cycle-ms", str(CYCLE_S * 1000), "--duration", str(cycles * CYCLE_S),
         "--signals", csv_path, "--csv-digits", "exact", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def doubles(v, n):
    return list(struct.unpack(f"<{n}d", v.value))


def run_plc(variables, proc, stop_heartbeat_after=None):
    """The PLC program, one cycle per twin cycle: read the sensors, P loop on
    the boom angle, write the commands and the heartbeat. Returns what it
    read, per cycle."""
    read = []
    last_t = -1.0
    heartbeat = 0
    target = None
    for n in range(CYCLES):
        deadline = time.monotonic() + 20.0
        while True:
            t = doubles(variables["GVL_Twin.fSimTime"], 1)[0]
            if t != last_t:
                break
            if proc.poll() is not None:
                fail(f"the twin ended at cycle {n}: {proc.stderr.read()}")
            if stop_heartbeat_after is not None and n > stop_heartbeat_after:
                return read
            if time.monotonic() > deadline:
                fail(f"no new state from the twin at cycle {n}")
            time.sleep(0.0002)
        last_t = t
        joints = doubles(variables["GVL_Twin.aJointDeg"], 3)
        strokes = doubles(variables["GVL_Twin.aStroke"], 4)
        tension = doubles(variables["GVL_Twin.fRopeTension"], 1)[0]
        read.append((t, joints, strokes, tension))
        if target is None:
            target = joints[0] + 2.0
        u = max(-1.0, min(1.0, 0.5 * (target - joints[0])))
        variables["GVL_Twin.aValveCmd"].write(struct.pack("<4d", u, 0.0, 0.0, 0.0))
        variables["GVL_Twin.aValveEnable"].write(bytes([1, 1, 1, 1]))
        if stop_heartbeat_after is not None and n >= stop_heartbeat_after:
            continue
        heartbeat += 1
        variables["GVL_Twin.nHeartbeat"].write(struct.pack("<I", heartbeat))
    return read


def rows(path):
    with open(path) as f:
        r = csv.reader(f)
        header = next(r)
        return header, [[float(x) for x in row] for row in r]


def lockstep(tag):
    server, port, variables = plc()
    path = f"{OUT}/ads_{tag}.csv"
    started = time.monotonic()
    proc = twin(port, path, "--lockstep")
    read = run_plc(variables, proc)
    out, err = proc.communicate(timeout=60)
    wall = time.monotonic() - started
    server.close()
    if proc.returncode != 0:
        fail(f"lockstep twin: {err}")
    print(f"lockstep {tag}: {CYCLES * CYCLE_S:.1f} s simulated in {wall:.2f} s of wall time "
          f"(real-time factor {CYCLES * CYCLE_S / wall:.2f}, the twin's start included)")
    return path, read, err


# 1. lockstep, the boom raised, the PLC's readings equal the CSV
path_a, read, err = lockstep("a")
header, data = rows(path_a)
col = {h: i for i, h in enumerate(header)}
by_t = {round(r[0] / CYCLE_S): r for r in data}
compared = 0
for t, joints, strokes, tension in read:
    r = by_t.get(round(t / CYCLE_S))
    if r is None:
        fail(f"no CSV row at t = {t}")
    for got, name in [(joints[0], "boom_angle_deg"), (joints[1], "jib_angle_deg"),
                      (joints[2], "slew_angle_deg"), (strokes[0], "main_x"),
                      (strokes[1], "knuckle_x"), (tension, "rope_tension_n")]:
        want = r[col[name]]
        if got != want and not (got == 0.0 and want == 0.0):
            fail(f"t = {t} s, {name}: the PLC read {got!r}, the CSV says {want!r}")
        compared += 1
raised = read[-1][1][0] - read[0][1][0]
if raised < 1.0:
    fail(f"the boom rose {raised:.3f} deg under the PLC's P loop (target +2)")
if abs(read[-1][1][0] - (read[0][1][0] + 2.0)) > 0.5:
    fail(f"the P loop ended {read[-1][1][0] - read[0][1][0]:.3f} deg up, target 2")
print(f"lockstep: {len(read)} PLC cycles, boom raised {raised:.2f} deg, "
      f"{compared} sensor values equal to the CSV bit for bit")
if "ADS 127.0.0.1" not in err or "exchange" not in err:
    fail(f"no exchange statistics: {err}")
print("exchange:", [l for l in err.splitlines() if "exchange" in l][0])

# 2. the same PLC program again: the same bytes
path_b, _, _ = lockstep("b")
if open(path_a, "rb").read() != open(path_b, "rb").read():
    fail("two lockstep runs with the same PLC program differ")
print("lockstep twice: identical signals")

# 3. watchdog
server, port, variables = plc()
path = f"{OUT}/ads_watchdog.csv"
proc = twin(port, path, "--lockstep", "--watchdog-ms", "300")
read = run_plc(variables, proc, stop_heartbeat_after=100)
out, err = proc.communicate(timeout=60)
server.close()
if proc.returncode != 0:
    fail(f"watchdog twin: {err}")
if "ADS watchdog" not in err:
    fail(f"the watchdog did not say it tripped: {err}")
header, data = rows(path)
col = {h: i for i, h in enumerate(header)}
u = [(r[0], r[col["main_u_cmd"]]) for r in data]
before = [v for t, v in u if 0.2 < t < 0.9]
after = [v for t, v in u if t > 1.2]
if not before or max(abs(v) for v in before) == 0.0:
    fail("the PLC's command never reached the valve before the stop")
if any(v != 0.0 for v in after):
    fail("the valve was not neutral after the watchdog tripped")
print(f"watchdog: the heartbeat stopped at cycle 100, the valves neutral from then ({len(after)} rows)")

# 4. a missing symbol and one of another type: refused before the run, by name
for leave_out, retype, want in [
    (("GVL_Twin.aStroke",), None, "GVL_Twin.aStroke"),
    ((), ("GVL_Twin.aJointDeg", "ARRAY [0..3] OF LREAL", 32), "GVL_Twin.aJointDeg"),
]:
    server, port, variables = plc(leave_out=leave_out, retype=retype)
    started = time.monotonic()
    proc = twin(port, f"{OUT}/ads_bad.csv", "--lockstep")
    out, err = proc.communicate(timeout=30)
    server.close()
    if proc.returncode == 0 or want not in err:
        fail(f"{want}: not refused by name: {err}")
    if retype and "ARRAY [0..2] OF LREAL" not in err:
        fail(f"the type mismatch does not say what the twin needs: {err}")
    print(f"refused before the run in {time.monotonic() - started:.1f} s: {err.strip().splitlines()[-1]}")

# 5. tool point: the PLC drives the scene's controller through the tool-point symbols
TOOL_CYCLES = 1500
server, port, variables = plc(tool_points=True)
path = f"{OUT}/ads_tool.csv"
proc = twin(port, path, "--lockstep", scene=TOOL_SCENE, cycles=TOOL_CYCLES)
last_t, heartbeat, target, seen = -1.0, 0, None, []
for n in range(TOOL_CYCLES):
    deadline = time.monotonic() + 20.0
    while True:
        t = doubles(variables["GVL_Twin.fSimTime"], 1)[0]
        if t != last_t:
            break
        if proc.poll() is not None:
            fail(f"the tool-point twin ended at cycle {n}: {proc.stderr.read()}")
        if time.monotonic() > deadline:
            fail(f"no new state from the tool-point twin at cycle {n}")
        time.sleep(0.0002)
    last_t = t
    tool = doubles(variables["GVL_Twin.aToolPoint"], 3)
    seen.append((t, tool))
    if target is None:
        target = [tool[0] + 1.5, tool[1], tool[2] + 1.0]
    # one cycle asks what the scene cannot do: compensate in the vessel frame
    mode = 2 if n == 50 else 1
    variables["GVL_Twin.nToolMode"].write(struct.pack("<I", mode))
    variables["GVL_Twin.nToolFrame"].write(struct.pack("<I", 0))
    variables["GVL_Twin.aToolTarget"].write(struct.pack("<3d", *target))
    variables["GVL_Twin.aToolTargetVel"].write(struct.pack("<3d", 0.0, 0.0, 0.0))
    variables["GVL_Twin.aValveCmd"].write(struct.pack("<4d", 0.0, 0.0, 0.0, 0.0))
    variables["GVL_Twin.aValveEnable"].write(bytes([1, 1, 1, 1]))
    heartbeat += 1
    variables["GVL_Twin.nHeartbeat"].write(struct.pack("<I", heartbeat))
out, err = proc.communicate(timeout=60)
server.close()
if proc.returncode != 0:
    fail(f"tool-point twin: {err}")
if "tool-point symbols in use, 1 request(s) refused" not in err:
    fail(f"the refused tool-point request is not reported: {err}")
miss = check_tool_points(path, seen, target, CYCLE_S, "PLC", fail)
print(f"tool point: the PLC's target 1.5 m out and 1 m up reached within {miss * 100:.1f} cm in "
      f"{TOOL_CYCLES * CYCLE_S:.0f} s; {len(seen)} aToolPoint readings equal to the CSV; "
      "the request that did not fit the scene refused")

print("all ADS checks passed")
