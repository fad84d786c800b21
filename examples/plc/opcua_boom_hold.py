"""FB_BoomHold's PI loop as an OPC UA client (asyncua), as a SCADA or a
Siemens / CODESYS engineer would drive the twin's OPC UA server.

    pip install asyncua==2.1.0
    cranetwin run scenes/default.toml --control opcua --lockstep \
        --opcua-endpoint opc.tcp://127.0.0.1:4840 --opcua-cycle-ms 10 \
        --opcua-allow-anonymous-write --duration 20 &
    python3 examples/plc/opcua_boom_hold.py [--target-deg 22] [--cycles 2000]

Lockstep: the twin advances one cycle each time nHeartbeat changes, so the
client writes the commands and the heartbeat in one Write request and waits
for a new fSimTime before its next cycle. The rope tension comes by
subscription, as a SCADA screen would show it.
"""
import argparse
import asyncio

from asyncua import Client, ua


class Tension:
    value = 0.0

    def datachange_notification(self, node, val, data):
        Tension.value = val


async def main(a):
    async with Client(url=a.url) as client:
        ns = await client.get_namespace_index("urn:cranetwin")
        crane = await client.nodes.objects.get_child(f"{ns}:Crane")
        node = {n: await crane.get_child(f"{ns}:{n}") for n in
                ["aValveCmd", "aValveEnable", "nHeartbeat", "fSimTime", "aJointDeg",
                 "fRopeTension"]}
        sub = await client.create_subscription(100, Tension())
        await sub.subscribe_data_change(node["fRopeTension"])
        kp, ti, integral, last_t, heartbeat = 0.5, 2.0, 0.0, None, 0
        for n in range(a.cycles):
            t = await node["fSimTime"].read_value()
            while t == last_t:
                await asyncio.sleep(0.0002)
                t = await node["fSimTime"].read_value()
            last_t = t
            boom = (await node["aJointDeg"].read_value())[0]
            error = a.target_deg - boom
            integral = max(-1 / kp, min(1 / kp, integral + error * a.cycle_s / ti))
            u = max(-1.0, min(1.0, kp * (error + integral)))
            heartbeat += 1
            await client.write_values(
                [node["aValveCmd"], node["aValveEnable"], node["nHeartbeat"]],
                [ua.DataValue(ua.Variant([u, 0.0, 0.0, 0.0], ua.VariantType.Double)),
                 ua.DataValue(ua.Variant([True] * 4, ua.VariantType.Boolean)),
                 ua.DataValue(ua.Variant(heartbeat, ua.VariantType.UInt32))])
            if n % 100 == 0:
                print(f"t = {t:7.2f} s  boom {boom:7.3f} deg  valve {u:+.3f}  "
                      f"rope {Tension.value / 1e3:6.1f} kN")


p = argparse.ArgumentParser()
p.add_argument("--url", default="opc.tcp://127.0.0.1:4840")
p.add_argument("--target-deg", type=float, default=22.0)
p.add_argument("--cycles", type=int, default=2000)
p.add_argument("--cycle-s", type=float, default=0.01)
asyncio.run(main(p.parse_args()))
