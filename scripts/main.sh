#!/usr/bin/env bash
# The main job on embedded defaults: installs what is needed, builds, and runs the example
# role graph (in-process links, simulated time).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" --runtime
mkdir -p "$root/out"
cd "$root/out"
"$root/build/bin/rhr" run "$root/config/examples/hello.yaml"
echo "transcript: $root/out/hello-transcript.txt"
