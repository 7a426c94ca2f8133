#!/usr/bin/env bash
# Installs every Debian package rhr needs to build, test and benchmark.
# Idempotent: packages already present are left alone; apt-get update runs only
# when something is missing.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev
  libopencv-dev
  libcairo2-dev
  libsimbody-dev
  libboost-dev libboost-filesystem-dev libboost-system-dev
  libspdlog-dev libfmt-dev
  libyaml-cpp-dev
  liburdfdom-dev
  libtinyxml-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libsqlite3-dev sqlite3
  libpq-dev postgresql
  libsodium-dev libedit-dev
  libssl-dev
  clang libclang-rt-14-dev
  clang-format
  python3-sklearn
  chromium nodejs
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# npm: Debian's package, unless the nodejs installed already brings its own.
if ! command -v npm >/dev/null 2>&1; then
  missing+=(npm)
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
  echo "install-deps: done"
fi

# The web console's browser test: playwright-core as its lockfile pins it. It drives the
# chromium above and downloads no browser of its own.
root=$(cd "$(dirname "$0")/.." && pwd)
e2e=$root/plugins/web_console/tests/e2e
if [ ! -f "$e2e/node_modules/playwright-core/package.json" ] ||
   [ "$e2e/package-lock.json" -nt "$e2e/node_modules/.package-lock.json" ]; then
  echo "install-deps: npm ci in $e2e"
  (cd "$e2e" && npm ci --no-audit --no-fund)
fi
