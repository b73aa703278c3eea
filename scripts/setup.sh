#!/usr/bin/env bash
# Installs what building and testing ferrobase needs on a fresh Debian 12 machine that has only the
# Rust toolchain, and nothing that is already there. Safe to run again.
set -euo pipefail

# Debian packages the build and the tests need: Debian's ROS 1 (ros_comm 1.15) for the interop tests
# against real peers (roscore, rospy, rostopic, rosservice, rosparam, roslaunch, actionlib, tf2,
# the message packages and `rosmsg` for the md5 check; dynamic_reconfigure's client; rosbag; actionlib's genaction.py, genmsg and genpy to
# generate ferrobase_msgs' Python classes at test time).
PACKAGES=(ros-core python3-rospy python3-rosmaster python3-rostopic python3-rosservice python3-rosparam
  python3-roslaunch python3-rosmsg python3-actionlib python3-tf2-ros python3-tf2-msgs ros-move-base-msgs
  python3-move-base-msgs python3-std-srvs python3-nav-msgs python3-sensor-msgs python3-geometry-msgs
  python3-map-msgs ros-map-msgs ros-nav-msgs ros-sensor-msgs ros-geometry-msgs ros-std-srvs ros-tf2-msgs
  ros-actionlib-msgs python3-actionlib-msgs
  # simulated time (/clock), dynamic_reconfigure's messages and Python client, rosbag
  ros-rosgraph-msgs python3-rosgraph-msgs python3-dynamic-reconfigure libdynamic-reconfigure-config-init-mutex-dev
  python3-rosbag python3-visualization-msgs ros-visualization-msgs
  # ferrobase_msgs for rospy clients and the md5 cross-check: genaction.py, genmsg, genpy
  libactionlib-msgs-dev python3-genmsg python3-genpy)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${missing[*]}" >&2
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi

command -v cargo >/dev/null || { echo "setup: cargo is not on PATH; install the Rust toolchain first" >&2; exit 1; }
rustup component list --installed 2>/dev/null | grep -q '^clippy' || rustup component add clippy rustfmt >/dev/null 2>&1 || true

# Vision data for MACK (weights, evaluation photos, ImageNet class names), checksummed.
"$(dirname "$0")/fetch_vision.sh"
