"""A real ROS 2 client beside the loop: rclpy 7.1.6 (Jazzy) on
rmw_fastrtps_cpp, from PyPI's ros-jazzy-* wheels, with uavreg_msgs' Python
bindings built from msg/ by rosidl (bringup/setup.sh --rclpy). It does
what a ROS 2 engineer does with the ros2 command line, through the rclpy
API that ros2cli is built on, and writes what it saw as JSON.

usage:
  rclpy_peer.py echo OUT.json --uavs N [--last-epoch E] [--timeout S]
      Started before the run, as `ros2 topic echo` in a second terminal: a
      reliable reader (keep-last 1000) of every /uavK/{pose,battery,altitude,
      cmd}, /fleet/status and /users, best effort on /clock. Prints "ready"
      once its readers exist; ends 0.5 s after the status of epoch E (100)
      came, or at the timeout.
  rclpy_peer.py graph OUT.json
      While both nodes run: `ros2 node list`, `ros2 node info`, `ros2 topic
      list -t`, `ros2 topic info -v`, `ros2 service list -t` and `ros2 param
      list/get/set/describe` of /ground_control.
  rclpy_peer.py match --uavs N
      Fast DDS to Fast DDS: prints the seconds from making N UAVs' state
      writers to their matching an echo's readers (bringup/peers/discovery-times.sh).
  rclpy_peer.py lifecycle OUT.json --uavs N
      Drives ground_control (started with autostart false) through every
      lifecycle transition, beside an rclpy LifecycleNode as the reference.
  rclpy_peer.py fleet PLAN.json OUT.json
      Plays the fleet for the epochs of PLAN (tests/py/dds_peer.py's plan
      and output): each UAV's PoseStamped, BatteryState and Float64 (none
      for a UAV whose state is null), then every /uavK/cmd of that epoch;
      with "clock": [B, A] in an epoch, /clock at epoch B before its states
      and at epoch A 0.3 s after them;
      /rosout and /diagnostics all along, for PLAN's "linger" s more at the
      end (0.3).
"""
import json
import math
import os
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile,
                       ReliabilityPolicy)
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, PoseStamped
from rcl_interfaces.msg import Log
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Float64
from uavreg_msgs.msg import FleetStatus, MoveCommand
from visualization_msgs.msg import MarkerArray

RELIABLE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
BEST_EFFORT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                         reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.VOLATILE)
# As the nodes' writers are: reliable, volatile, keep-last 10.
WRITER = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)


def diagnostics_reader(node, into):
    """`ros2 topic echo /diagnostics`: every DiagnosticArray, each status as
    {name, level, message, hardware_id, values}."""
    def row(m):
        into.append([{"name": s.name, "level": int.from_bytes(s.level, "little")
                      if isinstance(s.level, bytes) else int(s.level),
                      "message": s.message, "hardware_id": s.hardware_id,
                      "values": {kv.key: kv.value for kv in s.values}} for s in m.status])
    return node.create_subscription(DiagnosticArray, "/diagnostics", row, RELIABLE)


def spin_for(node, seconds, done=lambda: False):
    end = time.monotonic() + seconds
    while time.monotonic() < end and not done():
        rclpy.spin_once(node, timeout_sec=0.01)


