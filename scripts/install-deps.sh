#!/usr/bin/env bash
# Installs the Debian 12 packages panicle3d builds against. Idempotent: does nothing
# when every package is already installed. Needs root (or sudo) only when installing.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libopencv-dev libeigen3-dev libtbb-dev
  libcli11-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev libpcl-dev
  opencv-doc  # sample chessboard photos left01-14.jpg for the calibration test
  libtorch-dev
  libssl-dev  # SHA-256 of batch inputs
  libjpeg62-turbo-dev  # JPEG decoding that reports corrupt data (core/jpeg_decode.cc)
  libexiv2-dev  # EXIF capture times (core/exif.cc)
  libpng-dev  # PNG decoding whose errors stay in panicle3d's one-line messages (core/png_decode.cc)
  slurm-wlm munge  # the batch test's single-node Slurm cluster
  clang libclang-rt-14-dev  # libFuzzer and its sanitizer runtimes for scripts/fuzz
  clang-format  # scripts/check-format.sh
  libjs-three  # three.js, inlined into report.html (src/CMakeLists.txt)
  chromium  # the report tests load report.html in headless Chromium
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "panicle3d: installing ${missing[*]}" >&2
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
