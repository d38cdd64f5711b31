"""ROS 2 launch file: starts fleet_sim and ground_control with their
parameters (docs/ros.md), the uavreg binary built by `cargo build --release`.

    ros2 launch bringup/uavreg.launch.py
    ros2 launch bringup/uavreg.launch.py scenario:=bringup/scenarios/join-n4.toml \\
        policy:=policies/join-n4.toml record:=/tmp/join-run
    ros2 launch bringup/uavreg.launch.py fleet:=false   # ground_control only,
                                                        # for a real fleet

Every argument: scenario, policy, use_sim_time, lockstep, command_timeout,
record, decision_timeout, stale_after, battery_capacity, epoch_period,
namespace, fleet (start fleet_sim), uavreg (the binary).
"""
import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

DEFAULTS = {
    "scenario": os.path.join(ROOT, "bringup", "scenarios", "quit-n5.toml"),
    "policy": os.path.join(ROOT, "policies", "quit-n5.toml"),
    "use_sim_time": "true",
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
    "use_sim_time",
    "epoch_period",
    "battery_capacity",
    "decision_timeout",
    "stale_after",
]


def ros_args(names):
    args = ["--ros-args", "-r", ["__ns:=", LaunchConfiguration("namespace")]]
    for n in names:
        args += ["-p", [n + ":=", LaunchConfiguration(n)]]
    return args


def generate_launch_description():
    uavreg = LaunchConfiguration("uavreg")
    return LaunchDescription(
        [DeclareLaunchArgument(k, default_value=v) for k, v in DEFAULTS.items()]
        + [
            ExecuteProcess(
                name="ground_control",
                cmd=[uavreg, "ground-control"] + ros_args(CONTROL_PARAMS),
                output="screen",
                sigterm_timeout="5",
            ),
            ExecuteProcess(
                name="fleet_sim",
                cmd=[uavreg, "fleet-sim"] + ros_args(FLEET_PARAMS),
                output="screen",
                condition=IfCondition(LaunchConfiguration("fleet")),
            ),
        ]
    )
