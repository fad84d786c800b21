#!/usr/bin/env python3
"""External controller for a running cranetwin, in Python (the thesis' Xbox/Python
workflow): drives the main boom with a valve ramp over iceoryx2 and prints the state.

    pip install iceoryx2==0.10.0
    cranetwin run scenes/default.toml --control external --realtime --duration 60   # terminal 1
    python3 examples/python/ramp_client.py --instance default --seconds 20          # terminal 2

The ctypes layouts (cranetwin_ipc.py beside this file) mirror docs/ipc.md.
"""

import argparse
import sys
import time

import iceoryx2 as iox2

from cranetwin_ipc import LAYOUT_VERSION, CommandMsg, StateMsg, ValveCommand, open_service


def ramp(t: float, scale: float) -> float:
    """The thesis' ramp (listing B.15) with y0 = 0, y1 = 0.6, y3 = -0.5, times scaled."""
    t0, t1, t2, t3, t4, t5 = (x * scale for x in (5, 15, 55, 65, 95, 105))
    y0, y1, y3 = 0.0, 0.6, -0.5
    if t < t0:
        return y0
    if t < t1:
        return y0 + (y1 - y0) * (t - t0) / (t1 - t0)
    if t < t2:
        return y1
    if t < t3:
        return y1 + (y3 - y1) * (t - t2) / (t3 - t2)
    if t < t4:
        return y3
    if t < t5:
        return y3 + (y0 - y3) * (t - t4) / (t5 - t4)
    return y0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--instance", default="default")
    parser.add_argument("--seconds", type=float, default=120.0, help="how long to drive [s]")
    parser.add_argument("--time-scale", type=float, default=1.0, help="scale of the ramp's times")
    args = parser.parse_args()

    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)

    publisher = open_service(node, args.instance, "commands", CommandMsg).publisher_builder().create()
    subscriber = open_service(node, args.instance, "state", StateMsg).subscriber_builder().create()

    start = time.monotonic()
    sequence = 0
    last_print = -1.0
    while time.monotonic() - start < args.seconds:
        sequence += 1
        elapsed = time.monotonic() - start
        valves = (ValveCommand * 4)(
            ValveCommand(ramp(elapsed, args.time_scale), 1, 0), ValveCommand(0.0, 1, 0), ValveCommand(0.0, 1, 0),
            ValveCommand(0.0, 1, 0)
        )
        msg = CommandMsg(LAYOUT_VERSION, 10, sequence, time.monotonic_ns(), valves)
        sample = publisher.loan_uninit()
        sample = sample.write_payload(msg)
        sample.send()
        while True:
            received = subscriber.receive()
            if received is None:
                break
            s = StateMsg.from_buffer_copy(received.payload().contents)
            received.delete()  # give the sample back to the twin
            if s.sim_time_s - last_print >= 1.0:
                last_print = s.sim_time_s
                m = s.actuators[0]
                print(
                    f"t = {s.sim_time_s:7.2f} s  u = {m.command:+.3f}  x = {m.position:.4f} m  "
                    f"p_A = {m.pressure_a_pa / 1e5:6.1f} bar  watchdog {'TRIPPED' if s.watchdog_tripped else 'ok'}",
                    flush=True,
                )
        time.sleep(0.01)
    return 0


if __name__ == "__main__":
    sys.exit(main())
