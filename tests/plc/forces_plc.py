"""Forces mode (`--ads-plant mechanics`, the thesis' split): a Python "PLC" computes the
crane's hydraulics and writes the drives' forces over ADS (pyads' ADS test server); the twin
is the mechanics and returns strokes and rates at the PLC's cycle.

The PLC's hydraulics are written here from docs/hydraulics.md alone (the valve-controlled
cylinder, the slew motor, the ideal power unit of the thesis scenes): spool, orifice edges,
chamber pressures, friction, end stops, RK4 substeps of the scene's hydraulic step along the
motion the mechanics made over the cycle (from the stroke read at the last cycle at the mean
rate up to the one read now), the piston force at the stroke and rate read now.

usage: forces_plc.py TWIN SCENE OUTDIR DURATION_S CYCLE_MS...
For each PLC cycle: the run in forces mode (lockstep on the heartbeat) against the twin's own
embedded run of the same scene and commands; prints, per cycle, the largest difference of
the main and knuckle strokes and the boom, jib and slew angles over the run (or where the
coupling diverged), and `forces mode: done`. Exits 1 when a run fails to start or the 1 ms
cycle is not within 1e-6 of the embedded run.
"""
import csv
import math
import struct
import subprocess
import sys
import time

from pyads.testserver import AdsTestServer, AdvancedHandler, PLCVariable

from gvl import FORCE_SYMBOL, SYMBOLS as GVL

TWIN, SCENE, OUT = sys.argv[1], sys.argv[2], sys.argv[3]
DURATION = float(sys.argv[4])
CYCLES_MS = [float(c) for c in sys.argv[5:]]
SYMBOLS = GVL[:3] + [FORCE_SYMBOL] + GVL[3:]

# --- the hydraulics, docs/hydraulics.md (thesis defaults: scenes/thesis_test2_*.toml) ---
P_SUPPLY, P_TANK = 250.0e5, 1.2e5
KV = 10.0 / math.sqrt(7.0)  # L/min per sqrt(bar) per metering edge
WN, ZETA = 30.0, 0.8  # spool bandwidth [rad/s], damping
BETA = 1.2e9
H_HYD = 1.0e-4  # the scene's hydraulic step [s]


def cylinder(bore, rod, stroke):
    return {"kind": "cyl", "A": math.pi / 4 * bore * bore, "a": math.pi / 4 * (bore * bore - rod * rod),
            "stroke": stroke, "VA0": 0.01, "VB0": 0.01}


MOTOR = {"kind": "motor", "disp_rad": 189.0e-6 / (2.0 * math.pi), "eta": 0.9, "V": 0.005, "gear": 200.0,
         "bearing": 5.0e4}
# drive order main, knuckle, slew (winch: none in these scenes)
DRIVES = [cylinder(0.28, 0.18, 3.07), cylinder(0.22, 0.14, 2.32), MOTOR]


def orifice(opening, p_in, p_out):
    dp = p_in - p_out
    if dp == 0.0:
        return 0.0
    q_lpm = KV * opening * math.copysign(1.0, dp) * math.sqrt(abs(dp) / 1.0e5)
    return q_lpm * (1.0 / 60000.0)


def port_flows(opening, pa, pb):
    if opening > 0.0:
        return orifice(opening, P_SUPPLY, pa), orifice(opening, pb, P_TANK)
    if opening < 0.0:
        return orifice(opening, pa, P_TANK), orifice(opening, P_SUPPLY, pb)
    return 0.0, 0.0


