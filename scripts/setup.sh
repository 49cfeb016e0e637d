#!/usr/bin/env bash
# Installs every Debian 12 package Monoscope needs to build, test and run, then builds it into
# build/ (or $MONOSCOPE_BUILD_DIR). Run as root, or as a user with sudo. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  # toolchain and packaging
  build-essential cmake pkg-config dpkg-dev file git
  # libraries
  qtbase5-dev libqt5opengl5-dev libvtk9-dev libvtk9-qt-dev libopencv-dev libeigen3-dev
  nlohmann-json3-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev python3-scipy python3-numpy
  # headless GUI tests: X server, GL, pinned fonts
  xvfb xauth libgl1-mesa-dri fonts-dejavu-core
  # real photographs for the simulator and feature tests (graf1/graf3, H1to3p.xml)
  opencv-doc
  # package checks: lintian on the .deb; help2man makes the man pages from --help
  desktop-file-utils appstream lintian help2man
  # fuzzing: libFuzzer targets built with Debian's clang and its runtime (tests/fuzz)
  clang-14 libclang-rt-14-dev
  # ROS 1 bags (docs/log-format.md, "ROS 1 bags"): rosbag_storage reads the container (chunks,
  # bz2/lz4, index) in core, no Qt, no ROS runtime; the message headers give the definitions'
  # MD5 sums the reader checks, and the tests write their bags with the same library
  librosbag-storage-dev libsensor-msgs-dev libnav-msgs-dev libtf2-msgs-dev
  # sweeps (docs/sweeps.md): GNU parallel runs them on one machine; Slurm (with munge) on a
  # cluster, and single-node in CI (scripts/slurm-local.sh); matplotlib draws sweep-report's
  # box plots through /usr/bin/python3
  parallel slurm-wlm munge python3-matplotlib
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
fi

build=${MONOSCOPE_BUILD_DIR:-build}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo ${MONOSCOPE_CMAKE_ARGS:-}
cmake --build "$build" -j"$(nproc)"
echo "setup: built into $build/ (GUI: $build/app/gui/monoscope, CLI: $build/app/cli/monoscope-cli)"