def echo(out, uavs, last_epoch, timeout):
    node = Node("echo")
    t0 = time.monotonic()
    got = {}
    first_match = {}

    heard = {"at": time.monotonic()}

    def reader(topic, ty, qos, row):
        got[topic] = []
        def take(m):
            got[topic].append(row(m))
            heard["at"] = time.monotonic()
        return node.create_subscription(ty, topic, take, qos)

    subs = []
    for k in range(1, uavs + 1):
        subs.append(reader(f"/uav{k}/pose", PoseStamped, RELIABLE,
                           lambda m: [m.header.stamp.sec, m.pose.position.x, m.pose.position.y]))
        subs.append(reader(f"/uav{k}/battery", BatteryState, RELIABLE,
                           lambda m: [m.header.stamp.sec, float(m.percentage)]))
        subs.append(reader(f"/uav{k}/altitude", Float64, RELIABLE, lambda m: m.data))
        subs.append(reader(f"/uav{k}/cmd", MoveCommand, RELIABLE,
                           lambda m: [m.epoch, m.direction, m.distance, m.header.stamp.sec,
                                      m.header.frame_id]))
    subs.append(reader("/fleet/status", FleetStatus, RELIABLE,
                       lambda m: {"epoch": m.epoch, "served": m.served_users,
                                  "status": list(m.uav_status)}))
    subs.append(reader("/users", PoseArray, RELIABLE, lambda m: len(m.poses)))

    def markers_row(m):
        users = [x for x in m.markers if x.ns == "users"][0]
        served = sum(1 for c in users.colors if not all(abs(v - 0.6) < 1e-6 for v in (c.r, c.g, c.b)))
        return [m.markers[0].header.stamp.sec, len(m.markers),
                sorted({x.ns for x in m.markers}), len(users.points), served]
    subs.append(reader("/fleet/markers", MarkerArray, RELIABLE, markers_row))
    subs.append(reader("/clock", Clock, BEST_EFFORT,
                       lambda m: m.clock.sec + m.clock.nanosec * 1e-9))
    got["/diagnostics"] = []
    diagnostics_reader(node, got["/diagnostics"])
    last = {"epoch": None}
    snapshot = {}
    print("ready", flush=True)

    def finished():
        for s in subs:
            if s.topic_name not in first_match and s.get_publisher_count() > 0:
                first_match[s.topic_name] = time.monotonic() - t0
        st = got["/fleet/status"]
        if st and not snapshot:
            # The graph and the matches as the run goes, for a diagnosis.
            snapshot["graph"] = {s.topic_name: len(node.get_publishers_info_by_topic(s.topic_name))
                                 for s in subs}
            snapshot["matched"] = {s.topic_name: s.get_publisher_count() for s in subs}
        # fleet_sim's final status names every UAV quit or the last epoch.
        if st and last["epoch"] is None and st[-1]["epoch"] >= last_epoch:
            last["epoch"] = time.monotonic()
        # Then 0.5 s with nothing new on any topic: what a slow reader still
        # had to take in (repairs, a backlog) has come.
        return last["epoch"] is not None and time.monotonic() - max(last["epoch"], heard["at"]) > 0.5

    spin_for(node, timeout, finished)
    json.dump({"counts": {t: len(v) for t, v in got.items()}, "got": got,
               "first_match_s": first_match, "at_first_status": snapshot}, open(out, "w"))


def graph(out):
    node = Node("inspector")
    want = {"ground_control", "fleet_sim"}
    spin_for(node, 30, lambda: want <= {n for n, _ in node.get_node_names_and_namespaces()})
    seen = {n for n, _ in node.get_node_names_and_namespaces()}
    if not want <= seen:
        raise SystemExit(f"graph: {sorted(want - seen)} not on the graph after 30 s (saw {sorted(seen)})")
    # Let discovery settle: every endpoint of both nodes announced.
    spin_for(node, 2.0)
    r = {"nodes": sorted(f"{ns.rstrip('/')}/{n}" for n, ns in node.get_node_names_and_namespaces())}
    r["info"] = {}
    for name in sorted(want):
        r["info"][name] = {
            "publishers": sorted([t, ts] for t, ts in node.get_publisher_names_and_types_by_node(name, "/")),
            "subscribers": sorted([t, ts] for t, ts in node.get_subscriber_names_and_types_by_node(name, "/")),
            "services": sorted([t, ts] for t, ts in node.get_service_names_and_types_by_node(name, "/")),
        }
    r["topics"] = sorted([t, ts] for t, ts in node.get_topic_names_and_types())
    r["services"] = sorted([t, ts] for t, ts in node.get_service_names_and_types())

    def endpoints(infos):
        return sorted([i.node_name, i.node_namespace, i.topic_type, i.endpoint_type.name,
                       i.qos_profile.reliability.name, i.qos_profile.durability.name]
                      for i in infos)

    r["topic_info"] = {t: {"publishers": endpoints(node.get_publishers_info_by_topic(t)),
                           "subscribers": endpoints(node.get_subscriptions_info_by_topic(t))}
                       for t in ["/uav1/cmd", "/uav1/pose", "/clock", "/fleet/status"]}

    def hashes(infos):
        # `ros2 topic info -v` prints this as "Topic type hash".
        return sorted([i.node_name, i.endpoint_type.name,
                       f"RIHS{i.topic_type_hash.version:02d}_{i.topic_type_hash.value.hex()}"
                       if i.topic_type_hash.version >= 0 else "INVALID"]
                      for i in infos)

    r["type_hashes"] = {t: hashes(node.get_publishers_info_by_topic(t))
                        + hashes(node.get_subscriptions_info_by_topic(t))
                        for t, _ in r["topics"]}
    r.update(params(node, "/ground_control"))
    json.dump(r, open(out, "w"))


