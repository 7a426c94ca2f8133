#!/usr/bin/env bash
# Installs rhr from the build tree into a fresh prefix, builds the pendulum plugin out of
# tree against it with find_package(rhr), and runs the plant contract suite on it through
# the installed runtime; then installs the plugin where the installed rhr finds it, and
# checks that its manifest follows COMPONENTS. Then builds docs/plugins.md's examples (a
# store, a perception, a transport, a learner) from the installed docs, runs their suites,
# installs them and reaches the store with `rhr store --plugin`; the image-free ones are
# built with OpenCV and GTest unfindable, and only the image kinds' ABI tags name OpenCV.
# Usage: run.sh BUILD_DIR WORK_DIR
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
cmake --build "$work/build" -j1 > "$work/build.log"
test -f "$work/build/plugins/pendulum.rhr.yaml"
# The installed rhr lists the plugin from its manifest and describes it from its binary.
"$work/prefix/bin/rhr" plugins --path "$work/build/plugins" | grep -E '^pendulum +plant +1\.0\.0 +1\.0 +ok'
"$work/prefix/bin/rhr" describe pendulum --path "$work/build/plugins" | grep -q 'length'
ctest --test-dir "$work/build" --output-on-failure

# `cmake --install` of the plugin project into rhr's prefix: the installed rhr finds it
# without --path.
cmake --install "$work/build" --prefix "$work/prefix" > "$work/plugin-install.log"
test -f "$work/prefix/lib/rhr/plugins/libpendulum.so"
test -f "$work/prefix/lib/rhr/plugins/pendulum.rhr.yaml"
"$work/prefix/bin/rhr" plugins | grep -E '^pendulum +plant +1\.0\.0 +1\.0 +ok'

# A manifest follows COMPONENTS when nothing needs relinking: list a component the
# library does not register, build, then put it right and build again.
cp -r "$here/pendulum" "$work/src"
sed -i 's/COMPONENTS pendulum:plant/COMPONENTS pendulum:plant ghost:plant/' "$work/src/CMakeLists.txt"
cmake -S "$work/src" -B "$work/build2" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure2.log"
cmake --build "$work/build2" -j1 > "$work/build2.log"
grep -q ghost "$work/build2/plugins/pendulum.rhr.yaml"
sed -i 's/ ghost:plant//' "$work/src/CMakeLists.txt"
cmake --build "$work/build2" -j1 > "$work/build2b.log"
if grep -q ghost "$work/build2/plugins/pendulum.rhr.yaml"; then
  echo "run.sh: the manifest kept a component removed from COMPONENTS" >&2
  exit 1
fi
# A kind that does not exist is refused when the project is configured.
sed -i 's/COMPONENTS pendulum:plant/COMPONENTS pendulum:plants/' "$work/src/CMakeLists.txt"
if cmake -S "$work/src" -B "$work/build3" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure3.log" 2>&1; then
  echo "run.sh: an unknown kind was accepted at configure time" >&2
  exit 1
fi
grep -q "has kind 'plants'" "$work/configure3.log"

# The docs a plugin author reads are installed with the headers.
for doc in README.md docs/plugins.md docs/architecture.md plugins/sqlite/README.md \
  examples/memory_store/memory_store.cpp; do
  test -f "$work/prefix/share/doc/rhr/$doc" || { echo "run.sh: $doc is not installed" >&2; exit 1; }
done

