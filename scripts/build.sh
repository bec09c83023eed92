#!/usr/bin/env bash
# Installs the Debian packages (if missing) and builds the catkin workspace in build_ws/ (ignored
# by git) with the system Python, which is the one catkin_pkg is installed for.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="${GRASPLDM_WS:-$REPO/build_ws}"
JOBS="${GRASPLDM_JOBS:-$(nproc)}"
# Several shells may share one workspace: catkin_make must never run twice in it at once.
if [ -z "${GRASPLDM_BUILD_LOCK_HELD:-}" ] && command -v flock >/dev/null; then
  mkdir -p "$WS"
  export GRASPLDM_BUILD_LOCK_HELD=1
  exec flock "$WS/.build.lock" bash "${BASH_SOURCE[0]}" "$@"
fi

bash "$REPO/scripts/install_deps.sh"

export PATH="/usr/bin:$PATH"   # ROS tools must not pick up a pyenv python
# The package folder in the workspace is a real folder of links to the repository's entries
# (not one link to the repository): a link to the root would contain build_ws itself, and
# roslaunch's file lookup walks into that loop. Relinking every time picks up new entries.
PKG="$WS/src/graspldm_ros"
mkdir -p "$WS/src"
if [ -L "$PKG" ]; then rm "$PKG"; fi
mkdir -p "$PKG"
find "$PKG" -maxdepth 1 -type l -delete
for entry in "$REPO"/*; do
  name="$(basename "$entry")"
  if [ "$entry" -ef "$WS" ]; then continue; fi
  ln -s "$entry" "$PKG/$name"
done

cd "$WS"
echo "[build] catkin_make in $WS (Release, -j$JOBS)"
catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCMAKE_BUILD_TYPE=Release \
  -DCATKIN_ENABLE_TESTING=ON -j"$JOBS" "$@"
