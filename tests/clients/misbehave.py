#!/usr/bin/env python3
"""Test client for tests/external.rs: a localizer that misbehaves on purpose at frame
`at` (parameter, default 5) in the way `mode` says: `crash` (a traceback on stderr, exit
status 3), `hang` (stops answering), `garbage` (a line that is not JSON), `wrong-frame`
(answers for another frame), `nan` (a non-finite pose), `error` (an `error` reply),
`refuse` (answers hello with an error), `old` (speaks protocol version 0).
Before that it answers with the announced start pose."""
import json
import sys
import time

hello = json.loads(sys.stdin.readline())
mode = hello["params"].get("mode", "crash")
at = hello["params"].get("at", 5)
print("misbehave.py: mode", mode, "at frame", at, file=sys.stderr, flush=True)
if mode == "refuse":
    print(json.dumps({"type": "error", "message": "no thanks"}), flush=True)
    sys.exit(0)
print(json.dumps({"type": "ready", "protocol": 0 if mode == "old" else 1}), flush=True)
pose = hello["start"] or {"x": 0.0, "y": 0.0, "theta": 0.0}
for line in sys.stdin:
    msg = json.loads(line)
    if msg["type"] == "end":
        break
    f = msg["frame"]
    reply = {"type": "estimate", "frame": f, "pose": pose}
    if f == at:
        print("misbehave.py: about to", mode, file=sys.stderr, flush=True)
        if mode == "crash":
            raise RuntimeError("deliberate crash at frame %d" % f)
        if mode == "hang":
            time.sleep(3600)
        if mode == "garbage":
            print("this is not json {", flush=True)
            continue
        if mode == "wrong-frame":
            reply["frame"] = f + 1
        if mode == "nan":
            reply["pose"] = {"x": float("nan"), "y": 0.0, "theta": 0.0}
        if mode == "error":
            reply = {"type": "error", "message": "lost track of the world"}
    print(json.dumps(reply, allow_nan=True), flush=True)
