#!/usr/bin/env bash
# Runs every benchmark of a build; each prints one JSON line per figure.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
for b in "$build"/bin/rhr_bench_*; do
  [ -x "$b" ] || continue
  "$b"
done
