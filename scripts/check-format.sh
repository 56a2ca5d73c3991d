#!/usr/bin/env bash
# Fails, naming each place, when a tracked C++ file differs from what clang-format makes of
# it with the repository's .clang-format (written for clang-format 14, Debian 12's; other
# versions break some lines differently). CLANG_FORMAT picks another binary. To reformat:
#   git ls-files '*.cc' '*.h' | xargs clang-format-14 -i
set -euo pipefail
cd "$(dirname "$0")/.."
clang_format=${CLANG_FORMAT:-clang-format-14}
if ! command -v "$clang_format" >/dev/null; then
  echo "check-format: $clang_format not found (apt-get install clang-format)" >&2
  exit 1
fi
git rev-parse --is-inside-work-tree >/dev/null 2>&1 || {
  echo "check-format: needs a git checkout to list the tracked files" >&2
  exit 1
}
git ls-files -z -- '*.cc' '*.h' | xargs -0 "$clang_format" --dry-run -Werror
