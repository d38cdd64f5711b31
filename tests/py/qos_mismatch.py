"""A reader whose QoS cannot match ground_control's command writer: it asks
for transient-local durability on /uav1/cmd, which a volatile writer does
not offer (on an independent DDS, PyPI cyclonedds). It stays SECONDS and
prints how many writers it matched (0 is right).

usage: qos_mismatch.py SECONDS
"""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
from dds_peer import MoveCommand  # noqa: E402

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)),
          Policy.Durability.TransientLocal, Policy.History.KeepLast(10))
r = DataReader(dp, Topic(dp, "rt/uav1/cmd", MoveCommand, qos=qos), qos=qos)
time.sleep(float(sys.argv[1]))
print(len(r.get_matched_publications()))
