"""Checks bringup/uavreg.launch.py without a ROS 2 install: stand-ins for the
`launch` API record what the file declares, and each node's command line is
rendered with the defaults and run through `uavreg ... --help`-free parsing
by the caller. Prints {"arguments": {...}, "processes": {name: [argv]},
"on_exit": {name: [what the handler does when that process exits with 3]}}.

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


class PythonExpression:
    def __init__(self, parts):
        self.parts = parts


class RegisterEventHandler:
    def __init__(self, handler):
        self.handler = handler


class OnProcessExit:
    def __init__(self, target_action, on_exit):
        self.target, self.on_exit = target_action, on_exit


class EmitEvent:
    def __init__(self, event):
        self.event = event


class Shutdown:
    def __init__(self, reason=""):
        self.reason = reason


class LogInfo:
    def __init__(self, msg):
        self.msg = msg


class LaunchDescription:
    def __init__(self, entities):
        self.entities = entities


def stub(name, **attrs):
    m = types.ModuleType(name)
    m.__dict__.update(attrs)
    sys.modules[name] = m


stub("launch", LaunchDescription=LaunchDescription)
stub(
    "launch.actions",
    DeclareLaunchArgument=DeclareLaunchArgument,
    ExecuteProcess=ExecuteProcess,
    RegisterEventHandler=RegisterEventHandler,
    EmitEvent=EmitEvent,
    LogInfo=LogInfo,
)
stub("launch.conditions", IfCondition=IfCondition)
stub("launch.event_handlers", OnProcessExit=OnProcessExit)
stub("launch.events", Shutdown=Shutdown)
stub("launch.substitutions", LaunchConfiguration=LaunchConfiguration, PythonExpression=PythonExpression)


def render(part, cfg):
    if isinstance(part, LaunchConfiguration):
        return cfg[part.name]
    if isinstance(part, PythonExpression):
        return str(eval(render(part.parts, cfg)))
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
    on_exit = {}
    for e in ld.entities:
        if isinstance(e, RegisterEventHandler):
            done = e.handler.on_exit(types.SimpleNamespace(returncode=3), None)
            on_exit[e.handler.target.name] = [
                ("shutdown: " + a.event.reason) if isinstance(a, EmitEvent) else ("log: " + a.msg)
                for a in done
            ]
    print(json.dumps({"arguments": cfg, "processes": procs, "on_exit": on_exit}))


if __name__ == "__main__":
    main()
