#!/usr/bin/env bash
# rclpy-msgs.sh VENV OUT: builds uavreg_msgs' Python bindings from msg/ with
# the rosidl and ament_cmake generators installed in VENV (PyPI's ros-jazzy-*
# wheels, bringup/setup.sh --rclpy), installs them into OUT, and writes
# OUT/python, the interpreter wrapper the rclpy peer runs under. About 45 s.
set -euo pipefail
venv=$(realpath "$1")
out=$2
msg=$(cd "$(dirname "$0")/../../msg" && pwd)
py=$venv/bin/python
# The wheels' exported CMake files name the include paths of the machine
# that built them (/opt/python/cp311-cp311/...): point them at this venv's
# Python and numpy headers.
py_inc=$("$py" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
np_inc=$("$py" -c 'import numpy; print(numpy.get_include())')
grep -rl --include='*.cmake' /opt/python/cp311-cp311 "$venv/share" 2>/dev/null |
  while read -r f; do
    sed -i -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include#$np_inc#g" \
      -e "s#/opt/python/cp311-cp311/include/python3.11#$py_inc#g" "$f"
  done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export AMENT_PREFIX_PATH=$venv CMAKE_PREFIX_PATH=$venv PATH=$venv/bin:$PATH
if ! { cmake -S "$msg" -B "$tmp/build" -DCMAKE_INSTALL_PREFIX="$tmp/install" \
  -DPython3_EXECUTABLE="$py" -DBUILD_TESTING=OFF &&
  cmake --build "$tmp/build" -j2 && cmake --install "$tmp/build"; } >"$tmp/log" 2>&1; then
  tail -30 "$tmp/log" >&2
  echo "rclpy-msgs: building uavreg_msgs' bindings from $msg failed (above)" >&2
  exit 1
fi
# rosidl's type descriptions (with their RIHS01 hashes), kept for the tests
# that compare ours with them.
mkdir -p "$tmp/install/share/uavreg_msgs/type_description"
cp "$tmp/build/rosidl_generator_type_description/uavreg_msgs/msg/"*.json "$tmp/install/share/uavreg_msgs/type_description/"
pkg=$(cd "$tmp/install" && find . -type d -name uavreg_msgs -path '*-packages/*' | head -1)
rel=$(dirname "${pkg#./}")
cat >"$tmp/install/python" <<WRAP
#!/usr/bin/env bash
# The rclpy peer's interpreter: $venv's python with uavreg_msgs' bindings.
here=\$(cd "\$(dirname "\$0")" && pwd)
export AMENT_PREFIX_PATH=\$here:$venv\${AMENT_PREFIX_PATH:+:\$AMENT_PREFIX_PATH}
export LD_LIBRARY_PATH=\$here/lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}
export PYTHONPATH=\$here/$rel\${PYTHONPATH:+:\$PYTHONPATH}
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
exec "$py" "\$@"
WRAP
chmod +x "$tmp/install/python"
"$tmp/install/python" -c 'import rclpy, uavreg_msgs.msg; uavreg_msgs.msg.MoveCommand()' >&2
rm -rf "$out"
mkdir -p "$(dirname "$out")"
mv "$tmp/install" "$out"
echo "rclpy-msgs: uavreg_msgs' bindings ready in $out" >&2
