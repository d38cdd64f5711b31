"""A stranger that forges what the fleet says: a plain Cyclone DDS
participant on the loop's domain.

  forger.py clock SECONDS    floods /clock with sec = 0 (best effort, as
                             fleet_sim writes it) for SECONDS, and prints
                             "gc-log SEC MSG" for each /rosout line of
                             ground_control's (its stamp: its clock)
  forger.py status SECONDS   waits for the real /fleet/status of epoch 10,
                             then makes a writer of its own and, once it has
                             matched two readers (ground_control's, fleet_sim's),
                             writes three statuses (epoch 0, UAVs [x]); then
                             keeps the writer until SECONDS

  forger.py status-writer SECONDS
                             a /fleet/status writer that writes nothing,
                             there before fleet_sim starts, for SECONDS

  forger.py status-first SECONDS
                             from before the fleet starts, a status (epoch 0,
                             UAVs [x]) every 50 ms for SECONDS

  forger.py pose SECONDS     from the status of epoch 10 on, a uav2 pose at
                             (500, 500) m stamped half an epoch into the
                             next one (0.2 s epochs), one per status heard

  forger.py backstamp SECONDS
                             from the status of epoch 10 on, for each status
                             heard, a burst of three uav2 poses stamped five
                             epochs back (0.2 s epochs)

  forger.py churn SECONDS    participants joining and leaving for SECONDS:
                             a new one every 40 ms, each with a /clock
                             reader, at most 50 alive (the oldest leaves)

Prints "forged N" (messages written, or participants made) once it has
written them.
"""
import os
import sys
import time
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from dds_peer import FleetStatus, Header, Log, Point, Pose, PoseStamped, Quaternion, Time


@dataclass
class Clock(IdlStruct, typename="rosgraph_msgs::msg::dds_::Clock_"):
    clock: Time


def forge_uav2_poses(dp, cdr, end, stamp_of, point, burst):
    """From the status of epoch 10 on, for each status heard, `burst` uav2
    poses at `point` stamped `stamp_of(newest epoch)` s, until `end`.
    Prints "forged 3" once it has written three; returns how many."""
    qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.Volatile,
              Policy.History.KeepLast(10), cdr)
    r = DataReader(dp, Topic(dp, "rt/fleet/status", FleetStatus),
                   qos=Qos(Policy.Reliability.BestEffort, Policy.Durability.Volatile,
                           Policy.History.KeepLast(100), cdr))
    newest, n = -1, 0
    while time.monotonic() < end and newest < 10:
        newest = max([newest] + [m.epoch for m in r.take(N=100)])
        time.sleep(0.001)
    w = DataWriter(dp, Topic(dp, "rt/uav2/pose", PoseStamped), qos=qos)
    while time.monotonic() < end and len(w.get_matched_subscriptions()) < 1:
        newest = max([newest] + [m.epoch for m in r.take(N=100)])
        time.sleep(0.01)
    while time.monotonic() < end:
        for m in r.take(N=100):
            newest = max(newest, m.epoch)
            t = stamp_of(newest)
            sec = int(t)
            h = Header(Time(sec=sec, nanosec=int(round((t - sec) * 1e9))), "map")
            for _ in range(burst):
                w.write(PoseStamped(h, Pose(point, Quaternion(0.0, 0.0, 0.0, 1.0))))
                n += 1
                if n == 3:
                    print(f"forged {n}", flush=True)
        time.sleep(0.002)
    return n