# docs/plugins.md's examples, built from the installed copies against the install, each
# through its kind's suite; then installed where the installed rhr finds them.
# The store, the transport and the learner pass no images: configured with OpenCV and
# GTest made unfindable (find_package of either fails), they must still configure, and no
# compile or link line of theirs may name OpenCV.
image_free="memory_store local_socket linear_attractor"
for example in memory_store colour_centroids local_socket linear_attractor; do
  without=()
  case " $image_free " in
    *" $example "*) without=(-DCMAKE_DISABLE_FIND_PACKAGE_OpenCV=ON -DCMAKE_DISABLE_FIND_PACKAGE_GTest=ON) ;;
  esac
  cmake -S "$work/prefix/share/doc/rhr/examples/$example" -B "$work/$example" -G Ninja \
    -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_EXPORT_COMPILE_COMMANDS=ON "${without[@]}" \
    ${RHR_OOT_CXX_FLAGS:+-DCMAKE_CXX_FLAGS="$RHR_OOT_CXX_FLAGS"} \
    ${RHR_OOT_LINK_FLAGS:+-DCMAKE_MODULE_LINKER_FLAGS="$RHR_OOT_LINK_FLAGS"} > "$work/$example.configure.log"
  cmake --build "$work/$example" -j1 > "$work/$example.build.log"
  if [ ${#without[@]} -gt 0 ]; then
    if grep -il opencv "$work/$example/compile_commands.json" "$work/$example/build.ninja"; then
      echo "run.sh: $example (no images) was compiled or linked with OpenCV" >&2
      exit 1
    fi
  else
    grep -q opencv "$work/$example/compile_commands.json"  # the check above can see OpenCV
  fi
  ctest --test-dir "$work/$example" --output-on-failure | tee "$work/$example.ctest.log"
  cmake --install "$work/$example" --prefix "$work/prefix" > "$work/$example.install.log"
done
# The memory store's instances share nothing: its suite says which cases it did not run
# and why, and CTest shows it Skipped, not Passed.
grep -q 'contract.store.memory_store .*Skipped' "$work/memory_store.ctest.log"
"$work/prefix/bin/rhr" plugins | grep -E '^memory_store +store +1\.0\.0 +1\.3 +ok'
"$work/prefix/bin/rhr" plugins | grep -E '^colour_centroids +perception +1\.0\.0 +2\.0 +ok'
"$work/prefix/bin/rhr" plugins | grep -E '^local_socket +transport +1\.0\.0 +1\.1 +ok'
"$work/prefix/bin/rhr" plugins | grep -E '^linear_attractor +learner +1\.0\.0 +1\.0 +ok'
# The ABI tags: OpenCV's major version in the image kinds' only.
for name in memory_store local_socket linear_attractor; do
  tag=$("$work/prefix/bin/rhr" describe "$name" | sed -n 's/.*, ABI \([^)]*\)).*/\1/p')
  case "$tag" in
    "" | *opencv*) echo "run.sh: $name has ABI tag '$tag'; no OpenCV part expected" >&2; exit 1 ;;
  esac
done
for name in pendulum colour_centroids; do
  "$work/prefix/bin/rhr" describe "$name" | grep -qE ', ABI [^)]*-opencv[0-9]+\)'
done
# A plant asks for the SDK's image part: with `COMPONENTS sdk` alone it is refused at
# configure time, naming the component and the fix.
sed -i -e 's/pendulum:plants/pendulum:plant/' \
  -e 's/COMPONENTS sdk vision)/COMPONENTS sdk)/' "$work/src/CMakeLists.txt"
grep -q 'COMPONENTS sdk)' "$work/src/CMakeLists.txt"
if cmake -S "$work/src" -B "$work/build4" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure4.log" 2>&1; then
  echo "run.sh: a plant was configured without the SDK's image part" >&2
  exit 1
fi
tr -s ' \n' '  ' < "$work/configure4.log" > "$work/configure4.flat"  # CMake wraps messages
grep -q "component 'pendulum' has kind 'plant', whose interface passes images" "$work/configure4.flat"
grep -q 'COMPONENTS sdk vision' "$work/configure4.flat"
# `rhr store --plugin` reaches the third-party store (an empty one: it lives in memory).
"$work/prefix/bin/rhr" store ls --plugin memory_store | grep -q '0 objects'
"$work/prefix/bin/rhr" store ls --plugin memory_store --param validate_documents=false | grep -q '0 objects'
echo "out-of-tree: built, tested, installed and found; manifests follow COMPONENTS; the docs' examples pass their suites; the image-free ones built without OpenCV or GTest"
