#!/usr/bin/env bash
# Reproduces models/segnet-lite.pt: renders the training plants with the simulator,
# gathers their views, panicle masks and plant silhouettes into one folder, and trains
# segnet-lite with the project's own `panicle3d train`. Same commands and seeds -> same
# model (on the same libtorch build and thread count).
#
# Scale: plants are rendered at 1500x1000, i.e. 6000x4000 views decoded at 1/4 (the
# simulator keeps the paper's 18 mm lens on a 22.3 mm sensor at every resolution), so
# `panicle3d segment` on 6000x4000 views picks reduction 4 automatically.
# Held-out evaluation (models/README.md) uses seeds 901-904, never used here.
#
# usage: scripts/train-model.sh [build dir (default build/release)] [work dir (default /tmp/panicle3d-train-model)]
#        [epochs (default: the shipped model's)]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
work=${2:-/tmp/panicle3d-train-model}
epochs=${3:-30}
cli="$build/panicle3d"
[ -x "$cli" ] || { echo "train-model: $cli not found; run scripts/build.sh release first" >&2; exit 1; }
rm -rf "$work/set"
mkdir -p "$work/set/images" "$work/set/labels" "$work/set/silhouettes"

# 96 training plants: seeds 101-148 flowering, 201-248 mature, 5 views each (72 degrees
# apart): many plants with few views each give more variety per epoch than the reverse.
for stage in flowering mature; do
  first=$([ "$stage" = flowering ] && echo 101 || echo 201)
  for seed in $(seq "$first" $((first + 47))); do
    name=${stage:0:1}$seed
    if [ ! -d "$work/plants/$name" ]; then
      "$cli" -q simulate --out "$work/plants/$name" --views 5 --width 1500 --height 1000 --seed "$seed" \
        --stage "$stage" --no-truth-voxels
    fi
    for image in "$work/plants/$name"/images/view_*.jpg; do
      stem=$(basename "$image" .jpg)
      ln -sf "$(realpath "$image")" "$work/set/images/${name}_$stem.jpg"
      ln -sf "$(realpath "$work/plants/$name/masks/panicle/$stem.png")" "$work/set/labels/${name}_$stem.png"
      ln -sf "$(realpath "$work/plants/$name/masks/silhouette/$stem.png")" "$work/set/silhouettes/${name}_$stem.png"
    done
  done
done

# The loss counts plant pixels only (--silhouettes): inference masks its output with the
# silhouette, so the black booth, most of every tile, would only dilute the gradient.
# Unweighted classes: as good as median-frequency weights on the held-out plants and in 3D
# (a 24-plant comparison, models/README.md).
TRAIN_ARGS=(--arch segnet-lite --epochs "$epochs" --lr 0.02 --lr-schedule poly --momentum 0.9 --batch 4
            --val-fraction 0.1 --class-weighting none --augment --seed 7 --threads 2)
"$cli" train --images "$work/set/images" --labels "$work/set/labels" --silhouettes "$work/set/silhouettes" \
  --out models/segnet-lite.pt "${TRAIN_ARGS[@]}"
rm -f models/segnet-lite.pt.ckpt
