"""A ROS 2 peer on an independent DDS implementation (PyPI cyclonedds, the
DDS under rmw_cyclonedds), with the ROS 2 topic and type names:
publishes each UAV's PoseStamped, BatteryState and Float64 for the epochs of
a plan, receives every /uavK/cmd as uavreg_msgs::msg::dds_::MoveCommand_,
and listens to /rosout. Writes what it received as JSON.

usage: dds_peer.py PLAN.json OUT.json
PLAN: {"uavs": [...], "timeout": s,
       "epochs": [{"epoch": t, "states": [{"x", "y", "z", "percentage",
                   "altitude"} per UAV]}]}   ("nan"/"inf" allowed as values)
"""
import json
import os
import sys
import time
from dataclasses import dataclass, field

from cyclonedds.core import Qos, Policy
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float32, float64, int32, sequence, uint8, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header
    pose: Pose


@dataclass
class BatteryState(IdlStruct, typename="sensor_msgs::msg::dds_::BatteryState_"):
    header: Header
    voltage: float32
    temperature: float32
    current: float32
    charge: float32
    capacity: float32
    design_capacity: float32
    percentage: float32
    power_supply_status: uint8
    power_supply_health: uint8
    power_supply_technology: uint8
    present: bool
    cell_voltage: sequence[float32]
    cell_temperature: sequence[float32]
    location: str
    serial_number: str


@dataclass
class Float64(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
    data: float64


@dataclass
class FleetStatus(IdlStruct, typename="uavreg_msgs::msg::dds_::FleetStatus_"):
    header: Header
    epoch: uint32
    served_users: uint32
    total_users: uint32
    score: float64
    uav_names: sequence[str]
    uav_status: sequence[uint8]


@dataclass
class MoveCommand(IdlStruct, typename="uavreg_msgs::msg::dds_::MoveCommand_"):
    header: Header
    epoch: uint32
    direction: float64
    distance: float64


@dataclass
class Log(IdlStruct, typename="rcl_interfaces::msg::dds_::Log_"):
    stamp: Time
    level: uint8
    name: str
    msg: str
    file: str
    function: str
    line: uint32


def num(v):
    return float(v) if not isinstance(v, str) else float(v.lower())


def main():
    plan = json.load(open(sys.argv[1]))
    domain = int(os.environ.get("ROS_DOMAIN_ID", "0"))
    qos = Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.Durability.Volatile,
        Policy.History.KeepLast(10),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )
    # An autopilot bridge's states: rclcpp's SensorDataQoS (best effort).
    state_qos = qos
    if plan.get("best_effort"):
        state_qos = Qos(
            Policy.Reliability.BestEffort,
            Policy.Durability.Volatile,
            Policy.History.KeepLast(5),
            Policy.DataRepresentation(use_cdrv0_representation=True),
        )
    dp = DomainParticipant(domain)
    uavs = plan["uavs"]
    w_pose, w_bat, w_alt, r_cmd = [], [], [], []
    for u in uavs:
        w_pose.append(DataWriter(dp, Topic(dp, f"rt/{u}/pose", PoseStamped), qos=state_qos))
        w_bat.append(DataWriter(dp, Topic(dp, f"rt/{u}/battery", BatteryState), qos=state_qos))
        w_alt.append(DataWriter(dp, Topic(dp, f"rt/{u}/altitude", Float64), qos=state_qos))
        r_cmd.append(DataReader(dp, Topic(dp, f"rt/{u}/cmd", MoveCommand), qos=qos))
    r_log = DataReader(
        dp,
        Topic(dp, "rt/rosout", Log),
        qos=Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(1000),
                Policy.DataRepresentation(use_cdrv0_representation=True)),
    )
    deadline = time.monotonic() + plan.get("timeout", 20)
    out = {"matched": False, "cmds": {u: [] for u in uavs}, "rosout": [], "type": MoveCommand.__idl_typename__}
    # Wait until ground_control reads every state topic and writes every cmd.
    while time.monotonic() < deadline:
        ok = all(w.get_matched_subscriptions() for w in w_pose + w_bat + w_alt) and all(
            r.get_matched_publications() for r in r_cmd
        )
        if ok:
            out["matched"] = True
            break
        time.sleep(0.05)
    time.sleep(0.3)
    for step in plan["epochs"]:
        t = step["epoch"]
        stamp = Time(sec=int(t * 10), nanosec=0)
        for k, s in enumerate(step["states"]):
            h = Header(stamp=stamp, frame_id="map")
            w_pose[k].write(PoseStamped(h, Pose(Point(num(s["x"]), num(s["y"]), num(s["z"])), Quaternion(0.0, 0.0, 0.0, 1.0))))
            nan = float("nan")
            w_bat[k].write(BatteryState(h, nan, nan, nan, nan, nan, nan, num(s["percentage"]), 2, 0, 0, True, [], [], "", ""))
            w_alt[k].write(Float64(num(s["altitude"])))
        got = set()
        while len(got) < len(uavs) and time.monotonic() < deadline:
            for k, r in enumerate(r_cmd):
                for c in r.take(N=10):
                    out["cmds"][uavs[k]].append([int(c.epoch), c.direction, c.distance, c.header.stamp.sec, c.header.frame_id])
                    if c.epoch == t:
                        got.add(k)
            time.sleep(0.005)
    time.sleep(0.2)
    for m in r_log.take(N=1000):
        out["rosout"].append({"level": int(m.level), "name": m.name, "msg": m.msg})
    json.dump(out, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()
