#!/usr/bin/env bash
# Builds the Fast DDS peer of the ROS interoperability tests
# (tests/fastdds/fastdds_peer.cpp: a ROS 2 peer on Fast DDS 2.9, the DDS
# under rmw_fastrtps) into target/fastdds-peer/, once: fastddsgen makes the
# C++ types of tests/fastdds/ros_msgs.idl, g++ links them with Debian's
# libfastrtps. Prints the binary's path.
set -euo pipefail
cd "$(dirname "$0")/.."
bash bringup/setup.sh --fastdds
src=tests/fastdds
out=target/fastdds-peer
bin=$out/fastdds_peer
mkdir -p "$out"
# One build at a time (parallel tests may ask together).
exec 9>"$out/.lock"
flock 9
if [ -x "$bin" ] && [ "$bin" -nt "$src/fastdds_peer.cpp" ] && [ "$bin" -nt "$src/ros_msgs.idl" ]; then
  echo "$PWD/$bin"
  exit 0
fi
mkdir -p "$out/gen"
cp "$src/ros_msgs.idl" "$out/gen/"
(cd "$out/gen" && fastddsgen -replace -d . ros_msgs.idl >/dev/null)
g++ -std=c++14 -O1 -w -I"$out/gen" -o "$bin.tmp" \
  "$src/fastdds_peer.cpp" "$out/gen/ros_msgs.cxx" "$out/gen/ros_msgsPubSubTypes.cxx" \
  -lfastrtps -lfastcdr -lpthread
mv "$bin.tmp" "$bin"
echo "$PWD/$bin"