def rates(d, y, u, x, v):
    """State y = [spool, spool rate, p_A, p_B]; d/dt of it at rod position x, rate v."""
    pa, pb = max(y[2], 0.0), max(y[3], 0.0)
    opening = min(max(y[0], -1.0), 1.0)
    qa, qb = port_flows(opening, pa, pb)
    acc = WN * WN * (u - y[0]) - 2.0 * ZETA * WN * y[1]
    if d["kind"] == "cyl":
        va = d["VA0"] + d["A"] * x
        vb = d["VB0"] + d["a"] * (d["stroke"] - x)
        return [y[1], acc, BETA / va * (qa - d["A"] * v), BETA / vb * (d["a"] * v - qb)]
    q_m = d["disp_rad"] * v * d["gear"]
    k = BETA / d["V"]
    return [y[1], acc, k * (qa - q_m), k * (q_m - qb)]


def force(d, y, x, v):
    """The force the mechanics feel: piston force (friction and end stops in), or the torque
    at the king."""
    pa, pb = max(y[2], 0.0), max(y[3], 0.0)
    if d["kind"] == "motor":
        return (pa - pb) * d["disp_rad"] * d["eta"] * d["gear"] - d["bearing"] * v
    s = math.tanh(250.0 * v)
    friction = (10000.0 * math.exp(-v * s / 0.02) + 75.0) * s + 1500.0 * v
    upper = 6.0e9 * (x - d["stroke"]) + 2.0e7 * v if x >= d["stroke"] else 0.0
    lower = 6.0e9 * abs(x) - 2.0e7 * v if x <= 0.0 else 0.0
    return pa * d["A"] - pb * d["a"] - friction - upper + lower


def advance(d, y, u, x0, v_mean, duration):
    """RK4 substeps of H_HYD along x0 + v_mean·t over `duration`; pressures floored at 0 after."""
    y = [y[0], y[1], max(y[2], 0.0), max(y[3], 0.0)]
    n = max(1, round(duration / H_HYD))
    h = duration / n
    for k in range(n):
        t0 = k * h
        xa = lambda tau: x0 + v_mean * (t0 + tau)  # noqa: E731
        k1 = rates(d, y, u, xa(0.0), v_mean)
        y2 = [y[i] + 0.5 * h * k1[i] for i in range(4)]
        k2 = rates(d, y2, u, xa(0.5 * h), v_mean)
        y3 = [y[i] + 0.5 * h * k2[i] for i in range(4)]
        k3 = rates(d, y3, u, xa(0.5 * h), v_mean)
        y4 = [y[i] + h * k3[i] for i in range(4)]
        k4 = rates(d, y4, u, xa(h), v_mean)
        y = [y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(4)]
    return [y[0], y[1], max(y[2], 0.0), max(y[3], 0.0)]


def command(t):
    """The scene's programs: main steps to 1 at 1 s (thesis_test2_main), the rest neutral."""
    return [0.0 if t < 1.0 else 1.0, 0.0, 0.0]


# --- the ADS side ---
def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def plc():
    handler = AdvancedHandler()
    variables = {}
    for name, ads_type, plc_type, size in SYMBOLS:
        v = PLCVariable(name, bytes(size), ads_type, plc_type)
        handler.add_variable(v)
        variables[name] = v
    variables["GVL_Twin.fSimTime"].write(struct.pack("<d", -1.0))
    server = AdsTestServer(handler=handler, ip_address="127.0.0.1", port=0, logging=False)
    port = server.server.getsockname()[1]
    server.start()
    return server, port, variables


def doubles(v, n):
    return list(struct.unpack(f"<{n}d", v.value))


def rows(path):
    with open(path) as f:
        r = csv.reader(f)
        header = next(r)
        return header, [[float(x) for x in row] for row in r]


