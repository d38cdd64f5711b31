"""A ROS 2 parameter client as rmw_cyclonedds makes one, on an independent
DDS implementation (PyPI cyclonedds, the DDS under rmw_cyclonedds): each
request and reply carries rmw_cyclonedds' request header (client id,
sequence number) at the start of its payload, on the topics
rq/NODE/SERVICERequest and rr/NODE/SERVICEReply.

It lists, gets, sets and describes NODE's parameters and writes what the
replies said as JSON.

usage: param_client.py NODE OUT.json     (NODE: fully qualified, /ground_control)
"""
import json
import os
import random
import sys
import time
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float64, int64, sequence, uint8, uint64
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

P = "rcl_interfaces::msg::dds_::"
S = "rcl_interfaces::srv::dds_::"


@dataclass
class ParameterValue(IdlStruct, typename=P + "ParameterValue_"):
    type: uint8
    bool_value: bool
    integer_value: int64
    double_value: float64
    string_value: str
    byte_array_value: sequence[uint8]
    bool_array_value: sequence[bool]
    integer_array_value: sequence[int64]
    double_array_value: sequence[float64]
    string_array_value: sequence[str]


def value(t, **kw):
    v = dict(type=t, bool_value=False, integer_value=0, double_value=0.0,
             string_value="", byte_array_value=[], bool_array_value=[],
             integer_array_value=[], double_array_value=[], string_array_value=[])
    v.update(kw)
    return ParameterValue(**v)


@dataclass
class Parameter(IdlStruct, typename=P + "Parameter_"):
    name: str
    value: ParameterValue


@dataclass
class SetParametersResult(IdlStruct, typename=P + "SetParametersResult_"):
    successful: bool
    reason: str


@dataclass
class ListParametersResult(IdlStruct, typename=P + "ListParametersResult_"):
    names: sequence[str]
    prefixes: sequence[str]


@dataclass
class FloatingPointRange(IdlStruct, typename=P + "FloatingPointRange_"):
    from_value: float64
    to_value: float64
    step: float64


@dataclass
class IntegerRange(IdlStruct, typename=P + "IntegerRange_"):
    from_value: int64
    to_value: int64
    step: uint64


@dataclass
class ParameterDescriptor(IdlStruct, typename=P + "ParameterDescriptor_"):
    name: str
    type: uint8
    description: str
    additional_constraints: str
    read_only: bool
    dynamic_typing: bool
    floating_point_range: sequence[FloatingPointRange]
    integer_range: sequence[IntegerRange]


# rmw_cyclonedds' cdds_request_header_t (uint64 guid, int64 seq) comes first.
@dataclass
class GetRequest(IdlStruct, typename=S + "GetParameters_Request_"):
    guid: uint64
    seq: int64
    names: sequence[str]


@dataclass
class GetResponse(IdlStruct, typename=S + "GetParameters_Response_"):
    guid: uint64
    seq: int64
    values: sequence[ParameterValue]


@dataclass
class SetRequest(IdlStruct, typename=S + "SetParameters_Request_"):
    guid: uint64
    seq: int64
    parameters: sequence[Parameter]


@dataclass
class SetResponse(IdlStruct, typename=S + "SetParameters_Response_"):
    guid: uint64
    seq: int64
    results: sequence[SetParametersResult]


@dataclass
class ListRequest(IdlStruct, typename=S + "ListParameters_Request_"):
    guid: uint64
    seq: int64
    prefixes: sequence[str]
    depth: uint64


@dataclass
class ListResponse(IdlStruct, typename=S + "ListParameters_Response_"):
    guid: uint64
    seq: int64
    result: ListParametersResult


@dataclass
class DescribeRequest(IdlStruct, typename=S + "DescribeParameters_Request_"):
    guid: uint64
    seq: int64
    names: sequence[str]


@dataclass
class DescribeResponse(IdlStruct, typename=S + "DescribeParameters_Response_"):
    guid: uint64
    seq: int64
    descriptors: sequence[ParameterDescriptor]


QOS = Qos(Policy.Reliability.Reliable(duration(seconds=1)),
          Policy.Durability.Volatile, Policy.History.KeepLast(10))


class Service:
    def __init__(self, dp, node, name, req, resp):
        self.w = DataWriter(dp, Topic(dp, f"rq{node}/{name}Request", req, qos=QOS), qos=QOS)
        self.r = DataReader(dp, Topic(dp, f"rr{node}/{name}Reply", resp, qos=QOS), qos=QOS)
        self.req = req
        self.guid = random.getrandbits(63)
        self.seq = 0

    def call(self, timeout=20.0, **fields):
        t0 = time.time()
        # Wait until the server's reader and writer are matched, as
        # rclcpp's wait_for_service does.
        while time.time() - t0 < timeout:
            if self.w.get_matched_subscriptions() and self.r.get_matched_publications():
                break
            time.sleep(0.05)
        else:
            raise SystemExit(f"{self.req.__name__}: no server in {timeout} s")
        time.sleep(0.2)
        self.seq += 1
        self.w.write(self.req(guid=self.guid, seq=self.seq, **fields))
        while time.time() - t0 < timeout:
            for s in self.r.take(N=16):
                if s.guid == self.guid and s.seq == self.seq:
                    return s
            time.sleep(0.02)
        raise SystemExit(f"{self.req.__name__}: no reply in {timeout} s")


def plain(v):
    return {"type": v.type, "bool": v.bool_value, "integer": v.integer_value,
            "double": v.double_value, "string": v.string_value,
            "string_array": list(v.string_array_value)}


def main():
    node, out = sys.argv[1], sys.argv[2]
    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    lst = Service(dp, node, "list_parameters", ListRequest, ListResponse)
    get = Service(dp, node, "get_parameters", GetRequest, GetResponse)
    put = Service(dp, node, "set_parameters", SetRequest, SetResponse)
    desc = Service(dp, node, "describe_parameters", DescribeRequest, DescribeResponse)
    r = {}
    r["list"] = sorted(lst.call(prefixes=[], depth=0).result.names)
    r["get"] = [plain(v) for v in
                get.call(names=["decision_timeout", "policy", "uavs", "no_such"]).values]
    r["set"] = [{"ok": x.successful, "reason": x.reason} for x in put.call(parameters=[
        Parameter("stale_after", value(2, integer_value=5)),
        Parameter("epoch_period", value(4, string_value="ten")),
        Parameter("policy", value(4, string_value="other.toml")),
        Parameter("decision_timeout", value(3, double_value=-1.0)),
    ]).results]
    r["after"] = [plain(v) for v in get.call(names=["stale_after"]).values]
    r["describe"] = [{
        "name": d.name, "type": d.type, "description": d.description,
        "read_only": d.read_only,
        "float_range": [[x.from_value, x.to_value] for x in d.floating_point_range],
        "int_range": [[x.from_value, x.to_value] for x in d.integer_range],
    } for d in desc.call(names=["decision_timeout", "stale_after", "policy"]).descriptors]
    with open(out, "w") as f:
        json.dump(r, f)


if __name__ == "__main__":
    main()
