#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The Debian package, as CI checks it: cpack builds the .deb, dpkg -c lists it (every piece the
# test expects must be there), apt installs it with its dependencies, the installed edgetrackd runs
# (--version, --check-config on the installed /etc/edgetrack/edgetrackd.toml), Debian's python3
# imports the installed Python package, the installed unit verifies, and the package is purged
# again, leaving nothing behind.
# Installing changes this machine, so it needs root and runs alone (RUN_SERIAL); without root it
# says so and is skipped (exit 77), it does not pass.
# Needs: BUILD_DIR.
source "$(dirname "$0")/../apps/lib.sh"
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP: installing a .deb needs root"
  exit 77
fi
if dpkg-query -W -f='${Status}' edgetrack 2>/dev/null | grep -q "install ok installed"; then
  echo "SKIP: an edgetrack package is already installed here; not touching it"
  exit 77
fi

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
[ -n "$deb" ] && pass "package: $(basename "$deb") ($(du -h "$deb" | cut -f1))" || fail "no .deb"

dpkg -c "$deb" >"$tmp/contents"
for path in ./usr/bin/edgetrackd ./usr/bin/edgetrack ./usr/lib/systemd/system/edgetrackd.service \
  ./usr/lib/systemd/system/edgetrackd@.service \
  ./etc/edgetrack/edgetrackd.toml ./usr/share/edgetrack/lcmtypes/lcmt_pose.lcm \
  ./usr/include/edgetrack/lcmt_pose.hpp ./usr/include/edgetrack_lcmt_pose.h \
  ./usr/share/java/edgetrack-lcmtypes.jar ./usr/share/doc/edgetrack/examples/99-edgetrack-camera.rules \
  ./usr/lib/python3/dist-packages/edgetrack/__init__.py \
  ./usr/lib/python3/dist-packages/edgetrack/lcmt_pose.py \
  ./usr/lib/python3/dist-packages/edgetrack/subscriber.py \
  ./usr/share/doc/edgetrack/examples/python/print_poses.py; do
  grep -q " $path\$" "$tmp/contents" && pass "dpkg -c lists $path" || fail "dpkg -c lacks $path"
done
dpkg-deb -f "$deb" Depends >"$tmp/depends"
for dep in liblcm1 libsystemd0 libegl-mesa0; do
  grep -q "$dep" "$tmp/depends" && pass "Depends names $dep" || fail "Depends lacks $dep: $(cat "$tmp/depends")"
done
dpkg-deb --ctrl-tarfile "$deb" | tar -xO ./conffiles >"$tmp/conffiles" 2>/dev/null
grep -qx /etc/edgetrack/edgetrackd.toml "$tmp/conffiles" &&
  pass "the example config is a conffile (operator edits survive upgrades)" || fail "no conffiles"

apt_opts=(-y -qq -o DPkg::Lock::Timeout=120 --no-install-recommends)
if DEBIAN_FRONTEND=noninteractive apt-get install "${apt_opts[@]}" "$deb" >"$tmp/install.log" 2>&1; then
  pass "apt-get install ./$(basename "$deb")"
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

if DEBIAN_FRONTEND=noninteractive apt-get purge "${apt_opts[@]}" edgetrack >"$tmp/purge.log" 2>&1; then
  pass "apt-get purge edgetrack"
else
  fail "purge: $(tail -10 "$tmp/purge.log")"
fi
left=""
for f in /usr/bin/edgetrackd /usr/lib/systemd/system/edgetrackd.service /etc/edgetrack/edgetrackd.toml \
  /usr/lib/python3/dist-packages/edgetrack; do
  [ -e "$f" ] && left="$left $f"
done
[ -z "$left" ] && pass "nothing left after purge" || fail "left after purge:$left"
finish
