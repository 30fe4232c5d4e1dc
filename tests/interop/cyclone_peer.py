#!/usr/bin/env python3
"""An independent ROS 2 peer built on Eclipse Cyclone DDS (PyPI `cyclonedds`), no ROS needed.

It speaks the ROS 2 wire conventions by hand (topic prefixes rt/ rq/ rr/, type names
pkg::msg::dds_::Name_, CDR) to check that lfd's Rust nodes interoperate with a different DDS
implementation.

  cyclone_peer.py cloud TOPIC COUNT_EXPECTED            receive one PointCloud2, print JSON
  cyclone_peer.py cloud-out TOPIC IN.cdr SECONDS        publish a PointCloud2 (CDR file) at 10 Hz
  cyclone_peer.py register SERVICE MAPPING REQ.json     call RegisterClouds, print the response JSON
  cyclone_peer.py get-demo SERVICE MAPPING DEMO SEGMENT call GetDemo, print a JSON summary
  cyclone_peer.py clients SERVICE N ROUNDS REQ.json [SECONDS]
                                                        N clients (a participant each, cyclone
                                                        mapping) call RegisterClouds at once,
                                                        ROUNDS times; print replies per round.
                                                        With SECONDS: then one client at a time,
                                                        in turn, for at least SECONDS

MAPPING is "enhanced" (rmw_fastrtps style: plain request/response payloads) or "cyclone"
(rmw_cyclonedds style: a 16-byte request header before the payload). REQ.json holds
{"source": [[x,y,z],...], "target": [...], "setting": "transfer", "frame_id": "base_footprint"}.
All traffic stays on 127.0.0.1 (CYCLONEDDS_URI is set below unless already given).
"""
import json
import os
import struct
import sys
import time
from dataclasses import dataclass, field

os.environ.setdefault(
    "CYCLONEDDS_URI",
    "<CycloneDDS><Domain id='any'><General><Interfaces>"
    "<NetworkInterface address='127.0.0.1' multicast='true'/></Interfaces></General>"
    "<Discovery><Peers><Peer address='127.0.0.1'/></Peers>"
    "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>"
    "</Discovery></Domain></CycloneDDS>",
)

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import array, float64, int32, sequence, uint8, uint32  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class PointField(IdlStruct, typename="sensor_msgs::msg::dds_::PointField_"):
    name: str = ""
    offset: uint32 = 0
    datatype: uint8 = 0
    count: uint32 = 0


@dataclass
class PointCloud2(IdlStruct, typename="sensor_msgs::msg::dds_::PointCloud2_"):
    header: Header = field(default_factory=Header)
    height: uint32 = 0
    width: uint32 = 0
    fields: sequence[PointField] = field(default_factory=list)
    is_bigendian: bool = False
    point_step: uint32 = 0
    row_step: uint32 = 0
    data: sequence[uint8] = field(default_factory=list)
    is_dense: bool = False


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class RegistrationParams(IdlStruct, typename="lfd_msgs::msg::dds_::RegistrationParams_"):
    n_iter: uint32 = 0
    reg_init: float64 = 0.0
    reg_final: float64 = 0.0
    rad_init: float64 = 0.0
    rad_final: float64 = 0.0
    rot_reg: array[float64, 3] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    outlier_prior: float64 = 0.0
    outlier_frac: float64 = 0.0
    sinkhorn_iters: uint32 = 0
    scaling: str = ""
    kernel: str = ""
    exact_final_fit: bool = False
    voxel: float64 = 0.0
    setting: str = ""


@dataclass
class TpsTransform(IdlStruct, typename="lfd_msgs::msg::dds_::TpsTransform_"):
    centres: sequence[Point] = field(default_factory=list)
    weights: sequence[Vector3] = field(default_factory=list)
    linear: array[float64, 9] = field(default_factory=lambda: [0.0] * 9)
    translation: Vector3 = field(default_factory=Vector3)
    input_offset: Vector3 = field(default_factory=Vector3)
    input_scale: float64 = 0.0
    output_offset: Vector3 = field(default_factory=Vector3)
    output_scale: float64 = 0.0
    frame_id: str = ""


