"""Reads an lfd recording (rosbag2 directory with MCAP storage) with the independent PyPI
package `rosbags`: prints {"topics": {topic: [type, count]}, "first_joint_state": [...],
"first_rope_cloud_points": n} as JSON."""
import json
import sys
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

bag = Path(sys.argv[1])
out = {"topics": {}, "first_joint_state": None, "first_rope_cloud_points": None, "events": []}
with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
    for c in reader.connections:
        out["topics"][c.topic] = [c.msgtype, c.msgcount]
    for conn, _t, raw in reader.messages():
        msg = reader.deserialize(raw, conn.msgtype)
        if conn.topic == "/joint_states" and out["first_joint_state"] is None:
            out["first_joint_state"] = {"name": list(msg.name), "position": [float(v) for v in msg.position]}
        if conn.topic == "/lfd/look/rope_cloud" and out["first_rope_cloud_points"] is None:
            out["first_rope_cloud_points"] = int(msg.width) * int(msg.height)
        if conn.topic == "/lfd/events":
            out["events"].append(msg.data)
print(json.dumps(out))
