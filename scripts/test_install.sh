#!/usr/bin/env bash
# Installs the package into a temporary prefix (catkin_make install, reusing build_ws/build: only
# the install step runs) and checks it works from there alone: in an environment that sources
# only <prefix>/setup.bash, roslaunch graspldm_ros generator.launch answers one GenerateGrasps
# call with grasps, and installed tools find their package files (URDFs, configs).
#
#   bash scripts/test_install.sh [--junit FILE.xml] [--keep]
#
# --junit writes one test case per step (scripts/run_tests.sh counts them); --keep leaves the
# prefix for a look. Exits non-zero when a step fails.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="${GRASPLDM_WS:-$REPO/build_ws}"
JOBS="${GRASPLDM_JOBS:-$(nproc)}"
if [ -z "${GRASPLDM_BUILD_LOCK_HELD:-}" ] && command -v flock >/dev/null; then
  mkdir -p "$WS"
  export GRASPLDM_BUILD_LOCK_HELD=1
  exec flock "$WS/.build.lock" bash "${BASH_SOURCE[0]}" "$@"
fi

JUNIT="" KEEP=0
while [ $# -gt 0 ]; do
  case "$1" in
    --junit) JUNIT="$2"; shift 2 ;;
    --keep) KEEP=1; shift ;;
    *) echo "usage: test_install.sh [--junit FILE.xml] [--keep]" >&2; exit 2 ;;
  esac
done
if [ ! -f "$WS/build/Makefile" ]; then
  echo "test_install: no build in $WS (run scripts/build.sh first)" >&2
  exit 2
fi

PREFIX="$(mktemp -d /tmp/graspldm_install.XXXXXX)"
WORK="$(mktemp -d /tmp/graspldm_install_work.XXXXXX)"
PORT="${GRASPLDM_INSTALL_TEST_PORT:-$((11500 + RANDOM % 100))}"
LAUNCH_PID=""
cleanup() {
  if [ -n "$LAUNCH_PID" ]; then stop_launch; fi
  rm -rf "$WORK"
  if [ "$KEEP" = 1 ]; then echo "test_install: prefix kept in $PREFIX"; else rm -rf "$PREFIX"; fi
}
trap cleanup EXIT

declare -a NAMES=() RESULTS=() TIMES=()
FAILED=0
# step NAME COMMAND...: runs it, logs to $WORK/NAME.log, records pass / fail and the time.
step() {
  local name="$1"; shift
  local start=$SECONDS status=0
  echo "[install-test] $name"
  "$@" >"$WORK/$name.log" 2>&1 || status=$?
  NAMES+=("$name"); TIMES+=("$((SECONDS - start))")
  if [ "$status" = 0 ]; then
    RESULTS+=("")
  else
    FAILED=1
    RESULTS+=("exit $status: $(tail -n 5 "$WORK/$name.log" | tr -d '\000-\010\013\014\016-\037')")
    echo "[install-test] $name FAILED (exit $status); last lines:" >&2
    tail -n 20 "$WORK/$name.log" >&2
  fi
  return 0
}

# The same arguments as scripts/build.sh, so that only the install prefix differs; without a
# sourced workspace (scripts/run_tests.sh has devel/ sourced), which the install space would
# otherwise chain to.
install_package() {
  cd "$WS"
  env -u CMAKE_PREFIX_PATH -u ROS_PACKAGE_PATH -u PYTHONPATH -u LD_LIBRARY_PATH -u PKG_CONFIG_PATH \
    PATH="/usr/bin:$PATH" catkin_make install -DPYTHON_EXECUTABLE=/usr/bin/python3 \
    -DCMAKE_BUILD_TYPE=Release -DCATKIN_ENABLE_TESTING=ON -DCMAKE_INSTALL_PREFIX="$PREFIX" -j"$JOBS"
  test -f "$PREFIX/setup.bash"
}

# Runs a command in an environment with nothing but the install space: no devel/, no source tree
# on ROS_PACKAGE_PATH, no GRASPLDM_* variables.
in_install_space() {
  env -i HOME="$WORK" PATH="/usr/bin:/bin" LANG=C.UTF-8 ROS_HOME="$WORK/ros" \
    ROS_IP=127.0.0.1 ROS_MASTER_URI="http://127.0.0.1:$PORT" PORT="$PORT" PREFIX="$PREFIX" WORK="$WORK" \
    bash --noprofile --norc -c "set +u; source '$PREFIX/setup.bash'; set -euo pipefail; $1"
}

