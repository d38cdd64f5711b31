"""Reads a rosbag2 MCAP recording with PyPI rosbags, every topic and every
message, decoding each with the definitions stored in the bag itself, and
prints what it found as one JSON object.

usage: bag_check.py BAG_DIR
"""
import json
import sys
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore


def markers_row(msg):
    """One MarkerArray: its namespaces, and the users marker's points and
    how many of them a UAV's colour marks as served (grey is unserved)."""
    users = [m for m in msg.markers if m.ns == "users"][0]
    grey = lambda c: all(abs(v - 0.6) < 1e-6 for v in (c.r, c.g, c.b))
    return {"count": len(msg.markers),
            "ns": sorted({m.ns for m in msg.markers}),
            "users": len(users.points),
            "served": sum(1 for c in users.colors if not grey(c)),
            "frame": users.header.frame_id}


def main():
    bag = Path(sys.argv[1])
    out = {"topics": {}, "status": [], "cmds": {}, "poses": {}, "markers": [], "decoded": 0}
    ts = get_typestore(Stores.EMPTY)
    with AnyReader([bag], default_typestore=ts) as reader:
        out["message_count"] = reader.message_count
        out["storage"] = type(reader.readers[0].storage).__module__
        for c in reader.connections:
            out["topics"][c.topic] = {"type": c.msgtype, "count": c.msgcount}
        for conn, stamp, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            out["decoded"] += 1
            if conn.topic.endswith("/fleet/status"):
                out["status"].append(
                    {
                        "epoch": int(msg.epoch),
                        "served": int(msg.served_users),
                        "total": int(msg.total_users),
                        "score": float(msg.score),
                        "names": list(msg.uav_names),
                        "uav_status": [int(s) for s in msg.uav_status],
                        "stamp_ns": stamp,
                    }
                )
            elif conn.topic.endswith("/fleet/markers"):
                out["markers"].append(markers_row(msg))
            elif conn.topic.endswith("/cmd"):
                uav = conn.topic.split("/")[-2]
                out["cmds"].setdefault(uav, []).append(
                    [int(msg.epoch), float(msg.direction), float(msg.distance)]
                )
            elif conn.topic.endswith("/pose"):
                uav = conn.topic.split("/")[-2]
                p = msg.pose.position
                out["poses"].setdefault(uav, []).append(
                    [msg.header.stamp.sec, float(p.x), float(p.y), float(p.z)]
                )
    print(json.dumps(out))


if __name__ == "__main__":
    main()
