"""FB_BoomHold (the Structured Text beside it) in Python, with pyads' ADS test
server as the PLC runtime: the twin connects to it over ADS as it would to
TwinCAT, this program runs the PLC's cycle.

    pip install pyads==3.6.0
    python3 examples/plc/boom_hold.py [--target-deg 22] [--cycles 2000]
    # in another terminal, within 30 s:
    cranetwin run scenes/default.toml --control ads \
        --ads-route 127.0.0.1:48898/127.0.0.1.1.1:851 --lockstep --ads-cycle-ms 10

Lockstep: one twin cycle per heartbeat, so simulated time follows this loop.
"""
import argparse
import struct
import time

from pyads import constants
from pyads.testserver import AdsTestServer, AdvancedHandler, PLCVariable

LREAL, BOOL, UDINT = constants.ADST_REAL64, constants.ADST_BIT, constants.ADST_UINT32
GVL = [
    ("aValveCmd", LREAL, "ARRAY [0..3] OF LREAL", 32),
    ("aValveEnable", BOOL, "ARRAY [0..3] OF BOOL", 4),
    ("nHeartbeat", UDINT, "UDINT", 4),
    ("fSimTime", LREAL, "LREAL", 8),
    ("aJointDeg", LREAL, "ARRAY [0..2] OF LREAL", 24),
    ("aStroke", LREAL, "ARRAY [0..3] OF LREAL", 32),
    ("aStrokeRate", LREAL, "ARRAY [0..3] OF LREAL", 32),
    ("aPressureA", LREAL, "ARRAY [0..3] OF LREAL", 32),
    ("aPressureB", LREAL, "ARRAY [0..3] OF LREAL", 32),
    ("fRopeTension", LREAL, "LREAL", 8),
    ("aHookPos", LREAL, "ARRAY [0..2] OF LREAL", 24),
    ("aMru", LREAL, "ARRAY [0..5] OF LREAL", 48),
]

p = argparse.ArgumentParser()
p.add_argument("--target-deg", type=float, default=22.0)
p.add_argument("--cycles", type=int, default=2000)
p.add_argument("--cycle-s", type=float, default=0.01)
p.add_argument("--port", type=int, default=48898)
a = p.parse_args()

handler = AdvancedHandler()
gvl = {}
for name, ads_type, plc_type, size in GVL:
    v = PLCVariable("GVL_Twin." + name, bytes(size), ads_type, plc_type)
    handler.add_variable(v)
    gvl[name] = v
gvl["fSimTime"].write(struct.pack("<d", -1.0))
server = AdsTestServer(handler=handler, ip_address="127.0.0.1", port=a.port, logging=False)
server.start()
print(f"PLC runtime on 127.0.0.1:{a.port}; waiting for the twin")

kp, ti, integral, last_t, heartbeat = 0.5, 2.0, 0.0, -1.0, 0
for n in range(a.cycles):
    while struct.unpack("<d", gvl["fSimTime"].value)[0] == last_t:
        time.sleep(0.0002)
    last_t = struct.unpack("<d", gvl["fSimTime"].value)[0]
    boom = struct.unpack("<3d", gvl["aJointDeg"].value)[0]
    error = a.target_deg - boom
    integral = max(-1 / kp, min(1 / kp, integral + error * a.cycle_s / ti))
    u = max(-1.0, min(1.0, kp * (error + integral)))
    gvl["aValveCmd"].write(struct.pack("<4d", u, 0.0, 0.0, 0.0))
    gvl["aValveEnable"].write(bytes([1, 1, 1, 1]))
    heartbeat += 1
    gvl["nHeartbeat"].write(struct.pack("<I", heartbeat))
    if n % 100 == 0:
        print(f"t = {last_t:7.2f} s  boom {boom:7.3f} deg  valve {u:+.3f}")
server.close()
