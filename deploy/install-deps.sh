#!/usr/bin/env bash
# Installs every Debian 12 package that the build, the tests and the demo need.
# Idempotent: packages already present are left as they are. Fails loudly on any missing package.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git ca-certificates
  ccache                             # the quickstart's builds reuse objects across clones
  clang-14 libclang-rt-14-dev        # libFuzzer targets
  # maths, vision, geometry
  libeigen3-dev
  libopencv-dev libopencv-contrib-dev
  libpcl-dev
  libtet1.5-dev tetgen
  # middleware and platform
  cyclonedds-dev cyclonedds-tools
  openssl libssl-dev                 # DDS Security: make-pki.sh, and the check of its files before Cyclone reads them
  libcamera-dev
  libv4l-dev v4l-utils
  # configuration and command line
  libyaml-cpp-dev libcli11-dev
  # reports (JSON)
  nlohmann-json3-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  calculix-ccx
  python3
  xvfb x11-apps xdotool              # the console's window test: virtual display, screenshots, keys
  iproute2                           # the two-hosts test: network namespaces and a veth pair
  # the Debian package and its service (cpack's dpkg-shlibdeps, systemd-analyze verify, systemd-sysusers)
  dpkg-dev file systemd
  mmdebstrap                         # the install test: a clean Debian 12 root to install the .deb into
)

if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO=sudo; else
    echo "install-deps.sh: must run as root (or with sudo available) to install packages" >&2
    exit 1
  fi
else
  SUDO=
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps.sh: all ${#packages[@]} packages already installed"
  exit 0
fi

echo "install-deps.sh: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
if ! $SUDO apt-get install -y --no-install-recommends "${missing[@]}"; then
  echo "install-deps.sh: apt-get install failed for: ${missing[*]}" >&2
  exit 1
fi

for p in "${missing[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    echo "install-deps.sh: package '$p' is still not installed" >&2
    exit 1
  fi
done
echo "install-deps.sh: done"
