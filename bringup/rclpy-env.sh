# Sourced by the scripts and tests that run the rclpy peer: a real ROS 2
# Jazzy client (PyPI's ros-jazzy-* wheels: rclpy 7.1.6 on rmw_fastrtps_cpp,
# Fast DDS 2.14.5) in a virtual environment outside the clone, with
# uavreg_msgs' Python bindings built from this clone's msg/ by the rosidl
# generators of the same wheels (made by bringup/setup.sh --rclpy).
# UAVREG_RCLPY_PYTHON is a wrapper that runs that venv's python with the
# bindings on its paths and RMW_IMPLEMENTATION=rmw_fastrtps_cpp.
RCLPY_VERSION=7.1.6
UAVREG_RCLPY_VENV=${UAVREG_RCLPY_VENV:-${XDG_CACHE_HOME:-$HOME/.cache}/uavreg/rclpy-jazzy-$RCLPY_VERSION}
_uavreg_msg_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")/../msg" && pwd)
# The bindings are keyed by what msg/ holds, so clones with other messages
# never share them.
UAVREG_RCLPY_MSGS_KEY=$(cd "$_uavreg_msg_dir" && cat CMakeLists.txt package.xml msg/*.msg | sha256sum | cut -c1-16)
UAVREG_RCLPY_MSGS=$UAVREG_RCLPY_VENV/uavreg_msgs-$UAVREG_RCLPY_MSGS_KEY
export UAVREG_RCLPY_PYTHON=$UAVREG_RCLPY_MSGS/python
unset _uavreg_msg_dir
