# Sourced by the scripts that run the ROS interoperability tests: the Python
# peers cyclonedds (the DDS under rmw_cyclonedds) and rosbags (an independent
# CDR and rosbag2 reader), from PyPI, in a virtual environment outside the
# clone (made by bringup/setup.sh --ros-py).
CYCLONEDDS_VERSION=11.0.1
ROSBAGS_VERSION=0.11.9
UAVREG_ROS_VENV=${UAVREG_ROS_VENV:-${XDG_CACHE_HOME:-$HOME/.cache}/uavreg/ros-py-cyclonedds$CYCLONEDDS_VERSION-rosbags$ROSBAGS_VERSION}
export UAVREG_ROS_PYTHON=$UAVREG_ROS_VENV/bin/python
