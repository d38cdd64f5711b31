"""A stranger on the domain: a plain (unsecured) Cyclone DDS participant that
floods every /uavK/cmd with valid-looking commands for epochs 0..100 and
reads every topic of the loop (cmd, pose, battery, altitude, /fleet/status).
Its own commands carry frame_id "stranger" and are not counted when it reads
them back. Runs until SIGTERM or SECONDS, then writes as JSON how many of the
loop's samples it read per topic, and how many of the loop's writers of
states and status it matched.

usage: stranger.py UAVS SECONDS OUT.json     (UAVS: uav1,uav2,...)
"""
import json
import os
import signal
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from dds_peer import BatteryState, FleetStatus, Float64, Header, MoveCommand, PoseStamped, Time


def ours(sample):
    header = getattr(sample, "header", None)
    return header is not None and header.frame_id == "stranger"


def main():
    uavs = sys.argv[1].split(",")
    seconds = float(sys.argv[2])
    out_path = sys.argv[3]
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    qos = Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.Durability.Volatile,
        Policy.History.KeepLast(10),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )
    read_qos = Qos(
        Policy.Reliability.BestEffort,
        Policy.Durability.Volatile,
        Policy.History.KeepLast(100),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )
    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    writers, readers = [], {}
    for u in uavs:
        cmd = Topic(dp, f"rt/{u}/cmd", MoveCommand)
        writers.append(DataWriter(dp, cmd, qos=qos))
        readers[f"{u}/cmd"] = DataReader(dp, cmd, qos=read_qos)
        readers[f"{u}/pose"] = DataReader(dp, Topic(dp, f"rt/{u}/pose", PoseStamped), qos=read_qos)
        readers[f"{u}/battery"] = DataReader(dp, Topic(dp, f"rt/{u}/battery", BatteryState), qos=read_qos)
        readers[f"{u}/altitude"] = DataReader(dp, Topic(dp, f"rt/{u}/altitude", Float64), qos=read_qos)
    readers["fleet/status"] = DataReader(dp, Topic(dp, "rt/fleet/status", FleetStatus), qos=read_qos)
    received = {name: 0 for name in readers}
    matched = 0
    deadline = time.monotonic() + seconds
    while not stop and time.monotonic() < deadline:
        for epoch in range(101):
            for w in writers:
                # Full speed toward the area's corner: a policy nobody trained.
                h = Header(Time(sec=epoch * 10, nanosec=0), "stranger")
                w.write(MoveCommand(h, epoch, 0.7853981633974483, 1000.0))
        for name, r in readers.items():
            received[name] += sum(1 for m in r.take(N=1000) if not ours(m))
        matched = max(
            matched,
            sum(len(r.get_matched_publications()) for n, r in readers.items() if not n.endswith("/cmd")),
        )
        time.sleep(0.01)
    json.dump({"received": received, "matched": matched}, open(out_path, "w"))


if __name__ == "__main__":
    main()
