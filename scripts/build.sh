#!/usr/bin/env bash
# Configures and builds one configuration: release (build/release) or asan
# (build/asan, Debug-like -O1 with AddressSanitizer + UndefinedBehaviorSanitizer, and the
# test Format.ClangFormat).
set -euo pipefail
cd "$(dirname "$0")/.."
config=${1:-release}
jobs=${PANICLE3D_JOBS:-$(nproc)}
case "$config" in
  release) flags=(-DCMAKE_BUILD_TYPE=Release) ;;
  asan)    flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DPANICLE3D_SANITIZE=ON -DPANICLE3D_BUILD_BENCH=OFF -DPANICLE3D_CHECK_FORMAT=ON) ;;
  *) echo "usage: scripts/build.sh [release|asan]" >&2; exit 1 ;;
esac
cmake -S . -B "build/$config" -G Ninja "${flags[@]}" >/dev/null
cmake --build "build/$config" -j "$jobs"