@dataclass
class RegistrationCost(IdlStruct, typename="lfd_msgs::msg::dds_::RegistrationCost_"):
    total: float64 = 0.0
    forward_residual: float64 = 0.0
    inverse_residual: float64 = 0.0
    forward_bending: float64 = 0.0
    inverse_bending: float64 = 0.0
    source_unmatched: float64 = 0.0
    target_unmatched: float64 = 0.0


REQ = "lfd_msgs::srv::dds_::RegisterClouds_Request_"
RESP = "lfd_msgs::srv::dds_::RegisterClouds_Response_"


@dataclass
class RegisterRequest(IdlStruct, typename=REQ):
    source: PointCloud2 = field(default_factory=PointCloud2)
    target: PointCloud2 = field(default_factory=PointCloud2)
    params: RegistrationParams = field(default_factory=RegistrationParams)


@dataclass
class RegisterResponse(IdlStruct, typename=RESP):
    success: bool = False
    message: str = ""
    forward: TpsTransform = field(default_factory=TpsTransform)
    inverse: TpsTransform = field(default_factory=TpsTransform)
    cost: RegistrationCost = field(default_factory=RegistrationCost)
    elapsed_ms: float64 = 0.0


# rmw_cyclonedds: every request and response starts with this header (client GUID's second
# half, sequence number), then the payload in the same CDR stream.
@dataclass
class CycloneRegisterRequest(IdlStruct, typename=REQ):
    guid: array[uint8, 8] = field(default_factory=lambda: [0] * 8)
    seq_high: int32 = 0
    seq_low: uint32 = 0
    source: PointCloud2 = field(default_factory=PointCloud2)
    target: PointCloud2 = field(default_factory=PointCloud2)
    params: RegistrationParams = field(default_factory=RegistrationParams)


@dataclass
class CycloneRegisterResponse(IdlStruct, typename=RESP):
    guid: array[uint8, 8] = field(default_factory=lambda: [0] * 8)
    seq_high: int32 = 0
    seq_low: uint32 = 0
    success: bool = False
    message: str = ""
    forward: TpsTransform = field(default_factory=TpsTransform)
    inverse: TpsTransform = field(default_factory=TpsTransform)
    cost: RegistrationCost = field(default_factory=RegistrationCost)
    elapsed_ms: float64 = 0.0


def cloud_of(points, frame_id):
    data = bytearray()
    for p in points:
        data += struct.pack("<fff", *p) + b"\0" * 4
    n = len(points)
    return PointCloud2(
        header=Header(frame_id=frame_id),
        height=1,
        width=n,
        fields=[PointField(name=c, offset=4 * i, datatype=7, count=1) for i, c in enumerate("xyz")],
        is_bigendian=False,
        point_step=16,
        row_step=16 * n,
        data=list(data),
        is_dense=True,
    )


def decode_cloud(msg):
    off = {f.name: f.offset for f in msg.fields}
    raw = bytes(msg.data)
    pts = []
    for i in range(msg.width * msg.height):
        base = i * msg.point_step
        pts.append([struct.unpack_from("<f", raw, base + off[c])[0] for c in "xyz"])
    return pts


def transform_json(t):
    return {
        "centres": [{"x": p.x, "y": p.y, "z": p.z} for p in t.centres],
        "weights": [{"x": v.x, "y": v.y, "z": v.z} for v in t.weights],
        "linear": list(t.linear),
        "translation": {"x": t.translation.x, "y": t.translation.y, "z": t.translation.z},
        "input_offset": {"x": t.input_offset.x, "y": t.input_offset.y, "z": t.input_offset.z},
        "input_scale": t.input_scale,
        "output_offset": {"x": t.output_offset.x, "y": t.output_offset.y, "z": t.output_offset.z},
        "output_scale": t.output_scale,
        "frame_id": t.frame_id,
    }


