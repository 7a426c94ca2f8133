#!/usr/bin/env bash
# Installs what is needed, builds, and runs every test (unit, contract, end-to-end,
# out-of-tree plugin), then the benchmarks, which print JSON lines.
# Usage: test.sh [--sanitize] [--all]
#   --sanitize: under ASan + UBSan, in build-asan/: the runtime and the bad-input tests
#               (ctest label `sanitize`); with --all, every test.
# The postgres store's tests and benchmark run against RHR_TEST_POSTGRES_URL when it is
# set, and otherwise against a throwaway PostgreSQL server that this script starts on
# loopback and stops on exit (scripts/postgres-for-tests.sh). The `sanitize` tests do not
# use one.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
# shellcheck source=SCRIPTDIR/postgres-for-tests.sh
source "$root/scripts/postgres-for-tests.sh"
sanitize=0
all=0
for a in "$@"; do
  case "$a" in
    --sanitize) sanitize=1 ;;
    --all) all=1 ;;
    *) echo "test.sh: unknown option $a" >&2; exit 2 ;;
  esac
done
if [ "$sanitize" = 1 ]; then
  build=$root/build-asan
  export ASAN_OPTIONS=detect_leaks=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  if [ "$all" = 1 ]; then
    "$root/scripts/build.sh" --sanitize "$build"
    postgres_for_tests "$build"
    ctest --test-dir "$build" --output-on-failure -j2 --timeout 600
  else
    "$root/scripts/build.sh" --sanitize --target rhr_sanitize_set "$build"
    ctest --test-dir "$build" --output-on-failure -j2 --timeout 600 -L sanitize
  fi
else
  build=$root/build
  "$root/scripts/build.sh" "$build"
  postgres_for_tests "$build"
  ctest --test-dir "$build" --output-on-failure -j2 --timeout 600
  "$root/scripts/bench.sh" "$build"
fi
