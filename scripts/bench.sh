#!/usr/bin/env bash
# Runs every benchmark of a build; each prints one JSON line per figure.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
# Peers (../shared/bench/peers beside the repository, as CI lays it out).
peers=${RHR_PEERS_DIR:-$root/../shared/bench/peers}
learning_args=()
rcp_args=()
if [ -d "$peers" ]; then
  [ -f "$peers/sklearn_gmm.py" ] && /usr/bin/python3 -c 'import sklearn' 2>/dev/null &&
    learning_args+=(--sklearn "$peers/sklearn_gmm.py")
  [ -f "$peers/tcp_echo_limit.cpp" ] && mkdir -p "$build/peers" && g++ -O2 -std=c++17 -pthread \
    "$peers/tcp_echo_limit.cpp" -o "$build/peers/tcp_echo_limit" && rcp_args+=(--echo-peer "$build/peers/tcp_echo_limit")
  if [ -f "$peers/opencv_em.cpp" ]; then
    mkdir -p "$build/peers"
    g++ -O2 -std=c++17 "$peers/opencv_em.cpp" -o "$build/peers/opencv_em" \
      $(pkg-config --cflags --libs opencv4) && learning_args+=(--opencv-em "$build/peers/opencv_em")
  fi
fi
for b in "$build"/bin/rhr_bench_*; do
  [ -x "$b" ] || continue
  case "$(basename "$b")" in
    rhr_bench_learning) "$b" "${learning_args[@]}" ;;
    # SQLite always; PostgreSQL too when RHR_TEST_POSTGRES_URL names a server (.ci/run).
    rhr_bench_store) "$b" ;;
    rhr_bench_rcp) "$b" "${rcp_args[@]}" ;;
    *) "$b" ;;
  esac
done
