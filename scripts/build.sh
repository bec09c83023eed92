#!/usr/bin/env bash
# Installs the Debian packages (if missing) and builds the catkin workspace in build_ws/ (ignored
# by git) with the system Python, which is the one catkin_pkg is installed for.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="${GRASPLDM_WS:-$REPO/build_ws}"
JOBS="${GRASPLDM_JOBS:-$(nproc)}"

bash "$REPO/scripts/install_deps.sh"

export PATH="/usr/bin:$PATH"   # ROS tools must not pick up a pyenv python
mkdir -p "$WS/src"
if [ ! -e "$WS/src/graspldm_ros" ]; then ln -s "$REPO" "$WS/src/graspldm_ros"; fi

cd "$WS"
echo "[build] catkin_make in $WS (Release, -j$JOBS)"
catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCMAKE_BUILD_TYPE=Release \
  -DCATKIN_ENABLE_TESTING=ON -j"$JOBS" "$@"
