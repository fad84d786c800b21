"""An OPC UA client for the twin's server (`--control opcua`), written with
asyncua 2.1.0, an OPC UA implementation nobody here wrote.

usage: opcua_client.py TWIN SCENE OUTDIR TOOL_SCENE

1. Lockstep: the client finds the object `Crane` in the twin's namespace
   (urn:cranetwin) by its browse path, subscribes to fRopeTension, and runs a
   P loop that holds the boom 2 degrees above where it starts: each cycle it
   waits for a new fSimTime, reads aJointDeg, and writes aValveCmd,
   aValveEnable and nHeartbeat in one Write request. The boom is raised, the
   joint angles it read equal the twin's CSV row at that time bit for bit,
   and the subscription's notifications carry rope tensions of the CSV.
2. The same client again: the same signals, byte for byte.
3. Without --opcua-allow-anonymous-write an anonymous client reads but its
   write is refused (BadUserAccessDenied); a user of --opcua-user writes, over
   the Basic256Sha256 Sign&Encrypt endpoint with a client certificate.
4. Values the server takes but the twin must not (a Double in the UInt32
   nHeartbeat, five values in aValveCmd): not taken, named in the twin's log.
5. Tool point (TOOL_SCENE, a scene with [control]): the client asks the twin's
   controller through nToolMode, nToolFrame, aToolTarget, aToolTargetVel to hold
   the tool point 1.5 m out and 1 m up from where it starts; it gets there, the
   aToolPoint read is the CSV's, and a request the scene cannot take
   (compensate in the vessel frame) is refused and counted.
Prints one line per check and "all OPC UA checks passed"; exits 1 on a failure.
"""
import asyncio
import csv
import logging
import os
import socket
import subprocess
import sys
import time

from asyncua import Client, ua

from plc_checks import check_tool_points

TWIN, SCENE, OUT, TOOL_SCENE = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
CYCLE_S = 0.01
CYCLES = 300
NS = "urn:cranetwin"
# the server stops with the twin's run: asyncua logs its end of the session
logging.getLogger("asyncua").setLevel(logging.CRITICAL)


PROCS = []


