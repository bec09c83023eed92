#!/usr/bin/env bash
# End-to-end check of the cluster scripts on a real Slurm: starts a single-node cluster here
# (local_cluster.sh), labels config/tools/dataset_tiny.yaml as a 3-task array + merge job,
# labels it again in one process, and compares the two folders (merge_dataset --compare).
#
#   scripts/slurm/test_local_cluster.sh [WORK_DIR]     # exit 0: same data
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
work=${1:-$(mktemp -d /tmp/graspldm_slurm_XXXXXX)}
mkdir -p "$work"
work=$(cd "$work" && pwd)
cluster="$work/cluster"
trap '"$repo/scripts/slurm/local_cluster.sh" stop "$cluster" || true' EXIT
eval "$("$repo/scripts/slurm/local_cluster.sh" start "$cluster")"
# shellcheck disable=SC1091
source "$repo/scripts/env.sh"
config="$repo/config/tools/dataset_tiny.yaml"
rm -rf "$work/sharded" "$work/sharded.shards" "$work/one"

start=$(date +%s)
status=0
timeout 600 "$repo/scripts/slurm/submit_dataset.sh" --config "$config" --out "$work/sharded" \
  --shards 3 --cpus 1 --wait || status=$?
echo "slurm: array + merge took $(( $(date +%s) - start )) s (exit $status)"
if [ "$status" -ne 0 ]; then
  tail -n 20 "$work"/sharded.shards/logs/*.log "$cluster"/log/*.log >&2 || true
  exit 1
fi
generate_dataset --config "$config" --out "$work/one" --jobs 1 2> "$work/one.log"
merge_dataset --compare "$work/sharded" "$work/one"
