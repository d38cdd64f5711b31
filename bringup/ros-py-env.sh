# Sourced by the scripts that run the ROS interoperability tests: the Python
# peers cyclonedds (the DDS under rmw_cyclonedds) and rosbags (an independent
# CDR and rosbag2 reader) and catkin_pkg (colcon's package.xml parser), from PyPI, in a virtual environment outside the
# clone (made by bringup/setup.sh --ros-py).
CYCLONEDDS_VERSION=11.0.1
ROSBAGS_VERSION=0.11.9
# catkin_pkg parses msg/package.xml as colcon does.
CATKIN_PKG_VERSION=1.1.1
UAVREG_ROS_VENV=${UAVREG_ROS_VENV:-${XDG_CACHE_HOME:-$HOME/.cache}/uavreg/ros-py-cyclonedds$CYCLONEDDS_VERSION-rosbags$ROSBAGS_VERSION}
export UAVREG_ROS_PYTHON=$UAVREG_ROS_VENV/bin/python
