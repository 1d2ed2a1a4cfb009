#!/usr/bin/env bash
# Installs the Debian 12 packages gearshift needs to build, test and benchmark.
# Idempotent and non-interactive: packages already present are left alone, and
# apt is only touched when something is missing. Works as root or through sudo.
set -euo pipefail

packages=(
  cmake
  ninja-build
  g++
  make
  pkg-config
  clang-format
  clang-tidy
  libgtest-dev
  libgmock-dev
  libbenchmark-dev
  libfmt-dev
  libcli11-dev
  libtomlplusplus-dev
  nlohmann-json3-dev
  rt-tests
)

missing=()
for package in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$package" 2>/dev/null || true)
  if [[ "$status" != "install ok installed" ]]; then
    missing+=("$package")
  fi
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

if [[ $(id -u) -eq 0 ]]; then
  sudo_cmd=()
elif command -v sudo >/dev/null 2>&1; then
  sudo_cmd=(sudo -n)
else
  echo "install-deps: need root or sudo to install: ${missing[*]}" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive \
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