@dataclass
class Duration(IdlStruct, typename="builtin_interfaces::msg::dds_::Duration_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseArray(IdlStruct, typename="geometry_msgs::msg::dds_::PoseArray_"):
    header: Header = field(default_factory=Header)
    poses: sequence[Pose] = field(default_factory=list)


@dataclass
class JointTrajectoryPoint(IdlStruct, typename="trajectory_msgs::msg::dds_::JointTrajectoryPoint_"):
    positions: sequence[float64] = field(default_factory=list)
    velocities: sequence[float64] = field(default_factory=list)
    accelerations: sequence[float64] = field(default_factory=list)
    effort: sequence[float64] = field(default_factory=list)
    time_from_start: Duration = field(default_factory=Duration)


@dataclass
class JointTrajectory(IdlStruct, typename="trajectory_msgs::msg::dds_::JointTrajectory_"):
    header: Header = field(default_factory=Header)
    joint_names: sequence[str] = field(default_factory=list)
    points: sequence[JointTrajectoryPoint] = field(default_factory=list)


@dataclass
class DemoSegment(IdlStruct, typename="lfd_msgs::msg::dds_::DemoSegment_"):
    id: str = ""
    task: str = ""
    segment_index: uint32 = 0
    arms_used: sequence[str] = field(default_factory=list)
    is_done: bool = False
    is_recovery: bool = False
    created: Time = field(default_factory=Time)
    num_points: uint32 = 0
    duration: float64 = 0.0


GET_REQ = "lfd_msgs::srv::dds_::GetDemo_Request_"
GET_RESP = "lfd_msgs::srv::dds_::GetDemo_Response_"


@dataclass
class GetDemoRequest(IdlStruct, typename=GET_REQ):
    demo_id: str = ""
    segment_index: uint32 = 0


@dataclass
class GetDemoResponse(IdlStruct, typename=GET_RESP):
    success: bool = False
    message: str = ""
    segment: DemoSegment = field(default_factory=DemoSegment)
    look_cloud: PointCloud2 = field(default_factory=PointCloud2)
    joint_trajectory: JointTrajectory = field(default_factory=JointTrajectory)
    tool_poses: sequence[PoseArray] = field(default_factory=list)
    tool_frames: sequence[str] = field(default_factory=list)
    gripper_values: sequence[float64] = field(default_factory=list)
    stamps: sequence[Time] = field(default_factory=list)


@dataclass
class CycloneGetDemoRequest(IdlStruct, typename=GET_REQ):
    guid: array[uint8, 8] = field(default_factory=lambda: [0] * 8)
    seq_high: int32 = 0
    seq_low: uint32 = 0
    demo_id: str = ""
    segment_index: uint32 = 0


@dataclass
class CycloneGetDemoResponse(IdlStruct, typename=GET_RESP):
    guid: array[uint8, 8] = field(default_factory=lambda: [0] * 8)
    seq_high: int32 = 0
    seq_low: uint32 = 0
    success: bool = False
    message: str = ""
    segment: DemoSegment = field(default_factory=DemoSegment)
    look_cloud: PointCloud2 = field(default_factory=PointCloud2)
    joint_trajectory: JointTrajectory = field(default_factory=JointTrajectory)
    tool_poses: sequence[PoseArray] = field(default_factory=list)
    tool_frames: sequence[str] = field(default_factory=list)
    gripper_values: sequence[float64] = field(default_factory=list)
    stamps: sequence[Time] = field(default_factory=list)


def call_resending(writer, reader, req, attempts=12, every=5.0):
    """Sends `req` until a reply comes (see the note in "register"); returns the reply."""
    got = []
    for _ in range(attempts):
        writer.write(req)
        end = time.monotonic() + every
        while time.monotonic() < end and not got:
            got.extend(reader.take(1))
            time.sleep(0.02)
        if got:
            return got[0]
    raise SystemExit(f"no response after {attempts} attempts")


def wait(cond, timeout, what):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.02)
    raise SystemExit(f"timed out after {timeout} s waiting for {what}")


def reliable():
    return Qos(
        Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1)),
        Policy.Durability.Volatile,
        Policy.History.KeepLast(10),
    )


