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
  # Least squares and the matrix exponential of the calibration fits (header-only).
  libeigen3-dev
  libcli11-dev
  libtomlplusplus-dev
  nlohmann-json3-dev
  rt-tests
  # The independent decoder of the EtherCAT tests (Wireshark's dissectors).
  tshark
  # The dashboard's HTTP server (a single header), the report's plots and the
  # browser tests' Chromium (driven by npm playwright-core, below).
  libcpp-httplib-dev
  python3-numpy
  python3-matplotlib
  # The Python module (python/, docs/python.md) and its tests.
  pybind11-dev
  python3-dev
  python3-pytest
  chromium
)

# Node.js and npm for the browser tests: Debian's packages unless a node and
# an npm are already on the PATH (e.g. from NodeSource).
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  packages+=(nodejs npm)
fi

missing=()
for package in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$package" 2>/dev/null || true)
  if [[ "$status" != "install ok installed" ]]; then
    missing+=("$package")
  fi
done

# playwright-core for the browser tests, at the version tests/browser/
# package-lock.json pins (no browser download: the tests use Debian's Chromium).
install_node_modules() {
  local browser_dir
  browser_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/tests/browser"
  if [[ -f "$browser_dir/package-lock.json" && ! -d "$browser_dir/node_modules/playwright-core" ]]; then
    echo "install-deps: npm ci in tests/browser"
    PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --prefix "$browser_dir" --no-audit --no-fund --loglevel=error
  fi
}

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#packages[@]} packages present"
  install_node_modules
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
# tshark pulls in wireshark-common, which asks whether non-root users may
# capture (a setuid dumpcap); answer no beforehand so the install never
# stops at a prompt. Captures in the tests run as root.
if [[ " ${missing[*]} " == *" tshark "* ]]; then
  echo "wireshark-common wireshark-common/install-setuid boolean false" |
    "${sudo_cmd[@]}" debconf-set-selections
fi
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive \
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
install_node_modules
echo "install-deps: done"