def params(node, target):
    """`ros2 param list/get/set/describe` against TARGET, as
    tests/py/param_client.py does them on Cyclone DDS."""
    client = AsyncParameterClient(node, target)
    if not client.wait_for_services(timeout_sec=20.0):
        raise SystemExit(f"{target}: no parameter services in 20 s")

    def wait(future):
        rclpy.spin_until_future_complete(node, future, timeout_sec=20.0)
        if not future.done():
            raise SystemExit(f"{target}: no reply in 20 s")
        return future.result()

    def plain(v):
        return {"type": v.type, "bool": v.bool_value, "integer": v.integer_value,
                "double": v.double_value, "string": v.string_value,
                "string_array": list(v.string_array_value)}

    r = {}
    r["list"] = sorted(wait(client.list_parameters()).result.names)
    r["get"] = [plain(v) for v in
                wait(client.get_parameters(["decision_timeout", "policy", "uavs", "no_such"])).values]
    r["set"] = [{"ok": x.successful, "reason": x.reason} for x in wait(client.set_parameters([
        Parameter("stale_after", Parameter.Type.INTEGER, 5),
        Parameter("epoch_period", Parameter.Type.STRING, "ten"),
        Parameter("policy", Parameter.Type.STRING, "other.toml"),
        Parameter("decision_timeout", Parameter.Type.DOUBLE, -1.0),
    ])).results]
    r["after"] = [plain(v) for v in wait(client.get_parameters(["stale_after"])).values]
    r["describe"] = [{
        "name": d.name, "type": d.type, "description": d.description,
        "read_only": d.read_only,
        "float_range": [[x.from_value, x.to_value] for x in d.floating_point_range],
        "int_range": [[x.from_value, x.to_value] for x in d.integer_range],
    } for d in wait(client.describe_parameters(["decision_timeout", "stale_after", "policy"])).descriptors]
    return r


def num(v):
    return float(v) if not isinstance(v, str) else float(v.lower())


