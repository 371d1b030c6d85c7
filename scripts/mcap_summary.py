#!/usr/bin/env python3
"""What a fieldsim recording (`fieldsim run ... --record FILE.mcap`) holds, read with the
`mcap` Python package (`python3 -m pip install mcap`): per topic its schema, message count
and bytes of message data, the run's metadata, and a check that every message decodes as
JSON (and the first camera image to width x height x 3 bytes).

    python3 scripts/mcap_summary.py FILE.mcap          # a table
    python3 scripts/mcap_summary.py --json FILE.mcap   # the same as JSON (tests/record.rs)

Exit 1 when a message does not decode.
"""

import argparse
import base64
import json
import sys

from mcap.reader import make_reader


def summarize(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is None:
            raise SystemExit(f"{path}: no summary section (an unfinished recording?)")
        channels = {}
        for ch in summary.channels.values():
            schema = summary.schemas.get(ch.schema_id)
            channels[ch.topic] = {
                "schema": schema.name if schema else "",
                "schema_encoding": schema.encoding if schema else "",
                "message_encoding": ch.message_encoding,
                "messages": summary.statistics.channel_message_counts.get(ch.id, 0),
                "bytes": 0,
            }
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        decoded = 0
        total = 0
        image = None
        for _schema, channel, message in reader.iter_messages():
            total += 1
            entry = channels[channel.topic]
            entry["bytes"] += len(message.data)
            try:
                msg = json.loads(message.data)
            except ValueError as e:
                print(f"{channel.topic} at {message.log_time} ns: not JSON: {e}", file=sys.stderr)
                continue
            decoded += 1
            if image is None and entry["schema"] == "foxglove.RawImage":
                data = base64.b64decode(msg["data"])
                image = {
                    "topic": channel.topic,
                    "width": msg["width"],
                    "height": msg["height"],
                    "encoding": msg["encoding"],
                    "bytes": len(data),
                }
    return {
        "file": path,
        "messages": total,
        "decoded": decoded,
        "channels": channels,
        "metadata": metadata,
        "image": image,
        "start_ns": summary.statistics.message_start_time,
        "end_ns": summary.statistics.message_end_time,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    a = ap.parse_args()
    s = summarize(a.file)
    if a.json:
        json.dump(s, sys.stdout, indent=1, sort_keys=True)
        print()
    else:
        run = s["metadata"].get("fieldsim", {})
        print(
            f"{s['file']}: {run.get('scenario', '?')}, detector {run.get('detector', '?')}, "
            f"seed {run.get('seed', '?')}, localizers {run.get('localizers', '?')}"
        )
        span = (s["end_ns"] - s["start_ns"]) / 1e9
        print(f"{s['messages']} messages over {span:.3f} s of simulated time")
        width = max(len(t) for t in s["channels"])
        for topic, c in sorted(s["channels"].items()):
            print(
                f"  {topic:<{width}}  {c['schema']:<28} {c['messages']:>7} messages "
                f"{c['bytes'] / 1e6:>9.2f} MB"
            )
    if s["decoded"] != s["messages"]:
        sys.exit(1)


if __name__ == "__main__":
    main()
