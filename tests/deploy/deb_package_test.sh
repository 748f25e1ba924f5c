#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The Debian packages, as CI checks them: cpack builds edgetrack and edgetrack-dev, dpkg -c lists
# them (every piece the test expects must be there), lintian finds no error and no warning (the
# tags it may still report are justified in packaging/lintian/), apt installs both with their
# dependencies, the installed edgetrackd runs (--version, --check-config on the installed
# /etc/edgetrack/edgetrackd.toml), the man pages are there, `edgetrack sweep --plot` plots with the
# installed script, Debian's python3 imports the installed Python package, the installed unit
# verifies, a master's project builds against edgetrack-dev with find_package and with
# pkg-config and runs, and both packages are purged again, leaving nothing behind.
# Installing changes this machine, so it needs root and runs alone (RUN_SERIAL); without root it
# says so and is skipped (exit 77), it does not pass.
# Needs: BUILD_DIR.
source "$(dirname "$0")/../apps/lib.sh"
src=$(cd "$(dirname "$0")/../.." && pwd)
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP: installing a .deb needs root"
  exit 77
fi
for p in edgetrack edgetrack-dev; do
  if dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    echo "SKIP: the package $p is already installed here; not touching it"
    exit 77
  fi
done

# cpack's own output folder, so parallel builds of other trees never collide.
out="$tmp/cpack"
if (cd "$BUILD_DIR" && cpack -G DEB -B "$out") >"$tmp/cpack.log" 2>&1; then
  pass "cpack -G DEB builds the package"
else
  fail "cpack: $(tail -15 "$tmp/cpack.log")"
  finish
  exit
fi
deb=$(ls "$out"/edgetrack_*.deb 2>/dev/null | head -1)
dev=$(ls "$out"/edgetrack-dev_*.deb 2>/dev/null | head -1)
[ -n "$deb" ] && pass "package: $(basename "$deb") ($(du -h "$deb" | cut -f1))" || fail "no edgetrack .deb"
[ -n "$dev" ] && pass "package: $(basename "$dev") ($(du -h "$dev" | cut -f1))" ||
  fail "no edgetrack-dev .deb"
if [ -z "$deb" ] || [ -z "$dev" ]; then
  finish
  exit
fi

multiarch=$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || gcc -print-multiarch)
version=$(dpkg-deb -f "$deb" Version)
dpkg -c "$deb" >"$tmp/contents"
dpkg -c "$dev" >"$tmp/dev-contents"
for path in ./usr/bin/edgetrackd ./usr/bin/edgetrack ./usr/bin/edgetrack-fuser \
  ./usr/lib/systemd/system/edgetrackd.service ./usr/lib/systemd/system/edgetrackd@.service \
  ./etc/edgetrack/edgetrackd.toml ./usr/share/edgetrack/lcmtypes/lcmt_pose.lcm \
  "./usr/share/java/edgetrack-lcmtypes-$version.jar" ./usr/share/java/edgetrack-lcmtypes.jar \
  ./usr/share/doc/edgetrack/examples/99-edgetrack-camera.rules \
  ./usr/share/doc/edgetrack/copyright ./usr/share/doc/edgetrack/changelog.gz \
  ./usr/share/man/man1/edgetrackd.1.gz ./usr/share/man/man1/edgetrack.1.gz \
  ./usr/share/man/man1/edgetrack-fuser.1.gz ./usr/share/edgetrack/plot_sweep.py \
  ./usr/lib/python3/dist-packages/edgetrack/__init__.py \
  ./usr/lib/python3/dist-packages/edgetrack/lcmt_pose.py \
  ./usr/lib/python3/dist-packages/edgetrack/subscriber.py \
  ./usr/share/doc/edgetrack/examples/python/print_poses.py; do
  grep -q " $path\( -> .*\)\?\$" "$tmp/contents" && pass "edgetrack holds $path" ||
    fail "edgetrack lacks $path"
done
for path in ./usr/include/edgetrack/lcmt_pose.hpp ./usr/include/edgetrack_lcmt_pose.h \
  ./usr/include/edgetrack/fused_target_client.h \
  "./usr/lib/$multiarch/libedgetrack_fuser_client.a" "./usr/lib/$multiarch/libedgetrack_lcmtypes_c.a" \
  "./usr/lib/$multiarch/pkgconfig/edgetrack-fuser-client.pc" \
  "./usr/lib/$multiarch/pkgconfig/edgetrack-lcmtypes.pc" \
  "./usr/lib/$multiarch/cmake/edgetrack/edgetrackConfig.cmake" \
  "./usr/lib/$multiarch/cmake/edgetrack/edgetrackConfigVersion.cmake" \
  "./usr/lib/$multiarch/cmake/edgetrack/edgetrackTargets.cmake" \
  ./usr/share/doc/edgetrack-dev/copyright ./usr/share/doc/edgetrack-dev/changelog.gz; do
  grep -q " $path\$" "$tmp/dev-contents" && pass "edgetrack-dev holds $path" ||
    fail "edgetrack-dev lacks $path"
