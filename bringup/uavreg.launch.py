"""ROS 2 launch file: starts fleet_sim and ground_control with their
parameters (docs/ros.md), the uavreg binary built by `cargo build --release`.

    ros2 launch bringup/uavreg.launch.py
    ros2 launch bringup/uavreg.launch.py scenario:=bringup/scenarios/join-n4.toml \\
        policy:=policies/join-n4.toml record:=/tmp/join-run
    ros2 launch bringup/uavreg.launch.py fleet:=false   # ground_control only,
                                                        # for a real fleet
    ros2 launch bringup/uavreg.launch.py scenario:=bringup/scenarios/chain-n5.toml \\
        schedule:=policies/chain-n5.schedule.toml       # a schedule wins over policy

Every argument: scenario, policy, schedule, use_sim_time, lockstep,
command_timeout, record, decision_timeout, stale_after, battery_capacity, epoch_period,
namespace, fleet (start fleet_sim), uavreg (the binary).

use_sim_time defaults to `auto`: simulated time when fleet_sim runs, wall
time when it does not (fleet:=false, a real fleet). When fleet_sim ends (the
episode is over, or it failed) the launch shuts down, ground_control with
it, and logs fleet_sim's exit status.
"""
import os

from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    EmitEvent,
    ExecuteProcess,
    LogInfo,
    RegisterEventHandler,
)
from launch.conditions import IfCondition
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration, PythonExpression

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

DEFAULTS = {
    "scenario": os.path.join(ROOT, "bringup", "scenarios", "quit-n5.toml"),
    "policy": os.path.join(ROOT, "policies", "quit-n5.toml"),
    "schedule": "",
    "use_sim_time": "auto",
    "lockstep": "true",
    "command_timeout": "5.0",
    "record": "",
    "decision_timeout": "2.0",
    "stale_after": "3",
    "battery_capacity": "2000.0",
    "epoch_period": "10.0",
    "namespace": "/",
    "fleet": "true",
    "uavreg": os.path.join(ROOT, "target", "release", "uavreg"),
}

FLEET_PARAMS = ["scenario", "use_sim_time", "lockstep", "command_timeout", "record"]
CONTROL_PARAMS = [
    "policy",
    "schedule",
    "use_sim_time",
    "epoch_period",
    "battery_capacity",
    "decision_timeout",
    "stale_after",
]


# use_sim_time as both nodes get it: `auto` is true exactly when fleet_sim runs.
SIM_TIME = PythonExpression(
    [
        "'true' if '",
        LaunchConfiguration("use_sim_time"),
        "'.lower() == 'true' or ('",
        LaunchConfiguration("use_sim_time"),
        "' == 'auto' and '",
        LaunchConfiguration("fleet"),
        "'.lower() == 'true') else 'false'",
    ]
)


def ros_args(names):
    args = ["--ros-args", "-r", ["__ns:=", LaunchConfiguration("namespace")]]
    for n in names:
        value = SIM_TIME if n == "use_sim_time" else LaunchConfiguration(n)
        args += ["-p", [n + ":=", value]]
    return args


def on_fleet_exit(event, _context):
    return [
        LogInfo(msg=f"fleet_sim exited with status {event.returncode}; shutting down"),
        EmitEvent(event=Shutdown(reason=f"fleet_sim exited with status {event.returncode}")),
    ]


def generate_launch_description():
    uavreg = LaunchConfiguration("uavreg")
    fleet = ExecuteProcess(
        name="fleet_sim",
        cmd=[uavreg, "fleet-sim"] + ros_args(FLEET_PARAMS),
        output="screen",
        condition=IfCondition(LaunchConfiguration("fleet")),
    )
    return LaunchDescription(
        [DeclareLaunchArgument(k, default_value=v) for k, v in DEFAULTS.items()]
        + [
            ExecuteProcess(
                name="ground_control",
                cmd=[uavreg, "ground-control"] + ros_args(CONTROL_PARAMS),
                output="screen",
                sigterm_timeout="5",
            ),
            fleet,
            RegisterEventHandler(OnProcessExit(target_action=fleet, on_exit=on_fleet_exit)),
        ]
    )
