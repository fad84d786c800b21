#!/usr/bin/env python3
"""Tool-point control from Python: draws a square with the crane's tool point
through the twin's tool-point service, in lockstep, and reports the tracking
error it measured from the twin's state.

    pip install iceoryx2==0.10.0
    cranetwin run scenes/tool_point_square.toml --control external --lockstep \\
        --instance sq --duration 90 --state-every 10                             # terminal 1
    python3 examples/python/square_client.py --instance sq                       # terminal 2

Every 10 ms of simulated time it publishes a ToolPointMsg (mode hold, vessel
frame, the target's position and velocity on the square) and then a
CommandMsg that advances the twin 10 steps (valves neutral: the twin's
controller drives main, knuckle and slew), and waits for that batch's state.
The square starts where the tool point is: +x, then up, then -x, then down,
`--side-m` long at `--speed-m-s`. The sea must be still (the vessel frame is
then the world's, in which the state reports the tool point).

The ctypes layouts (cranetwin_ipc.py beside this file) mirror docs/ipc.md.
"""

import argparse
import ctypes
import math
import sys
import time

import iceoryx2 as iox2

from cranetwin_ipc import (
    LAYOUT_VERSION, CommandMsg, StateMsg, ToolPointMsg, ValveCommand, open_service,
)


def square(p0, side, speed, t):
    """Position and velocity on the square (x, then z up, then -x, then down) at t."""
    leg = side / speed
    dirs = [(1, 0, 0), (0, 0, 1), (-1, 0, 0), (0, 0, -1)]
    corner = list(p0)
    for d in dirs:
        if t < leg:
            return [corner[k] + d[k] * speed * t for k in range(3)], [d[k] * speed for k in range(3)]
        corner = [corner[k] + d[k] * side for k in range(3)]
        t -= leg
    return corner, [0.0, 0.0, 0.0]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--instance", default="default")
    parser.add_argument("--side-m", type=float, default=10.0)
    parser.add_argument("--speed-m-s", type=float, default=0.5)
    parser.add_argument("--settle-s", type=float, default=3.0, help="hold the start this long first [s]")
    parser.add_argument("--timeout-s", type=float, default=20.0, help="wait at most this long for a state [s]")
    args = parser.parse_args()
    if not (args.side_m > 0 and args.speed_m_s > 0):
        print("--side-m and --speed-m-s must be positive", file=sys.stderr)
        return 2

    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)

    commands = open_service(node, args.instance, "commands", CommandMsg).publisher_builder().create()
    targets = open_service(node, args.instance, "toolpoint", ToolPointMsg).publisher_builder().create()
    states = open_service(node, args.instance, "state", StateMsg).subscriber_builder().create()

    def publish(port, msg):
        port.loan_uninit().write_payload(msg).send()

    neutral = (ValveCommand * 4)(*[ValveCommand(0.0, 1, 0) for _ in range(4)])

    def advance(seq, tp):
        """Sends the target (if any) and a 10-step command; returns that batch's state."""
        if tp is not None:
            publish(targets, tp)
        cmd = CommandMsg(LAYOUT_VERSION, 10, seq, time.monotonic_ns(), neutral)
        deadline = time.monotonic() + args.timeout_s
        last_send = 0.0
        while True:
            # resend (same sequence: no extra steps) until the twin has started
            if time.monotonic() - last_send > 0.05:
                publish(commands, cmd)
                last_send = time.monotonic()
            while True:
                r = states.receive()
                if r is None:
                    break
                s = StateMsg.from_buffer_copy(r.payload().contents)
                r.delete()
                if s.command_sequence == seq:
                    return s
            if time.monotonic() > deadline:
                raise TimeoutError(f"no state for command {seq} within {args.timeout_s} s")
            time.sleep(0.0001)

    seq = 1
    s = advance(seq, None)  # the state at t = 0
    if any(abs(v) > 1e-9 for v in (s.vessel_surge_m, s.vessel_sway_m, s.vessel_heave_m, s.vessel_roll_rad, s.vessel_pitch_rad, s.vessel_yaw_rad)):
        print("the sea moves the vessel: this example needs a still sea", file=sys.stderr)
        return 2
    p0 = list(s.tool_point_m)
    print(f"start: tool point ({p0[0]:.3f}, {p0[1]:.3f}, {p0[2]:.3f}) m at t = {s.sim_time_s} s", flush=True)
    duration = args.settle_s + 4.0 * args.side_m / args.speed_m_s + 2.0
    t0 = args.settle_s
    errors = []
    worst = 0.0
    while True:
        seq += 1
        t = 0.01 * (seq - 1)  # the batch starts at step 10 (seq - 1)
        if t > duration:
            break
        pos, vel = square(p0, args.side_m, args.speed_m_s, max(0.0, t - t0))
        if t < t0:
            vel = [0.0, 0.0, 0.0]
        tp = ToolPointMsg(LAYOUT_VERSION, 1, 0, 0, seq, time.monotonic_ns(), (ctypes.c_double * 3)(*pos),
                          (ctypes.c_double * 3)(*vel))
        s = advance(seq, tp)
        # the state of the batch's first step: the tool point at t against the target at t
        if t >= t0:
            e = math.dist(list(s.tool_point_m), pos)
            errors.append(e)
            worst = max(worst, e)
        if seq % 1000 == 0:
            print(f"t = {s.sim_time_s:6.2f} s  error {errors[-1] * 100 if errors else 0.0:5.1f} cm", flush=True)
    rms = math.sqrt(sum(e * e for e in errors) / max(1, len(errors)))
    print(f"square {args.side_m} m at {args.speed_m_s} m/s: tracking error RMS {rms * 100:.1f} cm, "
          f"max {worst * 100:.1f} cm over {len(errors)} samples; {s.rejected_commands} messages rejected", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
