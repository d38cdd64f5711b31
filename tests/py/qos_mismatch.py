"""A reader whose QoS cannot match ground_control's command writer: it asks
for transient-local durability on /uav1/cmd, which a volatile writer does
not offer (on an independent DDS, PyPI cyclonedds). Meanwhile it reads
/rosout. After SECONDS it prints, as JSON, how many writers it matched (0
is right) and the /rosout lines it got.

usage: qos_mismatch.py SECONDS
"""
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
from dds_peer import Log, MoveCommand  # noqa: E402

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)),
          Policy.Durability.TransientLocal, Policy.History.KeepLast(10))
r = DataReader(dp, Topic(dp, "rt/uav1/cmd", MoveCommand, qos=qos), qos=qos)
# Transient local: the log written before this reader matched comes too
# (the nodes keep the last 1000 lines, as rcl does).
log_qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(1000),
              Policy.Durability.TransientLocal,
              Policy.DataRepresentation(use_cdrv0_representation=True))
logs = DataReader(dp, Topic(dp, "rt/rosout", Log, qos=log_qos), qos=log_qos)
out = {"rosout": []}
end = time.time() + float(sys.argv[1])
while time.time() < end:
    for m in logs.take(N=100):
        out["rosout"].append({"level": int(m.level), "name": m.name, "msg": m.msg})
    time.sleep(0.05)
out["matched"] = len(r.get_matched_publications())
print(json.dumps(out))
