#!/usr/bin/env bash
# The main job. Until the simulated pick pipeline lands, it loads both gripper models and the
# shared ACRONYM example through the core libraries and prints what they contain.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="${GRASPLDM_WS:-$REPO/build_ws}"
SHARED="${GRASPLDM_SHARED_DIR:-$(cd "$REPO/.." && pwd)/shared}"

bash "$REPO/scripts/build.sh"
source "$REPO/scripts/env.sh"

ACRONYM_DIR="$SHARED/data/acronym"
shopt -s nullglob
files=("$ACRONYM_DIR"/*.h5)
if [ ${#files[@]} -eq 0 ]; then
  echo "demo: no ACRONYM .h5 file in $ACRONYM_DIR (set GRASPLDM_SHARED_DIR to the shared folder)" >&2
  exit 1
fi
"$WS/devel/lib/graspldm_ros/inspect_assets" --urdf-dir "$REPO/urdf" \
  --acronym "${files[0]}" --mesh-root "$ACRONYM_DIR"
