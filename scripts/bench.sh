#!/usr/bin/env bash
# Runs every benchmark of a build; each prints one JSON line per figure.
# Usage: bench.sh [BUILD_DIR]
# The peers come from tests/bench/peers/: the C++ ones are built with the benchmarks (into
# BUILD_DIR/peers/), and sklearn_gmm.py runs when Debian's python3-sklearn is installed. A
# figure whose peer did not run has "ratio": null. The store benchmark measures PostgreSQL
# too, against RHR_TEST_POSTGRES_URL or a throwaway server (scripts/postgres-for-tests.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
# shellcheck source=SCRIPTDIR/postgres-for-tests.sh
source "$root/scripts/postgres-for-tests.sh"
learning_args=()
rcp_args=()
if /usr/bin/python3 -c 'import sklearn' 2>/dev/null; then
  learning_args+=(--sklearn "$root/tests/bench/peers/sklearn_gmm.py")
else
  echo "bench.sh: no scikit-learn for /usr/bin/python3 (python3-sklearn); its peer is skipped" >&2
fi
[ -x "$build/peers/opencv_em" ] && learning_args+=(--opencv-em "$build/peers/opencv_em")
[ -x "$build/peers/tcp_echo_limit" ] && rcp_args+=(--echo-peer "$build/peers/tcp_echo_limit")
for b in "$build"/bin/rhr_bench_*; do
  [ -x "$b" ] || continue
  started=$SECONDS
  case "$(basename "$b")" in
    rhr_bench_learning) "$b" "${learning_args[@]}" ;;
    rhr_bench_store)
      postgres_for_tests "$build"
      "$b"
      ;;
    rhr_bench_rcp) "$b" "${rcp_args[@]}" ;;
    *) "$b" ;;
  esac
  # Where a CI run's time goes, on stderr beside the figures.
  echo "bench.sh: $(basename "$b") took $((SECONDS - started)) s" >&2
done
# The web console's figures: the page in headless chromium (playwright-core of the browser
# test, installed by install-deps.sh), robot and console as two processes.
if command -v node >/dev/null && [ -f "$root/plugins/web_console/tests/e2e/node_modules/playwright-core/package.json" ]; then
  node "$root/tests/bench/web_console_bench.mjs" --rhr "$build/bin/rhr" --seconds 6
else
  echo "bench.sh: no node or playwright-core (scripts/install-deps.sh); web_console's figures are skipped" >&2
fi