def fleet(plan_path, out):
    plan = json.load(open(plan_path))
    node = Node("rclpy_fleet")
    uavs = plan["uavs"]
    state_qos = BEST_EFFORT if plan.get("best_effort") else WRITER
    w_pose = [node.create_publisher(PoseStamped, f"/{u}/pose", state_qos) for u in uavs]
    w_bat = [node.create_publisher(BatteryState, f"/{u}/battery", state_qos) for u in uavs]
    w_alt = [node.create_publisher(Float64, f"/{u}/altitude", state_qos) for u in uavs]
    w_clock = node.create_publisher(Clock, "/clock", BEST_EFFORT)
    res = {"matched": False, "cmds": {u: [] for u in uavs}, "rosout": [], "diagnostics": [],
           "type": MoveCommand.__module__.split(".")[0] + "/msg/MoveCommand"}
    diagnostics_reader(node, res["diagnostics"])
    for k, u in enumerate(uavs):
        node.create_subscription(
            MoveCommand, f"/{u}/cmd",
            lambda c, u=u: res["cmds"][u].append(
                [int(c.epoch), c.direction, c.distance, c.header.stamp.sec, c.header.frame_id]),
            RELIABLE)
    node.create_subscription(
        Log, "/rosout",
        lambda m: res["rosout"].append({"level": int(m.level), "name": m.name, "msg": m.msg}),
        QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                   reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL))
    deadline = time.monotonic() + plan.get("timeout", 20)
    # Wait until ground_control reads every state topic and writes every cmd.
    cmd_topics = [f"/{u}/cmd" for u in uavs]

    def matched():
        return all(w.get_subscription_count() > 0 for w in w_pose + w_bat + w_alt) and all(
            node.count_publishers(t) > 0 for t in cmd_topics)

    spin_for(node, max(0.0, deadline - time.monotonic()), matched)
    res["matched"] = matched()
    spin_for(node, 0.3)
    def clock(epoch):
        w_clock.publish(Clock(clock=Time(sec=int(epoch * 10), nanosec=0)))

    for step in plan["epochs"]:
        t = step["epoch"]
        stamp = Time(sec=int(t * 10), nanosec=0)
        # "clock": [before, after]: /clock at epoch `before` ahead of the
        # states, at `after` 0.3 s after them (a /clock that lags).
        if "clock" in step:
            clock(step["clock"][0])
            spin_for(node, 0.05)
        for k, s in enumerate(step["states"]):
            if s is None:  # this UAV says nothing this epoch
                continue
            p = PoseStamped()
            p.header.stamp = stamp
            p.header.frame_id = "map"
            p.pose.position.x, p.pose.position.y, p.pose.position.z = num(s["x"]), num(s["y"]), num(s["z"])
            p.pose.orientation.w = 1.0
            w_pose[k].publish(p)
            b = BatteryState()
            b.header = p.header
            nan = math.nan
            b.voltage = b.temperature = b.current = b.charge = b.capacity = b.design_capacity = nan
            b.percentage = num(s["percentage"])
            b.power_supply_status = 2
            b.present = True
            w_bat[k].publish(b)
            w_alt[k].publish(Float64(data=num(s["altitude"])))
        if "clock" in step:
            spin_for(node, 0.3)
            clock(step["clock"][1])

        def answered():
            return all(any(c[0] == t for c in res["cmds"][u]) for u in uavs)

        spin_for(node, max(0.0, deadline - time.monotonic()), answered)
    # ground_control's /diagnostics come once a second: wait for one more.
    spin_for(node, plan.get("linger", 0.3))
    json.dump(res, open(out, "w"))


def match(uavs):
    """Fast DDS to Fast DDS, for comparison with fleet_sim: the seconds from
    this node's state writers being made to their matching the readers of an
    echo already on the graph (every /uavK/{pose,battery,altitude})."""
    node = Node("fleet_like")
    writers = []
    for k in range(1, uavs + 1):
        writers.append(node.create_publisher(PoseStamped, f"/uav{k}/pose", WRITER))
        writers.append(node.create_publisher(BatteryState, f"/uav{k}/battery", WRITER))
        writers.append(node.create_publisher(Float64, f"/uav{k}/altitude", WRITER))
    t0 = time.monotonic()
    spin_for(node, 10.0, lambda: all(w.get_subscription_count() > 0 for w in writers))
    print(f"{time.monotonic() - t0:.3f}")


