#!/usr/bin/env bash
# The main job (docs/pick_pipeline.md): builds (installing the Debian packages when
# missing), then runs launch/sim_pick.launch headless with the shipped model: one round of a
# packed 5-object scene. Prints the executor's status lines and the outcome; exits 0 when at
# least one object was picked, 1 when none, 2 when the pipeline did not finish.
#   bash scripts/demo.sh [roslaunch args, e.g. rviz:=true seed:=3 scene_type:=pile]
# GRASPLDM_MODEL overrides the model directory (default models/<gripper>: gripper:=widowx runs
# models/widowx, not the Panda's model re-targeted; with method:=planar the planar network
# models/planar/ggcnn2_<gripper>, run by planar_grasp_node on a top-down camera); a model:= argument
# overrides both.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="${GRASPLDM_WS:-$REPO/build_ws}"
GRIPPER=panda
METHOD=ldm
for a in "$@"; do
  case "$a" in
    gripper:=*) GRIPPER="${a#gripper:=}" ;;
    model:=*) GRASPLDM_MODEL="${a#model:=}" ;;
    method:=planar) METHOD=planar ;;
  esac
done
if [ "$METHOD" = planar ]; then
  MODEL="${GRASPLDM_MODEL:-$REPO/models/planar/ggcnn2_$GRIPPER}"
  MODEL_FILE=config.yaml
else
  MODEL="${GRASPLDM_MODEL:-$REPO/models/$GRIPPER}"
  MODEL_FILE=model.yaml
fi
TIMEOUT="${GRASPLDM_DEMO_TIMEOUT:-1200}"
USER_MASTER_URI="${ROS_MASTER_URI:-}"   # env.sh sets a default; only the caller's own counts

bash "$REPO/scripts/build.sh"
source "$REPO/scripts/env.sh"

if [ "$METHOD" = planar ] && [ ! -f "$MODEL/$MODEL_FILE" ]; then
  echo "demo: no planar model at $MODEL (config.yaml + weights.pt; train_planar, docs/planar.md)" >&2
  exit 2
fi
if [ ! -f "$MODEL/$MODEL_FILE" ]; then
  cat >&2 <<MSG
demo: no trained model at $MODEL (model.yaml + weights.pt).
      Train it (docs/model.md), e.g.
        source scripts/env.sh
        generate_dataset --config config/tools/dataset_panda.yaml --out /tmp/ds_panda --jobs 2
        train --config config/tools/train_panda.yaml --data /tmp/ds_panda --out models/panda
      or point GRASPLDM_MODEL at a model directory.
MSG
  exit 2
fi

# roslaunch writes logs under ROS_HOME (default ~/.ros): use it when writable, else the workspace.
export ROS_HOME="${ROS_HOME:-${HOME:-/tmp}/.ros}"
if ! mkdir -p "$ROS_HOME" 2>/dev/null || [ ! -w "$ROS_HOME" ]; then
  export ROS_HOME="$WS/ros_home"
  mkdir -p "$ROS_HOME"
fi
export ROS_LOG_DIR="${ROS_LOG_DIR:-$ROS_HOME/log}"
mkdir -p "$ROS_LOG_DIR"

# roslaunch starts a master when none answers at ROS_MASTER_URI. Unless the caller set one, use
# 11311 or, when something already listens there, a free port: never join a stranger's master.
PORT_ARGS=()
if [ -n "$USER_MASTER_URI" ]; then
  export ROS_MASTER_URI="$USER_MASTER_URI"
else
  PORT="$(/usr/bin/python3 - <<'PY'
import socket
s = socket.socket()
try:
    s.bind(("", 11311)); port = 11311
except OSError:
    s.bind(("", 0)); port = s.getsockname()[1]
s.close(); print(port)
PY
)"
  export ROS_MASTER_URI="http://localhost:$PORT"
  PORT_ARGS=(-p "$PORT")
fi

ARGS=()
for a in "$@"; do
  case "$a" in model:=*) ;; *) ARGS+=("$a") ;; esac
done

LOG="$WS/demo.log"
echo "[demo] roslaunch graspldm_ros sim_pick.launch model:=$MODEL ${ARGS[*]} (master $ROS_MASTER_URI, full log $LOG)"
set +e
# SIGINT lets roslaunch stop its nodes cleanly if the time limit is hit.
timeout --signal=INT --kill-after=30 "$TIMEOUT" \
  roslaunch "${PORT_ARGS[@]}" graspldm_ros sim_pick.launch model:="$MODEL" \
    scene_type:=packed rounds:=1 "${ARGS[@]}" 2>&1 \
  | tee "$LOG" \
  | sed -un -e '/pick_executor: \|\[ERROR\]\|\[FATAL\]/{s/\x1b\[[0-9;]*m//g;s/^.*pick_executor: /  /;p}'
rc=${PIPESTATUS[0]}
set -e

outcome="$(sed -n 's/\x1b\[[0-9;]*m//g;s/^.*pick_executor: \(pick pipeline done: .*\)$/\1/p' "$LOG" | tail -n 1)"
if [ -z "$outcome" ]; then
  echo "demo: the pipeline did not finish (roslaunch exit $rc); last lines of $LOG:" >&2
  tail -n 20 "$LOG" >&2
  exit 2
fi
echo "[demo] $outcome"
picked="$(echo "$outcome" | sed -n 's/.*round(s), \([0-9]*\)\/.*/\1/p')"
[ "${picked:-0}" -gt 0 ]
