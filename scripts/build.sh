#!/usr/bin/env bash
# Configures and builds rhr. Usage: build.sh [--sanitize] [--runtime | --target T] [BUILD_DIR]
# --sanitize builds with AddressSanitizer + UndefinedBehaviorSanitizer (default dir build-asan);
# --runtime builds only `rhr` and the shipped plugins (no tests).
# RHR_DEBUG_INFO=0 (CI) compiles without debugger information — the same -O2 code, about a
# third less compile time; sanitizer builds then keep line tables only (-g1), which is what
# their reports print.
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
# ccache, when the machine has it, makes a second tree of the same sources (a worktree) cheap.
launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER= -DCMAKE_C_COMPILER_LAUNCHER=)
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
g=-g
if [ "${RHR_DEBUG_INFO:-1}" = 0 ]; then
  g=; [ "$sanitize" = ON ] && g=-g1
fi
# Set every time, so a build directory follows the current choice.
flags=("-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 $g -DNDEBUG" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O2 $g -DNDEBUG")
cmake -S "$root" -B "$build" "${generator[@]}" "${launcher[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo "${flags[@]}" \
  -DRHR_SANITIZE="$sanitize" -DRHR_WERROR=ON > "$build.configure.log" 2>&1 ||
  { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j2 "${target[@]}"
