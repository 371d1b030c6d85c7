#!/usr/bin/env python3
"""Test client for tests/external.rs: a detector that reads each frame's header and its
raw image bytes, reports no percepts, and writes one line per frame to the file named by
the parameter `log`: frame index, width, height, colour space, byte count and the SHA-256
of the bytes (so the test can compare them with the frame the world rendered)."""
import hashlib
import json
import sys

stdin = sys.stdin.buffer
hello = json.loads(stdin.readline())
assert hello["role"] == "detector", hello["role"]
log = open(hello["params"]["log"], "w")
sys.stdout.write(json.dumps({"type": "ready", "protocol": 1}) + "\n")
sys.stdout.flush()
while True:
    line = stdin.readline()
    if not line:
        break
    msg = json.loads(line)
    if msg["type"] == "end":
        break
    img = msg["image"]
    data = stdin.read(img["bytes"])
    assert len(data) == img["bytes"] == img["width"] * img["height"] * 3
    log.write("%d %d %d %s %d %s\n" % (msg["frame"], img["width"], img["height"],
                                       img["colour_space"], len(data),
                                       hashlib.sha256(data).hexdigest()))
    log.flush()
    sys.stdout.write(json.dumps({"type": "percepts", "frame": msg["frame"], "percepts": []}) + "\n")
    sys.stdout.flush()