package_found_in_prefix() {
  in_install_space '
    share="$(rospack find graspldm_ros)"
    echo "rospack: $share"
    test "$share" = "$PREFIX/share/graspldm_ros"
    for f in launch/generator.launch config/nodes/generator.yaml config/tools/declutter.yaml \
             config/rviz/pipeline.rviz urdf/panda_hand.urdf models/panda/model.yaml \
             models/panda/weights.pt models/widowx/model.yaml; do
      test -f "$share/$f" || { echo "missing $share/$f"; exit 1; }
    done
    # Torch types are internal: no installed header includes torch.
    if grep -rl "include <torch" "$PREFIX/include/graspldm_ros"; then exit 1; fi
    test -f "$PREFIX/include/graspldm_ros/model/grasp_ldm.h"'
}

# roslaunch runs as the child of the background subshell $LAUNCH_PID. SIGTERM, not SIGINT:
# background jobs of a script start with SIGINT ignored, and roslaunch keeps it so.
stop_launch() {
  pkill -TERM -P "$LAUNCH_PID" 2>/dev/null || true
  for _ in $(seq 1 30); do kill -0 "$LAUNCH_PID" 2>/dev/null || break; sleep 0.5; done
  pkill -KILL -P "$LAUNCH_PID" 2>/dev/null || true
  wait "$LAUNCH_PID" 2>/dev/null || true
  LAUNCH_PID=""
}

generator_service_call() {
  in_install_space 'roslaunch -p "$PORT" graspldm_ros generator.launch' >"$WORK/roslaunch.log" 2>&1 &
  LAUNCH_PID=$!
  in_install_space "python3 '$REPO/scripts/install_smoke_client.py' /generator/generate_grasps"
  local status=$?
  stop_launch
  return $status
}

installed_tools() {
  in_install_space '
    bin="$PREFIX/lib/graspldm_ros"
    share="$(rospack find graspldm_ros)"
    for tool in declutter generate_dataset evaluate_acronym evaluate_generator object_library_tool \
                inspect_assets plot_csv sample_grasps train train_critic generator_node \
                perception_node sim_world_node evaluator_node pick_executor_node; do
      test -x "$bin/$tool" || { echo "missing $bin/$tool"; exit 1; }
    done
    # declutter reads its default config before it parses --help: the default it prints must be
    # the file in the installed share directory.
    out="$("$bin/declutter" --help 2>&1)"
    echo "$out"
    grep -qF "(default: $share/config/tools/declutter.yaml)" <<<"$out"
    # The gripper URDF and trial protocol named in the config resolve against the installed
    # share directory, found through rospack.
    "$bin/generate_dataset" --config "$share/config/tools/dataset_tiny.yaml" --out "$WORK/dataset" \
      --limit 1 --no-stats
    ls "$WORK/dataset"
    "$bin/sample_grasps" --help'
}

step install_into_prefix install_package
if [ "$FAILED" = 0 ]; then
  step package_found_in_prefix package_found_in_prefix
  step generator_launch_service_call generator_service_call
  step installed_tools installed_tools
fi

if [ -n "$JUNIT" ]; then
  mkdir -p "$(dirname "$JUNIT")"
  {
    failures=0
    for r in "${RESULTS[@]}"; do [ -n "$r" ] && failures=$((failures + 1)); done
    echo '<?xml version="1.0" encoding="UTF-8"?>'
    echo "<testsuite name=\"install_space\" tests=\"${#NAMES[@]}\" failures=\"$failures\" errors=\"0\">"
    for i in "${!NAMES[@]}"; do
      echo -n "  <testcase classname=\"install_space\" name=\"${NAMES[$i]}\" time=\"${TIMES[$i]}\""
      if [ -n "${RESULTS[$i]}" ]; then
        msg="$(printf '%s' "${RESULTS[$i]}" | sed 's/&/\&amp;/g; s/</\&lt;/g; s/>/\&gt;/g; s/"/\&quot;/g')"
        echo "><failure message=\"$msg\"/></testcase>"
      else
        echo "/>"
      fi
    done
    echo "</testsuite>"
  } >"$JUNIT"
fi
if [ "$FAILED" = 0 ]; then echo "[install-test] passed"; else echo "[install-test] FAILED"; fi
exit "$FAILED"
