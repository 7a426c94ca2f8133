#!/usr/bin/env bash
# Fuzzes the RCP parser with libFuzzer for a bounded time (default 60 s):
#   scripts/fuzz.sh [SECONDS]
# Builds sdk/fuzz/rcp_fuzz.cpp with clang++ (-fsanitize=fuzzer,address,undefined) in
# build-fuzz/, starts from the committed corpus sdk/fuzz/corpus/rcp and keeps what it
# finds in build-fuzz/corpus/rcp. Exits non-zero on a crash, a hang (>10 s per input) or
# a leak; the failing input is left in build-fuzz/ (crash-*, timeout-*, leak-*).
# RHR_FUZZ_SEED=N fixes libFuzzer's seed, so a run repeats what it tried (CI); unset, every
# run explores anew.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
build=${RHR_FUZZ_BUILD_DIR:-$root/build-fuzz}
cxx=${RHR_FUZZ_CXX:-clang++}
command -v "$cxx" >/dev/null || { echo "fuzz.sh: $cxx not found (apt-get install clang libclang-rt-14-dev)" >&2; exit 2; }

mkdir -p "$build"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DRHR_BUILD_FUZZ=ON -DRHR_BUILD_TESTS=OFF -DRHR_BUILD_BENCH=OFF >"$build/configure.log" 2>&1 ||
  { cat "$build/configure.log" >&2; exit 1; }
cmake --build "$build" -j1 --target rhr_rcp_fuzz

mkdir -p "$build/corpus/rcp"
cd "$build"
# Lines are short; 8 KiB covers over-long ones without wasting runs on megabytes.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  "$build/bin/rhr_rcp_fuzz" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
  -max_len=8192 -print_final_stats=1 ${RHR_FUZZ_SEED:+-seed="$RHR_FUZZ_SEED"} \
  "$build/corpus/rcp" "$root/sdk/fuzz/corpus/rcp"
echo "fuzz.sh: no crash, hang or leak in ${seconds} s"