def many_clients(domain, service, n, rounds, spec, in_turn_for=None):
    """N clients, each a participant of its own with the cyclone mapping; a reply is matched to
    its request by the request header (guid, sequence number), as rmw_cyclonedds does."""
    parts = [DomainParticipant(domain) for _ in range(n)]
    ends = []
    for k, dp in enumerate(parts):
        rq = Topic(dp, "rq" + service + "Request", CycloneRegisterRequest)
        rr = Topic(dp, "rr" + service + "Reply", CycloneRegisterResponse)
        ends.append((DataWriter(dp, rq, qos=reliable()), DataReader(dp, rr, qos=reliable())))
    fields = dict(
        source=cloud_of(spec["source"], spec.get("frame_id", "")),
        target=cloud_of(spec["target"], spec.get("frame_id", "")),
        params=RegistrationParams(setting=spec.get("setting", "cost")),
    )
    guid = lambda k: list(struct.pack(">Q", 0x1000 + k))

    def mine(reader, k, seq):
        return any(list(r.guid) == guid(k) and r.seq_low == seq for r in reader.take(1000))

    for w, r in ends:
        wait(lambda: w.get_matched_subscriptions() and r.get_matched_publications(), 60,
             "the service " + service)
    # Warm-up: each client resends until it is answered (discovery is asymmetric).
    for k, (w, r) in enumerate(ends):
        got = False
        for attempt in range(30):
            w.write(CycloneRegisterRequest(guid=guid(k), seq_high=0, seq_low=1, **fields))
            end = time.monotonic() + 2
            while time.monotonic() < end and not got:
                got = mine(r, k, 1)
                time.sleep(0.01)
            if got:
                break
        if not got:
            raise SystemExit(f"client {k} never answered")
    out = []
    for rnd in range(rounds):
        seq = rnd + 2
        t0 = time.monotonic()
        for k, (w, _) in enumerate(ends):
            w.write(CycloneRegisterRequest(guid=guid(k), seq_high=0, seq_low=seq, **fields))
        latency = [None] * n
        while time.monotonic() < t0 + 20 and None in latency:
            for k, (_, r) in enumerate(ends):
                if latency[k] is None and mine(r, k, seq):
                    latency[k] = time.monotonic() - t0
            time.sleep(0.005)
        done = sorted(x for x in latency if x is not None)
        out.append({"answered": len(done), "of": n,
                    "latency_s": [round(done[0], 3), round(done[len(done) // 2], 3), round(done[-1], 3)] if done else []})
    turns = []
    if in_turn_for is not None:
        # One call at a time, so that no reply waits behind another, for at least
        # `in_turn_for` seconds: longer than a participant's lease (Cyclone: 10 s).
        t_start, seq = time.monotonic(), rounds + 1
        while time.monotonic() < t_start + in_turn_for:
            seq += 1
            answered, latency = 0, []
            for k, (w, r) in enumerate(ends):
                t0 = time.monotonic()
                w.write(CycloneRegisterRequest(guid=guid(k), seq_high=0, seq_low=seq, **fields))
                got = False
                while time.monotonic() < t0 + 10 and not got:
                    got = mine(r, k, seq)
                    time.sleep(0.002)
                if got:
                    answered += 1
                    latency.append(time.monotonic() - t0)
            latency.sort()
            turns.append({"answered": answered, "of": n, "at_s": round(time.monotonic() - t_start, 1),
                        "latency_s": [round(latency[0], 3), round(latency[len(latency) // 2], 3), round(latency[-1], 3)] if latency else []})
    print(json.dumps({"rounds": out, "in_turn": turns}))


def main():
    domain = int(os.environ.get("ROS_DOMAIN_ID", "0"))
    mode = sys.argv[1]
    if mode == "clients":
        with open(sys.argv[5]) as fh:
            spec = json.load(fh)
        in_turn = float(sys.argv[6]) if len(sys.argv) > 6 else None
        many_clients(domain, sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), spec, in_turn)
        return
    dp = DomainParticipant(domain)
    if mode == "cloud":
        topic = Topic(dp, "rt" + sys.argv[2], PointCloud2)
        qos = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1)),
                  Policy.Durability.TransientLocal, Policy.History.KeepLast(1))
        reader = DataReader(dp, topic, qos=qos)
        got = []
        wait(lambda: got.extend(reader.take(1)) or got, 30, "a PointCloud2 on " + sys.argv[2])
        m = got[0]
        print(json.dumps({
            "frame_id": m.header.frame_id, "width": m.width, "height": m.height,
            "point_step": m.point_step, "fields": [[f.name, f.offset, f.datatype, f.count] for f in m.fields],
            "points": decode_cloud(m),
        }))
        return
    if mode == "register":
        service, mapping, req_path = sys.argv[2], sys.argv[3], sys.argv[4]
        with open(req_path) as fh:
            spec = json.load(fh)
        cyclone = mapping == "cyclone"
        req_t = CycloneRegisterRequest if cyclone else RegisterRequest
        resp_t = CycloneRegisterResponse if cyclone else RegisterResponse
        rq = Topic(dp, "rq" + service + "Request", req_t)
        rr = Topic(dp, "rr" + service + "Reply", resp_t)
        writer = DataWriter(dp, rq, qos=reliable())
        reader = DataReader(dp, rr, qos=reliable())
        wait(lambda: writer.get_matched_subscriptions() and reader.get_matched_publications(), 30,
             "the service " + service)
        fields = dict(
            source=cloud_of(spec["source"], spec.get("frame_id", "")),
            target=cloud_of(spec["target"], spec.get("frame_id", "")),
            params=RegistrationParams(setting=spec.get("setting", "transfer")),
        )
        if cyclone:
            req = req_t(guid=list(range(1, 9)), seq_high=0, seq_low=7, **fields)
        else:
            req = req_t(**fields)
        # Discovery is asymmetric: we may see the server's endpoints before it has matched our
        # reply reader, and a reply sent before that match is lost (volatile durability). So a
        # request without an answer is sent again, as rclpy/rclcpp clients do on timeout.
        got = []
        for attempt in range(12):
            writer.write(req)
            end = time.monotonic() + 5
            while time.monotonic() < end and not got:
                got.extend(reader.take(1))
                time.sleep(0.02)
            if got:
                break
        if not got:
            raise SystemExit("no response after 12 attempts")
        r = got[0]
        out = {
            "success": r.success, "message": r.message, "elapsed_ms": r.elapsed_ms,
            "cost": {k: getattr(r.cost, k) for k in ("total", "forward_residual", "inverse_residual",
                                                      "forward_bending", "inverse_bending",
                                                      "source_unmatched", "target_unmatched")},
            "forward": transform_json(r.forward),
        }
        if cyclone:
            out["header"] = {"guid": list(r.guid), "seq_high": r.seq_high, "seq_low": r.seq_low}
        print(json.dumps(out))
        return
    if mode == "cloud-out":
        topic_name, in_path, seconds = sys.argv[2], sys.argv[3], float(sys.argv[4])
        with open(in_path, "rb") as fh:
            m = PointCloud2.deserialize(fh.read())
        writer = DataWriter(dp, Topic(dp, "rt" + topic_name, PointCloud2), qos=reliable())
        wait(lambda: writer.get_matched_subscriptions(), 30, "a subscriber on " + topic_name)
        end = time.monotonic() + seconds
        sent = 0
        while time.monotonic() < end:
            writer.write(m)
            sent += 1
            time.sleep(0.1)
        print(json.dumps({"sent": sent, "bytes": len(m.data)}))
        return
    if mode == "get-demo":
        service, mapping, demo_id, index = sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5])
        cyclone = mapping == "cyclone"
        req_t = CycloneGetDemoRequest if cyclone else GetDemoRequest
        resp_t = CycloneGetDemoResponse if cyclone else GetDemoResponse
        writer = DataWriter(dp, Topic(dp, "rq" + service + "Request", req_t), qos=reliable())
        reader = DataReader(dp, Topic(dp, "rr" + service + "Reply", resp_t), qos=reliable())
        wait(lambda: writer.get_matched_subscriptions() and reader.get_matched_publications(), 30,
             "the service " + service)
        if cyclone:
            req = req_t(guid=list(range(1, 9)), seq_high=0, seq_low=9, demo_id=demo_id,
                        segment_index=index)
        else:
            req = req_t(demo_id=demo_id, segment_index=index)
        r = call_resending(writer, reader, req)
        print(json.dumps({
            "success": r.success, "message": r.message, "bytes": len(r.serialize()),
            "points": len(r.joint_trajectory.points), "stamps": len(r.stamps),
            "last_stamp": [r.stamps[-1].sec, r.stamps[-1].nanosec] if r.stamps else None,
            "first_positions": list(r.joint_trajectory.points[0].positions) if r.joint_trajectory.points else None,
        }))
        return
    raise SystemExit("unknown mode " + mode)


if __name__ == "__main__":
    main()
