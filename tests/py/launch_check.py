"""Checks bringup/uavreg.launch.py without a ROS 2 install: stand-ins for the
`launch` API record what the file declares, and each node's command line is
rendered with the defaults and run through `uavreg ... --help`-free parsing
by the caller. Prints {"arguments": {...}, "processes": {name: [argv]}}.

usage: launch_check.py LAUNCH_FILE [name:=value ...]
"""
import importlib.util
import json
import sys
import types


class LaunchConfiguration:
    def __init__(self, name):
        self.name = name


class DeclareLaunchArgument:
    def __init__(self, name, default_value=""):
        self.name, self.default = name, default_value


class IfCondition:
    def __init__(self, cfg):
        self.cfg = cfg


class ExecuteProcess:
    def __init__(self, name, cmd, condition=None, **kw):
        self.name, self.cmd, self.condition = name, cmd, condition


class LaunchDescription:
    def __init__(self, entities):
        self.entities = entities


def stub(name, **attrs):
    m = types.ModuleType(name)
    m.__dict__.update(attrs)
    sys.modules[name] = m


stub("launch", LaunchDescription=LaunchDescription)
stub("launch.actions", DeclareLaunchArgument=DeclareLaunchArgument, ExecuteProcess=ExecuteProcess)
stub("launch.conditions", IfCondition=IfCondition)
stub("launch.substitutions", LaunchConfiguration=LaunchConfiguration)


def render(part, cfg):
    if isinstance(part, LaunchConfiguration):
        return cfg[part.name]
    if isinstance(part, list):
        return "".join(render(p, cfg) for p in part)
    return part


def main():
    spec = importlib.util.spec_from_file_location("uavreg_launch", sys.argv[1])
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    ld = mod.generate_launch_description()
    cfg = {e.name: e.default for e in ld.entities if isinstance(e, DeclareLaunchArgument)}
    for kv in sys.argv[2:]:
        k, v = kv.split(":=", 1)
        cfg[k] = v
    procs = {}
    for e in ld.entities:
        if isinstance(e, ExecuteProcess):
            if e.condition is not None and render(e.condition.cfg, cfg).lower() != "true":
                continue
            procs[e.name] = [render(p, cfg) for p in e.cmd]
    print(json.dumps({"arguments": cfg, "processes": procs}))


if __name__ == "__main__":
    main()
