#!/usr/bin/env bash
# Re-creates test/data/packed_seed1.bag, the bag of the bag regression rostest
# (test/launch/bag_regression.test): sim_world_node with the packed scene, seed 1, 5 objects, no
# depth noise at 2 Hz, recorded for 2.6 s (4-5 frames) with bz2 compression:
#   /depth/image_raw (32FC1), /depth/camera_info, /instance_mask (32SC1: the ground truth of which
#   pixel shows which object), /tf (world -> object_<id>), /tf_static (world -> table, camera).
# The scene is static once settled, so a few frames suffice; the mask makes the bag its own ground
# truth (no separate YAML). Runs its own master on a private port, so it never disturbs another
# ROS graph.
#
#   scripts/record_test_bag.sh [output.bag]      (default test/data/packed_seed1.bag)
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${1:-$REPO/test/data/packed_seed1.bag}"
source "$REPO/scripts/env.sh"
PORT="${GRASPLDM_RECORD_PORT:-11397}"
export ROS_MASTER_URI="http://localhost:$PORT"
export ROS_HOME="${ROS_HOME:-$(mktemp -d)}"

pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT

roscore -p "$PORT" >/dev/null 2>&1 &
pids+=($!)
until rostopic list >/dev/null 2>&1; do sleep 0.2; done
# 2 Hz: rosbag record's subscriptions come up one by one; a slow rate keeps the first recorded
# messages of every topic from the same frames.
roslaunch -p "$PORT" graspldm_ros sim_world.launch scene_type:=packed seed:=1 num_objects:=5 \
  depth_noise:=none rate:=2.0 >/dev/null 2>&1 &
pids+=($!)
until rostopic list 2>/dev/null | grep -q '^/depth/image_raw$'; do sleep 0.2; done
mkdir -p "$(dirname "$OUT")"
rm -f "$OUT"
timeout 60 rosbag record --bz2 --duration=2.6 -O "$OUT" /depth/image_raw /depth/camera_info /instance_mask /tf /tf_static
rosbag info "$OUT"
