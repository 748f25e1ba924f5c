#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs the Debian 12 packages edgetrack builds, tests and runs with. Idempotent: packages
# already present are skipped without touching apt, so a second run costs a fraction of a second.
set -euo pipefail

pkgs=(
  build-essential cmake pkg-config ninja-build clang-format  # clang-format: tools/test.sh
  libopencv-dev libopencv-contrib-dev
  libapriltag-dev
  liblcm-dev liblcm-bin liblcm-java default-jdk-headless
  libcamera-dev
  qemu-system-x86 busybox-static cpio kmod  # tests/vm: the vivid VM (the kernel: apt-get download)
  linux-libc-dev
  libegl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri
  libgtest-dev libgmock-dev libbenchmark-dev
  libturbojpeg0-dev libsystemd-dev
  systemd dpkg-dev libjchart2d-java
  help2man lintian  # the man pages (built from --help); tests/deploy: the packages checked
  xvfb default-jre python3-pil  # tests/deploy: lcm-spy (Swing: the non-headless JRE) under Xvfb
  libceres-dev  # calibration/: the joint extrinsics least-squares
  libcpp-httplib-dev  # edgetrack view: the HTTP server (header-only)
  chromium  # the view's browser test (headless)
  libcli11-dev libtoml11-dev libspdlog-dev libfmt-dev libeigen3-dev nlohmann-json3-dev
  iproute2 util-linux
  python3 python3-matplotlib python3-numpy
)

# EDGETRACK_DEPS=demo (tools/demo.sh): what building and running the two programs needs, without
# the packages only the tests, the benchmarks and the deploy checks use, so a first run installs
# less. Anything else: everything above.
if [ "${EDGETRACK_DEPS:-all}" = demo ]; then
  test_only=" clang-format qemu-system-x86 busybox-static cpio kmod libgtest-dev libgmock-dev \
libbenchmark-dev help2man lintian xvfb default-jre python3-pil chromium liblcm-java \
default-jdk-headless libjchart2d-java python3-matplotlib python3-numpy "
  kept=()
  for p in "${pkgs[@]}"; do
    case "$test_only" in *" $p "*) ;; *) kept+=("$p") ;; esac
  done
  pkgs=("${kept[@]}")
fi

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "install-deps: installing ${missing[*]}" >&2
sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
