#!/usr/bin/env bash
# Installs the Debian packages riskmpc needs (only the missing ones), then
# configures and builds riskmpc in build/ (Release). Sourced by demo.sh and
# test.sh; safe to run again: a second run installs nothing and says so.
set -euo pipefail

RISKMPC_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${RISKMPC_BUILD_DIR:-${RISKMPC_ROOT}/build}"
JOBS="${RISKMPC_JOBS:-2}"

PACKAGES=(cmake g++ make pkg-config libeigen3-dev libceres-dev libgoogle-glog-dev
  libgflags-dev libgtest-dev libgmock-dev libbenchmark-dev libyaml-cpp-dev
  nlohmann-json3-dev coinor-libipopt-dev python3-numpy python3-sklearn
  python3-matplotlib)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} Debian packages already installed; nothing to install"
else
  echo "setup: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake -S "${RISKMPC_ROOT}" -B "${BUILD_DIR}" -DCMAKE_BUILD_TYPE=Release \
  ${RISKMPC_CMAKE_ARGS:-} > "${BUILD_DIR}.configure.log" 2>&1 || {
  cat "${BUILD_DIR}.configure.log"; exit 1; }
cmake --build "${BUILD_DIR}" -j "${JOBS}"
