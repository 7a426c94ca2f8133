#!/usr/bin/env bash
# Installs rhr from the build tree into a fresh prefix, builds the pendulum plugin out of
# tree against it with find_package(rhr), and runs the plant contract suite on it through
# the installed runtime. Usage: run.sh BUILD_DIR WORK_DIR
set -euo pipefail
build=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work"
mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
cmake -S "$here/pendulum" -B "$work/build" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo ${RHR_OOT_CXX_FLAGS:+-DCMAKE_CXX_FLAGS="$RHR_OOT_CXX_FLAGS"} \
  ${RHR_OOT_LINK_FLAGS:+-DCMAKE_MODULE_LINKER_FLAGS="$RHR_OOT_LINK_FLAGS"} > "$work/configure.log"
cmake --build "$work/build" -j2 > "$work/build.log"
test -f "$work/build/plugins/pendulum.rhr.yaml"
# The installed rhr lists the plugin from its manifest and describes it from its binary.
"$work/prefix/bin/rhr" plugins --path "$work/build/plugins" | grep -E '^pendulum +plant +1\.0\.0 +1\.0 +ok'
"$work/prefix/bin/rhr" describe pendulum --path "$work/build/plugins" | grep -q 'length'
ctest --test-dir "$work/build" --output-on-failure
