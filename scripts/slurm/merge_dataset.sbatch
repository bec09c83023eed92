#!/usr/bin/env bash
# The merge after every array task succeeded (submit_dataset.sh makes it depend on the array
# with afterok): $DATASET_OUT.shards/shard_* → $DATASET_OUT, the folder one run writes.
#SBATCH --job-name=graspldm_merge
#SBATCH --open-mode=append
set -euo pipefail
: "${GRASPLDM_REPO:?set by submit_dataset.sh}" "${DATASET_OUT:?}"
# shellcheck disable=SC1091
source "$GRASPLDM_REPO/scripts/env.sh"
exec merge_dataset --out "$DATASET_OUT" "$DATASET_OUT".shards/shard_*