def lifecycle(out, uavs):
    """Drives ground_control's lifecycle as a lifecycle manager would, beside
    an rclpy LifecycleNode as the reference: every service of both, each
    transition, `~/transition_event` and the commands between them."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.lifecycle import LifecycleNode
    from lifecycle_msgs.msg import TransitionEvent
    from lifecycle_msgs.srv import (ChangeState, GetAvailableStates,
                                    GetAvailableTransitions, GetState)
    node = Node("manager")
    reference = LifecycleNode("reference")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    ex.add_node(reference)
    t0 = time.monotonic()
    cmds, events = [], []
    for k in range(1, uavs + 1):
        node.create_subscription(
            MoveCommand, f"/uav{k}/cmd",
            lambda m, k=k: cmds.append([time.monotonic() - t0, k, m.epoch, m.distance]), RELIABLE)
    node.create_subscription(
        TransitionEvent, "/ground_control/transition_event",
        lambda m: events.append([m.transition.id, m.transition.label, m.start_state.label,
                                 m.goal_state.label]), RELIABLE)
    clients = {}

    def call(target, service, ty, req):
        key = f"/{target}/{service}"
        if key not in clients:
            clients[key] = node.create_client(ty, key)
            if not clients[key].wait_for_service(timeout_sec=30.0):
                raise SystemExit(f"lifecycle: {key} not served after 30 s")
        f = clients[key].call_async(req)
        ex.spin_until_future_complete(f, timeout_sec=10.0)
        if not f.done():
            raise SystemExit(f"lifecycle: {key} did not answer in 10 s")
        return f.result()

    def describe(target):
        states = call(target, "get_available_states", GetAvailableStates,
                      GetAvailableStates.Request())
        graph = call(target, "get_transition_graph", GetAvailableTransitions,
                     GetAvailableTransitions.Request())
        return {"states": [[s.id, s.label] for s in states.available_states],
                "graph": [[t.transition.id, t.transition.label, t.start_state.label,
                           t.goal_state.label] for t in graph.available_transitions]}

    def state(target):
        return call(target, "get_state", GetState, GetState.Request()).current_state.label

    def available(target):
        r = call(target, "get_available_transitions", GetAvailableTransitions,
                 GetAvailableTransitions.Request())
        return [[t.transition.id, t.transition.label] for t in r.available_transitions]

    def wait(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.01)

    # Every client made and its service found first, then a second for the
    # servers' reply writers to match the clients' readers: a reply sent
    # before that is lost (volatile), whatever the DDS.
    for target in ["ground_control", "reference"]:
        for service, ty in [("get_available_states", GetAvailableStates),
                            ("get_transition_graph", GetAvailableTransitions),
                            ("get_available_transitions", GetAvailableTransitions),
                            ("get_state", GetState), ("change_state", ChangeState)]:
            key = f"/{target}/{service}"
            clients[key] = node.create_client(ty, key)
            if not clients[key].wait_for_service(timeout_sec=30.0):
                raise SystemExit(f"lifecycle: {key} not served after 30 s")
    wait_t = time.monotonic() + 1.0
    while time.monotonic() < wait_t:
        ex.spin_once(timeout_sec=0.01)
    res = {"ours": describe("ground_control"), "reference": describe("reference"),
           "steps": []}
    print("ready", flush=True)

    def step(tid, label, ask=True):
        req = ChangeState.Request()
        req.transition.id = tid
        req.transition.label = label
        # The node may publish in its new state before its reply comes in:
        # "sent" is when the request left, "t" when the reply came.
        sent = time.monotonic() - t0
        ok = call("ground_control", "change_state", ChangeState, req).success
        t = time.monotonic() - t0
        newest = max((c[2] for c in cmds), default=-1)
        res["steps"].append({"asked": [tid, label], "success": ok, "sent": sent,
                             "t": t, "newest_epoch": newest})
        if ask:  # not after shutdown: the node is gone
            res["steps"][-1].update(state=state("ground_control"),
                                    available=available("ground_control"))

    res["initial"] = {"state": state("ground_control"), "available": available("ground_control")}
    wait(1.5)
    step(1, "")            # configure
    wait(1.5)
    step(0, "activate")    # by label, as `ros2 lifecycle set` may
    wait(2.0)
    step(4, "")            # deactivate
    wait(1.5)
    step(4, "")            # deactivate again: not a transition of inactive
    step(3, "")            # activate
    wait(1.0)
    step(4, "")            # deactivate
    step(2, "")            # cleanup
    wait(1.5)
    res["end_t"] = time.monotonic() - t0
    step(5, "", ask=False)  # shutdown (from unconfigured)
    wait(1.0)
    res["cmds"] = cmds
    res["events"] = events
    json.dump(res, open(out, "w"))


def main():
    rclpy.init()
    mode = sys.argv[1]
    if mode == "echo":
        args = sys.argv[3:]
        uavs = int(args[args.index("--uavs") + 1])
        timeout = float(args[args.index("--timeout") + 1]) if "--timeout" in args else 60.0
        last = int(args[args.index("--last-epoch") + 1]) if "--last-epoch" in args else 100
        echo(sys.argv[2], uavs, last, timeout)
    elif mode == "graph":
        graph(sys.argv[2])
    elif mode == "match":
        match(int(sys.argv[sys.argv.index("--uavs") + 1]))
    elif mode == "lifecycle":
        lifecycle(sys.argv[2], int(sys.argv[sys.argv.index("--uavs") + 1]))
    elif mode == "fleet":
        fleet(sys.argv[2], sys.argv[3])
    else:
        raise SystemExit(f"unknown mode {mode}")
    rclpy.shutdown()


if __name__ == "__main__":
    main()
