#!/usr/bin/env bash
# Installs the Debian packages riskmpc needs (only the missing ones), then
# configures and builds riskmpc in build/ (Release). Sourced by demo.sh and
# test.sh; safe to run again: a second run installs nothing and says so.
set -euo pipefail

RISKMPC_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
JOBS="${RISKMPC_JOBS:-2}"
# RISKMPC_COMPILER=clang builds with clang++ in build-clang/ (the GP's vector
# code has paths of its own for each compiler); the default is g++ in build/.
COMPILER="${RISKMPC_COMPILER:-gcc}"

PACKAGES=(cmake g++ make pkg-config libeigen3-dev libceres-dev libgoogle-glog-dev
  libgflags-dev libgtest-dev libgmock-dev libbenchmark-dev libyaml-cpp-dev
  nlohmann-json3-dev coinor-libipopt-dev python3-numpy python3-sklearn
  python3-matplotlib)
COMPILER_ARGS=()
case "${COMPILER}" in
  gcc) BUILD_DIR="${RISKMPC_BUILD_DIR:-${RISKMPC_ROOT}/build}" ;;
  clang)
    BUILD_DIR="${RISKMPC_BUILD_DIR:-${RISKMPC_ROOT}/build-clang}"
    PACKAGES+=(clang)
    COMPILER_ARGS=(-DCMAKE_CXX_COMPILER=clang++) ;;
  *) echo "setup: RISKMPC_COMPILER must be gcc or clang, not '${COMPILER}'" >&2
     exit 2 ;;
esac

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
  "${COMPILER_ARGS[@]}" ${RISKMPC_CMAKE_ARGS:-} > "${BUILD_DIR}.configure.log" 2>&1 || {
  cat "${BUILD_DIR}.configure.log"; exit 1; }
cmake --build "${BUILD_DIR}" -j "${JOBS}"
