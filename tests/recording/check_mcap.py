"""Reads a cranetwin MCAP recording with the reference reader (`mcap` 1.6.0)
and checks it against the run's signals CSV and the GLB assets:

- the schemas are JSON Schemas (`jsonschema` encoding, valid by the JSON Schema
  meta-schema), the scene's named as Foxglove's types; every message validates
  against its channel's schema;
- `/signals`: one message per CSV row, the CSV's columns, each value equal to
  the CSV's (its 15 significant digits), log time = the row's t;
- `/tf`: one message per frame, every pose a unit quaternion in `world`; the
  hook's frame where the CSV puts the hook (rows and frames at common times);
- `/scene`: every frame of `/tf` has its entity before or with its first pose,
  each part's triangles span its GLB's POSITION bounds (accessor min/max), the
  ropes' line list ends at the hook.

Usage: check_mcap.py RECORDING.mcap SIGNALS.csv ASSETS_DIR FPS
Prints one line `mcap ok: …` and exits 0, or names the first failure.
"""

import csv
import json
import math
import struct
import sys
from pathlib import Path

import jsonschema
from mcap.reader import make_reader


def fail(msg):
    print(f"FAIL: {msg}")
    sys.exit(1)


def glb_bounds(path):
    """The POSITION accessors' min/max of a GLB (its JSON chunk), over all primitives."""
    data = Path(path).read_bytes()
    magic, _version, _length = struct.unpack_from("<III", data, 0)
    if magic != 0x46546C67:
        fail(f"{path} is not a GLB")
    chunk_len, chunk_type = struct.unpack_from("<II", data, 12)
    if chunk_type != 0x4E4F534A:
        fail(f"{path}: first chunk is not JSON")
    doc = json.loads(data[20 : 20 + chunk_len])
    lo, hi = [math.inf] * 3, [-math.inf] * 3
    for mesh in doc["meshes"]:
        for prim in mesh["primitives"]:
            acc = doc["accessors"][prim["attributes"]["POSITION"]]
            lo = [min(a, b) for a, b in zip(lo, acc["min"])]
            hi = [max(a, b) for a, b in zip(hi, acc["max"])]
    return lo, hi


