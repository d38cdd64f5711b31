#!/usr/bin/env bash
# One-time set-up of a machine for uavreg; safe to run again (it only checks
# when everything is there).
#   bringup/setup.sh          the default build: the Rust toolchain with
#                             rustfmt and clippy
#   bringup/setup.sh --torch  also the trainer's libtorch: PyPI torch 2.13.0
#                             (the version tch 0.26 expects) in a virtual
#                             environment outside the clone, under the user's
#                             cache directory, shared by every clone and CI run
#   bringup/setup.sh --ros-py also the ROS interoperability tests' Python peers,
#                             PyPI cyclonedds and rosbags, in a second virtual
#                             environment there
#   bringup/setup.sh --fastdds also the Fast DDS peer's build tools: Debian's
#                             libfastrtps-dev (Fast DDS 2.9, the DDS under
#                             rmw_fastrtps), fastddsgen (C++ types from IDL)
#                             and g++, through apt (needs root)
#   bringup/setup.sh --security also what the `security` build needs: Debian's
#                             libssl-dev, pkg-config and openssl (apt, as root)
#   bringup/setup.sh --rclpy  also the rclpy peer: a real ROS 2 Jazzy client
#                             (PyPI's ros-jazzy-* wheels, pinned in
#                             peers/rclpy-requirements.txt) in a venv there,
#                             and uavreg_msgs' bindings built from msg/
#   bringup/setup.sh --gym    also Gymnasium (PyPI gymnasium 1.x), the peer
#                             the trainer's Pendulum-v1 is compared with
#   bringup/setup.sh --cleanrl also CleanRL's peer runs' Python packages
#                             (gymnasium 0.29.1, tyro, tensorboard) in the
#                             torch venv; implies --torch
# Flags combine: bringup/setup.sh --torch --ros-py --rclpy --fastdds --security --gym
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v cargo >/dev/null 2>&1; then
  echo "setup: cargo not found; install the Rust toolchain (rustup) first" >&2
  exit 1
fi
for component in rustfmt clippy; do
  sub=$component
  [ "$component" = rustfmt ] && sub=fmt
  if ! cargo "$sub" --version >/dev/null 2>&1; then
    if command -v rustup >/dev/null 2>&1; then
      rustup component add "$component"
    else
      echo "setup: cargo $sub is missing and rustup is not there to add it" >&2
      exit 1
    fi
  fi
done
want_torch=false
want_ros_py=false
want_rclpy=false
want_fastdds=false
want_security=false
want_gym=false
want_cleanrl=false
for arg in "$@"; do
  case $arg in
    --torch) want_torch=true ;;
    --ros-py) want_ros_py=true ;;
    --rclpy) want_rclpy=true ;;
    --fastdds) want_fastdds=true ;;
    --security) want_security=true ;;
    --gym) want_gym=true ;;
    --cleanrl) want_cleanrl=true; want_torch=true ;;
    *) echo "setup: unknown option $arg (expected --torch, --ros-py, --rclpy, --fastdds, --security, --gym, --cleanrl)" >&2; exit 2 ;;
  esac
done
if $want_torch; then
  # shellcheck source=torch-env.sh
  source "$here/torch-env.sh"
  venv=$UAVREG_TORCH_VENV
  have=$("$venv/bin/python" -c 'import torch; print(torch.__version__.split("+")[0])' 2>/dev/null || true)
  if [ "$have" != "$TORCH_VERSION" ]; then
    echo "setup: installing PyPI torch==$TORCH_VERSION into $venv (about 5 GB, once per machine)" >&2
    mkdir -p "$(dirname "$venv")"
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check "torch==$TORCH_VERSION"
    "$venv/bin/python" -c 'import torch; print("setup: torch", torch.__version__, "ready")' >&2
  fi
