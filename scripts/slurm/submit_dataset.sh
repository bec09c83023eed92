#!/usr/bin/env bash
# Labels a dataset on a Slurm cluster: an array job of N shards, then a merge job that runs when
# all of them succeeded. The output folder must be on a file system every node sees, and the
# built workspace too (this checkout's build_ws, or GRASPLDM_WS).
#
#   scripts/slurm/submit_dataset.sh --config FILE --out DIR --shards N [--cpus C] [--wait] [-- ARGS]
#
# ARGS go to generate_dataset (e.g. --object-root DIR). Partition, time limit, account, ...: the
# usual SBATCH_PARTITION, SBATCH_TIMELIMIT, SBATCH_ACCOUNT environment variables. Prints the two
# job ids; with --wait it returns when the merge has finished, with its exit status.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
config="" out="" shards="" cpus=1 wait=false extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --config) config=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --shards) shards=$2; shift 2 ;;
    --cpus) cpus=$2; shift 2 ;;
    --wait) wait=true; shift ;;
    --) shift; extra=("$@"); break ;;
    *) echo "$0: unknown option '$1'" >&2; exit 2 ;;
  esac
done
if [ -z "$config" ] || [ -z "$out" ] || [ -z "$shards" ]; then
  sed -n '2,12p' "$0" >&2
  exit 2
fi
[[ "$shards" =~ ^[1-9][0-9]*$ ]] || { echo "$0: --shards must be a positive number" >&2; exit 2; }
config=$(cd "$(dirname "$config")" && pwd)/$(basename "$config")
mkdir -p "$out" "$out.shards/logs"
out=$(cd "$out" && pwd)
export GRASPLDM_REPO="$repo" DATASET_CONFIG="$config" DATASET_OUT="$out" DATASET_ARGS="${extra[*]:-}"
array=$(sbatch --parsable --export=ALL --array="0-$((shards - 1))" --cpus-per-task="$cpus" \
  --output="$out.shards/logs/shard_%a.log" "$repo/scripts/slurm/generate_dataset.sbatch")
array=${array%%;*}
merge_args=(--parsable --export=ALL --dependency="afterok:$array" --kill-on-invalid-dep=yes
  --output="$out.shards/logs/merge.log")
$wait && merge_args+=(--wait)
echo "array job $array: $shards shards of $config -> $out.shards"
if $wait; then
  status=0
  sbatch "${merge_args[@]}" "$repo/scripts/slurm/merge_dataset.sbatch" > /dev/null || status=$?
  echo "merge finished (exit $status) -> $out"
  exit "$status"
fi
merge=$(sbatch "${merge_args[@]}" "$repo/scripts/slurm/merge_dataset.sbatch")
echo "merge job ${merge%%;*} (after the array succeeds) -> $out"
