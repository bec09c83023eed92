#!/usr/bin/env bash
# One array task = one shard of a dataset: task k of an array 0..N-1 labels the objects of shard
# k/N into $DATASET_OUT.shards/shard_k. Submitted by submit_dataset.sh (which sets the
# variables below). A task that is preempted and requeued starts again and skips the objects it
# had finished (generate_dataset resumes from the files it finds).
#SBATCH --job-name=graspldm_dataset
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
: "${GRASPLDM_REPO:?set by submit_dataset.sh}" "${DATASET_CONFIG:?}" "${DATASET_OUT:?}"
# shellcheck disable=SC1091
source "$GRASPLDM_REPO/scripts/env.sh"
# shellcheck disable=SC2086  # DATASET_ARGS holds further options, split on purpose
exec generate_dataset --config "$DATASET_CONFIG" \
  --out "$DATASET_OUT.shards/shard_$SLURM_ARRAY_TASK_ID" --shard slurm \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --no-stats ${DATASET_ARGS:-}