done
if grep -E ' \./usr/include/| \./usr/lib/.*\.a$| \./usr/lib/.*/(cmake|pkgconfig)/' "$tmp/contents" \
  >"$tmp/misplaced"; then
  fail "edgetrack holds development files: $(head -3 "$tmp/misplaced")"
else
  pass "edgetrack holds no headers, static libraries or build files"
fi
dpkg-deb -f "$deb" Depends >"$tmp/depends"
for dep in liblcm1 libsystemd0 libegl-mesa0; do
  grep -q "$dep" "$tmp/depends" && pass "Depends names $dep" || fail "Depends lacks $dep: $(cat "$tmp/depends")"
done
dpkg-deb -f "$deb" Recommends | grep -q python3-matplotlib && pass "Recommends names python3-matplotlib" ||
  fail "Recommends lacks python3-matplotlib"
dpkg-deb -f "$dev" Depends | grep -q liblcm-dev && pass "edgetrack-dev depends on liblcm-dev" ||
  fail "edgetrack-dev Depends lacks liblcm-dev"

# lintian: no error, no warning. Informational tags are printed (not failed): what remains is
# described in packaging/lintian/edgetrack (overrides, each with its reason) and README.md.
if command -v lintian >/dev/null; then
  if lintian --fail-on error,warning --tag-display-limit 0 -I "$deb" "$dev" >"$tmp/lintian" 2>&1; then
    pass "lintian: no errors or warnings"
  else
    fail "lintian:"
  fi
  grep -E '^[EWI]: ' "$tmp/lintian" | sed 's/^/     | /'
else
  fail "lintian is not installed (tools/install-deps.sh installs it)"
fi
dpkg-deb --ctrl-tarfile "$deb" | tar -xO ./conffiles >"$tmp/conffiles" 2>/dev/null
grep -qx /etc/edgetrack/edgetrackd.toml "$tmp/conffiles" &&
  pass "the example config is a conffile (operator edits survive upgrades)" || fail "no conffiles"

apt_opts=(-y -qq -o DPkg::Lock::Timeout=120 --no-install-recommends)
if DEBIAN_FRONTEND=noninteractive apt-get install "${apt_opts[@]}" "$deb" "$dev" >"$tmp/install.log" 2>&1; then
  pass "apt-get install ./$(basename "$deb") ./$(basename "$dev")"
else
  fail "install: $(tail -10 "$tmp/install.log")"
fi
expect_exit 0 "installed edgetrackd --version" -- /usr/bin/edgetrackd --version
expect_in "$tmp/out" "edgetrackd " "--version names the program"
expect_exit 0 "installed edgetrackd --check-config /etc/edgetrack/edgetrackd.toml" -- \
  /usr/bin/edgetrackd --check-config /etc/edgetrack/edgetrackd.toml
expect_exit 0 "installed edgetrack spy finds the installed jar" -- env -u EDGETRACK_LCMTYPES_JAR \
  /usr/bin/edgetrack spy --print-command
expect_in "$tmp/out" "/usr/share/java/edgetrack-lcmtypes.jar" "spy puts /usr/share/java/edgetrack-lcmtypes.jar on the class path"

# The man pages, generated from the programs' --help; edgetrack's lists every subcommand.
for page in edgetrackd edgetrack edgetrack-fuser; do
  if zcat "/usr/share/man/man1/$page.1.gz" >"$tmp/$page.1" 2>/dev/null; then
    expect_in "$tmp/$page.1" ".TH ${page^^} \"1\"" "man page $page(1) installed"
  else
    fail "no /usr/share/man/man1/$page.1.gz"
  fi
done
expect_in "$tmp/edgetrackd.1" "check\-config" "edgetrackd(1) documents --check-config"
for sub in calibrate render bench sweep monitor; do
  expect_in "$tmp/edgetrack.1" ".SS \"edgetrack $sub\"" "edgetrack(1) has a section for edgetrack $sub"
done
if command -v man >/dev/null; then
  expect_exit 0 "man -w edgetrack-fuser finds the page" -- man -w edgetrack-fuser
fi

