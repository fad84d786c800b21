"""Checks the PLC-link tests (ads_plc.py, opcua_client.py) share."""
import csv


def check_tool_points(path, seen, target, cycle_s, who, fail):
    """Every tool point `who` read, (t, [x, y, z]), equals the CSV's row at t
    bit for bit, and the run ends within 0.1 m of `target`; returns the miss
    [m]."""
    with open(path) as f:
        r = csv.reader(f)
        header = next(r)
        data = [[float(x) for x in row] for row in r]
    col = {h: i for i, h in enumerate(header)}
    by_t = {round(row[0] / cycle_s): row for row in data}
    for t, tool in seen:
        row = by_t[round(t / cycle_s)]
        want = [row[col[f"tool_{a}_m"]] for a in "xyz"]
        if tool != want:
            fail(f"t = {t} s: the {who} read the tool point {tool}, the CSV says {want}")
    end = [data[-1][col[f"tool_{a}_m"]] for a in "xyz"]
    miss = max(abs(a - b) for a, b in zip(end, target))
    if miss > 0.1:
        fail(f"the tool point ended {miss:.3f} m from the {who}'s target {target} "
             f"(at {end}, from {seen[0][1]})")
    return miss