def main():
    rec, csv_path, assets, fps = sys.argv[1], sys.argv[2], Path(sys.argv[3]), int(sys.argv[4])
    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], [[float(v) for v in r] for r in rows[1:]]
    col = {name: i for i, name in enumerate(header)}

    messages = {"/signals": [], "/tf": [], "/scene": []}
    with open(rec, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        schemas = {s.id: s for s in summary.schemas.values()}
        channels = {c.id: c for c in summary.channels.values()}
        validators = {}
        for c in channels.values():
            s = schemas[c.schema_id]
            if s.encoding != "jsonschema" or c.message_encoding != "json":
                fail(f"{c.topic}: schema encoding {s.encoding}, message encoding {c.message_encoding}")
            doc = json.loads(s.data)
            jsonschema.Draft202012Validator.check_schema(doc)
            validators[c.topic] = (s.name, jsonschema.Draft202012Validator(doc))
        want = {"/signals": "cranetwin.Signals"}
        # a crane scene's recording has its scene; a hydraulics bench's its signals only
        if "boom_angle_deg" in col:
            want.update({"/tf": "foxglove.FrameTransforms", "/scene": "foxglove.SceneUpdate"})
        if set(validators) != set(want):
            fail(f"topics {sorted(validators)}, expected {sorted(want)}")
        for topic, name in want.items():
            if validators.get(topic, (None,))[0] != name:
                fail(f"topic {topic}: schema {validators.get(topic, (None,))[0]}, expected {name}")
        f.seek(0)
        for _schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            doc = json.loads(message.data)
            errors = list(validators[channel.topic][1].iter_errors(doc))
            if errors:
                fail(f"{channel.topic} at {message.log_time} ns does not match its schema: {errors[0].message}")
            messages[channel.topic].append((message.log_time, doc))

    # the signals: one message per row, the CSV's values
    signals = messages["/signals"]
    if len(signals) != len(rows):
        fail(f"{len(signals)} signal messages for {len(rows)} CSV rows")
    worst = 0.0
    for (log_time, doc), row in zip(signals, rows):
        if list(doc) != header:
            fail(f"signal message keys {list(doc)[:5]}… are not the CSV's columns {header[:5]}…")
        if log_time != round(row[0] * 1e9):
            fail(f"signal message at {log_time} ns for the row at t = {row[0]} s")
        for name, v in zip(header, row):
            got = doc[name]
            err = abs(got - v) / max(abs(v), 1e-300)
            if abs(got - v) > 1e-13 * max(abs(v), 1e-12):
                fail(f"{name} at t = {row[0]}: recording {got!r}, CSV {v!r}")
            worst = max(worst, err if v != 0 else abs(got))

    if "/tf" not in want:
        print(f"mcap ok: {len(signals)} signal messages = CSV rows (worst relative difference {worst:.1e}), no scene (a bench)")
        return
    # the poses: one message per frame, unit quaternions, the hook where the CSV has it
    tf = messages["/tf"]
    duration = rows[-1][0]
    frames = math.floor(duration * fps + 1e-9) + 1
    if not (frames - 1 <= len(tf) <= frames):
        fail(f"{len(tf)} transform messages for {duration} s at {fps} frames/s ({frames} expected)")
    by_time = {round(r[0] * 1e9): r for r in rows}
    hook_checked, hook_worst = 0, 0.0
    slew_checked, slew_worst, slew_max = 0, 0.0, 0.0
    first_pose = {}
    for log_time, doc in tf:
        frame = {t["child_frame_id"]: t for t in doc["transforms"]}
        row = by_time.get(log_time)
        if row is not None and "slew_angle_deg" in col and {"vessel", "king"} <= set(frame):
            # the king is the vessel's base turned about the vessel's z by the slew angle:
            # q_vessel⁻¹ q_king is that turn
            a, b = frame["vessel"]["rotation"], frame["king"]["rotation"]
            w = a["w"] * b["w"] + a["x"] * b["x"] + a["y"] * b["y"] + a["z"] * b["z"]
            x = a["w"] * b["x"] - a["x"] * b["w"] - a["y"] * b["z"] + a["z"] * b["y"]
            y = a["w"] * b["y"] + a["x"] * b["z"] - a["y"] * b["w"] - a["z"] * b["x"]
            z = a["w"] * b["z"] - a["x"] * b["y"] + a["y"] * b["x"] - a["z"] * b["w"]
            if max(abs(x), abs(y)) > 1e-5:
                fail(f"at {log_time} ns the king is tilted against the vessel (q = {w}, {x}, {y}, {z})")
            turn = math.degrees(2.0 * math.atan2(z, w))
            slew_worst = max(slew_worst, abs((turn - row[col["slew_angle_deg"]] + 180.0) % 360.0 - 180.0))
            slew_checked += 1
            slew_max = max(slew_max, abs(row[col["slew_angle_deg"]]))
        for t in doc["transforms"]:
            if t["parent_frame_id"] != "world":
                fail(f"frame {t['child_frame_id']} has parent {t['parent_frame_id']}")
            q = t["rotation"]
            n = math.sqrt(q["x"] ** 2 + q["y"] ** 2 + q["z"] ** 2 + q["w"] ** 2)
            if abs(n - 1.0) > 1e-5:
                fail(f"frame {t['child_frame_id']} at {log_time} ns: |q| = {n}")
            first_pose.setdefault(t["child_frame_id"], log_time)
            row = by_time.get(log_time)
            if t["child_frame_id"] == "hook" and row is not None and "hook_x_m" in col:
                p = t["translation"]
                d = max(abs(p[a] - row[col[f"hook_{a}_m"]]) for a in "xyz")
                hook_worst = max(hook_worst, d)
                hook_checked += 1
    if "slew_angle_deg" in col and (slew_checked < 3 or slew_worst > 1e-3):
        fail(f"the king's turn against the vessel differs from the CSV's slew angle by {slew_worst} deg ({slew_checked} frames)")
    if "hook_x_m" in col:
        if hook_checked < 3:
            fail(f"only {hook_checked} frames fall on signal rows")
        # f32 poses (as drawn): 1e-4 m is ~20 ulp at 100 m
        if hook_worst > 1e-4:
            fail(f"the hook's frame lies {hook_worst} m from the CSV's hook position")

    # the scene: each frame's entity before its first pose; triangles span the GLB's bounds
    shown, first_entity, bounds_checked = {}, {}, 0
    for log_time, doc in messages["/scene"]:
        for d in doc["deletions"]:
            shown.pop(d["id"], None)
        for e in doc["entities"]:
            shown[e["id"]] = e
            first_entity.setdefault(e["frame_id"], log_time)
            if e["triangles"]:
                mesh = e["id"].rsplit("_", 1)[0] if e["id"][-1].isdigit() else e["id"]
                lo, hi = glb_bounds(assets / f"{mesh}.glb")
                pts = [p for tri in e["triangles"] for p in tri["points"]]
                if any(len(tri["points"]) % 3 for tri in e["triangles"]):
                    fail(f"entity {e['id']}: a triangle list whose points are not whole triangles")
                got_lo = [min(p[a] for p in pts) for a in "xyz"]
                got_hi = [max(p[a] for p in pts) for a in "xyz"]
                # a part drawn at its asset's scale spans the asset's bounds; a scaled one
                # (payload, supply vessel) spans them scaled: the ratios agree per axis
                for a in range(3):
                    span, got = hi[a] - lo[a], got_hi[a] - got_lo[a]
                    if span > 1e-6:
                        k = got / span
                        if abs(got_lo[a] - k * lo[a]) > 1e-3 * max(1.0, abs(k * lo[a])):
                            fail(f"entity {e['id']}: axis {a} spans {got_lo[a]}..{got_hi[a]}, the asset {lo[a]}..{hi[a]}")
                        if mesh not in ("container", "supply_vessel") and abs(k - 1.0) > 1e-5:
                            fail(f"entity {e['id']} is scaled {k} on axis {a}")
                bounds_checked += 1
    for frame, t in first_pose.items():
        if frame not in first_entity or first_entity[frame] > t:
            fail(f"frame {frame} has a pose at {t} ns before its entity")
    # ropes: a line list whose segments include one ending at the hook (the hoist rope)
    if "hook_x_m" in col:
        last_time, last = messages["/scene"][-1]
        lines = [e for e in last["entities"] if e["id"] == "lines"]
        if not lines or not lines[0]["lines"]:
            fail("the last scene update has no rope lines")
        hook = next(t["translation"] for t in tf[-1][1]["transforms"] if t["child_frame_id"] == "hook")
        ends = [p for line in lines[0]["lines"] for p in line["points"][1::2]]
        if min(max(abs(p[a] - hook[a]) for a in "xyz") for p in ends) > 1e-3:
            fail("no rope segment ends at the hook")

    print(
        f"mcap ok: {len(signals)} signal messages = CSV rows (worst relative difference {worst:.1e}), "
        f"{len(tf)} transform messages, {len(messages['/scene'])} scene updates, "
        f"{bounds_checked} part meshes within their assets' bounds, hook frame within {hook_worst:.1e} m "
        f"of the CSV ({hook_checked} frames), king's turn within {slew_worst:.1e} deg of the slew angle ({slew_checked} frames, slew up to {slew_max:.1f} deg)"
    )


if __name__ == "__main__":
    main()