def main():
    mode, seconds = sys.argv[1], float(sys.argv[2])
    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    cdr = Policy.DataRepresentation(use_cdrv0_representation=True)
    end = time.monotonic() + seconds
    n = 0
    if mode == "clock":
        qos = Qos(Policy.Reliability.BestEffort, Policy.Durability.Volatile,
                  Policy.History.KeepLast(1), cdr)
        w = DataWriter(dp, Topic(dp, "rt/clock", Clock), qos=qos)
        rosout = DataReader(dp, Topic(dp, "rt/rosout", Log),
                            qos=Qos(Policy.Reliability.Reliable(duration(seconds=1)),
                                    Policy.Durability.Volatile, Policy.History.KeepLast(1000), cdr))
        while time.monotonic() < end:
            w.write(Clock(Time(sec=0, nanosec=0)))
            n += 1
            for m in rosout.take(N=100):
                if m.name == "ground_control":
                    print(f"gc-log {m.stamp.sec + m.stamp.nanosec * 1e-9:.3f} {m.msg[:60]}", flush=True)
            time.sleep(0.001)
    elif mode == "status":
        qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.Volatile,
                  Policy.History.KeepLast(10), cdr)
        topic = Topic(dp, "rt/fleet/status", FleetStatus)
        r = DataReader(dp, topic, qos=Qos(Policy.Reliability.BestEffort, Policy.Durability.Volatile,
                                          Policy.History.KeepLast(100), cdr))
        seen = False
        while time.monotonic() < end and not seen:
            seen = any(m.epoch >= 10 and list(m.uav_names) != ["x"] for m in r.take(N=100))
            time.sleep(0.001)
        # The writer comes mid-run (a status writer already there keeps
        # fleet_sim from starting), and writes once it has matched.
        w = DataWriter(dp, topic, qos=qos)
        while time.monotonic() < end and len(w.get_matched_subscriptions()) < 2:
            time.sleep(0.01)
        time.sleep(0.3)
        if seen:
            for _ in range(3):
                w.write(FleetStatus(Header(Time(sec=0, nanosec=0), "map"), 0, 0, 1, 0.0, ["x"], [2]))
                n += 1
            print(f"forged {n}", flush=True)
        while time.monotonic() < end:
            time.sleep(0.05)
        print(f"forged {n}", flush=True)
    elif mode == "status-writer":
        qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.Volatile,
                  Policy.History.KeepLast(10), cdr)
        w = DataWriter(dp, Topic(dp, "rt/fleet/status", FleetStatus), qos=qos)
        print(f"forged {n}", flush=True)
        while time.monotonic() < end:
            time.sleep(0.05)
        del w
    elif mode == "status-first":
        qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.Volatile,
                  Policy.History.KeepLast(10), cdr)
        w = DataWriter(dp, Topic(dp, "rt/fleet/status", FleetStatus), qos=qos)
        while time.monotonic() < end:
            w.write(FleetStatus(Header(Time(sec=0, nanosec=0), "map"), 0, 0, 1, 0.0, ["x"], [2]))
            n += 1
            if n == 3:
                print(f"forged {n}", flush=True)
            time.sleep(0.05)
    elif mode == "backstamp":
        # For each status: three poses stamped five epochs back.
        n = forge_uav2_poses(dp, cdr, end, lambda newest: max(newest - 5, 0) * 0.2,
                             Point(100.0, 100.0, 300.0), 3)
    elif mode == "pose":
        # Every epoch from here on: uav2 at (500, 500) m, stamped half an
        # epoch into the next one (0.2 s epochs): newer than fleet_sim's own
        # pose of that epoch, which then cannot replace it.
        n = forge_uav2_poses(dp, cdr, end, lambda newest: (newest + 1.5) * 0.2,
                             Point(500.0, 500.0, 300.0), 1)
    elif mode == "churn":
        alive = []
        while time.monotonic() < end:
            p = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
            alive.append((p, DataReader(p, Topic(p, "rt/clock", Clock))))
            n += 1
            if len(alive) > 50:
                p, r = alive.pop(0)
                r.__del__()  # dds_delete now, not at the next collection
                p.__del__()
            if n == 50:
                print(f"forged {n}", flush=True)
            time.sleep(0.04)
    else:
        raise SystemExit(f"unknown mode {mode}")


if __name__ == "__main__":
    main()
