#!/usr/bin/env bash
# The test command: installs dependencies, builds the suite with AddressSanitizer +
# UndefinedBehaviorSanitizer and runs it with ctest.
#   scripts/test.sh   the whole suite (extra arguments go to ctest, e.g. -R Calibration)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh asan
# alloc_dealloc_mismatch=0: PCL 1.13 is built as C++14, where Eigen gives PointCloud a
# class operator new on malloc, while our C++17 code deletes clouds PCL created with the
# global operator delete (glibc frees both the same way). Everything else ASan checks stays on.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:alloc_dealloc_mismatch=0}
# install-deps.sh installs Chromium, so the report's browser tests must run here, not skip.
export PANICLE3D_REQUIRE_BROWSER=${PANICLE3D_REQUIRE_BROWSER:-1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
ctest --test-dir build/asan --output-on-failure -j "${PANICLE3D_JOBS:-$(nproc)}" "$@"