def forces_run(cycle_ms):
    server, port, variables = plc()
    path = f"{OUT}/forces_{cycle_ms:g}ms.csv"
    proc = subprocess.Popen(
        [TWIN, "run", SCENE, "--control", "ads", "--ads-plant", "mechanics",
         "--ads-route", f"127.0.0.1:{port}/127.0.0.1.1.1:851", "--ads-cycle-ms", f"{cycle_ms:g}",
         "--lockstep", "--watchdog-ms", "10000", "--duration", f"{DURATION:g}",
         "--signals", path, "--csv-digits", "exact"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    states = [[0.0, 0.0, 0.0, 0.0] for _ in DRIVES]  # the scenes' initial state: spools shut, 0 Pa
    last = None  # (t, strokes) read at the last cycle
    heartbeat, last_t, began = 0, -1.0, time.monotonic()
    while True:
        deadline = time.monotonic() + 20.0
        while True:
            t = doubles(variables["GVL_Twin.fSimTime"], 1)[0]
            if t != last_t:
                break
            if proc.poll() is not None:
                out, err = proc.communicate()
                server.close()
                return path, proc.returncode, err, time.monotonic() - began
            if time.monotonic() > deadline:
                fail(f"no new state from the twin after t = {last_t}")
            time.sleep(0.00005)
        last_t = t
        x = doubles(variables["GVL_Twin.aStroke"], 4)
        v = doubles(variables["GVL_Twin.aStrokeRate"], 4)
        if last is not None:
            t0, x0 = last
            u = command(t0)
            dt = t - t0
            for i, d in enumerate(DRIVES):
                states[i] = advance(d, states[i], u[i], x0[i], (x[i] - x0[i]) / dt, dt)
        last = (t, x)
        f = [force(d, states[i], x[i], v[i]) for i, d in enumerate(DRIVES)] + [0.0]
        variables["GVL_Twin.aForce"].write(struct.pack("<4d", *f))
        variables["GVL_Twin.aValveCmd"].write(struct.pack("<4d", *(command(t) + [0.0])))
        variables["GVL_Twin.aValveEnable"].write(bytes([1, 1, 1, 1]))
        heartbeat += 1
        variables["GVL_Twin.nHeartbeat"].write(struct.pack("<I", heartbeat))


# the twin's own hydraulics: the reference
ref_path = f"{OUT}/embedded.csv"
done = subprocess.run([TWIN, "run", SCENE, "--duration", f"{DURATION:g}", "--signals", ref_path,
                       "--csv-digits", "exact"], capture_output=True, text=True)
if done.returncode != 0:
    fail(f"the embedded run: {done.stderr}")
header, ref = rows(ref_path)
col = {h: i for i, h in enumerate(header)}
COMPARED = [("main_x", "m"), ("knuckle_x", "m"), ("boom_angle_deg", "deg"), ("jib_angle_deg", "deg"),
            ("slew_angle_deg", "deg")]
moved = ref[-1][col["main_x"]] - ref[0][col["main_x"]]
print(f"embedded run: {DURATION:g} s of {SCENE.rsplit('/', 1)[-1]}, main stroke {moved:.3f} m, "
      f"boom {ref[0][col['boom_angle_deg']]:.2f} -> {ref[-1][col['boom_angle_deg']]:.2f} deg")
results = {}
for cycle in CYCLES_MS:
    path, rc, err, wall = forces_run(cycle)
    try:
        h, data = rows(path)
    except FileNotFoundError:
        fail(f"{cycle} ms: the twin wrote no signals: {err}")
    if h != header:
        fail(f"{cycle} ms: the forces-mode CSV's columns differ")
    n = min(len(data), len(ref))
    worst = {name: max(abs(data[k][col[name]] - ref[k][col[name]]) for k in range(n)) for name, _ in COMPARED}
    ended = data[n - 1][0] if n else 0.0
    status = "ran to the end" if rc == 0 else f"stopped at t = {ended:.2f} s: {err.strip().splitlines()[-1]}"
    results[cycle] = (rc, worst)
    print(f"{cycle:g} ms cycle ({wall:.1f} s wall): " + ", ".join(
        f"{name} {worst[name]:.2e} {unit}" for name, unit in COMPARED) + f" — {status}")
if 1.0 in results:
    rc, worst = results[1.0]
    if rc != 0 or max(worst.values()) > 1e-6:
        fail(f"the 1 ms cycle does not reproduce the embedded hydraulics: {worst}")
print("forces mode: done")
