#!/usr/bin/env bash
# Reproduces models/segnet-lite.pt: renders the training plants with the simulator,
# gathers their views and panicle masks into one folder, and trains segnet-lite with the
# project's own `panicle3d train`. Same commands and seeds -> same model (on the same
# libtorch build and thread count).
#
# Scale: plants are rendered at 1500x1000, i.e. 6000x4000 views decoded at 1/4 (the
# simulator keeps the paper's 18 mm lens on a 22.3 mm sensor at every resolution), so
# `panicle3d segment` on 6000x4000 views picks reduction 4 automatically.
#
# usage: scripts/train-model.sh [build dir (default build/release)] [work dir (default /tmp/panicle3d-train-model)]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
work=${2:-/tmp/panicle3d-train-model}
cli="$build/panicle3d"
[ -x "$cli" ] || { echo "train-model: $cli not found; run scripts/build.sh release first" >&2; exit 1; }
mkdir -p "$work/set/images" "$work/set/labels"

# Training plants: seeds 101-104 flowering, 111-114 mature (held-out evaluation uses 901/902).
plants=(f101:101:flowering f102:102:flowering f103:103:flowering f104:104:flowering
        m111:111:mature m112:112:mature m113:113:mature m114:114:mature)
for entry in "${plants[@]}"; do
  IFS=: read -r name seed stage <<<"$entry"
  if [ ! -d "$work/plants/$name" ]; then
    "$cli" -q simulate --out "$work/plants/$name" --views 10 --width 1500 --height 1000 --seed "$seed" \
      --stage "$stage" --no-truth-voxels
  fi
  # Four of the ten views (0, 3, 6, 9: about 108 degrees apart) keep an epoch affordable on 2 shared cores.
  for image in "$work/plants/$name"/images/view_00[0369].jpg; do
    stem=$(basename "$image" .jpg)
    ln -sf "$(realpath "$image")" "$work/set/images/${name}_$stem.jpg"
    ln -sf "$(realpath "$work/plants/$name/masks/panicle/$stem.png")" "$work/set/labels/${name}_$stem.png"
  done
done

TRAIN_ARGS=(--arch segnet-lite --epochs 10 --lr 0.02 --momentum 0.9 --batch 4 --val-fraction 0.1
            --background-tiles 0.1 --class-weighting median-frequency --augment --seed 7 --threads 2)
nice -n 10 "$cli" train --images "$work/set/images" --labels "$work/set/labels" --out models/segnet-lite.pt "${TRAIN_ARGS[@]}"
rm -f models/segnet-lite.pt.ckpt
