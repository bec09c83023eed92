# Sourced by the scripts: the built workspace's ROS environment with the system Python first.
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="${GRASPLDM_WS:-$REPO/build_ws}"
export PATH="/usr/bin:$PATH"
# The project's shared/ folder beside the repository (test data); tests' launch files read it.
if [ -z "${GRASPLDM_SHARED_DIR:-}" ] && [ -d "$REPO/../shared" ]; then
  GRASPLDM_SHARED_DIR="$(cd "$REPO/../shared" && pwd)"
  export GRASPLDM_SHARED_DIR
fi
# ROS 1 has no authentication: by default every node (and a roscore started from here) talks on
# the loopback interface only. Set ROS_IP / ROS_HOSTNAME yourself to run across machines
# (docs: docs/safety.md).
if [ -z "${ROS_IP:-}" ] && [ -z "${ROS_HOSTNAME:-}" ]; then
  export ROS_IP=127.0.0.1
fi
if [ -z "${ROS_MASTER_URI:-}" ]; then
  export ROS_MASTER_URI=http://127.0.0.1:11311
fi
# setup.bash reads unset variables; relax nounset while sourcing it.
set +u
# shellcheck disable=SC1091
source "$WS/devel/setup.bash"
set -u
# The package's tools (evaluate_acronym, generate_dataset, declutter, ...) by name, as the README
# writes them; `rosrun graspldm_ros TOOL` works as well.
export PATH="$WS/devel/lib/graspldm_ros:$PATH"
