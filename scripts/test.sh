#!/usr/bin/env bash
# The test command: installs dependencies, builds the suite with AddressSanitizer +
# UndefinedBehaviorSanitizer and runs it with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh asan
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
ctest --test-dir build/asan --output-on-failure -j "${PANICLE3D_JOBS:-$(nproc)}"
