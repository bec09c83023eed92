#!/usr/bin/env bash
# Builds everything (scripts/build.sh), runs every gtest and rostest of the package and prints
# the closing line "N passed, N failed[, N skipped]" counted from the JUnit files; the install
# space check (scripts/test_install.sh) and the format check (scripts/check_format.sh) are
# counted with them. CI=true builds with -Werror.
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

# CI (.ci/run sets CI=true) treats every compiler warning as an error.
WERROR=OFF
if [ "${CI:-}" = true ]; then WERROR=ON; fi
bash "$REPO/scripts/build.sh" -DGRASPLDM_WARNINGS_AS_ERRORS="$WERROR"
source "$REPO/scripts/env.sh"

# Caches that outlive a run (convex decompositions) go to a folder of this run, not to ~/.cache.
if [ -z "${GRASPLDM_CACHE_DIR:-}" ]; then
  GRASPLDM_CACHE_DIR="$WS/test_cache"
  rm -rf "$GRASPLDM_CACHE_DIR"
  export GRASPLDM_CACHE_DIR
fi
RESULTS="$WS/build/test_results"
rm -rf "$RESULTS"
cd "$WS"
# run_tests returns 0 even when tests fail; the JUnit files are the verdict.
catkin_make run_tests -j"$JOBS" || echo "[test] catkin_make run_tests exited $?"
# After the others: it reconfigures the build for its temporary install prefix.
bash "$REPO/scripts/test_install.sh" --junit "$RESULTS/graspldm_ros/install_space.xml" ||
  echo "[test] scripts/test_install.sh failed"
# Every tracked C++ file against .clang-format, counted as one test.
GRASPLDM_FORMAT_JUNIT="$RESULTS/graspldm_ros/format.xml" bash "$REPO/scripts/check_format.sh" ||
  echo "[test] scripts/check_format.sh failed"
/usr/bin/python3 "$REPO/scripts/junit_summary.py" "$RESULTS"
