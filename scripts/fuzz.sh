#!/usr/bin/env bash
# Fuzzes rhr's readers with libFuzzer, each for a bounded time (default 60 s per target):
#   scripts/fuzz.sh [SECONDS] [NAME...]
# NAME is one of the targets below (default: all of them, one after the other):
#   rcp             RCP command lines            sdk::rcp::parse / format
#   skill_document  skill documents              sdk::from_document / to_document
#   demonstration   demonstration CSV files      sdk::read_demonstrations
#   graph           role graphs                  core::parse_graph_text, check_roles
#   scene           simbody scenes               simbody::parse_scene
#   store_export    store exports                what `rhr store import` reads
#   manifest        plugin manifests             core::PluginCatalog::discover
#   users           users files                  core::UserDirectory::load
#   urdf            URDF robot descriptions      sdk::RobotModel::from_urdf_string
# Builds sdk/fuzz/<NAME>_fuzz.cpp with clang++ (-fsanitize=fuzzer,address,undefined) in
# build-fuzz/: only the readers' own sources, compiled again; yaml-cpp, urdfdom and
# libsodium are Debian's. Each target starts from its committed corpus
# sdk/fuzz/corpus/<NAME> (YAML and XML targets with the dictionary sdk/fuzz/<yaml|xml>.dict)
# and keeps what it finds in build-fuzz/corpus/<NAME>. Exits non-zero on a crash, a hang
# (>10 s per input), a leak, more than 2 GB of memory, or a broken promise of the reader
# (an error that does not name its input, a model that does not read back the same, ...:
# each target's comment says what it checks); the failing input is left in build-fuzz/
# (crash-*, timeout-*, leak-*, oom-*), and replays with `build-fuzz/bin/rhr_<NAME>_fuzz FILE`.
# RHR_FUZZ_SEED=N fixes libFuzzer's seed, so a run repeats what it tried (CI); unset, every
# run explores anew. RHR_FUZZ_BUILD_JOBS sets the build's parallelism (default 1).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
[ $# -gt 0 ] && shift
all=(rcp skill_document demonstration graph scene store_export manifest users urdf)
names=("$@")
[ ${#names[@]} -eq 0 ] && names=("${all[@]}")
for n in "${names[@]}"; do
  [[ " ${all[*]} " == *" $n "* ]] || { echo "fuzz.sh: no target '$n' (${all[*]})" >&2; exit 2; }
done
build=${RHR_FUZZ_BUILD_DIR:-$root/build-fuzz}
cxx=${RHR_FUZZ_CXX:-clang++}
command -v "$cxx" >/dev/null || { echo "fuzz.sh: $cxx not found (apt-get install clang libclang-rt-14-dev)" >&2; exit 2; }

mkdir -p "$build"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DRHR_BUILD_FUZZ=ON -DRHR_BUILD_TESTS=OFF -DRHR_BUILD_BENCH=OFF >"$build/configure.log" 2>&1 ||
  { cat "$build/configure.log" >&2; exit 1; }
targets=()
for n in "${names[@]}"; do targets+=("rhr_${n}_fuzz"); done
cmake --build "$build" -j"${RHR_FUZZ_BUILD_JOBS:-1}" --target "${targets[@]}"

cd "$build"
for n in "${names[@]}"; do
  # Inputs are short; the longest seed (the HOAP-3 URDF, 31 KB) sets the URDF's bound.
  case "$n" in
    rcp) max_len=8192 dict=() ;;
    urdf) max_len=65536 dict=(-dict="$root/sdk/fuzz/xml.dict") ;;
    demonstration) max_len=16384 dict=() ;;
    *) max_len=16384 dict=(-dict="$root/sdk/fuzz/yaml.dict") ;;
  esac
  mkdir -p "$build/corpus/$n"
  echo "fuzz.sh: $n for ${seconds} s"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "$build/bin/rhr_${n}_fuzz" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -max_len="$max_len" "${dict[@]}" -print_final_stats=1 ${RHR_FUZZ_SEED:+-seed="$RHR_FUZZ_SEED"} \
    "$build/corpus/$n" "$root/sdk/fuzz/corpus/$n"
done
echo "fuzz.sh: no crash, hang or leak in ${seconds} s each: ${names[*]}"
