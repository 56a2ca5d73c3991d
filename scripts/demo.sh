#!/usr/bin/env bash
# The demo: installs dependencies, builds panicle3d (build/release/panicle3d) and runs
# everything that exists so far on a simulated plant, writing into demo-output/.
#   scripts/demo.sh                 90 views at 1500x1000 (a few minutes on 2 cores)
#   scripts/demo.sh --paper-scale   90 views at 6000x4000, as in the paper (much longer)
set -euo pipefail
cd "$(dirname "$0")/.."
width=1500
height=1000
if [ "${1:-}" = "--paper-scale" ]; then
  width=6000
  height=4000
elif [ -n "${1:-}" ]; then
  echo "usage: scripts/demo.sh [--paper-scale]" >&2
  exit 1
fi
scripts/install-deps.sh
scripts/build.sh release
bin=build/release/panicle3d
out=demo-output
echo "== simulate a potted rice plant (seed 1, flowering, 90 views of ${width}x${height}) -> $out/plant"
"$bin" simulate --out "$out/plant" --seed 1 --views 90 --width "$width" --height "$height" --calibration --overwrite
echo
echo "== outputs"
echo "  images            $out/plant/images/ ($(ls "$out/plant/images" | wc -l) files)"
echo "  truth masks       $out/plant/masks/{silhouette,panicle}/"
echo "  timestamps        $out/plant/timestamps.txt"
echo "  rig and camera    $out/plant/truth/rig.yml, $out/plant/truth/camera.yml"
echo "  truth voxels      $out/plant/truth/voxels.ply (binary PLY: x y z mm, uchar label 0 plant / 1 panicle)"
echo "  calibration       $out/plant/calib/intrinsics/, $out/plant/calib/turntable/"
echo "  summary           $out/plant/simulation.json"
