#!/usr/bin/env bash
# Confidence-head ablations in the IGD spirit: the Panda model trained three ways that
# differ in ONE training key each, then judged by evaluate_generator (test split, physics) and by
# the declutter benchmark (packed + pile, dex noise).
#
#   focal   config/tools/train_panda.yaml as shipped: focal loss (α 0.5, γ 2), half failures per batch
#   bce     loss.classification_loss: bce
#   noneg   batch.success_fraction: 1.0 (no failed grasps in training: the confidence head never
#           sees a negative)
#
#   scripts/run_ablations.sh DATASET_DIR OUT_DIR [VAE_STEPS] [LDM_STEPS] [VARIANTS...]
#
# Each variant trains on one thread (train resumes after a kill); variants run one after the
# other unless ABLATION_PARALLEL=1. Results: OUT_DIR/<variant>/{model,eval,declutter} and
# OUT_DIR/ablations.md (+ .csv) with one row per variant.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${GRASPLDM_WS:-$REPO/build_ws}/devel/lib/graspldm_ros"
DATA="${1:?usage: run_ablations.sh DATASET_DIR OUT_DIR [VAE_STEPS] [LDM_STEPS] [VARIANTS...]}"
OUT="${2:?usage: run_ablations.sh DATASET_DIR OUT_DIR [VAE_STEPS] [LDM_STEPS] [VARIANTS...]}"
VAE_STEPS="${3:-1500}"
LDM_STEPS="${4:-2000}"
shift $(( $# < 4 ? $# : 4 ))
VARIANTS=("$@")
[ ${#VARIANTS[@]} -gt 0 ] || VARIANTS=(focal bce noneg)
ROUNDS="${ABLATION_ROUNDS:-10}"
SEEDS="${ABLATION_SEEDS:-3}"
mkdir -p "$OUT"

# The variant's training config: the shipped one with exactly one key changed.
make_config() {
  local variant="$1" dst="$2"
  case "$variant" in
    focal) cp "$REPO/config/tools/train_panda.yaml" "$dst" ;;
    bce) sed -E 's/^(  classification_loss:) *focal/\1 bce/' "$REPO/config/tools/train_panda.yaml" > "$dst" ;;
    noneg) sed -E 's/^(  success_fraction:) *[0-9.]+/\1 1.0/' "$REPO/config/tools/train_panda.yaml" > "$dst" ;;
    *) echo "unknown variant $variant (focal, bce, noneg)" >&2; return 2 ;;
  esac
  if cmp -s "$REPO/config/tools/train_panda.yaml" "$dst" && [ "$variant" != focal ]; then
    echo "run_ablations: the $variant edit did not apply to config/tools/train_panda.yaml" >&2
    return 1
  fi
}

run_variant() {
  local v="$1" dir="$OUT/$1"
  mkdir -p "$dir"
  make_config "$v" "$dir/train.yaml"
  if [ ! -f "$dir/model/weights.pt" ]; then
    local resume=()
    [ -d "$dir/model" ] && resume=(--resume)
    "$BIN/train" --config "$dir/train.yaml" --data "$DATA" --out "$dir/model" \
      --vae-steps "$VAE_STEPS" --ldm-steps "$LDM_STEPS" --threads 1 "${resume[@]}" > "$dir/train.log" 2>&1
  fi
  "$BIN/evaluate_generator" --model "$dir/model" --data "$DATA" --out "$dir/eval" --sampler ldm \
    --jobs 1 --threads 1 > "$dir/eval.log" 2>&1
  "$BIN/declutter" --method ldm --model "$dir/model" --label "$v" --scene packed,pile --noise dex \
    --rounds "$ROUNDS" --seeds "$SEEDS" --threads 1 --out "$dir/declutter" > "$dir/declutter.log" 2>&1
}

if [ "${ABLATION_PARALLEL:-0}" = 1 ]; then
  pids=()
  for v in "${VARIANTS[@]}"; do run_variant "$v" & pids+=($!); done
  for p in "${pids[@]}"; do wait "$p"; done
else
  for v in "${VARIANTS[@]}"; do run_variant "$v"; done
fi

python3 "$REPO/scripts/ablation_table.py" "$OUT" "${VARIANTS[@]}"
