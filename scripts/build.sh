#!/usr/bin/env bash
# Configures and builds rhr. Usage: build.sh [--sanitize] [--runtime | --target T] [BUILD_DIR]
# --sanitize builds with AddressSanitizer + UndefinedBehaviorSanitizer (default dir build-asan);
# --runtime builds only `rhr` and the shipped plugins (no tests).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
sanitize=OFF
target=()
while [ $# -gt 0 ]; do
  case "$1" in
    --sanitize) sanitize=ON; shift ;;
    --runtime) target=(--target rhr_runtime); shift ;;
    --target) target=(--target "$2"); shift 2 ;;
    *) break ;;
  esac
done
default_dir=build
[ "$sanitize" = ON ] && default_dir=build-asan
build=${1:-$root/$default_dir}
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DRHR_SANITIZE="$sanitize" -DRHR_WERROR=ON > "$build.configure.log" 2>&1 ||
  { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j2 "${target[@]}"