# `edgetrack sweep --plot` plots with the installed script: the source tree's tools/, which a
# build-tree edgetrack would fall back to, is hidden under an empty tmpfs for the run.
# The program runs Debian's /usr/bin/python3; matplotlib is only recommended, so apt above did not
# install it: tools/install-deps.sh did.
if ! /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  fail "sweep --plot: /usr/bin/python3 has no matplotlib (apt install python3-matplotlib)"
else
  expect_exit 0 "installed edgetrack sweep --plot, the source tree's tools/ hidden" -- \
    unshare -m sh -c 'mount -t tmpfs none "$1/tools" && exec /usr/bin/edgetrack sweep \
      --preset-file "$1/presets/ctest/distance.toml" --profile clean --out "$2" --plot' \
    sh "$src" "$tmp/sweep"
  pngs=$(find "$tmp/sweep" -name '*.png' 2>/dev/null | wc -l)
  [ "$pngs" -ge 1 ] && pass "the sweep wrote $pngs plot(s)" || fail "the sweep wrote no plot"
fi

# Debian's python3 finds the package with no PYTHONPATH, and decodes without an LCM module.
expect_exit 0 "installed Python package imports and decodes" -- env -u PYTHONPATH -C / \
  /usr/bin/python3 -c 'import sys, edgetrack.subscriber as s
p = s.decode_payload(s.lcmt_pose().encode())
print(s.__file__, type(p).__name__, "lcm" in sys.modules)'
expect_in "$tmp/out" "/usr/lib/python3/dist-packages/edgetrack/subscriber.py lcmt_pose False" \
  "the package is the installed one and needs no lcm module"
if command -v systemd-analyze >/dev/null; then
  expect_exit 0 "installed unit passes systemd-analyze verify" -- systemd-analyze verify \
    /usr/lib/systemd/system/edgetrackd.service
fi

# A master's project against edgetrack-dev: with CMake's find_package(edgetrack) and with
# pkg-config (C++ for the client, C for the C types). The master predicts a target it was handed
# at x = 0.5 m moving at 0.25 m/s one second later.
consumer="$src/tests/deploy/consumer"
if cmake -S "$consumer" -B "$tmp/consumer-cmake" >"$tmp/consumer.log" 2>&1 &&
  cmake --build "$tmp/consumer-cmake" >>"$tmp/consumer.log" 2>&1; then
  pass "a CMake project builds with find_package(edgetrack) and edgetrack::fuser_client"
  expect_exit 0 "the CMake-built master runs" -- "$tmp/consumer-cmake/master"
  expect_in "$tmp/out" "x 0.750 m" "the CMake-built master predicts the target"
else
  fail "CMake consumer: $(tail -15 "$tmp/consumer.log")"
fi
if c++ -o "$tmp/master-pc" "$consumer/master.cpp" $(pkg-config --cflags --libs edgetrack-fuser-client) \
  >"$tmp/consumer-pc.log" 2>&1; then
  pass "c++ \$(pkg-config --cflags --libs edgetrack-fuser-client) builds the master"
  expect_exit 0 "the pkg-config-built master runs" -- "$tmp/master-pc"
  expect_in "$tmp/out" "x 0.750 m" "the pkg-config-built master predicts the target"
else
  fail "pkg-config consumer: $(tail -15 "$tmp/consumer-pc.log")"
fi
if cc -o "$tmp/types-c" "$consumer/types.c" $(pkg-config --cflags --libs edgetrack-lcmtypes) \
  >"$tmp/consumer-c.log" 2>&1; then
  pass "cc \$(pkg-config --cflags --libs edgetrack-lcmtypes) builds a C program"
  expect_exit 0 "the C program encodes and decodes an lcmt_pose" -- "$tmp/types-c"
  expect_in "$tmp/out" "target 3," "the C program reads back what it wrote"
else
  fail "C consumer: $(tail -15 "$tmp/consumer-c.log")"
fi

if DEBIAN_FRONTEND=noninteractive apt-get purge "${apt_opts[@]}" edgetrack edgetrack-dev \
  >"$tmp/purge.log" 2>&1; then
  pass "apt-get purge edgetrack edgetrack-dev"
else
  fail "purge: $(tail -10 "$tmp/purge.log")"
fi
left=""
for f in /usr/bin/edgetrackd /usr/lib/systemd/system/edgetrackd.service /etc/edgetrack/edgetrackd.toml \
  /usr/lib/python3/dist-packages/edgetrack /usr/share/man/man1/edgetrackd.1.gz /usr/include/edgetrack \
  "/usr/lib/$multiarch/libedgetrack_fuser_client.a" "/usr/lib/$multiarch/cmake/edgetrack" \
  /etc/systemd/system/edgetrackd.service /etc/systemd/system/edgetrack-fuser.service; do
  [ -e "$f" ] || [ -L "$f" ] && left="$left $f"
done
[ -z "$left" ] && pass "nothing left after purge" || fail "left after purge:$left"
finish
