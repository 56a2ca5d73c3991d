#!/usr/bin/env bash
# The demo: installs dependencies, builds panicle3d (build/release/panicle3d), simulates
# a potted rice plant with exact ground truth and runs the whole method on it, ending
# with the four clouds, report.json, the 3D IoU against the truth and the path of report.html.
#   scripts/demo.sh                 90 views at 1500x1000 (minutes on 2 cores)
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
plant="$out/plant"

echo "== 1/2 simulate a potted rice plant (seed 1, flowering, 90 views of ${width}x${height}) -> $plant"
"$bin" simulate --out "$plant" --seed 1 --views 90 --width "$width" --height "$height" --calibration --overwrite

# The shipped SegNet makes the 2D panicle masks; without it the simulator's truth masks
# stand in (and the demo says so).
if [ -f models/segnet-lite.pt ]; then
  masks=(--model models/segnet-lite.pt)
  source_note="2D masks from the shipped SegNet models/segnet-lite.pt"
else
  masks=(--panicle-masks "$plant/masks/panicle")
  source_note="2D masks from the simulator's truth (models/segnet-lite.pt is not present)"
fi
echo
echo "== 2/2 run the method ($source_note) -> $out/run"
"$bin" run --images "$plant/images" --rig "$plant/truth/rig.yml" --timestamps "$plant/timestamps.txt" \
  "${masks[@]}" --truth "$plant/truth/voxels.ply" --out "$out/run" --overwrite
echo
echo "== the plant's report: open it in a web browser (one self-contained file, no network needed)"
echo "$(pwd)/$out/run/report.html"
