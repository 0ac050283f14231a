#!/usr/bin/env bash
# Installs Penumbra's build dependencies from Debian 12's packages (as root),
# skipping the apt-get calls when everything is already there.
set -euo pipefail
packages=(cmake ninja-build g++ pkgconf ccache
          libcgal-dev libembree-dev libtbb-dev libeigen3-dev nlohmann-json3-dev
          libtinyobjloader-dev libtinygltf-dev libopenexr-dev libstb-dev libcli11-dev libgtest-dev
          libbenchmark-dev
          pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib
          chromium chromium-driver   # headless Chromium for the viewer's test
          clang libclang-rt-14-dev llvm)  # the parser targets (preset `parsers`): clang 14,
                                          # libFuzzer, llvm-symbolizer for their reports
missing=()
# Node and npm build the viewer (viewer/CMakeLists.txt); a Node installed
# otherwise (nodesource, nvm) is used as it is.
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  packages+=(nodejs npm)
fi
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