fi
if $want_cleanrl; then
  # CleanRL's single files (vendor/cleanrl) run on gymnasium 0.29's vector
  # API and numpy 1.x, beside the trainer's torch.
  venv=$UAVREG_TORCH_VENV
  if ! "$venv/bin/python" -c 'import gymnasium, tyro, torch.utils.tensorboard; assert gymnasium.__version__ == "0.29.1"' 2>/dev/null; then
    echo "setup: installing PyPI gymnasium==0.29.1 numpy==1.26.4 tyro==0.9.35 tensorboard==2.20.0 into $venv (once per machine)" >&2
    "$venv/bin/pip" install --quiet --disable-pip-version-check \
      "gymnasium==0.29.1" "numpy==1.26.4" "tyro==0.9.35" "tensorboard==2.20.0"
  fi
fi
if $want_gym; then
  # shellcheck source=gym-env.sh
  source "$here/gym-env.sh"
  venv=$UAVREG_GYM_VENV
  if ! "$venv/bin/python" -c 'import gymnasium, numpy' 2>/dev/null; then
    echo "setup: installing PyPI gymnasium==$GYMNASIUM_VERSION numpy==$GYM_NUMPY_VERSION into $venv (once per machine)" >&2
    mkdir -p "$(dirname "$venv")"
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check \
      "gymnasium==$GYMNASIUM_VERSION" "numpy==$GYM_NUMPY_VERSION"
  fi
fi
if $want_ros_py; then
  # shellcheck source=ros-py-env.sh
  source "$here/ros-py-env.sh"
  venv=$UAVREG_ROS_VENV
  if ! "$venv/bin/python" -c 'import cyclonedds.domain, rosbags.highlevel, catkin_pkg.package' 2>/dev/null; then
    echo "setup: installing PyPI cyclonedds==$CYCLONEDDS_VERSION rosbags==$ROSBAGS_VERSION catkin_pkg==$CATKIN_PKG_VERSION into $venv (once per machine)" >&2
    mkdir -p "$(dirname "$venv")"
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check \
      "cyclonedds==$CYCLONEDDS_VERSION" "rosbags==$ROSBAGS_VERSION" "catkin_pkg==$CATKIN_PKG_VERSION"
  fi
fi
if $want_rclpy; then
  # shellcheck source=rclpy-env.sh
  source "$here/rclpy-env.sh"
  venv=$UAVREG_RCLPY_VENV
  if ! "$venv/bin/python" -c 'import rclpy, catkin_pkg, rosidl_generator_py' 2>/dev/null; then
    if ! command -v python3.11 >/dev/null 2>&1; then
      echo "setup: the rclpy peer needs python3.11 (PyPI's ros-jazzy-* wheels are cp311 only)" >&2
      exit 1
    fi
    echo "setup: installing PyPI's ros-jazzy-rclpy==$RCLPY_VERSION and the rosidl generators into $venv (about 360 MB, once per machine)" >&2
    mkdir -p "$(dirname "$venv")"
    python3.11 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$here/peers/rclpy-requirements.txt"
  fi
  if ! [ -x "$UAVREG_RCLPY_PYTHON" ]; then
    bash "$here/peers/rclpy-msgs.sh" "$venv" "$UAVREG_RCLPY_MSGS"
  fi
fi
if $want_fastdds; then
  if ! { [ -e /usr/include/fastdds/dds/domain/DomainParticipant.hpp ] &&
    command -v fastddsgen >/dev/null 2>&1 && command -v g++ >/dev/null 2>&1; }; then
    if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
      echo "setup: the Fast DDS peer needs libfastrtps-dev, fastddsgen and g++ (apt-get install, as root)" >&2
      exit 1
    fi
    echo "setup: installing Debian's libfastrtps-dev, fastddsgen and g++ (once per machine)" >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      libfastrtps-dev fastddsgen g++ >/dev/null
  fi
fi
if $want_security; then
  if ! { [ -e /usr/include/openssl/ssl.h ] && command -v pkg-config >/dev/null 2>&1 &&
    command -v openssl >/dev/null 2>&1; }; then
    if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
      echo "setup: the security build needs libssl-dev, pkg-config and openssl (apt-get install, as root)" >&2
      exit 1
    fi
    echo "setup: installing Debian's libssl-dev, pkg-config and openssl (once per machine)" >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      libssl-dev pkg-config openssl >/dev/null
  fi
fi