def fail(msg):
    print("FAIL:", msg)
    for p in PROCS:
        p.kill()
    sys.exit(1)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def twin(port, csv_path, *extra, cycles=CYCLES, env=None, scene=None):
    PROCS.append(subprocess.Popen(
        [TWIN, "run", scene or SCENE, "--control", "opcua",
         "--opcua-endpoint", f"opc.tcp://127.0.0.1:{port}",
         "--opcua-pki", f"{OUT}/pki",
         "--opcua-cycle-ms", str(CYCLE_S * 1000), "--duration", str(cycles * CYCLE_S),
         "--signals", csv_path, "--csv-digits", "exact", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env))
    return PROCS[-1]


async def connect(client, proc):
    """Connects once the twin's server listens (it starts with the twin)."""
    deadline = time.monotonic() + 30.0
    while True:
        try:
            await client.connect()
            return
        except (OSError, asyncio.TimeoutError, ua.UaError):
            if proc.poll() is not None:
                fail(f"the twin ended before its server answered: {proc.stderr.read()}")
            if time.monotonic() > deadline:
                fail("the twin's OPC UA server did not answer within 30 s")
            await asyncio.sleep(0.05)


async def crane_nodes(client):
    ns = await client.get_namespace_index(NS)
    crane = await client.nodes.objects.get_child(f"{ns}:Crane")
    names = [(await c.read_browse_name()).Name for c in await crane.get_children()]
    return {n: await crane.get_child(f"{ns}:{n}") for n in names}


class Tensions:
    """The subscription's data changes of fRopeTension."""

    def __init__(self):
        self.values = []

    def datachange_notification(self, node, val, data):
        self.values.append(val)


async def next_state(nodes, proc, last_t, n):
    """Waits for the twin's next cycle (a new fSimTime); returns its time."""
    deadline = time.monotonic() + 20.0
    while True:
        t = await nodes["fSimTime"].read_value()
        if t != last_t:
            return t
        if proc.poll() is not None:
            fail(f"the twin ended at cycle {n}: {proc.stderr.read()}")
        if time.monotonic() > deadline:
            fail(f"no new state from the twin at cycle {n}")
        await asyncio.sleep(0.0002)


async def run_client(proc):
    """The P loop over one lockstep run; returns what it read and the tensions
    its subscription was told."""
    client = Client(url=proc.url, timeout=10)
    await connect(client, proc)
    try:
        nodes = await crane_nodes(client)
        for want in ["aValveCmd", "aValveEnable", "nHeartbeat", "fSimTime", "aJointDeg",
                     "aStroke", "aStrokeRate", "aPressureA", "aPressureB", "fRopeTension",
                     "aHookPos", "aMru"]:
            if want not in nodes:
                fail(f"the Crane object has no {want}: {sorted(nodes)}")
        tensions = Tensions()
        # every change, queued between publishes (the twin changes it each cycle)
        sub = await client.create_subscription(10, tensions)
        await sub.subscribe_data_change(nodes["fRopeTension"], queuesize=1000,
                                        sampling_interval=0)
        read, last_t, heartbeat, target = [], -1.0, 0, None
        for n in range(CYCLES):
            t = last_t = await next_state(nodes, proc, last_t, n)
            joints = await nodes["aJointDeg"].read_value()
            read.append((t, list(joints)))
            if target is None:
                target = joints[0] + 2.0
            u = max(-1.0, min(1.0, 0.5 * (target - joints[0])))
            heartbeat += 1
            if n == CYCLES - 1:
                # the last cycle: the twin ends after it; the subscription
                # first, once it has told the tension of this cycle
                now = await nodes["fRopeTension"].read_value()
                caught_up = time.monotonic() + 5.0
                while not (tensions.values and tensions.values[-1] == now):
                    if time.monotonic() > caught_up:
                        fail(f"the subscription never told the tension {now} of the last cycle")
                    await asyncio.sleep(0.005)
                await sub.delete()
            await client.write_values(
                [nodes["aValveCmd"], nodes["aValveEnable"], nodes["nHeartbeat"]],
                [ua.DataValue(ua.Variant([u, 0.0, 0.0, 0.0], ua.VariantType.Double)),
                 ua.DataValue(ua.Variant([True] * 4, ua.VariantType.Boolean)),
                 ua.DataValue(ua.Variant(heartbeat, ua.VariantType.UInt32))])
        return read, tensions.values
    finally:
        await client.disconnect()


def rows(path):
    with open(path) as f:
        r = csv.reader(f)
        header = next(r)
        return header, [[float(x) for x in row] for row in r]


async def lockstep(tag):
    port = free_port()
    path = f"{OUT}/opcua_{tag}.csv"
    started = time.monotonic()
    # the watchdog is the ADS test's; a client slowed by a busy machine must
    # not trip it here (the twin would run on without it and end early)
    proc = twin(port, path, "--lockstep", "--opcua-allow-anonymous-write", "--watchdog-ms", "20000")
    proc.url = f"opc.tcp://127.0.0.1:{port}"
    read, tensions = await run_client(proc)
    out, err = proc.communicate(timeout=60)
    wall = time.monotonic() - started
    if proc.returncode != 0:
        fail(f"lockstep twin: {err}")
    print(f"lockstep {tag}: {CYCLES * CYCLE_S:.1f} s simulated in {wall:.2f} s of wall time "
          f"(real-time factor {CYCLES * CYCLE_S / wall:.2f}, the twin's start included)")
    return path, read, tensions, err


async def main():
    # 1. lockstep: the boom raised, the joints read equal the CSV, the tension subscribed
    path_a, read, tensions, err = await lockstep("a")
    header, data = rows(path_a)
    col = {h: i for i, h in enumerate(header)}
    by_t = {round(r[0] / CYCLE_S): r for r in data}
    compared = 0
    for t, joints in read:
        r = by_t.get(round(t / CYCLE_S))
        if r is None:
            fail(f"no CSV row at t = {t}")
        for got, name in [(joints[0], "boom_angle_deg"), (joints[1], "jib_angle_deg"),
                          (joints[2], "slew_angle_deg")]:
            want = r[col[name]]
            if got != want and not (got == 0.0 and want == 0.0):
                fail(f"t = {t} s, {name}: the client read {got!r}, the CSV says {want!r}")
            compared += 1
    raised = read[-1][1][0] - read[0][1][0]
    if raised < 1.0 or abs(raised - 2.0) > 0.5:
        fail(f"the boom rose {raised:.3f} deg under the client's P loop (target +2)")
    csv_tensions = {r[col["rope_tension_n"]] for r in data}
    # every change of the tension up to the last cycle's state, told
    last_t = read[-1][0]
    seq = [r[col["rope_tension_n"]] for r in data if r[0] <= last_t + 1e-9]
    got = set(tensions)
    missing = [v for v in seq if v not in got]
    if missing:
        fail(f"the subscription to fRopeTension missed {len(missing)} of the CSV's "
             f"{len(set(seq))} values up to t = {last_t} s, e.g. {missing[:3]}")
    strangers = [v for v in tensions if v not in csv_tensions and v != 0.0]
    if strangers:
        fail(f"the subscription was told tensions the CSV does not have: {strangers[:3]}")
    if len(set(tensions)) < 5:
        fail(f"the subscribed tension never changed: {tensions[:5]}")
    print(f"lockstep: {len(read)} cycles, boom raised {raised:.2f} deg, {compared} joint "
          f"angles equal to the CSV bit for bit; {len(tensions)} tension notifications, "
          f"each a CSV value")
    lines = [l for l in err.splitlines() if "exchange" in l]
    if not lines:
        fail(f"no exchange statistics: {err}")
    print("exchange:", lines[0].strip())
    if "watchdog tripped 0 time(s)" not in lines[0]:
        fail(f"the watchdog tripped in lockstep: {lines[0]}")

    # 2. the same client again: the same bytes
    path_b, _, _, _ = await lockstep("b")
    if open(path_a, "rb").read() != open(path_b, "rb").read():
        fail("two lockstep runs with the same client differ")
    print("lockstep twice: identical signals")

    # 3. anonymous clients read, do not write; a user writes over Basic256Sha256
    port = free_port()
    env = dict(os.environ, CRANETWIN_OPCUA_PASSWORD="crane-secret")
    proc = twin(port, f"{OUT}/opcua_auth.csv", "--opcua-user", "operator",
                cycles=3000, env=env)
    proc.url = f"opc.tcp://127.0.0.1:{port}"
    anonymous = Client(url=proc.url, timeout=10)
    await connect(anonymous, proc)
    try:
        nodes = await crane_nodes(anonymous)
        t = await nodes["fSimTime"].read_value()
        try:
            await nodes["aValveCmd"].write_value(
                ua.DataValue(ua.Variant([0.1, 0.0, 0.0, 0.0], ua.VariantType.Double)))
            fail("an anonymous client wrote aValveCmd without --opcua-allow-anonymous-write")
        except ua.uaerrors.BadUserAccessDenied:
            pass
        print(f"anonymous: read fSimTime = {t}, its write refused (BadUserAccessDenied)")
    finally:
        await anonymous.disconnect()
    from asyncua.crypto.cert_gen import setup_self_signed_certificate
    from asyncua.crypto.security_policies import SecurityPolicyBasic256Sha256
    from cryptography.x509.oid import ExtendedKeyUsageOID
    from pathlib import Path
    cert, key = Path(OUT, "client_cert.der"), Path(OUT, "client_key.pem")
    await setup_self_signed_certificate(
        key, cert, "urn:cranetwin:test-client", socket.gethostname(),
        [ExtendedKeyUsageOID.CLIENT_AUTH], {"countryName": "NO", "organizationName": "test"})
    user = Client(url=proc.url, timeout=10)
    user.application_uri = "urn:cranetwin:test-client"
    await user.set_security(SecurityPolicyBasic256Sha256, str(cert), str(key),
                            mode=ua.MessageSecurityMode.SignAndEncrypt)
    user.set_user("operator")
    user.set_password("crane-secret")
    await connect(user, proc)
    try:
        nodes = await crane_nodes(user)
        await nodes["aValveEnable"].write_value(
            ua.DataValue(ua.Variant([True] * 4, ua.VariantType.Boolean)))
        print("user operator over Basic256Sha256 Sign&Encrypt: write accepted")
        # 4. values the server takes but the twin does not: another type, another length
        await nodes["nHeartbeat"].write_value(ua.DataValue(ua.Variant(1.5, ua.VariantType.Double)))
        await asyncio.sleep(0.3)
        await nodes["nHeartbeat"].write_value(ua.DataValue(ua.Variant(7, ua.VariantType.UInt32)))
        await nodes["aValveCmd"].write_value(
            ua.DataValue(ua.Variant([0.1] * 5, ua.VariantType.Double)))
        await asyncio.sleep(0.3)
    finally:
        await user.disconnect()
    proc.terminate()
    _, err = proc.communicate(timeout=30)
    for want in ["Crane.nHeartbeat holds Double, not the UInt32 it takes",
                 "Crane.aValveCmd holds Double[5], not the Double[4] it takes"]:
        if want not in err:
            fail(f"the twin did not say: {want}\n{err}")
    print("wrong type and wrong length: not taken, named in the twin's log")

    # 5. tool point: the client drives the scene's controller
    tool_cycles = 1500
    port = free_port()
    path = f"{OUT}/opcua_tool.csv"
    proc = twin(port, path, "--lockstep", "--opcua-allow-anonymous-write", "--watchdog-ms",
                "20000", cycles=tool_cycles, scene=TOOL_SCENE)
    proc.url = f"opc.tcp://127.0.0.1:{port}"
    client = Client(url=proc.url, timeout=10)
    await connect(client, proc)
    seen, last_t, heartbeat, target = [], -1.0, 0, None
    try:
        nodes = await crane_nodes(client)
        for want in ["nToolMode", "nToolFrame", "aToolTarget", "aToolTargetVel", "aToolPoint"]:
            if want not in nodes:
                fail(f"a scene with [control] has no {want} on Crane: {sorted(nodes)}")
        for n in range(tool_cycles):
            t = last_t = await next_state(nodes, proc, last_t, n)
            tool = list(await nodes["aToolPoint"].read_value())
            seen.append((t, tool))
            if target is None:
                target = [tool[0] + 1.5, tool[1], tool[2] + 1.0]
            # one cycle asks what the scene cannot do: compensate in the vessel frame
            mode = 2 if n == 50 else 1
            heartbeat += 1
            await client.write_values(
                [nodes["nToolMode"], nodes["nToolFrame"], nodes["aToolTarget"],
                 nodes["aToolTargetVel"], nodes["nHeartbeat"]],
                [ua.DataValue(ua.Variant(mode, ua.VariantType.UInt32)),
                 ua.DataValue(ua.Variant(0, ua.VariantType.UInt32)),
                 ua.DataValue(ua.Variant(target, ua.VariantType.Double)),
                 ua.DataValue(ua.Variant([0.0] * 3, ua.VariantType.Double)),
                 ua.DataValue(ua.Variant(heartbeat, ua.VariantType.UInt32))])
    finally:
        await client.disconnect()
    _, err = proc.communicate(timeout=60)
    if proc.returncode != 0:
        fail(f"tool-point twin: {err}")
    if "tool-point variables in use, 1 request(s) refused" not in err:
        fail(f"the refused tool-point request is not reported: {err}")
    miss = check_tool_points(path, seen, target, CYCLE_S, "client", fail)
    print(f"tool point: the client's target 1.5 m out and 1 m up reached within {miss * 100:.1f} cm "
          f"in {tool_cycles * CYCLE_S:.0f} s; {len(seen)} aToolPoint readings equal to the CSV; "
          "the request that did not fit the scene refused")
    print("all OPC UA checks passed")


asyncio.run(main())
