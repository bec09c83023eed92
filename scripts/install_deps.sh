#!/usr/bin/env bash
# Installs every Debian package graspldm_ros needs. Idempotent: it asks dpkg what is
# missing and runs `apt-get update` (once) and `apt-get install` only when something is.
set -euo pipefail

PACKAGES=(
  # build tools
  build-essential cmake pkg-config python3-catkin-pkg python3-empy catkin
  # ROS 1 from Debian (no /opt/ros here)
  ros-core-dev ros-base-dev python3-rostest python3-roslaunch python3-rosservice
  python3-rostopic python3-rosnode python3-rosbag python3-tf2-ros rosbash
  libtf2-ros-dev libtf2-eigen-dev libtf2-geometry-msgs-dev libtf2-sensor-msgs-dev tf2-tools
  libgeometry-msgs-dev libsensor-msgs-dev libvisualization-msgs-dev
  libimage-geometry-dev libimage-transport-dev libcv-bridge-dev libdepth-image-proc-dev
  libmessage-filters-dev libpcl-ros-dev libpcl-conversions-dev librosbag-dev
  ros-robot-state-publisher liburdf-dev rviz python3-sensor-msgs python3-geometry-msgs python3-std-msgs
  # maths, geometry, perception
  libeigen3-dev libpcl-dev libopencv-dev libyaml-cpp-dev
  # physics, collision, convex hulls, meshes, data
  libbullet-dev libbullet-extras-dev libfcl-dev libccd-dev liboctomap-dev liburdfdom-dev liburdfdom-headers-dev
  libqhull-dev libassimp-dev libhdf5-dev nlohmann-json3-dev
  # learning: libtorch on OpenBLAS (the reference BLAS is ~40x slower)
  libtorch-dev libopenblas0-pthread libopenblas-pthread-dev
  # the fused inference forward's matrix products (oneDNN sgemm; libtorch already uses the library)
  libdnnl-dev
  # tests, benchmarks, headless rviz and screenshots
  libgtest-dev libgmock-dev googletest libbenchmark-dev xvfb imagemagick
  # report figures (PNG through gnuplot's pngcairo terminal)
  gnuplot-nox
  # command-line parsing of the tools (header-only)
  libcli11-dev
  # the C++ layout check of the test run (scripts/check_format.sh)
  clang-format
  # the cluster scripts' test: a single-node Slurm on this machine (scripts/slurm/)
  slurm-wlm munge
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "[install_deps] all ${#PACKAGES[@]} Debian packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "[install_deps] installing ${#missing[@]} missing packages: ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "[install_deps] done"
