# Sourced by the scripts: the built workspace's ROS environment with the system Python first.
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="${GRASPLDM_WS:-$REPO/build_ws}"
export PATH="/usr/bin:$PATH"
# setup.bash reads unset variables; relax nounset while sourcing it.
set +u
# shellcheck disable=SC1091
source "$WS/devel/setup.bash"
set -u
