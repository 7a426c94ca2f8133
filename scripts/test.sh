#!/usr/bin/env bash
# Installs what is needed, builds, and runs every test (unit, contract, end-to-end,
# out-of-tree plugin), then the benchmarks, which print JSON lines.
# Usage: test.sh [--sanitize]   (--sanitize: the same under ASan + UBSan, in build-asan/)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
if [ "${1:-}" = "--sanitize" ]; then
  build=$root/build-asan
  "$root/scripts/build.sh" --sanitize "$build"
  export ASAN_OPTIONS=detect_leaks=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
else
  build=$root/build
  "$root/scripts/build.sh" "$build"
fi
ctest --test-dir "$build" --output-on-failure -j2 --timeout 600
if [ "${1:-}" != "--sanitize" ]; then
  "$root/scripts/bench.sh" "$build"
fi
