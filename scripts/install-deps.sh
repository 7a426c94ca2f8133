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
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
